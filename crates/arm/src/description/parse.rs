//! Reading an arm description from TOML, with every fault located by line and key.

use serde::Deserialize;
use toml::Spanned;

use super::provenance::{FitProvenance, fitted_keys};
use super::{Arm, Geometry};
use crate::calibration::{FittedServo, GripperCalibration, JointCalibration, ServoCalibration};
use crate::error::{DescriptionError, DescriptionErrorKind as Kind};

/// The longest link or offset a description may give \[m\] (the real arm's are below 0.2 m).
const MAX_LINK_M: f64 = 1.0;
/// The widest finger gap \[m\] (the real gripper opens 0.05 m).
const MAX_GAP_M: f64 = 0.2;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    name: Spanned<String>,
    geometry: RawGeometry,
    servo: RawServos,
    #[serde(default)]
    fit: Option<RawFit>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFit {
    date: Spanned<String>,
    source: Spanned<String>,
    poses: Spanned<i64>,
    rms_before_m: Spanned<f64>,
    rms_m: Spanned<f64>,
    max_m: Spanned<f64>,
    #[serde(default)]
    held_out_rms_m: Option<Spanned<f64>>,
    #[serde(default)]
    standard_error: std::collections::BTreeMap<String, Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    r_sk1: Spanned<f64>,
    h_sk1: Spanned<f64>,
    l_cl1: Spanned<f64>,
    l_cl2: Spanned<f64>,
    l_cl3: Spanned<f64>,
    l_cl4: Spanned<f64>,
    l_pr: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawServos {
    base: RawJoint,
    shoulder: RawJoint,
    elbow: RawJoint,
    wrist_roll: RawJoint,
    wrist_pitch: RawJoint,
    gripper: RawGripper,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    center: Spanned<i64>,
    ticks_per_90: Spanned<i64>,
    min: Spanned<i64>,
    max: Spanned<i64>,
    home: Spanned<i64>,
    sign: Spanned<i64>,
    angle_at_center_deg: Spanned<f64>,
    max_speed_ticks_per_s: Spanned<f64>,
    #[serde(default)]
    center_fitted: Option<Spanned<f64>>,
    #[serde(default)]
    ticks_per_90_fitted: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGripper {
    center: Spanned<i64>,
    ticks_per_90: Spanned<i64>,
    min: Spanned<i64>,
    max: Spanned<i64>,
    home: Spanned<i64>,
    max_speed_ticks_per_s: Spanned<f64>,
    gap_closed_m: Spanned<f64>,
    gap_open_m: Spanned<f64>,
}

/// Locates faults in one source text.
struct Source<'a> {
    inner: toml_input::Source<'a>,
}

impl Source<'_> {
    fn error<T>(&self, key: &str, at: &Spanned<T>, kind: Kind) -> DescriptionError {
        DescriptionError {
            file: self.inner.file.to_string(),
            line: Some(self.inner.line_of(at.span().start)),
            key: Some(key.to_string()),
            kind,
        }
    }

    fn finite(&self, key: &str, v: &Spanned<f64>) -> Result<f64, DescriptionError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.error(key, v, Kind::NotFinite(x)))
        }
    }

    /// A length from 0 (or above 0) to `max` \[m\]: the bounds keep every computation on
    /// the arm (maps, charts, animation) of a size this arm can have.
    fn length(
        &self,
        key: &str,
        v: &Spanned<f64>,
        allow_zero: bool,
        max: f64,
    ) -> Result<f64, DescriptionError> {
        let x = self.finite(key, v)?;
        let ok = if allow_zero { x >= 0.0 } else { x > 0.0 };
        if ok && x <= max {
            Ok(x)
        } else {
            let expected = match (allow_zero, max == MAX_GAP_M) {
                (true, true) => "from 0 to 0.2 m",
                (true, false) => "from 0 to 1 m",
                (false, _) => "above 0 and at most 1 m",
            };
            Err(self.error(key, v, Kind::BadLength { value: x, expected }))
        }
    }

    fn tick(&self, key: &str, v: &Spanned<i64>) -> Result<u8, DescriptionError> {
        let t = *v.get_ref();
        u8::try_from(t).map_err(|_| self.error(key, v, Kind::TickOutOfRange(t)))
    }

    #[allow(clippy::too_many_arguments)] // the six servo fields, each with its own span
    fn servo(
        &self,
        prefix: &str,
        center: &Spanned<i64>,
        ticks_per_90: &Spanned<i64>,
        min: &Spanned<i64>,
        max: &Spanned<i64>,
        home: &Spanned<i64>,
        speed: &Spanned<f64>,
    ) -> Result<ServoCalibration, DescriptionError> {
        let k = |name: &str| format!("servo.{prefix}.{name}");
        let c = self.tick(&k("center"), center)?;
        let t90 = self.tick(&k("ticks_per_90"), ticks_per_90)?;
        if t90 == 0 {
            return Err(self.error(&k("ticks_per_90"), ticks_per_90, Kind::ZeroTicksPer90));
        }
        let lo = self.tick(&k("min"), min)?;
        let hi = self.tick(&k("max"), max)?;
        let h = self.tick(&k("home"), home)?;
        if lo > hi {
            return Err(self.error(
                &k("min"),
                min,
                Kind::MinAboveMax {
                    min: lo.into(),
                    max: hi.into(),
                },
            ));
        }
        for (what, v, span) in [("center", c, center), ("home", h, home)] {
            if !(lo..=hi).contains(&v) {
                return Err(self.error(
                    &k(what),
                    span,
                    Kind::OutsideRange {
                        what,
                        value: v.into(),
                        min: lo.into(),
                        max: hi.into(),
                    },
                ));
            }
        }
        let s = self.finite(&k("max_speed_ticks_per_s"), speed)?;
        if !(1.0..=1000.0).contains(&s) {
            return Err(self.error(&k("max_speed_ticks_per_s"), speed, Kind::BadSpeed(s)));
        }
        Ok(ServoCalibration {
            center: c,
            ticks_per_90: t90,
            min: lo,
            max: hi,
            home: h,
            max_speed_ticks_per_s: s,
        })
    }

    fn joint(&self, prefix: &str, raw: &RawJoint) -> Result<JointCalibration, DescriptionError> {
        let servo = self.servo(
            prefix,
            &raw.center,
            &raw.ticks_per_90,
            &raw.min,
            &raw.max,
            &raw.home,
            &raw.max_speed_ticks_per_s,
        )?;
        let sign = match *raw.sign.get_ref() {
            1 => 1,
            -1 => -1,
            other => {
                return Err(self.error(
                    &format!("servo.{prefix}.sign"),
                    &raw.sign,
                    Kind::BadSign(other),
                ));
            }
        };
        let key = format!("servo.{prefix}.angle_at_center_deg");
        let deg = self.finite(&key, &raw.angle_at_center_deg)?;
        if !(-180.0..=180.0).contains(&deg) {
            return Err(self.error(&key, &raw.angle_at_center_deg, Kind::BadAngle(deg)));
        }
        let fitted = self.fitted(prefix, raw)?;
        Ok(JointCalibration {
            servo,
            sign,
            angle_at_center: deg.to_radians(),
            fitted,
        })
    }

    /// A finite value inside `[lo, hi]` (`expected` says so in words).
    fn within(
        &self,
        key: &str,
        v: &Spanned<f64>,
        lo: f64,
        hi: f64,
        expected: &'static str,
    ) -> Result<f64, DescriptionError> {
        let x = self.finite(key, v)?;
        if (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(self.error(key, v, Kind::BadFitted { value: x, expected }))
        }
    }

    fn fitted(
        &self,
        prefix: &str,
        raw: &RawJoint,
    ) -> Result<Option<FittedServo>, DescriptionError> {
        let k = |name: &str| format!("servo.{prefix}.{name}");
        match (&raw.center_fitted, &raw.ticks_per_90_fitted) {
            (None, None) => Ok(None),
            (Some(c), Some(t)) => Ok(Some(FittedServo {
                center: self.within(&k("center_fitted"), c, 0.0, 255.0, "within 0..255")?,
                ticks_per_90: self.within(
                    &k("ticks_per_90_fitted"),
                    t,
                    1.0,
                    255.0,
                    "within 1..255",
                )?,
            })),
            (Some(c), None) => Err(self.error(
                &k("center_fitted"),
                c,
                Kind::FitIncomplete {
                    present: "center_fitted",
                    missing: "ticks_per_90_fitted",
                },
            )),
            (None, Some(t)) => Err(self.error(
                &k("ticks_per_90_fitted"),
                t,
                Kind::FitIncomplete {
                    present: "ticks_per_90_fitted",
                    missing: "center_fitted",
                },
            )),
        }
    }

    fn provenance(&self, raw: &RawFit) -> Result<FitProvenance, DescriptionError> {
        let m = |key: &str, v: &Spanned<f64>| -> Result<f64, DescriptionError> {
            self.within(&format!("fit.{key}"), v, 0.0, 1e3, "a length in 0..1000 m")
        };
        let poses = *raw.poses.get_ref();
        let poses = usize::try_from(poses).map_err(|_| {
            self.error(
                "fit.poses",
                &raw.poses,
                Kind::BadFitted {
                    value: poses as f64,
                    expected: "zero or positive",
                },
            )
        })?;
        let known = fitted_keys();
        let mut standard_errors = Vec::with_capacity(raw.standard_error.len());
        for (key, v) in &raw.standard_error {
            let at = format!("fit.standard_error.{key}");
            if !known.contains(key) {
                return Err(self.error(&at, v, Kind::UnknownFitKey(key.clone())));
            }
            let x = self.within(&at, v, 0.0, f64::MAX, "zero or positive")?;
            standard_errors.push((key.clone(), x));
        }
        Ok(FitProvenance {
            date: raw.date.get_ref().clone(),
            source: raw.source.get_ref().clone(),
            poses,
            rms_before_m: m("rms_before_m", &raw.rms_before_m)?,
            rms_m: m("rms_m", &raw.rms_m)?,
            max_m: m("max_m", &raw.max_m)?,
            held_out_rms_m: raw
                .held_out_rms_m
                .as_ref()
                .map(|v| m("held_out_rms_m", v))
                .transpose()?,
            standard_errors,
        })
    }
}

