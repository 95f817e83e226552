//! Peak heap of loading and fully analysing a generated torus OBJ at 100k, 1M and 3M faces (the
//! issue's target: 400 MiB for 1M faces), counted by a wrapper around the system allocator. A
//! separate binary from the timing benchmarks, so the counting costs them nothing.

use std::sync::atomic::Ordering;

use meshseg::analysis::Settings;
use meshseg::pipeline::Document;

mod common;

#[path = "../tests/common/counting.rs"]
mod counting;

use counting::{IN_USE, PEAK};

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
