//! The menus, the toolbar, the lighting sliders and the keyboard: what the user drives the
//! viewer with, the list of its mouse and key controls, and the About window.

use eframe::egui::{self, Key};

use super::MeshsegApp;
use super::opening::{DialogPurpose, Export};
use crate::analysis::Class;
use crate::render::{ColourMode, EdgeColouring, Shading, UpAxis, ViewAngle};

/// The viewer's controls, as the Help window and the README list them.
pub const CONTROLS: &[(&str, &str)] = &[
    ("left drag", "orbit"),
    ("right or middle drag, Shift + left drag", "pan"),
    ("wheel", "zoom toward the cursor"),
    ("double-click, F", "fit the mesh"),
    ("Shift+F", "frame the selected face"),
    (
        "click",
        "pick a face: highlight it and show it in the inspector",
    ),
    ("1 / 2 / 3", "flat / Gouraud / MVC-Phong shading"),
    ("W", "wireframe"),
    (
        "Left / Right",
        "previous / next file, of several opened together",
    ),
    ("Ctrl+O", "open files"),
    ("Ctrl+R", "reload the file"),
    ("drop files or a folder", "open them"),
];

/// The keys pressed this frame that the viewer acts on.
struct Keys {
    /// 1, 2, 3: flat, Gouraud, MVC-Phong.
    shading: [bool; 3],
    wireframe: bool,
    fit: bool,
    frame_selection: bool,
    open: bool,
    reload: bool,
    /// Files to step through the list: −1 for Left, 1 for Right.
    step: isize,
}

/// egui gives the keyboard to a number field that is clicked, but not to a slider: this gives
/// it to a slider clicked or dragged too, so that the arrow keys then move it instead of
/// stepping through the files.
pub(super) trait KeyboardOnClick {
    fn keyboard_on_click(self) -> Self;
}

impl KeyboardOnClick for egui::Response {
    fn keyboard_on_click(self) -> Self {
        // While the slider's number field has (or has just had) the keyboard, the response is
        // the field's: a click on the field keeps it there, and a press on the rail, which
        // takes it from the field once it is a click, gives it to the slider a frame or two
        // later, when the response is the slider's again (frames are asked for meanwhile).
        // The mark is matched by where the slider starts (the field's width follows its
        // number) and lasts a second, a little longer than a click may (egui's 0.8 s), so
        // that no later focus change hands the keys to a slider nobody clicked.
        let rail_press = egui::Id::unique("meshseg: a slider's rail pressed from its field");
        let now = self.ctx.input(|i| i.time);
        if let Some((at, set)) = self
            .ctx
            .data(|d| d.get_temp::<(egui::Pos2, f64)>(rail_press))
        {
            let due = at == self.rect.min && !self.has_focus() && !self.lost_focus();
            if due || now - set > 1.0 {
                self.ctx
                    .data_mut(|d| d.remove::<(egui::Pos2, f64)>(rail_press));
            }
            if due && now - set <= 1.0 {
                self.request_focus();
                return self;
            }
            if !due && now - set <= 1.0 {
                self.ctx.request_repaint();
            }
        }
        if !(self.clicked() || self.drag_started()) {
            return self;
        }
        let typed_in = self.lost_focus() || self.has_focus() && self.ctx.text_edit_focused();
        // The sliders are laid out in the global style.
        let on_rail = self.interact_pointer_pos().is_some_and(|p| {
            p.x <= self.rect.left() + self.ctx.global_style().spacing.slider_width
        });
        if typed_in && on_rail {
            self.ctx
                .data_mut(|d| d.insert_temp(rail_press, (self.rect.min, now)));
            self.ctx.request_repaint();
        } else if !typed_in && !self.has_focus() {
            self.request_focus();
        }
        self
    }
}

