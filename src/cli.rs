//! The command line's grammar. `main.rs` carries the commands out.

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::analysis::{CurvatureMethod, NormalMethod};
use crate::shapes::Shape;

#[derive(Debug, Parser)]
#[command(
    name = "meshseg",
    version,
    about = "Convex / concave / saddle segmentation of polygon meshes (Kim & Kim)",
    long_about = "Convex / concave / saddle segmentation of polygon meshes after Kim & Kim, \
                  \"Mesh Segmentation Based on Local Geometric Properties\": MVC vertex normals, \
                  parabola sectional curvature, edge cross curvature, face curvature and classes.\n\n\
                  Reads OBJ, glTF/GLB, PLY, STL and OFF."
)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// Open these meshes in the viewer, the first shown (the arrow keys step through them); a
    /// folder stands for the mesh files in it (without a file: the default mesh).
    #[arg(value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Load a mesh, analyse it, and report (optionally as JSON and CSV tables).
    #[command(alias = "analyse")]
    Analyze(AnalyzeArgs),
    /// Write one of the analytic test surfaces as OBJ.
    Generate(GenerateArgs),
    /// Compute the accuracy tables on the analytic surfaces.
    Validate(ValidateArgs),
    /// Analyse a mesh and draw it into a PNG, without a display.
    #[cfg(feature = "render")]
    Render(RenderArgs),
}

#[cfg(feature = "render")]
#[derive(Debug, clap::Args)]
#[command(
    after_help = "With several files, --out must contain {stem} (unless it is /dev/null), \
                        which becomes each file's name without its extension: --out \
                        thumbs/{stem}.png. A file that \
                        fails is named on stderr and the others are still drawn; the exit \
                        status is then 1."
)]
pub struct RenderArgs {
    /// The mesh files, drawn one after another; a folder stands for the mesh files in it, `-`
    /// alone for standard input.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Where to write the PNG (`-`: standard output, unless it is a terminal).
    #[arg(long, value_name = "PNG")]
    pub out: PathBuf,
    /// flat, gouraud or phong (per-fragment, mean value coordinates over each polygon).
    #[arg(long, default_value = "phong", value_parser = parse_from_str::<crate::render::Shading>)]
    pub shading: crate::render::Shading,
    /// class, face-curvature, vertex-curvature, plain, hk-class (the HK baseline's classes),
    /// hk-gaussian or hk-mean (its K and H per face), or patch (each patch of connected faces
    /// of one class in a colour of its own).
    #[arg(long, default_value = "class", value_parser = parse_from_str::<crate::render::ColourMode>)]
    pub color: crate::render::ColourMode,
    /// Picture size, WIDTHxHEIGHT, each 1 to 16384.
    #[arg(long, default_value = "1280x960", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Camera angle about the vertical axis, degrees.
    #[arg(long, default_value_t = 35.0, allow_negative_numbers = true, value_parser = parse_azimuth)]
    pub azimuth: f32,
    /// Camera angle above the horizontal plane, degrees (−90 to 90).
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true, value_parser = parse_elevation)]
    pub elevation: f32,
    /// The world axis that points up in the picture: y (glTF, most scans) or z (CAD, 3D
    /// printing, the generated shapes).
    #[arg(long, default_value = "y", value_parser = parse_from_str::<crate::render::UpAxis>)]
    pub up: crate::render::UpAxis,
    /// Draw the polygon edges.
    #[arg(long)]
    pub wireframe: bool,
    /// Colour the wireframe's edges by the sign of their curvature: blue above τ, red below
    /// −τ, grey between, as the classes count them.
    #[arg(long)]
    pub edge_signs: bool,
    /// Half-range of the colour map, in the drawn quantity's unit (1/length², for
    /// hk-gaussian; default: the 95th percentile of |value|); only with the map's colours.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_positive)]
    pub range: Option<f64>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
}

