//! The analytic test surfaces: counts, topology, exactness, orientation and the closed forms
//! of `exact_at`.

use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;

use glam::DVec3;
use meshseg::mesh::Mesh;
use meshseg::shapes::{
    CYLINDER_RADIUS, ELLIPSOID_AXES, Exact, GenerateOptions, SHOWCASE_BUMPS, Shape, TORUS_R,
    TORUS_TUBE, exact_at, generate,
};

fn opts(faces: usize, jitter: f64, noise: f64, seed: u64) -> GenerateOptions {
    GenerateOptions {
        faces,
        jitter,
        noise,
        seed,
    }
}

fn triangles(mesh: &Mesh) -> impl Iterator<Item = [DVec3; 3]> + '_ {
    mesh.faces().map(|f| {
        assert_eq!(f.len(), 3, "generated faces are triangles");
        [0, 1, 2].map(|k| mesh.positions()[f[k] as usize])
    })
}

/// How far `p` is off the surface, by its implicit equation.
fn residual(shape: Shape, p: DVec3) -> f64 {
    match shape {
        Shape::Sphere => p.length_squared() - 1.0,
        Shape::Ellipsoid => (p / ELLIPSOID_AXES).length_squared() - 1.0,
        Shape::Torus => (p.x.hypot(p.y) - TORUS_R).powi(2) + p.z * p.z - TORUS_TUBE * TORUS_TUBE,
        Shape::Saddle => p.z - 0.5 * (p.x * p.x - p.y * p.y),
        Shape::Cylinder => p.x * p.x + p.y * p.y - CYLINDER_RADIUS * CYLINDER_RADIUS,
        Shape::Plane => p.z,
        Shape::Showcase => p.z - showcase_height(p.x, p.y),
    }
}

/// The showcase height, written out independently of the library's derivative code.
fn showcase_height(x: f64, y: f64) -> f64 {
    SHOWCASE_BUMPS
        .iter()
        .map(|b| {
            let r = (x - b.centre[0]).hypot(y - b.centre[1]);
            if r < b.radius {
                b.height * (PI * r / (2.0 * b.radius)).cos().powi(2)
            } else {
                0.0
            }
        })
        .sum()
}

/// Undirected edges with the number of faces on each; panics if a directed edge repeats
/// (two faces with opposite orientation across an edge, or a non-manifold edge).
fn edges(mesh: &Mesh) -> HashMap<(u32, u32), usize> {
    let mut directed = HashSet::new();
    let mut undirected = HashMap::new();
    for f in mesh.faces() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            assert!(directed.insert((a, b)), "directed edge {a}->{b} twice");
            *undirected.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    undirected
}

fn boundary_vertices(mesh: &Mesh) -> HashSet<u32> {
    edges(mesh)
        .into_iter()
        .filter(|&(_, n)| n == 1)
        .flat_map(|((a, b), _)| [a, b])
        .collect()
}

fn signed_volume(mesh: &Mesh) -> f64 {
    triangles(mesh)
        .map(|[a, b, c]| a.dot(b.cross(c)))
        .sum::<f64>()
        / 6.0
}

fn mean_side(mesh: &Mesh) -> f64 {
    let sides: f64 = triangles(mesh)
        .map(|[a, b, c]| a.distance(b) + b.distance(c) + c.distance(a))
        .sum();
    sides / (3 * mesh.face_count()) as f64
}

fn euler_characteristic(shape: Shape) -> i64 {
    match shape {
        Shape::Sphere | Shape::Ellipsoid => 2,
        Shape::Torus | Shape::Cylinder => 0,
        Shape::Saddle | Shape::Plane | Shape::Showcase => 1,
    }
}

