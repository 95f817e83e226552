//! Object File Format (Geomview OFF and its `[ST][C][N]OFF` variants), text and `OFF BINARY`.
//! Vertex lines may carry colours, normals or texture coordinates after the position, and face
//! lines a colour after the indices: only positions and indices are read.

use std::path::Path;

use glam::DVec3;

use super::lines::{self, Layout};
use super::scan::{Binary, Tokens, before_end_mark, parse_c_float, parse_i64, show};
use super::{LoadError, Location, counted, error, mesh_error, point_cloud};
use crate::mesh::Mesh;

/// Which optional per-vertex values the header announces (they matter for binary files, and for
/// text files only where their records are not a line each: text files put a vertex per line,
/// so extra values are simply skipped).
#[derive(Default)]
struct Variant {
    texture: bool,
    colour: bool,
    normal: bool,
    /// `nOFF`: the vertices' dimension comes before the counts.
    dimension: bool,
}

impl Variant {
    /// Floats per vertex in `OFF BINARY` (colours are RGBA there).
    fn binary_floats(&self) -> usize {
        3 + if self.normal { 3 } else { 0 }
            + if self.colour { 4 } else { 0 }
            + if self.texture { 2 } else { 0 }
    }
}

/// The mesh, and how many faces were left out for having fewer than 3 distinct vertices
/// (only where `drop`: otherwise each is an error).
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, usize), LoadError> {
    // Text ends at DOS's end-of-file mark; a binary body is read from `bytes`, whose prefix
    // this is.
    let text = before_end_mark(bytes);
    let mut t = Tokens::new(text, true);
    let at = |line: usize| Some(Location::Line(line));
    let Some(keyword) = t.next_token() else {
        return Err(error(
            path,
            None,
            "no OFF header: the file holds only comments",
        ));
    };
    // The keyword is optional in Geomview's format: a file may begin with its counts.
    let (variant, glued) = if keyword.iter().all(u8::is_ascii_digit) {
        (Variant::default(), Some(keyword))
    } else {
        let (keyword, glued) = glued_count(keyword);
        let variant = header(keyword).map_err(|reason| error(path, at(t.line()), reason))?;
        (variant, glued)
    };

    let mut peek = t.clone();
    if glued.is_none() && peek.next_on_line() == Some(b"BINARY") {
        let start = bytes
            .get(peek.pos()..)
            .and_then(|rest| rest.iter().position(|&b| b == b'\n'))
            .map_or(bytes.len(), |nl| peek.pos() + nl + 1);
        return parse_binary(bytes, start, &variant, path, drop);
    }

    let mut glued = glued;
    // nOFF's dimension, which must be 3 (run into the keyword as a count may be).
    if variant.dimension {
        let token = glued.take().or_else(|| t.next_token());
        let dimension = token.and_then(parse_i64);
        if dimension != Some(3) {
            let found = token.map_or("the end of the file".to_string(), |s| {
                format!("'{}'", show(s))
            });
            return Err(error(
                path,
                at(t.line()),
                format!("nOFF of dimension {found}: meshseg reads 3D meshes"),
            ));
        }
    }
    let mut count = |what: &str| -> Result<usize, LoadError> {
        let token = glued.take().or_else(|| t.next_token());
        token
            .and_then(parse_i64)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| {
                let found = token.map_or("the end of the file".to_string(), |s| {
                    format!("'{}'", show(s))
                });
                error(
                    path,
                    at(t.line()),
                    format!("expected the {what} count in the OFF header, found {found}"),
                )
            })
    };
    let n_vertices = count("vertex")?;
    let n_faces = count("face")?;
    // The edge count is often left out. It is taken on the counts' line, or alone on the line
    // after it where a line of three or more numbers follows, a vertex's (it was read as the
    // first vertex's x; a vertex written a coordinate or two to a line is read as one still).
    if t.next_on_line().is_none() {
        let mut peek = t.clone();
        peek.skip_line();
        if peek.next_token().and_then(parse_i64).is_some() && peek.next_on_line().is_none() {
            let mut vertex = peek.clone();
            vertex.skip_line();
            let three = vertex.next_token().is_some()
                && vertex.next_on_line().is_some()
                && vertex.next_on_line().is_some();
            if three {
                t = peek;
            }
        }
    }
    t.skip_line();

    // A vertex or face per line, as nearly every file has them, is read in parallel; the
    // reader below takes anything else, and finds what is wrong where the fast path gives up.
    let layout = Layout::off();
    let rest = text.get(t.pos()..).unwrap_or_default();
    let fast = (n_faces > 0)
        .then(|| lines::parse(rest, n_vertices, n_faces, &layout))
        .flatten()
        .and_then(|(positions, offsets, corners)| {
            Mesh::from_flat_dropping(positions, offsets, corners, drop).ok()
        });
    if let Some(mesh @ (_, 0)) = fast {
        return Ok(mesh);
    }

    let first_line = t.line() + 1;
    let counts = (n_vertices, n_faces);
    let fast_read = fast.is_some();
    let read = match fast {
        Some(mesh) => Ok(mesh),
        None => read_records(t.clone(), bytes, counts, None, path, drop),
    };
    // Geomview's OFF is free-format: records may share lines (two vertices on one, a face
    // over two). A file whose values fill its records exactly, each a vertex's values or a
    // face's count and indices, is read so where a record a line does not read it whole: it
    // fails, or leaves faces out where some line does not hold one record (where each does,
    // values after a face's indices are its colour, which a stream would read as records).
    // Where as many lines as records hold values, a line a value short is likelier, and the
    // stream's values may fill the counts by chance (a cube's 12 triangles read as 11 faces,
    // some of one or two corners, left out on request): the stream is taken there where every
    // face it reads has 3 corners or more, or where some line holds more values than its
    // record (which a record over two lines then needs, unless the next record's count is
    // read from the wrapped values). One with vertex colours, which may be 3 or 4 values and
    // end with their line, cannot be read so, and is read a record a line.
    let a_line_each = lines::a_line_each(rest, counts, layout.comments);
    let stream_may = match &read {
        Err(_) => true,
        Ok((_, 0)) => false,
        Ok(_) => !a_line_each,
    };
    if stream_may && !variant.colour {
        let values = variant.binary_floats();
        let stream = Layout {
            vertex: vec![false; values],
            ..Layout::off()
        };
        let in_step = |least| lines::in_step_as_a_stream(rest, counts, &stream, least);
        let taken = if a_line_each {
            in_step(3) || lines::a_line_holds_more(rest, counts, &stream) && in_step(0)
        } else {
            in_step(0)
        };
        if taken {
            return read_records(t, bytes, counts, Some(values - 3), path, drop);
        }
    }
    if fast_read {
        return read;
    }
    lines::traced(read, path, rest, first_line, counts, &layout)
}

