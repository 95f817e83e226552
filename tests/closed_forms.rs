//! Every closed form of method.md, on cases with answers worked out by hand.

use glam::DVec3;
use meshseg::analysis::edge_curvature::{cross_curvature, normal_variation};
use meshseg::analysis::normals::{Fallback, mvc_weighted_sum};
use meshseg::analysis::sectional::{classic, parabola};
use meshseg::analysis::segmentation::Class;
use meshseg::analysis::{self, CurvatureMethod, NormalMethod, Settings};
use meshseg::mesh::{EdgeId, FaceId, Mesh, Topology, VertexId};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn analyse(mesh: &Mesh, settings: Settings) -> (Topology, analysis::Analysis) {
    let topo = Topology::build(mesh);
    let a = analysis::run(mesh, &topo, settings);
    (topo, a)
}

fn edge_between(topo: &Topology, a: u32, b: u32) -> EdgeId {
    (0..topo.edge_count() as u32)
        .map(EdgeId)
        .find(|&e| topo.edge_vertices(e) == [VertexId(a.min(b)), VertexId(a.max(b))])
        .expect("the test mesh has this edge")
}

// §2's angle weights: at the reflex corner (1, 1) of an L-shaped hexagon in z = 0 the face's
// angle is 270°, not the 90° between its edges; with a face of normal +x and a corner of 90°
// beside it, the angle-weighted normal is (90°·x + 270°·z) normalised, 18.4° from z (with 90°
// for the L, it was 45°).
#[test]
fn angle_weights_of_a_reflex_corner() {
    let p = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, 2.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
        DVec3::new(1.0, 1.0, -1.0),
    ];
    let faces: [&[u32]; 2] = [&[0, 1, 2, 3, 4, 5], &[3, 6, 4]];
    let mesh = Mesh::from_polygons(p, &faces).expect("an L and a triangle");
    let settings = Settings {
        normals: NormalMethod::Angle,
        ..Settings::default()
    };
    let (_, a) = analyse(&mesh, settings);
    let n = a.normals.get(VertexId(3)).expect("a normal");
    let expected = DVec3::new(1.0, 0.0, 3.0).normalize();
    assert!((n - expected).length() < 1e-12, "{n} against {expected}");
    // At the convex corner (1, 2), which the triangle shares at 45°, the L's weight is the
    // plain 90°: (90°·z + 45°·x) normalised.
    let n = a.normals.get(VertexId(4)).expect("a normal");
    let expected = DVec3::new(1.0, 0.0, 2.0).normalize();
    assert!((n - expected).length() < 1e-12, "{n} against {expected}");
}

// §3: on the unit sphere with the radial normal, a neighbour at angle θ gives 2/(1+cos θ)
// (parabola) and exactly 1 (classic).
#[test]
fn sectional_curvature_on_the_unit_sphere() {
    let p = DVec3::Z;
    for theta in [0.01f64, 0.1, 0.5, 1.0, 2.0] {
        let q = DVec3::new(theta.sin(), 0.0, theta.cos());
        let k = parabola(p, q - p).expect("defined");
        assert!(close(k, 2.0 / (1.0 + theta.cos()), 1e-12), "θ={theta}: {k}");
        let kc = classic(p, q - p).expect("defined");
        assert!(close(kc, 1.0, 1e-12), "θ={theta}: {kc}");
    }
}

// §3: the parabola through p_i⁻, p, p_i has curvature |4(p⁻−2p+p_i)×(p_i−p⁻)|/|p_i−p⁻|³ at
// t = 1/2, which eq. 2 simplifies to 2|d_n|/|d_t|². Checked on configurations by hand.
#[test]
fn parabola_estimate_is_the_bezier_curvature() {
    let n = DVec3::new(1.0, 2.0, 2.0) / 3.0;
    for d in [
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.3, -0.7, 0.2),
        DVec3::new(-2.0, 1.0, 0.5),
    ] {
        let dn = n.dot(d);
        let mirrored = -(d - dn * n) + dn * n; // p_i⁻ − p
        let bezier =
            (4.0 * (mirrored + d)).cross(d - mirrored).length() / (d - mirrored).length().powi(3);
        let k = parabola(n, d).expect("defined");
        assert!(close(k.abs(), bezier, 1e-12), "{k} vs {bezier}");
        // Convex positive: a neighbour below the tangent plane (d_n < 0) gives κ > 0.
        assert_eq!(k > 0.0, dn < 0.0);
    }
    // A neighbour on the normal line is skipped.
    assert_eq!(parabola(DVec3::Z, DVec3::new(0.0, 0.0, -1.0)), None);
    assert_eq!(classic(DVec3::Z, DVec3::new(0.0, 0.0, 2.0)), None);
}

fn ridge(h: f64) -> Mesh {
    // A=(−1,0,0) B=(1,0,0) C=(0,−1,−h) D=(0,1,−h); faces ABD and BAC, normals toward +z.
    Mesh::from_polygons(
        vec![
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, -h),
            DVec3::new(0.0, 1.0, -h),
        ],
        &[[0u32, 1, 3], [1, 0, 2]],
    )
    .expect("valid")
}

