//! The polygon mesh: positions and faces, nothing derived. Connectivity lives in
//! [`topology`], measured quantities in [`crate::analysis`].

pub mod report;
pub mod topology;

pub use topology::{EdgeKind, FanKind, Topology};

use std::sync::Arc;

use glam::DVec3;
use rayon::prelude::*;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(pub u32);

        impl $name {
            /// The index into the arrays this id addresses.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
        }
    };
}

id_type!(
    /// A vertex, 0-based in file order (after welding where the format needs it).
    VertexId
);
id_type!(
    /// A face, 0-based in file order; polygons are never split.
    FaceId
);
id_type!(
    /// An undirected edge; edges are numbered in increasing `(v0, v1)` order with `v0 < v1`.
    EdgeId
);
id_type!(
    /// A half-edge: corner `h` of the face list, running from its vertex to the next one of its face.
    HalfedgeId
);

/// A polygon mesh: vertex positions and faces as index lists, stored flat
/// (`face_offsets[f]..face_offsets[f + 1]` indexes `face_vertices`).
///
/// Invariants (kept by every constructor): at least one face, every face has at least three
/// vertices, no two cyclically consecutive vertices of a face are equal, every index is in range,
/// and every coordinate is finite.
///
/// The face arrays are shared (not copied) with the [`Topology`] built from the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<DVec3>,
    face_offsets: Arc<Vec<u32>>,
    face_vertices: Arc<Vec<u32>>,
    /// Faces whose cyclically repeated vertices were collapsed (`a a b c` became `a b c`).
    collapsed_faces: usize,
}

/// What [`MeshError::AllCollapsed`] says of the faces left out.
fn all_left_out(dropped: usize) -> String {
    match dropped {
        1 => "its one face has fewer than 3 distinct vertices, and was left out".into(),
        n => format!("each of its {n} faces has fewer than 3 distinct vertices, and was left out"),
    }
}

/// Why a set of positions and faces is not a [`Mesh`]; the loaders turn this into a
/// [`crate::io::LoadError`] with the file and line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("the mesh has no faces")]
    NoFaces,
    #[error("the mesh has no faces left: {}", all_left_out(*.dropped))]
    AllCollapsed { dropped: usize },
    #[error("face {face} has fewer than 3 distinct vertices")]
    TooFewVertices { face: usize },
    #[error("face {face} refers to vertex {index}, but there are only {count} vertices")]
    IndexOutOfRange {
        face: usize,
        index: u32,
        count: usize,
    },
    #[error("vertex {vertex} has a coordinate that is not a finite number")]
    NonFinite { vertex: usize },
    #[error("the mesh has more than 4294967295 vertices or corners")]
    TooLarge,
    #[error("face offsets must start at 0, never decrease, and end at the index count")]
    BadOffsets,
}

/// The bounding-box centre of a mesh's faces and half its largest side: the frame of a
/// unit-sized copy, whose face vertices lie within ±1/2 of the centre (a vertex no face uses
/// may lie anywhere: one at 1e61 beside a unit tetrahedron rounded the tetrahedron's corners
/// into one). Half, because a mesh from −1e308 to 1e308 has a finite half-size but no finite
/// size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitFrame {
    pub centre: DVec3,
    /// Zero for a mesh whose faces' vertices all coincide.
    pub half: f64,
}

/// 2^`e` exactly, subnormal powers included (`powi` makes 2^−1024 and below 0, as 1/∞).
fn pow2(e: i32) -> f64 {
    if e >= -1022 {
        2f64.powi(e)
    } else {
        2f64.powi(-1022) * 2f64.powi(e + 1022)
    }
}

impl UnitFrame {
    pub fn of(mesh: &Mesh) -> UnitFrame {
        let (lo, hi) = mesh.face_bounds();
        UnitFrame::of_box(lo, hi)
    }

    /// The frame of the box from `lo` to `hi`.
    fn of_box(lo: DVec3, hi: DVec3) -> UnitFrame {
        let size = (hi - lo).max_element();
        let half = if size.is_finite() {
            0.5 * size
        } else {
            (0.5 * hi - 0.5 * lo).max_element()
        };
        UnitFrame {
            centre: 0.5 * lo + 0.5 * hi,
            half,
        }
    }

