//! The renderer on whatever adapter the machine has (Mesa's lavapipe or llvmpipe on CI), checked
//! against computed expectations: exact palette colours where lighting is off, statistics of the
//! shading where it is on, symmetry, and picking by projected face centres.
#![cfg(feature = "render")]

mod common;

use common::sphere;
use glam::{DVec3, Vec3};
use meshseg::analysis::{self, Analysis, Class, Scalars, Settings};
use meshseg::mesh::{FaceId, Mesh, Topology, VertexId};
use meshseg::render::{
    Camera, ColourMode, DrawSettings, EdgeColouring, Gpu, Image, Lighting, Offscreen, Renderer,
    Scene, Shading, Shot, UpAxis, ViewAngle,
};
use meshseg::shapes::{self, GenerateOptions, Shape};

struct Rig {
    gpu: Gpu,
    renderer: Renderer,
}

fn rig() -> Rig {
    let gpu = Gpu::headless().unwrap_or_else(|e| panic!("{e}"));
    let renderer = Renderer::new(
        &gpu.device,
        Offscreen::FORMAT,
        gpu.msaa_samples(Offscreen::FORMAT),
    );
    Rig { gpu, renderer }
}

struct Drawn {
    topo: Topology,
    analysis: Analysis,
    classes: Vec<Class>,
    patches: Vec<u32>,
    hk: Vec<Class>,
    scene: Scene,
}

impl Rig {
    fn upload(&self, mesh: &Mesh) -> Drawn {
        let topo = Topology::build(mesh);
        let analysis = analysis::run(mesh, &topo, Settings::default());
        let seg = analysis.segment(&topo, 0.0);
        let (classes, patches) = (seg.classes, seg.patch_of_face);
        let hk = analysis.hk.classify(0.0, 0.0);
        let scene = Scene::new(self.gpu.dq(), &self.renderer, mesh, &topo, &analysis)
            .unwrap_or_else(|e| panic!("{e}"));
        Drawn {
            topo,
            analysis,
            classes,
            patches,
            hk,
            scene,
        }
    }

