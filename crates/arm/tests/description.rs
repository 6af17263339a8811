//! The TOML arm description: the nominal text and the nominal arm are the same thing,
//! rendering and parsing are inverse, and every class of bad file is rejected with the
//! right kind, line and key, never a panic.
#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use arm::{Arm, DescriptionError, DescriptionErrorKind as Kind, Geometry, NOMINAL_TOML, Servo};
use common::{
    edit_line, insert_after_key, line_of_key, line_starting_with, remove_key, rng, set_key,
};
use rand::Rng;

/// The file name the errors must carry.
const FILE: &str = "bench-arm.toml";

#[test]
fn nominal_text_parses_to_the_nominal_arm() {
    let parsed = Arm::from_toml_str(NOMINAL_TOML, "nominal.toml").expect("nominal parses");
    assert_eq!(parsed, Arm::nominal());
    // And it is the arm of the conventions (shared notes, arm-model.md).
    let g = parsed.geometry;
    assert_eq!(
        (g.r_sk1, g.h_sk1, g.l_cl1, g.forearm()),
        (0.06875, 0.0415, 0.16, 0.0925 + 0.04525)
    );
    assert!((g.hand() - 0.11321).abs() < 1e-15);
}

/// The first line where two texts differ, for readable failures.
fn first_difference(a: &str, b: &str) -> String {
    for (i, (la, lb)) in a.lines().zip(b.lines()).enumerate() {
        if la != lb {
            return format!("line {}: {la:?} vs {lb:?}", i + 1);
        }
    }
    format!("lengths {} vs {}", a.len(), b.len())
}

#[test]
fn nominal_arm_renders_the_embedded_text_byte_for_byte() {
    let rendered = Arm::nominal().to_toml();
    assert!(
        rendered == NOMINAL_TOML,
        "rendered text differs: {}",
        first_difference(&rendered, NOMINAL_TOML)
    );
}

/// An arm that differs from the nominal one in every field, with awkward values.
fn modified_arm() -> Arm {
    let n = Arm::nominal();
    let geometry = Geometry {
        r_sk1: 0.0,
        h_sk1: 0.123_456_789_012_345_67,
        l_cl1: 0.2,
        l_cl2: 0.0,
        l_cl3: 0.15,
        l_cl4: 1e-7,
        l_pr: 0.999_999_999_999,
    };
    let mut joints = n.joints;
    for (i, j) in joints.iter_mut().enumerate() {
        j.sign = -j.sign;
        j.servo.ticks_per_90 = 87 + i as u8;
        j.servo.min = 3;
        j.servo.max = 250 - i as u8;
        j.servo.center = 100 + i as u8;
        j.servo.home = 200;
        j.servo.max_speed_ticks_per_s = [33.3, 1.5, 1e3, 1.1 + 2.2, 7.0][i];
    }
    let mut gripper = n.gripper;
    gripper.servo.min = 0;
    gripper.servo.max = 255;
    gripper.servo.home = 0;
    gripper.gap_closed_m = 0.001;
    gripper.gap_open_m = 0.0799;
    // Quotes, a backslash and non-ASCII: all must be escaped or kept. (Control
    // characters are refused: the name is one line of every program's metadata.)
    let name = "Arm \"B\" \\ lab 2 Č robot".to_string();
    Arm::new(name, geometry, joints, gripper)
}

#[test]
fn modified_arm_round_trips_through_toml() {
    let arm = modified_arm();
    let text = arm.to_toml();
    let back = Arm::from_toml_str(&text, FILE).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back, arm, "text:\n{text}");
    // Rendering is a fixed point after one round.
    assert_eq!(back.to_toml(), text);
}

