//! Connectivity against hand-counted meshes and a brute-force reference.

use std::collections::{BTreeSet, HashMap};

use glam::DVec3;
use meshseg::mesh::report::MeshReport;
use meshseg::mesh::{EdgeId, EdgeKind, FanKind, HalfedgeId, Mesh, Topology, VertexId};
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
    let mut h = 0u32;
    for face in mesh.faces() {
        for i in 0..face.len() {
            let (a, b) = (face[i], face[(i + 1) % face.len()]);
            pairs.entry((a.min(b), a.max(b))).or_default().push((h, a));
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
        let edges_at_v: Vec<&HalfedgeList> = around.iter().map(|&(_, hs)| hs).collect();
        let boundary = edges_at_v.iter().filter(|hs| hs.len() == 1).count();
        let odd = edges_at_v
            .iter()
            .any(|hs| hs.len() > 2 || (hs.len() == 2 && hs[0].1 == hs[1].1));
        match kind {
            FanKind::Isolated => assert!(edges_at_v.is_empty()),
            FanKind::Closed => assert!(boundary == 0 && !odd),
            FanKind::Open => assert!(boundary == 2 && !odd),
            FanKind::NonManifold => assert!(odd || boundary > 2 || boundary == 0),
        }
        if matches!(kind, FanKind::Closed | FanKind::Open) {
            // Consecutive outgoing half-edges are one face apart.
            for w in star.windows(2) {
                let (a, b) = (HalfedgeId(w[0]), HalfedgeId(w[1]));
                assert_eq!(topo.twin(topo.prev(a)), Some(b));
            }
        }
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
    let flipped = mesh.flipped();
    let r = MeshReport::new(&flipped, &Topology::build(&flipped), 0, 0);
    assert!((r.signed_volume.expect("closed") + 1.0).abs() < 1e-15);
    assert!(r.inside_out());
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
        let faces: Vec<Vec<u32>> = mesh
            .faces()
            .enumerate()
            .filter(|(i, _)| (i * 7919) % 3 != 0)
            .map(|(_, f)| f.to_vec())
            .collect();
        let holes = Mesh::from_polygons(mesh.positions().to_vec(), &faces).expect("valid");
        check_against_brute_force(&holes, &Topology::build(&holes));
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
