//! The patches panel: how many patches the threshold makes, and the largest by area, each a
//! link to its first face (selected and shown in the inspector).

use eframe::egui;

use super::class_colour;
use crate::analysis::patches::PatchSummary;
use crate::mesh::FaceId;

/// How many of the largest patches the panel lists.
pub const LISTED: usize = 12;

/// The `count` patches and the largest of them, `(patch, summary)` by decreasing area (`None`
/// while a new τ's patches are counted); returns a face to select if a patch was clicked.
pub fn ui(
    ui: &mut egui::Ui,
    count: usize,
    largest: Option<&[(u32, PatchSummary)]>,
) -> Option<FaceId> {
    let Some(largest) = largest else {
        ui.label("counting the patches of the new τ…");
        return None;
    };
    let s = if count == 1 { "" } else { "es" };
    ui.label(format!("{count} patch{s}; the largest by area:"));
    let mut select = None;
    egui::Grid::new("patches")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            for h in ["patch", "class", "faces", "% area"] {
                ui.strong(h);
            }
            ui.end_row();
            for (id, p) in largest {
                if ui
                    .link(format!("patch {id}"))
                    .on_hover_text(format!("select face {}, its first", p.first_face.0))
                    .clicked()
                {
                    select = Some(p.first_face);
                }
                // The class as its colour, named on hover: the class table above has the names.
                let (rect, swatch) =
                    ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                ui.painter().rect_filled(rect, 2.0, class_colour(p.class));
                swatch.on_hover_text(p.class.name());
                ui.label(p.faces.to_string());
                ui.label(format!("{:.1}", 100.0 * p.share));
                ui.end_row();
            }
        });
    select
}

/// The `n` largest of `patches` by area (ties by number), with their numbers. Ordered by
/// share, which stays finite where areas overflow.
pub fn largest(patches: &[PatchSummary], n: usize) -> Vec<(u32, PatchSummary)> {
    let mut all: Vec<(u32, PatchSummary)> = patches
        .iter()
        .enumerate()
        .map(|(i, p)| (i as u32, *p))
        .collect();
    let by_area = |a: &(u32, PatchSummary), b: &(u32, PatchSummary)| {
        b.1.share.total_cmp(&a.1.share).then(a.0.cmp(&b.0))
    };
    if all.len() > n {
        all.select_nth_unstable_by(n, by_area);
        all.truncate(n);
    }
    all.sort_by(by_area);
    all
}

#[cfg(test)]
mod tests {
    use super::largest;
    use crate::analysis::Class;
    use crate::analysis::patches::PatchSummary;
    use crate::mesh::FaceId;

    #[test]
    fn largest_by_share_then_number() {
        // Areas past f64 are all infinite; their shares still tell them apart.
        let patch = |share: f64| PatchSummary {
            first_face: FaceId(0),
            class: Class::Convex,
            faces: 1,
            area: f64::INFINITY,
            share,
            centroid: None,
            curvature: None,
        };
        let patches: Vec<PatchSummary> = [0.1, 0.3, 0.2, 0.3, 0.1].map(patch).to_vec();
        let ids = |n| largest(&patches, n).iter().map(|p| p.0).collect::<Vec<_>>();
        assert_eq!(ids(3), [1, 3, 2]);
        assert_eq!(ids(10), [1, 3, 2, 0, 4]);
        assert_eq!(ids(0), Vec::<u32>::new());
    }
}