#[test]
fn random_arms_round_trip_through_toml() {
    let seed = 0xD15C;
    let mut rng = rng(seed);
    let n = Arm::nominal();
    for case in 0..2_000 {
        let mut len = || rng.random_range(0.0..1.0f64) * 10f64.powi(rng.random_range(-3..1));
        let geometry = Geometry {
            r_sk1: len(),
            h_sk1: len(),
            l_cl1: len() * 0.99 + 1e-3,
            l_cl2: len(),
            l_cl3: len() * 0.99 + 1e-3,
            l_cl4: len(),
            l_pr: len(),
        };
        let mut joints = n.joints;
        for j in &mut joints {
            let (a, b) = (rng.random::<u8>(), rng.random::<u8>());
            j.servo.min = a.min(b);
            j.servo.max = a.max(b);
            j.servo.center = rng.random_range(j.servo.min..=j.servo.max);
            j.servo.home = rng.random_range(j.servo.min..=j.servo.max);
            j.servo.ticks_per_90 = rng.random_range(1..=255);
            j.servo.max_speed_ticks_per_s = rng.random_range(1.0..1e3);
            j.sign = if rng.random() { 1 } else { -1 };
        }
        let mut gripper = n.gripper;
        gripper.gap_open_m = rng.random_range(0.001..0.2);
        let arm = Arm::new(format!("arm {case}"), geometry, joints, gripper);
        let text = arm.to_toml();
        let back = Arm::from_toml_str(&text, FILE)
            .unwrap_or_else(|e| panic!("seed {seed:#x} case {case}: {e}\n{text}"));
        assert_eq!(back, arm, "seed {seed:#x} case {case}");
    }
}

#[test]
fn angle_at_center_survives_the_toml_round_trip() {
    // The file stores degrees, the arm radians. A description read from a file and
    // written back must read back to the same arm (`to_toml` promises "an equal Arm").
    let mut failures = Vec::new();
    for d in -180..=180 {
        let text = set_key(
            NOMINAL_TOML,
            "servo.shoulder",
            "angle_at_center_deg",
            &format!("{d}.0"),
        );
        let arm = Arm::from_toml_str(&text, FILE).expect("valid text");
        let back = Arm::from_toml_str(&arm.to_toml(), FILE).expect("rendered text parses");
        if back != arm {
            failures.push((
                d,
                arm.joints[1].angle_at_center,
                back.joints[1].angle_at_center,
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of 361 whole-degree angle_at_center values change in a round trip \
         (deg, rad before, rad after): {failures:?}",
        failures.len()
    );
}

// ---- bad files ----

/// Parses `text`, which must fail without panicking.
fn parse_err(text: &str) -> DescriptionError {
    match Arm::from_toml_str(text, FILE) {
        Ok(_) => panic!("accepted a bad description:\n{text}"),
        Err(e) => e,
    }
}

/// The error names the file and `line`, and `key` both as a field and in its message.
fn assert_located(e: &DescriptionError, line: usize, key: &str) {
    assert_eq!(e.file, FILE, "{e:?}");
    assert_eq!(e.line, Some(line), "{e:?}");
    assert_eq!(e.key.as_deref(), Some(key), "{e:?}");
    let shown = e.to_string();
    assert!(shown.contains(&format!("{FILE}:{line}")), "{shown}");
    assert!(
        shown.contains(key),
        "message does not name `{key}`: {shown}"
    );
}

/// The Syntax message of `e`, which must be a syntax error.
fn syntax_message(e: &DescriptionError) -> &str {
    match &e.kind {
        Kind::Syntax(m) => m,
        other => panic!("expected a syntax error, got {other:?} ({e})"),
    }
}

#[test]
fn unknown_keys_are_rejected_with_their_name_and_line() {
    let text = insert_after_key(NOMINAL_TOML, "geometry", "l_pr", "lenght = 1");
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("lenght"), "{e}");
    assert_located(
        &e,
        line_of_key(&text, "geometry", "lenght"),
        "geometry.lenght",
    );

    let text = insert_after_key(NOMINAL_TOML, "servo.elbow", "home", "speed = 3.0");
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("speed"), "{e}");
    assert_located(
        &e,
        line_of_key(&text, "servo.elbow", "speed"),
        "servo.elbow.speed",
    );

    // An unknown table: the header line.
    let header = line_starting_with(NOMINAL_TOML, "[servo.base]");
    let text = edit_line(NOMINAL_TOML, header, |_| Some("[servo.bse]".into()));
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("bse"), "{e}");
    assert_located(&e, header, "servo.bse");
}

