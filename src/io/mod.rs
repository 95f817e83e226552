//! Reading meshes from files. Every loader returns a [`Mesh`] whose vertex and face order is the
//! file's, or a [`LoadError`] that names the file, the line or byte offset, and what was wrong.

mod export;
mod folder;
mod gltf;
mod gltf_draco;
mod gltf_meshopt;
mod lines;
pub mod mapped;
mod memory;
mod obj;
mod off;
mod output;
mod ply;
mod scan;
mod sniff;
mod stl;
mod weld;

pub use export::{write_obj, write_off, write_segmented_ply};
pub use folder::{FolderError, expand_folders};
pub use memory::{address_space_left, memory_free, short_of_memory};
#[cfg(unix)]
pub use output::discard_all_being_written;
pub use output::{Writing, discard_partial, write_or_remove};
pub use sniff::sniff;
use weld::Welded;
pub use weld::weld_exact;

use std::fmt;
use std::io::Read as _;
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
    /// The error is a facet whose corners weld together (STL, glTF): the file opens with
    /// [`LoadOptions::drop_collapsed`].
    pub collapsed_facet: bool,
}

/// Whether `path` is `-`, which [`load`] reads from standard input, its format told by its
/// bytes ([`sniff`]).
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if is_stdin(&self.file) {
            f.write_str("standard input: ")?;
        } else {
            write!(f, "{}: ", self.file.display())?;
        }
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
    /// Faces left out for having fewer than 3 distinct vertices ([`LoadOptions::drop_collapsed`]).
    pub dropped_facets: usize,
}

impl Loaded {
    /// The same load with every face reversed: the mirror orientation, in which convex and
    /// concave swap.
    pub fn flipped(&self) -> Loaded {
        Loaded {
            mesh: self.mesh.flipped(),
            ..*self
        }
    }
}

/// How to load: what to do with faces a file may contain but a mesh may not, and how to read
/// the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Leave out the faces with fewer than 3 distinct vertices instead of failing on them: STL
    /// and glTF triangles with two corners at the same position (zero-area slivers some
    /// exporters write), which welding leaves so, and OBJ, OFF and PLY faces that list a vertex
    /// twice (`f 1 2 2`, as marching cubes and some scanners write). The faces are then
    /// numbered without them.
    pub drop_collapsed: bool,
    /// Read the file into memory even where it is large enough to be mapped: the viewer's
    /// way, since a mapped file that another process truncates meanwhile (an exporter saving
    /// it again, what the viewer's watch waits for) kills the process on the next read past
    /// its new end, where a copy only reads short and fails with a message.
    pub copy: bool,
}

/// Reads and parses the mesh file at `path`, choosing the format by its extension (`-`:
/// standard input, by its bytes).
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    load_with(path, LoadOptions::default())
}

