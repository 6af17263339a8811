//! A changed limit: read from `JOINT.min|max=VALUE` in ticks or model degrees, shown both
//! ways, and applied to a description.

use arm::{Arm, Joint};

/// Which end of a joint's tick range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bound {
    /// The servo's `min`.
    Min,
    /// The servo's `max`.
    Max,
}

impl Bound {
    /// `min` or `max`.
    pub fn name(self) -> &'static str {
        match self {
            Bound::Min => "min",
            Bound::Max => "max",
        }
    }

    /// The other end.
    pub fn other(self) -> Bound {
        match self {
            Bound::Min => Bound::Max,
            Bound::Max => Bound::Min,
        }
    }
}

/// One changed limit: the servo's bound and its new tick, and the model's bound it is,
/// with the angle asked for when it was given in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitChange {
    /// The joint.
    pub joint: Joint,
    /// Which end of the servo's tick range.
    pub bound: Bound,
    /// The new tick.
    pub tick: u8,
    /// The model angle asked for \[deg\] (`--deg`), `None` when the tick was given.
    pub asked_deg: Option<f64>,
}

/// The model's bound that a servo bound of `joint` is: the same for a servo whose ticks
/// increase with the model angle (sign +1), the other for one whose ticks decrease (−1).
fn model_bound(arm: &Arm, joint: Joint, servo: Bound) -> Bound {
    if arm.joints[joint.index()].sign >= 0 {
        servo
    } else {
        servo.other()
    }
}

impl LimitChange {
    /// The model's bound this change moves (`min` is the lowest model angle).
    pub fn model_bound(&self, arm: &Arm) -> Bound {
        model_bound(arm, self.joint, self.bound)
    }

    /// The model angle of the new tick \[deg\].
    pub fn tick_deg(&self, arm: &Arm) -> f64 {
        arm.joints[self.joint.index()]
            .angle(f64::from(self.tick))
            .to_degrees()
    }

    /// The bound in words, the model's first: `elbow model max 135.0° (servo min tick 25)`.
    pub fn bound_words(&self, arm: &Arm) -> String {
        format!(
            "{} model {} {:.1}° (servo {} tick {})",
            self.joint.servo().name(),
            self.model_bound(arm).name(),
            self.tick_deg(arm),
            self.bound.name(),
            self.tick
        )
    }

    /// The change both ways, in words: `elbow max 45.0° (asked 45°): servo min tick 77`.
    pub fn describe(&self, arm: &Arm) -> String {
        let asked = self
            .asked_deg
            .map_or(String::new(), |d| format!(" (asked {d}°)"));
        format!(
            "{} model {} {:.1}°{asked}: servo {} tick {}",
            self.joint.servo().name(),
            self.model_bound(arm).name(),
            self.tick_deg(arm),
            self.bound.name(),
            self.tick
        )
    }

    /// The change both ways, as JSON: `{"joint", "bound" (the model's), "deg" (the new
    /// tick's model angle), "asked_deg" (with `--deg`, else null), "servo_bound", "tick"}`.
    pub fn to_json(&self, arm: &Arm) -> serde_json::Value {
        serde_json::json!({
            "joint": self.joint.servo().name(),
            "bound": self.model_bound(arm).name(),
            "deg": self.tick_deg(arm),
            "asked_deg": self.asked_deg,
            "servo_bound": self.bound.name(),
            "tick": self.tick,
        })
    }
}

/// Why a text is not a limit change (`JOINT.min=VALUE` or `JOINT.max=VALUE`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitParseError {
    /// No `=`.
    #[error("{0:?} must read JOINT.min=VALUE or JOINT.max=VALUE")]
    NoValue(String),
    /// No `.` before the `=`.
    #[error("{0:?} must read JOINT.min or JOINT.max")]
    NoBound(String),
    /// Not a joint's name.
    #[error("unknown joint {0:?} (base, shoulder, elbow, wrist_roll, wrist_pitch)")]
    UnknownJoint(String),
    /// Neither `min` nor `max`.
    #[error("unknown bound {0:?} (min or max)")]
    UnknownBound(String),
    /// The value is not a number.
    #[error("{0:?} is not a number")]
    NotANumber(String),
    /// The value is NaN or infinite.
    #[error("{0:?} is not finite")]
    NotFinite(String),
    /// A value in ticks that is not a whole number.
    #[error("{0:?} is not a whole tick")]
    NotWholeTick(String),
    /// The value, as a tick, is outside the servo's range.
    #[error("{text:?} gives tick {}, outside 0..255", shown_tick(*tick))]
    OutsideTicks {
        /// The whole change as written.
        text: String,
        /// The tick it gives.
        tick: f64,
    },
}