#[test]
fn missing_keys_are_rejected_at_their_table() {
    // A missing key has no line of its own: the error points at its table's header.
    let text = remove_key(NOMINAL_TOML, "geometry", "l_pr");
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("l_pr"), "{e}");
    assert_located(&e, line_starting_with(&text, "[geometry]"), "geometry");
    assert!(e.to_string().contains("l_pr"), "{e}");

    let text = remove_key(NOMINAL_TOML, "servo.elbow", "home");
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("home"), "{e}");
    assert_located(
        &e,
        line_starting_with(&text, "[servo.elbow]"),
        "servo.elbow",
    );
    assert!(e.to_string().contains("home"), "{e}");

    let text = remove_key(NOMINAL_TOML, "", "name");
    let e = parse_err(&text);
    assert!(syntax_message(&e).contains("name"), "{e}");
    assert_eq!(e.file, FILE);
}

#[test]
fn wrongly_typed_values_are_rejected_at_their_key() {
    for (section, key, value) in [
        ("geometry", "l_cl1", "\"0.16\""),
        ("servo.wrist_roll", "sign", "1.5"),
        ("servo.base", "min", "true"),
        ("servo.gripper", "gap_open_m", "[0.05]"),
        ("", "name", "3"),
    ] {
        let text = set_key(NOMINAL_TOML, section, key, value);
        let e = parse_err(&text);
        syntax_message(&e);
        let dotted = if section.is_empty() {
            key.to_string()
        } else {
            format!("{section}.{key}")
        };
        assert_located(&e, line_of_key(&text, section, key), &dotted);
    }
}

#[test]
fn schema_errors_name_the_key_under_a_commented_header() {
    // `[servo.base]  # comment` is a valid header; the key path of an error below it is
    // still `servo.base.<key>`.
    let header = line_starting_with(NOMINAL_TOML, "[servo.base]");
    let commented = edit_line(NOMINAL_TOML, header, |_| {
        Some("[servo.base]  # the yaw servo".into())
    });
    let wrong_type = set_key(&commented, "servo.base", "min", "\"x\"");
    let e = parse_err(&wrong_type);
    syntax_message(&e);
    assert_located(
        &e,
        line_of_key(&wrong_type, "servo.base", "min"),
        "servo.base.min",
    );
    let unknown = insert_after_key(&commented, "servo.base", "min", "mxa = 3");
    let e = parse_err(&unknown);
    syntax_message(&e);
    assert_located(
        &e,
        line_of_key(&unknown, "servo.base", "mxa"),
        "servo.base.mxa",
    );
}

#[test]
fn schema_errors_name_quoted_keys_by_their_bare_name() {
    // In TOML `"min" = 3` is the key `min`; the key path should not carry the quotes.
    let line = line_of_key(NOMINAL_TOML, "servo.base", "min");
    let text = edit_line(NOMINAL_TOML, line, |_| Some("\"min\" = \"x\"".into()));
    let e = parse_err(&text);
    syntax_message(&e);
    assert_located(&e, line, "servo.base.min");
}

/// Sets one value in the nominal text and checks the validation error it causes.
fn assert_rejected(section: &str, key: &str, value: &str, kind: impl Fn(&Kind) -> bool) {
    let text = set_key(NOMINAL_TOML, section, key, value);
    let e = parse_err(&text);
    assert!(
        kind(&e.kind),
        "{section}.{key} = {value}: wrong kind {:?}",
        e.kind
    );
    let dotted = if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    };
    assert_located(&e, line_of_key(&text, section, key), &dotted);
    // The message says what is wrong, not only where.
    assert!(!e.kind.to_string().is_empty());
}

#[test]
fn lengths_beyond_any_arm_of_this_kind_are_rejected() {
    // A 1000 m upper arm was accepted, and `workspace` then tried to allocate 400 GB.
    for key in ["r_sk1", "h_sk1", "l_cl1", "l_cl2", "l_cl3", "l_cl4", "l_pr"] {
        assert_rejected(
            "geometry",
            key,
            "1000.0",
            |k| matches!(k, Kind::BadLength { value, .. } if *value == 1000.0),
        );
    }
    assert_rejected(
        "servo.gripper",
        "gap_open_m",
        "0.5",
        |k| matches!(k, Kind::BadLength { value, .. } if *value == 0.5),
    );
}

