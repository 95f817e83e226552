//! Stanford PLY, ASCII and binary of either byte order. Only `vertex` x/y/z, the face list
//! `vertex_indices` (or `vertex_index`) and the same list of a `tristrips` element (triangle
//! strips, as some scanners wrote them, `-1` ending a strip) are read; every other property
//! and element is skipped by its declared type, lists included.
//!
//! Binary files whose vertices have fixed-size records, and whose faces all have the same
//! number of corners, are decoded in parallel, and so are ASCII files with a record per line;
//! anything else is read value by value.

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::lines::{self, Layout};
use super::scan::{Binary, Tokens, before_end_mark, first_bad, parse_c_float, parse_i64, show};
use super::{LoadError, Location, counted, error, mesh_error, point_cloud};
use crate::mesh::Mesh;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// The type's name in the PLY header, for an integer type.
    fn integer_name(self) -> Option<&'static str> {
        Some(match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 | Scalar::F64 => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

struct Property {
    name: Vec<u8>,
    kind: Kind,
    /// Its header line, for messages.
    line: usize,
}

struct Element {
    name: Vec<u8>,
    count: usize,
    properties: Vec<Property>,
    /// Its header line, for messages.
    line: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

impl Element {
    /// Whether the element takes any of the body: records of no properties take no bytes.
    fn holds_records(&self) -> bool {
        self.count > 0 && !self.properties.is_empty()
    }

    /// Which property is the list of vertex indices of a face or strip element.
    fn indices(&self) -> Option<usize> {
        self.properties.iter().position(Property::is_indices)
    }

    /// A property after the one at `first` that `same` takes for it too (a second `x`), which
    /// leaves which one the file means unknown.
    fn again(&self, first: usize, same: impl Fn(&Property) -> bool) -> Option<&Property> {
        self.properties[first + 1..].iter().find(|p| same(p))
    }
}

impl Property {
    fn is_indices(&self) -> bool {
        matches!(self.kind, Kind::List { .. })
            && (self.name == b"vertex_indices" || self.name == b"vertex_index")
    }
}

/// Reads values from the body in either encoding; errors are `(location, reason)`.
enum Body<'a> {
    Ascii(Tokens<'a>),
    Binary(Binary<'a>),
}

type BodyError = (Option<Location>, String);

impl Body<'_> {
    fn location(&self) -> Option<Location> {
        Some(match self {
            Body::Ascii(t) => Location::Line(t.line()),
            Body::Binary(b) => Location::Byte(b.pos() as u64),
        })
    }

    /// Where the next value is: the start of a record, for messages about the whole record.
    fn next_location(&mut self) -> Option<Location> {
        Some(match self {
            Body::Ascii(t) => Location::Line(t.next_line()),
            Body::Binary(b) => Location::Byte(b.pos() as u64),
        })
    }

    /// Reads one value of type `ty` as f64 (every PLY scalar fits exactly); `None` at the end.
    fn value(&mut self, ty: Scalar) -> Result<Option<f64>, BodyError> {
        match self {
            Body::Ascii(t) => {
                let Some(token) = t.next_token() else {
                    return Ok(None);
                };
                let v = if ty.is_integer() {
                    parse_i64(token).map(|v| v as f64)
                } else {
                    parse_c_float(token)
                };
                match v {
                    Some(v) => Ok(Some(v)),
                    None => Err((
                        Some(Location::Line(t.line())),
                        match ty.integer_name() {
                            Some(name) => format!(
                                "expected an integer (the property is {name}), found '{}'",
                                show(token)
                            ),
                            None => format!("expected a number, found '{}'", show(token)),
                        },
                    )),
                }
            }
            Body::Binary(b) => Ok(match ty {
                Scalar::I8 => b.array::<1>().map(|a| f64::from(i8::from_ne_bytes(a))),
                Scalar::U8 => b.array::<1>().map(|a| f64::from(a[0])),
                Scalar::I16 => b.array().map(|a| f64::from(i16::from_ne_bytes(a))),
                Scalar::U16 => b.array().map(|a| f64::from(u16::from_ne_bytes(a))),
                Scalar::I32 => b.i32().map(f64::from),
                Scalar::U32 => b.u32().map(f64::from),
                Scalar::F32 => b.f32().map(f64::from),
                Scalar::F64 => b.array().map(f64::from_ne_bytes),
            }),
        }
    }

    /// Skips `n` values of type `ty`; false if the data ends first.
    fn skip(&mut self, ty: Scalar, n: usize) -> Result<bool, BodyError> {
        if let Body::Binary(b) = self {
            return Ok(n
                .checked_mul(ty.size())
                .and_then(|len| b.take(len))
                .is_some());
        }
        for _ in 0..n {
            if self.value(ty)?.is_none() {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

/// The mesh, and how many faces were left out for having fewer than 3 distinct vertices
/// (only where `drop`: otherwise each is an error).
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, usize), LoadError> {
    let header = header(bytes, path)?;
    let Some(xyz) = header.xyz else {
        // Named at `end_header`, where the header is known to have none.
        return Err(error(
            path,
            Some(Location::Line(header.lines)),
            "the PLY header declares no vertex element",
        ));
    };
    // Named at its header line, before any of the body is read.
    // An empty element needs no list, since none is read.
    for e in header
        .elements
        .iter()
        .filter(|e| (e.name == b"face" || e.name == b"tristrips") && e.count > 0)
    {
        let Some(list) = e.indices() else {
            return Err(error(
                path,
                Some(Location::Line(e.line)),
                format!("the {} element has no vertex_indices list", show(&e.name)),
            ));
        };
        if let Some(again) = e.again(list, Property::is_indices) {
            return Err(error(
                path,
                Some(Location::Line(again.line)),
                format!(
                    "the {} element has a second vertex index list, {}: which one holds the \
                     corners cannot be told",
                    show(&e.name),
                    show(&again.name)
                ),
            ));
        }
    }
    let n_vertices = element(&header.elements, b"vertex").map_or(0, |e| e.count);
    // Every face and strip element is read, so all count (an empty first one included).
    let n_faces = header
        .elements
        .iter()
        .filter(|e| e.name == b"face" || e.name == b"tristrips")
        .fold(0usize, |n, e| n.saturating_add(e.count));
    if n_faces == 0 {
        return Err(point_cloud(path, None, n_vertices));
    }
    let body_bytes = bytes.get(header.body_start..).unwrap_or_default();
    let (body_bytes, layout) = match header.encoding {
        Encoding::Ascii => (
            before_end_mark(body_bytes),
            line_layout(&header.elements, xyz),
        ),
        Encoding::Little | Encoding::Big => (body_bytes, None),
    };
    if let Some(layout) = &layout
        && let Some((positions, offsets, corners)) =
            lines::parse(body_bytes, n_vertices, n_faces, layout)
        && let Ok(mesh) = Mesh::from_flat_dropping(positions, offsets, corners, drop)
    {
        return Ok(mesh);
    }
    let read = read_values(bytes, path, drop, &header, xyz);
    match &layout {
        Some(layout) => {
            let counts = (n_vertices, n_faces);
            lines::traced(read, path, body_bytes, header.lines + 1, counts, layout)
        }
        None => read,
    }
}

/// The body value by value: an ASCII record may run over several lines, and elements other
/// than vertices and faces are read past. Every message names its line or byte.
fn read_values(
    bytes: &[u8],
    path: &Path,
    drop: bool,
    header: &Header,
    xyz: [usize; 3],
) -> Result<(Mesh, usize), LoadError> {
    let Header {
        encoding,
        ref elements,
        body_start,
        lines: header_lines,
        ..
    } = *header;
    let body_bytes = bytes.get(body_start..).unwrap_or_default();
    let mut body = match encoding {
        Encoding::Ascii => Body::Ascii(Tokens::new(before_end_mark(body_bytes), false)),
        Encoding::Little => Body::Binary(Binary::new(bytes, body_start, false)),
        Encoding::Big => Body::Binary(Binary::new(bytes, body_start, true)),
    };
    // ASCII line numbers count from the body's start; shift them to the file's. A header that
    // ends the file without a line end has no line after it: its last line is named.
    let header_lines = match body_bytes.is_empty() && !bytes.ends_with(b"\n") {
        true => header_lines - 1,
        false => header_lines,
    };
    let shift = |loc: Option<Location>| match loc {
        Some(Location::Line(l)) => Some(Location::Line(l + header_lines)),
        other => other,
    };
    let mut data = Data::default();
    read_body(elements, xyz, &mut body, body_bytes.len(), &mut data)
        .map_err(|(loc, reason)| error(path, shift(loc), reason))?;
    let Data {
        positions,
        offsets,
        corners,
        face_at,
    } = data;
    let mesh = Mesh::from_flat_dropping(positions, offsets, corners, drop)
        .map_err(|e| mesh_error(path, e, |f| shift(face_at.get(f)), |_| None))?;
    // Text after the last record means the header and the body disagree: a count one short
    // would otherwise drop the last face without a word.
    if let Body::Ascii(t) = &mut body
        && let Some(token) = t.next_past_padding()
        && let Some(last) = elements.iter().rfind(|e| e.holds_records())
    {
        let reason = format!(
            "found '{}' after the last records the header counts ({}, {}): a count in the \
             header may be short",
            show(token),
            show(&last.name),
            counted(last.count, "record", "records")
        );
        return Err(error(path, shift(Some(Location::Line(t.line()))), reason));
    }
    // A binary body's bytes after the last record are left (padding, a line end), unless they
    // are whole faces more: a face count short.
    if let Body::Binary(b) = &body
        && let Some(more) = faces_after(b, elements, mesh.0.vertex_count())
    {
        let faces = elements
            .iter()
            .filter(|e| e.name == b"face")
            .fold(0usize, |n, e| n.saturating_add(e.count));
        let reason = format!(
            "{} the {} the header counts: a count in the header may be short",
            counted(more, "whole face follows", "whole faces follow"),
            counted(faces, "face", "faces")
        );
        return Err(error(path, Some(Location::Byte(b.pos() as u64)), reason));
    }
    Ok(mesh)
}

/// How many records of the last element with records, a face element, the bytes after `b`'s
/// position hold, each a list of 3 to 255 indices of the `n_vertices` vertices, with nothing
/// but padding (white space, NULs) after them; `None` where they do not. A guess, so taken
/// only where it is a safe one: indices of one byte are any text's bytes too.
fn faces_after(b: &Binary, elements: &[Element], n_vertices: usize) -> Option<usize> {
    let last = elements
        .iter()
        .rfind(|e| e.holds_records())
        .filter(|e| e.name == b"face")?;
    let list = last.indices()?;
    let data = b.data();
    let padding = |from: usize| {
        data.get(from..)
            .is_none_or(|rest| rest.iter().all(|&c| c == 0 || c.is_ascii_whitespace()))
    };
    let mut body = Body::Binary(Binary::new(data, b.pos(), b.big_endian()));
    let mut records = 0;
    while !matches!(body.location(), Some(Location::Byte(at)) if padding(at as usize)) {
        for (i, p) in last.properties.iter().enumerate() {
            match p.kind {
                Kind::List { item, .. } if i == list && item.size() == 1 => return None,
                Kind::List { count, item } if i == list => {
                    let n = body.value(count).ok()??;
                    if !(3.0..=255.0).contains(&n) {
                        return None;
                    }
                    for _ in 0..n as usize {
                        let v = body.value(item).ok()??;
                        if !is_vertex_index(v) || v as usize >= n_vertices {
                            return None;
                        }
                    }
                }
                kind => {
                    if !skip_property(&mut body, kind).ok()? {
                        return None;
                    }
                }
            }
        }
        records += 1;
    }
    (records > 0).then_some(records)
}

/// The layout of ASCII records for [`lines::parse`]: vertices then faces and no other element,
/// scalar vertex properties with x, y and z floating-point, and faces with one integer list of
/// indices among scalars. `None` for anything else, which the value-by-value reader takes.
fn line_layout(elements: &[Element], xyz: [usize; 3]) -> Option<Layout> {
    let [vertex, face] = elements else {
        return None;
    };
    if vertex.name != b"vertex" || face.name != b"face" {
        return None;
    }
    let scalars = |props: &[Property]| {
        props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(ty) => Some(ty.is_integer()),
                Kind::List { .. } => None,
            })
            .collect::<Option<Vec<bool>>>()
    };
    let vertex_types = scalars(&vertex.properties)?;
    if xyz.iter().any(|&i| vertex_types[i]) {
        return None;
    }
    let list = face.indices()?;
    let Kind::List { item, .. } = face.properties[list].kind else {
        return None;
    };
    if !item.is_integer() {
        return None;
    }
    Some(Layout {
        vertex: vertex_types,
        xyz,
        face_before: scalars(&face.properties[..list])?,
        face_after: scalars(&face.properties[list + 1..])?,
        ignore_extra: false,
        comments: false,
    })
}

fn element<'e>(elements: &'e [Element], name: &[u8]) -> Option<&'e Element> {
    elements.iter().find(|e| e.name == name)
}

/// What the header says: the encoding, the elements, where the body starts, how many lines
/// the header has, and which of the vertex element's properties are x, y and z (`None` where
/// there is no vertex element).
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    body_start: usize,
    lines: usize,
    xyz: Option<[usize; 3]>,
}

