//! A turntable orbit camera: it circles a target at a distance, with the world's +Y or +Z up.
//! Azimuth turns about the up axis, elevation tilts toward it.

use glam::{Mat4, Vec3};

/// Named view directions, as CAD tools and viewers offer them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewAngle {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
    /// The default three-quarter view.
    Iso,
}

impl ViewAngle {
    pub const ALL: [ViewAngle; 7] = [
        ViewAngle::Front,
        ViewAngle::Back,
        ViewAngle::Left,
        ViewAngle::Right,
        ViewAngle::Top,
        ViewAngle::Bottom,
        ViewAngle::Iso,
    ];

    /// Azimuth and elevation in degrees.
    pub fn angles(self) -> (f32, f32) {
        match self {
            ViewAngle::Front => (0.0, 0.0),
            ViewAngle::Back => (180.0, 0.0),
            ViewAngle::Left => (-90.0, 0.0),
            ViewAngle::Right => (90.0, 0.0),
            ViewAngle::Top => (0.0, 90.0),
            ViewAngle::Bottom => (0.0, -90.0),
            ViewAngle::Iso => (35.0, 25.0),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ViewAngle::Front => "front",
            ViewAngle::Back => "back",
            ViewAngle::Left => "left",
            ViewAngle::Right => "right",
            ViewAngle::Top => "top",
            ViewAngle::Bottom => "bottom",
            ViewAngle::Iso => "iso",
        }
    }
}

/// The world axis that points up on screen. Files do not say which they use: glTF and most
/// scans are Y-up, CAD, 3D printing and height fields (the generated shapes) Z-up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum UpAxis {
    #[default]
    Y,
    Z,
}

impl UpAxis {
    pub const ALL: [UpAxis; 2] = [UpAxis::Y, UpAxis::Z];

    pub fn name(self) -> &'static str {
        match self {
            UpAxis::Y => "y",
            UpAxis::Z => "z",
        }
    }

    /// From the turntable's own frame (+Y up, front view from +Z) to the world: a rotation, so
    /// the views stay right-handed. With +Z up the front view looks from −Y, as in CAD tools.
    fn to_world(self, v: Vec3) -> Vec3 {
        match self {
            UpAxis::Y => v,
            UpAxis::Z => Vec3::new(v.x, -v.z, v.y),
        }
    }
}

impl std::fmt::Display for UpAxis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for UpAxis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        UpAxis::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| format!("unknown up axis '{s}' (y, z)"))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    pub distance: f32,
    /// Degrees about the up axis; 0 is the front view (from +Z with +Y up, from −Y with +Z up).
    pub azimuth: f32,
    /// Degrees above the horizontal plane, clamped to ±90.
    pub elevation: f32,
    /// Vertical field of view in degrees.
    pub fov_y: f32,
    /// The scene's bounding sphere, for the clip planes: a pan, a zoom toward the cursor or a
    /// focus moves the target off its centre.
    pub scene_centre: Vec3,
    pub scene_radius: f32,
    pub up_axis: UpAxis,
}

impl Camera {
    /// A camera that frames the sphere (`centre`, `radius`) from the three-quarter view in a
    /// viewport of `aspect` = width / height.
    pub fn fit(centre: Vec3, radius: f32, aspect: f32) -> Camera {
        let mut c = Camera {
            target: centre,
            distance: 1.0,
            azimuth: 0.0,
            elevation: 0.0,
            fov_y: 30.0,
            scene_centre: centre,
            scene_radius: 1.0,
            up_axis: UpAxis::Y,
        };
        c.set_view(ViewAngle::Iso);
        c.frame(centre, radius, aspect);
        c
    }

    /// Keeps the direction and frames the scene's sphere: it fits the narrower of the two
    /// fields of view with a small margin.
    pub fn frame(&mut self, centre: Vec3, radius: f32, aspect: f32) {
        self.scene_centre = centre;
        self.scene_radius = radius.max(1e-12);
        self.focus(centre, radius, aspect);
    }

    /// Keeps the direction and frames the sphere (`centre`, `radius`), a part of the scene
    /// (a face and its neighbours): the clip planes still hold the whole scene.
    pub fn focus(&mut self, centre: Vec3, radius: f32, aspect: f32) {
        // As close as a zoom may come.
        let radius = radius.max(self.scene_radius * 1e-4).max(1e-12);
        self.target = centre;
        let half_y = (0.5 * self.fov_y).to_radians();
        let half_x = (half_y.tan() * aspect.max(1e-6)).atan();
        self.distance = 1.05 * radius / half_y.min(half_x).sin();
    }

