//! Edge cross curvature (method.md §4): the paper's `κ_AB = κ(M)·(nM·nE)` from the parabola
//! through the far sides `C, M, D` of an edge's two faces, and the normal-variation variant
//! `κ'_AB = (nD − nC)·(D − C)/|D − C|²`.
//!
//! Input: mesh, topology, face geometry, vertex normals. Output: per edge `κ_AB` and `κ'_AB`,
//! undefined on boundary, non-manifold and flipped edges; `κ_AB`'s factors `κ(M)` and `nM·nE`
//! one edge at a time, on demand ([`factors`]): only the edge CSV and the inspector read them,
//! and storing them would take 16 bytes an edge.
//!
//! A face of many corners keeps the sums its far sides are made of ([`LargeFaces`]), so that
//! each of its edges takes them less its own two vertices: walking the face for every edge took
//! time quadratic in its corners (a disk's two sides of 10^5 corners each, half a minute).

use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use rayon::prelude::*;

use super::face::FaceGeometry;
use super::normals::VertexNormals;
use super::{Scalars, finite_or_nan};
use crate::mesh::{EdgeId, FaceId, HalfedgeId, Mesh, Topology, VertexId};

/// Which edge curvature drives the face curvature and the segmentation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CurvatureMethod {
    /// The paper's edge cross curvature `κ(M)·(nM·nE)`.
    #[default]
    Paper,
    /// The normal-variation variant `(nD − nC)·(D − C)/|D − C|²`.
    Normal,
}

impl CurvatureMethod {
    pub const ALL: [CurvatureMethod; 2] = [CurvatureMethod::Paper, CurvatureMethod::Normal];

    pub fn name(self) -> &'static str {
        match self {
            CurvatureMethod::Paper => "paper",
            CurvatureMethod::Normal => "normal",
        }
    }
}

impl fmt::Display for CurvatureMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for CurvatureMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        CurvatureMethod::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown curvature method '{s}' (paper, normal)"))
    }
}

/// Cosines and normal differences below this are rounding noise of unit vectors: a flat edge of
/// a tilted plane would otherwise get a random sign.
const ROUNDING_ZERO: f64 = 1e-12;

/// Where a cosine of unit vectors from points within `reach` of the origin over lengths of
/// `shortest` is rounding: [`crate::numeric::rounding_noise`], and at least [`ROUNDING_ZERO`].
fn rounding_zero(reach: f64, shortest: f64) -> f64 {
    ROUNDING_ZERO.max(crate::numeric::rounding_noise(reach, shortest))
}

/// Whether `x ≥ 0` is rounding of a cosine times `scale` for `points` over lengths of
/// `shortest`. `bound`, the mesh's reach or more, settles most edges without their own reach
/// (the noise grows with the reach, so above the bound's it is above theirs): taking every
/// edge's had cost 4% more of the stage's instructions (950 against 914 M at 1M faces).
#[inline]
fn is_rounding(x: f64, scale: f64, points: &[DVec3], bound: f64, shortest: f64) -> bool {
    let zero = |reach| rounding_zero(reach, shortest) * scale;
    x <= zero(bound) && x <= zero(crate::numeric::reach(points))
}

/// The paper's quantities for one edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossCurvature {
    /// `κ_AB`, convex positive; `None` where `nM` vanishes.
    pub kappa: Option<f64>,
    /// `κ(M)`, the unsigned curvature of the parabola through `C, M, D`; `None` where the
    /// configuration is degenerate.
    pub kappa_m: Option<f64>,
    /// `nM·nE`; `None` where `nE` is undefined.
    pub cos: Option<f64>,
}

/// The paper's edge cross curvature of edge `AB` whose faces' far sides are `C` and `D`, with
/// face normals `nf1`, `nf2` and vertex normals `na`, `nb`.
pub fn cross_curvature(points: [DVec3; 4], normals: [DVec3; 4]) -> CrossCurvature {
    cross_curvature_within(points, normals, f64::INFINITY)
}

