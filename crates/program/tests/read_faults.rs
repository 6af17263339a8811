//! The program reader's faults: every fault class, each located by its 1-based line and
//! its field; several faults in one file all reported, in line order; and no panic on
//! thousands of mutated copies of the example program.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::{Arm, SERVO_COUNT, Servo};
use program::{Fault, HEADER, MAGIC, Program, ProgramError};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const FILE: &str = "prog.csv";

/// The first keyframe line of a text made by [`text`] (magic, one preamble line, header).
const FIRST: usize = 4;

/// A program file: magic, one preamble line, the header, then `rows`.
fn text(rows: &[&str]) -> String {
    let mut t = format!("{MAGIC}\n# arm: test\n{HEADER}\n");
    for r in rows {
        t.push_str(r);
        t.push('\n');
    }
    t
}

/// A keyframe row with these cells.
fn row(time: &str, ticks: [&str; SERVO_COUNT], label: &str) -> String {
    format!("{time},{},{label}", ticks.join(","))
}

/// A valid three-keyframe body (lines 4, 5, 6 of [`text`]).
fn valid_rows() -> Vec<String> {
    vec![
        "0.000,127,127,127,127,127,127,home".to_string(),
        "1.000,130,127,127,127,127,127,a".to_string(),
        "2.000,130,130,127,127,127,127,b".to_string(),
    ]
}

fn refs(rows: &[String]) -> Vec<&str> {
    rows.iter().map(String::as_str).collect()
}

/// The faults of an invalid text (panics, showing the text, if it parses).
fn faults_with(text: &str, arm: &Arm) -> Vec<Fault> {
    match Program::parse(text, FILE, arm) {
        Ok(p) => panic!(
            "expected faults, but it parsed ({} keyframes):\n{text}",
            p.keyframes.len()
        ),
        Err(ProgramError::Invalid { file, faults }) => {
            assert_eq!(file, FILE);
            assert!(!faults.is_empty(), "Invalid without faults:\n{text}");
            faults
        }
        Err(e) => panic!("expected Invalid, got {e}\n{text}"),
    }
}

fn faults(text: &str) -> Vec<Fault> {
    faults_with(text, &Arm::nominal())
}

/// The one fault of a text (panics if there are more).
fn only(text: &str) -> Fault {
    let f = faults(text);
    assert_eq!(
        f.len(),
        1,
        "expected exactly one fault, got {f:#?}\nin:\n{text}"
    );
    f.into_iter().next().unwrap()
}

fn check(f: &Fault, line: usize, field: Option<&str>, reason_has: &str, text: &str) {
    assert_eq!(f.line, line, "line of {f:?}\nin:\n{text}");
    assert_eq!(f.field.as_deref(), field, "field of {f:?}\nin:\n{text}");
    assert!(
        f.reason.contains(reason_has),
        "reason {:?} should contain {reason_has:?}\nin:\n{text}",
        f.reason
    );
}

fn parses(text: &str) -> Program {
    Program::parse(text, FILE, &Arm::nominal())
        .unwrap_or_else(|e| panic!("should parse: {e}\n{text}"))
}

#[test]
fn the_base_program_is_valid() {
    let p = parses(&text(&refs(&valid_rows())));
    assert_eq!(p.keyframes.len(), 3);
    assert_eq!(p.preamble, vec!["# arm: test".to_string()]);
    assert_eq!(p.keyframes[2].ticks, [130, 130, 127, 127, 127, 127]);
    assert_eq!(p.keyframes[1].time_s, 1.0);
}

#[test]
fn a_wrong_first_line_is_a_fault_on_line_1() {
    for first in [
        "# pioneer-arm program v2",
        "pioneer-arm program v1",
        "# pioneer-arm program",
        " # pioneer-arm program v1",
        "#pioneer-arm program v1",
        "",
    ] {
        let t = format!(
            "{first}\n# arm: test\n{HEADER}\n{}\n",
            valid_rows().join("\n")
        );
        let f = only(&t);
        check(&f, 1, None, MAGIC, &t);
        assert!(f.reason.contains(&format!("{first:?}")), "{f:?}");
    }
}