/// A tick as an error shows it: whole, or in scientific notation past a million.
fn shown_tick(tick: f64) -> String {
    if tick.abs() < 1e6 {
        format!("{tick}")
    } else {
        format!("{tick:.3e}")
    }
}

impl LimitChange {
    /// Reads `JOINT.min=VALUE` or `JOINT.max=VALUE` (joints by their servo's name:
    /// `base`, `shoulder`, `elbow`, `wrist_roll`, `wrist_pitch`; blanks around each part
    /// are ignored). VALUE is a tick, and `min`/`max` the servo's; or, with `deg`, a model
    /// angle in degrees and `min`/`max` the model's, whatever the servo's sign and
    /// centre angle (a servo of sign −1 has the model's minimum at its maximum tick),
    /// rounded inward to the tick that keeps the model bound (a tick whose own angle is
    /// asked for is that tick).
    pub fn parse(arm: &Arm, text: &str, deg: bool) -> Result<LimitChange, LimitParseError> {
        let (lhs, value) = text
            .split_once('=')
            .ok_or_else(|| LimitParseError::NoValue(text.to_string()))?;
        let (joint, bound) = lhs
            .trim()
            .split_once('.')
            .ok_or_else(|| LimitParseError::NoBound(lhs.to_string()))?;
        let joint = Joint::ALL
            .into_iter()
            .find(|j| j.servo().name() == joint.trim())
            .ok_or_else(|| LimitParseError::UnknownJoint(joint.to_string()))?;
        let bound = match bound.trim() {
            "min" => Bound::Min,
            "max" => Bound::Max,
            other => return Err(LimitParseError::UnknownBound(other.to_string())),
        };
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| LimitParseError::NotANumber(value.to_string()))?;
        if !v.is_finite() {
            return Err(LimitParseError::NotFinite(value.to_string()));
        }
        // With degrees the bound is the model's: the servo's is the other one for a
        // servo whose ticks run against the model angle.
        let bound = if deg {
            model_bound(arm, joint, bound)
        } else {
            bound
        };
        let tick = if deg {
            let exact = arm.joints[joint.index()].tick_exact(v.to_radians());
            // Inward: a servo minimum rounds up and a maximum down, so the range of
            // ticks stays within the angle asked for.
            if (exact - exact.round()).abs() < 1e-6 {
                exact.round()
            } else if bound == Bound::Min {
                exact.ceil()
            } else {
                exact.floor()
            }
        } else {
            if v.fract() != 0.0 {
                return Err(LimitParseError::NotWholeTick(value.to_string()));
            }
            v
        };
        if !(0.0..=255.0).contains(&tick) {
            return Err(LimitParseError::OutsideTicks {
                text: text.to_string(),
                tick,
            });
        }
        Ok(LimitChange {
            joint,
            bound,
            tick: tick as u8,
            asked_deg: deg.then_some(v),
        })
    }
}

/// Why a limit change is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// The changed description does not hold together (min > max, centre or home outside).
    #[error("the changed limits make an invalid arm: {0}")]
    Invalid(String),
}