// §4: the closed form κ_AB = 2h, mirrored −2h, through the pure function.
#[test]
fn cross_curvature_closed_form() {
    for h in [0.1, 0.5, 2.0] {
        let (a, b) = (DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0));
        let (c, d) = (DVec3::new(0.0, -1.0, -h), DVec3::new(0.0, 1.0, -h));
        let up = DVec3::Z;
        let x = cross_curvature([a, b, c, d], [up, up, up, up]);
        assert!(close(x.kappa.expect("defined"), 2.0 * h, 1e-12), "{x:?}");
        assert!(close(x.kappa_m.expect("defined"), 2.0 * h, 1e-12));
        assert!(close(x.cos.expect("defined"), 1.0, 1e-12));
        let (c, d) = (DVec3::new(0.0, -1.0, h), DVec3::new(0.0, 1.0, h));
        let x = cross_curvature([a, b, c, d], [up, up, up, up]);
        assert!(close(x.kappa.expect("defined"), -2.0 * h, 1e-12), "{x:?}");
        // κ(M) is the paper's |4(C−2M+D)×(D−C)|/|D−C|³.
        let m = 0.5 * (a + b);
        let paper = (4.0 * (c - 2.0 * m + d)).cross(d - c).length() / (d - c).length().powi(3);
        assert!(close(x.kappa_m.expect("defined"), paper, 1e-12));
    }
}

// §4: where nf1 + nf2 + nA + nB cancels, nM and so κ_AB's sign are undefined, but κ(M), the
// parabola's through C, M, D alone, is still 2h.
#[test]
fn cancelling_normals_leave_the_parabola_defined() {
    let (a, b) = (DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0));
    let (c, d) = (DVec3::new(0.0, -1.0, -0.5), DVec3::new(0.0, 1.0, -0.5));
    let (up, down) = (DVec3::Z, -DVec3::Z);
    let x = cross_curvature([a, b, c, d], [up, down, up, down]);
    assert_eq!((x.kappa, x.cos), (None, None), "{x:?}");
    assert!(close(x.kappa_m.expect("defined"), 1.0, 1e-12), "{x:?}");
}

// §4 through the whole pipeline: the two-triangle ridge gives 2h on its shared edge, the four
// boundary edges are undefined, and both faces are convex; mirrored, concave.
#[test]
fn cross_curvature_of_a_two_triangle_ridge() {
    for (h, class) in [(0.25, Class::Convex), (-0.25, Class::Concave)] {
        let mesh = ridge(h);
        let (topo, a) = analyse(&mesh, Settings::default());
        let ab = edge_between(&topo, 0, 1);
        let k = a.edges.paper.get(ab.idx()).expect("interior edge");
        assert!(close(k, 2.0 * h, 1e-9), "κ_AB = {k}, expected {}", 2.0 * h);
        assert_eq!(a.edges.paper.undefined_count(), 4);
        let seg = a.segment(&topo, 0.0);
        assert_eq!(seg.classes, vec![class; 2]);
        // §5: each face has one defined edge, so its curvature is that edge's.
        assert!(close(
            a.face_curvature.get(0).expect("defined"),
            2.0 * h,
            1e-9
        ));
        // §6: a threshold at or above |κ| makes the faces flat (an edge counts only where
        // κ > τ or κ < −τ, strictly).
        let seg = a.segment(&topo, k.abs());
        assert_eq!(seg.classes, vec![Class::Flat; 2]);
        assert_eq!(a.segment(&topo, 0.49).classes, vec![class; 2]);
    }
}

// §4 far from the origin: a nearly flat ridge (h = 1e−8) a million away still gives 2h, its
// cosine 1 not taken for rounding, whose noise over |ME| is some ε·1e6/1e−8 = 0.02.
#[test]
fn a_nearly_flat_ridge_far_away_keeps_its_curvature() {
    for h in [1e-8, -1e-8] {
        let away = DVec3::new(1e6, 0.0, 0.0);
        let near = ridge(h);
        let far = Mesh::from_polygons(
            near.positions().iter().map(|&p| p + away).collect(),
            &[[0u32, 1, 3], [1, 0, 2]],
        )
        .expect("valid");
        let (topo, a) = analyse(&far, Settings::default());
        let ab = edge_between(&topo, 0, 1);
        let k = a.edges.paper.get(ab.idx()).expect("interior edge");
        // Relative to 2h: `close` allows 1e-6 absolute, fifty times the value.
        assert!(
            (k - 2.0 * h).abs() <= 0.05 * (2.0 * h).abs(),
            "κ_AB = {k}, expected {}",
            2.0 * h
        );
        let class = if h > 0.0 {
            Class::Convex
        } else {
            Class::Concave
        };
        assert_eq!(a.segment(&topo, 0.0).classes, vec![class; 2]);
    }
}

// §4: coplanar faces give exactly 0, also on a tilted plane where rounding would give a sign:
// the symmetric ridge's M and E coincide exactly even tilted, an askew pair's do not.
#[test]
fn coplanar_faces_have_zero_cross_curvature() {
    let tilt = glam::DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.7);
    let tilted = |mesh: &Mesh| {
        Mesh::from_polygons(
            mesh.positions()
                .iter()
                .map(|&p| tilt * p + DVec3::splat(3.1))
                .collect(),
            &[[0u32, 1, 3], [1, 0, 2]],
        )
        .expect("valid")
    };
    let mesh = ridge(0.0);
    let askew = Mesh::from_polygons(
        vec![
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.2, -1.0, 0.0),
            DVec3::new(0.7, 1.3, 0.0),
        ],
        &[[0u32, 1, 3], [1, 0, 2]],
    )
    .expect("valid");
    for m in [tilted(&mesh), mesh, tilted(&askew), askew] {
        let (topo, a) = analyse(&m, Settings::default());
        let ab = edge_between(&topo, 0, 1);
        assert_eq!(a.edges.paper.get(ab.idx()), Some(0.0));
        assert_eq!(a.edges.normal.get(ab.idx()), Some(0.0));
        assert_eq!(a.segment(&topo, 0.0).classes, vec![Class::Flat; 2]);
    }
}

