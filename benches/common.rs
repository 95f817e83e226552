//! Shared by the benchmarks: generated torus OBJ files in the temporary folder.

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use meshseg::shapes::{self, GenerateOptions, Shape};

/// Whether the kept file at `path` was made by this build of the benchmarks or a later one: one
/// older than the running executable may come from a generator or writer since changed.
pub fn is_current(path: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let exe = std::env::current_exe().ok();
    match (modified(path), exe.as_deref().and_then(modified)) {
        (Some(file), Some(exe)) => file >= exe,
        (file, _) => file.is_some(),
    }
}

/// Where a file is written before it is renamed to `path`: this process's own.
pub fn partial(path: &Path) -> PathBuf {
    path.with_extension(format!("partial-{}", std::process::id()))
}

/// A torus OBJ of about `faces` faces, as `meshseg generate torus --faces N` writes it, made
/// once per build of the benchmarks and kept in the temporary folder.
pub fn torus_obj(faces: usize) -> PathBuf {
    let path = std::env::temp_dir().join(format!("meshseg-bench-torus-{faces}.obj"));
    if !is_current(&path) {
        let mesh = shapes::generate(
            Shape::Torus,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let tmp = partial(&path);
        let file = std::fs::File::create(&tmp).expect("temp folder is writable");
        meshseg::io::write_obj(&mesh, &mut BufWriter::new(file)).expect("write OBJ");
        std::fs::rename(&tmp, &path).expect("rename");
    }
    path
}
