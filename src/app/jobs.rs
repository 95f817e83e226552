//! Loading and analysis off the UI thread: one job at a time, with its current stage for a
//! progress bar, and a cancel flag the stages check between them.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};

use crate::analysis::{Cancelled, Control, Settings, Stage};
use crate::io::{self, LoadOptions, Loaded};
use crate::mesh::Topology;
use crate::pipeline::Document;

/// What a job was asked to do, so the UI can say it.
#[derive(Clone, Debug, PartialEq)]
pub enum JobKind {
    /// Load a file and analyse it.
    Open(PathBuf),
    /// Analyse the open mesh again (another method, or flipped).
    Reanalyse,
}

/// How a job ended.
pub enum Outcome {
    Done(Box<Document>),
    Failed(String),
    /// The file has a facet whose corners weld together: it opens with
    /// [`LoadOptions::drop_collapsed`].
    FailedOnCollapsed(String),
    Cancelled,
}

/// Stages in the order a job runs them, for the progress bar: loading, topology, then the
/// analysis stages.
const STEPS: usize = 2 + Stage::ALL.len();

/// A job running on its own thread.
pub struct Job {
    pub kind: JobKind,
    cancel: Arc<AtomicBool>,
    step: Arc<AtomicUsize>,
    stage: Arc<Mutex<&'static str>>,
    rx: Receiver<Outcome>,
}

impl Job {
    fn spawn(
        kind: JobKind,
        ctx: Option<eframe::egui::Context>,
        work: impl FnOnce(&Progress) -> Outcome + Send + 'static,
    ) -> Job {
        let (tx, rx) = channel();
        let progress = Progress {
            cancel: Arc::new(AtomicBool::new(false)),
            step: Arc::new(AtomicUsize::new(0)),
            stage: Arc::new(Mutex::new("starting")),
            ctx,
        };
        let job = Job {
            kind,
            cancel: progress.cancel.clone(),
            step: progress.step.clone(),
            stage: progress.stage.clone(),
            rx,
        };
        std::thread::spawn(move || {
            let out = work(&progress);
            // The receiver is gone only if the app dropped the job; nothing is waiting then.
            let _ = tx.send(out);
            progress.repaint();
        });
        job
    }

    /// Loads `path` with `options` and analyses it.
    pub fn open(
        path: PathBuf,
        options: LoadOptions,
        settings: Settings,
        tau: f64,
        ctx: Option<eframe::egui::Context>,
    ) -> Job {
        let p = path.clone();
        Job::spawn(JobKind::Open(path), ctx, move |progress| {
            progress.enter(0, "load");
            let copied = LoadOptions {
                copy: true,
                ..options
            };
            let loaded = match io::load_with(&p, copied) {
                Ok(l) => l,
                Err(e) if e.collapsed_facet => return Outcome::FailedOnCollapsed(e.to_string()),
                Err(e) => return Outcome::Failed(e.to_string()),
            };
            analyse_loaded(&p, loaded, settings, tau, progress)
        })
    }

    /// Analyses an already loaded mesh (the default mesh, or a flipped one).
    pub fn analyse(
        path: PathBuf,
        loaded: Loaded,
        settings: Settings,
        tau: f64,
        ctx: Option<eframe::egui::Context>,
    ) -> Job {
        Job::spawn(JobKind::Reanalyse, ctx, move |progress| {
            analyse_loaded(&path, loaded, settings, tau, progress)
        })
    }

    /// Analyses the open document's mesh again with other settings, sharing its mesh and
    /// topology.
    pub fn reanalyse(
        doc: &Document,
        settings: Settings,
        ctx: Option<eframe::egui::Context>,
    ) -> Job {
        let (path, loaded, topo, tau) = (
            doc.path.clone(),
            doc.loaded.clone(),
            doc.topology.clone(),
            doc.segmentation.tau,
        );
        Job::spawn(JobKind::Reanalyse, ctx, move |progress| {
            progress.enter(2, "analysis");
            with_control(progress, |control| {
                finish(Document::analyse(
                    &path, loaded, topo, settings, tau, control,
                ))
            })
        })
    }

    /// The finished job's outcome, if it has finished.
    pub fn poll(&self) -> Option<Outcome> {
        match self.rx.try_recv() {
            Ok(out) => Some(out),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Outcome::Failed(
                "the background job stopped without a result".into(),
            )),
        }
    }

    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Fraction of the stages done, and the current stage's name.
    pub fn progress(&self) -> (f32, &'static str) {
        let step = self.step.load(Ordering::Relaxed).min(STEPS);
        let stage = self.stage.lock().map_or("working", |s| *s);
        (step as f32 / STEPS as f32, stage)
    }
}

/// The worker's side of the progress report.
pub struct Progress {
    cancel: Arc<AtomicBool>,
    step: Arc<AtomicUsize>,
    stage: Arc<Mutex<&'static str>>,
    ctx: Option<eframe::egui::Context>,
}

impl Progress {
    fn enter(&self, step: usize, name: &'static str) {
        self.step.store(step, Ordering::Relaxed);
        if let Ok(mut s) = self.stage.lock() {
            *s = name;
        }
        self.repaint();
    }

    fn repaint(&self) {
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Runs `f` with a [`Control`] that reports each analysis stage to `progress`.
fn with_control<T>(progress: &Progress, f: impl FnOnce(&Control) -> T) -> T {
    let on_stage = |stage: Stage| {
        let i = Stage::ALL.iter().position(|s| *s == stage).unwrap_or(0);
        progress.enter(2 + i, stage.name());
    };
    let control = Control {
        cancel: Some(&progress.cancel),
        on_stage: Some(&on_stage),
    };
    f(&control)
}

fn analyse_loaded(
    path: &Path,
    loaded: Loaded,
    settings: Settings,
    tau: f64,
    progress: &Progress,
) -> Outcome {
    if progress.cancelled() {
        return Outcome::Cancelled;
    }
    progress.enter(1, "topology");
    let topology = Arc::new(Topology::build(&loaded.mesh));
    let loaded = Arc::new(loaded);
    with_control(progress, |control| {
        finish(Document::analyse(
            path, loaded, topology, settings, tau, control,
        ))
    })
}

fn finish(result: Result<Document, Cancelled>) -> Outcome {
    match result {
        Ok(doc) => Outcome::Done(Box::new(doc)),
        Err(Cancelled) => Outcome::Cancelled,
    }
}
