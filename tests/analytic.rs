//! The analysis on analytic surfaces with known normals and curvature signs.

use meshseg::analysis::segmentation::Class;
use meshseg::analysis::{self, CurvatureMethod, NormalMethod, Settings};
use meshseg::mesh::{FaceId, Mesh, Topology, VertexId};
use meshseg::shapes::{self, GenerateOptions, Shape};

fn make(shape: Shape, faces: usize, jitter: f64) -> Mesh {
    shapes::generate(
        shape,
        &GenerateOptions {
            faces,
            jitter,
            noise: 0.0,
            seed: 7,
        },
    )
}

fn segment(mesh: &Mesh, settings: Settings) -> Vec<Class> {
    let topo = Topology::build(mesh);
    analysis::run(mesh, &topo, settings)
        .segment(&topo, 0.0)
        .classes
}

#[test]
fn regular_sphere_is_all_convex() {
    for faces in [200, 5000] {
        let classes = segment(&make(Shape::Sphere, faces, 0.0), Settings::default());
        assert!(classes.iter().all(|&c| c == Class::Convex), "{faces} faces");
    }
}

#[test]
fn inside_out_sphere_is_all_concave() {
    let mesh = make(Shape::Sphere, 5000, 0.0).flipped();
    let classes = segment(&mesh, Settings::default());
    assert!(classes.iter().all(|&c| c == Class::Concave));
}

#[test]
fn plane_is_all_flat() {
    for jitter in [0.0, 0.2] {
        for curvature in CurvatureMethod::ALL {
            let settings = Settings {
                normals: NormalMethod::Mvc,
                curvature,
            };
            let classes = segment(&make(Shape::Plane, 2000, jitter), settings);
            assert!(
                classes.iter().all(|&c| c == Class::Flat),
                "{curvature} jitter {jitter}"
            );
        }
    }
}

// The outer half of a torus (K > 0) is convex; the inner half (K < 0) is saddle. Regular grids
// follow that exactly away from the two circles where K changes sign.
#[test]
fn regular_torus_outer_convex_inner_saddle() {
    let mesh = make(Shape::Torus, 20000, 0.0);
    let topo = Topology::build(&mesh);
    let a = analysis::run(&mesh, &topo, Settings::default());
    let classes = a.segment(&topo, 0.0).classes;
    let (mut outer, mut inner, mut outer_ok, mut inner_ok) = (0, 0, 0, 0);
    for (f, class) in classes.iter().enumerate() {
        let exact = shapes::exact_at(Shape::Torus, a.faces.centre(FaceId(f as u32)));
        // Leave out the band around the circles where K changes sign.
        if exact.gaussian > 0.3 {
            outer += 1;
            outer_ok += (*class == Class::Convex) as usize;
        } else if exact.gaussian < -0.3 {
            inner += 1;
            inner_ok += class.is_saddle() as usize;
        }
    }
    assert!(outer > 5000 && inner > 3000);
    assert_eq!(outer_ok, outer, "outer faces not convex");
    assert_eq!(inner_ok, inner, "inner faces not saddle");
}

// Every normal method is within a small angle of the exact normal on smooth surfaces at this
// resolution, regular and jittered.
#[test]
fn normal_methods_approach_the_exact_normal() {
    for shape in [Shape::Sphere, Shape::Ellipsoid, Shape::Torus, Shape::Saddle] {
        for jitter in [0.0, 0.2] {
            let mesh = make(shape, 20000, jitter);
            let topo = Topology::build(&mesh);
            for normals in NormalMethod::ALL {
                let settings = Settings {
                    normals,
                    curvature: CurvatureMethod::Paper,
                };
                let a = analysis::run(&mesh, &topo, settings);
                let mut worst: f64 = 0.0;
                let mut sum = 0.0;
                for v in 0..mesh.vertex_count() {
                    let v = VertexId(v as u32);
                    let n = a.normals.get(v).expect("every vertex has faces");
                    let exact = shapes::exact_at(shape, mesh.position(v)).normal;
                    let err = n.angle_between(exact).to_degrees();
                    worst = worst.max(err);
                    sum += err;
                }
                let mean = sum / mesh.vertex_count() as f64;
                assert!(
                    mean < 1.0,
                    "{shape} jitter {jitter} {normals}: mean {mean}°"
                );
                // Jittered grids have slivers near the poles, where every method errs by degrees.
                if jitter == 0.0 {
                    assert!(worst < 1.0, "{shape} {normals}: worst {worst}°");
                }
            }
        }
    }
}