// §4: the normal-variation variant (nD − nC)·(D − C)/|D − C|² with normals tilted by ±s.
#[test]
fn normal_variation_closed_form() {
    let (c, d) = (DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0));
    for s in [0.1f64, 0.5, 1.0] {
        let nc = DVec3::new(-s, 0.0, 1.0).normalize();
        let nd = DVec3::new(s, 0.0, 1.0).normalize();
        let k = normal_variation(c, d, nc, nd).expect("defined");
        assert!(close(k, s / (1.0 + s * s).sqrt(), 1e-12), "{k}");
        let k = normal_variation(c, d, nd, nc).expect("defined");
        assert!(close(k, -s / (1.0 + s * s).sqrt(), 1e-12));
    }
}

// §2: a closed fan whose centres are a quarter turn apart: α_i = π/2, tan(α/2) = 1, so
// ω_i = 2/r_i and nV ∝ Σ nf_i / r_i (the radii's part; the angles' is tested below).
#[test]
fn mvc_weights_on_a_closed_quarter_fan() {
    let r = [1.0, 2.0, 0.5, 4.0];
    let normals = [
        DVec3::new(0.2, 0.0, 1.0).normalize(),
        DVec3::new(0.0, 0.3, 1.0).normalize(),
        DVec3::new(-0.1, 0.0, 1.0).normalize(),
        DVec3::new(0.0, -0.4, 1.0).normalize(),
    ];
    let centres: Vec<DVec3> = (0..4)
        .map(|i| {
            let a = i as f64 * std::f64::consts::FRAC_PI_2;
            r[i] * DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let star: Vec<(DVec3, DVec3)> = centres.into_iter().zip(normals).collect();
    let n = mvc_weighted_sum(star.iter().copied(), true).expect("regular");
    let expected: DVec3 = (0..4).map(|i| normals[i] / r[i]).sum::<DVec3>().normalize();
    assert!(n.distance(expected) < 1e-12, "{n} vs {expected}");
}

// §2 with unequal angles, where the weights' dependence on them shows (with all angles equal,
// any function of the angle gives the same normal). Centres at azimuths 0, π/3, 2π/3, 4π/3 on
// the plane: β = (π/3, π/3, 2π/3, 2π/3), Σβ = 2π so α = β, tan(α/2) = 1/√3 or √3, and
// ω = (4, 2, 4, 6)/(√3 r_i). The same azimuths on a cone (a quarter turn there is 1 radian;
// Σβ = 3.89) are rescaled. The cone's normal was computed apart from the code, in NumPy from
// §2's formulas: without the rescaling it would be (0.77046, 0.37425, 0.51607), with the
// paper's misprinted α = 2π/Σβ (0.77215, 0.40045, 0.49338).
#[test]
fn mvc_weights_follow_unequal_angles() {
    let normals = [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        DVec3::new(1.0, 1.0, 1.0).normalize(),
    ];
    let r = [1.0, 3.0, 2.0, 1.5];
    let pi = std::f64::consts::PI;
    let azimuths = [0.0, pi / 3.0, 2.0 * pi / 3.0, 4.0 * pi / 3.0];
    let fan = |rho: f64, z: f64| -> Vec<(DVec3, DVec3)> {
        (0..4)
            .map(|i| {
                let a: f64 = azimuths[i];
                (
                    r[i] * DVec3::new(rho * a.cos(), rho * a.sin(), z),
                    normals[i],
                )
            })
            .collect()
    };
    let flat = mvc_weighted_sum(fan(1.0, 0.0).into_iter(), true).expect("regular");
    let expected = (0..4)
        .map(|i| [4.0, 2.0, 4.0, 6.0][i] / r[i] * normals[i])
        .sum::<DVec3>()
        .normalize();
    assert!(flat.distance(expected) < 1e-12, "{flat} vs {expected}");
    assert!(flat.distance(DVec3::new(0.76945942, 0.36294465, 0.52555056)) < 1e-8);

    let rho = 0.5f64.sin() / std::f64::consts::FRAC_PI_4.sin();
    let cone = mvc_weighted_sum(fan(rho, -(1.0 - rho * rho).sqrt()).into_iter(), true);
    let expected = DVec3::new(0.7698418349778211, 0.3670477614641294, 0.5221297634900284);
    let cone = cone.expect("regular");
    assert!(cone.distance(expected) < 1e-12, "{cone} vs {expected}");
}

// §2 boundary rule: an open fan of two faces has one angle β, no rescaling, and
// ω_1 = tan(β/2)/r_1, ω_2 = tan(β/2)/r_2.
#[test]
fn mvc_open_fan_end_terms() {
    let (n1, n2) = (DVec3::new(0.0, 0.6, 0.8), DVec3::new(0.0, -0.6, 0.8));
    let c1 = DVec3::new(1.0, 0.0, 0.0);
    let c2 = 3.0 * DVec3::new(0.6f64.cos(), 0.6f64.sin(), 0.0);
    let n = mvc_weighted_sum([(c1, n1), (c2, n2)].into_iter(), false).expect("regular");
    let t = (0.3f64).tan();
    let expected = (t / 1.0 * n1 + t / 3.0 * n2).normalize();
    assert!(n.distance(expected) < 1e-12);
    // A single face: its own normal.
    let one = mvc_weighted_sum([(c1, n1)].into_iter(), false).expect("one face");
    assert_eq!(one, n1);
}

// §2 fall-backs, each for its own reason.
#[test]
fn mvc_fallback_reasons() {
    let up = DVec3::Z;
    let wide = [(DVec3::X, up), (-DVec3::X, up)];
    assert_eq!(
        mvc_weighted_sum(wide.into_iter(), false),
        Err(Fallback::WideAngle)
    );
    let zero_r = [(DVec3::ZERO, up), (DVec3::Y, up)];
    assert_eq!(
        mvc_weighted_sum(zero_r.into_iter(), false),
        Err(Fallback::ZeroRadius)
    );
    // A centre at the vertex (a face (V, p, -p)) within the star is named for it, whatever
    // angle the zero vector's signs would give it: with -0.0 components, π, which was taken
    // for a wide angle.
    let zero_within = [
        (DVec3::X, up),
        (DVec3::new(-0.0, -0.0, -0.0), DVec3::ZERO),
        (DVec3::Y, up),
    ];
    assert_eq!(
        mvc_weighted_sum(zero_within.into_iter(), false),
        Err(Fallback::ZeroRadius)
    );
    let cancel = [(DVec3::X, up), (DVec3::Y, -up)];
    assert_eq!(
        mvc_weighted_sum(cancel.into_iter(), false),
        Err(Fallback::ZeroResult)
    );
}

fn tetrahedron(offset: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let p = vec![
        offset + DVec3::new(1.0, 1.0, 1.0),
        offset + DVec3::new(1.0, -1.0, -1.0),
        offset + DVec3::new(-1.0, 1.0, -1.0),
        offset + DVec3::new(-1.0, -1.0, 1.0),
    ];
    (p, vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
}

// §2: a vertex shared by two tetrahedra (two fans) falls back to the angle-weighted normal and
// is counted; a regular tetrahedron's vertex normal points away from its centre.
#[test]
fn mvc_falls_back_on_a_non_manifold_vertex() {
    let (p, f) = tetrahedron(DVec3::ZERO);
    let mesh = Mesh::from_polygons(p.clone(), &f).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    assert_eq!(a.normals.fallback_total(), 0);
    let n0 = a.normals.get(VertexId(0)).expect("normal");
    assert!(n0.distance(DVec3::ONE.normalize()) < 1e-12);
    // Every edge of a regular tetrahedron is convex, so every face is.
    let topo = Topology::build(&mesh);
    assert_eq!(a.segment(&topo, 0.0).classes, vec![Class::Convex; 4]);

    // Second tetrahedron touching the first at vertex 0 only.
    let (q, _) = tetrahedron(DVec3::new(2.0, 2.0, 2.0));
    let mut pos = p;
    pos.extend_from_slice(&q[1..]);
    let mut faces = f.clone();
    let map = |v: u32| if v == 0 { 0 } else { v + 3 };
    // Point reflection keeps it outward after mirroring through vertex 0.
    for t in &f {
        faces.push([map(t[0]), map(t[2]), map(t[1])]);
    }
    let refl: Vec<DVec3> = pos
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            if i >= 4 {
                2.0 * pos[0] - (x - DVec3::splat(2.0))
            } else {
                x
            }
        })
        .collect();
    let mesh = Mesh::from_polygons(refl, &faces).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    assert_eq!(a.normals.fallback(VertexId(0)), Some(Fallback::NonManifold));
    assert_eq!(a.normals.fallback_total(), 1);
}

// §7: on a regular icosahedron every corner is π/3 and every triangle acute, so the Voronoi area
// of a vertex is a third of its five triangles and K = (π/3)/(5√3a²/12).
#[test]
fn hk_gaussian_curvature_of_an_icosahedron() {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let p: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a))
    .collect();
    let f: [[u32; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mesh = Mesh::from_polygons(p, &f).expect("valid");
    let (topo, a) = analyse(&mesh, Settings::default());
    let edge = 2.0; // the edge length of this icosahedron
    let k = std::f64::consts::FRAC_PI_3 / (5.0 * 3f64.sqrt() * edge * edge / 12.0);
    for v in 0..12 {
        let kv = a.hk.vertex_gaussian.get(v).expect("closed");
        assert!(close(kv, k, 1e-12), "vertex {v}: {kv} vs {k}");
        // The cotangent Laplacian of a regular icosahedron's vertex is radial, and its H is
        // exactly the inverse of the circumradius √(1 + t²).
        let hv = a.hk.vertex_mean.get(v).expect("closed");
        let h = 1.0 / (1.0 + t * t).sqrt();
        assert!(close(hv, h, 1e-12), "vertex {v}: H {hv} vs {h}");
    }
    assert_eq!(a.hk.classify(0.0, 0.0), vec![Class::Convex; 20]);
    assert_eq!(a.segment(&topo, 0.0).counts, [20, 0, 0, 0, 0]);
}

// §7 on polygons: a 2×2×2 cube whose top is two quads, so its front and back are pentagons
// with a straight corner at the top edge's midpoint (1, 0, 2). That corner's triangle has no
// area: it adds π to the angle sum and nothing else, so K = 2π − (π/2 + π/2 + π) = 0. The two
// quads' corner triangles are right-angled at the vertex, with legs 1 and 2: a Voronoi area of
// (4·½ + 1·2)/8 = ½ each, and Laplacian terms 2(±1, 0, 0) + ½(0, −2, 0), which sum to (0, −2,
// 0); so H = −2n_y / 4 with the vertex normal n. (Both were undefined.) That normal is §2's
// MVC over the corner's three faces, computed apart (NumPy) with §1's centres, the vertex
// averages: (0, ∓0.7255730814583781, 0.688145118025983), so H = 0.362786540729189 (the
// pentagons' area centroids would give (0, ∓0.6448, 0.7644)).
#[test]
fn hk_at_a_straight_polygon_corner() {
    let p: Vec<DVec3> = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 2.0],
        [2.0, 0.0, 2.0],
        [2.0, 2.0, 2.0],
        [0.0, 2.0, 2.0],
        [1.0, 0.0, 2.0],
        [1.0, 2.0, 2.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a))
    .collect();
    let faces: Vec<Vec<u32>> = vec![
        vec![0, 3, 2, 1],
        vec![4, 8, 9, 7],
        vec![8, 5, 6, 9],
        vec![0, 1, 5, 8, 4],
        vec![2, 3, 7, 9, 6],
        vec![1, 2, 6, 5],
        vec![3, 0, 4, 7],
    ];
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    for (v, side) in [(8, -1.0), (9, 1.0)] {
        let n = a.normals.get(VertexId(v)).expect("a normal");
        let want = DVec3::new(0.0, side * 0.7255730814583781, 0.688145118025983);
        assert!((n - want).length() < 1e-12, "{n} vs {want}");
        let k = a.hk.vertex_gaussian.get(v as usize).expect("defined");
        assert_eq!(k, 0.0);
        let h = a.hk.vertex_mean.get(v as usize).expect("defined");
        assert!(close(h, 0.362786540729189, 1e-12), "{h}");
    }
    // The box's corners keep their π/2 of defect (Gauss–Bonnet's 4π in all). A bottom one's
    // three corner triangles are right-angled with legs 2 and 2, a Voronoi area of 1 each: K =
    // (π/2)/3. A top one's are two with legs 1 and 2 (½ each) and one with legs 2 and 2: K =
    // (π/2)/2.
    use std::f64::consts::FRAC_PI_2;
    for (corners, want) in [(0..4, FRAC_PI_2 / 3.0), (4..8, FRAC_PI_2 / 2.0)] {
        for v in corners {
            let k = a.hk.vertex_gaussian.get(v).expect("defined");
            assert!(close(k, want, 1e-12), "vertex {v}: K {k} against {want}");
        }
    }
    assert_eq!(a.hk.vertex_gaussian.undefined_count(), 0);
    assert_eq!(a.hk.classify(0.0, 0.0), vec![Class::Convex; 7]);
}