#[test]
fn a_missing_first_line_is_a_fault_on_line_1() {
    // The header comes first: line 1 is not the magic line, and line 2 (a keyframe) is
    // then not the header.
    let t = format!("{HEADER}\n{}\n", valid_rows().join("\n"));
    let f = faults(&t);
    check(&f[0], 1, None, MAGIC, &t);
    assert!(f.iter().all(|x| x.line >= 1));
    // A metadata line first: only line 1 is wrong, the header follows it.
    let t = format!("# arm: test\n{HEADER}\n{}\n", valid_rows().join("\n"));
    check(&only(&t), 1, None, MAGIC, &t);
}

#[test]
fn an_empty_file_is_a_fault_on_line_1() {
    check(&only(""), 1, None, "empty", "");
}

#[test]
fn a_wrong_header_is_a_fault_on_the_header_line() {
    let good = HEADER;
    for header in [
        good.replace("gripper", "grip"),
        good.replace(",label", ""),
        format!("{good},extra"),
        good.replace(',', ", "),
        good.to_uppercase(),
        good.replace("base,shoulder", "shoulder,base"),
        String::new(),
        valid_rows()[0].clone(),
    ] {
        // The header line moves with the preamble: 0, 1 and 5 metadata lines.
        for preamble in [0usize, 1, 5] {
            let mut t = format!("{MAGIC}\n");
            for i in 0..preamble {
                t.push_str(&format!("# key{i}: value\n"));
            }
            t.push_str(&header);
            t.push('\n');
            t.push_str(&valid_rows().join("\n"));
            t.push('\n');
            let f = only(&t);
            check(&f, 2 + preamble, Some("header"), "header must be", &t);
        }
    }
}

#[test]
fn a_missing_header_is_a_fault_on_the_line_it_should_be_on() {
    let t = format!("{MAGIC}\n");
    check(&only(&t), 2, Some("header"), "missing", &t);
    let t = format!("{MAGIC}\n# a: 1\n# b: 2\n");
    check(&only(&t), 4, Some("header"), "missing", &t);
}

#[test]
fn missing_columns_are_a_fault_on_their_line() {
    for (bad, found) in [
        ("1.000,130,127,127,127,127,a", 7),
        ("1.000,130,127,127,127,127", 6),
        ("1.000", 1),
        ("1.000,130", 2),
    ] {
        let mut rows = valid_rows();
        rows[1] = bad.to_string();
        let t = text(&refs(&rows));
        let f = only(&t);
        check(&f, FIRST + 1, None, "missing columns", &t);
        assert!(f.reason.contains(&format!("found {found}")), "{f:?}");
    }
}

#[test]
fn extra_columns_are_a_fault_on_their_line() {
    for (bad, found) in [
        ("1.000,130,127,127,127,127,127,a,b", 9),
        ("1.000,130,127,127,127,127,127,a,", 9),
        ("1.000,130,127,127,127,127,127,127,127,a", 10),
    ] {
        let mut rows = valid_rows();
        rows[2] = bad.replace("1.000", "2.000");
        let t = text(&refs(&rows));
        let f = only(&t);
        check(&f, FIRST + 2, None, "extra columns", &t);
        assert!(f.reason.contains(&format!("found {found}")), "{f:?}");
    }
}

#[test]
fn a_malformed_time_is_a_fault_in_time_s() {
    for bad in [
        "abc", "", "1.0.0", "1.000s", "nan", "NaN", "inf", "-inf", "0x10", "1e400",
    ] {
        let mut rows = valid_rows();
        rows[1] = row(bad, ["130", "127", "127", "127", "127", "127"], "a");
        let t = text(&refs(&rows));
        let f = only(&t);
        assert_eq!(
            (f.line, f.field.as_deref()),
            (FIRST + 1, Some("time_s")),
            "{bad:?}: {f:?}"
        );
        assert!(f.reason.contains(&format!("{bad:?}")), "{bad:?}: {f:?}");
    }
}

#[test]
fn a_negative_time_is_a_fault_in_time_s() {
    for bad in ["-1.000", "-0.001", "-5"] {
        let mut rows = valid_rows();
        rows[0] = row(bad, ["127"; 6], "home");
        let t = text(&refs(&rows));
        check(&only(&t), FIRST, Some("time_s"), "≥ 0", &t);
    }
}

