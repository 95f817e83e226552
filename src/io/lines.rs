//! Text bodies with one record per line, parsed in parallel: OFF and ASCII PLY. Both formats let
//! a record run over several lines, but files almost never do. Where one does, or anything else
//! is not as expected (a bad number, too few lines), [`parse`] gives up and the format's
//! sequential reader reads the file again, so that its messages name their lines; [`traced`]
//! then tells where a line out of step put the records after it out of place.

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::scan::{
    Tokens, comment_start, concat, filled, parse_c_float, parse_i64, running_starts, starts,
};
use super::{LoadError, Location, counted, error};
use crate::mesh::Mesh;

/// What a record line holds, in tokens.
pub(crate) struct Layout {
    /// The tokens of a vertex line (`true`: an integer), and which are x, y and z.
    pub vertex: Vec<bool>,
    pub xyz: [usize; 3],
    /// The tokens of a face line before its vertex count and after its indices.
    pub face_before: Vec<bool>,
    pub face_after: Vec<bool>,
    /// Tokens beyond those are ignored (OFF) rather than refused (PLY, whose records are
    /// sequences of tokens, so that a longer line would shift the next record).
    pub ignore_extra: bool,
    /// `#` starts a comment (OFF).
    pub comments: bool,
}

impl Layout {
    /// OFF's: x, y, z first on a vertex line and the count first on a face line, anything
    /// after ignored, `#` comments.
    pub fn off() -> Layout {
        Layout {
            vertex: vec![false; 3],
            xyz: [0, 1, 2],
            face_before: Vec::new(),
            face_after: Vec::new(),
            ignore_extra: true,
            comments: true,
        }
    }
}

/// Positions, face offsets and face corners.
pub(crate) type Records = (Vec<DVec3>, Vec<u32>, Vec<u32>);

/// Bytes per piece of parallel work.
const PIECE: usize = 1 << 18;

/// Reads `n_vertices` vertex lines and then `n_faces` face lines from `body` (blank lines and
/// comments skipped); `None` where the body is not one record per line as `layout` says, or
/// holds lines after the last record (which the format's reader names).
pub(crate) fn parse(
    body: &[u8],
    n_vertices: usize,
    n_faces: usize,
    layout: &Layout,
) -> Option<Records> {
    let bounds = split(body);
    let pieces: Vec<&[u8]> = bounds.windows(2).map(|w| &body[w[0]..w[1]]).collect();
    let records: Vec<usize> = pieces
        .par_iter()
        .map(|p| lines(p, layout.comments).count())
        .collect();
    if records.iter().sum::<usize>() != n_vertices + n_faces {
        return None;
    }
    let first = running_starts(records.iter().copied(), 0);
    let parts: Vec<Part> = pieces
        .par_iter()
        .zip(first)
        .map(|(p, first)| piece(p, first, n_vertices, layout))
        .collect::<Option<_>>()?;
    let n_corners: usize = parts.iter().map(|p| p.corners.len()).sum();
    u32::try_from(n_corners).ok()?;
    // The counting pass and the parsing pass see the same lines; checked all the same, since
    // the joins below need the totals exact.
    let total = |len: fn(&Part) -> usize| parts.iter().map(len).sum::<usize>();
    if total(|p| p.positions.len()) != n_vertices || total(|p| p.ends.len()) != n_faces {
        return None;
    }
    let mut positions = filled(n_vertices, DVec3::ZERO);
    concat(
        &mut positions,
        parts.iter().map(|p| &p.positions[..]),
        |x, _| x,
    );
    let mut corners = vec![0u32; n_corners];
    concat(&mut corners, parts.iter().map(|p| &p.corners[..]), |x, _| x);
    // Each piece's face ends, shifted by the corners before it.
    let base = starts(parts.iter().map(|p| p.corners.len()));
    let mut offsets = vec![0u32; n_faces + 1];
    concat(
        &mut offsets[1..],
        parts.iter().map(|p| &p.ends[..]),
        |x, k| x + base[k],
    );
    Some((positions, offsets, corners))
}