    /// A second device of the rig's adapter, asked for `limits` (lower ones than the adapter's,
    /// to meet a small device's).
    fn device_with(&self, limits: wgpu::Limits) -> (wgpu::Device, wgpu::Queue) {
        let descriptor = wgpu::DeviceDescriptor {
            required_limits: limits,
            ..Default::default()
        };
        pollster::block_on(self.gpu.adapter.request_device(&descriptor))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// The face-id target of a `size × size` view: the face under each pixel, row by row.
    fn ids(&self, d: &Drawn, camera: &Camera, size: u32) -> Vec<Option<u32>> {
        let target = Offscreen::new(self.gpu.dq(), size, size, self.renderer.sample_count())
            .unwrap_or_else(|e| panic!("{e}"));
        let s = DrawSettings::default();
        target
            .render_ids(self.gpu.dq(), &self.shot(d, camera, &s))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    fn draw(&self, d: &Drawn, camera: &Camera, s: &DrawSettings, size: u32) -> Image {
        let values = d.scene.face_values(
            s.colour,
            &d.classes,
            &d.hk,
            &d.analysis,
            (&d.topo, &d.patches),
        );
        d.scene.set_face_values(&self.gpu.queue, &values);
        let target = Offscreen::new(self.gpu.dq(), size, size, self.renderer.sample_count())
            .unwrap_or_else(|e| panic!("{e}"));
        target
            .render(self.gpu.dq(), &self.shot(d, camera, s))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    fn shot<'a>(&'a self, d: &'a Drawn, camera: &'a Camera, s: &'a DrawSettings) -> Shot<'a> {
        Shot {
            renderer: &self.renderer,
            scene: &d.scene,
            camera,
            settings: s,
        }
    }
}

fn camera(scene: &Scene, view: ViewAngle) -> Camera {
    let mut c = scene.fitted_camera(1.0);
    c.set_view(view);
    c
}

/// No lighting: every covered pixel shows its albedo exactly.
fn unlit() -> DrawSettings {
    DrawSettings {
        lighting: Lighting {
            ambient: 1.0,
            diffuse: 0.0,
            specular: 0.0,
            shininess: 1.0,
        },
        ..DrawSettings::default()
    }
}

/// Diffuse light alone: a pixel's shade is its normal's cosine to the light.
const DIFFUSE_ONLY: Lighting = Lighting {
    ambient: 0.0,
    diffuse: 1.0,
    specular: 0.0,
    shininess: 1.0,
};

fn srgb8(c: [f32; 3]) -> [u8; 3] {
    c.map(|x| (x * 255.0).round() as u8)
}

/// A linear-light value as an 8-bit sRGB one, by the sRGB transfer function.
fn to_srgb(c: f64) -> i32 {
    let c = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round() as i32
}

fn close(p: [u8; 4], c: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() <= tol)
}

fn luminance(p: [u8; 4]) -> f32 {
    0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
}

/// The pixels `(x, y, face)` of a `size × size` face-id picture whose 3×3 neighbourhood is all
/// one face: away from face borders, where multisampling blends neighbours.
fn inner_pixels(ids: &[Option<u32>], size: u32) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
    let at = move |x: u32, y: u32| ids[(y * size + x) as usize];
    (1..size - 1)
        .flat_map(move |y| (1..size - 1).map(move |x| (x, y)))
        .filter_map(move |(x, y)| {
            let f = at(x, y)?;
            let inner = (0..3).all(|j| (0..3).all(|i| at(x + i - 1, y + j - 1) == Some(f)));
            inner.then_some((x, y, f))
        })
}

/// Pixels strictly inside and strictly outside a sphere's silhouette, in a front view.
fn silhouette_test(image: &Image, d: &Drawn, cam: &Camera, inside: impl Fn([u8; 4]) -> bool) {
    let size = image.width;
    let (cx, cy) = cam.project(Vec3::ZERO, size, size).expect("centre visible");
    // The silhouette of the unit-radius sphere (scene radius 0.5) seen from `distance`.
    let r = d.scene.radius();
    let half = (0.5 * cam.fov_y).to_radians().tan();
    let ang = (r / cam.distance).asin().tan();
    let rpx = ang / half * 0.5 * size as f32;
    let background = srgb8(DrawSettings::default().background);
    let (mut n_in, mut n_out) = (0, 0);
    for y in 0..size {
        for x in 0..size {
            let dist = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
            let p = image.pixel(x, y);
            if dist < 0.9 * rpx {
                assert!(inside(p), "pixel ({x}, {y}) inside the sphere is {p:?}");
                n_in += 1;
            } else if dist > 1.1 * rpx {
                assert!(close(p, background, 1), "pixel ({x}, {y}) outside is {p:?}");
                n_out += 1;
            }
        }
    }
    assert!(n_in > 1000 && n_out > 1000);
}

/// A picture of one pixel shows the sphere at its centre: the faces' push back (so that edges
/// win on them) took their steep parts, whose depth changes most across a pixel, to the far
/// plane's depth, which failed the test against the cleared depth there, and every such
/// picture was background.
#[test]
fn a_one_pixel_picture_shows_the_mesh() {
    let rig = rig();
    let d = rig.upload(&sphere(2000));
    let cam = camera(&d.scene, ViewAngle::Front);
    let background = srgb8(DrawSettings::default().background);
    let p = rig.draw(&d, &cam, &unlit(), 1).pixel(0, 0);
    assert!(!close(p, background, 8), "{p:?}");
}

/// The copy a window's egui shows is the drawn picture byte for byte, on any backend (the
/// copy leaves the sRGB target's bytes as they are, where GL could have decoded them), and a
/// target without it has nothing to copy.
#[test]
fn the_displayed_copy_is_the_picture() {
    let rig = rig();
    let d = rig.upload(&sphere(2000));
    let cam = camera(&d.scene, ViewAngle::Iso);
    let s = DrawSettings::default();
    let gpu = rig.gpu.dq();
    let samples = rig.renderer.sample_count();
    let shown = Offscreen::for_display(gpu, 96, 64, samples).unwrap_or_else(|e| panic!("{e}"));
    assert!(shown.display_view().is_some());
    let shot = rig.shot(&d, &cam, &s);
    shown.submit(gpu, &shot);
    let copy = shown.displayed(gpu).unwrap_or_else(|e| panic!("{e}"));
    let drawn = shown.render(gpu, &shot).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(copy, drawn);
    // Mid-tones, where decoding sRGB would show most.
    assert!(copy.rgba.iter().any(|&b| (64..192).contains(&b)));
    let plain = Offscreen::new(gpu, 96, 64, samples).unwrap_or_else(|e| panic!("{e}"));
    assert!(plain.display_view().is_none());
}

#[test]
fn sphere_in_class_colours_is_blue() {
    let rig = rig();
    let d = rig.upload(&sphere(2000));
    assert!(d.classes.iter().all(|&c| c == Class::Convex));
    let cam = camera(&d.scene, ViewAngle::Front);
    let blue = srgb8(meshseg::render::colormap::class_colour(Class::Convex));
    let image = rig.draw(&d, &cam, &unlit(), 256);
    silhouette_test(&image, &d, &cam, |p| close(p, blue, 2));
    // Lit, it is still blue everywhere on the mesh: blue dominates each pixel.
    let image = rig.draw(&d, &cam, &DrawSettings::default(), 256);
    silhouette_test(&image, &d, &cam, |p| p[2] > p[0] && p[2] > p[1]);
}

/// Vertices that no face uses do not frame the view: a sphere with two such vertices far off
/// (at 100 and 1e9, as an export that deleted faces leaves them) is drawn as the sphere alone,
/// pixel for pixel (it was a few pixels in a corner).
#[test]
fn isolated_vertices_do_not_frame_the_view() {
    let rig = rig();
    let alone = sphere(2000);
    let mut positions = alone.positions().to_vec();
    positions.extend([DVec3::new(100.0, 0.0, 0.0), DVec3::splat(1e9)]);
    let faces: Vec<&[u32]> = alone.faces().collect();
    let stray = Mesh::from_polygons(positions, &faces).expect("valid");
    let (a, b) = (rig.upload(&alone), rig.upload(&stray));
    assert_eq!(a.scene.radius(), b.scene.radius());
    assert_eq!(a.scene.frame(), b.scene.frame());
    let (cam_a, cam_b) = (
        camera(&a.scene, ViewAngle::Iso),
        camera(&b.scene, ViewAngle::Iso),
    );
    assert_eq!(
        rig.draw(&a, &cam_a, &DrawSettings::default(), 96),
        rig.draw(&b, &cam_b, &DrawSettings::default(), 96)
    );
}

// A sphere of radius 1.5e308, whose size overflows f64, is drawn as the unit one is: in class
// colours, and by face curvature (about 1/r = 7e-309) on the diverging map, pixel by pixel.
#[test]
fn sphere_past_f64_is_drawn() {
    let rig = rig();
    let unit = sphere(2000);
    let positions = unit.positions().iter().map(|p| 1.5e308 * *p).collect();
    let faces: Vec<&[u32]> = unit.faces().collect();
    let d = rig.upload(&Mesh::from_polygons(positions, &faces).expect("a mesh"));
    assert!(d.classes.iter().all(|&c| c == Class::Convex));
    let cam = camera(&d.scene, ViewAngle::Front);
    let blue = srgb8(meshseg::render::colormap::class_colour(Class::Convex));
    let image = rig.draw(&d, &cam, &unlit(), 256);
    silhouette_test(&image, &d, &cam, |p| close(p, blue, 2));

    let values = &d.analysis.face_curvature;
    // Twice the robust range: the faces spread over the map's positive half.
    let range = 2.0 * meshseg::render::colormap::robust_range(values).expect("a range");
    let s = DrawSettings {
        colour: ColourMode::FaceCurvature,
        range,
        ..unlit()
    };
    let image = rig.draw(&d, &cam, &s, 256);
    let ids = rig.ids(&d, &cam, 256);
    let mut checked = 0;
    for (x, y, f) in inner_pixels(&ids, 256) {
        let k = values.get(f as usize).expect("defined on a closed sphere");
        let expected = srgb8(meshseg::render::colormap::diverging(k, range));
        let p = image.pixel(x, y);
        assert!(close(p, expected, 2), "face {f}: {p:?}, {k} → {expected:?}");
        checked += 1;
    }
    assert!(checked > 2000, "{checked} pixels");
}

#[test]
fn inside_out_sphere_is_white() {
    let rig = rig();
    let d = rig.upload(&sphere(2000).flipped());
    let cam = camera(&d.scene, ViewAngle::Front);
    let image = rig.draw(&d, &cam, &unlit(), 256);
    silhouette_test(&image, &d, &cam, |p| close(p, [255, 255, 255], 1));
    // Lit (two-sided, so the inward normals still catch the headlight): grey to white.
    let image = rig.draw(&d, &cam, &DrawSettings::default(), 256);
    silhouette_test(&image, &d, &cam, |p| {
        (p[0] as i32 - p[2] as i32).abs() <= 2
            && (p[0] as i32 - p[1] as i32).abs() <= 2
            && p[0] > 60
    });
}

/// Over the interior of the silhouette: the share of pixels where the luminance profile bends
/// sharply (second difference along a row above `step`: the kinks at facet boundaries), and
/// the brightest luminance.
fn shading_stats(image: &Image, step: f32) -> (f32, f32) {
    let background = srgb8(DrawSettings::default().background);
    let (mut kinks, mut pixels, mut peak) = (0, 0, 0.0f32);
    for y in 0..image.height {
        for x in 2..image.width - 2 {
            let row: Vec<[u8; 4]> = (x - 2..=x + 2).map(|i| image.pixel(i, y)).collect();
            if row.iter().any(|p| close(*p, background, 8)) {
                continue;
            }
            let l: Vec<f32> = row.iter().map(|p| luminance(*p)).collect();
            pixels += 1;
            if (l[1] - 2.0 * l[2] + l[3]).abs() > step {
                kinks += 1;
            }
            peak = peak.max(l[2]);
        }
    }
    (kinks as f32 / pixels.max(1) as f32, peak)
}

// Flat shading shows facets (luminance jumps at every face boundary), Gouraud and MVC-Phong are
// smooth; on a coarse sphere Phong's specular peak is sharper than Gouraud's, which can only
// interpolate the highlight between vertices.
#[test]
fn shading_modes_differ_as_expected() {
    let rig = rig();
    let d = rig.upload(&sphere(180));
    let mut cam = camera(&d.scene, ViewAngle::Front);
    // Half a face off any vertex, so no vertex sits under the headlight's peak.
    cam.azimuth = 5.0;
    cam.elevation = 7.0;
    let lit = |shading| DrawSettings {
        shading,
        lighting: Lighting {
            ambient: 0.1,
            diffuse: 0.6,
            specular: 0.5,
            shininess: 80.0,
        },
        ..DrawSettings::default()
    };
    let flat = shading_stats(&rig.draw(&d, &cam, &lit(Shading::Flat), 320), 4.0);
    let gouraud = shading_stats(&rig.draw(&d, &cam, &lit(Shading::Gouraud), 320), 4.0);
    let phong = shading_stats(&rig.draw(&d, &cam, &lit(Shading::Phong), 320), 4.0);
    assert!(
        flat.0 > 5.0 * phong.0.max(0.001),
        "flat {flat:?} phong {phong:?}"
    );
    assert!(
        flat.0 > 5.0 * gouraud.0.max(0.001),
        "flat {flat:?} gouraud {gouraud:?}"
    );
    assert!(
        phong.1 > gouraud.1 + 10.0,
        "peaks: phong {} gouraud {}",
        phong.1,
        gouraud.1
    );
}

/// One square in the y = 0 plane, as one quad or as two triangles along the diagonal (0, 2).
fn square(as_quad: bool) -> Mesh {
    let p = vec![
        DVec3::new(-1.0, 0.0, -1.0),
        DVec3::new(1.0, 0.0, -1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(-1.0, 0.0, 1.0),
    ];
    if as_quad {
        Mesh::from_polygons(p, &[vec![0u32, 1, 2, 3]]).expect("valid")
    } else {
        Mesh::from_polygons(p, &[vec![0u32, 1, 2], vec![0, 2, 3]]).expect("valid")
    }
}

/// Largest luminance difference between mirrored pixels over the middle of the picture.
fn asymmetry(image: &Image, mirror: impl Fn(u32, u32) -> (u32, u32)) -> f32 {
    let n = image.width;
    let mut worst = 0.0f32;
    for y in n / 5..4 * n / 5 {
        for x in n / 5..4 * n / 5 {
            let (mx, my) = mirror(x, y);
            worst =
                worst.max((luminance(image.pixel(x, y)) - luminance(image.pixel(mx, my))).abs());
        }
    }
    worst
}

/// The square (as one quad, or as two triangles) with `normals` at its corners, in plain white
/// under diffuse light alone, seen from the top in MVC-Phong: the mesh, what was drawn, the
/// camera and the `size × size` picture.
fn lit_square(
    rig: &Rig,
    as_quad: bool,
    normals: [DVec3; 4],
    size: u32,
) -> (Mesh, Drawn, Camera, Image) {
    let mesh = square(as_quad);
    let d = rig.upload(&mesh);
    d.scene.set_normals(
        &rig.gpu.queue,
        &mesh,
        |v: VertexId| normals[v.idx()],
        &Scalars::new(vec![f64::NAN; 4]),
    );
    let cam = camera(&d.scene, ViewAngle::Top);
    let settings = DrawSettings {
        shading: Shading::Phong,
        colour: ColourMode::Plain,
        plain_colour: [1.0, 1.0, 1.0],
        lighting: DIFFUSE_ONLY,
        ..DrawSettings::default()
    };
    let image = rig.draw(&d, &cam, &settings, size);
    (mesh, d, cam, image)
}

// Normals mirror-symmetric about the square's midline x = 0 but not affine (the two corners at
// z = −1 tilt outward, the two at z = +1 do not). MVC over the quad keeps the mirror symmetry;
// barycentric interpolation over the two triangles cannot, since the mirror swaps the diagonal
// (0, 2) for (1, 3). (A mirror about a diagonal maps either triangulation to itself, so only a
// symmetry that moves the diagonal can show the seam.)
#[test]
fn mvc_phong_has_no_seam_on_a_quad() {
    let rig = rig();
    let normals = [
        DVec3::new(-0.9, 1.0, 0.0),
        DVec3::new(0.9, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
    ]
    .map(|n| n.normalize());
    let mut asym = Vec::new();
    for as_quad in [true, false] {
        let (_, _, _, image) = lit_square(&rig, as_quad, normals, 200);
        asym.push(asymmetry(&image, |x, y| (image.width - 1 - x, y)));
    }
    assert!(
        asym[0] <= 2.0,
        "MVC over the quad is not mirror-symmetric: {}",
        asym[0]
    );
    assert!(
        asym[1] >= 10.0,
        "the triangulated square shows no seam: {}",
        asym[1]
    );
}

// method.md §8's Blinn-Phong terms where the eye looks straight down on the square, at the
// centre pixel (the view, light and half vector all (0, 1, 0)), every vertex normal tilted 30°:
// MVC-Phong's diffuse term is cos 30° (239 in sRGB), its specular cos⁸ 30° at shininess 8
// (153; 239 were the exponent left out), and Flat shading lights the face's own normal, not the
// vertex normals: 255 for either term.
#[test]
fn lighting_terms_at_the_centre_of_a_tilted_square() {
    let rig = rig();
    let mesh = square(true);
    let d = rig.upload(&mesh);
    let tilted = DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0);
    d.scene.set_normals(
        &rig.gpu.queue,
        &mesh,
        |_| tilted,
        &Scalars::new(vec![f64::NAN; 4]),
    );
    let cam = camera(&d.scene, ViewAngle::Top);
    let size = 101;
    let specular = |shininess| Lighting {
        ambient: 0.0,
        diffuse: 0.0,
        specular: 1.0,
        shininess,
    };
    let cos30 = 3f64.sqrt() / 2.0;
    for (shading, lighting, expected) in [
        (Shading::Phong, DIFFUSE_ONLY, to_srgb(cos30)),
        (Shading::Phong, specular(8.0), to_srgb(cos30.powi(8))),
        (Shading::Phong, specular(1.0), to_srgb(cos30)),
        (Shading::Flat, DIFFUSE_ONLY, 255),
        (Shading::Flat, specular(8.0), 255),
    ] {
        let s = DrawSettings {
            shading,
            colour: ColourMode::Plain,
            plain_colour: [1.0, 1.0, 1.0],
            lighting,
            ..DrawSettings::default()
        };
        let p = rig.draw(&d, &cam, &s, size).pixel(size / 2, size / 2);
        let e = u8::try_from(expected).expect("a byte");
        assert!(
            close(p, [e; 3], 1),
            "{shading:?} {lighting:?}: {p:?} against {expected}"
        );
    }
    assert_eq!((to_srgb(cos30), to_srgb(cos30.powi(8))), (239, 153));
}

// MVC-Phong's normal at a fragment is method.md §8's: the vertex normals weighted by the mean
// value coordinates of the point over the quad, `(tan(α_{i−1}/2) + tan(α_i/2)) / |U_i − x|`
// with `tan(α/2) = |a×b| / (|a||b| + a·b)`, normalised, and the headlight's Lambert term of it
// is the pixel (the normals lean up to 63° from the square's and are not affine over it).
#[test]
fn mvc_phong_interpolates_by_mean_value_coordinates() {
    let rig = rig();
    let normals = [
        DVec3::new(-2.0, 1.0, 0.5),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(0.5, 1.0, 2.0),
        DVec3::new(0.0, 1.0, 0.0),
    ]
    .map(|n| n.normalize());
    let size = 200;
    let (mesh, d, cam, image) = lit_square(&rig, true, normals, size);
    let corners = mesh.positions();
    let mvc = |x: DVec3| {
        let t = |i: usize| {
            let (a, b) = (corners[i] - x, corners[(i + 1) % 4] - x);
            a.cross(b).length() / (a.length() * b.length() + a.dot(b))
        };
        (0..4)
            .map(|i| (t((i + 3) % 4) + t(i)) / (corners[i] - x).length() * normals[i])
            .sum::<DVec3>()
            .normalize()
    };
    let mut shades = Vec::new();
    for x in [
        DVec3::new(0.3, 0.0, -0.5),
        DVec3::new(-0.6, 0.0, 0.2),
        DVec3::new(0.1, 0.0, 0.7),
        DVec3::new(0.8, 0.0, -0.8),
    ] {
        let p = d.scene.to_scene(x);
        let (px, py) = cam.project(p, size, size).expect("in view");
        // The world point at the pixel's centre, where the fragment is evaluated: seen from the
        // top, the square fills the screen rectangle between corners 0 and 2, (−1, −1) and
        // (1, 1) in x and z.
        let (ux, uy) = (px.floor() + 0.5, py.floor() + 0.5);
        let [c0, c2] = [0, 2].map(|i| {
            cam.project(d.scene.to_scene(corners[i]), size, size)
                .expect("in view")
        });
        let along = |u: f32, a: f32, b: f32| f64::from(2.0 * (u - a) / (b - a) - 1.0);
        let world = DVec3::new(along(ux, c0.0, c2.0), 0.0, along(uy, c0.1, c2.1));
        assert!(world.distance(x) < 0.02, "{world} for {x}");
        let n = mvc(world);
        let v = (cam.eye() - d.scene.to_scene(world)).normalize().as_dvec3();
        let expected = to_srgb(n.dot(v));
        let got = i32::from(image.pixel(px as u32, py as u32)[0]);
        assert!(
            (got - expected).abs() <= 2,
            "at {x}: {got}, expected {expected}"
        );
        shades.push(got);
    }
    // The points see different normals, so the check is not of one shade.
    assert!(shades.iter().max() > shades.iter().min());
}

// With +Z up a square on the XY plane is the ground: whole from the top, edge-on from the
// front. With +Y up it stands facing the front view. Its pixels are those its corners, as the
// camera projects them, enclose.
#[test]
fn up_axis_turns_the_world() {
    let rig = rig();
    let p = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(x, y)| DVec3::new(x, y, 0.0))
        .to_vec();
    let mesh = Mesh::from_polygons(p, &[vec![0u32, 1, 2], vec![0, 2, 3]]).expect("valid");
    let d = rig.upload(&mesh);
    let size = 128;
    // The share of the picture the square covers, and the share its corners, projected by the
    // camera, enclose (the shoelace formula).
    let covered = |up: UpAxis, view: ViewAngle| {
        let mut cam = camera(&d.scene, view);
        cam.up_axis = up;
        let ids = rig.ids(&d, &cam, size);
        let drawn = ids.iter().filter(|i| i.is_some()).count() as f64 / ids.len() as f64;
        let corners: Vec<(f32, f32)> = mesh
            .positions()
            .iter()
            .map(|&p| {
                cam.project(d.scene.to_scene(p), size, size)
                    .expect("in view")
            })
            .collect();
        let twice: f32 = (0..4)
            .map(|i| {
                let ((x0, y0), (x1, y1)) = (corners[i], corners[(i + 1) % 4]);
                x0 * y1 - x1 * y0
            })
            .sum();
        (drawn, f64::from(twice.abs() / 2.0) / f64::from(size * size))
    };
    // Face-on, the fitted view shows the 2×2 square in about 3.1×3.1 units: 42% of it, as its
    // projected corners enclose, but for the pixels its edges cut (the centres counted: 84² of
    // 128² against 83.3²), under two rows' worth.
    for (up, view) in [(UpAxis::Z, ViewAngle::Top), (UpAxis::Y, ViewAngle::Front)] {
        let (c, enclosed) = covered(up, view);
        assert!((0.35..0.5).contains(&c), "{up:?} {view:?}: {c}");
        assert!(
            (c - enclosed).abs() < 2.0 / f64::from(size),
            "{c} against {enclosed}"
        );
    }
    // Edge on, from an eye in its plane: a line, which covers no pixel.
    for (up, view) in [(UpAxis::Z, ViewAngle::Front), (UpAxis::Y, ViewAngle::Top)] {
        let (c, _) = covered(up, view);
        assert_eq!(c, 0.0, "{up:?} {view:?}");
    }
}

// The face under a pixel is the face whose projected centre is there.
#[test]
fn picking_finds_the_face_under_its_centre() {
    let rig = rig();
    let mesh = sphere(1000);
    let d = rig.upload(&mesh);
    let cam = camera(&d.scene, ViewAngle::Iso);
    let size = 512;
    let ids = rig.ids(&d, &cam, size);
    let (mut tried, mut hit) = (0, 0);
    for f in 0..mesh.face_count() {
        let f = FaceId(f as u32);
        let centre = d.scene.to_scene(d.analysis.faces.centre(f));
        let n = d
            .analysis
            .faces
            .normal(f)
            .expect("sphere faces have normals")
            .as_vec3();
        if n.dot((cam.eye() - centre).normalize()) < 0.5 {
            continue;
        }
        let (x, y) = cam.project(centre, size, size).expect("in front");
        tried += 1;
        hit += (ids[y as usize * size as usize + x as usize] == Some(f.0)) as usize;
    }
    assert!(tried > 100);
    assert_eq!(hit, tried, "{hit} of {tried} face centres pick their face");
    // The corners of the picture are background.
    assert_eq!(ids[0], None);
    assert_eq!(ids[ids.len() - 1], None);
}

/// A "C": a thick ring with a gap, one polygon of `n` corners on each arc (a concave face of
/// `2n` corners in the z = 0 plane, counter-clockwise about +Z), and its area.
fn c_polygon(n: usize) -> (Mesh, f64) {
    let (outer, inner, gap) = (1.0, 0.6, 0.5f64);
    let arc = |r: f64, i: usize| {
        let t = gap / 2.0 + (std::f64::consts::TAU - gap) * i as f64 / (n - 1) as f64;
        DVec3::new(r * t.cos(), r * t.sin(), 0.0)
    };
    let mut p: Vec<DVec3> = (0..n).map(|i| arc(outer, i)).collect();
    p.extend((0..n).rev().map(|i| arc(inner, i)));
    let face: Vec<u32> = (0..2 * n as u32).collect();
    let area = (0..p.len())
        .map(|i| p[i].cross(p[(i + 1) % p.len()]).z / 2.0)
        .sum();
    (Mesh::from_polygons(p, &[face]).expect("a polygon"), area)
}

// A concave polygon of 20000 corners is cut into 19998 triangles, each turning as the polygon
// does, whose boundaries add up to the polygon's (every diagonal run once each way): with
// every triangle positive, they then tile it without overlap, and their areas add up to its.
// (Plain ear clipping took minutes over such a polygon.)
// So is the same polygon 3e308 across, whose corners' differences overflow f64 (its
// triangles are measured on the unit one's corners).
#[test]
fn a_large_concave_polygon_is_triangulated_exactly() {
    let (mesh, area) = c_polygon(10_000);
    let huge = Mesh::from_polygons(
        mesh.positions().iter().map(|&q| 1.5e308 * q).collect(),
        &[mesh.face(FaceId(0))],
    )
    .expect("a polygon");
    for drawn in [&mesh, &huge] {
        let tris = meshseg::render::scene::triangulate(drawn, |_| DVec3::Z);
        assert_eq!(tris.len(), 4 * 19_998);
        let p = |v: u32| mesh.position(VertexId(v));
        let mut sum = 0.0;
        let mut chain: std::collections::HashMap<(u32, u32), i32> = Default::default();
        for t in tris.chunks_exact(4) {
            let a = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).z / 2.0;
            assert!(a > 0.0, "a triangle turns the other way, or is flat: {a}");
            assert_eq!(t[3], 0);
            sum += a;
            for (u, w) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *chain.entry((u.min(w), u.max(w))).or_default() += if u < w { 1 } else { -1 };
            }
        }
        chain.retain(|_, n| *n != 0);
        let face = mesh.face(FaceId(0));
        let boundary: std::collections::HashMap<(u32, u32), i32> = (0..face.len())
            .map(|i| {
                let (u, w) = (face[i], face[(i + 1) % face.len()]);
                ((u.min(w), u.max(w)), if u < w { 1 } else { -1 })
            })
            .collect();
        assert_eq!(
            chain, boundary,
            "the triangles' boundaries are not the polygon's"
        );
        assert!((sum - area).abs() < 1e-9 * area, "{sum} against {area}");
    }
}