/// Parses the header, and checks that a vertex element has x, y and z as numbers.
fn header(bytes: &[u8], path: &Path) -> Result<Header, LoadError> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let rest = bytes.get(pos..).unwrap_or_default();
        if rest.is_empty() {
            return Err(error(
                path,
                Some(Location::Line(line_no.max(1))),
                "the PLY header has no end_header line",
            ));
        }
        // The last line may have no line end: an `end_header` there is the end of the file.
        let len = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
        let line = &rest[..len];
        pos = (pos + len + 1).min(bytes.len());
        line_no += 1;
        let at = Some(Location::Line(line_no));
        let words: Vec<&[u8]> = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty())
            .collect();
        if line_no == 1 {
            if words.as_slice() != [b"ply"] {
                return Err(error(
                    path,
                    at,
                    "not a PLY file: the first line is not 'ply'",
                ));
            }
            continue;
        }
        match words.as_slice() {
            [] => {}
            [b"comment" | b"obj_info", ..] => {}
            [b"end_header"] => break,
            [b"format", enc, version] => {
                if encoding.is_some() {
                    return Err(error(path, at, "a second format line"));
                }
                // Version 1, as `1`, `1.0` or `1.1` (not `10.0`).
                let major = version.split(|&b| b == b'.').next().unwrap_or_default();
                let minor_ok = version[major.len()..]
                    .strip_prefix(b".")
                    .is_none_or(|m| !m.is_empty() && m.iter().all(u8::is_ascii_digit));
                if major != b"1" || !minor_ok {
                    return Err(error(
                        path,
                        at,
                        format!("PLY version {} is not supported", show(version)),
                    ));
                }
                encoding = Some(match *enc {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::Little,
                    b"binary_big_endian" => Encoding::Big,
                    _ => {
                        return Err(error(
                            path,
                            at,
                            format!("unknown PLY format '{}'", show(enc)),
                        ));
                    }
                });
            }
            [b"element", name, count] => {
                let Some(count) = parse_i64(count).and_then(|c| usize::try_from(c).ok()) else {
                    return Err(error(
                        path,
                        at,
                        format!("bad element count '{}'", show(count)),
                    ));
                };
                // One set of positions: a second would replace or extend the first.
                if *name == b"vertex" && element(&elements, b"vertex").is_some() {
                    return Err(error(path, at, "a second vertex element"));
                }
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            [b"property", rest @ ..] => {
                let Some(element) = elements.last_mut() else {
                    return Err(error(path, at, "a property before any element"));
                };
                let ty = |name: &[u8]| {
                    Scalar::from_name(name).ok_or_else(|| {
                        error(path, at, format!("unknown PLY type '{}'", show(name)))
                    })
                };
                let (kind, name) = match rest {
                    [b"list", count, item, name] => {
                        let count = ty(count)?;
                        if !count.is_integer() {
                            return Err(error(path, at, "a list count must be an integer type"));
                        }
                        (
                            Kind::List {
                                count,
                                item: ty(item)?,
                            },
                            name,
                        )
                    }
                    [t, name] => (Kind::Scalar(ty(t)?), name),
                    _ => return Err(error(path, at, "malformed property line")),
                };
                element.properties.push(Property {
                    name: name.to_vec(),
                    kind,
                    line: line_no,
                });
            }
            _ => {
                return Err(error(
                    path,
                    at,
                    format!("unexpected PLY header line '{}'", show(line.trim_ascii())),
                ));
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(error(
            path,
            Some(Location::Line(line_no)),
            "the PLY header has no format line",
        ));
    };
    let xyz = match element(&elements, b"vertex") {
        Some(vertex) => Some(
            coordinates(vertex)
                .map_err(|(line, reason)| error(path, Some(Location::Line(line)), reason))?,
        ),
        None => None,
    };
    Ok(Header {
        encoding,
        elements,
        body_start: pos,
        lines: line_no,
        xyz,
    })
}

/// Which of the vertex element's properties are x, y and z; or the header line to name and
/// why they will not do.
fn coordinates(vertex: &Element) -> Result<[usize; 3], (usize, String)> {
    let find = |n: &[u8]| vertex.properties.iter().position(|p| p.name == n);
    let (Some(x), Some(y), Some(z)) = (find(b"x"), find(b"y"), find(b"z")) else {
        let missing: Vec<&str> = ["x", "y", "z"]
            .into_iter()
            .filter(|n| find(n.as_bytes()).is_none())
            .collect();
        let names = match missing.as_slice() {
            [one] => one.to_string(),
            [a, b] => format!("{a} and {b}"),
            _ => "x, y and z".into(),
        };
        return Err((vertex.line, format!("the vertex element lacks {names}")));
    };
    for (i, name) in [(x, "x"), (y, "y"), (z, "z")] {
        if let Some(again) = vertex.again(i, |p| p.name == name.as_bytes()) {
            return Err((
                again.line,
                format!(
                    "the vertex element has a second property {name} (the first at line {}): \
                     which one is the coordinate cannot be told",
                    vertex.properties[i].line
                ),
            ));
        }
    }
    if let Some(p) = [x, y, z]
        .map(|i| &vertex.properties[i])
        .into_iter()
        .find(|p| matches!(p.kind, Kind::List { .. }))
    {
        let what = format!(
            "the vertex element's {} is a list, not a number",
            show(&p.name)
        );
        return Err((p.line, what));
    }
    Ok([x, y, z])
}

#[derive(Default)]
struct Data {
    positions: Vec<DVec3>,
    offsets: Vec<u32>,
    corners: Vec<u32>,
    /// Where each face starts, for messages about it.
    face_at: FaceAt,
}

/// Where each face starts: listed as read, or every `stride` bytes from `base` for records of
/// one size.
enum FaceAt {
    Each(Vec<Option<Location>>),
    Stride { base: usize, stride: usize },
}

impl Default for FaceAt {
    fn default() -> Self {
        FaceAt::Each(Vec::new())
    }
}

impl Data {
    /// Where each face read so far starts, to be extended by more faces; the offsets start.
    fn take_face_at(&mut self) -> Vec<Option<Location>> {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        match std::mem::take(&mut self.face_at) {
            FaceAt::Each(v) => v,
            stride => (0..self.offsets.len() - 1).map(|f| stride.get(f)).collect(),
        }
    }
}

impl FaceAt {
    fn get(&self, f: usize) -> Option<Location> {
        match self {
            FaceAt::Each(v) => v.get(f).copied().flatten(),
            FaceAt::Stride { base, stride } => Some(Location::Byte((base + f * stride) as u64)),
        }
    }
}

/// One binary scalar at byte `at` as f64, NaN past the end of the data.
#[inline]
fn decode(bytes: &[u8], at: usize, ty: Scalar, big_endian: bool) -> f64 {
    #[inline]
    fn get<const N: usize>(bytes: &[u8], at: usize, big_endian: bool) -> Option<[u8; N]> {
        let mut a: [u8; N] = bytes.get(at..at.checked_add(N)?)?.try_into().ok()?;
        if big_endian {
            a.reverse();
        }
        Some(a)
    }
    let (b, at, be) = (bytes, at, big_endian);
    match ty {
        Scalar::I8 => get::<1>(b, at, be).map(|a| f64::from(a[0] as i8)),
        Scalar::U8 => get::<1>(b, at, be).map(|a| f64::from(a[0])),
        Scalar::I16 => get(b, at, be).map(|a| f64::from(i16::from_le_bytes(a))),
        Scalar::U16 => get(b, at, be).map(|a| f64::from(u16::from_le_bytes(a))),
        Scalar::I32 => get(b, at, be).map(|a| f64::from(i32::from_le_bytes(a))),
        Scalar::U32 => get(b, at, be).map(|a| f64::from(u32::from_le_bytes(a))),
        Scalar::F32 => get(b, at, be).map(|a| f64::from(f32::from_le_bytes(a))),
        Scalar::F64 => get(b, at, be).map(f64::from_le_bytes),
    }
    .unwrap_or(f64::NAN)
}

/// The byte offset of each property within a record and the record's size, if every property
/// is a scalar.
fn fixed_layout(properties: &[Property]) -> Option<(Vec<usize>, usize)> {
    let mut offsets = Vec::with_capacity(properties.len());
    let mut size = 0;
    for p in properties {
        let Kind::Scalar(ty) = p.kind else {
            return None;
        };
        offsets.push(size);
        size += ty.size();
    }
    Some((offsets, size))
}

/// Binary vertices of fixed-size records, decoded in parallel; `None` where the records are
/// not of one size or the data ends early (the value-by-value reader then says where).
fn fixed_vertices(
    b: &mut Binary,
    element: &Element,
    xyz: [usize; 3],
) -> Result<Option<Vec<DVec3>>, BodyError> {
    let Some((offsets, stride)) = fixed_layout(&element.properties) else {
        return Ok(None);
    };
    let (bytes, base, big) = (b.data(), b.pos(), b.big_endian());
    let Some(len) = element.count.checked_mul(stride) else {
        return Ok(None);
    };
    if base.checked_add(len).is_none_or(|end| end > bytes.len()) {
        return Ok(None);
    }
    let field = |k: usize, i: usize| {
        let Kind::Scalar(ty) = element.properties[xyz[i]].kind else {
            return f64::NAN;
        };
        decode(bytes, base + k * stride + offsets[xyz[i]], ty, big)
    };
    let positions: Vec<DVec3> = (0..element.count)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|k| DVec3::new(field(k, 0), field(k, 1), field(k, 2)))
        .collect();
    if let Some(bad) = first_bad(&positions, |p| !p.is_finite()) {
        return Err((
            Some(Location::Byte((base + bad * stride) as u64)),
            "vertex has a coordinate that is not a finite number".into(),
        ));
    }
    b.take(len);
    Ok(Some(positions))
}

