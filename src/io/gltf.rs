//! glTF 2.0 (`.gltf` with embedded or external buffers, and `.glb`). The `gltf` crate parses
//! and validates the document; buffers are loaded here (the crate's `import` feature would pull
//! in image decoding) and accessors (sparse ones included) are read here with checked bounds,
//! so that a malformed file gives an error rather than a panic. Every triangle primitive of the
//! scene is placed by its node's world transform (and each instance's, with
//! `EXT_mesh_gpu_instancing`) and the result welded, since glTF splits vertices at primitive
//! and attribute seams. Quantized positions (`KHR_mesh_quantization`), compressed views
//! (`EXT_meshopt_compression`, `KHR_meshopt_compression`: gltfpack's output) and compressed
//! primitives (`KHR_draco_mesh_compression`) are read; extensions that change only how a
//! surface looks are ignored; any other extension the file requires is an error naming it.

use std::collections::HashSet;
use std::collections::hash_map::{Entry, HashMap};
use std::io::Read as _;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::buffer::Source;
use ::gltf::json::validation::{self, Validate};
use ::gltf::mesh::{Mode, Semantic};
use ::gltf::scene::Transform;
use ::gltf::{Accessor, Document, Gltf, Node};
use base64::Engine;
use glam::{DMat4, DQuat, DVec3};
use rayon::prelude::*;

use super::gltf_draco as draco;
use super::gltf_meshopt as meshopt;
use super::scan::first_bad;
use super::weld::{Welded, weld_exact, weld_facets};
use super::{LoadError, counted, error};
use crate::mesh::Mesh;