/// [`cross_curvature`] of points within `bound` of the origin (see [`is_rounding`]).
#[inline]
fn cross_curvature_within(
    [a, b, c, d]: [DVec3; 4],
    [nf1, nf2, na, nb]: [DVec3; 4],
    bound: f64,
) -> CrossCurvature {
    let m = 0.5 * (a + b);
    let e = 0.5 * (c + d);
    let dc = d - c;
    let me = m - e;
    let (ab_len, dc_len, me_len) = ((b - a).length(), dc.length(), me.length());
    let l = ab_len.max(dc_len);
    if me_len <= 1e-12 * l || dc_len <= 1e-12 * l {
        return CrossCurvature {
            kappa: Some(0.0),
            kappa_m: None,
            cos: None,
        };
    }
    let inv = 1.0 / dc_len;
    // Across a unit CD, the cross product is as long as ME, not its square, which vanished
    // for edges under 1e−77 (and inv³ overflowed under 1e−103).
    let kappa_m = 8.0 * me.cross(dc * inv).length() * inv * inv;
    let nm_sum = nf1 + nf2 + na + nb;
    let nm_len = nm_sum.length();
    if nm_len.is_nan() || nm_len <= 0.0 {
        // κ(M) is the parabola's alone; only its sign needs nM.
        return CrossCurvature {
            kappa: None,
            kappa_m: Some(kappa_m),
            cos: None,
        };
    }
    // nM·nE with both normalised; analysis extents stay within 1e±60 (see `unit_sized`), so
    // the cube below neither overflows nor underflows.
    let mut cos = nm_sum.dot(me) / (nm_len * me_len);
    // The normals' noise grows as their faces' edges shorten; ME's direction, a difference of
    // two midpoints, rounds by a few ε·reach over |ME| (a quarter of the normals' allowance):
    // taken as an edge, it zeroed the cosine 1 of a nearly flat edge 1e6 from the origin.
    let shortest = ab_len.min(dc_len).min(4.0 * me_len);
    if is_rounding(cos.abs(), 1.0, &[a, b, c, d], bound, shortest) {
        cos = 0.0;
    }
    CrossCurvature {
        kappa: Some(kappa_m * cos),
        kappa_m: Some(kappa_m),
        cos: Some(cos),
    }
}

/// The normal-variation cross curvature between far sides `C`, `D` with normals `nc`, `nd`.
pub fn normal_variation(c: DVec3, d: DVec3, nc: DVec3, nd: DVec3) -> Option<f64> {
    normal_variation_within(c, d, nc, nd, f64::INFINITY)
}

/// [`normal_variation`] of points within `bound` of the origin (see [`is_rounding`]).
#[inline]
fn normal_variation_within(c: DVec3, d: DVec3, nc: DVec3, nd: DVec3, bound: f64) -> Option<f64> {
    let dc = d - c;
    let len2 = dc.length_squared();
    if len2.is_nan() || len2 <= 0.0 {
        return None;
    }
    let num = (nd - nc).dot(dc);
    let len = len2.sqrt();
    Some(if is_rounding(num.abs(), len, &[c, d], bound, len) {
        0.0
    } else {
        num / len2
    })
}

/// Per-edge curvatures of both methods.
#[derive(Clone, Debug, Default)]
pub struct EdgeCurvature {
    /// The paper's `κ_AB`.
    pub paper: Scalars,
    /// The normal-variation `κ'_AB`.
    pub normal: Scalars,
    /// The far sides' sums of the faces of many corners, for [`factors`].
    pub large: LargeFaces,
}

/// Faces of more corners than this keep their far sides' sums; smaller ones are walked, as
/// they were (the sums round differently).
const LARGE: usize = 64;