/// The choices of `analyze` and `render` that change what is computed.
#[derive(Debug, clap::Args)]
pub struct AnalysisArgs {
    /// Vertex normal method: mvc (the paper's mean value coordinates), uniform, area or angle.
    #[arg(long, default_value = "mvc", value_parser = parse_from_str::<NormalMethod>)]
    pub normals: NormalMethod,
    /// Edge curvature that drives the classes: paper (the paper's cross curvature) or normal
    /// (the normal-variation variant).
    #[arg(long, default_value = "paper", value_parser = parse_from_str::<CurvatureMethod>)]
    pub curvature: CurvatureMethod,
    /// Threshold τ ≥ 0: an edge counts convex above τ, concave below −τ.
    #[arg(long, default_value_t = 0.0, value_parser = parse_nonnegative)]
    #[arg(allow_negative_numbers = true)]
    pub tau: f64,
    /// The HK baseline's threshold εK ≥ 0 on Gaussian curvature (1/length²): a face is a saddle
    /// only where K < −εK.
    #[arg(long, value_name = "EPS", default_value_t = 0.0, value_parser = parse_nonnegative)]
    #[arg(allow_negative_numbers = true)]
    pub hk_eps_k: f64,
    /// The HK baseline's threshold εH ≥ 0 on mean curvature (1/length): a face that is no saddle
    /// is flat where |K| ≤ εK and |H| ≤ εH, otherwise convex or concave by the sign of H.
    #[arg(long, value_name = "EPS", default_value_t = 0.0, value_parser = parse_nonnegative)]
    #[arg(allow_negative_numbers = true)]
    pub hk_eps_h: f64,
    /// The faces' orientation: as-stored, flip (reverse every face) or outward (reverse them
    /// where the mesh is closed and inside out, so that convex and concave are the right way
    /// round).
    #[arg(long, default_value = "as-stored", value_parser = parse_from_str::<Orient>)]
    pub orient: Orient,
    /// Leave out faces with fewer than 3 distinct vertices instead of failing on them: STL and
    /// glTF triangles with two corners at the same position (zero-area slivers), and faces
    /// that list a vertex twice (`f 1 2 2`, `3 5 5 7`) in OBJ, OFF and PLY; the report counts
    /// them, and faces are numbered without them.
    #[arg(long)]
    pub drop_collapsed: bool,
}

/// How `--orient` turns the faces before the analysis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Orient {
    #[default]
    AsStored,
    Flip,
    Outward,
}

impl std::str::FromStr for Orient {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "as-stored" => Ok(Orient::AsStored),
            "flip" => Ok(Orient::Flip),
            "outward" => Ok(Orient::Outward),
            _ => Err(format!(
                "unknown orientation '{s}' (as-stored, flip, outward)"
            )),
        }
    }
}

impl AnalysisArgs {
    pub fn load_options(&self) -> crate::io::LoadOptions {
        crate::io::LoadOptions {
            drop_collapsed: self.drop_collapsed,
            ..Default::default()
        }
    }

    pub fn settings(&self) -> crate::analysis::Settings {
        crate::analysis::Settings {
            normals: self.normals,
            curvature: self.curvature,
        }
    }
}

#[derive(Debug, clap::Args)]
#[command(
    after_help = "With several files, the reports follow one another (with --json, one \
                        line each), and every output PATH must contain {stem} (unless it is \
                        /dev/null), which becomes each file's name without its extension: \
                        --faces-csv out/{stem}.csv. \
                        A file that fails is named on stderr (and with --json in a line of \
                        its own, with \"file\" and \"error\") and the others are still \
                        analysed; the exit status is then 1. An output PATH of - writes that \
                        output to standard output instead of the report (one file, one such \
                        output, not with --json)."
)]
pub struct AnalyzeArgs {
    /// The mesh files (.obj, .gltf, .glb, .ply, .stl, .off), reported in this order (small
    /// ones are analysed side by side); a folder stands for the mesh files in it, by name, `-`
    /// alone for standard input (its format told by its bytes).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// Print one JSON object per file, a line each, instead of the readable report.
    #[arg(long)]
    pub json: bool,
    /// Write `face,class,curvature` per face.
    #[arg(long, value_name = "PATH")]
    pub faces_csv: Option<PathBuf>,
    /// Write `v0,v1,kappa,kappa_m,cos_nm_ne,face0,face1` per edge.
    #[arg(long, value_name = "PATH")]
    pub edges_csv: Option<PathBuf>,
    /// Write `vertex,nx,ny,nz,k_mean,k_min,k_max,fallback` per vertex.
    #[arg(long, value_name = "PATH")]
    pub vertices_csv: Option<PathBuf>,
    /// Write `patch,class,faces,area,curvature,cx,cy,cz` per patch (connected faces of one
    /// class).
    #[arg(long, value_name = "PATH")]
    pub patches_csv: Option<PathBuf>,
    /// Write the mesh as binary PLY, each face coloured by its class (and its class and patch as
    /// properties), for other viewers.
    #[arg(long, value_name = "PATH")]
    pub segmented_ply: Option<PathBuf>,
}

/// What an output path's `{stem}` stands for.
const STEM: &str = "{stem}";

/// The output path that stands for standard output.
pub const STDOUT: &str = "-";

/// Whether output path `p` is [`STDOUT`]'s `-`.
pub fn is_stdout(p: &Path) -> bool {
    p.as_os_str() == STDOUT
}