/// Returns the mesh and the number of vertices welded.
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, Welded), LoadError> {
    let mut gltf = read_document(bytes).map_err(|e| error(path, None, e))?;
    let buffers = load_buffers(&mut gltf, bytes.starts_with(b"glTF"), path)?;
    let doc = &gltf.document;
    decode_draco_streams(doc, &buffers);
    let placed = placements(doc, path)?;
    // Counted before anything is placed, or any instance read: nodes and instances multiply a
    // primitive (10 000 nodes of a 1M-vertex one are 1e10 vertices from a 12 MB file), and
    // every vertex and corner must be numbered by a u32. A mesh is sized once, not at each of
    // its nodes: 20 000 nodes of a mesh of 20 000 primitives took 46 s to be refused.
    let too_many = || {
        error(
            path,
            None,
            "the scene places more than 4294967295 vertices or face corners",
        )
    };
    let mut sizes: Vec<Option<MeshSize>> = vec![None; doc.meshes().len()];
    let (mut vertices, mut corners, mut pieces) = (0usize, 0usize, 0usize);
    for p in placed.iter().filter(|p| !to_a_point(&p.world)) {
        let size = *sizes[p.mesh.index()].get_or_insert_with(|| mesh_size(&p.mesh, doc, &buffers));
        let copies = p
            .instancing
            .as_ref()
            .map_or(1, |i| i.backed_count(&buffers));
        let add = |sum: usize, n: usize| {
            n.checked_mul(copies)?
                .checked_add(sum)
                .filter(|&s| s <= u32::MAX as usize)
        };
        vertices = add(vertices, size.vertices).ok_or_else(too_many)?;
        corners = add(corners, size.corners).ok_or_else(too_many)?;
        pieces = pieces.saturating_add(size.pieces.saturating_mul(copies));
    }
    // Placed and welded, each vertex takes its position and the weld's 24 bytes besides, each
    // corner its index, and each placed primitive the note of where it came from: where that
    // alone is more than this process can have, the scene is refused before any of it is read
    // (400 nodes of one primitive in a 46 KB file were 1.2e8 vertices, and the weld's
    // allocation aborted the process; 5000 nodes of 5000 primitives in a 404 KB one were 2.5e7
    // notes, which did too).
    let least = (vertices as u64)
        .saturating_mul(48)
        .saturating_add((corners as u64).saturating_mul(4))
        .saturating_add((pieces as u64).saturating_mul(size_of::<TriangleSource>() as u64));
    if let Some((need, free)) = super::short_of_memory(least) {
        let what = format!(
            "the scene places {vertices} vertices and {corners} face corners in {pieces} \
             primitives, which take at least {need} to read, more than the {free} this process \
             can have"
        );
        return Err(error(path, None, what));
    }
    let mut positions = Vec::new();
    let mut triangles: Vec<u32> = Vec::new();
    positions
        .try_reserve_exact(vertices)
        .and_then(|()| triangles.try_reserve_exact(corners))
        .map_err(|_| {
            let what = format!("cannot allocate {vertices} vertices and {corners} corners");
            error(path, None, what)
        })?;
    // A mesh that several nodes place is read once, and kept until its last placement.
    let mut uses = vec![0usize; doc.meshes().len()];
    for p in placed.iter().filter(|p| !to_a_point(&p.world)) {
        uses[p.mesh.index()] += 1;
    }
    let mut kept: Vec<Option<Vec<Option<Primitive>>>> = uses.iter().map(|_| None).collect();
    // Where each placed primitive's triangles start, for messages: a triangle is named in its
    // primitive, its mesh and the node (and instance) that placed it.
    let mut sources: Vec<TriangleSource> = Vec::new();
    // Why a scene of triangles may place none, for its message.
    let (mut uninstanced, mut hidden) = (None, 0usize);
    for Placed {
        mesh,
        node,
        world,
        instancing,
        weights,
    } in &placed
    {
        let m = mesh.index();
        // A transform that takes the mesh to a point (scale 0, the usual way to hide an
        // object) places nothing a viewer shows: its triangles would all collapse. Not read,
        // as it was not counted.
        if to_a_point(world) {
            let drawn =
                |p: ::gltf::Primitive| is_read(p.mode()) && p.get(&Semantic::Positions).is_some();
            if mesh.primitives().any(drawn) {
                match instancing.as_ref().map_or(1, |i| i.backed_count(&buffers)) {
                    0 => {
                        uninstanced.get_or_insert(*node);
                    }
                    n => hidden += n,
                }
            }
            continue;
        }
        // A node's own morph weights make its geometry its own: read for it, and not kept.
        let shared = weights.is_none();
        let cached = if shared { kept[m].take() } else { None };
        let morph = weights.or(mesh.weights()).unwrap_or(&[]);
        let read = match cached {
            Some(read) => read,
            None => mesh
                .primitives()
                .map(|primitive| {
                    Primitive::read(&primitive, morph, doc, &buffers).map_err(|reason| {
                        let what = format!("mesh {m} primitive {}", primitive.index());
                        error(path, None, format!("{what}: {reason}"))
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        // A mesh that adds nothing (no triangles) has its instances left unread.
        let placements = match instancing {
            Some(i) if read.iter().flatten().any(|p| !p.local.is_empty()) => i
                .matrices(&buffers)
                .map_err(|e| error(path, None, format!("node {node}: {e}")))?
                .iter()
                .map(|m| *world * *m)
                .collect(),
            _ => vec![*world],
        };
        let instanced = placements.len() > 1 || instancing.is_some();
        if placements.is_empty() {
            uninstanced.get_or_insert(*node);
        }
        // So is an instance that does.
        let shown: Vec<bool> = placements.iter().map(|p| !to_a_point(p)).collect();
        if read.iter().flatten().any(|p| !p.local.is_empty()) {
            hidden += shown.iter().filter(|s| !**s).count();
        }
        for (k, primitive) in read.iter().enumerate() {
            // An empty primitive (which the schema forbids, but files have) adds nothing.
            let Some(primitive) = primitive.as_ref().filter(|p| !p.local.is_empty()) else {
                continue;
            };
            for (instance, placement) in placements.iter().enumerate() {
                if !shown[instance] {
                    continue;
                }
                sources.push(TriangleSource {
                    first: triangles.len() / 3,
                    vertex: positions.len(),
                    node: *node,
                    mesh: m,
                    primitive: k,
                    instance: instanced.then_some(instance),
                    flattens: flattens(placement),
                    strip: primitive
                        .triangulated
                        .as_ref()
                        .map(|s| (s.fan, s.numbers.clone())),
                });
                // Within u32: the sizes read are those counted above.
                let base = positions.len() as u32;
                extend_mapped(&mut positions, &primitive.local, |&p| {
                    placement.transform_point3(p)
                });
                let start = triangles.len();
                match &primitive.triangulated {
                    None => extend_mapped(&mut triangles, &primitive.indices, |&i| base + i),
                    Some(s) => {
                        triangles.extend(s.triangles.iter().flatten().map(|&i| base + i));
                    }
                }
                // A mirroring transform makes the file's clockwise triangles the front ones
                // (the glTF spec), so they are reversed to keep the front counter-clockwise.
                if unit_determinant(placement) < 0.0 {
                    for t in triangles[start..].chunks_exact_mut(3) {
                        t.swap(1, 2);
                    }
                }
            }
        }
        uses[m] -= 1;
        if uses[m] > 0 && shared {
            kept[m] = Some(read);
        }
    }
    if triangles.is_empty() {
        // A file of meshes that no node places is a library of them, which the spec allows.
        let reason = match (placed.is_empty(), doc.meshes().len()) {
            (true, n @ 1..) => format!(
                "no faces: no node of the glTF scene places a mesh (the file has {})",
                counted(n, "mesh", "meshes")
            ),
            _ if hidden > 0 => format!(
                "no faces: the glTF scene's nodes scale their triangles to a point \
                 ({} hidden so)",
                counted(hidden, "placement", "placements")
            ),
            _ => match (uninstanced, unpositioned(&placed)) {
                (Some(node), _) => format!(
                    "no faces: node {node} places its mesh by EXT_mesh_gpu_instancing with no \
                     instances"
                ),
                // A misspelt name, as likely as not.
                (None, Some((m, p))) => format!(
                    "no faces: mesh {m} primitive {p} has no POSITION attribute, and the spec \
                     has such a primitive passed over"
                ),
                (None, None) => "no faces: the glTF scene has no triangle primitives".to_string(),
            },
        };
        return Err(error(path, None, reason));
    }
    let offsets: Vec<u32> = (0..=triangles.len() as u32 / 3)
        .into_par_iter()
        .map(|f| 3 * f)
        .collect();
    let weld = |c: &mut [u32]| weld_exact(&positions, c);
    let source = |s: &TriangleSource| {
        let instance = s
            .instance
            .map_or(String::new(), |i| format!(", instance {i}"));
        let flattens = match s.flattens {
            true => ", whose transform flattens it: it is singular or nearly so",
            false => "",
        };
        format!(
            "mesh {} primitive {} (node {}{instance}{flattens})",
            s.mesh, s.primitive, s.node
        )
    };
    // Positions are read finite; a node's transform, with its parents', may not be, or may take
    // one past f64.
    if let Some(v) = first_bad(&positions, |p| !p.is_finite()) {
        let s = &sources[sources.partition_point(|s| s.vertex <= v).saturating_sub(1)];
        return Err(error(
            path,
            None,
            format!(
                "vertex {} (0-based) of {} is not finite once placed by its node's transform, \
                 with its parents'{}",
                v - s.vertex,
                source(s),
                if s.instance.is_some() {
                    " and its instance's"
                } else {
                    ""
                }
            ),
        ));
    }
    let unplaced = |f: usize| {
        let s = &sources[sources.partition_point(|s| s.first <= f).saturating_sub(1)];
        let k = f - s.first;
        // A strip's or fan's triangles are numbered as it numbers them, restarts included.
        let (n, corners) = match &s.strip {
            None => (k, String::new()),
            Some((fan, numbers)) => {
                let n = numbers.get(k).map_or(k, |&n| n as usize);
                let corners = match fan {
                    false => format!(", corners {n} to {} of the strip", n + 2),
                    true => format!(", corners 0, {} and {} of the fan", n + 1, n + 2),
                };
                (n, corners)
            }
        };
        format!("triangle {n} (0-based{corners}) of {}", source(s))
    };
    weld_facets(weld, offsets, triangles, drop, path, |_| None, unplaced)
}

/// The first placed triangle primitive (mesh, primitive) that has no positions.
fn unpositioned(placed: &[Placed]) -> Option<(usize, usize)> {
    placed.iter().find_map(|p| {
        p.mesh
            .primitives()
            .find(|k| is_read(k.mode()) && k.get(&Semantic::Positions).is_none())
            .map(|k| (p.mesh.index(), k.index()))
    })
}

/// Where a placed primitive's triangles start among the scene's.
struct TriangleSource {
    first: usize,
    /// Where its vertices start among the scene's.
    vertex: usize,
    node: usize,
    mesh: usize,
    primitive: usize,
    /// Which of the node's instances (`EXT_mesh_gpu_instancing`), where it has them.
    instance: Option<usize>,
    /// Whether its placement is singular, which collapses triangles that are not.
    flattens: bool,
    /// Of a strip (or a fan, `true`): each triangle's number in it.
    strip: Option<(bool, Arc<[u32]>)>,
}

/// A mesh the scene places: by which node, where, and how many times.
struct Placed<'a> {
    mesh: ::gltf::Mesh<'a>,
    node: usize,
    /// The node's world transform.
    world: DMat4,
    instancing: Option<Instancing<'a>>,
    /// The node's own morph weights, which replace its mesh's.
    weights: Option<&'a [f32]>,
}

/// Below this many elements, one thread reads or extends faster than the pool is woken: a
/// scene of 100k small instances spent 2.6 s waking it, twice for each, and one of 80 000
/// small primitives 7 s.
const PARALLEL_FROM: usize = 1 << 14;

/// Appends `f` of each of `items` to `out`, in parallel where there are enough.
fn extend_mapped<T: Sync, U: Send>(
    out: &mut Vec<U>,
    items: &[T],
    f: impl Fn(&T) -> U + Sync + Send,
) {
    if items.len() < PARALLEL_FROM {
        out.extend(items.iter().map(f));
    } else {
        out.par_extend(items.par_iter().map(f));
    }
}

/// Each mesh the default scene places, depth first in the file's order of nodes and children.
fn placements<'a>(doc: &'a Document, path: &Path) -> Result<Vec<Placed<'a>>, LoadError> {
    let mut placed = Vec::new();
    let mut visited = vec![false; doc.nodes().len()];
    // Pushed in reverse, so popped in order.
    let mut stack: Vec<(Node, DMat4)> = roots(doc)
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY))
        .collect();
    while let Some((node, parent)) = stack.pop() {
        // The hierarchy must be a forest; a node seen twice would mean a cycle.
        match visited.get_mut(node.index()) {
            Some(seen) if !*seen => *seen = true,
            _ => continue,
        }
        let world = parent * local_matrix(node.transform());
        if let Some(mesh) = node.mesh() {
            let instancing = Instancing::of(&node, doc)
                .map_err(|e| error(path, None, format!("node {}: {e}", node.index())))?;
            placed.push(Placed {
                mesh,
                node: node.index(),
                // The spec has a skinned mesh placed by its joints alone, its node's transform
                // ignored: read as stored, it is in its bind pose.
                world: if node.skin().is_some() {
                    DMat4::IDENTITY
                } else {
                    world
                },
                instancing,
                weights: node.weights(),
            });
        }
        let children: Vec<Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    Ok(placed)
}

/// A primitive as read, before it is placed.
struct Primitive {
    local: Vec<DVec3>,
    indices: Vec<u32>,
    /// The triangles of a strip or fan (a list's are its indices).
    triangulated: Option<Strip>,
}

impl Primitive {
    /// The primitive's triangles and its positions moved by its morph targets at `weights`;
    /// `None` for a primitive that is not read (points, lines, or no positions).
    fn read(
        primitive: &::gltf::Primitive,
        weights: &[f32],
        doc: &Document,
        buffers: &Buffers,
    ) -> Result<Option<Primitive>, String> {
        let mode = primitive.mode();
        if !is_read(mode) {
            return Ok(None);
        }
        // The spec has a primitive without positions passed over: it has nothing to draw.
        let Some(accessor) = primitive.get(&Semantic::Positions) else {
            return Ok(None);
        };
        let (mut local, indices) = match primitive.extension_value(draco::NAME) {
            Some(ext) => read_draco(ext, mode, &accessor, doc, buffers)?,
            None => {
                let local =
                    read_positions(&accessor, buffers).map_err(at(&accessor, "POSITION"))?;
                let indices = match primitive.indices() {
                    Some(a) => read_indices(&a, buffers).map_err(at(&a, "indices"))?,
                    None => (0..local.len() as u32).collect(),
                };
                (local, indices)
            }
        };
        morph(primitive, weights, &mut local, buffers)?;
        if let Some(k) = first_bad(&indices, |&i| i as usize >= local.len()) {
            let source = match primitive.indices() {
                Some(a) if primitive.extension_value(draco::NAME).is_none() => {
                    format!(" (element {k} of accessor {})", a.index())
                }
                _ => String::new(),
            };
            return Err(format!(
                "index {}{source} is out of range: the primitive has {}",
                indices[k],
                counted(local.len(), "vertex", "vertices")
            ));
        }
        if mode == Mode::Triangles && indices.len() % 3 != 0 {
            return Err(format!(
                "a triangle list of {} corners: not a multiple of 3",
                indices.len()
            ));
        }
        let triangulated = match mode {
            Mode::Triangles => None,
            _ => Some(triangulate(mode, &indices)),
        };
        Ok(Some(Primitive {
            local,
            indices,
            triangulated,
        }))
    }
}

/// Moves `local`, the primitive's positions, by its morph targets at `weights` (missing ones
/// are 0): glTF's default geometry, which a viewer shows before any animation.
fn morph(
    primitive: &::gltf::Primitive,
    weights: &[f32],
    local: &mut [DVec3],
    buffers: &Buffers,
) -> Result<(), String> {
    // Targets that read the same data move by the sum of their weights, read once: thousands
    // of targets of one accessor, or of accessors alike over one view, cost a read each of
    // every vertex (10 000 of 100 000 vertices took 18 s). A sparse accessor is its own.
    let mut moved: Vec<(usize, Accessor, f64)> = Vec::new();
    let mut slot: HashMap<(usize, usize, u32, bool, usize, usize), usize> = HashMap::new();
    for (k, target) in primitive.morph_targets().enumerate() {
        let w = f64::from(weights.get(k).copied().unwrap_or(0.0));
        let Some(accessor) = target.positions().filter(|_| w != 0.0) else {
            continue;
        };
        let data = match (accessor.view(), accessor.sparse()) {
            (Some(view), None) => (
                view.index(),
                accessor.offset(),
                accessor.data_type().as_gl_enum(),
                accessor.normalized(),
                accessor.count(),
                accessor.dimensions().multiplicity(),
            ),
            // No view's index is usize::MAX.
            _ => (usize::MAX, accessor.index(), 0, false, 0, 0),
        };
        match slot.entry(data) {
            Entry::Occupied(i) => moved[*i.get()].2 += w,
            Entry::Vacant(v) => {
                v.insert(moved.len());
                moved.push((k, accessor, w));
            }
        }
    }
    for (k, accessor, w) in moved.into_iter().filter(|m| m.2 != 0.0) {
        let what = format!("morph target {k} POSITION");
        let moves = read_positions(&accessor, buffers).map_err(at(&accessor, &what))?;
        if moves.len() != local.len() {
            return Err(format!(
                "morph target {k} moves {} where the primitive has {}",
                counted(moves.len(), "vertex", "vertices"),
                counted(local.len(), "vertex", "vertices")
            ));
        }
        for (p, d) in local.iter_mut().zip(moves) {
            *p += w * d;
        }
    }
    Ok(())
}

/// Puts the accessor, by its index and what it holds, before a reason it does not read.
fn at(accessor: &Accessor, what: &str) -> impl FnOnce(String) -> String {
    let index = accessor.index();
    move |reason| format!("accessor {index} ({what}): {reason}")
}

/// Whether primitives of `mode` are read: triangles, strips and fans (points and lines have no
/// faces).
fn is_read(mode: Mode) -> bool {
    matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// Whether `m` takes every point to one: its linear part is zero.
fn to_a_point(m: &DMat4) -> bool {
    [m.x_axis, m.y_axis, m.z_axis]
        .iter()
        .all(|c| c.truncate() == DVec3::ZERO)
}

/// The determinant of `m`'s linear part with its columns, or its rows, made unit (whichever is
/// the larger), whatever its scale: a uniform scale of 1e−120 has a determinant of 0 in f64 (a
/// mirroring one −0, whose triangles were left unreversed), and one of 1e190 an infinite one;
/// columns alone lose a parent's scale of 1e±200 over a rotated child, whose column's entries
/// then differ by 1e400, and rows a child's under a rotated parent. Each is a positive multiple
/// of the determinant. NaN where an axis is zero, or `m` is not finite.
fn unit_determinant(m: &DMat4) -> f64 {
    if !m.is_finite() {
        return f64::NAN;
    }
    let unit = |c: DVec3| {
        // Scaled first, so that its length neither overflows nor underflows.
        let c = c / c.abs().max_element();
        c / c.length()
    };
    let det = |a: glam::DMat3| unit(a.x_axis).dot(unit(a.y_axis).cross(unit(a.z_axis)));
    let linear = glam::DMat3::from_mat4(*m);
    let (columns, rows) = (det(linear), det(linear.transpose()));
    if rows.abs() > columns.abs() {
        rows
    } else {
        columns
    }
}

/// Whether `m` is singular, flattening what it places (one past f64's range is named as such,
/// not as singular).
fn flattens(m: &DMat4) -> bool {
    let det = unit_determinant(m);
    m.is_finite() && (det.is_nan() || det.abs() <= 1e-12)
}

/// What a mesh adds to the scene at each placement: its vertices and corners, and how many of
/// its primitives add any.
#[derive(Clone, Copy)]
struct MeshSize {
    vertices: usize,
    corners: usize,
    pieces: usize,
}

fn mesh_size(mesh: &::gltf::Mesh, doc: &Document, buffers: &Buffers) -> MeshSize {
    mesh.primitives()
        .map(|p| primitive_size(&p, doc, buffers))
        .fold(
            MeshSize {
                vertices: 0,
                corners: 0,
                pieces: 0,
            },
            |s, (v, c)| MeshSize {
                vertices: s.vertices.saturating_add(v),
                corners: s.corners.saturating_add(c),
                pieces: s.pieces + usize::from(v > 0),
            },
        )
}

/// The vertices and face corners a primitive adds each time it is placed, as its accessors
/// say (or its Draco stream, decoded by then): what reading it gives, or `(0, 0)` for one
/// that is not read or does not read (the reading names what is wrong).
fn primitive_size(
    primitive: &::gltf::Primitive,
    doc: &Document,
    buffers: &Buffers,
) -> (usize, usize) {
    let mode = primitive.mode();
    if !is_read(mode) {
        return (0, 0);
    }
    if let Some(ext) = primitive.extension_value(draco::NAME) {
        // Only a triangle list's stream is read (another mode is an error then): not decoded.
        if mode != Mode::Triangles {
            return (0, 0);
        }
        return draco::Compressed::parse(ext)
            .and_then(|c| buffers.draco(doc, c.buffer_view))
            .map_or((0, 0), |m| {
                (m.num_points(), m.num_faces().saturating_mul(3))
            });
    }
    let backed = |a: Option<Accessor>| a.and_then(|a| buffers.backed_count(&a).ok());
    let Some(vertices) = backed(primitive.get(&Semantic::Positions)) else {
        return (0, 0);
    };
    let n = match primitive.indices() {
        Some(a) => match backed(Some(a)) {
            Some(n) => n,
            None => return (0, 0),
        },
        None => vertices,
    };
    let corners = match mode {
        Mode::Triangles => n,
        _ => n.saturating_sub(2).saturating_mul(3),
    };
    (vertices, corners)
}

/// Decodes, side by side, the Draco streams of the triangle primitives that nodes place (a
/// stream's format is sequential, so a scene's streams are what can run in parallel). Each
/// result, an error included, waits in `buffers` for its primitive.
fn decode_draco_streams(doc: &Document, buffers: &Buffers) {
    // Each mesh once, however many nodes place it.
    let mut placed = vec![false; doc.meshes().len()];
    for m in doc.nodes().filter_map(|n| n.mesh()) {
        placed[m.index()] = true;
    }
    let mut views: Vec<usize> = doc
        .meshes()
        .filter(|m| placed[m.index()])
        .flat_map(|m| m.primitives())
        .filter(|p| matches!(p.mode(), Mode::Triangles))
        .filter_map(|p| draco::Compressed::parse(p.extension_value(draco::NAME)?).ok())
        .map(|c| c.buffer_view)
        .collect();
    views.sort_unstable();
    views.dedup();
    if views.len() > 1 {
        views.par_iter().for_each(|&v| {
            // Only the cache is wanted here.
            let _ = buffers.draco(doc, v);
        });
    }
}

/// Parses and validates the document. `gltf-json`'s validation indexes the accessor array with
/// a primitive's POSITION index before checking it, so that index is checked here first; it
/// refuses every required extension it does not know, so those are checked here instead; it
/// requires data of every accessor, which a Draco primitive's accessors leave to the stream;
/// and it requires POSITION's bounds, which the spec does too but nothing here reads, and
/// exporters leave out (other readers read such files).
fn read_document(bytes: &[u8]) -> Result<Gltf, String> {
    let invalid = |e: ::gltf::Error| match e {
        ::gltf::Error::Validation(found) => {
            let found: Vec<String> = found.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            format!("invalid glTF: {}", found.join("; "))
        }
        e => format!("invalid glTF: {e}"),
    };
    let (mut root, blob) = match bytes.strip_prefix(b"glTF") {
        Some(_) => {
            let (json, bin) = glb_chunks(bytes)?;
            // A byte order mark, which JSON readers may pass over, as a `.gltf`'s is.
            let json = json.strip_prefix(b"\xef\xbb\xbf").unwrap_or(json);
            (from_json(json, invalid)?, bin.map(<[u8]>::to_vec))
        }
        None => (from_json(bytes, invalid)?, None),
    };
    check_version(&root.asset)?;
    check_required(&root.extensions_required)?;
    root.extensions_required.clear();
    let accessors = root.accessors.len();
    // A set: every Missing error of the validation is looked up in it.
    let mut draco_accessors = HashSet::new();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let mut attributes = primitive.attributes.iter();
            if let Some((name, a)) = attributes.find(|(_, a)| a.value() >= accessors) {
                let name = match name {
                    ::gltf::json::validation::Checked::Valid(s) => {
                        format!("attribute {}", s.to_string())
                    }
                    ::gltf::json::validation::Checked::Invalid => "an attribute".to_string(),
                };
                return Err(format!(
                    "invalid glTF: mesh {m} primitive {p}: {name} refers to accessor {}, but \
                     the file has {}",
                    a.value(),
                    counted(accessors, "accessor", "accessors")
                ));
            }
            if primitive
                .extensions
                .as_ref()
                .is_some_and(|e| e.others.contains_key(draco::NAME))
            {
                let used = primitive.attributes.values().chain(&primitive.indices);
                draco_accessors
                    .extend(used.map(|a| format!("accessors[{}].bufferView", a.value())));
            }
        }
    }
    let mut found = Vec::new();
    root.validate(&root, ::gltf::json::Path::new, &mut |path, e| {
        found.push((path(), e))
    });
    // Also what nothing here reads: POSITION's bounds, an attribute of a name the crate does
    // not know (an application's, `_BATCHID`, which the spec allows), the animations; and
    // POSITION itself, since the spec has a primitive without it passed over.
    let bounds = [
        "[\"POSITION\"].min",
        "[\"POSITION\"].max",
        ".attributes[\"POSITION\"]",
    ];
    let unknown = |p: &str| p.contains(".attributes[\"<invalid semantic name>\"]");
    found.retain(|(path, e)| {
        let p = path.as_str();
        let unread = match e {
            validation::Error::Missing => {
                draco_accessors.contains(&path.0) || bounds.iter().any(|b| p.ends_with(b))
            }
            _ => false,
        };
        !unread && !p.starts_with("animations[")
    });
    // An unknown name is a hint beside another fault (`POSITON` beside no POSITION).
    if found.iter().all(|(p, _)| unknown(p.as_str())) {
        found.clear();
    }
    if !found.is_empty() {
        return Err(invalid(::gltf::Error::Validation(found)));
    }
    let document = Document::from_json_without_validation(root);
    Ok(Gltf { document, blob })
}

