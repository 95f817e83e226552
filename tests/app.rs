//! The whole viewer driven by egui_kittest on the machine's adapter (lavapipe in CI): the
//! default mesh, opening by drop, several files and folders, a bad file, a file with a sliver
//! facet, shading by buttons and keys, the threshold, and picking a face by clicking its pixel.
#![cfg(feature = "viewer")]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use meshseg::analysis::{Class, NormalMethod};
use meshseg::app::{DialogPurpose, Export, MeshsegApp};
use meshseg::mesh::{FaceId, UnitFrame};
use meshseg::render::{ColourMode, EdgeColouring, Shading, UpAxis};

#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// The app on the device the window would have (`WGPU_BACKEND=gl` runs it on GL).
fn harness(paths: Vec<PathBuf>) -> Harness<'static, MeshsegApp> {
    harness_stepping(paths, 0.25)
}

/// The app, its frames `step` seconds apart (the harness's default is a quarter second).
fn harness_stepping(paths: Vec<PathBuf>, step: f32) -> Harness<'static, MeshsegApp> {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    meshseg::app::ask_for_the_adapters_limits(&mut setup);
    Harness::builder()
        .with_size(egui::vec2(1600.0, 1000.0))
        .with_step_dt(step)
        .with_accessibility_check(false)
        .wgpu_setup(setup)
        .build_eframe(move |cc| MeshsegApp::new(cc, paths))
}

/// Steps the app until `done` holds (background jobs run on their own threads).
fn wait_for(h: &mut Harness<'static, MeshsegApp>, done: impl Fn(&MeshsegApp) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(start.elapsed() < Duration::from_secs(60), "timed out");
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    h.step();
    h.step();
}

fn loaded(h: &mut Harness<'static, MeshsegApp>) {
    wait_for(h, |a| a.doc.is_some() && a.job.is_none());
}

/// Some label on screen contains `text`.
fn shows(h: &Harness<'static, MeshsegApp>, text: &str) -> bool {
    h.query_all_by_label_contains(text).next().is_some()
}

/// This run's folder for the files the tests write.
fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meshseg-app-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// `dir`, empty: a folder a test lists must not hold what an earlier run of the same process
/// id (ids are reused) left there.
fn fresh_dir(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).expect("dir");
}

fn temp(name: &str, contents: &str) -> PathBuf {
    let p = temp_dir().join(name);
    std::fs::write(&p, contents).expect("write");
    p
}

/// A tetrahedron: four faces, all convex.
const TETRA: &str =
    "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";
/// The tetrahedron less its last face.
const THREE: &str = "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\n";

#[test]
fn starts_on_the_default_mesh_with_every_class() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let app = h.state();
    let doc = app.doc.as_ref().expect("loaded");
    assert_eq!(doc.path, Path::new("default.obj"));
    assert!(
        doc.segmentation.counts.iter().all(|&n| n > 0),
        "{:?}",
        doc.segmentation.counts
    );
    assert_eq!(app.title(), "meshseg — default.obj");
    assert!(h.query_by_label("saddle_concave").is_some());
    // The picture shows the mesh: a good share of the view is in class colours.
    let image = h.render().expect("renders");
    let blue = Class::Convex.colour();
    let n = image
        .pixels()
        .filter(|p| (0..3).all(|k| (p.0[k] as i32 - blue[k] as i32).abs() < 40))
        .count();
    assert!(n > 500, "{n} blue pixels");
    // And each class is on screen: a face of it, near the view's middle, is the one under the
    // pointer there (the picture is lit, so its colours alone would not tell the classes).
    for class in Class::ALL {
        let (f, pos) =
            face_near_the_centre(&h, 40.0, |d, f| d.segmentation.classes[f.idx()] == class)
                .unwrap_or_else(|| panic!("no {class} face in view"));
        h.hover_at(pos);
        h.step();
        h.step();
        let app = h.state();
        let hovered = app.viewport.as_ref().and_then(|v| v.hovered);
        let doc = app.doc.as_ref().expect("loaded");
        assert_eq!(
            hovered.map(|g| doc.segmentation.classes[g.idx()]),
            Some(class),
            "{class}: face {f:?} at {pos:?}, {hovered:?} under the pointer"
        );
    }
}

/// The window manager is asked to keep the window within the device's largest texture, in
/// points at the current scale, asked anew when the scale changes: a window past it (16385
/// pixels wide on lavapipe) had egui-wgpu's surface configure panic.
#[test]
fn the_window_stays_within_the_largest_texture() {
    let mut h = harness(Vec::new());
    let largest = |h: &Harness<'static, MeshsegApp>| {
        h.output().viewport_output[&egui::ViewportId::ROOT]
            .commands
            .iter()
            .find_map(|c| match c {
                egui::ViewportCommand::MaxInnerSize(size) => Some(*size),
                _ => None,
            })
    };
    h.ctx.set_pixels_per_point(2.0);
    h.step();
    let at_two = largest(&h).expect("asked at the new scale");
    h.step();
    assert_eq!(largest(&h), None, "asked once");
    h.ctx.set_pixels_per_point(1.0);
    h.step();
    let at_one = largest(&h).expect("asked at the new scale");
    assert_eq!(at_one, 2.0 * at_two);
    assert_eq!(at_one.x, at_one.y);
    // The device's limit, a whole number of pixels, at least what wgpu's defaults allow.
    assert!(at_one.x >= 2048.0 && at_one.x.fract() == 0.0, "{at_one:?}");
}

#[test]
fn a_dropped_file_opens_and_a_bad_one_keeps_the_mesh() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let good = temp("tetra.obj", TETRA);
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(good.clone())));
    h.step();
    wait_for(&mut h, |a| {
        a.doc.as_ref().is_some_and(|d| d.path == good) && a.job.is_none()
    });
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(4));
    assert_eq!(h.state().title(), "meshseg — tetra.obj");

    let bad = temp("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    h.input_mut().dropped_files.push(Arc::new(Dropped(bad)));
    h.step();
    wait_for(&mut h, |a| a.error.is_some());
    let err = h.state().error.clone().expect("error");
    assert!(err.contains("bad.obj: line 4"), "{err}");
    // The old mesh stays, and the message is on screen until dismissed.
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(good));
    assert!(h.query_by_label_contains("line 4").is_some());
    assert!(h.query_by_label("Open without such faces").is_none());
    h.get_by_label("OK").click();
    h.step();
    h.step();
    assert!(h.state().error.is_none());
}

/// An ASCII STL tetrahedron with a sliver facet (two corners at one position).
fn sliver_stl() -> String {
    let [a, b, c, d] = ["0 0 0", "1 0 0", "0 1 0", "0 0 1"];
    let mut stl = String::from("solid s\n");
    for t in [[a, c, b], [a, b, d], [b, b, c], [a, d, c], [b, c, d]] {
        stl.push_str("facet normal 0 0 0\nouter loop\n");
        for v in t {
            stl.push_str(&format!("vertex {v}\n"));
        }
        stl.push_str("endloop\nendfacet\n");
    }
    stl + "endsolid s\n"
}

// A sliver facet (two corners at one position) fails the load with a button that opens the
// file without such facets, which the mesh panel then counts.
#[test]
fn a_file_with_a_sliver_opens_without_it_on_request() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let sliver = temp("sliver.stl", &sliver_stl());
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(sliver.clone())));
    h.step();
    wait_for(&mut h, |a| a.error.is_some());
    assert!(
        h.query_by_label_contains("two corners at the same position")
            .is_some()
    );
    // A method chosen while the error shows (analysing the mesh shown with it) is the one
    // the file then opens with.
    let angle = meshseg::analysis::Settings {
        normals: meshseg::analysis::NormalMethod::Angle,
        ..Default::default()
    };
    let ctx = h.ctx.clone();
    h.state_mut().set_settings(angle, &ctx);
    wait_for(&mut h, |a| a.job.is_none());
    h.get_by_label("Open without such faces").click();
    h.step();
    wait_for(&mut h, |a| {
        a.doc.as_ref().is_some_and(|d| d.path == sliver) && a.job.is_none()
    });
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!((doc.report.faces, doc.report.dropped_facets), (4, 1));
    assert_eq!(doc.analysis.settings, angle);
    assert!(h.state().error.is_none());
    assert!(h.query_by_label("dropped faces (collapsed)").is_some());
}

#[test]
fn shading_buttons_and_keys() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    h.get_by_label("Flat (1)").click();
    h.step();
    assert_eq!(h.state().shading(), Some(Shading::Flat));
    h.key_press(egui::Key::Num2);
    h.step();
    assert_eq!(h.state().shading(), Some(Shading::Gouraud));
    h.key_press(egui::Key::Num3);
    h.step();
    assert_eq!(h.state().shading(), Some(Shading::Phong));
    h.get_by_label("Gouraud (2)").click();
    h.step();
    assert_eq!(h.state().shading(), Some(Shading::Gouraud));
    // The colour modes, the HK baseline's classes among them.
    h.get_by_label("HK classes").click();
    h.step();
    assert_eq!(h.state().colour(), Some(ColourMode::HkClass));
    h.get_by_label("Classes").click();
    h.step();
    assert_eq!(h.state().colour(), Some(ColourMode::Class));
    // HK's K and H on the colour map, each with its own robust range.
    let doc = h.state().doc.clone().expect("loaded");
    for (label, mode, values) in [
        (
            "HK K",
            ColourMode::HkGaussian,
            &doc.analysis.hk.face_gaussian,
        ),
        ("HK H", ColourMode::HkMean, &doc.analysis.hk.face_mean),
    ] {
        h.get_by_label(label).click();
        h.step();
        assert_eq!(h.state().colour(), Some(mode));
        let range = h.state().viewport.as_ref().map(|v| v.draw.range);
        assert_eq!(range, meshseg::render::colormap::robust_range(values));
    }
    // K and H each have a histogram, shown while it is the one drawn.
    let shown = |h: &Harness<'static, MeshsegApp>, title: &str| shows(h, &format!("{title} ("));
    assert!(shown(&h, "HK mean curvature H"));
    assert!(!shown(&h, "HK Gaussian curvature K"));
    h.get_by_label("HK K").click();
    h.run();
    assert!(shown(&h, "HK Gaussian curvature K"));
    h.get_by_label("Classes").click();
    h.run();
    assert!(!shown(&h, "HK Gaussian curvature K") && !shown(&h, "HK mean curvature H"));
    h.get_by_label("HK H").click();
    h.run();
    // A range set is kept for its unit: H's (1/length) while K (1/length²) is shown with its
    // own, and back.
    h.state_mut().set_range(Some(0.125));
    h.get_by_label("HK K").click();
    h.step();
    let k = meshseg::render::colormap::robust_range(&doc.analysis.hk.face_gaussian);
    assert_eq!(Some(h.state().current_range()), k);
    h.state_mut().set_range(Some(7.0));
    for (label, range) in [("Face curvature", 0.125), ("HK K", 7.0), ("HK H", 0.125)] {
        h.get_by_label(label).click();
        h.step();
        assert_eq!(h.state().current_range(), range, "{label}");
        let drawn = h.state().viewport.as_ref().map(|v| v.draw.range);
        assert_eq!(drawn, Some(range), "{label}");
    }
}

/// The patches panel lists the largest patches by area as the patches CSV has them; a click
/// selects the patch's first face; a new τ's patches replace the list once counted.
#[test]
fn patches_panel_lists_the_largest_and_selects_them() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let doc = h.state().doc.clone().expect("loaded");
    let all = doc.analysis.patch_summaries(&doc.segmentation);
    let largest = (0..all.len())
        .max_by(|&a, &b| all[a].area.total_cmp(&all[b].area).then(b.cmp(&a)))
        .expect("patches");
    let count = format!("{} patches; the largest by area:", all.len());
    assert!(h.query_by_label(&count).is_some(), "{count}");
    h.get_by_label(&format!("patch {largest}")).click();
    h.step();
    h.step();
    assert_eq!(h.state().selected, Some(all[largest].first_face));
    let face = all[largest].first_face;
    assert_eq!(doc.segmentation.patch_of_face[face.idx()] as usize, largest);
    assert!(
        face.idx() == 0
            || doc.segmentation.patch_of_face[..face.idx()]
                .iter()
                .all(|&p| p as usize != largest)
    );

    h.state_mut().set_tau(0.5);
    wait_for(&mut h, |a| !a.patches_pending());
    h.step();
    let doc = h.state().doc.clone().expect("loaded");
    let count = format!(
        "{} patches; the largest by area:",
        doc.segmentation.patch_count
    );
    assert!(h.query_by_label(&count).is_some(), "{count}");
}

/// In patch colours a new τ's patches, counted on another thread, recolour the view when they
/// arrive: the picture then differs from the one of the old patches.
#[test]
fn patch_colours_follow_a_new_threshold() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    h.get_by_label("Patches").click();
    h.step();
    assert_eq!(h.state().colour(), Some(ColourMode::Patch));
    let dir = std::env::temp_dir().join(format!("meshseg-app-patches-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let shot = |h: &mut Harness<'static, MeshsegApp>, name: &str| {
        let p = dir.join(name);
        h.state_mut()
            .export(Export::Screenshot, &p)
            .unwrap_or_else(|e| panic!("{e}"));
        h.state_mut().finish_exports();
        std::fs::read(&p).expect("PNG")
    };
    let before = shot(&mut h, "before.png");
    let old = h
        .state()
        .doc
        .as_ref()
        .expect("loaded")
        .segmentation
        .patch_count;
    h.state_mut().set_tau(0.5);
    wait_for(&mut h, |a| !a.patches_pending());
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_ne!(doc.segmentation.patch_count, old);
    assert_eq!(doc.segmentation, doc.analysis.segment(&doc.topology, 0.5));
    assert!(shot(&mut h, "after.png") != before);
}

#[test]
fn view_menu_sets_the_up_axis() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    assert_eq!(h.state().up_axis(), Some(UpAxis::Y));
    h.get_by_label("View").click();
    h.run();
    h.get_by_label("+Z up").click();
    h.run();
    assert_eq!(h.state().up_axis(), Some(UpAxis::Z));
    assert_eq!(h.state().prefs.up, "z");
    h.get_by_label("View").click();
    h.run();
    h.get_by_label("+Y up").click();
    h.run();
    assert_eq!(h.state().up_axis(), Some(UpAxis::Y));
}

#[test]
fn histograms_switch_to_the_log_axis() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    assert!(!h.state().prefs.log_x);
    // The three linear histograms each say what they clipped; the log axis spans every value.
    let clipped = |h: &Harness<'static, MeshsegApp>| {
        h.query_all_by_label_contains("clipped into the end bins")
            .count()
    };
    assert_eq!(clipped(&h), 3);
    h.get_by_label("log x").click();
    h.run();
    assert!(h.state().prefs.log_x);
    assert_eq!(clipped(&h), 0);
}

#[test]
fn threshold_changes_the_counts_to_the_cores() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let tau = 0.05;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "τ")
        .set_value_accesskit(tau);
    h.step();
    h.step();
    let app = h.state();
    let doc = app.doc.as_ref().expect("loaded");
    assert!((app.tau - tau).abs() < 1e-9, "τ is {}", app.tau);
    let core = doc.analysis.segment(&doc.topology, tau);
    assert_eq!(doc.segmentation.counts, core.counts);
    assert_eq!(doc.segmentation.classes, core.classes);
    let at_zero = doc.analysis.segment(&doc.topology, 0.0);
    assert!(core.counts[Class::Flat as usize] > at_zero.counts[Class::Flat as usize]);
    // The panel shows the new counts, and the patches once they are counted.
    let flat = core.counts[Class::Flat as usize].to_string();
    assert!(
        h.get_all_by_label(&flat).next().is_some(),
        "no label {flat}"
    );
    wait_for(&mut h, |a| !a.patches_pending());
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.segmentation.patch_count, core.patch_count);
    assert_eq!(doc.segmentation.patch_of_face, core.patch_of_face);
    let label = format!("patches: {}", core.patch_count);
    assert!(h.query_by_label(&label).is_some(), "no label {label}");
}