impl MeshsegApp {
    pub(super) fn keys(&mut self, ctx: &egui::Context) {
        // Typing is the field's; a focused slider or button takes only the arrow keys (below).
        if ctx.text_edit_focused() {
            return;
        }
        let keys = ctx.input(|i| {
            // The single keys only alone (Shift aside): Ctrl+W or Alt+← mean something else
            // to the desktop, and a later shortcut of that name should not fire them too.
            let m = i.modifiers;
            let alone = |k| i.key_pressed(k) && !(m.alt || m.ctrl || m.command || m.mac_cmd);
            Keys {
                shading: [Key::Num1, Key::Num2, Key::Num3].map(|k| alone(k) && !m.shift),
                wireframe: alone(Key::W) && !m.shift,
                fit: alone(Key::F) && !m.shift,
                frame_selection: alone(Key::F) && m.shift,
                open: m.command && i.key_pressed(Key::O),
                reload: m.command && i.key_pressed(Key::R),
                step: [(Key::ArrowLeft, -1), (Key::ArrowRight, 1)]
                    .into_iter()
                    .filter(|&(k, _)| alone(k) && !m.shift)
                    .map(|(_, by)| by)
                    .sum(),
            }
        });
        if keys.reload {
            self.reload(Some(ctx.clone()));
        }
        // A focused widget (a slider) takes the arrow keys for itself.
        if keys.step != 0 && ctx.memory(|m| m.focused().is_none()) {
            self.step_file(keys.step, Some(ctx.clone()));
        }
        let shadings = [Shading::Flat, Shading::Gouraud, Shading::Phong];
        for (pressed, s) in keys.shading.into_iter().zip(shadings) {
            if pressed {
                self.set_shading(s);
            }
        }
        if keys.wireframe {
            self.toggle_wireframe();
        }
        if keys.frame_selection {
            self.frame_selection();
        } else if keys.fit
            && let Some(v) = &mut self.viewport
        {
            v.fit();
        }
        if keys.open {
            self.start_dialog(DialogPurpose::Open, ctx);
        }
    }