/// Refuses an asset of a glTF version other than 2, or one that needs more than 2.0: the
/// spec has a reader check `minVersion` where there is one, else the major `version`.
fn check_version(asset: &::gltf::json::Asset) -> Result<(), String> {
    // `major.minor`, as the schema has it; "2" and "2.0.0" are read as 2.0 too.
    let parse = |v: &str| {
        let mut parts = v.trim().split('.');
        let major = parts.next()?.parse::<u64>().ok()?;
        let minor = parts.next().map_or(Some(0), |m| m.parse::<u64>().ok())?;
        Some((major, minor))
    };
    match &asset.min_version {
        Some(min) => match parse(min) {
            Some(needs) if needs <= (2, 0) => Ok(()),
            _ => Err(format!(
                "the glTF asset needs glTF {min} (its minVersion), and meshseg reads 2.0"
            )),
        },
        None => match parse(&asset.version) {
            Some((2, _)) => Ok(()),
            _ => Err(format!(
                "the glTF asset is of version {}, and meshseg reads 2.0",
                asset.version
            )),
        },
    }
}

/// Parses the JSON of a glTF. Where `gltf-json` refuses what the spec allows, a scene without
/// `nodes` (Blender writes such scenes), `extras` of a type other than an object, or an
/// animation channel aimed past the nodes, the JSON is mended and parsed again. If that fails too, its error is the one named, without the line and
/// column, which are the mended text's (unless the file's own error says the same, where it
/// is). The JSON is parsed as JSON alone: the crate's own reader takes a text that starts
/// with `glTF` for a GLB, so a GLB's JSON chunk of such bytes was read as a GLB inside it (and
/// its length field, unchecked, overflowed).
fn from_json(
    json: &[u8],
    invalid: impl Fn(::gltf::Error) -> String,
) -> Result<::gltf::json::Root, String> {
    let parse = |text: &[u8]| {
        ::gltf::json::deserialize::from_slice(text).map_err(::gltf::Error::Deserialize)
    };
    let first = match parse(json) {
        Ok(root) => return Ok(root),
        Err(e) => e,
    };
    let mut value: serde_json::Value = match serde_json::from_slice(json) {
        Ok(value) => value,
        Err(_) => return Err(invalid(first)),
    };
    let mended = mend(&mut value);
    if mended == Mended::Nothing {
        return Err(invalid(first));
    }
    let text = serde_json::to_vec(&value).map_err(|e| format!("invalid glTF: {e}"))?;
    let unplaced = |e: &::gltf::json::Error| {
        let at = format!(" at line {} column {}", e.line(), e.column());
        let text = e.to_string();
        text.strip_suffix(&at).unwrap_or(&text).to_string()
    };
    parse(&text).map_err(|e| match (e, first) {
        // The same fault as the file's first: named where the file has it (unless that was
        // in the animations taken away, and this one of the same words is another).
        (::gltf::Error::Deserialize(e), ::gltf::Error::Deserialize(f))
            if unplaced(&e) == unplaced(&f) && mended != Mended::Animations =>
        {
            invalid(::gltf::Error::Deserialize(f))
        }
        (::gltf::Error::Deserialize(e), _) => format!("invalid glTF: {}", unplaced(&e)),
        (e, _) => invalid(e),
    })
}

