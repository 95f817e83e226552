//! Every stage of `meshseg analyze` once on a generated 1M-face torus, each in a function of its
//! own on one thread, for callgrind to count the instructions of (the README gives the
//! command). Counts repeat exactly from run to run, where this shared machine's timings vary by
//! up to 30%: they tell whether a change made a stage cheaper, and how the analysis' work
//! compares with the loading's.
//!
//! Run natively it prints each stage's wall time on one thread.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use meshseg::analysis::{
    self, Analysis, EdgeCurvature, FaceGeometry, HkCurvature, NormalMethod, SectionalCurvature,
    Settings, VertexNormals, face_curvature,
};
use meshseg::io::Loaded;
use meshseg::mesh::{Topology, report::MeshReport};

mod common;

// Not inlined, so that each stage is one function callgrind can count inclusively.
#[inline(never)]
fn stage_load(path: &Path) -> Loaded {
    meshseg::io::load(path).expect("generated file loads")
}

#[inline(never)]
fn stage_topology(l: &Loaded) -> Topology {
    Topology::build(&l.mesh)
}

#[inline(never)]
fn stage_report(l: &Loaded, t: &Topology) -> MeshReport {
    MeshReport::new(&l.mesh, t, l.welded_vertices, 0)
}

#[inline(never)]
fn stage_face_geometry(l: &Loaded) -> FaceGeometry {
    FaceGeometry::compute(&l.mesh)
}

#[inline(never)]
fn stage_vertex_normals(l: &Loaded, t: &Topology, f: &FaceGeometry) -> VertexNormals {
    VertexNormals::compute(&l.mesh, t, f, NormalMethod::Mvc)
}

#[inline(never)]
fn stage_sectional_curvature(l: &Loaded, t: &Topology, n: &VertexNormals) -> SectionalCurvature {
    SectionalCurvature::compute(&l.mesh, t, n)
}

#[inline(never)]
fn stage_edge_curvature(
    l: &Loaded,
    t: &Topology,
    f: &FaceGeometry,
    n: &VertexNormals,
) -> EdgeCurvature {
    EdgeCurvature::compute(&l.mesh, t, f, n)
}

#[inline(never)]
fn stage_face_curvature(t: &Topology, e: &EdgeCurvature) -> analysis::Scalars {
    face_curvature::face_curvature(t, &e.paper)
}

#[inline(never)]
fn stage_hk(l: &Loaded, t: &Topology, f: &FaceGeometry, n: &VertexNormals) -> HkCurvature {
    HkCurvature::compute(&l.mesh, t, f, n)
}

#[inline(never)]
fn stage_segmentation(
    a: &Analysis,
    t: &Topology,
) -> (analysis::Segmentation, Vec<analysis::Class>) {
    (a.segment(t, 0.0), a.hk.classify(0.0, 0.0))
}

/// Times `f`, printing `name` and the wall time.
fn timed<T>(name: &str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = black_box(f());
    println!("{name:<20} {:7.1} ms", t.elapsed().as_secs_f64() * 1e3);
    out
}

fn main() {
    let path = common::torus_obj(1_000_000);
    // The stages' parallel work runs inside `install` on the pool's one thread, so it is on the
    // call stack of the stage's function there.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool starts");
    pool.install(|| {
        let l = timed("load", || stage_load(&path));
        let t = timed("topology", || stage_topology(&l));
        timed("report", || stage_report(&l, &t));
        let faces = timed("face_geometry", || stage_face_geometry(&l));
        let normals = timed("vertex_normals", || stage_vertex_normals(&l, &t, &faces));
        timed("sectional_curvature", || {
            stage_sectional_curvature(&l, &t, &normals)
        });
        let edges = timed("edge_curvature", || {
            stage_edge_curvature(&l, &t, &faces, &normals)
        });
        timed("face_curvature", || stage_face_curvature(&t, &edges));
        timed("hk", || stage_hk(&l, &t, &faces, &normals));
        let a = analysis::run(&l.mesh, &t, Settings::default());
        timed("segmentation", || stage_segmentation(&a, &t));
    });
}
