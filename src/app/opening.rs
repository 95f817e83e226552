//! Opening files: by argument, drop or dialog, the list of files opened together, reloading
//! and watching the file shown, and the exports File > Export writes through a save dialog.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Receiver;

use eframe::egui;

use super::MeshsegApp;
use super::files::FileList;
use super::jobs::{FileStamp, Request, Source};
use crate::io::{self, LoadOptions};

/// How many files File > Recent lists.
const RECENT: usize = 10;

/// The error window's title for a file that did not open.
pub(super) const OPEN_FAILED: &str = "Could not open the file";
/// The title of the error window when the mesh shown could not be analysed again.
pub(super) const ANALYSIS_FAILED: &str = "Could not analyse the mesh";
/// The error window's title for an export that could not be written.
pub(super) const SAVE_FAILED: &str = "Could not save the file";

/// One line of the error window: its title, the file whose open failed with it (`None` for
/// another error: a save, an analysis, a folder without meshes), and its offer to open that
/// file without collapsed faces, if it makes one.
pub(super) struct ErrorPart {
    title: &'static str,
    file: Option<PathBuf>,
    msg: String,
    retry: Option<Request>,
}

/// How often a watched file is looked at.
pub(super) const WATCH_EVERY: std::time::Duration = std::time::Duration::from_millis(500);

/// What tells that a file changed: its modification time and length.
pub type Stamp = (Option<std::time::SystemTime>, u64);

/// How the watch and an open look at a file: given its path, its stamp (`None` if it cannot
/// be read now). Called on a thread other than the UI's, since a file on a network share that
/// stalls can take any time to answer; [`stamp`] unless [`MeshsegApp::set_stamper`] replaced it.
pub type Stamper = Arc<dyn Fn(&Path) -> Option<Stamp> + Send + Sync>;

/// `path`'s stamp now; `None` if it cannot be looked at.
pub fn stamp(path: &Path) -> Option<Stamp> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok(), m.len()))
}

/// How an open lists the paths it is given, each folder replaced by its mesh files (see
/// [`io::expand_folders`]), on a thread of its own: a folder on a stalled share holds that
/// thread, not the frame. [`io::expand_folders`] unless [`MeshsegApp::set_lister`] replaced it.
pub type Lister = Arc<dyn Fn(&[PathBuf]) -> Vec<Result<PathBuf, io::FolderError>> + Send + Sync>;

/// How long an open waits for its listing before leaving it to finish beside the frames: a
/// local folder lists well within it, so its files are there at once.
const LISTING_PATIENCE: std::time::Duration = std::time::Duration::from_millis(250);

/// An open's listing that had not finished within [`LISTING_PATIENCE`]: the paths it lists,
/// and where its files will come.
pub(super) struct Listing {
    pub(super) paths: Vec<PathBuf>,
    items: Receiver<Vec<Result<PathBuf, io::FolderError>>>,
}

/// `path` to be read with `options`, stamped by the job before it is read: a change while it
/// loads is seen by the next look.
fn file_source(path: PathBuf, options: LoadOptions) -> Source {
    Source::File {
        path,
        options,
        stamp: FileStamp::default(),
    }
}

/// `path` from the root, as the working directory makes it now: the Recent menu, saved, means
/// the same file from wherever the viewer starts next, and one file is one path in a list.
/// The path as given where there is no working directory to make it from.
fn absolute(path: PathBuf) -> PathBuf {
    std::path::absolute(&path).unwrap_or(path)
}

/// A look of the watch at a file on its way: the file, and where its stamp comes.
pub(super) type Look = (PathBuf, Receiver<Option<Stamp>>);

/// A file for Reload to read, and how (see [`MeshsegApp::reload_target`]).
pub(super) struct Reload {
    path: PathBuf,
    options: LoadOptions,
    keep_view: bool,
    flipped: bool,
}