/// [`load`] with `options`.
pub fn load_with(path: &Path, options: LoadOptions) -> Result<Loaded, LoadError> {
    let cannot = |e: std::io::Error| error(path, None, format!("cannot read: {e}"));
    if is_stdin(path) {
        use std::io::IsTerminal;
        // Typed at, it would wait for a mesh without a word.
        if std::io::stdin().is_terminal() {
            return Err(error(
                path,
                None,
                // Any command reads it: the hint names none.
                "is a terminal: redirect a mesh file to it (- < scan.ply) or pipe one in",
            ));
        }
        // A device on it is refused as a named one is (`< /dev/zero` was read until the
        // kernel's out-of-memory kill).
        #[cfg(unix)]
        {
            let stdin = std::os::fd::AsFd::as_fd(&std::io::stdin()).try_clone_to_owned();
            let kind = stdin.and_then(|fd| std::fs::File::from(fd).metadata());
            if kind.is_ok_and(|m| is_device(&m)) {
                return Err(error(path, None, "is a device, not a mesh file"));
            }
        }
        let bytes = read_within(std::io::stdin().lock(), Vec::new(), path)?;
        return load_bytes_with(&bytes, sniff(&bytes), path, options);
    }
    let Some(format) = Format::from_path(path) else {
        // A name that names nothing is told so first: its extension is the lesser matter.
        std::fs::metadata(path).map_err(cannot)?;
        let ext = match path.extension() {
            Some(e) => format!("unknown extension .{}", e.to_string_lossy()),
            None => "no file extension".to_string(),
        };
        return Err(error(
            path,
            None,
            format!("{ext}; meshseg reads .obj, .gltf, .glb, .ply, .stl, .off"),
        ));
    };
    // A device never ends (`/dev/zero` was read until memory ran out), and is told so before
    // it is opened (opening some has effects); a pipe ends, and is read.
    #[cfg(unix)]
    if is_device(&std::fs::metadata(path).map_err(cannot)?) {
        return Err(error(path, None, "is a device, not a mesh file"));
    }
    let file = std::fs::File::open(path).map_err(cannot)?;
    let len = file.metadata().map_err(cannot)?.len();
    if len >= MAP_AT_LEAST && !options.copy {
        // SAFETY: the map is read-only and dropped before `load` returns. Another process that
        // truncates the file meanwhile could make a read fault (SIGBUS, which the command line
        // reports), the caveat of every mapped reader; in exchange a large file is neither
        // copied nor faulted in page by page.
        // Where the file cannot be mapped, it is read.
        if let Ok(map) = unsafe { memmap2::Mmap::map(&file) } {
            let _named = mapped::name(&map, path);
            return load_bytes_with(&map, format, path, options);
        }
    }
    let bytes = read_copy(&file, len, path)?;
    load_bytes_with(&bytes, format, path, options)
}

/// Reads a file of `len` bytes (as its metadata said on opening) into memory, reserved as that
/// size if the process can have it (an allocation that fails would abort).
fn read_copy(file: impl std::io::Read, len: u64, path: &Path) -> Result<Vec<u8>, LoadError> {
    let mut bytes = Vec::new();
    let size = usize::try_from(len).unwrap_or(usize::MAX);
    if bytes.try_reserve_exact(size).is_err() {
        return Err(error(
            path,
            None,
            format!("cannot read: {len} bytes are more memory than this process can have"),
        ));
    }
    let bytes = read_within(file, bytes, path)?;
    // Cut short by another program meanwhile: what was read would fail where it ends, as if
    // the file were damaged there.
    if (bytes.len() as u64) < len {
        return Err(error(
            path,
            None,
            format!(
                "shrank while it was read (another program wrote it meanwhile; {} of its {len} \
                 bytes read); run again once it is written",
                bytes.len()
            ),
        ));
    }
    Ok(bytes)
}

/// Reads `from` to its end into `bytes`, no further than the memory this process can have
/// (or than `bytes`' capacity, where more was had already): an endless pipe (`cat /dev/zero |`
/// on standard input, a named pipe written without end) is refused there, where no limit of
/// the process's own would fail the allocation first, rather than read until the kernel's
/// out-of-memory kill.
fn read_within(
    from: impl std::io::Read,
    mut bytes: Vec<u8>,
    path: &Path,
) -> Result<Vec<u8>, LoadError> {
    let room = memory_free()
        .unwrap_or(u64::MAX)
        .max(bytes.capacity() as u64);
    let read = from.take(room.saturating_add(1)).read_to_end(&mut bytes);
    let too_much = |read: usize| {
        let what = format!(
            "cannot read: it holds more than this process can have memory for ({read} bytes \
             read)"
        );
        error(path, None, what)
    };
    match read {
        Err(e) if e.kind() == std::io::ErrorKind::OutOfMemory => Err(too_much(bytes.len())),
        Err(e) => Err(error(path, None, format!("cannot read: {e}"))),
        Ok(_) if bytes.len() as u64 > room => Err(too_much(bytes.len())),
        Ok(_) => Ok(bytes),
    }
}

