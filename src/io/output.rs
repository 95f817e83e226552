//! Output files that are whole or not there: a write that fails part way (a full disk, a file
//! size limit) takes its file away again, so that no truncated table or picture is left under
//! its name for a script or a later run to take for the real one.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Creates (or truncates) `path` and writes it through a buffer with `write`, flushed; where
/// that fails, takes the file away again ([`discard_partial`]).
pub fn write_or_remove(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    let written = write(&mut w).and_then(|()| w.flush());
    if written.is_err() {
        // Taken apart rather than dropped, which would try the buffer's write again.
        discard_partial(path, w.into_parts().0);
    }
    written
}

/// After a failed write of `file`, created at `path`: a regular file whose only name is
/// `path` is removed; one that is linked to (a symlink, a hard link), or that `path` no longer
/// names (another program saved over it), is emptied instead, its names being the user's; a
/// device or a pipe is left as it is.
pub fn discard_partial(path: &Path, file: File) {
    let Ok(written) = file.metadata() else { return };
    if !written.is_file() {
        return;
    }
    let named = std::fs::symlink_metadata(path);
    #[cfg(unix)]
    let alone = {
        use std::os::unix::fs::MetadataExt;
        written.nlink() == 1
            && named.is_ok_and(|n| (n.dev(), n.ino()) == (written.dev(), written.ino()))
    };
    #[cfg(not(unix))]
    let alone = named.is_ok_and(|n| !n.file_type().is_symlink());
    if alone {
        drop(file);
        let _ = std::fs::remove_file(path);
    } else {
        let _ = file.set_len(0);
    }
}

#[cfg(test)]
mod tests {
    use super::write_or_remove;
    use std::io::Write;

    fn fresh(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("meshseg-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a folder");
        let path = dir.join(name);
        let _ = std::fs::remove_file(&path);
        path
    }

    fn fail_after_some(w: &mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()> {
        w.write_all(&[b'x'; 100_000])?;
        Err(std::io::Error::other("the disk is full"))
    }

    #[test]
    fn a_failed_write_leaves_no_file() {
        let path = fresh("failed.csv");
        std::fs::write(&path, "an older table").expect("write");
        let err = write_or_remove(&path, fail_after_some).expect_err("it fails");
        assert_eq!(err.to_string(), "the disk is full");
        assert!(!path.exists());
        // A whole one is there, flushed.
        write_or_remove(&path, |w| w.write_all(b"face,class\n")).expect("written");
        assert_eq!(
            std::fs::read(&path).ok().as_deref(),
            Some(&b"face,class\n"[..])
        );
    }

    /// Through a link, the file linked to is emptied and the link kept; a file of two names
    /// is emptied under both.
    #[cfg(unix)]
    #[test]
    fn a_failed_write_through_a_link_empties_its_file() {
        let (target, link) = (fresh("target.csv"), fresh("link.csv"));
        std::fs::write(&target, "an older table").expect("write");
        std::os::unix::fs::symlink(&target, &link).expect("a link");
        assert!(write_or_remove(&link, fail_after_some).is_err());
        assert!(std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()));
        assert_eq!(std::fs::read(&target).ok().map(|b| b.len()), Some(0));
        let (first, second) = (fresh("first.csv"), fresh("second.csv"));
        std::fs::write(&first, "an older table").expect("write");
        std::fs::hard_link(&first, &second).expect("a second name");
        assert!(write_or_remove(&first, fail_after_some).is_err());
        for name in [&first, &second] {
            assert_eq!(std::fs::read(name).ok().map(|b| b.len()), Some(0));
        }
    }

    /// A file saved over the output while it was written is left as it was saved.
    #[test]
    fn a_file_saved_over_the_output_is_kept() {
        let (path, other) = (fresh("saved-over.csv"), fresh("other.csv"));
        std::fs::write(&other, "saved by another program").expect("write");
        let err = write_or_remove(&path, |w| {
            w.write_all(&[b'x'; 100_000])?;
            std::fs::rename(&other, &path)?;
            Err(std::io::Error::other("the disk is full"))
        });
        assert!(err.is_err());
        let kept = std::fs::read_to_string(&path).ok();
        assert_eq!(kept.as_deref(), Some("saved by another program"));
    }
}
