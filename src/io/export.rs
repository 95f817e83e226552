//! Writing meshes back out, for inspection in other tools and for round-trip tests. Text
//! coordinates are the shortest text that parses back to the same value ([`Coordinate`]);
//! binary ones are the `f64` bits themselves.

use std::fmt;
use std::io::{self, Write};

/// A coordinate as the shortest decimal that reads back as it (−0 too), with an exponent where
/// plain digits would run long: `Display` alone wrote 1e300 as 301 digits and cos 90°, 6e−17,
/// with 16 zeros, which other readers may take in less precisely or refuse.
struct Coordinate(f64);

impl fmt::Display for Coordinate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

use crate::analysis::Class;
use crate::mesh::Mesh;

/// Writes `mesh` as OBJ: `v x y z` lines, then `f a b c ...` lines (1-based), polygons kept.
/// Pass a `BufWriter`: this writes many small pieces.
pub fn write_obj(mesh: &Mesh, w: &mut impl Write) -> io::Result<()> {
    for p in mesh.positions() {
        let [x, y, z] = p.to_array().map(Coordinate);
        writeln!(w, "v {x} {y} {z}")?;
    }
    for face in mesh.faces() {
        w.write_all(b"f")?;
        for &v in face {
            write!(w, " {}", u64::from(v) + 1)?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes `mesh` as OFF (0-based indices, polygons kept). Pass a `BufWriter`.
pub fn write_off(mesh: &Mesh, w: &mut impl Write) -> io::Result<()> {
    writeln!(w, "OFF\n{} {} 0", mesh.vertex_count(), mesh.face_count())?;
    for p in mesh.positions() {
        let [x, y, z] = p.to_array().map(Coordinate);
        writeln!(w, "{x} {y} {z}")?;
    }
    for face in mesh.faces() {
        write!(w, "{}", face.len())?;
        for &v in face {
            write!(w, " {v}")?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes `mesh` with its segmentation as binary little-endian PLY: vertex `x y z` as `double`,
/// then per face `vertex_indices` (a `uint` count, so polygons of any size fit, and `uint`
/// indices, so every vertex does), the class colour as `uchar red green blue`
/// ([`Class::colour`]), `uchar class` (the [`Class`] discriminant, listed in header comments)
/// and `uint patch`. `classes` and `patches` have one entry per face. Pass a `BufWriter`.
pub fn write_segmented_ply(
    mesh: &Mesh,
    classes: &[Class],
    patches: &[u32],
    w: &mut impl Write,
) -> io::Result<()> {
    for (what, n) in [("classes", classes.len()), ("patch labels", patches.len())] {
        if n != mesh.face_count() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{n} {what} for {} faces", mesh.face_count()),
            ));
        }
    }
    writeln!(w, "ply\nformat binary_little_endian 1.0")?;
    writeln!(w, "comment meshseg segmentation; class is one of:")?;
    for class in Class::ALL {
        writeln!(w, "comment class {} {}", class as u8, class.name())?;
    }
    writeln!(
        w,
        "comment patch: connected faces of one class, numbered by first face"
    )?;
    writeln!(w, "element vertex {}", mesh.vertex_count())?;
    for axis in ["x", "y", "z"] {
        writeln!(w, "property double {axis}")?;
    }
    writeln!(w, "element face {}", mesh.face_count())?;
    writeln!(w, "property list uint uint vertex_indices")?;
    for name in ["red", "green", "blue", "class"] {
        writeln!(w, "property uchar {name}")?;
    }
    writeln!(w, "property uint patch")?;
    writeln!(w, "end_header")?;
    for p in mesh.positions() {
        for c in p.to_array() {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for ((face, &class), &patch) in mesh.faces().zip(classes).zip(patches) {
        // A mesh's corner count fits in u32, so a face's does too.
        w.write_all(&(face.len() as u32).to_le_bytes())?;
        for &v in face {
            w.write_all(&v.to_le_bytes())?;
        }
        w.write_all(&class.colour())?;
        w.write_all(&[class as u8])?;
        w.write_all(&patch.to_le_bytes())?;
    }
    Ok(())
}
