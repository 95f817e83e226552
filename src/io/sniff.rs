//! The format of bytes that come without a name (standard input, `meshseg analyze -`), told
//! by how each format begins.

use super::Format;

/// The format `bytes` begin as: glTF binary by its magic, PLY by its `ply` line, binary STL by
/// a size that its triangle count gives exactly (its header may begin with `solid`), ASCII STL
/// by `solid`, glTF by a JSON object, OFF by a first token (after `#` comments) that is a
/// keyword with `OFF` in it or a count (Geomview's files may begin with their counts), and OBJ
/// otherwise, whose reader names what is wrong with anything else.
pub fn sniff(bytes: &[u8]) -> Format {
    if bytes.starts_with(b"glTF") {
        return Format::Glb;
    }
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        if (bytes.len() as u64 - 84) == 50 * u64::from(count) {
            return Format::Stl;
        }
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = &text[text.iter().take_while(|b| b.is_ascii_whitespace()).count()..];
    if text.starts_with(b"ply") && text.get(3).is_some_and(u8::is_ascii_whitespace) {
        return Format::Ply;
    }
    if text.starts_with(b"solid") {
        return Format::Stl;
    }
    if text.starts_with(b"{") {
        return Format::Gltf;
    }
    let first = text
        .split(|b| *b == b'\n' || *b == b'\r')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty() && !l.starts_with(b"#"))
        .and_then(|l| l.split(u8::is_ascii_whitespace).next())
        .unwrap_or_default();
    let counts = !first.is_empty() && first.iter().all(u8::is_ascii_digit);
    if counts || first.windows(3).any(|w| w == b"OFF") {
        return Format::Off;
    }
    Format::Obj
}

#[cfg(test)]
mod tests {
    use super::sniff;
    use crate::io::Format;

    #[test]
    fn each_format_by_how_it_begins() {
        let mut binary_stl = b"solid made by an exporter that writes binary".to_vec();
        binary_stl.resize(80, b' ');
        binary_stl.extend(1u32.to_le_bytes());
        binary_stl.extend([0u8; 50]);
        let cases: [(&[u8], Format); 15] = [
            (b"glTF\x02\x00\x00\x00", Format::Glb),
            (b"ply\nformat ascii 1.0\n", Format::Ply),
            (b"\xEF\xBB\xBFply\r\nformat ascii 1.0\r\n", Format::Ply),
            (b"ply \nformat ascii 1.0\n", Format::Ply),
            (&binary_stl, Format::Stl),
            (b"solid part\n facet normal 0 0 1\n", Format::Stl),
            (b"  {\"asset\": {\"version\": \"2.0\"}}", Format::Gltf),
            (b"OFF\n3 1 0\n", Format::Off),
            (b"# made by hand\nCOFF\n", Format::Off),
            (b"OFF490 518 0\n", Format::Off),
            (b"3 1 0\n0 0 0\n", Format::Off),
            (b"# a comment\nv 0 0 0\nf 1 2 3\n", Format::Obj),
            (b"mtllib a.mtl\nv 0 0 0\n", Format::Obj),
            (b"plywood 1 2 3\n", Format::Obj),
            (b"", Format::Obj),
        ];
        for (bytes, format) in cases {
            assert_eq!(sniff(bytes), format, "{:?}", String::from_utf8_lossy(bytes));
        }
    }
}
