#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! `pioneer-arm demo` and `pioneer-arm report` end to end (debug build, coarse settings):
//! every page links only files that exist beside it, nothing comes from the network, and
//! bad input exits 2 without a page.

use std::path::{Path, PathBuf};

mod common;

use common::run;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("cli-demo", name)
}

/// A URL path of a page as a relative file path (the pages percent-encode every byte
/// outside the unreserved set).
fn url_to_path(url: &str) -> PathBuf {
    let bytes = url.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap();
            out.push(u8::from_str_radix(hex, 16).unwrap());
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    PathBuf::from(String::from_utf8(out).unwrap())
}

/// `path` with `.` and `..` folded lexically.
fn fold(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            std::path::Component::ParentDir => {
                assert!(out.pop(), "{} leaves the root", path.display());
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// What the pages under a directory hold.
#[derive(Debug, Default)]
struct Pages {
    /// The pages found.
    pages: usize,
    /// Pages with a link to the page above them.
    with_up: usize,
    /// Every `<img>` by its file, with its alt text.
    images: Vec<(PathBuf, String)>,
}

/// Checks every page under `dir`, parsed (each is well-formed): each `src` and `href` is a
/// relative path to a file that exists and stays inside `dir`, or `#id` of an element of
/// the same page; nothing comes from the network and no script runs; every page has a
/// table of contents listing each of its sections; every `<img>` has an alt text.
fn check_pages(dir: &Path) -> Pages {
    let root = fold(&std::fs::canonicalize(dir).unwrap());
    let mut found = Pages::default();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.file_name().is_none_or(|n| n != "index.html") {
                continue;
            }
            found.pages += 1;
            let html = std::fs::read_to_string(&p).unwrap();
            assert!(
                !html.contains("http://") && !html.contains("https://"),
                "{}",
                p.display()
            );
            let doc = roxmltree::Document::parse_with_options(
                &html,
                roxmltree::ParsingOptions {
                    allow_dtd: true,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let page_dir = fold(&std::fs::canonicalize(p.parent().unwrap()).unwrap());
            let ids: Vec<&str> = doc
                .descendants()
                .filter_map(|n| n.attribute("id"))
                .collect();
            let mut links = 0;
            for n in doc.descendants().filter(|n| n.is_element()) {
                assert!(!n.has_tag_name("script"), "{}", p.display());
                for attr in ["src", "href"] {
                    let Some(url) = n.attribute(attr) else {
                        continue;
                    };
                    links += 1;
                    if let Some(id) = url.strip_prefix('#') {
                        assert!(ids.contains(&id), "{} links #{id}", p.display());
                        continue;
                    }
                    assert!(!url.starts_with('/') && !url.contains(':'), "{url}");
                    let target = fold(&page_dir.join(url_to_path(url)));
                    assert!(
                        target.starts_with(&root),
                        "{} links {url}, outside {}",
                        p.display(),
                        dir.display()
                    );
                    assert!(
                        target.is_file(),
                        "{} links {url}, which does not exist",
                        p.display()
                    );
                    if n.has_tag_name("img") {
                        let alt = n.attribute("alt").unwrap_or_default();
                        assert!(!alt.trim().is_empty(), "{}: {url} has no alt", p.display());
                        found.images.push((target, alt.to_string()));
                    }
                }
            }
            assert!(links > 0, "{}", p.display());
            let toc = doc
                .descendants()
                .find(|n| n.has_tag_name("nav") && n.attribute("class") == Some("toc"))
                .unwrap_or_else(|| panic!("{} has no contents", p.display()));
            let sections = doc
                .descendants()
                .filter(|n| n.has_tag_name("section"))
                .count();
            let entries = toc.descendants().filter(|n| n.has_tag_name("a")).count();
            assert_eq!(entries, sections, "{}", p.display());
            if doc
                .descendants()
                .any(|n| n.has_tag_name("nav") && n.attribute("class") == Some("up"))
            {
                found.with_up += 1;
            }
        }
    }
    found
}

#[test]
fn the_demo_makes_every_report_and_links_only_what_exists() {
    let dir = scratch("demo");
    let o = run(&[
        "demo",
        "-o",
        dir.to_str().unwrap(),
        "--resolution",
        "3cm",
        "--directions",
        "40",
        "--speed",
        "8",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The top page, three program pages, the workspace page and the SO-101's workspace,
    // stacking and weld pages; every page below the top one links back to it; every
    // figure says what it shows.
    let pages = check_pages(&dir);
    assert_eq!(pages.pages, 8);
    assert_eq!(pages.with_up, 7);
    assert!(pages.images.len() > 20, "{pages:?}");
    for (file, alt) in &pages.images {
        assert!(
            report::captions::is_described(file),
            "{}: {alt}",
            file.display()
        );
        assert_eq!(*alt, report::captions::caption(file));
    }
    // The index shows each job's numbers as a table, and links the workspace map.
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert_eq!(
        index.matches("<table").count(),
        8,
        "the headline, 3 jobs, the workspace and the SO-101's workspace, stacking and weld"
    );
    // The SO-101's part: its figures, its desk, its page (which links back).
    assert!(index.contains("href=\"so101-workspace/index.html\""));
    assert!(index.contains("src=\"so101-workspace/accuracy-down-z20mm.png\""));
    assert!(index.contains("reach radius") && index.contains("accuracy at the servos"));
    let so101 = std::fs::read_to_string(dir.join("so101-workspace/index.html")).unwrap();
    assert!(so101.contains("href=\"../index.html\""));
    // The SO-101's stacking: its page, its strip, and its program the committed one.
    assert!(index.contains("href=\"so101-stacking/index.html\""));
    assert!(index.contains("src=\"so101-stacking/keyframes.png\""));
    for (page, program) in [
        ("so101-stacking", "so101-pick-place.csv"),
        ("so101-weld", "so101-weld.csv"),
    ] {
        assert!(index.contains(&format!("href=\"{page}/index.html\"")));
        let made = std::fs::read_to_string(dir.join(page).join("program.csv")).unwrap();
        let committed = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("programs")
                .join(program),
        )
        .unwrap();
        assert_eq!(made, committed, "{page}");
    }
    assert!(index.contains("src=\"so101-weld/keyframes.png\""));
    assert!(index.contains("href=\"workspace/reach-map.txt\""));
    let ws = std::fs::read_to_string(dir.join("workspace/index.html")).unwrap();
    assert!(ws.contains("href=\"reach-map.txt\""));
    assert!(ws.contains("href=\"../index.html\""));
    for name in ["stacking", "weld-line", "weld-arc"] {
        let d = dir.join(name);
        for f in [
            "program.csv",
            "animation.gif",
            "keyframes.png",
            "inputs.png",
            "path-side.png",
        ] {
            assert!(d.join(f).is_file(), "{name}/{f}");
        }
        assert!(
            std::fs::read(d.join("animation.gif"))
                .unwrap()
                .starts_with(b"GIF89a")
        );
        // The demo's programs are the committed examples.
        let committed = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("programs")
                .join(format!("{name}.csv")),
        )
        .unwrap();
        let made = std::fs::read_to_string(d.join("program.csv")).unwrap();
        // Only the generator's path may differ.
        let strip = |t: &str| {
            t.lines()
                .filter(|l| !l.starts_with("# generator"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(strip(&made), strip(&committed), "{name}");
    }
    for f in [
        "fig11-l-star.png",
        "l-star-strip.png",
        "wire-top.png",
        "errors.png",
        "points.csv",
    ] {
        assert!(dir.join("weld-arc").join(f).is_file(), "{f}");
    }
    assert!(dir.join("workspace/reach-map.txt").is_file());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("demo: "), "{text}");
}

#[test]
fn report_pages_for_a_weld_job_and_a_program_and_bad_input() {
    let dir = scratch("report");
    let weld = dir.join("weld");
    let o = run(&[
        "report",
        "--weld",
        "programs/weld-line.toml",
        "--speed",
        "8",
        "-o",
        weld.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("max |l* − l_ČL1|"));
    let prog = dir.join("program");
    let o = run(&[
        "report",
        "--program",
        "programs/stacking.csv",
        "--speed",
        "8",
        "-o",
        prog.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let pages = check_pages(&dir);
    assert_eq!(pages.pages, 2);
    assert_eq!(pages.with_up, 0, "a page of its own has no page above");
    // Two sources at once, or none: exit 2, no page.
    let bad = dir.join("bad");
    let o = run(&[
        "report",
        "--weld",
        "programs/weld-line.toml",
        "--task",
        "programs/stacking.toml",
        "-o",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["report", "-o", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!bad.join("index.html").exists());
}

#[test]
fn the_demo_checks_its_settings_before_writing_anything() {
    let dir = scratch("demo-bad");
    let out = dir.join("d");
    let o = run(&["demo", "-o", out.to_str().unwrap(), "--resolution", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resolution"));
    assert!(!out.exists());
    let o = run(&["demo", "-o", out.to_str().unwrap(), "--speed", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
}
