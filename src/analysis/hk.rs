//! The HK baseline (method.md §7, Besl and Jain 1988): Gaussian curvature by angle defect over
//! the mixed Voronoi area and mean curvature from the cotangent Laplacian (Meyer et al. 2003),
//! averaged from vertices to faces, then classified by the signs of K and H.
//!
//! Input: mesh, topology, vertex normals (for the sign of H). Output: K and H per vertex and per
//! face, undefined on boundary and non-manifold vertices and next to degenerate triangles.
//! Polygons contribute each corner's triangle `(previous, vertex, next)`, exact for triangles
//! (a straight corner's, which has no area, its angle π alone);
//! at a reflex corner of a concave polygon the angle is the polygon's own, above π, so that a
//! flat mesh of such polygons has no angle defect.

use std::f64::consts::TAU;

use glam::DVec3;
use rayon::prelude::*;

use super::face::FaceGeometry;
use super::normals::VertexNormals;
use super::segmentation::Class;
use super::{Scalars, finite_or_nan, mean_defined};
use crate::mesh::{FaceId, FanKind, HalfedgeId, Mesh, Topology, UnitFrame, VertexId};

/// Gaussian and mean curvature at vertices and faces.
#[derive(Clone, Debug, Default)]
pub struct HkCurvature {
    pub vertex_gaussian: Scalars,
    pub vertex_mean: Scalars,
    pub face_gaussian: Scalars,
    pub face_mean: Scalars,
    /// The faces' K and H on the unit-sized copy of a mesh analysed on one, where they keep
    /// their signs and sizes past f64's range in the mesh's units (K past about 1e±154).
    unit: Option<(UnitFrame, Scalars, Scalars)>,
}

/// One corner's angle as the unnormalised complex number `cot + i` (its argument is the
/// angle), its share of the mixed area, its cotangent Laplacian terms, and the sum of the sizes
/// of its two cotangents (for the rounding noise of the Laplacian).
#[inline]
fn corner_terms(p: DVec3, q: DVec3, r: DVec3) -> Option<((f64, f64), f64, DVec3, f64)> {
    let (pq, pr, qr) = (q - p, r - p, r - q);
    // Scaled where it is tiny (edges 1e−100 long, a small part of a mesh sized near 1, had
    // none): 1.03 G instructions at 1M faces against 1.00 G, and 1.04 G out of line (before
    // the clamp below, 12 M more).
    let cross = crate::numeric::length(pq.cross(pr));
    if cross.is_nan() || cross <= 0.0 {
        return None;
    }
    let area = 0.5 * cross;
    // Each corner's cosine, up to a positive factor: an angle is obtuse where it is negative.
    let (dot_p, dot_q, dot_r) = (pq.dot(pr), (-pq).dot(qr), pr.dot(qr));

    // cot = cos/sin, and sin·|a||b| = cross at every corner of the same triangle.
    let inv = 1.0 / cross;
    let (cot_q, cot_r) = (dot_q * inv, dot_r * inv);
    let mixed = if dot_p >= 0.0 && dot_q >= 0.0 && dot_r >= 0.0 {
        (pr.length_squared() * cot_q + pq.length_squared() * cot_r) / 8.0
    } else if dot_p < 0.0 {
        area / 2.0
    } else {
        area / 4.0
    };
    let cots = cot_q.abs() + cot_r.abs();
    Some((
        // As `cot + i`, whose squared length is 1 or more: `dot + i·cross`'s, the edges'
        // lengths to the fourth, vanished for edges under 1e−77, as a NaN angle. Within
        // 1e−150 of 0 or π, where its square would overflow (a zero corner, and the vertex's
        // sum 0), the angle is 0 or π to f64's precision: a branch for it cost 35 M.
        ((dot_p * inv).clamp(-1e150, 1e150), 1.0),
        mixed,
        cot_r * (p - q) + cot_q * (p - r),
        cots,
    ))
}

/// The terms of a polygon's straight corner (its neighbours on a line through it, on either
/// side), whose triangle has no area: its angle is π, and it adds no area and no Laplacian
/// term. (As the corner bends, the triangle's term tends to `|qr|` across the line toward the
/// corner: from either side, opposite vectors; at π, nothing.)
const STRAIGHT: ((f64, f64), f64, DVec3, f64) = ((-1.0, 0.0), 0.0, DVec3::ZERO, 0.0);

/// A sum of angles in `[0, π]` kept as a product of unit complex numbers and a count of full
/// turns, so a vertex needs one `atan2` instead of one per corner.
#[derive(Clone, Copy)]
struct AngleSum {
    re: f64,
    im: f64,
    turns: u32,
}

impl Default for AngleSum {
    fn default() -> Self {
        AngleSum {
            re: 1.0,
            im: 0.0,
            turns: 0,
        }
    }
}