/// How a message names output path `p`: `-` is standard output, not a file of that name.
pub fn shown(p: &Path) -> std::borrow::Cow<'_, str> {
    if is_stdout(p) {
        "standard output".into()
    } else {
        p.to_string_lossy()
    }
}

impl AnalyzeArgs {
    /// The output paths given, each with its option's name.
    pub fn outputs(&self) -> [(&'static str, Option<&PathBuf>); 5] {
        [
            ("--faces-csv", self.faces_csv.as_ref()),
            ("--edges-csv", self.edges_csv.as_ref()),
            ("--vertices-csv", self.vertices_csv.as_ref()),
            ("--patches-csv", self.patches_csv.as_ref()),
            ("--segmented-ply", self.segmented_ply.as_ref()),
        ]
    }
}

/// Checks that no two outputs are one file and that no output is an input: with several items
/// of [`crate::io::expand_folders`]' list (a folder that gave no file is one, a failed item of
/// the batch) every output path given but the null device must have a `{stem}`; then every
/// file's outputs are
/// worked out and compared, as the files they name ([`FileKey`]), with one another and with
/// the inputs.
pub fn check_outputs(
    items: &[Result<PathBuf, crate::io::FolderError>],
    outputs: &[(&'static str, Option<&PathBuf>)],
    report_on_stdout: bool,
) -> Result<(), String> {
    let files: Vec<&PathBuf> = items.iter().filter_map(|f| f.as_ref().ok()).collect();
    let given: Vec<_> = outputs
        .iter()
        .filter_map(|&(name, p)| p.map(|p| (name, p)))
        .collect();
    for &(name, p) in &given {
        if p.to_str().is_none() && p.to_string_lossy().contains(STEM) {
            return Err(format!(
                "{name} {}: a path with {STEM} must be valid UTF-8",
                p.display()
            ));
        }
        if items.len() > 1 && is_stdout(p) {
            return Err(format!(
                "{name} -: standard output takes one file's output; with several files name a \
                 path with {STEM}, which becomes each file's name without its extension"
            ));
        }
        // The null device takes every file's output; any other one (a pipe, a terminal)
        // would get the files' tables interleaved.
        if items.len() > 1 && !p.to_string_lossy().contains(STEM) && !is_null_device(p) {
            return Err(format!(
                "{name} {}: with several files an output path needs {STEM}, which becomes \
                 each file's name without its extension",
                p.display()
            ));
        }
    }
    // Standard input is what it was redirected from (`< b.obj`, a pipe), which `/dev/stdin`
    // names as an output; otherwise (a terminal, refused as an input with its own message) no
    // file an output could name (`./-` is another).
    let inputs: Vec<FileKey> = files
        .iter()
        .map(|f| match crate::io::is_stdin(f) {
            true => FileKey::stdin().unwrap_or(FileKey::Stdin),
            false => FileKey::of(f),
        })
        .collect();
    let input = |k: usize| match crate::io::is_stdin(files[k]) {
        true => "standard input".to_string(),
        false => format!("the input {}", files[k].display()),
    };
    // An output to `-` takes standard output from the report.
    let dash = given.iter().any(|(_, p)| is_stdout(p));
    // Redirected to an input (`meshseg analyze a.obj >> a.obj`), standard output would have
    // the report, or a table, written into the mesh.
    let stdout_file = FileKey::stdout();
    let written = report_on_stdout || dash;
    let stdout = stdout_file.as_ref().filter(|_| written);
    if let Some(k) = stdout.and_then(|out| inputs.iter().position(|i| i == out)) {
        return Err(format!(
            "standard output is {}, which it would write into",
            input(k)
        ));
    }
    // A pipe on standard input, read or not, takes no output: written into with no reader
    // (`cat a.obj | meshseg analyze a.obj --faces-csv /dev/stdin`), the run hung.
    let stdin_pipe = FileKey::stdin_pipe();
    // Each output with the file (by its index in `inputs`) and option that write it.
    let mut seen: std::collections::HashMap<FileKey, (usize, &str)> = Default::default();
    for (i, file) in files.iter().enumerate() {
        for &(name, template) in &given {
            let out = output_path(template, file);
            if is_stdout(&out) {
                // As the stream it is, so that `/dev/stdout` beside it is the same output.
                let key = FileKey::stream().unwrap_or(FileKey::Stdout);
                if let Some((_, other)) = seen.insert(key, (i, name)) {
                    return Err(format!(
                        "{other} and {name} both name standard output, which would hold only \
                         one of them"
                    ));
                }
                continue;
            }
            // The null device takes any number of writers; another device (a pipe) is not
            // overwritten by the report, which follows the tables there, but two tables
            // written side by side into it would interleave.
            let device = !writable(name, &out)?;
            if device && is_null_device(&out) {
                continue;
            }
            let key = FileKey::of(&out);
            // Written by a handle of its own, a file that is also standard output would be
            // overwritten by the report, or overwrite it (`--faces-csv /dev/stdout > f`).
            if !device && report_on_stdout && !dash && stdout_file.as_ref() == Some(&key) {
                return Err(format!(
                    "{name} {}: that is standard output, where the report goes",
                    out.display()
                ));
            }
            // A named pipe too: read as the input, then written into with no reader.
            if let Some(k) = inputs.iter().position(|input| *input == key) {
                let what = match crate::io::is_stdin(files[k]) {
                    true => "which it would write into",
                    false => "which it would overwrite",
                };
                return Err(format!(
                    "{name} {}: that is {}, {what}",
                    out.display(),
                    input(k)
                ));
            }
            if stdin_pipe.as_ref() == Some(&key) {
                return Err(format!(
                    "{name} {}: that is the pipe on standard input, which nothing would read",
                    out.display()
                ));
            }
            let Some((j, other)) = seen.insert(key, (i, name)) else {
                // Last, so that an output that is an input, or another output, is told so.
                if !device {
                    may_write(name, &out)?;
                }
                continue;
            };
            let (first, same) = (&files[j], inputs[j] == inputs[i]);
            return Err(clash((first, other), (file, name), same, &out));
        }
    }
    Ok(())
}

/// A file listed from a folder that this run writes as another file's output, left out of the
/// inputs: `meshseg analyze scans/ --segmented-ply scans/{stem}-seg.ply`, run again, finds its
/// own PLYs in scans/ (each the output of the mesh beside it, so that it would be overwritten
/// while read).
pub struct OwnOutput {
    pub file: PathBuf,
    /// The option that writes it, and the input it is written for.
    pub option: &'static str,
    pub of: PathBuf,
}

/// `items` without the files that [`OwnOutput`] describes, and those files. Files named as
/// arguments (`given`) stay, for [`check_outputs`] to refuse if they are outputs.
pub fn without_own_outputs(
    given: &[PathBuf],
    items: Vec<Result<PathBuf, crate::io::FolderError>>,
    outputs: &[(&'static str, Option<&PathBuf>)],
) -> (Vec<Result<PathBuf, crate::io::FolderError>>, Vec<OwnOutput>) {
    let listed = |f: &PathBuf| !given.iter().any(|g| g == f);
    if !items.iter().flatten().any(listed) {
        return (items, Vec::new());
    }
    // Every output of every file, by the file it names, with each file and option that write
    // it.
    let mut written: std::collections::HashMap<FileKey, Vec<(usize, &'static str)>> =
        Default::default();
    for (i, file) in items.iter().enumerate() {
        let Ok(file) = file else { continue };
        for &(name, template) in outputs {
            if let Some(t) = template.filter(|t| !is_stdout(t)) {
                let key = FileKey::of(&output_path(t, file));
                written.entry(key).or_default().push((i, name));
            }
        }
    }
    let mut own = Vec::new();
    let mut kept = Vec::with_capacity(items.len());
    for (j, item) in items.iter().enumerate() {
        // A file that is its own output stays, for check_outputs to refuse.
        let writers = item
            .as_ref()
            .ok()
            .and_then(|f| written.get(&FileKey::of(f)));
        if let (Ok(file), Some(writers)) = (item, writers)
            && listed(file)
            && writers.iter().all(|&(i, _)| i != j)
            && let Some(&(i, option)) = writers.first()
            && let Ok(of) = &items[i]
        {
            own.push(OwnOutput {
                file: file.clone(),
                option,
                of: of.clone(),
            });
            continue;
        }
        kept.push(item.clone());
    }
    (kept, own)
}

/// Whether `path` is the null device, which takes any number of writers.
fn is_null_device(path: &Path) -> bool {
    std::fs::canonicalize(path).is_ok_and(|p| p == Path::new("/dev/null"))
}

/// Whether `out`, the output of option `name`, is a file to write (`false`: a device, which
/// nothing overwrites); an error where it is a folder, in a folder that does not exist (where
/// a dangling link points too), or a loop of links, which the command would find only once its
/// work is done.
pub fn writable(name: &str, out: &Path) -> Result<bool, String> {
    let say = |why: String| format!("{name} {}: {why}", out.display());
    let folder = |why: String| Err(say(why));
    let ends_in_separator = out
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::is_separator);
    match std::fs::metadata(out) {
        Ok(m) if m.is_dir() => folder("that is a folder; name a file in it".into()),
        Ok(m) => Ok(m.is_file()),
        // Over NAME_MAX in a part, or PATH_MAX in all: its folder was said not to exist.
        Err(e) if e.kind() == std::io::ErrorKind::InvalidFilename => folder(e.to_string()),
        Err(_) if ends_in_separator => folder("that names a folder; name a file in it".into()),
        Err(_) => {
            let end = link_end(out).map_err(say)?;
            // A dangling link's file is made where it points.
            let via = linked(out, &end);
            if end
                .as_os_str()
                .to_string_lossy()
                .ends_with(std::path::is_separator)
            {
                return folder(format!("that names a folder{via}; name a file in it"));
            }
            match end.parent().filter(|p| !p.as_os_str().is_empty()) {
                Some(parent) if parent.exists() && !parent.is_dir() => {
                    folder(format!("{} is not a folder{via}", parent.display()))
                }
                Some(parent) if !parent.is_dir() => folder(format!(
                    "its folder {} does not exist{via}",
                    parent.display()
                )),
                _ => Ok(true),
            }
        }
    }
}

/// What a message about `out` adds where `end`, what it links to, is another path.
fn linked(out: &Path, end: &Path) -> String {
    match end == out {
        true => String::new(),
        false => format!(" (it links to {})", end.display()),
    }
}

/// Where a write to `p` lands: `p`, or the end of the chain of symbolic links it starts (a
/// link to a file not there yet has the file made where it points); an error for a chain
/// that loops.
fn link_end(p: &Path) -> Result<PathBuf, String> {
    let mut at = p.to_path_buf();
    // As many links as Linux follows.
    for _ in 0..40 {
        let Ok(target) = std::fs::read_link(&at) else {
            return Ok(at);
        };
        // Relative to the link's folder; an absolute target replaces it.
        at = at.parent().map_or(target.clone(), |d| d.join(&target));
    }
    Err("its symbolic links go round in a loop".into())
}

/// Whether this process may write `out`, an existing file, or make it in its folder, as the
/// system says for its effective ids without anything opened (which a watcher of the folder
/// would see): a read-only file system, or a file or folder without write permission, found
/// before the work.
pub fn may_write(name: &str, out: &Path) -> Result<(), String> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let exists = out.exists();
        let end = link_end(out).unwrap_or_else(|_| out.to_path_buf());
        let folder = match end.parent().filter(|p| !p.as_os_str().is_empty()) {
            Some(parent) => parent,
            None => Path::new("."),
        };
        let asked = if exists { out } else { folder };
        // The kernel's own file systems make no files, whatever access(2) says (root passes
        // it): a table for `/proc` failed only once the analysis was done.
        #[cfg(target_os = "linux")]
        if !exists && let Some(kind) = kernel_file_system(folder) {
            let via = linked(out, &end);
            return Err(format!(
                "{name} {}: its folder {} takes no file{via}: it is the kernel's {kind}",
                out.display(),
                folder.display()
            ));
        }
        // A path from the command line holds no NUL byte.
        let Ok(c) = std::ffi::CString::new(asked.as_os_str().as_bytes()) else {
            return Ok(());
        };
        // By the effective ids, as the write goes (access(2) takes the real ones: a set-uid
        // or capable process was refused what it could write).
        // SAFETY: faccessat only reads the NUL-terminated path it is given.
        if unsafe { libc::faccessat(libc::AT_FDCWD, c.as_ptr(), libc::W_OK, libc::AT_EACCESS) } != 0
        {
            let e = std::io::Error::last_os_error();
            let what = match exists {
                true => "it cannot be written".to_string(),
                false => format!("its folder {} takes no file", folder.display()),
            };
            let via = linked(out, &end);
            return Err(format!("{name} {}: {what}{via}: {e}", out.display()));
        }
    }
    Ok(())
}

/// The name of the kernel's file system that `folder` is on, which holds only the files the
/// kernel makes (`/proc`, `/sys`); `None` for any other.
#[cfg(target_os = "linux")]
fn kernel_file_system(folder: &Path) -> Option<&'static str> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(folder.as_os_str().as_bytes()).ok()?;
    // SAFETY: statfs is a struct of integers, for which all zero bytes are a value.
    let mut fs: libc::statfs = unsafe { std::mem::zeroed() };
    // SAFETY: statfs reads the NUL-terminated path and writes only the struct it is given.
    if unsafe { libc::statfs(c.as_ptr(), &mut fs) } != 0 {
        return None;
    }
    // The field's type and the constants' differ between C libraries (musl's is unsigned).
    #[allow(clippy::unnecessary_cast)]
    let (kind, proc, sys) = (
        fs.f_type as i64,
        libc::PROC_SUPER_MAGIC as i64,
        libc::SYSFS_MAGIC as i64,
    );
    match kind {
        k if k == proc => Some("proc file system"),
        k if k == sys => Some("sysfs"),
        _ => None,
    }
}

/// Why `first`'s output by option `other` and `file`'s by `name` cannot both be `out`; `same`:
/// the two files are one.
fn clash(
    (first, other): (&Path, &str),
    (file, name): (&Path, &str),
    same: bool,
    out: &Path,
) -> String {
    let (a, b, out) = (first.display(), file.display(), out.display());
    if same && other == name && first.as_os_str() == file.as_os_str() {
        format!("{b} is given twice, so its outputs would be one file")
    } else if same && other == name {
        format!("{a} and {b} are one file, so their outputs would be one file")
    } else if same {
        format!("{other} and {name} both name {out}, which would hold only one of them")
    } else if other == name && first.file_stem() == file.file_stem() {
        format!("{a} and {b} have the same stem, so their outputs would be one file ({out})")
    } else {
        format!("{other} of {a} and {name} of {b} both name {out}")
    }
}

/// Which file a path names, so two paths of one file compare equal.
#[derive(PartialEq, Eq, Hash)]
enum FileKey {
    /// A file that exists, by its device and inode (Unix): its hard links share them, as do
    /// two spellings that a case-insensitive file system takes for one name.
    #[cfg(unix)]
    Inode(u64, u64),
    /// The path with links and `..` resolved, as far as it exists (an output usually does not
    /// yet).
    Path(PathBuf),
    /// `-`, where standard output's stream cannot be looked at.
    Stdout,
    /// `-` as an input: standard input.
    Stdin,
}

impl FileKey {
    fn of(p: &Path) -> FileKey {
        #[cfg(unix)]
        if let Ok(m) = std::fs::metadata(p) {
            use std::os::unix::fs::MetadataExt;
            return FileKey::Inode(m.dev(), m.ino());
        }
        FileKey::Path(resolved(p))
    }

    /// Standard output's stream, whatever it is (a pipe, a terminal, a file).
    fn stream() -> Option<FileKey> {
        Self::standard_output(|_| true)
    }

    /// Standard output's file, where it is a regular file (not a terminal or a pipe).
    fn stdout() -> Option<FileKey> {
        Self::standard_output(std::fs::Metadata::is_file)
    }

    /// What standard input is open on, but for a terminal or another character device.
    fn stdin() -> Option<FileKey> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            Self::of_standard_input(|m| !m.file_type().is_char_device())
        }
        #[cfg(not(unix))]
        None
    }