    /// The frame of `mesh`'s unit-sized copy where its extent is below 1e−60 or above 1e60, so
    /// that squared lengths, and their products, would leave f64's range; `None` otherwise,
    /// and for a mesh whose faces' vertices all coincide. The copy is scaled by a power of two
    /// (short of f64's end), so that its coordinates and every value scaled back are exact,
    /// and it is not moved: its
    /// points keep their distance from the origin in its units, which the rounding of the
    /// file's coordinates, and so the analysis' rounding noise, grows with (centred, a tilted
    /// plane 1e−62 across far from the origin was flat nowhere). On an axis along which the
    /// face vertices differ that distance is at most about 1/ε of their spread, since they are
    /// distinct in f64; on one along which they are all equal (a plane z = c) it is not
    /// bounded, so the copy is moved there by that value, exactly.
    pub fn needed(mesh: &Mesh) -> Option<UnitFrame> {
        let (lo, hi) = mesh.face_bounds();
        let frame = UnitFrame::of_box(lo, hi);
        if frame.half.is_nan() || frame.half <= 0.0 || (0.5e-60..=0.5e60).contains(&frame.half) {
            return None;
        }
        let flat = (hi - lo).cmpeq(DVec3::ZERO);
        // The power of two at or above the half-size, which keeps the copy within ±1/2 of its
        // centre (one below it doubled the copy, and a sphere 3e308 across lost its centroid's
        // sums past f64); the half-size itself where that power is past f64.
        let power = pow2(frame.half.log2().ceil() as i32);
        // log2 rounds to a whole number just above one.
        let power = if power < frame.half {
            2.0 * power
        } else {
            power
        };
        Some(UnitFrame {
            centre: DVec3::select(flat, lo, DVec3::ZERO),
            half: if power.is_finite() { power } else { frame.half },
        })
    }

    /// `(x − centre) / size`, by halves only where the size overflows (halving loses bits of
    /// subnormal coordinates).
    #[inline]
    pub fn to_unit(self, x: DVec3) -> DVec3 {
        let size = 2.0 * self.half;
        if size.is_finite() {
            (x - self.centre) / size
        } else {
            (0.5 * x - 0.5 * self.centre) / self.half
        }
    }

    /// `mesh`'s positions in this frame.
    pub fn unit_positions(self, mesh: &Mesh) -> Vec<DVec3> {
        // A vertex that no face uses, far enough off to leave f64 in the copy, is put at its
        // origin: it takes part in nothing.
        mesh.positions()
            .par_iter()
            .map(|&x| {
                Some(self.to_unit(x))
                    .filter(|u| u.is_finite())
                    .unwrap_or_default()
            })
            .collect()
    }

    /// The world point of a unit-frame one.
    #[inline]
    pub fn to_world(self, u: DVec3) -> DVec3 {
        (2.0 * u) * self.half + self.centre
    }

    /// `x · size^power`, a factor at a time (the product may be finite where `size^power` is
    /// not): a value in 1/length^`power` (a curvature: 1, Gaussian curvature: 2) of the world
    /// in the frame's units, or an area (power 2) of the frame in the world's.
    pub fn times_size(self, x: f64, power: i32) -> f64 {
        (0..power).fold(x, |y, _| (y * self.half) * 2.0)
    }

    /// `x / size^power`, a factor at a time: a value in 1/length^`power` of the frame in the
    /// world's units. By the half-size, as [`UnitFrame::times_size`] does, since `1/size` is
    /// subnormal (short of bits) for a mesh sized by halves.
    pub fn over_size(self, x: f64, power: i32) -> f64 {
        (0..power).fold(x, |y, _| (y * 0.5) / self.half)
    }
}

impl Mesh {
    /// Builds a mesh from positions and flat face lists. Cyclically repeated vertices in a face
    /// (`a a b c`) are collapsed and the faces counted ([`Mesh::collapsed_faces`]); a face left
    /// with fewer than three vertices is an error.
    pub fn from_flat(
        positions: Vec<DVec3>,
        face_offsets: Vec<u32>,
        face_vertices: Vec<u32>,
    ) -> Result<Self, MeshError> {
        Self::from_flat_dropping(positions, face_offsets, face_vertices, false).map(|(m, _)| m)
    }

