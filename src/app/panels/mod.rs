//! The side panels: the files opened together, the mesh report, the analysis settings and
//! classes, the histograms, the inspector of the picked face, and the largest patches.

pub mod analysis;
pub mod files;
pub mod histograms;
pub mod inspector;
pub mod mesh;
pub mod patches;

use eframe::egui;

use crate::analysis::Class;

/// A class's colour as egui's.
pub fn class_colour(c: Class) -> egui::Color32 {
    let [r, g, b] = c.colour();
    egui::Color32::from_rgb(r, g, b)
}

/// Adds a number field (a [`egui::DragValue`], or a slider with one) that shows `value` with
/// `digits` significant digits and edits it within `range`, and says whether the user changed
/// it. A field that loses focus reads its text back, which, left as it was, would round the
/// value to the digits it shows (and clamp it to the field's range): that is no change, and
/// the value stays exact.
pub fn number_field(
    ui: &mut egui::Ui,
    value: &mut f64,
    digits: usize,
    range: std::ops::RangeInclusive<f64>,
    add: impl FnOnce(&mut egui::Ui, &mut f64) -> egui::Response,
) -> bool {
    let before = *value;
    let response = add(ui, value);
    let read_back = crate::numeric::significant(before, digits)
        .parse::<f64>()
        .ok()
        .map(|v| v.clamp(*range.start(), *range.end()));
    if response.lost_focus() && *value != before && read_back == Some(*value) {
        *value = before;
        return false;
    }
    response.changed()
}

/// A value, or "undefined" with a reason.
pub fn value_or(x: Option<f64>, why: &str) -> String {
    match x {
        Some(x) => crate::numeric::significant(x, 7),
        None => format!("undefined ({why})"),
    }
}
