//! Loading a generated torus: meshseg's OBJ parser against tobj's, at 100k and 1M faces, and
//! the same torus as a binary STL (decoded and welded) at 1M faces.

use std::io::Write;
use std::path::PathBuf;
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
    let mut g = c.benchmark_group("load_stl");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let faces = 1_000_000;
    let path = torus_stl(faces);
    g.bench_with_input(BenchmarkId::new("meshseg", faces), &path, |b, p| {
        b.iter(|| meshseg::io::load(p).expect("loads"))
    });
    g.finish();
}

/// The same torus as a binary STL (a facet per triangle, corners as f32), made once and kept.
fn torus_stl(faces: usize) -> PathBuf {
    let path = std::env::temp_dir().join(format!("meshseg-bench-torus-{faces}.stl"));
    if !path.exists() {
        let mesh = meshseg::shapes::generate(
            meshseg::shapes::Shape::Torus,
            &meshseg::shapes::GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let mut bytes = vec![0u8; 80];
        bytes.extend_from_slice(&(mesh.face_count() as u32).to_le_bytes());
        for face in mesh.faces() {
            bytes.extend_from_slice(&[0u8; 12]);
            for &v in face {
                let p = mesh.positions()[v as usize];
                for x in [p.x, p.y, p.z] {
                    bytes.extend_from_slice(&(x as f32).to_le_bytes());
                }
            }
            bytes.extend_from_slice(&[0u8; 2]);
        }
        let tmp = path.with_extension("partial");
        std::fs::File::create(&tmp)
            .and_then(|mut f| f.write_all(&bytes))
            .expect("temp folder is writable");
        std::fs::rename(&tmp, &path).expect("rename");
    }
    path
}

criterion_group!(benches, load);
criterion_main!(benches);
