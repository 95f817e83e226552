//! One MVC-Phong frame of a generated torus on whatever adapter the machine has (here: Mesa's
//! lavapipe, a CPU rasteriser), across face counts and picture sizes. The target for a
//! real GPU: 60 frames per second for 3M faces at 1920x1080.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use meshseg::analysis::{self, Settings};
use meshseg::mesh::Topology;
use meshseg::render::{ColourMode, DrawSettings, Gpu, Offscreen, Renderer, Scene, Shot};
use meshseg::shapes::{self, GenerateOptions, Shape};

fn frames(c: &mut Criterion) {
    let gpu = Gpu::headless().unwrap_or_else(|e| panic!("{e}"));
    println!("adapter: {} ({:?})", gpu.info.name, gpu.info.backend);
    let renderer = Renderer::new(
        &gpu.device,
        Offscreen::FORMAT,
        gpu.msaa_samples(Offscreen::FORMAT),
    );
    let settings = DrawSettings::default();
    let mut g = c.benchmark_group("frame_mvc_phong");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    for faces in [100_000, 1_000_000, 3_000_000] {
        let mesh = shapes::generate(
            Shape::Torus,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let topo = Topology::build(&mesh);
        let a = analysis::run(&mesh, &topo, Settings::default());
        let seg = a.segment(&topo, 0.0);
        let scene = Scene::new(gpu.dq(), &renderer, &mesh, &topo, &a).expect("fits the device");
        scene.set_face_values(
            &gpu.queue,
            &scene.face_values(
                ColourMode::Class,
                &seg.classes,
                &a.hk.classify(0.0, 0.0),
                &a,
                (&topo, &seg.patch_of_face),
            ),
        );
        println!(
            "{faces} faces: {:.1} bytes of GPU memory per face",
            scene.gpu_bytes() as f64 / faces as f64
        );
        let sizes: &[(u32, u32)] = if faces == 1_000_000 {
            &[(640, 480), (1280, 960), (1920, 1080)]
        } else {
            &[(1280, 960)]
        };
        for &(w, h) in sizes {
            let target = Offscreen::new(gpu.dq(), w, h, renderer.sample_count())
                .unwrap_or_else(|e| panic!("{e}"));
            let camera = scene.fitted_camera(target.aspect());
            let shot = Shot {
                renderer: &renderer,
                scene: &scene,
                camera: &camera,
                settings: &settings,
            };
            g.bench_with_input(
                BenchmarkId::new(format!("{w}x{h}"), faces),
                &faces,
                |b, _| b.iter(|| target.draw(gpu.dq(), &shot).expect("draws")),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
