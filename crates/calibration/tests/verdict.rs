//! The fit's verdict on a synthetic measurement file: an outlier injected at a known pose
//! is named by the line of the file it is on, with that row's ticks and measured point;
//! the held-out RMS judges the fit, and a bound just below it or just above it flips the
//! verdict; without cross-validation the verdict says it is on the fit's own RMS.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::Arm;
use calibration::crossval::cross_validate;
use calibration::fit::{FitOptions, fit};
use calibration::measurements::Measurements;
use calibration::synthetic::{measurements, perturbed_arm, to_csv};
use calibration::verdict::{Basis, Verdict};
use nalgebra::Isometry3;

/// 24 spread tick vectors inside the nominal limits.
fn poses() -> Vec<[u8; 5]> {
    (0..24u32)
        .map(|k| {
            let t = |a: u32, b: u32, lo: u32, span: u32| (lo + (a * k + b) % span) as u8;
            [
                t(37, 11, 40, 170),
                t(53, 29, 90, 100),
                t(71, 5, 70, 120),
                t(29, 17, 40, 170),
                t(47, 3, 60, 130),
            ]
        })
        .collect()
}

/// The file's text with pose `bad` 20 mm off, and the text read back.
fn file(bad: usize) -> (String, Measurements) {
    let data = measurements(
        &perturbed_arm(&Arm::nominal()),
        &Isometry3::identity(),
        &poses(),
        0.3e-3,
        &[bad],
        20e-3,
        7,
    );
    let text = to_csv(
        &data,
        "synthetic: three comment lines\nbefore the header\nof the file",
    );
    let read = Measurements::parse(&text, "synthetic.csv").expect("the file reads back");
    (text, read)
}

#[test]
fn the_outlier_is_named_by_its_line_and_its_row_and_the_bound_flips_the_verdict() {
    let bad = 9;
    let (text, data) = file(bad);
    let start = Arm::nominal();
    let opts = FitOptions::default();
    let f = fit(&start, &data, &opts).expect("fits");
    let cv = cross_validate(&start, &data, &opts, &f, 4);
    let fitted = f.arm(&start).expect("a valid description");
    let held_out = cv.rms_m.expect("every fold is fitted");
    assert!(held_out > f.rms_m && held_out < 1e-3, "{held_out}");

    let v = Verdict::new(&fitted, &data, &f, Some(&cv), held_out * 1.01);
    assert!(v.meets_tolerance);
    assert_eq!(v.verdict_based_on, Basis::HeldOut);
    assert_eq!(v.heldout_rms_m, Some(held_out));
    // The line of the file that holds pose `bad`, found in the text itself.
    let label = calibration::plan::pose_label(bad);
    let line = text
        .lines()
        .position(|l| l.starts_with(&format!("{label},")))
        .expect("the row is in the file")
        + 1;
    assert_eq!(line, 3 + 1 + bad + 1);
    assert_eq!(v.outliers.len(), 1);
    let o = &v.outliers[0];
    assert_eq!(o.pose.line, line);
    // The row's own numbers: its ticks and its measured point.
    let row: Vec<&str> = text.lines().nth(line - 1).unwrap().split(',').collect();
    let ticks: Vec<u8> = row[1..6].iter().map(|t| t.parse().unwrap()).collect();
    assert_eq!(o.ticks.to_vec(), ticks);
    for (m, s) in o.measured_m.iter().zip(&row[6..9]) {
        assert!((m - s.parse::<f64>().unwrap()).abs() < 1e-12);
    }
    for (j, a) in o.angles_rad.iter().enumerate() {
        assert_eq!(*a, fitted.joints[j].angle(f64::from(ticks[j])));
    }
    assert!(o.residual_m > 10e-3, "{}", o.residual_m);
    let words = v.to_string();
    assert!(words.starts_with("verdict: within --max-rms "), "{words}");
    assert!(
        words.contains(&format!("\n  synthetic.csv:{line} {label}: ticks (")),
        "{words}"
    );

    // Just below the held-out RMS (and still above the fit's own): not within.
    let v = Verdict::new(&fitted, &data, &f, Some(&cv), held_out * 0.99);
    assert!(!v.meets_tolerance);
    assert!(v.to_string().starts_with("verdict: NOT within --max-rms "));
    assert!(f.rms_m < held_out * 0.99);

    // Without cross-validation the fit's own RMS is judged, and the verdict says so.
    let v = Verdict::new(&fitted, &data, &f, None, held_out * 0.99);
    assert_eq!(v.verdict_based_on, Basis::Fit);
    assert!(v.meets_tolerance);
    assert_eq!(v.verdict_rms_m, f.rms_m);
    assert!(
        v.headline()
            .contains("of the fit itself (no held-out error"),
        "{}",
        v.headline()
    );
}
