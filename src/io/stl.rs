//! STL, binary and ASCII. STL stores three positions per triangle and no shared vertices, so
//! coincident positions are welded. Binary files may begin with "solid" too, so the format is
//! decided by whether the size matches the binary layout (`84 + 50 * triangles`), and otherwise
//! by whether the file is text that begins with "solid".

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::scan::{
    Tokens, before_end_mark, c_special, concat, filled, first_bad, parse_c_float, parse_f64,
    running_starts, show, starts,
};
use super::weld::{F32Key, Welded, weld_exact, weld_facets, weld_keys};
use super::{LoadError, Location, counted, error};
use crate::mesh::Mesh;

/// Whether `bytes` are read as a binary STL (whose bytes are never lines).
pub(crate) fn is_binary(bytes: &[u8]) -> bool {
    Layout::of(bytes).records.is_some()
}

/// How a file's bytes are read.
struct Layout {
    declared: Option<u32>,
    binary_size: Option<u64>,
    /// Text that begins with "solid", less any byte order mark.
    solid: bool,
    looks_ascii: bool,
    /// The records of a binary file.
    records: Option<usize>,
}

impl Layout {
    fn of(bytes: &[u8]) -> Layout {
        let declared = bytes
            .get(80..84)
            .and_then(|c| c.try_into().ok())
            .map(u32::from_le_bytes);
        let len = bytes.len() as u64;
        let binary_size = declared.map(|n| 84 + 50 * u64::from(n));
        // A binary file's records nearly always hold a zero byte (an attribute count, a
        // coordinate 0, padding in the header); text has none. Some exporters write "SOLID".
        let head = &bytes[..bytes.len().min(4096)];
        let solid = text_of(bytes)
            .trim_ascii_start()
            .get(..5)
            .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
        let looks_ascii = solid && !head.contains(&0);
        // The records a binary file holds: as declared, or where exporters that stream their
        // output left the count 0, as many as fit; bytes after the last are left, as other
        // readers leave them.
        let records = match (declared, binary_size) {
            (Some(n), Some(size)) if size == len => Some(n as usize),
            _ if looks_ascii => None,
            (Some(0), _) if len > 84 && (len - 84).is_multiple_of(50) => {
                Some(((len - 84) / 50) as usize)
            }
            (Some(n), Some(size)) if n > 0 && size < len => Some(n as usize),
            _ => None,
        };
        Layout {
            declared,
            binary_size,
            solid,
            looks_ascii,
            records,
        }
    }
}

fn text_of(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes)
}

/// Returns the mesh and what welding did; `drop`: leave out facets that collapse.
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, Welded), LoadError> {
    let Layout {
        declared,
        binary_size,
        solid,
        looks_ascii,
        records,
    } = Layout::of(bytes);
    let text = text_of(bytes);
    // Facet lines of an ASCII file, for messages; empty for a binary one.
    let (soup, offsets, facet_lines) = match (records, binary_size) {
        (Some(n), _) => {
            let (keys, o) = binary(bytes, n, path)?;
            (Soup::F32(keys), o, Vec::new())
        }
        // Zeros that pad its end past the first 4 KiB looked at are left as well.
        _ if looks_ascii => {
            let end = text.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
            let (p, o, lines) = ascii(before_end_mark(&text[..end]), path)?;
            (Soup::F64(p), o, lines)
        }
        // Text with a zero byte in it, that no binary layout fits, is still text: a writer may
        // pad its end with zeros, which are left, and a stray one is an error at its line.
        _ if let Some(text) = text_before_zeros(text).filter(|_| solid) => {
            let (p, o, lines) = ascii(before_end_mark(text), path)?;
            (Soup::F64(p), o, lines)
        }
        (None, Some(size)) => {
            let n = declared.unwrap_or(0);
            let found = (bytes.len() - 84) / 50;
            let reason = if (bytes.len() as u64) < size {
                format!(
                    "the file ends early: expected {}, found {found}",
                    counted(n as usize, "triangle", "triangles")
                )
            } else {
                format!(
                    "binary STL declares {} ({size} bytes) but the file has {} bytes",
                    counted(n as usize, "triangle", "triangles"),
                    bytes.len()
                )
            };
            let at = 84 + 50 * found.min(n as usize);
            return Err(error(path, Some(Location::Byte(at as u64)), reason));
        }
        (None, None) => {
            return Err(error(
                path,
                None,
                "not an STL file: too short for binary STL and no 'solid' keyword",
            ));
        }
    };
    let corners: Vec<u32> = (0..offsets.last().copied().unwrap_or(0)).collect();
    let face_at = |f: usize| {
        Some(if facet_lines.is_empty() {
            Location::Byte(84 + 50 * f as u64)
        } else {
            Location::Line(*facet_lines.get(f)?)
        })
    };
    let weld = |c: &mut [u32]| match &soup {
        Soup::F32(keys) => weld_keys(keys, c),
        Soup::F64(positions) => weld_exact(positions, c),
    };
    let unplaced = |f| format!("triangle {f} (0-based)");
    weld_facets(weld, offsets, corners, drop, path, face_at, unplaced)
}

