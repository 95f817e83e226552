//! Writing meshes back out, for inspection in other tools and for round-trip tests. Coordinates
//! use `f64`'s `Display`, which prints the shortest text that parses back to the same value.

use std::io::{self, Write};

use crate::mesh::Mesh;

/// Writes `mesh` as OBJ: `v x y z` lines, then `f a b c ...` lines (1-based), polygons kept.
/// Pass a `BufWriter`: this writes many small pieces.
pub fn write_obj(mesh: &Mesh, w: &mut impl Write) -> io::Result<()> {
    for p in mesh.positions() {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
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
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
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
