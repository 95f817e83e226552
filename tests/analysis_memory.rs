//! The analysis's least memory (`analysis::least_bytes`), by which a mesh too large to analyse
//! is refused before any of it is computed, against what the analysis really keeps: a lower
//! bound, or a mesh that fits would be refused, and a close one, or the refusal would come
//! only for meshes far past the memory. Counted by a wrapper around the system allocator, in
//! a test binary of its own, which also checks that a glTF's unread `extras` are not kept.

use std::path::Path;
use std::sync::atomic::Ordering;

use glam::DVec3;
use meshseg::analysis::{self, Settings};
use meshseg::io::{Format, Loaded};
use meshseg::mesh::Mesh;
use meshseg::pipeline::{self, Document};
use meshseg::shapes::{self, GenerateOptions, Shape};

#[path = "common/counting.rs"]
mod counting;

use counting::{IN_USE, PEAK};

fn loaded(mesh: Mesh) -> Loaded {
    Loaded {
        mesh,
        format: Format::Obj,
        welded_vertices: 0,
        dropped_facets: 0,
    }
}

/// What `f` leaves in use and the most it had in use at once, in bytes above what was in use
/// before it.
fn measured<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    // Rayon's pool, started by the first analysis, is no part of what is measured.
    rayon::broadcast(|_| ());
    let before = IN_USE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let out = f();
    let (after, peak) = (IN_USE.load(Ordering::Relaxed), PEAK.load(Ordering::Relaxed));
    (out, after.saturating_sub(before), peak - before)
}

fn open(mesh: Mesh) -> Document {
    Document::from_loaded(Path::new("m.obj"), loaded(mesh), Settings::default(), 0.0)
}

/// The bytes a document of `mesh` keeps besides the mesh itself.
fn kept(mesh: Mesh) -> usize {
    measured(|| open(mesh)).1
}

fn generated(shape: Shape, faces: usize) -> Mesh {
    let opts = GenerateOptions {
        faces,
        ..GenerateOptions::default()
    };
    shapes::generate(shape, &opts)
}

/// Tests run one at a time: the counter is the whole process's.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// On triangles, quads, a polygon fan and a pile of one triangle repeated, the least is no
/// more than what the analysis keeps, and no less than three quarters of it
/// (the edges' values, 20 bytes an edge, are what it leaves out).
#[test]
fn the_least_memory_bounds_what_the_analysis_keeps() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let ring: Vec<DVec3> = (0..2000)
        .map(|i| {
            let t = i as f64 * std::f64::consts::TAU / 2000.0;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .chain([DVec3::Z])
        .collect();
    // A cone of 2000 triangles under one polygon of 2000 corners.
    let mut cone: Vec<Vec<u32>> = (0..2000u32)
        .map(|i| vec![i, (i + 1) % 2000, 2000])
        .collect();
    cone.push((0..2000u32).rev().collect());
    let triangle = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
    let meshes = [
        ("torus", generated(Shape::Torus, 100_000)),
        (
            "quads",
            shapes::pair_into_quads(generated(Shape::Sphere, 100_000)),
        ),
        ("cone", Mesh::from_polygons(ring, &cone).expect("a cone")),
        (
            "pile",
            Mesh::from_polygons(triangle, &vec![[0u32, 1, 2]; 50_000]).expect("a pile"),
        ),
    ];
    for (name, mesh) in meshes {
        let least = analysis::least_bytes(&mesh) as usize;
        let kept = kept(mesh);
        assert!(
            least <= kept && 4 * least >= 3 * kept,
            "{name}: least {least} bytes, kept {kept}"
        );
    }
}

/// The mirror orientation's analysis (`--orient outward` on an inside-out mesh) is made after
/// the first one is let go, so it takes no more at its peak than a fresh one: beside the first,
/// a large inside-out mesh took twice the memory.
#[test]
fn a_flip_takes_no_more_than_an_analysis() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let torus = || generated(Shape::Torus, 100_000);
    let mesh = torus();
    let (_, _, fresh) = measured(|| open(mesh));
    let doc = open(torus());
    let (flipped, _, peak) = measured(|| doc.flipped());
    assert!(flipped.flipped);
    assert!(
        peak < fresh,
        "a flip's peak {peak} bytes, a fresh analysis's {fresh}"
    );
}

/// The viewer's second analysis of the mesh shown, with another method (sharing its topology)
/// or its faces turned (a copy of the mesh, a topology of its own), is refused by
/// `pipeline::least_bytes_again` where the process has no room for it beside the first:
/// a lower bound of what it keeps, and a close one.
#[test]
fn the_least_memory_again_bounds_a_second_analysis() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mesh = generated(Shape::Torus, 100_000);
    let doc = open(mesh.clone());
    let settings = Settings {
        normals: analysis::NormalMethod::Uniform,
        ..Settings::default()
    };
    let (again, kept_again, _) = measured(|| {
        let (loaded, topology) = (doc.loaded.clone(), doc.topology.clone());
        let control = analysis::Control::default();
        Document::analyse(
            Path::new("m.obj"),
            loaded,
            topology,
            settings,
            0.0,
            &control,
        )
    });
    let (turned, kept_turned, _) = measured(|| {
        let loaded = doc.loaded.flipped();
        Document::from_loaded(Path::new("m.obj"), loaded, Settings::default(), 0.0)
    });
    for (name, least, kept) in [
        (
            "again",
            pipeline::least_bytes_again(&mesh, false),
            kept_again,
        ),
        (
            "turned",
            pipeline::least_bytes_again(&mesh, true),
            kept_turned,
        ),
    ] {
        let least = least as usize;
        assert!(
            least <= kept && 4 * least >= 3 * kept,
            "{name}: least {least} bytes, kept {kept}"
        );
    }
    // The turned one is a fresh analysis of a copy of the mesh, which the least counts whole:
    // it leaves out what a fresh one leaves out, and no more.
    drop((again, turned));
    let least = analysis::least_bytes(&mesh) as usize;
    let fresh = kept(mesh.clone());
    let turned_least = pipeline::least_bytes_again(&mesh, true) as usize;
    let (left_out, left_out_turned) = (fresh - least, kept_turned - turned_least);
    assert!(
        left_out_turned.abs_diff(left_out) * 100 <= fresh,
        "left out: {left_out_turned} bytes turned, {left_out} fresh"
    );
}

/// A glTF's `extras`, which nothing reads, are passed over as they are parsed, not kept: the
/// glTF crate's `extras` feature keeps a copy of each (a file of 150 MB of them peaked at 300).
#[test]
fn gltf_extras_are_not_kept() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let positions: Vec<u8> = [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    use base64::Engine;
    let uri = base64::engine::general_purpose::STANDARD.encode(&positions);
    let blob = "x".repeat(8 << 20);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extras": {{"blob": "{blob}"}}, "scene": 0,
  "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "buffers": [{{"uri": "data:application/octet-stream;base64,{uri}", "byteLength": 36}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "min": [0, 0, 0], "max": [1, 1, 0]}}]}}"#
    );
    let (loaded, _, peak) =
        measured(|| meshseg::io::load_bytes(json.as_bytes(), Format::Gltf, Path::new("x.gltf")));
    assert_eq!(loaded.map(|l| l.mesh.face_count()).ok(), Some(1));
    assert!(
        peak < blob.len() / 4,
        "peak {peak} bytes for {} of extras",
        blob.len()
    );
}