impl AngleSum {
    /// Adds the argument of `x + i·y` with `y ≥ 0`.
    #[inline]
    fn add(&mut self, (x, y): (f64, f64)) {
        let inv = 1.0 / (x * x + y * y).sqrt();
        let (x, y) = (x * inv, y * inv);
        let (re, im) = (self.re * x - self.im * y, self.re * y + self.im * x);
        // With the running angle in [0, 2π), adding at most π passes a full turn exactly when
        // it goes from [π, 2π) to [0, π).
        let was_lower = self.im < 0.0 || (self.im == 0.0 && self.re < 0.0);
        let is_upper = im > 0.0 || (im == 0.0 && re > 0.0);
        if was_lower && is_upper {
            self.turns += 1;
        }
        (self.re, self.im) = (re, im);
    }

    fn total(self) -> f64 {
        let a = self.im.atan2(self.re);
        TAU * self.turns as f64 + if a < 0.0 { a + TAU } else { a }
    }
}

impl HkCurvature {
    pub fn compute(
        mesh: &Mesh,
        topo: &Topology,
        faces: &FaceGeometry,
        normals: &VertexNormals,
    ) -> HkCurvature {
        let bound = mesh.reach();
        // A triangle's corner turns with its face, so only polygons can have reflex corners.
        let polygons = !topo.all_triangles();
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
                let (mut angle, mut area, mut lap) = (AngleSum::default(), 0.0, DVec3::ZERO);
                let (mut cots, mut reflexes) = (0.0, 0u32);
                let (mut shortest2, mut longest2) = (f64::INFINITY, 0.0f64);
                for &h in fan {
                    let h = HalfedgeId(h);
                    let q = mesh.position(topo.dest(h));
                    let r = mesh.position(topo.origin(topo.prev(h)));
                    let straight = || {
                        let f = topo.face(h);
                        (polygons
                            && mesh.face(f).len() > 3
                            && faces.normal(f).is_some()
                            && (q - p).dot(r - p) < 0.0)
                            .then_some(STRAIGHT)
                    };
                    let Some((t, a, l, c)) = corner_terms(p, q, r).or_else(straight) else {
                        return none;
                    };
                    let reflex = polygons
                        && faces
                            .normal(topo.face(h))
                            .is_some_and(|nf| (q - p).cross(r - p).dot(nf) < 0.0);
                    // 2π − θ at a reflex corner: π − θ (whose cosine is −cos θ) here, π at the
                    // end.
                    reflexes += u32::from(reflex);
                    angle.add(if reflex { (-t.0, t.1) } else { t });
                    area += a;
                    lap += l;
                    cots += c;
                    // Not NaN (the corner's area was not), so a comparison does for `min`.
                    let d2 = q.distance_squared(p);
                    shortest2 = if d2 < shortest2 { d2 } else { shortest2 };
                    longest2 = if d2 > longest2 { d2 } else { longest2 };
                }
                if area.is_nan() || area <= 0.0 {
                    return none;
                }
                let (shortest, longest) = (shortest2.sqrt(), longest2.sqrt());
                // Below their points' rounding (relative to the angle sum, and to the sizes of
                // the Laplacian's terms) K and H are 0: a tilted plane's are that noise alone,
                // which with εK = εH = 0 made it half convex and half concave.
                let total = angle.total() + std::f64::consts::PI * f64::from(reflexes);
                let (defect, normal_lap) = (TAU - total, lap.dot(n));
                let below = |reach| {
                    let noise = crate::numeric::rounding_noise(reach, shortest);
                    (
                        defect.abs() <= noise * total,
                        normal_lap.abs() <= noise * cots * longest,
                    )
                };
                // The noise grows with the reach, so the mesh's settles most vertices without
                // their own: taking every vertex's had cost 8% more instructions (1055 against
                // 978 M at 1M faces).
                let (mut flat_k, mut flat_h) = below(bound);
                if flat_k || flat_h {
                    let ring = fan.iter().map(|&h| mesh.position(topo.dest(HalfedgeId(h))));
                    let reach = ring.fold(p.abs(), |r, q| r.max(q.abs())).max_element();
                    (flat_k, flat_h) = below(reach);
                }
                (
                    if flat_k {
                        0.0
                    } else {
                        finite_or_nan(defect / area)
                    },
                    if flat_h {
                        0.0
                    } else {
                        finite_or_nan(normal_lap / (4.0 * area))
                    },
                )
            })
            .unzip();
        let (vertex_gaussian, vertex_mean) = (Scalars::from_stored(k), Scalars::from_stored(h));
        let (face_gaussian, face_mean) = face_averages(mesh, topo, &vertex_gaussian, &vertex_mean);
        HkCurvature {
            vertex_gaussian,
            vertex_mean,
            face_gaussian,
            face_mean,
            unit: None,
        }
    }

    /// Besl–Jain classes (method.md §7): `K < −εK` saddle (convex-dominant where `H ≥ 0`); flat
    /// where both `|K| ≤ εK` and `|H| ≤ εH`; otherwise convex where `H > 0` and concave where
    /// `H < 0`. A clearly elliptic face (`K > εK`) is so convex or concave however small its H;
    /// undefined values, and `H = 0` exactly, are flat.
    /// Keeps the faces' K and H as they are, on the unit-sized copy in `frame`, before they are
    /// scaled to the mesh's units, for [`HkCurvature::class_of`].
    pub(crate) fn keep_unit_values(&mut self, frame: UnitFrame) {
        self.unit = Some((frame, self.face_gaussian.clone(), self.face_mean.clone()));
    }

    /// Why face `f`'s K (`gaussian`) or H is undefined: past f64's range in the mesh's units
    /// (a mesh over about 1e154 across or under 1e−154 has K so, from its unit-sized copy,
    /// where the classes are still made), or no vertex of the face with one closed fan.
    pub fn undefined_because(&self, f: FaceId, gaussian: bool) -> &'static str {
        let on_unit = self.unit.as_ref().and_then(|(_, k, h)| {
            let s = if gaussian { k } else { h };
            s.get(f.idx())
        });
        match on_unit {
            Some(_) => "past f64's range in the mesh's units",
            None => "no interior vertex",
        }
    }

    pub fn classify(&self, eps_k: f64, eps_h: f64) -> Vec<Class> {
        (0..self.face_gaussian.len())
            .into_par_iter()
            .map(|f| self.class_of(FaceId(f as u32), eps_k, eps_h))
            .collect()
    }

    /// The Besl–Jain class of one face (see [`HkCurvature::classify`]).
    pub fn class_of(&self, f: FaceId, eps_k: f64, eps_h: f64) -> Class {
        // On the unit-sized copy the thresholds are taken into its units (zero stays zero).
        let (k, h, eps_k, eps_h) = match &self.unit {
            None => (&self.face_gaussian, &self.face_mean, eps_k, eps_h),
            Some((frame, k, h)) => (k, h, frame.times_size(eps_k, 2), frame.times_size(eps_h, 1)),
        };
        match (k.get(f.idx()), h.get(f.idx())) {
            (Some(k), Some(h)) if k < -eps_k => {
                if h >= 0.0 {
                    Class::SaddleConvex
                } else {
                    Class::SaddleConcave
                }
            }
            (Some(k), Some(h)) if k.abs() <= eps_k && h.abs() <= eps_h => Class::Flat,
            (Some(_), Some(h)) if h > 0.0 => Class::Convex,
            (Some(_), Some(h)) if h < 0.0 => Class::Concave,
            _ => Class::Flat,
        }
    }
}