#[test]
fn a_time_with_more_than_three_decimals_is_a_fault_in_time_s() {
    for bad in ["1.0005", "0.0001", "1.2345", "1.00001", "0.9999"] {
        let mut rows = valid_rows();
        rows[1] = row(bad, ["130", "127", "127", "127", "127", "127"], "a");
        let t = text(&refs(&rows));
        check(&only(&t), FIRST + 1, Some("time_s"), "1 ms", &t);
    }
    // Whole milliseconds in any spelling are fine.
    for good in [
        "1", "1.5", "1.50", "1.2340", "1.000000", "+1.25", "1e0", " 1.125 ",
    ] {
        let mut rows = valid_rows();
        rows[1] = row(good, ["130", "127", "127", "127", "127", "127"], "a");
        let p = parses(&text(&refs(&rows)));
        let ms = (p.keyframes[1].time_s * 1000.0).round();
        assert_eq!(p.keyframes[1].time_s, ms / 1000.0, "{good:?}");
        assert_eq!(
            p.keyframes[1].time_s,
            good.trim().parse::<f64>().unwrap(),
            "{good:?}"
        );
    }
}

#[test]
fn equal_times_are_a_fault_on_the_later_line() {
    for (a, b) in [("1.000", "1.000"), ("1.000", "1"), ("1.5", "1.500")] {
        let rows = [
            "0.000,127,127,127,127,127,127,home".to_string(),
            row(a, ["130", "127", "127", "127", "127", "127"], "a"),
            row(b, ["130", "127", "127", "127", "127", "127"], "b"),
        ];
        let t = text(&refs(&rows));
        check(
            &only(&t),
            FIRST + 2,
            Some("time_s"),
            "does not increase",
            &t,
        );
    }
}

#[test]
fn decreasing_times_are_a_fault_on_the_later_line() {
    let rows = [
        "0.000,127,127,127,127,127,127,home",
        "2.000,130,127,127,127,127,127,a",
        "1.500,130,127,127,127,127,127,b",
    ];
    let t = text(&rows);
    let f = only(&t);
    check(&f, FIRST + 2, Some("time_s"), "does not increase", &t);
    assert!(
        f.reason.contains("1.500") && f.reason.contains("2.000"),
        "{f:?}"
    );
}

#[test]
fn a_non_integer_tick_is_a_fault_in_its_servo_column() {
    for (j, servo) in Servo::ALL.iter().enumerate() {
        for bad in ["12.5", "abc", "", "1e2", "0x7f", "127.0", "twelve"] {
            let mut cells = ["127"; 6];
            cells[j] = bad;
            let mut rows = valid_rows();
            rows[1] = row("1.000", cells, "a");
            let t = text(&refs(&rows));
            let f = only(&t);
            check(&f, FIRST + 1, Some(servo.name()), "not an integer tick", &t);
        }
    }
}

#[test]
fn a_tick_outside_0_to_255_is_a_fault_in_its_servo_column() {
    for (j, servo) in Servo::ALL.iter().enumerate() {
        for bad in ["256", "-1", "1000", "-300", "99999999999"] {
            let mut cells = ["127"; 6];
            cells[j] = bad;
            let mut rows = valid_rows();
            rows[2] = row("2.000", cells, "b");
            let t = text(&refs(&rows));
            let f = only(&t);
            check(&f, FIRST + 2, Some(servo.name()), "outside 0..255", &t);
            assert!(f.reason.contains(bad), "{f:?}");
        }
    }
}

