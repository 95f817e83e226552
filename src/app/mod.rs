//! The viewer: an eframe app on top of the renderer. It opens files by argument, drop or dialog
//! (loading off the UI thread, with progress and cancel; several files or a folder to step
//! through), shows the segmentation, lets the user tune the threshold and methods, and reads any
//! face's edge curvatures by clicking it.

mod controls;
pub mod files;
pub mod jobs;
mod opening;
mod overlay;
pub mod panels;
mod saving;
pub mod viewport;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Receiver;

use eframe::egui;
use eframe::egui_wgpu::RenderState;
use serde::{Deserialize, Serialize};

use crate::analysis::{CurvatureMethod, NormalMethod, Settings};
use crate::io::LoadOptions;
use crate::mesh::{FaceId, HalfedgeId, VertexId};
use crate::pipeline::Document;
use crate::render::{ColourMode, EdgeColouring, Lighting, Shading, UpAxis};
pub use controls::CONTROLS;
use files::FileList;
use jobs::{Job, Outcome, Request, Source};
use opening::{Dialog, WATCH_EVERY};
pub use opening::{DialogPurpose, Export, FilePicker, Lister, Stamp, Stamper, stamp};
use panels::histograms::Histograms;
use viewport::Viewport;

/// The default mesh, our own: every class of the paper's method on one surface
/// (`meshseg generate showcase --faces 20000`).
pub const DEFAULT_MESH: &[u8] = include_bytes!("../../assets/default.obj");
pub const DEFAULT_NAME: &str = "default.obj";

/// The inspector's "go to" fields' hover texts (and names, to a screen reader).
pub const GOTO_FACE: &str = "A face by number, 0-based as the CSV tables count them";
pub const GOTO_VERTEX: &str = "A vertex by number, 0-based as the CSV tables count them";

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

/// Figures of the open document that the panels and the view use every frame, computed when
/// the document (or, for the area shares, τ) changes rather than once a frame.
pub struct Figures {
    /// The largest |edge curvature|: the τ slider's end.
    pub max_kappa: f64,
    /// Share of the area in each class.
    pub area_shares: [f64; 5],
    /// The faces' total area, for the Mesh panel.
    pub surface_area: f64,
    /// Vertices whose normal fell back to another method, for the Mesh panel.
    pub normal_fallbacks: usize,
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
            normal_fallbacks: 0,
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
            normal_fallbacks: a.normals.fallback_total(),
            ranges: MAP_MODES.map(range),
        }
    }
}