/// A corner's position each: a binary file's f32 bits, or an ASCII file's numbers.
enum Soup {
    F32(Vec<F32Key>),
    F64(Vec<DVec3>),
}

/// The `n` records of a binary file (which holds them).
fn binary(bytes: &[u8], n: usize, path: &Path) -> Result<(Vec<F32Key>, Vec<u32>), LoadError> {
    if n == 0 {
        return Err(error(
            path,
            None,
            "no faces: the binary STL declares 0 triangles",
        ));
    }
    if n * 3 > u32::MAX as usize {
        return Err(error(path, None, "more than 4294967295 face corners"));
    }
    // Records have a fixed size (the caller checked the file's), so the corners decode in
    // parallel, each on its own: record `c / 3` holds a normal (3 f32), three corners (3 f32
    // each) and an attribute count (u16). They stay f32 bits, the welding keys, until welded.
    let keys: Vec<F32Key> = (0..3 * n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|c| {
            let o = 84 + 50 * (c / 3) + 12 + 12 * (c % 3);
            F32Key::from_le_bytes(&bytes[o..o + 12])
        })
        .collect();
    if let Some(bad) = first_bad(&keys, |k| !k.is_finite()).map(|c| c / 3) {
        return Err(error(
            path,
            Some(Location::Byte(84 + 50 * bad as u64)),
            "triangle has a coordinate that is not a finite number",
        ));
    }
    Ok((
        keys,
        (0..=n as u32).into_par_iter().map(|f| 3 * f).collect(),
    ))
}

/// Positions, face offsets and each facet's line.
type Facets = (Vec<DVec3>, Vec<u32>, Vec<usize>);

/// Bytes per piece of the parallel ASCII reader; smaller files are read in one.
const PIECE: usize = 1 << 20;

/// An ASCII STL file: cut into pieces at facet lines and read in parallel, each piece knowing
/// its first line's number; a piece that does not read as a run of facets (and solids) makes
/// the whole file be read again in one run, whose error is then exact.
fn ascii(bytes: &[u8], path: &Path) -> Result<Facets, LoadError> {
    let bounds = facet_bounds(bytes);
    if bounds.len() > 2 {
        let lines: Vec<usize> = bounds
            .par_windows(2)
            .map(|w| memchr::memchr_iter(b'\n', &bytes[w[0]..w[1]]).count())
            .collect();
        let first_lines = running_starts(lines.iter().copied(), 1);
        let last = bounds.len() - 2;
        let runs: Result<Vec<Facets>, LoadError> = bounds
            .par_windows(2)
            .zip(first_lines)
            .enumerate()
            .map(|(k, (w, line))| {
                let (from, ends) = Solid::around_piece(k, last);
                run(&bytes[w[0]..w[1]], line, from, ends, path)
            })
            .collect();
        if let Ok(runs) = runs {
            return join(runs, path);
        }
    }
    let facets = run(bytes, 1, Solid::Outside, Solid::Outside, path)?;
    join(vec![facets], path)
}

