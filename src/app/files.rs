//! The files opened together (several on the command line, a drop of several, a folder), which
//! the viewer steps through one at a time, as f3d does.

use std::path::{Path, PathBuf};

/// A list of files, the one last asked for, the one on screen, and why any of them failed to
/// open.
#[derive(Debug, Default)]
pub struct FileList {
    files: Vec<PathBuf>,
    /// Why each file failed to open, once it has.
    errors: Vec<Option<String>>,
    current: usize,
    /// The file on screen, found once when it is shown rather than every frame.
    shown: Option<usize>,
}

impl FileList {
    /// The list of `files`, each once: a file given twice (a folder dropped with a file in it)
    /// is listed where it first comes, so that stepping never shows one file as two.
    pub fn new(mut files: Vec<PathBuf>) -> FileList {
        let mut seen = std::collections::HashSet::new();
        files.retain(|f| seen.insert(f.clone()));
        let errors = vec![None; files.len()];
        FileList {
            files,
            errors,
            current: 0,
            shown: None,
        }
    }

    /// Notes that `path` is on screen (`None` in [`FileList::shown`] if it is not listed).
    pub fn set_shown(&mut self, path: &Path) {
        self.shown = self.position(path);
    }

    /// Which file is on screen.
    pub fn shown(&self) -> Option<usize> {
        self.shown
    }

    /// File `i` and why it failed to open, if it did.
    pub fn entry(&self, i: usize) -> Option<(&Path, Option<&str>)> {
        Some((self.files.get(i)?.as_path(), self.errors.get(i)?.as_deref()))
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// The file last asked for.
    pub fn current(&self) -> Option<&Path> {
        self.files.get(self.current).map(PathBuf::as_path)
    }

    pub fn current_index(&self) -> usize {
        self.current
    }

    /// Where `path` is in the list.
    pub fn position(&self, path: &Path) -> Option<usize> {
        self.files.iter().position(|p| p == path)
    }

    /// Makes file `i` the current one and returns it.
    pub fn go_to(&mut self, i: usize) -> Option<&Path> {
        if i < self.files.len() {
            self.current = i;
        }
        self.files.get(i).map(PathBuf::as_path)
    }

    /// Steps `by` files from the current one, round the end of the list, and returns the file
    /// stepped to; `None` unless the list has another file.
    pub fn step(&mut self, by: isize) -> Option<&Path> {
        let n = self.files.len();
        if n < 2 {
            return None;
        }
        let i = (self.current as isize + by).rem_euclid(n as isize) as usize;
        self.go_to(i)
    }

    /// Notes how opening `path` ended: `None` when it opened.
    pub fn set_error(&mut self, path: &Path, error: Option<String>) {
        if let Some(i) = self.position(path) {
            self.errors[i] = error;
        }
    }

    /// The files with why each failed to open, if it did.
    pub fn entries(&self) -> impl Iterator<Item = (&Path, Option<&str>)> {
        self.files
            .iter()
            .zip(&self.errors)
            .map(|(p, e)| (p.as_path(), e.as_deref()))
    }
}

#[cfg(test)]
mod tests {
    use super::FileList;
    use std::path::{Path, PathBuf};

    fn list(names: &[&str]) -> FileList {
        FileList::new(names.iter().map(PathBuf::from).collect())
    }

    #[test]
    fn steps_round_the_ends() {
        let mut l = list(&["a", "b", "c"]);
        assert_eq!(l.current(), Some(Path::new("a")));
        assert_eq!(l.step(1), Some(Path::new("b")));
        assert_eq!(l.step(1), Some(Path::new("c")));
        assert_eq!(l.step(1), Some(Path::new("a")));
        assert_eq!(l.step(-1), Some(Path::new("c")));
        assert_eq!(l.step(-4), Some(Path::new("b")));
        assert_eq!(l.current_index(), 1);
    }

    #[test]
    fn one_file_or_none_has_nowhere_to_step() {
        assert_eq!(list(&["a"]).step(1), None);
        assert_eq!(list(&[]).step(-1), None);
        assert_eq!(list(&[]).current(), None);
    }

    #[test]
    fn errors_are_kept_per_file_until_it_opens() {
        let mut l = list(&["a", "b"]);
        l.set_error(Path::new("b"), Some("line 3: garbage".into()));
        l.set_error(Path::new("elsewhere"), Some("ignored".into()));
        let errors: Vec<_> = l.entries().map(|(_, e)| e).collect();
        assert_eq!(errors, [None, Some("line 3: garbage")]);
        l.set_error(Path::new("b"), None);
        assert!(l.entries().all(|(_, e)| e.is_none()));
    }

    #[test]
    fn the_file_shown_is_found_once() {
        let mut l = list(&["a", "b"]);
        assert_eq!(l.shown(), None);
        l.set_shown(Path::new("b"));
        assert_eq!(l.shown(), Some(1));
        assert_eq!(l.entry(1), Some((Path::new("b"), None)));
        l.set_shown(Path::new("default.obj"));
        assert_eq!((l.shown(), l.entry(2)), (None, None));
    }

    #[test]
    fn go_to_past_the_end_changes_nothing() {
        let mut l = list(&["a", "b"]);
        assert_eq!(l.go_to(5), None);
        assert_eq!(l.current_index(), 0);
        assert_eq!(l.position(Path::new("b")), Some(1));
    }
}