// §7's mixed area in each of its three cases, at the apex (0, 0, 0.1) of a fan over the ring
// (1, 0, 0), (−0.8, 0.6, 0), (−1, 0, 0), (0.3, −0.2, 0): two triangles are obtuse at the apex
// (141° and 140°: a half of their area), one at (0.3, −0.2, 0) (129°: a quarter), one acute
// (its Voronoi part). Computed by hand (each corner's angle by acos, cotangents by tan): the
// angle defect is 0.1208450853472023, the mixed area 0.327472554007332, so K =
// 0.3690235528700112; the cotangent Laplacian Σ (cot α + cot β)(p − q) is Δp = (0.0037826,
// −0.1711878, 1.6101105), so H = Δp·n / 4A with the vertex normal n, an input of HK: §2's MVC
// normal, computed apart (NumPy), (0.0057653074639887, −0.2827624976701025,
// 0.9591726284362012), which makes H = 1.215980688004129.
#[test]
fn hk_mixed_area_in_each_case() {
    let p = [
        [0.0, 0.0, 0.1],
        [1.0, 0.0, 0.0],
        [-0.8, 0.6, 0.0],
        [-1.0, 0.0, 0.0],
        [0.3, -0.2, 0.0],
    ]
    .map(DVec3::from_array)
    .to_vec();
    let mesh = Mesh::from_polygons(p, &[[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]).expect("fan");
    let (_, a) = analyse(&mesh, Settings::default());
    let (area, k) = (0.327472554007332, 0.3690235528700112);
    let kv = a.hk.vertex_gaussian.get(0).expect("an interior vertex");
    assert!(close(kv, k, 1e-12), "K {kv} vs {k}");
    let lap = DVec3::new(
        0.003782639135015753,
        -0.17118776167735783,
        1.610110498539794,
    );
    let n = a.normals.get(VertexId(0)).expect("a normal");
    let mvc = DVec3::new(0.0057653074639887, -0.2827624976701025, 0.9591726284362012);
    assert!((n - mvc).length() < 1e-12, "{n} vs {mvc}");
    let h = lap.dot(n) / (4.0 * area);
    assert!(close(h, 1.215980688004129, 1e-12), "{h}");
    let hv = a.hk.vertex_mean.get(0).expect("an interior vertex");
    assert!(close(hv, h, 1e-12), "H {hv} vs {h}");
    // The ring is boundary: undefined there.
    assert!((1..5).all(|v| a.hk.vertex_gaussian.get(v).is_none()));
}

// §7's angle defect at a reflex polygon corner: the square [0, 2]² in z = 0 as an L-shaped
// hexagon and the quad (1, 1)–(2, 2) in its notch. At (1, 1) the hexagon's angle is 270° and
// the quad's 90°, so the plane has no defect there; the corner's triangle alone (90°) would give
// K = π/area.
#[test]
fn hk_angle_defect_at_a_reflex_corner() {
    let p: Vec<DVec3> = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
        [2.0, 2.0],
    ]
    .iter()
    .map(|&[x, y]| DVec3::new(x, y, 0.0))
    .collect();
    let f: [&[u32]; 2] = [&[0, 1, 2, 3, 4, 5], &[3, 2, 6, 4]];
    let mesh = Mesh::from_polygons(p, &f).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    assert_eq!(a.hk.vertex_gaussian.get(3), Some(0.0));
    assert_eq!(a.hk.vertex_mean.get(3), Some(0.0));
    // The other vertices lie on the boundary.
    assert_eq!(a.hk.vertex_gaussian.defined().count(), 1);
}

