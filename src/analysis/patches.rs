//! Patches (method.md §6): connected components of faces of one class, joined across manifold
//! edges.
//!
//! Input: topology and a class per face. Output: a patch label per face and the patch count.

use rayon::prelude::*;

use super::segmentation::Class;
use crate::mesh::topology::UnionFind;
use crate::mesh::{EdgeId, Topology};

/// A label `0..count` per face (numbered by first face), and `count`.
pub fn patches(topo: &Topology, classes: &[Class]) -> (Vec<u32>, usize) {
    let uf = UnionFind::new(classes.len());
    (0..topo.edge_count())
        .into_par_iter()
        .with_min_len(4096)
        .for_each(|e| {
            if let Some([f1, f2]) = topo.edge_faces(EdgeId(e as u32))
                && classes[f1.idx()] == classes[f2.idx()]
            {
                uf.union(f1.0, f2.0);
            }
        });
    uf.labels()
}
