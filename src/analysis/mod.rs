//! Everything method.md defines, computed from a mesh and its topology in one pass of stages:
//! face geometry → vertex normals → sectional curvature → edge curvature → face curvature, plus
//! the HK baseline. Classification by a threshold is separate and cheap ([`Analysis::segment`]).

pub mod edge_curvature;
pub mod face;
pub mod face_curvature;
pub mod hk;
pub mod normals;
pub mod patches;
pub mod sectional;
pub mod segmentation;

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use std::time::{Duration, Instant};

pub use edge_curvature::{CurvatureMethod, EdgeCurvature};
pub use face::FaceGeometry;
pub use hk::HkCurvature;
pub use normals::{Fallback, NormalMethod, VertexNormals};
pub use sectional::SectionalCurvature;
pub use segmentation::Class;

use crate::mesh::{FaceId, Mesh, Topology, UnitFrame};

/// Values per element (vertex, edge or face), some of which may be undefined. Undefined is never
/// a number: [`Scalars::get`] gives `None`, and iterators over values skip it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scalars(Vec<f64>);

impl Scalars {
    /// Wraps raw values in which NaN means undefined; infinities become undefined too.
    pub(crate) fn from_raw(mut v: Vec<f64>) -> Scalars {
        v.par_iter_mut().with_min_len(1 << 14).for_each(|x| {
            if !x.is_finite() {
                *x = f64::NAN;
            }
        });
        Scalars(v)
    }

    /// Wraps values that went through [`finite_or_nan`] as the stage stored them, sparing a
    /// pass over them.
    pub(crate) fn from_stored(v: Vec<f64>) -> Scalars {
        debug_assert!(v.iter().all(|x| x.is_finite() || x.is_nan()));
        Scalars(v)
    }

    /// Values in which NaN and infinities mean undefined.
    pub fn new(values: Vec<f64>) -> Scalars {
        Scalars::from_raw(values)
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    #[inline]
    pub fn get(&self, i: usize) -> Option<f64> {
        let x = self.0[i];
        (!x.is_nan()).then_some(x)
    }

    /// Every element, `None` where undefined.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Option<f64>> + '_ {
        self.0.iter().map(|&x| (!x.is_nan()).then_some(x))
    }

    /// The defined values only.
    pub fn defined(&self) -> impl Iterator<Item = f64> + '_ {
        self.0.iter().copied().filter(|x| !x.is_nan())
    }

    /// The count, mean, min and max of the defined values (NaN for the mean of none), summed
    /// over fixed blocks combined in order (the mean is the same bit for bit however the work
    /// is scheduled).
    pub fn summary(&self) -> (usize, f64, f64, f64) {
        let (n, sum, min, max) = self.summed(1.0);
        // Values near f64's largest overflow their sum: summed at 2^-64 of their size (a power
        // of two, exact but for subnormal values, which add nothing there), a billion fit.
        let mean = match sum.is_finite() {
            true => sum / n as f64,
            false => self.summed(TO_SUM_LARGE).1 / n as f64 / TO_SUM_LARGE,
        };
        // The sum's rounding can carry the mean of equal values past them (12 of √2 came out
        // 2 ulp below their min), which a script checking min ≤ mean ≤ max would refuse.
        let mean = if n > 0 { mean.clamp(min, max) } else { mean };
        (n, mean, min, max)
    }

    /// The count, sum (of each value times `scale`), min and max of the defined values.
    fn summed(&self, scale: f64) -> (usize, f64, f64, f64) {
        let blocks: Vec<(usize, f64, f64, f64)> = self
            .0
            .par_chunks(1 << 14)
            .map(|block| {
                let (mut n, mut sum, mut min, mut max) = (0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
                for &x in block.iter().filter(|x| !x.is_nan()) {
                    n += 1;
                    sum += x * scale;
                    min = min.min(x);
                    max = max.max(x);
                }
                (n, sum, min, max)
            })
            .collect();
        blocks
            .into_iter()
            .fold((0, 0.0, f64::INFINITY, f64::NEG_INFINITY), |a, b| {
                (a.0 + b.0, a.1 + b.1, a.2.min(b.2), a.3.max(b.3))
            })
    }

    pub fn undefined_count(&self) -> usize {
        self.0.par_iter().filter(|x| x.is_nan()).count()
    }
}