/// What [`mend`] changed.
#[derive(PartialEq)]
enum Mended {
    Nothing,
    /// Only added to, or took away what has no fault of the file's (`extras` the crate
    /// refuses, animations it reads).
    Added,
    /// Took away animations with a fault, which may have been the file's first.
    Animations,
}

/// Gives each scene without `nodes` an empty list, takes away every `extras` that is not an
/// object, and the animations, which nothing here reads and whose channels an extension may
/// aim past the nodes (a `KHR_animation_pointer` channel has no `node`, which the crate
/// requires).
fn mend(root: &mut serde_json::Value) -> Mended {
    use serde_json::Value;
    let mut changed = Mended::Nothing;
    if let Some(Value::Array(scenes)) = root.get_mut("scenes") {
        for scene in scenes.iter_mut().filter_map(Value::as_object_mut) {
            if !scene.contains_key("nodes") {
                scene.insert("nodes".into(), Value::Array(Vec::new()));
                changed = Mended::Added;
            }
        }
    }
    let mut stack = vec![&mut *root];
    while let Some(value) = stack.pop() {
        match value {
            Value::Object(map) => {
                if map.get("extras").is_some_and(|x| !x.is_object()) {
                    map.remove("extras");
                    changed = Mended::Added;
                }
                stack.extend(map.values_mut());
            }
            Value::Array(items) => stack.extend(items.iter_mut()),
            _ => {}
        }
    }
    if let Some(animations) = root.as_object_mut().and_then(|r| r.remove("animations")) {
        // Where they read without a fault, the file's first was elsewhere, and keeps its place.
        let faulty = serde_json::from_value::<Vec<::gltf::json::Animation>>(animations).is_err();
        changed = match faulty {
            true => Mended::Animations,
            false => Mended::Added,
        };
    }
    changed
}

