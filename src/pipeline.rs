//! The whole flow for one file, as both front ends run it: load → topology → analysis →
//! segmentation → report, each stage timed.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::analysis::{self, Analysis, Cancelled, Control, Segmentation, Settings, Timings};
use crate::io::{self, LoadError, LoadOptions, Loaded};
use crate::mesh::{Mesh, Topology, report::MeshReport};

/// Refuses `mesh`, loaded from `path`, where what its analysis keeps is more than the process
/// can still have ([`analysis::least_bytes`]): the analysis would abort on an allocation, or be
/// killed, part way.
pub fn room_to_analyse(path: &Path, mesh: &Mesh) -> Result<(), LoadError> {
    let need = analysis::least_bytes(mesh);
    room(path, mesh, need, |need| {
        format!("take at least {need} to analyse")
    })
}

/// The bytes a second analysis of `mesh` beside the one kept needs at the least: with other
/// methods it shares the mesh and its topology; `turned` (every face reversed), it has a copy
/// of the mesh and a topology of its own.
pub fn least_bytes_again(mesh: &Mesh, turned: bool) -> u64 {
    let least = analysis::least_bytes(mesh);
    if turned {
        // The copy's positions and corners (its faces' offsets are shared).
        let (v, c) = (mesh.vertex_count() as u64, mesh.corner_count() as u64);
        least + std::mem::size_of::<glam::DVec3>() as u64 * v + 4 * c
    } else {
        least - Topology::least_bytes(mesh)
    }
}

/// [`room_to_analyse`] for the viewer's analysis of the mesh shown, beside its own
/// ([`least_bytes_again`]): another method, or the faces turned.
pub fn room_to_analyse_again(path: &Path, mesh: &Mesh, turned: bool) -> Result<(), LoadError> {
    let need = least_bytes_again(mesh, turned);
    room(path, mesh, need, |need| {
        format!("take at least {need} to analyse again beside the analysis shown")
    })
}

/// `Ok` unless `need` bytes are more than this process can have; `what` says what they are
/// for, given the figure.
fn room(
    path: &Path,
    mesh: &Mesh,
    need: u64,
    what: impl FnOnce(&str) -> String,
) -> Result<(), LoadError> {
    let Some((need, free)) = io::short_of_memory(need) else {
        return Ok(());
    };
    let what = format!(
        "its {} faces and {} vertices {}, more than the {free} this process can have",
        mesh.face_count(),
        mesh.vertex_count(),
        what(&need)
    );
    Err(io::error(path, None, what))
}

/// A loaded, analysed and segmented mesh. The mesh and its topology are shared, so a new
/// analysis of the same mesh (another normal method, say) costs no copy of them; so is the
/// analysis, which no threshold changes, so a copy for an export written on another thread
/// copies only the classes and patches (6 bytes a face) and the report.
#[derive(Clone, Debug)]
pub struct Document {
    /// The file it came from, as the user named it.
    pub path: PathBuf,
    pub loaded: Arc<Loaded>,
    pub topology: Arc<Topology>,
    pub analysis: Arc<Analysis>,
    pub segmentation: Segmentation,
    /// The HK baseline's classes (method.md §7) at `hk_thresholds`: no τ changes them, so they
    /// are classified once per analysis and thresholds, for its colour mode and its counts.
    pub hk_classes: Vec<analysis::Class>,
    /// The HK baseline's thresholds `[εK, εH]`: a face's `K ≥ −εK` is no saddle, and it is flat
    /// where also `|K| ≤ εK` and `|H| ≤ εH`. Zero unless set ([`Document::set_hk_thresholds`]).
    pub hk_thresholds: [f64; 2],
    /// Faces per class of `hk_classes`, in [`analysis::Class::ALL`] order.
    pub hk_counts: [usize; 5],
    pub report: MeshReport,
    /// Every stage from loading to the report, in order (the report runs beside the analysis).
    pub timings: Timings,
    /// Wall time from the start of loading to the end of the report.
    pub wall: std::time::Duration,
    /// Every face was reversed from the file's orientation before the analysis.
    pub flipped: bool,
}

impl Document {
    /// Loads `path` and runs every stage with `settings` and threshold `tau`.
    pub fn open(path: &Path, settings: Settings, tau: f64) -> Result<Document, LoadError> {
        Document::open_with(path, LoadOptions::default(), settings, tau)
    }

    /// [`Document::open`], loading with `options`.
    pub fn open_with(
        path: &Path,
        options: LoadOptions,
        settings: Settings,
        tau: f64,
    ) -> Result<Document, LoadError> {
        Document::open_oriented(path, options, settings, tau, false)
    }

    /// [`Document::open_with`], with every face reversed as loaded when `flip`.
    pub fn open_oriented(
        path: &Path,
        options: LoadOptions,
        settings: Settings,
        tau: f64,
        flip: bool,
    ) -> Result<Document, LoadError> {
        let t = Instant::now();
        let mut loaded = io::load_with(path, options)?;
        room_to_analyse(path, &loaded.mesh)?;
        if flip {
            loaded = loaded.flipped();
        }
        let load_time = t.elapsed();
        let mut doc = Document::from_loaded(path, loaded, settings, tau);
        doc.timings.0.insert(0, ("load", load_time));
        doc.wall = t.elapsed();
        doc.flipped = flip;
        Ok(doc)
    }

