//! Wavefront OBJ. Our own parser rather than `tobj`: it keeps the file's vertex order across
//! objects and groups (one mesh, one vertex per `v` line), never splits a vertex because of
//! texture or normal indices, and reports line numbers. Large files are cut at line boundaries
//! and the pieces parsed in parallel; relative (negative) indices depend on the number of
//! vertices before their line, so they are resolved after the pieces are joined.

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::scan::{before_end_mark, c_special, concat, parse_f64, show, starts};
use super::{LoadError, Location, counted, error, mesh_error, point_cloud};
use crate::mesh::{Mesh, MeshError};

/// Statements that carry nothing meshseg uses (texture and normal data, materials, grouping,
/// smoothing, lines, points, free-form geometry, and the free-form patches of the format's
/// versions before 3.0, which some old files still have).
const IGNORED: &[&[u8]] = &[
    b"vt",
    b"vn",
    b"vp",
    b"o",
    b"g",
    b"s",
    b"usemtl",
    b"mtllib",
    b"l",
    b"p",
    b"mg",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"usemap",
    b"maplib",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"call",
    b"csh",
    b"bsp",
    b"bzp",
    b"cdc",
    b"cdp",
    b"res",
];

/// Below this size a file is parsed in one piece: splitting costs more than it saves.
const MIN_PIECE: usize = 1 << 20;

/// A negative index, resolved once the number of vertices before its piece is known.
struct Relative {
    corner: usize,
    /// Vertices of this piece before the line.
    before: usize,
    /// The index as written (negative).
    index: i64,
    line: usize,
}

/// One piece of the file, parsed on its own.
#[derive(Default)]
struct Piece {
    positions: Vec<DVec3>,
    face_ends: Vec<u32>,
    corners: Vec<u32>,
    relative: Vec<Relative>,
}

/// A parse error in a piece, with the line counted from the piece's start (1-based).
struct PieceError {
    line: usize,
    reason: String,
}

/// The mesh, and how many faces were left out for having fewer than 3 distinct vertices
/// (only where `drop`: otherwise each is an error).
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, usize), LoadError> {
    let bytes = before_end_mark(bytes);
    let bounds = split(
        bytes,
        rayon::current_num_threads().min(bytes.len() / MIN_PIECE),
    );
    let results: Vec<Result<Piece, PieceError>> = bounds
        .par_windows(2)
        .map(|w| parse_piece(bytes.get(w[0]..w[1]).unwrap_or_default()))
        .collect();
    // Line number of each piece's first line, computed only when a message needs it.
    let first_line = |k: usize| 1 + count_newlines(bytes.get(..bounds[k]).unwrap_or_default());

    let mut pieces = Vec::with_capacity(results.len());
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(p) => pieces.push(p),
            Err(e) => {
                let line = first_line(k) + e.line - 1;
                return Err(error(path, Some(Location::Line(line)), e.reason));
            }
        }
    }

    let n_pos: usize = pieces.iter().map(|p| p.positions.len()).sum();
    let n_faces: usize = pieces.iter().map(|p| p.face_ends.len()).sum();
    let n_corners: usize = pieces.iter().map(|p| p.corners.len()).sum();
    if n_corners > u32::MAX as usize {
        return Err(error(
            path,
            None,
            "the file has more than 4294967295 face corners",
        ));
    }
    let corner_base = starts(pieces.iter().map(|p| p.corners.len()));
    // Zeroed in parallel too: DVec3 gets no zeroed allocation from `vec!`.
    let mut positions: Vec<DVec3> = (0..n_pos).into_par_iter().map(|_| DVec3::ZERO).collect();
    concat(
        &mut positions,
        pieces.iter().map(|p| &p.positions[..]),
        |x, _| x,
    );
    let mut corners = vec![0u32; n_corners];
    concat(
        &mut corners,
        pieces.iter().map(|p| &p.corners[..]),
        |x, _| x,
    );
    let mut offsets = vec![0u32; n_faces + 1];
    concat(
        &mut offsets[1..],
        pieces.iter().map(|p| &p.face_ends[..]),
        |end, k| end + corner_base[k],
    );
    let mut vertex_base = 0i64;
    for (k, p) in pieces.iter().enumerate() {
        for r in &p.relative {
            let v = vertex_base + r.before as i64 + r.index;
            let slot = corners.get_mut(corner_base[k] as usize + r.corner);
            match (u32::try_from(v), slot) {
                (Ok(v), Some(slot)) => *slot = v,
                _ => {
                    let line = first_line(k) + r.line - 1;
                    let reason = format!(
                        "relative vertex index {} points before the first vertex",
                        r.index
                    );
                    return Err(error(path, Some(Location::Line(line)), reason));
                }
            }
        }
        vertex_base += p.positions.len() as i64;
    }

    // No face statement at all (not all faces dropped as collapsed) is told as in OFF and PLY.
    let cloud = (offsets.len() <= 1).then_some(positions.len());
    Mesh::from_flat_dropping(positions, offsets, corners, drop).map_err(|e| {
        let face_at = |f| statement_line(bytes, b"f", f).map(Location::Line);
        match (e, cloud) {
            // Polylines are read past, so a file of them alone has no faces.
            (MeshError::NoFaces, Some(n)) if n > 0 => match statement_line(bytes, b"l", 0) {
                Some(line) => error(
                    path,
                    Some(Location::Line(line)),
                    format!(
                        "no faces, only lines ('l', polylines): {}",
                        counted(n, "vertex", "vertices")
                    ),
                ),
                None => point_cloud(path, None, n),
            },
            (MeshError::IndexOutOfRange { face, index, count }, _) => error(
                path,
                face_at(face),
                format!(
                    "vertex index {} is out of range: the file has {}",
                    u64::from(index) + 1,
                    counted(count, "vertex", "vertices")
                ),
            ),
            (e, _) => mesh_error(path, e, face_at, |v| {
                statement_line(bytes, b"v", v).map(Location::Line)
            }),
        }
    })
}