fn is_closed(shape: Shape) -> bool {
    matches!(shape, Shape::Sphere | Shape::Ellipsoid | Shape::Torus)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

fn assert_exact(e: Exact, normal: DVec3, k1: f64, k2: f64) {
    assert!(
        e.normal.distance(normal) < 1e-12,
        "{e:?}: normal, expected {normal}"
    );
    assert!(
        close(e.k1, k1) && close(e.k2, k2),
        "{e:?}: expected k1 {k1}, k2 {k2}"
    );
    assert!(close(e.gaussian, k1 * k2), "{e:?}: expected K {}", k1 * k2);
    assert!(
        close(e.mean, 0.5 * (k1 + k2)),
        "{e:?}: expected H {}",
        0.5 * (k1 + k2)
    );
}

#[test]
fn names_round_trip() {
    for shape in Shape::ALL {
        assert_eq!(shape.name().parse::<Shape>(), Ok(shape));
        assert_eq!(shape.to_string(), shape.name());
    }
    assert_eq!("Torus".parse::<Shape>(), Ok(Shape::Torus));
    let err = "cube".parse::<Shape>().unwrap_err();
    assert!(err.to_string().contains("cube"), "{err}");
    assert_eq!(GenerateOptions::default(), opts(2000, 0.0, 0.0, 1));
}

#[test]
fn face_counts_are_near_the_request() {
    for shape in Shape::ALL {
        for (target, tolerance) in [(100, 0.05), (2000, 0.01), (20_000, 0.01), (123_457, 0.001)] {
            let n = generate(shape, &opts(target, 0.0, 0.0, 1)).face_count();
            let off = n.abs_diff(target) as f64 / target as f64;
            assert!(off <= tolerance, "{shape}: {n} faces for {target}");
        }
        // Degenerate requests give the smallest grid, not an error.
        for target in [0, 1, 3] {
            assert!(generate(shape, &opts(target, 0.0, 0.0, 1)).face_count() >= 2);
        }
    }
}

#[test]
fn euler_characteristic_and_manifold() {
    for shape in Shape::ALL {
        for target in [1, 50, 2000] {
            for jitter in [0.0, 0.3] {
                let mesh = generate(shape, &opts(target, jitter, 0.0, 5));
                let edges = edges(&mesh);
                assert!(
                    edges.values().all(|&n| n <= 2),
                    "{shape}: non-manifold edge"
                );
                let boundary = edges.values().filter(|&&n| n == 1).count();
                assert_eq!(
                    boundary == 0,
                    is_closed(shape),
                    "{shape}: {boundary} boundary edges"
                );
                let (v, e, f) = (mesh.vertex_count(), edges.len(), mesh.face_count());
                let chi = v as i64 - e as i64 + f as i64;
                assert_eq!(
                    chi,
                    euler_characteristic(shape),
                    "{shape} {target}: V {v} E {e} F {f}"
                );
                let mut used = vec![false; v];
                mesh.face_vertices()
                    .iter()
                    .for_each(|&k| used[k as usize] = true);
                assert!(used.iter().all(|&u| u), "{shape}: unused vertex");
            }
        }
    }
}

#[test]
fn jittered_vertices_lie_exactly_on_the_surface() {
    for shape in Shape::ALL {
        let regular = generate(shape, &opts(2000, 0.0, 0.0, 1));
        for jitter in [0.2, 0.45] {
            let mesh = generate(shape, &opts(2000, jitter, 0.0, 9));
            assert_eq!(
                mesh.face_vertices(),
                regular.face_vertices(),
                "{shape}: same grid"
            );
            for &p in mesh.positions() {
                assert!(
                    residual(shape, p).abs() < 1e-12,
                    "{shape}: {p} off the surface"
                );
                let inside = match shape {
                    Shape::Cylinder => p.z.abs() <= 1.0,
                    Shape::Saddle | Shape::Plane | Shape::Showcase => {
                        p.x.abs().max(p.y.abs()) <= 1.0
                    }
                    _ => true,
                };
                assert!(inside, "{shape}: {p} outside the patch");
            }
            let moved = mesh
                .positions()
                .iter()
                .zip(regular.positions())
                .filter(|(a, b)| a.distance(**b) > 1e-6)
                .count();
            assert!(
                moved as f64 > 0.8 * mesh.vertex_count() as f64,
                "{shape}: {moved} moved"
            );
            // Boundary vertices slide along the boundary only.
            for v in boundary_vertices(&mesh) {
                let p = mesh.positions()[v as usize];
                let on_edge = match shape {
                    Shape::Cylinder => p.z.abs() == 1.0,
                    _ => p.x.abs() == 1.0 || p.y.abs() == 1.0,
                };
                assert!(on_edge, "{shape}: boundary vertex {p} left the boundary");
            }
        }
    }
}

#[test]
fn poles_stay_fixed_under_jitter() {
    for shape in [Shape::Sphere, Shape::Ellipsoid] {
        let mesh = generate(shape, &opts(2000, 0.4, 0.0, 3));
        for z in [-ELLIPSOID_AXES.z, ELLIPSOID_AXES.z] {
            let z = if shape == Shape::Sphere {
                z.signum()
            } else {
                z
            };
            let pole = DVec3::new(0.0, 0.0, z);
            let hits = mesh.positions().iter().filter(|p| p.distance(pole) < 1e-15);
            assert_eq!(hits.count(), 1, "{shape}: pole {pole}");
        }
    }
}

#[test]
fn closed_shapes_enclose_their_volume_outward() {
    let expected = [
        (Shape::Sphere, 4.0 / 3.0 * PI),
        (
            Shape::Ellipsoid,
            4.0 / 3.0 * PI * ELLIPSOID_AXES.element_product(),
        ),
        (
            Shape::Torus,
            2.0 * PI * PI * TORUS_R * TORUS_TUBE * TORUS_TUBE,
        ),
    ];
    for (shape, volume) in expected {
        for jitter in [0.0, 0.2] {
            let got = signed_volume(&generate(shape, &opts(20_000, jitter, 0.0, 2)));
            assert!(
                (got / volume - 1.0).abs() < 0.01,
                "{shape}: volume {got}, expected {volume}"
            );
            let inside_out = generate(shape, &opts(2000, jitter, 0.0, 2)).flipped();
            assert!(signed_volume(&inside_out) < 0.0, "{shape}");
        }
    }
}

/// Every face faces the way the surface does, and on the regular 2000-face grids within 5° of
/// the exact normal at its centroid (the faces of a grid that fine turn by 3.4° at most from
/// it, on the torus), 12° on the showcase, whose small bumps turn faster (9.4°).
#[test]
fn face_normals_agree_with_the_exact_normal() {
    for shape in Shape::ALL {
        for target in [60, 2000] {
            for jitter in [0.0, 0.2] {
                let mesh = generate(shape, &opts(target, jitter, 0.0, 4));
                let within = match (target, jitter, shape) {
                    (2000, 0.0, Shape::Showcase) => 12f64.to_radians().cos(),
                    (2000, 0.0, _) => 5f64.to_radians().cos(),
                    _ => 0.0,
                };
                for [a, b, c] in triangles(&mesh) {
                    let normal = (b - a).cross(c - a).normalize();
                    let exact = exact_at(shape, (a + b + c) / 3.0).normal;
                    assert!(
                        normal.dot(exact) > within,
                        "{shape} {target} {jitter}: {a} {b} {c}"
                    );
                }
            }
        }
    }
}

#[test]
fn exact_closed_forms() {
    let (r, tube) = (TORUS_R, TORUS_TUBE);
    // Sphere: umbilic, k1 = k2 = 1 everywhere, also from a point inside.
    let d = DVec3::new(1.0, -2.0, 0.5).normalize();
    assert_exact(exact_at(Shape::Sphere, d), d, 1.0, 1.0);
    assert_exact(exact_at(Shape::Sphere, 0.9 * d), d, 1.0, 1.0);

    // Torus outer equator (1.4, 0, 0): convex, K = 1/(r (R + r)) = 1/0.56.
    let outer = exact_at(Shape::Torus, DVec3::new(r + tube, 0.0, 0.0));
    assert_exact(outer, DVec3::X, 1.0 / tube, 1.0 / (r + tube));
    assert!((outer.gaussian - 1.0 / 0.56).abs() < 1e-12);
    // Inner equator (0.6, 0, 0): saddle, K = −1/(r (R − r)) = −1/0.24, normal toward the axis.
    let inner = exact_at(Shape::Torus, DVec3::new(r - tube, 0.0, 0.0));
    assert_exact(inner, -DVec3::X, 1.0 / tube, -1.0 / (r - tube));
    assert!((inner.gaussian + 1.0 / 0.24).abs() < 1e-12);
    // Top circle: parabolic, K = 0; and a face centre slightly inside the tube projects to it.
    let top = DVec3::new(0.0, r, tube);
    assert_exact(exact_at(Shape::Torus, top), DVec3::Z, 1.0 / tube, 0.0);
    assert_exact(
        exact_at(Shape::Torus, top - 0.01 * DVec3::Z),
        DVec3::Z,
        1.0 / tube,
        0.0,
    );

    // Ellipsoid (a, b, c) = (1, 0.8, 0.6): at the tip (a, 0, 0) the xz section x²/a² + z²/c² = 1
    // has curvature a/c² = 1/0.36 = 2.777…, the xy section a/b² = 1/0.64 = 1.5625, so
    // K = a²/(b²c²) = 4.3403 and H = 2.1701. The radial projection of (0.9, 0, 0) is the tip.
    let [a, b, c] = ELLIPSOID_AXES.to_array();
    for p in [DVec3::new(a, 0.0, 0.0), DVec3::new(0.9, 0.0, 0.0)] {
        let e = exact_at(Shape::Ellipsoid, p);
        assert_exact(e, DVec3::X, 1.0 / 0.36, 1.0 / 0.64);
        assert!((e.gaussian - 4.340_277_777_777_778).abs() < 1e-12);
    }
    // At (0, b, 0): b/c² = 2.222…, b/a² = 0.8; at the pole (0, 0, c): c/b² = 0.9375, c/a² = 0.6.
    let e = exact_at(Shape::Ellipsoid, DVec3::new(0.0, b, 0.0));
    assert_exact(e, DVec3::Y, b / (c * c), b / (a * a));
    let e = exact_at(Shape::Ellipsoid, DVec3::new(0.0, 0.0, -c));
    assert_exact(e, -DVec3::Z, c / (b * b), c / (a * a));

    // Saddle z = (x² − y²)/2 with the +z normal: along y it bends away (+1), along x toward the
    // normal (−1), so K = −1, H = 0 at the origin.
    assert_exact(exact_at(Shape::Saddle, DVec3::ZERO), DVec3::Z, 1.0, -1.0);
    // At (1, 0): W² = 1 + fx² = 2, K = −1/W⁴ = −1/4, H = (x² − y²)/(2 W³) = 1/(4√2).
    let e = exact_at(Shape::Saddle, DVec3::new(1.0, 0.0, 0.5));
    let h = 1.0 / (4.0 * 2f64.sqrt());
    let d = (h * h + 0.25).sqrt();
    assert_exact(e, DVec3::new(-1.0, 0.0, 1.0).normalize(), h + d, h - d);
    assert!((e.gaussian + 0.25).abs() < 1e-12);

    // Cylinder: k1 = 1/radius = 2 across, k2 = 0 along the axis, also from inside.
    let n = DVec3::new(0.6, 0.8, 0.0);
    assert_exact(
        exact_at(Shape::Cylinder, 0.5 * n + DVec3::Z * 0.3),
        n,
        2.0,
        0.0,
    );
    assert_exact(exact_at(Shape::Cylinder, 0.45 * n), n, 2.0, 0.0);

    assert_exact(
        exact_at(Shape::Plane, DVec3::new(0.3, -0.7, 1e-3)),
        DVec3::Z,
        0.0,
        0.0,
    );

    // Showcase: at a feature's centre g = (h/2)(1 + cos kr), k = π/R, is umbilic with
    // g'' = −h k²/2, so k1 = k2 = h k²/2 (convex positive on a bump, negative in a dimple).
    for b in SHOWCASE_BUMPS {
        let [x, y] = b.centre;
        let k = 0.5 * b.height * (PI / b.radius).powi(2);
        assert_exact(
            exact_at(Shape::Showcase, DVec3::new(x, y, b.height)),
            DVec3::Z,
            k,
            k,
        );
    }
    // On the plate everything is exactly zero, also just outside a rim.
    let b = SHOWCASE_BUMPS[0];
    for p in [
        DVec3::new(0.0, -0.95, 0.0),
        DVec3::new(b.centre[0] + b.radius, b.centre[1], 0.0),
    ] {
        assert_eq!(showcase_height(p.x, p.y), 0.0);
        assert_exact(exact_at(Shape::Showcase, p), DVec3::Z, 0.0, 0.0);
    }
}

#[test]
fn exact_normals_at_vertices_match_the_surface_gradient() {
    for shape in Shape::ALL {
        let mesh = generate(shape, &opts(500, 0.3, 0.0, 8));
        for &p in mesh.positions() {
            // The implicit residual grows along the outward normal (the saddle and plane
            // residuals grow toward +z, their chosen normal side).
            // The exact normal is the residual's gradient, normalised, by central differences.
            let n = exact_at(shape, p).normal;
            let h = 1e-6;
            let d = |axis: DVec3| {
                (residual(shape, p + h * axis) - residual(shape, p - h * axis)) / (2.0 * h)
            };
            let gradient = DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z)).normalize();
            assert!(
                n.distance(gradient) < 1e-6 && (n.length() - 1.0).abs() < 1e-12,
                "{shape}: {p} {n} against {gradient}"
            );
        }
    }
}

