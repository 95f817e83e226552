//! Patches (method.md §6): connected components of faces of one class, joined across the edges
//! of two faces (method.md's manifold edges), whichever way each runs along it: an edge where
//! the orientation flips ([`crate::mesh::EdgeKind::Inconsistent`]) has no curvature, but its
//! two faces still meet there.
//!
//! Input: topology and a class per face. Output: a patch label per face and the patch count;
//! and from those, each patch's class, size, place and curvature ([`summaries`]).

use glam::DVec3;
use rayon::prelude::*;

use super::Scalars;
use super::face::FaceGeometry;
use super::segmentation::Class;
use crate::mesh::topology::UnionFind;
use crate::mesh::{EdgeId, FaceId, Topology};

/// A label `0..count` per face (numbered by first face), and `count`.
pub fn patches(topo: &Topology, classes: &[Class]) -> (Vec<u32>, usize) {
    let uf = UnionFind::new(classes.len());
    (0..topo.edge_count())
        .into_par_iter()
        .with_min_len(4096)
        .for_each(|e| {
            if let Some([f1, f2]) = topo.two_faces(EdgeId(e as u32))
                && classes[f1.idx()] == classes[f2.idx()]
            {
                uf.union(f1.0, f2.0);
            }
        });
    uf.labels()
}

/// One patch: what a segmentation's user lists, sorts and finds again on the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchSummary {
    /// Its lowest-numbered face, by which patches are numbered.
    pub first_face: FaceId,
    pub class: Class,
    pub faces: usize,
    /// Infinite where it overflows f64.
    pub area: f64,
    /// Its share of the mesh's area, in [0, 1] (0 where the mesh has none): from relative
    /// areas, so it stays defined where `area` overflows.
    pub share: f64,
    /// The area-weighted mean of its face centres; `None` when its area is zero.
    pub centroid: Option<DVec3>,
    /// The mean of its faces' defined curvatures; `None` when none is defined.
    pub curvature: Option<f64>,
}

/// Each patch's summary, in label order, from the labels of [`patches`] (`count` of them), the
/// faces' classes, geometry and curvature. One pass over the faces in order, so the sums are
/// the same on every run.
pub fn summaries(
    labels: &[u32],
    count: usize,
    classes: &[Class],
    faces: &FaceGeometry,
    face_curvature: &Scalars,
) -> Vec<PatchSummary> {
    #[derive(Clone, Copy)]
    struct Sums {
        first_face: u32,
        class: Class,
        faces: usize,
        area: f64,
        moment: DVec3,
        curvature: f64,
        curved: usize,
    }
    let empty = Sums {
        first_face: 0,
        class: Class::Flat,
        faces: 0,
        area: 0.0,
        moment: DVec3::ZERO,
        curvature: 0.0,
        curved: 0,
    };
    let mut sums = vec![empty; count];
    for (f, &label) in labels.iter().enumerate() {
        let s = &mut sums[label as usize];
        let id = FaceId(f as u32);
        let area = faces.relative_area(id);
        // Faces come in order, so a patch's first is the one that finds it empty.
        if s.faces == 0 {
            (s.first_face, s.class) = (id.0, classes[f]);
        }
        s.faces += 1;
        s.area += area;
        s.moment += area * faces.centre(id);
        if let Some(k) = face_curvature.get(f) {
            s.curvature += k;
            s.curved += 1;
        }
    }
    let total: f64 = sums.iter().map(|s| s.area).sum();
    sums.into_iter()
        .map(|s| PatchSummary {
            first_face: FaceId(s.first_face),
            class: s.class,
            faces: s.faces,
            area: faces.scaled_area(s.area),
            share: if total > 0.0 { s.area / total } else { 0.0 },
            centroid: Some(s.moment / s.area).filter(|c| s.area > 0.0 && c.is_finite()),
            curvature: Some(s.curvature / s.curved as f64)
                .filter(|k| s.curved > 0 && k.is_finite()),
        })
        .collect()
}