#[test]
fn names_with_control_characters_are_rejected() {
    // A name with a newline was accepted; pick-place and weld then wrote programs their
    // own reader rejects.
    for name in ["\"two\\nlines\"", "\"tab\\there\"", "\"del\\u007f\""] {
        assert_rejected("", "name", name, |k| matches!(k, Kind::BadName(_)));
    }
    assert_rejected("", "name", &format!("\"{}\"", "x".repeat(201)), |k| {
        matches!(k, Kind::BadName(_))
    });
}

#[test]
fn impossible_gripper_gaps_angles_and_speeds_are_rejected() {
    // gap_closed_m >= gap_open_m made the "close" keyframes command the gripper open.
    assert_rejected("servo.gripper", "gap_closed_m", "0.05", |k| {
        matches!(k, Kind::BadGaps { .. })
    });
    // angle_at_center_deg = 1e308 was accepted; pick-place then missed by 485 mm.
    for v in ["1e308", "181.0", "-180.5"] {
        assert_rejected("servo.base", "angle_at_center_deg", v, |k| {
            matches!(k, Kind::BadAngle(_))
        });
    }
    for v in ["1e308", "1000.5", "0.0", "0.5"] {
        assert_rejected("servo.elbow", "max_speed_ticks_per_s", v, |k| {
            matches!(k, Kind::BadSpeed(_))
        });
    }
}

#[test]
fn negative_lengths_are_rejected() {
    for key in ["r_sk1", "h_sk1", "l_cl2", "l_cl3", "l_cl4", "l_pr"] {
        assert_rejected("geometry", key, "-0.01", |k| {
            matches!(k, Kind::BadLength { value, expected }
                if *value == -0.01 && *expected == "from 0 to 1 m")
        });
    }
}