/// 2^-64, the scale [`Scalars::summary`] sums values at where their sum overflows.
const TO_SUM_LARGE: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// `x` where it is finite, NaN (undefined) otherwise: what a stage stores.
#[inline]
pub(crate) fn finite_or_nan(x: f64) -> f64 {
    if x.is_finite() { x } else { f64::NAN }
}

/// Per face, the mean of the defined values among those `pick` gives for it (undefined if none
/// is): the shape of both face curvature and HK's face values.
pub(crate) fn face_means<I: Iterator<Item = Option<f64>>>(
    face_count: usize,
    pick: impl Fn(FaceId) -> I + Sync,
) -> Scalars {
    Scalars::from_stored(
        (0..face_count)
            .into_par_iter()
            .with_min_len(4096)
            .map(|f| mean_defined(pick(FaceId(f as u32))))
            .collect(),
    )
}

/// The mean of the defined values, NaN (undefined) if none is.
#[inline]
pub(crate) fn mean_defined(values: impl Iterator<Item = Option<f64>>) -> f64 {
    let (sum, n) = values
        .flatten()
        .fold((0.0, 0u32), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        finite_or_nan(sum / f64::from(n))
    }
}

/// The choices that change what is computed (the threshold only changes the classes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Settings {
    pub normals: NormalMethod,
    pub curvature: CurvatureMethod,
}

/// A stage of [`run`], for progress reports and timings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    FaceGeometry,
    VertexNormals,
    SectionalCurvature,
    EdgeCurvature,
    FaceCurvature,
    Hk,
}

impl Stage {
    pub const ALL: [Stage; 6] = [
        Stage::FaceGeometry,
        Stage::VertexNormals,
        Stage::SectionalCurvature,
        Stage::EdgeCurvature,
        Stage::FaceCurvature,
        Stage::Hk,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Stage::FaceGeometry => "face_geometry",
            Stage::VertexNormals => "vertex_normals",
            Stage::SectionalCurvature => "sectional_curvature",
            Stage::EdgeCurvature => "edge_curvature",
            Stage::FaceCurvature => "face_curvature",
            Stage::Hk => "hk",
        }
    }
}

/// Wall time per stage, in the order they ran.
#[derive(Clone, Debug, Default)]
pub struct Timings(pub Vec<(&'static str, Duration)>);

impl Timings {
    /// Times `f` under `name`.
    pub fn time<T>(&mut self, name: &'static str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        self.0.push((name, t.elapsed()));
        out
    }
}

/// The analysis was cancelled through its flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

/// How a caller follows and stops a long analysis: `on_stage` is told each stage as it starts,
/// and the run stops between stages once `cancel` is set.
#[derive(Default)]
pub struct Control<'a> {
    pub cancel: Option<&'a AtomicBool>,
    pub on_stage: Option<&'a (dyn Fn(Stage) + Sync)>,
}

impl Control<'_> {
    fn enter(&self, stage: Stage) -> Result<(), Cancelled> {
        if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(Cancelled);
        }
        if let Some(f) = self.on_stage {
            f(stage);
        }
        Ok(())
    }
}

/// All per-element quantities of method.md for one mesh and one choice of [`Settings`].
#[derive(Clone, Debug, Default)]
pub struct Analysis {
    pub settings: Settings,
    pub faces: FaceGeometry,
    pub normals: VertexNormals,
    pub sectional: SectionalCurvature,
    pub edges: EdgeCurvature,
    /// Mean of the defined edge curvatures (of the chosen method) of each face.
    pub face_curvature: Scalars,
    pub hk: HkCurvature,
    pub timings: Timings,
    /// The frame of the unit-sized copy the values were computed on, if they were.
    unit: Option<UnitFrame>,
}

/// The classes for one threshold, and the patches they form.
#[derive(Clone, Debug, PartialEq)]
pub struct Segmentation {
    pub tau: f64,
    pub classes: Vec<Class>,
    /// Faces per class in [`Class::ALL`] order.
    pub counts: [usize; 5],
    pub patch_of_face: Vec<u32>,
    pub patch_count: usize,
}

/// Runs every stage.
pub fn run(mesh: &Mesh, topo: &Topology, settings: Settings) -> Analysis {
    match run_with(mesh, topo, settings, &Control::default()) {
        Ok(a) => a,
        Err(Cancelled) => unreachable!("no cancel flag was given"),
    }
}

