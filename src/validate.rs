//! The accuracy table: how often each method classifies the faces of analytic surfaces as the
//! smooth surface's curvature says, and how far each normal method is from the exact normal.
//!
//! A face is scored where the surface is clearly curved (`|K|` at its centre at least 5% of the
//! largest `|K|` on that mesh). Its expected class follows the exact Gaussian and mean curvature:
//! `K > 0, H > 0` convex, `K > 0, H < 0` concave, `K < 0` saddle (either saddle class counts).
//!
//! Beside it, how much the classes depend on the precision of the coordinates: the share of faces
//! whose class changes when the same mesh's coordinates are rounded to f32, as PLY, STL and glTF
//! files store them; and how close the curvature values themselves come to the exact ones at
//! the vertices: HK's K and H, and the mean of the sectional curvatures (which estimates H).

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::{self, Class, CurvatureMethod, NormalMethod, Settings};
use crate::mesh::{FaceId, Mesh, Topology, VertexId};
use crate::shapes::{self, GenerateOptions, Shape};

/// The surfaces of the table.
pub const SURFACES: [Shape; 4] = [Shape::Sphere, Shape::Ellipsoid, Shape::Torus, Shape::Saddle];
/// The three resolutions, in faces.
pub const RESOLUTIONS: [usize; 3] = [2_000, 20_000, 200_000];
/// How far jittered vertices move, in grid cells (below 0.25 no triangle folds over).
pub const JITTER: f64 = 0.2;

/// One line of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub surface: &'static str,
    pub jittered: bool,
    pub faces: usize,
    /// Faces scored (clearly curved).
    pub scored: usize,
    /// Share of scored faces classified correctly, in percent, by the paper's method, the
    /// normal-variation variant and the HK baseline (all on MVC normals).
    pub paper_pct: f64,
    pub normal_variation_pct: f64,
    pub hk_pct: f64,
    /// Mean angle to the exact normal in degrees: MVC, uniform, area, angle.
    pub normal_error_deg: [f64; 4],
    /// Share of all faces, in percent, whose class changes when the coordinates are rounded to
    /// f32: the paper's method and the normal-variation variant.
    pub paper_f32_changed_pct: f64,
    pub normal_variation_f32_changed_pct: f64,
    /// The median and the mean error at the vertices where the value is defined, in percent of
    /// the largest exact |value| on the mesh (a relative error would divide by the zeros of K
    /// and H): HK's K, HK's H, and the paper's and the classic mean sectional curvature against
    /// H. The median is a typical vertex; the mean also feels the worst ones.
    pub curvature_error_pct: [[f64; 2]; 4],
}

impl Row {
    /// "regular" or "jittered".
    pub fn grid(&self) -> &'static str {
        if self.jittered { "jittered" } else { "regular" }
    }
}

/// The class family the exact curvature calls for.
fn expected(gaussian: f64, mean: f64) -> Class {
    if gaussian < 0.0 {
        Class::SaddleConvex
    } else if mean >= 0.0 {
        Class::Convex
    } else {
        Class::Concave
    }
}

fn same_family(expected: Class, got: Class) -> bool {
    expected == got || (expected.is_saddle() && got.is_saddle())
}

