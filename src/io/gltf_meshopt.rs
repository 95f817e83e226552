//! glTF buffer views compressed by `EXT_meshopt_compression` (gltfpack's `-c`) or its Khronos
//! successor `KHR_meshopt_compression` (the same fields; `-ce khr`), decoded with
//! meshoptimizer's reference decoder, which is safe on untrusted input and reads both versions
//! of the vertex codec. Only views that hold positions or indices are ever decoded, so of the
//! extension's filters only the one that positions use (exponential) is read; the others
//! belong to normals, rotations and colours.
//!
//! Input: the view's extension object and the file's buffers. Output: the view's bytes, `count`
//! elements of `byteStride` each, as if it had been stored uncompressed.

use serde::Deserialize;

/// The extension's two names.
const NAMES: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// The extension's name and object among a glTF object's extensions (`get` looks one up).
pub(crate) fn find<'a>(
    get: impl Fn(&str) -> Option<&'a serde_json::Value>,
) -> Option<(&'static str, &'a serde_json::Value)> {
    NAMES.into_iter().find_map(|n| get(n).map(|v| (n, v)))
}

/// The extension's object on a buffer view.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Compressed {
    buffer: usize,
    #[serde(default)]
    byte_offset: usize,
    byte_length: usize,
    byte_stride: usize,
    count: usize,
    mode: Mode,
    /// `NONE` where absent.
    filter: Option<String>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "UPPERCASE")]
enum Mode {
    Attributes,
    Triangles,
    Indices,
}

/// Whether a buffer is the extension's fallback: a placeholder of the uncompressed size, with
/// no data of its own or data that is not needed (every view into it is compressed).
pub(crate) fn is_fallback<'a>(get: impl Fn(&str) -> Option<&'a serde_json::Value>) -> bool {
    find(get)
        .and_then(|(_, e)| e.get("fallback"))
        .and_then(serde_json::Value::as_bool)
        .unwrap_or(false)
}