/// Where the pieces of an ASCII file start: its beginning, then about every [`PIECE`] bytes
/// the next line whose first word is `facet`, and its end.
fn facet_bounds(bytes: &[u8]) -> Vec<usize> {
    let mut bounds = vec![0];
    let mut at = PIECE;
    while at < bytes.len() {
        let mut found = None;
        for nl in memchr::memchr_iter(b'\n', &bytes[at..]) {
            // Blanks within the line only: skipping newlines too would read a run of empty
            // lines once per line.
            let line = &bytes[at + nl + 1..];
            let blank = line
                .iter()
                .take_while(|&&b| b != b'\n' && b.is_ascii_whitespace())
                .count();
            let line = &line[blank..];
            if line.len() > 5
                && line[..5].eq_ignore_ascii_case(b"facet")
                && line[5].is_ascii_whitespace()
            {
                found = Some(at + nl + 1);
                break;
            }
        }
        let Some(start) = found else { break };
        bounds.push(start);
        at = start + PIECE;
    }
    bounds.push(bytes.len());
    bounds
}

/// The runs one after another, their offsets shifted by the corners before them; copied in
/// parallel into arrays made (and so first touched) in parallel.
fn join(mut runs: Vec<Facets>, path: &Path) -> Result<Facets, LoadError> {
    let total = |len: fn(&Facets) -> usize| runs.iter().map(len).sum::<usize>();
    let (corners, facets) = (total(|r| r.0.len()), total(|r| r.2.len()));
    if u32::try_from(corners).is_err() {
        return Err(error(path, None, "more than 4294967295 face corners"));
    }
    if facets == 0 {
        return Err(error(path, None, "no faces: the STL file has no facets"));
    }
    // A file read in one run (small, or after a piece failed) is already joined.
    if runs.len() == 1
        && let Some(run) = runs.pop()
    {
        return Ok(run);
    }
    let mut positions = filled(corners, DVec3::ZERO);
    concat(&mut positions, runs.iter().map(|r| &r.0[..]), |p, _| p);
    let base = starts(runs.iter().map(|r| r.0.len()));
    let mut offsets = filled(facets + 1, 0u32);
    concat(
        &mut offsets[1..],
        runs.iter().map(|r| &r.1[1..]),
        |end, k| base[k] + end,
    );
    let mut facet_lines = filled(facets, 0usize);
    concat(&mut facet_lines, runs.iter().map(|r| &r.2[..]), |l, _| l);
    Ok((positions, offsets, facet_lines))
}

/// Where a run of an ASCII file is: between solids, or inside one.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Solid {
    Outside,
    Inside,
}

impl Solid {
    /// Where piece `k` of pieces `0..=last` starts and ends: the file starts and ends outside
    /// any solid, and pieces are cut at facets, inside one.
    fn around_piece(k: usize, last: usize) -> (Solid, Solid) {
        let at = |edge: bool| if edge { Solid::Outside } else { Solid::Inside };
        (at(k == 0), at(k == last))
    }
}