/// [`TETRA`] scaled by `s`.
fn scaled_tetra(s: f64) -> String {
    placed_tetra(|p| s * p)
}

/// [`TETRA`] with each vertex `p` at `place(p)`.
fn placed_tetra(place: impl Fn(glam::DVec3) -> glam::DVec3) -> String {
    TETRA
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(v) => {
                let p: Vec<f64> = v.split(' ').map(|x| x.parse().expect("a number")).collect();
                let q = place(glam::DVec3::new(p[0], p[1], p[2]));
                format!("v {} {} {}\n", q.x, q.y, q.z)
            }
            None => format!("{l}\n"),
        })
        .collect()
}

/// A colour range set on one mesh carries to the next of about its size (a folder of scans in
/// one unit), but not to one a thousand times larger, whose curvatures are a thousandth.
#[test]
fn a_set_range_carries_to_meshes_of_the_same_size() {
    let mut h = harness(vec![temp("tetra-1.obj", &scaled_tetra(1.0))]);
    loaded(&mut h);
    h.get_by_label("Face curvature").click();
    h.run();
    h.state_mut().set_range(Some(0.5));
    for (s, kept) in [(2.0, true), (2000.0, false)] {
        let path = temp(&format!("tetra-{s}.obj"), &scaled_tetra(s));
        h.input_mut()
            .dropped_files
            .push(Arc::new(Dropped(path.clone())));
        h.step();
        wait_for(&mut h, |a| {
            a.doc.as_ref().is_some_and(|d| d.path == path) && a.job.is_none()
        });
        // Every edge of the regular tetrahedron 2s across has κ(M) = 2/s and nM·nE = 1, so
        // every face's curvature, and the map's own range, is 2/s.
        let range = h.state().current_range();
        if kept {
            assert_eq!(range, 0.5, "scale {s}");
        } else {
            assert!(
                (range - 2.0 / s).abs() < 1e-12 * range,
                "scale {s}: {range}"
            );
        }
    }
}

/// Under the normal-variation variant the inspector's table is of its κ'_AB, with the paper's
/// κ_AB beside it, not of the paper's factors: its header said κ_AB over the variant's values,
/// beside the paper's κ(M) and nM·nE, and explained them by the paper's rules.
#[test]
fn the_inspector_names_the_variant_it_shows() {
    let mut h = harness(vec![temp("variant-tetra.obj", &scaled_tetra(1.0))]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().select(Some(FaceId(0)));
    let variant = meshseg::analysis::Settings {
        curvature: meshseg::analysis::CurvatureMethod::Normal,
        ..Default::default()
    };
    h.state_mut().set_settings(variant, &ctx);
    wait_for(&mut h, |a| a.job.is_none());
    h.run();
    assert!(h.query_by_label("κ'_AB").is_some());
    assert!(h.query_by_label("paper's κ_AB").is_some());
    assert!(h.query_by_label("κ(M)").is_none());
    let doc = h.state().doc.clone().expect("loaded");
    let sig = meshseg::numeric::significant;
    for hedge in doc.topology.face_halfedges(FaceId(0)) {
        let e = doc.topology.edge(hedge).idx();
        let variant = doc.analysis.edges.normal.get(e).expect("defined");
        let paper = doc.analysis.edges.paper.get(e).expect("defined");
        // Every edge of the regular tetrahedron 2 across has κ_AB = 2, and κ'_AB = 1/√3: the
        // far vertices' normals are their directions from the centre, so (nD − nC)·(D − C) is
        // |D − C|²/√3.
        assert!((paper - 2.0).abs() < 1e-12, "{paper}");
        assert!((variant - 3f64.sqrt().recip()).abs() < 1e-12, "{variant}");
        for x in [variant, paper] {
            assert!(
                h.query_all_by_label(&sig(x, 7)).next().is_some(),
                "{x} not shown"
            );
        }
    }
}

/// The settings are saved with a file whose name is not UTF-8 among the recent ones, which is
/// left out of them: serde cannot write such a path as a string, and eframe then saved nothing.
/// (Linux: macOS refuses such a name.)
#[cfg(target_os = "linux")]
#[test]
fn settings_are_saved_beside_a_name_that_is_not_utf8() {
    use std::os::unix::ffi::OsStrExt;
    #[derive(Default)]
    struct Store(std::collections::HashMap<String, String>);
    impl eframe::Storage for Store {
        fn get_string(&self, key: &str) -> Option<String> {
            self.0.get(key).cloned()
        }
        fn set_string(&mut self, key: &str, value: String) {
            self.0.insert(key.to_string(), value);
        }
        fn remove_string(&mut self, key: &str) {
            self.0.remove(key);
        }
        fn flush(&mut self) {}
    }
    let plain = temp("plain-name.obj", TETRA);
    let odd = plain.with_file_name(std::ffi::OsStr::from_bytes(b"odd-\xffname.obj"));
    std::fs::write(&odd, TETRA).expect("write");
    let mut h = harness(vec![plain.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    // The name's U+FFFD has no glyph in egui's fonts: drawn as a box, as the app draws it.
    ctx.set_missing_glyph_policy(egui::MissingGlyphPolicy::Tofu);
    h.state_mut().open(odd.clone(), Some(ctx));
    wait_for(&mut h, |a| {
        a.doc.as_ref().is_some_and(|d| d.path == odd) && a.job.is_none()
    });
    h.state_mut().prefs.shading = "gouraud".into();
    let mut store = Store::default();
    eframe::App::save(h.state_mut(), &mut store);
    let saved: meshseg::app::Prefs =
        eframe::get_value(&store, eframe::APP_KEY).expect("the settings saved");
    assert_eq!(saved.shading, "gouraud");
    assert_eq!(saved.recent, vec![plain]);
}

/// A file loaded before the view is first drawn is framed for the view's shape once it is:
/// in a window taller than wide it was framed for a square view, and cut off at the sides
/// until F framed it again.
#[test]
fn a_mesh_shown_first_is_framed_for_the_view() {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    meshseg::app::ask_for_the_adapters_limits(&mut setup);
    let paths = vec![temp("first-framed.obj", TETRA)];
    let mut h = Harness::builder()
        .with_size(egui::vec2(900.0, 1000.0))
        .with_accessibility_check(false)
        .wgpu_setup(setup)
        .build_eframe(move |cc| MeshsegApp::new(cc, paths));
    loaded(&mut h);
    let view = h.state().viewport.as_ref().expect("a view");
    assert!(view.rect.width() < view.rect.height(), "{:?}", view.rect);
    let shown = view.camera;
    h.state_mut().viewport.as_mut().expect("a view").fit();
    assert_eq!(shown, h.state().viewport.as_ref().expect("a view").camera);
}

/// Values read at any scale: on a tetrahedron 1e5 across, whose curvatures are near 1e-5, the
/// inspector, the Mesh panel and the legend give significant digits (fixed decimals showed
/// 0.000000 and 0.000).
#[test]
fn values_of_a_large_mesh_show_their_digits() {
    let mut h = harness(vec![temp("big-tetra.obj", &scaled_tetra(1e5))]);
    loaded(&mut h);
    h.state_mut().select(Some(FaceId(0)));
    h.get_by_label("Face curvature").click();
    h.run();
    let doc = h.state().doc.clone().expect("loaded");
    let sig = meshseg::numeric::significant;
    let e = doc
        .topology
        .edge(doc.topology.face_halfedges(FaceId(0)).next().expect("3"));
    let kappa = doc.analysis.edge_curvature().get(e.idx()).expect("closed");
    // The regular tetrahedron 2s across: κ = 2/s on every edge (as on the smaller ones).
    assert!((kappa - 2e-5).abs() < 1e-12 * 2e-5, "{kappa}");
    let face = doc.analysis.face_curvature.get(0).expect("closed");
    let area = meshseg::tables::surface_area(&doc);
    let range =
        meshseg::render::colormap::robust_range(&doc.analysis.face_curvature).expect("a range");
    for text in [
        sig(kappa, 7),
        format!("face curvature: {}", sig(face, 7)),
        sig(area, 7),
        sig(range, 3),
    ] {
        assert!(!text.contains("0.000"), "{text}");
        assert!(shows(&h, &text), "{text} not shown");
    }
}

/// The colour scale's labels, `-range` and `range` at its ends, lie inside the view: centred on
/// the bar's ends, the left one's minus sign was cut off by the view's left edge.
#[test]
fn the_colour_scale_is_labelled_inside_the_view() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    h.get_by_label("Face curvature").click();
    h.run();
    // Five characters at the left end, as "-88.4" on fandisk's HK K.
    h.state_mut().set_range(Some(12.5));
    h.run();
    let view = h.state().viewport.as_ref().expect("wgpu").rect;
    let range = h.state().current_range();
    let sig = meshseg::numeric::significant;
    let ends = [sig(-range, 3), sig(range, 3)];
    let mut found = Vec::new();
    let mut stack: Vec<egui::Shape> = h.output().shapes.iter().map(|c| c.shape.clone()).collect();
    while let Some(shape) = stack.pop() {
        match shape {
            egui::Shape::Vec(inner) => stack.extend(inner),
            // Those on the view (the range's number field in the side panel is not).
            egui::Shape::Text(t)
                if ends.iter().any(|e| e.as_str() == t.galley.text())
                    && view.intersects(t.visual_bounding_rect()) =>
            {
                found.push((t.galley.text().to_string(), t.visual_bounding_rect()));
            }
            _ => {}
        }
    }
    assert_eq!(found.len(), 2, "{found:?} for {ends:?}");
    for (text, rect) in found {
        assert!(
            view.contains_rect(rect),
            "{text} at {rect:?}, outside {view:?}"
        );
    }
}

/// A 200-gon's inspector lists 64 edges and vertices and says how many more there are (a
/// 20000-gon's rows were laid out every frame), with a vertex looked up by number listed too.
#[test]
fn a_large_polygon_is_inspected_in_part() {
    let n = 200;
    let mut obj = String::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * f64::from(i) / f64::from(n);
        obj += &format!("v {} {} 0\n", t.cos(), t.sin());
    }
    obj += "f";
    for i in 1..=n {
        obj += &format!(" {i}");
    }
    obj += "\n";
    let mut h = harness(vec![temp("200-gon.obj", &obj)]);
    loaded(&mut h);
    h.state_mut()
        .go_to_vertex(150)
        .expect("a vertex of the mesh");
    h.run();
    assert_eq!(h.state().selected, Some(FaceId(0)));
    assert!(
        h.query_by_label("and 136 more edges, not listed (the edge CSV has them all)")
            .is_some()
    );
    assert!(shows(&h, "63, … (200 in all)"));
    assert!(shows(&h, "vertex 63 (") && !shows(&h, "vertex 64 ("));
    assert!(shows(&h, "vertex 150 ("));
}

#[test]
fn clicking_a_face_shows_its_edge_curvatures() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    // A face near the middle of a bump, facing the camera.
    let (face, pos) = face_near_the_centre(&h, 40.0, |d, f| {
        d.segmentation.classes[f.idx()] != Class::Flat
    })
    .expect("a curved face in view");
    let view = h.state().viewport.as_ref().expect("wgpu").rect;
    h.hover_at(pos);
    h.step();
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.step();
    assert_eq!(h.state().selected, Some(face));
    assert!(h.query_by_label(&format!("face {}", face.0)).is_some());
    // The inspector's table fits its panel: the view keeps its size, so the face stays under
    // the pointer.
    let rect = h.state().viewport.as_ref().map(|v| v.rect);
    assert_eq!(rect, Some(view), "the view changed size");
    // Its patch, as the patches CSV numbers and counts it.
    let doc = h.state().doc.clone().expect("loaded");
    let patch = doc.segmentation.patch_of_face[face.idx()];
    let size = doc.analysis.patch_summaries(&doc.segmentation)[patch as usize].faces;
    let s = if size == 1 { "" } else { "s" };
    let label = format!("patch {patch}: {size} face{s}");
    assert!(h.query_by_label(&label).is_some(), "{label}");
    // Each edge's κ_AB, as `meshseg analyze` writes it in the edge CSV, is in the inspector.
    let mut csv = Vec::new();
    meshseg::tables::write_edges_csv(&doc, &mut csv).expect("CSV");
    let csv = String::from_utf8(csv).expect("utf-8");
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    for hedge in doc.topology.face_halfedges(face) {
        let e = doc.topology.edge(hedge);
        let row = &rows[e.idx()];
        let [v0, v1] = doc.topology.edge_vertices(e);
        assert_eq!(
            (row[0].clone(), row[1].clone()),
            (v0.0.to_string(), v1.0.to_string())
        );
        let kappa: f64 = row[2].parse().expect("interior edge");
        // To seven significant digits, as the report writes numbers.
        let shown = meshseg::numeric::significant(kappa, 7);
        assert!(
            h.get_all_by_label(&shown).next().is_some(),
            "κ {shown} of edge {}–{} not shown",
            v0.0,
            v1.0
        );
        assert!(h.query_by_label(&format!("{}–{}", v0.0, v1.0)).is_some());
    }
    // A new τ: once its patches are counted (on another thread, so whether "being counted"
    // shows first depends on the machine), the face's patch is the new one, as they number it.
    h.state_mut().set_tau(0.5);
    h.step();
    wait_for(&mut h, |a| !a.patches_pending());
    h.step();
    let doc = h.state().doc.clone().expect("loaded");
    let patch = doc.segmentation.patch_of_face[face.idx()];
    let size = doc.analysis.patch_summaries(&doc.segmentation)[patch as usize].faces;
    let s = if size == 1 { "" } else { "s" };
    let label = format!("patch {patch}: {size} face{s}");
    assert!(h.query_by_label(&label).is_some(), "{label}");
}