    /// Standard input's pipe (or socket), where it is one.
    fn stdin_pipe() -> Option<FileKey> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            Self::of_standard_input(|m| m.file_type().is_fifo() || m.file_type().is_socket())
        }
        #[cfg(not(unix))]
        None
    }

    /// Standard input's key, where `kind` takes what it is.
    #[cfg(unix)]
    fn of_standard_input(kind: impl Fn(&std::fs::Metadata) -> bool) -> Option<FileKey> {
        use std::os::fd::AsFd;
        Self::of_stream(std::io::stdin().as_fd(), kind)
    }

    /// Standard output's key, where `kind` takes what it is.
    fn standard_output(kind: impl Fn(&std::fs::Metadata) -> bool) -> Option<FileKey> {
        #[cfg(unix)]
        {
            use std::os::fd::AsFd;
            Self::of_stream(std::io::stdout().as_fd(), kind)
        }
        #[cfg(not(unix))]
        {
            let _ = kind;
            None
        }
    }

    /// The key of the file open as `fd`, where `kind` takes what it is.
    #[cfg(unix)]
    fn of_stream(
        fd: std::os::fd::BorrowedFd<'_>,
        kind: impl Fn(&std::fs::Metadata) -> bool,
    ) -> Option<FileKey> {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::File::from(fd.try_clone_to_owned().ok()?)
            .metadata()
            .ok()?;
        kind(&m).then(|| FileKey::Inode(m.dev(), m.ino()))
    }
}

