//! The calibration parameters: a fixed-layout vector θ and its conversion to and from an
//! arm description and a measurement frame.
//!
//! Layout: θ[0..5] the centre ticks of servos 1–5, θ[5..10] their ticks per 90°,
//! θ[10..17] the lengths r_SK1, h_SK1, l_ČL1, l_ČL2, l_ČL3, l_ČL4, l_PR \[m\],
//! θ[17..20] the rotation vector and θ[20..23] the translation \[m\] of `base_T_meas`,
//! the rigid transform from the measurement frame M to the base frame B
//! (p_B = R(ω)·p_M + t).

use std::fmt;

use arm::{Arm, FittedServo, Geometry, JOINT_COUNT, Joint};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Number of calibration parameters.
pub const PARAM_COUNT: usize = 23;

/// Index of the first length parameter.
pub(crate) const LENGTHS: usize = 10;
/// Index of the first frame parameter (rotation vector, then translation).
pub(crate) const FRAME: usize = 17;

/// The geometry keys in parameter order (as in the arm description's `[geometry]`).
pub const LENGTH_KEYS: [&str; 7] = ["r_sk1", "h_sk1", "l_cl1", "l_cl2", "l_cl3", "l_cl4", "l_pr"];

/// One calibration parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Param {
    /// The centre tick of a joint's servo \[ticks\].
    Center(Joint),
    /// A joint servo's ticks per 90° \[ticks\].
    TicksPer90(Joint),
    /// A link length or offset, by index into [`LENGTH_KEYS`] \[m\].
    Length(usize),
    /// A component (x, y, z) of the measurement frame's rotation vector \[rad\].
    FrameRotation(usize),
    /// A component (x, y, z) of the measurement frame's translation \[m\].
    FrameTranslation(usize),
}

impl Param {
    /// Every parameter in layout order.
    pub fn all() -> [Param; PARAM_COUNT] {
        std::array::from_fn(Param::from_index)
    }

    /// The parameter at index `k` of θ (`k < PARAM_COUNT`).
    pub fn from_index(k: usize) -> Param {
        match k {
            0..5 => Param::Center(Joint::ALL[k]),
            5..10 => Param::TicksPer90(Joint::ALL[k - 5]),
            10..17 => Param::Length(k - LENGTHS),
            17..20 => Param::FrameRotation(k - FRAME),
            _ => Param::FrameTranslation((k - FRAME - 3).min(2)),
        }
    }

    /// Index into θ.
    pub fn index(self) -> usize {
        match self {
            Param::Center(j) => j.index(),
            Param::TicksPer90(j) => 5 + j.index(),
            Param::Length(i) => LENGTHS + i,
            Param::FrameRotation(i) => FRAME + i,
            Param::FrameTranslation(i) => FRAME + 3 + i,
        }
    }

    /// Whether this is a parameter of the measurement frame (not of the arm).
    pub fn is_frame(self) -> bool {
        matches!(self, Param::FrameRotation(_) | Param::FrameTranslation(_))
    }

    /// The key of the value in an arm description, for arm parameters.
    pub fn key(self) -> Option<String> {
        match self {
            Param::Center(j) => Some(format!("servo.{j}.center_fitted")),
            Param::TicksPer90(j) => Some(format!("servo.{j}.ticks_per_90_fitted")),
            Param::Length(i) => Some(format!("geometry.{}", LENGTH_KEYS[i])),
            _ => None,
        }
    }

    /// The unit of the parameter's value, as tables show it.
    pub fn unit(self) -> &'static str {
        match self {
            Param::Center(_) | Param::TicksPer90(_) => "ticks",
            Param::Length(_) | Param::FrameTranslation(_) => "mm",
            Param::FrameRotation(_) => "deg",
        }
    }

    /// The factor from the parameter's internal unit (ticks, m, rad) to [`Param::unit`].
    pub fn display_scale(self) -> f64 {
        match self {
            Param::Center(_) | Param::TicksPer90(_) => 1.0,
            Param::Length(_) | Param::FrameTranslation(_) => 1e3,
            Param::FrameRotation(_) => 180.0 / std::f64::consts::PI,
        }
    }

    /// A typical size of a change in the parameter (1 tick, 1 mm, 1 mrad): the unit the
    /// pose planner measures information in.
    pub(crate) fn typical_step(self) -> f64 {
        match self {
            Param::Center(_) | Param::TicksPer90(_) => 1.0,
            Param::Length(_) | Param::FrameTranslation(_) => 1e-3,
            Param::FrameRotation(_) => 1e-3,
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const XYZ: [&str; 3] = ["x", "y", "z"];
        match *self {
            Param::Center(j) => write!(f, "{j}.center"),
            Param::TicksPer90(j) => write!(f, "{j}.ticks_per_90"),
            Param::Length(i) => write!(f, "geometry.{}", LENGTH_KEYS[i]),
            Param::FrameRotation(i) => write!(f, "frame.rotation_{}", XYZ[i]),
            Param::FrameTranslation(i) => write!(f, "frame.translation_{}", XYZ[i]),
        }
    }
}

/// Which groups of parameters a fit may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Groups {
    /// The link lengths and the shoulder offset and height.
    pub geometry: bool,
    /// The measurement frame (otherwise it is the base frame: R = I, t = 0).
    pub frame: bool,
}

impl Groups {
    /// Whether `p` is in a group that is free (centres and scales always are).
    pub fn includes(self, p: Param) -> bool {
        match p {
            Param::Center(_) | Param::TicksPer90(_) => true,
            Param::Length(_) => self.geometry,
            Param::FrameRotation(_) | Param::FrameTranslation(_) => self.frame,
        }
    }
}