    /// [`Mesh::from_flat`], where `drop` leaves out a face with fewer than three distinct
    /// vertices instead of failing on it (`f 1 2 2`, which some exporters and scanners write);
    /// returns the mesh and how many faces were left out, the rest numbered without them.
    pub fn from_flat_dropping(
        positions: Vec<DVec3>,
        face_offsets: Vec<u32>,
        face_vertices: Vec<u32>,
        drop: bool,
    ) -> Result<(Self, usize), MeshError> {
        if positions.len() > u32::MAX as usize || face_vertices.len() > u32::MAX as usize {
            return Err(MeshError::TooLarge);
        }
        if let Some(v) = positions.par_iter().position_first(|p| !p.is_finite()) {
            return Err(MeshError::NonFinite { vertex: v });
        }
        if face_offsets.len() < 2 {
            return Err(MeshError::NoFaces);
        }
        if face_offsets[0] != 0
            || face_offsets.par_windows(2).any(|w| w[0] > w[1])
            || face_offsets
                .last()
                .is_some_and(|&l| l as usize != face_vertices.len())
        {
            return Err(MeshError::BadOffsets);
        }
        // Nearly every file's faces are valid as they stand: one parallel check, and the arrays
        // are kept. Only a file with a bad or repeated index takes the slow, ordered pass, which
        // reports the first bad face.
        let count = positions.len();
        let regular = face_offsets
            .par_windows(2)
            .with_min_len(4096)
            .all(|w| is_regular(&face_vertices[w[0] as usize..w[1] as usize], count));
        if regular {
            let mesh = Mesh {
                positions,
                face_offsets: Arc::new(face_offsets),
                face_vertices: Arc::new(face_vertices),
                collapsed_faces: 0,
            };
            return Ok((mesh, 0));
        }
        let mut offsets = Vec::with_capacity(face_offsets.len());
        let mut verts = Vec::with_capacity(face_vertices.len());
        let (mut collapsed_faces, mut dropped) = (0, 0);
        offsets.push(0u32);
        for (face, w) in face_offsets.windows(2).enumerate() {
            let poly = &face_vertices[w[0] as usize..w[1] as usize];
            let start = verts.len();
            for (k, &v) in poly.iter().enumerate() {
                if v as usize >= count {
                    return Err(MeshError::IndexOutOfRange {
                        face,
                        index: v,
                        count,
                    });
                }
                let prev = if k == 0 { None } else { verts.last().copied() };
                if prev != Some(v) {
                    verts.push(v);
                }
            }
            while verts.len() > start + 1 && verts[verts.len() - 1] == verts[start] {
                verts.pop();
            }
            if distinct_count(&verts[start..]) < 3 {
                if !drop {
                    return Err(MeshError::TooFewVertices { face });
                }
                verts.truncate(start);
                dropped += 1;
                continue;
            }
            collapsed_faces += usize::from(verts.len() - start < poly.len());
            offsets.push(verts.len() as u32);
        }
        if offsets.len() < 2 {
            return Err(MeshError::AllCollapsed { dropped });
        }
        let mesh = Mesh {
            positions,
            face_offsets: Arc::new(offsets),
            face_vertices: Arc::new(verts),
            collapsed_faces,
        };
        Ok((mesh, dropped))
    }

    /// Builds a mesh from one index list per face (see [`Mesh::from_flat`]).
    pub fn from_polygons<P: AsRef<[u32]>>(
        positions: Vec<DVec3>,
        faces: &[P],
    ) -> Result<Self, MeshError> {
        let mut offsets = Vec::with_capacity(faces.len() + 1);
        let mut verts = Vec::new();
        offsets.push(0u32);
        for f in faces {
            verts.extend_from_slice(f.as_ref());
            if verts.len() > u32::MAX as usize {
                return Err(MeshError::TooLarge);
            }
            offsets.push(verts.len() as u32);
        }
        Self::from_flat(positions, offsets, verts)
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn face_count(&self) -> usize {
        self.face_offsets.len() - 1
    }

    /// How many faces had cyclically repeated vertices, which were collapsed (a quad `a b b c`
    /// is the triangle `a b c` here): the file's faces, changed, so the report says so.
    pub fn collapsed_faces(&self) -> usize {
        self.collapsed_faces
    }

    /// Number of face corners, which is also the number of half-edges.
    pub fn corner_count(&self) -> usize {
        self.face_vertices.len()
    }

    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// The positions, kept where the faces are let go: for a mesh of other faces over them.
    pub fn into_positions(self) -> Vec<DVec3> {
        self.positions
    }

    /// The lowest and highest coordinates of the vertices on each axis (infinite, the wrong
    /// way round, for a mesh without any).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let none = || (DVec3::INFINITY, DVec3::NEG_INFINITY);
        self.positions
            .par_iter()
            .with_min_len(1 << 14)
            .fold(none, |(lo, hi), &p| (lo.min(p), hi.max(p)))
            .reduce(none, |a, b| (a.0.min(b.0), a.1.max(b.1)))
    }