// Drawn in MVC-Phong (whose per-fragment pass over a face's corners stops at 256 corners, so
// the picture takes no longer than a triangle mesh's), the C covers its ring and leaves its
// hole and its gap empty.
#[test]
fn a_large_concave_polygon_is_drawn_with_its_hole() {
    let rig = rig();
    let (mesh, _) = c_polygon(10_000);
    let d = rig.upload(&mesh);
    let mut cam = camera(&d.scene, ViewAngle::Top);
    cam.up_axis = UpAxis::Z;
    cam.set_view(ViewAngle::Top);
    let size = 256;
    let image = rig.draw(&d, &cam, &DrawSettings::default(), size);
    let ids = rig.ids(&d, &cam, size);
    let pixel = |q: DVec3| {
        let (x, y) = cam
            .project(d.scene.to_scene(q), size, size)
            .expect("in view");
        (x as u32, y as u32)
    };
    let at = |q: DVec3| {
        let (x, y) = pixel(q);
        ids[(y * size + x) as usize]
    };
    // In the face ids and in the MVC-Phong picture alike.
    let background = srgb8(DrawSettings::default().background);
    for (q, covered) in [
        (DVec3::new(0.0, 0.8, 0.0), true),
        (DVec3::new(-0.8, 0.0, 0.0), true),
        (DVec3::new(0.0, -0.8, 0.0), true),
        (DVec3::ZERO, false),
        (DVec3::new(0.3, 0.0, 0.0), false),
        (DVec3::new(0.8, 0.0, 0.0), false),
    ] {
        assert_eq!(at(q), covered.then_some(0), "at {q}");
        let (x, y) = pixel(q);
        assert_eq!(
            !close(image.pixel(x, y), background, 8),
            covered,
            "at {q}: {:?}",
            image.pixel(x, y)
        );
    }
}