#[test]
fn generation_is_deterministic_per_seed() {
    for shape in Shape::ALL {
        let a = generate(shape, &opts(1000, 0.3, 0.05, 11));
        assert_eq!(a, generate(shape, &opts(1000, 0.3, 0.05, 11)), "{shape}");
        let b = generate(shape, &opts(1000, 0.3, 0.05, 12));
        assert_eq!(a.face_vertices(), b.face_vertices());
        assert_ne!(a.positions(), b.positions(), "{shape}");
        // Without randomness the seed does not matter.
        let plain = generate(shape, &opts(1000, 0.0, 0.0, 11));
        assert_eq!(plain, generate(shape, &opts(1000, 0.0, 0.0, 12)), "{shape}");
    }
}

#[test]
fn noise_moves_vertices_off_the_surface_by_the_requested_amount() {
    let noise = 0.1;
    // On these two the signed distance to the surface is exact and cheap: z, and |p| − 1.
    for shape in [Shape::Plane, Shape::Sphere] {
        let clean = generate(shape, &opts(20_000, 0.2, 0.0, 6));
        let noisy = generate(shape, &opts(20_000, 0.2, noise, 6));
        assert_eq!(clean.face_vertices(), noisy.face_vertices());
        let sigma = noise * mean_side(&clean);
        let offsets: Vec<f64> = clean
            .positions()
            .iter()
            .zip(noisy.positions())
            .map(|(&c, &p)| {
                let n = exact_at(shape, c).normal;
                // Along the exact normal only.
                assert!((p - c).cross(n).length() < 1e-12, "{shape}: {c} -> {p}");
                match shape {
                    Shape::Plane => p.z,
                    _ => p.length() - 1.0,
                }
            })
            .collect();
        let count = offsets.len() as f64;
        let mean = offsets.iter().sum::<f64>() / count;
        let std = (offsets.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / count).sqrt();
        assert!(
            mean.abs() < 0.1 * sigma,
            "{shape}: mean offset {mean}, sigma {sigma}"
        );
        assert!(
            (std / sigma - 1.0).abs() < 0.05,
            "{shape}: std {std}, sigma {sigma}"
        );
    }
}

