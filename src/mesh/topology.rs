//! Connectivity of a polygon mesh: half-edges, undirected edges, and vertex stars, built in
//! linear time from the face lists alone (no geometry).
//!
//! Half-edge `h` is corner `h` of [`Mesh::face_vertices`]: it runs from that corner's vertex to
//! the next corner of the same face, so `origin` and `next` need no storage. Edges group the
//! half-edges that join the same two vertices, in either direction; an edge with one half-edge is
//! a boundary, with three or more it is non-manifold, and with two that run the same way the two
//! faces disagree on orientation.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use super::{EdgeId, FaceId, HalfedgeId, Mesh, VertexId};

/// What kind of edge an [`EdgeId`] is, from how many half-edges it has and their directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeKind {
    /// One face.
    Boundary,
    /// Two faces that traverse it in opposite directions.
    Manifold,
    /// Two faces that traverse it in the same direction (the orientation flips here).
    Inconsistent,
    /// Three or more faces.
    NonManifold,
}

/// The shape of the star of faces around one vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FanKind {
    /// No faces.
    Isolated,
    /// One fan that closes on itself.
    Closed,
    /// One open fan (a boundary vertex): the first outgoing half-edge and the last incoming
    /// one are on the boundary.
    Open,
    /// More than one fan, or an edge of the star that is not manifold.
    NonManifold,
}

/// Half-edge connectivity of a [`Mesh`].
#[derive(Clone, Debug)]
pub struct Topology {
    /// Every face is a triangle, so `next` and `prev` need no face lookup.
    triangles: bool,
    /// Face of each half-edge; empty for a triangle mesh, where it is `h / 3`.
    he_face: Vec<u32>,
    /// Edge of each half-edge. An edge's vertices and a half-edge's twin follow from the edge's
    /// half-edges, so they are not stored (16 bytes an edge).
    he_edge: Vec<u32>,
    /// CSR: the half-edges of edge `e` are `edge_he[edge_he_start[e]..edge_he_start[e + 1]]`.
    edge_he_start: Vec<u32>,
    edge_he: Vec<u32>,
    /// CSR: the half-edges leaving each vertex (one per face corner at the vertex), in
    /// rotational order where the star is one fan.
    vertex_he_start: Vec<u32>,
    vertex_he: Vec<u32>,
    fan_kind: Vec<FanKind>,
    /// The mesh's own face arrays, shared rather than copied.
    face_offsets: Arc<Vec<u32>>,
    face_vertices: Arc<Vec<u32>>,
}

/// No half-edge.
const NONE: u32 = u32::MAX;

/// Counting sort: groups the indices `0..keys.len()` by `keys[i] < buckets`, stable.
/// Returns the bucket starts (length `buckets + 1`) and the grouped indices.
pub(crate) fn bucket_by(keys: &[u32], buckets: usize) -> (Vec<u32>, Vec<u32>) {
    let (start, out) = scatter_by(
        keys,
        buckets,
        |&k| k as usize,
        || AtomicU32::new(0),
        |i, _, slot| slot.store(i as u32, Ordering::Relaxed),
    );
    (start, out.into_iter().map(AtomicU32::into_inner).collect())
}