/// A save or open dialog running on its own thread; it sends the paths chosen (none if it was
/// cancelled).
pub(super) struct Dialog {
    purpose: DialogPurpose,
    rx: Receiver<Vec<PathBuf>>,
    /// The file shown when it opened: an export writes only that mesh, under the name
    /// suggested for it.
    shown: Option<PathBuf>,
}

/// What a file dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogPurpose {
    Open,
    OpenFolder,
    Export(Export),
}

/// Where File > Open, Open folder and Export get their paths: given what for and the file name
/// to suggest, the paths chosen (none if cancelled). Called on a thread of its own; rfd's
/// native dialogs unless [`MeshsegApp::set_file_picker`] replaced it.
pub type FilePicker = Arc<dyn Fn(DialogPurpose, &str) -> Vec<PathBuf> + Send + Sync>;

/// The extensions File > Open offers, in lower and upper case: the dialogs of Linux match
/// their patterns case by case, and a scanner's `PART.STL` would not show.
const OPEN_EXTENSIONS: [&str; 12] = [
    "obj", "gltf", "glb", "ply", "stl", "off", "OBJ", "GLTF", "GLB", "PLY", "STL", "OFF",
];

/// rfd's native dialogs.
pub(super) fn native_picker() -> FilePicker {
    Arc::new(|purpose, name| {
        let d = rfd::FileDialog::new();
        match purpose {
            DialogPurpose::Open => d
                .add_filter("meshes", &OPEN_EXTENSIONS)
                .add_filter("all files", &["*"])
                .pick_files()
                .unwrap_or_default(),
            DialogPurpose::OpenFolder => d.pick_folder().into_iter().collect(),
            DialogPurpose::Export(_) => d.set_file_name(name).save_file().into_iter().collect(),
        }
    })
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

impl Export {
    /// What the suggested file name adds to the mesh's stem.
    fn suffix(self) -> &'static str {
        match self {
            Export::Screenshot => ".png",
            Export::Ply => "-segmented.ply",
            Export::FacesCsv => "-faces.csv",
            Export::EdgesCsv => "-edges.csv",
            Export::VerticesCsv => "-vertices.csv",
            Export::PatchesCsv => "-patches.csv",
        }
    }
}

impl MeshsegApp {
    /// Starts loading `path`; the open mesh stays until it has loaded. A file of the list
    /// opened together stays in it; any other replaces it.
    pub fn open(&mut self, path: PathBuf, ctx: Option<egui::Context>) {
        let path = absolute(path);
        match self.files.position(&path) {
            Some(i) => self.open_listed(i, ctx),
            None => self.open_files(vec![path], ctx),
        }
    }

    /// Makes `paths`, folders replaced by their mesh files, the list to step through, and
    /// starts loading its first file.
    /// A folder that gives no file (empty, unreadable) is named in an error; the files of the
    /// others still open.
    pub fn open_files(&mut self, paths: Vec<PathBuf>, ctx: Option<egui::Context>) {
        // The errors of opening shown are this open's.
        self.clear_open_errors();
        self.listing = None;
        let paths: Vec<PathBuf> = paths.into_iter().map(absolute).collect();
        let (tx, rx) = std::sync::mpsc::channel();
        let (lister, listed, repaint) = (Arc::clone(&self.lister), paths.clone(), ctx.clone());
        let spawned = std::thread::Builder::new()
            .name("meshseg-listing".into())
            .spawn(move || {
                let _ = tx.send(lister(&listed));
                if let Some(ctx) = repaint {
                    ctx.request_repaint();
                }
            });
        let items = match spawned.map(|_| rx.recv_timeout(LISTING_PATIENCE)) {
            Ok(Ok(items)) => items,
            Ok(Err(std::sync::mpsc::RecvTimeoutError::Timeout)) => {
                self.listing = Some(Listing { paths, items: rx });
                return;
            }
            Ok(Err(std::sync::mpsc::RecvTimeoutError::Disconnected)) => {
                self.listing_died(&paths);
                return;
            }
            // No thread could start: listed here.
            Err(_) => (self.lister)(&paths),
        };
        self.open_items(items, ctx);
    }

