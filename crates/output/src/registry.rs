//! The staging directories of this process, so that a signal handler can remove them.

use std::path::PathBuf;
use std::sync::Mutex;

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

pub(crate) fn add(dir: PathBuf) {
    if let Ok(mut live) = LIVE.lock() {
        live.push(dir);
    }
}

pub(crate) fn remove(dir: &std::path::Path) {
    if let Ok(mut live) = LIVE.lock() {
        live.retain(|d| d != dir);
    }
}

/// Removes every staging directory of this process that has not been committed. For a
/// signal handler that is about to end the process: the destinations stay as they were.
/// Returns how many directories were removed.
pub fn abandon_all() -> usize {
    let dirs = match LIVE.lock() {
        Ok(mut live) => std::mem::take(&mut *live),
        Err(_) => return 0,
    };
    dirs.iter()
        .filter(|d| std::fs::remove_dir_all(d).is_ok())
        .count()
}
