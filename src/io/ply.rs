//! Stanford PLY, ASCII and binary of either byte order. Only `vertex` x/y/z and the face list
//! `vertex_indices` (or `vertex_index`) are read; every other property and element is skipped
//! by its declared type, lists included.

use std::path::Path;

use glam::DVec3;

use super::scan::{Binary, Tokens, parse_f64, parse_i64, show};
use super::{LoadError, Location, error, mesh_error, point_cloud};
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
}

struct Element {
    name: Vec<u8>,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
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
                    parse_f64(token)
                };
                match v {
                    Some(v) => Ok(Some(v)),
                    None => Err((
                        Some(Location::Line(t.line())),
                        format!("expected a number, found '{}'", show(token)),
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

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<Mesh, LoadError> {
    let (encoding, elements, body_start, header_lines) = header(bytes, path)?;
    let n_vertices = element(&elements, b"vertex").map_or(0, |e| e.count);
    let n_faces = element(&elements, b"face").map_or(0, |e| e.count);
    if element(&elements, b"vertex").is_none() {
        return Err(error(
            path,
            None,
            "the PLY header declares no vertex element",
        ));
    }
    if n_faces == 0 {
        return Err(point_cloud(path, None, n_vertices));
    }
    let body_bytes = bytes.get(body_start..).unwrap_or_default();
    let mut body = match encoding {
        Encoding::Ascii => Body::Ascii(Tokens::new(body_bytes, false)),
        Encoding::Little => Body::Binary(Binary::new(bytes, body_start, false)),
        Encoding::Big => Body::Binary(Binary::new(bytes, body_start, true)),
    };
    // ASCII line numbers count from the body's start; shift them to the file's.
    let shift = |loc: Option<Location>| match loc {
        Some(Location::Line(l)) => Some(Location::Line(l + header_lines)),
        other => other,
    };
    let mut data = Data::default();
    read_body(&elements, &mut body, body_bytes.len(), &mut data)
        .map_err(|(loc, reason)| error(path, shift(loc), reason))?;
    let Data {
        positions,
        offsets,
        corners,
        face_at,
    } = data;
    Mesh::from_flat(positions, offsets, corners).map_err(|e| {
        mesh_error(
            path,
            e,
            |f| shift(face_at.get(f).copied().flatten()),
            |_| None,
        )
    })
}

fn element<'e>(elements: &'e [Element], name: &[u8]) -> Option<&'e Element> {
    elements.iter().find(|e| e.name == name)
}

/// Parses the header; returns the encoding, the elements, where the body starts, and how many
/// lines the header has.
fn header(bytes: &[u8], path: &Path) -> Result<(Encoding, Vec<Element>, usize, usize), LoadError> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes
            .get(pos..)
            .and_then(|r| r.iter().position(|&b| b == b'\n'))
        else {
            return Err(error(
                path,
                Some(Location::Line(line_no.max(1))),
                "the PLY header has no end_header line",
            ));
        };
        let line = &bytes[pos..pos + len];
        pos += len + 1;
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
                if !version.starts_with(b"1") {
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
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    properties: Vec::new(),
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
    Ok((encoding, elements, pos, line_no))
}

#[derive(Default)]
struct Data {
    positions: Vec<DVec3>,
    offsets: Vec<u32>,
    corners: Vec<u32>,
    /// Where each face starts, for messages about it.
    face_at: Vec<Option<Location>>,
}

/// Reads the elements in header order; `remaining` (the body's size) caps reservations, since
/// the counts come from the file.
fn read_body(
    elements: &[Element],
    body: &mut Body,
    remaining: usize,
    data: &mut Data,
) -> Result<(), BodyError> {
    for element in elements {
        let ends_early = |body: &Body, k: usize| {
            (
                body.location(),
                format!(
                    "the file ends early: expected {} {}, found {k}",
                    element.count,
                    match element.name.as_slice() {
                        b"vertex" => "vertices".to_string(),
                        b"face" => "faces".to_string(),
                        name => format!("'{}' elements", show(name)),
                    }
                ),
            )
        };
        match element.name.as_slice() {
            b"vertex" => {
                let find = |n: &[u8]| element.properties.iter().position(|p| p.name == n);
                let (Some(x), Some(y), Some(z)) = (find(b"x"), find(b"y"), find(b"z")) else {
                    return Err((None, "the vertex element lacks x, y or z".into()));
                };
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
            b"face" => {
                let Some(list) = element.properties.iter().position(|p| {
                    matches!(p.kind, Kind::List { .. })
                        && (p.name == b"vertex_indices" || p.name == b"vertex_index")
                }) else {
                    return Err((None, "the face element has no vertex_indices list".into()));
                };
                data.offsets.reserve(element.count.min(remaining / 4) + 1);
                data.face_at.reserve(element.count.min(remaining / 4));
                data.offsets.push(0);
                for k in 0..element.count {
                    data.face_at.push(body.next_location());
                    for (i, p) in element.properties.iter().enumerate() {
                        match p.kind {
                            Kind::List { count, item } if i == list => {
                                let n = body.value(count)?.ok_or_else(|| ends_early(body, k))?;
                                if n < 0.0 {
                                    return Err((
                                        body.location(),
                                        format!("negative list length {n}"),
                                    ));
                                }
                                for _ in 0..n as usize {
                                    let at = body.location();
                                    let v = body.value(item)?.ok_or_else(|| ends_early(body, k))?;
                                    if !(0.0..=f64::from(u32::MAX)).contains(&v) || v.fract() != 0.0
                                    {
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
            }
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
