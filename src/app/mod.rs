//! The viewer: an eframe app on top of the renderer. It opens files by argument, drop or dialog
//! (loading off the UI thread, with progress and cancel; several files or a folder to step
//! through), shows the segmentation, lets the user tune the threshold and methods, and reads any
//! face's edge curvatures by clicking it.

pub mod files;
pub mod jobs;
pub mod panels;
pub mod viewport;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Receiver;

use eframe::egui::{self, Key};
use eframe::egui_wgpu::RenderState;
use serde::{Deserialize, Serialize};

use crate::analysis::{Class, CurvatureMethod, NormalMethod, Settings};
use crate::io::{self, Format, LoadOptions};
use crate::mesh::{FaceId, HalfedgeId, VertexId};
use crate::pipeline::Document;
use crate::render::{ColourMode, EdgeColouring, Lighting, Shading, UpAxis, ViewAngle};
use files::FileList;
use jobs::{Job, JobKind, Outcome};
use panels::histograms::Histograms;
use viewport::Viewport;

/// The default mesh, our own: every class of the paper's method on one surface
/// (`meshseg generate showcase --faces 20000`).
pub const DEFAULT_MESH: &[u8] = include_bytes!("../../assets/default.obj");
pub const DEFAULT_NAME: &str = "default.obj";

/// What persists across runs (eframe storage): the view and analysis settings, recent files.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct Prefs {
    pub recent: Vec<PathBuf>,
    pub shading: String,
    pub colour: String,
    pub normals: String,
    pub curvature: String,
    pub tau: f64,
    /// The HK baseline's `[εK, εH]`.
    pub hk_thresholds: [f64; 2],
    pub wireframe: bool,
    pub edge_signs: bool,
    /// Reload the file shown whenever it changes on disk.
    pub watch: bool,
    pub log_counts: bool,
    /// Histograms on the symmetric log axis.
    pub log_x: bool,
    /// The world axis shown up: "y" or "z".
    pub up: String,
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
}

impl Default for Prefs {
    fn default() -> Self {
        let l = Lighting::default();
        Prefs {
            recent: Vec::new(),
            shading: Shading::Phong.name().into(),
            colour: ColourMode::Class.name().into(),
            normals: NormalMethod::Mvc.name().into(),
            curvature: CurvatureMethod::Paper.name().into(),
            tau: 0.0,
            hk_thresholds: [0.0; 2],
            wireframe: false,
            edge_signs: false,
            watch: false,
            log_counts: false,
            log_x: false,
            up: UpAxis::Y.name().into(),
            ambient: l.ambient,
            diffuse: l.diffuse,
            specular: l.specular,
            shininess: l.shininess,
        }
    }
}

const RECENT: usize = 10;

/// How often a watched file is looked at.
const WATCH_EVERY: std::time::Duration = std::time::Duration::from_millis(500);

/// What tells that a file changed: its modification time and length.
type Stamp = (Option<std::time::SystemTime>, u64);

fn stamp(path: &Path) -> Option<Stamp> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok(), m.len()))
}

/// Figures of the open document that the panels and the view use every frame, computed when
/// the document (or, for the area shares, τ) changes rather than once a frame.
pub struct Figures {
    /// The largest |edge curvature|: the τ slider's end.
    pub max_kappa: f64,
    /// Share of the area in each class.
    pub area_shares: [f64; 5],
    /// The faces' total area, for the Mesh panel.
    pub surface_area: f64,
    /// Default colour-map half-ranges (robust percentiles) of the colour-map modes, in
    /// [`MAP_MODES`] order.
    pub ranges: [f64; MAP_MODES.len()],
}

/// The colour modes that draw a quantity on the diverging map.
pub const MAP_MODES: [ColourMode; 4] = [
    ColourMode::FaceCurvature,
    ColourMode::VertexCurvature,
    ColourMode::HkGaussian,
    ColourMode::HkMean,
];

impl Default for Figures {
    fn default() -> Self {
        Figures {
            max_kappa: 1.0,
            area_shares: [0.0; 5],
            surface_area: 0.0,
            ranges: [1.0; MAP_MODES.len()],
        }
    }
}

impl Figures {
    fn new(doc: &Document) -> Figures {
        let a = &doc.analysis;
        let range = |m: ColourMode| {
            m.values(a)
                .and_then(crate::render::colormap::robust_range)
                .unwrap_or(1.0)
        };
        Figures {
            max_kappa: a
                .edge_curvature()
                .defined()
                .map(f64::abs)
                .reduce(f64::max)
                .filter(|m| *m > 0.0)
                .unwrap_or(1.0),
            area_shares: crate::tables::area_shares(doc),
            surface_area: crate::tables::surface_area(doc),
            ranges: MAP_MODES.map(range),
        }
    }
}

/// The τ some patches were counted for, with their labels per face and their count.
type PatchesOf = (f64, (Vec<u32>, usize));

/// A save or open dialog running on its own thread; it sends the paths chosen (none if it was
/// cancelled).
struct Dialog {
    purpose: DialogPurpose,
    rx: Receiver<Vec<PathBuf>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum DialogPurpose {
    Open,
    OpenFolder,
    Export(Export),
}

/// What File > Export writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Export {
    /// The view as it is, as PNG.
    Screenshot,
    /// The mesh with per-face colour, class and patch properties, as binary PLY.
    Ply,
    /// The CSV tables of `meshseg analyze`.
    FacesCsv,
    EdgesCsv,
    VerticesCsv,
    PatchesCsv,
}

pub struct MeshsegApp {
    pub doc: Option<Document>,
    pub job: Option<Job>,
    /// The files opened together, stepped through with the arrow keys.
    files: FileList,
    rs: Option<RenderState>,
    pub viewport: Option<Viewport>,
    pub settings: Settings,
    pub tau: f64,
    pub selected: Option<FaceId>,
    /// The selected face's patch and its face count, counted once per selection and
    /// segmentation rather than per frame; `None` while a new τ's patches are counted.
    selected_patch: Option<(u32, usize)>,
    /// The face and vertex numbers in the inspector's "go to" fields.
    pub goto_face: u32,
    pub goto_vertex: u32,
    /// Why the last "go to" found nothing.
    goto_error: Option<String>,
    /// A vertex looked up by number: the inspector opens its entry once.
    open_vertex: Option<VertexId>,
    /// The largest patches by area, summarised once per segmentation; `None` while a new τ's
    /// patches are counted.
    largest_patches: Option<Vec<(u32, crate::analysis::patches::PatchSummary)>>,
    pub error: Option<String>,
    /// The file behind `error` opens with its collapsed facets dropped.
    retry_dropping: Option<PathBuf>,
    pub prefs: Prefs,
    histograms: Option<Histograms>,
    figures: Figures,
    /// The colour map's half-range; `None` follows the data (robust percentile).
    range: Option<f64>,
    flipped: bool,
    title: String,
    dialog: Option<Dialog>,
    /// The patches of a new τ, counted on another thread.
    patches: Option<Receiver<PatchesOf>>,
    /// Where the patches are counted: one thread of its own, so the union-find's parallel loop
    /// takes no worker of the global pool from the frame being drawn meanwhile. `None` if the
    /// thread could not be started; then each count gets a plain thread.
    patch_pool: Option<rayon::ThreadPool>,
    /// Bumped by each new τ: a queued count for an older τ is skipped.
    patch_generation: Arc<AtomicU64>,
    /// A job replaces the document in place (same file) rather than opening a new one.
    keep_view: bool,
    /// The file last opened, with how it was loaded and its stamp then: what Reload and the
    /// watch read again. `None` for the default mesh.
    source: Option<(PathBuf, LoadOptions, Option<Stamp>)>,
    /// When the watched file was last looked at.
    watched_at: std::time::Instant,
    show_controls: bool,
}