/// Decodes one compressed view (`extension` is its object, under the extension's `name`).
pub(crate) fn decode(
    name: &str,
    extension: &serde_json::Value,
    buffers: &[Vec<u8>],
) -> Result<Vec<u8>, String> {
    let c = Compressed::deserialize(extension).map_err(|e| format!("{name}: {e}"))?;
    let source = buffers
        .get(c.buffer)
        .and_then(|b| b.get(c.byte_offset..c.byte_offset.checked_add(c.byte_length)?))
        .ok_or_else(|| format!("{name}: the compressed data lies outside its buffer"))?;
    // The decoders' codes.
    let fail = |code: i32| {
        let why = match code {
            -1 => "its header is not one of a version this decoder reads".to_string(),
            -2 => "it is truncated or corrupt".to_string(),
            -3 => "it has bytes beyond its data".to_string(),
            c => format!("the decoder failed with code {c}"),
        };
        format!("{name}: the compressed data does not decode: {why}")
    };
    match c.mode {
        Mode::Attributes => {
            // The decoder asserts these rather than checking them.
            if c.byte_stride == 0 || c.byte_stride > 256 || c.byte_stride % 4 != 0 {
                return Err(format!(
                    "{name}: byte stride {} of an attribute stream is not a \
                     multiple of 4 from 4 to 256",
                    c.byte_stride
                ));
            }
            // The count is the file's word, and a stream may expand a thousandfold, so the
            // memory is reserved but not touched: a stream that claims more than it holds
            // fails within its first blocks, having written only those.
            let n = c
                .count
                .checked_mul(c.byte_stride)
                .ok_or_else(|| format!("{name}: the stream is too large to address"))?;
            let mut out: Vec<u8> = Vec::new();
            out.try_reserve_exact(n)
                .map_err(|_| format!("{name}: cannot allocate {n} bytes"))?;
            // SAFETY: `out` has room for `count` elements of `byte_stride` bytes and `source`
            // is a live slice; the decoder reads and writes within those bounds whatever the
            // data, and on success it has written every element, so all `n` bytes are set.
            let code = unsafe {
                meshopt::ffi::meshopt_decodeVertexBuffer(
                    out.as_mut_ptr().cast(),
                    c.count,
                    c.byte_stride,
                    source.as_ptr(),
                    source.len(),
                )
            };
            if code != 0 {
                return Err(fail(code));
            }
            // SAFETY: see above.
            unsafe { out.set_len(n) };
            match c.filter.as_deref() {
                None | Some("NONE") => {}
                Some("EXPONENTIAL") => exponential(&mut out),
                Some(f) => {
                    return Err(format!("{name}: the {f} filter is not one positions use"));
                }
            }
            Ok(out)
        }
        Mode::Triangles | Mode::Indices => {
            let triangles = c.mode == Mode::Triangles;
            if c.filter.as_deref().is_some_and(|f| f != "NONE") {
                return Err(format!("{name}: an index stream cannot have a filter"));
            }
            if triangles && c.count % 3 != 0 {
                return Err(format!(
                    "{name}: {} triangle indices is not a multiple of 3",
                    c.count
                ));
            }
            // The decoders' own first check, made before the wrapper allocates the output: a
            // triangle takes at least a byte, an index of a sequence too.
            // (Saturating: the count is the file's word, up to 2^64 - 1.)
            let least = if triangles {
                17 + c.count / 3
            } else {
                c.count.saturating_add(5)
            };
            if source.len() < least {
                return Err(fail(-2));
            }
            let bytes = match c.byte_stride {
                2 if triangles => le(meshopt::decode_index_buffer::<u16>(source, c.count)),
                4 if triangles => le(meshopt::decode_index_buffer::<u32>(source, c.count)),
                2 => le(meshopt::decode_index_sequence::<u16>(source, c.count)),
                4 => le(meshopt::decode_index_sequence::<u32>(source, c.count)),
                s => {
                    return Err(format!("{name}: index byte stride {s} is neither 2 nor 4"));
                }
            };
            bytes.map_err(|e| match e {
                meshopt::Error::Native(code) => fail(code),
                e => format!("{name}: {e}"),
            })
        }
    }
}

/// Indices as the little-endian bytes glTF stores.
fn le<T: Copy + Into<u32>>(indices: meshopt::Result<Vec<T>>) -> meshopt::Result<Vec<u8>> {
    // One loop per width, over fixed-size arrays, which the compiler turns into plain stores.
    indices.map(|v| match size_of::<T>() {
        2 => v
            .iter()
            .flat_map(|&i| (i.into() as u16).to_le_bytes())
            .collect(),
        _ => v.iter().flat_map(|&i| i.into().to_le_bytes()).collect(),
    })
}

/// The exponential filter in place: each 32-bit word is a signed 24-bit mantissa under a
/// signed 8-bit exponent, and becomes the f32 `m · 2^e`, computed as the reference does.
fn exponential(data: &mut [u8]) {
    for word in data.chunks_exact_mut(4) {
        let v = u32::from_le_bytes([word[0], word[1], word[2], word[3]]);
        let m = ((v << 8) as i32) >> 8;
        let e = (v as i32) >> 24;
        let scale = f32::from_bits(((e + 127) as u32) << 23);
        word.copy_from_slice(&(scale * m as f32).to_bits().to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::exponential;

    // Mantissa and exponent by hand: 3·2^-2, -5·2^4, 1·2^0 and the largest mantissa.
    #[test]
    fn exponential_filter_scales_mantissas() {
        let word = |m: i32, e: i32| (((e as u32) & 0xff) << 24) | ((m as u32) & 0x00ff_ffff);
        let mut data: Vec<u8> = [word(3, -2), word(-5, 4), word(1, 0), word(0x7f_ffff, -23)]
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .collect();
        exponential(&mut data);
        let values: Vec<f32> = data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        assert_eq!(values, [0.75, -80.0, 1.0, 8_388_607.0 / 8_388_608.0]);
    }
}
