//! Staged outputs and their commit.

use std::ffi::OsString;
use std::fs;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::{OutputError, registry};

/// A counter that makes the names of staging directories and temporary files unique
/// within the process (the process id makes them unique across processes).
static NEXT: AtomicUsize = AtomicUsize::new(0);

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Checks that `dest` can be a file: it has a file name, it is not a directory, and its
/// nearest existing ancestor is a directory. Nothing is created.
pub fn check_destination(dest: &Path) -> Result<(), OutputError> {
    if dest.file_name().is_none() {
        return Err(OutputError::NotAFile {
            path: dest.to_path_buf(),
        });
    }
    if dest.is_dir() {
        return Err(OutputError::IsADirectory {
            path: dest.to_path_buf(),
        });
    }
    nearest_existing_dir(dest).map(|_| ())
}

/// The nearest ancestor of `dest` (not `dest` itself) that exists; an error when that
/// ancestor is not a directory.
fn nearest_existing_dir(dest: &Path) -> Result<PathBuf, OutputError> {
    let abs = absolute(dest)?;
    let mut at = abs.parent();
    while let Some(dir) = at {
        match fs::metadata(dir) {
            Ok(m) if m.is_dir() => return Ok(dir.to_path_buf()),
            Ok(_) => {
                return Err(OutputError::NotADirectory {
                    path: dest.to_path_buf(),
                    ancestor: dir.to_path_buf(),
                });
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => at = dir.parent(),
            // "Not a directory" from the OS: a component further up is a file; keep
            // climbing to name it.
            Err(e) if e.raw_os_error() == Some(20) => at = dir.parent(),
            Err(source) => {
                return Err(OutputError::Io {
                    path: dest.to_path_buf(),
                    source,
                });
            }
        }
    }
    Err(OutputError::NotAFile {
        path: dest.to_path_buf(),
    })
}

/// `path` made absolute against the current directory, with `.` and `..` folded
/// lexically (never above the root).
fn absolute(path: &Path) -> Result<PathBuf, OutputError> {
    let abs = std::path::absolute(path).map_err(io(path))?;
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    Ok(out)
}

/// The missing ancestors of `dir`, outermost first.
fn missing_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut missing: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|d| !d.as_os_str().is_empty() && fs::metadata(d).is_err())
        .map(Path::to_path_buf)
        .collect();
    missing.reverse();
    missing
}