// §6: the class table.
#[test]
fn class_rules() {
    assert_eq!(Class::from_signs(3, 0), Class::Convex);
    assert_eq!(Class::from_signs(0, 3), Class::Concave);
    assert_eq!(Class::from_signs(2, 1), Class::SaddleConvex);
    assert_eq!(Class::from_signs(1, 2), Class::SaddleConcave);
    assert_eq!(Class::from_signs(2, 2), Class::SaddleConvex);
    assert_eq!(Class::from_signs(0, 0), Class::Flat);
    // The rules the viewer shows hold of exactly the counts their class is given for.
    let holds = |rule: &str, p: u32, n: u32| {
        rule.split(", ").all(|c| match c {
            "p > 0" => p > 0,
            "n > 0" => n > 0,
            "p = 0" => p == 0,
            "n = 0" => n == 0,
            "p ≥ n" => p >= n,
            "p < n" => p < n,
            _ => panic!("a rule reads '{c}'"),
        })
    };
    for (p, n) in (0..4).flat_map(|p| (0..4).map(move |n| (p, n))) {
        for c in Class::ALL {
            assert_eq!(
                holds(c.rule(), p, n),
                Class::from_signs(p, n) == c,
                "{c} at {p}, {n}"
            );
        }
    }
}

// §6 patches and §1 on a quad strip: two flat quads and a folded one.
#[test]
fn patches_and_quads() {
    // Three unit quads along x; the last is folded down by 90°.
    let p = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(2.0, 0.0, -1.0),
        DVec3::new(2.0, 1.0, -1.0),
    ];
    let f = [[0u32, 2, 3, 1], [2, 4, 5, 3], [4, 6, 7, 5]];
    let mesh = Mesh::from_polygons(p, &f).expect("valid");
    let (topo, a) = analyse(&mesh, Settings::default());
    assert_eq!(topo.edge_count(), 10);
    assert_eq!(a.faces.normal(FaceId(0)), Some(DVec3::Z));
    assert_eq!(a.faces.normal(FaceId(2)), Some(DVec3::X));
    assert!(close(a.faces.area(FaceId(1)), 1.0, 1e-15));
    // Edge (2,3) joins two coplanar quads: flat. Edge (4,5) is the 90° fold: C = (1, ½, 0) and
    // D = (2, ½, −1) (its quads' far corners averaged), M = (2, ½, 0), so C − 2M + D =
    // (−1, 0, −1), D − C = (1, 0, −1) and κ(M) = 4·2/(√2)³ = 2√2. The MVC normals at 4 and 5
    // weigh their two faces alike (both centres √½ away), (x + z)/√2, so nM is nE and the fold
    // is 2√2, convex.
    assert_eq!(
        a.edges.paper.get(edge_between(&topo, 2, 3).idx()),
        Some(0.0)
    );
    let fold = a.edges.paper.get(edge_between(&topo, 4, 5).idx());
    let root2 = std::f64::consts::SQRT_2;
    assert!(
        fold.is_some_and(|k| close(k, 2.0 * root2, 1e-14)),
        "{fold:?}"
    );
    // §5: a face's curvature is the mean of its defined edges' (its boundary edges are not):
    // the middle quad's two are 0 and the fold's, the last quad's only one is the fold's.
    let face = |f: usize| a.face_curvature.get(f);
    assert_eq!(face(0), Some(0.0));
    assert_eq!(face(1), fold.map(|k| k / 2.0));
    assert_eq!(face(2), fold);
    let seg = a.segment(&topo, 0.0);
    assert_eq!(seg.classes, vec![Class::Flat, Class::Convex, Class::Convex]);
    assert_eq!(seg.patch_count, 2);
    assert_eq!(seg.patch_of_face[1], seg.patch_of_face[2]);
    // The variant sees the fold through the normals at 4 and 5, bent toward +x, so edge (2,3)
    // turns convex: nC = z (the first quad's), nD = (x + z)/√2 (two right angles at 4 and at 5)
    // and D − C = (2, 0, 0), so (nD − nC)·(D − C)/|D − C|² = √2/4.
    let (_, b) = analyse(
        &mesh,
        Settings {
            normals: NormalMethod::Angle,
            curvature: CurvatureMethod::Normal,
        },
    );
    let bent = b.edges.normal.get(edge_between(&topo, 2, 3).idx());
    assert!(
        bent.is_some_and(|k| close(k, root2 / 4.0, 1e-14)),
        "{bent:?}"
    );
    assert_eq!(b.segment(&topo, 0.0).classes, vec![Class::Convex; 3]);
}

