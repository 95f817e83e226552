//! The exports' writer: one thread that writes the files one after another, so that a large
//! table (a second for a 3M-face edges CSV) never freezes the window, and two exports of tables
//! to one path never interleave. Dropping it waits for the files still queued, so that quitting
//! leaves none half written.

use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

/// What writes one file's contents.
pub(super) type Contents = Box<dyn FnOnce(&mut BufWriter<std::fs::File>) -> io::Result<()> + Send>;

/// A file written, or why it could not be.
pub(super) type Written = (PathBuf, io::Result<()>);

struct Task {
    path: PathBuf,
    contents: Contents,
}

pub(super) struct Writer {
    /// `None` where the thread could not be started: then each file is written where it is
    /// asked for.
    thread: Option<(Sender<Task>, JoinHandle<()>)>,
    done_tx: Sender<Written>,
    done: Receiver<Written>,
    /// The files queued and not yet taken back, in order.
    queued: Vec<PathBuf>,
}

impl Writer {
    pub fn new() -> Writer {
        let (done_tx, done) = channel();
        let (tx, rx) = channel::<Task>();
        let results = done_tx.clone();
        let thread = std::thread::Builder::new()
            .name("meshseg-export".into())
            .spawn(move || {
                for task in rx {
                    let _ = results.send((task.path.clone(), write(&task.path, task.contents)));
                }
            })
            .ok()
            .map(|handle| (tx, handle));
        Writer {
            thread,
            done_tx,
            done,
            queued: Vec::new(),
        }
    }

    /// Queues `contents` to be written to `path`.
    pub fn save(&mut self, path: &Path, contents: Contents) {
        self.queued.push(path.to_path_buf());
        let task = Task {
            path: path.to_path_buf(),
            contents,
        };
        let task = match &self.thread {
            Some((tx, _)) => match tx.send(task) {
                Ok(()) => return,
                Err(std::sync::mpsc::SendError(task)) => task,
            },
            None => task,
        };
        let _ = self
            .done_tx
            .send((task.path.clone(), write(&task.path, task.contents)));
    }

    /// The files still being written, oldest first.
    pub fn queued(&self) -> &[PathBuf] {
        &self.queued
    }

    /// The files written since the last call, with how each went.
    pub fn finished(&mut self) -> Vec<Written> {
        let written: Vec<Written> = self.done.try_iter().collect();
        self.forget(&written);
        written
    }

    /// Waits for every file queued, and gives how each went.
    pub fn wait(&mut self) -> Vec<Written> {
        let mut written = Vec::new();
        while written.len() < self.queued.len() {
            match self.done.recv() {
                Ok(w) => written.push(w),
                Err(_) => break,
            }
        }
        self.forget(&written);
        written
    }

    fn forget(&mut self, written: &[Written]) {
        for (path, _) in written {
            if let Some(i) = self.queued.iter().position(|p| p == path) {
                self.queued.remove(i);
            }
        }
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        if let Some((tx, handle)) = self.thread.take() {
            drop(tx);
            let _ = handle.join();
        }
    }
}

/// Writes `path` through a buffer; a file not written whole is taken away again. A panic in
/// `contents` is an error of this file alone.
fn write(path: &Path, contents: Contents) -> io::Result<()> {
    crate::io::write_or_remove(path, |w| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| contents(w)))
            .unwrap_or_else(|_| Err(io::Error::other("the export failed: an internal error")))
    })
}