#[test]
fn scales_to_a_million_faces() {
    let mesh = generate(Shape::Torus, &opts(1_000_000, 0.2, 0.01, 1));
    assert!(mesh.face_count().abs_diff(1_000_000) <= 1000);
    assert_eq!(2 * mesh.vertex_count(), mesh.face_count());
}

#[test]
fn quads_pair_the_grid_cells() {
    for shape in [Shape::Torus, Shape::Sphere, Shape::Plane] {
        let tri = generate(shape, &opts(2000, 0.0, 0.0, 1));
        let quad = meshseg::shapes::pair_into_quads(tri.clone());
        let arity: Vec<usize> = quad.faces().map(<[u32]>::len).collect();
        let (n3, n4) = (
            arity.iter().filter(|&&n| n == 3).count(),
            arity.iter().filter(|&&n| n == 4).count(),
        );
        assert_eq!(n3 + 2 * n4, tri.face_count(), "{shape}");
        assert!(arity.iter().all(|&n| n == 3 || n == 4), "{shape}");
        // Only the sphere's pole fans stay triangles: its faces with a vertex on the z axis,
        // each kept whole. Every other shape pairs into quads alone.
        let at_pole = |f: &[u32]| {
            f.iter().any(|&v| {
                let p = tri.positions()[v as usize];
                p.x.abs() < 1e-12 && p.y.abs() < 1e-12
            })
        };
        let pole_fans: Vec<Vec<u32>> = tri
            .faces()
            .filter(|f| shape == Shape::Sphere && at_pole(f))
            .map(<[u32]>::to_vec)
            .collect();
        let kept: Vec<Vec<u32>> = quad
            .faces()
            .filter(|f| f.len() == 3)
            .map(<[u32]>::to_vec)
            .collect();
        assert_eq!(kept, pole_fans, "{shape}");
        assert_eq!(pole_fans.is_empty(), shape != Shape::Sphere, "{shape}");
        assert!(n4 * 2 > tri.face_count() * 9 / 10, "{shape}");
        assert_eq!(quad.positions(), tri.positions());
    }
}