/// Scores one generated mesh.
pub fn score(shape: Shape, mesh: &Mesh, jittered: bool) -> Row {
    let topo = Topology::build(mesh);
    let settings = Settings {
        normals: NormalMethod::Mvc,
        curvature: CurvatureMethod::Paper,
    };
    let a = analysis::run(mesh, &topo, settings);
    let truth: Vec<(f64, f64)> = (0..mesh.face_count())
        .into_par_iter()
        .map(|f| {
            let e = shapes::exact_at(shape, a.faces.centre(FaceId(f as u32)));
            (e.gaussian, e.mean)
        })
        .collect();
    let k_max = truth.iter().map(|t| t.0.abs()).fold(0.0, f64::max);
    let scored: Vec<usize> = (0..truth.len())
        .filter(|&f| truth[f].0.abs() >= 0.05 * k_max)
        .collect();
    let pct = |classes: &[Class]| {
        let ok = scored
            .iter()
            .filter(|&&f| same_family(expected(truth[f].0, truth[f].1), classes[f]))
            .count();
        100.0 * ok as f64 / scored.len().max(1) as f64
    };
    let paper = analysis::segmentation::classify(&topo, &a.edges.paper, 0.0);
    let variant = analysis::segmentation::classify(&topo, &a.edges.normal, 0.0);
    // Rounding moves no index, so the connectivity is the same; a mesh beyond f32's range has
    // no f32 version, and no figure (NaN, null in JSON).
    let rounded: Vec<DVec3> = mesh
        .positions()
        .par_iter()
        .map(|p| p.as_vec3().as_dvec3())
        .collect();
    let faces: Vec<&[u32]> = mesh.faces().collect();
    let changed = |before: &[Class], curvature: &analysis::Scalars| {
        let after = analysis::segmentation::classify(&topo, curvature, 0.0);
        let n = before.iter().zip(&after).filter(|(x, y)| x != y).count();
        100.0 * n as f64 / before.len().max(1) as f64
    };
    let (paper_f32_changed_pct, normal_variation_f32_changed_pct) =
        match Mesh::from_polygons(rounded, &faces) {
            Ok(m) => {
                // Only what the classes depend on: face geometry, normals, edge curvature.
                let faces = analysis::FaceGeometry::compute(&m);
                let normals = analysis::VertexNormals::compute(&m, &topo, &faces, settings.normals);
                let edges = analysis::EdgeCurvature::compute(&m, &topo, &faces, &normals);
                (
                    changed(&paper, &edges.paper),
                    changed(&variant, &edges.normal),
                )
            }
            Err(_) => (f64::NAN, f64::NAN),
        };
    let hk = a.hk.classify(0.0, 0.0);
    let normal_error_deg = NormalMethod::ALL.map(|m| {
        let computed;
        let normals = if m == a.normals.method() {
            &a.normals
        } else {
            computed = analysis::VertexNormals::compute(mesh, &topo, &a.faces, m);
            &computed
        };
        // The mean over the vertices that have a normal: one without is no error of 0°. Summed
        // in a fixed order, so the JSON is the same bit for bit at any thread count.
        let sum = crate::numeric::ordered_sum(mesh.vertex_count(), |v| {
            let v = VertexId(v as u32);
            let exact = shapes::exact_at(shape, mesh.position(v)).normal;
            normals
                .get(v)
                .map_or(0.0, |n| n.angle_between(exact).to_degrees())
        });
        let count = (0..mesh.vertex_count())
            .filter(|&v| normals.get(VertexId(v as u32)).is_some())
            .count();
        sum / count as f64
    });
    let exact: Vec<(f64, f64)> = (0..mesh.vertex_count())
        .into_par_iter()
        .map(|v| {
            let e = shapes::exact_at(shape, mesh.position(VertexId(v as u32)));
            (e.gaussian, e.mean)
        })
        .collect();
    let error = |estimate: &analysis::Scalars, truth: fn(&(f64, f64)) -> f64| {
        let scale = exact.iter().map(|e| truth(e).abs()).fold(0.0, f64::max);
        let mut d: Vec<f64> = (0..exact.len())
            .into_par_iter()
            .filter_map(|v| estimate.get(v).map(|x| (x - truth(&exact[v])).abs()))
            .collect();
        if d.is_empty() {
            return [f64::NAN; 2];
        }
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let middle = d.len() / 2;
        let median = *d.select_nth_unstable_by(middle, f64::total_cmp).1;
        [100.0 * median / scale, 100.0 * mean / scale]
    };
    let (gaussian, mean) = (|e: &(f64, f64)| e.0, |e: &(f64, f64)| e.1);
    let curvature_error_pct = [
        error(&a.hk.vertex_gaussian, gaussian),
        error(&a.hk.vertex_mean, mean),
        error(&a.sectional.paper.mean, mean),
        error(&a.sectional.classic.mean, mean),
    ];
    Row {
        surface: shape.name(),
        jittered,
        faces: mesh.face_count(),
        scored: scored.len(),
        paper_pct: pct(&paper),
        normal_variation_pct: pct(&variant),
        hk_pct: pct(&hk),
        normal_error_deg,
        paper_f32_changed_pct,
        normal_variation_f32_changed_pct,
        curvature_error_pct,
    }
}

/// The whole table: every surface, regular and jittered, at every resolution.
pub fn table(resolutions: &[usize]) -> Vec<Row> {
    let mut rows = Vec::new();
    for shape in SURFACES {
        for jittered in [false, true] {
            for &faces in resolutions {
                let opts = GenerateOptions {
                    faces,
                    jitter: if jittered { JITTER } else { 0.0 },
                    noise: 0.0,
                    seed: 1,
                };
                rows.push(score(shape, &shapes::generate(shape, &opts), jittered));
            }
        }
    }
    rows
}

/// The table as Markdown, as it stands in the README.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| surface | grid | faces | scored | paper | normal-variation | HK | \
         MVC ° | uniform ° | area ° | angle ° |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let e = r.normal_error_deg;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.1}% | {:.1}% | {:.1}% | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.surface,
            r.grid(),
            r.faces,
            r.scored,
            r.paper_pct,
            r.normal_variation_pct,
            r.hk_pct,
            e[0],
            e[1],
            e[2],
            e[3]
        ));
    }
    s
}

/// The curvature table as Markdown: per surface, grid and resolution, the median and the mean
/// error of each estimate at the vertices ("median / mean"), in percent of the largest exact
/// value.
pub fn curvature_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| surface | grid | faces | HK K | HK H | sectional mean (paper) | sectional mean \
         (classic) |\n|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let cell = |[median, mean]: [f64; 2]| format!("{median:.2}% / {mean:.2}%");
        let [k, h, paper, classic] = r.curvature_error_pct.map(cell);
        s.push_str(&format!(
            "| {} | {} | {} | {k} | {h} | {paper} | {classic} |\n",
            r.surface,
            r.grid(),
            r.faces,
        ));
    }
    s
}

/// The precision table as Markdown: per surface, grid and resolution, the faces whose class
/// changes with f32 coordinates.
pub fn precision_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| surface | grid | faces | paper | normal-variation |\n|---|---|---:|---:|---:|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.2}% | {:.2}% |\n",
            r.surface,
            r.grid(),
            r.faces,
            r.paper_f32_changed_pct,
            r.normal_variation_f32_changed_pct
        ));
    }
    s
}