// Face curvature of a plane is 0 everywhere: the colour map's middle, exactly, at every pixel
// inside a face.
#[test]
fn colour_map_middle_on_a_plane() {
    let rig = rig();
    let mesh = shapes::generate(
        Shape::Plane,
        &GenerateOptions {
            faces: 200,
            ..Default::default()
        },
    );
    let d = rig.upload(&mesh);
    // The plane is z = 0: the front view looks at it face on.
    let cam = camera(&d.scene, ViewAngle::Front);
    let s = DrawSettings {
        colour: ColourMode::FaceCurvature,
        ..unlit()
    };
    assert!(d.analysis.face_curvature.defined().all(|k| k == 0.0));
    let image = rig.draw(&d, &cam, &s, 128);
    let mid = srgb8(meshseg::render::colormap::diverging(0.0, 1.0));
    let ids = rig.ids(&d, &cam, 128);
    let mut checked = 0;
    for (x, y, _) in inner_pixels(&ids, 128) {
        let p = image.pixel(x, y);
        assert!(close(p, mid, 1), "({x}, {y}): {p:?}");
        checked += 1;
    }
    assert!(checked > 1000, "{checked} pixels");
}

// The wireframe draws the polygon's own edges, not the diagonal that splits it for
// rasterisation.
#[test]
fn wireframe_draws_polygon_edges_only() {
    let rig = rig();
    let mesh = square(true);
    let d = rig.upload(&mesh);
    let cam = camera(&d.scene, ViewAngle::Top);
    let s = DrawSettings {
        colour: ColourMode::Plain,
        plain_colour: [1.0, 1.0, 1.0],
        wireframe: true,
        ..unlit()
    };
    let image = rig.draw(&d, &cam, &s, 200);
    let (x0, y0) = cam
        .project(Vec3::new(-0.5, 0.0, -0.5), 200, 200)
        .expect("corner");
    let (x1, y1) = cam
        .project(Vec3::new(0.5, 0.0, 0.5), 200, 200)
        .expect("corner");
    // Along both diagonals, away from the corners: the face's white.
    for t in [0.3f32, 0.5, 0.7] {
        let x = x0 + t * (x1 - x0);
        let y = y0 + t * (y1 - y0);
        let xo = x1 - t * (x1 - x0);
        assert!(close(image.pixel(x as u32, y as u32), [255, 255, 255], 1));
        assert!(close(image.pixel(xo as u32, y as u32), [255, 255, 255], 1));
    }
    // Across each border (the scene's square spans ±0.5), a line the picture without the
    // wireframe lacks: all four are boundary edges, which a wireframe of interior edges only
    // would leave out. (The line is darker than the face and lighter than the background.)
    let bare = rig.draw(
        &d,
        &cam,
        &DrawSettings {
            wireframe: false,
            ..s
        },
        200,
    );
    for middle in [[0.0, -0.5], [0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]] {
        let (x, y) = cam
            .project(Vec3::new(middle[0], 0.0, middle[1]), 200, 200)
            .expect("border");
        let (x, y) = (x.round() as u32, y.round() as u32);
        let change = (y - 3..=y + 3)
            .flat_map(|y| (x - 3..=x + 3).map(move |x| (x, y)))
            .map(|(x, y)| (luminance(image.pixel(x, y)) - luminance(bare.pixel(x, y))).abs())
            .fold(0.0, f32::max);
        assert!(change > 20.0, "{middle:?}: {change}");
    }
}