/// Counting sort of `items` by `bucket(item) < buckets`, stable, storing what `store` writes
/// for item `i` into its slot (atomics, which blocks of items fill in parallel). Returns the
/// bucket starts (length `buckets + 1`) and the slots.
///
/// In parallel over blocks of items, each with its own counts, so the blocks are few: their
/// counts together take no more memory than the items.
pub(crate) fn scatter_by<T: Sync, S: Send + Sync>(
    items: &[T],
    buckets: usize,
    bucket: impl Fn(&T) -> usize + Sync,
    empty: impl Fn() -> S + Sync,
    store: impl Fn(usize, &T, &S) + Sync,
) -> (Vec<u32>, Vec<S>) {
    let blocks = rayon::current_num_threads()
        .min(items.len() / buckets.max(1))
        .max(1);
    let block_len = items.len().div_ceil(blocks).max(1);
    let mut counts: Vec<Vec<u32>> = items
        .par_chunks(block_len)
        .map(|block| {
            let mut c = vec![0u32; buckets];
            for item in block {
                c[bucket(item)] += 1;
            }
            c
        })
        .collect();
    // Turn each block's counts into where its first item of each bucket goes.
    let mut start = vec![0u32; buckets + 1];
    let mut total = 0u32;
    for k in 0..buckets {
        start[k] = total;
        for c in counts.iter_mut() {
            let n = c[k];
            c[k] = total;
            total += n;
        }
    }
    start[buckets] = total;
    let out: Vec<S> = (0..items.len())
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|_| empty())
        .collect();
    items
        .par_chunks(block_len)
        .zip(counts.par_iter_mut())
        .enumerate()
        .for_each(|(b, (block, fill))| {
            let first = b * block_len;
            for (i, item) in block.iter().enumerate() {
                let slot = &mut fill[bucket(item)];
                store(first + i, item, &out[*slot as usize]);
                *slot += 1;
            }
        });
    (start, out)
}

/// Vertices per unit of parallel work in [`Topology::build`].
const CHUNK: usize = 4096;

/// Splits `data`, which holds the CSR groups of vertices `0..n` (`start` has `n + 1` entries),
/// into one slice per [`CHUNK`] of vertices, with each slice's first vertex.
fn chunks_by_vertex<'a, T>(data: &'a mut [T], start: &[u32]) -> Vec<(usize, &'a mut [T])> {
    let n = start.len() - 1;
    let mut out = Vec::with_capacity(n / CHUNK + 1);
    let mut rest = data;
    for first in (0..n).step_by(CHUNK) {
        let last = (first + CHUNK).min(n);
        let (chunk, r) = rest.split_at_mut((start[last] - start[first]) as usize);
        out.push((first, chunk));
        rest = r;
    }
    out
}

/// The edges found among the half-edges of one chunk of lower vertices.
struct ChunkEdges {
    /// Offset of each edge's first half-edge in `halfedges`.
    starts: Vec<u32>,
    /// The chunk's half-edges, edge by edge.
    halfedges: Vec<u32>,
}

impl Topology {
    /// The bytes the topology of `mesh` keeps at the least, before it is built: its arrays of
    /// half-edges and vertices (its edges' count is not known yet).
    pub fn least_bytes(mesh: &Mesh) -> u64 {
        let (v, f, c) = (
            mesh.vertex_count() as u64,
            mesh.face_count() as u64,
            mesh.corner_count() as u64,
        );
        // he_edge, edge_he and vertex_he; he_face where some face is no triangle.
        let per_corner = if c == 3 * f { 12 } else { 16 };
        per_corner * c + (4 + std::mem::size_of::<FanKind>() as u64) * v
    }

