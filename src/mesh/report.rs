//! The mesh report: counts that tell a user what kind of mesh they loaded and what of it the
//! analysis cannot define.
//!
//! Input: mesh, topology, the loader's weld count, the degenerate-face count. Output:
//! [`MeshReport`].

use glam::DVec3;
use rayon::prelude::*;

use super::topology::UnionFind;
use super::{EdgeId, EdgeKind, FanKind, Mesh, Topology, UnitFrame, VertexId};

/// Counts describing a loaded mesh.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MeshReport {
    pub vertices: usize,
    pub faces: usize,
    /// Faces per vertex count.
    pub faces_by_arity: std::collections::BTreeMap<usize, usize>,
    pub edges: usize,
    pub boundary_edges: usize,
    /// Edges with three or more faces.
    pub nonmanifold_edges: usize,
    /// Edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: usize,
    /// Vertices whose faces form more than one fan, or that touch a non-manifold edge or one
    /// whose two faces traverse it in the same direction.
    pub nonmanifold_vertices: usize,
    pub isolated_vertices: usize,
    pub degenerate_faces: usize,
    /// Faces whose cyclically repeated vertices were collapsed (`a b b c` read as `a b c`).
    pub collapsed_faces: usize,
    pub welded_vertices: usize,
    /// Faces the loader left out for having fewer than 3 distinct vertices (on request only).
    pub dropped_facets: usize,
    pub components: usize,
    /// `V − E + F` of the surface, counting only the vertices that faces use.
    pub euler_characteristic: i64,
    /// Closed curves the boundary edges form (holes); `None` where the mesh is not manifold,
    /// so that a boundary vertex need not lie on exactly one of them.
    pub boundary_loops: Option<usize>,
    /// The number of handles, summed over the components, from `χ = 2C − 2g − b`; `None` where
    /// the mesh is not manifold. An edge whose faces disagree in orientation makes its vertices
    /// non-manifold, so a non-orientable surface, which has such an edge however its faces
    /// turn, has none either.
    pub genus: Option<usize>,
    /// No edge is traversed twice in the same direction.
    pub orientation_consistent: bool,
    /// No boundary and no non-manifold edge.
    pub closed: bool,
    /// Signed volume, for closed meshes only (negative: the mesh is inside out); `None` also
    /// where it is past f64's range (a mesh over 1e102 across, or under 1e−102).
    pub signed_volume: Option<f64>,
    /// The axis-aligned box of the vertices: the mesh's scale, which curvatures (1/length)
    /// and so a threshold τ depend on.
    pub bounding_box: BoundingBox,
    /// Closed, and enclosing negative volume, whether or not that volume is an f64.
    #[serde(skip)]
    inward: bool,
}

/// The corners of an axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BoundingBox {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl BoundingBox {
    /// The length of the box's diagonal (infinite only where it is past f64's range: the
    /// squares are taken of the sides over the longest, which cannot overflow).
    pub fn diagonal(&self) -> f64 {
        let d: [f64; 3] = std::array::from_fn(|i| self.max[i] - self.min[i]);
        let longest = d[0].max(d[1]).max(d[2]);
        if longest == 0.0 || !longest.is_finite() {
            return longest;
        }
        let [x, y, z] = d.map(|s| s / longest);
        longest * (x * x + y * y + z * z).sqrt()
    }
}

