//! Fitted descriptions: real centres and scales replace the integer ones in the tick ↔
//! angle conversion, the `[fit]` provenance reads back exactly, and bad fitted values
//! are refused with their key and line.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::FRAC_PI_2;

use arm::{Arm, DescriptionErrorKind as Kind, FitProvenance, FittedServo};

fn fitted_arm() -> Arm {
    let nominal = Arm::nominal();
    let mut joints = nominal.joints;
    for (k, j) in joints.iter_mut().enumerate() {
        j.fitted = Some(FittedServo {
            center: 127.0 + 0.37 * k as f64 - 0.9,
            ticks_per_90: 97.25 + 1.5 * k as f64,
        });
    }
    Arm::new("fitted".into(), nominal.geometry, joints, nominal.gripper).with_fit(FitProvenance {
        date: "2026-12-15T20:00:00Z".into(),
        source: "m.csv".into(),
        poses: 40,
        rms_before_m: 0.0123,
        rms_m: 4.7e-4,
        max_m: 1.9e-3,
        held_out_rms_m: Some(5.5e-4),
        standard_errors: vec![
            ("servo.base.center_fitted".into(), 0.05),
            ("geometry.l_cl1".into(), 2.9e-4),
        ],
    })
}

#[test]
fn fitted_values_drive_the_conversion_and_round_trip() {
    let arm = fitted_arm();
    for j in &arm.joints {
        let f = j.fitted.unwrap();
        // model angle = sign·(t − c)·(π/2)/t90 + a, with the real c and t90.
        for t in [25.0, 100.5, 127.0, 235.0] {
            let want =
                f64::from(j.sign) * (t - f.center) * FRAC_PI_2 / f.ticks_per_90 + j.angle_at_center;
            assert!((j.angle(t) - want).abs() < 1e-15);
            assert!((j.tick_exact(j.angle(t)) - t).abs() < 1e-12);
        }
        assert!((j.rad_per_tick() - FRAC_PI_2 / f.ticks_per_90).abs() < 1e-18);
    }
    let text = arm.to_toml();
    assert!(
        text.contains("# Fitted to 40 measured poses (m.csv) on 2026-12-15T20:00:00Z"),
        "{text}"
    );
    assert!(
        text.contains("# shoulder -> elbow (upper arm); ± 0.290 mm (1 s.e. of the fit)"),
        "{text}"
    );
    assert!(
        text.contains("# fitted centre [ticks]; ± 0.050 ticks (1 s.e. of the fit)"),
        "{text}"
    );
    let back = Arm::from_toml_str(&text, "fitted.toml").unwrap();
    assert_eq!(back, arm);
    assert_eq!(back.to_toml(), text);
    // A description without fitted values renders as before.
    assert_eq!(Arm::nominal().to_toml(), arm::NOMINAL_TOML);
}

fn with_line(after: &str, line: &str) -> String {
    arm::NOMINAL_TOML.replacen(after, &format!("{after}\n{line}"), 1)
}

fn refused(text: &str) -> arm::DescriptionError {
    match Arm::from_toml_str(text, "f.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn bad_fitted_values_are_refused_with_key_and_line() {
    let anchor = "[servo.elbow]";
    for (c, t) in [
        ("nan", "100.0"),
        ("inf", "100.0"),
        ("-inf", "100.0"),
        ("1e308", "100.0"),
        ("-1.0", "100.0"),
        ("127.0", "nan"),
        ("127.0", "1e308"),
        ("127.0", "1e-320"),
        ("127.0", "0.0"),
    ] {
        let text = with_line(
            anchor,
            &format!("center_fitted = {c}\nticks_per_90_fitted = {t}"),
        );
        let e = refused(&text);
        let key = e.key.clone().unwrap();
        assert!(
            key.starts_with("servo.elbow.") && key.ends_with("_fitted"),
            "{e}"
        );
        assert!(e.line.is_some(), "{e}");
        assert!(
            matches!(
                e.kind,
                Kind::NotFinite(_) | Kind::BadFitted { .. } | Kind::Syntax(_)
            ),
            "{e}"
        );
    }
    // Tiny but valid centre.
    let ok = with_line(
        anchor,
        "center_fitted = 1e-320\nticks_per_90_fitted = 100.0",
    );
    assert!(Arm::from_toml_str(&ok, "f.toml").is_ok());
    let e = refused(&with_line(anchor, "center_fitted = 127.5"));
    assert!(
        matches!(
            e.kind,
            Kind::FitIncomplete {
                missing: "ticks_per_90_fitted",
                ..
            }
        ),
        "{e}"
    );
    let fit = "\n[fit]\ndate = \"d\"\nsource = \"s\"\nposes = 4\nrms_before_m = 0.01\nrms_m = 0.001\nmax_m = 0.002\n";
    assert!(Arm::from_toml_str(&format!("{}{fit}", arm::NOMINAL_TOML), "f.toml").is_ok());
    let e = refused(&format!(
        "{}{fit}[fit.standard_error]\n\"servo.base.min\" = 1.0\n",
        arm::NOMINAL_TOML
    ));
    assert!(
        matches!(e.kind, Kind::UnknownFitKey(ref k) if k == "servo.base.min"),
        "{e}"
    );
    let e = refused(&format!(
        "{}{}",
        arm::NOMINAL_TOML,
        fit.replace("poses = 4", "poses = -4")
    ));
    assert_eq!(e.key.as_deref(), Some("fit.poses"), "{e}");
    let e = refused(&format!(
        "{}{}",
        arm::NOMINAL_TOML,
        fit.replace("rms_m = 0.001", "rms_m = nan")
    ));
    assert_eq!(e.key.as_deref(), Some("fit.rms_m"), "{e}");
}
