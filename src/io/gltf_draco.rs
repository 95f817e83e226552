//! glTF primitives compressed by `KHR_draco_mesh_compression`: the primitive's indices and
//! attributes replaced by one Draco stream in a buffer view. Decoded by `draco-core`, a Rust
//! port of Google's decoder without unsafe code, with ceilings on what a stream may claim (on
//! the files tried here, its output is bit-identical to Google's decoder's). Only POSITION is
//! read; the other attributes are decoded with it but not used.
//!
//! Input: the primitive's extension object and its view's bytes. Output: the positions of the
//! decoded points (in the accessor's units, normalized where it says so) and their triangles.

use draco_core::geometry_indices::PointIndex;
use draco_core::{DataType, DecoderBuffer, Mesh, MeshDecoder, PointAttribute};
use glam::DVec3;
use rayon::prelude::*;
use serde::Deserialize;

pub(crate) const NAME: &str = "KHR_draco_mesh_compression";

/// The extension's object on a primitive: the view that holds the stream, and each
/// attribute's id in it.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Compressed {
    pub buffer_view: usize,
    attributes: Attributes,
}

#[derive(Deserialize)]
struct Attributes {
    #[serde(rename = "POSITION")]
    position: Option<u32>,
}

impl Compressed {
    pub fn parse(extension: &serde_json::Value) -> Result<Compressed, String> {
        Compressed::deserialize(extension).map_err(|e| format!("{NAME}: {e}"))
    }

    /// The stream's id of the POSITION attribute.
    pub fn position(&self) -> Result<u32, String> {
        self.attributes
            .position
            .ok_or_else(|| format!("{NAME}: the compressed attributes have no POSITION"))
    }
}

/// Decodes one stream, which must be a triangle mesh.
pub(crate) fn decode(stream: &[u8]) -> Result<Mesh, String> {
    // The header is "DRACO", two version bytes, then the geometry type (0: point cloud). The
    // decoder is built without point clouds, and would only say that their support is off.
    if stream.starts_with(b"DRACO") && stream.get(7) == Some(&0) {
        return Err(format!(
            "{NAME}: the stream is a point cloud, not a triangle mesh"
        ));
    }
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut DecoderBuffer::new(stream), &mut mesh)
        .map_err(|e| format!("{NAME}: the stream does not decode: {e}"))?;
    Ok(mesh)
}

/// The position of every decoded point, from the attribute with stream id `id`: floats, or
/// (quantized glTF) integers taken as they are or, where `normalized`, scaled as glTF's
/// normalized integers are.
pub(crate) fn positions(mesh: &Mesh, id: u32, normalized: bool) -> Result<Vec<DVec3>, String> {
    let attribute = mesh
        .attribute_by_unique_id(id)
        .ok_or_else(|| format!("{NAME}: the stream has no attribute with id {id} (POSITION)"))?;
    if attribute.num_components() != 3 {
        return Err(format!(
            "{NAME}: POSITION has {} components, not 3",
            attribute.num_components()
        ));
    }
    let n = mesh.num_points();
    let int = |x: f64, max: f64| if normalized { (x / max).max(-1.0) } else { x };
    // One loop per type, so that each is compiled with its conversion inlined.
    match attribute.data_type() {
        DataType::Float32 => gather(attribute, n, |c| f64::from(f32::from_le_bytes(c))),
        DataType::Int16 => gather(attribute, n, |c| {
            int(f64::from(i16::from_le_bytes(c)), 32767.0)
        }),
        DataType::Uint16 => gather(attribute, n, |c| {
            int(f64::from(u16::from_le_bytes(c)), 65535.0)
        }),
        DataType::Int8 => gather(attribute, n, |[c]| int(f64::from(c as i8), 127.0)),
        DataType::Uint8 => gather(attribute, n, |[c]| int(f64::from(c), 255.0)),
        other => Err(format!(
            "{NAME}: POSITION is of type {other:?}, not floats, bytes or shorts"
        )),
    }
}

/// The positions of points `0..n`, each of three components of `W` bytes made into numbers
/// by `value`.
fn gather<const W: usize>(
    attribute: &PointAttribute,
    n: usize,
    value: impl Fn([u8; W]) -> f64 + Sync,
) -> Result<Vec<DVec3>, String> {
    let stride = usize::try_from(attribute.byte_stride()).unwrap_or(0);
    if stride < 3 * W {
        return Err(format!("{NAME}: POSITION has a byte stride of {stride}"));
    }
    let data = attribute.buffer().data();
    (0..n)
        .into_par_iter()
        .map(|p| {
            let v = attribute.mapped_index(PointIndex(p as u32)).0 as usize;
            let start = (v < attribute.size())
                .then(|| v.checked_mul(stride))
                .flatten();
            match start.and_then(|s| data.get(s..)?.as_chunks::<W>().0.get(..3)) {
                Some(&[x, y, z]) => Ok(DVec3::new(value(x), value(y), value(z))),
                _ => Err(format!("{NAME}: point {p} has no position")),
            }
        })
        .collect()
}

/// The decoded triangles' point indices, three per triangle.
pub(crate) fn triangles(mesh: &Mesh) -> Vec<u32> {
    mesh.faces().iter().flatten().map(|p| p.0).collect()
}