#[test]
fn exports_write_the_files() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let dir = std::env::temp_dir().join(format!("meshseg-app-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let app = h.state_mut();
    // A new τ counts its patches on another thread; the exports that write them count them
    // on theirs, so they write the new τ's, not the last ones the document holds.
    app.set_tau(0.05);
    for (what, name) in [
        (Export::Screenshot, "view.png"),
        (Export::Ply, "segmented.ply"),
        (Export::FacesCsv, "faces.csv"),
        (Export::EdgesCsv, "edges.csv"),
        (Export::VerticesCsv, "vertices.csv"),
        (Export::PatchesCsv, "patches.csv"),
    ] {
        let p = dir.join(name);
        app.export(what, &p)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    app.finish_exports();
    assert_eq!(app.error, None);
    for name in [
        "view.png",
        "segmented.ply",
        "faces.csv",
        "edges.csv",
        "vertices.csv",
        "patches.csv",
    ] {
        let size = std::fs::metadata(dir.join(name)).map(|m| m.len());
        assert!(size.as_ref().is_ok_and(|&n| n > 100), "{name}: {size:?}");
    }
    assert!(
        app.patches_pending(),
        "the exports did not wait for the count"
    );
    wait_for(&mut h, |a| !a.patches_pending());
    let doc = h.state().doc.as_ref().expect("loaded");
    let expected = doc.analysis.segment(&doc.topology, 0.05);
    assert_eq!(doc.segmentation, expected);
    let patches = std::fs::read_to_string(dir.join("patches.csv")).expect("CSV");
    assert_eq!(patches.lines().count(), expected.patch_count + 1);
    let rows = |name: &str| {
        let text = std::fs::read_to_string(dir.join(name)).expect("CSV");
        text.lines().count() - 1
    };
    assert_eq!(rows("faces.csv"), doc.report.faces);
    assert_eq!(rows("edges.csv"), doc.report.edges);
    assert_eq!(rows("vertices.csv"), doc.report.vertices);
    let png = std::fs::read(dir.join("view.png")).expect("PNG");
    assert_eq!(&png[1..4], b"PNG");
    // The PLY reads back as the same mesh: the same faces, and the positions to the f32s it
    // stores.
    let back = meshseg::io::load(&dir.join("segmented.ply")).expect("PLY loads");
    assert_eq!(back.mesh.face_vertices(), doc.loaded.mesh.face_vertices());
    assert_eq!(back.mesh.face_offsets(), doc.loaded.mesh.face_offsets());
    let f32s = |p: &meshseg::mesh::Mesh| -> Vec<[f32; 3]> {
        p.positions()
            .iter()
            .map(|q| q.to_array().map(|x| x as f32))
            .collect()
    };
    assert_eq!(f32s(&back.mesh), f32s(&doc.loaded.mesh));
    // Its faces carry the classes and patches of the τ set just before the export (the reader
    // passes over those fields, so they are walked here: count, indices, colour, class, patch).
    let bytes = std::fs::read(dir.join("segmented.ply")).expect("PLY");
    let end = b"end_header\n";
    let body = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("a header")
        + end.len();
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    let mut at = body + 24 * doc.report.vertices;
    for f in 0..doc.report.faces {
        at += 4 + 4 * u32_at(at) as usize + 3;
        assert_eq!(bytes[at], expected.classes[f] as u8, "face {f}'s class");
        assert_eq!(
            u32_at(at + 1),
            expected.patch_of_face[f],
            "face {f}'s patch"
        );
        at += 5;
    }
    assert_eq!(at, bytes.len());
    // The τ matters: at 0 the default mesh has other patches.
    let at_zero = doc.analysis.segment(&doc.topology, 0.0);
    assert_ne!(at_zero.patch_of_face, expected.patch_of_face);
}

// A double-click fits the view and leaves the face its first click selected: its second
// click used to pick again, in the fitted view, whatever lay under the pointer there.
#[test]
fn a_double_click_fits_the_view_and_keeps_the_selection() {
    // Frames a sixtieth of a second apart, as a window's: egui counts a double-click within
    // 0.3 s.
    let mut h = harness_stepping(Vec::new(), 1.0 / 60.0);
    loaded(&mut h);
    // Zoomed in and panned, so that the fitted view puts another face under the pointer.
    if let Some(v) = h.state_mut().viewport.as_mut() {
        v.camera.zoom(0.4, None);
        v.camera.pan(0.15, 0.1);
        v.invalidate();
    }
    h.step();
    h.step();
    let zoomed = h.state().viewport.as_ref().map(|v| v.camera);
    let (face, pos) = face_near_the_centre(&h, 0.0, |_, _| true).expect("a face in view");
    h.hover_at(pos);
    h.step();
    h.step();
    assert_eq!(
        h.state().viewport.as_ref().and_then(|v| v.hovered),
        Some(face)
    );
    for pressed in [true, false, true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    assert_eq!(h.state().selected, Some(face));
    // The fitted view, as F gives it, has another face (or none) under the pointer.
    let camera = |h: &Harness<'static, MeshsegApp>| h.state().viewport.as_ref().map(|v| v.camera);
    let double_clicked = camera(&h);
    assert_ne!(double_clicked, zoomed);
    h.key_press(egui::Key::F);
    h.step();
    assert_eq!(camera(&h), double_clicked);
    h.step();
    let under = h.state().viewport.as_ref().and_then(|v| v.hovered);
    assert_ne!(under, Some(face));
}

// Dragging τ's line on the edge histogram past its last bar, and holding the pointer still
// there, keeps one τ: the axis spans the bins, not the line (it used to widen under the line,
// so the value under a still pointer grew frame after frame), and the value is the pointer's,
// not the one a frame behind.
#[test]
fn a_drag_held_still_on_the_histogram_keeps_its_tau() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let label = h.get_by_label_contains("edge cross curvature (").rect();
    // The plot, 110 points high, is drawn under its label; the pointer ends past its last bar,
    // at the window's right edge.
    let y = label.bottom() + 55.0;
    let start = egui::pos2(label.left() + 150.0, y);
    let end = egui::pos2(1597.0, y);
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    h.hover_at(end);
    h.step();
    let first = h.state().tau;
    for _ in 0..6 {
        h.step();
    }
    let held = h.state().tau;
    h.drop_at(end);
    h.step();
    assert!(first > 0.0, "{first}");
    assert_eq!(held, first);
    assert_eq!(h.state().tau, first);
    // The segmentation is the library's at that τ.
    wait_for(&mut h, |a| !a.patches_pending());
    let doc = h.state().doc.clone().expect("loaded");
    assert_eq!(doc.segmentation, doc.analysis.segment(&doc.topology, first));
    // The edges drawn by sign are flat within it too.
    let drawn = h.state().viewport.as_ref().map(|v| v.draw.tau);
    assert_eq!(drawn, Some(first));
}

// "Edge signs" draws the wireframe in the edges' signs; W hiding the wireframe ends them too,
// where it used to leave their switch on over nothing drawn.
#[test]
fn hiding_the_wireframe_ends_the_edge_signs() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let drawn = |h: &Harness<'static, MeshsegApp>| {
        let v = h.state().viewport.as_ref().expect("wgpu");
        (
            v.draw.wireframe,
            v.draw.edge_colouring,
            h.state().prefs.edge_signs,
        )
    };
    h.get_by_label("Edge signs").click();
    h.step();
    assert_eq!(drawn(&h), (true, EdgeColouring::Sign, true));
    h.key_press(egui::Key::W);
    h.step();
    assert_eq!(drawn(&h), (false, EdgeColouring::Plain, false));
    h.key_press(egui::Key::W);
    h.step();
    assert_eq!(drawn(&h), (true, EdgeColouring::Plain, false));
    // W only alone: Ctrl+W, Alt+W, Shift+W leave it.
    for m in [
        egui::Modifiers::COMMAND,
        egui::Modifiers::ALT,
        egui::Modifiers::SHIFT,
    ] {
        h.key_press_modifiers(m, egui::Key::W);
        h.step();
        assert_eq!(drawn(&h), (true, EdgeColouring::Plain, false), "{m:?}");
    }
}

// A colour chosen while no mesh is shown (the first file failed, or is still loading) is the
// one the next mesh is drawn in (the choice was saved but not taken).
#[test]
fn a_colour_chosen_before_the_first_mesh_takes() {
    let missing = std::env::temp_dir().join(format!("meshseg-app-none-{}.obj", std::process::id()));
    let mut h = harness(vec![missing]);
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert!(h.state().doc.is_none());
    h.state_mut().set_colour(ColourMode::Plain);
    let ctx = h.ctx.clone();
    h.state_mut().open(temp("first.obj", TETRA), Some(ctx));
    loaded(&mut h);
    let colour = h.state().viewport.as_ref().map(|v| v.draw.colour);
    assert_eq!(colour, Some(ColourMode::Plain));
}

// An export that cannot be written says so in a window of its own, not as a file that did not
// open, and the mesh stays.
#[test]
fn a_failed_export_is_titled_as_one() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let missing = std::env::temp_dir()
        .join(format!("meshseg-app-no-such-dir-{}", std::process::id()))
        .join("faces.csv");
    h.state_mut().save(Export::FacesCsv, &missing);
    wait_for(&mut h, |a| a.error.is_some());
    let err = h.state().error.clone().expect("error");
    assert!(err.contains("faces.csv"), "{err}");
    assert!(h.query_by_label("Could not save the file").is_some());
    assert!(h.query_by_label("Could not open the file").is_none());
    assert!(h.state().doc.is_some());
}

/// A reader of `pipe` that opens it only when told, or after 20 s, so that an export that
/// holds the window cannot hang the test; whether it has opened the pipe yet.
type HeldReader = (
    std::sync::mpsc::Sender<()>,
    Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<std::io::Result<Vec<u8>>>,
);

fn held_reader(pipe: &Path) -> HeldReader {
    let (go, told) = std::sync::mpsc::channel::<()>();
    let opened = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (pipe, flag) = (pipe.to_path_buf(), Arc::clone(&opened));
    let reader = std::thread::spawn(move || {
        let _ = told.recv_timeout(Duration::from_secs(20));
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
        std::fs::read(pipe)
    });
    (go, opened, reader)
}

/// An export is written on a thread of its own: the window goes on, and says what it saves,
/// while the file cannot take the table (here a pipe nobody reads yet); it used to freeze
/// until the write ended. The table written is the one of the mesh and τ at the time of the
/// save, whatever is asked next. So is the view's PNG, taken at once: it was written on the UI
/// thread.
#[test]
fn an_export_leaves_the_window_free() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let pipe = fifo("faces-export.csv");
    let table = |h: &Harness<'static, MeshsegApp>| {
        let mut table = Vec::new();
        let doc = h.state().doc.as_ref().expect("loaded");
        meshseg::tables::write_faces_csv(doc, &mut table).expect("table");
        table
    };
    let expected = table(&h);
    let (go, opened, reader) = held_reader(&pipe);
    h.state_mut().save(Export::FacesCsv, &pipe);
    assert!(
        !opened.load(std::sync::atomic::Ordering::SeqCst),
        "the save held the window until the file was read"
    );
    assert_eq!(h.state().exports_queued(), std::slice::from_ref(&pipe));
    h.step();
    assert!(shows(&h, "saving"), "the status bar says what it saves");
    h.state_mut().set_tau(0.5);
    h.step();
    assert!(table(&h) != expected, "τ 0.5 classes some faces otherwise");
    go.send(()).expect("the reader waits");
    let read = reader.join().expect("reader").expect("read the pipe");
    assert!(read == expected, "the table of the mesh and τ saved");
    wait_for(&mut h, |a| a.exports_queued().is_empty());
    assert_eq!(h.state().error, None);
    assert!(!shows(&h, "saving"));
    std::fs::remove_file(&pipe).expect("remove the pipe");

    let pipe = fifo("view-export.png");
    let (go, opened, reader) = held_reader(&pipe);
    h.state_mut().save(Export::Screenshot, &pipe);
    assert!(
        !opened.load(std::sync::atomic::Ordering::SeqCst),
        "the screenshot held the window until it was read"
    );
    go.send(()).expect("the reader waits");
    let read = reader.join().expect("reader").expect("read the pipe");
    assert_eq!(read.get(1..4), Some(b"PNG".as_slice()));
    wait_for(&mut h, |a| a.exports_queued().is_empty());
    assert_eq!(h.state().error, None);
    std::fs::remove_file(&pipe).expect("remove the pipe");
}

/// Quitting waits for an export still being written, so that no file is left half written.
#[test]
fn quitting_waits_for_an_export() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let pipe = fifo("quit-export.csv");
    let rows = h.state().doc.as_ref().expect("loaded").report.faces;
    let opened = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let (pipe, opened) = (pipe.clone(), Arc::clone(&opened));
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(2));
            opened.store(true, std::sync::atomic::Ordering::SeqCst);
            std::fs::read_to_string(pipe)
        })
    };
    h.state_mut().save(Export::FacesCsv, &pipe);
    drop(h);
    assert!(
        opened.load(std::sync::atomic::Ordering::SeqCst),
        "the app was gone before its export was read"
    );
    let text = reader.join().expect("reader").expect("read the pipe");
    assert_eq!(text.lines().count(), rows + 1);
    std::fs::remove_file(&pipe).expect("remove the pipe");
}

/// A save's error, which comes from the exports' thread after the user may have moved on,
/// stays beside a file's that fails next, each line under its title; another open leaves it,
/// and a dismissal takes both. A save's error used to be cleared by the next open, and
/// by any error of another title.
#[test]
fn a_save_error_stays_beside_an_open_error() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let missing = std::env::temp_dir()
        .join(format!("meshseg-app-no-dir-{}", std::process::id()))
        .join("edges.csv");
    h.state_mut().save(Export::EdgesCsv, &missing);
    h.state_mut().finish_exports();
    let bad = temp("fails-after-a-save.obj", "v 0 0 0\nnot obj\n");
    let ctx = h.ctx.clone();
    h.state_mut().open(bad.clone(), Some(ctx.clone()));
    wait_for(&mut h, |a| a.job.is_none());
    let err = h.state().error.clone().expect("error");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("Could not save the file: ") && lines[0].contains("edges.csv"),
        "{err}"
    );
    assert!(
        lines[1].starts_with("Could not open the file: ") && lines[1].contains("line 2"),
        "{err}"
    );
    assert!(h.query_by_label("Could not open the file").is_some());
    // Another open takes away the open's error, not the save's.
    h.state_mut()
        .open(temp("opens-after-a-save.obj", TETRA), Some(ctx));
    loaded(&mut h);
    let err = h.state().error.clone().expect("the save's error");
    assert!(
        err.contains("edges.csv") && !err.contains("line 2"),
        "{err}"
    );
    assert!(
        !err.starts_with("Could not"),
        "one title, on the window: {err}"
    );
    // Opening a file without its collapsed faces, as its error offers, leaves the save's too.
    let collapsed = temp(
        "collapsed-after-a-save.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\nf 1 2 2\n",
    );
    let ctx = h.ctx.clone();
    h.state_mut().open(collapsed.clone(), Some(ctx));
    wait_for(&mut h, |a| a.job.is_none());
    h.get_by_label("Open without such faces").click();
    h.step();
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(collapsed)
    );
    let err = h.state().error.clone().expect("the save's error");
    assert!(
        err.contains("edges.csv") && !err.contains("distinct"),
        "{err}"
    );
    h.get_by_label("OK").click();
    h.step();
    assert_eq!(h.state().error, None);

    // Two folders without meshes, beside a save's error: each of their lines is titled.
    h.state_mut().save(Export::EdgesCsv, &missing);
    h.state_mut().finish_exports();
    let empty: Vec<PathBuf> = ["no-meshes-a", "no-meshes-b"]
        .iter()
        .map(|name| {
            let dir = temp_dir().join(name);
            fresh_dir(&dir);
            dir
        })
        .collect();
    let ctx = h.ctx.clone();
    h.state_mut().open_files(empty, Some(ctx));
    h.step();
    let err = h.state().error.clone().expect("three errors");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(lines[0].starts_with("Could not save the file: "), "{err}");
    for (line, name) in lines[1..].iter().zip(["no-meshes-a", "no-meshes-b"]) {
        assert!(
            line.starts_with("Could not open the file: ") && line.contains(name),
            "{err}"
        );
    }
}

/// Each dialog a picker was asked for: its purpose and the file name it suggested.
type Asked = Arc<std::sync::Mutex<Vec<(DialogPurpose, String)>>>;

/// A file picker that answers when the test says: it records each dialog's purpose and
/// suggested name, then waits for the paths to return.
fn held_picker(
    h: &mut Harness<'static, MeshsegApp>,
) -> (std::sync::mpsc::Sender<Vec<PathBuf>>, Asked) {
    let (tx, rx) = std::sync::mpsc::channel::<Vec<PathBuf>>();
    let (rx, asked) = (
        std::sync::Mutex::new(rx),
        Arc::new(std::sync::Mutex::new(Vec::new())),
    );
    let log = Arc::clone(&asked);
    h.state_mut()
        .set_file_picker(Arc::new(move |purpose, name: &str| {
            log.lock().expect("log").push((purpose, name.to_string()));
            rx.lock().expect("paths").recv().unwrap_or_default()
        }));
    (tx, asked)
}

