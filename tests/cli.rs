//! The `meshseg` binary as scripts use it: exit codes, messages, JSON and CSV.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use meshseg::analysis::{self, Class, Settings};
use meshseg::mesh::Topology;

fn meshseg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `render` with `args` where wgpu can find no adapter (Vulkan alone, with no driver to load).
#[cfg(feature = "render")]
fn render_without_an_adapter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .arg("render")
        .args(args)
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .expect("the binary runs")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meshseg-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// `dir`, empty: a folder a test lists must not hold what an earlier run of the same process
/// id (ids are reused) left there.
fn fresh_dir(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).expect("dir");
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn generate(shape: &str, faces: usize, name: &str) -> PathBuf {
    let path = temp(name);
    let out = meshseg(&[
        "generate",
        shape,
        "--out",
        path.to_str().expect("utf-8 path"),
        "--faces",
        &faces.to_string(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    path
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn help_lists_the_commands() {
    let out = meshseg(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = text(&out.stdout);
    for cmd in ["analyze", "generate", "validate"] {
        assert!(help.contains(cmd), "{help}");
    }
    // The British spelling is the same command, not a file for the viewer.
    let sphere = generate("sphere", 100, "spelling.obj");
    let out = meshseg(&["analyse", s(&sphere), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("\"faces\":100"));
}

#[test]
fn analyze_json_has_the_documented_fields() {
    let sphere = generate("sphere", 2000, "sphere.obj");
    let out = meshseg(&["analyze", s(&sphere), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
    for key in [
        "file",
        "vertices",
        "faces",
        "edges",
        "boundary_edges",
        "nonmanifold_edges",
        "welded_vertices",
        "degenerate_faces",
        "normal_fallbacks",
        "classes",
        "patches",
        "timings_ms",
    ] {
        assert!(!v[key].is_null(), "{key} missing or null");
    }
    // A regular sphere, closed, generated with distinct vertices: nothing to weld, no edge or
    // face out of the ordinary, every MVC normal the paper's own.
    for key in [
        "nonmanifold_edges",
        "welded_vertices",
        "degenerate_faces",
        "normal_fallbacks",
    ] {
        assert_eq!(v[key].as_u64(), Some(0), "{key}");
    }
    assert_eq!(v["file"].as_str(), Some(s(&sphere)));
    let faces = v["faces"].as_u64().expect("count");
    assert_eq!(v["classes"]["convex"].as_u64(), Some(faces));
    assert_eq!(
        v["hk_classes"]["convex"].as_u64(),
        Some(faces),
        "HK: all convex too"
    );
    // On the unit sphere the classic estimate is exactly 1 toward every neighbour with the exact
    // normal (the MVC normal, a little off it, moves the mean by about 0.1%), the paper's
    // 2/(1 + cos θ) a little more (method.md §3; θ is under 0.2 here, so at most 1%).
    let mean = |key: &str| v[key]["mean"].as_f64().unwrap_or(f64::NAN);
    let (paper, classic) = (
        mean("vertex_mean_curvature"),
        mean("vertex_classic_mean_curvature"),
    );
    assert!((classic - 1.0).abs() < 0.005, "{classic}");
    assert!(paper > classic && paper < 1.01, "{paper} {classic}");
    // HK's K and H are 1 on the unit sphere, at every vertex.
    for key in ["hk_gaussian_curvature", "hk_mean_curvature"] {
        for stat in ["min", "max"] {
            let x = v[key][stat].as_f64().unwrap_or(f64::NAN);
            assert!((x - 1.0).abs() < 0.01, "{key} {stat} {x}");
        }
        assert_eq!(v[key]["undefined"].as_u64(), Some(0));
    }
    assert_eq!(v["patches"].as_u64(), Some(1));
    assert_eq!(v["boundary_edges"].as_u64(), Some(0));
    // Euler: V − E + F = 2 on a sphere.
    let (nv, ne) = (
        v["vertices"].as_i64().unwrap_or(0),
        v["edges"].as_i64().unwrap_or(0),
    );
    assert_eq!(nv - ne + faces as i64, 2);
    assert_eq!(v["euler_characteristic"].as_i64(), Some(2));
    assert_eq!(v["genus"].as_u64(), Some(0));
    assert_eq!(v["boundary_loops"].as_u64(), Some(0));
    for stage in [
        "load",
        "topology",
        "vertex_normals",
        "edge_curvature",
        "segmentation",
    ] {
        assert!(
            v["timings_ms"][stage].as_f64().is_some(),
            "no timing for {stage}"
        );
    }
    assert!(
        v["signed_volume"]
            .as_f64()
            .is_some_and(|x| x > 4.0 && x < 4.2)
    );
}

#[test]
fn csv_tables() {
    // An open patch: its boundary edges have one face and undefined curvature.
    let plane = generate("saddle", 200, "saddle.obj");
    let (f, e, v) = (temp("faces.csv"), temp("edges.csv"), temp("vertices.csv"));
    let out = meshseg(&[
        "analyze",
        s(&plane),
        "--json",
        "--faces-csv",
        s(&f),
        "--edges-csv",
        s(&e),
        "--vertices-csv",
        s(&v),
        // Choices are taken in any case, as generate's shapes are.
        "--normals",
        "Angle",
        "--curvature",
        "NORMAL",
        "--tau",
        "0.01",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(
        (&json["normals"], &json["curvature"]),
        (&"angle".into(), &"normal".into())
    );
    let read = |p: &Path| std::fs::read_to_string(p).expect("CSV written");
    let faces = read(&f);
    let mut lines = faces.lines();
    assert_eq!(lines.next(), Some("face,class,curvature"));
    let count = |key: &str| {
        json[key]
            .as_u64()
            .unwrap_or_else(|| panic!("{key} in the JSON"))
    };
    assert_eq!(lines.count() as u64, count("faces"));
    let edges = read(&e);
    let mut lines = edges.lines();
    assert_eq!(
        lines.next(),
        Some("v0,v1,kappa,kappa_m,cos_nm_ne,face0,face1")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, count("edges"));
    let mut boundary = 0;
    for r in &rows {
        assert_eq!(r.len(), 7);
        let (v0, v1): (u32, u32) = (r[0].parse().expect("v0"), r[1].parse().expect("v1"));
        assert!(v0 < v1);
        if r[6].is_empty() {
            boundary += 1;
            assert!(
                r[2].is_empty() && r[3].is_empty() && r[4].is_empty(),
                "{r:?}"
            );
            assert!(!r[5].is_empty());
        } else {
            r[2].parse::<f64>()
                .expect("kappa defined on interior edges");
        }
    }
    assert!(boundary > 0, "an open patch");
    assert_eq!(boundary, count("boundary_edges"));
    let vertices = read(&v);
    let mut lines = vertices.lines();
    assert_eq!(
        lines.next(),
        Some("vertex,nx,ny,nz,k_mean,k_min,k_max,fallback")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, count("vertices"));
    for (i, l) in rows.iter().enumerate() {
        let r: Vec<&str> = l.split(',').collect();
        assert_eq!((r.len(), r[0]), (8, i.to_string().as_str()));
        let n: Vec<f64> = r[1..4].iter().map(|x| x.parse().expect("normal")).collect();
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-12);
    }
    assert_eq!(json["normals"], "angle");
    assert_eq!(json["curvature"], "normal");
    assert_eq!(json["tau"].as_f64(), Some(0.01));
}

/// Two ridges of two triangles each (method.md §4's closed form): A=(−1,0,0), B=(1,0,0),
/// C=(0,−1,−h), D=(0,1,−h) with h = 1/4, and beside it the mirrored one with h = −1. Every
/// value of the three tables and of the JSON is known: κ_AB = 2h; A's and B's normals are +z
/// (both faces' normals are ⊥ AB, and the ridge is symmetric in y); C's and D's are their one
/// face's, so their sectional curvatures are 0; A's toward C and D are −2d_n/|d_t|² = 2h/2 = h.
#[test]
fn the_tables_of_two_ridges_are_their_closed_forms() {
    let mut obj = String::new();
    for (h, x) in [(0.25, 0.0), (-1.0, 10.0)] {
        for (px, py, pz) in [
            (-1.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, -1.0, -h),
            (0.0, 1.0, -h),
        ] {
            obj += &format!("v {} {py} {pz}\n", x + px);
        }
    }
    obj += "f 1 2 4\nf 2 1 3\nf 5 6 8\nf 6 5 7\n";
    let mesh = temp("ridges.obj");
    std::fs::write(&mesh, obj).expect("write");
    let (f, e, v) = (
        temp("ridges-faces.csv"),
        temp("ridges-edges.csv"),
        temp("ridges-vertices.csv"),
    );
    let out = meshseg(&[
        "analyze",
        s(&mesh),
        "--json",
        "--faces-csv",
        s(&f),
        "--edges-csv",
        s(&e),
        "--vertices-csv",
        s(&v),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    // Each table against its expected rows: text fields as they are, numbers to 1e-12.
    let check = |path: &Path, header: &str, want: &[&[&str]]| {
        let table = std::fs::read_to_string(path).expect("CSV written");
        let mut lines = table.lines();
        assert_eq!(lines.next(), Some(header));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), want.len(), "{table}");
        for (got, want) in rows.iter().zip(want) {
            assert_eq!(got.len(), want.len(), "{got:?}");
            for (g, w) in got.iter().zip(want.iter()) {
                match (g.parse::<f64>(), w.parse::<f64>()) {
                    (Ok(g), Ok(w)) => assert!((g - w).abs() <= 1e-12, "{got:?} against {want:?}"),
                    _ => assert_eq!(g, w, "{got:?} against {want:?}"),
                }
            }
        }
    };
    let (c4, s4) = (
        format!("{}", 1.0 / 1.0625f64.sqrt()),
        format!("{}", 0.25 / 1.0625f64.sqrt()),
    );
    let r2 = format!("{}", 0.5f64.sqrt());
    let minus = |x: &str| format!("-{x}");
    check(
        &e,
        "v0,v1,kappa,kappa_m,cos_nm_ne,face0,face1",
        &[
            &["0", "1", "0.5", "0.5", "1", "0", "1"],
            &["0", "2", "", "", "", "1", ""],
            &["0", "3", "", "", "", "0", ""],
            &["1", "2", "", "", "", "1", ""],
            &["1", "3", "", "", "", "0", ""],
            &["4", "5", "-2", "2", "-1", "2", "3"],
            &["4", "6", "", "", "", "3", ""],
            &["4", "7", "", "", "", "2", ""],
            &["5", "6", "", "", "", "3", ""],
            &["5", "7", "", "", "", "2", ""],
        ],
    );
    check(
        &f,
        "face,class,curvature",
        &[
            &["0", "convex", "0.5"],
            &["1", "convex", "0.5"],
            &["2", "concave", "-2"],
            &["3", "concave", "-2"],
        ],
    );
    // Zeros are written "0", whatever sign rounding gave them.
    let third = format!("{}", 1.0 / 6.0);
    let m23 = format!("{}", -2.0 / 3.0);
    check(
        &v,
        "vertex,nx,ny,nz,k_mean,k_min,k_max,fallback",
        &[
            &["0", "0", "0", "1", &third, "0", "0.25", ""],
            &["1", "0", "0", "1", &third, "0", "0.25", ""],
            &["2", "0", &minus(&s4), &c4, "0", "0", "0", ""],
            &["3", "0", &s4, &c4, "0", "0", "0", ""],
            &["4", "0", "0", "1", &m23, "-1", "0", ""],
            &["5", "0", "0", "1", &m23, "-1", "0", ""],
            &["6", "0", &r2, &r2, "0", "0", "0", ""],
            &["7", "0", &minus(&r2), &r2, "0", "0", "0", ""],
        ],
    );
    let table = std::fs::read_to_string(&v).expect("CSV written");
    assert!(
        !table.contains("-0,") && !table.contains(",-0\n"),
        "{table}"
    );
    // Each ridge's area is 2√(1 + h²).
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let (convex, concave) = (2.0 * 1.0625f64.sqrt(), 2.0 * 2.0f64.sqrt());
    let num = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
    assert!((num(&json["surface_area"]) - (convex + concave)).abs() < 1e-12);
    let shares = &json["class_area_shares"];
    assert!((num(&shares["convex"]) - convex / (convex + concave)).abs() < 1e-12);
    assert!((num(&shares["concave"]) - concave / (convex + concave)).abs() < 1e-12);
    for class in ["saddle_convex", "saddle_concave", "flat"] {
        assert_eq!(shares[class].as_f64(), Some(0.0), "{class}");
    }
    let stats =
        |key: &str| ["defined", "undefined", "min", "mean", "max"].map(|s| num(&json[key][s]));
    assert_eq!(stats("edge_curvature"), [2.0, 8.0, -2.0, -0.75, 0.5]);
    assert_eq!(stats("face_curvature"), [4.0, 0.0, -2.0, -0.75, 0.5]);
    // The vertices' means: 1/6 twice, −2/3 twice, four zeros; the classic estimate's −2d_n/|d|²
    // with |d|² = 2 + h².
    let paper = stats("vertex_mean_curvature");
    assert_eq!(paper[..3], [8.0, 0.0, -2.0 / 3.0]);
    assert!((paper[3] + 0.125).abs() < 1e-15 && (paper[4] - 1.0 / 6.0).abs() < 1e-15);
    let classic = stats("vertex_classic_mean_curvature");
    assert!((classic[2] + 4.0 / 9.0).abs() < 1e-15, "{classic:?}");
    assert!((classic[4] - 16.0 / 99.0).abs() < 1e-15, "{classic:?}");
    // HK is undefined on a boundary, so its classes are all flat.
    assert_eq!(stats("hk_mean_curvature")[..2], [0.0, 8.0]);
    assert_eq!(json["hk_classes"]["flat"].as_u64(), Some(4));
    for (key, n) in [
        ("components", 2),
        ("patches", 2),
        ("boundary_loops", 2),
        ("boundary_edges", 8),
        ("undefined_edges", 8),
        ("euler_characteristic", 2),
        ("normal_fallbacks", 0),
    ] {
        assert_eq!(json[key].as_u64(), Some(n), "{key}");
    }
    assert!(json["signed_volume"].is_null(), "open, so no volume");
    assert_eq!(json["closed"], false);
    let reasons = json["normal_fallback_reasons"]
        .as_object()
        .expect("reasons");
    assert_eq!(reasons.len(), 4);
    assert!(
        reasons.values().all(|n| n.as_u64() == Some(0)),
        "{reasons:?}"
    );
}

/// `--segmented-ply` writes the mesh with the classes the faces CSV has, as the library's PLY
/// writer (whose layout `formats.rs` checks) writes them; and those classes are the torus's:
/// convex where its Gaussian curvature is clearly positive, saddle where clearly negative.
#[test]
fn segmented_ply_has_the_classes_of_the_faces_csv() {
    let torus = generate("torus", 20_000, "torus-ply.obj");
    let (f, ply) = (temp("ply-faces.csv"), temp("segmented.ply"));
    let out = meshseg(&[
        "analyze",
        s(&torus),
        "--faces-csv",
        s(&f),
        "--segmented-ply",
        s(&ply),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(&f).expect("CSV written");
    let classes: Vec<Class> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let name = l.split(',').nth(1).expect("class column");
            Class::ALL
                .into_iter()
                .find(|c| c.name() == name)
                .expect("a class")
        })
        .collect();
    let mesh = meshseg::io::load(&torus).expect("the OBJ loads").mesh;
    let (mut convex, mut saddle) = (0, 0);
    for (face, class) in mesh.faces().zip(&classes) {
        let centre = face
            .iter()
            .map(|&v| mesh.positions()[v as usize])
            .sum::<glam::DVec3>()
            / face.len() as f64;
        let k = meshseg::shapes::exact_at(meshseg::shapes::Shape::Torus, centre).gaussian;
        if k > 0.3 {
            assert_eq!(*class, Class::Convex, "K = {k}");
            convex += 1;
        } else if k < -0.3 {
            assert!(class.is_saddle(), "K = {k}: {class:?}");
            saddle += 1;
        }
    }
    assert!(convex > 5000 && saddle > 3000, "{convex} {saddle}");
    let topo = Topology::build(&mesh);
    let seg = analysis::run(&mesh, &topo, Settings::default()).segment(&topo, 0.0);
    assert_eq!(seg.classes, classes);
    let mut expected = Vec::new();
    meshseg::io::write_segmented_ply(&mesh, &classes, &seg.patch_of_face, &mut expected)
        .expect("in memory");
    assert!(std::fs::read(&ply).expect("PLY written") == expected);
}

/// Two cubes apart, of sides 1 and 2: every face convex, one patch each, with the area and
/// centre of each cube, and curvature halved on the larger one (curvature goes as 1/length).
#[test]
fn patches_csv_of_two_cubes() {
    let mut obj = String::new();
    for (side, x) in [(1.0, 0.0), (2.0, 5.0)] {
        for i in 0..8 {
            let c = |bit: u32| side * f64::from((i >> bit) & 1);
            obj += &format!("v {} {} {}\n", x + c(0), c(1), c(2));
        }
    }
    for base in [0, 8] {
        for f in common::CUBE_QUADS {
            let f = f.map(|v| (v + base + 1).to_string());
            obj += &format!("f {}\n", f.join(" "));
        }
    }
    let (mesh, csv) = (temp("two-cubes.obj"), temp("two-cubes-patches.csv"));
    std::fs::write(&mesh, obj).expect("write");
    let out = meshseg(&["analyze", s(&mesh), "--json", "--patches-csv", s(&csv)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["patches"].as_u64(), Some(2));
    // Their size: 6 + 24 of area, from (0, 0, 0) to (7, 2, 2).
    assert_eq!(json["surface_area"].as_f64(), Some(30.0));
    assert_eq!(
        json["bounding_box"]["min"],
        serde_json::json!([0.0, 0.0, 0.0])
    );
    assert_eq!(
        json["bounding_box"]["max"],
        serde_json::json!([7.0, 2.0, 2.0])
    );
    let table = std::fs::read_to_string(&csv).expect("CSV written");
    let mut lines = table.lines();
    assert_eq!(
        lines.next(),
        Some("patch,class,faces,area,curvature,cx,cy,cz")
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    let num = |r: &[String], i: usize| -> f64 { r[i].parse().expect("a number") };
    for (r, (id, area, centre)) in rows
        .iter()
        .zip([(0, 6.0, [0.5; 3]), (1, 24.0, [6.0, 1.0, 1.0])])
    {
        assert_eq!(r[..3], [id.to_string(), "convex".into(), "6".into()]);
        assert!((num(r, 3) - area).abs() < 1e-12, "{r:?}");
        for (axis, c) in centre.iter().enumerate() {
            assert!((num(r, 5 + axis) - c).abs() < 1e-12, "{r:?}");
        }
    }
    // Each edge of a cube of side s folds 90°: C − 2M + D = s(0, 1, 1) and D − C = s(0, −1, 1),
    // so κ(M) = 4·2s² / (√2 s)³ = 2√2 / s, and nM = nE by symmetry.
    let (k1, k2) = (num(&rows[0], 4), num(&rows[1], 4));
    let root2 = std::f64::consts::SQRT_2;
    assert!((k1 - 2.0 * root2).abs() < 1e-12, "{k1}");
    assert!((k2 - root2).abs() < 1e-12, "{k2}");
}

/// Several files: one report (or JSON line) each, in order; a bad one named on stderr (and in
/// its JSON line) while the others are analysed, and exit 1; outputs per file through `{stem}`.
#[test]
fn several_files_in_one_run() {
    let sphere = generate("sphere", 500, "batch-sphere.obj");
    let torus = generate("torus", 800, "batch-torus.obj");
    let bad = temp("batch-bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n").expect("write");
    let files = [s(&sphere), s(&bad), s(&torus)];
    let faces_csv = temp("{stem}-faces.csv");

    let mut args = vec!["analyze"];
    args.extend(files);
    args.extend(["--json", "--faces-csv", s(&faces_csv)]);
    let out = meshseg(&args);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("batch-bad.off: line 4"), "{err}");
    assert!(
        err.contains("error: 1 of 3 files could not be analysed"),
        "{err}"
    );
    let lines: Vec<serde_json::Value> = text(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON object per line"))
        .collect();
    assert_eq!(lines.len(), 3);
    // The bad file has its line too, with the error stderr gives.
    assert_eq!(lines[1]["file"].as_str(), Some(s(&bad)));
    let error = lines[1]["error"].as_str().expect("an error");
    assert!(
        error.contains("batch-bad.off: line 4") && err.contains(error),
        "{error}"
    );
    for (v, (file, genus)) in [&lines[0], &lines[2]]
        .into_iter()
        .zip([(&sphere, 0), (&torus, 1)])
    {
        assert_eq!(v["file"].as_str(), Some(s(file)));
        assert_eq!(v["genus"].as_u64(), Some(genus));
        let stem = file.file_stem().expect("a stem").to_string_lossy();
        let csv = std::fs::read_to_string(temp(&format!("{stem}-faces.csv"))).expect("CSV");
        assert_eq!(Some(csv.lines().count() as u64 - 1), v["faces"].as_u64());
    }
    assert!(!temp("batch-bad-faces.csv").exists());

    let out = meshseg(&["analyze", s(&sphere), s(&torus)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    let reports: Vec<&str> = report.split("\n\n").collect();
    assert_eq!(reports.len(), 2, "{report}");
    assert!(reports[0].starts_with("file        ") && reports[0].contains("batch-sphere.obj"));
    assert!(reports[1].starts_with("file        ") && reports[1].contains("batch-torus.obj"));

    // Outputs that several files would share are bad usage.
    let elsewhere = temp("other");
    std::fs::create_dir_all(&elsewhere).expect("dir");
    let twin = elsewhere.join("batch-sphere.obj");
    std::fs::copy(&sphere, &twin).expect("copy");
    let plain = temp("all-faces.csv");
    for (args, message) in [
        (
            vec!["analyze", s(&sphere), s(&torus), "--edges-csv", s(&plain)],
            "--edges-csv",
        ),
        (
            vec![
                "analyze",
                s(&sphere),
                s(&twin),
                "--faces-csv",
                s(&faces_csv),
            ],
            "the same stem",
        ),
    ] {
        let out = meshseg(&args);
        assert_eq!(out.status.code(), Some(2));
        assert!(text(&out.stderr).contains(message), "{}", text(&out.stderr));
    }
    assert!(!plain.exists());
}

/// Small files are analysed side by side (as many as there are threads), and what comes out is
/// what one file after another gives: the same lines in the same order, timings aside.
#[test]
fn small_files_side_by_side_give_the_same_lines() {
    let shapes = [
        "sphere",
        "torus",
        "ellipsoid",
        "saddle",
        "cylinder",
        "torus",
    ];
    let files: Vec<PathBuf> = shapes
        .iter()
        .enumerate()
        .map(|(i, shape)| generate(shape, 500 + 100 * i, &format!("side-{i}.obj")))
        .collect();
    let lines = |threads: &str| {
        let mut args = vec!["analyze", "--json"];
        args.extend(files.iter().map(|f| s(f)));
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(&args)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .expect("the binary runs");
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        text(&out.stdout)
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).expect("JSON");
                let object = v.as_object_mut().expect("an object");
                object.remove("timings_ms");
                object.remove("wall_ms");
                v
            })
            .collect::<Vec<_>>()
    };
    let (one, four) = (lines("1"), lines("4"));
    assert_eq!(one, four);
    let order: Vec<&str> = four.iter().filter_map(|v| v["file"].as_str()).collect();
    assert_eq!(order, files.iter().map(|f| s(f)).collect::<Vec<_>>());
}

/// The `file` of each JSON line of `out`'s stdout.
fn files_of_lines(out: &Output) -> Vec<String> {
    text(&out.stdout)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON object per line");
            v["file"].as_str().expect("a file").to_string()
        })
        .collect()
}

/// A folder stands for the mesh files in it, in order of name; one without any is bad input
/// named in the error.
#[test]
fn a_folder_is_its_mesh_files() {
    let dir = temp("folder");
    fresh_dir(&dir);
    let sphere = generate("sphere", 300, "folder/b-sphere.obj");
    let torus = generate("torus", 400, "folder/a-torus.obj");
    std::fs::write(dir.join("readme.txt"), "not a mesh").expect("write");
    let out = meshseg(&["analyze", s(&dir), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(files_of_lines(&out), [s(&torus), s(&sphere)]);
    // Two files now, so an output needs {stem}.
    let plain = temp("folder-faces.csv");
    let out = meshseg(&["analyze", s(&dir), "--faces-csv", s(&plain)]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));

    let empty = temp("no-meshes");
    fresh_dir(&empty);
    let out = meshseg(&["analyze", s(&empty)]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.starts_with(&format!(
            "error: {}: no mesh file in this folder",
            s(&empty)
        )),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    // Among other arguments (`dataset/*/` with one class folder empty), the empty folder is a
    // failed item: named, given its JSON line, and the files around it are analysed.
    let out = meshseg(&["analyze", s(&sphere), s(&empty), s(&torus), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let lines: Vec<serde_json::Value> = text(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON object per line"))
        .collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1]["file"].as_str(), Some(s(&empty)));
    let says = lines[1]["error"].as_str().expect("an error");
    assert!(says.contains("no mesh file in this folder"), "{says}");
    for (line, file) in [(&lines[0], &sphere), (&lines[2], &torus)] {
        assert_eq!(line["file"].as_str(), Some(s(file)));
        assert!(line["faces"].as_u64().is_some(), "{line}");
    }
    let err = text(&out.stderr);
    assert!(
        err.ends_with("error: 1 of 3 files could not be analysed\n"),
        "{err}"
    );
    // It counts as an item for `{stem}`, as a bad file would.
    let out = meshseg(&["analyze", s(&empty), s(&torus), "--faces-csv", s(&plain)]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("needs {stem}"));
    // Alone, `render` names it before looking for an adapter (with none, it said that).
    #[cfg(feature = "render")]
    {
        let png = temp("no-meshes.png");
        let out = render_without_an_adapter(&[s(&empty), "--out", s(&png)]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("no mesh file in this folder"), "{err}");
    }
}

/// A batch that writes its segmented PLYs into the folder it reads finds them there when run
/// again: each is the output of the mesh beside it, so it is left out of the inputs (and
/// said so) rather than read while it is overwritten; named as an argument, or as its own
/// output, it is still bad usage.
#[test]
fn a_folder_rerun_leaves_out_its_own_outputs() {
    let dir = temp("rerun");
    fresh_dir(&dir);
    let sphere = generate("sphere", 300, "rerun/b.obj");
    let torus = generate("torus", 400, "rerun/a.obj");
    let ply = format!("{}/{{stem}}-seg.ply", s(&dir));
    let csv = format!("{}/{{stem}}.csv", s(&dir));
    let run = || {
        meshseg(&[
            "analyze",
            s(&dir),
            "--json",
            "--segmented-ply",
            &ply,
            "--faces-csv",
            &csv,
        ])
    };
    let first = run();
    assert_eq!(first.status.code(), Some(0), "{}", text(&first.stderr));
    assert!(
        !text(&first.stderr).contains("note"),
        "{}",
        text(&first.stderr)
    );
    let (a_seg, b_seg) = (dir.join("a-seg.ply"), dir.join("b-seg.ply"));
    let written = std::fs::read(&a_seg).expect("the PLY");
    std::fs::write(&a_seg, b"stale").expect("write");
    let again = run();
    assert_eq!(again.status.code(), Some(0), "{}", text(&again.stderr));
    assert_eq!(files_of_lines(&again), [s(&torus), s(&sphere)]);
    assert_eq!(
        text(&again.stderr).trim_end(),
        format!(
            "note: left out 2 files of the folders, which this run writes; the first: {} \
             (--segmented-ply of {})",
            s(&a_seg),
            s(&torus)
        )
    );
    assert_eq!(
        std::fs::read(&a_seg).expect("the PLY"),
        written,
        "written anew"
    );
    // One left out is named alone.
    std::fs::remove_file(&a_seg).expect("remove");
    let once = run();
    assert_eq!(
        text(&once.stderr).trim_end(),
        format!(
            "note: left out {}, which this run writes (--segmented-ply of {})",
            s(&b_seg),
            s(&sphere)
        )
    );
    // Named as an argument, it is an input the run would overwrite.
    let named = meshseg(&["analyze", s(&dir), s(&b_seg), "--segmented-ply", &ply]);
    assert_eq!(named.status.code(), Some(2), "{}", text(&named.stderr));
    assert!(text(&named.stderr).contains("which it would overwrite"));
    // Nor one that is its own output as well as another file's, whichever comes first: it
    // would be read and overwritten.
    let both = temp("rerun-both");
    fresh_dir(&both);
    let sphere_mesh = meshseg::io::load(&sphere).expect("loads").mesh;
    let stl = both.join("part.stl");
    std::fs::write(&stl, common::binary_stl(&sphere_mesh)).expect("write");
    let part_ply = both.join("part.ply");
    let out = meshseg(&["analyze", s(&stl), "--segmented-ply", s(&part_ply)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let kept = std::fs::read(&part_ply).expect("the PLY");
    let template = format!("{}/{{stem}}.ply", s(&both));
    let out = meshseg(&["analyze", s(&both), "--segmented-ply", &template]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let says = format!(
        "that is the input {}, which it would overwrite",
        s(&part_ply)
    );
    assert!(text(&out.stderr).contains(&says), "{}", text(&out.stderr));
    assert_eq!(std::fs::read(&part_ply).expect("the PLY"), kept);
    // A file listed from the folder that is its own output is not left out either.
    let own = format!("{}/{{stem}}.ply", s(&dir));
    let itself = meshseg(&["analyze", s(&dir), "--segmented-ply", &own]);
    assert_eq!(itself.status.code(), Some(2), "{}", text(&itself.stderr));
    let says = format!("that is the input {}, which it would overwrite", s(&a_seg));
    assert!(
        text(&itself.stderr).contains(&says),
        "{}",
        text(&itself.stderr)
    );
}

/// `--hk-eps-k` and `--hk-eps-h` set the HK baseline's thresholds: on the torus (K within
/// ±4.2, H from 0.42 to 1.61) εK = 6 leaves no saddle and εH = 0.3 makes every face convex; the
/// JSON and the report say which thresholds they used.
#[test]
fn hk_thresholds_are_options() {
    let torus = generate("torus", 4000, "hk-torus.obj");
    let args = ["analyze", s(&torus), "--hk-eps-k", "6", "--hk-eps-h", "0.3"];
    let out = meshseg(&[&args[..], &["--json"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["hk_classes"]["convex"], v["faces"]);
    assert_eq!(
        v["hk_thresholds"],
        serde_json::json!({"eps_k": 6.0, "eps_h": 0.3})
    );
    let plain = meshseg(&["analyze", s(&torus), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&plain.stdout).expect("JSON");
    assert!(v["hk_classes"]["saddle_convex"].as_u64() > Some(1000));
    let report = text(&meshseg(&args).stdout);
    assert!(report.contains("εK = 6, εH = 0.3)"), "{report}");
    assert!(report.contains("100.0% by HK"), "{report}");
    // Far from 1 they are written as the report's other numbers are, not in 30 digits.
    let args = ["analyze", s(&torus), "--tau", "1e-30", "--hk-eps-k", "1e25"];
    let report = text(&meshseg(&args).stdout);
    assert!(report.contains("(tau = 1e-30;"), "{report}");
    assert!(report.contains("εK = 1e25, εH = 0)"), "{report}");
}

/// `--orient`: an inside-out sphere is all concave as stored, all convex turned outward (and
/// says it was flipped); `flip` turns any mesh; `outward` leaves an outward or open mesh alone.
#[test]
fn orient_turns_an_inside_out_mesh() {
    let sphere = generate("sphere", 500, "orient-sphere.obj");
    let mesh = meshseg::io::load(&sphere).expect("the OBJ loads").mesh;
    let inside_out = temp("orient-inside-out.obj");
    let mut bytes = Vec::new();
    meshseg::io::write_obj(&mesh.flipped(), &mut bytes).expect("in memory");
    std::fs::write(&inside_out, bytes).expect("write");
    let saddle = generate("saddle", 200, "orient-saddle.obj");
    let json = |file: &Path, orient: &str| -> serde_json::Value {
        let out = meshseg(&["analyze", s(file), "--json", "--orient", orient]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("JSON")
    };
    let faces = Some(mesh.face_count() as u64);
    for (file, orient, flipped, class) in [
        (&inside_out, "as-stored", false, "concave"),
        (&inside_out, "outward", true, "convex"),
        (&inside_out, "flip", true, "convex"),
        (&sphere, "outward", false, "convex"),
        (&sphere, "flip", true, "concave"),
    ] {
        let v = json(file, orient);
        assert_eq!(v["flipped"].as_bool(), Some(flipped), "{orient}");
        assert_eq!(v["classes"][class].as_u64(), faces, "{orient}");
        assert_eq!(
            v["inside_out"].as_bool(),
            Some(class == "concave"),
            "{orient}"
        );
    }
    let open = json(&saddle, "outward");
    assert_eq!(open["flipped"].as_bool(), Some(false));
    // As stored, the readable report warns, and says how to turn it.
    let out = meshseg(&["analyze", s(&inside_out)]);
    let report = text(&out.stdout);
    assert!(
        report.contains(
            "warning     the mesh is inside out (negative volume): convex and concave are \
             swapped (--orient outward turns it)"
        ),
        "{report}"
    );
    let out = meshseg(&["analyze", s(&inside_out), "--orient", "outward"]);
    let report = text(&out.stdout);
    assert!(
        report.contains("flipped     every face reversed"),
        "{report}"
    );
    assert!(!report.contains("inside out"), "{report}");
    let out = meshseg(&["analyze", s(&sphere), "--orient", "sideways"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("as-stored, flip, outward"));
}

/// The report's size line says which way an area leaves f64: a tetrahedron 1e200 across has
/// one past it, one 1e-200 across one below it (both said "past"), and the JSON has `null`.
#[test]
fn areas_past_and_below_f64_say_which() {
    for (scale, said) in [(1e200, "past"), (1e-200, "below")] {
        let v = |x: i32, y: i32, z: i32| {
            format!(
                "v {} {} {}\n",
                x as f64 * scale,
                y as f64 * scale,
                z as f64 * scale
            )
        };
        let obj = v(1, 1, 1)
            + &v(1, -1, -1)
            + &v(-1, 1, -1)
            + &v(-1, -1, 1)
            + "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";
        let file = temp(&format!("tetra-{scale}.obj"));
        std::fs::write(&file, obj).expect("write");
        let out = meshseg(&["analyze", s(&file)]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let report = text(&out.stdout);
        assert!(
            report.contains(&format!("; area {said} f64's range\n")),
            "{report}"
        );
        let out = meshseg(&["analyze", s(&file), "--json"]);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert!(json["surface_area"].is_null(), "{json}");
    }
}

#[test]
fn bad_input_exits_1_naming_the_file() {
    let missing = temp("no-such-file.obj");
    let out = meshseg(&["analyze", s(&missing)]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.starts_with("error: ") && err.contains("no-such-file.obj"),
        "{err}"
    );

    let bad = temp("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").expect("write");
    let out = meshseg(&["analyze", s(&bad), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("bad.obj: line 4:"), "{err}");
    assert!(out.stdout.is_empty());

    let unknown = temp("mesh.xyz");
    std::fs::write(&unknown, "1 2 3\n").expect("write");
    let out = meshseg(&["analyze", s(&unknown)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("unknown extension"));
}

// An ASCII STL tetrahedron with a sliver facet (two corners at one position): an error with
// the option that gets past it, which drops the facet and counts it in both reports.
#[test]
fn collapsed_facets_are_named_and_dropped_on_request() {
    let stl = temp("sliver.stl");
    let mut text_stl = String::from("solid s\n");
    for t in [
        ["0 0 0", "0 1 0", "1 0 0"],
        ["0 0 0", "1 0 0", "0 0 1"],
        ["1 0 0", "1 0 0", "0 1 0"],
        ["0 0 0", "0 0 1", "0 1 0"],
        ["1 0 0", "0 1 0", "0 0 1"],
    ] {
        text_stl.push_str("facet normal 0 0 0\nouter loop\n");
        for v in t {
            text_stl.push_str(&format!("vertex {v}\n"));
        }
        text_stl.push_str("endloop\nendfacet\n");
    }
    text_stl.push_str("endsolid s\n");
    std::fs::write(&stl, text_stl).expect("write");

    let out = meshseg(&["analyze", s(&stl)]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.starts_with("error: ") && err.contains("sliver.stl: line 16: facet has two corners"),
        "{err}"
    );
    assert!(
        err.ends_with("\nhint: --drop-collapsed leaves such faces out (the report counts them)\n"),
        "{err}"
    );
    // `render` has no report to count them in.
    if cfg!(feature = "render") {
        let png = temp("sliver.png").display().to_string();
        let err = text(&meshseg(&["render", s(&stl), "--out", &png]).stderr);
        assert!(
            err.ends_with("\nhint: --drop-collapsed leaves such faces out\n"),
            "{err}"
        );
    }
    // Dropping every face says so.
    let only = temp("only-slivers.obj");
    std::fs::write(&only, "v 0 0 0\nv 1 0 0\nf 1 2 2\nf 2 1 1\n").expect("write");
    let err = text(&meshseg(&["analyze", s(&only), "--drop-collapsed"]).stderr);
    assert!(
        err.contains(
            "the mesh has no faces left: each of its 2 faces has fewer than 3 distinct \
             vertices, and was left out"
        ),
        "{err}"
    );

    let out = meshseg(&["analyze", s(&stl), "--drop-collapsed", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["dropped_facets"], 1);
    assert_eq!(v["faces"], 4);
    assert_eq!(v["classes"]["convex"], 4, "{v}");
    let out = meshseg(&["analyze", s(&stl), "--drop-collapsed"]);
    assert!(
        text(&out.stdout).contains("\ndropped     1 face with fewer than 3 distinct vertices"),
        "{}",
        text(&out.stdout)
    );
    // A file without slivers has nothing to drop, and no line says so.
    let sphere = generate("sphere", 200, "no-slivers.obj");
    let out = meshseg(&["analyze", s(&sphere), "--drop-collapsed", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["dropped_facets"], 0);
    let out = meshseg(&["analyze", s(&sphere)]);
    assert!(!text(&out.stdout).contains("dropped"));
}

/// The report's faces line names six arities, and past that sums the faces of five corners
/// and more (one of 1500 arities was a line of 100 KB); the JSON lists every arity.
#[test]
fn many_arities_are_summed_in_the_report() {
    // A regular polygon of each count of corners, each in a plane of its own.
    let polygons = |counts: &[usize]| {
        let mut obj = String::new();
        let mut first = 1;
        for (z, &k) in counts.iter().enumerate() {
            for i in 0..k {
                let t = i as f64 * std::f64::consts::TAU / k as f64;
                obj += &format!("v {} {} {z}\n", t.cos(), t.sin());
            }
            let face: Vec<String> = (first..first + k).map(|v| v.to_string()).collect();
            obj += &format!("f {}\n", face.join(" "));
            first += k;
        }
        obj
    };
    for (counts, says) in [
        (
            &[3, 4, 5, 5, 6, 7, 8][..],
            "faces       7 (1 triangle, 1 quad, 2 5-gons, 1 6-gon, 1 7-gon, 1 8-gon; 0",
        ),
        (
            &[3, 3, 5, 6, 7, 8, 9, 12, 12],
            "faces       9 (2 triangles, 7 of 5 to 12 corners; 0 degenerate)",
        ),
    ] {
        let obj = temp("arities.obj");
        std::fs::write(&obj, polygons(counts)).expect("write");
        let report = text(&meshseg(&["analyze", s(&obj)]).stdout);
        assert!(report.contains(says), "{report}");
        let out = meshseg(&["analyze", s(&obj), "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
        let arities = v["faces_by_arity"].as_object().map(|m| m.len());
        let mut distinct = counts.to_vec();
        distinct.dedup();
        assert_eq!(arities, Some(distinct.len()), "{v}");
    }
}

// A quad that lists a vertex twice in a row is read as the triangle it draws, and both reports
// say that a face was changed; a count of one reads in the singular.
#[test]
fn faces_repeating_a_vertex_are_counted() {
    let obj = temp("repeat.obj");
    let quad = "v 5 0 0\nv 6 0 0\nv 6 1 0\nv 5 1 0\nf 5 6 7 8\n";
    std::fs::write(
        &obj,
        format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 2 3\nf 2 4 3\n{quad}"),
    )
    .expect("write");
    let out = meshseg(&["analyze", s(&obj)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    assert!(
        report.contains(
            "\nfaces       3 (2 triangles, 1 quad; 0 degenerate; 1 listing a vertex twice in a \
             row, kept once)\n"
        ),
        "{report}"
    );
    let out = meshseg(&["analyze", s(&obj), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["collapsed_faces"], 1);
    assert_eq!(v["faces_by_arity"]["3"], 2, "{v}");
    let sphere = generate("sphere", 200, "no-repeats.obj");
    let out = meshseg(&["analyze", s(&sphere)]);
    assert!(!text(&out.stdout).contains("twice in a row"));
}

#[test]
fn bad_usage_exits_2() {
    let sphere = generate("sphere", 100, "usage.obj");
    for args in [
        vec!["analyze", s(&sphere), "--tau", "-1"],
        vec!["analyze", s(&sphere), "--tau", "nan"],
        vec!["analyze", s(&sphere), "--normals", "magic"],
        vec!["analyze", s(&sphere), "--curvature", "gauss"],
        vec!["analyze"],
        vec!["generate", "cube", "--out", "x.obj"],
        vec!["generate", "sphere", "--out", "x.obj", "--jitter", "0.7"],
        vec!["analyze", s(&sphere), "--frobnicate"],
        vec!["analyze", s(&sphere), "--hk-eps-k", "-1"],
        vec!["analyze", s(&sphere), "--hk-eps-h", "inf"],
    ] {
        let out = meshseg(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            text(&out.stderr)
        );
    }
    // A negative number reaches the option's own check, which says what the range is.
    for (args, range) in [
        (vec!["analyze", s(&sphere), "--tau", "-1"], "≥ 0"),
        (
            vec!["generate", "torus", "--out", "x.obj", "--noise", "-1"],
            "from 0 to 1000000",
        ),
        // Past it the noise was quietly clamped.
        (
            vec!["generate", "torus", "--out", "x.obj", "--noise", "2e6"],
            "from 0 to 1000000",
        ),
        (
            vec!["generate", "torus", "--out", "x.obj", "--jitter", "-0.1"],
            "[0, 0.49]",
        ),
        (
            vec!["generate", "torus", "--out", "x.obj", "--faces", "-5"],
            "from 1 to 268435456",
        ),
        (
            vec!["generate", "torus", "--out", "x.obj", "--seed", "-5"],
            "a whole number from 0 to 18446744073709551615",
        ),
        // Spelled with a second `-` or a leading `.`, clap took them for options.
        (vec!["analyze", s(&sphere), "--tau", "-1e-3"], "≥ 0"),
        (vec!["analyze", s(&sphere), "--hk-eps-k", "-inf"], "≥ 0"),
        (vec!["analyze", s(&sphere), "--tau", "-.5"], "≥ 0"),
        // An output named with a leading `-` is told how to write it: clap's tip, `-- -x`,
        // made it a FILE.
        (
            vec!["analyze", s(&sphere), "--faces-csv", "-x.csv"],
            "'-x.csv' after --faces-csv is read as options; a file whose name begins with '-' \
             is written --faces-csv=-x.csv or --faces-csv ./-x.csv",
        ),
        (
            vec!["generate", "torus", "--out", "--x.obj"],
            "is written --out=--x.obj or --out ./--x.obj",
        ),
    ] {
        let err = text(&meshseg(&args).stderr);
        assert!(err.contains(range), "{args:?}: {err}");
    }
    // A size outside the range is told the range in every spelling (clap took `-1x5` for an
    // option; a side past i64 was "not a size").
    if cfg!(feature = "render") {
        let png = temp("never.png").display().to_string();
        for size in [
            ["--size", "-1x5"],
            ["--size", "5x-1"],
            ["--size=-1x5", ""],
            ["--size", "99999999999999999999x5"],
            ["--size", "5x-99999999999999999999"],
        ] {
            let mut args = vec!["render", s(&sphere), "--out", &png];
            args.extend(size.iter().filter(|a| !a.is_empty()));
            let out = meshseg(&args);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains("width and height must be between 1 and 16384"),
                "{args:?}: {err}"
            );
        }
        // What is no pair of whole numbers is not a size.
        for size in ["5x", "x5", "5.5x3", "5x3x2", "5 x 3", "+x5"] {
            let out = meshseg(&["render", s(&sphere), "--out", &png, "--size", size]);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{size}: {err}");
            assert!(err.contains("is not a size like 1280x960"), "{size}: {err}");
        }
    }
    // An output named for another format than it gets: meshseg could not read its own PLY of
    // OBJ text back.
    let named = |name: &str| temp(name).to_string_lossy().into_owned();
    let (ply, obj, jpg, csv_png, ply_csv, obj_png, png_csv) = (
        named("misnamed.PLY"),
        named("misnamed.obj"),
        named("misnamed.jpg"),
        named("misnamed-faces.png"),
        named("misnamed-mesh.csv"),
        named("misnamed-sphere.png"),
        named("misnamed-view.csv"),
    );
    // Each output's name is checked against every format an output could be: a table and an
    // image too, not only meshes.
    let mut misnamed = vec![
        (
            vec!["generate", "sphere", "--out", &ply],
            "this writes OBJ, not .PLY; name the file .obj",
        ),
        (
            vec!["generate", "sphere", "--out", &obj_png],
            "this writes OBJ, not .png; name the file .obj",
        ),
        (
            vec!["analyze", s(&sphere), "--segmented-ply", &obj],
            "this writes PLY, not .obj; name the file .ply",
        ),
        (
            vec!["analyze", s(&sphere), "--segmented-ply", &ply_csv],
            "this writes PLY, not .csv; name the file .ply",
        ),
        (
            vec!["analyze", s(&sphere), "--faces-csv", &csv_png],
            "this writes CSV, not .png; name the file .csv",
        ),
    ];
    if cfg!(feature = "render") {
        misnamed.push((
            vec!["render", s(&sphere), "--out", &jpg],
            "this writes PNG, not .jpg; name the file .png",
        ));
        misnamed.push((
            vec!["render", s(&sphere), "--out", &png_csv],
            "this writes PNG, not .csv; name the file .png",
        ));
    }
    // A `{stem}` brings the input's inner extension along: `x.stl.obj`'s is `x.stl`.
    let inner = named("misnamed.stl.obj");
    std::fs::copy(&sphere, &inner).expect("copied");
    let stem_out = named("{stem}");
    misnamed.push((
        vec!["analyze", &inner, "--faces-csv", &stem_out],
        "misnamed.stl: this writes CSV, not .stl; name the file .csv",
    ));
    if cfg!(feature = "render") {
        misnamed.push((
            vec!["render", &inner, "--out", &stem_out],
            "misnamed.stl: this writes PNG, not .stl; name the file .png",
        ));
    }
    for (args, message) in misnamed {
        let out = meshseg(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
    assert!(
        ![ply, obj, jpg, csv_png, ply_csv, obj_png, png_csv]
            .iter()
            .chain([&named("misnamed.stl")])
            .any(|p| Path::new(p).exists())
    );
    // A name of no format is taken as it is.
    let txt = named("faces.txt");
    let out = meshseg(&["analyze", s(&sphere), "--faces-csv", &txt]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    // A missing value is told so, not taken from the next option.
    let args = ["generate", "sphere", "--faces", "--out", "x.obj"];
    let err = text(&meshseg(&args).stderr);
    assert!(err.contains("a value is required for '--faces"), "{err}");
    for jitter in ["-1e-3", "-.5"] {
        let args = ["generate", "torus", "--out", "x.obj", "--jitter", jitter];
        let err = text(&meshseg(&args).stderr);
        assert!(err.contains("[0, 0.49]"), "{jitter}: {err}");
    }
    // Refused at once, where building five billion faces would run for minutes first, past
    // the generator's 2^28, where it built fewer than asked, and at 0, where it built more.
    for faces in ["5000000000", "268435457", "0"] {
        let args = ["generate", "torus", "--out", "x.obj", "--faces", faces];
        let out = meshseg(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{faces}: {err}");
        assert!(err.contains("from 1 to 268435456"), "{faces}: {err}");
    }
    // A misspelt command is not a file for the viewer to open, with options after it too
    // (they were named as what was wrong); a misspelt option of a real command is still that.
    for args in [
        vec!["analyz", s(&sphere)],
        vec!["analyz", s(&sphere), "--json"],
    ] {
        let out = meshseg(&args);
        assert_eq!(out.status.code(), Some(2));
        let err = text(&out.stderr);
        assert!(
            err.contains("'analyz' is neither a file nor a command (analyze, "),
            "{args:?}: {err}"
        );
    }
    for args in [
        vec!["analyze", s(&sphere), "--jsn"],
        vec!["analyse", s(&sphere), "--jsn"],
        vec!["--jsn", s(&sphere)],
    ] {
        let err = text(&meshseg(&args).stderr);
        assert!(
            err.contains("unexpected argument '--jsn'"),
            "{args:?}: {err}"
        );
    }
}

/// Two outputs that are one file, or an output that is an input, are bad usage, for one file
/// as for several: before, the tables went into one file interleaved, or over the mesh.
#[test]
fn outputs_that_collide_or_overwrite_an_input_are_bad_usage() {
    let sphere = generate("sphere", 100, "collide.obj");
    let original = std::fs::read(&sphere).expect("the mesh");
    let csv = temp("collide.csv");
    // The same file by way of its folder's parent.
    let dir = csv.parent().expect("a folder");
    let spelled_otherwise = dir
        .join("..")
        .join(dir.file_name().expect("a name"))
        .join("collide.csv");
    let stems = s(&temp("{stem}-collide.csv")).to_string();
    let stems_short = s(&temp("{stem}.csv")).to_string();
    let twice = dir.join(".").join(sphere.file_name().expect("a name"));
    let near_name = temp("collide-collide.obj");
    std::fs::copy(&sphere, &near_name).expect("copy");
    // A hard link is the file under another name, which no resolving of the path finds.
    let linked = temp("collide-link.obj");
    let _ = std::fs::remove_file(&linked);
    std::fs::hard_link(&sphere, &linked).expect("a hard link");
    let linked_csv = temp("collide-link.csv");
    std::fs::write(&linked_csv, "kept").expect("write");
    let linked_csv_too = temp("collide-link-too.csv");
    let _ = std::fs::remove_file(&linked_csv_too);
    std::fs::hard_link(&linked_csv, &linked_csv_too).expect("a hard link");
    let cases = vec![
        (
            vec![
                "analyze",
                s(&sphere),
                "--faces-csv",
                s(&csv),
                "--edges-csv",
                s(&csv),
            ],
            "--faces-csv and --edges-csv both name",
        ),
        (
            vec![
                "analyze",
                s(&sphere),
                "--faces-csv",
                s(&csv),
                "--vertices-csv",
                s(&spelled_otherwise),
            ],
            "--faces-csv and --vertices-csv both name",
        ),
        (
            vec!["analyze", s(&sphere), "--patches-csv", s(&sphere)],
            "that is the input",
        ),
        (
            vec!["analyze", s(&sphere), s(&sphere), "--faces-csv", &stems],
            "is given twice",
        ),
        (
            vec!["analyze", s(&sphere), s(&twice), "--faces-csv", &stems],
            "are one file",
        ),
        // `x` writes its faces to x-collide.csv, `x-collide` its edges to the same file.
        (
            vec![
                "analyze",
                s(&sphere),
                s(&near_name),
                "--faces-csv",
                &stems,
                "--edges-csv",
                &stems_short,
            ],
            "--faces-csv of",
        ),
    ];
    // Files are told apart by their inodes on Unix.
    let links = [
        (
            vec!["analyze", s(&sphere), "--patches-csv", s(&linked)],
            "that is the input",
        ),
        (
            vec![
                "analyze",
                s(&sphere),
                "--faces-csv",
                s(&linked_csv),
                "--edges-csv",
                s(&linked_csv_too),
            ],
            "--faces-csv and --edges-csv both name",
        ),
    ]
    .into_iter()
    .filter(|_| cfg!(unix));
    // `render` is a command of the renderer's feature.
    let render = cfg!(feature = "render").then(|| {
        (
            vec!["render", s(&sphere), "--out", s(&sphere)],
            "that is the input",
        )
    });
    for (args, message) in cases.into_iter().chain(links).chain(render) {
        let out = meshseg(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
    // A folder is no file to write, nor is a file in a folder that does not exist: each
    // output failed once the analysis was done, with exit 1 (two outputs in one folder were
    // not even told to clash).
    let missing = dir.join("missing").join("faces.csv");
    let slash = format!("{}/", dir.join("missing").display());
    let in_a_file = sphere.join("faces.csv").display().to_string();
    let long_part = dir
        .join(format!("{}.csv", "a".repeat(300)))
        .display()
        .to_string();
    let long_path = format!("{}/x.csv", vec!["b".repeat(200); 22].join("/"));
    for (args, message) in [
        (
            vec![
                "analyze",
                s(&sphere),
                "--faces-csv",
                s(dir),
                "--edges-csv",
                s(dir),
            ],
            format!(
                "--faces-csv {}: that is a folder; name a file in it",
                dir.display()
            ),
        ),
        (
            vec!["generate", "sphere", "--out", s(dir)],
            format!(
                "--out {}: that is a folder; name a file in it",
                dir.display()
            ),
        ),
        (
            vec!["analyze", s(&sphere), "--faces-csv", &slash],
            format!("--faces-csv {slash}: that names a folder; name a file in it"),
        ),
        (
            vec!["analyze", s(&sphere), "--faces-csv", s(&missing)],
            format!(
                "--faces-csv {}: its folder {} does not exist",
                missing.display(),
                dir.join("missing").display()
            ),
        ),
        // A name too long for the file system, in one part or in all, failed after the work
        // (exit 1), or was told its folder did not exist.
        (
            vec!["analyze", s(&sphere), "--faces-csv", &long_part],
            format!("--faces-csv {long_part}: File name too long"),
        ),
        (
            vec!["analyze", s(&sphere), "--faces-csv", &long_path],
            format!("--faces-csv {long_path}: File name too long"),
        ),
        (
            vec!["analyze", s(&sphere), "--edges-csv", "edges.ply"],
            "--edges-csv edges.ply: this writes CSV, not .ply; name the file .csv".to_string(),
        ),
        // A file where a folder should be is told so: it was said not to exist.
        (
            vec!["analyze", s(&sphere), "--faces-csv", &in_a_file],
            format!(
                "--faces-csv {in_a_file}: {} is not a folder",
                sphere.display()
            ),
        ),
    ] {
        let out = meshseg(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&message), "{args:?}: {err}");
    }
    assert!(!Path::new("edges.ply").exists());
    // A dangling link names the file a write makes where it points: another output there was
    // lost (exit 0), and a missing folder or a loop failed after the work (exit 1).
    let links = temp("collide-links");
    fresh_dir(&links);
    let link = |name: &str, to: &str| {
        let at = links.join(name);
        std::os::unix::fs::symlink(to, &at).expect("a link");
        at.display().to_string()
    };
    let (to_faces, to_nowhere) = (
        link("to-faces.csv", "faces.csv"),
        link("gone.csv", "no/x.csv"),
    );
    let (loop_a, _) = (link("a.obj", "b.obj"), link("b.obj", "a.obj"));
    let faces = links.join("faces.csv").display().to_string();
    for (args, message) in [
        (
            vec![
                "analyze",
                s(&sphere),
                "--faces-csv",
                &faces,
                "--edges-csv",
                &to_faces,
            ],
            "--faces-csv and --edges-csv both name".to_string(),
        ),
        (
            vec!["analyze", s(&sphere), "--faces-csv", &to_nowhere],
            format!("its folder {} does not exist", links.join("no").display()),
        ),
        (
            vec!["generate", "sphere", "--out", &loop_a],
            "its symbolic links go round in a loop".to_string(),
        ),
    ] {
        let out = meshseg(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&message), "{args:?}: {err}");
    }
    assert!(!links.join("faces.csv").exists());
    // The kernel's file systems make no file, though access(2) lets root write there: found
    // before the work (the table failed once the analysis was done, exit 1); a file that is
    // there is still written (standard error's, a regular file here, so that the check runs).
    if cfg!(target_os = "linux") {
        for (args, message) in [
            (
                vec!["analyze", s(&sphere), "--faces-csv", "/proc/faces.csv"],
                "--faces-csv /proc/faces.csv: its folder /proc takes no file: it is the kernel's \
                 proc file system",
            ),
            (
                vec!["generate", "sphere", "--out", "/sys/sphere.obj"],
                "--out /sys/sphere.obj: its folder /sys takes no file: it is the kernel's sysfs",
            ),
        ] {
            let out = meshseg(&args);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(message), "{args:?}: {err}");
        }
        let table = temp("collide-via-proc.csv");
        let status = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["analyze", s(&sphere), "--faces-csv", "/proc/self/fd/2"])
            .stdout(std::process::Stdio::null())
            .stderr(std::fs::File::create(&table).expect("a table"))
            .status()
            .expect("the binary runs");
        let written = std::fs::read_to_string(&table).expect("the table");
        assert_eq!(status.code(), Some(0), "{written}");
        assert!(written.starts_with("face,class,curvature\n"), "{written}");
    }
    // A folder or a file this process may not write is found before the work, as the system
    // says without anything opened (opening them to try showed a folder's watchers a write).
    // Root passes permissions, so there the binary runs as nobody, where `setpriv` makes it so.
    let root = unsafe { libc::geteuid() } == 0;
    let nobody = [
        "setpriv",
        "--reuid=65534",
        "--regid=65534",
        "--clear-groups",
        "--",
    ];
    let prefix: Option<&[&str]> = match root {
        false => Some(&[]),
        // Where nobody is a user here (a user namespace may map no such id).
        true => Command::new(nobody[0])
            .args(&nobody[1..])
            .arg("true")
            .output()
            .is_ok_and(|o| o.status.success())
            .then_some(&nobody[..]),
    };
    if prefix.is_none() {
        // Said, and a failure where CI asks for these checks.
        let required = std::env::var("MESHSEG_REQUIRE_PERMISSIONS").is_ok_and(|v| v == "1");
        eprintln!("permission checks skipped: root, and `setpriv` cannot run as nobody here");
        assert!(
            !required,
            "MESHSEG_REQUIRE_PERMISSIONS=1 but the checks cannot run"
        );
    }
    if let Some(prefix) = prefix {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path, m: u32| {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).expect("mode")
        };
        let shut = temp("collide-shut");
        fresh_dir(&shut);
        mode(&shut, 0o555);
        let kept = temp("collide-kept.csv");
        std::fs::write(&kept, "kept").expect("a table");
        mode(&kept, 0o444);
        let fixed = temp("collide-fixed.obj");
        std::fs::copy(&sphere, &fixed).expect("a mesh");
        mode(&fixed, 0o444);
        // A copy anyone may run: the build's folder may be closed to others.
        let binary = temp("collide-meshseg");
        std::fs::copy(env!("CARGO_BIN_EXE_meshseg"), &binary).expect("the binary");
        mode(&binary, 0o755);
        let in_shut = shut.join("faces.csv");
        let obj_in_shut = shut.join("sphere.obj");
        for (args, message) in [
            (
                vec!["analyze", s(&sphere), "--faces-csv", s(&in_shut)],
                format!("its folder {} takes no file: ", shut.display()),
            ),
            (
                vec!["analyze", s(&sphere), "--edges-csv", s(&kept)],
                "it cannot be written: ".to_string(),
            ),
            (
                vec!["generate", "sphere", "--out", s(&obj_in_shut)],
                "takes no file: ".to_string(),
            ),
            // An output that is the input is told so, though it cannot be written either.
            (
                vec!["analyze", s(&fixed), "--faces-csv", s(&fixed)],
                "that is the input".to_string(),
            ),
        ] {
            let mut command = match prefix.split_first() {
                Some((first, rest)) => {
                    let mut c = Command::new(first);
                    c.args(rest).arg(&binary);
                    c
                }
                None => Command::new(&binary),
            };
            let out = command.args(&args).output().expect("the binary runs");
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(&message), "{args:?}: {err}");
        }
        assert_eq!(std::fs::read(&kept).expect("the table"), b"kept");
        mode(&shut, 0o755);
    }
    // Standard output redirected to a file is that file: the report overwrote the table.
    let report = temp("collide-report.json");
    for output in [s(&report), "/dev/stdout"] {
        if !Path::new(output).exists() && output == "/dev/stdout" {
            continue;
        }
        let file = std::fs::File::create(&report).expect("the report's file");
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["analyze", s(&sphere), "--json", "--faces-csv", output])
            .stdout(file)
            .output()
            .expect("the binary runs");
        assert_eq!(out.status.code(), Some(2), "{output}");
        assert!(
            text(&out.stderr).contains("that is standard output, where the report goes"),
            "{}",
            text(&out.stderr)
        );
    }
    // Standard output redirected to the input (`>> sphere.obj`) would have had the report
    // written into the mesh, read or named as standard input alike.
    for args in [vec!["analyze", s(&sphere)], vec!["analyze", "-", "--json"]] {
        let appended = std::fs::OpenOptions::new()
            .append(true)
            .open(&sphere)
            .expect("the mesh");
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(&args)
            .stdin(std::fs::File::open(&sphere).expect("the mesh"))
            .stdout(appended)
            .output()
            .expect("the binary runs");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("standard output is "), "{args:?}: {err}");
    }
    assert!(!csv.exists());
    assert_eq!(std::fs::read(&sphere).expect("the mesh"), original);
    assert_eq!(std::fs::read(&linked_csv).expect("the table"), b"kept");
    // A device takes any number of writers.
    let null = "/dev/null";
    if Path::new(null).exists() {
        let args = [
            "analyze",
            s(&sphere),
            "--faces-csv",
            null,
            "--edges-csv",
            null,
        ];
        let out = meshseg(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        // With several files too: it needs no {stem}.
        let args = ["analyze", s(&sphere), s(&sphere), "--faces-csv", null];
        let out = meshseg(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    // Another device would get the files' tables interleaved.
    if Path::new("/dev/stderr").exists() {
        let args = [
            "analyze",
            s(&sphere),
            s(&sphere),
            "--faces-csv",
            "/dev/stderr",
        ];
        let out = meshseg(&args);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert!(text(&out.stderr).contains("needs {stem}"));
    }
}

/// A file name need not be UTF-8: `{stem}` keeps its bytes, so two names that differ only in
/// bytes that are not UTF-8 get outputs of their own (a lossy stem made them one file).
#[cfg(unix)]
#[test]
fn stems_keep_bytes_that_are_not_utf8() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let sphere = generate("sphere", 100, "bytes.obj");
    let dir = temp("bytes");
    fresh_dir(&dir);
    let names = [b"a\xff".as_slice(), b"a\xfe".as_slice()];
    let inputs: Vec<PathBuf> = names
        .iter()
        .map(|n| {
            let mut name = n.to_vec();
            name.extend_from_slice(b".obj");
            let p = dir.join(OsStr::from_bytes(&name));
            std::fs::copy(&sphere, &p).expect("copy");
            p
        })
        .collect();
    let template = dir.join("{stem}.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .arg("analyze")
        .args(&inputs)
        .arg("--faces-csv")
        .arg(&template)
        .output()
        .expect("the binary runs");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for n in names {
        let mut name = n.to_vec();
        name.extend_from_slice(b".csv");
        let csv = std::fs::read_to_string(dir.join(OsStr::from_bytes(&name))).expect("its CSV");
        assert_eq!(csv.lines().count(), 101, "a header and a row per face");
    }
}

/// A reader that stops early ends the run quietly with SIGPIPE's status, as `cat` does, not with
/// an error about stdout; and a stderr that cannot be written makes no panic (exit 101) of a
/// bad input's exit 1.
#[cfg(target_os = "linux")]
#[test]
fn closed_stdout_and_full_stderr() {
    let torus = generate("torus", 20000, "pipe.obj");
    // `args` run with a stdout closed before the run can have written to it: its status and
    // its stderr, less the Vulkan loader's complaint where XDG_RUNTIME_DIR is unset.
    let closed = |args: &[&str]| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the binary runs");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("it ends");
        let err = text(&out.stderr).replace(
            "error: XDG_RUNTIME_DIR is invalid or not set in the environment.\n",
            "",
        );
        (out.status.code(), err)
    };
    assert_eq!(
        closed(&["analyze", s(&torus), s(&torus), "--json"]),
        (Some(141), String::new())
    );
    // So does an output written through the pipe (`--faces-csv /dev/stdout | head`): it was an
    // error, exit 1; and the other outputs are written whole first.
    if Path::new("/dev/stdout").exists() {
        let edges = temp("pipe-edges.csv");
        let args = ["analyze", s(&torus), "--faces-csv", "/dev/stdout"];
        assert_eq!(
            closed(&[&args[..], &["--edges-csv", s(&edges), "--json"]].concat()),
            (Some(141), String::new())
        );
        let json = meshseg(&["analyze", s(&torus), "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
        let rows = std::fs::read_to_string(&edges).map(|t| t.lines().count());
        assert_eq!(rows.ok(), v["edges"].as_u64().map(|e| e as usize + 1));
        // Quietly too for generate's OBJ and render's PNG (the encoder's error hid the pipe's).
        let mut runs = vec![vec!["generate", "torus", "--faces", "20000"]];
        if cfg!(feature = "render") {
            runs.push(vec!["render", s(&torus), "--size", "640x480"]);
        }
        for args in runs {
            let run = closed(&[&args[..], &["--out", "/dev/stdout"]].concat());
            assert_eq!(run, (Some(141), String::new()), "{args:?}");
        }
        // Two tables written side by side into one pipe would interleave.
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["analyze", s(&torus), "--faces-csv", "/dev/stdout"])
            .args(["--edges-csv", "/dev/stdout"])
            .stdout(std::process::Stdio::piped())
            .output()
            .expect("the binary runs");
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert!(text(&out.stderr).contains("both name /dev/stdout"));
    }

    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full")
    };
    let status = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(["analyze", s(&temp("missing.obj"))])
        .stderr(full())
        .status()
        .expect("the binary runs");
    assert_eq!(status.code(), Some(1));
    // Help and the version that cannot be written are an error too (clap's exit passed over
    // it).
    for args in [&["--help"][..], &["--version"], &["analyze", "--help"]] {
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(args)
            .stdout(full())
            .output()
            .expect("the binary runs");
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert_eq!(
            text(&out.stderr),
            "error: standard output: No space left on device (os error 28)\n"
        );
    }
}

/// An output path of `-` is standard output, for one output of one file: what it writes there
/// is what the file would hold, the report is left out, and no file named `-` is made.
#[test]
fn a_dash_is_standard_output() {
    let torus = generate("torus", 2000, "dash.obj");
    let dir = temp("dash");
    fresh_dir(&dir);
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("the binary runs")
    };
    let mut cases = vec![
        ("analyze", "--faces-csv", "faces.csv"),
        ("analyze", "--edges-csv", "edges.csv"),
        ("analyze", "--vertices-csv", "vertices.csv"),
        ("analyze", "--patches-csv", "patches.csv"),
        ("analyze", "--segmented-ply", "seg.ply"),
        ("generate", "--out", "gen.obj"),
    ];
    if cfg!(feature = "render") {
        cases.push(("render", "--out", "pic.png"));
    }
    for (command, option, name) in cases {
        let input = match command {
            "generate" => "torus",
            _ => s(&torus),
        };
        let size: &[&str] = match command {
            "render" => &["--size", "64x48"],
            _ => &[],
        };
        let file = dir.join(name);
        let to_file = run(&[&[command, input, option, s(&file)], size].concat());
        assert_eq!(to_file.status.code(), Some(0), "{}", text(&to_file.stderr));
        let to_stdout = run(&[&[command, input, option, "-"], size].concat());
        assert_eq!(
            to_stdout.status.code(),
            Some(0),
            "{}",
            text(&to_stdout.stderr)
        );
        let written = std::fs::read(&file).expect("the output file");
        assert!(!written.is_empty(), "{option}");
        assert!(
            to_stdout.stdout == written,
            "{command} {option}: stdout is not the file"
        );
        let said = text(&to_stdout.stderr);
        if command != "analyze" {
            assert!(said.contains("wrote standard output ("), "{said}");
        }
        assert!(
            !dir.join("-").exists(),
            "{command} {option} made a file '-'"
        );
    }
    // Bad usage: the JSON would have nowhere to go, two outputs would interleave, and several
    // files' outputs would follow each other into one stream.
    for (args, says) in [
        (
            vec!["analyze", s(&torus), "--faces-csv", "-", "--json"],
            "--faces-csv - and --json: standard output takes one of them",
        ),
        (
            vec![
                "analyze",
                s(&torus),
                "--faces-csv",
                "-",
                "--patches-csv",
                "-",
            ],
            "--faces-csv and --patches-csv both name standard output",
        ),
        (
            vec!["analyze", s(&torus), s(&torus), "--edges-csv", "-"],
            "--edges-csv -: standard output takes one file's output",
        ),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(text(&out.stderr).contains(says), "{}", text(&out.stderr));
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // `/dev/stdout` beside `-` is the same stream, either way round.
    if Path::new("/dev/stdout").exists() {
        for (a, b) in [("-", "/dev/stdout"), ("/dev/stdout", "-")] {
            let out = run(&["analyze", s(&torus), "--faces-csv", a, "--vertices-csv", b]);
            assert_eq!(out.status.code(), Some(2), "{a} {b}: {}", text(&out.stderr));
            assert!(
                text(&out.stderr).contains("both name"),
                "{}",
                text(&out.stderr)
            );
        }
    }
    // A file whose stem is `-` has its output in `./-`, not on standard output.
    std::fs::copy(&torus, dir.join("-.obj")).expect("copy");
    let out = run(&["analyze", "./-.obj", s(&torus), "--faces-csv", "{stem}"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(!text(&out.stdout).contains("face,class"));
    let table = std::fs::read_to_string(dir.join("-")).expect("./-");
    assert!(table.starts_with("face,class,curvature\n"));
}

/// `-` as the input is standard input, its format told by its bytes: each format read so gives
/// the report the file gives (but for its name), errors are standard input's, its outputs'
/// `{stem}` is `stdin`, and it is read alone, never by the viewer.
#[test]
fn a_dash_input_is_standard_input() {
    let torus = generate("torus", 400, "stdin-torus.obj");
    let mesh = meshseg::io::load(&torus).expect("loads").mesh;
    let ply = temp("stdin-torus.ply");
    let out = meshseg(&["analyze", s(&torus), "--segmented-ply", s(&ply)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let mut off = Vec::new();
    meshseg::io::write_off(&mesh, &mut off).expect("in memory");
    let draco = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/torus-200-draco.glb");
    let inputs = [
        ("OBJ", torus.clone()),
        ("PLY", ply),
        ("OFF", common::temp_file("stdin.off", &off)),
        (
            "STL",
            common::temp_file("stdin.stl", &common::binary_stl(&mesh)),
        ),
        (
            "STL",
            common::temp_file("stdin-ascii.stl", &common::ascii_stl(&mesh)),
        ),
        (
            "glTF binary",
            common::temp_file("stdin.glb", &common::mesh_glb(&mesh)),
        ),
        ("glTF binary", draco),
    ];
    // `meshseg args < input`, in folder `dir`.
    let fed_in = |dir: &Path, input: &Path, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(args)
            .current_dir(dir)
            .stdin(std::fs::File::open(input).expect("the input"))
            .output()
            .expect("the binary runs")
    };
    let fed = |input: &Path, args: &[&str]| fed_in(Path::new("."), input, args);
    // The JSON but for what names the file and times the run.
    let summary = |out: &Output| {
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let file = v["file"].take();
        for key in ["timings_ms", "wall_ms"] {
            v[key].take();
        }
        (file, v)
    };
    for (format, input) in inputs {
        let (file, named) = summary(&meshseg(&["analyze", s(&input), "--json"]));
        assert_eq!(file.as_str(), Some(s(&input)));
        let (dash, piped) = summary(&fed(&input, &["analyze", "-", "--json"]));
        assert_eq!(dash.as_str(), Some("-"));
        assert_eq!(
            piped["format"].as_str(),
            Some(format),
            "{}",
            input.display()
        );
        assert_eq!(piped, named, "{}", input.display());
    }
    let report = text(&fed(&torus, &["analyze", "-"]).stdout);
    assert!(
        report.starts_with("file        standard input (OBJ)\n"),
        "{report}"
    );
    // A device on standard input is refused, as one named is: `< /dev/zero` was read until
    // the kernel's out-of-memory kill.
    let zero = Path::new("/dev/zero");
    if zero.exists() {
        let out = fed(zero, &["analyze", "-"]);
        assert_eq!(out.status.code(), Some(1));
        assert_eq!(
            text(&out.stderr),
            "error: standard input: is a device, not a mesh file\n"
        );
    }
    let table = temp("stdin-table");
    fresh_dir(&table);
    let template = format!("{}/{{stem}}-faces.csv", s(&table));
    let out = fed(&torus, &["analyze", "-", "--faces-csv", &template]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(table.join("stdin-faces.csv").exists());
    // Errors name standard input.
    for (bytes, says) in [
        (&b""[..], "error: standard input: the file is empty"),
        (
            b"v 0 0 0\nv 1 0 0\nf 1 2 3\n",
            "error: standard input: line 3: vertex index 3 is out of range",
        ),
    ] {
        let out = fed(
            &common::temp_file("stdin-bad.txt", bytes),
            &["analyze", "-"],
        );
        assert_eq!(out.status.code(), Some(1));
        assert!(text(&out.stderr).starts_with(says), "{}", text(&out.stderr));
    }
    // Even beside a folder named `-` (which is `./-`).
    let beside = temp("stdin-beside");
    fresh_dir(&beside);
    std::fs::create_dir_all(beside.join("-")).expect("a folder named -");
    std::fs::copy(&torus, beside.join("-").join("other.obj")).expect("copy");
    let out = fed_in(&beside, &torus, &["analyze", "-"]);
    assert!(text(&out.stdout).starts_with("file        standard input (OBJ)\n"));
    // A file named `-` there is no input: it may be an output.
    let named = beside.join("named");
    fresh_dir(&named);
    std::fs::write(named.join("-"), "old").expect("write");
    let out = fed_in(&named, &torus, &["analyze", "-", "--faces-csv", "./-"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = std::fs::read_to_string(named.join("-")).expect("./-");
    assert!(table.starts_with("face,class,curvature\n"));
    // Standard input redirected from a file is that file: an output that names it (through
    // /dev/stdin) would overwrite the mesh being read.
    let kept = common::temp_file("stdin-kept.obj", &std::fs::read(&torus).expect("the torus"));
    #[cfg(target_os = "linux")]
    for (option, path) in [
        ("--faces-csv", "/dev/stdin"),
        ("--segmented-ply", "/proc/self/fd/0"),
    ] {
        let out = fed(&kept, &["analyze", "-", option, path]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let says = format!("{option} {path}: that is standard input, which it would write into");
        assert!(err.contains(&says), "{err}");
        assert_eq!(std::fs::read(&kept).ok(), std::fs::read(&torus).ok());
    }
    // A pipe too, read or not: written into with no reader, the run hung.
    #[cfg(target_os = "linux")]
    for (args, says) in [
        (
            vec!["analyze", "-", "--faces-csv", "/dev/stdin"],
            "--faces-csv /dev/stdin: that is standard input",
        ),
        (
            vec!["analyze", s(&torus), "--faces-csv", "/dev/stdin"],
            "--faces-csv /dev/stdin: that is the pipe on standard input",
        ),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(&args)
            .stdin(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let mut input = child.stdin.take().expect("a pipe");
        // The run may stop before reading it all: a closed pipe is no failure here.
        let _ = std::io::Write::write_all(&mut input, &std::fs::read(&torus).expect("the torus"));
        drop(input);
        // Bounded, since the run this catches never ends.
        let start = std::time::Instant::now();
        while child.try_wait().expect("a status").is_none() {
            if start.elapsed() > std::time::Duration::from_secs(60) {
                let _ = child.kill();
                panic!("{args:?} hung on a pipe");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let out = child.wait_with_output().expect("it ended");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    }
    // A named pipe given as the input and as an output: read, then written into with no
    // reader, the run hung.
    #[cfg(target_os = "linux")]
    {
        let fifo = temp("named-pipe.ply");
        let _ = std::fs::remove_file(&fifo);
        let made = Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo runs");
        assert!(made.success());
        let out = meshseg(&["analyze", s(&fifo), "--segmented-ply", s(&fifo)]);
        let _ = std::fs::remove_file(&fifo);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("which it would overwrite"), "{err}");
    }
    // Read alone, and not by the viewer, whose Reload would read it again.
    for (args, says) in [
        (
            vec!["analyze", "-", s(&torus)],
            "- (standard input) is read alone",
        ),
        (vec!["-"], "the viewer does not read standard input"),
    ] {
        let out = fed(&torus, &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(text(&out.stderr).contains(says), "{}", text(&out.stderr));
    }
}

/// Binary output to a terminal (`--segmented-ply -`, `render --out -` typed without a
/// redirection) is refused before any work is done.
#[cfg(target_os = "linux")]
#[test]
fn binary_output_to_a_terminal_is_bad_usage() {
    use std::os::fd::{FromRawFd, OwnedFd};
    let torus = generate("torus", 200, "terminal.obj");
    let (mut leader, mut follower) = (-1, -1);
    // SAFETY: openpty writes the two descriptors it opens and reads nothing through the null
    // name, settings and size.
    let opened = unsafe {
        libc::openpty(
            &mut leader,
            &mut follower,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(opened, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: both descriptors were just opened and are owned nowhere else.
    let (leader, follower) =
        unsafe { (OwnedFd::from_raw_fd(leader), OwnedFd::from_raw_fd(follower)) };
    // What the terminal shows, read until its last writer closes (a pty's buffer is small).
    let shown = std::thread::spawn(move || {
        use std::io::Read;
        let mut seen = Vec::new();
        let _ = std::fs::File::from(leader).read_to_end(&mut seen);
        seen
    });
    // Named as a file too: the terminal through `/dev/stdout`.
    let mut runs = vec![
        (
            vec!["analyze", s(&torus), "--segmented-ply", "-"],
            "-: standard output is a terminal",
        ),
        (
            vec!["analyze", s(&torus), "--segmented-ply", "/dev/stdout"],
            "/dev/stdout: is a terminal",
        ),
    ];
    if cfg!(feature = "render") {
        runs.push((
            vec!["render", s(&torus), "--out", "-"],
            "-: standard output is a terminal",
        ));
        runs.push((
            vec!["render", s(&torus), "--out", "/dev/stdout"],
            "/dev/stdout: is a terminal",
        ));
    }
    for (args, says) in runs {
        let terminal = follower.try_clone().expect("a second descriptor");
        // Where a file named `-` would be made if the dash were not standard output.
        let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(&args)
            .current_dir(std::env::temp_dir())
            .stdout(std::process::Stdio::from(terminal))
            .output()
            .expect("the binary runs");
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(text(&out.stderr).contains(says), "{}", text(&out.stderr));
    }
    // Standard input typed at is refused, not waited on, by either command that reads it (the
    // hint named `analyze` to `render` too).
    let mut commands = vec![vec!["analyze", "-"]];
    if cfg!(feature = "render") {
        commands.push(vec!["render", "-", "--out", "typed.png"]);
    }
    for args in commands {
        let typed = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(&args)
            .current_dir(std::env::temp_dir())
            .stdin(std::process::Stdio::from(
                follower.try_clone().expect("a descriptor"),
            ))
            .output()
            .expect("the binary runs");
        assert_eq!(typed.status.code(), Some(1));
        // (Mesa may warn of its runtime folder first.)
        let says = text(&typed.stderr);
        assert!(
            says.ends_with(
                "\nerror: standard input: is a terminal: redirect a mesh file to it (- < \
                 scan.ply) or pipe one in\n"
            ) || says.starts_with("error: standard input: is a terminal: redirect"),
            "{says}"
        );
    }
    // Text is fine there.
    let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(["analyze", s(&torus), "--faces-csv", "-"])
        .current_dir(std::env::temp_dir())
        .stdout(std::process::Stdio::from(follower))
        .output()
        .expect("the binary runs");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let shown = text(&shown.join().expect("the reader"));
    assert!(shown.starts_with("face,class,curvature"), "{shown}");
}

/// `generate`'s options, each with what it must give: `--quads` keeps each grid cell whole (the
/// poles' fans stay triangles); `--seed` is 1 unless told, and another seed moves the jittered
/// vertices; `--jitter` keeps them on the surface; `--noise` moves them off it with the standard
/// deviation asked for, in mean edge lengths.
#[test]
fn generate_options_give_what_they_say() {
    let json = |path: &Path, extra: &[&str]| -> serde_json::Value {
        let out = meshseg(&[&["analyze", s(path), "--json"], extra].concat());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("JSON")
    };
    let made = |name: &str, args: &[&str]| {
        let path = temp(name);
        let out = meshseg(&[&["generate"], args, &["--out", s(&path)]].concat());
        assert!(out.status.success(), "{}", text(&out.stderr));
        path
    };
    // A 10 × 10 grid of the 2 × 2 plane: 100 quads on 121 vertices, or 200 triangles.
    let v = json(
        &made("quads-plane.obj", &["plane", "--faces", "200", "--quads"]),
        &[],
    );
    assert_eq!(v["faces_by_arity"], serde_json::json!({"4": 100}));
    assert_eq!(v["vertices"].as_u64(), Some(121));
    assert!((v["surface_area"].as_f64().unwrap_or(0.0) - 4.0).abs() < 1e-12);
    let v = json(&made("tris-plane.obj", &["plane", "--faces", "200"]), &[]);
    assert_eq!(v["faces_by_arity"], serde_json::json!({"3": 200}));
    let v = json(
        &made("quads-sphere.obj", &["sphere", "--faces", "200", "--quads"]),
        &[],
    );
    assert_eq!(v["faces_by_arity"], serde_json::json!({"3": 40, "4": 80}));
    assert_eq!(
        (v["genus"].as_u64(), v["closed"].as_bool()),
        (Some(0), Some(true))
    );
    let v = json(
        &made("quads-torus.obj", &["torus", "--faces", "200", "--quads"]),
        &[],
    );
    assert_eq!(v["faces_by_arity"], serde_json::json!({"4": 100}));
    assert_eq!(v["genus"].as_u64(), Some(1));

    let jittered = |seed: Option<&str>| {
        let name = format!("jittered-{}.obj", seed.unwrap_or("default"));
        let mut args = vec!["sphere", "--faces", "2000", "--jitter", "0.2"];
        args.extend(seed.iter().flat_map(|k| ["--seed", k]));
        made(&name, &args)
    };
    let (default, one, two) = (jittered(None), jittered(Some("1")), jittered(Some("2")));
    let read = |p: &Path| std::fs::read(p).expect("written");
    assert_eq!(read(&default), read(&one), "the default seed is 1");
    assert_ne!(read(&default), read(&two));
    for path in [&default, &two] {
        let mesh = meshseg::io::load(path).expect("loads").mesh;
        for p in mesh.positions() {
            assert!(
                (p.length() - 1.0).abs() < 1e-15,
                "{p} is off the unit sphere"
            );
        }
    }
    // The options reach the generator as given: the file holds its positions exactly.
    let options = meshseg::shapes::GenerateOptions {
        faces: 2000,
        jitter: 0.2,
        noise: 0.0,
        seed: 1,
    };
    let expected = meshseg::shapes::generate(meshseg::shapes::Shape::Sphere, &options);
    let written = meshseg::io::load(&default).expect("loads").mesh;
    assert_eq!(written.positions(), expected.positions());
    // Unjittered, the sphere is all convex by both edge curvatures (the known answer); with
    // jitter, what `analyze` says of it is what `validate` scores and the README's table shows.
    let regular = made("regular-sphere.obj", &["sphere", "--faces", "2000"]);
    for curvature in ["paper", "normal"] {
        let v = json(&regular, &["--curvature", curvature]);
        assert_eq!(v["classes"]["convex"].as_u64(), Some(2000), "{curvature}");
    }
    let v = json(&default, &[]);
    let rows = meshseg::validate::table(&[2000]);
    let row = rows
        .iter()
        .find(|r| r.surface == "sphere" && r.jittered)
        .expect("a jittered sphere row");
    let convex = v["classes"]["convex"].as_f64().unwrap_or(0.0);
    assert_eq!(row.scored, 2000);
    assert!(
        (100.0 * convex / 2000.0 - row.paper_pct).abs() < 1e-9,
        "{convex} {}",
        row.paper_pct
    );
    let v = json(&default, &["--curvature", "normal"]);
    let convex = v["classes"]["convex"].as_f64().unwrap_or(0.0);
    assert!((100.0 * convex / 2000.0 - row.normal_variation_pct).abs() < 1e-9);

    // A 100 × 100 grid of cell 0.02, whose mean edge length is 0.02 (2 + √2)/3: the heights'
    // spread is a tenth of it.
    let noisy = made(
        "noisy-plane.obj",
        &["plane", "--faces", "20000", "--noise", "0.1"],
    );
    let z: Vec<f64> = meshseg::io::load(&noisy)
        .expect("loads")
        .mesh
        .positions()
        .iter()
        .map(|p| p.z)
        .collect();
    let mean = z.iter().sum::<f64>() / z.len() as f64;
    let sd = (z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / z.len() as f64).sqrt();
    let want = 0.1 * 0.02 * (2.0 + 2f64.sqrt()) / 3.0;
    assert!((sd / want - 1.0).abs() < 0.03, "{sd} against {want}");
    let flat = made("flat-plane.obj", &["plane", "--faces", "20000"]);
    let mesh = meshseg::io::load(&flat).expect("loads").mesh;
    assert!(mesh.positions().iter().all(|p| p.z == 0.0));
}

/// The four normal methods at the two shared vertices of a "book": faces (0,0,0) (0,1,0)
/// (−1,0,0), normal +z and area ½, and (0,1,0) (0,0,0) (0,0,−3), normal +x and area 3/2, at a
/// right angle. Uniform is (1, 0, 1)/√2 at both; area (3, 0, 1)/√10; angle the uniform one at
/// the origin (both corners 90°), and 71.57° (atan 3) against 45° at (0, 1, 0); MVC, on an open
/// fan of two, `nf₁/r₁ + nf₂/r₂` with the face centres' distances (√2/3 and √10/3 at the
/// origin, √5/3 and √13/3 at (0, 1, 0)).
#[test]
fn normal_methods_on_a_book() {
    let book = temp("book.obj");
    std::fs::write(
        &book,
        "v 0 0 0\nv 0 1 0\nv -1 0 0\nv 0 0 -3\nf 1 2 3\nf 2 1 4\n",
    )
    .expect("write");
    let csv = temp("book-vertices.csv");
    let unit = |x: f64, z: f64| {
        let l = (x * x + z * z).sqrt();
        [x / l, z / l]
    };
    let angle = 3f64.atan().to_degrees();
    for (method, want) in [
        ("uniform", [unit(1.0, 1.0), unit(1.0, 1.0)]),
        ("area", [unit(3.0, 1.0), unit(3.0, 1.0)]),
        ("angle", [unit(1.0, 1.0), unit(angle, 45.0)]),
        (
            "mvc",
            [
                unit(3.0 / 10f64.sqrt(), 3.0 / 2f64.sqrt()),
                unit(3.0 / 13f64.sqrt(), 3.0 / 5f64.sqrt()),
            ],
        ),
    ] {
        let out = meshseg(&[
            "analyze",
            s(&book),
            "--normals",
            method,
            "--vertices-csv",
            s(&csv),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let table = std::fs::read_to_string(&csv).expect("written");
        let rows: Vec<Vec<f64>> = table
            .lines()
            .skip(1)
            .take(2)
            .map(|l| {
                l.split(',')
                    .skip(1)
                    .take(3)
                    .map(|x| x.parse().expect("a number"))
                    .collect()
            })
            .collect();
        assert_eq!(rows.len(), 2, "{method}: {table}");
        for (row, [x, z]) in rows.iter().zip(want) {
            let got = [row[0], row[1], row[2]];
            assert!(
                (got[0] - x).abs() < 1e-12 && got[1] == 0.0 && (got[2] - z).abs() < 1e-12,
                "{method}: {got:?} against ({x}, 0, {z})"
            );
        }
    }
}

/// The report's fields of small meshes whose answers are plain: a triangle and a vertex no face
/// uses; two triangles whose shared edge runs the same way in both (the flip pinches both its
/// ends, whose two faces' normals, +z and −z at 45° each, sum to nothing); two triangles that
/// share only a vertex.
#[test]
fn report_fields_of_small_meshes() {
    let fields = |name: &str, obj: &str| -> serde_json::Value {
        let path = temp(name);
        std::fs::write(&path, obj).expect("write");
        let out = meshseg(&["analyze", s(&path), "--json"]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("JSON")
    };
    let keys = [
        "isolated_vertices",
        "vertices_without_normal",
        "inconsistent_edges",
        "nonmanifold_vertices",
        "nonmanifold_edges",
        "components",
        "euler_characteristic",
    ];
    for (name, obj, want, consistent, genus) in [
        (
            "lone.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n",
            [1, 1, 0, 0, 0, 1, 1],
            true,
            Some(0),
        ),
        (
            "flip.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n",
            [0, 2, 1, 2, 0, 1, 1],
            false,
            None,
        ),
        (
            "bow.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n",
            [0, 0, 0, 1, 0, 2, 1],
            true,
            None,
        ),
    ] {
        let v = fields(name, obj);
        let got = keys.map(|k| v[k].as_i64().unwrap_or(-1));
        assert_eq!(got, want, "{name}: {keys:?}");
        assert_eq!(
            v["orientation_consistent"].as_bool(),
            Some(consistent),
            "{name}"
        );
        assert_eq!(v["genus"].as_u64(), genus, "{name}");
        assert_eq!(v["format"], "OBJ");
    }
    // The lone vertex counts in the box.
    let v = fields("lone.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n");
    assert_eq!(v["bounding_box"]["max"], serde_json::json!([5.0, 5.0, 5.0]));
    // The readable report counts in the singular where there is one.
    for (name, lines) in [
        (
            "lone.obj",
            [
                "normals     mvc (0 fall-backs to angle-weighted, 1 vertex without a normal)",
                "genus       0; Euler characteristic 1; 1 boundary loop",
            ],
        ),
        (
            "flip.obj",
            [
                "normals     mvc (2 fall-backs to angle-weighted, 2 vertices without a normal)",
                "genus       undefined (not manifold); Euler characteristic 1; boundary loops \
                 undefined",
            ],
        ),
    ] {
        let out = meshseg(&["analyze", s(&temp(name))]);
        let report = text(&out.stdout);
        for line in lines {
            assert!(
                report.lines().any(|l| l == line),
                "{name}: {line}\n{report}"
            );
        }
    }
    let off = temp("one.off");
    std::fs::write(&off, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").expect("write");
    let out = meshseg(&["analyze", s(&off), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["format"], "OFF");
}

#[test]
fn generate_then_analyze_a_torus() {
    let torus = generate("torus", 5000, "torus.obj");
    let out = meshseg(&["analyze", s(&torus)]);
    assert_eq!(out.status.code(), Some(0));
    let report = text(&out.stdout);
    assert!(report.contains("closed"), "{report}");
    assert!(
        report.contains("genus       1; Euler characteristic 0; 0 boundary loops"),
        "{report}"
    );
    assert!(report.contains("saddle_convex"));
    // Outer half convex, inner half saddle: both are there, nothing concave.
    let line = |name: &str| {
        report
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|n| n.parse::<usize>().ok())
            .unwrap_or_else(|| panic!("no count of {name} in {report}"))
    };
    assert!(line("convex") > 1000 && line("saddle_convex") > 1000);
    assert_eq!(line("concave"), 0);
    // HK's shares beside them: on the regular torus it agrees with the paper's classes exactly.
    let json = meshseg(&["analyze", s(&torus), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
    for class in ["convex", "saddle_convex", "concave"] {
        let hk = v["hk_classes"][class].as_f64().unwrap_or(f64::NAN);
        let faces = v["faces"].as_f64().unwrap_or(f64::NAN);
        let shown = format!("{:.1}% by HK", 100.0 * hk / faces);
        let row = report.lines().find(|l| l.trim_start().starts_with(class));
        assert!(
            row.is_some_and(|r| r.ends_with(&shown)),
            "{class}: {row:?}, {shown}"
        );
        assert_eq!(v["hk_classes"][class], v["classes"][class], "{class}");
    }
}

#[test]
fn validate_prints_the_table() {
    let out = meshseg(&["validate", "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(rows.as_array().map(Vec::len), Some(24));
    assert!(rows[0]["paper_f32_changed_pct"].is_number());
    assert!(rows[0]["curvature_error_pct"][0][1].is_number());
    let text = meshseg(&["validate"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("rounded to f32") && text.contains("median / mean"));
    // The sphere's rows in each of the three tables.
    assert_eq!(
        text.lines().filter(|l| l.starts_with("| sphere |")).count(),
        18
    );
}

#[cfg(feature = "render")]
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("PNG written");
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// The pixels of a PNG `meshseg render` wrote, as RGBA (its colour type), and its size.
#[cfg(feature = "render")]
fn png_pixels(path: &Path) -> (Vec<[u8; 4]>, (u32, u32)) {
    let bytes = std::fs::read(path).expect("PNG written");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("a frame");
    assert_eq!(info.color_type, png::ColorType::Rgba);
    let pixels = buf[..info.buffer_size()]
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    (pixels, (info.width, info.height))
}

/// The README's pictures are what their commands (in the README beside each) draw today: the
/// patch picture was left as an older patch colouring drew it, a quarter of its pixels off.
/// Within 2 levels a channel, and 1% of pixels past that (as GL against Vulkan), for another
/// driver's rounding.
#[cfg(feature = "render")]
#[test]
fn the_readme_pictures_are_what_their_commands_draw() {
    let made = |name: &str, args: &[&str]| {
        let path = temp(name);
        let run = meshseg(&[&["generate"], args, &["--out", s(&path)]].concat());
        assert!(run.status.success(), "{}", text(&run.stderr));
        path
    };
    let t = made("readme-t.obj", &["torus", "--faces", "1200"]);
    let q = made("readme-q.obj", &["torus", "--faces", "200", "--quads"]);
    let t20k = made("readme-t20k.obj", &["torus", "--faces", "20000"]);
    let tj = made(
        "readme-tj.obj",
        &["torus", "--faces", "20000", "--jitter", "0.3"],
    );
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.obj");
    let torus_view = ["--azimuth", "20", "--elevation", "50"];
    let quads_view = [
        "--color",
        "plain",
        "--wireframe",
        "--azimuth",
        "10",
        "--elevation",
        "60",
    ];
    let pictures: [(&str, &Path, Vec<&str>); 12] = [
        (
            "torus-flat",
            &t,
            [&torus_view[..], &["--shading", "flat"]].concat(),
        ),
        (
            "torus-gouraud",
            &t,
            [&torus_view[..], &["--shading", "gouraud"]].concat(),
        ),
        (
            "torus-phong",
            &t,
            [&torus_view[..], &["--shading", "phong"]].concat(),
        ),
        (
            "quads-gouraud",
            &q,
            [&quads_view[..], &["--shading", "gouraud"]].concat(),
        ),
        ("quads-phong", &q, quads_view.to_vec()),
        (
            "torus-face-curvature",
            &t20k,
            [&torus_view[..], &["--color", "face-curvature"]].concat(),
        ),
        (
            "showcase-patches",
            &default,
            vec!["--color", "patch", "--up", "z", "--elevation", "50"],
        ),
        (
            "torus-hk-gaussian",
            &t,
            [&torus_view[..], &["--color", "hk-gaussian"]].concat(),
        ),
        (
            "torus-hk-mean",
            &t,
            [&torus_view[..], &["--color", "hk-mean"]].concat(),
        ),
        ("torus-jittered-paper", &tj, vec!["--up", "z"]),
        (
            "torus-jittered-normal",
            &tj,
            vec!["--up", "z", "--curvature", "normal"],
        ),
        (
            "torus-jittered-hk",
            &tj,
            vec!["--up", "z", "--color", "hk-class"],
        ),
    ];
    for (name, mesh, args) in pictures {
        let out = temp(&format!("readme-{name}.png"));
        let from = ["render", s(mesh), "--out", s(&out), "--size", "480x360"];
        let run = meshseg(&[&from[..], &args].concat());
        assert!(run.status.success(), "{name}: {}", text(&run.stderr));
        let shown = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("assets/readme/{name}.png"));
        let ((drawn, size), (kept, kept_size)) = (png_pixels(&out), png_pixels(&shown));
        assert_eq!(size, kept_size, "{name}");
        let off = drawn
            .iter()
            .zip(&kept)
            .filter(|(a, b)| (0..4).any(|c| a[c].abs_diff(b[c]) > 2))
            .count();
        assert!(
            off * 100 <= drawn.len(),
            "{name}: {off} of {} pixels differ",
            drawn.len()
        );
    }
}

/// `meshseg render` draws what its options say: each of shading, colour, wireframe and camera
/// changes the picture from the one without it, the mesh covers a good part of it, and the
/// sizes are the ones asked for (1280x960 by default).
#[cfg(feature = "render")]
#[test]
fn render_writes_a_png() {
    let torus = generate("torus", 2000, "render-torus.obj");
    let draw = |name: &str, extra: &[&str]| {
        let out = temp(name);
        let mut args = vec!["render", s(&torus), "--out", s(&out), "--size", "160x100"];
        args.extend(extra);
        let run = meshseg(&args);
        assert_eq!(
            run.status.code(),
            Some(0),
            "{args:?}: {}",
            text(&run.stderr)
        );
        png_pixels(&out)
    };
    let (base, size) = draw("torus-base.png", &[]);
    assert_eq!(size, (160, 100));
    // The background is the corner's colour; the torus covers a fifth of the picture or more.
    let covered = base.iter().filter(|p| **p != base[0]).count();
    assert!(covered * 5 > base.len(), "{covered} of {}", base.len());
    let mut pictures = vec![(vec![], base.clone())];
    for (name, extra) in [
        ("torus-flat.png", vec!["--shading", "flat"]),
        ("torus-curvature.png", vec!["--color", "face-curvature"]),
        ("torus-hk-k.png", vec!["--color", "hk-gaussian"]),
        ("torus-hk-h.png", vec!["--color", "hk-mean"]),
        ("torus-wireframe.png", vec!["--wireframe"]),
        ("torus-azimuth.png", vec!["--azimuth", "-30"]),
        // Negative values spelled as clap took for options.
        (
            "torus-level.png",
            vec!["--azimuth", "-.5", "--elevation", "-1e-3"],
        ),
        ("torus-elevation.png", vec!["--elevation", "60"]),
        ("torus-up.png", vec!["--up", "z"]),
        ("torus-gouraud.png", vec!["--shading", "gouraud"]),
        ("torus-vertex.png", vec!["--color", "vertex-curvature"]),
        ("torus-plain.png", vec!["--color", "plain"]),
        ("torus-patch.png", vec!["--color", "patch"]),
    ] {
        let (pixels, size) = draw(name, &extra);
        assert_eq!(size, (160, 100), "{extra:?}");
        let changed = pixels.iter().zip(&base).filter(|(a, b)| a != b).count();
        assert!(
            changed * 50 > base.len(),
            "{extra:?}: {changed} pixels changed"
        );
        pictures.push((extra, pixels));
    }
    // No two options draw the same picture: none is read as another (hk-mean as hk-gaussian,
    // say) or lost.
    for (k, (a, first)) in pictures.iter().enumerate() {
        for (b, second) in &pictures[k + 1..] {
            assert!(first != second, "{a:?} and {b:?} draw the same picture");
        }
    }
    // The wire by sign is not the plain wire.
    let (wire, _) = draw("torus-wire.png", &["--wireframe"]);
    let (signs, _) = draw("torus-signs.png", &["--wireframe", "--edge-signs"]);
    let changed = wire.iter().zip(&signs).filter(|(a, b)| a != b).count();
    assert!(changed * 50 > base.len(), "{changed} pixels changed");
    // HK's thresholds reach its colours: past every |K| and |H| each face is HK-flat, drawn as
    // the paper's classes draw every face past every |κ|.
    let (hk_flat, _) = draw(
        "torus-hk-flat.png",
        &[
            "--color",
            "hk-class",
            "--hk-eps-k",
            "100",
            "--hk-eps-h",
            "100",
        ],
    );
    let (flat, _) = draw("torus-all-flat.png", &["--tau", "1e9"]);
    assert!(hk_flat == flat, "HK-flat is not the flat class's picture");
    let (hk, _) = draw("torus-hk-class.png", &["--color", "hk-class"]);
    assert!(hk != flat);
    // `--range`: past every value the map's neutral middle (grey: R = G = B over the
    // surface); far under the smallest |value|, saturated, so 1e-3 and 1e-2 draw alike.
    let ranged = |range: &str| {
        let name = format!("torus-range-{range}.png");
        draw(
            &name,
            &[
                "--color",
                "face-curvature",
                "--shading",
                "flat",
                "--range",
                range,
            ],
        )
        .0
    };
    let wide = ranged("1e9");
    let grey = wide
        .iter()
        .filter(|p| **p != wide[0])
        .filter(|p| p[0] == p[1] && p[1] == p[2])
        .count();
    let surface = wide.iter().filter(|p| **p != wide[0]).count();
    assert!(
        grey * 10 > 9 * surface,
        "{grey} of {surface} surface pixels grey"
    );
    let (narrow, narrower) = (ranged("1e-2"), ranged("1e-3"));
    assert!(narrow == narrower, "a saturated map still changes");
    assert!(narrow != wide);
    let out = temp("torus-no-size.png");
    let run = meshseg(&["render", s(&torus), "--out", s(&out)]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    assert_eq!(png_size(&out), (1280, 960));
}

/// Seen from straight above (`--up z --elevation 90`), the plane faces the eye at the
/// picture's centre, where the headlight's terms are all 1: the plain albedo, decoded from
/// sRGB, times ambient 0.25 + diffuse 0.75, plus the specular 0.25, encoded again. Every
/// shading gives it, since every normal of the plane is the face's.
#[cfg(feature = "render")]
#[test]
fn render_draws_the_headlights_colour_face_on() {
    let plane = generate("plane", 200, "render-plane.obj");
    let decode = |c: f64| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let encode = |c: f64| {
        let c = c.min(1.0);
        let c = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (c * 255.0).round() as i32
    };
    let expected = [0.8, 0.78, 0.72].map(|c| encode(decode(c) * (0.25 + 0.75) + 0.25));
    assert_eq!(expected, [238, 234, 222]);
    for shading in ["flat", "gouraud", "phong"] {
        let out = temp(&format!("plane-{shading}.png"));
        let args = [
            "render",
            s(&plane),
            "--out",
            s(&out),
            "--size",
            "101x101",
            "--up",
            "z",
            "--elevation",
            "90",
            "--color",
            "plain",
            "--shading",
            shading,
        ];
        let run = meshseg(&args);
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
        let (pixels, _) = png_pixels(&out);
        let centre = pixels[50 * 101 + 50];
        for k in 0..3 {
            assert!(
                (i32::from(centre[k]) - expected[k]).abs() <= 1,
                "{shading}: {centre:?}, expected {expected:?}"
            );
        }
    }
}

/// Several files share one device and pipeline, and each picture is the one a run of its own
/// draws; a bad file in between is named and the others are still drawn.
#[cfg(feature = "render")]
#[test]
fn render_several_files() {
    let sphere = generate("sphere", 500, "thumb-sphere.obj");
    let torus = generate("torus", 800, "thumb-torus.obj");
    let missing = temp("thumb-missing.obj");
    let pattern = temp("{stem}-thumb.png");
    let args = [
        "render",
        s(&sphere),
        s(&missing),
        s(&torus),
        "--out",
        s(&pattern),
        "--size",
        "96x64",
    ];
    let run = meshseg(&args);
    assert_eq!(run.status.code(), Some(1));
    let err = text(&run.stderr);
    assert!(
        err.contains("thumb-missing.obj") && err.contains("1 of 3 files could not be drawn"),
        "{err}"
    );
    for mesh in [&sphere, &torus] {
        let stem = mesh.file_stem().expect("a stem").to_string_lossy();
        let batch = temp(&format!("{stem}-thumb.png"));
        assert_eq!(png_size(&batch), (96, 64));
        let alone = temp(&format!("{stem}-alone.png"));
        let run = meshseg(&["render", s(mesh), "--out", s(&alone), "--size", "96x64"]);
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
        assert!(
            std::fs::read(&batch).ok() == std::fs::read(&alone).ok(),
            "{stem}"
        );
    }
    let run = meshseg(&[
        "render",
        s(&sphere),
        s(&torus),
        "--out",
        s(&temp("one.png")),
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(text(&run.stderr).contains("--out"));
}

#[cfg(feature = "render")]
#[test]
fn render_usage_and_input_errors() {
    let torus = generate("torus", 200, "render-usage.obj");
    let out = temp("never.png");
    for args in [
        vec!["render", s(&torus), "--out", s(&out), "--size", "0x10"],
        vec!["render", s(&torus), "--out", s(&out), "--size", "big"],
        vec!["render", s(&torus), "--out", s(&out), "--shading", "toon"],
        vec!["render", s(&torus), "--out", s(&out), "--color", "rainbow"],
        vec!["render", s(&torus), "--out", s(&out), "--elevation", "120"],
        vec!["render", s(&torus), "--out", s(&out), "--azimuth", "nan"],
        vec!["render", s(&torus), "--out", s(&out), "--azimuth", "inf"],
        vec!["render", s(&torus), "--out", s(&out), "--up", "x"],
        vec!["render", s(&torus)],
    ] {
        let run = meshseg(&args);
        assert_eq!(
            run.status.code(),
            Some(2),
            "{args:?}: {}",
            text(&run.stderr)
        );
    }
    // A range with colours that are not on the map colours nothing: it is refused, named.
    for color in ["class", "plain", "hk-class", "patch"] {
        let args = ["render", s(&torus), "--out", s(&out), "--color", color];
        let run = meshseg(&[&args[..], &["--range", "0.5"]].concat());
        let err = text(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{color}: {err}");
        assert!(
            err.contains(&format!(
                "--range sets the half-range of a colour map: --color face-curvature, \
                 vertex-curvature, hk-gaussian or hk-mean, not {color}"
            )),
            "{err}"
        );
    }
    let missing = temp("missing.obj");
    let run = meshseg(&["render", s(&missing), "--out", s(&out)]);
    assert_eq!(run.status.code(), Some(1));
    assert!(text(&run.stderr).contains("missing.obj"));
}

/// `meshseg`, to be given its arguments, run by the shell after `limits` (`ulimit -v 400000`),
/// on two threads: each takes its stack and an allocator arena of the address space, so the
/// limits' margins would shrink with the machine's cores.
#[cfg(target_os = "linux")]
fn meshseg_limited(limits: &str) -> Command {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("{limits} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_meshseg"))
        .env("RAYON_NUM_THREADS", "2");
    c
}

/// `meshseg` with `args` under `limits` (see [`meshseg_limited`]).
#[cfg(target_os = "linux")]
fn meshseg_under(limits: &str, args: &[&str]) -> Output {
    meshseg_limited(limits)
        .args(args)
        .output()
        .expect("sh runs")
}

/// `meshseg` with `args` under an address-space limit of `kib` KiB (`ulimit -v`).
#[cfg(target_os = "linux")]
fn meshseg_within(kib: u64, args: &[&str]) -> Output {
    meshseg_under(&format!("ulimit -v {kib}"), args)
}

/// A scene that places more vertices than the process can have memory for is refused before
/// any is read, and says how much it would take: 400 nodes of a mesh of 100 primitives of
/// 3000 vertices (1.2e8 from a 46 KB file), under a 4 GB address-space limit. The weld's
/// allocation used to abort the process.
#[cfg(target_os = "linux")]
#[test]
fn a_scene_past_the_memory_is_refused() {
    let vertices = 3000usize;
    let bin: Vec<u8> = (0..vertices)
        .flat_map(|i| {
            let t = i as f32 * 0.01;
            [t.cos(), t.sin(), (i % 3) as f32]
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": (0..400).collect::<Vec<_>>()}],
        "nodes": vec![serde_json::json!({"mesh": 0}); 400],
        "meshes": [{"primitives": vec![serde_json::json!({"attributes": {"POSITION": 0}}); 100]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": vertices,
            "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 2]}],
    });
    let path = temp("placed-past-the-memory.glb");
    std::fs::write(&path, common::glb(&json.to_string(), &bin)).expect("write");
    // With all but one of the nodes hiding the mesh (scale 0), it is one node's: hidden copies
    // are not placed, and count for nothing.
    let mut hidden = json.clone();
    hidden["nodes"] = serde_json::json!(
        (0..400)
            .map(|k| match k {
                0 => serde_json::json!({"mesh": 0}),
                _ => serde_json::json!({"mesh": 0, "scale": [0, 0, 0]}),
            })
            .collect::<Vec<_>>()
    );
    let one = temp("placed-once.glb");
    std::fs::write(&one, common::glb(&hidden.to_string(), &bin)).expect("write");
    let run = meshseg_within(4_000_000, &["analyze", s(&one), "--json"]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    assert_eq!(report["faces"], 100 * vertices / 3);
    let run = meshseg_within(4_000_000, &["analyze", s(&path)]);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "the scene places 120000000 vertices and 120000000 face corners in 40000 \
             primitives, which take at least 5.8 GiB to read, more than the "
        ),
        "{err}"
    );
}

/// Empty primitives (an accessor of count 0, which the schema forbids but the crate reads)
/// add nothing to the scene, and cost it nothing: 3000 nodes of a mesh of one triangle and
/// 3000 empty primitives made 9e6 notes of where triangles came from, which aborted the
/// process under a 1 GB limit.
#[cfg(target_os = "linux")]
#[test]
fn empty_primitives_cost_nothing() {
    let bin: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .into_iter()
        .flat_map(f32::to_le_bytes)
        .collect();
    let n = 3000;
    let mut primitives = vec![serde_json::json!({"attributes": {"POSITION": 1}}); n];
    primitives[0] = serde_json::json!({"attributes": {"POSITION": 0}});
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": (0..n).collect::<Vec<_>>()}],
        "nodes": vec![serde_json::json!({"mesh": 0}); n],
        "meshes": [{"primitives": primitives}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 0, "componentType": 5126, "count": 0, "type": "VEC3",
                "min": [0, 0, 0], "max": [1, 1, 0]},
        ],
    });
    let path = temp("empty-primitives.glb");
    std::fs::write(&path, common::glb(&json.to_string(), &bin)).expect("write");
    let run = meshseg_within(1_000_000, &["analyze", s(&path), "--json"]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    // Each node places the one triangle, welded onto the first's 3 vertices.
    assert_eq!(report["vertices"], 3);
    assert_eq!(report["faces"], n);
    assert_eq!(report["welded_vertices"], 3 * (n - 1));
}

/// `generate` of more faces than the process can have memory for says so (the largest count,
/// 2^28, under a 2 GB address-space limit aborted on its first allocation).
#[cfg(target_os = "linux")]
#[test]
fn generate_past_the_memory_says_so() {
    let args = [
        "generate",
        "sphere",
        "--faces",
        "268435456",
        "--out",
        "/dev/null",
    ];
    let run = meshseg_within(2_000_000, &args);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with(
            "error: --faces 268435456: the mesh takes at least 7.0 GiB, more than the "
        ),
        "{err}"
    );
}

/// The memory `--noise` and `--quads` add is counted in: 27M faces as quads, or 30M with
/// noise, fit as triangles under 1 GB of address space but aborted (the quads were made from
/// a list per face beside a copy of the positions, the noise's normals were not counted).
#[cfg(target_os = "linux")]
#[test]
fn generate_counts_the_memory_of_noise_and_quads() {
    // Past the whole limit with the option's bytes, within it without them.
    for (faces, option) in [("27000000", "--quads"), ("30000000", "--noise=0.5")] {
        let args = [
            "generate",
            "sphere",
            "--faces",
            faces,
            option,
            "--out",
            "/dev/null",
        ];
        let run = meshseg_within(1_000_000, &args);
        let err = text(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{option}: {err}");
        let said = format!("error: --faces {faces}: the mesh takes at least ");
        assert!(err.starts_with(&said), "{option}: {err}");
    }
}

/// A file too large to map under the address-space limit is read instead, and one too large
/// to read says so: its buffer's allocation aborted the process (a sparse file of 4 GB under
/// a limit of 400 MB).
#[cfg(target_os = "linux")]
#[test]
fn a_file_past_the_memory_says_so() {
    let path = temp("sparse-past-memory.obj");
    let file = std::fs::File::create(&path).expect("create");
    file.set_len(4 << 30).expect("a sparse file");
    drop(file);
    let run = meshseg_within(400_000, &["analyze", s(&path)]);
    let _ = std::fs::remove_file(&path);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let says = format!(
        "error: {}: cannot read: 4294967296 bytes are more memory than this process can have",
        s(&path)
    );
    assert!(err.starts_with(&says), "{err}");
    // So does standard input that holds more.
    let file = std::fs::File::create(&path).expect("create");
    file.set_len(3 << 30).expect("a sparse file");
    drop(file);
    let piped = meshseg_limited("ulimit -v 2000000")
        .args(["analyze", "-"])
        .stdin(std::fs::File::open(&path).expect("the file"))
        .output()
        .expect("sh runs");
    let _ = std::fs::remove_file(&path);
    let err = text(&piped.stderr);
    assert_eq!(piped.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("error: standard input: cannot read: it holds more than this process"),
        "{err}"
    );
    // And a glTF's buffer in a file beside it: its read grew until the out-of-memory kill.
    let bin = temp("sparse-past-memory.bin");
    let file = std::fs::File::create(&bin).expect("create");
    file.set_len(4 << 30).expect("a sparse file");
    drop(file);
    let gltf = temp("sparse-past-memory.gltf");
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"uri": "sparse-past-memory.bin", "byteLength": 4u64 << 30}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
    });
    std::fs::write(&gltf, json.to_string()).expect("write");
    let run = meshseg_within(400_000, &["analyze", s(&gltf)]);
    let _ = std::fs::remove_file(&bin);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let says = format!(
        "error: {}: buffer 0: cannot read {}: 4294967296 bytes are more memory than this \
         process can have",
        s(&gltf),
        s(&bin)
    );
    assert!(err.starts_with(&says), "{err}");
}

/// Under an address-space limit the threads asked for are no more than it leaves room for: 64
/// under 450 MB, each wanting its stack and an allocator arena, could not all start, and
/// rayon's own start panicked (exit 101) at the first parallel loop.
#[cfg(target_os = "linux")]
#[test]
fn threads_past_the_memory_are_fewer() {
    let tetrahedron = temp("threads-tetrahedron.obj");
    std::fs::write(
        &tetrahedron,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .expect("write");
    let out = meshseg_limited("ulimit -v 450000")
        .env("RAYON_NUM_THREADS", "64")
        .args(["analyze", s(&tetrahedron), "--json"])
        .output()
        .expect("sh runs");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["classes"]["convex"], 4);
}

/// A PLY triangle strip of a byte a vertex, whose triangles take some 44 bytes each as they
/// are read, is refused as such under a limit it does not fit (10 MB of strip under 400 MB of
/// address space aborted the process).
#[cfg(target_os = "linux")]
#[test]
fn a_strip_past_the_memory_is_refused() {
    let n = 10_000_000u32;
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nelement tristrips 1\n\
        property list uint uchar vertex_indices\nend_header\n"
        .to_vec();
    for x in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        ply.extend_from_slice(&x.to_le_bytes());
    }
    let record = ply.len();
    ply.extend_from_slice(&n.to_le_bytes());
    ply.extend((0..n).map(|i| (i % 3) as u8));
    let path = temp("long-strip.ply");
    std::fs::write(&path, &ply).expect("written");
    let run = meshseg_within(400_000, &["analyze", s(&path)]);
    let err = text(&run.stderr);
    let _ = std::fs::remove_file(&path);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let said = format!(
        "error: {}: byte {record}: its strip of 10000000 vertices takes at least 419.6 MiB, \
         more than the ",
        path.display()
    );
    assert!(err.starts_with(&said), "{err}");
}

/// A pipe that never ends, on standard input or named as the mesh, is read no further than
/// the memory the process can have (here 600 MB of address space) and refused with what was
/// read. The named pipe was read with no such bound, until the kernel's out-of-memory kill.
#[cfg(target_os = "linux")]
#[test]
fn an_endless_pipe_is_refused_at_the_memory() {
    use std::io::Write as _;
    let zeros = |mut to: Box<dyn std::io::Write + Send>| {
        std::thread::spawn(move || while to.write_all(&[0; 1 << 16]).is_ok() {})
    };
    let says = |out: &Output, name: &str| {
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.starts_with(&format!(
                "error: {name}: cannot read: it holds more than this process can have memory \
                 for ("
            )),
            "{err}"
        );
    };
    let limits = "ulimit -v 600000";
    let mut child = meshseg_limited(limits)
        .args(["analyze", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sh runs");
    let writer = child.stdin.take().map(|w| zeros(Box::new(w)));
    says(
        &child.wait_with_output().expect("meshseg ends"),
        "standard input",
    );
    assert!(writer.is_some_and(|w| w.join().is_ok()));

    let dir = temp("endless-pipe");
    fresh_dir(&dir);
    let pipe = dir.join("endless.obj");
    let made = Command::new("mkfifo").arg(&pipe).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo {}", pipe.display());
    let opened = pipe.clone();
    let writer = std::thread::spawn(move || {
        if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&opened) {
            let _ = zeros(Box::new(f)).join();
        }
    });
    says(
        &meshseg_under(limits, &["analyze", s(&pipe)]),
        &pipe.display().to_string(),
    );
    assert!(writer.join().is_ok());
}

/// `meshseg` with `args` under a file size limit of `blocks` (`ulimit -f`), its signal at its
/// default action, which ended the process mid-file until meshseg ignored it (set before the
/// shell starts: one that starts with it ignored cannot reset it).
#[cfg(target_os = "linux")]
fn meshseg_writing_at_most(blocks: u64, args: &[&str]) -> Output {
    use std::os::unix::process::CommandExt;
    let mut command = meshseg_limited(&format!("ulimit -f {blocks}"));
    // SAFETY: only a signal's action is set, between fork and exec.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGXFSZ, libc::SIG_DFL);
            Ok(())
        });
    }
    command.args(args).output().expect("sh runs")
}

/// An output that cannot be written whole (a full disk; here a file size limit) is taken away
/// again, a file it replaced too, rather than left truncated under its name, and every one
/// that failed is named: the tables, generate's OBJ, render's PNG. They were left cut off, and
/// only the first failure was told.
#[cfg(target_os = "linux")]
#[test]
fn outputs_not_written_whole_are_taken_away() {
    let torus = generate("torus", 20_000, "partial-input.obj");
    let dir = temp("partial-outputs");
    fresh_dir(&dir);
    let [faces, edges, vertices, obj] =
        ["faces.csv", "edges.csv", "vertices.csv", "g.obj"].map(|n| dir.join(n));
    std::fs::write(&faces, "an older table").expect("write");
    let run = meshseg_writing_at_most(
        100,
        &[
            "analyze",
            s(&torus),
            "--faces-csv",
            s(&faces),
            "--edges-csv",
            s(&edges),
            "--vertices-csv",
            s(&vertices),
        ],
    );
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let says = [&faces, &edges, &vertices]
        .map(|p| format!("{}: File too large (os error 27)", s(p)))
        .join("; ");
    assert_eq!(err.trim_end(), format!("error: {says}"));
    let run = meshseg_writing_at_most(
        100,
        &["generate", "torus", "--faces", "20000", "--out", s(&obj)],
    );
    assert_eq!(run.status.code(), Some(1), "{}", text(&run.stderr));
    #[cfg(feature = "render")]
    {
        let png = dir.join("r.png");
        let args = ["render", s(&torus), "--out", s(&png), "--size", "800x600"];
        let run = meshseg_writing_at_most(4, &args);
        let err = text(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("error: {}: File too large", s(&png))),
            "{err}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("the folder")
        .map(|e| e.expect("an entry").file_name())
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// An output that a signal ends the process in the middle of (Ctrl-C, `kill`) is taken away as
/// a failed write's is, a file of its own name removed and one written through a link emptied,
/// and the process still ends by that signal: a 3M-face OBJ was left cut off mid-line.
#[cfg(target_os = "linux")]
#[test]
fn outputs_cut_off_by_a_signal_are_taken_away() {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    let dir = temp("signalled-outputs");
    fresh_dir(&dir);
    let (own, target, link) = (
        dir.join("own.obj"),
        dir.join("target.obj"),
        dir.join("link.obj"),
    );
    std::fs::write(&target, "an older mesh").expect("write");
    std::os::unix::fs::symlink(&target, &link).expect("a link");
    for (signal, number, out) in [("INT", libc::SIGINT, &own), ("TERM", libc::SIGTERM, &link)] {
        let mut command = Command::new(env!("CARGO_BIN_EXE_meshseg"));
        command
            .args(["generate", "torus", "--faces", "3000000", "--out", s(out)])
            .stdout(std::process::Stdio::null());
        // A shell without job control starts background jobs with SIGINT ignored, which
        // meshseg keeps ignored, and a runner may block signals: the test's own may be one.
        // SAFETY: only a signal's action and mask are set, between fork and exec.
        unsafe {
            command.pre_exec(move || {
                libc::signal(number, libc::SIG_DFL);
                let mut set: libc::sigset_t = std::mem::zeroed();
                libc::sigemptyset(&mut set);
                libc::sigaddset(&mut set, number);
                libc::sigprocmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
                Ok(())
            });
        }
        let mut child = command.spawn().expect("the binary runs");
        // Signalled once the file has some of the mesh, long before it is whole (170 MB).
        let start = std::time::Instant::now();
        while std::fs::metadata(out).map_or(0, |m| m.len()) < 4096 {
            assert!(child.try_wait().expect("waits").is_none(), "ended early");
            assert!(start.elapsed().as_secs() < 120, "no output");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        // SAFETY: a signal sent to the child, which has not been waited for.
        let sent = unsafe { libc::kill(child.id() as libc::pid_t, number) };
        assert_eq!(sent, 0, "{signal}");
        let status = child.wait().expect("waits");
        assert_eq!(status.signal(), Some(number), "{signal}: {status:?}");
    }
    assert!(!own.exists());
    assert!(std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()));
    assert_eq!(std::fs::metadata(&target).map(|m| m.len()).ok(), Some(0));
}

/// A mesh whose analysis keeps more than the process can have is refused once loaded, with
/// what it would take: 3M copies of one triangle (24 MB of OBJ, whose analysis keeps at least
/// 349 MiB) under a 450 MB address-space limit. The analysis's allocations aborted the
/// process part way.
#[cfg(target_os = "linux")]
#[test]
fn a_mesh_past_the_memory_to_analyse_says_so() {
    let path = temp("pile-past-the-memory.obj");
    let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    obj.push_str(&"f 1 2 3\n".repeat(3_000_000));
    std::fs::write(&path, obj).expect("write");
    let run = meshseg_within(450_000, &["analyze", s(&path)]);
    let _ = std::fs::remove_file(&path);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let says = format!(
        "error: {}: its 3000000 faces and 3 vertices take at least 349.0 MiB to analyse, more \
         than the ",
        s(&path)
    );
    assert!(err.starts_with(&says), "{err}");
}

/// A mesh whose every face is degenerate draws nothing: render says so instead of writing the
/// background alone as if it were the mesh's picture; its wireframe is still drawn on request,
/// but for faces whose corners are all at one point.
#[cfg(feature = "render")]
#[test]
fn render_of_faces_without_area_says_so() {
    let path = temp("collinear.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n",
    )
    .expect("write");
    let out = temp("collinear.png");
    let run = meshseg(&["render", s(&path), "--out", s(&out)]);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("collinear.obj: every face is degenerate (no area): nothing to draw"),
        "{err}"
    );
    assert!(!out.exists());
    for edges in ["--wireframe", "--edge-signs"] {
        let run = meshseg(&["render", s(&path), "--out", s(&out), edges]);
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
        let (pixels, _) = png_pixels(&out);
        let drawn = pixels.iter().filter(|p| **p != pixels[0]).count();
        assert!(drawn > 0, "{edges}: the edges are not drawn");
    }
    // Faces at one point have no edges to draw either: the background was written.
    let point = temp("point.obj");
    std::fs::write(&point, "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n").expect("write");
    let _ = std::fs::remove_file(&out);
    for edges in ["--wireframe", "--edge-signs"] {
        let run = meshseg(&["render", s(&point), "--out", s(&out), edges]);
        let err = text(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{edges}: {err}");
        assert!(
            err.contains("point.obj: every face has its corners at one point: nothing to draw"),
            "{err}"
        );
        assert!(!out.exists());
    }
    // A bow-tie quad is degenerate (its halves turn opposite ways, so its area vector is zero)
    // but covers area: it is drawn.
    let bowtie = temp("bowtie.obj");
    std::fs::write(&bowtie, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n").expect("write");
    let run = meshseg(&["render", s(&bowtie), "--out", s(&out), "--up", "z"]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    // A square seen edge-on covers no pixel (the background alone was written, exit 0); its
    // edges make a line; seen from above it is drawn.
    let square = temp("square.obj");
    std::fs::write(&square, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").expect("write");
    let _ = std::fs::remove_file(&out);
    let view = |more: &[&str]| {
        let from = ["render", s(&square), "--out", s(&out), "--up", "z"];
        meshseg(&[&from[..], more].concat())
    };
    let run = view(&["--elevation", "0"]);
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "square.obj: no face covers a pixel from this view (a flat mesh seen edge-on,"
        ),
        "{err}"
    );
    assert!(!out.exists());
    for more in [
        &["--elevation", "0", "--wireframe"][..],
        &["--elevation", "30"][..],
    ] {
        let run = view(more);
        assert_eq!(
            run.status.code(),
            Some(0),
            "{more:?}: {}",
            text(&run.stderr)
        );
        let (pixels, _) = png_pixels(&out);
        assert!(
            pixels.iter().any(|p| *p != pixels[0]),
            "{more:?}: nothing drawn"
        );
    }
}

// With no adapter to be had (no driver for the backend asked for), a clear error, not a panic.
#[cfg(all(feature = "render", target_os = "linux"))]
#[test]
fn render_without_an_adapter_says_so() {
    let torus = generate("torus", 200, "render-noadapter.obj");
    let out = temp("noadapter.png");
    let run = render_without_an_adapter(&[s(&torus), "--out", s(&out)]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run.stderr));
    assert!(
        text(&run.stderr).contains("no GPU adapter found") && text(&run.stderr).contains("mesa"),
        "{}",
        text(&run.stderr)
    );
    // A name wgpu does not know is what is wrong, not the machine's drivers; so is a backend of
    // another platform, and an empty value (which leaves wgpu none).
    let with_backend = |names: &str| {
        Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["render", s(&torus), "--out", s(&out)])
            .env("WGPU_BACKEND", names)
            .output()
            .expect("the binary runs")
    };
    for (names, said) in [
        (
            "metal",
            "error: no GPU adapter found: WGPU_BACKEND=metal names no backend this build has \
             (vulkan, gl)\n",
        ),
        (
            "",
            "error: WGPU_BACKEND is set but empty, which leaves wgpu no backend: unset it, or \
             name one (vulkan, gl, metal, dx12, webgpu)\n",
        ),
        (
            " , ",
            "error: WGPU_BACKEND is set but empty, which leaves wgpu no backend: unset it, or \
             name one (vulkan, gl, metal, dx12, webgpu)\n",
        ),
    ] {
        let run = with_backend(names);
        assert_eq!(run.status.code(), Some(1));
        assert_eq!(text(&run.stderr), said);
    }
    assert!(!out.exists());
    // A comma too many is passed over, as wgpu does (where there is a GL adapter).
    let run = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(["render", s(&torus), "--out", s(&out)])
        .env("WGPU_BACKEND", "gl,")
        .output()
        .expect("the binary runs");
    let err = text(&run.stderr);
    let required = std::env::var("MESHSEG_REQUIRE_ADAPTERS").is_ok_and(|v| v == "1");
    if required || !err.contains("no GPU adapter found") {
        assert_eq!(run.status.code(), Some(0), "{err}");
        std::fs::remove_file(&out).expect("written");
    }
    // Each name is checked: one wgpu knows beside one it does not was taken as the one.
    for (names, unknown) in [("vulcan,bogus", "vulcan"), ("gl, bogus", "bogus")] {
        let run = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["render", s(&torus), "--out", s(&out)])
            .env("WGPU_BACKEND", names)
            .output()
            .expect("the binary runs");
        assert_eq!(run.status.code(), Some(1));
        assert_eq!(
            text(&run.stderr),
            format!(
                "error: WGPU_BACKEND={names}: '{unknown}' is no backend wgpu knows (vulkan, gl, \
                 metal, dx12, webgpu, or a comma-separated list of them)\n"
            )
        );
        assert!(!out.exists());
    }
}

/// On a GL device (Mesa's llvmpipe, where wgpu finds no Vulkan) the picture is the Vulkan one
/// but for a few edge pixels of the multisampling; such devices cannot view a texture in a second
/// format, and the offscreen target once asked to (a panic). Without a GL adapter there is
/// nothing to compare, and the test says so (and fails, with `MESHSEG_REQUIRE_ADAPTERS=1`).
#[cfg(all(feature = "render", target_os = "linux"))]
#[test]
fn render_on_gl_draws_the_same_picture() {
    let torus = generate("torus", 2000, "render-gl.obj");
    let draw = |backend: &str| {
        let out = temp(&format!("torus-{backend}.png"));
        let run = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["render", s(&torus), "--out", s(&out), "--size", "160x100"])
            .env("WGPU_BACKEND", backend)
            .output()
            .expect("runs");
        let err = text(&run.stderr);
        if err.contains("no GPU adapter found") {
            // CI has both (Mesa's lavapipe and llvmpipe): there the comparison must run.
            let required = std::env::var("MESHSEG_REQUIRE_ADAPTERS").is_ok_and(|v| v == "1");
            assert!(!required, "MESHSEG_REQUIRE_ADAPTERS=1 but {backend}: {err}");
            return None;
        }
        assert_eq!(run.status.code(), Some(0), "{backend}: {err}");
        assert!(err.contains("on Gl") || backend != "gl", "{err}");
        Some(png_pixels(&out).0)
    };
    let Some(gl) = draw("gl") else {
        println!("no GL adapter: the GL picture was not drawn");
        return;
    };
    let Some(vulkan) = draw("vulkan") else {
        println!("no Vulkan adapter: the GL picture was drawn but not compared");
        return;
    };
    let differ = gl.iter().zip(&vulkan).filter(|(a, b)| a != b).count();
    assert!(
        differ * 100 < gl.len(),
        "{differ} of {} pixels differ",
        gl.len()
    );
}

/// A mapped input that another program truncates while it is read faults with SIGBUS: the
/// command line then says so and exits 1, where the signal ended it without a word. The fault
/// is sent by hand once the file is mapped, and so the handler in place (a real truncation
/// races the reader; a signal before the handler is swallowed by the standard library's).
#[cfg(target_os = "linux")]
#[test]
fn a_shrinking_input_is_reported() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let torus = generate("torus", 1_000_000, "shrinking.obj");
    let mut child = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .args(["analyze", s(&torus)])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let maps = format!("/proc/{}/maps", child.id());
    let name = torus.file_name().and_then(|n| n.to_str()).expect("a name");
    let mapped = || std::fs::read_to_string(&maps).is_ok_and(|m| m.contains(name));
    while !mapped() {
        let running = child.try_wait().expect("waits").is_none();
        assert!(running, "it ended before its input was seen mapped");
    }
    let pid = child.id().to_string();
    let kill = Command::new("kill").args(["-BUS", &pid]).status();
    assert!(kill.expect("kill runs").success());
    let out = child.wait_with_output().expect("it ends");
    let err = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{:?}: {err}",
        out.status.signal()
    );
    assert!(
        err.contains("error: an input file shrank while it was read"),
        "{err}"
    );
    // Truncated for real, it faults at an address in its map, which names it: in a batch the
    // message named no file. (Tried until the truncation comes before the parse has read it
    // all, as it all but always does.)
    // The first try reads the file the signal left whole.
    let named = (0..5).any(|k| {
        let shrinking = match k {
            0 => torus.clone(),
            _ => generate("torus", 1_000_000, "shrinking.obj"),
        };
        let mut child = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["analyze", s(&shrinking)])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let maps = format!("/proc/{}/maps", child.id());
        while !std::fs::read_to_string(&maps).is_ok_and(|m| m.contains(name)) {
            if child.try_wait().expect("waits").is_some() {
                return false;
            }
        }
        let file = std::fs::OpenOptions::new().write(true).open(&shrinking);
        file.and_then(|f| f.set_len(1000)).expect("truncated");
        let out = child.wait_with_output().expect("it ends");
        let said = format!("error: {}: shrank while it was read", shrinking.display());
        let err = text(&out.stderr);
        // Threads that fault together say it once: their lines came out interleaved.
        if err.contains("shrank") {
            assert!(err.starts_with(&said) && err.lines().count() == 1, "{err}");
        }
        out.status.code() == Some(1) && err.starts_with(&said)
    });
    assert!(named, "no truncation named its file");
    std::fs::remove_file(&torus).expect("remove");
}

/// In a batch, files are read rather than mapped: one that another program truncates while
/// it is read fails alone, named, and the next is still analysed (a mapped one faulted, which
/// ended the run). Tried until the truncation comes after the file is opened and before it is
/// read whole.
#[cfg(target_os = "linux")]
#[test]
fn a_shrinking_input_in_a_batch_fails_alone() {
    use std::process::Stdio;
    let small = generate("sphere", 200, "batch-small.obj");
    let alone = (0..5).any(|_| {
        let big = generate("torus", 1_000_000, "batch-shrinking.obj");
        let mut child = Command::new(env!("CARGO_BIN_EXE_meshseg"))
            .args(["analyze", "--json", s(&big), s(&small)])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let fds = format!("/proc/{}/fd", child.id());
        let open = || {
            std::fs::read_dir(&fds).is_ok_and(|d| {
                d.flatten()
                    .any(|e| std::fs::read_link(e.path()).is_ok_and(|l| l == big))
            })
        };
        while !open() {
            if child.try_wait().expect("waits").is_some() {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let file = std::fs::OpenOptions::new().write(true).open(&big);
        file.and_then(|f| f.set_len(1000)).expect("truncated");
        let out = child.wait_with_output().expect("it ends");
        let said = format!(
            "error: {}: shrank while it was read (another program wrote it meanwhile; ",
            big.display()
        );
        let lines: Vec<String> = text(&out.stdout).lines().map(str::to_string).collect();
        out.status.code() == Some(1)
            && text(&out.stderr).starts_with(&said)
            && lines.len() == 2
            && lines[0].contains("shrank while it was read")
            && lines[1].contains("\"faces\":200")
    });
    assert!(alone, "no truncation failed alone");
}

/// The camera's options on the generated plane (z = 0, 2 across), which has known pictures:
/// seen from the side (azimuth 90°) or from above (elevation 90°) it is edge on and covers no
/// pixel, which render says, writing no picture; turned by −30° it is the mirror of +30°, pixel for pixel inside the silhouette, since
/// the plane, its one colour and the light are symmetric about x = 0; an angle past a turn draws its angle within one.
#[cfg(feature = "render")]
#[test]
fn render_camera_options_on_a_plane() {
    let plane = generate("plane", 200, "render-plane.obj");
    let draw = |extra: &[&str]| {
        let out = temp("render-plane.png");
        let mut args = vec!["render", s(&plane), "--out", s(&out), "--size", "64x64"];
        args.extend(extra);
        let run = meshseg(&args);
        assert!(run.status.success(), "{args:?}: {}", text(&run.stderr));
        png_pixels(&out).0
    };
    let covered = |p: &[[u8; 4]]| p.iter().filter(|x| **x != p[0]).count();
    let front = draw(&["--azimuth", "0", "--elevation", "0"]);
    assert!(covered(&front) * 4 > front.len(), "{}", covered(&front));
    for (azimuth, elevation) in [("90", "0"), ("0", "90")] {
        let out = temp("render-plane-edge-on.png");
        let run = meshseg(&[
            "render",
            s(&plane),
            "--out",
            s(&out),
            "--size",
            "64x64",
            "--azimuth",
            azimuth,
            "--elevation",
            elevation,
        ]);
        let err = text(&run.stderr);
        assert_eq!(
            run.status.code(),
            Some(1),
            "azimuth {azimuth}, elevation {elevation}"
        );
        assert!(
            err.contains("no face covers a pixel from this view"),
            "{err}"
        );
        assert!(!out.exists());
    }
    // Angles past a turn are their angle in a turn: 1e9° drew 250.2°, not 280°.
    for (past, within) in [("1000000000", "280"), ("3600035", "35"), ("-719.5", "0.5")] {
        let drawn = (draw(&["--azimuth", past]), draw(&["--azimuth", within]));
        assert!(drawn.0 == drawn.1, "azimuth {past} against {within}");
    }
    let (left, right) = (draw(&["--azimuth", "30"]), draw(&["--azimuth", "-30"]));
    assert!(covered(&left) * 4 > left.len());
    // Inside the silhouette: its edge pixels' multisample coverage is not symmetric.
    let bg = left[0];
    let inside = |p: &[[u8; 4]], x: usize, y: usize| {
        (y - 1..=y + 1).all(|y| (x - 1..=x + 1).all(|x| p[64 * y + x] != bg))
    };
    let mut compared = 0;
    for y in 1..63 {
        for x in 1..63 {
            if inside(&left, x, y) && inside(&right, 63 - x, y) {
                assert_eq!(left[64 * y + x], right[64 * y + 63 - x], "({x}, {y})");
                compared += 1;
            }
        }
    }
    assert!(compared * 5 > left.len(), "{compared} pixels compared");
}

/// Without a display the viewer says so, and what runs without one (winit's own error named
/// the path of its source file).
#[cfg(all(feature = "viewer", target_os = "linux"))]
#[test]
fn the_viewer_without_a_display_says_so() {
    let sphere = generate("sphere", 100, "no-display.obj");
    let out = Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .arg(&sphere)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("the binary runs");
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr),
        "error: the viewer needs a display, and none is set (DISPLAY, WAYLAND_DISPLAY); \
         `meshseg analyze` and `meshseg render` run without one\n"
    );
}