/// The bytes the analysis of `mesh` and its segmentation keep at the least, before any is
/// computed: each face's and each vertex's values of every stage, and the topology's arrays
/// (the edges' values are left out, their count not known yet). A mesh that needs more than
/// the process can have is refused with the figure rather than aborted on part way.
pub fn least_bytes(mesh: &Mesh) -> u64 {
    use std::mem::size_of;
    let (v, f) = (mesh.vertex_count() as u64, mesh.face_count() as u64);
    // Normal, centre and area; face curvature; K and H; the classes of both methods and the
    // patch of each face.
    let per_face = 2 * size_of::<glam::DVec3>() + 8 + 8 + 16 + 2 * size_of::<Class>() + 4;
    // Normal and fall-back; six sectional statistics; K and H.
    let per_vertex = size_of::<glam::DVec3>() + size_of::<Option<Fallback>>() + 48 + 16;
    Topology::least_bytes(mesh) + per_face as u64 * f + per_vertex as u64 * v
}

/// Runs every stage under `control`.
pub fn run_with(
    mesh: &Mesh,
    topo: &Topology,
    settings: Settings,
    control: &Control,
) -> Result<Analysis, Cancelled> {
    let mut t = Timings::default();
    if let Some((unit, frame)) = unit_sized(mesh) {
        let mut a = run_with(&unit, topo, settings, control)?;
        a.rescale(frame);
        return Ok(a);
    }
    control.enter(Stage::FaceGeometry)?;
    let faces = t.time(Stage::FaceGeometry.name(), || FaceGeometry::compute(mesh));
    control.enter(Stage::VertexNormals)?;
    let normals = t.time(Stage::VertexNormals.name(), || {
        VertexNormals::compute(mesh, topo, &faces, settings.normals)
    });
    control.enter(Stage::SectionalCurvature)?;
    let sectional = t.time(Stage::SectionalCurvature.name(), || {
        SectionalCurvature::compute(mesh, topo, &normals)
    });
    control.enter(Stage::EdgeCurvature)?;
    let edges = t.time(Stage::EdgeCurvature.name(), || {
        EdgeCurvature::compute(mesh, topo, &faces, &normals)
    });
    control.enter(Stage::FaceCurvature)?;
    let face_curvature = t.time(Stage::FaceCurvature.name(), || {
        face_curvature::face_curvature(topo, edges.of(settings.curvature))
    });
    control.enter(Stage::Hk)?;
    let hk = t.time(Stage::Hk.name(), || {
        HkCurvature::compute(mesh, topo, &faces, &normals)
    });
    Ok(Analysis {
        settings,
        faces,
        normals,
        sectional,
        edges,
        face_curvature,
        hk,
        timings: t,
        unit: None,
    })
}

/// A copy of `mesh` centred and scaled to unit size, with its frame, when its extent is so small
/// or large that squared lengths would underflow or overflow f64; `None` otherwise.
fn unit_sized(mesh: &Mesh) -> Option<(Mesh, UnitFrame)> {
    let frame = UnitFrame::needed(mesh)?;
    let unit = frame.unit_positions(mesh);
    let faces: Vec<&[u32]> = mesh.faces().collect();
    Mesh::from_polygons(unit, &faces).ok().map(|m| (m, frame))
}

impl Scalars {
    /// Values in 1/length^`power` of the unit-sized copy in `frame`, in the mesh's units (past
    /// f64's range: undefined).
    fn scale_to_world(&mut self, frame: UnitFrame, power: i32) {
        // A value that f64 cannot hold in the world's units, too large or too small (one that
        // is not zero), is undefined: a zero for it would be made up.
        self.0.par_iter_mut().for_each(|x| {
            let world = frame.over_size(*x, power);
            *x = if world == 0.0 && *x != 0.0 {
                f64::NAN
            } else {
                world
            };
        });
        let v = std::mem::take(&mut self.0);
        *self = Scalars::from_raw(v);
    }
}