/// An export dialog suggests the shown mesh's name and writes that mesh; while it is open no
/// other dialog starts (the menu's dialog items are disabled), and a mesh opened meanwhile is
/// not written under the first one's name: the export says nothing was written.
#[test]
fn an_export_writes_the_mesh_its_dialog_was_opened_for() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let (answer, asked) = held_picker(&mut h);
    let ctx = h.ctx.clone();
    let faces = h.state().doc.as_ref().map_or(0, |d| d.report.faces);
    let stem = h
        .state()
        .doc
        .as_ref()
        .and_then(|d| d.path.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .expect("a stem");
    let csv = temp("exported-faces.csv", "");
    std::fs::remove_file(&csv).expect("removed");
    h.state_mut()
        .start_dialog(DialogPurpose::Export(Export::FacesCsv), &ctx);
    h.step();
    assert!(h.state().dialog_open());
    h.get_by_label("File").click();
    for _ in 0..3 {
        h.step();
    }
    for item in ["Open…", "Open folder…", "Faces CSV…"] {
        let node = h.get_by_label(item);
        assert!(node.accesskit_node().is_disabled(), "{item} is enabled");
    }
    // A second dialog is not started (Ctrl+O goes here too).
    h.state_mut().start_dialog(DialogPurpose::Open, &ctx);
    answer.send(vec![csv.clone()]).expect("the picker waits");
    wait_for(&mut h, |a| !a.dialog_open());
    h.state_mut().finish_exports();
    let table = std::fs::read_to_string(&csv).expect("written");
    assert_eq!(table.lines().count(), faces + 1);
    assert_eq!(
        *asked.lock().expect("log"),
        [(
            DialogPurpose::Export(Export::FacesCsv),
            format!("{stem}-faces.csv")
        )]
    );

    // Another mesh opened while the dialog is open: nothing is written.
    let tetra = temp("export-tetra.obj", TETRA);
    let late = temp("late-faces.csv", "");
    std::fs::remove_file(&late).expect("removed");
    h.state_mut()
        .start_dialog(DialogPurpose::Export(Export::FacesCsv), &ctx);
    h.step();
    h.state_mut().open(tetra, Some(ctx.clone()));
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 4)
    });
    answer.send(vec![late.clone()]).expect("the picker waits");
    wait_for(&mut h, |a| !a.dialog_open());
    h.step();
    assert!(
        !late.exists(),
        "the tetrahedron was written under the default mesh's name"
    );
    let err = h.state().error.clone().expect("an error");
    assert!(
        err.contains("nothing was written") && err.contains("export-tetra.obj"),
        "{err}"
    );
    assert!(h.query_by_label("Could not save the file").is_some());
}

/// A dialog whose picker fails (its thread panics) ends with an error, and the next one opens.
#[test]
fn a_failed_file_dialog_ends() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut()
        .set_file_picker(Arc::new(|_, _: &str| panic!("no dialog here")));
    h.state_mut().start_dialog(DialogPurpose::Open, &ctx);
    wait_for(&mut h, |a| !a.dialog_open());
    h.step();
    assert!(h.query_by_label("Could not open the file dialog").is_some());
    let (answer, asked) = held_picker(&mut h);
    h.state_mut().start_dialog(DialogPurpose::OpenFolder, &ctx);
    wait_for(&mut h, |_| asked.lock().is_ok_and(|a| a.len() == 1));
    assert!(h.state().dialog_open());
    answer.send(Vec::new()).expect("the picker waits");
    wait_for(&mut h, |a| !a.dialog_open());
}

/// Of the faces `keep` takes, the one whose centre is drawn nearest the view's centre, at
/// least `margin` points inside the view, and where it is drawn.
fn face_near_the_centre(
    h: &Harness<'static, MeshsegApp>,
    margin: f32,
    keep: impl Fn(&meshseg::pipeline::Document, FaceId) -> bool,
) -> Option<(FaceId, egui::Pos2)> {
    let app = h.state();
    let doc = app.doc.as_ref()?;
    let v = app.viewport.as_ref()?;
    let centre = v.rect.center();
    (0..doc.report.faces)
        .map(|f| FaceId(f as u32))
        .filter(|&f| keep(doc, f))
        .filter_map(|f| v.screen_pos(doc.analysis.faces.centre(f)).map(|p| (f, p)))
        .filter(|(_, p)| v.rect.shrink(margin).contains(*p))
        .min_by(|a, b| a.1.distance(centre).total_cmp(&b.1.distance(centre)))
}

/// The Files panel shows its rows a dozen at a time; stepping to a file not wholly in view
/// scrolls the list to it (it stayed where it was, the file shown out of sight), far down a
/// long list too, from the row below the last one in view, and round the end to the first.
#[test]
fn the_files_panel_follows_the_file_stepped_to() {
    let dir = std::env::temp_dir().join(format!("meshseg-app-many-{}", std::process::id()));
    fresh_dir(&dir);
    for i in 1..=100 {
        std::fs::write(dir.join(format!("f{i:03}.obj")), TETRA).expect("write");
    }
    let mut h = harness(vec![dir.clone()]);
    loaded(&mut h);
    let name = |i: usize| format!("{i}. f{i:03}.obj");
    // The list's top edge (below its line of text) and the pitch of its rows, from the first
    // two, all the list shows at first.
    let header = h.get_by_label_contains("100 files;").rect();
    let (first, second) = (
        h.get_by_label(&name(1)).rect(),
        h.get_by_label(&name(2)).rect(),
    );
    let (top, pitch) = (first.top(), second.top() - first.top());
    assert!(top > header.bottom() && pitch > 0.0);
    let in_view = |h: &Harness<'static, MeshsegApp>, i: usize| {
        h.query_by_label(&name(i)).is_some_and(|n| {
            let r = n.rect();
            r.top() >= top - 0.5 && r.bottom() <= top + 12.0 * pitch + 0.5
        })
    };
    assert!((1..=12).all(|i| in_view(&h, i)) && !in_view(&h, 13));
    let step = |h: &mut Harness<'static, MeshsegApp>, by: isize| {
        let ctx = h.ctx.clone();
        h.state_mut().step_file(by, Some(ctx));
        loaded(h);
        h.step();
        h.step();
    };
    // From the last row in view to the next, partly laid out below it.
    step(&mut h, 11);
    assert!(in_view(&h, 12));
    step(&mut h, 1);
    assert!(in_view(&h, 13), "the row below the view");
    step(&mut h, 76);
    assert_eq!(h.state().files().current_index(), 88);
    assert!(in_view(&h, 89), "far down");
    step(&mut h, 12);
    assert_eq!(h.state().files().current_index(), 0);
    assert!(in_view(&h, 1));
}

/// A folder opens as the list of its mesh files: ← and → step through it round its ends, a file
/// that fails is marked in the Files panel and the mesh before it stays, a click on the panel
/// opens a file, and a drop of several files replaces the list.
#[test]
fn files_opened_together_are_stepped_through() {
    let dir = std::env::temp_dir().join(format!("meshseg-app-folder-{}", std::process::id()));
    fresh_dir(&dir);
    let octa = "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n\
                3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";
    for (name, text) in [
        ("a.obj", TETRA),
        ("b.off", octa),
        ("c.obj", "v 0 0 0\nf 1 2 3\n"),
        ("notes.txt", "not a mesh"),
    ] {
        std::fs::write(dir.join(name), text).expect("write");
    }
    let shows = |h: &Harness<'static, MeshsegApp>, name: &str| {
        h.state().doc.as_ref().map(|d| d.path.clone()) == Some(dir.join(name))
    };
    let mut h = harness(vec![dir.clone()]);
    loaded(&mut h);
    assert!(shows(&h, "a.obj"));
    assert_eq!(h.state().files().len(), 3);
    assert_eq!(h.state().title(), "meshseg — a.obj (1 of 3)");
    assert!(h.query_by_label("2. b.off").is_some());

    h.key_press(egui::Key::ArrowRight);
    h.step();
    loaded(&mut h);
    assert!(shows(&h, "b.off"));
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(8));
    assert_eq!(h.state().title(), "meshseg — b.off (2 of 3)");

    // The broken file: its error is shown, the octahedron stays, the panel marks the file.
    h.key_press(egui::Key::ArrowRight);
    h.step();
    wait_for(&mut h, |a| a.error.is_some());
    assert!(shows(&h, "b.off"));
    let marked: Vec<bool> = h
        .state()
        .files()
        .entries()
        .map(|(_, e)| e.is_some())
        .collect();
    assert_eq!(marked, [false, false, true]);
    // A step back to the file shown closes the failed one's error, as a step on does, and
    // reads nothing.
    h.key_press(egui::Key::ArrowLeft);
    h.step();
    assert!(h.state().error.is_none());
    assert_eq!(h.state().files().current_index(), 1);
    assert!(h.state().job.is_none());
    h.key_press(egui::Key::ArrowRight);
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    // A click on the row shown leaves the place in the list there: → steps from b.off again.
    h.get_by_label("OK").click();
    h.step();
    h.get_by_label("2. b.off").click();
    h.step();
    assert_eq!(h.state().files().current_index(), 1);
    assert!(h.state().job.is_none());
    h.key_press(egui::Key::ArrowRight);
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert_eq!(h.state().files().current_index(), 2);

    // Round the end to the first (which dismisses the last file's error), and back round it
    // to the last, which fails again.
    h.key_press(egui::Key::ArrowRight);
    h.step();
    assert!(h.state().error.is_none());
    loaded(&mut h);
    assert!(shows(&h, "a.obj"));
    h.key_press(egui::Key::ArrowLeft);
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert_eq!(h.state().files().current_index(), 2);
    h.get_by_label("OK").click();
    h.step();

    h.get_by_label("2. b.off").click();
    h.step();
    loaded(&mut h);
    assert!(shows(&h, "b.off"));

    // A click on the row of the file shown leaves it as it is: not read again, nor the view
    // fitted anew (it was read again, fitted, unflipped).
    let zoomed = {
        let v = h.state_mut().viewport.as_mut().expect("wgpu");
        v.camera.distance *= 0.5;
        v.camera.distance
    };
    h.get_by_label("2. b.off").click();
    h.step();
    assert!(h.state().job.is_none(), "the file shown is read again");
    for _ in 0..3 {
        h.step();
    }
    assert_eq!(
        h.state().viewport.as_ref().map(|v| v.camera.distance),
        Some(zoomed)
    );

    // A broken file dropped alone fails and leaves the list stepped through, at the file shown.
    let broken = temp("broken-alone.obj", "v 0 0 0\nf 1 2 3\n");
    h.input_mut().dropped_files.push(Arc::new(Dropped(broken)));
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert!(shows(&h, "b.off"));
    assert_eq!(h.state().files().len(), 3);
    assert_eq!(h.state().title(), "meshseg — b.off (2 of 3)");
    // Opened again without its collapsed facet, from the error's button, a lone file that
    // failed is the list: the one it left is not the list of the mesh shown.
    let sliver = temp("sliver-alone.stl", &sliver_stl());
    h.get_by_label("OK").click();
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(sliver.clone())));
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert_eq!(h.state().files().len(), 3);
    h.get_by_label("Open without such faces").click();
    h.step();
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(sliver.clone())
    );
    assert_eq!(h.state().files().len(), 1);
    assert_eq!(h.state().files().shown(), Some(0));
    assert_eq!(h.state().title(), "meshseg — sliver-alone.stl");

    // A drop of two files makes them the list.
    let other = temp("other.obj", TETRA);
    for p in [other.clone(), dir.join("a.obj")] {
        h.input_mut().dropped_files.push(Arc::new(Dropped(p)));
    }
    h.step();
    wait_for(&mut h, |a| {
        a.doc.as_ref().is_some_and(|d| d.path == other) && a.job.is_none()
    });
    assert_eq!(h.state().files().len(), 2);
    assert_eq!(h.state().title(), "meshseg — other.obj (1 of 2)");
}

/// A folder without a mesh file is named in the error, and the default mesh stays.
#[test]
fn a_folder_without_meshes_says_so() {
    let dir = std::env::temp_dir().join(format!("meshseg-app-nomesh-{}", std::process::id()));
    fresh_dir(&dir);
    std::fs::write(dir.join("notes.txt"), "not a mesh").expect("write");
    let mut h = harness(Vec::new());
    loaded(&mut h);
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(dir.clone())));
    h.step();
    wait_for(&mut h, |a| a.error.is_some());
    let err = h.state().error.clone().expect("error");
    assert!(err.contains("no mesh file in this folder"), "{err}");
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(PathBuf::from("default.obj"))
    );
    // Dropped again beside another such folder, it is named once: an open's errors are its own,
    // not added to those before.
    let other = std::env::temp_dir().join(format!("meshseg-app-nomesh2-{}", std::process::id()));
    fresh_dir(&other);
    for d in [&dir, &other] {
        h.input_mut()
            .dropped_files
            .push(Arc::new(Dropped(d.clone())));
    }
    h.step();
    let named = other.display().to_string();
    wait_for(&mut h, |a| {
        a.error.as_ref().is_some_and(|e| e.contains(&named))
    });
    let again = h.state().error.clone().expect("error");
    assert_eq!(
        again.matches("no mesh file in this folder").count(),
        2,
        "{again}"
    );
    assert_eq!(
        again.matches(&dir.display().to_string()).count(),
        1,
        "{again}"
    );
}

/// The inspector's "go to" fields select a face or a vertex by number (as the CSV tables count
/// them) and frame it: the face comes to the middle of the view, where the picking finds it.
#[test]
fn go_to_a_face_or_a_vertex_by_number() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let doc = h.state().doc.clone().expect("loaded");
    let far = h.state().viewport.as_ref().expect("wgpu").camera.distance;
    // A face of the plate, far from the middle of the first view.
    let face = (0..doc.report.faces as u32)
        .rev()
        .find(|&f| doc.segmentation.classes[f as usize] == Class::Flat)
        .expect("a flat face");
    let view = h.state().viewport.as_ref().expect("wgpu").rect;
    h.state_mut().goto_face = face;
    h.get_by_label("go to face").click();
    h.step();
    h.step();
    // A boundary face, its values undefined and listed why: the panel keeps its width.
    assert_eq!(h.state().viewport.as_ref().map(|v| v.rect), Some(view));
    let (centre, distance) = {
        let v = h.state().viewport.as_ref().expect("wgpu");
        (v.rect.center(), v.camera.distance)
    };
    assert_eq!(h.state().selected, Some(FaceId(face)));
    assert!(distance < far / 10.0, "{distance} against {far}");
    h.hover_at(centre);
    h.step();
    h.step();
    let hovered = h.state().viewport.as_ref().and_then(|v| v.hovered);
    assert_eq!(hovered, Some(FaceId(face)));

    // Enter in the field goes as the button does.
    let field = egui::accesskit::Role::SpinButton;
    h.get_by_role_and_label(field, meshseg::app::GOTO_FACE)
        .click();
    h.step();
    h.step();
    h.get_by_role_and_label(field, meshseg::app::GOTO_FACE)
        .type_text("7");
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert_eq!(h.state().selected, Some(FaceId(7)));

    // A vertex: one of its faces is selected and its entry in the inspector is open.
    let vertex = doc.loaded.mesh.face(FaceId(7))[1];
    h.state_mut().goto_vertex = vertex;
    h.get_by_label("go to vertex").click();
    h.step();
    h.step();
    let selected = h.state().selected.expect("a face");
    assert!(doc.loaded.mesh.face(selected).contains(&vertex));
    assert!(
        h.query_by_label_contains("sectional curvature mean")
            .is_some()
    );

    // F fits the whole mesh again, Shift+F frames the selection.
    let distance = |h: &Harness<'static, MeshsegApp>| {
        h.state().viewport.as_ref().expect("wgpu").camera.distance
    };
    h.key_press(egui::Key::F);
    h.step();
    // The whole mesh, as far as at first or a little farther (the inspector's panel may have
    // grown with its content, narrowing the view).
    let d = distance(&h);
    assert!(d > 0.99 * far && d < 1.5 * far, "{d} against {far}");
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::F);
    h.step();
    assert!(distance(&h) < far / 10.0);

    // Numbers past the end are refused with the range; nothing changes.
    let app = h.state_mut();
    let err = app
        .go_to_face(doc.report.faces as u32)
        .expect_err("past the end");
    assert!(err.contains("numbered 0 to"), "{err}");
    let vertices = doc.loaded.mesh.vertex_count() as u32;
    assert_eq!(
        app.go_to_vertex(vertices),
        Err(format!(
            "no vertex {vertices}: the vertices are numbered 0 to {}",
            vertices - 1
        ))
    );
    assert_eq!(app.selected, Some(selected));
}

