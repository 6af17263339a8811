//! Staged outputs and their commit.

use std::ffi::OsString;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::clash::{self, Output};
use crate::land::{self, Landing, create_dirs, io, remove_created, sibling_temp};
use crate::path::{check, nearest_existing_dir, resolve, same_file, shown};
use crate::{OutputError, registry};

/// Writes `bytes` to `dest` atomically: into a temporary file in the same directory,
/// flushed to disk, then renamed over `dest`. On any failure `dest` is as it was and
/// nothing is left behind (directories this call created are removed again).
pub fn write_atomic(dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let abs = resolve(dest)?;
    check(dest, &abs)?;
    let dir = abs.parent().unwrap_or(Path::new("/"));
    crate::sweep::sweep(dir);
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

/// One staged file or directory.
#[derive(Debug)]
struct Entry {
    /// The destination as it is named in messages and the returned list: as the caller
    /// named it, or resolved where it holds `..`.
    dest: PathBuf,
    /// The destination, resolved as the operating system resolves it.
    abs: PathBuf,
    /// Where the writer writes it.
    staged: PathBuf,
    /// What it is, for messages.
    label: String,
    /// The hash of the bytes this staging wrote to it ([`Staging::write_as`]), to tell at
    /// the commit whether a writer of a staged directory wrote over it.
    written: Option<u64>,
}

impl Entry {
    fn output(&self, is_dir: bool) -> Output<'_> {
        Output {
            dest: &self.dest,
            abs: &self.abs,
            label: &self.label,
            is_dir,
        }
    }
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
    /// The staging directory, made with the first staged file. Files are staged in
    /// `files/`, which mirrors their absolute paths; each directory in a mirror of its
    /// own, `dN/`, so that a file staged below a staged directory and a file its writer
    /// writes at the same place stay apart until the commit finds the clash.
    root: Option<PathBuf>,
    entries: Vec<Entry>,
    /// Staged directories: every file written below the staged one lands below the
    /// destination.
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
    /// write it to now (its parent directory exists). Named by its path in messages.
    pub fn path(&mut self, dest: &Path) -> Result<PathBuf, OutputError> {
        self.path_as(dest, &dest.display().to_string())
    }

    /// [`path`](Staging::path), the output described as `label` in messages ("the
    /// program (-o prog.csv)"). A destination that another output of this staging is
    /// (by path once resolved, or as an existing file through another link), or that lies
    /// below or above another, is refused, naming both.
    pub fn path_as(&mut self, dest: &Path, label: &str) -> Result<PathBuf, OutputError> {
        let abs = self.check_as(dest, label)?;
        // Below a staged directory: staged inside it, where that directory's pages find
        // it (their links are checked as they are written).
        let inside = self.dirs.iter().find_map(|d| {
            let rel = abs.strip_prefix(&d.abs).ok()?;
            Some((
                d.staged.join(rel),
                format!("{} of {}", rel.display(), d.label),
            ))
        });
        let staged = match inside {
            Some((staged, first)) if staged.exists() => {
                return Err(OutputError::Clash {
                    path: dest.to_path_buf(),
                    first,
                    second: label.to_string(),
                });
            }
            Some((staged, _)) => staged,
            None => self.mirror(dest, Path::new("files"), &abs)?,
        };
        if let Some(dir) = staged.parent() {
            registry::create_dir_all(dir).map_err(io(dest))?;
        }
        self.entries.push(Entry {
            dest: shown(dest, &abs),
            abs,
            staged: staged.clone(),
            label: label.to_string(),
            written: None,
        });
        Ok(staged)
    }

    /// Checks, as [`path_as`](Staging::path_as) does, that `dest` could be staged, without
    /// staging it or making anything: for an output written otherwise (a log written as
    /// a run goes). Returns the path to write it at, resolved as the operating system
    /// resolves it.
    pub fn check_as(&self, dest: &Path, label: &str) -> Result<PathBuf, OutputError> {
        let abs = resolve(dest)?;
        check(dest, &abs)?;
        if let Some(input) = self.protected.iter().find(|p| same_file(p, &abs)) {
            return Err(OutputError::IsAnInput {
                path: dest.to_path_buf(),
                label: label.to_string(),
                input: input.clone(),
            });
        }
        let new = Output {
            dest,
            abs: &abs,
            label,
            is_dir: false,
        };
        self.check_clash(&new)?;
        Ok(abs)
    }

    fn check_clash(&self, new: &Output) -> Result<(), OutputError> {
        let staged: Vec<Output> = self
            .entries
            .iter()
            .map(|e| e.output(false))
            .chain(self.dirs.iter().map(|d| d.output(true)))
            .collect();
        clash::check_new(&staged, new)
    }

    /// Stages the directory `dest`: returns a directory (it exists) below which writers
    /// may write any files; at the commit each of them lands at the same relative path
    /// below `dest`. Files already below `dest` that are not written stay as they are.
    pub fn dir(&mut self, dest: &Path) -> Result<PathBuf, OutputError> {
        self.dir_as(dest, &dest.display().to_string())
    }

    /// [`dir`](Staging::dir), the directory described as `label` in messages ("the
    /// charts (--out r)"); each file below it is described as `NAME of LABEL`.
    pub fn dir_as(&mut self, dest: &Path, label: &str) -> Result<PathBuf, OutputError> {
        if dest.exists() && !dest.is_dir() {
            return Err(OutputError::NotADirectory {
                path: dest.to_path_buf(),
                ancestor: dest.to_path_buf(),
            });
        }
        // Resolved as the parent of a file inside it, and the check of the nearest
        // existing ancestor as for that file.
        let inside = resolve(&dest.join("x"))?;
        nearest_existing_dir(dest, &inside)?;
        let abs = inside.parent().unwrap_or(Path::new("/")).to_path_buf();
        if let Some(e) = self.dirs.iter().find(|e| e.abs == abs) {
            return Ok(e.staged.clone());
        }
        self.check_clash(&Output {
            dest,
            abs: &abs,
            label,
            is_dir: true,
        })?;
        let sub = PathBuf::from(format!("d{}", self.dirs.len()));
        let staged = self.mirror(dest, &sub, &abs)?;
        registry::create_dir_all(&staged).map_err(io(dest))?;
        self.dirs.push(Entry {
            dest: shown(dest, &abs),
            abs,
            staged: staged.clone(),
            label: label.to_string(),
            written: None,
        });
        Ok(staged)
    }

    /// Where `abs` is staged in the mirror `sub` (the staging directory is made with the
    /// first call).
    fn mirror(&mut self, dest: &Path, sub: &Path, abs: &Path) -> Result<PathBuf, OutputError> {
        let root = match &self.root {
            Some(r) => r.clone(),
            None => {
                let r = make_root(dest)?;
                self.root = Some(r.clone());
                r
            }
        };
        Ok(root.join(sub).join(abs.strip_prefix("/").unwrap_or(abs)))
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
        let Some(root) = &self.root else {
            return text.to_string();
        };
        let mut mirrors: Vec<String> = (0..self.dirs.len())
            .map(|i| root.join(format!("d{i}")).display().to_string())
            .collect();
        mirrors.push(root.join("files").display().to_string());
        // The longest first: `d1` is a prefix of `d10`.
        mirrors.sort_by_key(|m| std::cmp::Reverse(m.len()));
        mirrors
            .iter()
            .fold(text.to_string(), |t, m| t.replace(m.as_str(), ""))
    }

    /// Refuses any destination that is the file `input` (the same file, through any path
    /// or link), when it is staged and again at the commit: a run never writes over what
    /// it reads.
    pub fn protect(&mut self, input: &Path) {
        self.protected.push(input.to_path_buf());
    }

    /// Stages `dest` with these bytes.
    pub fn write(&mut self, dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        self.write_as(dest, &dest.display().to_string(), bytes)
    }

    /// [`write`](Staging::write), the file described as `label` in messages.
    pub fn write_as(&mut self, dest: &Path, label: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let staged = self.path_as(dest, label)?;
        fs::write(&staged, bytes).map_err(io(dest))?;
        if let Some(e) = self.entries.last_mut() {
            e.written = Some(hash(bytes));
        }
        Ok(())
    }

    /// Puts every staged file in place and returns the destinations, in the order they
    /// were staged (the files of a staged directory in the order of their paths). First
    /// the files are checked: no two at one place, none an input. Then each is flushed,
    /// its directory made and the file put beside its destination, and every file it
    /// replaces kept aside; only when all of that succeeded are the files renamed into
    /// place, and a rename that fails puts back every file replaced before it. On an
    /// error, every destination is as it was.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let _commit = registry::COMMIT.lock();
        let mut files = std::mem::take(&mut self.entries);
        for d in std::mem::take(&mut self.dirs) {
            let mut found = Vec::new();
            walk(&d.staged, &mut found).map_err(io(&d.dest))?;
            found.sort();
            for staged in found {
                let rel = staged.strip_prefix(&d.staged).unwrap_or(&staged);
                let label = format!("{} of {}", rel.display(), d.label);
                // A file staged below the directory: its own, unless the directory's
                // writer wrote over it.
                if let Some(e) = files.iter().find(|e| e.staged == staged) {
                    let over = e
                        .written
                        .is_some_and(|h| fs::read(&staged).map_or(true, |b| hash(&b) != h));
                    if over {
                        return Err(OutputError::Clash {
                            path: e.dest.clone(),
                            first: e.label.clone(),
                            second: label,
                        });
                    }
                    continue;
                }
                files.push(Entry {
                    dest: d.dest.join(rel),
                    abs: d.abs.join(rel),
                    label,
                    staged,
                    written: None,
                });
            }
        }
        let outputs: Vec<Output> = files.iter().map(|e| e.output(false)).collect();
        clash::check_all(&outputs)?;
        for e in &files {
            if let Some(input) = self.protected.iter().find(|p| same_file(p, &e.abs)) {
                return Err(OutputError::IsAnInput {
                    path: e.dest.clone(),
                    label: e.label.clone(),
                    input: input.clone(),
                });
            }
        }
        let landings: Vec<Landing> = files
            .into_iter()
            .map(|e| Landing {
                dest: e.dest,
                abs: e.abs,
                staged: e.staged,
            })
            .collect();
        let mut swept = Vec::new();
        for l in &landings {
            if let Some(dir) = l.abs.parent()
                && !swept.contains(&dir)
            {
                crate::sweep::sweep(dir);
                swept.push(dir);
            }
        }
        land::land(&landings)?;
        // Landed: nothing of this staging is left for a signal handler to abandon.
        if let Some(root) = self.root.take() {
            let _ = fs::remove_dir_all(&root);
            registry::remove(&root);
        }
        Ok(landings.into_iter().map(|l| l.dest).collect())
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

/// Makes the staging directory in the nearest existing ancestor directory of `dest`,
/// after removing there what runs that were killed left.
fn make_root(dest: &Path) -> Result<PathBuf, OutputError> {
    let base = nearest_existing_dir(dest, &resolve(dest)?)?;
    crate::sweep::sweep(&base);
    loop {
        let mut name = OsString::from(".pioneer-arm-staging-");
        name.push(format!("{}-{}", std::process::id(), land::next()));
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

/// A hash of bytes written, to tell whether they were written over.
fn hash(bytes: &[u8]) -> u64 {
    use std::hash::Hasher;
    let mut h = std::hash::DefaultHasher::new();
    h.write(bytes);
    h.finish()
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
