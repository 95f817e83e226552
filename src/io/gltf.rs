//! glTF 2.0 (`.gltf` with embedded or external buffers, and `.glb`). The `gltf` crate parses
//! and validates the document; buffers are loaded here (the crate's `import` feature would pull
//! in image decoding) and accessors (sparse ones included) are read here with checked bounds,
//! so that a malformed file gives an error rather than a panic. Every triangle primitive of the scene is placed by its
//! node's world transform and the result welded, since glTF splits vertices at primitive and
//! attribute seams.

use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::buffer::Source;
use ::gltf::mesh::{Mode, Semantic};
use ::gltf::scene::Transform;
use ::gltf::{Accessor, Document, Gltf, Node};
use base64::Engine;
use glam::{DMat4, DQuat, DVec3};
use rayon::prelude::*;

use super::scan::first_bad;
use super::weld::{Welded, weld_exact, weld_facets};
use super::{LoadError, error};
use crate::mesh::Mesh;

/// Returns the mesh and the number of vertices welded.
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, Welded), LoadError> {
    let mut gltf =
        read_document(bytes).map_err(|e| error(path, None, format!("invalid glTF: {e}")))?;
    let buffers = load_buffers(&mut gltf, path)?;
    let doc = &gltf.document;

    let mut positions = Vec::new();
    let mut triangles: Vec<u32> = Vec::new();
    let mut visited = vec![false; doc.nodes().len()];
    let mut stack: Vec<(Node, DMat4)> = roots(doc)
        .into_iter()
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
            for primitive in mesh.primitives() {
                let what = format!("mesh {} primitive {}", mesh.index(), primitive.index());
                let fail = |reason: String| error(path, None, format!("{what}: {reason}"));
                let mode = primitive.mode();
                if !matches!(
                    mode,
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
                ) {
                    continue;
                }
                let Some(accessor) = primitive.get(&Semantic::Positions) else {
                    return Err(fail("no POSITION attribute".into()));
                };
                let local = read_positions(&accessor, &buffers).map_err(fail)?;
                let indices = match primitive.indices() {
                    Some(a) => read_indices(&a, &buffers).map_err(fail)?,
                    None => (0..local.len() as u32).collect(),
                };
                if let Some(k) = first_bad(&indices, |&i| i as usize >= local.len()) {
                    return Err(fail(format!(
                        "index {} is out of range: the primitive has {} vertices",
                        indices[k],
                        local.len()
                    )));
                }
                let base = u32::try_from(positions.len())
                    .map_err(|_| fail("more than 4294967295 vertices".into()))?;
                positions.par_extend(local.par_iter().map(|&p| world.transform_point3(p)));
                if mode == Mode::Triangles {
                    triangles.par_extend(
                        indices[..indices.len() / 3 * 3]
                            .par_iter()
                            .map(|&i| base + i),
                    );
                } else {
                    for t in triangulate(mode, &indices) {
                        triangles.extend(t.map(|i| base + i));
                    }
                }
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    if triangles.is_empty() {
        return Err(error(
            path,
            None,
            "no faces: the glTF scene has no triangle primitives",
        ));
    }
    if triangles.len() > u32::MAX as usize {
        return Err(error(path, None, "more than 4294967295 face corners"));
    }
    let offsets: Vec<u32> = (0..=triangles.len() as u32 / 3)
        .into_par_iter()
        .map(|f| 3 * f)
        .collect();
    let weld = |c: &mut [u32]| weld_exact(&positions, c);
    weld_facets(weld, offsets, triangles, drop, path, |_| None)
}

/// Parses and validates the document. `gltf-json`'s validation indexes the accessor array with
/// a primitive's POSITION index before checking it, so that index is checked here first.
fn read_document(bytes: &[u8]) -> Result<Gltf, String> {
    let Gltf { document, blob } =
        Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
    let root = document.into_json();
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if primitive
                .attributes
                .values()
                .any(|a| a.value() >= accessors)
            {
                return Err(format!(
                    "mesh {m} primitive {p} refers to a missing accessor"
                ));
            }
        }
    }
    let document = Document::from_json(root).map_err(|e| e.to_string())?;
    Ok(Gltf { document, blob })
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
        } => {
            let q = DQuat::from_array(rotation.map(f64::from));
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                q,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    }
}

