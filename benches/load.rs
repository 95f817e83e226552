//! Loading a generated torus OBJ: meshseg's parser against tobj's, at 100k and 1M faces.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

mod common;

fn load(c: &mut Criterion) {
    let mut g = c.benchmark_group("load_obj");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for faces in [100_000, 1_000_000] {
        let path = common::torus_obj(faces);
        g.bench_with_input(BenchmarkId::new("meshseg", faces), &path, |b, p| {
            b.iter(|| meshseg::io::load(p).expect("loads"))
        });
        let opts = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ignore_points: true,
            ignore_lines: true,
        };
        g.bench_with_input(BenchmarkId::new("tobj", faces), &path, |b, p| {
            b.iter(|| tobj::load_obj(p, &opts).expect("loads"))
        });
    }
    g.finish();
}

criterion_group!(benches, load);
criterion_main!(benches);
