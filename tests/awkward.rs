//! Valid but awkward meshes: analysed without a panic, with what is undefined marked undefined
//! and counted.

mod common;

use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use common::sphere;
use glam::DVec3;
use meshseg::analysis::segmentation::Class;
use meshseg::analysis::{self, Cancelled, Control, Fallback, NormalMethod, Settings, Stage};
use meshseg::mesh::report::MeshReport;
use meshseg::mesh::{EdgeId, Mesh, Topology, VertexId};
use meshseg::shapes::{self, GenerateOptions, Shape};

fn run(mesh: &Mesh) -> (Topology, analysis::Analysis, MeshReport) {
    let topo = Topology::build(mesh);
    let a = analysis::run(mesh, &topo, Settings::default());
    let r = MeshReport::new(mesh, &topo, 0, a.faces.degenerate_count());
    (topo, a, r)
}

/// A vertex that no face uses, however far off, changes nothing: a regular tetrahedron beside
/// one at 1e61 (whose box called for a unit-sized copy, in which the tetrahedron's corners
/// rounded into one: all faces degenerate and flat), and one 1e-300 across beside one at 1e300
/// (past f64 in that copy), are all convex, as alone, with the volume of the first.
#[test]
fn far_isolated_vertices_change_nothing() {
    let corners = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    for (scale, far) in [(1.0, 1e61), (1e-300, 1e300)] {
        let mut p = vec![DVec3::splat(far)];
        p.extend(corners.map(|c| scale * DVec3::from_array(c)));
        let mesh =
            Mesh::from_polygons(p, &[[1, 2, 3], [1, 4, 2], [1, 3, 4], [2, 4, 3]]).expect("valid");
        let (topo, a, r) = run(&mesh);
        assert_eq!(r.degenerate_faces, 0, "{far}");
        assert_eq!(a.segment(&topo, 0.0).counts, [4, 0, 0, 0, 0], "{far}");
        assert_eq!(a.hk.classify(0.0, 0.0), vec![Class::Convex; 4], "{far}");
        if scale == 1.0 {
            let v = r.signed_volume.expect("closed");
            assert!((v - 8.0 / 3.0).abs() < 1e-12, "{v}");
        }
    }
}

/// The unit-sized copy is exact and keeps each mesh's rounding: a torus scaled by 2^−206 and
/// 2^206 (its copy's scale a power of two) has every face's area the unscaled one's times
/// 2^∓412 exactly (a copy scaled by the size itself came out 5e-6 off); and a plane z = c
/// 1e−300 across is as at c = 0 for c up to 1e250 (a copy scaled but not moved overflowed
/// there: every face degenerate, every normal a fall-back); and a sphere 2^−1030 and 2^−1060
/// across, its coordinates subnormal, has no degenerate face and is convex by HK.
#[test]
fn the_unit_sized_copy_is_exact() {
    let torus = shapes::generate(
        Shape::Torus,
        &GenerateOptions {
            faces: 400,
            ..Default::default()
        },
    );
    let faces: Vec<&[u32]> = torus.faces().collect();
    let (_, unscaled, _) = run(&torus);
    for k in [-206, 206] {
        let f = 2f64.powi(k);
        let p = torus.positions().iter().map(|&x| x * f).collect();
        let (_, a, _) = run(&Mesh::from_polygons(p, &faces).expect("valid"));
        for face in 0..torus.face_count() {
            let id = meshseg::mesh::FaceId(face as u32);
            assert_eq!(
                a.faces.area(id),
                unscaled.faces.area(id) * f * f,
                "2^{k}, {face}"
            );
        }
    }
    // Subnormal sizes: the power of two for 2^-1030 is one `powi` gives as 0 (1/∞), which
    // made every face degenerate.
    let ball = sphere(800);
    let faces: Vec<&[u32]> = ball.faces().collect();
    for k in [-1030, -1060] {
        let p = ball
            .positions()
            .iter()
            .map(|&x| x * 2f64.powi(-1000) * 2f64.powi(k + 1000))
            .collect();
        let mesh = Mesh::from_polygons(p, &faces).expect("valid");
        let (_, a, r) = run(&mesh);
        assert_eq!(r.degenerate_faces, 0, "2^{k}");
        // HK's classes are the copy's (the paper's κ there is past f64 in the mesh's units at
        // some edges: undefined, a known limit).
        let hk = a.hk.classify(0.0, 0.0);
        assert!(hk.iter().all(|&c| c == Class::Convex), "2^{k}");
    }
    let plane = shapes::generate(Shape::Plane, &GenerateOptions::default());
    let faces: Vec<&[u32]> = plane.faces().collect();
    for c in [0.0, 1.3e8, 1e9, 1e250] {
        let p = plane
            .positions()
            .iter()
            .map(|&x| DVec3::new(1e-300 * x.x, 1e-300 * x.y, c))
            .collect();
        let mesh = Mesh::from_polygons(p, &faces).expect("valid");
        let (topo, a, r) = run(&mesh);
        assert_eq!(r.degenerate_faces, 0, "{c}");
        assert_eq!(a.normals.fallback_total(), 0, "{c}");
        let flat = a.segment(&topo, 0.0).counts[Class::Flat as usize];
        assert_eq!(flat, mesh.face_count(), "{c}");
    }
}

/// A Möbius strip of quads: one edge where the orientation flips, undefined there.
#[test]
fn moebius_strip() {
    let n = 40;
    let mut p = Vec::new();
    for i in 0..n {
        let t = i as f64 / n as f64 * std::f64::consts::TAU;
        let (c, s) = ((t / 2.0).cos(), (t / 2.0).sin());
        let centre = DVec3::new(t.cos(), t.sin(), 0.0) * 3.0;
        let dir = DVec3::new(t.cos() * c, t.sin() * c, s);
        p.push(centre + 0.5 * dir);
        p.push(centre - 0.5 * dir);
    }
    let mut faces: Vec<[u32; 4]> = (0..n - 1)
        .map(|i| {
            let (a, b) = (2 * i as u32, 2 * i as u32 + 2);
            [a, b, b + 1, a + 1]
        })
        .collect();
    // The last quad joins the end to the start with the sides swapped: the half-twist.
    let last = 2 * (n as u32 - 1);
    faces.push([last, 1, 0, last + 1]);
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let (topo, a, r) = run(&mesh);
    assert!(!r.orientation_consistent);
    assert_eq!(r.inconsistent_edges, 1);
    assert_eq!(r.components, 1);
    assert!(r.signed_volume.is_none());
    assert_eq!(
        a.edges.paper.undefined_count(),
        r.boundary_edges + r.inconsistent_edges
    );
    // The flipped edge's ends, 0 and 1, fall back (their fans are not one manifold fan), and
    // no other vertex does.
    let fell_back: Vec<_> = (0..mesh.vertex_count() as u32)
        .filter_map(|v| a.normals.fallback(VertexId(v)).map(|why| (v, why)))
        .collect();
    assert_eq!(
        fell_back,
        [(0, Fallback::NonManifold), (1, Fallback::NonManifold)]
    );
    // The two faces at the flipped edge (the first and last quads) still meet there: of one
    // class, with every other face of another, they are one patch, joined there alone.
    let mut classes = vec![Class::Convex; mesh.face_count()];
    (classes[0], classes[mesh.face_count() - 1]) = (Class::Flat, Class::Flat);
    let (labels, count) = meshseg::analysis::patches::patches(&topo, &classes);
    assert_eq!((count, labels[0], labels[mesh.face_count() - 1]), (2, 0, 0));
    // Two triangles on one edge in the same direction: every edge undefined, both flat, and
    // one patch, joined across the edge where they meet.
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.5, -1.0, 0.5)];
    let mesh = Mesh::from_polygons(p, &[[0u32, 1, 2], [0, 1, 3]]).expect("valid");
    let (topo, a, _) = run(&mesh);
    assert_eq!(a.edges.paper.defined().count(), 0);
    let seg = a.segment(&topo, 0.0);
    assert_eq!(seg.classes, vec![Class::Flat; 2]);
    assert_eq!(
        (seg.patch_count, seg.patch_of_face.clone()),
        (1, vec![0, 0])
    );
}