/// Whether `m` is a device's (a terminal, `/dev/zero`): a read of it never ends.
#[cfg(unix)]
fn is_device(m: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    m.file_type().is_char_device() || m.file_type().is_block_device()
}

/// Files from this size on are mapped rather than read.
const MAP_AT_LEAST: u64 = 1 << 20;

/// Parses `bytes` as `format`. `path` names the file in messages and, for glTF, is where
/// external buffer files are looked up (relative to its folder).
pub fn load_bytes(bytes: &[u8], format: Format, path: &Path) -> Result<Loaded, LoadError> {
    load_bytes_with(bytes, format, path, LoadOptions::default())
}

/// [`load_bytes`] with `options`.
pub fn load_bytes_with(
    bytes: &[u8],
    format: Format,
    path: &Path,
    options: LoadOptions,
) -> Result<Loaded, LoadError> {
    if bytes.is_empty() {
        return Err(error(path, None, "the file is empty"));
    }
    // Editors on Windows may start text files with a UTF-8 byte order mark. STL tells text from
    // binary itself: a binary header may begin with the mark's bytes.
    let text = match format {
        Format::Stl => bytes,
        _ => bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes),
    };
    // Said as such, not as the first thing each format's reader misses (a header, faces).
    let unmarked = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    if unmarked.iter().all(u8::is_ascii_whitespace) {
        return Err(error(path, None, "the file holds only blank space"));
    }
    // Byte offsets into the text are the file's less the mark (a binary PLY body's).
    let mark = (bytes.len() - text.len()) as u64;
    let in_file = |mut e: LoadError| {
        if let Some(Location::Byte(b)) = &mut e.location {
            *b += mark;
        }
        e
    };
    let drop = options.drop_collapsed;
    let read = |text: &[u8]| match format {
        Format::Obj => obj::parse(text, path, drop).map(unwelded),
        Format::Off => off::parse(text, path, drop).map(unwelded),
        Format::Ply => ply::parse(text, path, drop).map(unwelded),
        Format::Stl => stl::parse(text, path, drop),
        Format::Gltf | Format::Glb => gltf::parse(text, path, drop),
    };
    let (mesh, welded) = match read(text) {
        // An ASCII STL of CR lines with several solids reads its first alone (the line after
        // its `endsolid` runs to the file's end); read as LF lines it has them all, or the
        // error of one after the first. A binary one's header may hold a CR: its records are
        // not lines.
        Ok(first) if format == Format::Stl && !stl::is_binary(text) && cr_only(text) => {
            let (lf, _, _) = lf_lines(text, format);
            match read(&lf) {
                Ok(again) if again.0.face_count() > first.0.face_count() => again,
                Err(e) if matches!(e.location, Some(Location::Line(_))) => {
                    return Err(in_file(e));
                }
                _ => first,
            }
        }
        Ok(read) => read,
        // Lines ended by CR alone (classic Mac OS) read as one line, which fails; they are read
        // again as LF lines. An STL that fails outside a line is binary, and its header may hold
        // a CR.
        Err(e)
            if cr_only(text)
                && !matches!(format, Format::Gltf | Format::Glb)
                && (format != Format::Stl || matches!(e.location, Some(Location::Line(_)))) =>
        {
            let (mut lf, header_end, lf_file) = lf_lines(text, format);
            // Whether an LF after the header's last CR ends the header with it or is the
            // body's first byte cannot be told from the bytes: both are tried, the first
            // reading first, since a body read a byte early may still load (a binary PLY's
            // bytes after its data are left) where one read a byte late runs out.
            match header_end {
                Some(cr) => {
                    lf[cr] = b'\r';
                    match read(&lf) {
                        Ok(read) => read,
                        // Read a byte late, a body that loads only without some faces is
                        // the wrong reading.
                        Err(first) => {
                            lf[cr] = b'\n';
                            match read(&lf) {
                                Ok(read) if read.1.dropped == 0 => read,
                                _ => return Err(in_file(first)),
                            }
                        }
                    }
                }
                None => match read(&lf) {
                    Ok(read) => read,
                    // A file of LF lines with a stray CR in its first fails as it is.
                    Err(again) => return Err(in_file(if lf_file { e } else { again })),
                },
            }
        }
        Err(e) => return Err(in_file(e)),
    };
    Ok(Loaded {
        mesh,
        format,
        welded_vertices: welded.merged,
        dropped_facets: welded.dropped,
    })
}