/// The sums over each face of more than [`LARGE`] corners that its edges' far sides are made
/// of (see the module's doc).
#[derive(Clone, Debug, Default)]
pub struct LargeFaces {
    /// Per face, its index in `faces`; empty where no face is large.
    slot: Vec<u32>,
    faces: Vec<LargeFace>,
}

#[derive(Clone, Debug)]
struct LargeFace {
    /// The corners' mean: the sums are taken about it, so that they stay on the scale of the
    /// face's far sides' offsets from it (taken from a corner, they grew with the face, and the
    /// far sides of a disk's two faces of 10^5 corners, which coincide, came out 1e-14 apart).
    origin: DVec3,
    /// `Σ (p − origin)` over the corners.
    offsets: DVec3,
    /// The sum of the corners' vertex normals, and how many corners have none.
    normals: DVec3,
    without_normal: usize,
    /// The corners' vertices, sorted: how often a vertex occurs in the face.
    sorted: Vec<u32>,
}

impl LargeFaces {
    fn new(
        position: &(impl Fn(VertexId) -> DVec3 + Sync),
        topo: &Topology,
        normals: &VertexNormals,
    ) -> LargeFaces {
        if topo.all_triangles() {
            return LargeFaces::default();
        }
        let large: Vec<u32> = (0..topo.face_count() as u32)
            .into_par_iter()
            .filter(|&f| topo.face_halfedges(FaceId(f)).len() > LARGE)
            .collect();
        if large.is_empty() {
            return LargeFaces::default();
        }
        let faces: Vec<LargeFace> = large
            .par_iter()
            .map(|&f| {
                let corners: Vec<VertexId> = topo
                    .face_halfedges(FaceId(f))
                    .map(|h| topo.origin(h))
                    .collect();
                // Compensated sums, so that a face's far sides do not depend on where its
                // corner list starts (a face and its reverse have the same ones).
                let mut sum = Compensated::default();
                for &v in &corners {
                    sum.add(position(v));
                }
                let origin = sum.total() / corners.len() as f64;
                let (mut offsets, mut normal_sum) =
                    (Compensated::default(), Compensated::default());
                let mut without_normal = 0;
                for &v in &corners {
                    offsets.add(position(v) - origin);
                    match normals.get(v) {
                        Some(n) => normal_sum.add(n),
                        None => without_normal += 1,
                    }
                }
                let mut sorted: Vec<u32> = corners.iter().map(|v| v.0).collect();
                sorted.sort_unstable();
                LargeFace {
                    origin,
                    offsets: offsets.total(),
                    normals: normal_sum.total(),
                    without_normal,
                    sorted,
                }
            })
            .collect();
        let mut slot = vec![u32::MAX; topo.face_count()];
        for (i, &f) in large.iter().enumerate() {
            slot[f as usize] = i as u32;
        }
        LargeFaces { slot, faces }
    }

    fn get(&self, f: FaceId) -> Option<&LargeFace> {
        let &i = self.slot.get(f.idx())?;
        self.faces.get(i as usize)
    }
}

/// A sum of vectors that carries its rounding (Neumaier's), so that it is all but independent of
/// the order of its terms.
#[derive(Default)]
struct Compensated {
    sum: DVec3,
    carry: DVec3,
}

impl Compensated {
    fn add(&mut self, x: DVec3) {
        let t = self.sum + x;
        let larger = self.sum.abs().cmpge(x.abs());
        self.carry += DVec3::select(larger, (self.sum - t) + x, (x - t) + self.sum);
        self.sum = t;
    }

    fn total(&self) -> DVec3 {
        self.sum + self.carry
    }
}

impl LargeFace {
    /// How often `v` is a corner of the face.
    fn occurrences(&self, v: VertexId) -> usize {
        let from = self.sorted.partition_point(|&u| u < v.0);
        self.sorted[from..].partition_point(|&u| u == v.0)
    }

