//! Writing and reading programs loses nothing: the example program round-trips byte for
//! byte, and so do thousands of random valid programs with awkward labels, metadata and
//! comments; their keyframes sit on the lines `line_of_keyframe` says; and `ticks_at`
//! interpolates linearly between keyframes and holds outside them.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::{Arm, SERVO_COUNT, Ticks};
use program::{END, HEADER, Keyframe, MAGIC, Program, ProgramError};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const FILE: &str = "random.csv";

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn the_example_program_round_trips_byte_for_byte() {
    let arm = Arm::nominal();
    let path = root().join("programs/stacking.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let p = Program::parse(&text, "programs/stacking.csv", &arm).unwrap();
    assert_eq!(p.to_csv(), text);
    // Through the file functions too.
    let read = Program::read(&path, &arm).unwrap();
    assert_eq!(read, p);
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("round-trip/stacking.csv");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    read.write(&out, &arm).unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    // What the example holds.
    assert_eq!(p.keyframes.len(), 34);
    assert_eq!(p.meta("task"), Some("stacking"));
    assert_eq!(p.meta("line-tolerance-m"), Some("0.001"));
    assert_eq!(p.keyframes[0].label, "start");
    assert_eq!(p.duration_s(), 34.854);
    assert!(p.body_comments.is_empty());
}

#[test]
fn writing_an_invalid_program_fails_and_writes_nothing() {
    let arm = Arm::nominal();
    let mut p = Program::parse(
        &std::fs::read_to_string(root().join("programs/stacking.csv")).unwrap(),
        "stacking.csv",
        &arm,
    )
    .unwrap();
    p.keyframes[3].ticks[2] = 250; // above the elbow's max, and far too fast
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("round-trip/invalid.csv");
    let _ = std::fs::remove_file(&out);
    match p.write(&out, &arm) {
        Err(ProgramError::Invalid { faults, .. }) => {
            let line = p.line_of_keyframe(3);
            assert!(
                faults
                    .iter()
                    .any(|f| f.line == line && f.field.as_deref() == Some("elbow"))
            );
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
    assert!(!out.exists(), "an invalid program was written");
}

/// Text that needs care in a CSV field or a comment (no line breaks: a label is one line).
const PIECES: &[&str] = &[
    "red",
    "down to pick",
    "lift",
    ",",
    "a,b",
    ",,",
    "\"",
    "say \"hi\"",
    "\"\"",
    "#",
    "# x",
    " ",
    "  ",
    "\t",
    "čšž",
    "Ω≈√",
    "🤖",
    "日本語",
    "[line]",
    "[above 0.0650]",
    "[",
    "]",
    "'",
    ";",
    ":",
    "=",
    "0.000",
    "127",
    "\\",
    "é",
];

fn random_text(rng: &mut StdRng, pieces: &[&str], max: usize) -> String {
    let n = rng.random_range(0..=max);
    (0..n)
        .map(|_| pieces[rng.random_range(0..pieces.len())])
        .collect()
}

fn random_label(rng: &mut StdRng) -> String {
    match rng.random_range(0..10) {
        0 => String::new(),
        1 => format!("#{}", random_text(rng, PIECES, 4)),
        2 => format!("  {}", random_text(rng, PIECES, 4)),
        3 => format!("{} ", random_text(rng, PIECES, 4)),
        4 => format!("\"{}\"", random_text(rng, PIECES, 3)),
        5 => format!("{} [line]", random_text(rng, PIECES, 3)),
        _ => random_text(rng, PIECES, 6),
    }
}

/// A comment line's text. The pieces leave out `"`: a quote at the start of a field of a
/// comment line is a known reader defect, tested on its own below.
fn random_comment(rng: &mut StdRng) -> String {
    let safe: Vec<&str> = PIECES
        .iter()
        .copied()
        .filter(|p| !p.contains('"'))
        .collect();
    match rng.random_range(0..4) {
        0 => "#".to_string(),
        1 => format!("# {}", random_text(rng, &safe, 5)),
        _ => format!("#{}", random_text(rng, &safe, 8)),
    }
}

fn random_preamble_line(rng: &mut StdRng, i: usize) -> String {
    match rng.random_range(0..4) {
        // Metadata lines are raw text: quotes are fine here.
        0 => format!("# key{i}: {}", random_text(rng, PIECES, 5)),
        1 => format!("#{}", random_text(rng, PIECES, 5)),
        2 => "#".to_string(),
        _ => format!("# generator: pioneer-arm {}", random_text(rng, PIECES, 2)),
    }
}

/// A random program valid for `arm`: ticks inside every servo's range, every segment at
/// or below every servo's speed limit (sometimes exactly at it), whole-ms times.
/// `grid_ms` sets the time grid (1 for any millisecond).
fn random_program(rng: &mut StdRng, arm: &Arm, grid_ms: u64) -> Program {
    let cal = arm.servos();
    let n = rng.random_range(1..=40);
    let mut ms: u64 = rng.random_range(0..=5000) / grid_ms * grid_ms;
    let mut keyframes: Vec<Keyframe> = Vec::with_capacity(n);
    for _ in 0..n {
        let ticks: Ticks = std::array::from_fn(|j| {
            let c = &cal[j];
            match rng.random_range(0..6) {
                0 => c.min,
                1 => c.max,
                _ => rng.random_range(c.min..=c.max),
            }
        });
        if let Some(prev) = keyframes.last() {
            // The slowest servo's need [ms], rounded up.
            let need = (0..SERVO_COUNT)
                .map(|j| {
                    let d = f64::from(prev.ticks[j].abs_diff(ticks[j]));
                    (d / cal[j].max_speed_ticks_per_s * 1000.0).ceil() as u64
                })
                .max()
                .unwrap()
                .max(1);
            let extra = if rng.random_bool(0.3) {
                0
            } else {
                rng.random_range(0..=3000)
            };
            ms += (need + extra).div_ceil(grid_ms) * grid_ms;
        }
        keyframes.push(Keyframe {
            time_s: ms as f64 / 1000.0,
            ticks,
            label: random_label(rng),
        });
    }
    let preamble = (0..rng.random_range(0..=5))
        .map(|i| random_preamble_line(rng, i))
        .collect();
    let mut body_comments: Vec<(usize, String)> = (0..rng.random_range(0..=5))
        .map(|_| (rng.random_range(0..=n), random_comment(rng)))
        .collect();
    body_comments.sort_by_key(|(i, _)| *i);
    Program {
        preamble,
        keyframes,
        body_comments,
    }
}

/// The 1-based lines of the keyframe rows, found in the text itself: after the header,
/// every line that is not a comment.
fn keyframe_lines(text: &str, preamble: usize) -> Vec<usize> {
    let lines: Vec<&str> = text.split('\n').collect();
    assert_eq!(lines[0], MAGIC);
    assert!(lines[1 + preamble].starts_with("# keyframes: "), "{text}");
    assert_eq!(lines[2 + preamble], HEADER);
    assert_eq!(lines.last(), Some(&""), "the text ends with a line break");
    assert_eq!(
        lines[lines.len() - 2],
        END,
        "the text ends with the end marker"
    );
    (3 + preamble..lines.len() - 1)
        .filter(|&i| !lines[i].starts_with('#'))
        .map(|i| i + 1)
        .collect()
}

fn check_program(case: usize, p: &Program, arm: &Arm) {
    let ctx = || format!("case {case}:\n{}", p.to_csv());
    assert!(
        p.validate(arm).is_empty(),
        "{}: {:?}",
        ctx(),
        p.validate(arm)
    );
    // Write → read → write.
    let text = p.to_csv();
    let q = Program::parse(&text, FILE, arm).unwrap_or_else(|e| panic!("{}\n{e}", ctx()));
    assert_eq!(&q, p, "{}", ctx());
    assert_eq!(q.to_csv(), text, "{}", ctx());
    // Every keyframe on the line `line_of_keyframe` names, and that line is its row.
    let rows = keyframe_lines(&text, p.preamble.len());
    assert_eq!(rows.len(), p.keyframes.len(), "{}", ctx());
    let lines: Vec<&str> = text.split('\n').collect();
    for (i, k) in p.keyframes.iter().enumerate() {
        assert_eq!(p.line_of_keyframe(i), rows[i], "keyframe {i}, {}", ctx());
        let row = lines[rows[i] - 1];
        let ticks: Vec<String> = k.ticks.iter().map(u8::to_string).collect();
        let start = format!("{:.3},{},", k.time_s, ticks.join(","));
        assert!(
            row.starts_with(&start),
            "row {row:?} of keyframe {i}, {}",
            ctx()
        );
    }
}

/// The expected value of servo `j` at `t` between keyframes `a` and `b`.
fn lerp(a: &Keyframe, b: &Keyframe, j: usize, t: f64) -> f64 {
    let (x, y) = (f64::from(a.ticks[j]), f64::from(b.ticks[j]));
    x + (y - x) * (t - a.time_s) / (b.time_s - a.time_s)
}

fn check_ticks_at(case: usize, p: &Program, exact_midpoints: bool) {
    let k = &p.keyframes;
    let as_f = |t: &Ticks| t.map(f64::from);
    for (i, f) in k.iter().enumerate() {
        assert_eq!(
            p.ticks_at(f.time_s),
            as_f(&f.ticks),
            "case {case}, keyframe {i}"
        );
    }
    let first = as_f(&k[0].ticks);
    let last = as_f(&k[k.len() - 1].ticks);
    for dt in [1e-9, 1e-3, 1.0, 1e9] {
        assert_eq!(
            p.ticks_at(k[0].time_s - dt),
            first,
            "case {case}: before the first"
        );
        assert_eq!(
            p.ticks_at(p.duration_s() + dt),
            last,
            "case {case}: after the last"
        );
    }
    for (i, w) in k.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let mid = (a.time_s + b.time_s) / 2.0;
        for (j, got) in p.ticks_at(mid).into_iter().enumerate() {
            let want = (f64::from(a.ticks[j]) + f64::from(b.ticks[j])) / 2.0;
            if exact_midpoints {
                assert_eq!(got, want, "case {case}, segment {i}, servo {j}: midpoint");
            } else {
                assert!(
                    (got - want).abs() <= 1e-12,
                    "case {case}, segment {i}, servo {j}: midpoint {got} vs {want}"
                );
            }
        }
        // Linear: at a quarter and three quarters, and never outside the two ends.
        for s in [0.25, 0.75, 0.1, 0.999] {
            let t = a.time_s + s * (b.time_s - a.time_s);
            for (j, got) in p.ticks_at(t).into_iter().enumerate() {
                let want = lerp(a, b, j, t);
                assert!(
                    (got - want).abs() <= 1e-9,
                    "case {case}, segment {i}, servo {j}, s {s}: {got} vs {want}"
                );
                let (lo, hi) = (
                    f64::from(a.ticks[j].min(b.ticks[j])),
                    f64::from(a.ticks[j].max(b.ticks[j])),
                );
                assert!(got >= lo && got <= hi, "case {case}: overshoot");
            }
        }
    }
}

#[test]
fn random_valid_programs_round_trip_and_interpolate() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(20_240_601);
    let mut keyframes = 0;
    let mut comments = 0;
    for case in 0..2000 {
        let p = random_program(&mut rng, &arm, 1);
        keyframes += p.keyframes.len();
        comments += p.body_comments.len();
        check_program(case, &p, &arm);
        check_ticks_at(case, &p, false);
    }
    assert!(
        keyframes > 30_000 && comments > 3000,
        "{keyframes} keyframes, {comments} comments"
    );
}

/// On a time grid of 1/8 s every time and every midpoint is a binary fraction, so the
/// midpoint of each segment must be exactly the mean of its end ticks.
#[test]
fn midpoints_are_exact_on_a_binary_time_grid() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(8);
    for case in 0..300 {
        let p = random_program(&mut rng, &arm, 125);
        check_program(case, &p, &arm);
        check_ticks_at(case, &p, true);
    }
}

