//! Ticks ↔ model angles ↔ finger gap, for every tick of every servo, with the nominal
//! calibration and with a deliberately odd one read from TOML.
#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::f64::consts::FRAC_PI_2;

use arm::{Arm, GripperCalibration, JOINT_COUNT, Joint, JointCalibration, NOMINAL_TOML};
use common::set_key;

const JOINT_SECTIONS: [&str; JOINT_COUNT] = [
    "servo.base",
    "servo.shoulder",
    "servo.elbow",
    "servo.wrist_roll",
    "servo.wrist_pitch",
];

/// The nominal text with every joint given sign +1, 10° at the centre, 87 ticks per 90°
/// and a \[3, 250\] range, and the gripper the same range.
fn odd_arm() -> Arm {
    let mut text = NOMINAL_TOML.to_string();
    for section in JOINT_SECTIONS {
        text = set_key(&text, section, "sign", "1");
        text = set_key(&text, section, "angle_at_center_deg", "10.0");
        text = set_key(&text, section, "ticks_per_90", "87");
        text = set_key(&text, section, "min", "3");
        text = set_key(&text, section, "max", "250");
    }
    text = set_key(&text, "servo.gripper", "min", "3");
    text = set_key(&text, "servo.gripper", "max", "250");
    let arm = Arm::from_toml_str(&text, "odd.toml").expect("odd calibration parses");
    for cal in &arm.joints {
        assert_eq!(
            (
                cal.sign,
                cal.servo.ticks_per_90,
                cal.servo.min,
                cal.servo.max
            ),
            (1, 87, 3, 250)
        );
        assert_eq!(cal.angle_at_center, 10f64.to_radians());
    }
    arm
}

/// Every tick of every joint: angle → nearest tick and tick_exact invert `angle`,
/// clamping into \[min, max\]; the limits are the sorted angles of min and max.
fn check_joints(arm: &Arm, name: &str) {
    for (i, cal) in arm.joints.iter().enumerate() {
        let s = cal.servo;
        let ctx = |t: u8| format!("{name}, servo {} ({}), tick {t}", i + 1, Joint::ALL[i]);
        for t in 0..=255u8 {
            let a = cal.angle(f64::from(t));
            let expected = t.clamp(s.min, s.max);
            assert_eq!(cal.nearest_tick(a), expected, "{}", ctx(t));
            let exact = cal.tick_exact(a);
            assert!((exact - f64::from(t)).abs() <= 1e-9, "{}: {exact}", ctx(t));
            // Fractions round to the nearer tick.
            if t < 255 {
                let below = cal.nearest_tick(cal.angle(f64::from(t) + 0.4));
                let above = cal.nearest_tick(cal.angle(f64::from(t) + 0.6));
                assert_eq!(below, expected, "{}: +0.4", ctx(t));
                assert_eq!(above, (t + 1).clamp(s.min, s.max), "{}: +0.6", ctx(t));
            }
            // One tick is a fixed step, in the calibration's direction.
            let step = cal.angle(f64::from(t) + 1.0) - a;
            let want = f64::from(cal.sign) * cal.rad_per_tick();
            assert!((step - want).abs() < 1e-12, "{}: step {step}", ctx(t));
        }
        let (lo, hi) = cal.limits();
        let (a_min, a_max) = (cal.angle(f64::from(s.min)), cal.angle(f64::from(s.max)));
        assert_eq!(
            (lo, hi),
            (a_min.min(a_max), a_min.max(a_max)),
            "{name} joint {i}"
        );
        assert!(lo < hi, "{name} joint {i}");
        assert_eq!(arm.limits(Joint::ALL[i]), (lo, hi), "{name} joint {i}");
        assert_eq!(arm.all_limits()[i], (lo, hi), "{name} joint {i}");
        // The limits are where the clamping starts: just beyond them the nearest tick is
        // still min or max.
        let beyond = [lo - 0.3, hi + 0.3].map(|a| cal.nearest_tick(a));
        let mut sorted = beyond;
        sorted.sort();
        assert_eq!(sorted, [s.min, s.max], "{name} joint {i}");
        // Non-numbers do not escape [min, max] either.
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
            assert!(s.contains(cal.nearest_tick(a)), "{name} joint {i}: {a}");
        }
        assert_eq!(cal.nearest_tick(f64::NAN), s.center, "{name} joint {i}");
    }
}