/// Creates `dir` and its missing ancestors, appending the ones it made to `created`
/// (outermost first), so that a failure can take them away again.
fn create_dirs(dir: &Path, created: &mut Vec<PathBuf>, dest: &Path) -> Result<(), OutputError> {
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
fn remove_created(created: &[PathBuf]) {
    for d in created.iter().rev() {
        let _ = fs::remove_dir(d);
    }
}

/// A temporary name beside `dest`, in the same directory (so a rename replaces `dest`
/// atomically). Short, so that it fits wherever `dest` does.
fn sibling_temp(dest: &Path) -> PathBuf {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let name = format!(".pioneer-arm-{}-{n}.tmp", std::process::id());
    match dest.parent() {
        Some(dir) => dir.join(name),
        None => PathBuf::from(name),
    }
}

/// Writes `bytes` to `dest` atomically: into a temporary file in the same directory,
/// flushed to disk, then renamed over `dest`. On any failure `dest` is as it was and
/// nothing is left behind (directories this call created are removed again).
pub fn write_atomic(dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    check_destination(dest)?;
    let abs = absolute(dest)?;
    let dir = abs.parent().unwrap_or(Path::new("/"));
    let mut created = Vec::new();
    let result = create_dirs(dir, &mut created, dest).and_then(|()| {
        let temp = sibling_temp(&abs);
        let written = (|| {
            let mut f = fs::File::create(&temp)?;
            f.write_all(bytes)?;
            f.sync_all()?;
            fs::rename(&temp, &abs)
        })();
        written.map_err(|source| {
            let _ = fs::remove_file(&temp);
            OutputError::Io {
                path: dest.to_path_buf(),
                source,
            }
        })
    });
    if result.is_err() {
        remove_created(&created);
    }
    result
}

/// One staged file.
#[derive(Debug)]
struct Entry {
    /// The destination as the caller named it (for messages and the returned list).
    dest: PathBuf,
    /// The destination made absolute.
    abs: PathBuf,
    /// Where the writer writes it.
    staged: PathBuf,
}

/// A set of output files that land together at [`commit`](Staging::commit), or not at all.
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("output-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let mut out = output::Staging::new();
/// out.write(&dir.join("a.txt"), b"first")?;
/// let chart = out.path(&dir.join("charts/b.txt"))?; // a writer of its own writes here
/// std::fs::write(&chart, b"second").unwrap();
/// assert!(!dir.join("a.txt").exists()); // nothing has landed yet
/// let written = out.commit()?;
/// assert_eq!(written.len(), 2);
/// assert_eq!(std::fs::read(dir.join("charts/b.txt")).unwrap(), b"second");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), output::OutputError>(())
/// ```
#[derive(Debug, Default)]
pub struct Staging {
    /// The staging directory, made with the first staged file.
    root: Option<PathBuf>,
    entries: Vec<Entry>,
    /// Staged directories (destination, destination made absolute, staged): every file
    /// written below the staged one lands below the destination.
    dirs: Vec<Entry>,
    /// Files no destination may be (the run's inputs).
    protected: Vec<PathBuf>,
}

impl Staging {
    /// An empty staging: nothing is created until the first [`path`](Staging::path).
    pub fn new() -> Staging {
        Staging::default()
    }

    /// Stages `dest`: checks that it can be written and returns the path a writer should
    /// write it to now (its parent directory exists). Staging one destination twice gives
    /// the same path.
    pub fn path(&mut self, dest: &Path) -> Result<PathBuf, OutputError> {
        check_destination(dest)?;
        let abs = absolute(dest)?;
        if self.protected.iter().any(|p| same_file(p, &abs)) {
            return Err(OutputError::IsAnInput {
                path: dest.to_path_buf(),
            });
        }
        if let Some(e) = self.entries.iter().find(|e| e.abs == abs) {
            return Ok(e.staged.clone());
        }
        let staged = self.mirror(dest, &abs)?;
        if let Some(dir) = staged.parent() {
            registry::create_dir_all(dir).map_err(io(dest))?;
        }
        self.entries.push(Entry {
            dest: dest.to_path_buf(),
            abs,
            staged: staged.clone(),
        });
        Ok(staged)
    }

    /// Stages the directory `dest`: returns a directory (it exists) below which writers
    /// may write any files; at the commit each of them lands at the same relative path
    /// below `dest`. Files already below `dest` that are not written stay as they are.
    pub fn dir(&mut self, dest: &Path) -> Result<PathBuf, OutputError> {
        if dest.exists() && !dest.is_dir() {
            return Err(OutputError::NotADirectory {
                path: dest.to_path_buf(),
                ancestor: dest.to_path_buf(),
            });
        }
        // The check of the nearest existing ancestor, as for a file inside it.
        nearest_existing_dir(&dest.join("x"))?;
        let abs = absolute(dest)?;
        if let Some(e) = self.dirs.iter().find(|e| e.abs == abs) {
            return Ok(e.staged.clone());
        }
        let staged = self.mirror(dest, &abs)?;
        registry::create_dir_all(&staged).map_err(io(dest))?;
        self.dirs.push(Entry {
            dest: dest.to_path_buf(),
            abs,
            staged: staged.clone(),
        });
        Ok(staged)
    }

    /// Where `abs` is staged (the staging directory is made with the first call).
    fn mirror(&mut self, dest: &Path, abs: &Path) -> Result<PathBuf, OutputError> {
        let root = match &self.root {
            Some(r) => r.clone(),
            None => {
                let r = make_root(dest)?;
                self.root = Some(r.clone());
                r
            }
        };
        Ok(root.join(abs.strip_prefix("/").unwrap_or(abs)))
    }

    /// The destination of a staged path (a staged file, or a path below a staged
    /// directory), for messages and lists of written files.
    pub fn destination_of(&self, staged: &Path) -> Option<PathBuf> {
        if let Some(e) = self.entries.iter().find(|e| e.staged == staged) {
            return Some(e.dest.clone());
        }
        self.dirs.iter().find_map(|e| {
            let rel = staged.strip_prefix(&e.staged).ok()?;
            Some(if rel.as_os_str().is_empty() {
                e.dest.clone()
            } else {
                e.dest.join(rel)
            })
        })
    }

    /// `text` (an error message of a writer) with every staged path replaced by its
    /// absolute destination, so that messages never name the staging directory.
    pub fn unstage_message(&self, text: &str) -> String {
        match &self.root {
            Some(root) => text.replace(&root.display().to_string(), ""),
            None => text.to_string(),
        }
    }

    /// Refuses, at the commit, any destination that is the file `input` (the same file,
    /// through any path or link): a run never writes over what it reads.
    pub fn protect(&mut self, input: &Path) {
        self.protected.push(input.to_path_buf());
    }

    /// Stages `dest` with these bytes.
    pub fn write(&mut self, dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        let staged = self.path(dest)?;
        fs::write(&staged, bytes).map_err(io(dest))
    }

    /// Puts every staged file in place and returns the destinations, in the order they
    /// were staged. First every file is flushed to disk, the destination directories are
    /// made and files bound for another file system are copied beside their destination;
    /// only when all of that succeeded are the files renamed into place (renames within a
    /// directory that exists do not fail for want of space). On an error before the
    /// renames, nothing outside the staging directory has changed.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let _commit = registry::COMMIT.lock();
        let mut entries = std::mem::take(&mut self.entries);
        for d in std::mem::take(&mut self.dirs) {
            let mut files = Vec::new();
            walk(&d.staged, &mut files).map_err(io(&d.dest))?;
            files.sort();
            for staged in files {
                let rel = staged.strip_prefix(&d.staged).unwrap_or(&staged);
                if entries.iter().any(|e| e.staged == staged) {
                    continue;
                }
                entries.push(Entry {
                    dest: d.dest.join(rel),
                    abs: d.abs.join(rel),
                    staged,
                });
            }
        }
        if let Some(e) = entries
            .iter()
            .find(|e| self.protected.iter().any(|p| same_file(p, &e.abs)))
        {
            return Err(OutputError::IsAnInput {
                path: e.dest.clone(),
            });
        }
        let mut created = Vec::new();
        let mut moves: Vec<(PathBuf, &Entry)> = Vec::with_capacity(entries.len());
        let prepared = (|| {
            for e in &entries {
                let f = fs::File::open(&e.staged).map_err(io(&e.dest))?;
                f.sync_all().map_err(io(&e.dest))?;
                drop(f);
                let dir = e.abs.parent().unwrap_or(Path::new("/"));
                create_dirs(dir, &mut created, &e.dest)?;
                if e.abs.is_dir() {
                    return Err(OutputError::IsADirectory {
                        path: e.dest.clone(),
                    });
                }
                if same_file_system(&e.staged, dir) {
                    moves.push((e.staged.clone(), e));
                } else {
                    let temp = sibling_temp(&e.abs);
                    moves.push((temp.clone(), e));
                    copy_synced(&e.staged, &temp).map_err(io(&e.dest))?;
                }
            }
            Ok(())
        })();
        if let Err(err) = prepared {
            for (from, e) in &moves {
                if *from != e.staged {
                    let _ = fs::remove_file(from);
                }
            }
            remove_created(&created);
            return Err(err);
        }
        for (from, e) in &moves {
            fs::rename(from, &e.abs).map_err(io(&e.dest))?;
        }
        // Landed: nothing of this staging is left for a signal handler to abandon.
        if let Some(root) = self.root.take() {
            let _ = fs::remove_dir_all(&root);
            registry::remove(&root);
        }
        Ok(entries.into_iter().map(|e| e.dest).collect())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Some(root) = self.root.take() {
            let _ = fs::remove_dir_all(&root);
            registry::remove(&root);
        }
    }
}

/// Makes the staging directory in the nearest existing ancestor directory of `dest`.
fn make_root(dest: &Path) -> Result<PathBuf, OutputError> {
    let base = nearest_existing_dir(dest)?;
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let mut name = OsString::from(".pioneer-arm-staging-");
        name.push(format!("{}-{n}", std::process::id()));
        let root = base.join(name);
        // Registered before it exists, so that a signal that comes between the two still
        // finds it.
        registry::add(root.clone());
        match registry::create_dir(&root) {
            Ok(()) => return Ok(root),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                registry::remove(&root);
                continue;
            }
            Err(source) => {
                registry::remove(&root);
                return Err(OutputError::Io {
                    path: dest.to_path_buf(),
                    source,
                });
            }
        }
    }
}

/// Whether `a` and `b` are one existing file.
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(a: &Path, b: &Path) -> bool {
    matches!((fs::canonicalize(a), fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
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

/// Every file below `dir`.
fn walk(dir: &Path, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in fs::read_dir(dir)? {
        let e = e?;
        let p = e.path();
        if e.file_type()?.is_dir() {
            walk(&p, files)?;
        } else {
            files.push(p);
        }
    }
    Ok(())
}

fn copy_synced(from: &Path, to: &Path) -> std::io::Result<()> {
    fs::copy(from, to)?;
    fs::File::open(to)?.sync_all()
}