/// An irregular octahedron, every face outward.
fn irregular_octahedron() -> Mesh {
    let p = vec![
        DVec3::new(1.1, 0.1, 0.0),
        DVec3::new(-0.9, 0.2, 0.1),
        DVec3::new(0.1, 1.2, -0.1),
        DVec3::new(0.0, -1.0, 0.2),
        DVec3::new(0.2, 0.1, 1.3),
        DVec3::new(-0.1, 0.0, -0.8),
    ];
    let f = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    Mesh::from_polygons(p, &f).expect("valid")
}

// §2 to §5 and §7 where nothing is symmetric: the cosines nM·nE are not ±1 or 0, the vertex
// normals in nM are not parallel to the faces' (without nA + nB, nM·nE at edge 0–4 would be
// 0.98355, not 0.98585), and MVC's four angles per vertex are rescaled unequally. The values
// come from a NumPy implementation of method.md written apart from the library.
#[test]
fn every_quantity_of_an_irregular_octahedron() {
    let mesh = irregular_octahedron();
    let (topo, a) = analyse(&mesh, Settings::default());
    let near = |got: DVec3, want: [f64; 3]| got.distance(DVec3::from_array(want)) < 1e-12;
    assert_eq!(a.normals.fallback_total(), 0);
    let n = |v| a.normals.get(VertexId(v)).expect("a normal");
    assert!(near(
        n(0),
        [
            0.9740034609476625,
            -0.025468407139146457,
            -0.2250969086855034
        ]
    ));
    assert!(near(
        n(4),
        [0.0805412948888061, 0.014426679030511556, 0.9966468636130777]
    ));
    // κ_AB, κ(M), nM·nE and κ'_AB.
    for ((u, v), want) in [
        (
            (0, 4),
            [
                1.3519514606312264,
                1.3713501652965037,
                0.9858543024559427,
                0.883427967480023,
            ],
        ),
        (
            (2, 5),
            [
                1.3177042363430895,
                1.3394691296084462,
                0.9837511049831219,
                0.9828976501545981,
            ],
        ),
        (
            (1, 2),
            [
                1.3500646618588952,
                1.3842766141841543,
                0.9752853208855063,
                0.9384480762967178,
            ],
        ),
    ] {
        let e = edge_between(&topo, u, v);
        let (kappa_m, cos) = a.edge_factors(&mesh, &topo, e);
        let got = [
            a.edges.paper.get(e.0 as usize),
            kappa_m,
            cos,
            a.edges.normal.get(e.0 as usize),
        ];
        for (got, want) in got.into_iter().zip(want) {
            assert!(
                close(got.expect("defined"), want, 1e-12),
                "{u}–{v}: {got:?} {want}"
            );
        }
    }
    assert!(close(
        a.face_curvature.get(0).expect("defined"),
        1.4340992505294459,
        1e-12
    ));
    assert!(close(
        a.face_curvature.get(3).expect("defined"),
        1.482119941770842,
        1e-12
    ));
    // §3 at vertex 0, both estimates: its four neighbours' κ_i and κ_c,i aggregated.
    let (s, c) = (&a.sectional.paper, &a.sectional.classic);
    for (got, want) in [
        (s.mean.get(0), 1.772520050290378),
        (s.min.get(0), 1.5540829452644433),
        (s.max.get(0), 2.0641286414280655),
        (c.mean.get(0), 0.911605262950562),
        (c.min.get(0), 0.8824405566956518),
        (c.max.get(0), 0.9437127133730886),
    ] {
        assert!(close(got.expect("defined"), want, 1e-12), "{got:?} {want}");
    }
    // HK at every vertex, and averaged over face 0's three.
    let k = [
        1.4841927348507198,
        1.396118404966271,
        1.8474572599674879,
        1.7573079844714714,
        1.8240661747825382,
        1.3786812702018802,
    ];
    let h = [
        0.9119219877984057,
        0.9079709915492469,
        0.9592193600522592,
        0.9548789353751373,
        0.9376615117395084,
        0.9323792885141392,
    ];
    for v in 0..6 {
        assert!(close(
            a.hk.vertex_gaussian.get(v).expect("closed"),
            k[v],
            1e-12
        ));
        assert!(close(a.hk.vertex_mean.get(v).expect("closed"), h[v], 1e-12));
    }
    assert!(close(
        a.hk.face_gaussian.get(0).expect("closed"),
        1.718572056533582,
        1e-12
    ));
    assert!(close(
        a.hk.face_mean.get(0).expect("closed"),
        0.9362676198633911,
        1e-12
    ));
    assert_eq!(a.segment(&topo, 0.0).classes, vec![Class::Convex; 8]);
}