    /// [`far_side`] of the edge from `a` to `b` of this face: its sums less `a`'s and `b`'s.
    fn far_side(
        &self,
        position: &impl Fn(VertexId) -> DVec3,
        normals: &VertexNormals,
        a: VertexId,
        b: VertexId,
    ) -> (DVec3, Option<DVec3>) {
        let (ma, mb) = (self.occurrences(a), self.occurrences(b));
        let count = self.sorted.len() - ma - mb;
        let (fa, fb) = (ma as f64, mb as f64);
        let offsets =
            self.offsets - fa * (position(a) - self.origin) - fb * (position(b) - self.origin);
        let lacking = |v: VertexId, m: usize| if normals.get(v).is_none() { m } else { 0 };
        let without = self.without_normal - lacking(a, ma) - lacking(b, mb);
        let normal = |v: VertexId| normals.get_or_zero(v);
        let k = 1.0 / count.max(1) as f64;
        let n = (without == 0).then(|| (self.normals - fa * normal(a) - fb * normal(b)) * k);
        (self.origin + offsets * k, n)
    }
}

impl EdgeCurvature {
    /// The edge curvature of `method`.
    pub fn of(&self, method: CurvatureMethod) -> &Scalars {
        match method {
            CurvatureMethod::Paper => &self.paper,
            CurvatureMethod::Normal => &self.normal,
        }
    }

    pub fn compute(
        mesh: &Mesh,
        topo: &Topology,
        faces: &FaceGeometry,
        normals: &VertexNormals,
    ) -> EdgeCurvature {
        let n = topo.edge_count();
        let (mut paper, mut normal) = (vec![0.0; n], vec![0.0; n]);
        let position = |v| mesh.position(v);
        let bound = mesh.reach();
        let large = LargeFaces::new(&position, topo, normals);
        (paper.par_iter_mut(), normal.par_iter_mut())
            .into_par_iter()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(e, (out_k, out_n))| {
                let nan = f64::NAN;
                let e = EdgeId(e as u32);
                let Some(edge) = EdgeFrame::new(position, topo, faces, normals, &large, e) else {
                    (*out_k, *out_n) = (nan, nan);
                    return;
                };
                let x = cross_curvature_within(edge.points, edge.normals, bound);
                *out_k = finite_or_nan(x.kappa.unwrap_or(nan));
                let [_, _, c, d] = edge.points;
                *out_n = finite_or_nan(match edge.far_normals {
                    [Some(nc), Some(nd)] => {
                        normal_variation_within(c, d, nc, nd, bound).unwrap_or(nan)
                    }
                    _ => nan,
                });
            });
        EdgeCurvature {
            paper: Scalars::from_stored(paper),
            normal: Scalars::from_stored(normal),
            large,
        }
    }
}

/// `κ(M)` and `nM·nE` at edge `e`, the factors of its `κ_AB`, as [`EdgeCurvature::compute`]
/// computes them: `None` each where undefined (as on every edge that is not manifold).
/// `position` gives the vertex positions the analysis used (see `Analysis::edge_factors`), and
/// `large` is [`EdgeCurvature::large`] of that analysis.
pub fn factors(
    position: impl Fn(VertexId) -> DVec3,
    topo: &Topology,
    faces: &FaceGeometry,
    normals: &VertexNormals,
    large: &LargeFaces,
    e: EdgeId,
) -> (Option<f64>, Option<f64>) {
    let x = EdgeFrame::new(position, topo, faces, normals, large, e)
        .map(|edge| cross_curvature(edge.points, edge.normals));
    let defined = |v: Option<f64>| v.filter(|v| v.is_finite());
    (
        defined(x.and_then(|p| p.kappa_m)),
        defined(x.and_then(|p| p.cos)),
    )
}

/// What the curvatures of a manifold edge `AB` with far sides `C`, `D` are made of.
struct EdgeFrame {
    /// `A`, `B` (in index order), `C`, `D`.
    points: [DVec3; 4],
    /// The two faces' normals and the vertex normals at `A` and `B`.
    normals: [DVec3; 4],
    /// The vertex normals at `C` and `D` (averaged over a polygon's far vertices).
    far_normals: [Option<DVec3>; 2],
}

