//! Each stage alone on a 1M-face torus, and a change of threshold (the only work a new τ does).

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use meshseg::analysis::{
    self, EdgeCurvature, FaceGeometry, HkCurvature, NormalMethod, SectionalCurvature, Settings,
    VertexNormals,
};
use meshseg::mesh::Topology;

mod common;

fn stages(c: &mut Criterion) {
    let path = common::torus_obj(1_000_000);
    let mesh = meshseg::io::load(&path).expect("generated file loads").mesh;
    let topo = Topology::build(&mesh);
    let a = analysis::run(&mesh, &topo, Settings::default());
    let mut g = c.benchmark_group("stage_1m_faces");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    g.bench_function("topology", |b| b.iter(|| Topology::build(&mesh)));
    g.bench_function("face_geometry", |b| b.iter(|| FaceGeometry::compute(&mesh)));
    for m in NormalMethod::ALL {
        g.bench_function(format!("vertex_normals_{m}"), |b| {
            b.iter(|| VertexNormals::compute(&mesh, &topo, &a.faces, m))
        });
    }
    g.bench_function("sectional_curvature", |b| {
        b.iter(|| SectionalCurvature::compute(&mesh, &topo, &a.normals))
    });
    g.bench_function("edge_curvature", |b| {
        b.iter(|| EdgeCurvature::compute(&mesh, &topo, &a.faces, &a.normals))
    });
    g.bench_function("hk", |b| {
        b.iter(|| HkCurvature::compute(&mesh, &topo, &a.faces, &a.normals))
    });
    g.bench_function("segment_new_tau", |b| b.iter(|| a.segment(&topo, 0.05)));
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
