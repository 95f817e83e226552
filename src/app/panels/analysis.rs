//! The analysis settings (normal method, edge curvature, threshold, the HK baseline's
//! thresholds) and what they give: class counts and area shares in their colours, and the
//! number of patches.

use eframe::egui;

use super::{class_colour, number_field};
use crate::analysis::{Class, CurvatureMethod, NormalMethod, Settings};
use crate::app::controls::KeyboardOnClick;
use crate::numeric::significant;
use crate::pipeline::Document;

/// What the user changed.
#[derive(Default)]
pub struct Changes {
    pub settings: bool,
    pub tau: bool,
    pub hk_thresholds: bool,
}

/// `patches_pending`: the patch count of the current τ is still being computed.
/// `hk_thresholds`: the HK baseline's `[εK, εH]`.
pub fn ui(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    tau: &mut f64,
    hk_thresholds: &mut [f64; 2],
    doc: Option<&Document>,
    figures: &crate::app::Figures,
    patches_pending: bool,
) -> Changes {
    let mut changes = Changes::default();
    egui::ComboBox::from_label("Normals")
        .selected_text(settings.normals.name())
        .show_ui(ui, |ui| {
            for m in NormalMethod::ALL {
                changes.settings |= ui
                    .selectable_value(&mut settings.normals, m, m.name())
                    .changed();
            }
        });
    egui::ComboBox::from_label("Edge curvature")
        .selected_text(settings.curvature.name())
        .show_ui(ui, |ui| {
            for m in CurvatureMethod::ALL {
                changes.settings |= ui
                    .selectable_value(&mut settings.curvature, m, m.name())
                    .changed();
            }
        });
    let max = figures.max_kappa;
    ui.horizontal(|ui| {
        changes.tau |= number_field(ui, tau, 4, 0.0..=max, |ui, tau| {
            ui.add(
                egui::Slider::new(tau, 0.0..=max)
                    .logarithmic(true)
                    // egui's default low end, 1e-6, is above every κ of a mesh a million
                    // units across: seven decades below the largest, at any scale.
                    .smallest_positive(max * 1e-7)
                    // Only the slider's own edits stay in its range: a τ past the largest |κ|
                    // (typed, or saved from another mesh) is left to the exact field below
                    // to show, where clamping this copy showed the slider's end instead.
                    .clamping(egui::SliderClamping::Edits)
                    .custom_formatter(|x, _| significant(x, 4))
                    .text("τ"),
            )
            .keyboard_on_click()
        });
        changes.tau |= number_field(ui, tau, 7, 0.0..=f64::MAX, |ui, tau| {
            ui.add(
                egui::DragValue::new(tau)
                    .speed(max * 1e-3)
                    .range(0.0..=f64::MAX)
                    .custom_formatter(|x, _| significant(x, 7)),
            )
            .on_hover_text("Threshold τ, exact")
        });
    });
    if let Some(doc) = doc {
        let seg = &doc.segmentation;
        let shares = figures.area_shares;
        let faces = seg.classes.len().max(1) as f64;
        egui::Grid::new("classes").num_columns(5).show(ui, |ui| {
            ui.label("");
            ui.label("faces");
            ui.label("% faces");
            ui.label("% area");
            ui.label("HK %")
                .on_hover_text("% of faces in each class by the HK baseline (Besl and Jain)");
            ui.end_row();
            for c in Class::ALL {
                ui.horizontal(|ui| {
                    let (r, _) =
                        ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                    ui.painter().rect_filled(r, 2.0, class_colour(c));
                    ui.label(c.name());
                });
                let n = seg.counts[c as usize];
                ui.label(n.to_string());
                ui.label(format!("{:.1}", 100.0 * n as f64 / faces));
                ui.label(format!("{:.1}", 100.0 * shares[c as usize]));
                ui.label(format!(
                    "{:.1}",
                    100.0 * doc.hk_counts[c as usize] as f64 / faces
                ));
                ui.end_row();
            }
        });
        if patches_pending {
            ui.label("patches: counting…");
        } else {
            ui.label(format!("patches: {}", seg.patch_count));
        }
    }
    // Drag steps follow the mesh's own K and H (their colour-map ranges), whatever its scale.
    let [k_range, h_range] = [figures.ranges[2], figures.ranges[3]];
    ui.horizontal(|ui| {
        ui.label("HK thresholds:");
        let [eps_k, eps_h] = hk_thresholds;
        for (eps, name, range, why) in [
            (
                eps_k,
                "εK",
                k_range,
                "A face is an HK saddle only where K < −εK (K in 1/length²)",
            ),
            (
                eps_h,
                "εH",
                h_range,
                "HK flat where |H| ≤ εH and |K| ≤ εK; otherwise, unless a saddle, convex or \
                 concave by the sign of H (H in 1/length)",
            ),
        ] {
            ui.label(name);
            changes.hk_thresholds |= number_field(ui, eps, 7, 0.0..=f64::MAX, |ui, eps| {
                ui.add(
                    egui::DragValue::new(eps)
                        .speed(range * 5e-3)
                        .range(0.0..=f64::MAX)
                        // Seven significant digits, as the report writes numbers: a large
                        // threshold typed in would otherwise widen the panel.
                        .custom_formatter(|x, _| significant(x, 7)),
                )
                .on_hover_text(why)
            });
        }
    });
    changes
}