// §2's boundary rule on an open fan of three faces: the end faces take one tangent each, the
// middle one both (NumPy, as above).
#[test]
fn mvc_on_an_open_fan_of_three_faces() {
    let p = vec![
        DVec3::new(0.0, 0.0, 0.2),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.3, 1.0, 0.1),
        DVec3::new(-0.8, 0.6, -0.1),
        DVec3::new(-0.5, -0.9, 0.0),
    ];
    let mesh = Mesh::from_polygons(p, &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    let n = a.normals.get(VertexId(0)).expect("a normal");
    let want = DVec3::new(
        -0.18607534825457664,
        0.08547382626702424,
        0.9788105995519321,
    );
    assert!(n.distance(want) < 1e-12, "{n}");
    assert_eq!(a.normals.fallback(VertexId(0)), None);
}

// §2's fall-back normal is the angle-weighted one, and an isolated vertex has none; §5's face
// curvature is undefined where no edge of the face is defined.
#[test]
fn fall_back_value_and_what_is_undefined() {
    // Two triangles that share only vertex 0: two fans, so non-manifold there.
    let p = vec![
        DVec3::ZERO,
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.3),
        DVec3::new(-1.0, 0.2, 0.0),
        DVec3::new(-0.5, -1.0, 0.5),
        DVec3::new(5.0, 5.0, 5.0),
    ];
    let mesh = Mesh::from_polygons(p.clone(), &[[0, 1, 2], [0, 3, 4]]).expect("valid");
    let (_, a) = analyse(&mesh, Settings::default());
    assert_eq!(a.normals.fallback(VertexId(0)), Some(Fallback::NonManifold));
    let weighted = |[u, v]: [usize; 2]| {
        let (e1, e2) = (p[u] - p[0], p[v] - p[0]);
        e1.angle_between(e2) * e1.cross(e2).normalize()
    };
    let want = (weighted([1, 2]) + weighted([3, 4])).normalize();
    let got = a.normals.get(VertexId(0)).expect("a normal");
    assert!(got.distance(want) < 1e-12, "{got} vs {want}");
    assert_eq!(a.normals.get(VertexId(5)), None);
    // Every edge is a boundary: no edge curvature, so no face curvature.
    assert_eq!(a.face_curvature.defined().count(), 0);
    assert_eq!(a.face_curvature.undefined_count(), 2);
}