pub(super) fn parse(text: &str, file: &str) -> Result<Arm, DescriptionError> {
    let src = Source {
        inner: toml_input::Source::new(text, file),
    };
    let raw: RawArm = src.inner.deserialize().map_err(|e| DescriptionError {
        file: e.file,
        line: e.line,
        key: e.key,
        kind: Kind::Syntax(e.message),
    })?;
    if let Some(kind) = super::name_problem(raw.name.get_ref()) {
        return Err(src.error("name", &raw.name, kind));
    }
    let g = &raw.geometry;
    let geometry = Geometry {
        r_sk1: src.length("geometry.r_sk1", &g.r_sk1, true, MAX_LINK_M)?,
        h_sk1: src.length("geometry.h_sk1", &g.h_sk1, true, MAX_LINK_M)?,
        l_cl1: src.length("geometry.l_cl1", &g.l_cl1, false, MAX_LINK_M)?,
        l_cl2: src.length("geometry.l_cl2", &g.l_cl2, true, MAX_LINK_M)?,
        l_cl3: src.length("geometry.l_cl3", &g.l_cl3, true, MAX_LINK_M)?,
        l_cl4: src.length("geometry.l_cl4", &g.l_cl4, true, MAX_LINK_M)?,
        l_pr: src.length("geometry.l_pr", &g.l_pr, true, MAX_LINK_M)?,
    };
    if geometry.forearm() <= 0.0 {
        return Err(src.error(
            "geometry.l_cl2",
            &g.l_cl2,
            Kind::BadLength {
                value: geometry.forearm(),
                expected: "positive (l_cl2 + l_cl3)",
            },
        ));
    }
    let s = &raw.servo;
    let joints = [
        src.joint("base", &s.base)?,
        src.joint("shoulder", &s.shoulder)?,
        src.joint("elbow", &s.elbow)?,
        src.joint("wrist_roll", &s.wrist_roll)?,
        src.joint("wrist_pitch", &s.wrist_pitch)?,
    ];
    let gr = &s.gripper;
    let servo = src.servo(
        "gripper",
        &gr.center,
        &gr.ticks_per_90,
        &gr.min,
        &gr.max,
        &gr.home,
        &gr.max_speed_ticks_per_s,
    )?;
    let gap_closed_m = src.length(
        "servo.gripper.gap_closed_m",
        &gr.gap_closed_m,
        true,
        MAX_GAP_M,
    )?;
    let gap_open_m = src.length("servo.gripper.gap_open_m", &gr.gap_open_m, true, MAX_GAP_M)?;
    if gap_closed_m >= gap_open_m {
        return Err(src.error(
            "servo.gripper.gap_closed_m",
            &gr.gap_closed_m,
            Kind::BadGaps {
                closed: gap_closed_m,
                open: gap_open_m,
            },
        ));
    }
    let gripper = GripperCalibration {
        servo,
        gap_closed_m,
        gap_open_m,
    };
    let fit = raw.fit.as_ref().map(|f| src.provenance(f)).transpose()?;
    let arm = Arm::new(raw.name.into_inner(), geometry, joints, gripper);
    Ok(match fit {
        Some(f) => arm.with_fit(f),
        None => arm,
    })
}