/// One piece's records; `ends` are its faces' ends within its `corners`.
#[derive(Default)]
struct Part {
    positions: Vec<DVec3>,
    ends: Vec<u32>,
    corners: Vec<u32>,
}

/// Cuts `body` into pieces of about [`PIECE`] bytes at line starts.
fn split(body: &[u8]) -> Vec<usize> {
    let mut bounds = vec![0];
    let mut at = 0;
    while at + PIECE < body.len() {
        let Some(nl) = memchr::memchr(b'\n', &body[at + PIECE..]) else {
            break;
        };
        at += PIECE + nl + 1;
        bounds.push(at);
    }
    bounds.push(body.len());
    bounds
}

/// Whether a line holds a token.
#[inline]
fn has_token(line: &[u8]) -> bool {
    line.iter().any(|b| !b.is_ascii_whitespace())
}

/// The record lines of a piece: lines with a token, comments cut off. Nearly every line's
/// first byte decides, so the cost is finding the line ends, which memchr does many bytes at a
/// time.
fn lines(piece: &[u8], comments: bool) -> impl Iterator<Item = &[u8]> {
    numbered_lines(piece, comments).map(|(_, line)| line)
}

/// [`lines`], each with its 0-based line number in the piece.
fn numbered_lines(piece: &[u8], comments: bool) -> impl Iterator<Item = (usize, &[u8])> {
    // One search of the piece spares one per line in the usual file without comments.
    let comments = comments && memchr::memchr(b'#', piece).is_some();
    let mut start = 0;
    memchr::memchr_iter(b'\n', piece)
        .chain([piece.len()])
        .enumerate()
        .filter_map(move |(n, end)| {
            let mut line = &piece[start..end];
            start = end + 1;
            if comments && let Some(hash) = comment_start(line) {
                line = &line[..hash];
            }
            has_token(line).then_some((n, line))
        })
}

/// The tokens of a line, separated by ASCII whitespace.
fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut i = 0;
    std::iter::from_fn(move || {
        while line.get(i).is_some_and(u8::is_ascii_whitespace) {
            i += 1;
        }
        let start = i;
        while line.get(i).is_some_and(|b| !b.is_ascii_whitespace()) {
            i += 1;
        }
        (i > start).then(|| &line[start..i])
    })
}

/// A token that must be a number (an integer where `integer`).
fn number(token: &[u8], integer: bool) -> Option<f64> {
    if integer {
        parse_i64(token).map(|v| v as f64)
    } else {
        parse_c_float(token)
    }
}

/// Parses a piece whose first record line is record `first`.
fn piece(piece: &[u8], first: usize, n_vertices: usize, layout: &Layout) -> Option<Part> {
    let mut part = Part::default();
    for (r, line) in (first..).zip(lines(piece, layout.comments)) {
        let mut t = tokens(line);
        if r < n_vertices {
            let mut xyz = [0.0; 3];
            for (k, &integer) in layout.vertex.iter().enumerate() {
                let v = number(t.next()?, integer)?;
                if let Some(axis) = layout.xyz.iter().position(|&a| a == k) {
                    xyz[axis] = v;
                }
            }
            if !xyz.iter().all(|v| v.is_finite()) {
                return None;
            }
            part.positions.push(DVec3::from_array(xyz));
        } else {
            // A face: [`parse`] counted the lines, so the records end with the body.
            for &integer in &layout.face_before {
                number(t.next()?, integer)?;
            }
            let n = u32::try_from(parse_i64(t.next()?)?).ok()?;
            for _ in 0..n {
                part.corners
                    .push(u32::try_from(parse_i64(t.next()?)?).ok()?);
            }
            for &integer in &layout.face_after {
                number(t.next()?, integer)?;
            }
            part.ends.push(u32::try_from(part.corners.len()).ok()?);
        }
        if !layout.ignore_extra && t.next().is_some() {
            return None;
        }
    }
    Some(part)
}