#[test]
fn zero_upper_arm_and_zero_forearm_are_rejected() {
    for value in ["0.0", "-0.16"] {
        assert_rejected("geometry", "l_cl1", value, |k| {
            matches!(k, Kind::BadLength { value: v, expected }
                if *v == value.parse::<f64>().unwrap() && *expected == "above 0 and at most 1 m")
        });
    }
    // l_cl2 and l_cl3 may each be 0, but not both: the forearm would vanish. The error
    // is reported at l_cl2.
    let text = set_key(NOMINAL_TOML, "geometry", "l_cl2", "0.0");
    let text = set_key(&text, "geometry", "l_cl3", "0.0");
    let e = parse_err(&text);
    assert!(
        matches!(&e.kind, Kind::BadLength { value, expected }
            if *value == 0.0 && expected.starts_with("positive")),
        "{e:?}"
    );
    assert_located(
        &e,
        line_of_key(&text, "geometry", "l_cl2"),
        "geometry.l_cl2",
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    assert_rejected(
        "geometry",
        "l_cl1",
        "nan",
        |k| matches!(k, Kind::NotFinite(x) if x.is_nan()),
    );
    assert_rejected("geometry", "l_pr", "inf", |k| {
        *k == Kind::NotFinite(f64::INFINITY)
    });
    assert_rejected("servo.elbow", "angle_at_center_deg", "-inf", |k| {
        *k == Kind::NotFinite(f64::NEG_INFINITY)
    });
    assert_rejected(
        "servo.base",
        "max_speed_ticks_per_s",
        "nan",
        |k| matches!(k, Kind::NotFinite(x) if x.is_nan()),
    );
}

#[test]
fn min_above_max_is_rejected_at_min() {
    assert_rejected("servo.base", "min", "240", |k| {
        *k == Kind::MinAboveMax { min: 240, max: 235 }
    });
    assert_rejected("servo.gripper", "min", "236", |k| {
        *k == Kind::MinAboveMax { min: 236, max: 235 }
    });
}

#[test]
fn center_outside_the_range_is_rejected() {
    for (section, value) in [("servo.shoulder", 20), ("servo.gripper", 236)] {
        assert_rejected(section, "center", &value.to_string(), |k| {
            *k == Kind::OutsideRange {
                what: "center",
                value,
                min: 25,
                max: 235,
            }
        });
    }
}

#[test]
fn home_outside_the_range_is_rejected() {
    for (section, value) in [("servo.wrist_pitch", 240), ("servo.gripper", 10)] {
        assert_rejected(section, "home", &value.to_string(), |k| {
            *k == Kind::OutsideRange {
                what: "home",
                value,
                min: 25,
                max: 235,
            }
        });
    }
}

#[test]
fn zero_ticks_per_90_is_rejected() {
    for section in ["servo.elbow", "servo.gripper"] {
        assert_rejected(section, "ticks_per_90", "0", |k| *k == Kind::ZeroTicksPer90);
    }
}

#[test]
fn ticks_outside_0_to_255_are_rejected() {
    for (section, key, value) in [
        ("servo.gripper", "max", 256),
        ("servo.wrist_roll", "min", -1),
        ("servo.base", "center", 1000),
        ("servo.shoulder", "home", -300),
        ("servo.elbow", "ticks_per_90", 256),
    ] {
        assert_rejected(section, key, &value.to_string(), |k| {
            *k == Kind::TickOutOfRange(value)
        });
    }
}

#[test]
fn signs_other_than_plus_minus_one_are_rejected() {
    for (section, value) in [
        ("servo.wrist_roll", 0),
        ("servo.base", 2),
        ("servo.elbow", -2),
    ] {
        assert_rejected(section, "sign", &value.to_string(), |k| {
            *k == Kind::BadSign(value)
        });
    }
}

#[test]
fn non_positive_speeds_are_rejected() {
    for (section, value) in [
        ("servo.base", 0.0),
        ("servo.gripper", -5.0),
        ("servo.wrist_pitch", -0.0),
    ] {
        assert_rejected(
            section,
            "max_speed_ticks_per_s",
            &format!("{value:?}"),
            |k| matches!(k, Kind::BadSpeed(v) if *v == value),
        );
    }
}

#[test]
fn empty_names_are_rejected() {
    for value in ["\"\"", "\"   \"", "\"\\t\""] {
        assert_rejected("", "name", value, |k| *k == Kind::EmptyName);
    }
}

#[test]
fn malformed_toml_is_a_syntax_error_at_its_line() {
    // An unclosed table header.
    let header = line_starting_with(NOMINAL_TOML, "[geometry]");
    let text = edit_line(NOMINAL_TOML, header, |_| Some("[geometry".into()));
    let e = parse_err(&text);
    syntax_message(&e);
    assert_eq!((e.file.as_str(), e.line), (FILE, Some(header)), "{e:?}");
    assert!(e.to_string().contains(&format!("{FILE}:{header}")), "{e}");
    // An unclosed array: the parser notices on the next line at the latest.
    let text = set_key(NOMINAL_TOML, "geometry", "l_cl1", "[0.16");
    let at = line_of_key(&text, "geometry", "l_cl1");
    let e = parse_err(&text);
    syntax_message(&e);
    assert!(matches!(e.line, Some(l) if l == at || l == at + 1), "{e:?}");
    // An unterminated string, and a lone `=`.
    for bad in ["name = \"Pioneer", "= 3"] {
        let line = line_starting_with(NOMINAL_TOML, "name =");
        let text = edit_line(NOMINAL_TOML, line, |_| Some(bad.into()));
        let e = parse_err(&text);
        syntax_message(&e);
        assert_eq!(e.line, Some(line), "{bad}: {e:?}");
    }
    // Not TOML at all, and nothing.
    for text in [
        "\u{0}\u{1}binary",
        "",
        "[[[",
        "name = \"x\"\n[geometry]\nr_sk1 = 0.1",
    ] {
        let e = parse_err(text);
        syntax_message(&e);
        assert!(!e.to_string().is_empty());
    }
}

/// The invariants that validation promises for every accepted description.
fn assert_valid_arm(arm: &Arm, ctx: &str) {
    assert!(!arm.name.trim().is_empty(), "{ctx}");
    let g = arm.geometry;
    for x in [g.r_sk1, g.h_sk1, g.l_cl2, g.l_cl3, g.l_cl4, g.l_pr] {
        assert!(x.is_finite() && x >= 0.0, "{ctx}: {g:?}");
    }
    assert!(g.l_cl1 > 0.0 && g.forearm() > 0.0, "{ctx}: {g:?}");
    let servos = arm.servos();
    for s in servos {
        assert!(s.ticks_per_90 >= 1, "{ctx}");
        assert!(
            s.min <= s.max && s.contains(s.center) && s.contains(s.home),
            "{ctx}"
        );
        assert!(s.max_speed_ticks_per_s > 0.0, "{ctx}");
    }
    for j in &arm.joints {
        assert!(j.sign == 1 || j.sign == -1, "{ctx}");
        assert!(j.angle_at_center.is_finite(), "{ctx}");
    }
    for (lo, hi) in arm.all_limits() {
        assert!(lo.is_finite() && hi.is_finite() && lo <= hi, "{ctx}");
    }
}

#[test]
fn five_thousand_random_mutations_never_panic() {
    let seed = 0xF022;
    let mut rng = rng(seed);
    let original = NOMINAL_TOML.as_bytes();
    // Bytes that matter to TOML, to hit the parser's corners more often than noise would.
    let syntax = b"=[]\"'#.,-+_0123456789 \n\tinfa{}\\e";
    let (mut accepted, mut rejected) = (0, 0);
    for case in 0..5_000 {
        let mut bytes = original.to_vec();
        let at = rng.random_range(0..bytes.len());
        let op = rng.random_range(0..6);
        match op {
            // Any byte: invalid UTF-8 becomes U+FFFD below, a multi-byte character.
            0 => bytes[at] = rng.random(),
            1 => bytes[at] = syntax[rng.random_range(0..syntax.len())],
            2 => {
                bytes.remove(at);
            }
            3 => bytes.insert(at, syntax[rng.random_range(0..syntax.len())]),
            // A multi-byte character: error positions must stay on character boundaries.
            4 => {
                let c = ['é', '€', 'Č', '😀'][rng.random_range(0..4)];
                let mut buf = [0u8; 4];
                let encoded = c.encode_utf8(&mut buf).as_bytes().to_vec();
                bytes.splice(at..at, encoded);
            }
            _ => bytes.truncate(at),
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let ctx = format!("seed {seed:#x} case {case} (op {op} at byte {at})");
        let result = std::panic::catch_unwind(|| Arm::from_toml_str(&text, FILE));
        match result {
            Err(_) => panic!("{ctx}: the parser panicked on:\n{text}"),
            Ok(Ok(arm)) => {
                assert_valid_arm(&arm, &ctx);
                accepted += 1;
            }
            Ok(Err(e)) => {
                assert_eq!(e.file, FILE, "{ctx}");
                assert!(
                    !e.kind.to_string().trim().is_empty(),
                    "{ctx}: empty message"
                );
                assert!(e.to_string().starts_with(FILE), "{ctx}: {e}");
                if let Some(line) = e.line {
                    let lines = text.lines().count().max(1);
                    assert!(
                        line >= 1 && line <= lines + 1,
                        "{ctx}: line {line} of {lines}"
                    );
                }
                rejected += 1;
            }
        }
    }
    // Comment edits are harmless, value edits are not: both outcomes must occur.
    assert!(
        accepted > 100 && rejected > 100,
        "{accepted} accepted, {rejected} rejected"
    );
}

#[test]
fn servos_come_in_wire_order_joints_then_gripper() {
    let mut arm = Arm::nominal();
    // Distinct homes, so that a wrong order shows.
    for (i, j) in arm.joints.iter_mut().enumerate() {
        j.servo.home = j.servo.min + 1 + i as u8;
    }
    arm.gripper.servo.home = arm.gripper.servo.min + 9;
    let servos = arm.servos();
    for (i, j) in arm.joints.iter().enumerate() {
        assert_eq!(servos[i], j.servo);
        assert_eq!(arm.servo(Servo::ALL[i]), j.servo);
    }
    assert_eq!(servos[5], arm.gripper.servo);
    assert_eq!(arm.servo(Servo::Gripper), arm.gripper.servo);
    assert_eq!(arm.home_ticks(), servos.map(|s| s.home));
}