/// The records after the header, value by value: a record may run over several lines, and
/// anything after its values on its last line is passed over, unless the records are read as
/// a stream of values (`stream`: how many values follow a vertex's position). Every message
/// names its line.
fn read_records(
    mut t: Tokens,
    bytes: &[u8],
    (n_vertices, n_faces): (usize, usize),
    stream: Option<usize>,
    path: &Path,
    drop: bool,
) -> Result<(Mesh, usize), LoadError> {
    let at = |line: usize| Some(Location::Line(line));
    // Counts come from the file: cap the reservation by what the file could hold.
    let mut positions = Vec::with_capacity(n_vertices.min(bytes.len() / 6));
    for k in 0..n_vertices {
        let mut xyz = [0.0; 3];
        for x in &mut xyz {
            let Some(token) = t.next_token() else {
                return Err(error(
                    path,
                    at(t.line()),
                    format!(
                        "the file ends early: expected {}, found {k}",
                        counted(n_vertices, "vertex", "vertices")
                    ),
                ));
            };
            *x = match parse_c_float(token) {
                Some(v) if v.is_finite() => v,
                Some(_) => {
                    return Err(error(
                        path,
                        at(t.line()),
                        format!("coordinate '{}' is not a finite number", show(token)),
                    ));
                }
                None => {
                    return Err(error(
                        path,
                        at(t.line()),
                        format!("expected a vertex coordinate, found '{}'", show(token)),
                    ));
                }
            };
        }
        positions.push(DVec3::from_array(xyz));
        match stream {
            // Values the stream was checked to hold.
            Some(after) => (0..after).for_each(|_| _ = t.next_token()),
            None => t.skip_line(),
        }
    }
    if n_faces == 0 {
        return Err(point_cloud(path, at(t.line()), n_vertices));
    }

    let mut offsets = Vec::with_capacity(n_faces.min(bytes.len() / 8) + 1);
    let mut corners = Vec::with_capacity(n_faces.min(bytes.len() / 8) * 3);
    let mut face_lines = Vec::with_capacity(offsets.capacity());
    offsets.push(0u32);
    for k in 0..n_faces {
        // Within a face, how many vertices it lists and how many are there: a count of 3e9
        // read as "expected 1 face, found 0" alone.
        let ends_early = |t: &Tokens, within: Option<(i64, i64)>| {
            let listed = within.map_or(String::new(), |(n, there)| {
                format!(" (face {k} lists {n} vertices, {there} there)")
            });
            error(
                path,
                at(t.line()),
                format!(
                    "the file ends early: expected {}, found {k}{listed}",
                    counted(n_faces, "face", "faces")
                ),
            )
        };
        let Some(token) = t.next_token() else {
            return Err(ends_early(&t, None));
        };
        face_lines.push(t.line());
        let Some(n) = parse_i64(token).filter(|&n| n >= 0) else {
            return Err(error(
                path,
                at(t.line()),
                format!("expected a face's vertex count, found '{}'", show(token)),
            ));
        };
        for there in 0..n {
            let Some(token) = t.next_token() else {
                return Err(ends_early(&t, Some((n, there))));
            };
            match parse_i64(token).map(u32::try_from) {
                Some(Ok(v)) => corners.push(v),
                Some(Err(_)) => {
                    return Err(error(
                        path,
                        at(t.line()),
                        format!("vertex index {} is out of range", show(token)),
                    ));
                }
                None => {
                    return Err(error(
                        path,
                        at(t.line()),
                        format!("expected a vertex index, found '{}'", show(token)),
                    ));
                }
            }
        }
        let Ok(end) = u32::try_from(corners.len()) else {
            return Err(error(
                path,
                at(t.line()),
                "more than 4294967295 face corners",
            ));
        };
        offsets.push(end);
        if stream.is_none() {
            t.skip_line();
        }
    }
    let mesh = Mesh::from_flat_dropping(positions, offsets, corners, drop).map_err(|e| {
        mesh_error(
            path,
            e,
            |f| face_lines.get(f).copied().and_then(at),
            |_| None,
        )
    })?;
    // Values after the last face mean the header and the body disagree: a count one short
    // would otherwise drop the last face without a word.
    if let Some(token) = t.next_past_padding() {
        return Err(error(
            path,
            at(t.line()),
            format!(
                "found '{}' after the {} the header counts: a count in the header may be short",
                show(token),
                counted(n_faces, "face", "faces")
            ),
        ));
    }
    Ok(mesh)
}

