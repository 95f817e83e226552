//! The third-party meshes in `../shared/meshes` (or `$MESHSEG_CORPUS`): loaded and checked
//! against their headers and each other, then analysed. Without the folder these tests say so and
//! pass, unless `MESHSEG_REQUIRE_CORPUS=1`.

mod common;

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use meshseg::analysis::{self, Analysis, Class, Fallback, Settings};
use meshseg::io::{Format, load};
use meshseg::mesh::report::MeshReport;
use meshseg::mesh::{FaceId, FanKind, Mesh, Topology, VertexId};

fn corpus() -> Option<PathBuf> {
    let dir = std::env::var_os("MESHSEG_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("MESHSEG_REQUIRE_CORPUS").is_ok_and(|v| v == "1") {
        panic!("MESHSEG_REQUIRE_CORPUS=1 but {} not found", dir.display());
    }
    println!("corpus tests did not run: ../shared/meshes not found");
    None
}

fn mesh(dir: &Path, name: &str) -> Mesh {
    match load(&dir.join(name)) {
        Ok(l) => l.mesh,
        Err(e) => panic!("{e}"),
    }
}

/// Vertex and face counts from an OFF or PLY header, read without the loader.
fn header_counts(path: &Path) -> (usize, usize) {
    let bytes = std::fs::read(path).unwrap();
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    let mut lines = head.lines().map(|l| l.split('#').next().unwrap().trim());
    if path.extension().unwrap() == "ply" {
        let mut v = 0;
        let mut f = 0;
        for l in lines {
            let w: Vec<&str> = l.split_whitespace().collect();
            match w.as_slice() {
                ["element", "vertex", n] => v = n.parse().unwrap(),
                ["element", "face", n] => f = n.parse().unwrap(),
                ["end_header"] => break,
                _ => {}
            }
        }
        return (v, f);
    }
    let words: Vec<usize> = lines
        .by_ref()
        .filter(|l| !l.is_empty())
        .flat_map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .skip(1)
        .take(2)
        .map(|w| w.parse().unwrap())
        .collect();
    (words[0], words[1])
}

#[test]
fn every_file_matches_its_header() {
    let Some(dir) = corpus() else { return };
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let Some(format) = Format::from_path(&path) else {
            continue;
        };
        if path.file_name().unwrap() == "b9.ply" {
            continue;
        }
        let loaded = load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.format, format);
        if matches!(format, Format::Off | Format::Ply) {
            let (v, f) = header_counts(&path);
            assert_eq!(loaded.mesh.vertex_count(), v, "{}", path.display());
            assert_eq!(loaded.mesh.face_count(), f, "{}", path.display());
        }
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} files");
}

#[test]
fn cow_off_and_binary_ply_agree() {
    let Some(dir) = corpus() else { return };
    let off = mesh(&dir, "cow.off");
    let ply = mesh(&dir, "cow_binary.ply");
    assert_eq!((off.vertex_count(), off.face_count()), (2904, 5804));
    assert_eq!(off.face_vertices(), ply.face_vertices());
    assert_eq!(off.face_offsets(), ply.face_offsets());
    for (a, b) in off.positions().iter().zip(ply.positions()) {
        assert!(
            (*a - *b).abs().max_element() <= 1e-6 * a.abs().max_element().max(1.0),
            "{a} {b}"
        );
    }
}

/// The GLB bunny, welded, is the OFF bunny: the same faces on the same positions (up to f32
/// rounding), vertex for vertex once each is matched to the OFF's at its position.
#[test]
fn bunny_glb_welds_to_the_off_bunny() {
    let Some(dir) = corpus() else { return };
    let glb = load(&dir.join("bunny.glb")).unwrap_or_else(|e| panic!("{e}"));
    let off = mesh(&dir, "bunny00.off");
    assert_eq!(off.vertex_count(), 37706);
    assert_eq!(glb.mesh.vertex_count(), off.vertex_count());
    assert_eq!(glb.mesh.face_count(), off.face_count());
    // The OFF's vertex at each f32-rounded position (the bunny has no two at one place).
    let key = |p: glam::DVec3| p.to_array().map(|x| (x as f32).to_bits());
    let at: std::collections::HashMap<[u32; 3], u32> = off
        .positions()
        .iter()
        .enumerate()
        .map(|(i, &p)| (key(p), i as u32))
        .collect();
    assert_eq!(at.len(), off.vertex_count());
    let to_off: Vec<u32> = glb
        .mesh
        .positions()
        .iter()
        .map(|&p| {
            *at.get(&key(p))
                .unwrap_or_else(|| panic!("{p} is not an OFF vertex"))
        })
        .collect();
    let canonical = |faces: Vec<Vec<u32>>| {
        let mut f: Vec<Vec<u32>> = faces
            .into_iter()
            .map(|mut f| {
                let first = (0..f.len()).min_by_key(|&k| f[k]).unwrap_or(0);
                f.rotate_left(first);
                f
            })
            .collect();
        f.sort();
        f
    };
    let glb_faces = glb
        .mesh
        .faces()
        .map(|f| f.iter().map(|&v| to_off[v as usize]).collect())
        .collect();
    let off_faces = off.faces().map(<[u32]>::to_vec).collect();
    assert!(canonical(glb_faces) == canonical(off_faces));
    // Every GLB corner but the first at each position was welded.
    assert_eq!(
        glb.welded_vertices + glb.mesh.vertex_count(),
        glb_corner_positions(&dir.join("bunny.glb"))
    );
}

