//! The viewer with a 1M-face mesh, driven by egui_kittest on the machine's adapter: time from
//! start to the first frame with the mesh, one frame while orbiting, and a new threshold
//! (reclassify and re-upload the per-face colours) with and without the frame after it.

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use eframe::egui;
use egui_kittest::Harness;
use meshseg::app::MeshsegApp;

mod common;

/// The app on the device the window would have.
fn harness(path: std::path::PathBuf) -> Harness<'static, MeshsegApp> {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    meshseg::app::ask_for_the_adapters_limits(&mut setup);
    Harness::builder()
        .with_size(egui::vec2(1600.0, 1000.0))
        .with_accessibility_check(false)
        .wgpu_setup(setup)
        .build_eframe(move |cc| MeshsegApp::new(cc, vec![path]))
}

fn until_loaded(h: &mut Harness<'static, MeshsegApp>) {
    while h.state().doc.is_none() || h.state().job.is_some() {
        h.step();
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn viewer(c: &mut Criterion) {
    let path = common::torus_obj(1_000_000);
    let mut g = c.benchmark_group("viewer_1m_faces");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("start_to_first_frame", |b| {
        b.iter_custom(|n| {
            let mut total = Duration::ZERO;
            for _ in 0..n {
                let t = Instant::now();
                let mut h = harness(path.clone());
                until_loaded(&mut h);
                h.step();
                h.render().expect("renders");
                total += t.elapsed();
            }
            total
        })
    });
    let mut h = harness(path.clone());
    until_loaded(&mut h);
    h.render().expect("renders");
    let centre = h
        .state()
        .viewport
        .as_ref()
        .map_or(egui::pos2(800.0, 500.0), |v| v.rect.center());
    // Press once, then each iteration moves the pointer: one frame of orbiting.
    h.hover_at(centre);
    h.drag_at(centre);
    h.step();
    let mut x = 0.0;
    g.bench_function("orbit_frame", |b| {
        b.iter(|| {
            x = if x > 200.0 { 0.0 } else { x + 20.0 };
            h.hover_at(centre + egui::vec2(x, 0.0));
            h.step();
            h.render().expect("renders")
        })
    });
    h.drop_at(centre + egui::vec2(x, 0.0));
    h.step();
    let mut tau = 0.0;
    // Only the change itself is timed; the patches it leaves to another thread are waited for
    // between iterations, so one change does not compete with the last one's.
    g.bench_function("new_tau", |b| {
        b.iter_custom(|n| {
            let mut total = Duration::ZERO;
            for _ in 0..n {
                tau = if tau > 0.1 { 0.0 } else { tau + 0.01 };
                let t = Instant::now();
                h.state_mut().set_tau(tau);
                total += t.elapsed();
                while h.state().patches_pending() {
                    h.step();
                }
            }
            total
        })
    });
    g.bench_function("new_tau_and_frame", |b| {
        b.iter(|| {
            tau = if tau > 0.1 { 0.0 } else { tau + 0.01 };
            h.state_mut().set_tau(tau);
            h.step();
            h.render().expect("renders")
        })
    });
    g.finish();
}

criterion_group!(benches, viewer);
criterion_main!(benches);