    /// [`Mesh::bounds`] of the vertices that faces use: what a view frames, where an isolated
    /// vertex far off would shrink the mesh to a few pixels.
    pub fn face_bounds(&self) -> (DVec3, DVec3) {
        let none = || (DVec3::INFINITY, DVec3::NEG_INFINITY);
        self.face_vertices
            .par_iter()
            .with_min_len(1 << 14)
            .fold(none, |(lo, hi), &v| {
                let p = self.positions[v as usize];
                (lo.min(p), hi.max(p))
            })
            .reduce(none, |a, b| (a.0.min(b.0), a.1.max(b.1)))
    }

    /// The largest coordinate of any vertex, in magnitude: a bound on the `reach` of
    /// [`crate::numeric::rounding_noise`] for any of its elements (infinite when it has none).
    pub fn reach(&self) -> f64 {
        let (lo, hi) = self.bounds();
        lo.abs().max(hi.abs()).max_element()
    }

    pub fn position(&self, v: VertexId) -> DVec3 {
        self.positions[v.idx()]
    }

    /// The vertex indices of face `f`, in the file's order.
    #[inline]
    pub fn face(&self, f: FaceId) -> &[u32] {
        let i = f.idx();
        &self.face_vertices[self.face_offsets[i] as usize..self.face_offsets[i + 1] as usize]
    }

    pub fn face_offsets(&self) -> &[u32] {
        &self.face_offsets
    }

    pub fn face_vertices(&self) -> &[u32] {
        &self.face_vertices
    }

    /// All faces in order.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.face_offsets
            .windows(2)
            .map(|w| &self.face_vertices[w[0] as usize..w[1] as usize])
    }

    /// The same mesh with every face's vertex order reversed (outward becomes inward).
    pub fn flipped(&self) -> Mesh {
        let mut fv = self.face_vertices.to_vec();
        for w in self.face_offsets.windows(2) {
            fv[w[0] as usize..w[1] as usize].reverse();
        }
        Mesh {
            positions: self.positions.clone(),
            face_offsets: Arc::clone(&self.face_offsets),
            face_vertices: Arc::new(fv),
            collapsed_faces: self.collapsed_faces,
        }
    }

    /// The shared face arrays (offsets, vertices), for the topology.
    pub(crate) fn face_arrays(&self) -> (Arc<Vec<u32>>, Arc<Vec<u32>>) {
        (
            Arc::clone(&self.face_offsets),
            Arc::clone(&self.face_vertices),
        )
    }
}

/// Whether a face can be kept as it is: every index below `count`, no two cyclically
/// consecutive indices equal, and at least three different ones.
#[inline]
fn is_regular(poly: &[u32], count: usize) -> bool {
    // Nearly every face is a triangle: three comparisons each way, no modulo.
    if let &[a, b, c] = poly {
        return (a.max(b).max(c) as usize) < count && a != b && b != c && c != a;
    }
    let n = poly.len();
    poly.iter().all(|&v| (v as usize) < count)
        && (0..n).all(|i| poly[i] != poly[(i + 1) % n])
        && distinct_count(poly) == 3
}

/// How many different indices `poly` holds, stopping at three (all the callers need).
pub(crate) fn distinct_count(poly: &[u32]) -> usize {
    let mut seen: [u32; 3] = [0; 3];
    let mut n = 0;
    for &v in poly {
        if !seen[..n].contains(&v) {
            seen[n] = v;
            n += 1;
            if n == 3 {
                break;
            }
        }
    }
    n
}