/// Runs `work` on `pool`, or on the global pool without one.
fn on_ui_pool<R: Send>(pool: &Option<rayon::ThreadPool>, work: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// The τ some patches were counted for, with their labels per face and their count.
type PatchesOf = (f64, (Vec<u32>, usize));

pub struct MeshsegApp {
    pub doc: Option<Document>,
    pub job: Option<Job>,
    /// The files opened together, stepped through with the arrow keys.
    files: FileList,
    /// The list that an open of other files replaced, where it holds the mesh shown, until a
    /// file of theirs has opened or failed or another mesh is shown: a cancel before then puts
    /// it back.
    replaced_files: Option<FileList>,
    rs: Option<RenderState>,
    pub viewport: Option<Viewport>,
    /// Why the view shows no mesh: no device that can draw, or a mesh too large for it.
    pub view_error: Option<String>,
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
    /// A vertex looked up by number, listed in the inspector while its face is selected, and
    /// whether its entry is still to be opened (once).
    looked_up: Option<(VertexId, bool)>,
    /// The largest patches by area, summarised once per segmentation; `None` while a new τ's
    /// patches are counted.
    largest_patches: Option<Vec<(u32, crate::analysis::patches::PatchSummary)>>,
    pub error: Option<String>,
    error_title: &'static str,
    /// The parts of `error`, one per line.
    error_parts: Vec<opening::ErrorPart>,
    /// The file behind `error` opens, as this asks, with its collapsed facets dropped.
    retry_dropping: Option<Request>,
    pub prefs: Prefs,
    histograms: Option<Histograms>,
    figures: Figures,
    /// The colour map's half-ranges the user set, one per unit: curvature's (1/length) and
    /// Gaussian curvature's (1/length²), so that each is kept while the other is shown. `None`
    /// follows the data (robust percentile).
    ranges: [Option<f64>; 2],
    title: String,
    /// The pixels per point the window's largest size was last asked for at.
    max_size_at: Option<f32>,
    dialog: Option<Dialog>,
    picker: FilePicker,
    /// The patches of a new τ, counted on another thread.
    patches: Option<Receiver<PatchesOf>>,
    /// Where the patches are counted: one thread of its own, so the union-find's parallel loop
    /// takes no worker of the global pool from the frame being drawn meanwhile. `None` if the
    /// thread could not be started; then each count gets a plain thread.
    patch_pool: Option<rayon::ThreadPool>,
    /// Bumped by each new τ: a queued count for an older τ is skipped.
    patch_generation: Arc<AtomicU64>,
    /// Where the UI thread's parallel work runs (a new τ's classes, a document's panels and
    /// GPU buffers): workers of its own, since on the global pool that work would wait
    /// behind a background job's stage. `None` if they could not be started.
    ui_pool: Option<rayon::ThreadPool>,
    /// How many jobs may work at once, a cancelled one still loading among them: those that
    /// read a file, and the others.
    turns: [Arc<jobs::Turns>; 2],
    /// The file last opened, with how it was loaded and its stamp then: what Reload and the
    /// watch read again. `None` for the default mesh.
    source: Option<(PathBuf, LoadOptions, Option<Stamp>)>,
    /// When the watched file was last looked at.
    watched_at: std::time::Instant,
    /// The watch's look on its way.
    look: Option<opening::Look>,
    /// Looks at files no longer shown that had not answered: taken up again, rather than
    /// another started, when such a file is shown again, so that a stalled share holds at
    /// most one thread per file.
    left_looks: Vec<opening::Look>,
    /// How the watch and an open look at a file.
    stamper: opening::Stamper,
    /// How an open lists its paths, and a listing that had not finished when it returned.
    lister: opening::Lister,
    listing: Option<opening::Listing>,
    /// The stamp the watch saw last, where it differs from `source`'s: the file is reloaded
    /// once it keeps a new stamp from one look to the next.
    settling: Option<Stamp>,
    /// The stamp of the file shown as it was when reading it again failed or was cancelled: the
    /// watch leaves it until it changes once more, rather than reading the same broken file
    /// every second, or the one the user stopped.
    passed_over: Option<Stamp>,
    /// A read of the file shown was stopped before its job had stamped the file: the watch's
    /// next look gives the stamp to pass over.
    pass_over_next_look: bool,
    /// Where the tables and the segmented mesh are written.
    writer: saving::Writer,
    show_controls: bool,
    show_about: bool,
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
        let (mut viewport, view_error) = match rs.as_ref().map(Viewport::new) {
            Some(Ok(v)) => (Some(v), None),
            Some(Err(e)) => (None, Some(format!("The 3D view is unavailable: {e}"))),
            None => (None, None),
        };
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
            replaced_files: None,
            rs,
            viewport,
            view_error,
            settings,
            tau: prefs.tau.max(0.0),
            selected: None,
            selected_patch: None,
            goto_face: 0,
            goto_vertex: 0,
            goto_error: None,
            looked_up: None,
            largest_patches: None,
            error: None,
            error_title: opening::OPEN_FAILED,
            error_parts: Vec::new(),
            retry_dropping: None,
            prefs,
            histograms: None,
            figures: Figures::default(),
            ranges: [None; 2],
            title: String::new(),
            max_size_at: None,
            dialog: None,
            picker: opening::native_picker(),
            patches: None,
            patch_pool: rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "meshseg-patches".into())
                .build()
                .ok(),
            patch_generation: Arc::default(),
            ui_pool: rayon::ThreadPoolBuilder::new()
                .thread_name(|i| format!("meshseg-ui-{i}"))
                .build()
                .ok(),
            turns: Default::default(),
            source: None,
            passed_over: None,
            pass_over_next_look: false,
            watched_at: std::time::Instant::now(),
            look: None,
            left_looks: Vec::new(),
            stamper: Arc::new(opening::stamp),
            lister: Arc::new(crate::io::expand_folders),
            listing: None,
            settling: None,
            writer: saving::Writer::new(),
            show_controls: false,
            show_about: false,
        };
        let ctx = Some(cc.egui_ctx.clone());
        if paths.is_empty() {
            app.open_default(ctx);
        } else {
            app.open_files(paths, ctx);
        }
        app
    }

    /// What is on its way to the screen: the running job's request, or else the document
    /// shown as it is.
    fn pending(&self) -> Option<Request> {
        let running = self.job.as_ref().map(|j| j.request.clone());
        running.or_else(|| self.doc.as_ref().map(Request::shown))
    }

    /// Starts a job for `request` in place of any running one; none where the document shown
    /// already is what it asks for.
    fn start(&mut self, request: Request, ctx: Option<egui::Context>) {
        if let Some(job) = self.job.take() {
            job.cancel();
        }
        if !self
            .doc
            .as_ref()
            .is_some_and(|d| Request::shown(d) == request)
        {
            let turns = match request.source {
                Source::File { .. } => self.turns[0].clone(),
                _ => self.turns[1].clone(),
            };
            let stamper = Arc::clone(&self.stamper);
            self.job = Job::start(request, self.doc.as_ref(), self.tau, ctx, turns, stamper);
        }
    }

    /// New methods: recomputes in the background (the old result stays shown); a file still
    /// loading loads on with them.
    pub fn set_settings(&mut self, settings: Settings, ctx: &egui::Context) {
        self.keep_settings(settings);
        if let Some(request) = self.pending() {
            self.start(
                Request {
                    settings,
                    ..request
                },
                Some(ctx.clone()),
            );
        }
    }

    /// The methods the controls show, what new files are analysed with, and what is saved.
    fn keep_settings(&mut self, settings: Settings) {
        self.settings = settings;
        self.prefs.normals = settings.normals.name().into();
        self.prefs.curvature = settings.curvature.name().into();
    }

    /// Reverses every face of what is shown, or of what is on its way, and analyses it.
    pub fn flip(&mut self, ctx: &egui::Context) {
        if let Some(request) = self.pending() {
            let flipped = !request.flipped;
            self.start(Request { flipped, ..request }, Some(ctx.clone()));
        }
    }

    /// Stops the job on its way at once: the mesh shown stays, and the controls go back to the
    /// methods it was analysed with, so a change made next applies to it, not to what was
    /// stopped (the job itself ends at its next stage, unheard).
    pub fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            job.cancel();
            if let Some(doc) = &self.doc {
                self.keep_settings(doc.analysis.settings);
            }
            // The arrow keys step from the file shown, not from the one cancelled, in the
            // list that holds it.
            if self.files.shown().is_none()
                && let Some(files) = self.replaced_files.take()
            {
                self.files = files;
            }
            if let Some(i) = self.files.shown() {
                self.files.go_to(i);
            }
            self.pass_over(&job.request.source);
        }
    }

    /// Leaves the file shown, read again from `source` without success, to the watch's next
    /// change of it.
    fn pass_over(&mut self, source: &Source) {
        if let Source::File { path, stamp, .. } = source
            && self
                .source
                .as_ref()
                .is_some_and(|(shown, ..)| shown == path)
        {
            // A job cancelled before it stamped the file (waiting for a turn, or on a stalled
            // share) leaves the stamp to the watch's next look.
            self.passed_over = stamp.get();
            self.pass_over_next_look = !stamp.taken();
        }
    }

    /// Takes a finished job's result.
    fn poll_job(&mut self) {
        let Some(job) = &self.job else { return };
        let Some(out) = job.poll() else { return };
        let request = job.request.clone();
        self.job = None;
        if matches!(request.source, Source::File { .. }) {
            let replaced = self.replaced_files.take();
            // A file opened alone that fails leaves the list that holds the mesh shown, as a
            // cancel does (the error names the file): a missing Recent entry, or a broken file
            // dropped, did away with the folder being stepped through.
            if !matches!(out, Outcome::Done(_))
                && self.files.len() == 1
                && self.files.shown().is_none()
                && let Some(files) = replaced
            {
                self.files = files;
                if let Some(i) = self.files.shown() {
                    self.files.go_to(i);
                }
            }
        }
        let collapsed = matches!(out, Outcome::FailedOnCollapsed(_));
        let gone = matches!(out, Outcome::FailedGone(_));
        if !matches!(out, Outcome::Done(_))
            && let Some(doc) = &self.doc
        {
            // The controls go back to what the mesh shown was analysed with.
            self.keep_settings(doc.analysis.settings);
        }
        match out {
            Outcome::Done(doc) => {
                // An analysis has succeeded: an earlier failure of one is over.
                self.clear_errors_titled(opening::ANALYSIS_FAILED);
                // What Reload and the watch read again: the file now shown.
                match request.source {
                    Source::File {
                        path,
                        options,
                        stamp,
                    } => {
                        // A file newly shown from outside the list (the retry of a lone file
                        // whose failure left the list as it was) becomes the list; the file
                        // shown read again (Reload, the watch) leaves it.
                        let shown = self.doc.as_ref().is_some_and(|d| d.path == path);
                        if !shown && self.files.position(&path).is_none() {
                            self.files = files::FileList::new(vec![path.clone()]);
                        }
                        self.files.set_error(&path, None);
                        self.clear_error_about(&path);
                        self.remember(path.clone());
                        self.source = Some((path, options, stamp.get()));
                        self.passed_over = None;
                        self.pass_over_next_look = false;
                    }
                    Source::Default => self.source = None,
                    Source::Shown => {}
                }
                self.install(*doc, !request.keep_view);
            }
            Outcome::Failed(msg) | Outcome::FailedOnCollapsed(msg) | Outcome::FailedGone(msg) => {
                if let Source::File { path, .. } = &request.source {
                    self.files.set_error(path, Some(msg.clone()));
                    // A file gone since it was remembered leaves File > Recent, once its open
                    // has failed (asked before, a path on a dead drive would hang the menu).
                    if gone {
                        self.prefs.recent.retain(|p| p != path);
                    }
                }
                self.pass_over(&request.source);
                let file = match &request.source {
                    Source::File { path, .. } => Some(path.clone()),
                    _ => None,
                };
                let (title, retry) = match request.source {
                    Source::File { .. } => (opening::OPEN_FAILED, collapsed.then_some(request)),
                    Source::Default => (opening::OPEN_FAILED, None),
                    Source::Shown => (opening::ANALYSIS_FAILED, None),
                };
                self.show_error_about(title, msg, retry, file);
            }
            Outcome::Cancelled => {}
        }
    }

    fn install(&mut self, mut doc: Document, fit: bool) {
        // The list replaced held the mesh shown until now.
        self.replaced_files = None;
        let thresholds = self.prefs.hk_thresholds;
        on_ui_pool(&self.ui_pool, || doc.set_hk_thresholds(thresholds));
        // Patches still being counted are the old document's.
        self.patch_generation.fetch_add(1, Ordering::Relaxed);
        self.patches = None;
        // The last "go to" was about the old mesh.
        self.goto_error = None;
        // A reloaded file may have fewer faces than the one it replaces.
        if fit || self.selected.is_some_and(|f| f.idx() >= doc.report.faces) {
            self.selected = None;
        }
        // A range set on one mesh carries to the next (a folder of scans in one unit), but not
        // to a mesh of another size, where curvatures scale by its inverse.
        let size = |d: &Document| d.report.bounding_box.diagonal();
        if let Some(old) = &self.doc {
            let ratio = size(&doc) / size(old);
            if !(0.1..=10.0).contains(&ratio) {
                self.ranges = [None; 2];
            }
        }
        // The GPU buffers and the panels' figures side by side: at 1M faces, 130 ms where one
        // after the other took 230.
        let (viewport, rs, selected) = (&mut self.viewport, &self.rs, self.selected);
        let (shown, (histograms, figures)) = on_ui_pool(&self.ui_pool, || {
            rayon::join(
                || {
                    let (v, rs) = (viewport.as_mut()?, rs.as_ref()?);
                    let shown = v.set_document(rs, &doc, fit);
                    if let (Ok(()), Some(f)) = (&shown, selected) {
                        v.select(rs, &doc, Some(f));
                    }
                    Some(shown)
                },
                || rayon::join(|| Histograms::new(&doc), || Figures::new(&doc)),
            )
        });
        (self.histograms, self.figures) = (Some(histograms), figures);
        // The panels have the mesh even where the view cannot draw it. Without a view, the
        // reason there is none stays.
        if let Some(shown) = shown {
            self.view_error = shown
                .err()
                .map(|e| format!("The view cannot draw this mesh: {e}"));
        }
        self.files.set_shown(&doc.path);
        let tau = doc.segmentation.tau;
        self.doc = Some(doc);
        self.summarise_patches();
        self.apply_range();
        // τ moved while the job ran: classified again as a new τ is, its patches counted aside.
        if tau != self.tau {
            self.set_tau(self.tau);
        }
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

    /// A new threshold: reclassify (no curvature is recomputed) and recolour.
    pub fn set_tau(&mut self, tau: f64) {
        self.tau = tau.max(0.0);
        self.prefs.tau = self.tau;
        let pool = &self.ui_pool;
        if let Some(doc) = &mut self.doc {
            let tau = self.tau;
            let patches = on_ui_pool(pool, || doc.set_tau_deferring_patches(tau));
            let (tx, rx) = std::sync::mpsc::channel();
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
                on_ui_pool(pool, || v.recolour(rs, doc));
            }
        }
    }

    /// New thresholds `[εK, εH]` for the HK baseline: its classes, counts and colours follow.
    pub fn set_hk_thresholds(&mut self, thresholds: [f64; 2]) {
        self.prefs.hk_thresholds = thresholds.map(|t| t.max(0.0));
        let (pool, thresholds) = (&self.ui_pool, self.prefs.hk_thresholds);
        if let Some(doc) = &mut self.doc {
            on_ui_pool(pool, || doc.set_hk_thresholds(thresholds));
            if let (Some(v), Some(rs)) = (&mut self.viewport, &self.rs)
                && v.draw.colour == ColourMode::HkClass
            {
                on_ui_pool(pool, || v.recolour(rs, doc));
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
        // Taken before a mesh is shown too (while the first one loads): it colours that one.
        if let Some(v) = &mut self.viewport {
            v.draw.colour = c;
            if let (Some(rs), Some(doc)) = (&self.rs, &self.doc) {
                v.recolour(rs, doc);
            }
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

    /// Shows or hides the wireframe; hiding it ends the edge signs drawn on it, so that their
    /// switch does not stay on over nothing.
    fn toggle_wireframe(&mut self) {
        if let Some(v) = &mut self.viewport {
            v.draw.wireframe = !v.draw.wireframe;
            self.prefs.wireframe = v.draw.wireframe;
            if !v.draw.wireframe {
                self.prefs.edge_signs = false;
                v.draw.edge_colouring = EdgeColouring::Plain;
            }
            v.invalidate();
        }
    }

    /// Selects `face` (or nothing): highlighted in the view, shown in the inspector.
    pub fn select(&mut self, face: Option<FaceId>) {
        if face != self.selected {
            self.looked_up = None;
            // A refused "go to" is about the selection it left.
            self.goto_error = None;
        }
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
        self.looked_up = Some((VertexId(n), true));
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
        let n = self.files.len();
        match self.files.shown() {
            Some(i) if n > 1 => format!(" ({} of {n})", i + 1),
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

    fn left_panel(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            if self.files.len() > 1 {
                egui::CollapsingHeader::new("Files")
                    .default_open(true)
                    .show(ui, |ui| {
                        if let Some(i) = panels::files::ui(ui, &self.files) {
                            self.open_listed(i, Some(ui.ctx().clone()));
                        }
                    });
            }
            egui::CollapsingHeader::new("Mesh")
                .default_open(true)
                .show(ui, |ui| {
                    // The orientation on its way, so the switch follows a click at once.
                    let flipped = match &self.job {
                        Some(job) => job.request.flipped,
                        None => self.doc.as_ref().is_some_and(|d| d.flipped),
                    };
                    if let Some(doc) = &self.doc
                        && panels::mesh::ui(ui, doc, flipped, &self.figures)
                    {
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
                        self.set_settings(settings, ui.ctx());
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
                            let looked_up = self.looked_up;
                            if let Some((_, open)) = &mut self.looked_up {
                                *open = false;
                            }
                            if let Some(next) =
                                panels::inspector::ui(ui, doc, face, patch, looked_up)
                            {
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
                        if let Some(face) = panels::patches::ui(ui, count, largest) {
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
                    // The colour map's range is marked, and set, on the histogram of the
                    // quantity it draws: face curvature's unless another is drawn.
                    let range = self.current_range();
                    let marker = Some((range, egui::Color32::from_rgb(120, 200, 255)));
                    let mode = self.colour();
                    let drawn = |m: ColourMode| if mode == Some(m) { marker } else { None };
                    let vertex_map = drawn(ColourMode::VertexCurvature);
                    let hk_map = match mode {
                        Some(m @ (ColourMode::HkGaussian | ColourMode::HkMean)) => self
                            .doc
                            .as_ref()
                            .map(|d| h.hk(d, m == ColourMode::HkGaussian)),
                        _ => None,
                    };
                    let face_map = (vertex_map.is_none() && hk_map.is_none())
                        .then_some(marker)
                        .flatten();
                    let vertex = h.vertices.ui(ui, log, log_x, vertex_map);
                    let face = h.faces.ui(ui, log, log_x, face_map);
                    let hk = hk_map.and_then(|hk| hk.ui(ui, log, log_x, marker));
                    if let Some(r) = vertex.or(face).or(hk) {
                        self.set_range(Some(r));
                    }
                    ui.horizontal(|ui| {
                        let mut r = range;
                        // Any positive half-range: HK's K of a mesh a million units across
                        // is about 1e-12.
                        let within = f64::MIN_POSITIVE..=f64::MAX;
                        let edited = panels::number_field(ui, &mut r, 4, within, |ui, r| {
                            ui.add(
                                egui::DragValue::new(r)
                                    .speed(range * 0.01)
                                    .range(f64::MIN_POSITIVE..=f64::MAX)
                                    .custom_formatter(|x, _| crate::numeric::significant(x, 4)),
                            )
                            .on_hover_text("Half-range of the colour map")
                        });
                        if edited {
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
    /// them), selected and framed, by its button or Enter.
    fn go_to(&mut self, ui: &mut egui::Ui) {
        if self.doc.is_none() {
            return;
        }
        let mut result = None;
        // Unbounded: a number past the mesh's is refused with its range, not taken as the last.
        // Enter in a field goes as its button does.
        let entered = |ui: &egui::Ui, field: &egui::Response| {
            field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))
        };
        ui.horizontal(|ui| {
            let field = ui
                .add(egui::DragValue::new(&mut self.goto_face))
                .on_hover_text(GOTO_FACE);
            if ui.button("go to face").clicked() || entered(ui, &field) {
                result = Some(self.go_to_face(self.goto_face));
            }
            let field = ui
                .add(egui::DragValue::new(&mut self.goto_vertex))
                .on_hover_text(GOTO_VERTEX);
            if ui.button("go to vertex").clicked() || entered(ui, &field) {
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
    pub fn current_range(&self) -> f64 {
        let mode = self.colour().unwrap_or(ColourMode::FaceCurvature);
        let i = MAP_MODES.iter().position(|&m| m == mode).unwrap_or(0);
        self.ranges[Self::range_unit(mode)].unwrap_or(self.figures.ranges[i])
    }

    /// Which of `ranges` a colour mode's values are in.
    fn range_unit(mode: ColourMode) -> usize {
        usize::from(mode.length_power() == 2)
    }

    /// Sets the colour map's half-range for the current mode's unit (`None`: the data's).
    pub fn set_range(&mut self, range: Option<f64>) {
        let mode = self.colour().unwrap_or(ColourMode::FaceCurvature);
        self.ranges[Self::range_unit(mode)] = range.filter(|r| *r > 0.0 && r.is_finite());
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
}

impl eframe::App for MeshsegApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_listing(&ctx);
        self.poll_job();
        self.poll_patches();
        self.poll_exports();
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
        // A window past the device's largest texture gets no surface (egui-wgpu's configure
        // panics), so the window manager is asked to keep it within that, in points.
        let ppp = ctx.pixels_per_point();
        if let Some(rs) = self.rs.as_ref().filter(|_| self.max_size_at != Some(ppp)) {
            let side = rs.device.limits().max_texture_dimension_2d as f32 / ppp;
            ui.send_viewport_cmd(egui::ViewportCommand::MaxInnerSize(egui::vec2(side, side)));
            self.max_size_at = Some(ppp);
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
        // Wide enough for the inspector's edge table on most meshes (it scrolls sideways on the
        // others) rather than growing on a click.
        egui::Panel::right("right")
            .resizable(true)
            .default_size(360.0)
            .min_size(350.0)
            .show(ui, |ui| self.right_panel(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));
        self.error_window(&ctx);
        self.controls_window(&ctx);
        self.about_window(&ctx);
        if self.job.is_some() || self.patches.is_some() || !self.writer.queued().is_empty() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        } else if self.prefs.watch && self.source.is_some() {
            ctx.request_repaint_after(WATCH_EVERY);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        // A path that is not UTF-8 cannot be written as a string, and eframe then writes
        // nothing: such a file is left out of the saved Recent list, not every setting with it.
        let mut prefs = self.prefs.clone();
        prefs.recent.retain(|p| p.to_str().is_some());
        eframe::set_value(storage, eframe::APP_KEY, &prefs);
    }

    /// An export still being written is finished before the window goes (dropping the app
    /// would wait for it too, but eframe may not drop it). The window shows nothing more, so
    /// the wait, and a save that fails meanwhile, are told on stderr.
    fn on_exit(&mut self) {
        use std::io::Write as _;
        // A stderr that cannot be written (closed) is no reason to panic on the way out.
        let say = |line: String| {
            let _ = writeln!(std::io::stderr().lock(), "{line}");
        };
        let mut written = self.writer.finished();
        for path in self.writer.queued() {
            say(format!(
                "meshseg: finishing {} before quitting",
                path.display()
            ));
        }
        written.extend(self.writer.wait());
        for (path, result) in written {
            if let Err(e) = result {
                say(format!("error: {}: {e}", path.display()));
            }
        }
    }
}

/// Has a setup that creates its device ask for what the renderer needs (the adapter's own
/// limits: a large mesh's storage buffers pass wgpu's defaults, and GL's defaults allow no
/// storage buffer at all). For the window, and for tests that drive the app.
pub fn ask_for_the_adapters_limits(setup: &mut eframe::egui_wgpu::WgpuSetup) {
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(c) = setup {
        c.device_descriptor =
            Arc::new(
                |adapter: &eframe::wgpu::Adapter| eframe::wgpu::DeviceDescriptor {
                    label: Some("meshseg"),
                    required_limits: crate::render::gpu::required_limits(adapter),
                    ..Default::default()
                },
            );
    }
}

/// Opens the viewer window on the first of `paths` (or the default mesh) and runs until it
/// closes.
pub fn run(paths: Vec<PathBuf>) -> eframe::Result {
    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("meshseg")
            .with_inner_size([1400.0, 900.0])
            // The side panels take about 700 points: narrower, the view had none. As low as
            // a small laptop screen at 125 % leaves room for.
            .with_min_inner_size([900.0, 400.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    ask_for_the_adapters_limits(&mut options.wgpu_options.wgpu_setup);
    eframe::run_native(
        "meshseg",
        options,
        Box::new(move |cc| Ok(Box::new(MeshsegApp::new(cc, paths)))),
    )
}