// GPU memory scales at well under 100 bytes a face.
#[test]
fn gpu_memory_per_face() {
    let rig = rig();
    let mesh = shapes::generate(
        Shape::Torus,
        &GenerateOptions {
            faces: 200_000,
            ..Default::default()
        },
    );
    let d = rig.upload(&mesh);
    let per_face = d.scene.gpu_bytes() as f64 / mesh.face_count() as f64;
    assert!(per_face < 100.0, "{per_face} bytes per face");
}

fn class_of_pixel(p: [u8; 4]) -> Option<Class> {
    Class::ALL
        .into_iter()
        .find(|&c| close(p, srgb8(meshseg::render::colormap::class_colour(c)), 2))
}

// Pictures of the real meshes are not blank and show more than one class.
#[test]
fn corpus_pictures_show_several_classes() {
    // Where the corpus tests find it: `$MESHSEG_CORPUS`, else `../shared/meshes`.
    let dir = std::env::var_os("MESHSEG_CORPUS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes")
        });
    if !dir.is_dir() {
        assert!(
            std::env::var("MESHSEG_REQUIRE_CORPUS").map_or(true, |v| v != "1"),
            "MESHSEG_REQUIRE_CORPUS=1 but {} is missing",
            dir.display()
        );
        println!("corpus tests did not run: {} not found", dir.display());
        return;
    }
    let rig = rig();
    for name in [
        "bunny00.off",
        "fandisk.off",
        "cow.off",
        "elephant-with-holes.off",
        "pig.stl",
    ] {
        let mesh = meshseg::io::load(&dir.join(name))
            .unwrap_or_else(|e| panic!("{e}"))
            .mesh;
        let d = rig.upload(&mesh);
        let cam = camera(&d.scene, ViewAngle::Iso);
        let image = rig.draw(&d, &cam, &unlit(), 256);
        let mut counts = [0usize; 5];
        for y in 0..image.height {
            for x in 0..image.width {
                if let Some(c) = class_of_pixel(image.pixel(x, y)) {
                    counts[c as usize] += 1;
                }
            }
        }
        let covered: usize = counts.iter().sum();
        assert!(
            covered > 256 * 256 / 20,
            "{name}: only {covered} mesh pixels"
        );
        let shown = counts.iter().filter(|&&n| n * 100 > covered).count();
        assert!(shown >= 2, "{name}: classes {counts:?}");
    }
}

// A highlighted face is tinted (its centre no longer the class blue) and nothing else changes
// beyond a pixel or so round it (its edges; their colours by sign are checked on a fold below).
#[test]
fn highlighted_face_stands_out() {
    let rig = rig();
    let mesh = sphere(400);
    let mut d = rig.upload(&mesh);
    let cam = camera(&d.scene, ViewAngle::Front);
    let size = 256;
    // The face under the centre of the picture.
    let ids = rig.ids(&d, &cam, size);
    let face = FaceId(ids[(size / 2 * size + size / 2) as usize].expect("the sphere is there"));
    let plain = rig.draw(&d, &cam, &unlit(), size);
    d.scene
        .set_highlight(&rig.gpu.queue, &d.topo, &d.analysis.edges.paper, Some(face));
    let lit = DrawSettings {
        highlight: Some(face),
        ..unlit()
    };
    let marked = rig.draw(&d, &cam, &lit, size);
    let blue = srgb8(meshseg::render::colormap::class_colour(Class::Convex));
    // Within `r` pixels of the face (MSAA and its edges' width).
    let near_face = |x: u32, y: u32, r: i64| {
        (-r..=r).any(|dy| {
            (-r..=r).any(|dx| {
                let (px, py) = (i64::from(x) + dx, i64::from(y) + dy);
                let inside =
                    (0..i64::from(size)).contains(&px) && (0..i64::from(size)).contains(&py);
                inside && ids[(py * i64::from(size) + px) as usize] == Some(face.0)
            })
        })
    };
    let (mut changed, mut changed_elsewhere, mut changed_far) = (0, 0, 0);
    for y in 0..size {
        for x in 0..size {
            let i = (y * size + x) as usize;
            if plain.pixel(x, y) != marked.pixel(x, y) {
                if ids[i] == Some(face.0) {
                    changed += 1;
                } else {
                    changed_elsewhere += 1;
                    changed_far += usize::from(!near_face(x, y, 2));
                }
            }
        }
    }
    let inside = ids.iter().filter(|&&i| i == Some(face.0)).count();
    assert!(
        changed * 10 > inside * 9,
        "{changed} of {inside} face pixels tinted"
    );
    let centre = d.scene.to_scene(d.analysis.faces.centre(face));
    let (cx, cy) = cam.project(centre, size, size).expect("visible");
    assert!(close(plain.pixel(cx as u32, cy as u32), blue, 10));
    assert!(!close(marked.pixel(cx as u32, cy as u32), blue, 10));
    // Only the face's own edges, a pixel or so wide, reach outside it.
    assert!(
        changed_elsewhere < inside && changed_far == 0,
        "{changed_elsewhere} pixels changed outside the face, {changed_far} of them away from it"
    );
}

// The wireframe by sign: on a W-shaped fold of four quads seen face on, the two ridges are
// convex and drawn blue, the valley between them concave and drawn red (the boundary's
// curvature is undefined); the plain wireframe tints none of them, and nor does the wireframe
// by sign with τ past every |κ| (every edge flat, as the classes count them).
#[test]
fn edge_signs_colour_the_wireframe() {
    let rig = rig();
    let h = 0.2;
    let xs = [-2.0, -1.0, 0.0, 1.0, 2.0];
    let z = |x: f64| if (x as i32) % 2 == 0 { 0.0 } else { h };
    let mut p = Vec::new();
    for &x in &xs {
        p.push(DVec3::new(x, -1.0, z(x)));
        p.push(DVec3::new(x, 1.0, z(x)));
    }
    let quads: Vec<[u32; 4]> = (0..4u32)
        .map(|i| [2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1])
        .collect();
    let d = rig.upload(&Mesh::from_polygons(p, &quads).expect("a fold"));
    let kappa = |x: f64| {
        (0..d.topo.edge_count())
            .find(|&e| {
                let [a, b] = d.topo.edge_vertices(meshseg::mesh::EdgeId(e as u32));
                a.0 / 2 == b.0 / 2 && xs[(a.0 / 2) as usize] == x
            })
            .map(|e| d.analysis.edges.paper.get(e))
            .expect("an edge across the strip")
    };
    // §4's closed form: a ridge's neighbours one across and h below make κ(M) = 2h, and its
    // faces lean alike either side, so nM is vertical, as nE = (M − E)/|M − E| is: up at a
    // ridge (2h), down at the valley (−2h).
    for (x, expected) in [(-1.0, 2.0 * h), (1.0, 2.0 * h), (0.0, -2.0 * h)] {
        let k = kappa(x).expect("defined");
        assert!((k - expected).abs() < 1e-12, "κ at x = {x}: {k}");
    }
    assert_eq!(kappa(-2.0), None);
    let cam = camera(&d.scene, ViewAngle::Front);
    let size = 256;
    let draw = |edge_colouring, tau| {
        let s = DrawSettings {
            colour: ColourMode::Plain,
            wireframe: true,
            edge_colouring,
            tau,
            ..unlit()
        };
        rig.draw(&d, &cam, &s, size)
    };
    let (by_sign, plain) = (
        draw(EdgeColouring::Sign, 0.0),
        draw(EdgeColouring::Plain, 0.0),
    );
    // A τ past every |κ| makes every edge flat, as the classes count them.
    let sizes = [-1.0, 0.0, 1.0].map(|x| kappa(x).map_or(0.0, f64::abs));
    let steepest = sizes.into_iter().fold(0.0, f64::max);
    let gentlest = sizes.into_iter().fold(f64::INFINITY, f64::min);
    let past = draw(EdgeColouring::Sign, 1.01 * steepest);
    // And one just under every |κ| leaves every sign (τ is in κ's unit, not the scene's).
    let under = draw(EdgeColouring::Sign, 0.99 * gentlest);
    // Even just under, where κ and τ round to one f32 (a τ typed from an edge's seven digits):
    // the classes compare in f64, and so do the lines.
    let just_under = draw(EdgeColouring::Sign, gentlest * (1.0 - 1e-9));
    // The faces' plain colour, and the pixel within two of the edge's middle that differs
    // from it most, as blue minus red over the face's (a line a pixel wide blends with the face
    // under multisampling, so its colour shows as a tint).
    let face = srgb8(DrawSettings::default().plain_colour).map(i32::from);
    let blueness = |image: &Image, x: f64| {
        let mid = d.scene.to_scene(DVec3::new(x, 0.0, z(x)));
        let (px, py) = cam.project(mid, size, size).expect("in view");
        let pixels = (-2..=2).flat_map(|dy: i32| {
            (-2..=2).map(move |dx: i32| {
                let p = image.pixel((px as i32 + dx) as u32, (py as i32 + dy) as u32);
                p.map(i32::from)
            })
        });
        let off = |p: &[i32; 4]| (0..3).map(|k| (p[k] - face[k]).abs()).sum::<i32>();
        let p = pixels.max_by_key(off).expect("pixels");
        (p[2] - face[2]) - (p[0] - face[0])
    };
    for image in [&by_sign, &under, &just_under] {
        for x in [-1.0, 1.0] {
            let b = blueness(image, x);
            assert!(b > 60, "the ridge at x = {x} is not drawn blue: {b}");
        }
        let b = blueness(image, 0.0);
        assert!(b < -40, "the valley is not drawn red: {b}");
    }
    for x in [-1.0, 0.0, 1.0] {
        let b = blueness(&plain, x);
        assert!(b.abs() < 40, "the plain wire at x = {x} is tinted: {b}");
        let b = blueness(&past, x);
        assert!(b.abs() < 40, "the edge at x = {x} is tinted past τ: {b}");
    }
}

