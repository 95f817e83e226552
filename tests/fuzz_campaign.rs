//! A longer fuzz campaign than `bad_input.rs`'s, run by hand after a change to a reader or a
//! stage (it found a topology panic and NaN areas there):
//!
//! ```text
//! MESHSEG_FUZZ_SECONDS=600 cargo test --release --test fuzz_campaign -- --ignored --nocapture
//! ```
//!
//! Seeds: generated surfaces in every format, large enough that the parallel readers split
//! them, and the real meshes of `../shared/meshes` (or `$MESHSEG_CORPUS`) where present. Each
//! case damages a seed's bytes (flips, cuts, splices, a token swapped for a number at f64's
//! ends, every LF made a CR) or its mesh (vertices merged or moved, faces reversed, repeated or
//! added as random polygons, the scale taken to 1e±300), then runs what loads through every
//! stage and every output. A case that panics is written to the temporary folder and named at
//! the end.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{XorShift, outputs_are_finite, swap_token};
use glam::DVec3;
use meshseg::analysis::{CurvatureMethod, NormalMethod, Settings};
use meshseg::io::{
    Format, LoadOptions, load_bytes_with, write_obj, write_off, write_segmented_ply,
};
use meshseg::mesh::{FaceId, Mesh};
use meshseg::pipeline::Document;
use meshseg::shapes::{self, GenerateOptions, Shape};

fn below(rng: &mut XorShift, n: usize) -> usize {
    (rng.next() % n.max(1) as u64) as usize
}

/// Numbers that readers and stages have to survive.
const WORDS: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "3.4e38",
    "1e39",
    "-1",
    "1",
    "2",
    "3",
    "4294967295",
    "4294967296",
    "1e-30",
    "1e30",
    "65535",
    "256",
    "-0.0",
];

/// Generated seeds in every format (the compressed glTF streams' damage is
/// `gltf_extensions.rs`'s), and the corpus where present.
fn seeds() -> Vec<(String, Format, Vec<u8>)> {
    let mut out = Vec::new();
    for (shape, faces) in [
        (Shape::Torus, 400),
        (Shape::Saddle, 200),
        (Shape::Torus, 30_000),
    ] {
        let options = GenerateOptions {
            faces,
            jitter: 0.3,
            ..Default::default()
        };
        let mesh = shapes::generate(shape, &options);
        let name = format!("{}-{faces}", shape.name());
        let mut obj = Vec::new();
        write_obj(&mesh, &mut obj).expect("to memory");
        let mut off = Vec::new();
        write_off(&mesh, &mut off).expect("to memory");
        let mut ply = Vec::new();
        let classes = vec![meshseg::analysis::Class::Flat; mesh.face_count()];
        let patches = vec![0; mesh.face_count()];
        write_segmented_ply(&mesh, &classes, &patches, &mut ply).expect("to memory");
        out.push((format!("{name}.obj"), Format::Obj, obj));
        out.push((format!("{name}.off"), Format::Off, off));
        out.push((format!("{name}.ply"), Format::Ply, ply));
        out.push((
            format!("{name}.stl"),
            Format::Stl,
            common::binary_stl(&mesh),
        ));
        out.push((
            format!("{name}-ascii.stl"),
            Format::Stl,
            common::ascii_stl(&mesh),
        ));
        out.push((format!("{name}.glb"), Format::Glb, common::mesh_glb(&mesh)));
    }
    let corpus = std::env::var_os("MESHSEG_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    for entry in std::fs::read_dir(corpus).into_iter().flatten().flatten() {
        let path = entry.path();
        if let (Some(format), Ok(bytes)) = (Format::from_path(&path), std::fs::read(&path)) {
            out.push((path.display().to_string(), format, bytes));
        }
    }
    out
}

fn damage_bytes(rng: &mut XorShift, good: &[u8], text: bool) -> Vec<u8> {
    let mut m = good.to_vec();
    for _ in 0..1 + below(rng, 4) {
        if m.is_empty() {
            break;
        }
        let i = below(rng, m.len());
        match below(rng, if text { 5 } else { 3 }) {
            0 => m[i] = rng.next() as u8,
            1 => {
                let n = below(rng, 64).min(m.len() - i);
                m.drain(i..i + n);
            }
            2 => {
                let j = below(rng, m.len());
                let n = below(rng, 64).min(m.len() - j);
                let piece = m[j..j + n].to_vec();
                m.splice(i..i, piece);
            }
            _ => swap_token(&mut m, i, WORDS[below(rng, WORDS.len())].as_bytes()),
        }
    }
    if below(rng, 8) == 0 {
        let cut = below(rng, m.len() + 1);
        m.truncate(cut);
    }
    // Lines ended by CR alone, as classic Mac OS wrote them (binary bodies' 0x0A bytes too).
    if below(rng, 6) == 0 {
        m.iter_mut()
            .filter(|b| **b == b'\n')
            .for_each(|b| *b = b'\r');
    }
    m
}