/// `p` with links and `..` resolved, as far as it exists: the one name that two spellings of a
/// file share.
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    // A dangling link names the file a write makes where it points.
    let end = link_end(p).unwrap_or_else(|_| p.to_path_buf());
    let p = end.as_path();
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(parent), p.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => p.to_path_buf(),
    }
}

/// Every extension that names a format some output could be taken for: the mesh formats,
/// images (PNG, and others no output writes) and tables.
const FORMAT_EXTENSIONS: &[&str] = &[
    "obj", "gltf", "glb", "ply", "stl", "off", "png", "jpg", "jpeg", "bmp", "gif", "tif", "tiff",
    "webp", "tga", "exr", "hdr", "ppm", "qoi", "avif", "svg", "csv", "tsv", "json",
];

/// Refuses an output path whose extension (any case) names a format (one of
/// [`FORMAT_EXTENSIONS`]) other than `written`, the one the option writes: OBJ text named
/// `.ply` would not read back, nor would PNG bytes named `.jpg` open as a JPEG. A path without
/// such an extension (`.txt`) is taken as it is.
pub fn check_extension(name: &str, path: &Path, written: &str) -> Result<(), String> {
    let Some(ext) = path.extension().and_then(|e| e.to_str()) else {
        return Ok(());
    };
    let lower = ext.to_ascii_lowercase();
    if lower == written || !FORMAT_EXTENSIONS.contains(&lower.as_str()) {
        return Ok(());
    }
    Err(format!(
        "{name} {}: this writes {}, not .{ext}; name the file .{written}",
        path.display(),
        written.to_ascii_uppercase()
    ))
}