/// The sequential reader's result, traced to a record line that holds too few values (or,
/// where extra values are refused, too many) in a body of exactly one line per record. The
/// reader takes values in sequence, so every record after such a line is read out of place:
/// an error it ends in is told where it comes from, and so are faces left out for having fewer
/// than three distinct vertices, which the misreading makes (faces left out that were read in
/// step are the file's own).
pub(crate) fn traced(
    read: Result<(Mesh, usize), LoadError>,
    path: &Path,
    body: &[u8],
    first_line: usize,
    counts: (usize, usize),
    layout: &Layout,
) -> Result<(Mesh, usize), LoadError> {
    let traceable = match &read {
        Ok((_, 0)) => false,
        Ok(_) => true,
        Err(e) => matches!(e.location, Some(Location::Line(_)) | None),
    };
    if !traceable {
        return read;
    }
    let in_step = || !layout.ignore_extra && in_step_as_a_stream(body, counts, layout, 3);
    if !a_line_each(body, counts, layout.comments) {
        // Records over lines or several on one, read in step, are the file's way of writing.
        if in_step() {
            return read;
        }
        return match miscounted(body, first_line, counts, layout) {
            Some((lines, first_face)) => {
                let then = match &read {
                    Err(e) => match e.location {
                        Some(Location::Line(line)) => {
                            format!("the file then fails at line {line}: {}", e.reason)
                        }
                        _ => format!("the file then fails: {}", e.reason),
                    },
                    Ok((_, 1)) => "a face read so has fewer than 3 distinct vertices".into(),
                    Ok((_, n)) => format!("{n} faces read so have fewer than 3 distinct vertices"),
                };
                Err(error(
                    path,
                    Some(Location::Line(first_face)),
                    format!(
                        "the header counts {}, but the body has {} before this one, the first \
                         face's, so the records are read out of place; {then}",
                        counted(counts.0, "vertex", "vertices"),
                        counted(lines, "vertex line", "vertex lines"),
                    ),
                ))
            }
            None => read,
        };
    }
    if in_step() {
        return read;
    }
    let failed = match &read {
        Err(LoadError {
            location: Some(Location::Line(line)),
            ..
        }) => Some(*line),
        _ => None,
    };
    let walk = out_of_step(body, first_line, counts, layout, failed);
    let left_out = |(line, n)| match n {
        1 => format!("a face read so has fewer than 3 distinct vertices, at line {line}"),
        n => format!(
            "{n} faces read so have fewer than 3 distinct vertices, the first at line {line}"
        ),
    };
    let (then, misfit) = match (&read, walk.left_out) {
        (Ok(_), Some((m, first))) => (left_out((first, walk.left_out_count)), m),
        (Ok(_), None) => return read,
        (
            Err(LoadError {
                location: Some(Location::Line(line)),
                reason,
                ..
            }),
            _,
        ) => match walk.at_end {
            Some(m) => (format!("the file then fails at line {line}: {reason}"), m),
            None => return read,
        },
        // Such as no faces left once those were left out.
        (Err(e), left_out) => match left_out.map(|(m, _)| m).or(walk.at_end) {
            Some(m) => (format!("the file then fails: {}", e.reason), m),
            None => return read,
        },
    };
    Err(error(
        path,
        Some(Location::Line(misfit.line)),
        format!(
            "a {} on this line takes {}, but the line holds {}, so the values after it \
             are read out of place; {then}",
            misfit.what, misfit.wanted, misfit.found
        ),
    ))
}