fn damage_mesh(rng: &mut XorShift, mesh: &Mesh) -> Option<Mesh> {
    let mut p: Vec<DVec3> = mesh.positions().to_vec();
    let mut faces: Vec<Vec<u32>> = mesh.faces().map(<[u32]>::to_vec).collect();
    let n = p.len();
    for _ in 0..1 + below(rng, 6) {
        match below(rng, 8) {
            0 => p[below(rng, n)] = p[below(rng, n)],
            1 => {
                let (a, b) = (below(rng, n) as u32, below(rng, n) as u32);
                faces
                    .iter_mut()
                    .flatten()
                    .filter(|v| **v == a)
                    .for_each(|v| *v = b);
            }
            2 => {
                let i = below(rng, faces.len());
                faces[i].reverse();
            }
            3 => {
                let i = below(rng, faces.len());
                faces.push(faces[i].clone());
            }
            4 => faces.push(
                (0..3 + below(rng, 40))
                    .map(|_| below(rng, n) as u32)
                    .collect(),
            ),
            5 => {
                let s = [1e-300, 1e300, 1e-160, 1e160][below(rng, 4)];
                p.iter_mut().for_each(|q| *q *= s);
            }
            6 => {
                let (a, b) = (below(rng, n), below(rng, n));
                p[below(rng, n)] = 0.5 * (p[a] + p[b]);
            }
            _ => {
                faces.swap_remove(below(rng, faces.len()));
                if faces.is_empty() {
                    return None;
                }
            }
        }
    }
    p.iter_mut()
        .filter(|q| !q.is_finite())
        .for_each(|q| *q = DVec3::ZERO);
    Mesh::from_polygons(p, &faces).ok()
}

/// Every stage and output of what loaded; panics on a NaN or infinity in an output.
fn exercise(mut doc: Document, rng: &mut XorShift) {
    outputs_are_finite(&doc);
    let taus = [0.0, 1e-300, 0.5, 1.0, 1e300, f64::MAX];
    doc.set_tau(taus[below(rng, taus.len())]);
    doc.set_hk_thresholds([taus[below(rng, taus.len())], taus[below(rng, taus.len())]]);
    // The shares, counts and patches of the new thresholds.
    outputs_are_finite(&doc);
    let _ = doc.analysis.patch_summaries(&doc.segmentation);
    #[cfg(feature = "render")]
    {
        let faces = &doc.analysis.faces;
        let _ = meshseg::render::scene::triangulate(&doc.loaded.mesh, |f: FaceId| {
            faces.normal(f).unwrap_or_default()
        });
    }
    #[cfg(not(feature = "render"))]
    let _ = FaceId(0);
    outputs_are_finite(&doc.flipped());
}

#[test]
#[ignore = "a campaign of minutes: run it by hand (see the module's doc)"]
fn fuzz_campaign() {
    let seconds: u64 = std::env::var("MESHSEG_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let seed: u64 = std::env::var("MESHSEG_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let seeds = seeds();
    // The seeds' meshes, for the cases that damage a mesh rather than its file.
    let meshes: Vec<Option<Mesh>> = seeds
        .iter()
        .map(|(name, format, bytes)| {
            load_bytes_with(bytes, *format, Path::new(name), LoadOptions::default())
                .ok()
                .map(|l| l.mesh)
        })
        .collect();
    for ((name, _, _), mesh) in seeds.iter().zip(&meshes) {
        let generated = !name.contains(std::path::MAIN_SEPARATOR);
        assert!(
            !generated || mesh.is_some(),
            "the seed {name} does not load"
        );
    }
    let mut rng = XorShift(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let start = Instant::now();
    let (mut cases, mut loaded, mut failures) = (0u64, 0u64, Vec::new());
    // The cases' panics are caught, written out and listed: not printed one by one.
    std::panic::set_hook(Box::new(|_| {}));
    while start.elapsed() < Duration::from_secs(seconds) {
        let i = below(&mut rng, seeds.len());
        let (name, format, good) = &seeds[i];
        // A damaged mesh travels as OBJ (exact decimals), so that its file is the case.
        let damaged = match &meshes[i] {
            Some(mesh) if below(&mut rng, 2) == 0 => damage_mesh(&mut rng, mesh),
            _ => None,
        };
        let (format, bytes, name) = match damaged {
            Some(mesh) => {
                let mut obj = Vec::new();
                write_obj(&mesh, &mut obj).expect("to memory");
                (Format::Obj, obj, format!("{name}.obj"))
            }
            None => {
                let binary = matches!(format, Format::Stl | Format::Glb);
                let text = !binary || good.starts_with(b"solid");
                (*format, damage_bytes(&mut rng, good, text), name.clone())
            }
        };
        let state = rng.next();
        let options = LoadOptions {
            drop_collapsed: state.is_multiple_of(2),
            ..Default::default()
        };
        let path = Path::new(&name);
        let run = catch_unwind(AssertUnwindSafe(|| {
            let mut rng = XorShift(state | 1);
            let Ok(l) = load_bytes_with(&bytes, format, path, options) else {
                return false;
            };
            let settings = Settings {
                normals: NormalMethod::ALL[below(&mut rng, 4)],
                curvature: CurvatureMethod::ALL[below(&mut rng, 2)],
            };
            exercise(Document::from_loaded(path, l, settings, 0.0), &mut rng);
            true
        }));
        cases += 1;
        match run {
            Ok(ok) => loaded += u64::from(ok),
            Err(_) => {
                let file = path.file_name().map_or("case".into(), |f| f.to_owned());
                let out = std::env::temp_dir().join(format!(
                    "meshseg-fuzz-{seed}-{cases}-{}",
                    file.to_string_lossy()
                ));
                let _ = std::fs::write(&out, &bytes);
                let drop = if options.drop_collapsed {
                    ", dropping collapsed facets"
                } else {
                    ""
                };
                failures.push(format!("{}{drop}", out.display()));
            }
        }
    }
    let _ = std::panic::take_hook();
    println!("{cases} cases from {} seeds, {loaded} loaded", seeds.len());
    assert!(cases > 0 && loaded > 0);
    assert!(
        failures.is_empty(),
        "{} cases panicked:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