#[test]
fn a_tick_outside_the_arms_range_is_a_fault_for_each_servo() {
    let arm = Arm::nominal();
    for (j, servo) in Servo::ALL.iter().enumerate() {
        let cal = arm.servo(*servo);
        assert_eq!((cal.min, cal.max), (25, 235), "nominal range of {servo}");
        // Long gaps: no speed fault can hide or add to the range fault.
        for bad in [cal.min - 1, cal.max + 1, 0, 255] {
            let mut cells = [
                "127".to_string(),
                "127".into(),
                "127".into(),
                "127".into(),
                "127".into(),
                "127".into(),
            ];
            cells[j] = bad.to_string();
            let c: [&str; 6] = std::array::from_fn(|i| cells[i].as_str());
            let rows = [
                "0.000,127,127,127,127,127,127,home".to_string(),
                row("10.000", c, "out"),
                "20.000,127,127,127,127,127,127,back".to_string(),
            ];
            let t = text(&refs(&rows));
            let f = only(&t);
            check(
                &f,
                FIRST + 1,
                Some(servo.name()),
                "[min, max] = [25, 235]",
                &t,
            );
            assert!(f.reason.contains(&format!("tick {bad}")), "{f:?}");
        }
        // The limits themselves are inside.
        for good in [cal.min, cal.max] {
            let mut cells = [
                "127".to_string(),
                "127".into(),
                "127".into(),
                "127".into(),
                "127".into(),
                "127".into(),
            ];
            cells[j] = good.to_string();
            let c: [&str; 6] = std::array::from_fn(|i| cells[i].as_str());
            let rows = [
                "0.000,127,127,127,127,127,127,home".to_string(),
                row("10.000", c, "edge"),
            ];
            let p = parses(&text(&refs(&rows)));
            assert_eq!(p.keyframes[1].ticks[j], good);
        }
    }
}

#[test]
fn the_range_is_the_arms_not_a_constant() {
    let nominal = Arm::nominal();
    let mut joints = nominal.joints;
    joints[1].servo.min = 100;
    let mut gripper = nominal.gripper;
    gripper.servo.max = 200;
    let arm = Arm::new("narrow".into(), nominal.geometry, joints, gripper);
    let rows = [
        "0.000,127,127,127,127,127,127,home",
        "10.000,127,99,127,127,127,201,low shoulder and wide gripper",
    ];
    let t = text(&rows);
    let f = faults_with(&t, &arm);
    assert_eq!(f.len(), 2, "{f:#?}");
    check(&f[0], FIRST + 1, Some("shoulder"), "[100, 235]", &t);
    check(&f[1], FIRST + 1, Some("gripper"), "[25, 200]", &t);
    // The nominal arm takes it.
    parses(&t);
}

#[test]
fn a_segment_faster_than_a_servo_is_a_fault_for_each_servo() {
    let arm = Arm::nominal();
    for (j, servo) in Servo::ALL.iter().enumerate() {
        let cal = arm.servo(*servo);
        assert_eq!(cal.max_speed_ticks_per_s, 100.0, "nominal speed of {servo}");
        for (delta, dt, faulty) in [
            (50i32, "0.100", true),
            (-50, "0.100", true),
            (11, "0.100", true),
            (10, "0.100", false), // exactly the maximum speed
            (-10, "0.100", false),
            (1, "0.001", true),
            (100, "1.000", false),
            (101, "1.000", true),
        ] {
            let cells: [String; 6] = std::array::from_fn(|i| {
                if i == j {
                    (127 + delta).to_string()
                } else {
                    "127".to_string()
                }
            });
            let c: [&str; 6] = std::array::from_fn(|i| cells[i].as_str());
            let t1 = format!("{:.3}", 5.0 + dt.parse::<f64>().unwrap());
            let rows = [
                "0.000,127,127,127,127,127,127,home".to_string(),
                "5.000,127,127,127,127,127,127,rest".to_string(),
                row(&t1, c, "jump"),
            ];
            let t = text(&refs(&rows));
            if faulty {
                let f = only(&t);
                check(
                    &f,
                    FIRST + 2,
                    Some(servo.name()),
                    "faster than the servo's maximum",
                    &t,
                );
                let needs = format!("needs at least {:.3} s", f64::from(delta.abs()) / 100.0);
                assert!(f.reason.contains(&needs), "{f:?} should say {needs:?}");
            } else {
                parses(&t);
            }
        }
    }
}

#[test]
fn an_empty_program_is_a_fault() {
    // Header and nothing after it, only comments after it, only blank lines after it.
    for body in ["", "# nothing yet\n", "# a\n# b\n", "\n\n"] {
        let t = format!("{MAGIC}\n# arm: test\n{HEADER}\n{body}");
        check(&only(&t), 3, None, "no keyframes", &t);
        let t = format!("{MAGIC}\n{HEADER}\n{body}");
        check(&only(&t), 2, None, "no keyframes", &t);
    }
}

