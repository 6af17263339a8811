//! Two outputs of one run at one place: the same path once resolved, the same existing
//! file through another link, or one file below another.

use std::collections::HashMap;
use std::path::Path;

use crate::OutputError;

/// An output as the clash check sees it.
pub(crate) struct Output<'a> {
    /// The destination as it is named in messages.
    pub dest: &'a Path,
    /// The destination, resolved.
    pub abs: &'a Path,
    /// What it is, for messages ("the program (-o prog.csv)").
    pub label: &'a str,
    /// A directory (its files are checked one by one at the commit), else a file.
    pub is_dir: bool,
}

/// Whether `a` and `b` cannot both be written.
fn clash(a: &Output, b: &Output) -> bool {
    match (a.is_dir, b.is_dir) {
        // Files below two directories are compared at the commit, one by one.
        (true, true) => false,
        (false, false) => {
            a.abs == b.abs
                || a.abs.starts_with(b.abs)
                || b.abs.starts_with(a.abs)
                || crate::path::same_file(a.abs, b.abs)
        }
        // A file at a directory's place, or above it.
        (false, true) => b.abs.starts_with(a.abs),
        (true, false) => a.abs.starts_with(b.abs),
    }
}

fn error(earlier: &Output, later: &Output) -> OutputError {
    OutputError::Clash {
        path: later.dest.to_path_buf(),
        first: earlier.label.to_string(),
        second: later.label.to_string(),
    }
}

/// The error for `new` when it clashes with one of `staged`.
pub(crate) fn check_new(staged: &[Output], new: &Output) -> Result<(), OutputError> {
    match staged.iter().find(|s| clash(s, new)) {
        Some(s) => Err(error(s, new)),
        None => Ok(()),
    }
}

/// The first clash among `files` (every one a file), in order.
pub(crate) fn check_all(files: &[Output]) -> Result<(), OutputError> {
    let mut at: HashMap<&Path, usize> = HashMap::with_capacity(files.len());
    let mut inodes: HashMap<(u64, u64), usize> = HashMap::new();
    for (i, f) in files.iter().enumerate() {
        let same_path = at.get(f.abs).copied();
        let below = f.abs.ancestors().skip(1).find_map(|a| at.get(a).copied());
        let same_inode = inode(f.abs).and_then(|k| inodes.get(&k).copied());
        if let Some(j) = same_path.or(below).or(same_inode) {
            return Err(error(&files[j], f));
        }
        at.insert(f.abs, i);
        if let Some(k) = inode(f.abs) {
            inodes.insert(k, i);
        }
    }
    // A file above a later one: checked from the other side.
    for f in files {
        if let Some(j) = f.abs.ancestors().skip(1).find_map(|a| at.get(a).copied()) {
            return Err(error(&files[j], f));
        }
    }
    Ok(())
}

#[cfg(unix)]
fn inode(p: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_: &Path) -> Option<(u64, u64)> {
    None
}