/// θ for an arm, with the measurement frame `base_t_meas`.
pub fn from_arm(arm: &Arm, base_t_meas: &Isometry3<f64>) -> [f64; PARAM_COUNT] {
    let mut theta = [0.0; PARAM_COUNT];
    for (k, j) in arm.joints.iter().enumerate() {
        theta[k] = j.center();
        theta[5 + k] = j.ticks_per_90();
    }
    let g = &arm.geometry;
    let lengths = [g.r_sk1, g.h_sk1, g.l_cl1, g.l_cl2, g.l_cl3, g.l_cl4, g.l_pr];
    theta[LENGTHS..FRAME].copy_from_slice(&lengths);
    let w = base_t_meas.rotation.scaled_axis();
    let t = base_t_meas.translation.vector;
    theta[FRAME..FRAME + 3].copy_from_slice(w.as_slice());
    theta[FRAME + 3..].copy_from_slice(t.as_slice());
    theta
}

/// The measurement frame of θ: `base_T_meas`.
pub fn frame(theta: &[f64; PARAM_COUNT]) -> Isometry3<f64> {
    let w = Vector3::new(theta[FRAME], theta[FRAME + 1], theta[FRAME + 2]);
    let t = Vector3::new(theta[FRAME + 3], theta[FRAME + 4], theta[FRAME + 5]);
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(w))
}

/// Why θ cannot be an arm description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A value left its physical range during the fit.
    #[error("the fitted {param} = {value} is outside {range}")]
    OutOfRange {
        /// The parameter.
        param: Param,
        /// Its value (internal unit).
        value: f64,
        /// The range in words.
        range: &'static str,
    },
}

/// The arm `start` with the values of θ: every joint gets its real centre and scale as
/// [`FittedServo`], and the integer `center` and `ticks_per_90` the nearest integers
/// (clamped into the servo's range) for tools that read only those.
pub fn to_arm(start: &Arm, theta: &[f64; PARAM_COUNT]) -> Result<Arm, ParamError> {
    let mut joints = start.joints;
    for (k, j) in joints.iter_mut().enumerate() {
        let (center, t90) = (theta[k], theta[5 + k]);
        if !(center.is_finite() && (0.0..=255.0).contains(&center)) {
            return Err(ParamError::OutOfRange {
                param: Param::Center(Joint::ALL[k]),
                value: center,
                range: "0..255 ticks",
            });
        }
        if !(t90.is_finite() && (1.0..=255.0).contains(&t90)) {
            return Err(ParamError::OutOfRange {
                param: Param::TicksPer90(Joint::ALL[k]),
                value: t90,
                range: "1..255 ticks",
            });
        }
        // Both lie in 0..=255 (checked above), so the casts cannot truncate.
        j.servo.center = (center.round() as u8).clamp(j.servo.min, j.servo.max);
        j.servo.ticks_per_90 = t90.round() as u8;
        j.fitted = Some(FittedServo {
            center,
            ticks_per_90: t90,
        });
    }
    let l: [f64; 7] = std::array::from_fn(|i| theta[LENGTHS + i]);
    for (i, &v) in l.iter().enumerate() {
        // l_cl1 must be positive; the others may be zero (as the description allows).
        let ok = v.is_finite() && if i == 2 { v > 0.0 } else { v >= 0.0 };
        if !ok || l[3] + l[4] <= 0.0 {
            return Err(ParamError::OutOfRange {
                param: Param::Length(i),
                value: v,
                range: "the lengths a description allows (not negative)",
            });
        }
    }
    let geometry = Geometry {
        r_sk1: l[0],
        h_sk1: l[1],
        l_cl1: l[2],
        l_cl2: l[3],
        l_cl3: l[4],
        l_cl4: l[5],
        l_pr: l[6],
    };
    debug_assert_eq!(joints.len(), JOINT_COUNT);
    Ok(Arm::new(
        start.name.clone(),
        geometry,
        joints,
        start.gripper,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_round_trips() {
        for (k, p) in Param::all().iter().enumerate() {
            assert_eq!(p.index(), k, "{p}");
            assert_eq!(Param::from_index(k), *p);
        }
        let arm = Arm::nominal();
        let frame0 = Isometry3::from_parts(
            Translation3::new(0.2, -0.1, 0.05),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.5),
        );
        let theta = from_arm(&arm, &frame0);
        let back = to_arm(&arm, &theta).expect("nominal values are valid");
        assert_eq!(back.geometry, arm.geometry);
        for (a, b) in back.joints.iter().zip(&arm.joints) {
            assert_eq!(a.center(), b.center());
            assert_eq!(a.ticks_per_90(), b.ticks_per_90());
            assert_eq!(a.servo.center, b.servo.center);
        }
        let f = frame(&theta);
        assert!((f.translation.vector - frame0.translation.vector).norm() < 1e-15);
        assert!(f.rotation.angle_to(&frame0.rotation) < 1e-12);
    }

    #[test]
    fn values_outside_a_description_are_refused() {
        let arm = Arm::nominal();
        let base = from_arm(&arm, &Isometry3::identity());
        for (k, bad) in [
            (0, f64::NAN),
            (1, 300.0),
            (6, 0.5),
            (7, f64::INFINITY),
            (12, 0.0),
            (10, -1e-3),
        ] {
            let mut t = base;
            t[k] = bad;
            assert!(to_arm(&arm, &t).is_err(), "θ[{k}] = {bad} accepted");
        }
    }
}
