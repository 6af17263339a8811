//! Why an output could not be written.

use std::path::PathBuf;

/// An output file that could not be staged or put in place. Every variant names the
/// destination the user asked for, never a staging path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An ancestor of the destination exists and is not a directory.
    #[error("cannot write {path}: {ancestor} is not a directory")]
    NotADirectory {
        /// The destination.
        path: PathBuf,
        /// The ancestor that is a regular file (or other non-directory).
        ancestor: PathBuf,
    },
    /// The destination is an existing directory.
    #[error("cannot write {path}: it is a directory")]
    IsADirectory {
        /// The destination.
        path: PathBuf,
    },
    /// The destination has no file name (`..`, `/`, empty).
    #[error("cannot write {path}: not a file path")]
    NotAFile {
        /// The destination.
        path: PathBuf,
    },
    /// The destination exists and is neither a regular file nor a directory (a terminal,
    /// a serial port, a pipe): an output is a regular file or a new one.
    #[error("cannot write {path}: it is {kind}, not a regular file")]
    NotARegularFile {
        /// The destination.
        path: PathBuf,
        /// What it is ("a character device", "a named pipe", ...).
        kind: &'static str,
    },
    /// The destination is a file this run reads (a task written over by its program), by
    /// its path or through any link to it.
    #[error("cannot write {path}: {label} would overwrite {input}, an input of this run")]
    IsAnInput {
        /// The destination.
        path: PathBuf,
        /// The output, as its writer described it.
        label: String,
        /// The input, as it was named.
        input: PathBuf,
    },
    /// Two outputs of one run are one file (or one lies below the other): one would
    /// replace the other.
    #[error("cannot write {path}: it is both {first} and {second}")]
    Clash {
        /// The destination.
        path: PathBuf,
        /// The output staged first, as its writer described it.
        first: String,
        /// The output staged second.
        second: String,
    },
    /// An I/O operation failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The destination.
        path: PathBuf,
        /// The error of the operating system.
        source: std::io::Error,
    },
}

impl OutputError {
    /// The destination the error names.
    pub fn path(&self) -> &std::path::Path {
        match self {
            OutputError::NotADirectory { path, .. }
            | OutputError::IsADirectory { path }
            | OutputError::NotAFile { path }
            | OutputError::NotARegularFile { path, .. }
            | OutputError::IsAnInput { path, .. }
            | OutputError::Clash { path, .. }
            | OutputError::Io { path, .. } => path,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_error_names_its_destination() {
        let p = PathBuf::from("out/a.csv");
        for e in [
            OutputError::NotADirectory {
                path: p.clone(),
                ancestor: PathBuf::from("out"),
            },
            OutputError::IsADirectory { path: p.clone() },
            OutputError::NotAFile { path: p.clone() },
            OutputError::NotARegularFile {
                path: p.clone(),
                kind: "a character device",
            },
            OutputError::IsAnInput {
                path: p.clone(),
                label: "the program (-o out/a.csv)".to_string(),
                input: PathBuf::from("task.toml"),
            },
            OutputError::Clash {
                path: p.clone(),
                first: "the program (-o out/a.csv)".to_string(),
                second: "a.csv of the charts (--out out)".to_string(),
            },
            OutputError::Io {
                path: p.clone(),
                source: std::io::Error::other("full"),
            },
        ] {
            assert_eq!(e.path(), p);
            assert!(e.to_string().starts_with("cannot write out/a.csv"), "{e}");
        }
    }
}
