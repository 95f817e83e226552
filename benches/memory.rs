//! Peak heap of loading and fully analysing a generated torus OBJ at 100k, 1M and 3M faces (the
//! issue's target: 400 MiB for 1M faces), counted by a wrapper around the system allocator. A
//! separate binary from the timing benchmarks, so the counting costs them nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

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

fn main() {
    for faces in [100_000, 1_000_000, 3_000_000] {
        let path = common::torus_obj(faces);
        let base = IN_USE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let doc = match Document::open(&path, Settings::default(), 0.0) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let peak = PEAK.load(Ordering::Relaxed) - base;
        println!(
            "{faces} faces: peak heap {:.0} MiB ({:.0} bytes per face), wall {:.0} ms",
            peak as f64 / (1 << 20) as f64,
            peak as f64 / faces as f64,
            doc.wall.as_secs_f64() * 1e3
        );
    }
}