    pub(super) fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                // One file dialog at a time: a second would take the first's answer.
                let idle = !self.dialog_open();
                let busy = "A file dialog is open";
                if ui
                    .add_enabled(idle, egui::Button::new("Open…"))
                    .on_disabled_hover_text(busy)
                    .clicked()
                {
                    self.start_dialog(DialogPurpose::Open, ui.ctx());
                    ui.close();
                }
                if ui
                    .add_enabled(idle, egui::Button::new("Open folder…"))
                    .on_hover_text(
                        "Every mesh file in a folder, to step through with the arrow keys",
                    )
                    .on_disabled_hover_text(busy)
                    .clicked()
                {
                    self.start_dialog(DialogPurpose::OpenFolder, ui.ctx());
                    ui.close();
                }
                let file = self.reload_target().is_some();
                if ui
                    .add_enabled(file, egui::Button::new("Reload (Ctrl+R)"))
                    .clicked()
                {
                    self.reload(Some(ui.ctx().clone()));
                    ui.close();
                }
                let mut watch = self.prefs.watch;
                if ui
                    .checkbox(&mut watch, "Watch the file")
                    .on_hover_text("Reload the file whenever it changes on disk, keeping the view")
                    .changed()
                {
                    self.set_watch(watch);
                }
                let several = self.files.len() > 1;
                for (label, by) in [("Next file (Right)", 1), ("Previous file (Left)", -1)] {
                    if ui.add_enabled(several, egui::Button::new(label)).clicked() {
                        self.step_file(by, Some(ui.ctx().clone()));
                        ui.close();
                    }
                }
                ui.menu_button("Recent", |ui| {
                    let recent = self.prefs.recent.clone();
                    if recent.is_empty() {
                        ui.label("none yet");
                    }
                    for p in recent {
                        if ui.button(p.display().to_string()).clicked() {
                            self.open(p, Some(ui.ctx().clone()));
                            ui.close();
                        }
                    }
                });
                if ui.button("Default mesh").clicked() {
                    self.open_default(Some(ui.ctx().clone()));
                    ui.close();
                }
                ui.separator();
                let has = self.doc.is_some();
                for (label, purpose) in [
                    ("Screenshot as PNG…", Export::Screenshot),
                    ("Segmented mesh as PLY…", Export::Ply),
                    ("Faces CSV…", Export::FacesCsv),
                    ("Edges CSV…", Export::EdgesCsv),
                    ("Vertices CSV…", Export::VerticesCsv),
                    ("Patches CSV…", Export::PatchesCsv),
                ] {
                    if ui
                        .add_enabled(has && idle, egui::Button::new(label))
                        .on_disabled_hover_text(if has { busy } else { "No mesh is shown" })
                        .clicked()
                    {
                        self.start_dialog(DialogPurpose::Export(purpose), ui.ctx());
                        ui.close();
                    }
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                for view in ViewAngle::ALL {
                    if ui.button(format!("{} view", view.name())).clicked() {
                        if let Some(v) = &mut self.viewport {
                            v.set_view(view);
                            v.fit();
                        }
                        ui.close();
                    }
                }
                ui.separator();
                let up = self.up_axis();
                for axis in UpAxis::ALL {
                    let label = format!("+{} up", axis.name().to_uppercase());
                    if ui.radio(up == Some(axis), label).clicked() {
                        self.set_up_axis(axis);
                        ui.close();
                    }
                }
                ui.separator();
                if ui.button("Fit (F)").clicked() {
                    if let Some(v) = &mut self.viewport {
                        v.fit();
                    }
                    ui.close();
                }
                let selected = self.selected.is_some();
                if ui
                    .add_enabled(selected, egui::Button::new("Frame the selection (Shift+F)"))
                    .clicked()
                {
                    self.frame_selection();
                    ui.close();
                }
                if ui.button("Reset view").clicked() {
                    if let Some(v) = &mut self.viewport {
                        v.reset();
                    }
                    ui.close();
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Mouse and keys").clicked() {
                    self.show_controls = true;
                    ui.close();
                }
                if ui.button("About meshseg").clicked() {
                    self.show_about = true;
                    ui.close();
                }
            });
        });
    }

    pub(super) fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let current = self.shading();
            for (s, label) in [
                (Shading::Flat, "Flat (1)"),
                (Shading::Gouraud, "Gouraud (2)"),
                (Shading::Phong, "MVC-Phong (3)"),
            ] {
                if ui.selectable_label(current == Some(s), label).clicked() {
                    self.set_shading(s);
                }
            }
            ui.separator();
            let colour = self.viewport.as_ref().map(|v| v.draw.colour);
            for (c, label) in [
                (ColourMode::Class, "Classes"),
                (ColourMode::FaceCurvature, "Face curvature"),
                (ColourMode::VertexCurvature, "Vertex curvature"),
                (ColourMode::Plain, "Plain"),
                (ColourMode::HkClass, "HK classes"),
                (ColourMode::HkGaussian, "HK K"),
                (ColourMode::HkMean, "HK H"),
                (ColourMode::Patch, "Patches"),
            ] {
                let button = ui.selectable_label(colour == Some(c), label);
                let button = match c {
                    ColourMode::HkClass => button.on_hover_text(
                        "The comparison baseline (Besl and Jain): classes from the signs of the \
                         Gaussian and mean curvature, in the same colours",
                    ),
                    ColourMode::Patch => button.on_hover_text(
                        "Each patch (connected faces of one class) in a colour of its own",
                    ),
                    ColourMode::HkGaussian => button.on_hover_text(
                        "The HK baseline's Gaussian curvature (angle defect over the mixed \
                         area), averaged to faces",
                    ),
                    ColourMode::HkMean => button.on_hover_text(
                        "The HK baseline's mean curvature (cotangent Laplacian), averaged to \
                         faces",
                    ),
                    _ => button,
                };
                if button.clicked() {
                    self.set_colour(c);
                }
            }
            ui.separator();
            let mut wire = self.viewport.as_ref().is_some_and(|v| v.draw.wireframe);
            if ui.checkbox(&mut wire, "Wireframe (W)").changed() {
                self.toggle_wireframe();
            }
            let mut signs = self.prefs.edge_signs;
            if ui
                .checkbox(&mut signs, "Edge signs")
                .on_hover_text("Colour every edge by the sign of its cross curvature: blue above τ, red below −τ")
                .changed()
            {
                self.prefs.edge_signs = signs;
                if let Some(v) = &mut self.viewport {
                    v.draw.edge_colouring = if signs {
                        EdgeColouring::Sign
                    } else {
                        EdgeColouring::Plain
                    };
                    v.draw.wireframe |= signs;
                    self.prefs.wireframe = v.draw.wireframe;
                    v.invalidate();
                }
            }
        });
    }

    pub(super) fn lighting(&mut self, ui: &mut egui::Ui) {
        let Some(v) = &mut self.viewport else { return };
        let l = &mut v.draw.lighting;
        let mut changed = false;
        changed |= ui
            .add(egui::Slider::new(&mut l.ambient, 0.0..=1.0).text("ambient"))
            .keyboard_on_click()
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut l.diffuse, 0.0..=1.0).text("diffuse"))
            .keyboard_on_click()
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut l.specular, 0.0..=1.0).text("specular"))
            .keyboard_on_click()
            .changed();
        changed |= ui
            .add(
                egui::Slider::new(&mut l.shininess, 1.0..=256.0)
                    .logarithmic(true)
                    .text("shininess"),
            )
            .keyboard_on_click()
            .changed();
        if changed {
            (
                self.prefs.ambient,
                self.prefs.diffuse,
                self.prefs.specular,
                self.prefs.shininess,
            ) = (l.ambient, l.diffuse, l.specular, l.shininess);
            v.invalidate();
        }
    }

    /// Where the help windows open: in the view's corner, clear of the menu and toolbar
    /// (egui's default put them over both).
    fn help_window(&self, title: &'static str) -> egui::Window<'static> {
        let window = egui::Window::new(title);
        // A view not drawn yet (a first mesh that failed) has no rect.
        match self.viewport.as_ref().filter(|v| v.rect.is_positive()) {
            Some(v) => window.default_pos(v.rect.left_top() + egui::vec2(24.0, 24.0)),
            None => window,
        }
    }

    pub(super) fn controls_window(&mut self, ctx: &egui::Context) {
        let mut open = self.show_controls;
        self.help_window("Mouse and keys")
            .open(&mut open)
            .show(ctx, |ui| {
                for (k, what) in CONTROLS {
                    ui.horizontal(|ui| {
                        ui.strong(*k);
                        ui.label(*what);
                    });
                }
            });
        self.show_controls = open;
    }

    /// What the tool is, the paper it implements, and the rule its class colours follow.
    pub(super) fn about_window(&mut self, ctx: &egui::Context) {
        let mut open = self.show_about;
        self.help_window("About meshseg")
            .open(&mut open)
            .default_width(440.0)
            .show(ctx, |ui| {
                ui.strong(format!("meshseg {}", env!("CARGO_PKG_VERSION")));
                ui.label(
                    "Kim & Kim, \"Mesh Segmentation Based on Local Geometric Properties\": \
                     vertex normals by mean value coordinates, the parabola sectional \
                     curvature, the edge cross curvature κ_AB, and faces classed by the signs \
                     of their edges (an edge is + where κ_AB > τ, − where κ_AB < −τ):",
                );
                egui::Grid::new("class rules").show(ui, |ui| {
                    for c in Class::ALL {
                        let (rect, _) =
                            ui.allocate_exact_size(egui::vec2(14.0, 14.0), egui::Sense::hover());
                        ui.painter()
                            .rect_filled(rect, 2.0, super::panels::class_colour(c));
                        ui.label(c.name());
                        ui.label(c.rule());
                        ui.end_row();
                    }
                });
                ui.label(
                    "The HK baseline (Besl and Jain) classes faces by the signs of the \
                     Gaussian and mean curvature instead.",
                );
                ui.label(format!("License: {}", env!("CARGO_PKG_LICENSE")));
            });
        self.show_about = open;
    }
}