    /// Builds the connectivity of `mesh` in time linear in its corners: half-edges are bucketed
    /// by vertex, each vertex gathers those whose lower end it is and sorts them by the upper
    /// end (a small sort), and runs of equal vertex pairs become the edges, already in
    /// `(v0, v1)` order.
    pub fn build(mesh: &Mesh) -> Topology {
        let n_v = mesh.vertex_count();
        let (face_offsets, face_vertices) = mesh.face_arrays();
        let (offsets, fv) = (&face_offsets[..], &face_vertices[..]);
        let n_h = fv.len();
        let triangles = offsets.len() as u64 - 1 == n_h as u64 / 3 && n_h.is_multiple_of(3);

        let mut he_face = if triangles {
            Vec::new()
        } else {
            vec![0u32; n_h]
        };
        he_face
            .par_chunks_mut(1 << 16)
            .enumerate()
            .for_each(|(chunk, out)| {
                let first = chunk << 16;
                let mut f = offsets.partition_point(|&o| o as usize <= first) - 1;
                for (i, slot) in out.iter_mut().enumerate() {
                    while offsets[f + 1] as usize <= first + i {
                        f += 1;
                    }
                    *slot = f as u32;
                }
            });

        let next = |h: usize| -> usize {
            if triangles {
                if h % 3 == 2 { h - 2 } else { h + 1 }
            } else {
                let f = he_face[h] as usize;
                if h + 1 == offsets[f + 1] as usize {
                    offsets[f] as usize
                } else {
                    h + 1
                }
            }
        };
        let prev = |h: usize| -> usize {
            if triangles {
                if h.is_multiple_of(3) { h + 2 } else { h - 1 }
            } else {
                let f = he_face[h] as usize;
                if h == offsets[f] as usize {
                    offsets[f + 1] as usize - 1
                } else {
                    h - 1
                }
            }
        };

        let (vertex_he_start, vertex_he) = bucket_by(fv, n_v);

        // The half-edges whose lower vertex is v are those leaving v toward a higher vertex and
        // those entering v from one, which are the predecessors of the ones leaving v: so each
        // chunk of vertices finds its edges from its own stars, in parallel. Every half-edge
        // belongs to exactly one chunk, so the per-half-edge stores never collide.
        let he_edge: Vec<AtomicU32> = (0..n_h)
            .into_par_iter()
            .with_min_len(1 << 14)
            .map(|_| AtomicU32::new(0))
            .collect();
        let he_twin: Vec<AtomicU32> = (0..n_h)
            .into_par_iter()
            .with_min_len(1 << 14)
            .map(|_| AtomicU32::new(NONE))
            .collect();
        let chunks: Vec<ChunkEdges> = (0..n_v.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (first, last) = (c * CHUNK, ((c + 1) * CHUNK).min(n_v));
                let span = (vertex_he_start[last] - vertex_he_start[first]) as usize;
                let mut out = ChunkEdges {
                    starts: Vec::with_capacity(span / 2 + 1),
                    halfedges: Vec::with_capacity(span),
                };
                // (upper vertex, half-edge) packed in one integer, which sorts faster.
                let mut group: Vec<u64> = Vec::new();
                for v in first..last {
                    group.clear();
                    let star =
                        &vertex_he[vertex_he_start[v] as usize..vertex_he_start[v + 1] as usize];
                    for &h in star {
                        let (b, p) = (fv[next(h as usize)], prev(h as usize));
                        if b as usize > v {
                            group.push(u64::from(b) << 32 | u64::from(h));
                        }
                        if fv[p] as usize > v {
                            group.push(u64::from(fv[p]) << 32 | p as u64);
                        }
                    }
                    group.sort_unstable();
                    let mut i = 0;
                    let upper = |x: u64| (x >> 32) as u32;
                    let half = |x: u64| x as u32;
                    while i < group.len() {
                        let hi = upper(group[i]);
                        let mut j = i + 1;
                        while j < group.len() && upper(group[j]) == hi {
                            j += 1;
                        }
                        out.starts.push(out.halfedges.len() as u32);
                        let (a, b) = (half(group[i]), half(group[j - 1]));
                        if j - i == 2 && fv[a as usize] != fv[b as usize] {
                            he_twin[a as usize].store(b, Ordering::Relaxed);
                            he_twin[b as usize].store(a, Ordering::Relaxed);
                        }
                        out.halfedges.extend(group[i..j].iter().map(|&x| half(x)));
                        i = j;
                    }
                }
                out
            })
            .collect();