/// Where a body of records that take a line each has the header's face count but another
/// vertex count: its lines are a run of vertex lines (as many values as a vertex has) and then
/// exactly as many face lines (a count and that many indices, and in OFF, which ignores values
/// after a record's, any after them: a face's colour) as there are faces. The run's length, and
/// the file's line of the first face.
fn miscounted(
    body: &[u8],
    first_line: usize,
    (n_vertices, n_faces): (usize, usize),
    layout: &Layout,
) -> Option<(usize, usize)> {
    // A face line, of exactly its values or (`colour`, in OFF) more.
    let face_like = |line: &[u8], colour: bool| {
        let mut t = tokens(line).skip(layout.face_before.len());
        let n = t
            .next()
            .and_then(parse_i64)
            .and_then(|n| usize::try_from(n).ok());
        n.is_some_and(|n| {
            let (found, wanted) = (t.count(), n + layout.face_after.len());
            found == wanted || colour && found > wanted
        })
    };
    let mut lines = numbered_lines(body, layout.comments).peekable();
    let (mut run, mut last) = (0, None);
    while let Some((_, l)) = lines.next_if(|(_, l)| tokens(l).count() == layout.vertex.len()) {
        (run, last) = (run + 1, Some(l));
    }
    // A run that ends in a line that is a face's too (`2 0 1`, a vertex or a face of two
    // corners) may be a vertex short, or the faces one over.
    if last.is_some_and(|l| face_like(l, false)) {
        return None;
    }
    let &(first_face, _) = lines.peek()?;
    let mut faces = 0;
    for (_, line) in lines {
        if !face_like(line, layout.ignore_extra) {
            return None;
        }
        faces += 1;
    }
    (run > 0 && run != n_vertices && faces == n_faces).then_some((run, first_line + first_face))
}

/// Whether `body` holds as many lines with values (comments cut off where `comments`) as it
/// has records, `(vertices, faces)`.
pub(crate) fn a_line_each(
    body: &[u8],
    (n_vertices, n_faces): (usize, usize),
    comments: bool,
) -> bool {
    numbered_lines(body, comments).count() == n_vertices + n_faces
}

/// Whether some line of `body`, each line read as one record in order (`counts.0` vertices,
/// then faces), holds more values than its record takes: records that share a line.
pub(crate) fn a_line_holds_more(
    body: &[u8],
    (n_vertices, _): (usize, usize),
    layout: &Layout,
) -> bool {
    numbered_lines(body, layout.comments)
        .enumerate()
        .any(|(i, (_, line))| {
            let found = tokens(line).count();
            if i < n_vertices {
                return found > layout.vertex.len();
            }
            let before = layout.face_before.len();
            let n = tokens(line)
                .nth(before)
                .and_then(parse_i64)
                .and_then(|n| usize::try_from(n).ok());
            n.is_some_and(|n| found > before + 1 + n + layout.face_after.len())
        })
}

/// Whether the records, read value by value whatever the lines, take every value of `body`
/// and no more, each of its kind (an integer where the property is one, an index a count of
/// at least `least` indices), as `layout` has them: then the lines that do not end their
/// records (two vertices on one, and a face over two lines) are the file's way of writing, not
/// a misreading.
pub(crate) fn in_step_as_a_stream(
    body: &[u8],
    (n_vertices, n_faces): (usize, usize),
    layout: &Layout,
    least: usize,
) -> bool {
    let mut t = Tokens::new(body, layout.comments);
    let values = |t: &mut Tokens, kinds: &[bool]| {
        kinds
            .iter()
            .all(|&integer| t.next_token().and_then(|v| number(v, integer)).is_some())
    };
    let index = |t: &mut Tokens| {
        t.next_token()
            .and_then(parse_i64)
            .is_some_and(|i| u32::try_from(i).is_ok())
    };
    if !(0..n_vertices).all(|_| values(&mut t, &layout.vertex)) {
        return false;
    }
    for _ in 0..n_faces {
        let count = values(&mut t, &layout.face_before)
            .then(|| t.next_token())
            .flatten()
            .and_then(parse_i64)
            .and_then(|n| usize::try_from(n).ok());
        match count {
            Some(n)
                if n >= least
                    && (0..n).all(|_| index(&mut t))
                    && values(&mut t, &layout.face_after) => {}
            _ => return false,
        }
    }
    t.next_token().is_none()
}

/// A record line that holds a number of values other than its record takes.
#[derive(Clone, Copy)]
struct Misfit {
    line: usize,
    what: &'static str,
    found: usize,
    wanted: Wanted,
}