/// The JSON and BIN chunks of a GLB, read here because the crate refuses chunks of other
/// types, which the spec has readers pass over.
fn glb_chunks(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .and_then(|w| <[u8; 4]>::try_from(w).ok())
            .map(u32::from_le_bytes)
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!(
            "invalid glTF: the GLB header takes 12 bytes, but the file has {}",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!("invalid glTF: GLB version {version}, not 2"));
    }
    let length = length as usize;
    if length < 12 {
        return Err(format!(
            "invalid glTF: the GLB header declares a length of {length} bytes, less than the \
             header's own 12"
        ));
    }
    if length > bytes.len() {
        return Err(format!(
            "invalid glTF: the GLB header declares a length of {length} bytes, but the file has \
             {}",
            bytes.len()
        ));
    }
    let (mut at, mut json, mut bin) = (12, None, None);
    for index in 0.. {
        // Past the declared length, only the JSON chunk and the BIN chunk after it are read,
        // as the crate reads them: some writers counted too few bytes. Anything else there is
        // bytes after the file, which are left.
        let past = at >= length;
        if at >= bytes.len() || past && index > 1 {
            break;
        }
        let size = word(at).map(|n| n as usize);
        let chunk = size.and_then(|n| bytes.get(at + 8..(at + 8).checked_add(n)?));
        let (Some(kind), Some(chunk)) = (bytes.get(at + 4..at + 8), chunk) else {
            if past && json.is_some() {
                break;
            }
            return Err(match size.filter(|_| at + 8 <= bytes.len()) {
                Some(n) => format!(
                    "invalid glTF: the GLB chunk at byte {at} declares {n} bytes, past the end \
                     of the file at byte {}",
                    bytes.len()
                ),
                None => format!(
                    "invalid glTF: the GLB chunk at byte {at} is cut off by the end of the file"
                ),
            });
        };
        match (kind, json) {
            (b"JSON", None) => json = Some(chunk),
            (_, None) => {
                return Err(format!(
                    "invalid glTF: the GLB's first chunk is '{}', not JSON",
                    String::from_utf8_lossy(kind)
                ));
            }
            (b"BIN\0", Some(_)) if bin.is_none() => bin = Some(chunk),
            _ if past => break,
            _ => {}
        }
        at += 8 + chunk.len();
    }
    match json {
        Some(json) => Ok((json, bin)),
        None => Err("invalid glTF: the GLB has no JSON chunk".to_string()),
    }
}

/// Extensions this reader implements.
const READ: [&str; 5] = [
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "EXT_mesh_gpu_instancing",
    draco::NAME,
];

/// Prefixes of extensions that change only how a surface looks, or how it moves in an
/// animation (which is not read), not where it is at rest.
const LOOKS_ONLY: [&str; 8] = [
    "KHR_animation_pointer",
    "KHR_materials_",
    "KHR_texture_",
    "EXT_texture_",
    "MSFT_texture_",
    "KHR_lights_",
    "EXT_lights_",
    "KHR_xmp",
];

/// An error for a required extension this reader can neither read nor ignore.
fn check_required(required: &[String]) -> Result<(), String> {
    let unknown: Vec<&str> = required
        .iter()
        .map(String::as_str)
        .filter(|e| !READ.contains(e) && !LOOKS_ONLY.iter().any(|p| e.starts_with(p)))
        .collect();
    match unknown.as_slice() {
        [] => Ok(()),
        [one] => Err(format!(
            "the file requires the extension {one}, which meshseg does not read"
        )),
        _ => Err(format!(
            "the file requires the extensions {}, which meshseg does not read",
            unknown.join(", ")
        )),
    }
}

/// The attributes of `EXT_mesh_gpu_instancing` that place instances, in [`Instancing`]'s order.
const INSTANCING: [&str; 3] = ["TRANSLATION", "ROTATION", "SCALE"];

/// A node's `EXT_mesh_gpu_instancing`: translation, rotation and scale accessors, each
/// optional, of one count, which the document gives without reading them.
struct Instancing<'a> {
    count: usize,
    /// Translation, rotation, scale.
    attributes: [Option<Accessor<'a>>; 3],
}

