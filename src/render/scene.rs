//! A mesh on the GPU: storage buffers the shaders pull vertices from, uploaded once. A new
//! threshold or colour mode rewrites only the per-face values (4 bytes a face).
//!
//! Positions are stored centred and scaled to unit size, so f32 keeps its precision for meshes
//! far from the origin and its range for tiny or huge ones; curvature values are stored in the
//! same units (multiplied by the size, Gaussian curvature by its square).

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use super::gpu::DeviceQueue;
use super::{ColourMode, RenderError, Renderer, held};
use crate::analysis::{Analysis, Class, Scalars};
use crate::mesh::{EdgeId, FaceId, Mesh, Topology, UnitFrame, VertexId};

/// The bit pattern the shaders read as undefined.
pub const UNDEFINED: u32 = 0x7fc0_0000;

/// f32 bits of `x` (already in scene units), [`UNDEFINED`] for `None`.
fn bits(x: Option<f64>) -> u32 {
    match x {
        Some(x) if x.is_finite() => (x as f32).to_bits(),
        _ => UNDEFINED,
    }
}

/// An f64 as two f32, `hi + lo`, their bits (`UNDEFINED` for none): compared as a pair, they
/// keep the order of values that one f32 would round to the same (a τ typed from an edge's
/// seven digits, and that edge).
pub(super) fn split(x: Option<f64>) -> [u32; 2] {
    match x {
        Some(x) if x.is_finite() => {
            let hi = x as f32;
            [hi.to_bits(), ((x - f64::from(hi)) as f32).to_bits()]
        }
        _ => [UNDEFINED, 0],
    }
}

/// A mesh's GPU buffers and the bind groups the renderer's pipelines use with them.
pub struct Scene {
    verts: wgpu::Buffer,
    face_values: wgpu::Buffer,
    highlight: wgpu::Buffer,
    pub(super) mesh_group: wgpu::BindGroup,
    pub(super) wire_group: wgpu::BindGroup,
    pub(super) highlight_group: wgpu::BindGroup,
    pub(super) triangle_count: u32,
    pub(super) edge_count: u32,
    pub(super) highlight_count: u32,
    /// The most corners of any face (the highlight buffer holds as many edges).
    max_arity: usize,
    face_count: usize,
    /// Scene space: the unit-sized copy's (a single point: unit scale about it).
    frame: UnitFrame,
    radius: f32,
    bytes: u64,
}

/// The corners from which a face makes MVC-Phong draw the depth first and then shade only the
/// nearest face at each pixel: a fragment's MVC is a pass over its polygon's corners, so
/// shading every layer of such faces behind the nearest cost more than drawing them twice (40
/// stacked 256-gons took 47 s a picture on a software adapter, 3.6–4.8 s so). Not for quads,
/// whose second pass over a 500k-face torus cost more (1.8 s against 1.6 s a picture) than it
/// saved.
pub(super) const MVC_DEPTH_PASS_FROM: usize = 9;

/// Splits every face into triangles for rasterisation only: a fan for convex polygons, earcut
/// in the face's plane otherwise. Each triangle is `[v0, v1, v2, face]`.
pub fn triangulate(mesh: &Mesh, face_normals: impl Fn(FaceId) -> DVec3) -> Vec<u32> {
    let mut out = Vec::with_capacity(4 * (mesh.corner_count() - 2 * mesh.face_count()));
    let mut clipper = Clipper::default();
    for (f, poly) in mesh.faces().enumerate() {
        let face = f as u32;
        if poly.len() == 3 {
            out.extend_from_slice(&[poly[0], poly[1], poly[2], face]);
            continue;
        }
        let n = face_normals(FaceId(face));
        let p: Vec<DVec3> = poly.iter().map(|&v| mesh.position(VertexId(v))).collect();
        let convex = (0..p.len()).all(|i| {
            let (a, b, c) = (p[i], p[(i + 1) % p.len()], p[(i + 2) % p.len()]);
            (b - a).cross(c - b).dot(n) >= 0.0
        });
        if convex || n == DVec3::ZERO || !clipper.clip(poly, &p, n, face, &mut out) {
            for i in 1..poly.len() - 1 {
                out.extend_from_slice(&[poly[0], poly[i], poly[i + 1], face]);
            }
        }
    }
    out
}

/// Earcut's buffers, kept from one polygon to the next.
#[derive(Default)]
struct Clipper {
    earcut: earcut::Earcut<f64>,
    plane: Vec<[f64; 2]>,
    triangles: Vec<u32>,
}

impl Clipper {
    /// Earcut's node storage is addressed by u32 byte offsets: far past any real polygon.
    const MAX_CORNERS: usize = 1 << 24;