/// How many positions the GLB's POSITION accessors hold (what welding starts from), read
/// from its JSON chunk.
fn glb_corner_positions(path: &Path) -> usize {
    let bytes = std::fs::read(path).expect("read");
    let len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + len]).expect("JSON");
    json["meshes"]
        .as_array()
        .expect("meshes")
        .iter()
        .flat_map(|m| m["primitives"].as_array().expect("primitives").iter())
        .map(|p| {
            let a = p["attributes"]["POSITION"].as_u64().expect("POSITION") as usize;
            json["accessors"][a]["count"].as_u64().expect("count") as usize
        })
        .sum()
}

/// The pig's facets weld to the positions its file holds, bit for bit: as many vertices as
/// distinct f32 triples among its corners, read here from the file's records.
#[test]
fn pig_stl_welds() {
    let Some(dir) = corpus() else { return };
    let path = dir.join("pig.stl");
    let pig = load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(pig.mesh.face_count(), 16848);
    let bytes = std::fs::read(&path).expect("read");
    assert_eq!(bytes.len(), 84 + 50 * 16848, "a binary STL");
    let distinct: HashSet<[u8; 12]> = bytes[84..]
        .chunks_exact(50)
        .flat_map(|facet| (0..3).map(move |k| facet[12 + 12 * k..24 + 12 * k].try_into()))
        .map(|corner| corner.expect("12 bytes"))
        .collect();
    assert_eq!(pig.mesh.vertex_count(), distinct.len());
    assert_eq!(pig.welded_vertices, 3 * 16848 - distinct.len());
}

#[test]
fn point_cloud_is_a_clear_error() {
    let Some(dir) = corpus() else { return };
    let e = load(&dir.join("b9.ply")).unwrap_err().to_string();
    assert!(e.contains("b9.ply"), "{e}");
    assert!(
        e.contains("no faces: this looks like a point cloud (22300 vertices)"),
        "{e}"
    );
}

#[test]
fn polygons_are_kept() {
    let Some(dir) = corpus() else { return };
    let quad = mesh(&dir, "cube_quad.off");
    assert_eq!(quad.face_count(), 6);
    assert!(quad.faces().all(|f| f.len() == 4));
    let cross = mesh(&dir, "cross_quad.off");
    assert_eq!(cross.face_count(), 38);
    assert!(cross.faces().all(|f| f.len() == 4));
    // The file lists the top split in two triangles, then the other five sides: in file order,
    // polygons kept.
    let poly = mesh(&dir, "cube_poly.off");
    let arities: Vec<usize> = poly.faces().map(<[u32]>::len).collect();
    assert_eq!(arities, [3, 3, 4, 4, 4, 4, 4]);
    let colours = mesh(&dir, "mesh_with_colors.off");
    assert_eq!((colours.vertex_count(), colours.face_count()), (8, 4));
}

#[test]
fn bunny_obj_counts_and_tobj_agree() {
    let Some(dir) = corpus() else { return };
    let path = dir.join("bunny-lowres.obj");
    let ours = mesh(&dir, "bunny-lowres.obj");
    assert_eq!((ours.vertex_count(), ours.face_count()), (1839, 3674));
    let (models, _) = tobj::load_obj(&path, &tobj::LoadOptions::default()).unwrap();
    let faces: usize = models
        .iter()
        .map(|m| {
            let m = &m.mesh;
            if m.face_arities.is_empty() {
                m.indices.len() / 3
            } else {
                m.face_arities.len()
            }
        })
        .sum();
    assert_eq!(faces, ours.face_count());
    let theirs: HashSet<[u64; 3]> = models
        .iter()
        .flat_map(|m| {
            m.mesh
                .positions
                .chunks(3)
                .map(|p| [p[0], p[1], p[2]].map(f64::to_bits))
        })
        .collect();
    let ours: HashSet<[u64; 3]> = ours
        .positions()
        .iter()
        .map(|p| p.to_array().map(f64::to_bits))
        .collect();
    assert_eq!(ours, theirs);
}

