//! The staging directories of this process, so that a signal handler can remove them.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Whether [`abandon_all`] has run. Directories are made under its read lock, and
/// `abandon_all` takes the write lock to raise it: once it is raised no directory is made
/// again, so a writer still running cannot bring a removed staging directory back.
static ABANDONED: RwLock<bool> = RwLock::new(false);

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

/// [`std::fs::create_dir_all`], except that once [`abandon_all`] has run it makes nothing
/// and fails with [`std::io::ErrorKind::Interrupted`]. Every writer that makes directories
/// below a staged path uses it, so that a signal handler's removal of the staging
/// directories is final.
pub fn create_dir_all(dir: &Path) -> std::io::Result<()> {
    let abandoned = ABANDONED
        .read()
        .map_err(|_| std::io::Error::other("the staging registry is poisoned"))?;
    if *abandoned {
        return Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "the run is being interrupted",
        ));
    }
    std::fs::create_dir_all(dir)
}

/// [`std::fs::create_dir`] under the same rule as [`create_dir_all`].
pub(crate) fn create_dir(dir: &Path) -> std::io::Result<()> {
    let abandoned = ABANDONED
        .read()
        .map_err(|_| std::io::Error::other("the staging registry is poisoned"))?;
    if *abandoned {
        return Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "the run is being interrupted",
        ));
    }
    std::fs::create_dir(dir)
}

/// Removes every staging directory of this process that has not been committed. For a
/// signal handler that is about to end the process: the destinations stay as they were.
/// Returns how many directories were removed.
///
/// From then on no directory is made by this crate or by [`create_dir_all`], so the other
/// threads of the process, which may still be writing (a chart half drawn), cannot bring
/// a staging directory back. As a last guard the directories are removed again until they
/// have stayed away for 20 ms (at most 2 s).
pub fn abandon_all() -> usize {
    let _commit = COMMIT.lock();
    if let Ok(mut abandoned) = ABANDONED.write() {
        *abandoned = true;
    }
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
