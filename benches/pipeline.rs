//! Load and fully analyse a generated torus OBJ at 100k, 1M and 3M faces (the target:
//! 1M faces in at most 0.5 s; the memory side is `benches/memory.rs`).

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use meshseg::analysis::Settings;
use meshseg::pipeline::Document;

mod common;

fn pipeline(c: &mut Criterion) {
    let mut group = c.benchmark_group("load_and_analyse");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for faces in [100_000, 1_000_000, 3_000_000] {
        let path = common::torus_obj(faces);
        group.throughput(Throughput::Elements(faces as u64));
        group.bench_with_input(BenchmarkId::from_parameter(faces), &path, |b, path| {
            b.iter(|| Document::open(path, Settings::default(), 0.0).expect("loads"))
        });
    }
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