/// [`check_extension`] of the output `template` and, where it has a `{stem}`, of the path it
/// names for each file: `thumbs/{stem}` for `x.stl.obj` names `thumbs/x.stl`.
pub fn check_extensions(
    name: &str,
    template: &Path,
    items: &[Result<PathBuf, crate::io::FolderError>],
    written: &str,
) -> Result<(), String> {
    check_extension(name, template, written)?;
    if !template.to_string_lossy().contains(STEM) {
        return Ok(());
    }
    items
        .iter()
        .filter_map(|f| f.as_ref().ok())
        .try_for_each(|f| check_extension(name, &output_path(template, f), written))
}

/// `template` with each `{stem}` replaced by `file`'s name without its extension, byte for
/// byte (a name need not be UTF-8; [`check_outputs`] refuses a template with `{stem}` that is
/// not).
pub fn output_path(template: &Path, file: &Path) -> PathBuf {
    let Some(t) = template.to_str().filter(|t| t.contains(STEM)) else {
        return template.to_path_buf();
    };
    // Standard input has no name: its outputs are `stdin`'s.
    let stem = match crate::io::is_stdin(file) {
        true => std::ffi::OsStr::new("stdin"),
        false => file.file_stem().unwrap_or_default(),
    };
    let mut out = std::ffi::OsString::new();
    for (k, piece) in t.split(STEM).enumerate() {
        if k > 0 {
            out.push(stem);
        }
        out.push(piece);
    }
    // A file named `-.off` is `./-.off`'s stem, not standard output.
    if out == "-" {
        return PathBuf::from("./-");
    }
    PathBuf::from(out)
}

