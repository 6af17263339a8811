//! Putting staged files in place: every new file is first put beside its destination and
//! every file it replaces is kept aside, so that a rename that fails part-way puts back
//! what the renames before it replaced.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::{OutputError, registry};

/// A counter that makes the names of staging directories and temporary files unique
/// within the process (the process id makes them unique across processes).
static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A number not used before in this process.
pub(crate) fn next() -> usize {
    NEXT.fetch_add(1, Ordering::Relaxed)
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A temporary name beside `dest`, in the same directory (so a rename replaces `dest`
/// atomically). Short, so that it fits wherever `dest` does.
pub(crate) fn sibling_temp(dest: &Path) -> PathBuf {
    let name = format!(".pioneer-arm-{}-{}.tmp", std::process::id(), next());
    match dest.parent() {
        Some(dir) => dir.join(name),
        None => PathBuf::from(name),
    }
}

/// The missing ancestors of `dir`, outermost first.
fn missing_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut missing: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|d| !d.as_os_str().is_empty() && fs::symlink_metadata(d).is_err())
        .map(Path::to_path_buf)
        .collect();
    missing.reverse();
    missing
}

/// Creates `dir` and its missing ancestors, appending the ones it made to `created`
/// (outermost first), so that a failure can take them away again.
pub(crate) fn create_dirs(
    dir: &Path,
    created: &mut Vec<PathBuf>,
    dest: &Path,
) -> Result<(), OutputError> {
    for d in missing_dirs(dir) {
        match registry::create_dir(&d) {
            Ok(()) => created.push(d),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(source) => {
                return Err(OutputError::Io {
                    path: dest.to_path_buf(),
                    source,
                });
            }
        }
    }
    Ok(())
}

/// Removes directories this process created, innermost first, as long as they are empty.
pub(crate) fn remove_created(created: &[PathBuf]) {
    for d in created.iter().rev() {
        let _ = fs::remove_dir(d);
    }
}

/// One file to put in place.
#[derive(Debug)]
pub(crate) struct Landing {
    /// The destination as it is named in messages.
    pub dest: PathBuf,
    /// The destination, resolved.
    pub abs: PathBuf,
    /// The staged file.
    pub staged: PathBuf,
}

/// A file put beside its destination, ready to be renamed over it.
struct Ready<'a> {
    file: &'a Landing,
    /// The new file, beside the destination.
    temp: PathBuf,
    /// The file the destination was, kept beside it until every rename is done.
    kept: Option<PathBuf>,
}

/// Puts every file in place, or none. First, for each file: it is flushed to disk, its
/// directory made, and it is moved (or, from another file system, copied) beside its
/// destination, which shows that the directory can be written; a destination that
/// exists is kept aside (a hard link, else a copy). Only then are the new files renamed
/// over their destinations, and if one of these renames fails, the destinations already
/// replaced get their kept files back and the new ones are removed. Once every rename is
/// done the kept files are removed.
pub(crate) fn land(files: &[Landing]) -> Result<(), OutputError> {
    let mut created = Vec::new();
    let mut ready: Vec<Ready> = Vec::with_capacity(files.len());
    if let Err(err) = prepare(files, &mut created, &mut ready) {
        for r in &ready {
            discard(r);
        }
        remove_created(&created);
        return Err(err);
    }
    for (i, r) in ready.iter().enumerate() {
        if let Err(source) = rename(&r.temp, &r.file.abs, i) {
            for done in &ready[..i] {
                restore(done);
            }
            for r in &ready[i..] {
                discard(r);
            }
            remove_created(&created);
            return Err(OutputError::Io {
                path: r.file.dest.clone(),
                source,
            });
        }
    }
    for r in &ready {
        if let Some(kept) = &r.kept {
            let _ = fs::remove_file(kept);
        }
    }
    Ok(())
}

fn prepare<'a>(
    files: &'a [Landing],
    created: &mut Vec<PathBuf>,
    ready: &mut Vec<Ready<'a>>,
) -> Result<(), OutputError> {
    for file in files {
        let f = fs::File::open(&file.staged).map_err(io(&file.dest))?;
        f.sync_all().map_err(io(&file.dest))?;
        drop(f);
        crate::path::check(&file.dest, &file.abs)?;
        let dir = file.abs.parent().unwrap_or(Path::new("/"));
        create_dirs(dir, created, &file.dest)?;
        let temp = sibling_temp(&file.abs);
        let placed = if same_file_system(&file.staged, dir) {
            fs::rename(&file.staged, &temp)
        } else {
            copy_synced(&file.staged, &temp)
        };
        if let Err(source) = placed {
            let _ = fs::remove_file(&temp);
            return Err(OutputError::Io {
                path: file.dest.clone(),
                source,
            });
        }
        ready.push(Ready {
            file,
            temp,
            kept: None,
        });
        if fs::symlink_metadata(&file.abs).is_ok() {
            let kept = sibling_temp(&file.abs);
            keep(&file.abs, &kept).map_err(io(&file.dest))?;
            if let Some(r) = ready.last_mut() {
                r.kept = Some(kept);
            }
        }
    }
    Ok(())
}