/// "go to vertex" on a vertex in no face says so, until another face is selected or another
/// mesh opens: it was about that selection and that mesh, and once stayed on screen with the
/// next. A face number past the last is refused with the range, where the field took it for
/// the last face.
#[test]
fn a_go_to_refusal_goes_with_its_mesh() {
    let isolated = temp("isolated.obj", &format!("{TETRA}v 5 5 5\n"));
    let mut h = harness(vec![isolated]);
    loaded(&mut h);
    h.state_mut().goto_vertex = 4;
    h.get_by_label("go to vertex").click();
    h.step();
    let refusal = "vertex 4 is in no face";
    assert!(shows(&h, refusal));
    h.state_mut().select(Some(FaceId(2)));
    h.step();
    assert!(!shows(&h, refusal));
    h.state_mut().goto_face = 5000;
    h.step();
    h.get_by_label("go to face").click();
    h.step();
    h.step();
    assert!(shows(&h, "no face 5000: the faces are numbered 0 to 3"));
    assert_eq!(h.state().selected, Some(FaceId(2)));
    h.state_mut().goto_vertex = 4;
    h.get_by_label("go to vertex").click();
    h.step();
    assert!(shows(&h, refusal));
    h.state_mut().open(temp("goto.obj", TETRA), None);
    wait_for(&mut h, |a| {
        a.job.is_none()
            && a.doc
                .as_ref()
                .is_some_and(|d| d.loaded.mesh.vertex_count() == 4)
    });
    assert!(!shows(&h, refusal));
}

/// A τ past the largest |κ| of the mesh (typed in the exact field, or saved from a mesh with
/// larger curvatures) is kept, and kept when another mesh opens, and the exact field shows it:
/// the slider clamped its copy to the mesh's largest |κ|, which the field then showed.
#[test]
fn a_threshold_past_the_slider_is_kept() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let max = h
        .state()
        .doc
        .as_ref()
        .expect("loaded")
        .analysis
        .edge_curvature()
        .defined();
    let max = max.map(f64::abs).fold(0.0, f64::max);
    let tau = 10.0 * max;
    h.state_mut().set_tau(tau);
    wait_for(&mut h, |a| !a.patches_pending());
    for _ in 0..3 {
        h.step();
    }
    let check = |h: &Harness<'static, MeshsegApp>| {
        let app = h.state();
        assert_eq!((app.tau, app.prefs.tau), (tau, tau));
        let doc = app.doc.as_ref().expect("loaded");
        assert_eq!(doc.segmentation, doc.analysis.segment(&doc.topology, tau));
    };
    check(&h);
    // The exact field shows it, not the slider's end.
    let shown = meshseg::numeric::significant(tau, 7);
    assert!(h.query_by_value(&shown).is_some(), "{shown}");
    // Past every |κ|, every face is flat.
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(
        doc.segmentation.counts[Class::Flat as usize],
        doc.report.faces
    );
    h.state_mut().open(temp("past.obj", TETRA), None);
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 4)
    });
    check(&h);
}

/// The HK thresholds reclassify the baseline and, in HK colours, recolour the view: past every
/// |K| and |H| the whole mesh is HK-flat and no pixel is convex blue any more.
#[test]
fn hk_thresholds_reclassify_and_recolour() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    h.get_by_label("HK classes").click();
    h.step();
    let blue = Class::Convex.colour();
    // In the view, above its legend.
    let blue_pixels = |h: &mut Harness<'static, MeshsegApp>| {
        let rect = h.state().viewport.as_ref().expect("wgpu").rect;
        let image = h.render().expect("renders");
        image
            .enumerate_pixels()
            .filter(|&(x, y, _)| {
                let (x, y) = (x as f32, y as f32);
                x > rect.left() && x < rect.right() && y > rect.top() && y < rect.bottom() - 150.0
            })
            .filter(|(_, _, p)| (0..3).all(|k| (p.0[k] as i32 - blue[k] as i32).abs() < 40))
            .count()
    };
    assert!(blue_pixels(&mut h) > 500);
    let faces = h.state().doc.as_ref().map_or(0, |d| d.report.faces);
    assert!(
        h.state()
            .doc
            .as_ref()
            .is_some_and(|d| d.hk_counts[Class::Flat as usize] < faces)
    );
    h.state_mut().set_hk_thresholds([1e30, 1e30]);
    h.step();
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.hk_counts[Class::Flat as usize], faces);
    assert_eq!(doc.hk_thresholds, [1e30, 1e30]);
    assert_eq!(blue_pixels(&mut h), 0);
    assert!(h.query_by_label("HK thresholds:").is_some());

    // Hovering a face that is HK-convex at zero thresholds names the class drawn now: flat.
    let (face, pos) = face_near_the_centre(&h, 40.0, |d, f| {
        d.analysis.hk.class_of(f, 0.0, 0.0) == Class::Convex
    })
    .expect("an HK-convex face in view");
    h.hover_at(pos);
    for _ in 0..4 {
        h.step();
    }
    let hovered = h.state().viewport.as_ref().and_then(|v| v.hovered);
    assert_eq!(hovered, Some(face));
    let tip = format!("face {}: HK flat", face.0);
    assert!(shows(&h, &tip), "{tip}");
    // The status bar names it too (it named the paper's class).
    let status = format!("under the pointer: face {} (HK flat)", face.0);
    assert!(shows(&h, &status), "{status}");
}

/// Ctrl+R reads the file again, keeping the view; with watching on, a change on disk reloads
/// it by itself; a face the new mesh lacks is no longer selected.
#[test]
fn reload_and_watch_the_file() {
    let path = temp("watched.obj", TETRA);
    let mut h = harness(vec![path.clone()]);
    loaded(&mut h);
    let faces = |h: &Harness<'static, MeshsegApp>| h.state().doc.as_ref().map(|d| d.report.faces);
    assert_eq!(faces(&h), Some(4));
    h.state_mut().select(Some(FaceId(3)));
    let camera = |h: &Harness<'static, MeshsegApp>| h.state().viewport.as_ref().map(|v| v.camera);
    let before = Some(camera(&h).expect("a view"));
    // Turned inside out, which the reloads keep, and which the Mesh panel warns of.
    let warning = "The mesh is inside out (negative volume): convex and concave are swapped.";
    assert!(h.query_by_label(warning).is_none());
    let ctx = h.ctx.clone();
    h.state_mut().flip(&ctx);
    loaded(&mut h);
    let flipped = |h: &Harness<'static, MeshsegApp>| h.state().doc.as_ref().map(|d| d.flipped);
    assert_eq!(flipped(&h), Some(true));
    h.step();
    assert!(h.query_by_label(warning).is_some());

    // One face fewer: the selected face 3 is gone.
    std::fs::write(&path, THREE).expect("write");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    loaded(&mut h);
    assert_eq!(faces(&h), Some(3));
    assert_eq!(flipped(&h), Some(true));
    assert_eq!(camera(&h), before, "the view stays");
    assert_eq!(h.state().selected, None);

    // Not watching: a change waits for a reload.
    std::fs::write(&path, TETRA).expect("write");
    for _ in 0..80 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(faces(&h), Some(3));
    h.state_mut().set_watch(true);
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 4)
    });
    assert_eq!(camera(&h), before);
    let doc = h.state().doc.as_ref().expect("loaded");
    assert!(doc.flipped && doc.report.signed_volume.is_some_and(|v| v < 0.0));
    assert_eq!(doc.segmentation.counts[Class::Concave as usize], 4);
}

/// A reload keeps the view where it was in the world where the file's box changed: scene
/// coordinates are the box's, so the camera is carried into the new ones (it kept its numbers,
/// and so moved and zoomed with the box).
#[test]
fn a_reload_keeps_the_view_in_the_world() {
    let path = temp("growing.obj", TETRA);
    let mut h = harness(vec![path.clone()]);
    loaded(&mut h);
    let world = |h: &Harness<'static, MeshsegApp>| {
        let a = h.state();
        let frame = UnitFrame::of(&a.doc.as_ref().expect("loaded").loaded.mesh);
        let c = a.viewport.as_ref().expect("a view").camera;
        let target = frame.to_world(c.target.as_dvec3());
        (target, f64::from(c.distance) * 2.0 * frame.half, c)
    };
    // Zoomed in on a point off the centre.
    if let Some(v) = h.state_mut().viewport.as_mut() {
        v.camera.target = glam::Vec3::new(0.1, -0.2, 0.05);
        v.camera.distance = 0.3;
    }
    let (target, distance, before) = world(&h);
    // A triangle further out makes the box 9 across instead of 2, its centre (3, 1, 0.5).
    let grown = format!("{TETRA}v 7 3 1\nv 7 4 1\nv 7 3 2\nf 5 6 7\n");
    std::fs::write(&path, grown).expect("write");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(5));
    let (moved, kept, after) = world(&h);
    assert!((moved - target).length() < 1e-6, "{moved} vs {target}");
    assert!(
        (kept - distance).abs() < 1e-6 * distance,
        "{kept} vs {distance}"
    );
    assert_eq!(
        (after.azimuth, after.elevation, after.scene_centre),
        (before.azimuth, before.elevation, glam::Vec3::ZERO)
    );
}

/// A reload whose box is the same but whose mesh reaches further (an octahedron made a cube)
/// gives the camera the new mesh's radius for its clip planes, keeping its view.
#[test]
fn a_reload_in_the_same_box_takes_the_new_radius() {
    let octahedron = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
        f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
    let cube = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\n\
        v -1 1 1\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let path = temp("same-box.obj", octahedron);
    let mut h = harness(vec![path.clone()]);
    loaded(&mut h);
    let camera = |h: &Harness<'static, MeshsegApp>| h.state().viewport.as_ref().map(|v| v.camera);
    let before = camera(&h).expect("a view");
    assert_eq!(before.scene_radius, 0.5);
    std::fs::write(&path, cube).expect("write");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    loaded(&mut h);
    let after = camera(&h).expect("a view");
    assert_eq!(after.scene_radius, 3f32.sqrt() / 2.0);
    assert_eq!(
        (after.target, after.distance),
        (before.target, before.distance)
    );
}

/// Another method on a mesh far from the origin leaves the view exactly as it is (carried
/// through the world's coordinates, a target 1e12 away moved by their rounding each time).
#[test]
fn another_method_leaves_the_view_as_it_is() {
    let far = placed_tetra(|p| p + glam::DVec3::X * 1e12);
    let mut h = harness(vec![temp("far-tetra.obj", &far)]);
    loaded(&mut h);
    let target = glam::Vec3::new(0.1234567, -0.2345678, 0.0456789);
    h.state_mut().viewport.as_mut().expect("wgpu").camera.target = target;
    let camera = |h: &Harness<'static, MeshsegApp>| h.state().viewport.as_ref().map(|v| v.camera);
    let before = camera(&h);
    assert_eq!(before.map(|c| c.target), Some(target));
    let ctx = h.ctx.clone();
    for normals in [NormalMethod::Angle, NormalMethod::Mvc, NormalMethod::Area] {
        let settings = meshseg::analysis::Settings {
            normals,
            ..Default::default()
        };
        h.state_mut().set_settings(settings, &ctx);
        loaded(&mut h);
        let analysed = h.state().doc.as_ref().map(|d| d.analysis.settings);
        assert_eq!(analysed, Some(settings), "analysed again");
        assert_eq!(camera(&h), before, "{normals:?}");
    }
}

/// The app on a tetrahedron written to `name`, loaded, with watching on.
fn watching(name: &str) -> (PathBuf, Harness<'static, MeshsegApp>) {
    let path = temp(name, TETRA);
    let mut h = harness(vec![path.clone()]);
    loaded(&mut h);
    h.state_mut().set_watch(true);
    (path, h)
}

