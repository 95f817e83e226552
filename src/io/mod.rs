//! Reading meshes from files. Every loader returns a [`Mesh`] whose vertex and face order is the
//! file's, or a [`LoadError`] that names the file, the line or byte offset, and what was wrong.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::mesh::{Mesh, MeshError};

/// The file formats meshseg reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Obj,
    Gltf,
    Glb,
    Ply,
    Stl,
    Off,
}

impl Format {
    /// The format for a file name's extension (case-insensitive), if meshseg reads it.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "obj" => Format::Obj,
            "gltf" => Format::Gltf,
            "glb" => Format::Glb,
            "ply" => Format::Ply,
            "stl" => Format::Stl,
            "off" => Format::Off,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Gltf => "glTF",
            Format::Glb => "glTF binary",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Off => "OFF",
        }
    }
}

/// Where in a file an error was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// 0-based byte offset into a binary file.
    Byte(u64),
}

/// A file that could not be loaded: which file, where, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadError {
    pub file: PathBuf,
    pub location: Option<Location>,
    pub reason: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.file.display())?;
        match self.location {
            Some(Location::Line(l)) => write!(f, "line {l}: ")?,
            Some(Location::Byte(b)) => write!(f, "byte {b}: ")?,
            None => {}
        }
        f.write_str(&self.reason)
    }
}

impl std::error::Error for LoadError {}

/// A loaded mesh and what loading it did.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub mesh: Mesh,
    pub format: Format,
    /// Vertices merged because their positions coincided exactly (STL and glTF only).
    pub welded_vertices: usize,
}