// In HK colours every face shows its Besl–Jain class in the class palette, pixel by pixel, on a
// jittered torus where the paper's classes differ from HK's on a fifth of the faces or more.
#[test]
fn hk_classes_colour_each_face_by_its_hk_class() {
    let rig = rig();
    let mesh = shapes::generate(
        Shape::Torus,
        &GenerateOptions {
            faces: 4000,
            jitter: 0.3,
            ..Default::default()
        },
    );
    let d = rig.upload(&mesh);
    let hk = &d.hk;
    let differ = hk.iter().zip(&d.classes).filter(|(a, b)| a != b).count();
    assert!(differ * 5 > mesh.face_count(), "{differ} faces differ");
    let cam = camera(&d.scene, ViewAngle::Iso);
    let size = 256;
    let ids = rig.ids(&d, &cam, size);
    let s = DrawSettings {
        colour: ColourMode::HkClass,
        ..unlit()
    };
    let image = rig.draw(&d, &cam, &s, size);
    let (mut checked, mut shown) = (0, [0usize; 5]);
    for (x, y, f) in inner_pixels(&ids, size) {
        let class = hk[f as usize];
        let p = image.pixel(x, y);
        let expected = srgb8(meshseg::render::colormap::class_colour(class));
        assert!(close(p, expected, 2), "face {f}: {p:?}, HK says {class:?}");
        checked += 1;
        shown[class as usize] += 1;
    }
    assert!(checked > 2000, "{checked} pixels");
    assert!(shown[Class::Convex as usize] > 0 && shown[Class::SaddleConvex as usize] > 0);
}

/// The showcase surface the default mesh samples, at 2000 faces.
fn showcase() -> Mesh {
    shapes::generate(
        Shape::Showcase,
        &GenerateOptions {
            faces: 2000,
            ..Default::default()
        },
    )
}

/// Asserts that every two patches whose faces follow each other around an edge (across a
/// manifold edge, one where the orientation flips, or a non-manifold one) have `colours` at
/// least [`PATCH_APART`](meshseg::render::colormap::PATCH_APART) apart in some channel, and
/// counts the pairs that met across an edge of the last two kinds.
fn assert_neighbours_apart(topo: &Topology, patches: &[u32], colours: &[[u8; 3]]) -> usize {
    let mut across = 0;
    for e in 0..topo.edge_count() {
        let e = meshseg::mesh::EdgeId(e as u32);
        for w in topo.edge_halfedges(e).windows(2) {
            let [p, q] =
                [w[0], w[1]].map(|h| patches[topo.face(meshseg::mesh::HalfedgeId(h)).idx()]);
            let (c, d) = (colours[p as usize], colours[q as usize]);
            let apart = (0..3).map(|i| c[i].abs_diff(d[i])).max();
            assert!(
                p == q || apart >= Some(meshseg::render::colormap::PATCH_APART),
                "patches {p} and {q}: {c:?} and {d:?}"
            );
            across += usize::from(p != q && topo.edge_faces(e).is_none());
        }
    }
    across
}

// In patch colours every face shows its patch's colour, pixel by pixel, on the showcase surface
// the default mesh samples (here at 2000 faces: bumps, dimples and the plate around them, in
// dozens of patches), and the patches that touch along an edge have colours 64 apart in some
// channel (hues a golden angle apart by id had two such patches 10 apart).
#[test]
fn patches_colour_each_face_by_its_patch() {
    let rig = rig();
    let d = rig.upload(&showcase());
    let colours = meshseg::render::colormap::patch_colours(&d.topo, &d.patches);
    let colour = |p: u32| colours[p as usize];
    assert_neighbours_apart(&d.topo, &d.patches, &colours);
    let mut cam = d.scene.fitted_camera(1.0);
    cam.up_axis = UpAxis::Z;
    cam.set_view(ViewAngle::Top);
    let size = 384;
    let ids = rig.ids(&d, &cam, size);
    let s = DrawSettings {
        colour: ColourMode::Patch,
        ..unlit()
    };
    let image = rig.draw(&d, &cam, &s, size);
    let mut checked = 0;
    let mut seen = std::collections::HashSet::new();
    for (x, y, f) in inner_pixels(&ids, size) {
        let patch = d.patches[f as usize];
        let p = image.pixel(x, y);
        assert!(close(p, colour(patch), 2), "face {f}: {p:?}, patch {patch}");
        checked += 1;
        seen.insert(patch);
    }
    assert!(
        checked > 2000 && seen.len() > 20,
        "{checked} pixels, {} patches",
        seen.len()
    );
}

// Patches that meet where the faces' orientation flips, or at a non-manifold edge, are
// neighbours too: the showcase surface with its faces turned on one side (whose patches join
// across the seam), and three pages of a book, have such neighbours' colours apart (they were not
// compared: 459 pairs of a cow turned so were under 64 apart, the least 8).
#[test]
fn patch_colours_are_apart_across_flipped_and_nonmanifold_edges() {
    let mesh = showcase();
    // Turned on one side of x = 0: the classes there turn too, and differ across the seam.
    let faces: Vec<Vec<u32>> = mesh
        .faces()
        .map(|f| match mesh.position(VertexId(f[0])).x > 0.0 {
            false => f.to_vec(),
            true => f.iter().rev().copied().collect(),
        })
        .collect();
    let turned = Mesh::from_polygons(mesh.positions().to_vec(), &faces).expect("valid");
    let book = Mesh::from_polygons(
        vec![
            DVec3::ZERO,
            DVec3::Z,
            DVec3::X,
            DVec3::Y,
            DVec3::new(-1.0, 0.0, 0.0),
        ],
        &[vec![0, 1, 2], vec![0, 1, 3], vec![0, 1, 4]],
    )
    .expect("valid");
    for mesh in [turned, book] {
        let topo = Topology::build(&mesh);
        let a = analysis::run(&mesh, &topo, Settings::default());
        let patches = a.segment(&topo, 0.0).patch_of_face;
        let colours = meshseg::render::colormap::patch_colours(&topo, &patches);
        let across = assert_neighbours_apart(&topo, &patches, &colours);
        assert!(across > 0, "no patches met across such edges");
    }
}