        // The chunks' lists are joined, and each half-edge gets its edge's global number in the
        // same pass (a plain store: an atomic add of the chunk's base would cost twice as much).
        let mut edge_base = Vec::with_capacity(chunks.len() + 1);
        let mut he_base = Vec::with_capacity(chunks.len() + 1);
        let (mut e, mut h) = (0usize, 0usize);
        for c in &chunks {
            edge_base.push(e);
            he_base.push(h);
            e += c.starts.len();
            h += c.halfedges.len();
        }
        let n_e = e;
        let mut edge_he_start = vec![0u32; n_e + 1];
        let mut edge_he = vec![0u32; n_h];
        {
            let mut es: &mut [u32] = &mut edge_he_start;
            let mut eh: &mut [u32] = &mut edge_he;
            let mut parts = Vec::with_capacity(chunks.len());
            for (i, c) in chunks.iter().enumerate() {
                let (b, r) = es.split_at_mut(c.starts.len());
                es = r;
                let (d, r) = eh.split_at_mut(c.halfedges.len());
                eh = r;
                parts.push((c, he_base[i] as u32, edge_base[i] as u32, b, d));
            }
            es[0] = n_h as u32;
            parts
                .into_par_iter()
                .for_each(|(c, he_base, edge_base, b, d)| {
                    for (slot, s) in b.iter_mut().zip(&c.starts) {
                        *slot = s + he_base;
                    }
                    d.copy_from_slice(&c.halfedges);
                    // A chunk may have no edges (its vertices' neighbours all lower): no `starts[1..]`.
                    let ends = c.starts.iter().skip(1).copied();
                    let ends = ends.chain([c.halfedges.len() as u32]);
                    for (e, (&start, end)) in (edge_base..).zip(c.starts.iter().zip(ends)) {
                        for &h in &c.halfedges[start as usize..end as usize] {
                            he_edge[h as usize].store(e, Ordering::Relaxed);
                        }
                    }
                });
        }
        drop(chunks);
        let he_edge: Vec<u32> = he_edge.into_iter().map(AtomicU32::into_inner).collect();
        let he_twin: Vec<u32> = he_twin.into_iter().map(AtomicU32::into_inner).collect();

