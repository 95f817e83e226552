//! Sectional curvature at a vertex toward each neighbour (method.md §3): the paper's parabola
//! estimate `−2 d_n / |d_t|²` and the classic `−2 d_n / |d|²`, with their mean, min and max.
//!
//! Input: mesh, topology, vertex normals. Output: per vertex, mean/min/max of each estimate over
//! the neighbours along edges (undefined without a normal or a usable neighbour).

use glam::DVec3;
use rayon::prelude::*;

use super::normals::VertexNormals;
use super::{Scalars, finite_or_nan};
use crate::mesh::{Mesh, Topology, VertexId};

/// The paper's parabola estimate toward a neighbour at offset `d`, signed convex-positive;
/// `None` when the neighbour lies on the normal line (`|d_t|² ≤ 1e-24 |d|²`).
#[inline]
pub fn parabola(normal: DVec3, d: DVec3) -> Option<f64> {
    let dn = normal.dot(d);
    let dt = d - dn * normal;
    let dt2 = dt.length_squared();
    (dt2 > 1e-24 * d.length_squared()).then(|| -2.0 * dn / dt2)
}

/// The classic estimate `−2 d_n / |d|²` toward a neighbour at offset `d` (same skip rule).
#[inline]
pub fn classic(normal: DVec3, d: DVec3) -> Option<f64> {
    let dn = normal.dot(d);
    let d2 = d.length_squared();
    let dt2 = (d - dn * normal).length_squared();
    (dt2 > 1e-24 * d2).then(|| -2.0 * dn / d2)
}

/// Mean, min and max of one estimate per vertex.
#[derive(Clone, Debug, Default)]
pub struct VertexStats {
    pub mean: Scalars,
    pub min: Scalars,
    pub max: Scalars,
}

/// Both estimates at every vertex.
#[derive(Clone, Debug, Default)]
pub struct SectionalCurvature {
    /// The paper's parabola estimate (eq. 2, signed).
    pub paper: VertexStats,
    /// The classic Taylor estimate over the edge length.
    pub classic: VertexStats,
}

impl SectionalCurvature {
    pub fn compute(mesh: &Mesh, topo: &Topology, normals: &VertexNormals) -> SectionalCurvature {
        let n = mesh.vertex_count();
        let mut out: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
        let [pm, pn, px, cm, cn, cx] = &mut out;
        (
            pm.par_iter_mut(),
            pn.par_iter_mut(),
            px.par_iter_mut(),
            cm.par_iter_mut(),
            cn.par_iter_mut(),
            cx.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate()
            .with_min_len(4096)
            .for_each_init(Vec::new, |nbrs, (v, slots)| {
                let v = VertexId(v as u32);
                let mut acc = [Acc::default(), Acc::default()];
                if let Some(n) = normals.get(v) {
                    let p = mesh.position(v);
                    topo.neighbours(v, nbrs);
                    for &w in nbrs.iter() {
                        let d = mesh.position(w) - p;
                        if let Some(k) = parabola(n, d) {
                            acc[0].add(k);
                        }
                        if let Some(k) = classic(n, d) {
                            acc[1].add(k);
                        }
                    }
                }
                let ([a, b, c], [d, e, f]) = (acc[0].finish(), acc[1].finish());
                (*slots.0, *slots.1, *slots.2) = (a, b, c);
                (*slots.3, *slots.4, *slots.5) = (d, e, f);
            });
        let [pm, pn, px, cm, cn, cx] = out.map(Scalars::from_stored);
        SectionalCurvature {
            paper: VertexStats {
                mean: pm,
                min: pn,
                max: px,
            },
            classic: VertexStats {
                mean: cm,
                min: cn,
                max: cx,
            },
        }
    }
}

/// Running mean, min and max.
#[derive(Clone, Copy)]
struct Acc {
    sum: f64,
    n: u32,
    min: f64,
    max: f64,
}

impl Default for Acc {
    fn default() -> Self {
        Acc {
            sum: 0.0,
            n: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Acc {
    #[inline]
    fn add(&mut self, k: f64) {
        self.sum += k;
        self.n += 1;
        self.min = self.min.min(k);
        self.max = self.max.max(k);
    }

    /// `[mean, min, max]`, NaN (undefined) without samples.
    fn finish(self) -> [f64; 3] {
        if self.n == 0 {
            [f64::NAN; 3]
        } else {
            [self.sum / self.n as f64, self.min, self.max].map(finite_or_nan)
        }
    }
}