/// Face offsets, corners, and where each face starts.
type FixedFaces = (Vec<u32>, Vec<u32>, FaceAt);

/// Binary faces whose records all have the same size (scalars besides the index list, and
/// lists of one length), decoded in parallel: offsets, corners and where the faces start.
/// `None` where they do not (the value-by-value reader then takes them).
fn fixed_faces(
    b: &mut Binary,
    element: &Element,
    list: usize,
) -> Result<Option<FixedFaces>, BodyError> {
    let Kind::List { count, item } = element.properties[list].kind else {
        return Ok(None);
    };
    let (before, after) = (
        fixed_layout(&element.properties[..list]),
        fixed_layout(&element.properties[list + 1..]),
    );
    let (Some((_, before)), Some((_, after))) = (before, after) else {
        return Ok(None);
    };
    let (bytes, base, big) = (b.data(), b.pos(), b.big_endian());
    let corners_per_face = decode(bytes, base + before, count, big);
    if !(1.0..=255.0).contains(&corners_per_face) {
        return Ok(None);
    }
    let n = corners_per_face as usize;
    let stride = before + count.size() + n * item.size() + after;
    let fits = element
        .count
        .checked_mul(stride)
        .and_then(|len| base.checked_add(len))
        .is_some_and(|end| end <= bytes.len());
    if !fits {
        return Ok(None);
    }
    // Within the data, so no product below overflows.
    let total = element.count * n;
    if u32::try_from(total).is_err() {
        return Ok(None);
    }
    let same_length = (0..element.count)
        .into_par_iter()
        .with_min_len(1 << 14)
        .all(|f| decode(bytes, base + f * stride + before, count, big) == corners_per_face);
    if !same_length {
        return Ok(None);
    }
    let at = |c: usize| base + (c / n) * stride + before + count.size() + (c % n) * item.size();
    // Invalid values become u32::MAX (out of range for any mesh); only if one turns up is the
    // first invalid value looked for, to name it.
    let corners: Vec<u32> = (0..total)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|c| {
            let v = decode(bytes, at(c), item, big);
            if is_vertex_index(v) {
                v as u32
            } else {
                u32::MAX
            }
        })
        .collect();
    if first_bad(&corners, |&c| c == u32::MAX).is_some()
        && let Some(bad) = (0..total).find(|&c| !is_vertex_index(decode(bytes, at(c), item, big)))
    {
        return Err((
            Some(Location::Byte(at(bad) as u64)),
            format!(
                "vertex index {} is out of range",
                decode(bytes, at(bad), item, big)
            ),
        ));
    }
    let offsets = (0..=element.count as u32)
        .into_par_iter()
        .map(|f| f * n as u32)
        .collect();
    b.take(element.count * stride);
    Ok(Some((offsets, corners, FaceAt::Stride { base, stride })))
}