/// A face repeated: its edges get three or four faces, become non-manifold and undefined.
#[test]
fn duplicate_faces() {
    let m = sphere(500);
    let mut faces: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    faces.push(faces[100].clone());
    let mesh = Mesh::from_polygons(m.positions().to_vec(), &faces).expect("valid");
    let (_, a, r) = run(&mesh);
    assert_eq!(r.nonmanifold_edges, 3);
    assert_eq!(a.edges.paper.undefined_count(), 3);
    let corner = VertexId(faces[100][0]);
    assert_eq!(a.normals.fallback(corner), Some(Fallback::NonManifold));
    assert!(!r.closed);
}

/// Faces that list a vertex twice in a row (`a b b c`, or the last the same as the first) are
/// read with it once and counted; the mesh is then the same as one written without repeats.
#[test]
fn faces_repeating_a_vertex_are_collapsed_and_counted() {
    let m = sphere(500);
    let clean: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    let mut faces = clean.clone();
    let (a, b, c) = (faces[7][1], faces[40][0], faces[41][2]);
    faces[7].insert(1, a);
    faces[40].push(b);
    faces[41].splice(2..2, [c, c]);
    let mesh = Mesh::from_polygons(m.positions().to_vec(), &faces).expect("valid");
    assert_eq!(mesh.collapsed_faces(), 3);
    assert_eq!(m.collapsed_faces(), 0);
    let tidy = Mesh::from_polygons(m.positions().to_vec(), &clean).expect("valid");
    assert_eq!(
        mesh.faces().collect::<Vec<_>>(),
        tidy.faces().collect::<Vec<_>>()
    );
    let (_, a, r) = run(&mesh);
    let (_, a_tidy, r_tidy) = run(&tidy);
    assert_eq!(r.collapsed_faces, 3);
    assert_eq!(r.faces_by_arity, r_tidy.faces_by_arity);
    assert!(r.closed && r.nonmanifold_edges == 0);
    assert_eq!(a.face_curvature, a_tidy.face_curvature);
    // A repeat that is not in a row keeps the face as written (a quad `a b c b` has no area).
    let mut folded = clean;
    folded[3] = vec![folded[3][0], folded[3][1], folded[3][2], folded[3][1]];
    let mesh = Mesh::from_polygons(m.positions().to_vec(), &folded).expect("valid");
    assert_eq!(mesh.collapsed_faces(), 0);
    assert_eq!(mesh.face(meshseg::mesh::FaceId(3)).len(), 4);
}

/// A cylinder closed by two 2000-gons: the huge caps are faces like any other, convex at the rim.
/// A unit cylinder of height 1 whose caps are `n`-gons, its sides `n` quads, faces outward.
fn capped_cylinder(n: u32) -> Mesh {
    let mut p = Vec::new();
    for z in [0.0, 1.0] {
        for i in 0..n {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            p.push(DVec3::new(t.cos(), t.sin(), z));
        }
    }
    let mut faces: Vec<Vec<u32>> = (0..n)
        .map(|i| vec![i, (i + 1) % n, n + (i + 1) % n, n + i])
        .collect();
    faces.push((0..n).rev().collect());
    faces.push((n..2 * n).collect());
    Mesh::from_polygons(p, &faces).expect("valid")
}

#[test]
fn huge_polygons() {
    let n = 2000u32;
    let mesh = capped_cylinder(n);
    let (topo, a, r) = run(&mesh);
    assert!(r.closed && r.orientation_consistent);
    assert_eq!(r.faces_by_arity[&2000], 2);
    let v = r.signed_volume.expect("closed");
    assert!((v - std::f64::consts::PI).abs() < 1e-5, "{v}");
    let seg = a.segment(&topo, 0.0);
    assert_eq!(seg.classes[n as usize], Class::Convex);
    assert_eq!(seg.classes[n as usize + 1], Class::Convex);
}

/// Each manifold edge's `κ_AB` and `κ'_AB` by method.md §4's definition, its far sides walked
/// here: the average of every corner of its face but the edge's own two vertices (each time
/// either occurs), and of their normals (undefined if one has none).
fn edges_by_definition(
    mesh: &Mesh,
    topo: &Topology,
    a: &analysis::Analysis,
) -> Vec<(Option<f64>, Option<f64>)> {
    use meshseg::analysis::edge_curvature::{cross_curvature, normal_variation};
    use meshseg::mesh::HalfedgeId;
    let far = |h: HalfedgeId| {
        let (va, vb) = (topo.origin(h), topo.dest(h));
        let others: Vec<u32> = mesh
            .face(topo.face(h))
            .iter()
            .copied()
            .filter(|&v| v != va.0 && v != vb.0)
            .collect();
        let k = 1.0 / others.len() as f64;
        let p: DVec3 = others.iter().map(|&v| mesh.position(VertexId(v))).sum();
        let n: Option<DVec3> = others.iter().map(|&v| a.normals.get(VertexId(v))).sum();
        (p * k, n.map(|n| n * k))
    };
    (0..topo.edge_count() as u32)
        .map(|e| {
            let &[h1, h2] = topo.edge_halfedges(EdgeId(e)) else {
                return (None, None);
            };
            let (h1, h2) = (HalfedgeId(h1), HalfedgeId(h2));
            if topo.origin(h1) == topo.origin(h2) {
                return (None, None);
            }
            let (o, d) = (topo.origin(h1), topo.dest(h1));
            let (va, vb) = if o.0 < d.0 { (o, d) } else { (d, o) };
            let ((c, nc), (d, nd)) = (far(h1), far(h2));
            let points = [mesh.position(va), mesh.position(vb), c, d];
            let normals = [
                a.faces.normal_or_zero(topo.face(h1)),
                a.faces.normal_or_zero(topo.face(h2)),
                a.normals.get_or_zero(va),
                a.normals.get_or_zero(vb),
            ];
            let kappa = cross_curvature(points, normals).kappa;
            let variant = nc
                .zip(nd)
                .and_then(|(nc, nd)| normal_variation(c, d, nc, nd));
            (kappa, variant)
        })
        .collect()
}

