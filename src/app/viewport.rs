//! The 3D view: the renderer draws into its own offscreen target, which egui shows as an image.
//! Mouse input moves the camera; a click or hover asks the face-id target what is under the
//! pointer (read back once per view, then looked up).

use eframe::egui::{self, PointerButton, Sense};
use eframe::egui_wgpu::RenderState;
use eframe::wgpu;

use crate::mesh::{FaceId, VertexId};
use crate::pipeline::Document;
use crate::render::gpu::DeviceQueue;
use crate::render::{
    Camera, DrawSettings, Offscreen, RenderError, Renderer, Scene, Shot, UpAxis, ViewAngle,
};

/// Degrees of orbit per point of drag.
const ORBIT_PER_POINT: f32 = 0.4;

/// What the pointer did in the view this frame.
#[derive(Default)]
pub struct ViewEvents {
    /// A primary click: the face under it, or `None` for the background.
    pub clicked: Option<Option<FaceId>>,
    /// The view's response, for a tooltip.
    pub response: Option<egui::Response>,
}

pub struct Viewport {
    renderer: Renderer,
    scene: Option<Scene>,
    target: Option<(Offscreen, egui::TextureId)>,
    pub camera: Camera,
    pub draw: DrawSettings,
    /// The picture no longer matches the camera, settings or scene.
    dirty: bool,
    /// Face ids of the current picture, read back on demand.
    ids: Option<Vec<Option<u32>>>,
    /// The face under the pointer, when it rests over the view.
    pub hovered: Option<FaceId>,
    /// Where the view was drawn last, in points.
    pub rect: egui::Rect,
    /// The camera as last framed for the whole mesh, while it is so: a view resized then (as
    /// the first frames lay the window out, or the window is) is framed again for its shape. A
    /// file loaded before the view was drawn was framed for a square one, and cut off at the
    /// sides of a tall view until F framed it again.
    framed: Option<Camera>,
}

fn dq(rs: &RenderState) -> DeviceQueue<'_> {
    DeviceQueue {
        device: &rs.device,
        queue: &rs.queue,
    }
}

impl Viewport {
    pub fn new(rs: &RenderState) -> Result<Viewport, RenderError> {
        Renderer::check_device(&rs.adapter, &rs.device)?;
        let flags = rs
            .adapter
            .get_texture_format_features(Offscreen::FORMAT)
            .flags;
        let samples = if flags.sample_count_supported(4) {
            4
        } else {
            1
        };
        Ok(Viewport {
            renderer: Renderer::new(&rs.device, Offscreen::FORMAT, samples),
            scene: None,
            target: None,
            camera: Camera::fit(glam::Vec3::ZERO, 1.0, 1.0),
            draw: DrawSettings::default(),
            dirty: true,
            ids: None,
            hovered: None,
            rect: egui::Rect::NOTHING,
            framed: None,
        })
    }

    /// Shows `doc`; `fit` frames it anew (a new file), otherwise the view stays where it is in the
    /// world (a new method, a reload), unless there was no view.
    pub fn set_document(
        &mut self,
        rs: &RenderState,
        doc: &Document,
        fit: bool,
    ) -> Result<(), RenderError> {
        // The old mesh's buffers go first: it is not shown again either way. The face under the
        // pointer was the old mesh's too; the next frame picks again.
        let old_frame = self.scene.take().map(|s| s.frame());
        self.hovered = None;
        let gpu = DeviceQueue {
            device: &rs.device,
            queue: &rs.queue,
        };
        let scene = Scene::new(
            gpu,
            &self.renderer,
            &doc.loaded.mesh,
            &doc.topology,
            &doc.analysis,
        )?;
        // A view kept is kept in the world: the new scene's frame is its own box's.
        let kept = match (fit, old_frame) {
            (false, Some(from)) => scene.carried(&self.camera, from),
            _ => None,
        };
        if let Some(camera) = kept {
            // Still framed whole where the scene's frame, and so the camera, did not change (a
            // new method on the same mesh).
            if camera != self.camera || self.framed != Some(self.camera) {
                self.framed = None;
            }
            self.camera = camera;
        } else {
            let aspect = self.target.as_ref().map_or(1.0, |(t, _)| t.aspect());
            let old = self.camera;
            self.camera = scene.fitted_camera(aspect);
            self.camera.up_axis = old.up_axis;
            if old_frame.is_some() {
                (self.camera.azimuth, self.camera.elevation) = (old.azimuth, old.elevation);
            }
            self.framed = Some(self.camera);
        }
        self.scene = Some(scene);
        self.draw.highlight = None;
        self.recolour(rs, doc);
        Ok(())
    }