// §2's wide-angle rule is on the rescaled angles: a flat closed star whose centres leave a gap
// wider than π (azimuths 0°, 63°, 126°: angles of 63°, 63° and 126°, none wide) rescales the
// last to π and falls back; open fans, not rescaled, fall back from π − 1e−6 on.
#[test]
fn mvc_wide_angle_threshold() {
    let up = DVec3::Z;
    let at = |deg: f64| DVec3::new(deg.to_radians().cos(), deg.to_radians().sin(), 0.0);
    let star = [(at(0.0), up), (at(63.0), up), (at(126.0), up)];
    assert_eq!(
        mvc_weighted_sum(star.into_iter(), true),
        Err(Fallback::WideAngle)
    );
    assert!(mvc_weighted_sum(star.into_iter(), false).is_ok());
    let spread = [(at(0.0), up), (at(120.0), up), (at(240.0), up)];
    assert_eq!(mvc_weighted_sum(spread.into_iter(), true), Ok(up));
    let open = |beta: f64| {
        let c2 = DVec3::new(beta.cos(), beta.sin(), 0.0);
        mvc_weighted_sum([(DVec3::X, up), (c2, up)].into_iter(), false)
    };
    let pi = std::f64::consts::PI;
    assert_eq!(open(pi - 2e-6), Ok(up));
    assert_eq!(open(pi - 0.5e-6), Err(Fallback::WideAngle));
}

// §3's skip rule: a neighbour within `|d_t|² ≤ 1e−24 |d|²` of the normal line gives no
// estimate, one just outside it does.
#[test]
fn sectional_skip_threshold() {
    let n = DVec3::Z;
    assert_eq!(parabola(n, DVec3::new(1e-12, 0.0, 1.0)), None);
    assert_eq!(classic(n, DVec3::new(1e-12, 0.0, 1.0)), None);
    let k = parabola(n, DVec3::new(2e-12, 0.0, 1.0)).expect("outside the line");
    assert!(close(k, -2.0 / 4e-24, 1e-12), "{k}");
    let k = classic(n, DVec3::new(2e-12, 0.0, 1.0)).expect("outside the line");
    assert!(close(k, -2.0, 1e-12), "{k}");
}

// §1's Newell normal: an L-shaped hexagon listed from its reflex corner, where the first
// corner's cross product points the wrong way, faces +z; a non-planar quad's normal is
// `(c − a) × (d − b)` normalised.
#[test]
fn newell_normals_of_polygons() {
    let p = vec![
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, 2.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(3.0, 0.0, 0.1),
        DVec3::new(4.0, 0.2, -0.3),
        DVec3::new(4.1, 1.0, 0.4),
        DVec3::new(3.0, 1.2, 0.0),
    ];
    assert!((p[1] - p[0]).cross(p[5] - p[0]).z < 0.0);
    let mesh =
        Mesh::from_polygons(p.clone(), &[vec![0u32, 1, 2, 3, 4, 5], vec![6, 7, 8, 9]]).expect("ok");
    let (_, a) = analyse(&mesh, Settings::default());
    assert_eq!(a.faces.normal(FaceId(0)), Some(DVec3::Z));
    let want = (p[8] - p[6]).cross(p[9] - p[7]).normalize();
    let got = a.faces.normal(FaceId(1)).expect("a normal");
    assert!(got.distance(want) < 1e-15, "{got} vs {want}");
}