impl EdgeFrame {
    /// `None` unless the edge has two faces that traverse it in opposite directions.
    #[inline]
    fn new(
        position: impl Fn(VertexId) -> DVec3,
        topo: &Topology,
        faces: &FaceGeometry,
        normals: &VertexNormals,
        large: &LargeFaces,
        e: EdgeId,
    ) -> Option<EdgeFrame> {
        let &[h1, h2] = topo.edge_halfedges(e) else {
            return None;
        };
        let (h1, h2) = (HalfedgeId(h1), HalfedgeId(h2));
        // Both leaving the same vertex: the faces traverse the edge the same way (flipped).
        if topo.origin(h1) == topo.origin(h2) {
            return None;
        }
        // The edge's vertices in index order, as `edge_vertices` gives them (the sum for `nM`
        // depends on the order), from the half-edge at hand.
        let (o, d) = (topo.origin(h1), topo.dest(h1));
        let (va, vb) = if o.0 < d.0 { (o, d) } else { (d, o) };
        let (c, nc) = far_side(&position, topo, normals, large, h1);
        let (d, nd) = far_side(&position, topo, normals, large, h2);
        Some(EdgeFrame {
            points: [position(va), position(vb), c, d],
            normals: [
                faces.normal_or_zero(topo.face(h1)),
                faces.normal_or_zero(topo.face(h2)),
                normals.get_or_zero(va),
                normals.get_or_zero(vb),
            ],
            far_normals: [nc, nd],
        })
    }
}

/// The average of the vertices of `h`'s face other than `h`'s two (for a triangle, its third
/// vertex), and the average of their normals (`None` if one of them has none).
#[inline]
fn far_side(
    position: &impl Fn(VertexId) -> DVec3,
    topo: &Topology,
    normals: &VertexNormals,
    large: &LargeFaces,
    h: HalfedgeId,
) -> (DVec3, Option<DVec3>) {
    if topo.all_triangles() {
        return third_vertex(position, topo, normals, h);
    }
    polygon_far_side(position, topo, normals, large, h)
}

/// A triangle's far side: the vertex opposite `h`, and its normal.
#[inline]
fn third_vertex(
    position: &impl Fn(VertexId) -> DVec3,
    topo: &Topology,
    normals: &VertexNormals,
    h: HalfedgeId,
) -> (DVec3, Option<DVec3>) {
    let c = topo.origin(topo.prev(h));
    (position(c), normals.get(c))
}

/// [`far_side`] on a mesh with polygons. Out of line, so that a triangle mesh's far side stays
/// inlined in the edge stage (with the large faces' sums in it, it was not, and the stage took
/// 0.96 G instructions at 1M faces instead of 0.87 G).
#[inline(never)]
fn polygon_far_side(
    position: &impl Fn(VertexId) -> DVec3,
    topo: &Topology,
    normals: &VertexNormals,
    large: &LargeFaces,
    h: HalfedgeId,
) -> (DVec3, Option<DVec3>) {
    let face = topo.face_halfedges(topo.face(h));
    if face.len() == 3 {
        return third_vertex(position, topo, normals, h);
    }
    let (a, b) = (topo.origin(h), topo.dest(h));
    if let Some(face) = large.get(topo.face(h)) {
        return face.far_side(position, normals, a, b);
    }
    let mut p = DVec3::ZERO;
    let mut n = Some(DVec3::ZERO);
    let mut count = 0usize;
    for v in face.map(|h| topo.origin(h)) {
        if v != a && v != b {
            p += position(v);
            n = n.zip(normals.get(v)).map(|(s, x)| s + x);
            count += 1;
        }
    }
    // Every face has three distinct vertices, so count > 0.
    let k = 1.0 / count.max(1) as f64;
    (p * k, n.map(|n| n * k))
}