    /// Rewrites the per-face colours after a new threshold or colour mode (4 bytes a face).
    pub fn recolour(&mut self, rs: &RenderState, doc: &Document) {
        self.draw.tau = doc.segmentation.tau;
        if let Some(scene) = &self.scene {
            let values = scene.face_values(
                self.draw.colour,
                &doc.segmentation.classes,
                &doc.hk_classes,
                &doc.analysis,
                (&doc.topology, &doc.segmentation.patch_of_face),
            );
            scene.set_face_values(&rs.queue, &values);
        }
        self.dirty = true;
    }

    /// Highlights `face` (or nothing), its edges coloured by the sign of their curvature (flat
    /// within ±τ).
    pub fn select(&mut self, rs: &RenderState, doc: &Document, face: Option<FaceId>) {
        if let Some(scene) = &mut self.scene {
            scene.set_highlight(
                &rs.queue,
                &doc.topology,
                doc.analysis.edge_curvature(),
                face,
            );
        }
        self.draw.highlight = face;
        self.dirty = true;
    }

    /// Marks the picture stale (after a change of draw settings).
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// Turns the world so that `up` points up; the view angles stay.
    pub fn set_up_axis(&mut self, up: UpAxis) {
        self.camera.up_axis = up;
        self.dirty = true;
    }

    pub fn set_view(&mut self, view: ViewAngle) {
        self.camera.set_view(view);
        self.dirty = true;
    }

    /// Frames the whole mesh, keeping the direction.
    pub fn fit(&mut self) {
        if let (Some(scene), Some((t, _))) = (&self.scene, &self.target) {
            self.camera
                .frame(glam::Vec3::ZERO, scene.radius(), t.aspect());
            self.framed = Some(self.camera);
            self.dirty = true;
        }
    }

    /// Frames `face` and its neighbours, keeping the direction.
    pub fn focus_face(&mut self, doc: &Document, face: FaceId) {
        let (Some(scene), Some((t, _))) = (&self.scene, &self.target) else {
            return;
        };
        let mesh = &doc.loaded.mesh;
        if face.idx() >= mesh.face_count() {
            return;
        }
        let points: Vec<glam::Vec3> = mesh
            .face(face)
            .iter()
            .map(|&v| scene.to_scene(mesh.position(VertexId(v))))
            .collect();
        let centre = points.iter().sum::<glam::Vec3>() / points.len().max(1) as f32;
        let radius = points
            .iter()
            .map(|p| p.distance(centre))
            .fold(0.0, f32::max);
        self.camera.focus(centre, 3.0 * radius, t.aspect());
        self.dirty = true;
    }

    /// Back to the three-quarter view of the whole mesh.
    pub fn reset(&mut self) {
        self.camera.set_view(ViewAngle::Iso);
        self.fit();
    }

