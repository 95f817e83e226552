//! Folders as lists of mesh files, so a dataset opens or analyses as one argument.

use std::path::{Path, PathBuf};

use super::Format;

/// A folder that gives no file to read: one that cannot be read, or one without a mesh file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FolderError {
    pub folder: PathBuf,
    /// What is wrong, naming the folder.
    pub message: String,
}

/// `paths` with every folder replaced by the mesh files directly inside it (those whose
/// extension meshseg reads), sorted by name, or by the error that names it where it gives
/// none (so a batch can go on past it). Files stay as given, whatever their extension, so that
/// loading names what is wrong with them. Hidden files are skipped: archives made on macOS
/// carry a `._name.obj` of metadata beside each file; so is what is no regular file (a named
/// pipe, which would wait for a writer and hold up the files after it, or a device).
pub fn expand_folders(paths: &[PathBuf]) -> Vec<Result<PathBuf, FolderError>> {
    let mut out = Vec::with_capacity(paths.len());
    for path in paths {
        // `-` is standard input, even beside a folder of that name (which is `./-`).
        if super::is_stdin(path) || !path.is_dir() {
            out.push(Ok(path.clone()));
            continue;
        }
        match folder_meshes(path) {
            Ok(meshes) => out.extend(meshes.into_iter().map(Ok)),
            Err(message) => out.push(Err(FolderError {
                folder: path.clone(),
                message,
            })),
        }
    }
    out
}

/// The mesh files directly inside folder `path`, sorted by name (never none).
fn folder_meshes(path: &Path) -> Result<Vec<PathBuf>, String> {
    let fail = |e: std::io::Error| format!("{}: {e}", path.display());
    let (mut meshes, mut folders) = (Vec::new(), 0);
    for entry in std::fs::read_dir(path).map_err(fail)? {
        let entry = entry.map_err(fail)?;
        let name = entry.file_name();
        let hidden = name.to_string_lossy().starts_with('.');
        let p = entry.path();
        if p.is_dir() {
            folders += usize::from(!hidden);
        } else if !hidden && Format::from_path(&p).is_some() && p.is_file() {
            meshes.push(p);
        }
    }
    if meshes.is_empty() {
        // Datasets often keep their meshes a level down (one folder per class).
        let within = match folders {
            0 => String::new(),
            1 => "; its subfolder is not searched, name it instead".to_string(),
            n => format!("; its {n} subfolders are not searched, name them instead"),
        };
        return Err(format!(
            "{}: no mesh file in this folder (.obj, .gltf, .glb, .ply, .stl, .off){within}",
            path.display()
        ));
    }
    meshes.sort();
    Ok(meshes)
}

#[cfg(test)]
mod tests {
    use super::expand_folders;
    use std::path::PathBuf;

    /// A fresh folder of empty `files`: one left by an earlier run of the same process id (ids
    /// are reused) would hold that run's subfolders.
    fn dir(name: &str, files: &[&str]) -> PathBuf {
        let d = std::env::temp_dir().join(format!("meshseg-folder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("temp dir");
        for f in files {
            std::fs::write(d.join(f), "").expect("write");
        }
        d
    }

    #[test]
    fn a_folder_becomes_its_mesh_files_in_order() {
        let d = dir(
            "meshes",
            &["b.STL", "a.obj", "notes.txt", "._a.obj", "c.off"],
        );
        std::fs::create_dir_all(d.join("sub.obj")).expect("a folder named like a mesh");
        let loose = PathBuf::from("loose.xyz");
        let got = expand_folders(&[loose.clone(), d.clone()]);
        let want = ["a.obj", "b.STL", "c.off"].map(|f| Ok(d.join(f)));
        assert_eq!(got[0], Ok(loose));
        assert_eq!(got[1..], want);
    }

    /// A named pipe or a device in a folder is no file of its list: the pipe held up the
    /// listing's files after it, waiting for a writer.
    #[cfg(unix)]
    #[test]
    fn pipes_and_devices_are_left_out() {
        let d = dir("pipes", &["a.obj"]);
        let made = std::process::Command::new("mkfifo")
            .arg(d.join("b.obj"))
            .status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo");
        std::os::unix::fs::symlink("/dev/null", d.join("c.off")).expect("a link");
        assert_eq!(
            expand_folders(std::slice::from_ref(&d)),
            [Ok(d.join("a.obj"))]
        );
    }

    /// The message of folder `d`'s error, its one entry.
    fn only_error(d: &PathBuf) -> String {
        match expand_folders(std::slice::from_ref(d)).as_slice() {
            [Err(e)] => {
                assert_eq!(&e.folder, d);
                e.message.clone()
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_folder_without_meshes_is_named() {
        let d = dir("empty", &["readme.md"]);
        let err = only_error(&d);
        assert!(err.starts_with(&d.display().to_string()), "{err}");
        assert!(
            err.contains("no mesh file") && !err.contains("subfolders"),
            "{err}"
        );
        std::fs::create_dir_all(d.join("chair")).expect("subfolder");
        let err = only_error(&d);
        assert!(
            err.ends_with("its subfolder is not searched, name it instead"),
            "{err}"
        );
        // One folder per class, as datasets keep them: the message says where to look.
        for class in ["chair", "table", ".git"] {
            std::fs::create_dir_all(d.join(class)).expect("subfolder");
        }
        let err = only_error(&d);
        assert!(
            err.ends_with("its 2 subfolders are not searched, name them instead"),
            "{err}"
        );
    }
}