fn analyse(mesh: &Mesh) -> (Topology, Analysis) {
    let topo = Topology::build(mesh);
    let a = analysis::run(mesh, &topo, Settings::default());
    (topo, a)
}

/// Every mesh (but the point cloud) analyses; each face's class is the one method.md §6's table
/// gives its edges' signs (counted here from the edge curvatures, and the counts from the
/// classes); undefined edges are exactly the boundary and non-manifold ones; organic shapes
/// show every curved class.
#[test]
fn every_mesh_analyses() {
    let Some(dir) = corpus() else { return };
    let organic = [
        "bunny00.off",
        "ChineseDragon-10kv.off",
        "cow.off",
        "elephant-with-holes.off",
    ];
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if Format::from_path(&path).is_none() || path.ends_with("b9.ply") {
            continue;
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        seen.push(name.clone());
        let loaded = load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (topo, a) = analyse(&loaded.mesh);
        let seg = a.segment(&topo, 0.0);
        println!("{name}");
        common::classes_follow_edge_signs(&topo, a.edge_curvature(), &seg);
        let report = MeshReport::new(&loaded.mesh, &topo, 0, a.faces.degenerate_count());
        assert_eq!(
            a.edges.paper.undefined_count(),
            report.boundary_edges + report.nonmanifold_edges + report.inconsistent_edges,
            "{name}"
        );
        if organic.contains(&name.as_str()) {
            for c in [
                Class::Convex,
                Class::Concave,
                Class::SaddleConvex,
                Class::SaddleConcave,
            ] {
                assert!(seg.counts[c as usize] > 0, "{name} has no {c} face");
            }
        }
    }
    // A renamed file would leave its check out without a word.
    for name in organic {
        assert!(
            seen.iter().any(|s| s == name),
            "{name} is not in the corpus"
        );
    }
}