        let mut topo = Topology {
            triangles,
            he_face,
            he_edge,
            edge_he_start,
            edge_he,
            vertex_he_start,
            vertex_he,
            fan_kind: Vec::new(),
            face_offsets,
            face_vertices,
        };
        topo.order_fans(&he_twin);
        topo
    }

    /// Puts each vertex's outgoing half-edges in rotational order and records its fan's kind.
    /// The table of twins is needed only here, so the topology does not keep it.
    fn order_fans(&mut self, twin: &[u32]) {
        let n_v = self.vertex_count();
        let mut ordered = std::mem::take(&mut self.vertex_he);
        let this = &*self;
        let kinds: Vec<Vec<FanKind>> = chunks_by_vertex(&mut ordered, &this.vertex_he_start)
            .into_par_iter()
            .map(|(first, chunk)| {
                let base = this.vertex_he_start[first] as usize;
                let last = (first + CHUNK).min(n_v);
                let mut fan = Vec::new();
                (first..last)
                    .map(|v| {
                        let s = this.vertex_he_start[v] as usize - base;
                        let e = this.vertex_he_start[v + 1] as usize - base;
                        let kind = this.walk_fan(twin, &chunk[s..e], &mut fan);
                        if matches!(kind, FanKind::Closed | FanKind::Open) {
                            for (slot, h) in chunk[s..e].iter_mut().zip(&fan) {
                                *slot = h.0;
                            }
                        }
                        kind
                    })
                    .collect()
            })
            .collect();
        self.vertex_he = ordered;
        self.fan_kind = kinds.into_iter().flatten().collect();
    }

    pub fn vertex_count(&self) -> usize {
        self.vertex_he_start.len() - 1
    }

    pub fn face_count(&self) -> usize {
        self.face_offsets.len() - 1
    }

    pub fn edge_count(&self) -> usize {
        self.edge_he_start.len() - 1
    }

    /// Whether every face is a triangle.
    #[inline]
    pub fn all_triangles(&self) -> bool {
        self.triangles
    }

    pub fn halfedge_count(&self) -> usize {
        self.face_vertices.len()
    }

    /// Vertex the half-edge leaves.
    #[inline]
    pub fn origin(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.face_vertices[h.idx()])
    }

    /// Vertex the half-edge enters.
    #[inline]
    pub fn dest(&self, h: HalfedgeId) -> VertexId {
        self.origin(self.next(h))
    }

    #[inline]
    pub fn face(&self, h: HalfedgeId) -> FaceId {
        if self.triangles {
            FaceId(h.0 / 3)
        } else {
            FaceId(self.he_face[h.idx()])
        }
    }

    #[inline]
    pub fn edge(&self, h: HalfedgeId) -> EdgeId {
        EdgeId(self.he_edge[h.idx()])
    }

    /// Next half-edge of the same face.
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        if self.triangles {
            return HalfedgeId(if h.0 % 3 == 2 { h.0 - 2 } else { h.0 + 1 });
        }
        let f = self.he_face[h.idx()] as usize;
        if h.0 + 1 == self.face_offsets[f + 1] {
            HalfedgeId(self.face_offsets[f])
        } else {
            HalfedgeId(h.0 + 1)
        }
    }

    /// Previous half-edge of the same face.
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        if self.triangles {
            return HalfedgeId(if h.0.is_multiple_of(3) {
                h.0 + 2
            } else {
                h.0 - 1
            });
        }
        let f = self.he_face[h.idx()] as usize;
        if h.0 == self.face_offsets[f] {
            HalfedgeId(self.face_offsets[f + 1] - 1)
        } else {
            HalfedgeId(h.0 - 1)
        }
    }

    /// The opposite half-edge across a manifold edge; `None` on boundary, non-manifold and
    /// inconsistently oriented edges.
    #[inline]
    pub fn twin(&self, h: HalfedgeId) -> Option<HalfedgeId> {
        match *self.edge_halfedges(self.edge(h)) {
            [a, b] if self.face_vertices[a as usize] != self.face_vertices[b as usize] => {
                Some(HalfedgeId(if a == h.0 { b } else { a }))
            }
            _ => None,
        }
    }

    /// The half-edges of the face, in order.
    #[inline]
    pub fn face_halfedges(&self, f: FaceId) -> impl ExactSizeIterator<Item = HalfedgeId> {
        let i = f.idx();
        (self.face_offsets[i]..self.face_offsets[i + 1]).map(HalfedgeId)
    }

    /// The two vertices of an edge, lower index first.
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = HalfedgeId(self.edge_he[self.edge_he_start[e.idx()] as usize]);
        let (a, b) = (self.origin(h), self.dest(h));
        if a.0 < b.0 { [a, b] } else { [b, a] }
    }

    /// All half-edges on the edge (both directions), in increasing order.
    #[inline]
    pub fn edge_halfedges(&self, e: EdgeId) -> &[u32] {
        let i = e.idx();
        &self.edge_he[self.edge_he_start[i] as usize..self.edge_he_start[i + 1] as usize]
    }

    pub fn edge_kind(&self, e: EdgeId) -> EdgeKind {
        match *self.edge_halfedges(e) {
            [_] => EdgeKind::Boundary,
            [a, b] if self.face_vertices[a as usize] != self.face_vertices[b as usize] => {
                EdgeKind::Manifold
            }
            [_, _] => EdgeKind::Inconsistent,
            _ => EdgeKind::NonManifold,
        }
    }

    /// The faces of an edge of exactly two half-edges, in their order, whichever way they run
    /// (a manifold edge, or one where the orientation flips); `None` for a boundary or
    /// non-manifold edge.
    #[inline]
    pub fn two_faces(&self, e: EdgeId) -> Option<[FaceId; 2]> {
        match *self.edge_halfedges(e) {
            [a, b] => Some([self.face(HalfedgeId(a)), self.face(HalfedgeId(b))]),
            _ => None,
        }
    }

    /// The two faces of a manifold edge, in half-edge order; `None` for any other kind.
    #[inline]
    pub fn edge_faces(&self, e: EdgeId) -> Option<[FaceId; 2]> {
        match *self.edge_halfedges(e) {
            [a, b] if self.face_vertices[a as usize] != self.face_vertices[b as usize] => {
                Some([self.face(HalfedgeId(a)), self.face(HalfedgeId(b))])
            }
            _ => None,
        }
    }

    /// The half-edges leaving a vertex, one per face corner at it; in rotational order where
    /// [`Topology::fan_kind`] is `Closed` or `Open`.
    #[inline]
    pub fn vertex_halfedges(&self, v: VertexId) -> &[u32] {
        let i = v.idx();
        &self.vertex_he[self.vertex_he_start[i] as usize..self.vertex_he_start[i + 1] as usize]
    }

    /// The vertices joined to `v` by an edge, each once, into `out` (a buffer the caller
    /// reuses). Read off the ordered star where it is one fan, collected and deduplicated
    /// otherwise.
    pub fn neighbours(&self, v: VertexId, out: &mut Vec<VertexId>) {
        out.clear();
        let (kind, star) = self.fan(v);
        out.extend(star.iter().map(|&h| self.dest(HalfedgeId(h))));
        match kind {
            FanKind::Closed | FanKind::Isolated => {}
            FanKind::Open => {
                if let Some(&last) = star.last() {
                    out.push(self.origin(self.prev(HalfedgeId(last))));
                }
            }
            FanKind::NonManifold => {
                out.extend(star.iter().map(|&h| self.origin(self.prev(HalfedgeId(h)))));
                out.sort_unstable();
                out.dedup();
            }
        }
    }

    /// The kind of the star of faces around `v`.
    #[inline]
    pub fn fan_kind(&self, v: VertexId) -> FanKind {
        self.fan_kind[v.idx()]
    }

    /// The kind of the star around `v` and its outgoing half-edges, one per face, in
    /// rotational order for a single fan (an open one from one boundary edge to the other).
    #[inline]
    pub fn fan(&self, v: VertexId) -> (FanKind, &[u32]) {
        (self.fan_kind[v.idx()], self.vertex_halfedges(v))
    }

    /// Walks the faces around the vertex whose outgoing half-edges are `out`, across manifold
    /// edges (`twin`: the build's table of opposite half-edges, [`NONE`] where there is none),
    /// into `fan`. Bounded by the corner count, so a broken star cannot loop.
    fn walk_fan(&self, twin: &[u32], out: &[u32], fan: &mut Vec<HalfedgeId>) -> FanKind {
        fan.clear();
        let Some(&first) = out.first() else {
            return FanKind::Isolated;
        };
        let first = HalfedgeId(first);
        let k = out.len();
        // Forward first: back at the start is one closed fan, the common case, in k steps.
        let mut h = first;
        loop {
            fan.push(h);
            if fan.len() > k {
                return FanKind::NonManifold;
            }
            match self.rotate(twin, h) {
                Some(n) if n == first => {
                    return if fan.len() == k {
                        FanKind::Closed
                    } else {
                        FanKind::NonManifold
                    };
                }
                Some(n) => h = n,
                None => break,
            }
        }
        // Stopped at an edge it cannot cross: the rest of the fan lies behind `first`, and the
        // fan starts where the walk back stops.
        let ahead = fan.len();
        let mut h = first;
        while let Some(b) = self.rotate_back(twin, h) {
            fan.push(b);
            if fan.len() > k {
                return FanKind::NonManifold;
            }
            h = b;
        }
        fan[ahead..].reverse();
        fan.rotate_left(ahead);
        if fan.len() != k {
            return FanKind::NonManifold;
        }
        // An open fan must end on boundary edges; an edge that stopped the walk for any other
        // reason (non-manifold, orientation flip) makes the star non-manifold.
        let boundary = |h: HalfedgeId| self.edge_kind(self.edge(h)) == EdgeKind::Boundary;
        if boundary(fan[0]) && boundary(self.prev(fan[k - 1])) {
            FanKind::Open
        } else {
            FanKind::NonManifold
        }
    }

    /// The next outgoing half-edge of `origin(h)`, turning one face across the edge before `h`.
    #[inline]
    fn rotate(&self, twin: &[u32], h: HalfedgeId) -> Option<HalfedgeId> {
        let t = twin[self.prev(h).idx()];
        (t != NONE).then_some(HalfedgeId(t))
    }

    /// The inverse of [`Topology::rotate`].
    #[inline]
    fn rotate_back(&self, twin: &[u32], h: HalfedgeId) -> Option<HalfedgeId> {
        let t = twin[h.idx()];
        (t != NONE).then(|| self.next(HalfedgeId(t)))
    }

    /// Connected components of faces joined across any shared edge, and the number of them.
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        self.face_union_find().labels()
    }

    /// The number of [`Topology::face_components`], without labelling the faces.
    pub fn face_component_count(&self) -> usize {
        self.face_union_find().set_count()
    }

    fn face_union_find(&self) -> UnionFind {
        let uf = UnionFind::new(self.face_count());
        (0..self.edge_count())
            .into_par_iter()
            .with_min_len(4096)
            .for_each(|e| {
                let hs = self.edge_halfedges(EdgeId(e as u32));
                let f0 = self.face(HalfedgeId(hs[0])).0;
                for &h in &hs[1..] {
                    uf.union(f0, self.face(HalfedgeId(h)).0);
                }
            });
        uf
    }
}

