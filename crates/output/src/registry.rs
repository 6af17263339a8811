//! The staging directories of this process, so that a signal handler can remove them.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Held by a commit while it puts files in place, and by [`abandon_all`]: a signal that
/// comes during a commit lets the commit finish whole (then nothing is left to abandon),
/// and a commit that starts after an abandon finds its staged files gone and lands none.
pub(crate) static COMMIT: Mutex<()> = Mutex::new(());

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
///
/// The other threads of the process may still be writing into them (a chart half drawn):
/// the directories are removed again until they have stayed away for 20 ms (at most 2 s),
/// so that the process can exit with nothing of them left.
pub fn abandon_all() -> usize {
    let _commit = COMMIT.lock();
    let dirs = match LIVE.lock() {
        Ok(mut live) => std::mem::take(&mut *live),
        Err(_) => return 0,
    };
    let removed = dirs
        .iter()
        .filter(|d| std::fs::remove_dir_all(d).is_ok())
        .count();
    let started = Instant::now();
    let mut quiet_since = Instant::now();
    while started.elapsed() < Duration::from_secs(2)
        && quiet_since.elapsed() < Duration::from_millis(20)
    {
        std::thread::sleep(Duration::from_millis(1));
        for d in &dirs {
            if d.exists() {
                let _ = std::fs::remove_dir_all(d);
                quiet_since = Instant::now();
            }
        }
    }
    removed
}
