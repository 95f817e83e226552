//! The format of bytes that come without a name (standard input, `meshseg analyze -`), told
//! by how each format begins.

use super::Format;

/// The format `bytes` begin as, as the readers tell them: glTF binary by its magic; STL as
/// its reader takes it: binary by a size that its triangle count gives exactly (its header may
/// begin with `solid`), ASCII by `solid` in any case, binary again where a streamed file left
/// its count 0 or bytes follow its records (text holds no such count at bytes 80 to 84; OFF's
/// binary form, whose data may, is told by its `OFF BINARY` line first); then PLY by its `ply`
/// line, glTF by a JSON object, OFF by a first token (after `#` comments) that is a keyword
/// with `OFF` in it or a count (Geomview's files may begin with their counts), and OBJ
/// otherwise, whose reader names what is wrong with anything else.
pub fn sniff(bytes: &[u8]) -> Format {
    if bytes.starts_with(b"glTF") {
        return Format::Glb;
    }
    let len = bytes.len() as u64;
    let declared = bytes
        .get(80..84)
        .map(|c| u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    if declared.is_some_and(|n| 84 + 50 * n == len) {
        return Format::Stl;
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = &text[text.iter().take_while(|b| b.is_ascii_whitespace()).count()..];
    if text
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
    {
        return Format::Stl;
    }
    let first_line = text
        .split(|b| *b == b'\n' || *b == b'\r')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty() && !l.starts_with(b"#"))
        .unwrap_or_default();
    let mut words = first_line
        .split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty());
    let first = words.next().unwrap_or_default();
    let off = first.windows(3).any(|w| w == b"OFF");
    if off && words.next() == Some(b"BINARY") {
        return Format::Off;
    }
    let streamed = declared == Some(0) && len > 84 && (len - 84).is_multiple_of(50);
    if streamed || declared.is_some_and(|n| n > 0 && 84 + 50 * n < len) {
        return Format::Stl;
    }
    if text.starts_with(b"ply") && text.get(3).is_some_and(u8::is_ascii_whitespace) {
        return Format::Ply;
    }
    if text.starts_with(b"{") {
        return Format::Gltf;
    }
    let counts = !first.is_empty() && first.iter().all(u8::is_ascii_digit);
    if counts || off {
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
        let header = |count: u32| {
            let mut b = vec![b' '; 80];
            b.extend(count.to_le_bytes());
            b
        };
        let streamed = [header(0), vec![0; 100]].concat();
        let trailing = [header(1), vec![0; 60]].concat();
        // Binary STL whose headers begin as other formats do.
        let titled = |title: &[u8], count: u32, records: usize| {
            let mut b = title.to_vec();
            b.resize(80, b' ');
            b.extend(count.to_le_bytes());
            b.extend(vec![0u8; 50 * records + 10 * usize::from(count > 0)]);
            b
        };
        let exact_ply = {
            let mut b = titled(b"ply exported", 1, 1);
            b.truncate(134);
            b
        };
        let dated = titled(b"20231201 export", 0, 2);
        let office = titled(b"OFFICE part", 1, 1);
        let json = titled(b"{made by a script}", 0, 1);
        let mut off_binary = b"OFF BINARY\n".to_vec();
        off_binary.resize(134, 0);
        let cases: [(&[u8], Format); 23] = [
            (b"glTF\x02\x00\x00\x00", Format::Glb),
            (&exact_ply, Format::Stl),
            (&dated, Format::Stl),
            (&office, Format::Stl),
            (&json, Format::Stl),
            (&off_binary, Format::Off),
            (&streamed, Format::Stl),
            (&trailing, Format::Stl),
            (b"SOLID part\n facet normal 0 0 1\n", Format::Stl),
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