/// Splits a vertex count run into the keyword (`OFF490 518 0`, as many files of the ModelNet
/// data set have it) off the keyword.
fn glued_count(keyword: &[u8]) -> (&[u8], Option<&[u8]>) {
    match keyword.windows(3).position(|w| w == b"OFF") {
        Some(i) if keyword.len() > i + 3 && keyword[i + 3..].iter().all(u8::is_ascii_digit) => {
            (&keyword[..i + 3], Some(&keyword[i + 3..]))
        }
        _ => (keyword, None),
    }
}

/// Reads the `[ST][C][N][4][n]OFF` keyword (4D is refused; nOFF's dimension is read after it).
fn header(keyword: &[u8]) -> Result<Variant, String> {
    let mut rest = keyword;
    let mut variant = Variant::default();
    let flag = |prefix: &[u8], rest: &mut &[u8]| -> bool {
        match rest.strip_prefix(prefix) {
            Some(r) => {
                *rest = r;
                true
            }
            None => false,
        }
    };
    variant.texture = flag(b"ST", &mut rest);
    variant.colour = flag(b"C", &mut rest);
    variant.normal = flag(b"N", &mut rest);
    let four = flag(b"4", &mut rest);
    let any_dimension = flag(b"n", &mut rest);
    if rest != b"OFF" {
        return Err(format!(
            "expected an OFF header ([ST][C][N]OFF), found '{}'",
            show(keyword)
        ));
    }
    if four {
        return Err("4OFF (4D vertices) is not supported: meshseg reads 3D meshes".into());
    }
    variant.dimension = any_dimension;
    Ok(variant)
}