/// Cuts `bytes` into up to `parts` pieces at line starts (never inside a `\` continuation);
/// returns the piece boundaries, first 0 and last `bytes.len()`.
fn split(bytes: &[u8], parts: usize) -> Vec<usize> {
    let mut bounds = vec![0];
    for k in 1..parts {
        let mut p = (k * bytes.len() / parts).max(bounds.last().copied().unwrap_or(0));
        loop {
            match bytes
                .get(p..)
                .and_then(|s| s.iter().position(|&b| b == b'\n'))
            {
                Some(nl) => {
                    p += nl;
                    if !continued(bytes, p) {
                        break;
                    }
                    p += 1;
                }
                None => {
                    p = bytes.len();
                    break;
                }
            }
        }
        let start = p + 1;
        if start >= bytes.len() {
            break;
        }
        if start > bounds.last().copied().unwrap_or(0) {
            bounds.push(start);
        }
    }
    bounds.push(bytes.len());
    bounds
}

/// Whether the newline at `nl` is escaped by a `\` (line continuation), CRs between them
/// (`\r\r\n`, as a file converted twice has it, is a CR LF line end).
fn continued(bytes: &[u8], nl: usize) -> bool {
    let mut j = nl;
    while j > 0 && bytes.get(j - 1) == Some(&b'\r') {
        j -= 1;
    }
    j > 0 && bytes.get(j - 1) == Some(&b'\\')
}

fn count_newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// Moves `i` past the end of the logical line (following `\` continuations, but none from a
/// comment: see [`comment_end`]), counting lines.
fn skip_line(b: &[u8], mut i: usize, line: &mut usize) -> usize {
    while i < b.len() {
        let comment = b[i] == b'#';
        if comment {
            i = comment_end(b, i);
            if i == b.len() {
                break;
            }
        } else if b[i] != b'\n' {
            i += 1;
            continue;
        }
        *line += 1;
        if comment || !continued(b, i) {
            return i + 1;
        }
        i += 1;
    }
    i
}

/// The newline that ends the comment at `i` (or the end): a comment ends there, `\` or not,
/// since one naming a Windows folder (`# exported from D:\models\`) would otherwise take the
/// next statement with it.
fn comment_end(b: &[u8], i: usize) -> usize {
    b[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |n| i + n)
}

