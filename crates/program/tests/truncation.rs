//! A program cut short is refused: the keyframe count before the header and the end marker
//! frame every written file, so no proper prefix of one reads as a shorter valid program
//! (what `run --dry-run` accepted when a full disk cut `out.csv` at 4096 bytes). Files
//! without the framing, as written before it was added, read as before.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::Arm;
use program::{END, Program, ProgramError};

fn stacking() -> String {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../programs/stacking.csv"
    ));
    let text = std::fs::read_to_string(path).unwrap();
    // The committed file may predate the framing: write it framed.
    Program::parse(&text, "stacking.csv", &Arm::nominal())
        .unwrap()
        .to_csv()
}

#[test]
fn every_proper_prefix_of_a_program_is_refused() {
    let arm = Arm::nominal();
    let text = stacking();
    assert!(text.ends_with(&format!("{END}\n")));
    let full = Program::parse(&text, "p.csv", &arm).unwrap();
    for cut in 0..text.len() {
        if !text.is_char_boundary(cut) {
            continue;
        }
        let prefix = &text[..cut];
        // Only the final line break may be missing: the content is complete.
        if cut == text.len() - 1 {
            assert_eq!(Program::parse(prefix, "p.csv", &arm).unwrap(), full);
            continue;
        }
        match Program::parse(prefix, "p.csv", &arm) {
            Err(ProgramError::Invalid { faults, .. }) => assert!(!faults.is_empty()),
            Ok(p) => panic!(
                "a prefix of {cut} of {} bytes read as a program of {} keyframes",
                text.len(),
                p.keyframes.len()
            ),
            Err(other) => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn a_cut_file_names_the_truncation_and_the_counts() {
    let arm = Arm::nominal();
    let text = stacking();
    // Cut after a whole row, as a full disk does at a block boundary.
    let rows: Vec<&str> = text.split_inclusive('\n').collect();
    let cut: String = rows[..rows.len() / 2].concat();
    let err = Program::parse(&cut, "out.csv", &arm)
        .unwrap_err()
        .to_string();
    assert!(err.contains("out.csv"), "{err}");
    assert!(err.contains("truncated"), "{err}");
    assert!(err.contains("of the 34 keyframes it declares"), "{err}");
}

#[test]
fn a_count_that_does_not_match_the_rows_is_refused() {
    let arm = Arm::nominal();
    let text = stacking().replace("# keyframes: 34\n", "# keyframes: 35\n");
    let err = Program::parse(&text, "p.csv", &arm)
        .unwrap_err()
        .to_string();
    assert!(err.contains("declares 35 keyframes but holds 34"), "{err}");
    // A dropped row with the count and the marker intact.
    let text = stacking();
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    lines.remove(10);
    let err = Program::parse(&lines.concat(), "p.csv", &arm)
        .unwrap_err()
        .to_string();
    assert!(err.contains("declares 34 keyframes but holds 33"), "{err}");
}

#[test]
fn a_file_without_the_framing_reads_as_before() {
    let arm = Arm::nominal();
    let text = stacking();
    let legacy: String = text
        .split_inclusive('\n')
        .filter(|l| !l.starts_with("# keyframes:") && !l.starts_with(END))
        .collect();
    assert_eq!(
        legacy.len() + "# keyframes: 34\n".len() + END.len() + 1,
        text.len()
    );
    let old = Program::parse(&legacy, "old.csv", &arm).unwrap();
    let new = Program::parse(&text, "new.csv", &arm).unwrap();
    assert_eq!(old, new);
    // Written again, it gains the framing.
    assert_eq!(old.to_csv(), text);
}

#[test]
fn an_end_marker_written_as_a_comment_by_hand_is_framing_too() {
    // A user comment after the last row is kept; the marker stays last.
    let arm = Arm::nominal();
    let text = stacking().replace(&format!("{END}\n"), &format!("# a note\n{END}\n"));
    let p = Program::parse(&text, "p.csv", &arm).unwrap();
    assert_eq!(p.body_comments.last().unwrap().1, "# a note");
    assert_eq!(p.to_csv(), text);
}

#[test]
fn a_keyframe_count_that_is_not_a_count_is_refused() {
    let arm = Arm::nominal();
    let text = stacking();
    let line = 1 + text.lines().position(|l| l == "# keyframes: 34").unwrap();
    for bad in ["18446744073709551650", "-1", "34.0", "", "many"] {
        let framed = text.replace("# keyframes: 34\n", &format!("# keyframes: {bad}\n"));
        let err = Program::parse(&framed, "cut.csv", &arm)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("cut.csv:{line}: `keyframes`:")),
            "{err}"
        );
        assert!(err.contains(&format!("{bad:?}")), "{err}");
        // Without the end marker too.
        let cut = framed.replace(&format!("{END}\n"), "");
        let err = Program::parse(&cut, "cut.csv", &arm)
            .unwrap_err()
            .to_string();
        assert!(err.contains(&format!("{bad:?}")), "{err}");
    }
}
