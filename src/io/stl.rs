//! STL, binary and ASCII. STL stores three positions per triangle and no shared vertices, so
//! coincident positions are welded. Binary files may begin with "solid" too, so the format is
//! decided by whether the size matches the binary layout (`84 + 50 * triangles`).

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::scan::{Tokens, first_bad, parse_f64, show};
use super::weld::{F32Key, Welded, weld_exact, weld_facets, weld_keys};
use super::{LoadError, Location, error};
use crate::mesh::Mesh;

/// Returns the mesh and what welding did; `drop`: leave out facets that collapse.
pub(crate) fn parse(bytes: &[u8], path: &Path, drop: bool) -> Result<(Mesh, Welded), LoadError> {
    let declared = bytes
        .get(80..84)
        .and_then(|c| c.try_into().ok())
        .map(u32::from_le_bytes);
    let binary_size = declared.map(|n| 84 + 50 * u64::from(n));
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid");
    // Facet lines of an ASCII file, for messages; empty for a binary one.
    let (soup, offsets, facet_lines) = match binary_size {
        Some(size) if size == bytes.len() as u64 => {
            let (keys, o) = binary(bytes, path)?;
            (Soup::F32(keys), o, Vec::new())
        }
        _ if looks_ascii => {
            let (p, o, lines) = ascii(bytes, path)?;
            (Soup::F64(p), o, lines)
        }
        Some(size) => {
            let n = declared.unwrap_or(0);
            let found = (bytes.len() - 84) / 50;
            let reason = if (bytes.len() as u64) < size {
                format!("the file ends early: expected {n} triangles, found {found}")
            } else {
                format!(
                    "binary STL declares {n} triangles ({size} bytes) but the file has {} bytes",
                    bytes.len()
                )
            };
            let at = 84 + 50 * found.min(n as usize);
            return Err(error(path, Some(Location::Byte(at as u64)), reason));
        }
        None => {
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
    weld_facets(weld, offsets, corners, drop, path, face_at)
}

/// A corner's position each: a binary file's f32 bits, or an ASCII file's numbers.
enum Soup {
    F32(Vec<F32Key>),
    F64(Vec<DVec3>),
}

fn binary(bytes: &[u8], path: &Path) -> Result<(Vec<F32Key>, Vec<u32>), LoadError> {
    let n = (bytes.len() - 84) / 50;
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

fn ascii(bytes: &[u8], path: &Path) -> Result<Facets, LoadError> {
    let mut t = Tokens::new(bytes, false);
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
            Some(w) => match parse_f64(w) {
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
    // One or more `solid ... endsolid` blocks; the name runs to the end of the line.
    while let Some(word) = t.next_token() {
        if !word.eq_ignore_ascii_case(b"solid") {
            return Err(error(
                path,
                at(&t),
                format!("expected 'solid', found '{}'", show(word)),
            ));
        }
        t.skip_line();
        loop {
            match t.next_token() {
                Some(w) if w.eq_ignore_ascii_case(b"endsolid") => {
                    t.skip_line();
                    break;
                }
                Some(w) if w.eq_ignore_ascii_case(b"facet") => facet_lines.push(t.line()),
                Some(w) => {
                    return Err(error(
                        path,
                        at(&t),
                        format!("expected 'facet' or 'endsolid', found '{}'", show(w)),
                    ));
                }
                None => {
                    return Err(error(
                        path,
                        at(&t),
                        "the file ends early: expected 'endsolid'",
                    ));
                }
            }
            expect(&mut t, "normal")?;
            for _ in 0..3 {
                number(&mut t)?;
            }
            expect(&mut t, "outer")?;
            expect(&mut t, "loop")?;
            let first = positions.len();
            loop {
                match t.next_token() {
                    Some(w) if w.eq_ignore_ascii_case(b"vertex") => {
                        let x = number(&mut t)?;
                        let y = number(&mut t)?;
                        let z = number(&mut t)?;
                        positions.push(DVec3::new(x, y, z));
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
    }
    if offsets.len() < 2 {
        return Err(error(path, None, "no faces: the STL file has no facets"));
    }
    Ok((positions, offsets, facet_lines))
}
