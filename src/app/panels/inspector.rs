//! The inspector of the picked face: its class, patch, vertices and curvature, and for each edge
//! the chosen method's curvature, with the paper's factors (or, for the normal-variation
//! variant, the paper's value beside it), and the face across it (a click there selects that
//! face); then each
//! vertex's normal, how far the other normal methods are from it, and its sectional curvature.

use eframe::egui;

use super::{class_colour, value_or};
use crate::analysis::normals::vertex_normal;
use crate::analysis::{CurvatureMethod, NormalMethod};
use crate::mesh::{EdgeKind, FaceId, VertexId};
use crate::numeric::significant;
use crate::pipeline::Document;

/// Why an edge's values are undefined, in words, given whether its curvature is defined, and
/// (for the paper's method) its factors: `None` if nothing is.
fn why(
    kind: EdgeKind,
    curvature: bool,
    factors: bool,
    method: CurvatureMethod,
) -> Option<&'static str> {
    let paper = method == CurvatureMethod::Paper;
    Some(match kind {
        _ if curvature && (factors || !paper) => return None,
        EdgeKind::Boundary => "a boundary edge (one face): undefined",
        EdgeKind::NonManifold => "a non-manifold edge (three or more faces): undefined",
        EdgeKind::Inconsistent => {
            "its faces traverse it the same way (the orientation flips): undefined"
        }
        EdgeKind::Manifold if !paper => {
            "D = C, or a far vertex without a normal (only degenerate faces): κ'_AB undefined"
        }
        EdgeKind::Manifold if curvature => {
            "M = E or D = C (coplanar or degenerate faces): κ_AB is 0 by rule, its factors \
             undefined"
        }
        EdgeKind::Manifold => "nM undefined (the four normals cancel): κ_AB and nM·nE undefined",
    })
}

/// Rows of edges and vertices listed for a face: a 20000-gon's would be laid out every frame.
const ROWS: usize = 64;

/// A value to `digits` significant digits, or "undefined" (the reason is listed under the
/// table, to keep it narrow).
fn value(x: Option<f64>, digits: usize) -> String {
    x.map_or("undefined".into(), |x| significant(x, digits))
}

/// Shows the face; returns a face to select instead, if the user clicked a neighbour.
/// `patch`: the face's patch and its face count, `None` while the patches of a new τ are
/// counted. `looked_up`: a vertex of the face looked up by number, listed wherever it is in the
/// face, and whether to open its entry now.
pub fn ui(
    ui: &mut egui::Ui,
    doc: &Document,
    face: FaceId,
    patch: Option<(u32, usize)>,
    looked_up: Option<(VertexId, bool)>,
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
    let hk = &a.hk;
    ui.label(format!(
        "HK baseline: K {}, H {}, {}",
        value_or(
            hk.face_gaussian.get(face.idx()),
            hk.undefined_because(face, true)
        ),
        value_or(
            hk.face_mean.get(face.idx()),
            hk.undefined_because(face, false)
        ),
        doc.hk_classes[face.idx()].name()
    ));
    match patch {
        Some((patch, size)) => {
            let s = if size == 1 { "" } else { "s" };
            ui.label(format!("patch {patch}: {size} face{s}"))
        }
        None => ui.label("patch: being counted for the new τ"),
    };
    let corners = mesh.face(face);
    let mut listed: Vec<String> = corners.iter().take(ROWS).map(u32::to_string).collect();
    if corners.len() > ROWS {
        listed.push(format!("… ({} in all)", corners.len()));
    }
    ui.label(format!("vertices: {}", listed.join(", ")));
    ui.separator();
    ui.label(format!("edges ({} curvature)", a.settings.curvature));
    let mut reasons = Vec::new();
    let method = a.settings.curvature;
    let heads: &[&str] = match method {
        CurvatureMethod::Paper => &["edge", "κ_AB", "κ(M)", "nM·nE", "sign", "across"],
        CurvatureMethod::Normal => &["edge", "κ'_AB", "paper's κ_AB", "sign", "across"],
    };
    // Scrolled sideways where wider than the panel (long vertex numbers): a panel that grew
    // on a click would shrink the view and move the face picked from under the pointer.
    egui::ScrollArea::horizontal()
        .id_salt("inspector edges")
        .show(ui, |ui| {
            egui::Grid::new("inspector edges")
                .num_columns(heads.len())
                .striped(true)
                .show(ui, |ui| {
                    for h in heads {
                        ui.strong(*h);
                    }
                    ui.end_row();
                    for h in topo.face_halfedges(face).take(ROWS) {
                        let e = topo.edge(h);
                        let [v0, v1] = topo.edge_vertices(e);
                        let kind = topo.edge_kind(e);
                        let k = a.edge_curvature().get(e.idx());
                        let name = format!("{}–{}", v0.0, v1.0);
                        // κ_AB to the report's seven digits; its two factors shorter, so that the
                        // table fits the panel rather than widen it (and shrink the view) on a
                        // click.
                        let (cells, factors) = match method {
                            CurvatureMethod::Paper => {
                                let (kappa_m, cos) = a.edge_factors(mesh, topo, e);
                                let cells = vec![
                                    name.clone(),
                                    value(k, 7),
                                    value(kappa_m, 4),
                                    value(cos, 4),
                                ];
                                (cells, kappa_m.is_some() && cos.is_some())
                            }
                            CurvatureMethod::Normal => {
                                let paper = a.edges.paper.get(e.idx());
                                (vec![name.clone(), value(k, 7), value(paper, 7)], true)
                            }
                        };
                        let why = why(kind, k.is_some(), factors, method);
                        for text in cells {
                            let label = ui.label(text);
                            if let Some(why) = why {
                                label.on_hover_text(why);
                            }
                        }
                        if let Some(why) = why {
                            reasons.push(format!("{name}: {why}"));
                        }
                        let tau = doc.segmentation.tau;
                        ui.label(match k {
                            Some(k) if k > tau => "+",
                            Some(k) if k < -tau => "−",
                            Some(_) => "0",
                            // κ_AB says it is undefined, and the reason is under the table.
                            None => "—",
                        });
                        let other = topo
                            .two_faces(e)
                            .and_then(|pair| pair.into_iter().find(|&f| f != face));
                        match other {
                            Some(f) => {
                                if ui.link(f.0.to_string()).clicked() {
                                    select = Some(f);
                                }
                            }
                            None => {
                                ui.label("—");
                            }
                        }
                        ui.end_row();
                    }
                });
        });
    let more = corners.len().saturating_sub(ROWS);
    if more > 0 {
        ui.weak(format!(
            "and {more} more edges, not listed (the edge CSV has them all)"
        ));
    }
    for r in reasons {
        ui.weak(r);
    }
    ui.separator();
    ui.label("vertices");
    // The first rows, and the vertex looked up by number wherever it is in the face.
    let open = looked_up.and_then(|(v, now)| now.then_some(v));
    let looked_up = looked_up
        .map(|(v, _)| v)
        .filter(|v| corners[ROWS.min(corners.len())..].contains(&v.0));
    for v in corners
        .iter()
        .take(ROWS)
        .map(|&v| VertexId(v))
        .chain(looked_up)
    {
        let p = mesh.position(v);
        let n = a.normals.get(v);
        egui::CollapsingHeader::new(format!(
            "vertex {} ({}, {}, {})",
            v.0,
            significant(p.x, 7),
            significant(p.y, 7),
            significant(p.z, 7)
        ))
        .open((open == Some(v)).then_some(true))
        .show(ui, |ui| {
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
        });
    }
    select
}
