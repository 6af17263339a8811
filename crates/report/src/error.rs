//! Errors of rendering.

/// Why a chart could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The embedded font could not be registered.
    #[error("cannot load the embedded font")]
    Font,
    /// Drawing failed.
    #[error("cannot draw {file}: {reason}")]
    Draw {
        /// The file being drawn.
        file: String,
        /// What the backend said.
        reason: String,
    },
    /// A file to be linked does not exist.
    #[error("missing file {file}")]
    MissingFile {
        /// The path.
        file: String,
    },
    /// A figure asked for a seam point the plan does not have.
    #[error("the seam has points 0..{}, got {point}", points.saturating_sub(1))]
    NoSuchPoint {
        /// The point asked for.
        point: usize,
        /// How many the plan has.
        points: usize,
    },
    /// A directory or file could not be created.
    #[error("cannot write {file}: {source}")]
    Io {
        /// The path.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
}
