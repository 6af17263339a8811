#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! The README's commands, run as a reader would run them, print what the README shows.
//!
//! Every ```` ```text ```` block holds commands (`$ pioneer-arm …`), each followed by
//! its standard output as the program prints it (and its standard error after it, for a
//! command ending in `2>&1`); a line `...` stands for any number of
//! lines, and the numbers of a timing (`computed in`, `stage times:`, `rendered in`)
//! are not compared. Every `pioneer-arm` line of a ```` ```sh ```` block must exit 0
//! (`> FILE` saves standard output; lines that need an arm on a serial port are
//! skipped). All of them run in order in one directory holding a copy of `programs/`,
//! as on a fresh checkout, so that the repository's own files are not written over.
//!
//! What broke: the README showed outputs of earlier versions (`wrote …` lines that had
//! become other lines, numbers of older planners) and a reach band that `ik` disproves.

use std::path::Path;
use std::process::Command;

mod common;

/// One fenced block of the README: its info string, first line number and lines.
struct Block {
    kind: String,
    line: usize,
    lines: Vec<String>,
}

fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut current: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        if let Some(info) = line.strip_prefix("```") {
            match current.take() {
                Some(b) => out.push(b),
                None => {
                    current = Some(Block {
                        kind: info.trim().to_string(),
                        line: i + 1,
                        lines: Vec::new(),
                    });
                }
            }
        } else if let Some(b) = current.as_mut() {
            b.lines.push(line.to_string());
        }
    }
    out
}

/// The markers after which a line's numbers are timings.
const TIMINGS: &[&str] = &["computed in ", "stage times: ", "rendered in ", "fit time "];

/// `line` with the numbers of a timing masked.
fn normalise(line: &str) -> String {
    let line = line.trim_end();
    let Some((at, marker)) = TIMINGS
        .iter()
        .filter_map(|m| line.find(m).map(|i| (i, *m)))
        .min()
    else {
        return line.to_string();
    };
    let (head, tail) = line.split_at(at + marker.len());
    let mut out = head.to_string();
    let mut in_number = false;
    for c in tail.chars() {
        if c.is_ascii_digit() || (in_number && c == '.') {
            if !in_number {
                out.push('#');
            }
            in_number = true;
        } else {
            in_number = false;
            out.push(c);
        }
    }
    out
}

/// Whether `actual` matches `expected`, where a line `...` matches any run of lines.
fn matches(expected: &[String], actual: &[String]) -> bool {
    match expected.split_first() {
        None => actual.is_empty(),
        Some((first, rest)) if first == "..." => {
            (0..=actual.len()).any(|skip| matches(rest, &actual[skip..]))
        }
        Some((first, rest)) => actual
            .split_first()
            .is_some_and(|(a, tail)| normalise(a) == normalise(first) && matches(rest, tail)),
    }
}

/// Splits a shell line into words (no quoting is used in the README's commands).
fn words(line: &str) -> Vec<String> {
    line.split_whitespace().map(str::to_string).collect()
}

fn run(dir: &Path, args: &[String]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

#[test]
fn the_readme_commands_print_what_the_readme_shows() {
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    let dir = common::scratch("readme", "checkout");
    copy_dir(&common::root().join("programs"), &dir.join("programs"));
    let mut compared = 0;
    let mut ran = 0;
    let mut failures = Vec::new();
    for b in blocks(&readme) {
        match b.kind.as_str() {
            "text" if b.lines.first().is_some_and(|l| l.starts_with("$ ")) => {
                // Commands and their outputs.
                let mut k = 0;
                while k < b.lines.len() {
                    let cmd = b.lines[k].strip_prefix("$ ").unwrap();
                    let mut expected = Vec::new();
                    k += 1;
                    while k < b.lines.len() && !b.lines[k].starts_with("$ ") {
                        expected.push(b.lines[k].clone());
                        k += 1;
                    }
                    while expected.last().is_some_and(|l| l.trim().is_empty()) {
                        expected.pop();
                    }
                    // `2>&1`: standard error is compared too, after standard output.
                    let (line, with_stderr) = match cmd.strip_suffix(" 2>&1") {
                        Some(c) => (c, true),
                        None => (cmd, false),
                    };
                    let w = words(line);
                    assert_eq!(w[0], "pioneer-arm", "README.md:{}: {cmd}", b.line);
                    let o = run(&dir, &w[1..]);
                    let mut text = String::from_utf8_lossy(&o.stdout).into_owned();
                    if with_stderr {
                        text.push_str(&String::from_utf8_lossy(&o.stderr));
                    }
                    let actual: Vec<String> = text.lines().map(str::to_string).collect();
                    compared += 1;
                    if !matches(&expected, &actual) {
                        failures.push(format!(
                            "README.md:{}: `{cmd}` (exit {:?}) prints\n{}\n--- the README shows\n{}\n--- stderr\n{}",
                            b.line,
                            o.status.code(),
                            actual.join("\n"),
                            expected.join("\n"),
                            String::from_utf8_lossy(&o.stderr)
                        ));
                    }
                }
            }
            "sh" => {
                for line in &b.lines {
                    let cmd = line.split(" #").next().unwrap_or_default().trim();
                    if !cmd.starts_with("pioneer-arm ") || cmd.contains("--port") {
                        continue;
                    }
                    let (cmd, save) = match cmd.split_once(" > ") {
                        Some((c, f)) => (c, Some(f.trim())),
                        None => (cmd, None),
                    };
                    let w = words(cmd);
                    let o = run(&dir, &w[1..]);
                    ran += 1;
                    if o.status.code() != Some(0) {
                        failures.push(format!(
                            "README.md:{}: `{cmd}` exits {:?}: {}",
                            b.line,
                            o.status.code(),
                            String::from_utf8_lossy(&o.stderr)
                        ));
                    }
                    if let Some(f) = save {
                        std::fs::write(dir.join(f), &o.stdout).unwrap();
                    }
                }
            }
            _ => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(compared >= 8, "only {compared} commands compared");
    assert!(ran >= 3, "only {ran} commands run");
}

#[test]
fn the_comparison_masks_timings_and_elides_only_where_asked() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(
        normalise("97 cells: 6917 reachable; computed in 0.84 s (33.0 M kinematic evaluations/s)"),
        "97 cells: 6917 reachable; computed in # s (# M kinematic evaluations/s)"
    );
    assert_eq!(
        normalise("tool path length: 2.2475 m"),
        "tool path length: 2.2475 m"
    );
    assert!(matches(&s(&["a", "...", "d"]), &s(&["a", "b", "c", "d"])));
    assert!(matches(&s(&["a", "...", "d"]), &s(&["a", "d"])));
    assert!(!matches(&s(&["a", "d"]), &s(&["a", "b", "d"])));
    assert!(!matches(&s(&["a", "2.2475 m"]), &s(&["a", "2.2476 m"])));
    assert!(matches(
        &s(&["stage times: sweep 1.3 ms"]),
        &s(&["stage times: sweep 12.25 ms"])
    ));
    let b = blocks("x\n```text\n$ pioneer-arm fk\nout\n```\n```sh\npioneer-arm a\n```\n");
    assert_eq!(b.len(), 2);
    assert_eq!(
        (b[0].kind.as_str(), b[0].line, b[0].lines.len()),
        ("text", 2, 2)
    );
}
