//! The HK baseline (method.md §7, Besl and Jain 1988): Gaussian curvature by angle defect over
//! the mixed Voronoi area and mean curvature from the cotangent Laplacian (Meyer et al. 2003),
//! averaged from vertices to faces, then classified by the signs of K and H.
//!
//! Input: mesh, topology, vertex normals (for the sign of H). Output: K and H per vertex and per
//! face, undefined on boundary and non-manifold vertices and next to degenerate triangles.
//! Polygons contribute each corner's triangle `(previous, vertex, next)`, exact for triangles.

use std::f64::consts::TAU;

use glam::DVec3;
use rayon::prelude::*;

use super::Scalars;
use super::normals::VertexNormals;
use super::segmentation::Class;
use crate::mesh::{FaceId, FanKind, HalfedgeId, Mesh, Topology, VertexId};

/// Gaussian and mean curvature at vertices and faces.
#[derive(Clone, Debug, Default)]
pub struct HkCurvature {
    pub vertex_gaussian: Scalars,
    pub vertex_mean: Scalars,
    pub face_gaussian: Scalars,
    pub face_mean: Scalars,
}

/// One corner's share of the angle defect, mixed area and cotangent Laplacian.
#[inline]
fn corner_terms(p: DVec3, q: DVec3, r: DVec3) -> Option<(f64, f64, DVec3)> {
    let (pq, pr, qr) = (q - p, r - p, r - q);
    let cross = pq.cross(pr).length();
    if !(cross > 0.0) {
        return None;
    }
    let area = 0.5 * cross;
    // Each corner's cosine, up to a positive factor: an angle is obtuse where it is negative.
    let (dot_p, dot_q, dot_r) = (pq.dot(pr), (-pq).dot(qr), pr.dot(qr));
    let theta_p = cross.atan2(dot_p);
    // cot = cos/sin, and sin·|a||b| = cross at every corner of the same triangle.
    let (cot_q, cot_r) = (dot_q / cross, dot_r / cross);
    let mixed = if dot_p >= 0.0 && dot_q >= 0.0 && dot_r >= 0.0 {
        (pr.length_squared() * cot_q + pq.length_squared() * cot_r) / 8.0
    } else if dot_p < 0.0 {
        area / 2.0
    } else {
        area / 4.0
    };
    Some((theta_p, mixed, cot_r * (p - q) + cot_q * (p - r)))
}

impl HkCurvature {
    pub fn compute(mesh: &Mesh, topo: &Topology, normals: &VertexNormals) -> HkCurvature {
        let (k, h): (Vec<f64>, Vec<f64>) = (0..mesh.vertex_count())
            .into_par_iter()
            .with_min_len(2048)
            .map(|v| {
                let v = VertexId(v as u32);
                let none = (f64::NAN, f64::NAN);
                let Some(n) = normals.get(v) else {
                    return none;
                };
                let (kind, fan) = topo.fan(v);
                if kind != FanKind::Closed {
                    return none;
                }
                let p = mesh.position(v);
                let (mut angle, mut area, mut lap) = (0.0, 0.0, DVec3::ZERO);
                for &h in fan {
                    let h = HalfedgeId(h);
                    let q = mesh.position(topo.dest(h));
                    let r = mesh.position(topo.origin(topo.prev(h)));
                    let Some((t, a, l)) = corner_terms(p, q, r) else {
                        return none;
                    };
                    angle += t;
                    area += a;
                    lap += l;
                }
                if !(area > 0.0) {
                    return none;
                }
                ((TAU - angle) / area, lap.dot(n) / (4.0 * area))
            })
            .unzip();
        let (vertex_gaussian, vertex_mean) = (Scalars::from_raw(k), Scalars::from_raw(h));
        let face_gaussian = face_average(mesh, topo, &vertex_gaussian);
        let face_mean = face_average(mesh, topo, &vertex_mean);
        HkCurvature {
            vertex_gaussian,
            vertex_mean,
            face_gaussian,
            face_mean,
        }
    }

    /// Besl–Jain classes: `K < −εK` saddle (convex-dominant where `H ≥ 0`), otherwise `H > εH`
    /// convex and `H < −εH` concave; anything else, undefined values included, flat.
    pub fn classify(&self, eps_k: f64, eps_h: f64) -> Vec<Class> {
        (0..self.face_gaussian.len())
            .into_par_iter()
            .map(|f| {
                match (self.face_gaussian.get(f), self.face_mean.get(f)) {
                    (Some(k), Some(h)) if k < -eps_k => {
                        if h >= 0.0 {
                            Class::SaddleConvex
                        } else {
                            Class::SaddleConcave
                        }
                    }
                    (Some(_), Some(h)) if h > eps_h => Class::Convex,
                    (Some(_), Some(h)) if h < -eps_h => Class::Concave,
                    _ => Class::Flat,
                }
            })
            .collect()
    }
}

/// The mean of a face's defined vertex values.
fn face_average(mesh: &Mesh, topo: &Topology, vertex: &Scalars) -> Scalars {
    Scalars::from_raw(
        (0..topo.face_count())
            .into_par_iter()
            .with_min_len(4096)
            .map(|f| {
                let (mut sum, mut n) = (0.0, 0u32);
                for &v in mesh.face(FaceId(f as u32)) {
                    if let Some(x) = vertex.get(v as usize) {
                        sum += x;
                        n += 1;
                    }
                }
                if n == 0 { f64::NAN } else { sum / n as f64 }
            })
            .collect(),
    )
}