/// The watch looks at the file on a thread of its own: a look that does not answer (a network
/// share that stalls) holds no frame, and no other look at that file starts behind it, but a
/// file opened next is watched. It used to look on the UI thread, so the window froze with
/// the share.
#[test]
fn a_stalled_look_holds_no_frame() {
    let (path, mut h) = watching("stalled-share.obj");
    let (release, held) = std::sync::mpsc::channel::<()>();
    let held = std::sync::Mutex::new(held);
    let looks = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let (counted, shared) = (Arc::clone(&looks), path.clone());
    let share_looks = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counted_share = Arc::clone(&share_looks);
    let frames = std::thread::current().id();
    h.state_mut().set_stamper(Arc::new(move |p| {
        if p == shared {
            counted_share.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        // The first look waits to be released; the next ones answer at once.
        if counted.fetch_add(1, std::sync::atomic::Ordering::SeqCst) == 0 {
            hold(&held, frames, "a frame waited for the look");
        }
        meshseg::app::stamp(p)
    }));
    std::fs::write(&path, THREE).expect("write");
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(1600) {
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(looks.load(std::sync::atomic::Ordering::SeqCst), 1);
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(4));
    // Another file opened meanwhile is watched: the stalled look was the first file's.
    let other = temp("beside-the-share.obj", TETRA);
    let ctx = h.ctx.clone();
    h.state_mut().open(other.clone(), Some(ctx));
    loaded(&mut h);
    std::fs::write(&other, THREE).expect("write");
    // Well before the stalled look gives up (a minute).
    wait_within(&mut h, "the file opened next is not watched", |a| {
        a.doc
            .as_ref()
            .is_some_and(|d| d.path == other && d.report.faces == 3)
    });
    assert!(looks.load(std::sync::atomic::Ordering::SeqCst) >= 3);
    // Back at the stalled file, its look still on its way is taken up, not another started
    // (each return to the file started one, and so each a thread stuck on the share).
    let ctx = h.ctx.clone();
    h.state_mut().open(path.clone(), Some(ctx));
    loaded(&mut h);
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(1600) {
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    // The stalled look, and the open's own stamp (taken on its job's thread, which answers).
    assert_eq!(share_looks.load(std::sync::atomic::Ordering::SeqCst), 2);
    // Once the share answers, the file is watched again.
    release.send(()).expect("the look waits");
    std::fs::write(&path, TETRA).expect("write");
    wait_within(
        &mut h,
        "the stalled file is not watched once it answers",
        |a| {
            a.doc
                .as_ref()
                .is_some_and(|d| d.path == path && d.report.faces == 4)
        },
    );
}

/// Steps the app until `done` holds, failing with `what` after 20 seconds: well before a
/// stalled stamp gives up (a minute), which would let the wait end for the wrong reason.
fn wait_within(
    h: &mut Harness<'static, MeshsegApp>,
    what: &str,
    done: impl Fn(&MeshsegApp) -> bool,
) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(start.elapsed() < Duration::from_secs(20), "{what}");
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits until `held`'s sender sends or is dropped (at most a minute, so that a test cannot
/// hang on it), unless that has happened. The wait fails the test with `what` where it would
/// be on `frames`, the test's own thread, which runs the app's frames: there it would hold a
/// frame. That, not a frame's time, is what shows a stalled call held none.
fn hold(
    held: &std::sync::Mutex<std::sync::mpsc::Receiver<()>>,
    frames: std::thread::ThreadId,
    what: &str,
) {
    let still_held = |rx: &std::sync::mpsc::Receiver<()>| {
        matches!(rx.try_recv(), Err(std::sync::mpsc::TryRecvError::Empty))
    };
    if std::thread::current().id() == frames {
        // Not waiting for the lock, which a call held on another thread keeps: held still.
        let released = held.try_lock().is_ok_and(|rx| !still_held(&rx));
        assert!(released, "{what}");
        return;
    }
    let Ok(rx) = held.lock() else {
        return;
    };
    if still_held(&rx) {
        let _ = rx.recv_timeout(Duration::from_secs(60));
    }
}

/// Opening a file looks at its stamp on the job's thread, with the watch's stamper: a file on
/// a share that stalls holds no frame while it opens. The open used to stamp the file on the
/// UI thread, so the window froze before the load had even started.
#[test]
fn an_open_on_a_stalled_share_holds_no_frame() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let path = temp("opened-on-a-stalled-share.obj", TETRA);
    let (release, looks) = stall_stamps(&mut h, &path);
    let ctx = h.ctx.clone();
    let start = Instant::now();
    h.state_mut().open(path.clone(), Some(ctx));
    while start.elapsed() < Duration::from_millis(800) {
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(looks.load(std::sync::atomic::Ordering::SeqCst), 1);
    assert!(h.state().job.is_some(), "the open waits for the share");
    drop(release);
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(path));
}

/// The files of `h`'s list, in order.
fn listed(h: &Harness<'static, MeshsegApp>) -> Vec<PathBuf> {
    h.state()
        .files()
        .entries()
        .map(|(p, _)| p.to_path_buf())
        .collect()
}

/// Has `h`'s lister hold each listing that names `folder` until the sender returned is
/// dropped (failing the test where the listing is on the frames' thread, see [`hold`]), then
/// list as the app does.
fn stall_listings(
    h: &mut Harness<'static, MeshsegApp>,
    folder: &Path,
) -> std::sync::mpsc::Sender<()> {
    let (release, held) = std::sync::mpsc::channel::<()>();
    let held = std::sync::Mutex::new(held);
    let (stalled, frames) = (folder.to_path_buf(), std::thread::current().id());
    h.state_mut().set_lister(Arc::new(move |paths| {
        if paths.contains(&stalled) {
            hold(&held, frames, "a frame waited for the listing");
        }
        meshseg::io::expand_folders(paths)
    }));
    release
}

/// A folder on a share that stalls is listed on a thread of its own: the frames go on, the
/// status bar says what is being listed, and the files shown stay until the listing comes;
/// then its first mesh opens. Stopped, or passed over by another open, a listing that comes
/// late changes nothing. (The folder was listed on the UI thread, which froze.)
#[test]
fn a_folder_on_a_stalled_share_holds_no_frame() {
    let shown = temp("shown-while-listing.obj", TETRA);
    let mut h = harness(vec![shown.clone()]);
    loaded(&mut h);
    let folder = temp_dir().join("listed-late");
    fresh_dir(&folder);
    std::fs::write(folder.join("b.obj"), THREE).expect("write");
    std::fs::write(folder.join("a.obj"), THREE).expect("write");
    let ctx = h.ctx.clone();
    let release = stall_listings(&mut h, &folder);
    h.state_mut()
        .open_files(vec![folder.clone()], Some(ctx.clone()));
    for _ in 0..5 {
        h.step();
    }
    assert!(h.state().listing());
    assert!(shows(&h, &format!("listing {}", folder.display())));
    assert_eq!(listed(&h), std::slice::from_ref(&shown));
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(shown.clone())
    );
    drop(release);
    wait_within(&mut h, "the listing comes", |a| !a.listing());
    loaded(&mut h);
    assert_eq!(listed(&h), [folder.join("a.obj"), folder.join("b.obj")]);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(folder.join("a.obj"))
    );

    // Stopped: the list and the mesh stay when it comes.
    // A reload is an open asked for after it too (it used to be replaced by the listing).
    for stop in ["the button", "another open", "a reload"] {
        let release = stall_listings(&mut h, &folder);
        h.state_mut()
            .open_files(vec![folder.clone()], Some(ctx.clone()));
        h.step();
        assert!(h.state().listing(), "{stop}");
        match stop {
            "the button" => h.get_by_label("Stop listing").click(),
            "another open" => h.state_mut().open(shown.clone(), Some(ctx.clone())),
            _ => h.state_mut().reload(Some(ctx.clone())),
        }
        h.step();
        assert!(!h.state().listing(), "{stop}");
        loaded(&mut h);
        let (list, mesh) = (listed(&h), h.state().doc.as_ref().map(|d| d.path.clone()));
        drop(release);
        for _ in 0..20 {
            h.step();
            std::thread::sleep(Duration::from_millis(10));
        }
        loaded(&mut h);
        assert_eq!(listed(&h), list, "{stop}");
        assert_eq!(
            h.state().doc.as_ref().map(|d| d.path.clone()),
            mesh,
            "{stop}"
        );
    }
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(shown),
        "another open's file is shown"
    );
    // A listing whose thread dies is an error, not listed again on the UI thread.
    h.state_mut()
        .set_lister(Arc::new(|_| panic!("the lister fails")));
    h.state_mut()
        .open_files(vec![folder.clone()], Some(ctx.clone()));
    h.step();
    let err = h.state().error.clone().unwrap_or_default();
    assert!(
        err.contains("the listing stopped without an answer"),
        "{err}"
    );
    assert!(!h.state().listing());
}

/// Reload of the mesh shown, while the list is one whose first file failed, keeps that list:
/// a file read again is not a file newly opened from outside it.
#[test]
fn a_reload_keeps_a_list_whose_first_file_failed() {
    let shown = temp("reload-keeps-shown.obj", TETRA);
    let mut h = harness(vec![shown.clone()]);
    loaded(&mut h);
    let (bad, good) = (
        temp("reload-keeps-a.obj", "v 0 0 0\nf 1 2 3\n"),
        temp("reload-keeps-b.obj", THREE),
    );
    for p in [bad, good] {
        h.input_mut().dropped_files.push(Arc::new(Dropped(p)));
    }
    h.step();
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    assert_eq!(h.state().files().len(), 2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::R);
    h.step();
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(shown));
    assert_eq!(h.state().files().len(), 2);
}

/// Has `h`'s stamper hold each look at `path` (each stamp of it, the watch's or an open's)
/// until the sender returned is dropped (failing the test where the look is on the frames'
/// thread, see [`hold`]), counting them; other files, and `path` once released, answer at once.
fn stall_stamps(
    h: &mut Harness<'static, MeshsegApp>,
    path: &Path,
) -> (
    std::sync::mpsc::Sender<()>,
    Arc<std::sync::atomic::AtomicUsize>,
) {
    let (release, held) = std::sync::mpsc::channel::<()>();
    let held = std::sync::Mutex::new(held);
    let looks = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let (counted, stalled) = (Arc::clone(&looks), path.to_path_buf());
    let frames = std::thread::current().id();
    h.state_mut().set_stamper(Arc::new(move |p| {
        if p == stalled {
            counted.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            hold(&held, frames, "a frame waited for the stamp");
        }
        meshseg::app::stamp(p)
    }));
    (release, looks)
}

/// A watched file caught half written is not read until it has stayed the same from one look
/// to the next (every half second): while it grows, look after look, no error shows and the
/// mesh shown stays; then the whole file is read.
#[test]
fn a_watched_file_is_read_once_written() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let (path, mut h) = watching("being-written.obj");
    let looks = Arc::new(AtomicUsize::new(0));
    let counted = Arc::clone(&looks);
    h.state_mut().set_stamper(Arc::new(move |p| {
        let stamp = meshseg::app::stamp(p);
        counted.fetch_add(1, Ordering::SeqCst);
        stamp
    }));
    // A frame starts a look (on a thread of its own), a later one takes its answer; each look
    // starts after the last write, so no two see the same file, whatever the timing.
    let look = |h: &mut Harness<'static, MeshsegApp>| {
        let before = looks.load(Ordering::SeqCst);
        std::thread::sleep(Duration::from_millis(550));
        h.step();
        let start = std::time::Instant::now();
        while looks.load(Ordering::SeqCst) == before && start.elapsed() < Duration::from_secs(2) {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    };
    look(&mut h);
    // Cut in its last face, left with one corner and then two: longer at each look.
    for cut in [4, 3, 2] {
        std::fs::write(&path, &THREE[..THREE.len() - cut]).expect("write");
        look(&mut h);
    }
    wait_for(&mut h, |a| a.job.is_none());
    assert!(looks.load(Ordering::SeqCst) >= 3, "the watch looked");
    assert_eq!(h.state().error, None);
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(4));
    std::fs::write(&path, THREE).expect("write");
    look(&mut h);
    look(&mut h);
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 3)
    });
    assert_eq!(h.state().error, None);
}

/// A watched file that fails to load is not read again until it changes once more: its error
/// stays on screen, where it used to be read every second, the window closing and opening.
#[test]
fn a_watched_file_that_fails_waits_for_its_next_change() {
    let (path, mut h) = watching("broken-on-disk.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").expect("write");
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    let err = h.state().error.clone();
    assert!(
        err.as_deref().is_some_and(|e| e.contains("line 4")),
        "{err:?}"
    );
    for _ in 0..50 {
        std::thread::sleep(Duration::from_millis(50));
        h.step();
        assert!(h.state().job.is_none(), "the broken file is read again");
        assert_eq!(h.state().error, err);
    }
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(4));
    std::fs::write(&path, THREE).expect("write");
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 3)
    });
    assert_eq!(h.state().error, None);
}

/// A reload the watch started and the user cancelled waits, as a failed one does, for the
/// file's next change: it started again a second later, since the file still differed from the
/// one shown.
#[test]
fn a_cancelled_watch_reload_waits_for_the_next_change() {
    let (path, mut h) = watching("watch-cancelled.obj");
    std::fs::write(&path, THREE).expect("write");
    // The watch starts its job in a frame after the app has looked for a finished one, so the
    // job is there, running or done, when the frame ends.
    let start = Instant::now();
    while h.state().job.is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the watch did not reload"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.state_mut().cancel();
    passed_over_until_it_changes(&mut h, &path, 30);
}

/// After a cancelled reload of the tetrahedron at `path` (saved as `THREE`): for `frames`
/// frames 50 ms apart the file is not read again, and its next change is.
fn passed_over_until_it_changes(h: &mut Harness<'static, MeshsegApp>, path: &Path, frames: usize) {
    for _ in 0..frames {
        std::thread::sleep(Duration::from_millis(50));
        h.step();
        assert!(h.state().job.is_none(), "the cancelled file is read again");
    }
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(4));
    std::fs::write(path, format!("{THREE}# changed again\n")).expect("write");
    wait_for(h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 3)
    });
}

/// A reload of the watched file cancelled before its job stamped the file (the share stalled,
/// or the job waited for a turn) waits for the file's next change too: the watch's next look
/// gives the stamp to pass over. It used to pass over nothing, and the watch read the file.
#[test]
fn a_reload_cancelled_before_its_stamp_waits_for_the_next_change() {
    let (path, mut h) = watching("cancelled-before-stamp.obj");
    let (release, stalled) = stall_stamps(&mut h, &path);
    std::fs::write(&path, THREE).expect("write");
    let ctx = h.ctx.clone();
    h.state_mut().reload(Some(ctx));
    // The job, or a look, is held in the stamp; the job is cancelled there.
    wait_within(&mut h, "no stamp was asked for", |_| {
        stalled.load(std::sync::atomic::Ordering::SeqCst) > 0
    });
    h.state_mut().cancel();
    drop(release);
    passed_over_until_it_changes(&mut h, &path, 40);
}