impl<'a> Instancing<'a> {
    /// `None` for a node without the extension.
    fn of(node: &Node, doc: &'a Document) -> Result<Option<Instancing<'a>>, String> {
        let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
            return Ok(None);
        };
        let accessor = |name: &str| -> Result<Option<Accessor<'a>>, String> {
            let Some(index) = ext.get("attributes").and_then(|a| a.get(name)) else {
                return Ok(None);
            };
            index
                .as_u64()
                .and_then(|i| doc.accessors().nth(usize::try_from(i).ok()?))
                .map(Some)
                .ok_or_else(|| format!("EXT_mesh_gpu_instancing: {name}: no such accessor"))
        };
        let [t, r, s] = INSTANCING;
        let attributes = [accessor(t)?, accessor(r)?, accessor(s)?];
        let counts: Vec<usize> = attributes.iter().flatten().map(Accessor::count).collect();
        let Some(&count) = counts.first() else {
            return Err("EXT_mesh_gpu_instancing has no TRANSLATION, ROTATION or SCALE".into());
        };
        if counts.iter().any(|&c| c != count) {
            return Err("EXT_mesh_gpu_instancing: its attributes have different counts".into());
        }
        Ok(Some(Instancing { count, attributes }))
    }

    /// The instances that reading gives at most: the count, or 0 where an attribute's data is
    /// too short for it (reading then names the attribute).
    fn backed_count(&self, buffers: &Buffers) -> usize {
        self.attributes
            .iter()
            .flatten()
            .map(|a| buffers.backed_count(a).unwrap_or(0))
            .min()
            .unwrap_or(0)
    }

    /// The instances' transforms, relative to the node.
    fn matrices(&self, buffers: &Buffers) -> Result<Vec<DMat4>, String> {
        let read = |k: usize, n: usize| -> Result<Option<Vec<[f64; 4]>>, String> {
            let Some(a) = &self.attributes[k] else {
                return Ok(None);
            };
            let v = read_vectors(a, buffers, n, |v| {
                std::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0))
            })
            .map_err(at(a, INSTANCING[k]));
            match v {
                Ok(v) if v.len() == self.count => Ok(Some(v)),
                Ok(_) => Err("its attributes have different counts".into()),
                Err(e) => Err(e),
            }
            .map_err(|e| format!("EXT_mesh_gpu_instancing: {e}"))
        };
        let (t, r, s) = (read(0, 3)?, read(1, 4)?, read(2, 3)?);
        let vec3 = |v: &[f64]| DVec3::new(v[0], v[1], v[2]);
        Ok((0..self.count)
            .map(|i| {
                let scale = s.as_ref().map_or(DVec3::ONE, |s| vec3(&s[i]));
                let rotation = r
                    .as_ref()
                    .map_or(DQuat::IDENTITY, |r| DQuat::from_array(r[i]));
                let translation = t.as_ref().map_or(DVec3::ZERO, |t| vec3(&t[i]));
                DMat4::from_scale_rotation_translation(scale, unit(rotation), translation)
            })
            .collect())
    }
}

/// The nodes to start from: the default scene's, else scene 0's, else every node that is no
/// other node's child.
fn roots(doc: &Document) -> Vec<Node<'_>> {
    if let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) {
        return scene.nodes().collect();
    }
    let mut is_child = vec![false; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            if let Some(flag) = is_child.get_mut(c.index()) {
                *flag = true;
            }
        }
    }
    doc.nodes()
        .filter(|n| !is_child.get(n.index()).copied().unwrap_or(false))
        .collect()
}

/// A node's local transform in f64 (the crate's own `matrix()` composes in f32).
fn local_matrix(t: Transform) -> DMat4 {
    match t {
        Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => DMat4::from_scale_rotation_translation(
            DVec3::from_array(scale.map(f64::from)),
            unit(DQuat::from_array(rotation.map(f64::from))),
            DVec3::from_array(translation.map(f64::from)),
        ),
    }
}

/// A rotation's quaternion made unit (files round them), or none for a zero one.
fn unit(q: DQuat) -> DQuat {
    if q.length_squared() > 0.0 {
        q.normalize()
    } else {
        DQuat::IDENTITY
    }
}

/// The triangles of a strip or fan as local index triples (keeping the winding), and each one's
/// number in the strip or fan: those with a repeated index are how strips are restarted and are
/// dropped.
fn triangulate(mode: Mode, idx: &[u32]) -> Strip {
    let triangle = |i: usize| match mode {
        Mode::TriangleFan => [idx[0], idx[i - 1], idx[i]],
        _ if i.is_multiple_of(2) => [idx[i - 2], idx[i - 1], idx[i]],
        _ => [idx[i - 1], idx[i - 2], idx[i]],
    };
    let (mut triangles, mut numbers) = (Vec::new(), Vec::new());
    for i in 2..idx.len() {
        let t = triangle(i);
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            triangles.push(t);
            numbers.push((i - 2) as u32);
        }
    }
    Strip {
        fan: mode == Mode::TriangleFan,
        triangles,
        numbers: numbers.into(),
    }
}

/// A strip's or fan's triangles, with the number of each in it.
struct Strip {
    fan: bool,
    triangles: Vec<[u32; 3]>,
    numbers: Arc<[u32]>,
}

/// A URI as a message shows it: a long one (a data URI of megabytes) by its start and length.
fn abbreviated(uri: &str) -> String {
    const SHOWN: usize = 60;
    match uri.char_indices().nth(SHOWN) {
        Some((k, _)) => format!("{}… ({} bytes)", &uri[..k], uri.len()),
        None => uri.to_string(),
    }
}

/// Every buffer's bytes: the GLB binary chunk, a `data:` URI, or a file next to the `.gltf`.
/// The GLB chunk is moved out of `gltf`, not copied: a second buffer naming it is an error.
/// The meshopt extension's fallback buffer is not read: it stays empty. `glb`: the file is a
/// GLB (in a `.gltf`, a buffer without a `uri` has nothing to refer to).
fn load_buffers(gltf: &mut Gltf, glb: bool, path: &Path) -> Result<Buffers, LoadError> {
    let mut out = Vec::new();
    let mut blob = gltf.blob.take();
    for buffer in gltf.document.buffers() {
        let fail =
            |reason: String| error(path, None, format!("buffer {}: {reason}", buffer.index()));
        if meshopt::is_fallback(|n| buffer.extension_value(n)) {
            out.push(Vec::new());
            continue;
        }
        let data = match buffer.source() {
            Source::Bin if !glb => {
                return Err(fail(
                    "has no uri, which only a GLB's buffer of its binary chunk may leave out"
                        .into(),
                ));
            }
            Source::Bin => blob.take().ok_or_else(|| {
                fail("refers to the GLB binary chunk, which is missing or taken".into())
            })?,
            // The scheme, and the `base64` token, in any case (RFC 2397, 3986).
            Source::Uri(uri)
                if uri
                    .get(..5)
                    .is_some_and(|s| s.eq_ignore_ascii_case("data:")) =>
            {
                let payload = uri.split_once(',').and_then(|(head, payload)| {
                    let token = head.len().checked_sub(7).and_then(|k| head.get(k..))?;
                    token.eq_ignore_ascii_case(";base64").then_some(payload)
                });
                let Some(payload) = payload else {
                    return Err(fail("only base64 data URIs are supported".into()));
                };
                base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| fail(format!("bad base64 data: {e}")))?
            }
            Source::Uri(uri) => {
                // A file beside the glTF, as the spec has it: not a URI of another scheme nor
                // an absolute path, and a regular file (a device or pipe never ends), read no
                // further than the buffer's length.
                let relative = percent_decode(uri);
                let scheme = uri.split('/').next().is_some_and(|s| s.contains(':'));
                if scheme || Path::new(&relative).is_absolute() {
                    return Err(fail(format!(
                        "{} is neither a data: URI nor a path relative to the file",
                        abbreviated(uri)
                    )));
                }
                let file = path.parent().unwrap_or(Path::new("")).join(relative);
                let cannot =
                    |e: std::io::Error| fail(format!("cannot read {}: {e}", file.display()));
                let meta = std::fs::metadata(&file).map_err(cannot)?;
                if !meta.is_file() {
                    return Err(fail(format!("{} is not a regular file", file.display())));
                }
                // Reserved first, as the mesh file's bytes are: a read that grows past the
                // memory there is would end in the kernel's out-of-memory kill.
                let want = meta.len().min(buffer.length() as u64);
                let mut data = Vec::new();
                let size = usize::try_from(want).unwrap_or(usize::MAX);
                if want > super::memory_free().unwrap_or(u64::MAX)
                    || data.try_reserve_exact(size).is_err()
                {
                    return Err(fail(format!(
                        "cannot read {}: {want} bytes are more memory than this process can have",
                        file.display()
                    )));
                }
                std::fs::File::open(&file)
                    .and_then(|f| f.take(buffer.length() as u64).read_to_end(&mut data))
                    .map_err(cannot)?;
                data
            }
        };
        if data.len() < buffer.length() {
            return Err(fail(format!(
                "has {} bytes, but the file declares {}",
                data.len(),
                buffer.length()
            )));
        }
        out.push(data);
    }
    let views = gltf.document.views().len();
    Ok(Buffers {
        decoded: (0..views).map(|_| OnceLock::new()).collect(),
        draco: (0..views).map(|_| OnceLock::new()).collect(),
        bytes: out.iter().map(Vec::len).sum(),
        data: out,
    })
}

