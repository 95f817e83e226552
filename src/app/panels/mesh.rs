//! The mesh report: counts, boundary and non-manifold edges, welded vertices, normal fall-backs,
//! and the orientation warning with the switch to flip it.

use eframe::egui;

use crate::app::Figures;
use crate::numeric::significant;
use crate::pipeline::Document;
use crate::tables::size_text;

/// Shows the report (with the figures the caller keeps: the faces' total area, the normal
/// fall-backs); `flipped`: the orientation on screen or on its way. Returns `true` when the user
/// asks to flip it.
pub fn ui(ui: &mut egui::Ui, doc: &Document, flipped: bool, figures: &Figures) -> bool {
    let r = &doc.report;
    egui::Grid::new("mesh report")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            let mut row = |k: &str, v: String| {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            };
            row("format", doc.loaded.format.name().to_string());
            row("vertices", r.vertices.to_string());
            row("faces", r.faces.to_string());
            let arity: Vec<String> = r
                .faces_by_arity
                .iter()
                .map(|(k, n)| format!("{n}×{k}"))
                .collect();
            row("by arity", arity.join(", "));
            row("edges", r.edges.to_string());
            row("boundary edges", r.boundary_edges.to_string());
            row("non-manifold edges", r.nonmanifold_edges.to_string());
            row(
                "flipped-orientation edges",
                r.inconsistent_edges.to_string(),
            );
            row("non-manifold vertices", r.nonmanifold_vertices.to_string());
            row("isolated vertices", r.isolated_vertices.to_string());
            row("degenerate faces", r.degenerate_faces.to_string());
            row("welded vertices", r.welded_vertices.to_string());
            if r.collapsed_faces > 0 {
                row("faces repeating a vertex", r.collapsed_faces.to_string());
            }
            if r.dropped_facets > 0 {
                row("dropped faces (collapsed)", r.dropped_facets.to_string());
            }
            row("components", r.components.to_string());
            let undefined = || "undefined".to_string();
            row("genus", r.genus.map_or_else(undefined, |g| g.to_string()));
            row("Euler characteristic", r.euler_characteristic.to_string());
            row(
                "boundary loops",
                r.boundary_loops.map_or_else(undefined, |b| b.to_string()),
            );
            row("normal fall-backs", figures.normal_fallbacks.to_string());
            row("closed", if r.closed { "yes" } else { "no" }.to_string());
            if let Some(v) = r.signed_volume {
                row("volume", significant(v, 7));
            }
            row("box diagonal", size_text(r.bounding_box.diagonal()));
            row("surface area", size_text(figures.surface_area));
        });
    if r.inside_out() {
        ui.colored_label(
            egui::Color32::from_rgb(240, 160, 40),
            "The mesh is inside out (negative volume): convex and concave are swapped.",
        );
    }
    let mut flip = flipped;
    ui.checkbox(&mut flip, "Flip orientation")
        .on_hover_text("Reverse every face, swapping convex and concave");
    flip != flipped
}