/// The watch's reload of the file shown leaves an error about another file on screen, with its
/// offer to open that file without its collapsed faces (it closed them, unasked); and where a
/// reload fails meanwhile, its error joins the other's, which the next reload leaves too.
#[test]
fn a_watch_reload_keeps_another_files_error() {
    let (path, mut h) = watching("watch-beside-an-error.obj");
    let sliver = temp("watch-sliver.stl", &sliver_stl());
    let ctx = h.ctx.clone();
    h.state_mut().open(sliver, Some(ctx));
    wait_for(&mut h, |a| a.error.is_some());
    std::fs::write(&path, THREE).expect("write");
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 3)
    });
    h.step();
    assert!(h.state().error.is_some());
    assert!(h.query_by_label("Open without such faces").is_some());

    // Saved broken twice (the second time with a face that lists a vertex twice, which makes
    // an offer of its own): its error joins the other's once.
    for (broken, line) in [
        ("v 0 0 0\nf 1 2 3\n", "line 2"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1\n", "line 4"),
    ] {
        std::fs::write(&path, broken).expect("write");
        wait_for(&mut h, |a| {
            a.job.is_none() && a.error.as_deref().is_some_and(|e| e.contains(line))
        });
    }
    h.step();
    let err = h.state().error.clone().expect("shown");
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(h.query_by_label("Open without such faces").is_some());
    // Saved whole, it loads, and only its own error goes.
    std::fs::write(&path, TETRA).expect("write");
    wait_for(&mut h, |a| {
        a.job.is_none() && a.doc.as_ref().is_some_and(|d| d.report.faces == 4)
    });
    let err = h.state().error.clone().expect("kept");
    assert!(
        err.contains("watch-sliver.stl") && !err.contains("line 4"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    // The other file's offer is back (the watched file's had taken its place, then gone).
    h.step();
    assert!(h.query_by_label("Open without such faces").is_some());
}

/// Cancel puts the file list back on the file shown, so the arrow keys step from it: with A
/// shown and B cancelled, ← opens C (it opened A again, and → skipped B).
#[test]
fn a_cancelled_step_steps_from_the_file_shown() {
    let a = temp("step-a.obj", TETRA);
    let b = fifo("step-b.obj");
    let c = temp("step-c.obj", THREE);
    let mut h = harness(vec![a.clone(), b.clone(), c.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().step_file(1, Some(ctx.clone()));
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert_eq!(h.state().files().current_index(), 0);
    h.state_mut().step_file(-1, Some(ctx));
    let on_its_way = h.state().job.as_ref().map(|j| j.request.source.clone());
    assert!(
        matches!(&on_its_way, Some(meshseg::app::jobs::Source::File { path, .. }) if *path == c),
        "{on_its_way:?}"
    );
    feed(&b, THREE);
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(c));
}

/// Whether `path` is shown turned, with nothing on its way to replace it.
fn keeps_turned(h: &Harness<'static, MeshsegApp>, path: &Path) -> bool {
    let shown = h.state().doc.as_ref();
    h.state().job.is_none() && shown.is_some_and(|d| d.path == path && d.flipped)
}

/// A step back to the file shown while the next is on its way leaves the file shown as it is
/// (turned, its face selected) and stops the other: it used to read the file shown again,
/// unturned and framed anew. Opening the file on its way (its Recent entry) leaves its load
/// going as it was asked for: it used to start it again, without the flip asked for meanwhile.
#[test]
fn a_step_back_to_the_file_shown_keeps_it() {
    let a = temp("back-a.obj", TETRA);
    let b = fifo("back-b.obj");
    let mut h = harness(vec![a.clone(), b.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().flip(&ctx);
    loaded(&mut h);
    h.state_mut().select(Some(FaceId(1)));
    h.state_mut().step_file(1, Some(ctx.clone()));
    h.step();
    h.state_mut().flip(&ctx);
    let flipped_b = |h: &Harness<'static, MeshsegApp>| {
        h.state().job.as_ref().is_some_and(|j| {
            j.request.flipped
                && matches!(&j.request.source, meshseg::app::jobs::Source::File { path, .. } if *path == b)
        })
    };
    assert!(flipped_b(&h));
    h.state_mut().open(b.clone(), Some(ctx.clone()));
    assert!(flipped_b(&h));
    h.state_mut().step_file(-1, Some(ctx.clone()));
    assert!(keeps_turned(&h, &a));
    assert_eq!(h.state().selected, Some(FaceId(1)));
    assert_eq!(h.state().files().current_index(), 0);
    // So does a click on its row while the default mesh is on its way: that went on.
    h.state_mut().open_default(Some(ctx.clone()));
    h.state_mut().open(a.clone(), Some(ctx));
    assert!(h.state().job.is_none());
    feed(&b, THREE);
}

/// File > Default mesh is an open like any other: an error about a file opened before goes,
/// where it stayed on screen over the default mesh.
#[test]
fn the_default_mesh_closes_an_earlier_error() {
    let mut h = harness(vec![temp("tetra-first.obj", TETRA)]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let bad = temp("default-after-bad.obj", "v 0 0 0\nf 1 2 3\n");
    h.state_mut().open(bad, Some(ctx.clone()));
    wait_for(&mut h, |a| a.error.is_some() && a.job.is_none());
    h.state_mut().open_default(Some(ctx));
    loaded(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert_eq!(h.state().doc.as_ref().map(|d| d.report.faces), Some(20000));
}

/// The mesh shown, opened again from outside the list being stepped through (its Recent entry,
/// after a folder whose files fail), stays as it is: it was read again, unturned.
#[test]
fn the_shown_file_opened_from_outside_its_list_stays() {
    let a = temp("outside-a.obj", TETRA);
    let mut h = harness(vec![a.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().flip(&ctx);
    loaded(&mut h);
    let bad = [
        temp("outside-bad1.obj", "v 0 0 0\nf 1 2 3\n"),
        temp("outside-bad2.obj", "v 0 0 0\nf 1 2 3\n"),
    ];
    h.state_mut().open_files(bad.to_vec(), Some(ctx.clone()));
    loaded(&mut h);
    assert_eq!(listed(&h), bad);
    h.state_mut().open(a.clone(), Some(ctx));
    assert!(keeps_turned(&h, &a));
    assert_eq!(listed(&h), [a]);
}

/// Reload with nothing to read again (the default mesh shown) leaves a listing on its way: it
/// dropped it, and the folder never came.
#[test]
fn a_reload_of_nothing_keeps_a_listing() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let folder = temp_dir().join("listed-after-no-reload");
    fresh_dir(&folder);
    std::fs::write(folder.join("a.obj"), THREE).expect("write");
    let ctx = h.ctx.clone();
    let release = stall_listings(&mut h, &folder);
    h.state_mut()
        .open_files(vec![folder.clone()], Some(ctx.clone()));
    h.step();
    assert!(h.state().listing());
    h.state_mut().reload(Some(ctx));
    assert!(h.state().listing());
    drop(release);
    wait_within(&mut h, "the listing comes", |a| !a.listing());
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(folder.join("a.obj"))
    );
}

/// A cancel of the first file of a new list (a folder dropped) puts the list of the mesh shown
/// back, on that mesh, as if the drop had not happened: it used to keep the new list, on the
/// file cancelled, which the arrow keys then stepped from while the old mesh stayed on screen.
/// Once a file of the new list has had its answer, the new list stays.
#[test]
fn a_cancelled_drop_gives_back_the_list_shown() {
    let a = temp("listed-a.obj", TETRA);
    let b = temp("listed-b.obj", THREE);
    let mut h = harness(vec![a.clone(), b.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let (d, e) = (fifo("dropped-d.obj"), temp("dropped-e.obj", TETRA));
    h.state_mut()
        .open_files(vec![d.clone(), e.clone()], Some(ctx.clone()));
    h.step();
    assert_eq!(listed(&h), [d.clone(), e.clone()]);
    h.get_by_label("Cancel").click();
    h.step();
    assert_eq!(listed(&h), [a.clone(), b.clone()]);
    assert_eq!(h.state().files().current_index(), 0);
    assert_eq!(h.state().files().shown(), Some(0));
    feed(&d, THREE);
    // A file of the new list opens: a cancel of the next one keeps the new list.
    h.state_mut()
        .open_files(vec![e.clone(), d.clone()], Some(ctx.clone()));
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(e.clone())
    );
    let d = fifo("dropped-d.obj");
    h.state_mut().step_file(1, Some(ctx));
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert_eq!(listed(&h), [e, d.clone()]);
    assert_eq!(h.state().files().current_index(), 0);
    feed(&d, THREE);
}

/// A cancel gives back only a list that holds the mesh shown: not the empty one before the
/// command line's files, nor one whose mesh another (the default mesh) has replaced since.
#[test]
fn a_cancel_keeps_a_list_that_holds_no_mesh_shown() {
    let (first, second) = (fifo("first-of-two.obj"), temp("second-of-two.obj", TETRA));
    let mut h = harness(vec![first.clone(), second.clone()]);
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert_eq!(listed(&h), [first.clone(), second.clone()]);
    feed(&first, THREE);
    let ctx = h.ctx.clone();
    h.state_mut().step_file(1, Some(ctx.clone()));
    loaded(&mut h);
    let (x, y) = (fifo("replaced-x.obj"), fifo("replaced-y.obj"));
    h.state_mut()
        .open_files(vec![x.clone(), y.clone()], Some(ctx.clone()));
    h.state_mut().open_default(Some(ctx.clone()));
    loaded(&mut h);
    assert!(h.state().doc.as_ref().is_some_and(|d| d.path != second));
    h.state_mut().step_file(1, Some(ctx));
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert_eq!(listed(&h), [x.clone(), y.clone()]);
    feed(&x, THREE);
    feed(&y, THREE);
}

/// A file's load cannot be stopped, so a cancelled one runs on; but only one such job works
/// beside the one asked for: with two cancelled loads still waiting for their pipes, the next
/// open waits for one of them to end, saying so (stepping through a folder of large scans
/// loaded every file stepped over at once).
#[test]
fn cancelled_loads_do_not_pile_up() {
    let mut h = harness(vec![temp("piled-shown.obj", TETRA)]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let stage = |h: &Harness<'static, MeshsegApp>| h.state().job.as_ref().map(|j| j.progress().1);
    let wait_for_stage = |h: &Harness<'static, MeshsegApp>, wanted: &str| {
        let start = Instant::now();
        while stage(h) != Some(wanted) {
            assert!(start.elapsed() < Duration::from_secs(10), "{:?}", stage(h));
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    let pipes = [fifo("piled-1.obj"), fifo("piled-2.obj")];
    for pipe in &pipes {
        h.state_mut().open(pipe.clone(), Some(ctx.clone()));
        // Loading: blocked on opening the pipe.
        wait_for_stage(&h, "load");
        h.state_mut().cancel();
    }
    // A job that reads no file takes its turn apart: a flip of the mesh shown is done meanwhile.
    h.state_mut().flip(&ctx);
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.flipped), Some(true));
    let wanted = temp("piled-wanted.obj", THREE);
    h.state_mut().open(wanted.clone(), Some(ctx));
    wait_for_stage(&h, "waiting for a cancelled job to stop");
    for _ in 0..10 {
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    assert_eq!(stage(&h), Some("waiting for a cancelled job to stop"));
    feed(&pipes[0], THREE);
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(wanted));
    feed(&pipes[1], THREE);
}

/// A new τ or new HK thresholds are applied at once while every worker of the global pool is
/// busy (as with a background job's stage): the UI's parallel work has workers of its own. On
/// the global pool it waited until they were free, here until the test frees them (10 s).
#[test]
fn thresholds_do_not_wait_for_the_global_pool() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let mut h = harness(vec![temp("busy-pool.obj", TETRA)]);
    loaded(&mut h);
    let (busy, free) = (
        Arc::new(AtomicUsize::new(0)),
        Arc::new(AtomicBool::new(false)),
    );
    let f = free.clone();
    let _watchdog = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(10));
        f.store(true, Ordering::SeqCst);
    });
    let (b, f) = (busy.clone(), free.clone());
    rayon::spawn_broadcast(move |_| {
        b.fetch_add(1, Ordering::SeqCst);
        while !f.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    while busy.load(Ordering::SeqCst) < rayon::current_num_threads() {
        assert!(
            !free.load(Ordering::SeqCst),
            "the global pool's workers never all started"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    h.state_mut().set_tau(0.5);
    h.state_mut().set_hk_thresholds([0.1, 0.1]);
    let late = free.swap(true, Ordering::SeqCst);
    assert!(!late, "the thresholds waited for the global pool");
    let doc = h.state().doc.as_ref().expect("shown");
    assert_eq!((doc.segmentation.tau, doc.hk_thresholds), (0.5, [0.1, 0.1]));
}

/// Help > About meshseg names the version and the paper, and gives each class's rule beside
/// its colour.
#[test]
fn about_names_the_paper_and_the_class_rules() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    assert!(!shows(
        &h,
        "Mesh Segmentation Based on Local Geometric Properties"
    ));
    h.get_by_label("Help").click();
    h.run();
    h.get_by_label("About meshseg").click();
    h.run();
    for text in [
        format!("meshseg {}", env!("CARGO_PKG_VERSION")),
        "Mesh Segmentation Based on Local Geometric Properties".into(),
        // Every class's rule, as method.md §6's table words it.
        "p > 0, n = 0".into(),
        "n > 0, p = 0".into(),
        "p > 0, n > 0, p ≥ n".into(),
        "p > 0, n > 0, p < n".into(),
        "p = 0, n = 0".into(),
        "License: MIT OR Apache-2.0".into(),
    ] {
        assert!(shows(&h, &text), "{text} not shown");
    }
    // It opens in the view's corner, clear of the menu and the toolbar.
    let view = h.state().viewport.as_ref().expect("wgpu").rect;
    let title = h
        .get_by_label(concat!("meshseg ", env!("CARGO_PKG_VERSION")))
        .rect();
    assert!(
        view.contains(title.left_top()),
        "{title:?} outside {view:?}"
    );
}

/// The generated unit sphere of about `faces` triangles (closed and outward), written as OBJ.
fn sphere_file(name: &str, faces: usize) -> PathBuf {
    let opts = meshseg::shapes::GenerateOptions {
        faces,
        ..Default::default()
    };
    let mesh = meshseg::shapes::generate(meshseg::shapes::Shape::Sphere, &opts);
    let mut bytes = Vec::new();
    meshseg::io::write_obj(&mesh, &mut bytes).expect("in memory");
    temp(name, &String::from_utf8(bytes).expect("ASCII"))
}

/// A new τ, another normal method and the flip, each asked for while a file opens (before the
/// app has looked at its job again), reach that file: the document that arrives is the file's,
/// turned and analysed as the controls now say. The flip once turned the mesh on screen instead
/// and dropped the file, and the method's change analysed the mesh on screen again.
#[test]
fn changes_while_a_file_opens_reach_it() {
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let path = sphere_file("opening.obj", 100_000);
    let ctx = h.ctx.clone();
    let settings = meshseg::analysis::Settings {
        normals: meshseg::analysis::NormalMethod::Angle,
        ..Default::default()
    };
    let app = h.state_mut();
    app.open(path.clone(), Some(ctx.clone()));
    app.set_tau(0.5);
    app.set_settings(settings, &ctx);
    app.flip(&ctx);
    wait_for(&mut h, |a| a.job.is_none());
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.path, path);
    assert!(doc.flipped);
    assert_eq!(doc.analysis.settings, settings);
    let expected =
        meshseg::pipeline::Document::open_oriented(&path, Default::default(), settings, 0.5, true)
            .expect("loads");
    assert_eq!(doc.segmentation, expected.segmentation);
    // Inside out, the sphere is concave: the flip is in the mesh, not only in its flag.
    assert!(doc.report.signed_volume.expect("closed") < 0.0);
    assert!(doc.segmentation.counts[Class::Concave as usize] > doc.report.faces * 9 / 10);
    assert_eq!(h.state().tau, 0.5);
}

/// The orientation flag is the mesh's: a flip cancelled, a flip asked for twice while the first
/// runs, and a change of method after them leave an outward sphere unflipped (all convex) and
/// say so; once flipped (all concave), it stays flipped through a change of method. The flag
/// used to toggle at the click, so a cancel left it set on an unflipped mesh, which the next
/// analysis then called flipped.
#[test]
fn the_orientation_flag_follows_the_mesh() {
    let path = sphere_file("orientation.obj", 50_000);
    let mut h = harness(vec![path]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let check = |h: &Harness<'static, MeshsegApp>, flipped: bool| {
        let doc = h.state().doc.as_ref().expect("loaded");
        assert_eq!(doc.flipped, flipped);
        let inward = doc.report.signed_volume.expect("closed") < 0.0;
        assert_eq!(inward, flipped);
        let class = if flipped {
            Class::Concave
        } else {
            Class::Convex
        };
        assert_eq!(doc.segmentation.counts[class as usize], doc.report.faces);
    };
    h.state_mut().flip(&ctx);
    assert!(h.state().job.is_some());
    h.state_mut().cancel();
    assert!(h.state().job.is_none());
    check(&h, false);
    let variant = meshseg::analysis::Settings {
        curvature: meshseg::analysis::CurvatureMethod::Normal,
        ..Default::default()
    };
    h.state_mut().set_settings(variant, &ctx);
    wait_for(&mut h, |a| a.job.is_none());
    check(&h, false);

    // Twice before the app looks again: back where it was, and no job left to run.
    h.state_mut().flip(&ctx);
    h.state_mut().flip(&ctx);
    assert!(h.state().job.is_none());
    h.state_mut().flip(&ctx);
    wait_for(&mut h, |a| a.job.is_none());
    check(&h, true);
    h.state_mut().set_settings(Default::default(), &ctx);
    wait_for(&mut h, |a| a.job.is_none());
    check(&h, true);
}

/// A new τ's patches, still being counted on a large mesh when a small file opens, are not
/// given to the small file: its patches are its own. They once were, and the patch list then
/// read past the small mesh's faces and panicked.
#[test]
fn patches_counted_for_the_last_mesh_stay_with_it() {
    let large = sphere_file("large.obj", 400_000);
    let small = temp("small.obj", TETRA);
    let mut h = harness(vec![large]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().set_tau(0.5);
    h.state_mut().open(small.clone(), Some(ctx));
    wait_for(&mut h, |a| a.job.is_none() && !a.patches_pending());
    // Whichever arrives first, the count of the large mesh's patches has nowhere to go.
    for _ in 0..50 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.path, small);
    assert_eq!(doc.segmentation, doc.analysis.segment(&doc.topology, 0.5));
    assert_eq!(doc.segmentation.patch_of_face.len(), 4);
}

/// A pipe named `name`, for a file whose load waits until the test writes it (the reader
/// blocks on opening it): what a job does meanwhile is then certain, not a race. One left by an
/// earlier run goes first (written to, it would wait for a reader).
fn fifo(name: &str) -> PathBuf {
    let p = temp_dir().join(name);
    let _ = std::fs::remove_file(&p);
    let made = std::process::Command::new("mkfifo").arg(&p).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo {}", p.display());
    p
}

/// Writes `text` into the pipe `p`, so that the loads blocked on opening it end, and removes
/// the pipe. A job cancelled before its turn never opens the pipe: where no load reads it
/// within a second, the test reads it itself, so that the writer does not wait for ever.
fn feed(p: &Path, text: &'static str) {
    let pipe = p.to_path_buf();
    let writer = std::thread::spawn(move || std::fs::write(pipe, text));
    let start = Instant::now();
    while !writer.is_finished() && start.elapsed() < Duration::from_secs(1) {
        std::thread::sleep(Duration::from_millis(10));
    }
    if !writer.is_finished() {
        let pipe = p.to_path_buf();
        let reader = std::thread::spawn(move || std::fs::read(pipe));
        assert!(
            reader.join().is_ok_and(|r| r.is_ok()),
            "read {}",
            p.display()
        );
    }
    assert!(
        writer.join().is_ok_and(|w| w.is_ok()),
        "write {}",
        p.display()
    );
    std::fs::remove_file(p).expect("remove the pipe");
}

/// Cancel stops an open at once: the mesh shown stays, the controls go back to its methods,
/// and a change of method or a flip made next applies to it, not to the file cancelled. The
/// flag used to be left for the job to notice, which kept it "on its way": the next change
/// restarted it, without the flag, and the cancelled file opened after all.
#[test]
fn a_cancelled_open_stays_cancelled() {
    let shown = temp("shown.obj", TETRA);
    let mut h = harness(vec![shown.clone()]);
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let pipe = fifo("cancelled.obj");
    let angle = meshseg::analysis::Settings {
        normals: meshseg::analysis::NormalMethod::Angle,
        ..Default::default()
    };
    h.state_mut().open(pipe.clone(), Some(ctx.clone()));
    h.state_mut().set_settings(angle, &ctx);
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    let app = h.state();
    assert!(app.job.is_none());
    assert_eq!(app.settings, Default::default());
    assert_eq!(app.prefs.normals, "mvc");

    h.state_mut().set_settings(angle, &ctx);
    h.state_mut().flip(&ctx);
    feed(&pipe, THREE);
    loaded(&mut h);
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.path, shown);
    assert_eq!(doc.analysis.settings, angle);
    assert!(doc.flipped);
    assert_eq!(doc.segmentation.counts[Class::Concave as usize], 4);
}

/// Reload while a file opens reads that file, as it was asked for (turned, if a flip was asked
/// for meanwhile), not the one shown, and the menu's Reload is enabled then, as it is not on
/// the default mesh; while the default mesh opens over a file, Reload leaves it be.
#[test]
fn reload_while_a_file_opens_reads_that_file() {
    let shown = temp("reload-shown.obj", TETRA);
    let mut h = harness(Vec::new());
    loaded(&mut h);
    let ctx = h.ctx.clone();
    let menu_reload = |h: &mut Harness<'static, MeshsegApp>| {
        h.get_by_label("File").click();
        for _ in 0..3 {
            h.step();
        }
        let enabled = !h
            .get_by_label("Reload (Ctrl+R)")
            .accesskit_node()
            .is_disabled();
        h.key_press(egui::Key::Escape);
        h.step();
        enabled
    };
    // The default mesh shown, then a file on its way.
    assert!(!menu_reload(&mut h));
    let pipe = fifo("reload-pipe.obj");
    h.state_mut().open(pipe.clone(), Some(ctx.clone()));
    assert!(menu_reload(&mut h));
    h.state_mut().cancel();
    feed(&pipe, TETRA);
    // The job is the app's until it looks again, so the flip and the reload find it running.
    h.state_mut().open(shown.clone(), Some(ctx.clone()));
    h.state_mut().flip(&ctx);
    h.state_mut().reload(Some(ctx.clone()));
    loaded(&mut h);
    let doc = h.state().doc.as_ref().expect("loaded");
    assert_eq!(doc.path, shown);
    assert!(doc.flipped);

    // The default mesh on its way over a file: Reload leaves it be (it used to read the file
    // shown instead, and drop the default mesh's open).
    h.state_mut().open_default(Some(ctx.clone()));
    h.state_mut().reload(Some(ctx.clone()));
    let source = h.state().job.as_ref().map(|j| j.request.source.clone());
    assert_eq!(source, Some(meshseg::app::jobs::Source::Default));
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.path.clone()),
        Some(PathBuf::from("default.obj"))
    );
}

/// A click on a slider gives it the arrow keys, as a click on a number field does (egui gives
/// a slider none): → then moves τ instead of opening the next file. A click on the view gives
/// them back.
#[test]
fn a_clicked_slider_keeps_the_arrow_keys() {
    let a = temp("keys-a.obj", TETRA);
    let b = temp("keys-b.obj", THREE);
    let mut h = harness(vec![a.clone(), b.clone()]);
    loaded(&mut h);
    let tau = egui::accesskit::Role::Slider;
    h.get_by_role_and_label(tau, "τ").click();
    h.step();
    let clicked = h.state().tau;
    assert!(clicked > 0.0, "the click sets τ to the rail's middle");
    h.key_press(egui::Key::ArrowRight);
    h.step();
    h.step();
    let app = h.state();
    assert!(app.job.is_none(), "no file opens");
    assert_eq!(app.files().current_index(), 0);
    assert!(
        app.tau > clicked,
        "τ {} after the key, {clicked} before",
        app.tau
    );
    // The other keys stay the viewer's: W still turns the wireframe on.
    let wire = app.prefs.wireframe;
    h.key_press(egui::Key::W);
    h.step();
    assert_ne!(h.state().prefs.wireframe, wire);

    click_the_views_corner(&mut h);
    h.step();
    h.key_press(egui::Key::ArrowRight);
    h.step();
    loaded(&mut h);
    assert_eq!(h.state().doc.as_ref().map(|d| d.path.clone()), Some(b));
}

/// A click near the view's top-left corner (the mesh is not there): it takes the keyboard
/// from any field.
fn click_the_views_corner(h: &mut Harness<'static, MeshsegApp>) {
    let view = h.state().viewport.as_ref().expect("wgpu").rect;
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: view.left_top() + egui::vec2(5.0, 5.0),
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
}

/// A click on a slider's rail while its number field is being typed in gives the slider the
/// arrow keys: the field let them go and the slider took none, so → did nothing. A press held
/// there past a click's time is no click, and leaves the slider no claim on them.
#[test]
fn a_rail_click_from_the_typed_in_field_gives_the_slider_the_keys() {
    let mut h = harness(vec![temp("rail-a.obj", TETRA), temp("rail-b.obj", THREE)]);
    loaded(&mut h);
    let (slider, field) = (
        egui::accesskit::Role::Slider,
        egui::accesskit::Role::SpinButton,
    );
    h.get_by_role_and_label(field, "τ").click();
    h.step();
    h.step();
    assert!(h.ctx.text_edit_focused(), "the field is typed in");
    h.get_by_role_and_label(slider, "τ").click();
    for _ in 0..3 {
        h.step();
    }
    assert!(!h.ctx.text_edit_focused());
    let clicked = h.state().tau;
    h.key_press(egui::Key::ArrowRight);
    h.step();
    h.step();
    let app = h.state();
    assert_eq!(app.files().current_index(), 0);
    assert!(
        app.tau > clicked,
        "τ {} after the key, {clicked} before",
        app.tau
    );

    // A press held on the rail past a click's time while the field is typed in again: the
    // field keeps the keys, and when it lets them go (a click on the view), the slider does
    // not take them: → opens the next file.
    h.get_by_role_and_label(field, "τ").click();
    h.step();
    h.step();
    assert!(h.ctx.text_edit_focused(), "the field is typed in");
    let rail = h.get_by_role_and_label(slider, "τ").rect().center();
    let press = |h: &mut Harness<'_, MeshsegApp>, pos, pressed| {
        h.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        })
    };
    press(&mut h, rail, true);
    for _ in 0..6 {
        h.step();
    }
    press(&mut h, rail, false);
    h.step();
    click_the_views_corner(&mut h);
    for _ in 0..3 {
        h.step();
    }
    h.key_press(egui::Key::ArrowRight);
    h.step();
    loaded(&mut h);
    assert_eq!(h.state().files().current_index(), 1);
}

