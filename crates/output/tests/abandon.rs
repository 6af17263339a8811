//! `abandon_all`, in a test binary of its own: it removes every live staging directory of
//! the process, which would disturb tests running beside it.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::fs;

use output::Staging;

#[test]
fn abandon_all_removes_live_staging_directories() {
    let dir = std::env::temp_dir().join(format!("output-abandon-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let mut out = Staging::new();
    let staged = out.path(&dir.join("a.csv")).unwrap();
    fs::write(&staged, b"a").unwrap();
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    assert!(output::abandon_all() >= 1);
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
    // A writer still running cannot bring the staging directory back: making a directory
    // below a staged path, staging a new file, or a new staging all fail and make nothing.
    let err = output::create_dir_all(&staged.join("charts")).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::Interrupted);
    assert!(out.path(&dir.join("sub/b.csv")).is_err());
    assert!(Staging::new().write(&dir.join("c.csv"), b"c").is_err());
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
    // The commit of an abandoned staging fails and touches nothing, even with a
    // destination directory to make.
    assert!(out.commit().is_err());
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
    fs::remove_dir_all(&dir).unwrap();
}
