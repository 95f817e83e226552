//! Histograms of edge cross curvature, vertex mean curvature and face curvature. On a linear
//! axis the bins span the 0.5th to 99.5th percentile, and values beyond are counted into the
//! end bins and said to be clipped; on the symmetric log axis they span every value. Exact zeros
//! (coplanar faces: flat CAD surfaces, planes) are counted, not drawn: one bar of them would
//! flatten every other. The ±τ lines on the edge histogram and the ±range lines on the face
//! histogram can be dragged.

use eframe::egui;
use egui_plot::{Bar, BarChart, GridInput, GridMark, Plot, VLine};

use crate::analysis::Scalars;
use crate::pipeline::Document;

const BINS: usize = 64;

/// The symmetric log axis `t = sign(x)·ln(1 + |x|/s)`: linear near zero, logarithmic beyond
/// `s`, the median |value|. Curvature on CAD meshes and scans is heavy-tailed (creases, noise
/// spikes), which leaves a linear axis one bar wide.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SymLog {
    scale: f64,
}

impl SymLog {
    fn axis(self, x: f64) -> f64 {
        x.signum() * (x.abs() / self.scale).ln_1p()
    }

    fn value(self, t: f64) -> f64 {
        t.signum() * t.abs().exp_m1() * self.scale
    }

    /// Grid marks on the axis at round values (0, then ±1, 5 and 2 times a power of ten, in
    /// that order of preference): labelled ones at least [`LABEL_STEPS`] grid steps apart, the
    /// rest unlabelled. egui_plot's own spacers place marks at round *axis* units, which are
    /// no round values here, and too few of them get a label.
    fn marks(self, input: GridInput) -> Vec<GridMark> {
        let (lo, hi) = input.bounds;
        let step = input.base_step_size;
        if !(hi > lo && step > 0.0 && step.is_finite()) {
            return Vec::new();
        }
        let label_gap = LABEL_STEPS * step;
        let (vlo, vhi) = (self.value(lo), self.value(hi));
        let top = vlo.abs().max(vhi.abs());
        let mut candidates = vec![0.0];
        if top > 0.0 {
            let k_hi = top.log10().ceil() as i32;
            let k_lo = (k_hi - 30).max((self.scale.max(f64::MIN_POSITIVE).log10() - 3.0) as i32);
            // Largest first: the labels then reach the ends of the range.
            for m in [1.0, 5.0, 2.0] {
                for k in (k_lo..=k_hi).rev() {
                    let x = m * 10f64.powi(k);
                    candidates.extend([x, -x]);
                }
            }
        }
        let mut labelled: Vec<f64> = Vec::new();
        let mut plain: Vec<f64> = Vec::new();
        for x in candidates {
            let t = self.axis(x);
            if !(lo..=hi).contains(&t) {
                continue;
            }
            if labelled.iter().all(|&u| (u - t).abs() >= label_gap) {
                labelled.push(t);
            } else if labelled
                .iter()
                .chain(&plain)
                .all(|&u| (u - t).abs() >= 2.0 * step)
            {
                plain.push(t);
            }
        }
        let mark = |step_size| move |value| GridMark { value, step_size };
        labelled
            .into_iter()
            .map(mark(label_gap))
            .chain(plain.into_iter().map(mark(2.0 * step)))
            .collect()
    }
}

/// Labelled log-axis marks are this many of egui_plot's smallest grid steps (8 points) apart,
/// enough for it to draw their labels (it wants 60 points or more).
const LABEL_STEPS: f64 = 10.0;

/// Counts over `BINS` equal bins from `lo`, values outside counted into the end bins.
#[derive(Clone, Debug)]
struct Bins {
    lo: f64,
    width: f64,
    counts: Vec<usize>,
    clipped: usize,
}

impl Bins {
    fn empty() -> Bins {
        Bins {
            lo: 0.0,
            width: 1.0,
            counts: vec![0; BINS],
            clipped: 0,
        }
    }

    /// Bins over `[lo, hi]` (widened to a unit where the values are all equal).
    fn over(values: impl Iterator<Item = f64>, lo: f64, hi: f64) -> Bins {
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let width = (hi - lo) / BINS as f64;
        let mut counts = vec![0; BINS];
        let mut clipped = 0;
        for x in values {
            let b = ((x - lo) / width).floor();
            if b < 0.0 || b >= BINS as f64 {
                // The maximum itself falls on the last bin's upper edge.
                clipped += usize::from(x != hi);
            }
            counts[(b.max(0.0) as usize).min(BINS - 1)] += 1;
        }
        Bins {
            lo,
            width,
            counts,
            clipped,
        }
    }
}