// A colour range past f32 in scene units is taken to f32's end, not to 1: on the unit sphere
// (face curvature about 1, 2 in scene units), ranges of 1e39 and 1e-45 show every face as the
// map says in f64, near the middle and saturated (1e39 drew the saturated blue of 1e-2).
#[test]
fn colour_ranges_past_f32_saturate_or_fade() {
    let rig = rig();
    let d = rig.upload(&sphere(2000));
    let cam = camera(&d.scene, ViewAngle::Front);
    let size = 256;
    let ids = rig.ids(&d, &cam, size);
    for range in [1e39, f64::MAX, 1e-45, f64::MIN_POSITIVE] {
        let s = DrawSettings {
            colour: ColourMode::FaceCurvature,
            range,
            ..unlit()
        };
        let image = rig.draw(&d, &cam, &s, size);
        let mut checked = 0;
        for (x, y, f) in inner_pixels(&ids, size) {
            let k = d.analysis.face_curvature.get(f as usize).expect("closed");
            let expected = srgb8(meshseg::render::colormap::diverging(k, range));
            let p = image.pixel(x, y);
            assert!(
                close(p, expected, 2),
                "range {range}: face {f}: {p:?} vs {expected:?}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "{checked} pixels");
    }
}

// HK's K and H colour each face by its own value on the diverging map, pixel by pixel, on a
// torus 1e-60 times the generated size: its K, about 1e120, reaches the GPU's f32 only in scene
// units of 1/length² (in those of 1/length it would be 1e60, past f32's range). K is positive
// on the outer half and negative on the inner, H positive everywhere.
#[test]
fn hk_curvatures_colour_each_face_by_its_value() {
    let rig = rig();
    let torus = shapes::generate(
        Shape::Torus,
        &GenerateOptions {
            faces: 4000,
            ..Default::default()
        },
    );
    let positions = torus.positions().iter().map(|p| 1e-60 * *p).collect();
    let faces: Vec<&[u32]> = torus.faces().collect();
    let mesh = Mesh::from_polygons(positions, &faces).expect("a mesh");
    let d = rig.upload(&mesh);
    let cam = camera(&d.scene, ViewAngle::Iso);
    let size = 256;
    let ids = rig.ids(&d, &cam, size);
    for (mode, values) in [
        (ColourMode::HkGaussian, &d.analysis.hk.face_gaussian),
        (ColourMode::HkMean, &d.analysis.hk.face_mean),
    ] {
        let range = meshseg::render::colormap::robust_range(values).expect("a range");
        let s = DrawSettings {
            colour: mode,
            range,
            ..unlit()
        };
        let image = rig.draw(&d, &cam, &s, size);
        let (mut checked, mut signs) = (0, [0usize; 2]);
        for (x, y, f) in inner_pixels(&ids, size) {
            let k = values.get(f as usize).expect("defined on a closed torus");
            let p = image.pixel(x, y);
            let expected = srgb8(meshseg::render::colormap::diverging(k, range));
            assert!(
                close(p, expected, 2),
                "{mode:?} face {f}: {p:?}, {k} → {expected:?}"
            );
            checked += 1;
            signs[usize::from(k < 0.0)] += 1;
        }
        assert!(checked > 2000, "{checked} pixels");
        match mode {
            ColourMode::HkGaussian => assert!(signs[0] > 500 && signs[1] > 500, "{signs:?}"),
            _ => assert_eq!(signs[1], 0, "H is positive on a torus"),
        }
    }
}

/// A quad that crosses itself at the origin, 2 across in x and y.
fn bow_tie() -> Mesh {
    let p = vec![
        DVec3::new(-1.0, -1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, -1.0, 0.0),
        DVec3::new(-1.0, 1.0, 0.0),
    ];
    Mesh::from_polygons(p, &[vec![0u32, 1, 2, 3]]).expect("valid")
}

/// A bow tie (a quad that crosses itself) has a zero Newell normal and no vertex normals, but
/// area where it is drawn: in every shading it is lit as if it faced the eye, with no
/// highlight, so its pixels are its albedo at ambient plus diffuse, here exactly its class
/// colour. Its lighting once normalised a zero vector, which WGSL leaves undefined.
#[test]
fn faces_without_a_normal_are_lit_as_facing_the_eye() {
    let rig = rig();
    let bow_tie = bow_tie();
    let d = rig.upload(&bow_tie);
    assert_eq!(d.analysis.faces.normal(FaceId(0)), None);
    assert!((0..4).all(|v| d.analysis.normals.get(VertexId(v)).is_none()));
    let cam = camera(&d.scene, ViewAngle::Front);
    let size = 128;
    let ids = rig.ids(&d, &cam, size);
    let grey = srgb8(meshseg::render::colormap::class_colour(d.classes[0]));
    for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let s = DrawSettings {
            shading,
            lighting: Lighting {
                ambient: 0.25,
                diffuse: 0.75,
                specular: 0.5,
                shininess: 8.0,
            },
            ..DrawSettings::default()
        };
        let image = rig.draw(&d, &cam, &s, size);
        let inner: Vec<_> = inner_pixels(&ids, size).collect();
        assert!(inner.len() > 1000, "{} pixels", inner.len());
        for &(x, y, _) in &inner {
            let px = image.pixel(x, y);
            assert!(
                close(px, grey, 2),
                "{shading:?} at ({x}, {y}): {px:?} for {grey:?}"
            );
        }
    }
}

/// A wall two squares thick, 2e-7 apart, seen from 0.035 away (the scene is about 1 across):
/// the near plane is then a thousandth of the distance, and standard f32 depth gave both
/// sides one depth (1 − 10⁻³ has a step of 6e-8, the sides differ by 6e-9), so the back one,
/// drawn last, shows through where they tie. Reversed depth keeps them apart: every pixel picks the front.
/// Not on GL, whose shaders wgpu rewrites to GL's depth of −1 to 1 (`2z − w`), which rounds
/// away what reversing keeps.
#[test]
fn a_thin_wall_seen_from_close_shows_its_front() {
    let rig = rig();
    if rig.gpu.adapter.get_info().backend == wgpu::Backend::Gl {
        println!("on GL depth is not reversed to any gain: the thin wall was not drawn");
        return;
    }
    let gap = 2e-7;
    let mut p = Vec::new();
    for z in [0.0, -gap] {
        for (x, y) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
            p.push(DVec3::new(x, y, z));
        }
    }
    // The back square last, so that it is drawn last and wins where the depths tie (faces
    // pass where their depth equals what is there).
    let wall = Mesh::from_polygons(p, &[[0u32, 1, 2, 3], [4, 5, 6, 7]]).expect("valid");
    let d = rig.upload(&wall);
    let mut cam = camera(&d.scene, ViewAngle::Front);
    cam.distance = 0.035;
    let size = 64;
    let ids = rig.ids(&d, &cam, size);
    let front = ids.iter().filter(|&&id| id == Some(0)).count();
    assert_eq!(
        front,
        ids.len(),
        "{} pixels of the back square",
        ids.len() - front
    );
}

/// MVC-Phong over faces of many corners draws the depth first and then shades only the
/// nearest face at each pixel (the pass that tests for the depth the first left): unlit, each
/// pixel is its face's albedo, so the picture is flat shading's, pixel for pixel, seen at a
/// slant (the depth bias slopes) with the nearest of three stacked 12-gons drawn first, the
/// back one last, where a lost pixel would show the background or a face behind.
#[test]
fn mvc_phong_on_large_polygons_shows_the_nearest_face_only() {
    let rig = rig();
    let n = 12;
    let mut p = Vec::new();
    let mut faces = Vec::new();
    for layer in 0..3 {
        let z = -0.2 * layer as f64;
        let first = p.len() as u32;
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            p.push(DVec3::new(a.cos() + 0.1 * layer as f64, a.sin(), z));
        }
        faces.push((first..first + n).collect::<Vec<u32>>());
    }
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let d = rig.upload(&mesh);
    assert!(d.scene.draws_depth_first());
    // Quads and triangles are drawn in one pass.
    assert!(!rig.upload(&square(true)).scene.draws_depth_first());
    assert!(!rig.upload(&sphere(20)).scene.draws_depth_first());
    let mut cam = camera(&d.scene, ViewAngle::Front);
    cam.azimuth = 35.0;
    cam.elevation = 25.0;
    let drawn = |shading| {
        let s = DrawSettings {
            shading,
            colour: ColourMode::Patch,
            ..unlit()
        };
        rig.draw(&d, &cam, &s, 128)
    };
    let (flat, phong) = (drawn(Shading::Flat), drawn(Shading::Phong));
    let background = flat
        .rgba
        .chunks_exact(4)
        .filter(|p| p[..3] == flat.rgba[..3])
        .count();
    assert!(
        background < flat.rgba.len() / 4 / 2,
        "{background} pixels of background"
    );
    let differ = flat
        .rgba
        .chunks_exact(4)
        .zip(phong.rgba.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ from flat shading's");
}