/// The file's buffers, and its compressed views and Draco streams (by view), each decoded
/// once, since primitives and nodes may share them: when first read, or (a scene's Draco
/// streams) side by side before the scene is read.
struct Buffers {
    data: Vec<Vec<u8>>,
    /// Of all of `data`, summed once: each placement of a primitive asks.
    bytes: usize,
    decoded: Vec<OnceLock<Result<Vec<u8>, String>>>,
    draco: Vec<OnceLock<Result<draco_core::Mesh, String>>>,
}

impl Buffers {
    /// The Draco mesh in buffer view `index`.
    fn draco(&self, doc: &Document, index: usize) -> Result<&draco_core::Mesh, String> {
        let (Some(view), Some(cell)) = (doc.views().nth(index), self.draco.get(index)) else {
            return Err(format!(
                "{}: refers to buffer view {index}, which is missing",
                draco::NAME
            ));
        };
        cell.get_or_init(|| draco::decode(self.view(&view)?))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// The elements `accessor` holds as its data backs them: its count, or what is wrong where
    /// the data is too short for it (sizes are reserved from counts, which are the file's word).
    /// Elements with no data (a sparse accessor's zeros) are backed by a byte of the file's
    /// buffers each, so that a few hundred bytes cannot claim gigabytes of zeros.
    fn backed_count(&self, accessor: &Accessor) -> Result<usize, String> {
        let count = accessor.count();
        let Some(view) = accessor.view() else {
            let bytes = self.bytes;
            return match accessor.sparse() {
                None => Err("has neither a buffer view nor sparse values".into()),
                Some(_) if count > bytes => Err(format!(
                    "{count} elements with no data: more than the file's buffers have bytes \
                     ({bytes})"
                )),
                Some(_) => Ok(count),
            };
        };
        let size = accessor.size();
        let stride = view.stride().unwrap_or(size);
        let data = self.view(&view)?;
        let end = match count.checked_sub(1) {
            None => Some(0),
            Some(last) => last
                .checked_mul(stride)
                .and_then(|o| o.checked_add(accessor.offset())?.checked_add(size)),
        };
        match end {
            Some(end) if end <= data.len() => Ok(count),
            _ => Err(outside(count, accessor.offset(), stride, size, data.len())),
        }
    }

    /// The bytes of a buffer view, checked against its buffer, or decoded.
    fn view(&self, view: &::gltf::buffer::View) -> Result<&[u8], String> {
        if let Some((name, ext)) = meshopt::find(|n| view.extension_value(n)) {
            return self
                .decoded
                .get(view.index())
                .ok_or_else(|| format!("buffer view {} is missing", view.index()))?
                .get_or_init(|| meshopt::decode(name, ext, &self.data))
                .as_deref()
                .map_err(Clone::clone);
        }
        let index = view.index();
        let buffer = self
            .data
            .get(view.buffer().index())
            .ok_or_else(|| format!("buffer view {index} refers to a missing buffer"))?;
        view.offset()
            .checked_add(view.length())
            .and_then(|end| buffer.get(view.offset()..end))
            .ok_or_else(|| {
                format!(
                    "buffer view {index} (bytes {} to {} of buffer {}) lies outside that \
                     buffer's {} bytes",
                    view.offset(),
                    view.offset().saturating_add(view.length()),
                    view.buffer().index(),
                    buffer.len()
                )
            })
    }
}

/// Undoes `%XX` escapes in a relative URI (file names with spaces are written `%20`).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (b[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The accessor's elements, `size` bytes each, packed: read from its buffer view (zeros where
/// it has none), then with a sparse accessor's substitutions applied. Every read is
/// bounds-checked.
fn elements(accessor: &Accessor, buffers: &Buffers, size: usize) -> Result<Vec<u8>, String> {
    let count = accessor.count();
    let total = count.checked_mul(size).ok_or("is too large to address")?;
    let out = match accessor.view() {
        Some(view) => {
            // The spec's rule: an offset off it is more likely a writer's mistake than data
            // placed so, and read as given it makes values of the wrong bytes. A compressed
            // view's offset is in its fallback buffer, not in the data decoded.
            let component = accessor.data_type().size();
            let in_buffer = meshopt::find(|n| view.extension_value(n))
                .is_none()
                .then(|| view.offset().saturating_add(accessor.offset()));
            let offsets = [Some(accessor.offset()), in_buffer];
            for (offset, of) in offsets.into_iter().zip(["its buffer view", "its buffer"]) {
                if let Some(offset) = offset.filter(|o| o % component != 0) {
                    return Err(format!(
                        "starts at byte {offset} of {of}, not a multiple of its component size \
                         ({component} bytes), as glTF requires"
                    ));
                }
            }
            let data = buffers.view(&view)?;
            let stride = view.stride().unwrap_or(size);
            if stride < size {
                return Err(format!(
                    "byte stride {stride} is smaller than an element ({size} bytes)"
                ));
            }
            if stride == size {
                // Packed: one checked copy.
                return accessor
                    .offset()
                    .checked_add(total)
                    .and_then(|end| data.get(accessor.offset()..end))
                    .map(<[u8]>::to_vec)
                    .ok_or_else(|| outside(count, accessor.offset(), stride, size, data.len()))
                    .and_then(|out| apply_sparse(accessor, buffers, size, out));
            }
            // No more than the view holds: the count is the file's word.
            let mut out = Vec::with_capacity(total.min(data.len()));
            for i in 0..count {
                let e = i
                    .checked_mul(stride)
                    .and_then(|o| o.checked_add(accessor.offset()))
                    .and_then(|start| data.get(start..start.checked_add(size)?))
                    .ok_or_else(|| outside(count, accessor.offset(), stride, size, data.len()))?;
                out.extend_from_slice(e);
            }
            out
        }
        // Zeros under the substitutions, as many as the file's bytes can account for.
        None => {
            buffers.backed_count(accessor)?;
            let mut out = Vec::new();
            out.try_reserve_exact(total)
                .map_err(|_| format!("cannot allocate {total} bytes for {count} elements"))?;
            out.resize(total, 0);
            out
        }
    };
    apply_sparse(accessor, buffers, size, out)
}

/// Why `count` elements of `size` bytes, `stride` apart from byte `offset`, do not fit in a
/// buffer view of `len` bytes.
fn outside(count: usize, offset: usize, stride: usize, size: usize, len: usize) -> String {
    let end = count
        .saturating_sub(1)
        .saturating_mul(stride)
        .saturating_add(offset)
        .saturating_add(size);
    format!(
        "lies outside its buffer view: {} from byte {offset} end at byte {end}, past the \
         view's {len} bytes",
        counted(
            count,
            &format!("element of {size} bytes"),
            &format!("elements of {size} bytes")
        )
    )
}

/// `out` (the accessor's elements) with the sparse accessor's substitutions applied, if any.
fn apply_sparse(
    accessor: &Accessor,
    buffers: &Buffers,
    size: usize,
    mut out: Vec<u8>,
) -> Result<Vec<u8>, String> {
    let count = accessor.count();
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        let idx = sparse.indices();
        let width = idx.index_type().size();
        let at = packed(buffers.view(&idx.view())?, idx.offset(), n, width)
            .ok_or("sparse indices lie outside their buffer view")?;
        let values = sparse.values();
        let with = packed(buffers.view(&values.view())?, values.offset(), n, size)
            .ok_or("sparse values lie outside their buffer view")?;
        for (k, i) in at.chunks_exact(width).enumerate() {
            let i = match *i {
                [a] => usize::from(a),
                [a, b] => usize::from(u16::from_le_bytes([a, b])),
                [a, b, c, d] => u32::from_le_bytes([a, b, c, d]) as usize,
                _ => usize::MAX,
            };
            let slot = i
                .checked_mul(size)
                .and_then(|o| out.get_mut(o..o + size))
                .ok_or_else(|| {
                    format!("sparse index {i} is out of range: the accessor has {count} elements")
                })?;
            slot.copy_from_slice(&with[k * size..(k + 1) * size]);
        }
    }
    Ok(out)
}