    /// Says that the listing of `paths` ended without an answer (its thread panicked): listing
    /// them on the UI thread instead could hold the frame on the share that made it slow.
    fn listing_died(&mut self, paths: &[PathBuf]) {
        let paths: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        let msg = format!(
            "{}: the listing stopped without an answer",
            paths.join(", ")
        );
        self.show_error(OPEN_FAILED, msg, None);
    }

    /// Takes a listing that finished after its open returned.
    pub(super) fn poll_listing(&mut self, ctx: &egui::Context) {
        let Some(listing) = &self.listing else { return };
        let items = match listing.items.try_recv() {
            Ok(items) => items,
            Err(std::sync::mpsc::TryRecvError::Empty) => return,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                let paths = listing.paths.clone();
                self.listing = None;
                self.listing_died(&paths);
                return;
            }
        };
        self.listing = None;
        self.open_items(items, Some(ctx.clone()));
    }

    /// Stops waiting for a listing: the files shown and listed stay.
    pub fn cancel_listing(&mut self) {
        self.listing = None;
    }

    /// Whether an open is still listing its paths (a folder on a share that has not answered).
    pub fn listing(&self) -> bool {
        self.listing.is_some()
    }

    /// Replaces how an open lists its paths (see [`Lister`]).
    pub fn set_lister(&mut self, lister: Lister) {
        self.lister = lister;
    }

    /// Makes the files of `items` the list and opens its first; names each folder that gave
    /// none.
    fn open_items(
        &mut self,
        items: Vec<Result<PathBuf, io::FolderError>>,
        ctx: Option<egui::Context>,
    ) {
        let mut files = Vec::new();
        let mut failed = Vec::new();
        for item in items {
            match item {
                Ok(file) => files.push(file),
                Err(e) => failed.push(e.message),
            }
        }
        if !files.is_empty() {
            let replaced = std::mem::replace(&mut self.files, FileList::new(files));
            // The mesh shown, listed anew (its Recent entry), stays as it is.
            if let Some(doc) = &self.doc {
                self.files.set_shown(&doc.path);
            }
            // Only a list that holds the mesh shown is given back (one replaced before any of
            // its files had an answer leaves the list before it kept).
            if replaced.shown().is_some() {
                self.replaced_files = Some(replaced);
            }
            self.open_listed(0, ctx);
        }
        if !failed.is_empty() {
            self.show_error(OPEN_FAILED, failed.join("\n"), None);
        }
    }

    /// Starts loading file `i` of the list (a listing still on its way is dropped: the user
    /// chose another file, as for every open they ask for).
    pub(super) fn open_listed(&mut self, i: usize, ctx: Option<egui::Context>) {
        self.listing = None;
        let shown = self.doc.as_ref().map(|d| d.path.as_path());
        let on_its_way = self.job.as_ref().and_then(|j| match &j.request.source {
            Source::File { path, .. } => Some(Some(path.as_path())),
            Source::Default => Some(None),
            Source::Shown => None,
        });
        // The file shown is open already: a click on its row (or its Recent entry, or a step
        // back to it) leaves it as it is, turned, framed and loaded as it was (reading it
        // again is Reload's), and stops another mesh on its way in its place.
        if self.files.shown() == Some(i) {
            // The arrow keys step from it, not from a file that failed since, whose error
            // goes as it does on any step.
            self.files.go_to(i);
            if on_its_way.is_some_and(|p| p.is_none() || p != shown) {
                self.cancel();
            }
            self.clear_open_errors();
            return;
        }
        let Some(path) = self.files.go_to(i) else {
            return;
        };
        // The file on its way already goes on as it was asked for (turned, or without its
        // collapsed faces); read again, it would be read twice, since a read is not stopped.
        if on_its_way != Some(Some(path)) {
            self.open_current(ctx);
        }
    }

    /// Starts loading the file `by` places on in the list, round its ends.
    pub fn step_file(&mut self, by: isize, ctx: Option<egui::Context>) {
        self.listing = None;
        if self.files.step(by).is_some() {
            self.open_listed(self.files.current_index(), ctx);
        }
    }

    /// Starts loading the list's current file.
    fn open_current(&mut self, ctx: Option<egui::Context>) {
        if let Some(p) = self.files.current() {
            let p = p.to_path_buf();
            self.open_with(p, LoadOptions::default(), false, false, ctx);
        }
    }

    /// The files opened together.
    pub fn files(&self) -> &FileList {
        &self.files
    }

    /// Starts loading `path` with `options`, every face reversed if `flipped`, fitting the view
    /// to it unless `keep_view`; the open mesh stays until it has loaded.
    pub(super) fn open_with(
        &mut self,
        path: PathBuf,
        options: LoadOptions,
        keep_view: bool,
        flipped: bool,
        ctx: Option<egui::Context>,
    ) {
        self.open_source(file_source(path, options), keep_view, flipped, ctx);
    }

    /// [`MeshsegApp::open_with`] of a file already stamped.
    fn open_source(
        &mut self,
        source: Source,
        keep_view: bool,
        flipped: bool,
        ctx: Option<egui::Context>,
    ) {
        // The last file's error is about that file (the Files panel keeps it on hover).
        self.clear_open_errors();
        self.settling = None;
        let request = Request {
            source,
            flipped,
            settings: self.settings,
            keep_view,
        };
        self.start(request, ctx);
    }

    /// Reads the file shown again, as it was loaded and turned, keeping the view (and the
    /// selection, if the mesh still has that face); or the file on its way, if one is.
    pub fn reload(&mut self, ctx: Option<egui::Context>) {
        if let Some(r) = self.reload_target() {
            // Asked for after it, as every open the user asks for (a reload by the watch is
            // not).
            self.listing = None;
            self.open_with(r.path, r.options, r.keep_view, r.flipped, ctx);
        }
    }

    /// What Reload reads: the file on its way as it was asked for; else the file shown, turned
    /// as it is or as a flip on its way turns it; nothing while the default mesh is on its way,
    /// or shown.
    pub(super) fn reload_target(&self) -> Option<Reload> {
        let running = self.job.as_ref().map(|j| &j.request);
        match running {
            Some(Request {
                source: Source::File { path, options, .. },
                flipped,
                keep_view,
                ..
            }) => Some(Reload {
                path: path.clone(),
                options: *options,
                keep_view: *keep_view,
                flipped: *flipped,
            }),
            Some(Request {
                source: Source::Default,
                ..
            }) => None,
            _ => {
                let flipped = running
                    .map(|r| r.flipped)
                    .or(self.doc.as_ref().map(|d| d.flipped))?;
                let (path, options, _) = self.source.as_ref()?;
                Some(Reload {
                    path: path.clone(),
                    options: *options,
                    keep_view: true,
                    flipped,
                })
            }
        }
    }

    /// Reloads the file last opened if watching is on and it changed since it was read, once
    /// its time and length have stayed the same from one look to the next: an exporter still
    /// writing it would otherwise be caught half way, and its error shown.
    pub(super) fn watch(&mut self, ctx: &egui::Context) {
        if !self.prefs.watch || self.job.is_some() {
            return;
        }
        let Some((path, _, old)) = &self.source else {
            return;
        };
        // One look at a time, on a thread: one that does not answer holds no frame, and no
        // other look at that file starts behind it. A look at a file no longer shown is left
        // until that file is shown again.
        if self.look.as_ref().is_some_and(|(looked, _)| looked != path) {
            self.left_looks.extend(self.look.take());
        }
        let looked = match &self.look {
            Some((_, rx)) => match rx.try_recv() {
                Ok(now) => Some(now),
                Err(std::sync::mpsc::TryRecvError::Empty) => return,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => Some(None),
            },
            None => None,
        };
        let Some(now) = looked else {
            if self.watched_at.elapsed() >= WATCH_EVERY {
                self.watched_at = std::time::Instant::now();
                // Those that answered are done with; one at this file still on its way is
                // this look.
                self.left_looks.retain(|(_, rx)| {
                    matches!(rx.try_recv(), Err(std::sync::mpsc::TryRecvError::Empty))
                });
                self.look = match self.left_looks.iter().position(|(p, _)| p == path) {
                    Some(i) => Some(self.left_looks.swap_remove(i)),
                    None => self.look_at(path.clone(), ctx.clone()),
                };
            }
            return;
        };
        self.look = None;
        if std::mem::take(&mut self.pass_over_next_look) {
            self.passed_over = now;
            return;
        }
        // A file being rewritten may be missing for a moment: it is looked at again later.
        let now = now.filter(|now| Some(*now) != *old && Some(*now) != self.passed_over);
        if now.is_some() && now == self.settling {
            // An error about another file (its offer to open it without collapsed faces)
            // stays on screen: this reload is not the user's doing. One about this file is
            // what the reload answers (and a load of it takes that part away).
            let other = self
                .error_parts
                .iter()
                .any(|p| p.file.as_ref() != Some(path));
            let kept = other.then(|| {
                let error = (self.error.take(), self.retry_dropping.take());
                (error, std::mem::take(&mut self.error_parts))
            });
            // Stamped by the look, so that no look at the file is made on this thread.
            if let Some(r) = self.reload_target() {
                let source = Source::File {
                    path: r.path,
                    options: r.options,
                    stamp: FileStamp::given(now),
                };
                self.open_source(source, r.keep_view, r.flipped, Some(ctx.clone()));
            }
            if let Some(((error, retry), parts)) = kept {
                (self.error, self.retry_dropping, self.error_parts) = (error, retry, parts);
            }
        } else {
            self.settling = now;
        }
    }

    /// Starts a look at `path`'s stamp on a thread of its own; `None` if none could start.
    fn look_at(&self, path: PathBuf, ctx: egui::Context) -> Option<Look> {
        let (tx, rx) = std::sync::mpsc::channel();
        let stamper = Arc::clone(&self.stamper);
        let looked = path.clone();
        std::thread::Builder::new()
            .name("meshseg-watch".into())
            .spawn(move || {
                let _ = tx.send(stamper(&looked));
                ctx.request_repaint();
            })
            .ok()
            .map(|_| (path, rx))
    }

    /// Replaces how the watch looks at a file (see [`Stamper`]).
    pub fn set_stamper(&mut self, stamper: Stamper) {
        self.stamper = stamper;
    }

    /// Turns watching the file shown on or off.
    pub fn set_watch(&mut self, on: bool) {
        self.prefs.watch = on;
    }

    /// Starts loading the default mesh; the open mesh stays until it has loaded.
    pub fn open_default(&mut self, ctx: Option<egui::Context>) {
        self.listing = None;
        // An error about a file opened before is not this open's.
        self.clear_open_errors();
        let request = Request {
            source: Source::Default,
            flipped: false,
            settings: self.settings,
            keep_view: false,
        };
        self.start(request, ctx);
    }

    pub(super) fn remember(&mut self, path: PathBuf) {
        self.prefs.recent.retain(|p| p != &path);
        self.prefs.recent.insert(0, path);
        self.prefs.recent.truncate(RECENT);
    }

    /// Replaces where the file dialogs get their paths (see [`FilePicker`]).
    pub fn set_file_picker(&mut self, picker: FilePicker) {
        self.picker = picker;
    }

    /// Whether a file dialog is open: no other starts until it closes.
    pub fn dialog_open(&self) -> bool {
        self.dialog.is_some()
    }

    /// Opens a file dialog for `purpose`, unless one is open (whose answer would be lost).
    pub fn start_dialog(&mut self, purpose: DialogPurpose, ctx: &egui::Context) {
        if self.dialog.is_some() {
            return;
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let shown = self.doc.as_ref().map(|d| d.path.clone());
        let stem = shown
            .as_deref()
            .and_then(Path::file_stem)
            .map_or("mesh".to_string(), |s| s.to_string_lossy().into_owned());
        let name = match purpose {
            DialogPurpose::Export(what) => format!("{stem}{}", what.suffix()),
            DialogPurpose::Open | DialogPurpose::OpenFolder => String::new(),
        };
        let (ctx, picker) = (ctx.clone(), Arc::clone(&self.picker));
        std::thread::spawn(move || {
            let _ = tx.send(picker(purpose, &name));
            ctx.request_repaint();
        });
        self.dialog = Some(Dialog { purpose, rx, shown });
    }

    pub(super) fn poll_dialog(&mut self, ctx: &egui::Context) {
        let Some(d) = &self.dialog else { return };
        let paths = match d.rx.try_recv() {
            Ok(paths) => paths,
            Err(std::sync::mpsc::TryRecvError::Empty) => return,
            // The picker's thread ended without an answer (it panicked): the dialog is over,
            // or no other could ever open.
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.dialog = None;
                let msg = "the file dialog failed and gave no answer".to_string();
                self.show_error("Could not open the file dialog", msg, None);
                return;
            }
        };
        let Some(Dialog { purpose, shown, .. }) = self.dialog.take() else {
            return;
        };
        if !paths.is_empty() {
            self.finish_dialog(purpose, paths, shown, ctx);
        }
    }

    /// Does what a file dialog was for, once it has paths; an export only of the file shown
    /// when the dialog opened.
    fn finish_dialog(
        &mut self,
        purpose: DialogPurpose,
        paths: Vec<PathBuf>,
        shown: Option<PathBuf>,
        ctx: &egui::Context,
    ) {
        match purpose {
            DialogPurpose::Open | DialogPurpose::OpenFolder => {
                self.open_files(paths, Some(ctx.clone()));
            }
            DialogPurpose::Export(what) => {
                let now = self.doc.as_ref().map(|d| d.path.clone());
                if now != shown {
                    let name = |p: &Option<PathBuf>| {
                        p.as_deref()
                            .map_or("none".into(), |p| p.display().to_string())
                    };
                    let paths: Vec<String> =
                        paths.iter().map(|p| p.display().to_string()).collect();
                    let msg = format!(
                        "{}: nothing was written: the mesh shown changed from {} to {} while \
                         the dialog was open; export it again",
                        paths.join(", "),
                        name(&shown),
                        name(&now)
                    );
                    self.show_error(SAVE_FAILED, msg, None);
                    return;
                }
                for path in paths {
                    self.save(what, &path);
                }
            }
        }
    }

    /// Writes `what` to `path` as the Export menu does: a failure is shown in the error window.
    pub fn save(&mut self, what: Export, path: &Path) {
        if let Err(e) = self.export(what, path) {
            let msg = format!("{}: {e}", path.display());
            self.show_error(SAVE_FAILED, msg, None);
        }
    }

    /// Writes the open document (or the view) to `path` on the exports' thread: the view as it
    /// is now, the tables and the segmented mesh from a copy of the document as it is (the
    /// analysis is shared, not copied). An error of those comes in the error window.
    pub fn export(&mut self, what: Export, path: &Path) -> std::io::Result<()> {
        let Some(doc) = &self.doc else { return Ok(()) };
        // Right after a new τ its patches are still being counted; an export that writes them
        // counts them itself, on its thread, rather than have the window wait.
        let count_patches =
            self.patches.is_some() && matches!(what, Export::Ply | Export::PatchesCsv);
        type Out = std::io::BufWriter<std::fs::File>;
        let write: fn(&crate::pipeline::Document, &mut Out) -> std::io::Result<()> = match what {
            Export::Screenshot => {
                let image = match (&self.viewport, &self.rs) {
                    (Some(v), Some(rs)) => v.screenshot(rs),
                    _ => None,
                };
                // Taken here and now, written on the exports' thread: a share that stalls
                // holds no frame.
                let Some(image) = image else {
                    return Err(std::io::Error::other("no picture to save"));
                };
                self.writer
                    .save(path, Box::new(move |w| image.write_png_to(w)));
                return Ok(());
            }
            Export::Ply => |doc, w| {
                let s = &doc.segmentation;
                io::write_segmented_ply(&doc.loaded.mesh, &s.classes, &s.patch_of_face, w)
            },
            Export::PatchesCsv => crate::tables::write_patches_csv,
            Export::FacesCsv => crate::tables::write_faces_csv,
            Export::EdgesCsv => crate::tables::write_edges_csv,
            Export::VerticesCsv => crate::tables::write_vertices_csv,
        };
        let mut doc = doc.clone();
        self.writer.save(
            path,
            Box::new(move |w| {
                if count_patches {
                    let seg = &mut doc.segmentation;
                    (seg.patch_of_face, seg.patch_count) =
                        crate::analysis::patches::patches(&doc.topology, &seg.classes);
                }
                write(&doc, w)
            }),
        );
        Ok(())
    }

    /// Shows why each export written since the last look failed.
    pub(super) fn poll_exports(&mut self) {
        let written = self.writer.finished();
        self.report_exports(written);
    }

    /// Waits until every export queued is written (or has failed, which the error window
    /// shows).
    pub fn finish_exports(&mut self) {
        let written = self.writer.wait();
        self.report_exports(written);
    }

    fn report_exports(&mut self, written: Vec<super::saving::Written>) {
        for (path, result) in written {
            if let Err(e) = result {
                let msg = format!("{}: {e}", path.display());
                self.show_error(SAVE_FAILED, msg, None);
            }
        }
    }

    /// The files the exports' thread has still to write, oldest first.
    pub fn exports_queued(&self) -> &[PathBuf] {
        self.writer.queued()
    }

    /// Shows `msg` in the error window titled `title`, offering to open `retry` with its
    /// collapsed faces dropped if given; under the errors still showing (a drop's meshless
    /// folder, then its first file failing; a save that failed, then a file), so that none is
    /// lost.
    pub(super) fn show_error(&mut self, title: &'static str, msg: String, retry: Option<Request>) {
        self.show_error_about(title, msg, retry, None);
    }

    /// [`MeshsegApp::show_error`] for an open of `file` that failed: it replaces an earlier
    /// error about that file (a watched file failing at each save), and keeps another file's
    /// offer to open it without collapsed faces where it makes none.
    pub(super) fn show_error_about(
        &mut self,
        title: &'static str,
        msg: String,
        retry: Option<Request>,
        file: Option<PathBuf>,
    ) {
        // One part per file, and no message twice (a failed analysis each time it is asked).
        self.error_parts
            .retain(|p| p.file != file || (file.is_none() && (p.msg != msg || p.title != title)));
        self.error_parts.push(ErrorPart {
            title,
            file,
            msg,
            retry,
        });
        self.show_parts();
    }

    /// Takes the part of the error about `path` away, once it has opened.
    pub(super) fn clear_error_about(&mut self, path: &Path) {
        self.clear_parts(|p| p.file.as_deref() == Some(path));
    }

    /// Takes away the errors titled `title`.
    pub(super) fn clear_errors_titled(&mut self, title: &str) {
        self.clear_parts(|p| p.title == title);
    }

    /// Takes away the errors of opening files, before another open: those of saves stay
    /// until dismissed, since a save's error may come after the user has moved on.
    pub(super) fn clear_open_errors(&mut self) {
        self.clear_parts(|p| p.title != SAVE_FAILED);
    }

    fn clear_parts(&mut self, gone: impl Fn(&ErrorPart) -> bool) {
        let before = self.error_parts.len();
        self.error_parts.retain(|p| !gone(p));
        if self.error_parts.len() < before {
            self.show_parts();
        }
    }

    /// No error shown.
    pub(super) fn clear_error(&mut self) {
        (self.error, self.retry_dropping) = (None, None);
        self.error_parts.clear();
    }

    /// The error shown, titled by its latest part (the others' titles lead their lines where
    /// they differ), and its offer: the latest part's that makes one.
    fn show_parts(&mut self) {
        if let Some(last) = self.error_parts.last() {
            self.error_title = last.title;
        }
        let mixed = self.error_parts.iter().any(|p| p.title != self.error_title);
        let lines: Vec<String> = self
            .error_parts
            .iter()
            .map(|p| match mixed {
                // Every line, so that a part of several (folders without meshes) stays told
                // apart from the others.
                true => p
                    .msg
                    .lines()
                    .map(|line| format!("{}: {line}", p.title))
                    .collect::<Vec<_>>()
                    .join("\n"),
                false => p.msg.clone(),
            })
            .collect();
        self.error = (!lines.is_empty()).then(|| lines.join("\n"));
        self.retry_dropping = self.error_parts.iter().rev().find_map(|p| p.retry.clone());
    }

    pub(super) fn error_window(&mut self, ctx: &egui::Context) {
        let Some(msg) = self.error.clone() else {
            return;
        };
        let mut open = true;
        let (mut dismiss, mut retry) = (false, false);
        egui::Window::new(self.error_title)
            .collapsible(false)
            .resizable(false)
            .open(&mut open)
            .anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 60.0))
            .show(ctx, |ui| {
                ui.label(&msg);
                ui.horizontal(|ui| {
                    dismiss = ui.button("OK").clicked();
                    if let Some(request) = &self.retry_dropping {
                        // Which file, where the window tells of more than one.
                        let file = match &request.source {
                            Source::File { path, .. } => path.display().to_string(),
                            _ => "the file".into(),
                        };
                        retry = ui
                            .button("Open without such faces")
                            .on_hover_text(format!(
                                "Open {file} leaving out every face with fewer than 3 distinct \
                                 vertices (a facet with two corners at one position, a face \
                                 listing a vertex twice); the mesh panel counts them"
                            ))
                            .clicked();
                    }
                });
            });
        // As it was asked for (a reload keeps the view; a flip asked for meanwhile holds), with
        // the methods the controls show now.
        if retry && let Some(mut request) = self.retry_dropping.take() {
            self.listing = None;
            request.settings = self.settings;
            if let Source::File { path, options, .. } = &request.source {
                let options = LoadOptions {
                    drop_collapsed: true,
                    ..*options
                };
                request.source = file_source(path.clone(), options);
            }
            self.start(request, Some(ctx.clone()));
        }
        if !open || dismiss {
            self.clear_error();
        } else if retry {
            // A save's error stays until it is dismissed.
            self.clear_open_errors();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::OPEN_EXTENSIONS;
    use crate::io::Format;
    use std::path::Path;

    /// File > Open offers every extension meshseg reads, in both cases, and nothing else.
    #[test]
    fn the_open_dialog_offers_every_format_in_both_cases() {
        for ext in OPEN_EXTENSIONS {
            assert!(
                Format::from_path(Path::new(&format!("a.{ext}"))).is_some(),
                "{ext}"
            );
        }
        for ext in ["obj", "gltf", "glb", "ply", "stl", "off"] {
            assert!(OPEN_EXTENSIONS.contains(&ext), "{ext}");
            assert!(
                OPEN_EXTENSIONS.contains(&ext.to_ascii_uppercase().as_str()),
                "{ext}"
            );
        }
    }
}