/// Keeps the file `abs` as `kept`: a second link to it, or a copy where links cannot be
/// made.
fn keep(abs: &Path, kept: &Path) -> std::io::Result<()> {
    if fs::hard_link(abs, kept).is_ok() {
        return Ok(());
    }
    let copied = copy_synced(abs, kept);
    if copied.is_err() {
        let _ = fs::remove_file(kept);
    }
    copied
}

/// Takes back a file not renamed into place, and its kept file.
fn discard(r: &Ready) {
    let _ = fs::remove_file(&r.temp);
    if let Some(kept) = &r.kept {
        let _ = fs::remove_file(kept);
    }
}

/// Puts back what a landed file replaced (or removes it where it replaced nothing).
fn restore(r: &Ready) {
    match &r.kept {
        Some(kept) => {
            let _ = fs::rename(kept, &r.file.abs);
        }
        None => {
            let _ = fs::remove_file(&r.file.abs);
        }
    }
}

/// The `i`-th rename of a landing.
fn rename(from: &Path, to: &Path, i: usize) -> std::io::Result<()> {
    #[cfg(test)]
    if fault::fails(i) {
        return Err(std::io::Error::other("injected failure"));
    }
    #[cfg(not(test))]
    let _ = i;
    fs::rename(from, to)
}

#[cfg(unix)]
fn same_file_system(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file_system(_: &Path, _: &Path) -> bool {
    false
}

pub(crate) fn copy_synced(from: &Path, to: &Path) -> std::io::Result<()> {
    fs::copy(from, to)?;
    fs::File::open(to)?.sync_all()
}

/// A rename made to fail, for the tests of this crate: per thread, so that tests running
/// beside each other do not meet it.
#[cfg(test)]
pub(crate) mod fault {
    use std::cell::Cell;

    thread_local! {
        static FAIL_AT: Cell<Option<usize>> = const { Cell::new(None) };
    }

    /// Makes the `i`-th rename of this thread's next landings fail (`None`: none).
    pub(crate) fn fail_rename(i: Option<usize>) {
        FAIL_AT.with(|f| f.set(i));
    }

    pub(super) fn fails(i: usize) -> bool {
        FAIL_AT.with(|f| f.get() == Some(i))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("output-land-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    }

    #[test]
    fn a_rename_that_fails_part_way_puts_back_what_the_earlier_ones_replaced() {
        let dir = scratch("restore");
        let staged = dir.join("staged");
        fs::create_dir_all(&staged).unwrap();
        fs::write(dir.join("prog.csv"), b"old program").unwrap();
        fs::write(dir.join("b.png"), b"old chart").unwrap();
        let mut files = Vec::new();
        for (name, bytes) in [
            ("prog.csv", "new program"),
            ("new.txt", "new"),
            ("b.png", "new chart"),
        ] {
            fs::write(staged.join(name), bytes).unwrap();
            files.push(Landing {
                dest: dir.join(name),
                abs: dir.join(name),
                staged: staged.join(name),
            });
        }
        files.push(Landing {
            dest: dir.join("sub/c.png"),
            abs: dir.join("sub/c.png"),
            staged: staged.join("c.png"),
        });
        fs::write(staged.join("c.png"), b"c").unwrap();
        for at in 1..4 {
            fault::fail_rename(Some(at));
            let err = land(&files).unwrap_err();
            fault::fail_rename(None);
            assert!(err.to_string().contains("injected failure"), "{err}");
            assert_eq!(fs::read(dir.join("prog.csv")).unwrap(), b"old program");
            assert_eq!(fs::read(dir.join("b.png")).unwrap(), b"old chart");
            // Nothing new is left: no file, no temporary file, no directory made.
            assert_eq!(names(&dir), ["b.png", "prog.csv", "staged"], "at {at}");
            for (name, bytes) in [
                ("prog.csv", "new program"),
                ("new.txt", "new"),
                ("b.png", "new chart"),
                ("c.png", "c"),
            ] {
                fs::write(staged.join(name), bytes).unwrap();
            }
        }
        land(&files).unwrap();
        assert_eq!(fs::read(dir.join("prog.csv")).unwrap(), b"new program");
        assert_eq!(fs::read(dir.join("b.png")).unwrap(), b"new chart");
        assert_eq!(fs::read(dir.join("sub/c.png")).unwrap(), b"c");
        assert_eq!(
            names(&dir),
            ["b.png", "new.txt", "prog.csv", "staged", "sub"]
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}