/// Triangles of a primitive as local index triples. Strips and fans are converted (keeping the
/// winding); their triangles with a repeated index are how strips are restarted and are dropped.
fn triangulate(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect(),
        _ => idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

/// Every buffer's bytes: the GLB binary chunk, a `data:` URI, or a file next to the `.gltf`.
/// The GLB chunk is moved out of `gltf`, not copied: a second buffer naming it is an error.
fn load_buffers(gltf: &mut Gltf, path: &Path) -> Result<Vec<Vec<u8>>, LoadError> {
    let mut out = Vec::new();
    let mut blob = gltf.blob.take();
    for buffer in gltf.document.buffers() {
        let fail =
            |reason: String| error(path, None, format!("buffer {}: {reason}", buffer.index()));
        let data = match buffer.source() {
            Source::Bin => blob.take().ok_or_else(|| {
                fail("refers to the GLB binary chunk, which is missing or taken".into())
            })?,
            Source::Uri(uri) if uri.starts_with("data:") => {
                let Some((_, payload)) = uri.split_once(";base64,") else {
                    return Err(fail("only base64 data URIs are supported".into()));
                };
                base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| fail(format!("bad base64 data: {e}")))?
            }
            Source::Uri(uri) => {
                let file = path
                    .parent()
                    .unwrap_or(Path::new(""))
                    .join(percent_decode(uri));
                std::fs::read(&file)
                    .map_err(|e| fail(format!("cannot read {}: {e}", file.display())))?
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
    Ok(out)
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
fn elements(accessor: &Accessor, buffers: &[Vec<u8>], size: usize) -> Result<Vec<u8>, String> {
    let count = accessor.count();
    let total = count
        .checked_mul(size)
        .ok_or("accessor is too large to address")?;
    let out = match accessor.view() {
        Some(view) => {
            let data = view_bytes(&view, buffers)?;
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
                    .ok_or_else(|| "accessor lies outside its buffer view".to_string())
                    .and_then(|out| apply_sparse(accessor, buffers, size, out));
            }
            let mut out = Vec::with_capacity(total);
            for i in 0..count {
                let e = i
                    .checked_mul(stride)
                    .and_then(|o| o.checked_add(accessor.offset()))
                    .and_then(|start| data.get(start..start.checked_add(size)?))
                    .ok_or("accessor lies outside its buffer view")?;
                out.extend_from_slice(e);
            }
            out
        }
        None if accessor.sparse().is_some() => vec![0; total],
        None => return Err("accessor has neither a buffer view nor sparse values".into()),
    };
    apply_sparse(accessor, buffers, size, out)
}

/// `out` (the accessor's elements) with the sparse accessor's substitutions applied, if any.
fn apply_sparse(
    accessor: &Accessor,
    buffers: &[Vec<u8>],
    size: usize,
    mut out: Vec<u8>,
) -> Result<Vec<u8>, String> {
    let count = accessor.count();
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        let idx = sparse.indices();
        let width = idx.index_type().size();
        let at = packed(view_bytes(&idx.view(), buffers)?, idx.offset(), n, width)
            .ok_or("sparse indices lie outside their buffer view")?;
        let values = sparse.values();
        let with = packed(
            view_bytes(&values.view(), buffers)?,
            values.offset(),
            n,
            size,
        )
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

/// The bytes of a buffer view, checked against its buffer.
fn view_bytes<'b>(view: &::gltf::buffer::View, buffers: &'b [Vec<u8>]) -> Result<&'b [u8], String> {
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or("buffer view refers to a missing buffer")?;
    view.offset()
        .checked_add(view.length())
        .and_then(|end| buffer.get(view.offset()..end))
        .ok_or_else(|| "buffer view lies outside its buffer".to_string())
}

/// `n` tightly packed elements of `size` bytes from `offset` in `data`, if they fit.
fn packed(data: &[u8], offset: usize, n: usize, size: usize) -> Option<&[u8]> {
    data.get(offset..offset.checked_add(n.checked_mul(size)?)?)
}

fn read_positions(accessor: &Accessor, buffers: &[Vec<u8>]) -> Result<Vec<DVec3>, String> {
    if accessor.dimensions() != Dimensions::Vec3 || accessor.data_type() != DataType::F32 {
        return Err("POSITION must be float VEC3 (quantized positions are not supported)".into());
    }
    let positions: Vec<DVec3> = elements(accessor, buffers, 12)?
        .par_chunks_exact(12)
        .map(|e| {
            let f = |k: usize| {
                e.get(k..k + 4)
                    .and_then(|b| b.try_into().ok())
                    .map_or(f32::NAN, f32::from_le_bytes)
            };
            DVec3::new(f(0).into(), f(4).into(), f(8).into())
        })
        .collect();
    if first_bad(&positions, |p| !p.is_finite()).is_some() {
        return Err("a position is not a finite number".into());
    }
    Ok(positions)
}

fn read_indices(accessor: &Accessor, buffers: &[Vec<u8>]) -> Result<Vec<u32>, String> {
    if accessor.dimensions() != Dimensions::Scalar {
        return Err("indices must be scalars".into());
    }
    let size = match accessor.data_type() {
        DataType::U8 => 1,
        DataType::U16 => 2,
        DataType::U32 => 4,
        _ => return Err("indices must be unsigned byte, short or int".into()),
    };
    Ok(elements(accessor, buffers, size)?
        .par_chunks_exact(size)
        .map(|e| match *e {
            [a] => u32::from(a),
            [a, b] => u32::from(u16::from_le_bytes([a, b])),
            [a, b, c, d] => u32::from_le_bytes([a, b, c, d]),
            _ => u32::MAX,
        })
        .collect())
}