/// A bow-tie quad (no face normal) whose vertices do have normals, all one tilted `N0`: MVC-Phong
/// interpolates them with unsigned weights (method.md §8's `|a×b|`), so every inner pixel is lit
/// by `N0`, as Gouraud lights it, not as facing the eye (the face normal signed every weight to
/// 0): at two points, the headlight's Lambert term of `N0` exactly.
#[test]
fn a_bow_tie_with_vertex_normals_is_lit_by_them() {
    let rig = rig();
    let bow_tie = bow_tie();
    let d = rig.upload(&bow_tie);
    let tilted = DVec3::new(3f64.sqrt(), 0.0, 1.0).normalize();
    d.scene.set_normals(
        &rig.gpu.queue,
        &bow_tie,
        |_: VertexId| tilted,
        &Scalars::new(vec![f64::NAN; 4]),
    );
    let cam = camera(&d.scene, ViewAngle::Front);
    let size = 128;
    let ids = rig.ids(&d, &cam, size);
    let lit = |shading| {
        let s = DrawSettings {
            shading,
            lighting: DIFFUSE_ONLY,
            ..DrawSettings::default()
        };
        rig.draw(&d, &cam, &s, size)
    };
    let (gouraud, phong) = (lit(Shading::Gouraud), lit(Shading::Phong));
    // Facing the eye, a pixel would show its whole albedo; 60° off, about half of it.
    let [r, g, b] = srgb8(meshseg::render::colormap::class_colour(d.classes[0]));
    let facing = luminance([r, g, b, 255]);
    let inner: Vec<_> = inner_pixels(&ids, size).collect();
    assert!(inner.len() > 1000, "{} pixels", inner.len());
    let mut worst = 0.0f32;
    for &(x, y, _) in &inner {
        let (g, p) = (luminance(gouraud.pixel(x, y)), luminance(phong.pixel(x, y)));
        assert!(
            g < facing - 20.0,
            "Gouraud at ({x}, {y}): {g} against {facing}"
        );
        worst = worst.max((g - p).abs());
    }
    assert!(worst <= 4.0, "MVC-Phong strays {worst} from Gouraud");
    // MVC-Phong's pixel is the headlight's Lambert term of N0 there: the albedo, in linear
    // light, times N0·v, v toward the eye. N0 leans toward +x, so the right half, seen from
    // further round, is darker than the left.
    let albedo = meshseg::render::colormap::class_colour(d.classes[0]);
    let albedo = meshseg::render::colormap::to_linear(albedo);
    let mut seen = Vec::new();
    for x in [-2.0 / 3.0, 2.0 / 3.0] {
        let p = d.scene.to_scene(DVec3::new(x, 0.0, 0.0));
        let ndv = tilted.as_vec3().dot((cam.eye() - p).normalize());
        let (px, py) = cam.project(p, size, size).expect("in view");
        let pixel = phong.pixel(px as u32, py as u32);
        for k in 0..3 {
            let expected = to_srgb(f64::from(albedo[k] * ndv));
            let got = i32::from(pixel[k]);
            assert!(
                (got - expected).abs() <= 2,
                "x {x}, channel {k}: {got}, expected {expected}"
            );
        }
        seen.push(luminance(pixel));
    }
    assert!(seen[0] > seen[1] + 10.0, "{seen:?}");
}

/// What a device cannot hold is an error that says so before wgpu is asked for it (it would
/// panic on its validation): a mesh's buffers past a device asked for 64 KiB bindings, which
/// the faces of 4000 (20 bytes each) and their triangles pass; a read-back past 64 KiB
/// buffers; and a device with fewer storage buffers than a mesh takes.
#[test]
fn a_mesh_too_large_for_the_device_is_an_error() {
    let rig = rig();
    let (device, queue) = rig.device_with(wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 16,
        ..rig.gpu.adapter.limits()
    });
    let renderer = Renderer::new(&device, Offscreen::FORMAT, 1);
    let upload = |faces| {
        let mesh = sphere(faces);
        let topo = Topology::build(&mesh);
        let analysis = analysis::run(&mesh, &topo, Settings::default());
        let dq = meshseg::render::gpu::DeviceQueue {
            device: &device,
            queue: &queue,
        };
        Scene::new(dq, &renderer, &mesh, &topo, &analysis).map(|s| s.gpu_bytes())
    };
    assert!(upload(500).is_ok());
    let err = upload(4000).expect_err("too large");
    let msg = err.to_string();
    assert!(
        msg.contains("the mesh's") && msg.contains("past the 65536 bytes this device allows"),
        "{msg}"
    );

    // A picture whose read-back (256 bytes a row here) is past the largest buffer: drawn, but
    // not read.
    let (device, queue) = rig.device_with(wgpu::Limits {
        max_buffer_size: 1 << 16,
        ..rig.gpu.adapter.limits()
    });
    let renderer = Renderer::new(&device, Offscreen::FORMAT, 1);
    let mesh = sphere(200);
    let topo = Topology::build(&mesh);
    let analysis = analysis::run(&mesh, &topo, Settings::default());
    let dq = meshseg::render::gpu::DeviceQueue {
        device: &device,
        queue: &queue,
    };
    let scene = Scene::new(dq, &renderer, &mesh, &topo, &analysis).expect("fits");
    let cam = camera(&scene, ViewAngle::Front);
    let s = DrawSettings::default();
    let read = |size| {
        let target = Offscreen::new(dq, 64, size, 1).unwrap_or_else(|e| panic!("{e}"));
        let shot = Shot {
            renderer: &renderer,
            scene: &scene,
            camera: &cam,
            settings: &s,
        };
        target.render(dq, &shot).map(|i| i.width)
    };
    assert_eq!(read(256).ok(), Some(64));
    let msg = read(257).expect_err("too large").to_string();
    assert!(
        msg.contains("the picture's read-back would take 65792 bytes"),
        "{msg}"
    );

    // A device with fewer storage buffers a stage than a mesh takes cannot draw one.
    let (device, _queue) = rig.device_with(wgpu::Limits {
        max_storage_buffers_per_shader_stage: 4,
        ..rig.gpu.adapter.limits()
    });
    let msg = Renderer::check_device(&rig.gpu.adapter, &device)
        .expect_err("too few")
        .to_string();
    assert!(
        msg.contains("it allows 4 storage buffers in a shader stage"),
        "{msg}"
    );
    assert!(Renderer::check_device(&rig.gpu.adapter, &rig.gpu.device).is_ok());
}

/// Targets the device has no memory for are an error that says so (wgpu's default handler
/// panicked on it, in `meshseg render --size 16384x16384`). Lavapipe refuses the 4 GiB that the
/// 4 samples of a 16384² picture's colour take; llvmpipe through GL makes targets it cannot
/// hold without an error, and its picture is refused as undrawn. A GPU may make them, so only
/// the software devices are asked for them.
#[test]
fn targets_the_device_cannot_hold_are_an_error() {
    let rig = rig();
    // Any other error wgpu finds in them is told as it is, not as memory (3 samples is no
    // sample count).
    let Err(e) = Offscreen::new(rig.gpu.dq(), 64, 64, 3) else {
        panic!("targets of 3 samples were made");
    };
    assert!(
        e.to_string()
            .starts_with("the picture's targets could not be made: "),
        "{e}"
    );
    let info = &rig.gpu.info;
    let side = rig.gpu.device.limits().max_texture_dimension_2d;
    let samples = rig.renderer.sample_count();
    // Llvmpipe through GL takes targets past 2 GiB without an error and never draws them: the
    // picture came back all zeros, written as a transparent PNG with exit 0.
    if info.backend == wgpu::Backend::Gl && info.device_type == wgpu::DeviceType::Cpu {
        assert_eq!((side, samples), (16384, 4), "llvmpipe's limits");
        let d = rig.upload(&sphere(20));
        let target = Offscreen::new(rig.gpu.dq(), side, 8200, samples).expect("made");
        let cam = camera(&d.scene, ViewAngle::Front);
        let drawn = target.render(rig.gpu.dq(), &rig.shot(&d, &cam, &unlit()));
        let Err(e) = drawn else {
            panic!("a {side}x8200 picture at {samples} samples was drawn");
        };
        assert!(
            e.to_string()
                .starts_with("the device gave back its 16384x8200 picture undrawn"),
            "{e}"
        );
        return;
    }
    if info.backend != wgpu::Backend::Vulkan || info.device_type != wgpu::DeviceType::Cpu {
        eprintln!("skipped on {} ({:?})", info.name, info.backend);
        return;
    }
    assert_eq!((side, samples), (16384, 4), "lavapipe's limits");
    let Err(e) = Offscreen::new(rig.gpu.dq(), side, side, samples) else {
        panic!("a {side}² picture at {samples} samples was given memory");
    };
    assert!(
        e.to_string().starts_with(
            "the picture's targets would take 11811160064 bytes of GPU memory, more than this \
             device could give: "
        ),
        "{e}"
    );
    // The device is still fine for what fits.
    assert!(Offscreen::new(rig.gpu.dq(), 64, 64, samples).is_ok());
}