/// Skips blanks within a statement (and `\` continuations); true if a token follows on the
/// statement, false at its end (newline, comment or end of file).
#[inline]
fn skip_blank(b: &[u8], i: &mut usize, line: &mut usize) -> bool {
    while *i < b.len() {
        match b[*i] {
            b' ' | b'\t' | b'\r' | b'\x0c' => *i += 1,
            b'\\' => match continuation(b, *i) {
                Some(next) => {
                    *line += 1;
                    *i = next;
                }
                // A continuation into the file's end: the statement ends there.
                None if b[*i + 1..].iter().all(|&c| c == b'\r') => {
                    *i = b.len();
                    return false;
                }
                None => return true,
            },
            b'\n' | b'#' => return false,
            _ => return true,
        }
    }
    false
}

/// Where the line after the `\` at `i` starts, if it ends that line (CRs between them: `\r\r\n`
/// is a CR LF line end). Out of line: inside the hot loop of [`skip_blank`], it cost the 1M-face
/// torus's parse 9 M instructions.
#[cold]
#[inline(never)]
fn continuation(b: &[u8], i: usize) -> Option<usize> {
    let j = i + 1 + b[i + 1..].iter().take_while(|&&c| c == b'\r').count();
    (b.get(j) == Some(&b'\n')).then_some(j + 1)
}