/// `OFF BINARY`: big-endian i32 counts, f32 vertex values, and faces as i32 `n`, `n` indices,
/// i32 colour count and that many f32 colour values.
fn parse_binary(
    bytes: &[u8],
    start: usize,
    variant: &Variant,
    path: &Path,
    drop: bool,
) -> Result<(Mesh, usize), LoadError> {
    let mut r = Binary::new(bytes, start, true);
    let at = |r: &Binary| Some(Location::Byte(r.pos() as u64));
    if variant.dimension {
        let pos = at(&r);
        match r.i32() {
            Some(3) => {}
            n => {
                let found = n.map_or("the end of the file".to_string(), |n| n.to_string());
                let reason = format!("nOFF of dimension {found}: meshseg reads 3D meshes");
                return Err(error(path, pos, reason));
            }
        }
    }
    let ends_early =
        |r: &Binary, what: &str| error(path, at(r), format!("the file ends early: {what}"));
    // A count, never negative: in a face, a negative one would read as none, and every field
    // after it out of step. `early`: what the file lacks if it ends there.
    let count = |r: &mut Binary, what: &str, early: &str| -> Result<usize, LoadError> {
        let pos = at(r);
        match r.i32() {
            Some(n) => usize::try_from(n)
                .map_err(|_| error(path, pos, format!("negative {what} count ({n})"))),
            None => Err(ends_early(r, early)),
        }
    };
    let n_vertices = count(&mut r, "vertex", "expected the vertex count")?;
    let n_faces = count(&mut r, "face", "expected the face count")?;
    count(&mut r, "edge", "expected the edge count")?;
    let floats = variant.binary_floats();
    let mut positions = Vec::with_capacity(n_vertices.min(bytes.len() / 12));
    for k in 0..n_vertices {
        let pos = at(&r);
        let mut values = [0.0f64; 3];
        for j in 0..floats {
            let Some(x) = r.f32() else {
                return Err(ends_early(
                    &r,
                    &format!(
                        "expected {}, found {k}",
                        counted(n_vertices, "vertex", "vertices")
                    ),
                ));
            };
            if let Some(v) = values.get_mut(j) {
                *v = f64::from(x);
            }
        }
        if !values.iter().all(|v| v.is_finite()) {
            return Err(error(
                path,
                pos,
                "vertex has a coordinate that is not a finite number",
            ));
        }
        positions.push(DVec3::from_array(values));
    }
    if n_faces == 0 {
        return Err(point_cloud(path, None, n_vertices));
    }
    let mut offsets = vec![0u32];
    let mut corners = Vec::new();
    let mut face_at = Vec::new();
    for k in 0..n_faces {
        let lacking = format!("expected {}, found {k}", counted(n_faces, "face", "faces"));
        let early = |r: &Binary| ends_early(r, &lacking);
        face_at.push(r.pos() as u64);
        let n = count(&mut r, "face vertex", &lacking)?;
        for _ in 0..n {
            let pos = at(&r);
            let v = r.i32().ok_or_else(|| early(&r))?;
            corners.push(
                u32::try_from(v)
                    .map_err(|_| error(path, pos, format!("vertex index {v} is out of range")))?,
            );
        }
        let colours = count(&mut r, "face colour", &lacking)?;
        for _ in 0..colours {
            r.f32().ok_or_else(|| early(&r))?;
        }
        let Ok(end) = u32::try_from(corners.len()) else {
            return Err(error(path, at(&r), "more than 4294967295 face corners"));
        };
        offsets.push(end);
    }
    Mesh::from_flat_dropping(positions, offsets, corners, drop).map_err(|e| {
        mesh_error(
            path,
            e,
            |f| face_at.get(f).map(|&b| Location::Byte(b)),
            |_| None,
        )
    })
}