/// Genus and boundary loops. The elephant's and the dragon's were counted by a separate
/// script too (a search over the edges with one face, each vertex on at most two of them); the
/// welded pig has pinched vertices, so it has neither.
#[test]
fn genus_and_boundary_loops() {
    let Some(dir) = corpus() else { return };
    for (name, expected) in [
        ("bunny00.off", Some((0, 0))),
        ("bunny.glb", Some((0, 0))),
        ("bunny-lowres.obj", Some((0, 0))),
        ("cow.off", Some((0, 0))),
        ("cow_binary.ply", Some((0, 0))),
        ("fandisk.off", Some((0, 0))),
        ("cube_poly.off", Some((0, 0))),
        ("ChineseDragon-10kv.off", Some((0, 2))),
        ("elephant-with-holes.off", Some((3, 106))),
        ("pig.stl", None),
    ] {
        let loaded = load(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        let r = MeshReport::new(&loaded.mesh, &Topology::build(&loaded.mesh), 0, 0);
        let got = r.genus.zip(r.boundary_loops);
        assert_eq!(got, expected, "{name}");
        assert_eq!(r.genus.is_some(), r.boundary_loops.is_some(), "{name}");
    }
}

#[test]
fn cow_in_two_formats_gives_the_same_classes() {
    let Some(dir) = corpus() else { return };
    let (t1, a1) = analyse(&mesh(&dir, "cow.off"));
    let (t2, a2) = analyse(&mesh(&dir, "cow_binary.ply"));
    assert_eq!(a1.segment(&t1, 0.0).classes, a2.segment(&t2, 0.0).classes);
}

/// The glTF bunny stores float32 positions, the OFF one decimals: the classes agree except on
/// faces with an edge whose curvature is within rounding of zero.
#[test]
fn bunny_in_two_formats_gives_the_same_classes() {
    let Some(dir) = corpus() else { return };
    let (t1, a1) = analyse(&mesh(&dir, "bunny00.off"));
    let (t2, a2) = analyse(
        &load(&dir.join("bunny.glb"))
            .unwrap_or_else(|e| panic!("{e}"))
            .mesh,
    );
    let (c1, c2) = (a1.segment(&t1, 0.0).classes, a2.segment(&t2, 0.0).classes);
    let scale = a1.edges.paper.defined().map(f64::abs).fold(0.0, f64::max);
    for f in 0..c1.len() {
        if c1[f] != c2[f] {
            let near_zero = t1.face_halfedges(FaceId(f as u32)).any(|h| {
                a1.edges
                    .paper
                    .get(t1.edge(h).idx())
                    .is_some_and(|k| k.abs() < 1e-4 * scale)
            });
            assert!(near_zero, "face {f}: {} vs {}", c1[f], c2[f]);
        }
    }
    let differ = c1.iter().zip(&c2).filter(|(a, b)| a != b).count();
    assert!(differ * 1000 < c1.len(), "{differ} faces differ");
}

/// CAD part: large planar regions are flat at τ = 0 (coplanar faces give exactly zero).
#[test]
fn fandisk_has_flat_regions() {
    let Some(dir) = corpus() else { return };
    let m = mesh(&dir, "fandisk.off");
    let (topo, a) = analyse(&m);
    let seg = a.segment(&topo, 0.0);
    assert!(
        seg.counts[Class::Flat as usize] * 5 > m.face_count(),
        "{:?}",
        seg.counts
    );
}

/// Quads and polygons kept as faces: a cube of quads or of mixed polygons is convex throughout.
#[test]
fn polygon_cubes_are_convex() {
    let Some(dir) = corpus() else { return };
    for name in ["cube_quad.off", "cube_poly.off"] {
        let m = mesh(&dir, name);
        let (topo, a) = analyse(&m);
        let seg = a.segment(&topo, 0.0);
        assert_eq!(seg.counts[Class::Convex as usize], m.face_count(), "{name}");
        assert_eq!(seg.patch_count, 1);
    }
}

/// Zero-area triangles are counted, have no normal, and do not break the analysis.
#[test]
fn degenerate_triangles_are_counted() {
    let Some(dir) = corpus() else { return };
    let m = mesh(&dir, "degtri_sliding.off");
    let (_, a) = analyse(&m);
    // Faces 2 to 5 have all three vertices on the x-axis (y = 0) in the file.
    let degenerate: Vec<usize> = (0..m.face_count())
        .filter(|&f| a.faces.normal(FaceId(f as u32)).is_none())
        .collect();
    assert_eq!(degenerate, [2, 3, 4, 5]);
    assert_eq!(a.faces.degenerate_count(), 4);
    // Vertices 5 (3, 0) and 6 (5, 0) are the centres of faces 5 and 3, each of three points on
    // the axis; vertex 2 (4, 0) sees the centres of faces 2 and 4 at (7/3, 0) and (10/3, 0),
    // opposite face 3's at (5, 0), a half turn apart.
    let fell_back: Vec<_> = (0..m.vertex_count() as u32)
        .filter_map(|v| a.normals.fallback(VertexId(v)).map(|why| (v, why)))
        .collect();
    assert_eq!(
        fell_back,
        [
            (2, Fallback::WideAngle),
            (5, Fallback::ZeroRadius),
            (6, Fallback::ZeroRadius)
        ]
    );
}

/// Boundary vertices use the open-fan rule, not the fall-back.
#[test]
fn elephant_holes_are_boundaries() {
    let Some(dir) = corpus() else { return };
    let m = mesh(&dir, "elephant-with-holes.off");
    let (topo, a) = analyse(&m);
    let open = (0..m.vertex_count())
        .filter(|&v| topo.fan_kind(VertexId(v as u32)) == FanKind::Open)
        .count();
    // The file's 1353 boundary edges (counted by a separate script) close into loops, a
    // vertex on two each.
    assert_eq!(open, 1353);
    assert_eq!(a.normals.fallback_total(), 0);
    assert!(a.hk.vertex_gaussian.undefined_count() >= open);
}

/// The README's sample report is what the binary prints for the low-resolution bunny, line for
/// line, but for the timings, which it shortens.
#[test]
fn the_readmes_sample_report_is_the_binarys() {
    let Some(dir) = corpus() else { return };
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md");
    let sample: Vec<&str> = readme
        .lines()
        .skip_while(|l| *l != "$ meshseg analyze bunny-lowres.obj")
        .skip(1)
        .take_while(|l| *l != "```")
        .collect();
    assert!(sample.len() > 10, "no sample report in the README");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(["analyze", "bunny-lowres.obj"])
        .current_dir(&dir)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = String::from_utf8_lossy(&out.stdout);
    let printed: Vec<&str> = report.lines().collect();
    assert_eq!(printed.len(), sample.len(), "{report}");
    for (p, s) in printed.iter().zip(&sample) {
        if s.starts_with("timings ms") {
            assert!(p.starts_with("timings ms  load "), "{p}");
        } else {
            assert_eq!(p, s);
        }
    }
}
