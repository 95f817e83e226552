//! Face curvature (method.md §5): the mean of the defined edge curvatures of a face's edges.
//!
//! Input: topology and a per-edge curvature. Output: per face, undefined if no edge is defined.

use rayon::prelude::*;

use super::Scalars;
use crate::mesh::{FaceId, Topology};

pub fn face_curvature(topo: &Topology, edge: &Scalars) -> Scalars {
    Scalars::from_raw(
        (0..topo.face_count())
            .into_par_iter()
            .with_min_len(4096)
            .map(|f| {
                let (mut sum, mut n) = (0.0, 0u32);
                for h in topo.face_halfedges(FaceId(f as u32)) {
                    if let Some(k) = edge.get(topo.edge(h).idx()) {
                        sum += k;
                        n += 1;
                    }
                }
                if n == 0 { f64::NAN } else { sum / n as f64 }
            })
            .collect(),
    )
}