impl Analysis {
    /// Maps results computed on the unit-sized copy of [`unit_sized`] back to the mesh: lengths
    /// scale by the size, curvatures by its inverse, Gaussian curvature by its inverse squared.
    fn rescale(&mut self, frame: UnitFrame) {
        self.faces.rescale(frame);
        self.hk.keep_unit_values(frame);
        for s in [
            &mut self.sectional.paper.mean,
            &mut self.sectional.paper.min,
            &mut self.sectional.paper.max,
            &mut self.sectional.classic.mean,
            &mut self.sectional.classic.min,
            &mut self.sectional.classic.max,
            &mut self.edges.paper,
            &mut self.edges.normal,
            &mut self.face_curvature,
            &mut self.hk.vertex_mean,
            &mut self.hk.face_mean,
        ] {
            s.scale_to_world(frame, 1);
        }
        // A factor at a time: the size's square underflows below 1e-154, where K may not.
        for s in [&mut self.hk.vertex_gaussian, &mut self.hk.face_gaussian] {
            s.scale_to_world(frame, 2);
        }
        self.unit = Some(frame);
    }

    /// `κ(M)` and `nM·nE` at edge `e` of `mesh` (the mesh analysed), computed as the edge
    /// stage computed `κ_AB`, on the same unit-sized positions where it used them: their
    /// product is `κ_AB` exactly, or to one rounding where the values were rescaled.
    pub fn edge_factors(
        &self,
        mesh: &Mesh,
        topo: &Topology,
        e: crate::mesh::EdgeId,
    ) -> (Option<f64>, Option<f64>) {
        let (faces, normals) = (&self.faces, &self.normals);
        match self.unit {
            None => {
                let position = |v| mesh.position(v);
                edge_curvature::factors(position, topo, faces, normals, &self.edges.large, e)
            }
            Some(frame) => {
                let unit = |v| frame.to_unit(mesh.position(v));
                let large = &self.edges.large;
                let (kappa_m, cos) = edge_curvature::factors(unit, topo, faces, normals, large, e);
                let kappa_m = kappa_m
                    .map(|k| frame.over_size(k, 1))
                    .filter(|k| k.is_finite());
                (kappa_m, cos)
            }
        }
    }

    /// The edge curvature the settings chose.
    pub fn edge_curvature(&self) -> &Scalars {
        self.edges.of(self.settings.curvature)
    }

    /// Each patch of `seg` (a segmentation of this analysis): class, size, centroid, curvature.
    pub fn patch_summaries(&self, seg: &Segmentation) -> Vec<patches::PatchSummary> {
        patches::summaries(
            &seg.patch_of_face,
            seg.patch_count,
            &seg.classes,
            &self.faces,
            &self.face_curvature,
        )
    }

    /// Classes and patches for threshold `tau` (negative values count as 0).
    pub fn segment(&self, topo: &Topology, tau: f64) -> Segmentation {
        let tau = tau.max(0.0);
        let classes = segmentation::classify(topo, self.edge_curvature(), tau);
        let counts = segmentation::class_counts(&classes);
        let (patch_of_face, patch_count) = patches::patches(topo, &classes);
        Segmentation {
            tau,
            classes,
            counts,
            patch_of_face,
            patch_count,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Scalars;

    #[test]
    fn the_mean_of_values_near_the_largest_f64_is_theirs() {
        // Their sum overflows: the mean was infinite, and null in the JSON.
        let s = Scalars::from_stored(vec![1.5e308, f64::NAN, 1.2e308, -0.3e308, 1.5e308]);
        let (n, mean, min, max) = s.summary();
        assert_eq!((n, min, max), (4, -0.3e308, 1.5e308));
        assert!((mean - 0.975e308).abs() <= 1e-15 * 0.975e308, "{mean}");
        // The usual sum, unscaled.
        let (n, mean, ..) = Scalars::from_stored(vec![0.1, 0.2, 0.3]).summary();
        assert_eq!((n, mean), (3, (0.1 + 0.2 + 0.3) / 3.0));
        assert!(Scalars::from_stored(vec![f64::NAN]).summary().1.is_nan());
    }

    #[test]
    fn the_mean_of_equal_values_is_theirs() {
        let r2 = 2f64.sqrt();
        let (n, mean, min, max) = Scalars::from_stored(vec![r2; 12]).summary();
        assert_eq!((n, mean, min, max), (12, r2, r2, r2));
        // Within the values, however their sum rounds.
        for k in 1..200 {
            let v: Vec<f64> = (0..k).map(|i| 0.1 + 1e-17 * f64::from(i % 3)).collect();
            let (_, mean, min, max) = Scalars::from_stored(v).summary();
            assert!((min..=max).contains(&mean), "{k}: {min} {mean} {max}");
        }
    }
}