/// The far sides of a face of many corners are its other corners, as on a small face: on a
/// cylinder of 2000-gon caps, on two faces of 90 corners, one the other reversed, that come
/// back to one vertex every third corner, and on such a face closed by a triangle under each
/// of its petals, where the far sides differ and the centre, left out as often as it occurs,
/// would move the large face's side if it were left out once. They are taken from the face's
/// sums less the edge's two vertices: walking the face for each edge took time quadratic in
/// its corners (two such faces of 10^5 corners, half a minute).
#[test]
fn far_sides_of_large_faces_are_their_other_corners() {
    let cylinder = capped_cylinder(2000);
    // A star's points on a wavy circle, its centre raised, visited between each pair of them.
    let m = 30u32;
    let mut p = vec![DVec3::new(0.0, 0.0, 0.3)];
    p.extend((0..2 * m).map(|i| {
        let t = i as f64 / (2 * m) as f64 * std::f64::consts::TAU;
        DVec3::new(t.cos(), t.sin(), 0.1 * (3.0 * t).sin())
    }));
    let star: Vec<u32> = (0..m).flat_map(|k| [0, 1 + 2 * k, 2 + 2 * k]).collect();
    let back: Vec<u32> = star.iter().rev().copied().collect();
    let petals: Vec<Vec<u32>> = (0..m).map(|k| vec![0, 2 + 2 * k, 1 + 2 * k]).collect();
    let pillow =
        Mesh::from_polygons(p.clone(), &[&[star.clone()][..], &petals].concat()).expect("valid");
    let star = Mesh::from_polygons(p, &[star, back]).expect("valid");
    for (name, mesh) in [("cylinder", cylinder), ("star", star), ("pillow", pillow)] {
        let (topo, a, _) = run(&mesh);
        let want = edges_by_definition(&mesh, &topo, &a);
        let mut defined = 0;
        for (e, (kappa, variant)) in want.iter().enumerate() {
            for (got, want, what) in [
                (a.edges.paper.get(e), kappa, "κ"),
                (a.edges.normal.get(e), variant, "κ'"),
            ] {
                match (got, want) {
                    (Some(g), Some(w)) => {
                        // The sums round otherwise than the walk: a value rounded to 0 is
                        // rounding noise in both.
                        assert!(
                            (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                            "{name}: edge {e}'s {what}: {g} against {w}"
                        );
                        defined += 1;
                    }
                    (None, None) => {}
                    // Where the two far sides are the same corners (the star's two faces), the
                    // value is 0/0: the sums make the sides equal, the walk makes them differ by
                    // a rounding, which rounds the value to 0.
                    (None, Some(w)) if *w == 0.0 && name == "star" => {}
                    _ => panic!("{name}: edge {e}'s {what}: {got:?} against {want:?}"),
                }
            }
        }
        assert!(defined > 0, "{name}: no edge to compare");
        println!("{name}: {defined} values compared");
        // The factors the edge CSV writes, taken one edge at a time, make the same κ_AB.
        let mut factored = 0;
        for e in 0..topo.edge_count() {
            if let ((Some(km), Some(cos)), Some(k)) = (
                a.edge_factors(&mesh, &topo, EdgeId(e as u32)),
                a.edges.paper.get(e),
            ) {
                assert!(
                    (km * cos - k).abs() <= 1e-12 * k.abs().max(1.0),
                    "{name}: edge {e}: {km} · {cos} against {k}"
                );
                factored += 1;
            }
        }
        // (The star's far sides coincide: its parabolas are undefined.)
        assert!(factored > 0 || name == "star", "{name}: no edge's factors");
    }
}

/// A wavy disk's two faces of 10^5 corners, one the other reversed, have the same far sides
/// at each edge, so every edge is flat (its parabola undefined, or 0) and so are both faces.
/// Summed from a corner, the far sides came out 1e-14 apart, and κ_AB up to 6e28.
#[test]
fn a_two_sided_disk_of_many_corners_is_flat() {
    for n in [50_000u32, 100_000] {
        let p: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                DVec3::new(t.cos(), t.sin(), 0.05 * (3.0 * t).sin())
            })
            .collect();
        let front: Vec<u32> = (0..n).collect();
        let back: Vec<u32> = (0..n).rev().collect();
        let mesh = Mesh::from_polygons(p, &[front, back]).expect("valid");
        let (topo, a, _) = run(&mesh);
        for (what, values) in [("κ", &a.edges.paper), ("κ'", &a.edges.normal)] {
            let off = values.defined().filter(|&k| k != 0.0).count();
            assert_eq!(off, 0, "{n}: {off} edges with a {what} off 0");
        }
        assert_eq!(a.segment(&topo, 0.0).classes, vec![Class::Flat; 2], "{n}");
    }
}

/// A sphere past 1e102 across, or under 1e−102, encloses a volume past f64's range: none is
/// given, but which way it faces still is (at 1e110 and 1e−110 it was never inside out, so
/// `--orient outward` left it so).
#[test]
fn inside_out_past_the_volumes_range() {
    let m = sphere(2000);
    let faces: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    let reversed: Vec<Vec<u32>> = faces
        .iter()
        .map(|f| f.iter().rev().copied().collect())
        .collect();
    for scale in [1e110, 1e-110, 1e300, 1e-300] {
        let p: Vec<DVec3> = m.positions().iter().map(|&x| x * scale).collect();
        for (faces, inward) in [(&faces, false), (&reversed, true)] {
            let mesh = Mesh::from_polygons(p.clone(), faces).expect("valid");
            let r = MeshReport::new(&mesh, &Topology::build(&mesh), 0, 0);
            assert_eq!(r.inside_out(), inward, "scale {scale}");
            assert_eq!(r.signed_volume, None, "scale {scale}");
        }
    }
}