/// How many values a record on a misfit line takes.
#[derive(Clone, Copy)]
enum Wanted {
    Exactly(usize),
    AtLeast(usize),
}

/// As "3 values", "1 value", "at least 2 values".
impl std::fmt::Display for Wanted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n, least) = match *self {
            Wanted::Exactly(n) => (n, ""),
            Wanted::AtLeast(n) => (n, "at least "),
        };
        let noun = if n == 1 { "value" } else { "values" };
        write!(f, "{least}{n} {noun}")
    }
}

/// What reading the records as the reader does finds.
struct Walk {
    /// The line from which the values are out of step where the walk stops.
    at_end: Option<Misfit>,
    /// The first face read out of step with fewer than 3 distinct vertices (the line out of
    /// step, and the face's line), and how many such faces there are.
    left_out: Option<(Misfit, usize)>,
    left_out_count: usize,
}

/// The record lines of `body` (whose first line is `first_line` of the file, and which holds a
/// line for each record) from which the reader's values are out of step, found by reading the
/// records as the reader does, up to the record that starts at line `failed` or to the end: in
/// PLY, from a record that does not end with its own line until one does (a short line and
/// then a long one put the values back in step); in OFF, from a record that takes values from
/// the next line, since the reader then passes over the rest of that line, which puts it a
/// line behind for good (no line holds two records). The record that fails is out of step where
/// it starts within a line; whether it was meant to (a record that shares a line with the rest
/// of the one before) cannot be told from the lines, and a misreading is the likelier.
fn out_of_step(
    body: &[u8],
    first_line: usize,
    (n_vertices, n_faces): (usize, usize),
    layout: &Layout,
    failed: Option<usize>,
) -> Walk {
    let mut t = Tokens::new(body, layout.comments).numbered_from(first_line);
    let mut record_lines = numbered_lines(body, layout.comments).map(|(n, _)| first_line + n);
    let mut walk = Walk {
        at_end: None,
        left_out: None,
        left_out_count: 0,
    };
    let mut since = None;
    let mut indices = Vec::new();
    for r in 0..n_vertices + n_faces {
        let Some(own_line) = record_lines.next() else {
            break;
        };
        let mut first = t.clone();
        let Some(_) = first.next_token() else { break };
        let (start, start_pos) = (first.line(), first.pos());
        // The records that start at the failure are read too: one that is itself out of step
        // with its line (a long line) is where the values left it.
        let at_failure = failed.is_some_and(|f| start == f);
        if failed.is_some_and(|f| start > f) {
            break;
        }
        let (what, wanted, known) = if r < n_vertices {
            let wanted = layout.vertex.len();
            ("vertex", wanted, Wanted::Exactly(wanted))
        } else {
            let mut ahead = t.clone();
            let count = (0..=layout.face_before.len())
                .map(|_| ahead.next_token())
                .last()
                .flatten();
            // The reader fails on a count that is no count too.
            let Some(n) = count
                .and_then(parse_i64)
                .and_then(|n| usize::try_from(n).ok())
            else {
                break;
            };
            let wanted = layout.face_before.len() + 1 + n + layout.face_after.len();
            // A count read from a later line is not this face's: only the values up to a
            // count are known to be wanted.
            let known = if ahead.line() == start {
                Wanted::Exactly(wanted)
            } else {
                Wanted::AtLeast(layout.face_before.len() + 1)
            };
            ("face", wanted, known)
        };
        let misfit = || Misfit {
            line: start,
            what,
            found: tokens(line_around(body, start_pos, layout.comments)).count(),
            wanted: known,
        };
        let (was, face) = (since, r >= n_vertices);
        let first_index = layout.face_before.len() + 1;
        indices.clear();
        for k in 0..wanted {
            let Some(token) = t.next_token() else {
                // A record the values run out in, from a line before the failure: its count,
                // or the values before it, took more than the lines hold.
                walk.at_end = since.or_else(|| (!at_failure).then(misfit));
                return walk;
            };
            if face && k >= first_index && k < wanted - layout.face_after.len() {
                indices.extend(parse_i64(token).and_then(|i| u32::try_from(i).ok()));
            }
        }
        let ends_line = {
            let mut next = t.clone();
            next.next_token().is_none() || next.line() != t.line()
        };
        if layout.ignore_extra {
            if since.is_none() && t.line() > start {
                since = Some(misfit());
            }
            t.skip_line();
        } else if ends_line && t.line() == own_line {
            if !at_failure {
                since = None;
            }
        } else {
            since = since.or_else(|| Some(misfit()));
        }
        // A face the reader leaves out, read out of place (one that ends in step again was
        // still read from where the values had left their lines).
        if face
            && crate::mesh::distinct_count(&indices) < 3
            && let Some(m) = was.or(since)
        {
            walk.left_out_count += 1;
            walk.left_out.get_or_insert((m, start));
        }
    }
    walk.at_end = since;
    walk
}

