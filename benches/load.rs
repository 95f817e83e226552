//! Loading a generated torus: meshseg's OBJ parser against tobj's, at 100k and 1M faces, and
//! the same torus as binary and ASCII STL (decoded and welded), binary and ASCII PLY, OFF, GLB
//! and Draco-compressed GLB at 1M faces; a GLB of 20 000 and 80 000 small primitives.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use meshseg::mesh::Mesh;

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
    let mut g = c.benchmark_group("load_formats");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let faces = 1_000_000;
    let off = |m: &Mesh| {
        let mut bytes = Vec::new();
        meshseg::io::write_off(m, &mut bytes).expect("in memory");
        bytes
    };
    for (ext, write) in [
        ("stl", stl as fn(&Mesh) -> Vec<u8>),
        ("ascii.stl", ascii_stl),
        ("ply", ply),
        ("ascii.ply", ascii_ply),
        ("off", off),
        ("glb", glb),
        ("draco.glb", draco_glb),
    ] {
        let path = torus_file(faces, ext, write);
        g.bench_with_input(BenchmarkId::new(ext, faces), &path, |b, p| {
            b.iter(|| meshseg::io::load(p).expect("loads"))
        });
    }
    g.finish();
    // A scene of many small parts, as CAD exports are: each primitive's reads used to wake the
    // thread pool, 7 s for 80 000 of them.
    let mut g = c.benchmark_group("load_gltf_parts");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for parts in [20_000, 80_000] {
        let bytes = tetrahedra_glb(parts);
        g.bench_with_input(BenchmarkId::new("primitives", parts), &bytes, |b, bytes| {
            b.iter(|| {
                meshseg::io::load_bytes(bytes, meshseg::io::Format::Glb, "parts.glb".as_ref())
                    .expect("loads")
            })
        });
    }
    g.finish();
}

/// GLB: one mesh of `parts` primitives, each the same tetrahedron (4 vertices, 4 triangles).
fn tetrahedra_glb(parts: usize) -> Vec<u8> {
    let positions = [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut bin: Vec<u8> = positions.iter().flat_map(|x| x.to_le_bytes()).collect();
    let indices = [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let primitive = r#"{"attributes":{"POSITION":0},"indices":1}"#;
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{}]}}],
        "buffers":[{{"byteLength":72}}],"bufferViews":[{{"buffer":0,"byteLength":48}},
        {{"buffer":0,"byteOffset":48,"byteLength":24}}],"accessors":[{{"bufferView":0,
        "componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}},
        {{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}}]}}"#,
        vec![primitive; parts].join(",")
    );
    container(json, bin)
}

/// The torus of `faces` faces written by `write` into a file with extension `ext` in the
/// temporary folder, made once per build of the benchmarks and kept.
fn torus_file(faces: usize, ext: &str, write: fn(&Mesh) -> Vec<u8>) -> PathBuf {
    let path = std::env::temp_dir().join(format!("meshseg-bench-torus-{faces}.{ext}"));
    if !common::is_current(&path) {
        let mesh = meshseg::shapes::generate(
            meshseg::shapes::Shape::Torus,
            &meshseg::shapes::GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let tmp = common::partial(&path);
        std::fs::File::create(&tmp)
            .and_then(|mut f| f.write_all(&write(&mesh)))
            .expect("temp folder is writable");
        std::fs::rename(&tmp, &path).expect("rename");
    }
    path
}

/// Binary STL: a facet per triangle, corners as f32.
fn stl(mesh: &Mesh) -> Vec<u8> {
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
    bytes
}

/// ASCII STL as exporters write it: a facet per triangle, coordinates as C's `%.7g`.
fn ascii_stl(mesh: &Mesh) -> Vec<u8> {
    let g = |x: f64| meshseg::numeric::significant(x, 7);
    let mut s = String::from("solid torus\n");
    for face in mesh.faces() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &v in face {
            let p = mesh.positions()[v as usize];
            s.push_str(&format!("      vertex {} {} {}\n", g(p.x), g(p.y), g(p.z)));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid torus\n");
    s.into_bytes()
}

/// GLB: one indexed primitive, f32 positions and u32 indices in the binary chunk.
fn glb(mesh: &Mesh) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in mesh.positions() {
        for x in [p.x, p.y, p.z] {
            bin.extend_from_slice(&(x as f32).to_le_bytes());
        }
    }
    let positions = bin.len();
    for face in mesh.faces() {
        for &v in face {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},
        "indices":1}}]}}],"buffers":[{{"byteLength":{}}}],"bufferViews":[{{"buffer":0,
        "byteLength":{positions}}},{{"buffer":0,"byteOffset":{positions},"byteLength":{}}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3",
        "min":[-2,-2,-1],"max":[2,2,1]}},{{"bufferView":1,"componentType":5125,"count":{},
        "type":"SCALAR"}}]}}"#,
        bin.len(),
        bin.len() - positions,
        mesh.vertex_count(),
        bin.len() / 4 - 3 * mesh.vertex_count()
    );
    container(json, bin)
}

