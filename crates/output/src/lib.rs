//! Output files that land whole or not at all.
//!
//! A command that writes several files (a program, its charts, an HTML page) must leave
//! every existing file as it was when it fails part-way: a chart that cannot be drawn, a
//! full disk, a path under a regular file, a directory that cannot be written, a signal.
//! [`Staging`] gives each destination a staged path inside one hidden staging directory;
//! writers write there; [`Staging::commit`] then checks that no two outputs are one file,
//! puts every file beside its destination (which shows that each directory can be
//! written) and keeps aside every file it replaces, and only then renames the files into
//! place: a rename that still fails puts the kept files back. Until the commit nothing
//! outside the staging directory is touched, and a staging that is dropped without a
//! commit (an error, a panic, or [`abandon_all`] from a signal handler) removes its
//! directory; what a killed run left is removed by the next run that stages there
//! ([`sweep`]).
//!
//! Destinations are resolved as the operating system resolves them ([`resolve`]: `..`
//! after a symbolic link goes to the parent of its target). The staging directory
//! mirrors the absolute destination paths (the files staged one by one in one mirror,
//! each staged directory in a mirror of its own, so that what two outputs write at one
//! place stays apart until the commit refuses it; a file staged below a staged directory
//! is staged inside it), so relative links between staged files (an HTML page and its
//! charts) resolve inside it exactly as they will at the destinations. It is made in
//! the nearest existing ancestor directory of the first destination, so that the final
//! renames stay on one file system; a destination on another file system is copied
//! beside itself first and then renamed, so each file is still replaced atomically.
//!
//! [`write_atomic`] does the same for one file written from bytes.

mod clash;
mod error;
mod land;
mod path;
mod registry;
mod staging;
mod sweep;

pub use error::OutputError;
pub use path::{check_destination, resolve, shown};
pub use registry::{abandon_all, create_dir_all};
pub use staging::{Staging, write_atomic};
pub use sweep::sweep;
