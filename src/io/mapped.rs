//! The files mapped for reading, by address range, so that a fault in one (SIGBUS, where
//! another program truncates it meanwhile) can name it: [`name_at`] only reads atomics, and
//! so may be called from a signal handler.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicUsize, Ordering};

struct Slot {
    taken: AtomicBool,
    /// The range's start, 0 while the slot is being filled or emptied.
    start: AtomicUsize,
    len: AtomicUsize,
    name: AtomicPtr<u8>,
    name_len: AtomicUsize,
}

/// As many files as are read at once at the most (a batch reads one a thread); past it, a
/// file is mapped unnamed.
const SLOTS: usize = 64;

static MAPPED: [Slot; SLOTS] = [const {
    Slot {
        taken: AtomicBool::new(false),
        start: AtomicUsize::new(0),
        len: AtomicUsize::new(0),
        name: AtomicPtr::new(std::ptr::null_mut()),
        name_len: AtomicUsize::new(0),
    }
}; SLOTS];

/// A mapped range named for [`name_at`] until dropped (once nothing reads the map).
pub struct Named {
    slot: Option<&'static Slot>,
    /// Where the slot's name points.
    _name: Box<[u8]>,
}

/// Names `bytes`, a file's map, by `path`.
pub fn name(bytes: &[u8], path: &Path) -> Named {
    // As every other message names a file (a handler could not convert it).
    let mut name: Box<[u8]> = path.to_string_lossy().as_bytes().into();
    let slot = MAPPED.iter().find(|s| {
        s.taken
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
    });
    if let Some(s) = slot {
        s.name.store(name.as_mut_ptr(), Ordering::Relaxed);
        s.name_len.store(name.len(), Ordering::Relaxed);
        s.len.store(bytes.len(), Ordering::Relaxed);
        s.start.store(bytes.as_ptr() as usize, Ordering::Release);
    }
    Named { slot, _name: name }
}

impl Drop for Named {
    fn drop(&mut self) {
        if let Some(s) = self.slot {
            s.start.store(0, Ordering::Release);
            s.taken.store(false, Ordering::Release);
        }
    }
}

/// The name of the mapped file that holds `addr`, as a pointer and a length: valid while the
/// map is named, which it is while a read of it (the one that faulted) has not returned.
pub fn name_at(addr: usize) -> Option<(*const u8, usize)> {
    MAPPED.iter().find_map(|s| {
        let start = s.start.load(Ordering::Acquire);
        let len = s.len.load(Ordering::Relaxed);
        (start != 0 && addr >= start && addr - start < len).then(|| {
            let name = s.name.load(Ordering::Relaxed);
            (name.cast_const(), s.name_len.load(Ordering::Relaxed))
        })
    })
}