impl MeshsegApp {
    /// The app on the first of `paths` (a folder stands for its mesh files), or on the default
    /// mesh.
    pub fn new(cc: &eframe::CreationContext<'_>, paths: Vec<PathBuf>) -> MeshsegApp {
        let prefs: Prefs = cc
            .storage
            .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
            .unwrap_or_default();
        let settings = Settings {
            normals: prefs.normals.parse().unwrap_or_default(),
            curvature: prefs.curvature.parse().unwrap_or_default(),
        };
        let rs = cc.wgpu_render_state.clone();
        let mut viewport = rs.as_ref().map(Viewport::new);
        if let Some(v) = &mut viewport {
            v.draw.shading = prefs.shading.parse().unwrap_or_default();
            v.draw.colour = prefs.colour.parse().unwrap_or_default();
            v.draw.wireframe = prefs.wireframe || prefs.edge_signs;
            v.draw.edge_colouring = if prefs.edge_signs {
                EdgeColouring::Sign
            } else {
                EdgeColouring::Plain
            };
            v.set_up_axis(prefs.up.parse().unwrap_or_default());
            v.draw.lighting = Lighting {
                ambient: prefs.ambient,
                diffuse: prefs.diffuse,
                specular: prefs.specular,
                shininess: prefs.shininess,
            };
        }
        let mut app = MeshsegApp {
            doc: None,
            job: None,
            files: FileList::default(),
            rs,
            viewport,
            settings,
            tau: prefs.tau.max(0.0),
            selected: None,
            selected_patch: None,
            goto_face: 0,
            goto_vertex: 0,
            goto_error: None,
            open_vertex: None,
            largest_patches: None,
            error: None,
            retry_dropping: None,
            prefs,
            histograms: None,
            figures: Figures::default(),
            range: None,
            flipped: false,
            title: String::new(),
            dialog: None,
            patches: None,
            patch_pool: rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "meshseg-patches".into())
                .build()
                .ok(),
            patch_generation: Arc::default(),
            keep_view: false,
            source: None,
            watched_at: std::time::Instant::now(),
            show_controls: false,
        };
        let ctx = Some(cc.egui_ctx.clone());
        if paths.is_empty() {
            app.open_default(ctx);
        } else {
            app.open_files(paths, ctx);
        }
        app
    }

    /// Starts loading `path`; the open mesh stays until it has loaded. A file of the list
    /// opened together stays in it; any other replaces it.
    pub fn open(&mut self, path: PathBuf, ctx: Option<egui::Context>) {
        match self.files.position(&path) {
            Some(i) => self.open_listed(i, ctx),
            None => self.open_files(vec![path], ctx),
        }
    }

    /// Makes `paths`, folders replaced by their mesh files, the list to step through, and
    /// starts loading its first file.
    pub fn open_files(&mut self, paths: Vec<PathBuf>, ctx: Option<egui::Context>) {
        match io::expand_folders(&paths) {
            Ok(files) => {
                self.files = FileList::new(files);
                self.open_listed(0, ctx);
            }
            Err(msg) => self.show_error(msg, None),
        }
    }

    /// Starts loading file `i` of the list.
    fn open_listed(&mut self, i: usize, ctx: Option<egui::Context>) {
        if let Some(p) = self.files.go_to(i) {
            let p = p.to_path_buf();
            self.open_with(p, LoadOptions::default(), ctx);
        }
    }

    /// Starts loading the file `by` places on in the list, round its ends.
    pub fn step_file(&mut self, by: isize, ctx: Option<egui::Context>) {
        if let Some(p) = self.files.step(by) {
            let p = p.to_path_buf();
            self.open_with(p, LoadOptions::default(), ctx);
        }
    }

    /// The files opened together.
    pub fn files(&self) -> &FileList {
        &self.files
    }

    fn open_with(&mut self, path: PathBuf, options: LoadOptions, ctx: Option<egui::Context>) {
        if let Some(job) = &self.job {
            job.cancel();
        }
        // The last file's error is about that file (the Files panel keeps it on hover).
        (self.error, self.retry_dropping) = (None, None);
        self.keep_view = false;
        // Stamped before it is read: a change while it loads is seen next time.
        self.source = Some((path.clone(), options, stamp(&path)));
        self.job = Some(Job::open(path, options, self.settings, self.tau, ctx));
    }

    /// Reads the file last opened again, as it was loaded, keeping the view (and the
    /// selection, if the mesh still has that face).
    pub fn reload(&mut self, ctx: Option<egui::Context>) {
        if let Some((path, options, _)) = self.source.clone() {
            self.open_with(path, options, ctx);
            self.keep_view = true;
        }
    }

    /// Reloads the file last opened if watching is on and it changed since it was read.
    fn watch(&mut self, ctx: &egui::Context) {
        if !self.prefs.watch || self.job.is_some() || self.watched_at.elapsed() < WATCH_EVERY {
            return;
        }
        self.watched_at = std::time::Instant::now();
        // A file being rewritten may be missing for a moment: it is looked at again later.
        if let Some((path, _, old)) = &self.source
            && let Some(now) = stamp(path)
            && Some(now) != *old
        {
            self.reload(Some(ctx.clone()));
        }
    }

    /// Turns watching the file shown on or off.
    pub fn set_watch(&mut self, on: bool) {
        self.prefs.watch = on;
    }

    fn open_default(&mut self, ctx: Option<egui::Context>) {
        self.source = None;
        let path = Path::new(DEFAULT_NAME);
        match io::load_bytes(DEFAULT_MESH, Format::Obj, path) {
            Ok(loaded) => {
                self.keep_view = false;
                self.job = Some(Job::analyse(
                    path.into(),
                    loaded,
                    self.settings,
                    self.tau,
                    ctx,
                ));
            }
            Err(e) => self.show_error(e.to_string(), None),
        }
    }

    /// Recomputes after a change of method (in the background; the old result stays shown).
    fn reanalyse(&mut self, ctx: &egui::Context) {
        if let Some(doc) = &self.doc {
            if let Some(job) = &self.job {
                job.cancel();
            }
            self.keep_view = true;
            self.job = Some(Job::reanalyse(doc, self.settings, Some(ctx.clone())));
        }
    }

    /// Replaces the mesh by its mirror image (every face reversed) and analyses it.
    fn flip(&mut self, ctx: &egui::Context) {
        if let Some(doc) = &self.doc {
            self.keep_view = true;
            self.job = Some(Job::analyse(
                doc.path.clone(),
                doc.loaded.flipped(),
                self.settings,
                self.tau,
                Some(ctx.clone()),
            ));
        }
    }

    /// Takes a finished job's result.
    fn poll_job(&mut self) {
        let Some(out) = self.job.as_ref().and_then(Job::poll) else {
            return;
        };
        let kind = self.job.take().map(|j| j.kind);
        let collapsed = matches!(out, Outcome::FailedOnCollapsed(_));
        match out {
            Outcome::Done(doc) => {
                let fit = !self.keep_view;
                if let Some(JobKind::Open(p)) = &kind {
                    self.files.set_error(p, None);
                    self.remember(p.clone());
                    self.flipped = false;
                }
                self.install(*doc, fit);
            }
            Outcome::Failed(msg) | Outcome::FailedOnCollapsed(msg) => {
                let opened = match kind {
                    Some(JobKind::Open(p)) => Some(p),
                    _ => None,
                };
                if let Some(p) = &opened {
                    self.files.set_error(p, Some(msg.clone()));
                }
                let retry = opened.filter(|_| collapsed);
                self.show_error(msg, retry);
            }
            Outcome::Cancelled => {}
        }
    }

    fn install(&mut self, mut doc: Document, fit: bool) {
        doc.flipped = self.flipped;
        doc.set_hk_thresholds(self.prefs.hk_thresholds);
        // A reloaded file may have fewer faces than the one it replaces.
        if fit || self.selected.is_some_and(|f| f.idx() >= doc.report.faces) {
            self.selected = None;
        }
        // The GPU buffers on this thread, the panels' figures on the pool meanwhile: at 1M
        // faces, 130 ms where one after the other took 230.
        let (viewport, rs, selected) = (&mut self.viewport, &self.rs, self.selected);
        let ((), (histograms, figures)) = rayon::join(
            || {
                if let (Some(v), Some(rs)) = (viewport, rs) {
                    v.set_document(rs, &doc, fit);
                    if let Some(f) = selected {
                        v.select(rs, &doc, Some(f));
                    }
                }
            },
            || rayon::join(|| Histograms::new(&doc), || Figures::new(&doc)),
        );
        (self.histograms, self.figures) = (Some(histograms), figures);
        self.doc = Some(doc);
        self.summarise_patches();
        self.apply_range();
    }

    /// Lists the largest patches and counts the selected face's, once the patches are known.
    fn summarise_patches(&mut self) {
        self.largest_patches = match (&self.doc, &self.patches) {
            (Some(doc), None) => {
                let all = doc.analysis.patch_summaries(&doc.segmentation);
                Some(panels::patches::largest(&all, panels::patches::LISTED))
            }
            _ => None,
        };
        self.count_selected_patch();
    }

    /// Counts the faces of the selected face's patch, unless a new τ's patches are pending.
    fn count_selected_patch(&mut self) {
        self.selected_patch = match (&self.doc, self.selected, &self.patches) {
            (Some(doc), Some(face), None) => {
                let labels = &doc.segmentation.patch_of_face;
                labels
                    .get(face.idx())
                    .map(|&patch| (patch, labels.iter().filter(|&&p| p == patch).count()))
            }
            _ => None,
        };
    }

    fn remember(&mut self, path: PathBuf) {
        self.prefs.recent.retain(|p| p != &path);
        self.prefs.recent.insert(0, path);
        self.prefs.recent.truncate(RECENT);
    }

    /// A new threshold: reclassify (no curvature is recomputed) and recolour.
    pub fn set_tau(&mut self, tau: f64) {
        self.tau = tau.max(0.0);
        self.prefs.tau = self.tau;
        if let Some(doc) = &mut self.doc {
            let patches = doc.set_tau_deferring_patches(self.tau);
            let (tx, rx) = std::sync::mpsc::channel();
            let tau = self.tau;
            let generation = Arc::clone(&self.patch_generation);
            let mine = generation.fetch_add(1, Ordering::Relaxed) + 1;
            let job = move || {
                if generation.load(Ordering::Relaxed) == mine {
                    let _ = tx.send((tau, patches()));
                }
            };
            match &self.patch_pool {
                Some(pool) => pool.spawn(job),
                None => drop(std::thread::spawn(job)),
            }
            self.patches = Some(rx);
            (self.selected_patch, self.largest_patches) = (None, None);
            self.figures.area_shares = crate::tables::area_shares(doc);
            if let (Some(v), Some(rs)) = (&mut self.viewport, &self.rs) {
                v.recolour(rs, doc);
            }
        }
    }

    /// New thresholds `[εK, εH]` for the HK baseline: its classes, counts and colours follow.
    pub fn set_hk_thresholds(&mut self, thresholds: [f64; 2]) {
        self.prefs.hk_thresholds = thresholds.map(|t| t.max(0.0));
        if let Some(doc) = &mut self.doc {
            doc.set_hk_thresholds(self.prefs.hk_thresholds);
            if let (Some(v), Some(rs)) = (&mut self.viewport, &self.rs)
                && v.draw.colour == ColourMode::HkClass
            {
                v.recolour(rs, doc);
            }
        }
    }

    /// Whether the patches of the current τ are still being counted.
    pub fn patches_pending(&self) -> bool {
        self.patches.is_some()
    }

    fn poll_patches(&mut self) {
        let Some(rx) = &self.patches else { return };
        let Ok(patches) = rx.try_recv() else {
            return;
        };
        self.take_patches(patches);
    }

    /// Waits for the patches of the current τ, for an export that writes them.
    fn wait_for_patches(&mut self) {
        if let Some(Ok(patches)) = self.patches.as_ref().map(Receiver::recv) {
            self.take_patches(patches);
        }
    }

    fn take_patches(&mut self, (tau, (labels, count)): PatchesOf) {
        self.patches = None;
        if let Some(doc) = &mut self.doc
            && doc.segmentation.tau == tau
        {
            doc.segmentation.patch_of_face = labels;
            doc.segmentation.patch_count = count;
            if let (Some(v), Some(rs)) = (&mut self.viewport, &self.rs)
                && v.draw.colour == ColourMode::Patch
            {
                v.recolour(rs, doc);
            }
        }
        self.summarise_patches();
    }

    pub fn set_shading(&mut self, s: Shading) {
        self.prefs.shading = s.name().into();
        if let Some(v) = &mut self.viewport {
            v.draw.shading = s;
            v.invalidate();
        }
    }

    pub fn set_colour(&mut self, c: ColourMode) {
        self.prefs.colour = c.name().into();
        // A range set for curvature (1/length) means nothing for K (1/length²).
        if self
            .colour()
            .is_some_and(|old| old.length_power() != c.length_power())
        {
            self.range = None;
        }
        if let (Some(v), Some(rs), Some(doc)) = (&mut self.viewport, &self.rs, &self.doc) {
            v.draw.colour = c;
            v.recolour(rs, doc);
        }
        self.apply_range();
    }

    /// Shows `up` as the vertical axis: meshes from CAD, 3D printing and the generated shapes
    /// are Z-up, most scans and every glTF Y-up.
    pub fn set_up_axis(&mut self, up: UpAxis) {
        self.prefs.up = up.name().into();
        if let Some(v) = &mut self.viewport {
            v.set_up_axis(up);
        }
    }

    pub fn up_axis(&self) -> Option<UpAxis> {
        self.viewport.as_ref().map(|v| v.camera.up_axis)
    }

    fn toggle_wireframe(&mut self) {
        if let Some(v) = &mut self.viewport {
            v.draw.wireframe = !v.draw.wireframe;
            self.prefs.wireframe = v.draw.wireframe;
            v.invalidate();
        }
    }

    /// Selects `face` (or nothing): highlighted in the view, shown in the inspector.
    pub fn select(&mut self, face: Option<FaceId>) {
        self.selected = face;
        self.count_selected_patch();
        if let (Some(v), Some(rs), Some(doc)) = (&mut self.viewport, &self.rs, &self.doc) {
            v.select(rs, doc, face);
        }
    }

    /// Selects face `n` and frames it in the view.
    pub fn go_to_face(&mut self, n: u32) -> Result<(), String> {
        let faces = self.doc.as_ref().map_or(0, |d| d.report.faces);
        if n as usize >= faces {
            return Err(format!(
                "no face {n}: the faces are numbered 0 to {}",
                faces.max(1) - 1
            ));
        }
        self.select(Some(FaceId(n)));
        self.frame_selection();
        Ok(())
    }

    /// Selects a face of vertex `n`, opens the vertex in the inspector, and frames the face.
    pub fn go_to_vertex(&mut self, n: u32) -> Result<(), String> {
        let Some(doc) = &self.doc else {
            return Err("no mesh".into());
        };
        let vertices = doc.loaded.mesh.vertex_count();
        if n as usize >= vertices {
            let last = vertices.max(1) - 1;
            return Err(format!(
                "no vertex {n}: the vertices are numbered 0 to {last}"
            ));
        }
        let (_, out) = doc.topology.fan(VertexId(n));
        let Some(&h) = out.first() else {
            return Err(format!("vertex {n} is in no face"));
        };
        let face = doc.topology.face(HalfedgeId(h));
        self.select(Some(face));
        self.open_vertex = Some(VertexId(n));
        self.frame_selection();
        Ok(())
    }

    /// Frames the selected face and its neighbours (the whole mesh if nothing is selected).
    pub fn frame_selection(&mut self) {
        if let Some(v) = &mut self.viewport {
            match (&self.doc, self.selected) {
                (Some(doc), Some(f)) => v.focus_face(doc, f),
                _ => v.fit(),
            }
        }
    }

    /// The window title the app last asked for.
    pub fn title(&self) -> &str {
        &self.title
    }

    pub fn shading(&self) -> Option<Shading> {
        self.viewport.as_ref().map(|v| v.draw.shading)
    }

    /// What colours the faces now (`None` before the first mesh is on screen).
    pub fn colour(&self) -> Option<ColourMode> {
        self.viewport.as_ref().map(|v| v.draw.colour)
    }

    /// The file shown's place in the list opened together, as " (2 of 5)".
    fn place_in_list(&self) -> String {
        match &self.doc {
            Some(d) if self.files.len() > 1 => {
                self.files.position(&d.path).map_or(String::new(), |i| {
                    format!(" ({} of {})", i + 1, self.files.len())
                })
            }
            _ => String::new(),
        }
    }

    fn file_name(&self) -> String {
        self.doc.as_ref().map_or("no mesh".into(), |d| {
            d.path
                .file_name()
                .map_or(d.path.display().to_string(), |n| {
                    n.to_string_lossy().into_owned()
                })
        })
    }

    fn start_dialog(&mut self, purpose: DialogPurpose, ctx: &egui::Context) {
        let (tx, rx) = std::sync::mpsc::channel();
        let stem = self
            .doc
            .as_ref()
            .and_then(|d| d.path.file_stem())
            .map_or("mesh".to_string(), |s| s.to_string_lossy().into_owned());
        let ctx = ctx.clone();
        std::thread::spawn(move || {
            let d = rfd::FileDialog::new();
            let paths = match purpose {
                DialogPurpose::Open => d
                    .add_filter("meshes", &["obj", "gltf", "glb", "ply", "stl", "off"])
                    .pick_files()
                    .unwrap_or_default(),
                DialogPurpose::OpenFolder => d.pick_folder().into_iter().collect(),
                DialogPurpose::Export(what) => {
                    let suffix = match what {
                        Export::Screenshot => ".png",
                        Export::Ply => "-segmented.ply",
                        Export::FacesCsv => "-faces.csv",
                        Export::EdgesCsv => "-edges.csv",
                        Export::VerticesCsv => "-vertices.csv",
                        Export::PatchesCsv => "-patches.csv",
                    };
                    let path = d.set_file_name(format!("{stem}{suffix}")).save_file();
                    path.into_iter().collect()
                }
            };
            let _ = tx.send(paths);
            ctx.request_repaint();
        });
        self.dialog = Some(Dialog { purpose, rx });
    }

    fn poll_dialog(&mut self, ctx: &egui::Context) {
        let Some(d) = &self.dialog else { return };
        let Ok(paths) = d.rx.try_recv() else { return };
        let purpose = d.purpose;
        self.dialog = None;
        if !paths.is_empty() {
            self.finish_dialog(purpose, paths, ctx);
        }
    }

    /// Does what a file dialog was for, once it has paths.
    fn finish_dialog(&mut self, purpose: DialogPurpose, paths: Vec<PathBuf>, ctx: &egui::Context) {
        match purpose {
            DialogPurpose::Open | DialogPurpose::OpenFolder => {
                self.open_files(paths, Some(ctx.clone()));
            }
            DialogPurpose::Export(what) => {
                for path in paths {
                    if let Err(e) = self.export(what, &path) {
                        self.show_error(format!("{}: {e}", path.display()), None);
                    }
                }
            }
        }
    }

    /// Writes the open document (or the view) to `path`.
    pub fn export(&mut self, what: Export, path: &Path) -> std::io::Result<()> {
        if matches!(what, Export::Ply | Export::PatchesCsv) {
            self.wait_for_patches();
        }
        let Some(doc) = &self.doc else { return Ok(()) };
        let write = |f: &dyn Fn(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>| {
            let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
            f(&mut w)?;
            std::io::Write::flush(&mut w)
        };
        match what {
            Export::Screenshot => {
                let image = match (&self.viewport, &self.rs) {
                    (Some(v), Some(rs)) => v.screenshot(rs),
                    _ => None,
                };
                match image {
                    Some(i) => i.write_png(path),
                    None => Err(std::io::Error::other("no picture to save")),
                }
            }
            Export::Ply => write(&|w| {
                let s = &doc.segmentation;
                io::write_segmented_ply(&doc.loaded.mesh, &s.classes, &s.patch_of_face, w)
            }),
            Export::PatchesCsv => write(&|w| crate::tables::write_patches_csv(doc, w)),
            Export::FacesCsv => write(&|w| crate::tables::write_faces_csv(doc, w)),
            Export::EdgesCsv => write(&|w| crate::tables::write_edges_csv(doc, w)),
            Export::VerticesCsv => write(&|w| crate::tables::write_vertices_csv(doc, w)),
        }
    }

    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (k1, k2, k3, w, f, open, left, right) = ctx.input(|i| {
            (
                i.key_pressed(Key::Num1),
                i.key_pressed(Key::Num2),
                i.key_pressed(Key::Num3),
                i.key_pressed(Key::W),
                i.key_pressed(Key::F),
                i.modifiers.command && i.key_pressed(Key::O),
                i.key_pressed(Key::ArrowLeft),
                i.key_pressed(Key::ArrowRight),
            )
        });
        if ctx.input(|i| i.modifiers.command && i.key_pressed(Key::R)) {
            self.reload(Some(ctx.clone()));
        }
        // A focused widget (a slider) takes the arrow keys for itself.
        if ctx.memory(|m| m.focused().is_none()) {
            for (pressed, by) in [(left, -1), (right, 1)] {
                if pressed {
                    self.step_file(by, Some(ctx.clone()));
                }
            }
        }
        for (pressed, s) in [
            (k1, Shading::Flat),
            (k2, Shading::Gouraud),
            (k3, Shading::Phong),
        ] {
            if pressed {
                self.set_shading(s);
            }
        }
        if w {
            self.toggle_wireframe();
        }
        if f && ctx.input(|i| i.modifiers.shift) {
            self.frame_selection();
        } else if f && let Some(v) = &mut self.viewport {
            v.fit();
        }
        if open {
            self.start_dialog(DialogPurpose::Open, ctx);
        }
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…").clicked() {
                    self.start_dialog(DialogPurpose::Open, ui.ctx());
                    ui.close();
                }
                if ui
                    .button("Open folder…")
                    .on_hover_text(
                        "Every mesh file in a folder, to step through with the arrow keys",
                    )
                    .clicked()
                {
                    self.start_dialog(DialogPurpose::OpenFolder, ui.ctx());
                    ui.close();
                }
                let file = self.source.is_some();
                if ui
                    .add_enabled(file, egui::Button::new("Reload (Ctrl+R)"))
                    .clicked()
                {
                    self.reload(Some(ui.ctx().clone()));
                    ui.close();
                }
                let mut watch = self.prefs.watch;
                if ui
                    .checkbox(&mut watch, "Watch the file")
                    .on_hover_text("Reload the file whenever it changes on disk, keeping the view")
                    .changed()
                {
                    self.set_watch(watch);
                }
                let several = self.files.len() > 1;
                for (label, by) in [("Next file (Right)", 1), ("Previous file (Left)", -1)] {
                    if ui.add_enabled(several, egui::Button::new(label)).clicked() {
                        self.step_file(by, Some(ui.ctx().clone()));
                        ui.close();
                    }
                }
                ui.menu_button("Recent", |ui| {
                    let recent = self.prefs.recent.clone();
                    if recent.is_empty() {
                        ui.label("none yet");
                    }
                    for p in recent {
                        if ui.button(p.display().to_string()).clicked() {
                            self.open(p, Some(ui.ctx().clone()));
                            ui.close();
                        }
                    }
                });
                if ui.button("Default mesh").clicked() {
                    self.open_default(Some(ui.ctx().clone()));
                    ui.close();
                }
                ui.separator();
                let has = self.doc.is_some();
                for (label, purpose) in [
                    ("Screenshot as PNG…", Export::Screenshot),
                    ("Segmented mesh as PLY…", Export::Ply),
                    ("Faces CSV…", Export::FacesCsv),
                    ("Edges CSV…", Export::EdgesCsv),
                    ("Vertices CSV…", Export::VerticesCsv),
                    ("Patches CSV…", Export::PatchesCsv),
                ] {
                    if ui.add_enabled(has, egui::Button::new(label)).clicked() {
                        self.start_dialog(DialogPurpose::Export(purpose), ui.ctx());
                        ui.close();
                    }
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                for view in ViewAngle::ALL {
                    if ui.button(format!("{} view", view.name())).clicked() {
                        if let Some(v) = &mut self.viewport {
                            v.set_view(view);
                            v.fit();
                        }
                        ui.close();
                    }
                }
                ui.separator();
                let up = self.up_axis();
                for axis in UpAxis::ALL {
                    let label = format!("+{} up", axis.name().to_uppercase());
                    if ui.radio(up == Some(axis), label).clicked() {
                        self.set_up_axis(axis);
                        ui.close();
                    }
                }
                ui.separator();
                if ui.button("Fit (F)").clicked() {
                    if let Some(v) = &mut self.viewport {
                        v.fit();
                    }
                    ui.close();
                }
                let selected = self.selected.is_some();
                if ui
                    .add_enabled(selected, egui::Button::new("Frame the selection (Shift+F)"))
                    .clicked()
                {
                    self.frame_selection();
                    ui.close();
                }
                if ui.button("Reset view").clicked() {
                    if let Some(v) = &mut self.viewport {
                        v.reset();
                    }
                    ui.close();
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Mouse and keys").clicked() {
                    self.show_controls = true;
                    ui.close();
                }
            });
        });
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let current = self.shading();
            for (s, label) in [
                (Shading::Flat, "Flat (1)"),
                (Shading::Gouraud, "Gouraud (2)"),
                (Shading::Phong, "MVC-Phong (3)"),
            ] {
                if ui.selectable_label(current == Some(s), label).clicked() {
                    self.set_shading(s);
                }
            }
            ui.separator();
            let colour = self.viewport.as_ref().map(|v| v.draw.colour);
            for (c, label) in [
                (ColourMode::Class, "Classes"),
                (ColourMode::FaceCurvature, "Face curvature"),
                (ColourMode::VertexCurvature, "Vertex curvature"),
                (ColourMode::Plain, "Plain"),
                (ColourMode::HkClass, "HK classes"),
                (ColourMode::HkGaussian, "HK K"),
                (ColourMode::HkMean, "HK H"),
                (ColourMode::Patch, "Patches"),
            ] {
                let button = ui.selectable_label(colour == Some(c), label);
                let button = match c {
                    ColourMode::HkClass => button.on_hover_text(
                        "The comparison baseline (Besl and Jain): classes from the signs of the \
                         Gaussian and mean curvature, in the same colours",
                    ),
                    ColourMode::Patch => button.on_hover_text(
                        "Each patch (connected faces of one class) in a colour of its own",
                    ),
                    ColourMode::HkGaussian => button.on_hover_text(
                        "The HK baseline's Gaussian curvature (angle defect over the mixed \
                         area), averaged to faces",
                    ),
                    ColourMode::HkMean => button.on_hover_text(
                        "The HK baseline's mean curvature (cotangent Laplacian), averaged to \
                         faces",
                    ),
                    _ => button,
                };
                if button.clicked() {
                    self.set_colour(c);
                }
            }
            ui.separator();
            let mut wire = self.viewport.as_ref().is_some_and(|v| v.draw.wireframe);
            if ui.checkbox(&mut wire, "Wireframe (W)").changed() {
                self.toggle_wireframe();
            }
            let mut signs = self.prefs.edge_signs;
            if ui
                .checkbox(&mut signs, "Edge signs")
                .on_hover_text("Colour every edge by the sign of its cross curvature")
                .changed()
            {
                self.prefs.edge_signs = signs;
                if let Some(v) = &mut self.viewport {
                    v.draw.edge_colouring = if signs {
                        EdgeColouring::Sign
                    } else {
                        EdgeColouring::Plain
                    };
                    v.draw.wireframe |= signs;
                    v.invalidate();
                }
            }
        });
    }

    fn lighting(&mut self, ui: &mut egui::Ui) {
        let Some(v) = &mut self.viewport else { return };
        let l = &mut v.draw.lighting;
        let mut changed = false;
        changed |= ui
            .add(egui::Slider::new(&mut l.ambient, 0.0..=1.0).text("ambient"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut l.diffuse, 0.0..=1.0).text("diffuse"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut l.specular, 0.0..=1.0).text("specular"))
            .changed();
        changed |= ui
            .add(
                egui::Slider::new(&mut l.shininess, 1.0..=256.0)
                    .logarithmic(true)
                    .text("shininess"),
            )
            .changed();
        if changed {
            (
                self.prefs.ambient,
                self.prefs.diffuse,
                self.prefs.specular,
                self.prefs.shininess,
            ) = (l.ambient, l.diffuse, l.specular, l.shininess);
            v.invalidate();
        }
    }

    fn left_panel(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            if self.files.len() > 1 {
                egui::CollapsingHeader::new("Files")
                    .default_open(true)
                    .show(ui, |ui| {
                        let shown = self.doc.as_ref().map(|d| d.path.as_path());
                        if let Some(i) = panels::files::ui(ui, &self.files, shown) {
                            self.open_listed(i, Some(ui.ctx().clone()));
                        }
                    });
            }
            egui::CollapsingHeader::new("Mesh")
                .default_open(true)
                .show(ui, |ui| {
                    if let Some(doc) = &self.doc
                        && panels::mesh::ui(ui, doc, self.flipped, self.figures.surface_area)
                    {
                        self.flipped = !self.flipped;
                        self.flip(ui.ctx());
                    }
                });
            egui::CollapsingHeader::new("Analysis")
                .default_open(true)
                .show(ui, |ui| {
                    let mut tau = self.tau;
                    let mut settings = self.settings;
                    let mut hk = self.prefs.hk_thresholds;
                    let pending = self.patches.is_some();
                    let changes = panels::analysis::ui(
                        ui,
                        &mut settings,
                        &mut tau,
                        &mut hk,
                        self.doc.as_ref(),
                        &self.figures,
                        pending,
                    );
                    if changes.tau {
                        self.set_tau(tau);
                    }
                    if changes.hk_thresholds {
                        self.set_hk_thresholds(hk);
                    }
                    if changes.settings {
                        self.settings = settings;
                        self.prefs.normals = settings.normals.name().into();
                        self.prefs.curvature = settings.curvature.name().into();
                        self.reanalyse(ui.ctx());
                    }
                });
            egui::CollapsingHeader::new("Lighting").show(ui, |ui| self.lighting(ui));
        });
    }

    fn right_panel(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            egui::CollapsingHeader::new("Inspector")
                .default_open(true)
                .show(ui, |ui| {
                    self.go_to(ui);
                    match (&self.doc, self.selected) {
                        (Some(doc), Some(face)) => {
                            let patch = self.selected_patch;
                            let open = self.open_vertex.take();
                            if let Some(next) = panels::inspector::ui(ui, doc, face, patch, open) {
                                self.select(Some(next));
                            }
                        }
                        _ => {
                            ui.label("Click a face to read its edges' curvatures.");
                        }
                    }
                });
            egui::CollapsingHeader::new("Largest patches")
                .default_open(true)
                .show(ui, |ui| {
                    if let Some(doc) = &self.doc {
                        let count = doc.segmentation.patch_count;
                        let largest = self.largest_patches.as_deref();
                        let area = self.figures.surface_area;
                        if let Some(face) = panels::patches::ui(ui, count, largest, area) {
                            self.select(Some(face));
                        }
                    }
                });
            egui::CollapsingHeader::new("Histograms")
                .default_open(true)
                .show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.checkbox(&mut self.prefs.log_counts, "log counts");
                        ui.checkbox(&mut self.prefs.log_x, "log x")
                            .on_hover_text("Symmetric log axis: linear near 0, log in the tails");
                    });
                    // Taken out while drawn, since dragging a line changes the app; τ and the
                    // colour range leave the histograms as they are.
                    let Some(h) = self.histograms.take() else {
                        return;
                    };
                    let (log, log_x) = (self.prefs.log_counts, self.prefs.log_x);
                    let tau_colour = egui::Color32::from_rgb(250, 200, 60);
                    if let Some(t) = h.edges.ui(ui, log, log_x, Some((self.tau, tau_colour))) {
                        self.set_tau(t);
                    }
                    h.vertices.ui(ui, log, log_x, None);
                    let range = self.current_range();
                    let range_colour = egui::Color32::from_rgb(120, 200, 255);
                    // HK's K and H have no histogram; their range is not a face curvature.
                    let hk = matches!(
                        self.colour(),
                        Some(ColourMode::HkGaussian | ColourMode::HkMean)
                    );
                    let marker = (!hk).then_some((range, range_colour));
                    if let Some(r) = h.faces.ui(ui, log, log_x, marker) {
                        self.set_range(Some(r));
                    }
                    ui.horizontal(|ui| {
                        let mut r = range;
                        if ui
                            .add(
                                egui::DragValue::new(&mut r)
                                    .speed(range * 0.01)
                                    .range(1e-12..=f64::MAX),
                            )
                            .on_hover_text("Half-range of the colour map")
                            .changed()
                        {
                            self.set_range(Some(r));
                        }
                        if ui.button("auto range").clicked() {
                            self.set_range(None);
                        }
                    });
                    self.histograms = Some(h);
                });
        });
    }

    /// The inspector's "go to" fields: a face or a vertex by number (as the CSV tables count
    /// them), selected and framed.
    fn go_to(&mut self, ui: &mut egui::Ui) {
        let Some(doc) = &self.doc else { return };
        let (faces, vertices) = (
            doc.report.faces as u32,
            doc.loaded.mesh.vertex_count() as u32,
        );
        let mut result = None;
        ui.horizontal(|ui| {
            let face = egui::DragValue::new(&mut self.goto_face).range(0..=faces.saturating_sub(1));
            ui.add(face);
            if ui.button("go to face").clicked() {
                result = Some(self.go_to_face(self.goto_face));
            }
            let vertex =
                egui::DragValue::new(&mut self.goto_vertex).range(0..=vertices.saturating_sub(1));
            ui.add(vertex);
            if ui.button("go to vertex").clicked() {
                result = Some(self.go_to_vertex(self.goto_vertex));
            }
        });
        if let Some(r) = result {
            self.goto_error = r.err();
        }
        if let Some(e) = &self.goto_error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
    }

    /// The colour map's half-range: the user's, or the data's robust one for the colour mode.
    fn current_range(&self) -> f64 {
        let mode = self.colour().unwrap_or(ColourMode::FaceCurvature);
        let i = MAP_MODES.iter().position(|&m| m == mode).unwrap_or(0);
        self.range.unwrap_or(self.figures.ranges[i])
    }

    fn set_range(&mut self, range: Option<f64>) {
        self.range = range.filter(|r| *r > 0.0 && r.is_finite());
        self.apply_range();
    }

    /// Hands the current range to the view.
    fn apply_range(&mut self) {
        let r = self.current_range();
        if let Some(v) = &mut self.viewport {
            v.draw.range = r;
            v.invalidate();
        }
    }

    fn status(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if let Some(job) = &self.job {
                let (fraction, stage) = job.progress();
                let what = match &job.kind {
                    JobKind::Open(p) => format!("opening {}", p.display()),
                    JobKind::Reanalyse => "analysing".to_string(),
                };
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .text(format!("{what}: {stage}"))
                        .desired_width(320.0),
                );
                if ui.button("Cancel").clicked() {
                    job.cancel();
                }
            }
            if let Some(doc) = &self.doc {
                ui.label(format!(
                    "{}: {} vertices, {} faces",
                    self.file_name(),
                    doc.report.vertices,
                    doc.report.faces
                ));
            }
            if let (Some(doc), Some(v)) = (&self.doc, &self.viewport)
                && let Some(f) = v.hovered
                && f.idx() < doc.segmentation.classes.len()
            {
                ui.label(format!(
                    "under the pointer: face {} ({})",
                    f.0,
                    doc.segmentation.classes[f.idx()].name()
                ));
            }
        });
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        let (Some(v), Some(rs)) = (&mut self.viewport, &self.rs) else {
            ui.centered_and_justified(|ui| ui.label("No GPU adapter: the 3D view is unavailable."));
            return;
        };
        let events = v.ui(ui, rs);
        let rect = ui.min_rect();
        if let (Some(doc), Some(f), Some(response)) = (&self.doc, v.hovered, &events.response)
            && f.idx() < doc.segmentation.classes.len()
        {
            let class = doc.segmentation.classes[f.idx()].name();
            let k = panels::value_or(doc.analysis.face_curvature.get(f.idx()), "no defined edge");
            let text = match v.draw.colour {
                ColourMode::HkClass => {
                    let hk = doc.analysis.hk.class_of(f, 0.0, 0.0).name();
                    format!("face {}: HK {hk} (paper's method: {class})", f.0)
                }
                ColourMode::HkGaussian | ColourMode::HkMean => {
                    let hk = &doc.analysis.hk;
                    let k = panels::value_or(hk.face_gaussian.get(f.idx()), "no interior vertex");
                    let h = panels::value_or(hk.face_mean.get(f.idx()), "no interior vertex");
                    format!("face {}: K {k}, H {h}", f.0)
                }
                ColourMode::Patch if self.patches.is_none() => {
                    let patch = doc.segmentation.patch_of_face[f.idx()];
                    format!("face {}: patch {patch}, {class}", f.0)
                }
                _ => format!("face {}: {class}, curvature {k}", f.0),
            };
            response.clone().on_hover_text_at_pointer(text);
        }
        self.legend(ui, rect);
        if let Some(clicked) = events.clicked {
            self.select(clicked);
        }
        if ui.input(|i| !i.raw.hovered_files.is_empty()) {
            let p = ui.painter();
            p.rect_filled(rect, 0.0, egui::Color32::from_black_alpha(150));
            p.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "drop to open",
                egui::FontId::proportional(28.0),
                egui::Color32::WHITE,
            );
        }
    }

    /// The class colours, or the colour map with its range, in the view's corner.
    fn legend(&self, ui: &egui::Ui, rect: egui::Rect) {
        let Some(v) = &self.viewport else { return };
        let p = ui.painter();
        let origin = rect.left_bottom() + egui::vec2(10.0, -10.0);
        let font = egui::FontId::proportional(13.0);
        match v.draw.colour {
            ColourMode::Class | ColourMode::HkClass => {
                if v.draw.colour == ColourMode::HkClass {
                    let y = origin.y - 18.0 * (Class::ALL.len() + 1) as f32;
                    p.text(
                        egui::pos2(origin.x, y + 7.0),
                        egui::Align2::LEFT_CENTER,
                        "HK baseline (signs of K and H)",
                        font.clone(),
                        egui::Color32::WHITE,
                    );
                }
                for (i, c) in Class::ALL.iter().enumerate() {
                    let y = origin.y - 18.0 * (Class::ALL.len() - i) as f32;
                    let r =
                        egui::Rect::from_min_size(egui::pos2(origin.x, y), egui::vec2(14.0, 14.0));
                    p.rect_filled(r, 2.0, panels::class_colour(*c));
                    p.text(
                        r.right_center() + egui::vec2(6.0, 0.0),
                        egui::Align2::LEFT_CENTER,
                        c.name(),
                        font.clone(),
                        egui::Color32::WHITE,
                    );
                }
            }
            ColourMode::FaceCurvature
            | ColourMode::VertexCurvature
            | ColourMode::HkGaussian
            | ColourMode::HkMean => {
                let (w, h) = (160.0, 12.0);
                let title = match v.draw.colour {
                    ColourMode::FaceCurvature => "face curvature",
                    ColourMode::VertexCurvature => "vertex mean sectional curvature",
                    ColourMode::HkGaussian => "HK Gaussian curvature K",
                    _ => "HK mean curvature H",
                };
                p.text(
                    egui::pos2(origin.x, origin.y - h - 22.0),
                    egui::Align2::LEFT_BOTTOM,
                    title,
                    font.clone(),
                    egui::Color32::WHITE,
                );
                for i in 0..32 {
                    let t = -1.0 + 2.0 * (i as f64 + 0.5) / 32.0;
                    let [r, g, b] =
                        crate::render::colormap::diverging(t, 1.0).map(|x| (x * 255.0) as u8);
                    let x = origin.x + w * i as f32 / 32.0;
                    p.rect_filled(
                        egui::Rect::from_min_size(
                            egui::pos2(x, origin.y - h),
                            egui::vec2(w / 32.0 + 0.5, h),
                        ),
                        0.0,
                        egui::Color32::from_rgb(r, g, b),
                    );
                }
                let range = v.draw.range;
                for (x, label) in [
                    (0.0, format!("{:.3}", -range)),
                    (w * 0.5, "0".into()),
                    (w, format!("{range:.3}")),
                ] {
                    p.text(
                        egui::pos2(origin.x + x, origin.y - h - 4.0),
                        egui::Align2::CENTER_BOTTOM,
                        label,
                        font.clone(),
                        egui::Color32::WHITE,
                    );
                }
            }
            ColourMode::Patch => {
                let text = match (&self.doc, &self.patches) {
                    (_, Some(_)) => "counting the patches of the new τ…".to_string(),
                    (Some(doc), None) => {
                        let n = doc.segmentation.patch_count;
                        let s = if n == 1 { "" } else { "es" };
                        format!("{n} patch{s}, each in a colour of its own")
                    }
                    (None, None) => String::new(),
                };
                p.text(
                    origin,
                    egui::Align2::LEFT_BOTTOM,
                    text,
                    font,
                    egui::Color32::WHITE,
                );
            }
            ColourMode::Plain => {}
        }
    }

    /// Shows `msg` in the error window, offering to open `retry` with its collapsed facets
    /// dropped if given.
    fn show_error(&mut self, msg: String, retry: Option<PathBuf>) {
        self.error = Some(msg);
        self.retry_dropping = retry;
    }

    fn error_window(&mut self, ctx: &egui::Context) {
        let Some(msg) = self.error.clone() else {
            return;
        };
        let mut open = true;
        let (mut dismiss, mut retry) = (false, false);
        egui::Window::new("Could not open the file")
            .collapsible(false)
            .resizable(false)
            .open(&mut open)
            .anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 60.0))
            .show(ctx, |ui| {
                ui.label(&msg);
                ui.horizontal(|ui| {
                    dismiss = ui.button("OK").clicked();
                    if self.retry_dropping.is_some() {
                        retry = ui
                            .button("Open without such facets")
                            .on_hover_text(
                                "Leave out every facet with two corners at the same position; \
                                 the mesh panel counts them",
                            )
                            .clicked();
                    }
                });
            });
        if retry && let Some(p) = self.retry_dropping.take() {
            let options = LoadOptions {
                drop_collapsed: true,
            };
            self.open_with(p, options, Some(ctx.clone()));
        }
        if !open || dismiss || retry {
            self.error = None;
            self.retry_dropping = None;
        }
    }

    fn controls_window(&mut self, ctx: &egui::Context) {
        let mut open = self.show_controls;
        egui::Window::new("Mouse and keys")
            .open(&mut open)
            .show(ctx, |ui| {
                for (k, what) in CONTROLS {
                    ui.horizontal(|ui| {
                        ui.strong(*k);
                        ui.label(*what);
                    });
                }
            });
        self.show_controls = open;
    }
}

