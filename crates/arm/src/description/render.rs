//! Writing an arm description as commented TOML.

use std::fmt::Write;

use super::{Arm, FitProvenance};
use crate::calibration::ServoCalibration;
use crate::joint::Servo;

/// A TOML float that reads back to the same f64 (`{:?}` is the shortest round trip
/// and always has a decimal point or exponent).
fn float(x: f64) -> String {
    format!("{x:?}")
}

/// Degrees of an angle \[rad\], written so that parsing and `to_radians` give back exactly
/// `rad`: the shortest fixed-point text that does (to_degrees/to_radians are not inverse).
fn degrees(rad: f64) -> String {
    let deg = rad.to_degrees();
    for decimals in 1..=17 {
        let text = format!("{deg:.decimals$}");
        if text.parse::<f64>().is_ok_and(|d| d.to_radians() == rad) {
            return text;
        }
    }
    float(deg)
}

fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn servo_common(out: &mut String, s: &ServoCalibration) {
    let _ = writeln!(
        out,
        "center = {}        # tick of the centre position",
        s.center
    );
    let _ = writeln!(
        out,
        "ticks_per_90 = {}  # ticks per 90 degrees of rotation",
        s.ticks_per_90
    );
    let _ = writeln!(
        out,
        "min = {}            # lowest tick the firmware accepts",
        s.min
    );
    let _ = writeln!(
        out,
        "max = {}           # highest tick the firmware accepts",
        s.max
    );
    let _ = writeln!(
        out,
        "home = {}          # tick of the home (park) position",
        s.home
    );
    let _ = writeln!(
        out,
        "max_speed_ticks_per_s = {}  # fastest allowed motion",
        float(s.max_speed_ticks_per_s)
    );
}

/// The comment suffix giving the standard error of `key`, if the arm's fit has one.
fn uncertainty(arm: &Arm, key: &str, unit_scale: f64, unit: &str) -> String {
    arm.fit
        .as_ref()
        .and_then(|f| f.standard_error(key))
        .map_or(String::new(), |se| {
            format!("; ± {:.3} {unit} (1 s.e. of the fit)", se * unit_scale)
        })
}

fn provenance_comment(out: &mut String, fit: &FitProvenance) {
    let _ = writeln!(
        out,
        "# Fitted to {} measured poses ({}) on {}:\n\
         # tool-point RMS per coordinate {:.3} mm (before the fit {:.3} mm), max {:.3} mm{}.",
        fit.poses,
        fit.source,
        fit.date,
        fit.rms_m * 1e3,
        fit.rms_before_m * 1e3,
        fit.max_m * 1e3,
        fit.held_out_rms_m.map_or(String::new(), |h| format!(
            ", held out (k-fold) {:.3} mm",
            h * 1e3
        )),
    );
}

fn provenance_table(out: &mut String, fit: &FitProvenance) {
    out.push_str("\n# Provenance of the fit (pioneer-arm calibrate --fit).\n[fit]\n");
    let _ = writeln!(out, "date = {}", toml_string(&fit.date));
    let _ = writeln!(out, "source = {}", toml_string(&fit.source));
    let _ = writeln!(out, "poses = {}", fit.poses);
    let _ = writeln!(
        out,
        "rms_before_m = {}  # RMS per coordinate, start description",
        float(fit.rms_before_m)
    );
    let _ = writeln!(
        out,
        "rms_m = {}  # RMS per coordinate, fitted",
        float(fit.rms_m)
    );
    let _ = writeln!(
        out,
        "max_m = {}  # largest residual, fitted",
        float(fit.max_m)
    );
    if let Some(h) = fit.held_out_rms_m {
        let _ = writeln!(
            out,
            "held_out_rms_m = {}  # RMS per coordinate, k-fold held out",
            float(h)
        );
    }
    if !fit.standard_errors.is_empty() {
        out.push_str(
            "\n# One standard error of each fitted value, in the value's unit (m or ticks).\n\
             [fit.standard_error]\n",
        );
        for (k, v) in &fit.standard_errors {
            let _ = writeln!(out, "{} = {}", toml_string(k), float(*v));
        }
    }
}