    /// Triangulates the polygon `poly` at positions `p` with unit normal `n` in its plane,
    /// each triangle wound as the polygon is; `false` (and nothing written) where earcut finds
    /// no triangle (a polygon that crosses itself everywhere), for the caller's fan.
    fn clip(&mut self, poly: &[u32], p: &[DVec3], n: DVec3, face: u32, out: &mut Vec<u32>) -> bool {
        if poly.len() > Self::MAX_CORNERS {
            return false;
        }
        let (u, v) = n.any_orthonormal_pair();
        let mut project = |scale: f64| {
            let o = scale * p[0];
            self.plane.clear();
            self.plane.extend(p.iter().map(|&q| {
                let d = scale * q - o;
                [d.dot(u), d.dot(v)]
            }));
            self.plane.iter().flatten().all(|x| x.is_finite())
        };
        // A quarter where differences overflow (a polygon across most of f64), and then unit
        // size, since earcut multiplies coordinates (its products overflow past 1e154, and
        // underflow below 1e-154); its result does not otherwise depend on the scale.
        if !project(1.0) && !project(0.25) {
            return false;
        }
        let size = self
            .plane
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        if size > 0.0 {
            self.plane.iter_mut().flatten().for_each(|x| *x /= size);
        }
        self.earcut
            .earcut_slice(&self.plane, &[] as &[u32], &mut self.triangles);
        if self.triangles.is_empty() {
            return false;
        }
        let xy = |i: u32| self.plane[i as usize];
        for t in self.triangles.chunks_exact(3) {
            let (a, b, c) = (xy(t[0]), xy(t[1]), xy(t[2]));
            let ccw = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) >= 0.0;
            // (u, v, n) is right-handed: counter-clockwise in the plane is the polygon's turn.
            let (t1, t2) = if ccw { (t[1], t[2]) } else { (t[2], t[1]) };
            out.extend_from_slice(&[
                poly[t[0] as usize],
                poly[t1 as usize],
                poly[t2 as usize],
                face,
            ]);
        }
        true
    }
}

/// A storage buffer of `data`, or an error naming `what` where it is larger than the device
/// allows one buffer or binding to be (wgpu's answer to that is a validation error, which
/// panics) or where the device has no memory for it. Made unmapped and then written, since
/// mapping a buffer the device could not make panics.
fn storage(
    gpu: DeviceQueue<'_>,
    what: &'static str,
    data: &[u32],
) -> Result<wgpu::Buffer, RenderError> {
    let limits = gpu.device.limits();
    let limit = limits
        .max_buffer_size
        .min(limits.max_storage_buffer_binding_size);
    let bytes = 4 * data.len() as u64;
    if bytes > limit {
        return Err(RenderError::TooLarge { what, bytes, limit });
    }
    // A binding may not be empty; one dummy word keeps tiny meshes valid.
    let data: &[u32] = if data.is_empty() { &[0] } else { data };
    // The write's staging memory is asked for in the scope too.
    held(gpu.device, what, bytes, || {
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(what),
            size: 4 * data.len() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        gpu.queue
            .write_buffer(&buffer, 0, bytemuck::cast_slice(data));
        buffer
    })
}