impl MeshReport {
    pub fn new(
        mesh: &Mesh,
        topo: &Topology,
        welded_vertices: usize,
        degenerate_faces: usize,
    ) -> MeshReport {
        let mut arity = std::collections::BTreeMap::new();
        if mesh.corner_count() == 3 * mesh.face_count() {
            arity.insert(3, mesh.face_count());
        } else {
            for f in mesh.faces() {
                *arity.entry(f.len()).or_insert(0usize) += 1;
            }
        }
        let kinds = (0..topo.edge_count())
            .into_par_iter()
            .fold(
                || [0usize; 4],
                |mut c, e| {
                    let k = match topo.edge_kind(EdgeId(e as u32)) {
                        EdgeKind::Boundary => 0,
                        EdgeKind::Manifold => 1,
                        EdgeKind::Inconsistent => 2,
                        EdgeKind::NonManifold => 3,
                    };
                    c[k] += 1;
                    c
                },
            )
            .reduce(|| [0; 4], |a, b| std::array::from_fn(|i| a[i] + b[i]));
        let [nonmanifold_vertices, isolated_vertices, open_vertices] = (0..mesh.vertex_count())
            .into_par_iter()
            .with_min_len(1 << 14)
            .fold(
                || [0usize; 3],
                |mut c, v| {
                    match topo.fan_kind(VertexId(v as u32)) {
                        FanKind::NonManifold => c[0] += 1,
                        FanKind::Isolated => c[1] += 1,
                        FanKind::Open => c[2] += 1,
                        FanKind::Closed => {}
                    }
                    c
                },
            )
            .reduce(|| [0; 3], |a, b| std::array::from_fn(|i| a[i] + b[i]));
        let closed = kinds[0] == 0 && kinds[3] == 0;
        let orientation_consistent = kinds[2] == 0;
        // The volume where it is an f64; past that, the unit-sized copy's sign still says
        // whether the mesh is inside out.
        let (signed_volume, inward) = if closed && orientation_consistent {
            let (world, measured) = volume(mesh);
            let kept = world.is_finite() && (world != 0.0 || measured == 0.0);
            (kept.then_some(world), measured < 0.0)
        } else {
            (None, false)
        };
        let components = topo.face_component_count();
        let euler_characteristic = (mesh.vertex_count() - isolated_vertices) as i64
            - topo.edge_count() as i64
            + mesh.face_count() as i64;
        let manifold = kinds[3] == 0 && nonmanifold_vertices == 0;
        let boundary_loops = manifold.then(|| match kinds[0] {
            0 => 0,
            _ => boundary_loops(mesh, topo, open_vertices),
        });
        // Twice the genus: even and not negative for every manifold mesh; the filter only
        // keeps a value that is not a genus from being reported as one.
        let twice_genus =
            boundary_loops.map(|b| 2 * components as i64 - euler_characteristic - b as i64);
        let genus = twice_genus
            .filter(|g| *g >= 0 && g % 2 == 0)
            .map(|g| (g / 2) as usize);
        MeshReport {
            vertices: mesh.vertex_count(),
            faces: mesh.face_count(),
            faces_by_arity: arity,
            edges: topo.edge_count(),
            boundary_edges: kinds[0],
            nonmanifold_edges: kinds[3],
            inconsistent_edges: kinds[2],
            nonmanifold_vertices,
            isolated_vertices,
            degenerate_faces,
            collapsed_faces: mesh.collapsed_faces(),
            welded_vertices,
            dropped_facets: 0,
            components,
            euler_characteristic,
            boundary_loops,
            genus,
            orientation_consistent,
            closed,
            signed_volume,
            bounding_box: bounding_box(mesh),
            inward,
        }
    }

    /// `true` when the mesh is closed and encloses negative volume: convex and concave swap.
    pub fn inside_out(&self) -> bool {
        self.inward
    }
}

/// The closed curves of boundary edges in a manifold mesh with `open_vertices` boundary
/// vertices: each such vertex has two boundary edges, so the curves are the connected sets of
/// the boundary edges' vertices, and every other vertex is a set of its own.
fn boundary_loops(mesh: &Mesh, topo: &Topology, open_vertices: usize) -> usize {
    let uf = UnionFind::new(mesh.vertex_count());
    (0..topo.edge_count())
        .into_par_iter()
        .with_min_len(4096)
        .for_each(|e| {
            let e = EdgeId(e as u32);
            if topo.edge_kind(e) == EdgeKind::Boundary {
                let [a, b] = topo.edge_vertices(e);
                uf.union(a.0, b.0);
            }
        });
    uf.set_count() - (mesh.vertex_count() - open_vertices)
}

/// The box of the mesh's vertices (all zero for a mesh without any).
fn bounding_box(mesh: &Mesh) -> BoundingBox {
    let (lo, hi) = mesh.bounds();
    if mesh.vertex_count() == 0 {
        return BoundingBox {
            min: [0.0; 3],
            max: [0.0; 3],
        };
    }
    BoundingBox {
        min: lo.to_array(),
        max: hi.to_array(),
    }
}

/// The volume enclosed by a closed, consistently oriented mesh (divergence theorem over a fan
/// triangulation of each face).
pub fn signed_volume(mesh: &Mesh) -> f64 {
    volume(mesh).0
}

/// [`signed_volume`], and the volume as measured: on the analysis's unit-sized copy where it
/// takes one (a volume, a size cubed, leaves f64 from about 1e±102), so that its sign is known
/// even where the volume scaled back is infinite or 0.
fn volume(mesh: &Mesh) -> (f64, f64) {
    match UnitFrame::needed(mesh) {
        None => {
            let v = fan_volume(mesh, mesh.positions());
            (v, v)
        }
        Some(frame) => {
            let v = fan_volume(mesh, &frame.unit_positions(mesh));
            (frame.times_size(v, 3), v)
        }
    }
}

/// The divergence theorem's volume of `mesh`'s faces at positions `pos`, about a vertex of the
/// first face to limit cancellation (vertex 0 may be an isolated one far off: one at 1e8 beside
/// a unit tetrahedron made its volume −3e7).
fn fan_volume(mesh: &Mesh, pos: &[DVec3]) -> f64 {
    let origin = mesh
        .face_vertices()
        .first()
        .map_or(DVec3::ZERO, |&v| pos[v as usize]);
    crate::numeric::ordered_sum(mesh.face_count(), |f| {
        let face = mesh.face(super::FaceId(f as u32));
        let p0 = pos[face[0] as usize] - origin;
        face.windows(2)
            .skip(1)
            .map(|w| p0.dot((pos[w[0] as usize] - origin).cross(pos[w[1] as usize] - origin)))
            .sum::<f64>()
    }) / 6.0
}
