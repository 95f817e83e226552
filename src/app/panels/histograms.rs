//! Histograms of edge cross curvature, vertex mean curvature and face curvature. Bins span the
//! 0.5th to 99.5th percentile; values beyond are counted into the end bins and said to be
//! clipped. Exact zeros (coplanar faces: flat CAD surfaces, planes) are counted, not drawn: one
//! bar of them would flatten every other. The ±τ lines on the edge histogram and the ±range lines on the face histogram can be
//! dragged.

use eframe::egui;
use egui_plot::{Bar, BarChart, Plot, VLine};

use crate::analysis::Scalars;
use crate::pipeline::Document;

const BINS: usize = 64;

/// One histogram, computed once per analysis.
pub struct Histogram {
    pub title: &'static str,
    lo: f64,
    width: f64,
    counts: Vec<usize>,
    pub clipped: usize,
    pub defined: usize,
    /// Defined values exactly 0, left out of the bins.
    pub zeros: usize,
}

impl Histogram {
    pub fn new(title: &'static str, values: &Scalars) -> Histogram {
        let defined = values.defined().count();
        let mut v: Vec<f64> = values.defined().filter(|&x| x != 0.0).collect();
        let empty = Histogram {
            title,
            lo: 0.0,
            width: 1.0,
            counts: vec![0; BINS],
            clipped: 0,
            defined,
            zeros: defined - v.len(),
        };
        if v.is_empty() {
            return empty;
        }
        // Two selections rather than a sort: linear in the values, a million of them or more.
        let mut at = |q: f64| {
            let k = ((v.len() - 1) as f64 * q).round() as usize;
            *v.select_nth_unstable_by(k, f64::total_cmp).1
        };
        let (mut lo, mut hi) = (at(0.005), at(0.995));
        if hi <= lo {
            (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
        }
        if hi <= lo {
            (lo, hi) = (lo - 0.5, hi + 0.5);
        }
        let width = (hi - lo) / BINS as f64;
        let mut counts = vec![0; BINS];
        let mut clipped = 0;
        for x in &v {
            let b = ((x - lo) / width).floor();
            if b < 0.0 || b >= BINS as f64 {
                clipped += 1;
            }
            counts[(b.max(0.0) as usize).min(BINS - 1)] += 1;
        }
        Histogram {
            lo,
            width,
            counts,
            clipped,
            ..empty
        }
    }

    /// Total of the bins (every defined value but the zeros, the clipped ones included).
    pub fn total(&self) -> usize {
        self.counts.iter().sum()
    }

    /// Draws the histogram with vertical lines at `±marker` (if any). Returns the new marker if
    /// the user dragged one of the lines (or clicked in the plot to place it).
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        log: bool,
        marker: Option<(f64, egui::Color32)>,
    ) -> Option<f64> {
        let mut label = format!("{} ({} values", self.title, self.defined);
        if self.zeros > 0 {
            label += &format!(", {} exactly 0 not drawn", self.zeros);
        }
        if self.clipped > 0 {
            label += &format!(
                ", {} beyond the 0.5–99.5% range clipped into the end bins",
                self.clipped
            );
        }
        ui.label(label + ")");
        let bars: Vec<Bar> = self
            .counts
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let h = if log {
                    (n as f64 + 1.0).log10()
                } else {
                    n as f64
                };
                Bar::new(self.lo + (i as f64 + 0.5) * self.width, h).width(self.width)
            })
            .collect();
        let response = Plot::new(self.title)
            .height(110.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .include_y(0.0)
            .y_axis_formatter(move |m, _| {
                if log {
                    format!("{:.0}", 10f64.powf(m.value) - 1.0)
                } else {
                    format!("{:.0}", m.value)
                }
            })
            .show(ui, |p| {
                p.bar_chart(BarChart::new(self.title, bars));
                if let Some((m, colour)) = marker {
                    p.vline(VLine::new("+", m).color(colour));
                    p.vline(VLine::new("−", -m).color(colour));
                }
                p.pointer_coordinate()
            });
        let r = &response.response;
        if marker.is_some() && (r.dragged() || r.clicked()) {
            return response.inner.map(|pt| pt.x.abs());
        }
        None
    }
}

/// The three histograms of a document.
pub struct Histograms {
    pub edges: Histogram,
    pub vertices: Histogram,
    pub faces: Histogram,
}

impl Histograms {
    pub fn new(doc: &Document) -> Histograms {
        let a = &doc.analysis;
        Histograms {
            edges: Histogram::new("edge cross curvature", a.edge_curvature()),
            vertices: Histogram::new("vertex mean curvature", &a.sectional.paper.mean),
            faces: Histogram::new("face curvature", &a.face_curvature),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{BINS, Histogram};
    use crate::analysis::Scalars;

    #[test]
    fn bins_span_the_inner_percentiles_and_count_the_rest_as_clipped() {
        // 1, 2, …, 1001 shuffled, an undefined value and a zero.
        let mut v: Vec<f64> = (0..=1000).map(|i| ((i * 389) % 1001 + 1) as f64).collect();
        v.push(f64::NAN);
        v.push(0.0);
        let h = Histogram::new("t", &Scalars::new(v));
        assert_eq!((h.lo, h.width), (6.0, 990.0 / BINS as f64));
        assert_eq!(h.defined, 1002);
        assert_eq!(h.zeros, 1, "the value 0 is counted, not binned");
        assert_eq!(h.total(), 1001);
        // 1..6 below the first bin, 996..=1001 past the last.
        assert_eq!(h.clipped, 11);
        let constant = Histogram::new("c", &Scalars::new(vec![2.0; 10]));
        assert_eq!((constant.lo, constant.width), (1.5, 1.0 / BINS as f64));
        // A flat-dominated mesh: the zeros neither fill a bin nor pull the range to 0.
        let mut flat = vec![0.0; 900];
        flat.extend((1..=100).map(|i| i as f64));
        let h = Histogram::new("f", &Scalars::new(flat));
        assert_eq!((h.defined, h.zeros, h.total()), (1000, 900, 100));
        assert_eq!(h.lo, 1.0);
    }
}