impl Scene {
    /// Uploads `mesh` with the analysis' normals and values, edges coloured by `edge_curvature`;
    /// an error where a buffer would be larger than the device allows one to be.
    pub fn new(
        gpu: DeviceQueue<'_>,
        renderer: &Renderer,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
    ) -> Result<Scene, RenderError> {
        let mut frame = UnitFrame::of(mesh);
        // All faces at one point, or none.
        if frame.half.is_nan() || frame.half <= 0.0 {
            frame.half = 0.5;
        }
        if !frame.centre.is_finite() {
            frame.centre = DVec3::ZERO;
        }
        let verts = vertex_words(
            mesh,
            |v| analysis.normals.get_or_zero(v),
            &analysis.sectional.paper.mean,
            frame,
        );
        let tris = triangulate(mesh, |f| analysis.faces.normal_or_zero(f));
        let mut faces = Vec::with_capacity(5 * mesh.face_count());
        for (f, w) in mesh.face_offsets().windows(2).enumerate() {
            let n = analysis.faces.normal_or_zero(FaceId(f as u32)).as_vec3();
            faces.extend_from_slice(&[
                n.x.to_bits(),
                n.y.to_bits(),
                n.z.to_bits(),
                w[0],
                w[1] - w[0],
            ]);
        }
        let edges = edge_words(topo, analysis.edge_curvature(), frame);
        let max_arity = mesh.faces().map(<[u32]>::len).max().unwrap_or(3);
        let device = gpu.device;
        let verts_buf = storage(gpu, "the mesh's vertices", &verts)?;
        let tris_buf = storage(gpu, "the mesh's triangles", &tris)?;
        let faces_buf = storage(gpu, "the mesh's faces", &faces)?;
        let face_colours = vec![0u32; mesh.face_count()];
        let face_values = storage(gpu, "the mesh's face colours", &face_colours)?;
        let corners_buf = storage(gpu, "the mesh's corners", mesh.face_vertices())?;
        let edges_buf = storage(gpu, "the mesh's edges", &edges)?;
        let highlight = storage(gpu, "a face's highlight", &vec![0u32; EDGE * max_arity])?;

        let mesh_group = renderer.mesh_bind_group(
            device,
            [
                &verts_buf,
                &tris_buf,
                &faces_buf,
                &face_values,
                &corners_buf,
            ],
        );
        let wire_group = renderer.lines_bind_group(device, &verts_buf, &edges_buf);
        let highlight_group = renderer.lines_bind_group(device, &verts_buf, &highlight);
        let bytes = [
            &verts_buf,
            &tris_buf,
            &faces_buf,
            &face_values,
            &corners_buf,
            &edges_buf,
            &highlight,
        ]
        .iter()
        .map(|b| b.size())
        .sum();
        let radius = mesh
            .face_vertices()
            .par_iter()
            .map(|&v| frame.to_unit(mesh.position(VertexId(v))).as_vec3().length())
            .reduce(|| 0.0f32, f32::max);
        Ok(Scene {
            verts: verts_buf,
            face_values,
            highlight,
            mesh_group,
            wire_group,
            highlight_group,
            triangle_count: (tris.len() / 4) as u32,
            edge_count: topo.edge_count() as u32,
            highlight_count: 0,
            max_arity,
            face_count: mesh.face_count(),
            frame,
            radius,
            bytes,
        })
    }

    /// Rewrites the per-face colour data: class indices, or face curvatures for the colour map.
    pub fn set_face_values(&self, queue: &wgpu::Queue, values: &[u32]) {
        if values.len() == self.face_count {
            queue.write_buffer(&self.face_values, 0, bytemuck::cast_slice(values));
        }
    }

    /// The per-face words [`Scene::set_face_values`] takes for a colour mode: `classes` (the
    /// paper's), `hk_classes`, a face quantity of `analysis` in scene units, or each face's
    /// patch colour (from the patch labels, apart from its neighbours' across the edges of
    /// `topo`) as packed sRGB bytes.
    pub fn face_values(
        &self,
        mode: ColourMode,
        classes: &[Class],
        hk_classes: &[Class],
        analysis: &Analysis,
        (topo, patches): (&Topology, &[u32]),
    ) -> Vec<u32> {
        let indices = |classes: &[Class]| classes.iter().map(|&c| c as u32).collect();
        match mode {
            ColourMode::Class => indices(classes),
            ColourMode::HkClass => indices(hk_classes),
            ColourMode::Patch => {
                // A colour per patch, then a lookup per face: patches are fewer than faces.
                let colours = super::colormap::patch_colours(topo, patches);
                patches
                    .iter()
                    .map(|&p| {
                        let [r, g, b] = colours[p as usize];
                        u32::from_le_bytes([r, g, b, 0])
                    })
                    .collect()
            }
            ColourMode::FaceCurvature | ColourMode::HkGaussian | ColourMode::HkMean => {
                let power = mode.length_power();
                // Every one of these modes has values.
                mode.values(analysis)
                    .into_iter()
                    .flat_map(Scalars::iter)
                    .map(|k| bits(k.map(|k| self.frame.times_size(k, power))))
                    .collect()
            }
            ColourMode::VertexCurvature | ColourMode::Plain => vec![0; self.face_count],
        }
    }

    /// Rewrites the vertex normals (zero: none) and the vertex values with any others.
    pub fn set_normals(
        &self,
        queue: &wgpu::Queue,
        mesh: &Mesh,
        normals: impl Fn(VertexId) -> DVec3,
        values: &Scalars,
    ) {
        let words = vertex_words(mesh, normals, values, self.frame);
        queue.write_buffer(&self.verts, 0, bytemuck::cast_slice(&words));
    }

    /// Highlights face `face` (its fill tinted, its edges coloured by sign), or nothing.
    pub fn set_highlight(
        &mut self,
        queue: &wgpu::Queue,
        topo: &Topology,
        kappa: &Scalars,
        face: Option<FaceId>,
    ) {
        self.highlight_count = 0;
        let Some(f) = face.filter(|f| f.idx() < self.face_count) else {
            return;
        };
        let mut words = Vec::new();
        for h in topo.face_halfedges(f).take(self.max_arity) {
            let e = topo.edge(h);
            let [a, b] = topo.edge_vertices(e);
            let [hi, lo] = split(kappa.get(e.idx()).map(|k| self.frame.times_size(k, 1)));
            words.extend_from_slice(&[a.0, b.0, hi, lo]);
        }
        self.highlight_count = (words.len() / EDGE) as u32;
        queue.write_buffer(&self.highlight, 0, bytemuck::cast_slice(&words));
    }