#[test]
fn several_syntax_faults_are_all_reported_in_line_order() {
    let rows = [
        "0.000,127,127,127,127,127,127,home", // 4 fine
        "x.000,127,127,127,127,127,127,a",    // 5 time
        "1.000,127,1.5,127,127,127,127,b",    // 6 shoulder not an integer
        "2.000,127,127,127,127,127,c",        // 7 missing column
        "3.000,127,127,127,127,127,127,d,e",  // 8 extra column
        "4.000,300,127,127,127,127,-4,f",     // 9 base and gripper out of 0..255
        "4.000,127,127,127,127,127,127,g",    // 10 time does not increase
        "5.0001,127,127,127,127,127,127,h",   // 11 time resolution
        "6.000,127,127,127,127,127,127,i",    // 12 fine
    ];
    let t = text(&rows);
    let f = faults(&t);
    let got: Vec<(usize, Option<&str>)> = f.iter().map(|x| (x.line, x.field.as_deref())).collect();
    assert_eq!(
        got,
        vec![
            (5, Some("time_s")),
            (6, Some("shoulder")),
            (7, None),
            (8, None),
            (9, Some("base")),
            (9, Some("gripper")),
            (10, Some("time_s")),
            (11, Some("time_s")),
        ],
        "{f:#?}"
    );
}

#[test]
fn several_range_and_speed_faults_are_all_reported_in_line_order() {
    let rows = [
        "0.000,20,127,127,127,127,127,base below min", // 4 range (base)
        "10.000,127,127,127,127,127,127,fine",         // 5 speed? no: 107 ticks in 10 s
        "10.100,127,177,127,127,127,127,shoulder too fast", // 6 speed (shoulder)
        "20.000,127,177,127,127,127,240,gripper above max", // 7 range (gripper), also 8 and 9
        "20.010,127,177,127,127,128,240,fine: 1 tick in 10 ms", // 8
        "20.020,127,177,140,127,140,240,elbow and pitch too fast", // 9 speed ×2
    ];
    let t = text(&rows);
    let f = faults(&t);
    assert!(
        f.windows(2).all(|w| w[0].line <= w[1].line),
        "not in line order: {f:#?}"
    );
    let mut got: Vec<(usize, Option<&str>)> =
        f.iter().map(|x| (x.line, x.field.as_deref())).collect();
    got.sort();
    assert_eq!(
        got,
        vec![
            (4, Some("base")),
            (6, Some("shoulder")),
            (7, Some("gripper")),
            (8, Some("gripper")), // still 240
            (9, Some("elbow")),
            (9, Some("gripper")), // still 240
            (9, Some("wrist_pitch")),
        ],
        "{f:#?}"
    );
}

/// A file with a syntax fault on one line and a range fault on another: the reader's
/// contract ("every fault is reported, each with its line") asks for both.
#[test]
fn syntax_and_range_faults_in_one_file_are_all_reported() {
    let rows = [
        "0.000,127,127,127,127,127,127,home",     // 4
        "x.000,127,127,127,127,127,127,bad time", // 5 syntax
        "2.000,127,127,127,127,127,127,fine",     // 6
        "12.000,20,127,127,127,127,127,base 20",  // 7 below the arm's min
    ];
    let t = text(&rows);
    let f = faults(&t);
    let got: Vec<(usize, Option<&str>)> = f.iter().map(|x| (x.line, x.field.as_deref())).collect();
    assert_eq!(got, vec![(5, Some("time_s")), (7, Some("base"))], "{f:#?}");
}

#[test]
fn lines_count_comments_and_multi_line_labels_before_a_fault() {
    // Comments among the keyframes.
    let rows = [
        "0.000,127,127,127,127,127,127,home", // 4
        "# a comment",                        // 5
        "# another, with a comma",            // 6
        "1.000,127,127,127,127,127,999,a",    // 7
    ];
    let t = text(&rows);
    check(&only(&t), 7, Some("gripper"), "outside 0..255", &t);
    // A quoted label over two lines is refused (labels hold no line breaks), at the line
    // where it opens; the rows after it keep their own line numbers.
    let rows = [
        "0.000,127,127,127,127,127,127,\"two", // 4
        "lines\"",                             // 5
        "1.000,127,127,127,127,127,999,a",     // 6
    ];
    let t = text(&rows);
    let f = faults(&t);
    check(&f[0], 4, Some("label"), "not closed on its line", &t);
    assert!(
        f.iter()
            .any(|x| x.line == 6 && x.field.as_deref() == Some("gripper")),
        "{f:#?}"
    );
}

