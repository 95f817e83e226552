//! Load and fully analyse a generated torus OBJ at 100k, 1M and 3M faces (the target:
//! 1M faces in at most 0.5 s and 400 MiB), with the peak heap of one run printed beside it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use meshseg::analysis::Settings;
use meshseg::pipeline::Document;

mod common;

/// The system allocator, counting the bytes in use and their peak.
struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = IN_USE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        IN_USE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn pipeline(c: &mut Criterion) {
    let mut group = c.benchmark_group("load_and_analyse");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for faces in [100_000, 1_000_000, 3_000_000] {
        let path = common::torus_obj(faces);
        let base = IN_USE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let doc = Document::open(&path, Settings::default(), 0.0).expect("generated file loads");
        let peak = PEAK.load(Ordering::Relaxed) - base;
        println!(
            "{faces} faces: peak heap {:.0} MiB ({:.0} bytes per face); stages: {}",
            peak as f64 / (1 << 20) as f64,
            peak as f64 / faces as f64,
            doc.timings
                .0
                .iter()
                .map(|(n, d)| format!("{n} {:.1} ms", d.as_secs_f64() * 1e3))
                .collect::<Vec<_>>()
                .join(", ")
        );
        drop(doc);
        group.throughput(Throughput::Elements(faces as u64));
        group.bench_with_input(BenchmarkId::from_parameter(faces), &path, |b, path| {
            b.iter(|| Document::open(path, Settings::default(), 0.0).expect("loads"))
        });
    }
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
