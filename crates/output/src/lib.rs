//! Output files that land whole or not at all.
//!
//! A command that writes several files (a program, its charts, an HTML page) must leave
//! every existing file as it was when it fails part-way: a chart that cannot be drawn, a
//! full disk, a path under a regular file, a signal. [`Staging`] gives each destination a
//! staged path inside one hidden staging directory; writers write there; [`Staging::commit`]
//! then creates the destination directories and renames every staged file into place.
//! Until the commit nothing outside the staging directory is touched, and a staging that is
//! dropped without a commit (an error, a panic, or [`abandon_all`] from a signal handler)
//! removes its directory.
//!
//! The staging directory mirrors the absolute destination paths, so relative links between
//! staged files (an HTML page and its charts) resolve inside it exactly as they will at the
//! destinations. It is made in the nearest existing ancestor directory of the first
//! destination, so that the final renames stay on one file system; a destination on another
//! file system is copied beside itself first and then renamed, so each file is still
//! replaced atomically.
//!
//! [`write_atomic`] does the same for one file written from bytes.

mod error;
mod registry;
mod staging;

pub use error::OutputError;
pub use registry::{abandon_all, create_dir_all};
pub use staging::{Staging, check_destination, write_atomic};
