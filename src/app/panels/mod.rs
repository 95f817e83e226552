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

/// A value, or "undefined" with a reason.
pub fn value_or(x: Option<f64>, why: &str) -> String {
    match x {
        Some(x) => crate::numeric::significant(x, 7),
        None => format!("undefined ({why})"),
    }
}