/// Whether the first line of `text` ends in CR, or several, that no LF follows (`\r\r\n`, as a
/// file converted twice has it, is a CR LF line end).
fn cr_only(text: &[u8]) -> bool {
    // However far the first line runs: a comment of 5000 bytes had its CR file read as one line.
    memchr::memchr2(b'\r', b'\n', text).is_some_and(|i| {
        let crs = text[i..].iter().take_while(|&&b| b == b'\r').count();
        crs > 0 && text.get(i + crs) != Some(&b'\n')
    })
}

/// `text` with its lines ended by CR alone made LF lines, byte for byte, so that lines and byte
/// offsets stay the file's: each CR of a run that no LF follows becomes an LF (a run that one
/// follows is a CR LF line end, as a file converted twice has it). A binary body after a PLY or
/// OFF header is left as it is, and the header's last line ends in LF whatever byte follows;
/// where CRs and then an LF follow it, the offset of that CR made LF comes too, and whether
/// more of the text's lines end in LF alone than in CR alone (a file of LF lines with a stray
/// CR, not a CR file).
fn lf_lines(text: &[u8], format: Format) -> (Vec<u8>, Option<usize>, bool) {
    let end = match format {
        Format::Ply => ply_text_end(text),
        Format::Off => off_text_end(text),
        _ => text.len(),
    };
    let mut lf = text.to_vec();
    let (mut i, mut cr_ends) = (0, 0);
    while let Some(k) = memchr::memchr(b'\r', &text[i..end]) {
        let run = i + k;
        let stop = run + text[run..end].iter().take_while(|&&b| b == b'\r').count();
        if stop == end && end < text.len() || text.get(stop) != Some(&b'\n') {
            lf[run..stop].fill(b'\n');
            cr_ends += stop - run;
        }
        i = stop;
    }
    let last = end.checked_sub(1).filter(|&cr| {
        end < text.len()
            && text[cr] == b'\r'
            && text[end..].iter().find(|&&b| b != b'\r') == Some(&b'\n')
    });
    let lf_ends = memchr::memchr_iter(b'\n', &text[..end])
        .filter(|&i| i == 0 || text[i - 1] != b'\r')
        .count();
    (lf, last, lf_ends > cr_ends)
}

/// The text lines of `text`, split at CR or LF, with where the line after each starts.
fn raw_lines(text: &[u8]) -> impl Iterator<Item = (&[u8], usize)> {
    let mut start = 0;
    std::iter::from_fn(move || {
        (start < text.len()).then(|| {
            let end =
                memchr::memchr2(b'\r', b'\n', &text[start..]).map_or(text.len(), |i| start + i);
            let line = &text[start..end];
            start = end + 1;
            (line, start.min(text.len()))
        })
    })
}

/// The words of a header line.
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty())
}

/// Where a PLY's text ends: past the line end of its `end_header` line (the word alone), or at
/// the end of an ASCII file or of one without that line.
fn ply_text_end(text: &[u8]) -> usize {
    let mut ascii = false;
    for (line, next) in raw_lines(text) {
        let mut w = words(line);
        match (w.next(), w.next()) {
            (Some(b"format"), Some(b"ascii")) => ascii = true,
            (Some(b"end_header"), None) if !ascii => return next,
            (Some(b"end_header"), None) => break,
            _ => {}
        }
    }
    text.len()
}