/// The means of a face's defined vertex values of K and of H, in one pass over the faces.
fn face_averages(mesh: &Mesh, topo: &Topology, k: &Scalars, h: &Scalars) -> (Scalars, Scalars) {
    let (fk, fh): (Vec<f64>, Vec<f64>) = (0..topo.face_count())
        .into_par_iter()
        .with_min_len(4096)
        .map(|f| {
            let face = mesh.face(FaceId(f as u32));
            let mean = |s: &Scalars| mean_defined(face.iter().map(|&v| s.get(v as usize)));
            (mean(k), mean(h))
        })
        .unzip();
    (Scalars::from_stored(fk), Scalars::from_stored(fh))
}

#[cfg(test)]
mod tests {
    use super::{AngleSum, corner_terms};
    use glam::DVec3;
    use std::f64::consts::PI;

    #[test]
    fn angle_sums_count_full_turns() {
        for angles in [
            vec![PI / 3.0; 5],
            vec![PI / 3.0; 6],
            vec![PI / 3.0; 7],
            vec![PI, PI],
            vec![PI, PI, PI],
            vec![0.0, PI, 0.5, PI, 2.0, 3.0, 0.1],
            vec![],
        ] {
            let mut s = AngleSum::default();
            for &a in &angles {
                s.add((a.cos(), a.sin().max(0.0)));
            }
            let expected: f64 = angles.iter().sum();
            assert!(
                (s.total() - expected).abs() < 1e-12,
                "{angles:?}: {}",
                s.total()
            );
        }
    }

    /// Corners within 1e−154 of 0 or π keep their angles: their `cot + i` squared overflowed,
    /// which made a zero corner, and the vertex's whole sum 0.
    #[test]
    fn needle_corners_keep_their_angles() {
        let (o, x) = (DVec3::ZERO, DVec3::X);
        let mut s = AngleSum::default();
        for r in [
            DVec3::new(-1.0, 1e-160, 0.0),
            DVec3::new(1.0, 1e-160, 0.0),
            DVec3::Y,
            DVec3::Y,
        ] {
            s.add(corner_terms(o, x, r).expect("a corner").0);
        }
        assert!((s.total() - 2.0 * PI).abs() < 1e-12, "{}", s.total());
    }
}
