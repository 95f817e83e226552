//! The view and what is drawn over it: the hover text, the legend of the colours, the drop
//! hint, and the status bar under it.

use eframe::egui;

use super::jobs::Source;
use super::{MeshsegApp, panels};
use crate::analysis::Class;
use crate::numeric::significant;
use crate::render::ColourMode;

/// What the view says over a mesh whose every face is degenerate.
pub(super) const NOTHING_TO_DRAW: &str =
    "Every face is degenerate (no area): nothing to draw but the wireframe (W)";

impl MeshsegApp {
    pub(super) fn status(&mut self, ui: &mut egui::Ui) {
        let (mut cancel, mut stop_listing) = (false, false);
        ui.horizontal(|ui| {
            if let Some(listing) = &self.listing {
                ui.spinner();
                let first = listing.paths.first().map(|p| p.display().to_string());
                let more = match listing.paths.len() {
                    0 | 1 => String::new(),
                    n => format!(" and {} more", n - 1),
                };
                ui.label(format!("listing {}{more}", first.unwrap_or_default()));
                stop_listing = ui.button("Stop listing").clicked();
            }
            if let Some(job) = &self.job {
                let (fraction, stage) = job.progress();
                let what = match &job.request.source {
                    Source::File { path, .. } => format!("opening {}", path.display()),
                    Source::Default => "opening the default mesh".to_string(),
                    Source::Shown => "analysing".to_string(),
                };
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .text(format!("{what}: {stage}"))
                        .desired_width(320.0),
                );
                cancel = ui.button("Cancel").clicked();
            }
            if let Some(first) = self.exports_queued().first() {
                ui.spinner();
                let more = match self.exports_queued().len() {
                    1 => String::new(),
                    n => format!(" and {} more", n - 1),
                };
                ui.label(format!("saving {}{more}", first.display()));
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
                // The class drawn, as the tooltip names it.
                let class = match v.draw.colour {
                    ColourMode::HkClass => format!("HK {}", doc.hk_classes[f.idx()].name()),
                    _ => doc.segmentation.classes[f.idx()].name().to_string(),
                };
                ui.label(format!("under the pointer: face {} ({class})", f.0));
            }
        });
        if cancel {
            self.cancel();
        }
        if stop_listing {
            self.cancel_listing();
        }
    }

    pub(super) fn central(&mut self, ui: &mut egui::Ui) {
        let (Some(v), Some(rs), None) = (&mut self.viewport, &self.rs, &self.view_error) else {
            // Nothing is drawn, so nothing is under the pointer (the status bar reads this).
            if let Some(v) = &mut self.viewport {
                v.hovered = None;
            }
            let why = self.view_error.as_deref();
            let why = why.unwrap_or("No GPU adapter: the 3D view is unavailable.");
            ui.centered_and_justified(|ui| ui.label(why));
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
                    // The class drawn: at the thresholds set.
                    let hk = doc.hk_classes[f.idx()].name();
                    format!("face {}: HK {hk} (paper's method: {class})", f.0)
                }
                ColourMode::HkGaussian | ColourMode::HkMean => {
                    let hk = &doc.analysis.hk;
                    let k = panels::value_or(
                        hk.face_gaussian.get(f.idx()),
                        hk.undefined_because(f, true),
                    );
                    let h =
                        panels::value_or(hk.face_mean.get(f.idx()), hk.undefined_because(f, false));
                    format!("face {}: K {k}, H {h}", f.0)
                }
                ColourMode::Patch if self.patches.is_none() => {
                    let patch = doc.segmentation.patch_of_face[f.idx()];
                    format!("face {}: patch {patch}, {class}", f.0)
                }
                _ => format!("face {}: {class}, face curvature {k}", f.0),
            };
            response.clone().on_hover_text_at_pointer(text);
        }
        self.legend(ui, rect);
        // A mesh of collinear or collapsed faces draws nothing: the view says why it is empty.
        // (The count first: only a mesh of degenerate faces alone is looked at face by face.)
        if let (Some(doc), Some(v)) = (&self.doc, &self.viewport)
            && doc.report.degenerate_faces == doc.report.faces
            && !v.draw.wireframe
            && !crate::analysis::face::any_face_covers_area(&doc.loaded.mesh)
        {
            let at = egui::Rect::from_center_size(rect.center(), egui::vec2(rect.width(), 40.0));
            // Not selectable: a drag over it still turns the view.
            ui.put(at, egui::Label::new(NOTHING_TO_DRAW).selectable(false));
        }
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
    pub(super) fn legend(&self, ui: &egui::Ui, rect: egui::Rect) {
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
                // The ends' labels stand over the bar, not centred on its ends: centred, the
                // minus sign of the left one fell outside the view.
                for (x, align, label) in [
                    (0.0, egui::Align2::LEFT_BOTTOM, significant(-range, 3)),
                    (w * 0.5, egui::Align2::CENTER_BOTTOM, "0".into()),
                    (w, egui::Align2::RIGHT_BOTTOM, significant(range, 3)),
                ] {
                    p.text(
                        egui::pos2(origin.x + x, origin.y - h - 4.0),
                        align,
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
}
