//! The arm description: name, geometry, calibration, speeds. Immutable once built and
//! shareable across threads (per-call scratch data lives with the caller).

mod parse;
mod provenance;
mod render;

pub use provenance::FitProvenance;

use crate::calibration::{GripperCalibration, JointCalibration, ServoCalibration};
use crate::error::DescriptionError;
use crate::joint::{JOINT_COUNT, Joint, JointAngles, SERVO_COUNT, Servo, Ticks};

/// The nominal Pioneer Arm description, as `pioneer-arm describe` prints it.
pub const NOMINAL_TOML: &str = include_str!("nominal.toml");

/// What is wrong with an arm's name, if anything: it goes into every program's metadata,
/// on one line.
pub(crate) fn name_problem(name: &str) -> Option<crate::error::DescriptionErrorKind> {
    use crate::error::DescriptionErrorKind as Kind;
    if name.trim().is_empty() {
        Some(Kind::EmptyName)
    } else if name.chars().any(char::is_control) {
        Some(Kind::BadName(
            "must be one line without control characters (a newline, a tab)",
        ))
    } else if name.chars().count() > 200 {
        Some(Kind::BadName("must be at most 200 characters"))
    } else {
        None
    }
}

/// Link geometry \[m\] (docs/conventions.md "Geometry"; the paper's Fig. 8 symbols).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// r_SK1: shoulder axis, forward of the yaw axis \[m\].
    pub r_sk1: f64,
    /// h_SK1: shoulder axis height above the mounting plane \[m\].
    pub h_sk1: f64,
    /// l_ČL1: shoulder → elbow \[m\].
    pub l_cl1: f64,
    /// l_ČL2: elbow → wrist roll joint \[m\].
    pub l_cl2: f64,
    /// l_ČL3: wrist roll joint → wrist pitch joint \[m\].
    pub l_cl3: f64,
    /// l_ČL4: wrist pitch joint → gripper base \[m\].
    pub l_cl4: f64,
    /// l_PR: gripper base → tool point between the fingertips \[m\].
    pub l_pr: f64,
}

impl Geometry {
    /// Elbow → wrist pitch joint, l_ČL2 + l_ČL3 \[m\].
    pub fn forearm(&self) -> f64 {
        self.l_cl2 + self.l_cl3
    }

    /// Wrist pitch joint → tool point, l_ČL4 + l_PR \[m\].
    pub fn hand(&self) -> f64 {
        self.l_cl4 + self.l_pr
    }
}

/// A complete, validated arm description.
///
/// The joint limits are derived once, in [`Arm::new`]: after changing a calibration
/// field, build a new `Arm` with `Arm::new` so that they follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// A human-readable name (goes into program metadata).
    pub name: String,
    /// Link geometry.
    pub geometry: Geometry,
    /// Calibration of servos 1–5 in joint order.
    pub joints: [JointCalibration; JOINT_COUNT],
    /// Calibration of servo 6.
    pub gripper: GripperCalibration,
    /// Joint limits as model angles `(lowest, highest)` \[rad\], derived from the ticks.
    limits: [(f64, f64); JOINT_COUNT],
    /// Where a description fitted to measured poses came from (`None` otherwise).
    pub fit: Option<FitProvenance>,
}

impl Arm {
    /// Builds an arm from parts, deriving the joint limits.
    pub fn new(
        name: String,
        geometry: Geometry,
        joints: [JointCalibration; JOINT_COUNT],
        gripper: GripperCalibration,
    ) -> Arm {
        let limits = joints.map(|j| j.limits());
        Arm {
            name,
            geometry,
            joints,
            gripper,
            limits,
            fit: None,
        }
    }

    /// The same arm with the provenance of a fit attached (its standard errors put in
    /// the order of the description's keys, as files hold them).
    pub fn with_fit(mut self, mut fit: FitProvenance) -> Arm {
        let keys = provenance::fitted_keys();
        fit.standard_errors
            .sort_by_key(|(k, _)| keys.iter().position(|x| x == k).unwrap_or(usize::MAX));
        self.fit = Some(fit);
        self
    }

    /// The nominal Pioneer Arm (the embedded description).
    pub fn nominal() -> Arm {
        match Arm::from_toml_str(NOMINAL_TOML, "<embedded>") {
            Ok(arm) => arm,
            // The embedded text is checked by the crate's tests; reaching this is a
            // build defect, not a user error.
            Err(e) => panic!("embedded nominal arm description is invalid: {e}"),
        }
    }

    /// Parses and validates a description. `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Arm, DescriptionError> {
        parse::parse(text, file)
    }

    /// The description as commented TOML that [`Arm::from_toml_str`] reads back
    /// to an equal `Arm`.
    pub fn to_toml(&self) -> String {
        render::render(self)
    }

    /// Every value of the description but its name, as `(dotted.key, value)` sorted by
    /// key (`geometry.l_cl1`, `servo.base.sign`, …), the values as TOML writes them. Two descriptions differ exactly where these do (and
    /// in the name).
    pub fn fields(&self) -> Vec<(String, String)> {
        fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<(String, String)>) {
            for (key, value) in table {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                match value {
                    toml::Value::Table(t) => walk(&path, t, out),
                    v => out.push((path, v.to_string())),
                }
            }
        }
        let mut out = Vec::new();
        // The rendered text is the crate's own and reads back (its tests check it).
        if let Ok(table) = self.to_toml().parse::<toml::Table>() {
            walk("", &table, &mut out);
        }
        out.retain(|(k, _)| k != "name");
        out
    }

    /// Joint limits `(lowest, highest)` \[rad\] of one joint.
    pub fn limits(&self, joint: Joint) -> (f64, f64) {
        self.limits[joint.index()]
    }

    /// Joint limits of all joints \[rad\].
    pub fn all_limits(&self) -> &[(f64, f64); JOINT_COUNT] {
        &self.limits
    }

    /// The calibration of one servo (a joint's, or the gripper's).
    pub fn servo(&self, servo: Servo) -> ServoCalibration {
        match servo.joint() {
            Some(j) => self.joints[j.index()].servo,
            None => self.gripper.servo,
        }
    }

    /// The calibrations of servos 1–6, in order.
    pub fn servos(&self) -> [ServoCalibration; SERVO_COUNT] {
        Servo::ALL.map(|s| self.servo(s))
    }

    /// The home ticks of servos 1–6.
    pub fn home_ticks(&self) -> Ticks {
        Servo::ALL.map(|s| self.servo(s).home)
    }

    /// Model angles of the servos' home ticks \[rad\].
    pub fn home_angles(&self) -> JointAngles {
        self.joints.map(|j| j.angle(f64::from(j.servo.home)))
    }

    /// Model angles \[rad\] of ticks of servos 1–5.
    pub fn angles_from_ticks(&self, ticks: &[u8; JOINT_COUNT]) -> JointAngles {
        std::array::from_fn(|i| self.joints[i].angle(f64::from(ticks[i])))
    }

    /// Whether every angle lies inside its joint's limits (with `tol` \[rad\] of slack).
    pub fn within_limits(&self, q: &JointAngles, tol: f64) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(&a, &(lo, hi))| a >= lo - tol && a <= hi + tol)
    }
}