    /// Runs every stage after loading.
    pub fn from_loaded(path: &Path, loaded: Loaded, settings: Settings, tau: f64) -> Document {
        match Document::from_loaded_with(path, loaded, settings, tau, &Control::default()) {
            Ok(doc) => doc,
            Err(Cancelled) => unreachable!("no cancel flag was given"),
        }
    }

    /// Runs every stage after loading under `control` (progress and cancel).
    pub fn from_loaded_with(
        path: &Path,
        loaded: Loaded,
        settings: Settings,
        tau: f64,
        control: &Control,
    ) -> Result<Document, Cancelled> {
        let mut timings = Timings::default();
        let topology = Arc::new(timings.time("topology", || Topology::build(&loaded.mesh)));
        let loaded = Arc::new(loaded);
        let mut doc = Document::analyse(path, loaded, topology, settings, tau, control)?;
        timings.0.append(&mut doc.timings.0);
        doc.wall += timings.0[0].1;
        doc.timings = timings;
        Ok(doc)
    }

    /// Analyses an already loaded mesh and its topology (shared, not copied) with `settings`:
    /// what a change of method reruns.
    pub fn analyse(
        path: &Path,
        loaded: Arc<Loaded>,
        topology: Arc<Topology>,
        settings: Settings,
        tau: f64,
        control: &Control,
    ) -> Result<Document, Cancelled> {
        let start = Instant::now();
        let mut timings = Timings::default();
        // The report is mostly sequential (a union-find over the edges), so it runs beside the
        // parallel analysis stages on whatever core they leave idle.
        let (analysis, (mut report, report_time)) = rayon::join(
            || analysis::run_with(&loaded.mesh, &topology, settings, control),
            || {
                let t = Instant::now();
                let r = MeshReport::new(&loaded.mesh, &topology, loaded.welded_vertices, 0);
                (r, t.elapsed())
            },
        );
        let analysis = analysis?;
        report.degenerate_faces = analysis.faces.degenerate_count();
        report.dropped_facets = loaded.dropped_facets;
        timings.0.extend(analysis.timings.0.iter().copied());
        // Both methods' classes: the paper's for τ, HK's (which no τ changes) to compare.
        let (segmentation, hk_classes) = timings.time("segmentation", || {
            (
                analysis.segment(&topology, tau),
                analysis.hk.classify(0.0, 0.0),
            )
        });
        let hk_counts = analysis::segmentation::class_counts(&hk_classes);
        timings.0.push(("report", report_time));
        Ok(Document {
            path: path.to_path_buf(),
            loaded,
            topology,
            analysis: Arc::new(analysis),
            segmentation,
            hk_classes,
            hk_counts,
            hk_thresholds: [0.0; 2],
            report,
            timings,
            wall: start.elapsed(),
            flipped: false,
        })
    }

    /// The document of the mirror orientation: every face reversed and analysed again with the
    /// same settings and τ. Nothing is read again, so the loading's timing is kept; the wall
    /// time adds this document's, which the analysis it replaces took too. This one's analysis
    /// is let go first, so that the new one is made beside the mesh alone (beside both, a large
    /// inside-out mesh under `--orient outward` took twice the memory).
    pub fn flipped(self) -> Document {
        let Document {
            path,
            loaded,
            topology,
            analysis,
            segmentation,
            hk_classes,
            hk_thresholds,
            report,
            timings,
            wall,
            flipped,
            ..
        } = self;
        let (settings, tau) = (analysis.settings, segmentation.tau);
        drop((topology, analysis, segmentation, hk_classes, report));
        let turned = loaded.flipped();
        drop(loaded);
        let mut doc = Document::from_loaded(&path, turned, settings, tau);
        doc.set_hk_thresholds(hk_thresholds);
        if let Some(&load @ ("load", _)) = timings.0.first() {
            doc.timings.0.insert(0, load);
        }
        doc.wall += wall;
        doc.flipped = !flipped;
        doc
    }

    /// Reclassifies the HK baseline for thresholds `[εK, εH]` (each taken as at least 0).
    pub fn set_hk_thresholds(&mut self, [eps_k, eps_h]: [f64; 2]) {
        let t = [eps_k.max(0.0), eps_h.max(0.0)];
        if t != self.hk_thresholds {
            self.hk_thresholds = t;
            self.hk_classes = self.analysis.hk.classify(t[0], t[1]);
            self.hk_counts = analysis::segmentation::class_counts(&self.hk_classes);
        }
    }

    /// Reclassifies for a new threshold (the only stage τ reruns).
    pub fn set_tau(&mut self, tau: f64) {
        self.segmentation = self.analysis.segment(&self.topology, tau);
    }

    /// Reclassifies for a new threshold but leaves the patches to the returned job, which can
    /// run on another thread (patches are a sequential union-find over the edges, the slow part
    /// of a new τ); until its result is stored the patch data are those of the previous τ.
    pub fn set_tau_deferring_patches(
        &mut self,
        tau: f64,
    ) -> impl FnOnce() -> (Vec<u32>, usize) + Send + 'static {
        let tau = tau.max(0.0);
        let seg = &mut self.segmentation;
        seg.classes = crate::analysis::segmentation::classify(
            &self.topology,
            self.analysis.edge_curvature(),
            tau,
        );
        seg.counts = crate::analysis::segmentation::class_counts(&seg.classes);
        seg.tau = tau;
        let (topo, classes) = (self.topology.clone(), seg.classes.clone());
        move || crate::analysis::patches::patches(&topo, &classes)
    }
}