/// Skips a solid's name: the rest of its line, or of it up to `facet normal`, where a writer
/// put the whole file on one line. Only words that read as a facet's start end the name:
/// `facet normal` with `outer` among the four words after it (a facet, whose normal may then be
/// bad), or with three numbers and the line's end; so a solid named `part facet normal v2`
/// keeps its name.
fn skip_name(t: &mut Tokens) {
    let is = |w: Option<&[u8]>, word: &[u8]| w.is_some_and(|w| w.eq_ignore_ascii_case(word));
    let starts_facet = |t: &Tokens| {
        let mut ahead = t.clone();
        if !(is(ahead.next_on_line(), b"facet") && is(ahead.next_on_line(), b"normal")) {
            return false;
        }
        let next: Vec<&[u8]> = (0..4).map_while(|_| ahead.next_on_line()).collect();
        next.iter().any(|w| w.eq_ignore_ascii_case(b"outer"))
            || (next.len() == 3 && next.iter().all(|w| normal_component(w)))
    };
    loop {
        if starts_facet(t) {
            return;
        }
        let mut ahead = t.clone();
        if ahead.next_on_line().is_none() {
            t.skip_line();
            return;
        }
        *t = ahead;
    }
}

/// Skips an `endsolid`'s name: the rest of its line, or of it up to the next solid, where a
/// writer put a file of several solids on one line. A `solid` ends the name only where a
/// facet starts within the few words after it, so `endsolid solid` keeps its name.
fn skip_end_name(t: &mut Tokens) {
    let is = |w: &[u8], word: &[u8]| w.eq_ignore_ascii_case(word);
    loop {
        let mut ahead = t.clone();
        let Some(w) = ahead.next_on_line() else {
            t.skip_line();
            return;
        };
        if is(w, b"solid") {
            let words: Vec<&[u8]> = (0..16).map_while(|_| ahead.next_on_line()).collect();
            let starts = words
                .windows(2)
                .any(|p| is(p[0], b"facet") && is(p[1], b"normal"));
            if starts {
                return;
            }
        }
        let _ = t.next_on_line();
    }
}

/// Whether `w` is one of ASCII STL's keywords, in any case.
fn keyword(w: &[u8]) -> bool {
    [
        "solid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet", "endsolid",
    ]
    .iter()
    .any(|k| w.eq_ignore_ascii_case(k.as_bytes()))
}

/// Whether `w` reads as a facet normal's component: any number, NaN and infinity included
/// (which some exporters write for degenerate facets, MSVC's runtime as `-1.#IND00e+000`).
fn normal_component(w: &[u8]) -> bool {
    plainly_finite(w) || parse_f64(w).is_some() || c_special(w)
}

