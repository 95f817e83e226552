//! The whole flow for one file, as both front ends run it: load → topology → analysis →
//! segmentation → report, each stage timed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::analysis::{self, Analysis, Segmentation, Settings, Timings};
use crate::io::{self, LoadError, Loaded};
use crate::mesh::{Topology, report::MeshReport};

/// A loaded, analysed and segmented mesh.
#[derive(Clone, Debug)]
pub struct Document {
    /// The file it came from, as the user named it.
    pub path: PathBuf,
    pub loaded: Loaded,
    pub topology: Topology,
    pub analysis: Analysis,
    pub segmentation: Segmentation,
    pub report: MeshReport,
    /// Every stage from loading to the report, in order.
    pub timings: Timings,
}

impl Document {
    /// Loads `path` and runs every stage with `settings` and threshold `tau`.
    pub fn open(path: &Path, settings: Settings, tau: f64) -> Result<Document, LoadError> {
        let t = Instant::now();
        let loaded = io::load(path)?;
        let load_time = t.elapsed();
        let mut doc = Document::from_loaded(path, loaded, settings, tau);
        doc.timings.0.insert(0, ("load", load_time));
        Ok(doc)
    }

    /// Runs every stage after loading.
    pub fn from_loaded(path: &Path, loaded: Loaded, settings: Settings, tau: f64) -> Document {
        let mut timings = Timings::default();
        let topology = timings.time("topology", || Topology::build(&loaded.mesh));
        let analysis = analysis::run(&loaded.mesh, &topology, settings);
        timings.0.extend(analysis.timings.0.iter().copied());
        let segmentation = timings.time("segmentation", || analysis.segment(&topology, tau));
        let report = timings.time("report", || {
            MeshReport::new(
                &loaded.mesh,
                &topology,
                loaded.welded_vertices,
                analysis.faces.degenerate_count(),
            )
        });
        Document {
            path: path.to_path_buf(),
            loaded,
            topology,
            analysis,
            segmentation,
            report,
            timings,
        }
    }
}