#[inline]
fn token_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && !b[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// Where a comment or a line continuation written against a token (`1#top`, `3\` at a line's
/// end) starts in it, if one does. Looked for only in a token that does not read, so that the
/// hot path scans for blanks alone.
fn attached(token: &[u8]) -> Option<usize> {
    match super::scan::comment_start(token) {
        Some(k) => Some(k),
        None => token.ends_with(b"\\").then(|| token.len() - 1),
    }
}

/// Where the texture and normal indices after a corner's vertex index at `k` end (`/2`,
/// `/2/3`, `//3`, `/2/`): at most two fields, each after a slash, empty or an integer, as other
/// readers take them. meshseg does not use them, but `3/x` is garbage, not a corner.
#[inline]
fn texture_normal_end(b: &[u8], mut k: usize) -> usize {
    for _ in 0..2 {
        if b.get(k) != Some(&b'/') {
            break;
        }
        k += 1;
        if matches!(b.get(k), Some(b'-' | b'+')) && b.get(k + 1).is_some_and(u8::is_ascii_digit) {
            k += 1;
        }
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
    }
    k
}

fn fail<T>(line: usize, reason: impl Into<String>) -> Result<T, PieceError> {
    Err(PieceError {
        line,
        reason: reason.into(),
    })
}

fn parse_piece(b: &[u8]) -> Result<Piece, PieceError> {
    let mut piece = Piece::default();
    // Rough sizes, so that the vectors rarely grow: a face line is about 20 bytes, a vertex
    // line about 30, and meshes have about two faces per vertex.
    piece.positions.reserve(b.len() / 90);
    piece.face_ends.reserve(b.len() / 45);
    piece.corners.reserve(b.len() / 15);
    let mut i = 0;
    let mut line = 1;
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' | b'\x0c' => {
                i += 1;
                continue;
            }
            b'#' => {
                i = comment_end(b, i);
                continue;
            }
            _ => {}
        }
        let start = i;
        i = token_end(b, i);
        let keyword = &b[start..i];
        let statement_line = line;
        match keyword {
            b"v" => {
                let mut xyz = [0.0; 3];
                let mut n = 0;
                while skip_blank(b, &mut i, &mut line) {
                    let t = i;
                    i = token_end(b, i);
                    let mut token = &b[t..i];
                    // MSVC's `1.#INF00` reads as not finite, not as `1.` and a comment.
                    let x = match parse_f64(token) {
                        Some(x) => x,
                        None if c_special(token) => f64::NAN,
                        None => match attached(token)
                            .and_then(|k| Some((k, parse_f64(&token[..k])?)))
                        {
                            // The statement goes on from the comment or continuation.
                            Some((k, x)) => {
                                (token, i) = (&token[..k], t + k);
                                x
                            }
                            None => {
                                let found = show(token);
                                return fail(line, format!("expected a number, found '{found}'"));
                            }
                        },
                    };
                    if !x.is_finite() {
                        // A weight or colour is not used, but a file that holds a NaN there
                        // is damaged as surely as one that holds it in a coordinate.
                        let what = if n < 3 { "coordinate" } else { "value" };
                        return fail(
                            line,
                            format!("{what} '{}' is not a finite number", show(token)),
                        );
                    }
                    if n < 3 {
                        xyz[n] = x;
                    }
                    n += 1;
                }
                if !matches!(n, 3 | 4 | 6 | 7) {
                    return fail(
                        statement_line,
                        format!(
                            "a vertex needs 3 coordinates (optionally w or r g b), found {n} numbers"
                        ),
                    );
                }
                piece.positions.push(DVec3::from_array(xyz));
            }
            b"f" => {
                while skip_blank(b, &mut i, &mut line) {
                    let t = i;
                    let mut j = t;
                    // Signed as tobj reads an index, and as the texture and normal ones are;
                    // a digit, nearly always there, is told with one test.
                    let mut negative = false;
                    if !b.get(j).is_some_and(u8::is_ascii_digit)
                        && let Some(&sign @ (b'-' | b'+')) = b.get(j)
                    {
                        negative = sign == b'-';
                        j += 1;
                    }
                    let digits = j;
                    let mut v: u64 = 0;
                    while j < b.len() && b[j].is_ascii_digit() {
                        v = (v * 10 + u64::from(b[j] - b'0')).min(1 << 40);
                        j += 1;
                    }
                    // The corner's texture and normal indices are scanned as its bytes are,
                    // not after a scan for its end, which would cost a fifth of the parse.
                    i = texture_normal_end(b, j);
                    if i < b.len() && !b[i].is_ascii_whitespace() {
                        i = token_end(b, i);
                        // A comment or continuation written against the index, or in the
                        // texture and normal indices after it (`3/3#c`, `3/3\`), ends the
                        // corner.
                        if j > digits
                            && let Some(k) = attached(&b[j..i])
                        {
                            i = j + k;
                        }
                    }
                    if j == digits || (j < i && b[j] != b'/') {
                        return fail(
                            line,
                            format!("expected a vertex index, found '{}'", show(&b[t..i])),
                        );
                    }
                    if v == 0 {
                        return fail(line, "vertex index 0: OBJ indices start at 1");
                    }
                    if texture_normal_end(&b[..i], j) != i {
                        return fail(
                            line,
                            format!(
                                "expected texture and normal indices after the vertex index \
                                 (as in 1/2/3 or 1//3), found '{}'",
                                show(&b[t..i])
                            ),
                        );
                    }
                    if v > u64::from(u32::MAX) {
                        // As written: `v` is clamped, and holds no sign.
                        let text = show(&b[t..j]);
                        return fail(
                            line,
                            if negative {
                                format!(
                                    "relative vertex index {text} points before the first vertex"
                                )
                            } else {
                                format!("vertex index {text} is out of range")
                            },
                        );
                    }
                    if negative {
                        piece.relative.push(Relative {
                            corner: piece.corners.len(),
                            before: piece.positions.len(),
                            index: -(v as i64),
                            line,
                        });
                        piece.corners.push(0);
                    } else {
                        piece.corners.push(v as u32 - 1);
                    }
                }
                let Ok(end) = u32::try_from(piece.corners.len()) else {
                    return fail(line, "more than 4294967295 face corners");
                };
                piece.face_ends.push(end);
            }
            _ if IGNORED.contains(&keyword) => {
                i = skip_line(b, i, &mut line);
                continue;
            }
            _ => {
                return fail(line, format!("'{}' is not an OBJ statement", show(keyword)));
            }
        }
        // The statement is complete: only a comment may follow before the line ends.
        i = skip_line(b, i, &mut line);
    }
    Ok(piece)
}

/// The line of the `k`-th (0-based) statement starting with `keyword`: a slow second pass,
/// only for messages, so that parsing needs no per-face line table.
fn statement_line(b: &[u8], keyword: &[u8], k: usize) -> Option<usize> {
    let mut seen = 0;
    let mut line = 1;
    let mut i = 0;
    while i < b.len() {
        let this_line = line;
        let mut s = i;
        // The blanks `parse_piece` passes over before a statement, `\r` among them.
        while s < b.len() && matches!(b[s], b' ' | b'\t' | b'\r' | b'\x0c') {
            s += 1;
        }
        if b.get(s..token_end(b, s)) == Some(keyword) {
            if seen == k {
                return Some(this_line);
            }
            seen += 1;
        }
        i = skip_line(b, i, &mut line);
    }
    None
}
