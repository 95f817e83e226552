//! Face curvature (method.md §5): the mean of the defined edge curvatures of a face's edges.
//!
//! Input: topology and a per-edge curvature. Output: per face, undefined if no edge is defined.

use super::{Scalars, face_means};
use crate::mesh::Topology;

pub fn face_curvature(topo: &Topology, edge: &Scalars) -> Scalars {
    face_means(topo.face_count(), |f| {
        topo.face_halfedges(f).map(|h| edge.get(topo.edge(h).idx()))
    })
}