/// A flat star folded over itself (four quads about vertex 4, two of them turned over): its
/// corner angles cancel, so the angle-weighted normal, and MVC's fall-back to it, is none; the
/// float sum's 5.6e-17 was normalised into +z. Weighted by area the faces do not cancel.
#[test]
fn a_folded_star_has_no_angle_weighted_normal() {
    let p = [
        (-1.4762131925112967, -0.1696465454694358),
        (-1.1923075945008448, -0.6169800102684692),
        (-0.04442981541190705, -0.04508968461466467),
        (-1.1728599531574337, 0.06875944130957545),
        (-0.3585172588224079, -0.6269527796512372),
        (-0.2906827376152298, 0.054765115234842066),
        (-1.41598116815091, 0.29561068424807824),
        (-1.2462308261303021, -0.31491738816032555),
        (-0.7914052007431028, -0.08331099413574378),
    ]
    .map(|(x, y)| DVec3::new(x, y, 0.0));
    let faces = [[0u32, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]];
    let mesh = Mesh::from_polygons(p.to_vec(), &faces).expect("valid");
    let topo = Topology::build(&mesh);
    let faces = analysis::FaceGeometry::compute(&mesh);
    let normal = |method| {
        let n = analysis::VertexNormals::compute(&mesh, &topo, &faces, method);
        (n.get(VertexId(4)), n.fallback(VertexId(4)))
    };
    assert_eq!(normal(NormalMethod::Angle), (None, None));
    assert_eq!(normal(NormalMethod::Mvc), (None, Some(Fallback::WideAngle)));
    assert_eq!(normal(NormalMethod::Area).0, Some(DVec3::Z));
}

/// A needle 1 wide and S long has its area S/√2 however long, on the unit-sized copy too,
/// where its cross product's components are below 1e−154: their squares vanished, and from
/// S = 1e170 on its area was 0 (at 1e160, subnormal squares, 7.0706e159). Its aspect is past
/// the rounding of its cross product, so it is degenerate, as it was.
#[test]
fn a_needle_keeps_its_area() {
    for s in [1e10, 1e150, 1e160, 1e170, 1e250, 1e300] {
        let p = vec![DVec3::X, DVec3::splat(s), DVec3::new(1.0, 1.0, 0.0)];
        let mesh = Mesh::from_polygons(p, &[[0u32, 1, 2]]).expect("a triangle");
        let (_, a, _) = run(&mesh);
        let area = a.faces.area(meshseg::mesh::FaceId(0));
        let want = (s * s + (s - 1.0) * (s - 1.0)).sqrt() / 2.0;
        let want = if want.is_finite() {
            want
        } else {
            s / 2f64.sqrt()
        };
        assert!(
            (area - want).abs() <= 1e-15 * want,
            "{s}: {area}, not {want}"
        );
        assert_eq!(a.faces.degenerate_count(), usize::from(s > 1e15), "{s}");
    }
    // A small right triangle above a unit one, its legs e: its cross product's squares are
    // subnormal from e = 1e-77 down and vanish below about 1e-81, which made it degenerate,
    // without a normal, from e = 1e-85 on. It keeps its normal and area while its edges'
    // squares are normal f64s (e above 1.5e-154); below, where its products keep few digits,
    // it is degenerate.
    for (e, degenerate) in [
        (1e-80, false),
        (1e-85, false),
        (1e-150, false),
        (1e-160, true),
    ] {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(0.0, 0.0, 0.5),
            DVec3::new(e, 0.0, 0.5),
            DVec3::new(0.0, e, 0.5),
        ];
        let mesh = Mesh::from_polygons(p, &[[0u32, 1, 2], [3, 4, 5]]).expect("two triangles");
        let (_, a, _) = run(&mesh);
        let small = meshseg::mesh::FaceId(1);
        assert_eq!(a.faces.normal(small).is_none(), degenerate, "{e}");
        if !degenerate {
            assert_eq!(a.faces.normal(small), Some(DVec3::Z), "{e}");
            let area = a.faces.area(small);
            assert!((area - 0.5 * e * e).abs() <= 1e-12 * area, "{e}: {area}");
        }
    }
}