/// Reads the facets of `bytes`, whose first line is line `first_line` of the file, starting
/// `from` inside a solid or not and required to end as `ends`. The name of a solid runs to the
/// end of its line, or up to its first facet on that line.
fn run(
    bytes: &[u8],
    first_line: usize,
    from: Solid,
    ends: Solid,
    path: &Path,
) -> Result<Facets, LoadError> {
    let mut t = Tokens::new(bytes, false).numbered_from(first_line);
    let at = |t: &Tokens| Some(Location::Line(t.line()));
    let mut positions = Vec::new();
    let mut offsets = vec![0u32];
    let mut facet_lines = Vec::new();
    let expect = |t: &mut Tokens, word: &str| -> Result<(), LoadError> {
        match t.next_token() {
            Some(w) if w.eq_ignore_ascii_case(word.as_bytes()) => Ok(()),
            Some(w) => Err(error(
                path,
                at(t),
                format!("expected '{word}', found '{}'", show(w)),
            )),
            None => Err(error(
                path,
                at(t),
                format!("the file ends early: expected '{word}'"),
            )),
        }
    };
    let number = |t: &mut Tokens| -> Result<f64, LoadError> {
        match t.next_token() {
            Some(w) => match parse_c_float(w) {
                Some(v) if v.is_finite() => Ok(v),
                Some(_) => Err(error(
                    path,
                    at(t),
                    format!("coordinate '{}' is not a finite number", show(w)),
                )),
                None => Err(error(
                    path,
                    at(t),
                    format!("expected a number, found '{}'", show(w)),
                )),
            },
            None => Err(error(path, at(t), "the file ends early: expected a number")),
        }
    };
    let mut state = from;
    loop {
        let word = t.next_token();
        if state == Solid::Outside {
            match word {
                Some(w) if w.eq_ignore_ascii_case(b"solid") => {
                    skip_name(&mut t);
                    state = Solid::Inside;
                    continue;
                }
                Some(w) => {
                    return Err(error(
                        path,
                        at(&t),
                        format!("expected 'solid', found '{}'", show(w)),
                    ));
                }
                None => break,
            }
        }
        match word {
            Some(w) if w.eq_ignore_ascii_case(b"endsolid") => {
                skip_end_name(&mut t);
                state = Solid::Outside;
                continue;
            }
            Some(w) if w.eq_ignore_ascii_case(b"facet") => facet_lines.push(t.line()),
            Some(w) => {
                return Err(error(
                    path,
                    at(&t),
                    format!("expected 'facet' or 'endsolid', found '{}'", show(w)),
                ));
            }
            None => break,
        }
        expect(&mut t, "normal")?;
        // The normal is not used: any number will do, and a token that is plainly a finite
        // number needs no parsing.
        for _ in 0..3 {
            let mut ahead = t.clone();
            match ahead.next_token() {
                Some(w) if normal_component(w) => {
                    t = ahead;
                }
                _ => {
                    number(&mut t)?;
                }
            }
        }
        expect(&mut t, "outer")?;
        expect(&mut t, "loop")?;
        let first = positions.len();
        loop {
            match t.next_token() {
                Some(w) if w.eq_ignore_ascii_case(b"vertex") => {
                    let line = t.line();
                    let mut xyz = [0.0; 3];
                    for (k, x) in xyz.iter_mut().enumerate() {
                        // A vertex a coordinate short is told at its own line, not at the
                        // next line's keyword, which was read as the coordinate.
                        let mut ahead = t.clone();
                        let word = ahead.next_token();
                        match word.and_then(parse_c_float) {
                            Some(v) if v.is_finite() => (*x, t) = (v, ahead),
                            None if word.is_some_and(keyword) && ahead.line() != line => {
                                return Err(error(
                                    path,
                                    Some(Location::Line(line)),
                                    format!("a vertex needs 3 coordinates, found {k}"),
                                ));
                            }
                            // Its error.
                            _ => *x = number(&mut t)?,
                        }
                    }
                    positions.push(DVec3::from_array(xyz));
                }
                Some(w) if w.eq_ignore_ascii_case(b"endloop") => break,
                Some(w) => {
                    return Err(error(
                        path,
                        at(&t),
                        format!("expected 'vertex' or 'endloop', found '{}'", show(w)),
                    ));
                }
                None => {
                    return Err(error(
                        path,
                        at(&t),
                        "the file ends early: expected 'endloop'",
                    ));
                }
            }
        }
        if positions.len() - first < 3 {
            return Err(error(path, at(&t), "a facet needs at least 3 vertices"));
        }
        expect(&mut t, "endfacet")?;
        let Ok(end) = u32::try_from(positions.len()) else {
            return Err(error(path, at(&t), "more than 4294967295 face corners"));
        };
        offsets.push(end);
    }
    if state != ends {
        let reason = match ends {
            Solid::Outside => "the file ends early: expected 'endsolid'",
            Solid::Inside => "a piece ends outside a solid",
        };
        return Err(error(path, at(&t), reason));
    }
    Ok((positions, offsets, facet_lines))
}

/// `text` less any zeros at its end, where it goes on past a binary header and its first 4 KiB
/// hold no control character but white space (and DOS's end-of-file mark) and fewer than one
/// zero byte in a hundred: binary records hold control bytes, and their attribute counts alone
/// give two zeros in fifty.
fn text_before_zeros(text: &[u8]) -> Option<&[u8]> {
    let end = text.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    let head = &text[..end.min(4096)];
    let zeros = head.iter().filter(|&&b| b == 0).count();
    let control = |b: u8| b.is_ascii_control() && !b.is_ascii_whitespace() && b != 0 && b != 0x1a;
    (end > 84 && zeros * 100 < head.len() && !head.iter().any(|&b| control(b)))
        .then(|| &text[..end])
}