#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// sphere, ellipsoid, torus, saddle, cylinder, plane or showcase.
    #[arg(value_parser = parse_shape)]
    pub shape: Shape,
    /// Where to write the OBJ (`-`: standard output).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    /// About how many triangles, from 1 to 268435456 (2^28).
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true, value_parser = parse_face_count)]
    pub faces: usize,
    /// Move vertices along the surface by up to this many grid cells, in [0, 0.49].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_unit::<49>)]
    pub jitter: f64,
    /// Move vertices off the surface along the normal: standard deviation in mean edge lengths,
    /// from 0 to 1000000.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_noise)]
    pub noise: f64,
    /// Seed of the jitter and noise, a whole number from 0 to 2^64 − 1.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: u64,
    /// Keep each grid cell as one quad instead of two triangles (the poles stay triangles).
    #[arg(long)]
    pub quads: bool,
}

#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Print JSON instead of the Markdown tables.
    #[arg(long)]
    pub json: bool,
}

/// Parses a choice in any case (`MVC`, `Flip`), as `generate` takes its shapes.
fn parse_from_str<T: std::str::FromStr<Err = String>>(s: &str) -> Result<T, String> {
    s.parse()
        .or_else(|e| s.to_ascii_lowercase().parse().map_err(|_| e))
}

#[cfg(feature = "render")]
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("'{s}' is not a size like 1280x960");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    // Whole numbers of any sign and length, so that one outside the range is told the range.
    let whole = |t: &str| {
        let digits = t.strip_prefix(['+', '-']).unwrap_or(t);
        !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
    };
    if !whole(w) || !whole(h) {
        return Err(err());
    }
    let side = |t: &str| t.parse::<u32>().ok().filter(|n| (1..=16384).contains(n));
    let (Some(w), Some(h)) = (side(w), side(h)) else {
        return Err(format!(
            "'{s}': width and height must be between 1 and 16384"
        ));
    };
    Ok((w, h))
}