/// `n` tightly packed elements of `size` bytes from `offset` in `data`, if they fit.
fn packed(data: &[u8], offset: usize, n: usize, size: usize) -> Option<&[u8]> {
    data.get(offset..offset.checked_add(n.checked_mul(size)?)?)
}

fn read_positions(accessor: &Accessor, buffers: &Buffers) -> Result<Vec<DVec3>, String> {
    finite(read_vectors(accessor, buffers, 3, |v| {
        DVec3::new(v[0], v[1], v[2])
    })?)
}

fn finite(positions: Vec<DVec3>) -> Result<Vec<DVec3>, String> {
    match first_bad(&positions, |p| !p.is_finite()) {
        Some(k) => Err(format!(
            "position {k} (0-based), {}, is not finite",
            positions[k]
        )),
        None => Ok(positions),
    }
}

/// The positions and triangles of a Draco-compressed primitive (`ext` is its extension
/// object); `accessor`, its POSITION accessor, says whether integers are normalized.
fn read_draco(
    ext: &serde_json::Value,
    mode: Mode,
    accessor: &Accessor,
    doc: &Document,
    buffers: &Buffers,
) -> Result<(Vec<DVec3>, Vec<u32>), String> {
    // A Draco mesh is a list of triangles; the extension does not say how a strip or fan
    // would map onto it.
    if mode != Mode::Triangles {
        return Err(format!(
            "{}: a compressed primitive in mode {mode:?}; only triangle lists are read",
            draco::NAME
        ));
    }
    let c = draco::Compressed::parse(ext)?;
    let id = c.position()?;
    let mesh = buffers.draco(doc, c.buffer_view)?;
    let positions = finite(draco::positions(mesh, id, accessor.normalized())?)?;
    Ok((positions, draco::triangles(mesh)))
}

/// An accessor's elements of `n` components each, made by `make` from their values: floats,
/// or (`KHR_mesh_quantization`) signed or unsigned bytes or shorts, as integers or normalized
/// to [0, 1] or [-1, 1].
fn read_vectors<T: Send>(
    accessor: &Accessor,
    buffers: &Buffers,
    n: usize,
    make: impl Fn(&[f64]) -> T + Sync,
) -> Result<Vec<T>, String> {
    let m = accessor.dimensions().multiplicity();
    if m != n {
        return Err(format!("has {m} components, not {n}"));
    }
    let data = |width: usize| elements(accessor, buffers, n * width);
    // One loop per component type, so that each is compiled with its conversion inlined.
    fn all<T: Send>(
        data: &[u8],
        n: usize,
        width: usize,
        value: impl Fn(&[u8]) -> f64 + Sync,
        make: impl Fn(&[f64]) -> T + Sync,
    ) -> Vec<T> {
        map_elements(data, n * width, |e| {
            let mut v = [0.0; 4];
            for (x, c) in v.iter_mut().zip(e.chunks_exact(width)) {
                *x = value(c);
            }
            make(&v[..n])
        })
    }
    let i16 = |c: &[u8]| f64::from(i16::from_le_bytes([c[0], c[1]]));
    let u16 = |c: &[u8]| f64::from(u16::from_le_bytes([c[0], c[1]]));
    let f32 = |c: &[u8]| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
    Ok(match (accessor.data_type(), accessor.normalized()) {
        (DataType::F32, _) => all(&data(4)?, n, 4, f32, make),
        (DataType::I16, false) => all(&data(2)?, n, 2, i16, make),
        (DataType::I16, true) => all(&data(2)?, n, 2, |c| (i16(c) / 32767.0).max(-1.0), make),
        (DataType::U16, false) => all(&data(2)?, n, 2, u16, make),
        (DataType::U16, true) => all(&data(2)?, n, 2, |c| u16(c) / 65535.0, make),
        (DataType::I8, false) => all(&data(1)?, n, 1, |c| f64::from(c[0] as i8), make),
        (DataType::I8, true) => all(
            &data(1)?,
            n,
            1,
            |c| (f64::from(c[0] as i8) / 127.0).max(-1.0),
            make,
        ),
        (DataType::U8, false) => all(&data(1)?, n, 1, |c| f64::from(c[0]), make),
        (DataType::U8, true) => all(&data(1)?, n, 1, |c| f64::from(c[0]) / 255.0, make),
        (DataType::U32, _) => {
            return Err("is of unsigned ints, not floats, bytes or shorts".into());
        }
    })
}

fn read_indices(accessor: &Accessor, buffers: &Buffers) -> Result<Vec<u32>, String> {
    if accessor.dimensions() != Dimensions::Scalar {
        return Err(format!("is of {:?}, not scalars", accessor.dimensions()));
    }
    let size = match accessor.data_type() {
        DataType::U8 => 1,
        DataType::U16 => 2,
        DataType::U32 => 4,
        _ => return Err("is not of unsigned bytes, shorts or ints".into()),
    };
    let data = elements(accessor, buffers, size)?;
    Ok(map_elements(&data, size, |e| match *e {
        [a] => u32::from(a),
        [a, b] => u32::from(u16::from_le_bytes([a, b])),
        [a, b, c, d] => u32::from_le_bytes([a, b, c, d]),
        _ => u32::MAX,
    }))
}

/// `f` of each element of `size` bytes in `data`, in parallel where there are enough (see
/// [`PARALLEL_FROM`]).
fn map_elements<T: Send>(data: &[u8], size: usize, f: impl Fn(&[u8]) -> T + Sync) -> Vec<T> {
    if data.len() < PARALLEL_FROM * size {
        data.chunks_exact(size).map(f).collect()
    } else {
        data.par_chunks_exact(size).map(&f).collect()
    }
}