/// Where an OFF's text ends: past the line end of its keyword's line where `BINARY` follows the
/// keyword, or at the end of the file.
fn off_text_end(text: &[u8]) -> usize {
    let content = raw_lines(text)
        .map(|(line, next)| (line.split(|&b| b == b'#').next().unwrap_or_default(), next))
        .find(|(line, _)| words(line).next().is_some());
    match content {
        Some((line, next)) if words(line).nth(1) == Some(b"BINARY") => next,
        _ => text.len(),
    }
}

/// `n` with `one` or `many` after it, as `n` asks ("1 face", "2 faces").
pub(crate) fn counted(n: usize, one: &str, many: &str) -> String {
    match n {
        1 => format!("1 {one}"),
        n => format!("{n} {many}"),
    }
}

/// The message for a file with vertices but no faces, or with neither (an empty mesh).
pub(crate) fn point_cloud(path: &Path, location: Option<Location>, vertices: usize) -> LoadError {
    let reason = match vertices {
        0 => "no vertices and no faces: the mesh is empty".to_string(),
        n => format!(
            "no faces: this looks like a point cloud ({})",
            counted(n, "vertex", "vertices")
        ),
    };
    error(path, location, reason)
}

/// Shorthand for building a [`LoadError`].
pub(crate) fn error(
    path: &Path,
    location: Option<Location>,
    reason: impl Into<String>,
) -> LoadError {
    LoadError {
        file: path.to_path_buf(),
        location,
        reason: reason.into(),
        collapsed_facet: false,
    }
}

/// Turns a [`MeshError`] into a [`LoadError`]. `face_at` and `vertex_at` give the location of a
/// face or vertex (0-based) where the format knows it; with a location the message drops the
/// face or vertex number, since the location already says which one.
pub(crate) fn mesh_error(
    path: &Path,
    e: MeshError,
    face_at: impl Fn(usize) -> Option<Location>,
    vertex_at: impl Fn(usize) -> Option<Location>,
) -> LoadError {
    let (location, short) = match &e {
        MeshError::TooFewVertices { face } => (
            face_at(*face),
            "face has fewer than 3 distinct vertices".to_string(),
        ),
        MeshError::IndexOutOfRange { face, index, count } => (
            face_at(*face),
            format!(
                "face refers to vertex {index} (0-based), but there {}",
                match count {
                    1 => "is only 1 vertex".to_string(),
                    n => format!("are only {n} vertices"),
                }
            ),
        ),
        MeshError::NonFinite { vertex } => (
            vertex_at(*vertex),
            "vertex has a coordinate that is not a finite number".to_string(),
        ),
        MeshError::NoFaces
        | MeshError::AllCollapsed { .. }
        | MeshError::TooLarge
        | MeshError::BadOffsets => (None, String::new()),
    };
    // Loading again with `drop_collapsed` would leave such a face out.
    let collapsed_facet = matches!(e, MeshError::TooFewVertices { .. });
    let e = match location {
        Some(_) => error(path, location, short),
        None => error(path, None, e.to_string()),
    };
    LoadError {
        collapsed_facet,
        ..e
    }
}

/// A mesh of a format without welding, and how many faces were left out.
fn unwelded((mesh, dropped): (Mesh, usize)) -> (Mesh, Welded) {
    (mesh, Welded { merged: 0, dropped })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file that ends before the length it had on opening (another program truncating it
    /// while it is read) is named so, not parsed as far as it got; one that grew is read whole.
    #[test]
    fn a_copy_read_short_is_named() {
        let path = Path::new("cut.obj");
        let e = read_copy(&b"v 0 0 0\nv 1"[..], 100, path).expect_err("short");
        assert_eq!(
            e.to_string(),
            "cut.obj: shrank while it was read (another program wrote it meanwhile; 11 of its \
             100 bytes read); run again once it is written"
        );
        let grown = read_copy(&b"v 0 0 0\nv 1 0 0\n"[..], 8, path).expect("grown");
        assert_eq!(grown.len(), 16);
    }
}