// The sectional curvature's vertex mean on a unit sphere is near 1 (parabola: 2/(1+cos θ) ≥ 1,
// so slightly above); HK's K and H are near 1.
#[test]
fn sphere_curvatures_are_near_one() {
    let mesh = make(Shape::Sphere, 20000, 0.0);
    let topo = Topology::build(&mesh);
    let a = analysis::run(&mesh, &topo, Settings::default());
    let mean = |s: &analysis::Scalars| {
        let v: Vec<f64> = s.defined().collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let k_paper = mean(&a.sectional.paper.mean);
    let k_classic = mean(&a.sectional.classic.mean);
    // Each is within O(h²) of 1, h an edge's angle (about 0.044 here): under a thousandth.
    assert!((1.0..1.001).contains(&k_paper), "{k_paper}");
    assert!((k_classic - 1.0).abs() < 1e-3, "{k_classic}");
    let (k, h) = (mean(&a.hk.vertex_gaussian), mean(&a.hk.vertex_mean));
    assert!(
        (k - 1.0).abs() < 1e-3 && (h - 1.0).abs() < 1e-3,
        "K {k}, H {h}"
    );
    assert!(a.sectional.paper.min.defined().all(|k| k > 0.0));
}

/// The HK baseline's thresholds against a torus's closed forms (R = 1, r = 0.4): K runs from
/// −1/(r(R−r)) ≈ −4.17 on the inner equator to 1/(r(R+r)) ≈ 1.79 on the outer, H from
/// (R−2r)/(2r(R−r)) ≈ 0.42 to (R+2r)/(2r(R+r)) ≈ 1.61. Past |K|'s largest value no face is a
/// saddle, so with εH under H's smallest every face is convex and over H's largest every face
/// flat; with εK = 2 the saddles are the faces whose exact K is below −2. With εH over H's
/// largest and εK = 1, a face is flat only where |K| ≤ 1 too (method.md §7: flat is both under
/// their thresholds): the outer faces, K above 1, are convex by H's sign.
#[test]
fn hk_thresholds_follow_the_torus_closed_forms() {
    let mesh = make(Shape::Torus, 8000, 0.0);
    let topo = Topology::build(&mesh);
    let a = analysis::run(&mesh, &topo, Settings::default());
    let all = |eps_k, eps_h, class| a.hk.classify(eps_k, eps_h).iter().all(|&c| c == class);
    assert!(all(6.0, 0.3, Class::Convex));
    assert!(all(6.0, 2.0, Class::Flat));
    let (r_big, r) = (shapes::TORUS_R, shapes::TORUS_TUBE);
    let exact_k = |f: FaceId| {
        let c = a.faces.centre(f);
        let cos_v = ((c.x * c.x + c.y * c.y).sqrt() - r_big) / r;
        cos_v / (r * (r_big + r * cos_v))
    };
    let classes = a.hk.classify(2.0, 0.0);
    let (mut saddles, mut checked) = (0, 0);
    for f in (0..mesh.face_count()).map(|f| FaceId(f as u32)) {
        let k = exact_k(f);
        // Faces near the threshold go either way at this resolution.
        if (k + 2.0).abs() < 0.3 {
            continue;
        }
        let saddle = classes[f.idx()] == Class::SaddleConvex;
        assert_eq!(saddle, k < -2.0, "face {f:?}: exact K {k}");
        saddles += usize::from(saddle);
        checked += 1;
    }
    assert!(
        saddles > 100 && checked > 6000,
        "{saddles} saddles of {checked}"
    );
    let classes = a.hk.classify(1.0, 2.0);
    let mut seen = [0; 5];
    for f in (0..mesh.face_count()).map(|f| FaceId(f as u32)) {
        let k = exact_k(f);
        let expected = match k {
            k if k > 1.3 => Class::Convex,
            k if k.abs() < 0.7 => Class::Flat,
            k if k < -1.3 => Class::SaddleConvex,
            _ => continue,
        };
        assert_eq!(classes[f.idx()], expected, "face {f:?}: exact K {k}");
        seen[expected as usize] += 1;
    }
    assert!(seen.iter().filter(|&&n| n > 100).count() == 3, "{seen:?}");
}

/// HK's classes where H is negative (method.md §7): an inside-out sphere is all concave (K > 0,
/// H < 0), and an inside-out torus concave on its outer half and a concave-dominant saddle on
/// its inner half (K < 0, H < 0); the same torus outward, convex and a convex-dominant saddle.
#[test]
fn hk_classes_follow_the_sign_of_h() {
    let hk = |mesh: &Mesh| {
        let topo = Topology::build(mesh);
        let a = analysis::run(mesh, &topo, Settings::default());
        (a.hk.classify(0.0, 0.0), a)
    };
    let (sphere, _) = hk(&make(Shape::Sphere, 5000, 0.0).flipped());
    assert!(sphere.iter().all(|&c| c == Class::Concave));
    let torus = make(Shape::Torus, 8000, 0.0);
    let (r_big, r) = (shapes::TORUS_R, shapes::TORUS_TUBE);
    for (mesh, positive, negative) in [
        (torus.clone(), Class::Convex, Class::SaddleConvex),
        (torus.flipped(), Class::Concave, Class::SaddleConcave),
    ] {
        let (classes, a) = hk(&mesh);
        let mut seen = [0; 2];
        for f in (0..mesh.face_count()).map(|f| FaceId(f as u32)) {
            let c = a.faces.centre(f);
            let cos_v = ((c.x * c.x + c.y * c.y).sqrt() - r_big) / r;
            let k = cos_v / (r * (r_big + r * cos_v));
            // Faces near the circles where K changes sign go either way.
            let (expected, i) = match k {
                k if k > 0.3 => (positive, 0),
                k if k < -0.3 => (negative, 1),
                _ => continue,
            };
            assert_eq!(classes[f.idx()], expected, "face {f:?}: exact K {k}");
            seen[i] += 1;
        }
        assert!(seen.iter().all(|&n| n > 2000), "{seen:?}");
    }
}