/// The viewer's controls, as the Help window and the README list them.
pub const CONTROLS: &[(&str, &str)] = &[
    ("left drag", "orbit"),
    ("right or middle drag, Shift + left drag", "pan"),
    ("wheel", "zoom toward the cursor"),
    ("double-click, F", "fit the mesh"),
    ("Shift+F", "frame the selected face"),
    (
        "click",
        "pick a face: highlight it and show it in the inspector",
    ),
    ("1 / 2 / 3", "flat / Gouraud / MVC-Phong shading"),
    ("W", "wireframe"),
    (
        "Left / Right",
        "previous / next file, of several opened together",
    ),
    ("Ctrl+O", "open files"),
    ("Ctrl+R", "reload the file"),
    ("drop files or a folder", "open them"),
];

impl eframe::App for MeshsegApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_job();
        self.poll_patches();
        self.poll_dialog(&ctx);
        let dropped: Vec<PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if !dropped.is_empty() {
            self.open_files(dropped, Some(ctx.clone()));
        }
        self.keys(&ctx);
        self.watch(&ctx);
        let title = format!("meshseg — {}{}", self.file_name(), self.place_in_list());
        if title != self.title {
            ui.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }

        egui::Panel::top("menu").show(ui, |ui| {
            self.menu(ui);
            self.toolbar(ui);
        });
        egui::Panel::bottom("status").show(ui, |ui| self.status(ui));
        egui::Panel::left("left")
            .resizable(true)
            .default_size(290.0)
            .show(ui, |ui| self.left_panel(ui));
        egui::Panel::right("right")
            .resizable(true)
            .default_size(360.0)
            .show(ui, |ui| self.right_panel(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));
        self.error_window(&ctx);
        self.controls_window(&ctx);
        if self.job.is_some() || self.patches.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        } else if self.prefs.watch && self.source.is_some() {
            ctx.request_repaint_after(WATCH_EVERY);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.prefs);
    }
}

/// Opens the viewer window on the first of `paths` (or the default mesh) and runs until it
/// closes.
pub fn run(paths: Vec<PathBuf>) -> eframe::Result {
    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("meshseg")
            .with_inner_size([1400.0, 900.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(c) = &mut options.wgpu_options.wgpu_setup {
        c.device_descriptor =
            std::sync::Arc::new(
                |adapter: &eframe::wgpu::Adapter| eframe::wgpu::DeviceDescriptor {
                    label: Some("meshseg"),
                    required_limits: crate::render::gpu::required_limits(adapter),
                    ..Default::default()
                },
            );
    }
    eframe::run_native(
        "meshseg",
        options,
        Box::new(move |cc| Ok(Box::new(MeshsegApp::new(cc, paths)))),
    )
}