/// Windows line ends (which the reader accepts) must not change the line numbers.
#[test]
fn lines_count_crlf_line_ends_before_a_fault() {
    let rows = [
        "0.000,127,127,127,127,127,127,home\r", // 4
        "1.000,127,127,127,127,127,127,a\r",    // 5
        "2.000,127,127,127,127,127,127,b\r",    // 6
        "3.000,127,127,127,127,127,999,c\r",    // 7
    ];
    let t = text(&rows);
    check(&only(&t), 7, Some("gripper"), "outside 0..255", &t);
}

/// Blank lines are skipped by the reader, but they are lines of the file: a fault after
/// them must name its real line.
#[test]
fn lines_count_blank_lines_before_a_fault() {
    let rows = [
        "0.000,127,127,127,127,127,127,home", // 4
        "",                                   // 5
        "",                                   // 6
        "1.000,127,127,127,127,127,999,a",    // 7
    ];
    let t = text(&rows);
    check(&only(&t), 7, Some("gripper"), "outside 0..255", &t);
}

/// A comment is a comment wherever it stands: after a blank line, or in a file with
/// Windows line ends, it must not be read as a (faulty) keyframe.
#[test]
fn comments_after_blank_lines_and_in_crlf_files_are_not_faults() {
    for rows in [
        vec![
            "0.000,127,127,127,127,127,127,home",
            "",
            "# note",
            "1.000,127,127,127,127,127,127,a",
        ],
        vec![
            "0.000,127,127,127,127,127,127,home\r",
            "# note\r",
            "1.000,127,127,127,127,127,127,a\r",
        ],
    ] {
        let t = text(&rows);
        let p = parses(&t);
        assert_eq!(p.keyframes.len(), 2, "{t}");
        assert_eq!(p.body_comments, vec![(1, "# note".to_string())], "{t}");
    }
}

#[test]
fn the_error_names_file_and_line_of_every_fault() {
    let rows = [
        "0.000,127,127,127,127,127,127,home",
        "x,127,127,127,127,127,127,a",
        "2.000,127,127,1.5,127,127,127,b",
    ];
    let t = text(&rows);
    let e = Program::parse(&t, FILE, &Arm::nominal()).unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with(&format!("{FILE}: 2 fault(s)")), "{s}");
    assert!(s.contains(&format!("{FILE}:5: `time_s`:")), "{s}");
    assert!(s.contains(&format!("{FILE}:6: `elbow`:")), "{s}");
    // Fault's own Display.
    let ProgramError::Invalid { faults, .. } = e else {
        panic!("not Invalid")
    };
    assert!(
        faults[0].to_string().starts_with("line 5, `time_s`: "),
        "{}",
        faults[0]
    );
    // A fault without a field.
    let f = only("");
    assert_eq!(f.to_string(), format!("line 1: {}", f.reason));
}

#[test]
fn the_error_lists_at_most_50_faults_and_counts_the_rest() {
    let mut rows = vec!["0.000,127,127,127,127,127,127,home".to_string()];
    for i in 1..=60 {
        rows.push(format!("{i}.000,127,127,127,127,127,x,bad"));
    }
    let t = text(&refs(&rows));
    let e = Program::parse(&t, FILE, &Arm::nominal()).unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with(&format!("{FILE}: 60 fault(s)")), "{s}");
    assert!(s.contains(&format!("{FILE}:54:")), "{s}");
    assert!(!s.contains(&format!("{FILE}:55:")), "{s}");
    assert!(s.contains("and 10 more"), "{s}");
}

#[test]
fn reading_a_missing_file_is_an_io_error_naming_it() {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-dir/none.csv");
    match Program::read(&path, &Arm::nominal()) {
        Err(ProgramError::Io { file, .. }) => assert_eq!(file, path.display().to_string()),
        other => panic!("expected Io, got {other:?}"),
    }
}