    /// Draws the view into `ui`'s remaining space and handles the pointer over it.
    pub fn ui(&mut self, ui: &mut egui::Ui, rs: &RenderState) -> ViewEvents {
        let mut events = ViewEvents::default();
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.rect = rect;
        // Pixels per point, but no more than fit the device's largest texture: a window wider
        // than that draws at a lower resolution, stretched, instead of keeping an old picture.
        let max = rs.device.limits().max_texture_dimension_2d as f32;
        let ppp = ui
            .pixels_per_point()
            .min(max / rect.width().max(rect.height()).max(1.0));
        let (w, h) = (
            ((rect.width() * ppp).round() as u32).max(1),
            ((rect.height() * ppp).round() as u32).max(1),
        );
        self.ensure_target(rs, w, h);
        if self.scene.is_none() {
            self.hovered = None;
            return events;
        }

        let shift = ui.input(|i| i.modifiers.shift);
        let delta = response.drag_delta();
        if response.dragged_by(PointerButton::Primary) && !shift {
            self.camera
                .orbit(delta.x * ORBIT_PER_POINT, delta.y * ORBIT_PER_POINT);
            self.dirty = true;
        } else if response.dragged_by(PointerButton::Secondary)
            || response.dragged_by(PointerButton::Middle)
            || (response.dragged_by(PointerButton::Primary) && shift)
        {
            self.camera
                .pan(delta.x / rect.height(), delta.y / rect.height());
            self.dirty = true;
        }
        if let Some(pos) = response.hover_pos() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y + 100.0 * (i.zoom_delta() - 1.0));
            if scroll != 0.0 {
                // In the target's pixels, which the picture is drawn in (see `face_at`).
                let (tw, th) = self
                    .target
                    .as_ref()
                    .map_or((w, h), |(t, _)| (t.width, t.height));
                let at = (pos - rect.min) / rect.size();
                let (x, y) = (at.x * tw as f32, at.y * th as f32);
                let toward = self.camera.point_under(x, y, tw, th);
                self.camera.zoom((-scroll * 0.002).exp(), Some(toward));
                self.dirty = true;
            }
        }
        if response.double_clicked() {
            self.fit();
        }

        let redrawn = self.dirty;
        if self.dirty {
            if let (Some(shot), Some((target, _))) = (self.shot(), &self.target) {
                target.submit(dq(rs), &shot);
            }
            self.dirty = false;
            self.ids = None;
        }
        if let Some((_, tex)) = &self.target {
            ui.painter().image(
                *tex,
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }

        // Hover picking waits for a frame in which the view did not move: while orbiting, the
        // face-id pass would double the cost of every frame.
        let resting = !redrawn
            && !response.dragged()
            && ui.input(|i| i.smooth_scroll_delta == egui::Vec2::ZERO);
        self.hovered = None;
        if resting && let Some(pos) = response.hover_pos() {
            self.hovered = self.face_at(rs, (pos - rect.min) / rect.size());
        }
        // A double-click's second click fits the view (as a triple-click's third does), its
        // first has picked already.
        if response.clicked_by(PointerButton::Primary)
            && !response.double_clicked()
            && !response.triple_clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            events.clicked = Some(self.face_at(rs, (pos - rect.min) / rect.size()));
        }
        events.response = Some(response);
        events
    }

    /// The face at a point of the view, as a fraction of its width and height, reading the
    /// face ids back once per picture. A fraction, not the view's pixels: a target that could
    /// not be made anew at the view's size keeps its own, stretched over the view.
    fn face_at(&mut self, rs: &RenderState, at: egui::Vec2) -> Option<FaceId> {
        let (target, _) = self.target.as_ref()?;
        if self.ids.is_none() {
            self.ids = target.render_ids(dq(rs), &self.shot()?).ok();
        }
        let (x, y) = (
            (at.x * target.width as f32).floor(),
            (at.y * target.height as f32).floor(),
        );
        if x < 0.0 || y < 0.0 || x >= target.width as f32 || y >= target.height as f32 {
            return None;
        }
        let i = y as usize * target.width as usize + x as usize;
        self.ids.as_ref()?.get(i).copied().flatten().map(FaceId)
    }

    /// Offscreen targets of the view's size, registered with egui as a texture.
    fn ensure_target(&mut self, rs: &RenderState, w: u32, h: u32) {
        if self
            .target
            .as_ref()
            .is_some_and(|(t, _)| t.width == w && t.height == h)
        {
            return;
        }
        let Ok(target) = Offscreen::for_display(dq(rs), w, h, self.renderer.sample_count()) else {
            return;
        };
        let Some(view) = target.display_view() else {
            return;
        };
        let mut egui_renderer = rs.renderer.write();
        let id = match &self.target {
            Some((_, id)) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(
                    &rs.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    *id,
                );
                *id
            }
            None => {
                egui_renderer.register_native_texture(&rs.device, &view, wgpu::FilterMode::Linear)
            }
        };
        self.target = Some((target, id));
        self.dirty = true;
        if self.framed == Some(self.camera) {
            self.fit();
        }
    }

    /// The current picture as an image (for File > Screenshot).
    pub fn screenshot(&self, rs: &RenderState) -> Option<crate::render::Image> {
        let (target, _) = self.target.as_ref()?;
        target.render(dq(rs), &self.shot()?).ok()
    }

    /// The scene shown, as the camera and the settings draw it.
    fn shot(&self) -> Option<Shot<'_>> {
        Some(Shot {
            renderer: &self.renderer,
            scene: self.scene.as_ref()?,
            camera: &self.camera,
            settings: &self.draw,
        })
    }

    /// Where a world point appears on screen, in points (for tests, which click a face by
    /// it). By the picture's own pixels per point, which a view past the device's largest
    /// texture lowers.
    pub fn screen_pos(&self, p: glam::DVec3) -> Option<egui::Pos2> {
        let (target, _) = self.target.as_ref()?;
        let scene = self.scene.as_ref()?;
        let (x, y) = self
            .camera
            .project(scene.to_scene(p), target.width, target.height)?;
        let scale = egui::vec2(
            self.rect.width() / target.width as f32,
            self.rect.height() / target.height as f32,
        );
        Some(self.rect.min + egui::vec2(x, y) * scale)
    }
}
