//! Errors of reading a program: every fault, each with its line.

use std::fmt;

/// One thing wrong with a program file.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// 1-based line in the file.
    pub line: usize,
    /// The column (or `header`, `time_s`…) at fault, when there is one.
    pub field: Option<String>,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}", self.line)?;
        if let Some(field) = &self.field {
            write!(f, ", `{field}`")?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// Why a program could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ProgramError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file could not be written (the message names the file and why); an existing
    /// file is as it was.
    #[error("{reason}")]
    Write {
        /// The file.
        file: String,
        /// What went wrong, with the path.
        reason: String,
    },
    /// The file is not a valid program; every fault found is listed.
    #[error("{file}: {} fault(s):\n{}", faults.len(), list(file, faults))]
    Invalid {
        /// The file.
        file: String,
        /// Every fault found, in line order.
        faults: Vec<Fault>,
    },
}

fn list(file: &str, faults: &[Fault]) -> String {
    let lines: Vec<String> = faults
        .iter()
        .take(50)
        .map(|f| {
            let field = f
                .field
                .as_ref()
                .map(|x| format!(" `{x}`:"))
                .unwrap_or_default();
            format!("  {file}:{}:{field} {}", f.line, f.reason)
        })
        .collect();
    let more = faults.len().saturating_sub(50);
    if more > 0 {
        format!("{}\n  … and {more} more", lines.join("\n"))
    } else {
        lines.join("\n")
    }
}
