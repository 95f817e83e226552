//! The inspector of the picked face: its class, patch, vertices and curvature, and for each edge
//! the paper's quantities and the face across it (a click there selects that face); then each
//! vertex's normal, how far the other normal methods are from it, and its sectional curvature.

use eframe::egui;

use super::{class_colour, value_or};
use crate::analysis::NormalMethod;
use crate::analysis::normals::vertex_normal;
use crate::mesh::{EdgeKind, FaceId, HalfedgeId, VertexId};
use crate::pipeline::Document;

/// Why an edge's curvature is undefined, in words.
fn why(kind: EdgeKind) -> &'static str {
    match kind {
        EdgeKind::Boundary => "boundary edge",
        EdgeKind::NonManifold => "non-manifold edge",
        EdgeKind::Inconsistent => "orientation flips here",
        EdgeKind::Manifold => "degenerate configuration",
    }
}

/// Shows the face; returns a face to select instead, if the user clicked a neighbour.
/// `patch`: the face's patch and its face count, `None` while the patches of a new τ are
/// counted.
pub fn ui(
    ui: &mut egui::Ui,
    doc: &Document,
    face: FaceId,
    patch: Option<(u32, usize)>,
) -> Option<FaceId> {
    let mut select = None;
    let mesh = &doc.loaded.mesh;
    let topo = &doc.topology;
    let a = &doc.analysis;
    if face.idx() >= mesh.face_count() {
        return None;
    }
    let class = doc.segmentation.classes[face.idx()];
    ui.horizontal(|ui| {
        ui.heading(format!("face {}", face.0));
        ui.colored_label(class_colour(class), class.name());
    });
    ui.label(format!(
        "face curvature: {}",
        value_or(a.face_curvature.get(face.idx()), "no defined edge")
    ));
    match patch {
        Some((patch, size)) => {
            let s = if size == 1 { "" } else { "s" };
            ui.label(format!("patch {patch}: {size} face{s}"))
        }
        None => ui.label("patch: being counted for the new τ"),
    };
    ui.label(format!(
        "vertices: {}",
        mesh.face(face)
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    ));
    ui.separator();
    ui.label(format!("edges ({} curvature)", a.settings.curvature));
    egui::Grid::new("inspector edges")
        .num_columns(6)
        .striped(true)
        .show(ui, |ui| {
            for h in ["edge", "κ_AB", "κ(M)", "nM·nE", "sign", "across"] {
                ui.strong(h);
            }
            ui.end_row();
            for h in topo.face_halfedges(face) {
                let e = topo.edge(h);
                let [v0, v1] = topo.edge_vertices(e);
                let kind = topo.edge_kind(e);
                let k = a.edge_curvature().get(e.idx());
                ui.label(format!("{}–{}", v0.0, v1.0));
                ui.label(value_or(k, why(kind)));
                let (kappa_m, cos) = a.edge_factors(mesh, topo, e);
                ui.label(value_or(kappa_m, why(kind)));
                ui.label(value_or(cos, why(kind)));
                let tau = doc.segmentation.tau;
                ui.label(match k {
                    Some(k) if k > tau => "+",
                    Some(k) if k < -tau => "−",
                    Some(_) => "0",
                    None => "undefined",
                });
                let other = topo
                    .edge_halfedges(e)
                    .iter()
                    .map(|&o| topo.face(HalfedgeId(o)))
                    .find(|&f| f != face);
                match (kind, other) {
                    (EdgeKind::Manifold | EdgeKind::Inconsistent, Some(f)) => {
                        if ui.link(format!("face {}", f.0)).clicked() {
                            select = Some(f);
                        }
                    }
                    _ => {
                        ui.label("—");
                    }
                }
                ui.end_row();
            }
        });
    ui.separator();
    ui.label("vertices");
    for &v in mesh.face(face) {
        let v = VertexId(v);
        let p = mesh.position(v);
        let n = a.normals.get(v);
        ui.collapsing(
            format!("vertex {} ({:.4}, {:.4}, {:.4})", v.0, p.x, p.y, p.z),
            |ui| {
                match n {
                    Some(n) => ui.label(format!(
                        "{} normal ({:.5}, {:.5}, {:.5})",
                        a.settings.normals, n.x, n.y, n.z
                    )),
                    None => ui.label("no normal (isolated, or only degenerate faces)"),
                };
                if let Some(f) = a.normals.fallback(v) {
                    ui.label(format!("MVC fell back to angle weights: {}", f.name()));
                }
                if let Some(n) = n {
                    for m in NormalMethod::ALL
                        .into_iter()
                        .filter(|m| *m != a.settings.normals)
                    {
                        let other = vertex_normal(mesh, topo, &a.faces, v, m);
                        ui.label(match other {
                            Some(o) => format!("{m}: {:.3}° away", o.angle_between(n).to_degrees()),
                            None => format!("{m}: undefined"),
                        });
                    }
                }
                for (name, s) in [
                    ("sectional curvature", &a.sectional.paper),
                    ("classic estimate", &a.sectional.classic),
                ] {
                    ui.label(format!(
                        "{name} mean {} min {} max {}",
                        value_or(s.mean.get(v.idx()), "no neighbour"),
                        value_or(s.min.get(v.idx()), "no neighbour"),
                        value_or(s.max.get(v.idx()), "no neighbour"),
                    ));
                }
            },
        );
    }
    select
}