    /// The radius of the smallest sphere about the scene-space origin (the centre of the box of
    /// the vertices that faces use) that holds those vertices: what a camera frames.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// A camera framing the whole mesh from the three-quarter view.
    pub fn fitted_camera(&self, aspect: f32) -> super::Camera {
        super::Camera::fit(Vec3::ZERO, self.radius, aspect)
    }

    /// The frame of the scene's coordinates in the world's.
    pub fn frame(&self) -> UnitFrame {
        self.frame
    }

    /// `camera`, a view of a scene in frame `from` (the same file before a reload), moved into
    /// this scene's coordinates, so that it sees the same part of the world; `None` where the
    /// two frames' sizes are too far apart for f32 to carry the view.
    pub fn carried(&self, camera: &super::Camera, from: UnitFrame) -> Option<super::Camera> {
        // The same frame (another method on the same mesh): as it is, since the round trip
        // through the world's coordinates moves a mesh far from the origin by f64's rounding.
        if from == self.frame {
            return Some(super::Camera {
                scene_centre: Vec3::ZERO,
                scene_radius: self.radius.max(1e-12),
                ..*camera
            });
        }
        let scale = (from.half / self.frame.half) as f32;
        let target = self.to_scene(from.to_world(camera.target.as_dvec3()));
        let distance = camera.distance * scale;
        (scale > 0.0 && distance.is_normal() && target.is_finite()).then(|| super::Camera {
            target,
            distance,
            scene_centre: Vec3::ZERO,
            scene_radius: self.radius.max(1e-12),
            ..*camera
        })
    }

    /// World coordinates of a scene-space point.
    pub fn to_world(&self, p: Vec3) -> DVec3 {
        self.frame.to_world(p.as_dvec3())
    }

    /// Scene-space coordinates of a world point.
    pub fn to_scene(&self, p: DVec3) -> Vec3 {
        self.frame.to_unit(p).as_vec3()
    }

    /// A world value in 1/length^`length_power` (curvature: 1, Gaussian curvature: 2) in scene
    /// units, as the GPU holds it.
    pub fn scene_units(&self, value: f64, length_power: i32) -> f64 {
        self.frame.times_size(value, length_power)
    }

    pub fn face_count(&self) -> usize {
        self.face_count
    }

    /// Whether MVC-Phong draws the depth first and then shades only the nearest face at each
    /// pixel: where a face has [`MVC_DEPTH_PASS_FROM`] corners or more.
    pub fn draws_depth_first(&self) -> bool {
        self.max_arity >= MVC_DEPTH_PASS_FROM
    }

    /// GPU memory the mesh's buffers take, in bytes.
    pub fn gpu_bytes(&self) -> u64 {
        self.bytes
    }
}

/// Position (scene space), normal and vertex mean curvature (scene units) per vertex.
fn vertex_words(
    mesh: &Mesh,
    normals: impl Fn(VertexId) -> DVec3,
    values: &Scalars,
    frame: UnitFrame,
) -> Vec<u32> {
    let mut out = Vec::with_capacity(7 * mesh.vertex_count());
    for v in 0..mesh.vertex_count() {
        let id = VertexId(v as u32);
        let p = frame.to_unit(mesh.position(id)).as_vec3();
        let n = normals(id).as_vec3();
        let k = values.get(v).map(|k| frame.times_size(k, 1));
        out.extend_from_slice(&[
            p.x.to_bits(),
            p.y.to_bits(),
            p.z.to_bits(),
            n.x.to_bits(),
            n.y.to_bits(),
            n.z.to_bits(),
            bits(k),
        ]);
    }
    out
}

/// Words per edge of the lines' buffers: `[v0, v1, κ hi, κ lo]`.
const EDGE: usize = 4;

/// The lines' words of every edge, κ in scene units as a [`split`] pair.
fn edge_words(topo: &Topology, kappa: &Scalars, frame: UnitFrame) -> Vec<u32> {
    let mut out = Vec::with_capacity(EDGE * topo.edge_count());
    for e in 0..topo.edge_count() {
        let [a, b] = topo.edge_vertices(EdgeId(e as u32));
        let [hi, lo] = split(kappa.get(e).map(|k| frame.times_size(k, 1)));
        out.extend_from_slice(&[a.0, b.0, hi, lo]);
    }
    out
}