/// One random edit of the bytes: what a corrupted or hand-edited file looks like.
fn mutate(bytes: &mut Vec<u8>, rng: &mut StdRng) -> String {
    const INTERESTING: &[u8] = b"0123456789,.-+#\"\n\r eEx\t";
    let pick = |rng: &mut StdRng| -> u8 {
        if rng.random_bool(0.8) {
            INTERESTING[rng.random_range(0..INTERESTING.len())]
        } else {
            rng.random()
        }
    };
    if bytes.is_empty() {
        bytes.push(pick(rng));
        return "push".into();
    }
    let at = rng.random_range(0..bytes.len());
    match rng.random_range(0..7) {
        0 => {
            let b = pick(rng);
            bytes[at] = b;
            format!("set {at} to {b:#04x}")
        }
        1 => {
            let b = pick(rng);
            bytes.insert(at, b);
            format!("insert {b:#04x} at {at}")
        }
        2 => {
            let n = rng.random_range(1..=8).min(bytes.len() - at);
            bytes.drain(at..at + n);
            format!("delete {n} at {at}")
        }
        3 => {
            bytes.truncate(at);
            format!("truncate at {at}")
        }
        4 => {
            // Duplicate the line holding `at`.
            let start = bytes[..at]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
            let end = bytes[at..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(bytes.len(), |i| at + i + 1);
            let line = bytes[start..end].to_vec();
            bytes.splice(end..end, line);
            format!("duplicate line at {at}")
        }
        5 => {
            // Swap a digit for another (keeps the file plausible).
            match bytes.iter().skip(at).position(u8::is_ascii_digit) {
                Some(i) => {
                    let d = rng.random_range(b'0'..=b'9');
                    bytes[at + i] = d;
                    format!("digit at {} to {}", at + i, d as char)
                }
                None => "no digit".into(),
            }
        }
        _ => {
            let n = rng.random_range(1..=3);
            for _ in 0..n {
                bytes.insert(at, b'9');
            }
            format!("insert {n} nines at {at}")
        }
    }
}

#[test]
fn mutated_example_programs_never_panic_and_faults_stay_located() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let original = std::fs::read(root.join("programs/stacking.csv")).unwrap();
    let arm = Arm::nominal();
    let names: Vec<&str> = Servo::ALL.iter().map(|s| s.name()).collect();
    let mut rng = StdRng::seed_from_u64(0x5eed_f00d);
    let (mut ok, mut invalid) = (0usize, 0usize);
    for case in 0..5000 {
        let mut bytes = original.clone();
        let edits: Vec<String> = (0..rng.random_range(1..=3))
            .map(|_| mutate(&mut bytes, &mut rng))
            .collect();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let lines = text.split_inclusive('\n').count();
        let result = std::panic::catch_unwind(|| Program::parse(&text, FILE, &arm));
        let result =
            result.unwrap_or_else(|_| panic!("case {case} panicked; edits {edits:?}:\n{text}"));
        match result {
            Ok(p) => {
                ok += 1;
                assert!(
                    p.validate(&arm).is_empty(),
                    "case {case} {edits:?}: parsed but invalid"
                );
                let again = Program::parse(&p.to_csv(), FILE, &arm)
                    .unwrap_or_else(|e| panic!("case {case} {edits:?}: written text fails: {e}"));
                assert_eq!(again, p, "case {case} {edits:?}: write → read changes it");
            }
            Err(ProgramError::Invalid { faults, .. }) => {
                invalid += 1;
                assert!(!faults.is_empty(), "case {case} {edits:?}");
                assert!(
                    faults.windows(2).all(|w| w[0].line <= w[1].line),
                    "case {case} {edits:?}: faults not in line order: {faults:#?}"
                );
                for f in &faults {
                    assert!(
                        f.line >= 1 && f.line <= lines + 1,
                        "case {case} {edits:?}: line {} of a {lines}-line file: {f:?}",
                        f.line
                    );
                    if let Some(field) = &f.field {
                        assert!(
                            field == "time_s"
                                || field == "header"
                                || field == "label"
                                || field == "keyframes"
                                || field == "line-tolerance-m"
                                || names.contains(&field.as_str()),
                            "case {case}: unknown field {field:?}"
                        );
                    }
                    assert!(!f.reason.is_empty());
                }
            }
            Err(e) => panic!("case {case} {edits:?}: unexpected error {e}"),
        }
    }
    // Both outcomes are exercised.
    assert!(ok > 100 && invalid > 1000, "ok {ok}, invalid {invalid}");
}