/// The same sphere at 1e−100, 1e100 and 1e8 away from the origin: still all convex, and every
/// value finite or undefined.
#[test]
fn extreme_coordinates() {
    let m = sphere(2000);
    let faces: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    let (_, unit, _) = run(&m);
    for (scale, offset) in [(1e-100, 0.0), (1e100, 0.0), (1.0, 1e8)] {
        let p = m
            .positions()
            .iter()
            .map(|&x| x * scale + DVec3::splat(offset))
            .collect();
        let mesh = Mesh::from_polygons(p, &faces).expect("valid");
        let (topo, a, r) = run(&mesh);
        let seg = a.segment(&topo, 0.0);
        assert_eq!(
            seg.counts[Class::Convex as usize],
            mesh.face_count(),
            "scale {scale}"
        );
        assert_eq!(a.normals.fallback_total(), 0);
        // Every value is the unit sphere's over the scale, as defined as there: exactly but
        // for the roundings of a scaled copy, or of coordinates near 1e8 (ulp 1.5e-8 against
        // edges of 0.1), where a nearly flat edge's κ (1.8e-4) is within their rounding and 0.
        let within = if offset == 0.0 { 1e-9 } else { 1e-3 };
        for (name, got, want) in [
            ("κ", &a.edges.paper, &unit.edges.paper),
            ("κ'", &a.edges.normal, &unit.edges.normal),
            ("face", &a.face_curvature, &unit.face_curvature),
            (
                "sectional",
                &a.sectional.paper.mean,
                &unit.sectional.paper.mean,
            ),
        ] {
            assert_eq!(got.undefined_count(), want.undefined_count(), "{name}");
            let largest = want.defined().fold(0.0, |m: f64, x| m.max(x.abs()));
            for i in 0..want.len() {
                let (g, w) = (got.get(i).map(|g| g * scale), want.get(i));
                let close = g
                    .zip(w)
                    .is_some_and(|(g, w)| (g - w).abs() <= within * largest);
                assert!(
                    close,
                    "scale {scale} offset {offset}: {name} {i}: {g:?} against {w:?}"
                );
            }
        }
        // The inscribed polyhedron's volume, a little under the sphere's.
        let v = r.signed_volume.expect("a closed sphere") / scale.powi(3);
        assert!(
            (v / (4.0 / 3.0 * std::f64::consts::PI) - 0.995).abs() < 0.005,
            "{v}"
        );
        // The factors of κ_AB, computed on demand on the same unit-sized copy, multiply back.
        for e in 0..topo.edge_count() {
            let kappa = a.edges.paper.get(e).expect("a closed sphere");
            let (kappa_m, cos) = a.edge_factors(&mesh, &topo, EdgeId(e as u32));
            let (Some(kappa_m), Some(cos)) = (kappa_m, cos) else {
                // Where the flat rule applies, κ_AB is 0 and its factors are undefined.
                assert_eq!(kappa, 0.0, "scale {scale} offset {offset}");
                continue;
            };
            let product = kappa_m * cos;
            assert!(
                (product - kappa).abs() <= 4.0 * f64::EPSILON * kappa.abs(),
                "{scale}"
            );
            if scale == 1.0 {
                assert_eq!(product, kappa, "no rescaling, no rounding");
            }
        }
        // Curvature of a sphere of radius `scale` is 1/scale, areas scale²: results come back
        // in the mesh's own units.
        let k: Vec<f64> = a.sectional.paper.mean.defined().collect();
        let mean = k.iter().sum::<f64>() / k.len() as f64;
        assert!((mean * scale - 1.0).abs() < 0.02, "scale {scale}: {mean}");
        let area: f64 = (0..mesh.face_count())
            .map(|f| a.faces.area(meshseg::mesh::FaceId(f as u32)))
            .sum();
        assert!((area / (scale * scale) / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.01);
    }
}

/// A sphere of radius 1.5e308: its size overflows f64 (half of it does not). Every face is
/// still convex and curvature comes back as 1/radius; the area, 4π·2.25e616, is infinite,
/// while the relative areas that shares and centroids use stay finite.
#[test]
fn extent_past_f64() {
    let m = sphere(2000);
    let r = 1.5e308;
    let p = m.positions().iter().map(|&x| x * r).collect();
    let faces: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let (topo, a, report) = run(&mesh);
    let seg = a.segment(&topo, 0.0);
    assert_eq!(seg.counts[Class::Convex as usize], mesh.face_count());
    let k: Vec<f64> = a.sectional.paper.mean.defined().collect();
    let mean = k.iter().sum::<f64>() / k.len() as f64;
    assert!((mean * r - 1.0).abs() < 0.02, "{mean}");
    let relative: f64 = (0..mesh.face_count())
        .map(|f| {
            let f = meshseg::mesh::FaceId(f as u32);
            assert_eq!(a.faces.area(f), f64::INFINITY);
            a.faces.relative_area(f)
        })
        .sum();
    assert!(relative > 0.0 && relative.is_finite());
    // The inspector's area-weighted normal weighs by relative areas, not by infinite ones.
    for v in (0..mesh.vertex_count()).step_by(97) {
        let v = VertexId(v as u32);
        let n = analysis::normals::vertex_normal(&mesh, &topo, &a.faces, v, NormalMethod::Area)
            .expect("a closed sphere's vertex has a normal");
        let radial = (mesh.position(v) / r).normalize();
        assert!(n.dot(radial) > 0.99, "{n} against {radial}");
    }
    let patches = a.patch_summaries(&seg);
    assert_eq!(patches.len(), 1);
    let c = patches[0].centroid.expect("a centroid");
    // Not `length`: its squares overflow.
    assert!(c.abs().max_element() < 1e-3 * r, "{c}");
    // The box's diagonal, 3e308·√3, is past f64; one of 2e200·√3 is not, though its sides'
    // squares are.
    assert_eq!(report.bounding_box.diagonal(), f64::INFINITY);
    let b = meshseg::mesh::report::BoundingBox {
        min: [-1e200; 3],
        max: [1e200; 3],
    };
    let expected = 2e200 * 3f64.sqrt();
    assert!((b.diagonal() - expected).abs() <= 4.0 * f64::EPSILON * expected);
}

/// A spherical cap of radius 1e-154 and half-width about 1e-156: its Gaussian curvature, 1e308,
/// fits in f64, though the square of the unit copy's scale (2.5e311) does not, and comes back
/// from the unit copy by that scale twice.
#[test]
fn a_tiny_cap_keeps_its_gaussian_curvature() {
    let plane = shapes::generate(
        Shape::Plane,
        &GenerateOptions {
            faces: 2000,
            ..Default::default()
        },
    );
    let radius = 1e-154;
    let p = plane
        .positions()
        .iter()
        .map(|&x| DVec3::new(0.01 * x.x, 0.01 * x.y, 1.0).normalize() * radius)
        .collect();
    let faces: Vec<&[u32]> = plane.faces().collect();
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let (topo, a, _) = run(&mesh);
    let interior = (0..mesh.vertex_count())
        .filter(|&v| topo.fan_kind(VertexId(v as u32)) == meshseg::mesh::FanKind::Closed)
        .count();
    let k: Vec<f64> = a.hk.vertex_gaussian.defined().collect();
    assert_eq!(k.len(), interior);
    let exact = 1.0 / (radius * radius);
    for &kv in &k {
        assert!((kv / exact - 1.0).abs() < 0.01, "{kv} against {exact}");
    }
}

/// The HK classes of a mesh past K's range (about 1e±154 across) are those of the unit-sized
/// copy, where K keeps its sign: a saddle 1e200 across was all convex or concave, as its K
/// underflowed to ±0, and a sphere 1e-160 across all flat, as its K overflowed to undefined.
/// K there is undefined, not a made-up 0, and so is an area below f64's range.
#[test]
fn hk_classes_and_areas_past_f64s_range() {
    let options = GenerateOptions {
        faces: 200,
        ..Default::default()
    };
    for shape in [Shape::Saddle, Shape::Sphere] {
        let m = shapes::generate(shape, &options);
        let faces: Vec<&[u32]> = m.faces().collect();
        let (topo, a, _) = run(&m);
        // Saddles of either kind as one: on a saddle H is near 0, and its sign at some faces
        // depends on the rounding of the copy's coordinates.
        let coarse = |classes: Vec<Class>| -> Vec<Class> {
            classes
                .into_iter()
                .map(|c| match c {
                    Class::SaddleConcave => Class::SaddleConvex,
                    c => c,
                })
                .collect()
        };
        let classes = coarse(a.hk.classify(0.0, 0.0));
        let expected = match shape {
            Shape::Sphere => Class::Convex,
            _ => Class::SaddleConvex,
        };
        let share = classes.iter().filter(|&&c| c == expected).count();
        assert!(share * 10 > classes.len() * 9, "{shape:?}: {share}");
        for scale in [1e200, 1e-160, 1e-300] {
            let p = m.positions().iter().map(|&x| x * scale).collect();
            let scaled = Mesh::from_polygons(p, &faces).expect("valid");
            let (_, b, _) = run(&scaled);
            assert_eq!(
                coarse(b.hk.classify(0.0, 0.0)),
                classes,
                "{shape:?} at {scale}"
            );
            assert_eq!(
                b.hk.face_gaussian.defined().count(),
                0,
                "{shape:?} at {scale}"
            );
            // The viewer said "no interior vertex" of a closed sphere's faces.
            let centre = meshseg::mesh::FaceId(scaled.face_count() as u32 / 2);
            assert_eq!(
                b.hk.undefined_because(centre, true),
                "past f64's range in the mesh's units"
            );
            let area = (0..scaled.face_count())
                .map(|f| b.faces.area(meshseg::mesh::FaceId(f as u32)))
                .sum::<f64>();
            assert_eq!(
                area.is_nan(),
                scale == 1e-300,
                "{shape:?} at {scale}: {area}"
            );
        }
        let without_k: Vec<meshseg::mesh::FaceId> = (0..m.face_count() as u32)
            .map(meshseg::mesh::FaceId)
            .filter(|&f| a.hk.face_gaussian.get(f.idx()).is_none())
            .collect();
        // The saddle's corner triangles have only boundary vertices.
        assert_eq!(without_k.is_empty(), shape == Shape::Sphere);
        for f in without_k {
            assert_eq!(a.hk.undefined_because(f, true), "no interior vertex");
        }
        // The thresholds are in the mesh's units, on meshes analysed on the copy whose
        // thresholds f64 holds: past every |K| and |H| every face is flat, and past every |K|
        // but under most |H| the faces are as unscaled (εH was taken against H in the mesh's
        // units, so all were flat): none a saddle, and the sphere's (H = 1) all convex.
        assert!(a.hk.classify(2e3, 2e3).iter().all(|&c| c == Class::Flat));
        let past_k = a.hk.classify(2e3, 1e-3);
        assert!(!past_k.iter().any(|c| c.is_saddle()), "{shape:?}");
        if shape == Shape::Sphere {
            assert!(past_k.iter().all(|&c| c == Class::Convex));
        } else {
            assert!(past_k.iter().filter(|&&c| c != Class::Flat).count() * 2 > past_k.len());
        }
        for scale in [1e100, 1e-100] {
            let p = m.positions().iter().map(|&x| x * scale).collect();
            let scaled = Mesh::from_polygons(p, &faces).expect("valid");
            let (_, b, _) = run(&scaled);
            for (eps_k, eps_h) in [(2e3, 2e3), (2e3, 1e-3)] {
                let scaled_eps = ((eps_k / scale) / scale, eps_h / scale);
                assert_eq!(
                    coarse(b.hk.classify(scaled_eps.0, scaled_eps.1)),
                    coarse(a.hk.classify(eps_k, eps_h)),
                    "{shape:?} at {scale}, thresholds {scaled_eps:?}"
                );
            }
        }
        assert_eq!(a.hk.classify(0.0, 0.0).len(), topo.face_count());
    }
}

/// A jittered plane of 3000 faces, spanning ±1 in 38 cells (edges of about 0.05), scaled by
/// `scale`, tilted off every axis and moved by `offset`.
fn tilted_plane(scale: f64, offset: DVec3) -> Mesh {
    let plane = shapes::generate(
        Shape::Plane,
        &GenerateOptions {
            faces: 3000,
            jitter: 0.3,
            ..Default::default()
        },
    );
    let faces: Vec<&[u32]> = plane.faces().collect();
    let tilt = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let p = plane
        .positions()
        .iter()
        .map(|&x| tilt * (x * scale) + offset)
        .collect();
    Mesh::from_polygons(p, &faces).expect("valid")
}

/// The analysis of `mesh` by each edge curvature method.
fn by_method(mesh: &Mesh, topo: &Topology) -> Vec<(analysis::CurvatureMethod, analysis::Analysis)> {
    let run = |curvature| {
        let settings = Settings {
            curvature,
            ..Settings::default()
        };
        (curvature, analysis::run(mesh, topo, settings))
    };
    analysis::CurvatureMethod::ALL
        .into_iter()
        .map(run)
        .collect()
}

/// A tilted plane far from the origin, with short edges, is flat by both edge curvatures and by
/// HK (whose K and H there were rounding noise of random sign at any distance): the
/// rounding of its points (`ε·1000` at 1000 from the origin) gives its normals cosines of up to
/// 1e-9 over edges of 0.01, which a fixed cut-off of 1e-12 gave random signs (most of its faces
/// were convex or concave). A sphere of radius 1 there, with edges of 0.05, stays all convex.
/// So too all of it 1e-62 and 1e62 times the size, analysed on a copy of unit size: that copy
/// was centred, which lost how far from the origin the points were rounded (none was flat).
#[test]
fn a_tilted_plane_far_away_is_flat() {
    let cases = [
        (1.0, 0.2),
        (100.0, 2.0),
        (100.0, 0.2),
        (1000.0, 0.2),
        (1e6, 20.0),
    ];
    for (f, (offset, scale)) in [1.0, 1e-62, 1e62]
        .into_iter()
        .flat_map(|f| cases.map(|c| (f, c)))
    {
        let (offset, scale) = (f * offset, f * scale);
        let mesh = tilted_plane(scale, DVec3::new(offset, -0.7 * offset, 0.3 * offset));
        let topo = Topology::build(&mesh);
        for (curvature, a) in by_method(&mesh, &topo) {
            let seg = a.segment(&topo, 0.0);
            assert_eq!(
                seg.counts[Class::Flat as usize],
                mesh.face_count(),
                "{curvature:?} at {offset}, scaled by {scale}: {:?}",
                seg.counts
            );
            // HK's K and H are 0 there too (the interior vertices'; the boundary's are
            // undefined), so the baseline at εK = εH = 0 is all flat as well.
            let hk = &a.hk;
            assert!(
                hk.vertex_gaussian.defined().all(|k| k == 0.0),
                "K at {offset}"
            );
            assert!(hk.vertex_mean.defined().all(|h| h == 0.0), "H at {offset}");
            assert!(hk.vertex_mean.defined().count() > 1000);
            let classes = hk.classify(0.0, 0.0);
            assert!(classes.iter().all(|&c| c == Class::Flat), "HK at {offset}");
        }
    }
    let m = sphere(5000);
    let faces: Vec<Vec<u32>> = m.faces().map(|f| f.to_vec()).collect();
    let p = m
        .positions()
        .iter()
        .map(|&x| x + DVec3::splat(1000.0))
        .collect();
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let (topo, a, _) = run(&mesh);
    let seg = a.segment(&topo, 0.0);
    assert_eq!(seg.counts[Class::Convex as usize], mesh.face_count());
}

/// The rounding noise is each element's own, not the mesh's: a unit sphere at the origin, with
/// edges of 0.05 and angle defects of about 2e-3, stays convex by HK beside a plane 1e10 away,
/// whose points' rounding (1e-6) over those edges would be ten times the defects. The plane,
/// with edges of 1e4 there, is flat by both methods and by HK.
#[test]
fn a_far_part_leaves_a_near_one_curved() {
    let ball = sphere(5000);
    let plane = tilted_plane(2e5, DVec3::new(1e10, -0.7e10, 0.3e10));
    let mut p = ball.positions().to_vec();
    p.extend_from_slice(plane.positions());
    let first = ball.vertex_count() as u32;
    let mut faces: Vec<Vec<u32>> = ball.faces().map(|f| f.to_vec()).collect();
    faces.extend(
        plane
            .faces()
            .map(|f| f.iter().map(|&v| v + first).collect()),
    );
    let mesh = Mesh::from_polygons(p, &faces).expect("valid");
    let topo = Topology::build(&mesh);
    let balls = ball.face_count();
    for (curvature, a) in by_method(&mesh, &topo) {
        let seg = a.segment(&topo, 0.0);
        let (near, away) = seg.classes.split_at(balls);
        assert!(near.iter().all(|&c| c == Class::Convex), "{curvature:?}");
        assert!(away.iter().all(|&c| c == Class::Flat), "{curvature:?}");
    }
    let hk = analysis::run(&mesh, &topo, Settings::default())
        .hk
        .classify(0.0, 0.0);
    let (near, away) = hk.split_at(balls);
    assert!(near.iter().all(|&c| c == Class::Convex), "HK near");
    assert!(away.iter().all(|&c| c == Class::Flat), "HK away");
}

/// A part whose edges are 1e−150 of the mesh's extent, beside a unit triangle or a triangle
/// 1e100 across (which calls for the unit-sized copy), has the curvatures, normals and classes
/// it has alone, scaled, by every normal method. The products of two edges had squares that
/// vanished below 1e−77: at 1e−100 its corners' angles were 0 (no MVC or angle-weighted
/// normals, all flat), area-weighted normals (areas are edges squared) vanished, κ(M)'s
/// 1/|CD|³ overflowed below 1e−103, and HK's angles were NaN.
#[test]
fn a_small_part_beside_a_large_one_keeps_its_values() {
    let ball = sphere(500);
    let methods = [
        NormalMethod::Mvc,
        NormalMethod::Area,
        NormalMethod::Angle,
        NormalMethod::Uniform,
    ];
    let cases = [(1e-80, 1.0), (1e-100, 1.0), (1e-150, 1.0), (1.0, 1e100)];
    for ((s, far), normals) in cases.into_iter().flat_map(|x| methods.map(|m| (x, m))) {
        let settings = Settings {
            normals,
            ..Settings::default()
        };
        let alone = analysis::run(&ball, &Topology::build(&ball), settings);
        let mut p: Vec<DVec3> = ball.positions().iter().map(|&q| q * s).collect();
        let first = p.len() as u32;
        p.extend([DVec3::X * 5.0, DVec3::X * 6.0, DVec3::new(5.0, 1.0, 0.0)].map(|q| q * far));
        let mut faces: Vec<Vec<u32>> = ball.faces().map(|f| f.to_vec()).collect();
        faces.push(vec![first, first + 1, first + 2]);
        let mesh = Mesh::from_polygons(p, &faces).expect("valid");
        let topo = Topology::build(&mesh);
        let a = analysis::run(&mesh, &topo, settings);
        let said = |what: &str| format!("{s:e}, {far:e}, {normals:?}: {what}");
        let close = |x: Option<f64>, y: Option<f64>, scale: f64, what: &str| {
            let (x, y) = (x.expect(what) * scale, y.expect(what));
            let near = (x - y).abs() <= 1e-11 * y.abs().max(1.0);
            assert!(near, "{} {x} {y}", said(what));
        };
        for f in 0..ball.face_count() {
            let (k, ka) = (a.face_curvature.get(f), alone.face_curvature.get(f));
            close(k, ka, s, "κ of a face");
        }
        for v in 0..ball.vertex_count() {
            let v = VertexId(v as u32);
            let (n, m) = (a.normals.get(v), alone.normals.get(v).expect("a normal"));
            let n = n.unwrap_or_else(|| panic!("{}", said("no normal")));
            assert!(n.distance(m) < 1e-12, "{}", said(&format!("{v:?}")));
            let (k, ka) = (&a.hk.vertex_gaussian, &alone.hk.vertex_gaussian);
            close(k.get(v.0 as usize), ka.get(v.0 as usize), s * s, "K");
        }
        let ball_topo = Topology::build(&ball);
        let (classes, hk) = (a.segment(&topo, 0.0).classes, a.hk.classify(0.0, 0.0));
        let faces = ball.face_count();
        assert_eq!(
            classes[..faces],
            alone.segment(&ball_topo, 0.0).classes,
            "{}",
            said("classes")
        );
        assert_eq!(
            hk[..faces],
            alone.hk.classify(0.0, 0.0),
            "{}",
            said("HK classes")
        );
        // Alone, MVC's classes of the sphere are all convex (the others' need not be).
        if normals == NormalMethod::Mvc {
            assert!(classes[..faces].iter().all(|&c| c == Class::Convex));
        }
    }
}

/// Two concentric spheres of radii 1.5e308 and half that: two convex patches whose areas are
/// both past f64, and whose shares of the surface are still 4/5 and 1/5.
#[test]
fn patch_shares_past_f64() {
    let m = sphere(500);
    let r = 1.5e308;
    let outer = m.positions().iter().map(|&x| x * r);
    let inner = m.positions().iter().map(|&x| x * (r / 2.0));
    let n = m.vertex_count() as u32;
    let faces: Vec<Vec<u32>> = m
        .faces()
        .map(|f| f.to_vec())
        .chain(m.faces().map(|f| f.iter().map(|&v| v + n).collect()))
        .collect();
    let mesh = Mesh::from_polygons(outer.chain(inner).collect(), &faces).expect("valid");
    let (topo, a, _) = run(&mesh);
    let patches = a.patch_summaries(&a.segment(&topo, 0.0));
    assert_eq!(patches.len(), 2);
    for (p, share) in patches.iter().zip([0.8, 0.2]) {
        assert_eq!(p.class, Class::Convex);
        assert_eq!(p.area, f64::INFINITY);
        assert!((p.share - share).abs() < 1e-12, "{}", p.share);
    }
}

/// A strip 1e150 wide and 4e155 long has an area of 4e305, within f64: the unit-sized copy's
/// areas are scaled back by half the box's side twice, where one factor, `4·half²`, overflowed
/// and made it infinite. One 1 wide and 1e308 long has its area too, 1e308 (its cross
/// product's squares underflow in the copy, which read it as 0, and before that `0 × ∞` as
/// NaN); its faces, of an aspect past their rounding, are degenerate.
#[test]
fn a_long_thin_strip_has_its_area() {
    let strip = |w: f64, l: f64| {
        let p = vec![
            DVec3::ZERO,
            DVec3::new(w, 0.0, 0.0),
            DVec3::new(w, l, 0.0),
            DVec3::new(0.0, l, 0.0),
        ];
        let mesh = Mesh::from_polygons(p, &[[0u32, 1, 2], [0, 2, 3]]).expect("valid");
        let (topo, a, _) = run(&mesh);
        let areas: Vec<f64> = (0..2)
            .map(|f| a.faces.area(meshseg::mesh::FaceId(f)))
            .collect();
        let patches = a.patch_summaries(&a.segment(&topo, 0.0));
        assert_eq!(patches.len(), 1);
        (areas, patches[0].area, a.faces.degenerate_count())
    };
    let (areas, total, degenerate) = strip(1e150, 4e155);
    let close = |x: f64, want: f64| (x - want).abs() <= 1e-12 * want;
    assert!(areas.iter().all(|&x| close(x, 2e305)), "{areas:?}");
    assert!(close(total, 4e305), "{total}");
    assert_eq!(degenerate, 0);
    let (areas, total, degenerate) = strip(1.0, 1e308);
    assert!(areas.iter().all(|&x| close(x, 5e307)), "{areas:?}");
    assert!(close(total, 1e308), "{total}");
    assert_eq!(degenerate, 2);
}

/// A polygon that visits a vertex twice (`0 1 0 2`) is accepted and analysed: its Newell area
/// is zero, so it is degenerate and without a normal; each of its two edges has the face on
/// both sides, whose other vertex is 2 on each, so `C = D` and its curvature is 0 by the
/// `|D − C|` rule; the face is flat.
#[test]
fn polygon_touching_itself() {
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
    let mesh = Mesh::from_polygons(p, &[[0u32, 1, 0, 2]]).expect("three distinct vertices");
    let (topo, a, r) = run(&mesh);
    assert_eq!(r.faces, 1);
    assert_eq!(r.degenerate_faces, 1);
    assert_eq!(a.faces.normal(meshseg::mesh::FaceId(0)), None);
    assert_eq!(topo.edge_count(), 2);
    assert_eq!(a.edges.paper.defined().collect::<Vec<_>>(), vec![0.0; 2]);
    assert_eq!(a.segment(&topo, 0.0).classes, vec![Class::Flat]);
}

/// Progress names every stage in order, and a set cancel flag stops the run.
#[test]
fn progress_and_cancel() {
    let mesh = shapes::generate(Shape::Torus, &GenerateOptions::default());
    let topo = Topology::build(&mesh);
    let seen = Mutex::new(Vec::new());
    let record = |s: Stage| seen.lock().expect("not poisoned").push(s);
    let control = Control {
        cancel: None,
        on_stage: Some(&record),
    };
    analysis::run_with(&mesh, &topo, Settings::default(), &control).expect("not cancelled");
    assert_eq!(*seen.lock().expect("not poisoned"), Stage::ALL);
    let cancel = AtomicBool::new(true);
    let control = Control {
        cancel: Some(&cancel),
        on_stage: None,
    };
    let out = analysis::run_with(&mesh, &topo, Settings::default(), &control);
    assert_eq!(out.err(), Some(Cancelled));
}

/// Random tangles of a few vertices (coincident, collinear, coplanar, at extreme scales) joined
/// by random polygons, repeated and reversed: every method of every stage returns unit normals
/// or none, κ_AB's factors multiply back to it, classes follow the edges' signs, patches cover
/// the faces, and a volume is given for exactly the closed, consistently turned tangles.
#[test]
fn random_tangles() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let (mut fallbacks, mut undefined, mut factored) = (0, 0, 0);
    for _ in 0..300 {
        let n = 3 + (next() % 10) as usize;
        let scale = [1.0, 1e-150, 1e150, 1e-8, 1e8][(next() % 5) as usize];
        let layout = next() % 4;
        let mut p: Vec<DVec3> = Vec::new();
        for _ in 0..n {
            let mut r = || (next() % 2001) as f64 / 1000.0 - 1.0;
            let x = match layout {
                0 => DVec3::new(r().round(), r().round(), r().round()),
                1 => DVec3::new(r(), 0.0, 0.0),
                2 => DVec3::new(r(), r(), 0.0),
                _ => DVec3::new(r(), r(), r()),
            } * scale;
            let copy = !p.is_empty() && next() % 6 == 0;
            p.push(if copy {
                p[next() as usize % p.len()]
            } else {
                x
            });
        }
        let mut faces: Vec<Vec<u32>> = (0..1 + next() % 12)
            .map(|_| {
                let k = [3, 3, 3, 4, 5, 6][(next() % 6) as usize].min(n);
                let mut pool: Vec<u32> = (0..n as u32).collect();
                (0..k)
                    .map(|i| {
                        let j = i + next() as usize % (n - i);
                        pool.swap(i, j);
                        pool[i]
                    })
                    .collect()
            })
            .collect();
        if next() % 3 == 0 {
            faces.push(faces[0].iter().rev().copied().collect());
        }
        let mesh = Mesh::from_polygons(p, &faces).expect("three distinct vertices a face");
        let topo = Topology::build(&mesh);
        for normals in analysis::NormalMethod::ALL {
            for curvature in analysis::CurvatureMethod::ALL {
                let a = analysis::run(&mesh, &topo, Settings { normals, curvature });
                for v in 0..mesh.vertex_count() {
                    if let Some(n) = a.normals.get(VertexId(v as u32)) {
                        assert!((n.length() - 1.0).abs() < 1e-9, "{normals:?}: {n}");
                    }
                }
                let s = &a.sectional;
                for values in [
                    &a.edges.paper,
                    &a.edges.normal,
                    &a.face_curvature,
                    &s.paper.mean,
                    &s.paper.min,
                    &s.paper.max,
                    &s.classic.mean,
                    &a.hk.vertex_gaussian,
                    &a.hk.vertex_mean,
                    &a.hk.face_gaussian,
                    &a.hk.face_mean,
                ] {
                    undefined += values.undefined_count();
                }
                for e in 0..topo.edge_count() {
                    let factors = a.edge_factors(&mesh, &topo, EdgeId(e as u32));
                    if let ((Some(km), Some(cos)), Some(k)) = (factors, a.edges.paper.get(e)) {
                        let off = (km * cos - k).abs();
                        assert!(
                            off <= 4.0 * f64::EPSILON * k.abs(),
                            "{faces:?}: {km} {cos} {k}"
                        );
                        factored += 1;
                    }
                }
                fallbacks += a.normals.fallback_total();
                for tau in [0.0, 0.1, 1e300] {
                    let seg = a.segment(&topo, tau);
                    common::classes_follow_edge_signs(&topo, a.edge_curvature(), &seg);
                    assert!((1..=mesh.face_count()).contains(&seg.patch_count));
                    assert!(
                        seg.patch_of_face
                            .iter()
                            .all(|&p| (p as usize) < seg.patch_count)
                    );
                }
            }
        }
        let r = MeshReport::new(&mesh, &topo, 0, 0);
        let turned = r.closed && r.orientation_consistent;
        assert_eq!(r.signed_volume.is_some(), turned, "{faces:?}");
    }
    // The tangles do reach the fall-backs and the undefined values, and edges with factors.
    assert!(
        fallbacks > 0 && undefined > 0 && factored > 0,
        "{fallbacks} {undefined} {factored}"
    );
}