/// One histogram, computed once per analysis, on both axes.
pub struct Histogram {
    pub title: &'static str,
    pub defined: usize,
    /// Defined values exactly 0, left out of the bins.
    pub zeros: usize,
    linear: Bins,
    symlog: Bins,
    axis: SymLog,
}

impl Histogram {
    pub fn new(title: &'static str, values: &Scalars) -> Histogram {
        let defined = values.defined().count();
        let mut v: Vec<f64> = values.defined().filter(|&x| x != 0.0).collect();
        let zeros = defined - v.len();
        if v.is_empty() {
            return Histogram {
                title,
                defined,
                zeros,
                linear: Bins::empty(),
                symlog: Bins::empty(),
                axis: SymLog { scale: 1.0 },
            };
        }
        // Selections rather than a sort: linear in the values, a million of them or more.
        let mut at = |q: f64| {
            let k = ((v.len() - 1) as f64 * q).round() as usize;
            *v.select_nth_unstable_by(k, f64::total_cmp).1
        };
        let (mut lo, mut hi) = (at(0.005), at(0.995));
        let (min, max) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if hi <= lo {
            (lo, hi) = (min, max);
        }
        let linear = Bins::over(v.iter().copied(), lo, hi);
        // The median |value|, selected in place: the bins do not depend on the order.
        let middle = v.len() / 2;
        let scale = v
            .select_nth_unstable_by(middle, |a, b| a.abs().total_cmp(&b.abs()))
            .1
            .abs();
        let axis = SymLog { scale };
        let symlog = Bins::over(
            v.iter().map(|&x| axis.axis(x)),
            axis.axis(min),
            axis.axis(max),
        );
        Histogram {
            title,
            defined,
            zeros,
            linear,
            symlog,
            axis,
        }
    }

    /// Total of the bins (every defined value but the zeros, the clipped ones included).
    pub fn total(&self) -> usize {
        self.linear.counts.iter().sum()
    }

    /// Draws the histogram with vertical lines at `±marker` (if any), counts on a log scale
    /// with `log_counts`, values on the symmetric log axis with `log_x`. Returns the new marker
    /// if the user dragged one of the lines (or clicked in the plot to place it).
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        log_counts: bool,
        log_x: bool,
        marker: Option<(f64, egui::Color32)>,
    ) -> Option<f64> {
        let (bins, axis) = if log_x {
            (&self.symlog, Some(self.axis))
        } else {
            (&self.linear, None)
        };
        let to_axis = move |x: f64| axis.map_or(x, |a| a.axis(x));
        let from_axis = move |t: f64| axis.map_or(t, |a| a.value(t));
        let mut label = format!("{} ({} values", self.title, self.defined);
        if self.zeros > 0 {
            label += &format!(", {} exactly 0 not drawn", self.zeros);
        }
        if bins.clipped > 0 {
            label += &format!(
                ", {} beyond the 0.5–99.5% range clipped into the end bins",
                bins.clipped
            );
        }
        ui.label(label + ")");
        if self.total() == 0 {
            // No axis to draw, nor a value to read off it.
            return None;
        }
        let bars: Vec<Bar> = bins
            .counts
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let h = if log_counts {
                    (n as f64 + 1.0).log10()
                } else {
                    n as f64
                };
                Bar::new(bins.lo + (i as f64 + 0.5) * bins.width, h).width(bins.width)
            })
            .collect();
        let mut plot = Plot::new(self.title)
            .height(110.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .include_y(0.0)
            .y_axis_formatter(move |m, _| {
                if log_counts {
                    format!("{:.0}", 10f64.powf(m.value) - 1.0)
                } else {
                    format!("{:.0}", m.value)
                }
            });
        if let Some(axis) = axis {
            plot = plot
                .x_grid_spacer(move |input| axis.marks(input))
                .x_axis_formatter(move |m, _| short(axis.value(m.value)));
        }
        // The axis spans the bins, whatever the markers: were they counted in its bounds, a
        // line dragged past the last bar would widen the axis under a pointer held still, and
        // run away with the value.
        let span = bins.width * BINS as f64;
        let x_bounds = bins.lo - 0.02 * span..=bins.lo + 1.02 * span;
        let response = plot.show(ui, |p| {
            p.set_plot_bounds_x(x_bounds);
            // A bar's readout in values, not axis units: its range and its count.
            let readout = move |bar: &Bar, _: &BarChart| {
                let half = 0.5 * bar.bar_width;
                let n = if log_counts {
                    10f64.powf(bar.value) - 1.0
                } else {
                    bar.value
                };
                let (a, b) = (
                    from_axis(bar.argument - half),
                    from_axis(bar.argument + half),
                );
                let digits = edge_digits(a, b);
                format!(
                    "{} to {}: {n:.0}",
                    crate::numeric::significant(a, digits),
                    crate::numeric::significant(b, digits)
                )
            };
            p.bar_chart(BarChart::new(self.title, bars).element_formatter(Box::new(readout)));
            if let Some((m, colour)) = marker {
                p.vline(VLine::new("+", to_axis(m)).color(colour));
                p.vline(VLine::new("−", to_axis(-m)).color(colour));
            }
            // The pointer where it is: `pointer_coordinate` takes back the frame's drag, which
            // pans a plot that can be dragged (this one cannot).
            let pointer = p.ctx().input(|i| i.pointer.latest_pos());
            pointer.map(|at| p.plot_from_screen(at))
        });
        let r = &response.response;
        let (Some((m, _)), true) = (marker, r.dragged() || r.clicked()) else {
            return None;
        };
        // A drag held still asks for nothing new.
        response
            .inner
            .map(|pt| from_axis(pt.x).abs())
            .filter(|&v| v != m)
    }
}