pub(super) fn render(arm: &Arm) -> String {
    let g = &arm.geometry;
    let mut out = String::new();
    out.push_str(
        "# Pioneer Arm description (pioneer-arm describe).\n\
         # Save, edit and pass back with --arm FILE. Conventions: base frame z up along the\n\
         # yaw axis, x forward, y left; lengths in metres; ticks are servo commands 0..255.\n\
         # model angle = sign * (ticks - center) * 90 deg / ticks_per_90 + angle_at_center_deg\n",
    );
    if arm.joints.iter().any(|j| j.fitted.is_some()) {
        out.push_str(
            "# A joint with center_fitted and ticks_per_90_fitted uses those real values in\n\
             # place of center and ticks_per_90.\n",
        );
    }
    if let Some(fit) = &arm.fit {
        provenance_comment(&mut out, fit);
    }
    out.push('\n');
    let _ = writeln!(out, "name = {}\n", toml_string(&arm.name));
    out.push_str("# Link geometry [m] (the paper's Fig. 8).\n[geometry]\n");
    let rows = [
        ("r_sk1", g.r_sk1, "shoulder axis, forward of the yaw axis"),
        (
            "h_sk1",
            g.h_sk1,
            "shoulder axis height above the mounting plane",
        ),
        ("l_cl1", g.l_cl1, "shoulder -> elbow (upper arm)"),
        ("l_cl2", g.l_cl2, "elbow -> wrist roll joint"),
        ("l_cl3", g.l_cl3, "wrist roll joint -> wrist pitch joint"),
        ("l_cl4", g.l_cl4, "wrist pitch joint -> gripper base"),
        (
            "l_pr",
            g.l_pr,
            "gripper base -> tool point between the fingertips",
        ),
    ];
    for (k, v, doc) in rows {
        let se = uncertainty(arm, &format!("geometry.{k}"), 1e3, "mm");
        let _ = writeln!(out, "{k} = {}  # {doc}{se}", float(v));
    }
    let joint_docs = [
        "servo 1: base yaw, positive counter-clockwise seen from above",
        "servo 2: shoulder pitch, 0 = upper arm straight up, positive tilts backward",
        "servo 3: elbow pitch relative to the upper arm, 0 = straight",
        "servo 4: wrist roll about the forearm, 0 = wrist pitch axis horizontal",
        "servo 5: wrist pitch relative to the forearm, 0 = straight",
    ];
    for ((servo, cal), doc) in Servo::ALL.iter().zip(&arm.joints).zip(joint_docs) {
        let _ = writeln!(out, "\n# {doc}\n[servo.{}]", servo.name());
        servo_common(&mut out, &cal.servo);
        let _ = writeln!(
            out,
            "sign = {}           # +1 or -1: direction of increasing ticks",
            cal.sign
        );
        let _ = writeln!(
            out,
            "angle_at_center_deg = {}  # model angle at the centre tick",
            degrees(cal.angle_at_center)
        );
        if let Some(f) = &cal.fitted {
            let key = |k: &str| format!("servo.{}.{k}", servo.name());
            let _ = writeln!(
                out,
                "center_fitted = {}  # fitted centre [ticks]{}",
                float(f.center),
                uncertainty(arm, &key("center_fitted"), 1.0, "ticks")
            );
            let _ = writeln!(
                out,
                "ticks_per_90_fitted = {}  # fitted ticks per 90 degrees{}",
                float(f.ticks_per_90),
                uncertainty(arm, &key("ticks_per_90_fitted"), 1.0, "ticks")
            );
        }
    }
    let gr = &arm.gripper;
    out.push_str("\n# servo 6: gripper, min ticks = closed, max ticks = open\n[servo.gripper]\n");
    servo_common(&mut out, &gr.servo);
    let _ = writeln!(
        out,
        "gap_closed_m = {}  # finger gap at min ticks",
        float(gr.gap_closed_m)
    );
    let _ = writeln!(
        out,
        "gap_open_m = {}  # finger gap at max ticks",
        float(gr.gap_open_m)
    );
    if let Some(fit) = &arm.fit {
        provenance_table(&mut out, fit);
    }
    out
}