/// A mesh whose every face is degenerate draws nothing, and the view says why, until the
/// wireframe, which it does draw, is on.
#[test]
fn a_mesh_without_area_says_why_the_view_is_empty() {
    let path = temp("collinear.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let mut h = harness(vec![path]);
    loaded(&mut h);
    assert!(shows(&h, "Every face is degenerate (no area)"));
    h.key_press(egui::Key::W);
    h.step();
    h.step();
    assert!(!shows(&h, "Every face is degenerate"));
    // A mesh with area says nothing of the kind, nor does a bow-tie quad, degenerate (its
    // halves turn opposite ways) but drawn.
    let ctx = h.ctx.clone();
    h.state_mut().open(temp("with-area.obj", TETRA), Some(ctx));
    loaded(&mut h);
    h.key_press(egui::Key::W);
    h.step();
    h.step();
    assert!(!shows(&h, "Every face is degenerate"));
    let bowtie = temp(
        "bowtie.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n",
    );
    let ctx = h.ctx.clone();
    h.state_mut().open(bowtie, Some(ctx));
    loaded(&mut h);
    assert_eq!(
        h.state().doc.as_ref().map(|d| d.report.degenerate_faces),
        Some(1)
    );
    assert!(!shows(&h, "Every face is degenerate"));
}

/// Files are listed, and remembered, from the root: the Recent menu, saved, opens the same
/// file from wherever the viewer starts next (it opened the name in the new working directory),
/// and a file named twice (a folder dropped with a file in it) is listed once (stepping showed
/// it as the first of its copies).
#[test]
fn files_are_listed_from_the_root_and_once() {
    let other = temp("listed-once.obj", TETRA);
    // Cargo runs the tests in the package's folder, where the default mesh is.
    let named = PathBuf::from("assets/default.obj");
    let mut h = harness(vec![
        named.clone(),
        other.clone(),
        PathBuf::from("./assets/default.obj"),
    ]);
    loaded(&mut h);
    let rooted = std::env::current_dir().expect("cwd").join(&named);
    let app = h.state();
    assert_eq!(app.files().len(), 2);
    assert_eq!(app.files().entry(0).map(|e| e.0), Some(rooted.as_path()));
    assert_eq!(app.files().entry(1).map(|e| e.0), Some(other.as_path()));
    assert_eq!(app.prefs.recent.first(), Some(&rooted));
    // Opened by its name again, it is the file listed, not a list of its own.
    let ctx = h.ctx.clone();
    h.state_mut().open(named, Some(ctx));
    loaded(&mut h);
    assert_eq!(h.state().files().len(), 2);
    assert_eq!(
        h.state()
            .prefs
            .recent
            .iter()
            .filter(|p| **p == rooted)
            .count(),
        1
    );
}

/// A drop of files and a folder that has no mesh file opens the files, and names the folder in
/// an error; the folder used to stop the whole drop.
#[test]
fn a_dropped_folder_without_meshes_does_not_stop_the_files() {
    let file = temp("beside-a-folder.obj", TETRA);
    let empty = file.with_file_name("no-meshes-here");
    fresh_dir(&empty);
    let mut h = harness(Vec::new());
    loaded(&mut h);
    for p in [&file, &empty] {
        h.input_mut()
            .dropped_files
            .push(Arc::new(Dropped(p.clone())));
    }
    h.step();
    wait_for(&mut h, |a| a.job.is_none());
    let app = h.state();
    assert_eq!(app.doc.as_ref().map(|d| d.path.clone()), Some(file));
    assert_eq!(app.files().len(), 1);
    let err = app.error.clone().expect("the folder's error");
    assert!(err.contains("no-meshes-here"), "{err}");

    // A file that then fails adds its error to the folder's.
    let bad = temp("bad-beside-a-folder.obj", "v 0 0 0\nf 1 2 3\n");
    for p in [&bad, &empty] {
        h.input_mut()
            .dropped_files
            .push(Arc::new(Dropped(p.clone())));
    }
    h.step();
    wait_for(&mut h, |a| a.job.is_none());
    let err = h.state().error.clone().expect("both errors");
    assert!(
        err.contains("no-meshes-here") && err.contains("bad-beside-a-folder.obj: line 2"),
        "{err}"
    );
}

/// A number field clicked into and left without an edit changes nothing: egui reads the
/// field's text back when it loses focus, which set τ to the 4 or 7 digits shown (and a τ past
/// the largest |κ| to the slider's end), a typed εK to 7 digits, and the automatic colour range
/// to a fixed one of 4 digits.
#[test]
fn a_number_field_left_unedited_keeps_its_value() {
    let mut h = harness(vec![temp("unedited.obj", TETRA)]);
    loaded(&mut h);
    let field = egui::accesskit::Role::SpinButton;
    let leave = |h: &mut Harness<'static, MeshsegApp>, label: &str| {
        h.get_by_role_and_label(field, label).click();
        h.step();
        h.step();
        assert!(h.ctx.text_edit_focused(), "{label} is typed in");
        click_the_views_corner(h);
        for _ in 0..3 {
            h.step();
        }
        assert!(!h.ctx.text_edit_focused(), "{label} let go");
    };
    let largest = h.state().doc.as_ref().map_or(0.0, |d| {
        d.analysis
            .edge_curvature()
            .defined()
            .fold(0.0, |m: f64, k| m.max(k.abs()))
    });
    assert!(largest > 0.0);
    for tau in [largest * 0.123456789, largest * 12.3456789] {
        for label in ["τ", "Threshold τ, exact"] {
            h.state_mut().set_tau(tau);
            h.step();
            leave(&mut h, label);
            assert_eq!(h.state().tau, tau, "{label}");
        }
    }
    let eps_k = "A face is an HK saddle only where K < −εK (K in 1/length²)";
    h.get_by_role_and_label(field, eps_k).click();
    h.step();
    h.step();
    h.get_by_role_and_label(field, eps_k)
        .type_text("0.123456789");
    h.step();
    leave(&mut h, "Threshold τ, exact");
    wait_for(&mut h, |a| a.job.is_none());
    let typed = h.state().doc.as_ref().map(|d| d.hk_thresholds[0]);
    assert_eq!(typed, Some(0.123456789));
    leave(&mut h, eps_k);
    wait_for(&mut h, |a| a.job.is_none());
    assert_eq!(h.state().doc.as_ref().map(|d| d.hk_thresholds[0]), typed);
    let automatic = h.state().current_range();
    leave(&mut h, "Half-range of the colour map");
    assert_eq!(h.state().current_range(), automatic);
    // And still automatic: the tetrahedron twice the size takes its own range, 1, where a set
    // one would carry to it (a mesh of about the same size).
    let path = temp("unedited-2.obj", &scaled_tetra(2.0));
    h.state_mut().open(path.clone(), None);
    wait_for(&mut h, |a| {
        a.doc.as_ref().is_some_and(|d| d.path == path) && a.job.is_none()
    });
    let range = h.state().current_range();
    assert!((range - 1.0).abs() < 1e-9, "{range}");
}

/// A file that File > Recent remembers, gone since, leaves the list once it fails to open
/// (it stayed, failing each time); one that fails but is there stays.
#[test]
fn a_recent_file_gone_leaves_the_list() {
    let gone = temp("recent-gone.obj", TETRA);
    let broken = temp("recent-broken.obj", "v 0 0 0\nf 1 2 3\n");
    let mut h = harness(Vec::new());
    loaded(&mut h);
    std::fs::remove_file(&gone).expect("removed");
    h.state_mut().prefs.recent = vec![gone.clone(), broken.clone()];
    let ctx = h.ctx.clone();
    for p in [&gone, &broken] {
        h.state_mut().open(p.clone(), Some(ctx.clone()));
        wait_for(&mut h, |a| a.job.is_none());
        assert!(h.state().error.is_some(), "{}", p.display());
    }
    assert_eq!(h.state().prefs.recent, vec![broken]);
}