/// `arm` with `changes` applied, checked like a description file.
pub fn with_limits(arm: &Arm, changes: &[LimitChange]) -> Result<Arm, LimitError> {
    let mut joints = arm.joints;
    for c in changes {
        let s = &mut joints[c.joint.index()].servo;
        match c.bound {
            Bound::Min => s.min = c.tick,
            Bound::Max => s.max = c.tick,
        }
    }
    let changed = Arm::new(arm.name.clone(), arm.geometry, joints, arm.gripper);
    Arm::from_toml_str(&changed.to_toml(), "<changed limits>")
        .map_err(|e| LimitError::Invalid(e.kind.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limit_change_reads_back_as_written_in_ticks_and_in_degrees() {
        let arm = Arm::nominal();
        for joint in Joint::ALL {
            for (bound, name) in [(Bound::Min, "min"), (Bound::Max, "max")] {
                for tick in [0u8, 17, 200, 255] {
                    let text = format!(" {} . {name} = {tick} ", joint.servo().name());
                    let want = LimitChange {
                        joint,
                        bound,
                        tick,
                        asked_deg: None,
                    };
                    assert_eq!(LimitChange::parse(&arm, &text, false), Ok(want));
                    // The tick's own angle, in degrees, is that tick; with degrees the
                    // bound is the model's, the servo's other one when its sign is −1.
                    let deg = arm.joints[joint.index()]
                        .angle(f64::from(tick))
                        .to_degrees();
                    let model = want.model_bound(&arm);
                    let text = format!("{}.{}={deg}", joint.servo().name(), model.name());
                    let got = LimitChange::parse(&arm, &text, true);
                    let want = LimitChange {
                        asked_deg: Some(deg),
                        ..want
                    };
                    assert_eq!(got, Ok(want), "{text}");
                }
            }
        }
    }

    #[test]
    fn a_bad_limit_change_says_what_is_wrong() {
        let arm = Arm::nominal();
        let err = |text: &str, deg: bool| LimitChange::parse(&arm, text, deg).err();
        use LimitParseError as E;
        assert_eq!(
            err("elbow.min", false),
            Some(E::NoValue("elbow.min".into()))
        );
        assert_eq!(err("elbow=3", false), Some(E::NoBound("elbow".into())));
        assert_eq!(
            err("knee.min=3", false),
            Some(E::UnknownJoint("knee".into()))
        );
        assert_eq!(
            err("elbow.low=3", false),
            Some(E::UnknownBound("low".into()))
        );
        assert_eq!(err("elbow.min=x", false), Some(E::NotANumber("x".into())));
        assert_eq!(err("elbow.min=inf", true), Some(E::NotFinite("inf".into())));
        assert_eq!(
            err("elbow.min=3.5", false),
            Some(E::NotWholeTick("3.5".into()))
        );
        assert_eq!(
            err("elbow.max=256", false),
            Some(E::OutsideTicks {
                text: "elbow.max=256".into(),
                tick: 256.0
            })
        );
        assert_eq!(
            err("elbow.max=256", false).map(|e| e.to_string()),
            Some("\"elbow.max=256\" gives tick 256, outside 0..255".to_string())
        );
        // Degrees far past the servo's range, and a message of readable length.
        assert!(matches!(
            err("elbow.max=900", true),
            Some(E::OutsideTicks { .. })
        ));
        assert_eq!(
            err("elbow.max=1e308", true).map(|e| e.to_string()),
            Some("\"elbow.max=1e308\" gives tick -1.111e308, outside 0..255".to_string())
        );
    }

    /// What broke: `--deg --set elbow.max=45` set the elbow's *servo* max (its model
    /// minimum, sign −1) and was refused, and `--deg --set shoulder.min=-60` likewise.
    /// Now the bound is the model's: applied, the arm's own model limits put the bound
    /// inside the angle asked for and within one tick of it, for every joint, both
    /// bounds and angles across the range, on the nominal arm and on one with every sign
    /// flipped and the centre angles moved.
    #[test]
    fn a_bound_in_degrees_is_the_models_rounded_inward() {
        let nominal = Arm::nominal();
        let mut text = nominal.to_toml();
        for (from, to) in [("sign = -1", "sign = X"), ("sign = 1", "sign = -1")] {
            text = text.replace(from, to);
        }
        let text = text
            .replace("sign = X", "sign = 1")
            .replace("angle_at_center_deg = 0.0", "angle_at_center_deg = 7.5");
        let flipped = Arm::from_toml_str(&text, "flipped.toml").expect("a valid arm");
        for arm in [&nominal, &flipped] {
            for joint in Joint::ALL {
                let (lo, hi) = arm.limits(joint);
                let j = &arm.joints[joint.index()];
                let tick_rad = (j.angle(1.0) - j.angle(0.0)).abs();
                for k in 1..20 {
                    let deg = (lo + (hi - lo) * f64::from(k) / 20.0).to_degrees() + 0.37;
                    for (name, model) in [("min", Bound::Min), ("max", Bound::Max)] {
                        let text = format!("{}.{name}={deg}", joint.servo().name());
                        let Ok(c) = LimitChange::parse(arm, &text, true) else {
                            continue;
                        };
                        assert_eq!(c.model_bound(arm), model, "{text}");
                        let Ok(changed) = with_limits(arm, &[c]) else {
                            continue; // past the other bound or the centre
                        };
                        let (lo2, hi2) = changed.limits(joint);
                        let want = deg.to_radians();
                        let (got, inside) = match model {
                            Bound::Min => (lo2, lo2 - want),
                            Bound::Max => (hi2, want - hi2),
                        };
                        assert!(
                            (-1e-9..tick_rad + 1e-9).contains(&inside),
                            "{text}: model {name} {:.4}° for {deg:.4}°",
                            got.to_degrees()
                        );
                        assert!(
                            c.describe(arm).contains(&format!("model {name} ")),
                            "{}",
                            c.describe(arm)
                        );
                    }
                }
            }
        }
        // The example of `limits --help`, and a real tightening of the shoulder.
        let elbow = LimitChange::parse(&nominal, "elbow.max=45", true).expect("parses");
        assert_eq!(elbow.bound, Bound::Min);
        assert!(with_limits(&nominal, &[elbow]).is_ok());
        let json = elbow.to_json(&nominal);
        assert_eq!(json["bound"], "max");
        assert_eq!(json["servo_bound"], "min");
        assert_eq!(json["asked_deg"], 45.0);
        let shoulder = LimitChange::parse(&nominal, "shoulder.min=-60", true).expect("parses");
        assert!(with_limits(&nominal, &[shoulder]).is_ok());
    }
}