#[cfg(feature = "render")]
fn parse_azimuth(s: &str) -> Result<f32, String> {
    // Taken into [0, 360) before f32: its angle in radians rounds far from its own past a turn
    // or two (1e9°, which is 280°, drew 250.2°).
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x.rem_euclid(360.0) as f32),
        _ => Err(format!("'{s}' is not a finite angle")),
    }
}

#[cfg(feature = "render")]
fn parse_elevation(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(x) if (-90.0..=90.0).contains(&x) => Ok(x),
        _ => Err(format!("'{s}' is not an angle between -90 and 90")),
    }
}

#[cfg(feature = "render")]
fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("'{s}' is not a finite number > 0")),
    }
}

fn parse_shape(s: &str) -> Result<Shape, String> {
    s.parse().map_err(|_| {
        format!("unknown shape '{s}' (sphere, ellipsoid, torus, saddle, cylinder, plane, showcase)")
    })
}

fn parse_nonnegative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("'{s}' is not a finite number ≥ 0")),
    }
}

/// Up to what the generator builds ([`crate::shapes::MAX_FACES`], whose indices and corners
/// stay in `u32`): a count past it is refused, not quietly built smaller, and 0 is refused, not
/// quietly built larger.
fn parse_face_count(s: &str) -> Result<usize, String> {
    const MAX: usize = crate::shapes::MAX_FACES;
    match s.parse::<usize>() {
        Ok(n) if (1..=MAX).contains(&n) => Ok(n),
        _ => Err(format!("'{s}' is not a face count from 1 to {MAX}")),
    }
}

fn parse_seed(s: &str) -> Result<u64, String> {
    s.parse()
        .map_err(|_| format!("'{s}' is not a seed: a whole number from 0 to {}", u64::MAX))
}

/// Up to [`crate::shapes::MAX_NOISE`], past which displaced coordinates could overflow: refused,
/// not quietly clamped.
fn parse_noise(s: &str) -> Result<f64, String> {
    const MAX: f64 = crate::shapes::MAX_NOISE;
    match s.parse::<f64>() {
        Ok(x) if (0.0..=MAX).contains(&x) => Ok(x),
        _ => Err(format!("'{s}' is not a number from 0 to {MAX}")),
    }
}

/// A number in `[0, MAX / 100]`.
fn parse_unit<const MAX: u32>(s: &str) -> Result<f64, String> {
    let max = MAX as f64 / 100.0;
    match s.parse::<f64>() {
        Ok(x) if (0.0..=max).contains(&x) => Ok(x),
        _ => Err(format!("'{s}' is not a number in [0, {max}]")),
    }
}

/// How many threads the parallel stages start, where not as many as `asked`
/// (`RAYON_NUM_THREADS`, else one a core): no more than four a core, since past the cores they
/// only wait their turns and every parallel loop wakes them all (30 000 took over a minute on
/// a 200-face mesh); and under an address-space limit leaving `room` bytes, no more than half
/// of it holds at 66 MiB each (a thread's stack and the 64 MiB that glibc's allocator reserves
/// for an arena of its own: 64 under 450 MB could not all start, and those that did left a
/// mesh that fits beside two no room).
pub fn threads_to_start(asked: Option<usize>, cores: usize, room: Option<u64>) -> Option<usize> {
    let cores = cores.max(1);
    let asked = asked.filter(|&n| n > 0).unwrap_or(cores);
    let fit = room.map_or(usize::MAX, |room| {
        usize::try_from(room / 2 / (66 << 20))
            .unwrap_or(usize::MAX)
            .max(1)
    });
    let most = fit.min(cores.saturating_mul(4));
    (asked > most).then_some(most)
}

#[cfg(test)]
mod tests {
    use super::threads_to_start;

    #[test]
    fn threads_are_at_most_four_a_core_and_what_memory_holds() {
        // As asked, or one a core.
        assert_eq!(threads_to_start(None, 2, None), None);
        assert_eq!(threads_to_start(Some(0), 2, None), None);
        assert_eq!(threads_to_start(Some(8), 2, None), None);
        // No more than four a core.
        assert_eq!(threads_to_start(Some(30_000), 2, None), Some(8));
        assert_eq!(threads_to_start(Some(9), 2, None), Some(8));
        // 450 MB holds three of 66 MiB in its half; the smallest room still one.
        assert_eq!(threads_to_start(Some(64), 64, Some(450_000_000)), Some(3));
        assert_eq!(threads_to_start(None, 64, Some(450_000_000)), Some(3));
        assert_eq!(threads_to_start(Some(2), 64, Some(450_000_000)), None);
        assert_eq!(threads_to_start(None, 2, Some(1 << 20)), Some(1));
    }
}