/// The line of `body` that holds byte `at`, comments cut off where `comments`.
fn line_around(body: &[u8], at: usize, comments: bool) -> &[u8] {
    let at = at.min(body.len());
    let start = memchr::memrchr(b'\n', &body[..at]).map_or(0, |i| i + 1);
    let end = memchr::memchr(b'\n', &body[at..]).map_or(body.len(), |i| at + i);
    let line = &body[start..end];
    match comment_start(line) {
        Some(hash) if comments => &line[..hash],
        _ => line,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_over_pieces_and_what_gives_up() {
        // Enough lines for several pieces, with blank lines, comments and extra values.
        let mut body = String::new();
        let n = 40_000;
        for k in 0..n {
            body.push_str(&format!("{k} {}.5 -{k}e-3 # vertex {k}\n\n", k % 7));
        }
        for k in 0..n - 2 {
            body.push_str(&format!("3 {k} {} {}  255 0 0\n", k + 1, k + 2));
            // Now and then a comment line, a line of blanks and a CRLF ending, so that some
            // pieces of faces have comments and others have none.
            if k % 9000 == 0 {
                body.push_str("   # a comment, 3 1 2 3\n \t \r\n\t3 0 1 2\r\n");
                body.push_str(&format!("3 {} {} {}\n", k + 1, k + 2, k + 3));
            }
        }
        assert!(body.len() > 4 * PIECE);
        // Each of the 5 interruptions adds two faces.
        let faces = n - 2 + 2 * 5;
        let (p, offsets, corners) =
            parse(body.as_bytes(), n, faces, &Layout::off()).expect("one per line");
        assert_eq!(p.len(), n);
        assert_eq!(p[12345], DVec3::new(12345.0, 4.5, -12.345));
        assert_eq!(offsets.len(), faces + 1);
        assert_eq!(offsets[faces], 3 * faces as u32);
        assert_eq!(&corners[3..12], &[0, 1, 2, 1, 2, 3, 1, 2, 3]);
        assert_eq!(
            &corners[3 * 9002..3 * 9005],
            &[9000, 9001, 9002, 0, 1, 2, 9001, 9002, 9003]
        );
        // Too few records, a record over two lines, a bad number: given up.
        assert!(parse(body.as_bytes(), n, faces + 1, &Layout::off()).is_none());
        let split = body.replacen("3 5 6 7", "3 5\n6 7", 1);
        assert!(parse(split.as_bytes(), n, faces, &Layout::off()).is_none());
        let bad = body.replacen("3 5 6 7", "3 5 x 7", 1);
        assert!(parse(bad.as_bytes(), n, faces, &Layout::off()).is_none());
        // PLY's exact token counts refuse the extra values.
        let strict = Layout {
            ignore_extra: false,
            comments: false,
            ..Layout::off()
        };
        let plain: String = body
            .lines()
            .map(|l| l.split('#').next().unwrap_or_default().trim_end())
            .collect::<Vec<_>>()
            .join("\n");
        assert!(parse(plain.as_bytes(), n, faces, &strict).is_none());
    }
}
