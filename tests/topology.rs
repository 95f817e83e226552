//! Connectivity against hand-counted meshes and a brute-force reference.

use std::collections::{BTreeSet, HashMap};

use glam::DVec3;
use meshseg::mesh::report::MeshReport;
use meshseg::mesh::{EdgeId, EdgeKind, FaceId, FanKind, HalfedgeId, Mesh, Topology, VertexId};
use meshseg::shapes::{self, GenerateOptions, Shape};

fn cube() -> Mesh {
    let p = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let f = [
        [0u32, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    Mesh::from_polygons(p, &f).expect("valid")
}

/// An edge's half-edges with their origins, as the reference collects them.
type HalfedgeList = Vec<(u32, u32)>;

/// Checks `topo` against sets computed the slow, obvious way.
fn check_against_brute_force(mesh: &Mesh, topo: &Topology) {
    let mut pairs: HashMap<(u32, u32), HalfedgeList> = HashMap::new();
    // Per vertex, its corners: the half-edge leaving it and the vertices it comes from and
    // goes to.
    let mut corners: HashMap<u32, Vec<(u32, u32, u32)>> = HashMap::new();
    let mut h = 0u32;
    let mut face_of = Vec::new();
    for (f, face) in mesh.faces().enumerate() {
        let n = face.len();
        for i in 0..n {
            let (a, b) = (face[i], face[(i + 1) % n]);
            pairs.entry((a.min(b), a.max(b))).or_default().push((h, a));
            corners
                .entry(a)
                .or_default()
                .push((h, face[(i + n - 1) % n], b));
            face_of.push(FaceId(f as u32));
            h += 1;
        }
    }
    assert_eq!(topo.edge_count(), pairs.len());
    let mut previous = None;
    for e in 0..topo.edge_count() {
        let e = EdgeId(e as u32);
        let [v0, v1] = topo.edge_vertices(e);
        assert!(v0 < v1);
        assert!(previous < Some((v0, v1)), "edges in (v0, v1) order");
        previous = Some((v0, v1));
        let expected = &pairs[&(v0.0, v1.0)];
        let got: BTreeSet<u32> = topo.edge_halfedges(e).iter().copied().collect();
        assert_eq!(got, expected.iter().map(|x| x.0).collect::<BTreeSet<_>>());
        let kind = match expected.as_slice() {
            [_] => EdgeKind::Boundary,
            [(_, a), (_, b)] if a != b => EdgeKind::Manifold,
            [_, _] => EdgeKind::Inconsistent,
            _ => EdgeKind::NonManifold,
        };
        assert_eq!(topo.edge_kind(e), kind);
        // The faces across an edge of two half-edges, in their order, and only where they
        // run opposite ways for a manifold edge's.
        let faces: Vec<FaceId> = topo
            .edge_halfedges(e)
            .iter()
            .map(|&h| face_of[h as usize])
            .collect();
        let two = topo.two_faces(e);
        assert_eq!(two.map(Vec::from), (faces.len() == 2).then_some(faces));
        assert_eq!(
            topo.edge_faces(e),
            two.filter(|_| kind == EdgeKind::Manifold)
        );
        for &h in topo.edge_halfedges(e) {
            let h = HalfedgeId(h);
            assert_eq!(topo.edge(h), e);
            let twin = topo.twin(h);
            assert_eq!(twin.is_some(), kind == EdgeKind::Manifold);
            if let Some(t) = twin {
                assert_eq!(
                    (topo.origin(t), topo.dest(t)),
                    (topo.dest(h), topo.origin(h))
                );
            }
        }
    }
    // Per vertex, its neighbours and the half-edge lists of its edges.
    let mut at: HashMap<u32, Vec<(u32, &HalfedgeList)>> = HashMap::new();
    for (&(a, b), hs) in &pairs {
        at.entry(a).or_default().push((b, hs));
        at.entry(b).or_default().push((a, hs));
    }
    let mut nbrs = Vec::new();
    for v in 0..mesh.vertex_count() {
        let v = VertexId(v as u32);
        topo.neighbours(v, &mut nbrs);
        let got: BTreeSet<u32> = nbrs.iter().map(|w| w.0).collect();
        assert_eq!(got.len(), nbrs.len(), "neighbours listed once");
        let around = at.get(&v.0).map_or(&[][..], |x| &x[..]);
        let expected: BTreeSet<u32> = around.iter().map(|&(w, _)| w).collect();
        assert_eq!(got, expected, "neighbours of {v:?}");
        let (kind, star) = topo.fan(v);
        let mine = corners.get(&v.0).map_or(&[][..], |c| &c[..]);
        let star_set: BTreeSet<u32> = star.iter().copied().collect();
        assert_eq!(star.len(), mine.len(), "one half-edge per corner at {v:?}");
        assert_eq!(star_set, mine.iter().map(|c| c.0).collect(), "{v:?}");
        assert_eq!(kind, expected_fan(v.0, mine, &pairs), "{v:?}");
        if matches!(kind, FanKind::Closed | FanKind::Open) {
            // Consecutive outgoing half-edges are one face apart, and a closed fan's last
            // comes round to its first.
            let turn = |a: u32, b: u32| topo.twin(topo.prev(HalfedgeId(a))) == Some(HalfedgeId(b));
            for w in star.windows(2) {
                assert!(turn(w[0], w[1]), "{v:?}");
            }
            if kind == FanKind::Closed {
                assert!(turn(star[star.len() - 1], star[0]), "{v:?}");
            }
        }
    }
}

/// The kind of `v`'s star from its `corners` (half-edge, vertex before, vertex after) alone:
/// the corners joined across manifold edges (two half-edges running opposite ways) fall into
/// groups; one group is a fan, closed without a boundary edge at `v` and open with two; any
/// other edge at `v` (three or more half-edges, or two running the same way) or a second group
/// makes it non-manifold.
fn expected_fan(
    v: u32,
    corners: &[(u32, u32, u32)],
    pairs: &HashMap<(u32, u32), HalfedgeList>,
) -> FanKind {
    if corners.is_empty() {
        return FanKind::Isolated;
    }
    let edge = |w: u32| &pairs[&(v.min(w), v.max(w))];
    let mut boundary = BTreeSet::new();
    for &(_, from, to) in corners {
        for w in [from, to] {
            match edge(w).as_slice() {
                [_] => {
                    boundary.insert(w);
                }
                [(_, a), (_, b)] if a != b => {}
                _ => return FanKind::NonManifold,
            }
        }
    }
    // Groups by a search over corners: a corner going to `w` meets the one coming from `w`.
    let mut group = vec![usize::MAX; corners.len()];
    let mut groups = 0;
    for start in 0..corners.len() {
        if group[start] != usize::MAX {
            continue;
        }
        let mut todo = vec![start];
        group[start] = groups;
        while let Some(c) = todo.pop() {
            let (_, from, to) = corners[c];
            for (k, &(_, f2, t2)) in corners.iter().enumerate() {
                let joined = (t2 == from && !boundary.contains(&from))
                    || (f2 == to && !boundary.contains(&to));
                if joined && group[k] == usize::MAX {
                    group[k] = groups;
                    todo.push(k);
                }
            }
        }
        groups += 1;
    }
    match (groups, boundary.len()) {
        (1, 0) => FanKind::Closed,
        (1, 2) => FanKind::Open,
        _ => FanKind::NonManifold,
    }
}

#[test]
fn cube_of_quads() {
    let mesh = cube();
    let topo = Topology::build(&mesh);
    assert_eq!((topo.edge_count(), topo.halfedge_count()), (12, 24));
    check_against_brute_force(&mesh, &topo);
    for v in 0..8 {
        assert_eq!(topo.fan_kind(VertexId(v)), FanKind::Closed);
    }
    let r = MeshReport::new(&mesh, &topo, 0, 0);
    assert!(r.closed && r.orientation_consistent);
    assert_eq!(
        (r.boundary_edges, r.components, r.faces_by_arity[&4]),
        (0, 1, 6)
    );
    assert!((r.signed_volume.expect("closed") - 1.0).abs() < 1e-15);
    assert_eq!(
        (r.bounding_box.min, r.bounding_box.max),
        ([0.0; 3], [1.0; 3])
    );
    assert_eq!(r.bounding_box.diagonal(), 3f64.sqrt());
    let flipped = mesh.flipped();
    let r = MeshReport::new(&flipped, &Topology::build(&flipped), 0, 0);
    assert!((r.signed_volume.expect("closed") + 1.0).abs() < 1e-15);
    assert!(r.inside_out());
}

/// An isolated vertex far off, listed first, leaves the volume as it is: the unit cube's 1
/// (measured about vertex 0, it came out −1e9, and the cube inside out).
#[test]
fn a_far_isolated_vertex_leaves_the_volume() {
    let mesh = cube();
    let mut positions = vec![DVec3::splat(1e9)];
    positions.extend_from_slice(mesh.positions());
    let faces: Vec<Vec<u32>> = mesh
        .faces()
        .map(|f| f.iter().map(|v| v + 1).collect())
        .collect();
    let stray = Mesh::from_polygons(positions, &faces).expect("valid");
    let r = MeshReport::new(&stray, &Topology::build(&stray), 0, 0);
    assert_eq!(r.isolated_vertices, 1);
    assert!((r.signed_volume.expect("closed") - 1.0).abs() < 1e-15);
    assert!(!r.inside_out());
}

#[test]
fn open_cube_has_a_boundary_loop() {
    let mesh = cube();
    let faces: Vec<Vec<u32>> = mesh.faces().skip(1).map(|f| f.to_vec()).collect();
    let open = Mesh::from_polygons(mesh.positions().to_vec(), &faces).expect("valid");
    let topo = Topology::build(&open);
    check_against_brute_force(&open, &topo);
    let r = MeshReport::new(&open, &topo, 0, 0);
    assert_eq!(r.boundary_edges, 4);
    assert!(!r.closed && r.signed_volume.is_none());
    for v in [0, 1, 2, 3] {
        assert_eq!(topo.fan_kind(VertexId(v)), FanKind::Open);
        assert_eq!(topo.fan(VertexId(v)).1.len(), 2);
    }
}

#[test]
fn non_manifold_edge_and_vertex_and_flipped_face() {
    // Three triangles on edge (0,1), and a fourth face touching vertex 0 alone.
    let p = vec![
        DVec3::ZERO,
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        -DVec3::Y,
        DVec3::new(-1.0, -1.0, 0.0),
        DVec3::new(-1.0, 0.0, -1.0),
    ];
    let f = [[0u32, 1, 2], [1, 0, 3], [0, 1, 4], [0, 5, 6]];
    let mesh = Mesh::from_polygons(p.clone(), &f).expect("valid");
    let topo = Topology::build(&mesh);
    check_against_brute_force(&mesh, &topo);
    let r = MeshReport::new(&mesh, &topo, 0, 0);
    assert_eq!(r.nonmanifold_edges, 1);
    assert_eq!(topo.fan_kind(VertexId(0)), FanKind::NonManifold);
    assert_eq!(r.components, 2);

    // Two triangles sharing an edge in the same direction: orientation flips there.
    let f = [[0u32, 1, 2], [0, 1, 3]];
    let mesh = Mesh::from_polygons(p, &f).expect("valid");
    let topo = Topology::build(&mesh);
    check_against_brute_force(&mesh, &topo);
    let r = MeshReport::new(&mesh, &topo, 0, 0);
    assert_eq!(r.inconsistent_edges, 1);
    assert!(!r.orientation_consistent);
    assert_eq!(r.nonmanifold_vertices, 2);
}

#[test]
fn isolated_vertices_are_counted() {
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::splat(5.0)];
    let mesh = Mesh::from_polygons(p, &[[0u32, 1, 2]]).expect("valid");
    let topo = Topology::build(&mesh);
    assert_eq!(topo.fan_kind(VertexId(3)), FanKind::Isolated);
    let r = MeshReport::new(&mesh, &topo, 0, 0);
    assert_eq!((r.isolated_vertices, r.boundary_edges), (1, 3));
}

/// The topology finds edges in chunks of 4096 vertices by their lower vertex. A chunk may have
/// none: a last chunk of vertices whose neighbours are all lower (a fan of 4097 vertices round
/// vertex 0 leaves vertex 4096 alone in the second chunk), or a run of isolated vertices.
#[test]
fn chunks_without_edges() {
    let n = 4097u32;
    let mut p = vec![DVec3::ZERO];
    p.extend((1..n).map(|i| {
        let a = f64::from(i) * 1e-3;
        DVec3::new(a.cos(), a.sin(), 0.1)
    }));
    let fan: Vec<[u32; 3]> = (1..n - 1).map(|i| [0, i, i + 1]).collect();
    let mesh = Mesh::from_polygons(p, &fan).expect("valid");
    let topo = Topology::build(&mesh);
    assert_eq!(topo.edge_count(), 2 * (n as usize - 1) - 1);
    check_against_brute_force(&mesh, &topo);

    let mut p = vec![DVec3::ZERO; 10_000];
    p[9_998] = DVec3::X;
    p[9_999] = DVec3::Y;
    p[1] = DVec3::Z;
    let mesh = Mesh::from_polygons(p, &[[0u32, 9_998, 9_999], [0, 1, 9_998]]).expect("valid");
    let topo = Topology::build(&mesh);
    assert_eq!(topo.edge_count(), 5);
    check_against_brute_force(&mesh, &topo);
}

/// Boundary loops the slow way: the connected sets of the vertices of edges with one face.
fn boundary_loops_by_search(mesh: &Mesh) -> usize {
    let mut faces_of: HashMap<(u32, u32), usize> = HashMap::new();
    for face in mesh.faces() {
        for i in 0..face.len() {
            let (a, b) = (face[i], face[(i + 1) % face.len()]);
            *faces_of.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    for (&(a, b), _) in faces_of.iter().filter(|(_, n)| **n == 1) {
        next.entry(a).or_default().push(b);
        next.entry(b).or_default().push(a);
    }
    let (mut seen, mut loops) = (BTreeSet::new(), 0);
    for &start in next.keys() {
        if !seen.insert(start) {
            continue;
        }
        loops += 1;
        let mut stack = vec![start];
        while let Some(v) = stack.pop() {
            stack.extend(next[&v].iter().filter(|w| seen.insert(**w)));
        }
    }
    loops
}

/// The report's `(χ, boundary loops, genus)`.
fn surface_of(mesh: &Mesh) -> (i64, Option<usize>, Option<usize>) {
    let r = MeshReport::new(mesh, &Topology::build(mesh), 0, 0);
    (r.euler_characteristic, r.boundary_loops, r.genus)
}

/// `parts` as one mesh, each keeping its own vertices.
fn union_of(parts: &[Mesh]) -> Mesh {
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    for m in parts {
        let base = positions.len() as u32;
        positions.extend_from_slice(m.positions());
        faces.extend(
            m.faces()
                .map(|f| f.iter().map(|v| v + base).collect::<Vec<_>>()),
        );
    }
    Mesh::from_polygons(positions, &faces).expect("valid")
}

// The generated surfaces have the genus and boundary of the surfaces they sample, as
// triangles and as quads; a disjoint union adds up; a connected sum of two tori (a triangle
// cut from each, the holes joined by a tube of three quads) has genus 2.
#[test]
fn genus_and_boundary_loops_of_known_surfaces() {
    let generated = |shape, faces| {
        shapes::generate(
            shape,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        )
    };
    for shape in Shape::ALL {
        let (chi, loops) = match shape {
            Shape::Sphere | Shape::Ellipsoid => (2, 0),
            Shape::Torus => (0, 0),
            Shape::Cylinder => (0, 2),
            Shape::Saddle | Shape::Plane | Shape::Showcase => (1, 1),
        };
        let genus = usize::from(shape == Shape::Torus);
        let mesh = generated(shape, 2000);
        assert_eq!(
            surface_of(&mesh),
            (chi, Some(loops), Some(genus)),
            "{shape}"
        );
        assert_eq!(boundary_loops_by_search(&mesh), loops, "{shape}");
        let quads = shapes::pair_into_quads(mesh.clone());
        assert_eq!(
            surface_of(&quads),
            (chi, Some(loops), Some(genus)),
            "{shape} quads"
        );
    }

    // Holes that share no vertex: each is a loop, and the handle stays.
    let torus = generated(Shape::Torus, 2000);
    let mut cut_at = BTreeSet::new();
    let faces: Vec<Vec<u32>> = torus
        .faces()
        .enumerate()
        .filter(|(i, f)| i % 37 != 0 || !f.iter().all(|v| cut_at.insert(*v)))
        .map(|(_, f)| f.to_vec())
        .collect();
    let holes = Mesh::from_polygons(torus.positions().to_vec(), &faces).expect("valid");
    let cut = (torus.face_count() - faces.len()) as i64;
    assert!(cut > 10, "{cut}");
    assert_eq!(surface_of(&holes), (-cut, Some(cut as usize), Some(1)));

    let torus = generated(Shape::Torus, 800);
    let sphere = generated(Shape::Sphere, 800);
    let union = union_of(&[torus.clone(), sphere, torus.clone()]);
    let r = MeshReport::new(&union, &Topology::build(&union), 0, 0);
    assert_eq!(r.components, 3);
    assert_eq!((r.euler_characteristic, r.genus), (2, Some(2)));

    let pair = union_of(&[torus.clone(), torus.clone()]);
    let n = torus.vertex_count() as u32;
    let [a, b, c] = [0, 1, 2].map(|i| torus.face(FaceId(0))[i]);
    let [d, e, f] = [a + n, b + n, c + n];
    let mut faces: Vec<Vec<u32>> = pair
        .faces()
        .enumerate()
        .filter(|&(i, _)| i != 0 && i != torus.face_count())
        .map(|(_, f)| f.to_vec())
        .collect();
    // Each tube quad runs along a hole's edge the other way from the face beside it.
    faces.extend([vec![a, b, d, e], vec![b, c, f, d], vec![c, a, e, f]]);
    let sum = Mesh::from_polygons(pair.positions().to_vec(), &faces).expect("valid");
    let r = MeshReport::new(&sum, &Topology::build(&sum), 0, 0);
    assert!(r.closed && r.orientation_consistent);
    assert_eq!((r.components, r.euler_characteristic), (1, -2));
    assert_eq!((r.boundary_loops, r.genus), (Some(0), Some(2)));
}

// A cube with two opposite faces removed is a tube: two loops. A Möbius band is not
// orientable, so its faces disagree across one edge and it has no genus.
#[test]
fn tubes_and_mobius_bands() {
    let mesh = cube();
    let faces: Vec<Vec<u32>> = mesh.faces().skip(2).map(|f| f.to_vec()).collect();
    let tube = Mesh::from_polygons(mesh.positions().to_vec(), &faces).expect("valid");
    assert_eq!(surface_of(&tube), (0, Some(2), Some(0)));
    assert_eq!(boundary_loops_by_search(&tube), 2);

    let n = 8;
    let p: Vec<DVec3> = (0..2 * n)
        .map(|i| {
            let t = std::f64::consts::TAU * (i % n) as f64 / n as f64;
            DVec3::new(t.cos(), t.sin(), if i < n { 0.1 } else { -0.1 })
        })
        .collect();
    // Top vertex i is `i`, bottom `n + i`; the last quad joins the ends with a half turn.
    let mut faces: Vec<[u32; 4]> = (0..n - 1).map(|i| [i, n + i, n + i + 1, i + 1]).collect();
    faces.push([n - 1, 2 * n - 1, 0, n]);
    let band = Mesh::from_polygons(p, &faces).expect("valid");
    let r = MeshReport::new(&band, &Topology::build(&band), 0, 0);
    assert!(!r.orientation_consistent);
    assert_eq!(
        (r.euler_characteristic, r.boundary_loops, r.genus),
        (0, None, None)
    );
    assert_eq!(boundary_loops_by_search(&band), 1);
}

// Generated surfaces, and the same with a scattered third of their faces removed (boundaries
// and pinched vertices everywhere), match the brute-force reference. The sizes span one and
// several of the build's parallel chunks of vertices.
#[test]
fn generated_meshes_match_brute_force() {
    for (shape, faces) in Shape::ALL
        .into_iter()
        .zip([3000, 40_000].into_iter().cycle())
    {
        let mesh = shapes::generate(
            shape,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let topo = Topology::build(&mesh);
        check_against_brute_force(&mesh, &topo);
        let pinched = (0..mesh.vertex_count())
            .filter(|&v| topo.fan_kind(VertexId(v as u32)) == FanKind::NonManifold)
            .count();
        assert_eq!(pinched, 0, "{shape}");
        // Holes of one face each, sharing no vertex with one another or with the boundary: the
        // surface stays manifold, with a boundary loop more per hole.
        let loops = MeshReport::new(&mesh, &topo, 0, 0).boundary_loops;
        let mut used: Vec<bool> = (0..mesh.vertex_count())
            .map(|v| topo.fan_kind(VertexId(v as u32)) == FanKind::Open)
            .collect();
        let (mut kept, mut cut) = (Vec::new(), 0);
        for (i, f) in mesh.faces().enumerate() {
            if i % 5 == 0 && f.iter().all(|&v| !used[v as usize]) {
                f.iter().for_each(|&v| used[v as usize] = true);
                cut += 1;
            } else {
                kept.push(f.to_vec());
            }
        }
        assert!(cut > 10, "{shape}: {cut} holes");
        let holes = Mesh::from_polygons(mesh.positions().to_vec(), &kept).expect("valid");
        let topo = Topology::build(&holes);
        check_against_brute_force(&holes, &topo);
        let r = MeshReport::new(&holes, &topo, 0, 0);
        assert_eq!(
            (r.nonmanifold_edges, r.nonmanifold_vertices),
            (0, 0),
            "{shape}"
        );
        assert_eq!(r.boundary_loops, loops.map(|l| l + cut), "{shape}");
        assert_eq!(r.boundary_loops, Some(boundary_loops_by_search(&holes)));
        // Every third face gone pinches vertices on most grids, where loops and genus are then
        // undefined.
        let faces: Vec<Vec<u32>> = mesh
            .faces()
            .enumerate()
            .filter(|(i, _)| (i * 7919) % 3 != 0)
            .map(|(_, f)| f.to_vec())
            .collect();
        let holes = Mesh::from_polygons(mesh.positions().to_vec(), &faces).expect("valid");
        let topo = Topology::build(&holes);
        check_against_brute_force(&holes, &topo);
        let r = MeshReport::new(&holes, &topo, 0, 0);
        let manifold = r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0;
        assert_eq!(r.boundary_loops.is_some(), manifold, "{shape}");
        assert_eq!(r.genus.is_some(), manifold, "{shape}");
        if manifold {
            assert_eq!(r.boundary_loops, Some(boundary_loops_by_search(&holes)));
        }
    }
}

/// Labels numbered by first face, from a breadth-first search that crosses each edge whose
/// faces `cross` lists as joined.
fn search_labels(topo: &Topology, cross: impl Fn(EdgeId) -> Vec<u32>) -> (Vec<u32>, usize) {
    let n = topo.face_count();
    let mut next_to: Vec<Vec<u32>> = vec![Vec::new(); n];
    for e in 0..topo.edge_count() {
        let faces = cross(EdgeId(e as u32));
        for &a in &faces {
            next_to[a as usize].extend(faces.iter().filter(|&&b| b != a));
        }
    }
    let mut label = vec![u32::MAX; n];
    let mut count = 0;
    for start in 0..n {
        if label[start] != u32::MAX {
            continue;
        }
        label[start] = count;
        let mut queue = std::collections::VecDeque::from([start as u32]);
        while let Some(f) = queue.pop_front() {
            for &g in &next_to[f as usize] {
                if label[g as usize] == u32::MAX {
                    label[g as usize] = count;
                    queue.push_back(g);
                }
            }
        }
        count += 1;
    }
    (label, count as usize)
}

// The parallel union-find behind components and patches gives what a plain search gives, on a
// mesh cut into bands (several components) whose noise makes thousands of small patches.
#[test]
fn components_and_patches_match_a_breadth_first_search() {
    let sphere = shapes::generate(
        Shape::Sphere,
        &GenerateOptions {
            faces: 60_000,
            noise: 0.3,
            seed: 3,
            ..Default::default()
        },
    );
    let n = sphere.face_count();
    let faces: Vec<Vec<u32>> = sphere
        .faces()
        .enumerate()
        .filter(|(i, _)| {
            !(n / 3..n / 3 + n / 50).contains(i) && !(2 * n / 3..2 * n / 3 + n / 50).contains(i)
        })
        .map(|(_, f)| f.to_vec())
        .collect();
    let mesh = Mesh::from_polygons(sphere.positions().to_vec(), &faces).expect("valid");
    let topo = Topology::build(&mesh);
    let face_of = |h: u32| topo.face(HalfedgeId(h)).0;

    let components = topo.face_components();
    let expected = search_labels(&topo, |e| {
        topo.edge_halfedges(e).iter().map(|&h| face_of(h)).collect()
    });
    assert_eq!(components, expected);
    assert!(components.1 >= 3, "{} components", components.1);
    assert_eq!(topo.face_component_count(), components.1);

    let analysis = meshseg::analysis::run(&mesh, &topo, Default::default());
    let seg = analysis.segment(&topo, 0.0);
    let expected = search_labels(&topo, |e| match topo.edge_faces(e) {
        Some([a, b]) if seg.classes[a.idx()] == seg.classes[b.idx()] => vec![a.0, b.0],
        _ => Vec::new(),
    });
    assert_eq!((seg.patch_of_face.clone(), seg.patch_count), expected);
    assert!(seg.patch_count > 1000, "{} patches", seg.patch_count);
}

// Everything the parallel stages produce (edge order, fans, normals, curvatures, classes, patch
// labels, the report) is the same bit for bit whatever the number of threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    use meshseg::io::{Format, Loaded};
    use meshseg::pipeline::Document;
    use meshseg::tables;

    let mesh = shapes::generate(
        Shape::Torus,
        &GenerateOptions {
            faces: 50_000,
            jitter: 0.3,
            noise: 0.2,
            seed: 5,
        },
    );
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        pool.install(|| {
            let loaded = Loaded {
                mesh: mesh.clone(),
                format: Format::Obj,
                welded_vertices: 0,
                dropped_facets: 0,
            };
            let doc = Document::from_loaded("t.obj".as_ref(), loaded, Default::default(), 0.01);
            let mut out = Vec::new();
            tables::write_edges_csv(&doc, &mut out).expect("in memory");
            tables::write_faces_csv(&doc, &mut out).expect("in memory");
            tables::write_vertices_csv(&doc, &mut out).expect("in memory");
            let fans: Vec<u32> = (0..mesh.vertex_count())
                .flat_map(|v| doc.topology.vertex_halfedges(VertexId(v as u32)).to_vec())
                .collect();
            (out, fans, doc.segmentation, doc.report)
        })
    };
    let one = run(1);
    assert!(one.2.patch_count > 100, "{} patches", one.2.patch_count);
    for threads in [2, 5] {
        let other = run(threads);
        assert!(one.0 == other.0, "CSV tables differ with {threads} threads");
        assert_eq!(one.1, other.1, "fans differ with {threads} threads");
        assert_eq!(
            one.2, other.2,
            "segmentation differs with {threads} threads"
        );
        assert_eq!(one.3, other.3, "report differs with {threads} threads");
    }
}
