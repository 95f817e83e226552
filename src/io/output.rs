//! Output files that are whole or not there: a write that fails part way (a full disk, a file
//! size limit) takes its file away again, and so does a signal that ends the process while it
//! writes (Ctrl-C, `kill`, a closed terminal), so that no truncated table or picture is left
//! under its name for a script or a later run to take for the real one.

use std::fs::{File, Metadata};
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Creates (or truncates) `path` and writes it through a buffer with `write`, flushed; where
/// that fails, takes the file away again ([`discard_partial`]).
pub fn write_or_remove(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let file = File::create(path)?;
    let writing = Writing::of(path, &file);
    let mut w = BufWriter::new(file);
    let written = write(&mut w).and_then(|()| w.flush());
    // Before the file closes, whose descriptor the signal handler would otherwise empty.
    drop(writing);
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
    if only_named(path, &written) {
        drop(file);
        let _ = std::fs::remove_file(path);
    } else {
        let _ = file.set_len(0);
    }
}

/// Whether `path` is the only name of the file `written` is of.
fn only_named(path: &Path, written: &Metadata) -> bool {
    let named = std::fs::symlink_metadata(path);
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        written.nlink() == 1
            && named.is_ok_and(|n| (n.dev(), n.ino()) == (written.dev(), written.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = written;
        named.is_ok_and(|n| !n.file_type().is_symlink())
    }
}

/// A regular file being written, taken away as [`discard_partial`] would if SIGINT, SIGTERM or
/// SIGHUP ends the process first (where they end it: a signal ignored stays ignored). Dropped
/// once the write is over, before the file is closed.
pub struct Writing(#[cfg(unix)] Option<usize>);

/// Takes away every file being written, as [`discard_partial`] would, and keeps any more
/// writes from reaching them: for a handler about to end the process (only async-signal-safe
/// calls).
#[cfg(unix)]
pub fn discard_all_being_written() {
    signals::discard_all();
}

#[cfg(unix)]
mod signals {
    use std::ffi::CString;
    use std::sync::atomic::{AtomicBool, AtomicPtr, Ordering::SeqCst};

    /// A file being written: its name and descriptor.
    pub(super) struct Partial {
        pub(super) path: CString,
        pub(super) fd: i32,
    }

    /// The files being written at once (a batch writes a few tables side by side); past that
    /// many, a file is written unguarded.
    pub(super) static WRITING: [AtomicPtr<Partial>; 16] =
        [const { AtomicPtr::new(std::ptr::null_mut()) }; 16];
    /// Set when the files are taken away, so that no entry being read is freed and no
    /// descriptor closed (a number reused by another file would be emptied instead).
    pub(super) static ENDING: AtomicBool = AtomicBool::new(false);

    /// What [`super::discard_partial`] does, by system calls alone: a file whose only name is
    /// its path is removed, one with other names emptied; either way its descriptor is pointed
    /// at /dev/null first, so that another thread's write cannot grow it again meanwhile.
    pub(super) fn discard_all() {
        ENDING.store(true, SeqCst);
        for slot in &WRITING {
            // SAFETY: a non-null entry is a live `Partial`: it is freed only before the
            // flag is set, after being taken out of its slot.
            let Some(p) = (unsafe { slot.load(SeqCst).as_ref() }) else {
                continue;
            };
            // SAFETY: system calls on a C string, descriptors and zeroed stat buffers.
            unsafe {
                let own = libc::dup(p.fd);
                let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
                if null >= 0 {
                    libc::dup2(null, p.fd);
                    libc::close(null);
                }
                let (mut written, mut named) = (
                    std::mem::zeroed::<libc::stat>(),
                    std::mem::zeroed::<libc::stat>(),
                );
                let alone = own >= 0
                    && libc::fstat(own, &mut written) == 0
                    && libc::lstat(p.path.as_ptr(), &mut named) == 0
                    && written.st_nlink == 1
                    && (named.st_dev, named.st_ino) == (written.st_dev, written.st_ino);
                if alone {
                    libc::unlink(p.path.as_ptr());
                } else if own >= 0 {
                    libc::ftruncate(own, 0);
                }
                if own >= 0 {
                    libc::close(own);
                }
            }
        }
    }

    /// Takes the files away, then ends the process by the signal as it would have ended.
    extern "C" fn on_signal(signal: libc::c_int) {
        discard_all();
        // SAFETY: the default action again, and the signal raised anew: it is delivered (and
        // ends the process) once this handler returns.
        unsafe {
            libc::signal(signal, libc::SIG_DFL);
            libc::raise(signal);
        }
    }

    /// Installs the handler, once, for each signal whose action is still the default.
    pub(super) fn install() {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                // SAFETY: sigaction with zeroed structs filled in as the call expects.
                unsafe {
                    let mut old: libc::sigaction = std::mem::zeroed();
                    if libc::sigaction(signal, std::ptr::null(), &mut old) != 0
                        || old.sa_sigaction != libc::SIG_DFL
                    {
                        continue;
                    }
                    let mut new: libc::sigaction = std::mem::zeroed();
                    new.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
                    libc::sigemptyset(&mut new.sa_mask);
                    libc::sigaction(signal, &new, std::ptr::null_mut());
                }
            }
        });
    }

    /// Once the files are being taken away the process is ending: a thread that would start
    /// or end a write waits for that instead.
    pub(super) fn wait_if_ending() {
        if ENDING.load(SeqCst) {
            loop {
                // SAFETY: pause(2) only waits.
                unsafe {
                    libc::pause();
                }
            }
        }
    }
}

impl Writing {
    /// Guards `file`, just created at `path`, if it is a regular file.
    pub fn of(path: &Path, file: &File) -> Writing {
        #[cfg(unix)]
        {
            use std::os::fd::AsRawFd;
            use std::os::unix::ffi::OsStrExt;
            use std::sync::atomic::Ordering::SeqCst;
            // A device or a pipe is left as it is, as by `discard_partial`.
            if !file.metadata().is_ok_and(|m| m.is_file()) {
                return Writing(None);
            }
            let Ok(c_path) = std::ffi::CString::new(path.as_os_str().as_bytes()) else {
                return Writing(None);
            };
            signals::install();
            let entry = Box::into_raw(Box::new(signals::Partial {
                path: c_path,
                fd: file.as_raw_fd(),
            }));
            for (k, slot) in signals::WRITING.iter().enumerate() {
                if slot
                    .compare_exchange(std::ptr::null_mut(), entry, SeqCst, SeqCst)
                    .is_ok()
                {
                    // Taken away already, the others might have been, but not this one.
                    signals::wait_if_ending();
                    return Writing(Some(k));
                }
            }
            // SAFETY: never shared: no slot took it.
            drop(unsafe { Box::from_raw(entry) });
            Writing(None)
        }
        #[cfg(not(unix))]
        {
            let _ = (path, file);
            Writing()
        }
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        #[cfg(unix)]
        if let Some(k) = self.0 {
            use std::sync::atomic::Ordering::SeqCst;
            let entry = signals::WRITING[k].swap(std::ptr::null_mut(), SeqCst);
            // A handler that started may hold it, and its descriptor must stay this file's.
            signals::wait_if_ending();
            // SAFETY: out of its slot, and no handler has started to read it.
            drop(unsafe { Box::from_raw(entry) });
        }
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