/// GLB: one primitive compressed by Draco as glTF-Transform writes it by default (EdgeBreaker
/// at speed 5, positions quantized to 14 bits), by draco-core's encoder.
fn draco_glb(mesh: &Mesh) -> Vec<u8> {
    use draco_core::{
        DataType, EncoderBuffer, EncoderOptions, FaceIndex, GeometryAttributeType, MeshEncoder,
        PointAttribute, PointIndex,
    };
    let mut position = PointAttribute::new();
    let n = mesh.vertex_count();
    position.init(
        GeometryAttributeType::Position,
        3,
        DataType::Float32,
        false,
        n,
    );
    let bytes: Vec<u8> = mesh
        .positions()
        .iter()
        .flat_map(|p| p.to_array().map(|x| x as f32))
        .flat_map(f32::to_le_bytes)
        .collect();
    position.buffer_mut().write(0, &bytes);
    let mut draco = draco_core::Mesh::new();
    draco.add_attribute(position);
    draco.set_num_faces(mesh.face_count());
    for (f, face) in mesh.faces().enumerate() {
        let corner = |k: usize| PointIndex(face[k]);
        draco.set_face(FaceIndex(f as u32), [corner(0), corner(1), corner(2)]);
    }
    let mut options = EncoderOptions::new();
    options.set_compression_level(5);
    options.set_attribute_quantization(0, 14);
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(draco);
    let mut out = EncoderBuffer::new();
    encoder.encode(&options, &mut out).expect("encodes");
    let bin = out.data().to_vec();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},
        "indices":1,"extensions":{{"KHR_draco_mesh_compression":{{"bufferView":0,
        "attributes":{{"POSITION":0}}}}}}}}]}}],"buffers":[{{"byteLength":{}}}],
        "bufferViews":[{{"buffer":0,"byteLength":{}}}],"accessors":[{{"componentType":5126,
        "count":{n},"type":"VEC3","min":[-2,-2,-1],"max":[2,2,1]}},{{"componentType":5125,
        "count":{},"type":"SCALAR"}}],"extensionsUsed":["KHR_draco_mesh_compression"],
        "extensionsRequired":["KHR_draco_mesh_compression"]}}"#,
        bin.len(),
        bin.len(),
        3 * mesh.face_count()
    );
    container(json, bin)
}

/// The GLB container of `json` and the binary chunk `bin`.
fn container(json: String, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let mut out = b"glTF".to_vec();
    for word in [2, 28 + json.len() + bin.len(), json.len()] {
        out.extend_from_slice(&(word as u32).to_le_bytes());
    }
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// ASCII PLY, a vertex or face per line.
fn ascii_ply(mesh: &Mesh) -> Vec<u8> {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\n\
         end_header\n",
        mesh.vertex_count(),
        mesh.face_count()
    );
    for p in mesh.positions() {
        s.push_str(&format!("{} {} {}\n", p.x as f32, p.y as f32, p.z as f32));
    }
    for face in mesh.faces() {
        let ids: Vec<String> = face.iter().map(u32::to_string).collect();
        s.push_str(&format!("{} {}\n", face.len(), ids.join(" ")));
    }
    s.into_bytes()
}

/// Binary little-endian PLY, float coordinates and int indices, as scanners write it.
fn ply(mesh: &Mesh) -> Vec<u8> {
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n\
         property float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        mesh.vertex_count(),
        mesh.face_count()
    )
    .into_bytes();
    for p in mesh.positions() {
        for x in [p.x, p.y, p.z] {
            bytes.extend_from_slice(&(x as f32).to_le_bytes());
        }
    }
    for face in mesh.faces() {
        bytes.push(face.len() as u8);
        for &v in face {
            bytes.extend_from_slice(&(v as i32).to_le_bytes());
        }
    }
    bytes
}

criterion_group!(benches, load);
criterion_main!(benches);