    pub fn set_view(&mut self, view: ViewAngle) {
        (self.azimuth, self.elevation) = view.angles();
    }

    /// Unit vector from the target toward the eye.
    pub fn direction(&self) -> Vec3 {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        self.up_axis.to_world(Vec3::new(
            el.cos() * az.sin(),
            el.sin(),
            el.cos() * az.cos(),
        ))
    }

    pub fn eye(&self) -> Vec3 {
        self.target + self.distance * self.direction()
    }

    /// The up vector of the view, kept well-defined when looking straight up or down.
    fn up(&self) -> Vec3 {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        // The derivative of `direction` with respect to elevation.
        self.up_axis.to_world(Vec3::new(
            -el.sin() * az.sin(),
            el.cos(),
            -el.sin() * az.cos(),
        ))
    }

    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, self.up())
    }

    /// Perspective with depth in [0, 1], near and far planes around the scene's sphere (at its
    /// centre's depth, wherever the target is). Reversed: 1 at the near plane, 0 at the far,
    /// so f32 depth keeps its relative precision all the way out (zoomed in, the near plane is
    /// a thousandth of the distance, and standard depth made a thin wall's two sides fight half
    /// the scene away).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let depth = (self.eye() - self.scene_centre).dot(self.direction());
        let near = (depth - 1.5 * self.scene_radius).max(self.distance * 1e-3);
        // Past `near` even when the scene is behind the eye, so the matrix stays finite.
        let far = (depth + 1.5 * self.scene_radius).max(2.0 * near);
        // wgpu's clip space is DirectX's: y up, depth in [0, 1].
        glam::camera::rh::proj::directx::perspective(
            self.fov_y.to_radians(),
            aspect.max(1e-6),
            far,
            near,
        )
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Turns the camera by a drag of `(dx, dy)` degrees.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.azimuth = (self.azimuth - dx).rem_euclid(360.0);
        self.elevation = (self.elevation + dy).clamp(-90.0, 90.0);
    }

    /// Moves the target in the view plane by a fraction of the visible height.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let right = self.up().cross(self.direction()).normalize_or_zero();
        let height = 2.0 * self.distance * (0.5 * self.fov_y).to_radians().tan();
        self.target += height * (-dx * right + dy * self.up());
    }

    /// Zooms by `factor` (< 1 closer) toward the world point `toward` (the point under the
    /// cursor), so that point stays where it is on screen. The distance stays within 10^-4 and
    /// 10^4 scene radii: past the ceiling, the mesh a speck, f32 ran out and the view went
    /// blank for good. A view already beyond them (kept across a reload of a much smaller or
    /// larger mesh) moves from where it is, toward them, without a jump.
    pub fn zoom(&mut self, factor: f32, toward: Option<Vec3>) {
        let (floor, ceiling) = (self.scene_radius * 1e-4, self.scene_radius * 1e4);
        let distance = (self.distance * factor.clamp(0.05, 20.0))
            .clamp(floor.min(self.distance), ceiling.max(self.distance));
        // The target moves by the factor the distance did: at the floor or the ceiling, not at
        // all, so the wheel does not turn into a pan.
        if let Some(p) = toward {
            self.target = p + (self.target - p) * (distance / self.distance);
        }
        self.distance = distance;
    }

    /// The point under pixel `(x, y)` of a `width × height` view on the plane through the target
    /// that faces the camera: where a zoom toward the cursor should head.
    pub fn point_under(&self, x: f32, y: f32, width: u32, height: u32) -> Vec3 {
        let inv = self.view_proj(width as f32 / height as f32).inverse();
        let ndc_x = 2.0 * x / width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * y / height as f32;
        // Depth is reversed: 1 on the near plane, 0 on the far.
        let near = inv.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        let far = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.0));
        let dir = (far - near).normalize_or_zero();
        let n = self.direction();
        let denom = dir.dot(n);
        if denom.abs() < 1e-6 {
            return self.target;
        }
        near + dir * ((self.target - near).dot(n) / denom)
    }

    /// Projects a world point to pixel coordinates (origin top left) in a `width × height` view.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let clip = self.view_proj(width as f32 / height as f32) * p.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some((
            (ndc.x * 0.5 + 0.5) * width as f32,
            (0.5 - ndc.y * 0.5) * height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_box_projects_inside_the_view() {
        let (lo, hi) = (Vec3::new(-1.0, -2.0, -0.5), Vec3::new(3.0, 1.0, 0.5));
        for view in ViewAngle::ALL {
            let mut c = Camera::fit(0.5 * (lo + hi), 0.5 * (hi - lo).length(), 4.0 / 3.0);
            c.set_view(view);
            for i in 0..8 {
                let p = Vec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                let (x, y) = c.project(p, 400, 300).expect("in front");
                assert!(
                    (0.0..400.0).contains(&x) && (0.0..300.0).contains(&y),
                    "{view:?}"
                );
            }
        }
    }

    #[test]
    fn front_view_looks_down_minus_z_with_y_up() {
        let mut c = Camera::fit(Vec3::ZERO, 3f32.sqrt(), 1.0);
        c.set_view(ViewAngle::Front);
        assert!(c.direction().distance(Vec3::Z) < 1e-6);
        let (_, y_top) = c
            .project(Vec3::new(0.0, 0.9, 0.0), 100, 100)
            .expect("visible");
        let (x_right, _) = c
            .project(Vec3::new(0.9, 0.0, 0.0), 100, 100)
            .expect("visible");
        assert!(y_top < 50.0 && x_right > 50.0);
        c.set_view(ViewAngle::Top);
        assert!(c.direction().distance(Vec3::Y) < 1e-6);
        assert!(c.view().is_finite());
    }

    #[test]
    fn z_up_views_are_the_cad_views() {
        let mut c = Camera::fit(Vec3::ZERO, 3f32.sqrt(), 1.0);
        c.up_axis = UpAxis::Z;
        // (view, eye direction, a world point that shows right of the centre)
        for (view, eye, right) in [
            (ViewAngle::Front, -Vec3::Y, Vec3::X),
            (ViewAngle::Back, Vec3::Y, -Vec3::X),
            (ViewAngle::Right, Vec3::X, Vec3::Y),
            (ViewAngle::Left, -Vec3::X, -Vec3::Y),
        ] {
            c.set_view(view);
            assert!(c.direction().distance(eye) < 1e-6, "{view:?}");
            let (_, y_top) = c.project(0.9 * Vec3::Z, 100, 100).expect("visible");
            let (x_right, _) = c.project(0.9 * right, 100, 100).expect("visible");
            assert!(y_top < 50.0 && x_right > 50.0, "{view:?}");
        }
        c.set_view(ViewAngle::Top);
        assert!(c.direction().distance(Vec3::Z) < 1e-6);
        let (_, y_far) = c.project(0.9 * Vec3::Y, 100, 100).expect("visible");
        assert!(y_far < 50.0, "from the top, +Y is up on screen");
        assert!(c.view().is_finite());
        // Orbiting turns about +Z: the eye stays at the same height.
        c.set_view(ViewAngle::Iso);
        let z = c.eye().z;
        c.orbit(70.0, 0.0);
        assert!((c.eye().z - z).abs() < 1e-4);
    }

    #[test]
    fn point_under_inverts_project() {
        let c = Camera::fit(Vec3::ZERO, 1.0, 1.5);
        let (x, y) = c.project(Vec3::ZERO, 300, 200).expect("visible");
        assert!(c.point_under(x, y, 300, 200).length() < 1e-4);
        let p = c.point_under(40.0, 170.0, 300, 200);
        let (px, py) = c.project(p, 300, 200).expect("visible");
        assert!((px - 40.0).abs() < 0.01 && (py - 170.0).abs() < 0.01);
    }

    #[test]
    fn zoom_toward_a_point_keeps_it_on_screen() {
        let mut c = Camera::fit(Vec3::ZERO, 3f32.sqrt(), 1.0);
        let p = Vec3::new(0.5, 0.3, 0.2);
        let before = c.project(p, 200, 200).expect("visible");
        c.zoom(0.5, Some(p));
        let after = c.project(p, 200, 200).expect("visible");
        assert!((before.0 - after.0).abs() < 0.01 && (before.1 - after.1).abs() < 0.01);
    }

    /// Focusing on a small part keeps the whole scene between the clip planes and puts the
    /// part in the middle of the view, filling it.
    #[test]
    fn focus_frames_a_part_and_clips_nothing() {
        let mut c = Camera::fit(Vec3::ZERO, 2.0, 1.5);
        let (part, r) = (Vec3::new(1.5, -0.5, 0.8), 0.01);
        c.focus(part, r, 1.5);
        assert_eq!(c.scene_radius, 2.0);
        let (w, h) = (300, 200);
        let (x, y) = c.project(part, w, h).expect("in front");
        assert!(
            (x - 150.0).abs() < 1e-2 && (y - 100.0).abs() < 1e-2,
            "{x} {y}"
        );
        // A point on the part's sphere lands near the edge of the narrower field (the height).
        let up = c.up() * r;
        let (_, top) = c.project(part + up, w, h).expect("in front");
        assert!((top - 100.0).abs() > 80.0 && top >= 0.0, "{top}");
        // The eye is inside the scene's sphere here: what is behind it is not drawn.
        assert_inside_the_clip_planes(&c, 2.0, false);
    }

    /// Points over the scene's sphere (radius `r` about the origin), by a golden-angle spiral.
    fn sphere_points(r: f32) -> impl Iterator<Item = Vec3> {
        (0..1000).map(move |i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / 1000.0;
            let a = i as f32 * 2.399_963;
            let s = (1.0 - z * z).sqrt();
            r * Vec3::new(s * a.cos(), s * a.sin(), z)
        })
    }

    /// Every point of the scene's sphere (radius `r` about the origin) in front of the eye lies
    /// before the far plane (depth 0, reversed), and with `whole`, past the near one (depth 1)
    /// too.
    #[track_caller]
    fn assert_inside_the_clip_planes(c: &Camera, r: f32, whole: bool) {
        for p in sphere_points(r) {
            let clip = c.view_proj(1.5) * p.extend(1.0);
            let z = clip.z / clip.w;
            if whole {
                assert!(clip.w > 0.0 && z <= 1.0, "{p}: depth {z}");
            }
            assert!(clip.w <= 0.0 || z >= 0.0, "{p}: depth {z}");
        }
    }

    /// A pan, then a quarter turn: the target is off the scene's centre, across the view and
    /// then along it, and the clip planes still hold the whole scene (they were placed about
    /// the target, and cut its front or back off).
    #[test]
    fn the_clip_planes_follow_the_scene_not_the_target() {
        for turn in [-90.0, 90.0] {
            let mut c = Camera::fit(Vec3::ZERO, 1.0, 1.5);
            c.pan(0.3, 0.0);
            c.orbit(turn, 0.0);
            assert_inside_the_clip_planes(&c, 1.0, true);
            c.zoom(0.8, Some(Vec3::new(0.5, 0.5, 0.0)));
            assert_inside_the_clip_planes(&c, 1.0, true);
        }
    }

    /// Zooming out without end stops at 10^4 scene radii, the view still finite and the point
    /// zoomed from still where it was (the distance went to infinity and the target to NaN).
    #[test]
    fn zooming_out_stops_at_the_ceiling() {
        let mut c = Camera::fit(Vec3::ZERO, 2.0, 1.0);
        let p = Vec3::new(0.3, 0.2, 0.1);
        for _ in 0..1000 {
            c.zoom(1.22, Some(p));
        }
        assert_eq!(c.distance, 2e4);
        assert!(c.target.is_finite(), "{:?}", c.target);
        let (x, y) = c.project(p, 200, 200).expect("visible");
        assert!(x.is_finite() && y.is_finite());
        // And back in, down to the floor, the view still works.
        for _ in 0..1000 {
            c.zoom(0.8, None);
        }
        assert_eq!(c.distance, 2e-4);
        assert!(c.project(c.target, 200, 200).is_some());
    }

    /// A view kept past the ceiling (a reload of a mesh 10^5 times smaller) zooms in from
    /// where it is, and no further out; it jumped to the ceiling at the first wheel tick.
    #[test]
    fn a_view_past_the_ceiling_zooms_from_where_it_is() {
        let mut c = Camera::fit(Vec3::ZERO, 1.0, 1.0);
        c.distance = 1e5;
        c.zoom(1.25, None);
        assert_eq!(c.distance, 1e5);
        c.zoom(0.5, None);
        assert_eq!(c.distance, 5e4);
        c.distance = 1e-6;
        c.zoom(0.5, None);
        assert_eq!(c.distance, 1e-6);
        c.zoom(2.0, None);
        assert_eq!(c.distance, 2e-6);
    }

    /// Zooming toward a point far past the closest distance keeps that point where it is:
    /// at the floor the target stops with the distance.
    #[test]
    fn zooming_past_the_floor_does_not_pan() {
        let mut c = Camera::fit(Vec3::ZERO, 1.0, 1.0);
        let p = Vec3::new(0.3, 0.2, 0.1);
        let before = c.project(p, 200, 200).expect("visible");
        for _ in 0..200 {
            c.zoom(0.5, Some(p));
        }
        assert_eq!(c.distance, 1e-4);
        let after = c.project(p, 200, 200).expect("visible");
        assert!(
            (before.0 - after.0).abs() < 0.5 && (before.1 - after.1).abs() < 0.5,
            "{before:?} {after:?}"
        );
    }
}