#[test]
fn a_program_of_one_keyframe_holds_it_forever() {
    let arm = Arm::nominal();
    let p = Program {
        keyframes: vec![Keyframe {
            time_s: 2.5,
            ticks: [25, 235, 100, 127, 30, 200],
            label: "only".into(),
        }],
        ..Program::default()
    };
    check_program(0, &p, &arm);
    for t in [-1.0, 0.0, 2.5, 3.0, 1e12] {
        assert_eq!(
            p.ticks_at(t),
            [25.0, 235.0, 100.0, 127.0, 30.0, 200.0],
            "t {t}"
        );
    }
}

#[test]
fn awkward_labels_are_kept_exactly() {
    let arm = Arm::nominal();
    let labels = [
        "",
        " ",
        "  lead",
        "trail  ",
        "#hash",
        "# comment-like",
        "a,b,c",
        "\"",
        "\"quoted\"",
        "say \"hi\", then go",
        "čšž 🤖 日本語",
        "\t",
        "x [line]",
        "[above 0.0650]",
        ",",
    ];
    let keyframes = labels
        .iter()
        .enumerate()
        .map(|(i, l)| Keyframe {
            time_s: i as f64,
            ticks: [127; 6],
            label: (*l).to_string(),
        })
        .collect();
    let p = Program {
        preamble: vec!["# note: \"quotes\", commas".into()],
        keyframes,
        body_comments: vec![(0, "# first".into()), (3, "#, commas, here".into())],
    };
    check_program(0, &p, &arm);
    let q = Program::parse(&p.to_csv(), FILE, &arm).unwrap();
    let got: Vec<&str> = q.keyframes.iter().map(|k| k.label.as_str()).collect();
    assert_eq!(got, labels);
}

/// A comment line is written verbatim, so it must read back verbatim, whatever it holds:
/// here a quote opening its second field. (Found by this suite: the reader passes comment
/// lines through the CSV parser, which opens a quoted field that swallows the lines after
/// it, keyframes included.)
#[test]
fn a_body_comment_with_a_quoted_field_round_trips() {
    let arm = Arm::nominal();
    let k = |t: f64, l: &str| Keyframe {
        time_s: t,
        ticks: [127; 6],
        label: l.to_string(),
    };
    let p = Program {
        preamble: vec![],
        keyframes: vec![k(0.0, "a"), k(1.0, "b"), k(2.0, "c")],
        body_comments: vec![(1, "# note,\"unclosed".to_string())],
    };
    assert!(p.validate(&arm).is_empty());
    let text = p.to_csv();
    let q = Program::parse(&text, FILE, &arm).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(
        q.keyframes.len(),
        3,
        "keyframes lost after the comment:\n{text}"
    );
    assert_eq!(q, p, "\n{text}");
}