/// Reads the elements in header order, the vertices' coordinates from properties `xyz`;
/// `remaining` (the body's size) caps reservations, since the counts come from the file.
fn read_body(
    elements: &[Element],
    [x, y, z]: [usize; 3],
    body: &mut Body,
    remaining: usize,
    data: &mut Data,
) -> Result<(), BodyError> {
    for element in elements {
        let ends_early = |body: &Body, k: usize| {
            (
                body.location(),
                format!(
                    "the file ends early: expected {}, found {k}",
                    match element.name.as_slice() {
                        b"vertex" => counted(element.count, "vertex", "vertices"),
                        b"face" => counted(element.count, "face", "faces"),
                        name => counted(
                            element.count,
                            &format!("'{}' element", show(name)),
                            &format!("'{}' elements", show(name)),
                        ),
                    }
                ),
            )
        };
        match element.name.as_slice() {
            b"vertex" => {
                if let Body::Binary(b) = body
                    && let Some(positions) = fixed_vertices(b, element, [x, y, z])?
                {
                    data.positions = positions;
                    continue;
                }
                data.positions.reserve(element.count.min(remaining / 3));
                for k in 0..element.count {
                    let start = body.next_location();
                    let mut xyz = [0.0; 3];
                    for (i, p) in element.properties.iter().enumerate() {
                        let slot = [x, y, z].iter().position(|&j| j == i);
                        match (p.kind, slot) {
                            (Kind::Scalar(ty), Some(s)) => {
                                xyz[s] = body.value(ty)?.ok_or_else(|| ends_early(body, k))?;
                            }
                            (kind, _) => {
                                if !skip_property(body, kind)? {
                                    return Err(ends_early(body, k));
                                }
                            }
                        }
                    }
                    if !xyz.iter().all(|v| v.is_finite()) {
                        return Err((
                            start,
                            "vertex has a coordinate that is not a finite number".into(),
                        ));
                    }
                    data.positions.push(DVec3::from_array(xyz));
                }
            }
            // An empty element needs no list: the header's check passes it over too.
            b"face" | b"tristrips" if element.count == 0 => {}
            name @ (b"face" | b"tristrips") => {
                let Some(list) = element.indices() else {
                    return Err((
                        None,
                        format!("the {} element has no vertex_indices list", show(name)),
                    ));
                };
                if name == b"tristrips" {
                    read_strips(element, list, body, data, ends_early)?;
                    continue;
                }
                if data.offsets.is_empty()
                    && let Body::Binary(b) = body
                    && let Some((offsets, corners, face_at)) = fixed_faces(b, element, list)?
                {
                    (data.offsets, data.corners, data.face_at) = (offsets, corners, face_at);
                    continue;
                }
                data.offsets.reserve(element.count.min(remaining / 4) + 1);
                let mut face_at = data.take_face_at();
                face_at.reserve(element.count.min(remaining / 4));
                for k in 0..element.count {
                    face_at.push(body.next_location());
                    for (i, p) in element.properties.iter().enumerate() {
                        match p.kind {
                            Kind::List { count, item } if i == list => {
                                // Where each value starts: a text record may span lines.
                                let at = body.next_location();
                                let n = body.value(count)?.ok_or_else(|| ends_early(body, k))?;
                                if n < 0.0 {
                                    return Err((at, format!("negative list length {n}")));
                                }
                                for j in 0..n as usize {
                                    let at = body.next_location();
                                    // Which list ran out, and by how much: a count of 3e9 read
                                    // as "expected 1 face, found 0" alone.
                                    let short = |body: &Body| {
                                        let (at, why) = ends_early(body, k);
                                        let of = counted(n as usize, "vertex", "vertices");
                                        (at, format!("{why} (face {k} lists {of}, {j} there)"))
                                    };
                                    let v = body.value(item)?.ok_or_else(|| short(body))?;
                                    if !is_vertex_index(v) {
                                        return Err((
                                            at,
                                            format!("vertex index {v} is out of range"),
                                        ));
                                    }
                                    data.corners.push(v as u32);
                                }
                            }
                            kind => {
                                if !skip_property(body, kind)? {
                                    return Err(ends_early(body, k));
                                }
                            }
                        }
                    }
                    let Ok(end) = u32::try_from(data.corners.len()) else {
                        return Err((body.location(), "more than 4294967295 face corners".into()));
                    };
                    data.offsets.push(end);
                }
                data.face_at = FaceAt::Each(face_at);
            }
            // Records of no properties take no bytes, however many the header says.
            _ if element.properties.is_empty() => {}
            _ => {
                for k in 0..element.count {
                    for p in &element.properties {
                        if !skip_property(body, p.kind)? {
                            return Err(ends_early(body, k));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// The `tristrips` element: each record's list is strips of vertex indices separated by `-1`.
fn read_strips(
    element: &Element,
    list: usize,
    body: &mut Body,
    data: &mut Data,
    ends_early: impl Fn(&Body, usize) -> BodyError,
) -> Result<(), BodyError> {
    let mut face_at = data.take_face_at();
    let mut strip: Vec<u32> = Vec::new();
    // Faces of elements read before, which the strips' count in messages leaves out.
    let before = data.offsets.len() - 1;
    for k in 0..element.count {
        let record = body.next_location();
        for (i, p) in element.properties.iter().enumerate() {
            match p.kind {
                Kind::List { count, item } if i == list => {
                    let at = body.next_location();
                    let n = body.value(count)?.ok_or_else(|| ends_early(body, k))?;
                    if n < 0.0 {
                        return Err((at, format!("negative list length {n}")));
                    }
                    // A strip of a byte a vertex makes a triangle of some 44 bytes (its index
                    // held, its corners, offset and location): a file far smaller than the
                    // memory it needs is refused as such, not aborted on or killed for it.
                    // The message is made only when needed: records may be many and short.
                    let takes =
                        |more: String| (at, format!("its strip of {n} vertices takes {more}"));
                    if n > 65536.0
                        && let Some((need, free)) = super::short_of_memory(n as u64 * 44)
                    {
                        let more =
                            format!("at least {need}, more than the {free} this process can have");
                        return Err(takes(more));
                    }
                    if strip.try_reserve(n as usize).is_err() {
                        return Err(takes("more memory than this process can have".into()));
                    }
                    for _ in 0..n as usize {
                        let at = body.next_location();
                        let v = body.value(item)?.ok_or_else(|| ends_early(body, k))?;
                        // The separator is -1, which a list of uint stores as 2^32 - 1.
                        if v == -1.0 || (item == Scalar::U32 && v == f64::from(u32::MAX)) {
                            strip_triangles(&strip, data, &mut face_at, record, before)?;
                            strip.clear();
                        } else if is_vertex_index(v) {
                            strip.push(v as u32);
                        } else {
                            return Err((at, format!("vertex index {v} is out of range")));
                        }
                    }
                    strip_triangles(&strip, data, &mut face_at, record, before)?;
                    strip.clear();
                }
                kind => {
                    if !skip_property(body, kind)? {
                        return Err(ends_early(body, k));
                    }
                }
            }
        }
    }
    data.face_at = FaceAt::Each(face_at);
    Ok(())
}

/// Appends a strip's triangles: triangle `t` is its vertices `t, t+1, t+2`, every other one
/// reversed to keep the strip's orientation. Triangles with a repeated vertex only join strips,
/// and are left out.
fn strip_triangles(
    strip: &[u32],
    data: &mut Data,
    face_at: &mut Vec<Option<Location>>,
    record: Option<Location>,
    before: usize,
) -> Result<(), BodyError> {
    // Under an address-space limit, the growth the strips' count check leaves (many short
    // strips) is refused here.
    let most = strip.len().saturating_sub(2);
    let room = data.corners.try_reserve(3 * most).is_ok()
        && data.offsets.try_reserve(most).is_ok()
        && face_at.try_reserve(most).is_ok();
    if !room {
        let n = data.offsets.len() - 1 - before + most;
        return Err((
            record,
            format!("its strips' {n} triangles take more memory than this process can have"),
        ));
    }
    for (t, w) in strip.windows(3).enumerate() {
        let [a, b, c] = [w[0], w[1], w[2]];
        if a == b || b == c || a == c {
            continue;
        }
        data.corners
            .extend(if t % 2 == 0 { [a, b, c] } else { [b, a, c] });
        let Ok(end) = u32::try_from(data.corners.len()) else {
            return Err((record, "more than 4294967295 face corners".into()));
        };
        data.offsets.push(end);
        face_at.push(record);
    }
    Ok(())
}

/// Whether a list value read as f64 is a vertex index (a whole number that fits a u32).
fn is_vertex_index(v: f64) -> bool {
    (0.0..=f64::from(u32::MAX)).contains(&v) && v.fract() == 0.0
}

/// Skips one property value (a whole list for list properties); false if the data ends.
fn skip_property(body: &mut Body, kind: Kind) -> Result<bool, BodyError> {
    match kind {
        Kind::Scalar(ty) => body.skip(ty, 1),
        Kind::List { count, item } => match body.value(count)? {
            Some(n) if n >= 0.0 => body.skip(item, n as usize),
            Some(n) => Err((body.location(), format!("negative list length {n}"))),
            None => Ok(false),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A little-endian PLY of two triangles or, with `quad`, a triangle and a quad.
    fn file(quad: bool) -> Vec<u8> {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
            property float y\nproperty float z\nelement face 2\n\
            property list uchar int vertex_indices\nend_header\n"
            .to_vec();
        for p in [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ] {
            p.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        }
        let faces: [&[i32]; 2] = if quad {
            [&[0, 1, 2], &[0, 1, 2, 3]]
        } else {
            [&[0, 1, 2], &[0, 2, 3]]
        };
        for f in faces {
            b.push(f.len() as u8);
            f.iter().for_each(|i| b.extend_from_slice(&i.to_le_bytes()));
        }
        b
    }

    #[test]
    fn fixed_records_take_the_parallel_path_and_others_do_not() {
        for quad in [false, true] {
            let bytes = file(quad);
            let Header {
                elements,
                body_start,
                xyz,
                ..
            } = header(&bytes, Path::new("t.ply")).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(xyz, Some([0, 1, 2]));
            let mut b = Binary::new(&bytes, body_start, false);
            let v = fixed_vertices(&mut b, &elements[0], [0, 1, 2]).expect("valid");
            assert_eq!(v.map(|v| v.len()), Some(4));
            let f = fixed_faces(&mut b, &elements[1], 0).expect("valid");
            match f {
                Some((offsets, corners, _)) => {
                    assert!(!quad);
                    assert_eq!((offsets, corners), (vec![0, 3, 6], vec![0, 1, 2, 0, 2, 3]));
                    assert_eq!(b.pos(), bytes.len());
                }
                None => assert!(quad, "two triangles are records of one size"),
            }
        }
    }
}
