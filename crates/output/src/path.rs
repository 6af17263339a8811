//! Where a destination is, as the operating system will find it, and whether it can be
//! a file.

use std::fs;
use std::path::{Component, Path, PathBuf};

use crate::OutputError;

/// `path` made absolute as the operating system resolves it: every component before the
/// last that exists is followed through symbolic links, so `..` after a link goes to
/// the parent of the link's target (`la/../y.csv`, with `la` a link to `/elsewhere/d`, is
/// `/elsewhere/y.csv`); components that do not exist yet are appended as they are (they
/// will be made as directories, so `..` after one goes back to where it was); `.` is
/// dropped. The last component is not followed: a link there is replaced by a write,
/// as a rename replaces it.
pub fn resolve(path: &Path) -> Result<PathBuf, OutputError> {
    let abs = std::path::absolute(path).map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let components: Vec<Component> = abs.components().collect();
    let mut out = PathBuf::new();
    for (i, c) in components.iter().enumerate() {
        match c {
            Component::Prefix(_) | Component::RootDir => out.push(c),
            Component::CurDir => {}
            // `out` is resolved wherever it exists, so its parent is the real one.
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(name) => {
                out.push(name);
                if i + 1 < components.len()
                    && let Ok(real) = fs::canonicalize(&out)
                {
                    out = real;
                }
            }
        }
    }
    Ok(out)
}

/// The path to name a destination by once it is written: as the caller gave it, unless
/// it holds `..` (which the operating system follows after links, so the path as given
/// may not be where the file is): then the resolved path.
pub fn shown(dest: &Path, resolved: &Path) -> PathBuf {
    if dest.components().any(|c| c == Component::ParentDir) {
        resolved.to_path_buf()
    } else {
        dest.to_path_buf()
    }
}

/// What an existing path that is neither a regular file nor a directory is.
#[cfg(unix)]
fn kind(t: fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_char_device() {
        "a character device (a terminal or a serial port)"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a named pipe"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn kind(_: fs::FileType) -> &'static str {
    "not a file"
}

/// Checks that `dest` can be a file: it has a file name, it is a regular file or does
/// not exist yet (not a directory, a device or a pipe), and its nearest existing ancestor
/// is a directory. Nothing is created.
pub fn check_destination(dest: &Path) -> Result<(), OutputError> {
    check(dest, &resolve(dest)?)
}

/// [`check_destination`] of `dest`, resolved to `abs`.
pub(crate) fn check(dest: &Path, abs: &Path) -> Result<(), OutputError> {
    if dest.file_name().is_none() || abs.file_name().is_none() {
        return Err(OutputError::NotAFile {
            path: dest.to_path_buf(),
        });
    }
    match fs::metadata(abs) {
        Ok(m) if m.is_dir() => {
            return Err(OutputError::IsADirectory {
                path: dest.to_path_buf(),
            });
        }
        Ok(m) if !m.is_file() => {
            return Err(OutputError::NotARegularFile {
                path: dest.to_path_buf(),
                kind: kind(m.file_type()),
            });
        }
        _ => {}
    }
    nearest_existing_dir(dest, abs).map(|_| ())
}

/// The nearest ancestor of `abs` (not `abs` itself) that exists; an error naming `dest`
/// when that ancestor is not a directory.
pub(crate) fn nearest_existing_dir(dest: &Path, abs: &Path) -> Result<PathBuf, OutputError> {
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

/// Whether `a` and `b` are one existing file (through any path or link).
#[cfg(unix)]
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    matches!((fs::canonicalize(a), fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("output-path-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        fs::canonicalize(&dir).unwrap()
    }

    #[test]
    fn dot_dot_after_a_link_goes_to_the_parent_of_its_target() {
        let dir = scratch("dotdot");
        fs::create_dir_all(dir.join("elsewhere/d")).unwrap();
        fs::create_dir_all(dir.join("here")).unwrap();
        std::os::unix::fs::symlink(dir.join("elsewhere/d"), dir.join("here/la")).unwrap();
        assert_eq!(
            resolve(&dir.join("here/la/../y.csv")).unwrap(),
            dir.join("elsewhere/y.csv")
        );
        // Missing directories are appended as they are; `..` after one comes back.
        assert_eq!(
            resolve(&dir.join("here/new/../la/../z.csv")).unwrap(),
            dir.join("elsewhere/z.csv")
        );
        assert_eq!(
            resolve(&dir.join("here/./new/x.csv")).unwrap(),
            dir.join("here/new/x.csv")
        );
        // The last component is not followed.
        assert_eq!(resolve(&dir.join("here/la")).unwrap(), dir.join("here/la"));
        let given = dir.join("here/la/../y.csv");
        assert_eq!(
            shown(&given, &dir.join("elsewhere/y.csv")),
            dir.join("elsewhere/y.csv")
        );
        assert_eq!(shown(Path::new("a/b.csv"), &dir), Path::new("a/b.csv"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_device_is_not_a_destination() {
        match check_destination(Path::new("/dev/null")) {
            Err(OutputError::NotARegularFile { kind, .. }) => {
                assert!(kind.starts_with("a character device"), "{kind}")
            }
            other => panic!("{other:?}"),
        }
    }
}