/// Whether `token` is a decimal number that parses to a finite value, by its form alone:
/// `[+-]digits[.digits][e[+-]dd]` with a digit in the mantissa, at most 40 bytes before the
/// exponent and at most two exponent digits (so it cannot overflow).
fn plainly_finite(token: &[u8]) -> bool {
    let body = token
        .strip_prefix(b"-")
        .or(token.strip_prefix(b"+"))
        .unwrap_or(token);
    let (mantissa, exponent) = match body.iter().position(|&b| b == b'e' || b == b'E') {
        Some(i) => (&body[..i], Some(&body[i + 1..])),
        None => (body, None),
    };
    let digits = mantissa.iter().filter(|b| b.is_ascii_digit()).count();
    let dots = mantissa.iter().filter(|&&b| b == b'.').count();
    let mantissa_ok =
        digits > 0 && digits + dots == mantissa.len() && dots <= 1 && mantissa.len() <= 40;
    let exponent_ok = exponent.is_none_or(|e| {
        let e = e.strip_prefix(b"-").or(e.strip_prefix(b"+")).unwrap_or(e);
        (1..=2).contains(&e.len()) && e.iter().all(u8::is_ascii_digit)
    });
    mantissa_ok && exponent_ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plainly_finite_tokens_are_numbers_the_parser_takes_as_finite() {
        for t in [
            "0",
            "-0",
            "+1",
            "1.",
            ".5",
            "-.5e-3",
            "1.000000e+00",
            "3E07",
            "12345678901234567890",
            "1e99",
            "-9.9E-99",
        ] {
            assert!(plainly_finite(t.as_bytes()), "{t}");
            assert!(parse_f64(t.as_bytes()).is_some_and(f64::is_finite), "{t}");
        }
        // Not plainly: the parser decides (some are numbers, some are not, some not finite).
        for t in [
            "", ".", "-", "e5", "1e", "1e+", "1e999", "1e100", "1.2.3", "nan", "inf", "1,5", "--1",
            "1e5e5", "0x10", "1_000", "٣",
        ] {
            assert!(!plainly_finite(t.as_bytes()), "{t}");
        }
    }

    // The pieces of a multi-megabyte file each read on their own (the parallel path is taken,
    // not the fallback), and together they are the one-piece reading.
    #[test]
    fn pieces_read_alone_and_join_to_the_whole() {
        let mut text = String::from("solid a\n");
        for k in 0..30_000 {
            if k == 20_000 {
                text.push_str("endsolid a\nsolid b\n");
            }
            text.push_str(&format!(
                " facet normal 0 0 1\n  outer loop\n   vertex {k} 0 0\n   vertex {k} 1 0\n   \
                 vertex {k} 0 1\n  endloop\n endfacet\n"
            ));
        }
        text.push_str("endsolid b\n");
        let bytes = text.as_bytes();
        let bounds = facet_bounds(bytes);
        assert!(bounds.len() > 3, "{bounds:?}");
        let path = Path::new("pieces.stl");
        let mut line = 1;
        let last = bounds.len() - 2;
        for (k, w) in bounds.windows(2).enumerate() {
            let piece = &bytes[w[0]..w[1]];
            let (from, ends) = Solid::around_piece(k, last);
            let (p, _, lines) =
                run(piece, line, from, ends, path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(p.len(), 3 * lines.len());
            line += piece.iter().filter(|&&b| b == b'\n').count();
        }
        let whole = run(bytes, 1, Solid::Outside, Solid::Outside, path).expect("one piece");
        let joined = ascii(bytes, path).expect("pieces");
        assert_eq!(joined, join(vec![whole], path).expect("facets"));
        assert_eq!(joined.2[20_000], 2 + 20_000 * 7 + 2);
    }
}