/// Significant digits that tell a bin's edges `a` and `b` apart: three, or as many more as the
/// edges' size over the bin's width asks.
fn edge_digits(a: f64, b: f64) -> usize {
    let size = a.abs().max(b.abs());
    let width = (b - a).abs();
    if !(width > 0.0 && size.is_finite()) {
        return 3;
    }
    let needed = (size / width).log10().ceil() + 2.0;
    needed.clamp(3.0, 15.0) as usize
}

/// A tick label of a few significant digits.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-2..1e4).contains(&x.abs()) {
        format!("{}", (x * 100.0).round() / 100.0)
    } else {
        format!("{x:.0e}")
    }
}

/// The histograms of a document: the three quantities of the paper's method, and HK's K and H
/// at the faces, made the first time their colour mode asks (most sessions never do).
pub struct Histograms {
    pub edges: Histogram,
    pub vertices: Histogram,
    pub faces: Histogram,
    hk: [std::cell::OnceCell<Histogram>; 2],
}

impl Histograms {
    pub fn new(doc: &Document) -> Histograms {
        let a = &doc.analysis;
        // Each is a few selections and passes over its values: side by side, not in turn.
        let (edges, (vertices, faces)) = rayon::join(
            || Histogram::new("edge cross curvature", a.edge_curvature()),
            || {
                rayon::join(
                    || Histogram::new("vertex mean curvature", &a.sectional.paper.mean),
                    || Histogram::new("face curvature", &a.face_curvature),
                )
            },
        );
        Histograms {
            edges,
            vertices,
            faces,
            hk: Default::default(),
        }
    }