#[test]
fn nominal_ticks_and_angles_invert_each_other_on_every_tick() {
    let arm = Arm::nominal();
    check_joints(&arm, "nominal");
    // Nominal numbers: 100 ticks per 90° around 127; servos 1–3 turn negative with
    // increasing ticks, 4–5 positive.
    for (i, cal) in arm.joints.iter().enumerate() {
        let sign = if i < 3 { -1.0 } else { 1.0 };
        assert!(
            (cal.angle(227.0) - sign * FRAC_PI_2).abs() < 1e-15,
            "joint {i}"
        );
        assert_eq!(cal.angle(127.0), 0.0);
        assert!((cal.rad_per_tick() - FRAC_PI_2 / 100.0).abs() < 1e-18);
        let (lo, hi) = cal.limits();
        let (a, b) = ((25.0 - 127.0) * 0.9f64, (235.0 - 127.0) * 0.9f64);
        let (lo_deg, hi_deg) = if i < 3 { (-b, -a) } else { (a, b) };
        assert!((lo.to_degrees() - lo_deg).abs() < 1e-12, "joint {i}: {lo}");
        assert!((hi.to_degrees() - hi_deg).abs() < 1e-12, "joint {i}: {hi}");
    }
}

#[test]
fn odd_calibration_from_toml_inverts_on_every_tick() {
    let arm = odd_arm();
    check_joints(&arm, "odd");
    for cal in &arm.joints {
        // 10° at the centre tick, +90° at 87 ticks above it.
        assert!((cal.angle(127.0) - 10f64.to_radians()).abs() < 1e-15);
        assert!((cal.angle(214.0) - 100f64.to_radians()).abs() < 1e-14);
    }
}

/// The gap ends, monotony and clamping of `gap`, and that `tick_for_gap` opens at least
/// the requested gap without leaving \[min, max\].
fn check_gripper(g: &GripperCalibration, name: &str) {
    let s = g.servo;
    assert_eq!(g.gap(f64::from(s.min)), 0.0, "{name}: closed");
    assert!(
        (g.gap(f64::from(s.max)) - 0.05).abs() < 1e-15,
        "{name}: open"
    );
    for t in 0..=255u8 {
        let gap = g.gap(f64::from(t));
        let inside = t.clamp(s.min, s.max);
        // Outside [min, max] the fingers stay at the end gaps.
        assert_eq!(gap, g.gap(f64::from(inside)), "{name}: tick {t}");
        if t > s.min && t <= s.max {
            assert!(
                gap > g.gap(f64::from(t - 1)),
                "{name}: tick {t} not opening"
            );
        }
    }
    // Requested gaps from below closed to beyond open, and non-numbers.
    let n = 20_000;
    for k in 0..=n {
        let want = -0.01 + 0.07 * f64::from(k) / f64::from(n);
        let t = g.tick_for_gap(want);
        assert!(s.contains(t), "{name}: gap {want} → tick {t}");
        if want <= g.gap_open_m {
            assert!(
                g.gap(f64::from(t)) >= want,
                "{name}: gap {want} → tick {t} opens only {}",
                g.gap(f64::from(t))
            );
        } else {
            assert_eq!(t, s.max, "{name}: gap {want} beyond open");
        }
    }
    for want in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(s.contains(g.tick_for_gap(want)), "{name}: {want}");
    }
    assert_eq!(g.tick_for_gap(0.0), s.min, "{name}: closed");
    assert_eq!(g.tick_for_gap(0.05), s.max, "{name}: open");
}

#[test]
fn gripper_gap_spans_closed_to_open_and_tick_for_gap_opens_enough() {
    check_gripper(&Arm::nominal().gripper, "nominal");
    check_gripper(&odd_arm().gripper, "odd");
}

/// Ticks t in \[min, max\] for which `tick_for_gap(gap(t)) != t`.
fn gap_round_trip_failures(g: &GripperCalibration) -> Vec<(u8, u8)> {
    (g.servo.min..=g.servo.max)
        .map(|t| (t, g.tick_for_gap(g.gap(f64::from(t)))))
        .filter(|&(t, back)| back != t)
        .collect()
}

#[test]
fn tick_for_gap_inverts_gap_at_every_tick() {
    // The smallest tick that opens gap(t) is t itself: asking for the gap a tick gives
    // must give that tick back, not the next one.
    for (name, arm) in [("nominal", Arm::nominal()), ("odd", odd_arm())] {
        let failures = gap_round_trip_failures(&arm.gripper);
        assert!(
            failures.is_empty(),
            "{name}: tick_for_gap(gap(t)) != t for {} ticks, (t, got): {failures:?}",
            failures.len()
        );
    }
}

#[test]
fn joint_calibration_values_come_from_the_description() {
    // The conversion constants used above really are the nominal ones, so the
    // hand-derived expectations are about the right thing.
    let nominal = Arm::nominal();
    for (i, cal) in nominal.joints.iter().enumerate() {
        let JointCalibration {
            servo,
            sign,
            angle_at_center,
            fitted,
        } = *cal;
        assert_eq!(fitted, None);
        assert_eq!(
            (servo.center, servo.ticks_per_90, servo.min, servo.max),
            (127, 100, 25, 235)
        );
        assert_eq!(sign, if i < 3 { -1 } else { 1 });
        assert_eq!(angle_at_center, 0.0);
    }
}
