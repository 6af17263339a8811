//! Staged outputs: nothing lands before the commit, nothing is left after a failure.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use output::{OutputError, Staging, write_atomic};

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("output-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Every path below `dir`, sorted, with file contents: a snapshot to compare.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Option<Vec<u8>>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                out.push((p.clone(), None));
                stack.push(p);
            } else {
                let bytes = fs::read(&p).expect("read");
                out.push((p, Some(bytes)));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn nothing_lands_before_the_commit_and_everything_after() {
    let dir = scratch("commit");
    fs::write(dir.join("old.csv"), b"old").unwrap();
    let before = snapshot(&dir);
    let mut out = Staging::new();
    out.write(&dir.join("old.csv"), b"new").unwrap();
    let page = out.path(&dir.join("report/deep/index.html")).unwrap();
    fs::write(&page, b"<html>").unwrap();
    // Only the staging directory is new; every existing file is as it was.
    let during: Vec<_> = snapshot(&dir)
        .into_iter()
        .filter(|(p, _)| !p.to_string_lossy().contains(".pioneer-arm-staging-"))
        .collect();
    assert_eq!(during, before);
    let written = out.commit().unwrap();
    assert_eq!(
        written,
        vec![dir.join("old.csv"), dir.join("report/deep/index.html")]
    );
    assert_eq!(fs::read(dir.join("old.csv")).unwrap(), b"new");
    assert_eq!(
        fs::read(dir.join("report/deep/index.html")).unwrap(),
        b"<html>"
    );
    // The staging directory is gone.
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dropped_staging_leaves_the_tree_byte_identical() {
    let dir = scratch("drop");
    fs::write(dir.join("program.csv"), b"precious").unwrap();
    let before = snapshot(&dir);
    {
        let mut out = Staging::new();
        out.write(&dir.join("program.csv"), b"half").unwrap();
        out.write(&dir.join("new/dirs/chart.png"), b"png").unwrap();
        // A failure here: the staging is dropped without a commit.
    }
    assert_eq!(snapshot(&dir), before);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_staged_directory_lands_file_by_file_beside_what_is_there() {
    let dir = scratch("dir");
    fs::create_dir_all(dir.join("report")).unwrap();
    fs::write(dir.join("report/keep.txt"), b"keep").unwrap();
    fs::write(dir.join("report/index.html"), b"old").unwrap();
    let mut out = Staging::new();
    let staged = out.dir(&dir.join("report")).unwrap();
    fs::write(staged.join("index.html"), b"new").unwrap();
    fs::create_dir_all(staged.join("charts")).unwrap();
    fs::write(staged.join("charts/a.png"), b"png").unwrap();
    assert_eq!(
        out.destination_of(&staged.join("charts/a.png")),
        Some(dir.join("report/charts/a.png"))
    );
    let msg = out.unstage_message(&format!("cannot draw {}", staged.join("x.png").display()));
    assert_eq!(
        msg,
        format!("cannot draw {}", dir.join("report/x.png").display())
    );
    assert_eq!(fs::read(dir.join("report/index.html")).unwrap(), b"old");
    let mut written = out.commit().unwrap();
    written.sort();
    assert_eq!(
        written,
        vec![
            dir.join("report/charts/a.png"),
            dir.join("report/index.html")
        ]
    );
    assert_eq!(fs::read(dir.join("report/keep.txt")).unwrap(), b"keep");
    assert_eq!(fs::read(dir.join("report/index.html")).unwrap(), b"new");
    // A directory that is a file is refused.
    assert!(matches!(
        Staging::new().dir(&dir.join("report/keep.txt")),
        Err(OutputError::NotADirectory { .. })
    ));
    assert!(matches!(
        Staging::new().dir(&dir.join("report/keep.txt/sub")),
        Err(OutputError::NotADirectory { .. })
    ));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn relative_paths_between_staged_files_are_those_of_their_destinations() {
    let dir = scratch("relative");
    let mut out = Staging::new();
    let page = out.path(&dir.join("a/index.html")).unwrap();
    let chart = out.path(&dir.join("a/charts/x.png")).unwrap();
    let program = out.path(&dir.join("b/../prog.csv")).unwrap();
    assert_eq!(page.parent().unwrap().join("charts/x.png"), chart);
    assert_eq!(
        page.parent().unwrap().parent().unwrap().join("prog.csv"),
        program
    );
    // Staging the same destination again is refused, naming both.
    match out.path_as(&dir.join("a/./index.html"), "the page again") {
        Err(OutputError::Clash { first, second, .. }) => {
            assert_eq!(first, dir.join("a/index.html").display().to_string());
            assert_eq!(second, "the page again");
        }
        other => panic!("{other:?}"),
    }
    drop(out);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_destination_under_a_regular_file_is_refused_before_anything_is_made() {
    let dir = scratch("under-file");
    fs::write(dir.join("plain"), b"x").unwrap();
    let before = snapshot(&dir);
    let mut out = Staging::new();
    let err = out.path(&dir.join("plain/sub/chart.png")).unwrap_err();
    match &err {
        OutputError::NotADirectory { ancestor, .. } => assert_eq!(ancestor, &dir.join("plain")),
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("plain/sub/chart.png"), "{err}");
    let err = write_atomic(&dir.join("plain/x.csv"), b"y").unwrap_err();
    assert!(matches!(err, OutputError::NotADirectory { .. }), "{err:?}");
    assert_eq!(snapshot(&dir), before);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_is_not_a_destination() {
    let dir = scratch("is-dir");
    fs::create_dir(dir.join("d")).unwrap();
    assert!(matches!(
        Staging::new().path(&dir.join("d")),
        Err(OutputError::IsADirectory { .. })
    ));
    assert!(matches!(
        write_atomic(&dir.join("d"), b"x"),
        Err(OutputError::IsADirectory { .. })
    ));
    assert!(matches!(
        write_atomic(Path::new("/"), b"x"),
        Err(OutputError::NotAFile { .. })
    ));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_name_too_long_for_the_file_system_fails_cleanly() {
    let dir = scratch("long-name");
    fs::write(dir.join("keep"), b"k").unwrap();
    let before = snapshot(&dir);
    let long = "n".repeat(300);
    let mut out = Staging::new();
    out.write(&dir.join("first.csv"), b"1").unwrap();
    assert!(out.write(&dir.join(format!("{long}.png")), b"2").is_err());
    drop(out);
    assert!(write_atomic(&dir.join(format!("{long}.csv")), b"2").is_err());
    assert_eq!(snapshot(&dir), before);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_atomic_replaces_whole_and_creates_directories() {
    let dir = scratch("atomic");
    let dest = dir.join("x/y/out.csv");
    write_atomic(&dest, b"one").unwrap();
    write_atomic(&dest, b"two").unwrap();
    assert_eq!(fs::read(&dest).unwrap(), b"two");
    assert_eq!(fs::read_dir(dir.join("x/y")).unwrap().count(), 1);
    fs::remove_dir_all(&dir).unwrap();
}

/// A small tmpfs to fill, or `None` where this process may not mount one (not root).
struct SmallFs(PathBuf);

impl SmallFs {
    fn mount(name: &str, size: &str) -> Option<SmallFs> {
        let dir = scratch(name);
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            Some(SmallFs(dir))
        } else {
            eprintln!("cannot mount a tmpfs here (needs root): full-disk case not exercised");
            let _ = fs::remove_dir_all(&dir);
            None
        }
    }
}

impl Drop for SmallFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = fs::remove_dir_all(&self.0);
    }
}

#[test]
fn a_full_disk_leaves_the_old_file_whole() {
    let Some(small) = SmallFs::mount("full", "64k") else {
        return;
    };
    let dir = &small.0;
    fs::write(dir.join("out.csv"), vec![b'a'; 8 * 1024]).unwrap();
    let before = snapshot(dir);
    let big = vec![b'b'; 256 * 1024];
    let err = write_atomic(&dir.join("out.csv"), &big).unwrap_err();
    assert!(err.to_string().contains("out.csv"), "{err}");
    assert_eq!(snapshot(dir), before);
    {
        let mut out = Staging::new();
        assert!(out.write(&dir.join("out.csv"), &big).is_err());
    }
    assert_eq!(snapshot(dir), before);
}

#[test]
fn a_destination_on_another_file_system_is_copied_then_renamed() {
    let Some(small) = SmallFs::mount("other-fs", "1m") else {
        return;
    };
    let here = scratch("this-fs");
    let mut out = Staging::new();
    out.write(&here.join("a.csv"), b"here").unwrap();
    out.write(&small.0.join("sub/b.csv"), b"there").unwrap();
    out.commit().unwrap();
    assert_eq!(fs::read(here.join("a.csv")).unwrap(), b"here");
    assert_eq!(fs::read(small.0.join("sub/b.csv")).unwrap(), b"there");
    assert_eq!(fs::read_dir(small.0.join("sub")).unwrap().count(), 1);
    fs::remove_dir_all(&here).unwrap();
}

#[test]
fn a_cross_file_system_copy_that_does_not_fit_changes_nothing() {
    let Some(small) = SmallFs::mount("other-full", "64k") else {
        return;
    };
    let here = scratch("this-fs-2");
    fs::write(here.join("a.csv"), b"old a").unwrap();
    fs::write(small.0.join("b.csv"), b"old b").unwrap();
    let (before_here, before_there) = (snapshot(&here), snapshot(&small.0));
    let mut out = Staging::new();
    out.write(&here.join("a.csv"), b"new a").unwrap();
    out.write(&small.0.join("b.csv"), &vec![b'b'; 256 * 1024])
        .unwrap();
    assert!(out.commit().is_err());
    assert_eq!(snapshot(&here), before_here);
    assert_eq!(snapshot(&small.0), before_there);
    fs::remove_dir_all(&here).unwrap();
}

#[test]
fn a_protected_input_is_never_a_destination() {
    let dir = scratch("protect");
    fs::write(dir.join("task.toml"), b"task").unwrap();
    std::os::unix::fs::symlink(dir.join("task.toml"), dir.join("alias.csv")).unwrap();
    let before = snapshot(&dir);
    for dest in ["task.toml", "alias.csv", "./task.toml"] {
        // Protected first: refused when staged.
        let mut out = Staging::new();
        out.protect(&dir.join("task.toml"));
        out.write(&dir.join("other.csv"), b"fine").unwrap();
        match out.write(&dir.join(dest), b"program") {
            Err(OutputError::IsAnInput { path, .. }) => assert_eq!(path, dir.join(dest)),
            other => panic!("{dest}: {other:?}"),
        }
        drop(out);
        assert_eq!(snapshot(&dir), before, "{dest}");
        // Protected after it was staged: refused at the commit, before any file lands.
        let mut out = Staging::new();
        out.write(&dir.join("other.csv"), b"fine").unwrap();
        out.write(&dir.join(dest), b"program").unwrap();
        out.protect(&dir.join("task.toml"));
        match out.commit() {
            Err(OutputError::IsAnInput { path, .. }) => assert_eq!(path, dir.join(dest)),
            other => panic!("{dest}: {other:?}"),
        }
        assert_eq!(snapshot(&dir), before, "{dest}");
    }
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_outputs_at_one_place_are_refused_naming_both_before_anything_lands() {
    let dir = scratch("clash");
    fs::write(dir.join("old.csv"), b"old").unwrap();
    fs::hard_link(dir.join("old.csv"), dir.join("link.csv")).unwrap();
    let before = snapshot(&dir);
    // A file staged twice, through `..` or `.`: refused when staged.
    let mut out = Staging::new();
    out.path_as(&dir.join("a.gif"), "the animation (-o)")
        .unwrap();
    let err = out
        .path_as(&dir.join("./x/../a.gif"), "the strip (--strip)")
        .unwrap_err();
    assert!(
        err.to_string()
            .ends_with("it is both the animation (-o) and the strip (--strip)"),
        "{err}"
    );
    // Two names of one existing file.
    out.path_as(&dir.join("old.csv"), "the program (-o)")
        .unwrap();
    assert!(matches!(
        out.path_as(&dir.join("link.csv"), "the log"),
        Err(OutputError::Clash { .. })
    ));
    // A file below another, and a file at a staged directory's place.
    assert!(matches!(
        out.path_as(&dir.join("a.gif/b.png"), "below"),
        Err(OutputError::Clash { .. })
    ));
    assert!(matches!(
        out.dir_as(&dir.join("old.csv"), "the charts"),
        Err(OutputError::NotADirectory { .. })
    ));
    drop(out);
    // A file staged below a staged directory whose writer writes the same file: both
    // are kept apart while staged, and the commit refuses them before any rename.
    let mut out = Staging::new();
    let program = out
        .path_as(&dir.join("r/points.csv"), "the program (-o)")
        .unwrap();
    fs::write(&program, b"program").unwrap();
    let charts = out.dir_as(&dir.join("r"), "the charts (--out)").unwrap();
    fs::write(charts.join("points.csv"), b"points").unwrap();
    fs::write(charts.join("other.png"), b"png").unwrap();
    assert_eq!(fs::read(&program).unwrap(), b"program");
    match out.commit() {
        Err(OutputError::Clash {
            path,
            first,
            second,
        }) => {
            assert_eq!(path, dir.join("r/points.csv"));
            assert_eq!(first, "the program (-o)");
            assert_eq!(second, "points.csv of the charts (--out)");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(snapshot(&dir), before);
    // The directory first, then a file below it that its writer then writes over; and
    // one it wrote before.
    let mut out = Staging::new();
    let report = out.dir_as(&dir.join("w"), "the report (-o w)").unwrap();
    out.write_as(&dir.join("w/map.txt"), "the map", b"map")
        .unwrap();
    fs::write(report.join("index.html"), b"page").unwrap();
    assert!(matches!(
        out.write_as(&dir.join("w/index.html"), "the page", b"x"),
        Err(OutputError::Clash { .. })
    ));
    // The file is where the directory's pages find it.
    assert_eq!(fs::read(report.join("map.txt")).unwrap(), b"map");
    fs::write(report.join("map.txt"), b"other").unwrap();
    match out.commit() {
        Err(e @ OutputError::Clash { .. }) => assert!(
            e.to_string()
                .ends_with("it is both the map and map.txt of the report (-o w)"),
            "{e}"
        ),
        other => panic!("{other:?}"),
    }
    assert_eq!(snapshot(&dir), before);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dot_dot_after_a_link_lands_where_the_os_goes_and_is_named_so() {
    let dir = fs::canonicalize(scratch("link-dotdot")).unwrap();
    fs::create_dir_all(dir.join("elsewhere/d")).unwrap();
    fs::create_dir_all(dir.join("here")).unwrap();
    std::os::unix::fs::symlink(dir.join("elsewhere/d"), dir.join("here/la")).unwrap();
    let mut out = Staging::new();
    out.write(&dir.join("here/la/../y.csv"), b"y").unwrap();
    let written = out.commit().unwrap();
    assert_eq!(written, vec![dir.join("elsewhere/y.csv")]);
    assert_eq!(fs::read(dir.join("elsewhere/y.csv")).unwrap(), b"y");
    assert!(!dir.join("here/y.csv").exists());
    fs::remove_dir_all(&dir).unwrap();
}