    /// The histogram of HK's K (`gaussian`) or H at the faces of `doc` (the document these
    /// histograms are of).
    pub fn hk(&self, doc: &Document, gaussian: bool) -> &Histogram {
        let hk = &doc.analysis.hk;
        self.hk[usize::from(!gaussian)].get_or_init(|| {
            if gaussian {
                Histogram::new("HK Gaussian curvature K", &hk.face_gaussian)
            } else {
                Histogram::new("HK mean curvature H", &hk.face_mean)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use egui_plot::GridInput;

    use super::{BINS, Histogram, LABEL_STEPS, SymLog, edge_digits};
    use crate::analysis::Scalars;
    use crate::numeric::significant;

    // A bar's readout tells its two edges apart, whatever the scale: every bin's range over
    // 0.1–0.6, 0.001–0.006 (each read "1e-03 to 1e-03" with two decimals) and 1000–1001.
    #[test]
    fn bar_readouts_tell_their_edges_apart() {
        let edge = |a: f64, b: f64| {
            let d = edge_digits(a, b);
            (significant(a, d), significant(b, d))
        };
        let width = 0.5 / BINS as f64;
        assert_eq!(
            edge(0.1 + 2.0 * width, 0.1 + 3.0 * width),
            ("0.1156".to_string(), "0.1234".to_string())
        );
        for (lo, hi) in [(0.1, 0.6), (0.001, 0.006), (1000.0, 1001.0), (-3.0, 3.0)] {
            let width = (hi - lo) / BINS as f64;
            for i in 0..BINS {
                let a = lo + i as f64 * width;
                let (x, y) = edge(a, a + width);
                assert_ne!(x, y, "bin {i} of {lo}..{hi}");
            }
        }
    }

    #[test]
    fn bins_span_the_inner_percentiles_and_count_the_rest_as_clipped() {
        // 1, 2, …, 1001 shuffled, an undefined value and a zero.
        let mut v: Vec<f64> = (0..=1000).map(|i| ((i * 389) % 1001 + 1) as f64).collect();
        v.push(f64::NAN);
        v.push(0.0);
        let h = Histogram::new("t", &Scalars::new(v));
        assert_eq!((h.linear.lo, h.linear.width), (6.0, 990.0 / BINS as f64));
        assert_eq!(h.defined, 1002);
        assert_eq!(h.zeros, 1, "the value 0 is counted, not binned");
        assert_eq!(h.total(), 1001);
        // 1..6 below the first bin, 997..=1001 past the last (996 is its upper edge).
        assert_eq!(h.linear.clipped, 10);
        let constant = Histogram::new("c", &Scalars::new(vec![2.0; 10]));
        assert_eq!(
            (constant.linear.lo, constant.linear.width),
            (1.5, 1.0 / BINS as f64)
        );
        // A flat-dominated mesh: the zeros neither fill a bin nor pull the range to 0.
        let mut flat = vec![0.0; 900];
        flat.extend((1..=100).map(|i| i as f64));
        let h = Histogram::new("f", &Scalars::new(flat));
        assert_eq!((h.defined, h.zeros, h.total()), (1000, 900, 100));
        assert_eq!(h.linear.lo, 1.0);
    }

    #[test]
    fn the_symmetric_log_axis_spreads_heavy_tails() {
        // A bulk within ±1 and 3% of crease values up to ±3000, as on a CAD mesh: more than
        // the 0.5% each side that the linear axis clips.
        let sign = |i: usize| if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        let mut v: Vec<f64> = (1..=970).map(|i| i as f64 / 970.0 * sign(i)).collect();
        v.extend((1..=30).map(|i| 100.0 * i as f64 * sign(i)));
        let h = Histogram::new("heavy", &Scalars::new(v));
        // Bars that hold at least 5% of the values: the bulk's.
        let wide = |counts: &[usize]| counts.iter().filter(|&&n| n >= 50).count();
        assert!(wide(&h.linear.counts) <= 2, "linear: {:?}", h.linear.counts);
        assert!(wide(&h.symlog.counts) >= 6, "symlog: {:?}", h.symlog.counts);
        assert_eq!(h.symlog.clipped, 0, "the log axis spans every value");
        assert_eq!(h.symlog.counts.iter().sum::<usize>(), 1000);
        // The median |value| is where the axis turns logarithmic: the 501st smallest of 1000,
        // 501/970 of the bulk. The axis inverts exactly.
        assert_eq!(h.axis.scale, 501.0 / 970.0);
        let a = SymLog { scale: 0.5 };
        for x in [-1e4, -3.0, -1e-3, 0.0, 2e-6, 0.5, 7.0, 1e5] {
            assert!((a.value(a.axis(x)) - x).abs() <= 1e-12 * x.abs().max(1.0));
        }
    }

    #[test]
    fn log_axis_labels_fall_on_round_values_and_do_not_crowd() {
        let a = SymLog { scale: 0.5 };
        let bounds = (a.axis(-3000.0), a.axis(3000.0));
        // A plot 400 points wide, with egui_plot's 8-point smallest grid step.
        let step = 8.0 * (bounds.1 - bounds.0) / 400.0;
        let marks = a.marks(GridInput {
            bounds,
            base_step_size: step,
        });
        let labelled: Vec<f64> = marks
            .iter()
            .filter(|m| m.step_size >= LABEL_STEPS * step)
            .map(|m| m.value)
            .collect();
        assert!(labelled.contains(&0.0));
        assert!(labelled.len() >= 5, "{labelled:?}");
        assert!(labelled.iter().any(|&t| t < 0.0) && labelled.iter().any(|&t| t > 0.0));
        for (i, &t) in labelled.iter().enumerate() {
            let x = a.value(t).abs();
            if x > 0.0 {
                let m = x / 10f64.powf(x.log10().floor());
                let round = [1.0, 2.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9);
                assert!(round, "label at {x} is not 1, 2 or 5 times a power of ten");
            }
            for &u in &labelled[i + 1..] {
                assert!((t - u).abs() >= LABEL_STEPS * step, "{t} and {u} crowd");
            }
        }
        assert!(
            marks
                .iter()
                .all(|m| (bounds.0..=bounds.1).contains(&m.value))
        );
        let none = a.marks(GridInput {
            bounds: (1.0, 1.0),
            base_step_size: step,
        });
        assert!(none.is_empty());
    }
}