/// Disjoint sets that threads can join concurrently. A union links the larger root under the
/// smaller, so each set's root is its smallest element whatever order the unions ran in, and
/// the labels come out the same on every run.
pub(crate) struct UnionFind {
    parent: Vec<AtomicU32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32)
                .into_par_iter()
                .with_min_len(1 << 14)
                .map(AtomicU32::new)
                .collect(),
        }
    }

    /// The root of `x`'s set, halving the path on the way. Parents only ever point to smaller
    /// elements of the same set, so a halving that races another write still leaves a valid
    /// (at worst longer) path.
    fn find(&self, mut x: u32) -> u32 {
        loop {
            let p = self.parent[x as usize].load(Ordering::Relaxed);
            if p == x {
                return x;
            }
            let g = self.parent[p as usize].load(Ordering::Relaxed);
            if g != p {
                self.parent[x as usize].store(g, Ordering::Relaxed);
            }
            x = g;
        }
    }

    pub(crate) fn union(&self, a: u32, b: u32) {
        let (mut a, mut b) = (a, b);
        loop {
            (a, b) = (self.find(a), self.find(b));
            if a == b {
                return;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            // Fails only when another thread linked `hi` first; then try again from its root.
            if self.parent[hi as usize]
                .compare_exchange(hi, lo, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
            {
                return;
            }
        }
    }

    /// The number of sets: once the unions are done, a root is exactly an element that is its
    /// own parent.
    pub(crate) fn set_count(&self) -> usize {
        (0..self.parent.len())
            .into_par_iter()
            .with_min_len(1 << 14)
            .filter(|&i| self.parent[i].load(Ordering::Relaxed) == i as u32)
            .count()
    }

    /// A label `0..count` for each element, numbered by first appearance, and the count.
    /// The first element of a set is its root, so the labels number the roots in order.
    pub(crate) fn labels(self) -> (Vec<u32>, usize) {
        let roots: Vec<u32> = (0..self.parent.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| self.find(i))
            .collect();
        let mut rank = vec![0u32; roots.len()];
        let mut count = 0u32;
        for (i, &r) in roots.iter().enumerate() {
            if r == i as u32 {
                rank[i] = count;
                count += 1;
            }
        }
        let labels = roots
            .par_iter()
            .with_min_len(4096)
            .map(|&r| rank[r as usize])
            .collect();
        (labels, count as usize)
    }
}
