//! Whether a chain arm (a pitch–roll wrist, the SO-101) reaches a point: with any
//! orientation, with a given approach, or with the gripper pointing down. The answer
//! behind `reach --point` for such an arm.
//!
//! Every answer is decided by the closed-form IK ([`ChainArm::ik_into`]) and a witness
//! configuration: inside every joint limit and, by default, with every joint origin and
//! the tool point above the desk (z ≥ 0 of the base frame), as the workspace map decides
//! its cells. What is free is searched on a grid:
//!
//! - **any orientation**: the approach's pitch every [`PITCH_STEP_DEG`]° over the whole
//!   turn, the roll at 0 and ±90° (the roll moves the tool point only by the hand's 7.9 mm
//!   offset from the roll axis, on the SO-101);
//! - **an approach**: the direction projected onto the arm's plane, reached only where it
//!   lies in that plane (within [`IN_PLANE_TOL_RAD`]: a pitch–roll wrist cannot aim across
//!   it), the roll at 0 and ±90°;
//! - **the gripper down**: the approach straight down, the roll every 15°.
//!
//! A point reached only between the grid's pitches (within a quarter degree of the
//! boundary of the pitches that reach it) is reported not reached; the answer never says
//! reached without a configuration that FK confirms.

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainArm, ChainIkSolutions};
use nalgebra::{UnitVector3, Vector3};
use serde::Serialize;

/// The step of the pitch sweep for a point with any orientation \[deg\].
pub const PITCH_STEP_DEG: f64 = 0.25;
/// How far an approach may lie from the arm's plane \[rad\].
pub const IN_PLANE_TOL_RAD: f64 = 1e-3;
/// The largest |FK(witness) − point| accepted \[m\].
const WITNESS_TOL_M: f64 = 1e-9;

/// What the tool's orientation must be at the point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainOrientation {
    /// Any orientation.
    Any,
    /// This approach direction (base frame).
    Approach(UnitVector3<f64>),
    /// The gripper pointing straight down.
    GripperDown,
}

/// A configuration that reaches the point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainWitness {
    /// The joint angles \[rad\] (URDF joint positions).
    pub q_rad: [f64; CHAIN_JOINTS],
    /// The nearest ticks of each joint's servo.
    pub ticks: [u16; CHAIN_JOINTS],
    /// The approach's pitch, the Pioneer's convention (0 down, 90° horizontal away from
    /// the pan axis) \[rad\].
    pub pitch_rad: f64,
    /// The roll joint's angle asked for \[rad\].
    pub roll_rad: f64,
    /// |FK(q) − point| \[m\].
    pub residual_m: f64,
    /// |FK(ticks) − point| \[m\]: where the nearest ticks put the tool point.
    pub tick_error_m: f64,
    /// The accuracy at the servos there \[m\] ([`ChainArm::tick_error_bound_m`]).
    pub accuracy_m: f64,
}

/// The answer for one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainReach {
    /// The point \[m\].
    pub point_m: [f64; 3],
    /// What was asked, in words.
    pub asked: String,
    /// Whether joint origins and the tool point had to stay above the desk.
    pub above_desk: bool,
    /// The configuration found, when the point is reached.
    pub witness: Option<ChainWitness>,
    /// Why not, when it is not (the IK's closest miss, or the desk).
    pub why_not: Option<String>,
    /// The IK calls made.
    pub evaluations: usize,
}

impl ChainReach {
    /// Whether the point is reached.
    pub fn reachable(&self) -> bool {
        self.witness.is_some()
    }
}

/// Whether every joint origin and the tool point are at z ≥ 0.
fn above(arm: &ChainArm, q: &[f64; CHAIN_JOINTS]) -> bool {
    let f = arm.frames(q);
    f.joint_points().iter().all(|p| p.z >= 0.0) && f.tool_point().z >= 0.0
}

/// Decides whether `arm` reaches `p` with `orientation` (above the desk when
/// `above_desk`).
pub fn chain_reach(
    arm: &ChainArm,
    p: &Vector3<f64>,
    orientation: ChainOrientation,
    above_desk: bool,
) -> ChainReach {
    let rolls_any = [
        0.0,
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
    ];
    // 0 first, then ±15°, ±30°, … to 180°.
    let down_rolls: Vec<f64> = (0..24)
        .map(|k| f64::from((k + 1) / 2 * if k % 2 == 1 { 1 } else { -1 }) * 15f64.to_radians())
        .collect();
    // (approach target, the Pioneer pitch it is, the roll)
    let tries: Vec<(ApproachTarget, Option<f64>, f64)> = match orientation {
        ChainOrientation::Any => {
            let n = (360.0 / PITCH_STEP_DEG).round() as i32;
            (0..n)
                .flat_map(|k| {
                    // Straight down first, then outward both ways.
                    let j = (k + 1) / 2 * if k % 2 == 1 { 1 } else { -1 };
                    let phi = f64::from(j) * PITCH_STEP_DEG.to_radians();
                    rolls_any.map(move |r| {
                        (
                            ApproachTarget::Pitch(phi - std::f64::consts::FRAC_PI_2),
                            Some(phi),
                            r,
                        )
                    })
                })
                .collect()
        }
        ChainOrientation::Approach(u) => rolls_any
            .iter()
            .map(|&r| (ApproachTarget::Direction(u.into_inner()), None, r))
            .collect(),
        ChainOrientation::GripperDown => down_rolls
            .iter()
            .map(|&r| {
                (
                    ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2),
                    Some(0.0),
                    r,
                )
            })
            .collect(),
    };
    let asked = match orientation {
        ChainOrientation::Any => "any orientation".to_string(),
        ChainOrientation::Approach(u) => {
            format!("the approach ({:.4}, {:.4}, {:.4})", u.x, u.y, u.z)
        }
        ChainOrientation::GripperDown => "the gripper pointing down".to_string(),
    };
    let mut sols = ChainIkSolutions::default();
    let mut evaluations = 0;
    let mut off_plane: Option<f64> = None;
    let mut below_desk = false;
    let mut branches = false;
    for (target, pitch, roll) in tries {
        arm.ik_into(p, target, roll, &mut sols);
        evaluations += 1;
        for s in sols.iter() {
            off_plane = Some(off_plane.map_or(s.off_plane_rad, |o: f64| o.min(s.off_plane_rad)));
        }
        let found = sols.valid().find(|s| {
            let in_plane = s.off_plane_rad <= IN_PLANE_TOL_RAD;
            let clear = !above_desk || above(arm, &s.q);
            below_desk |= in_plane && !clear;
            in_plane && clear
        });
        if let Some(s) = found {
            let (at, _) = arm.tool_point_and_approach(&s.q);
            let residual = (at - p).norm();
            if residual > WITNESS_TOL_M {
                continue;
            }
            let ticks = arm.nearest_ticks(&s.q);
            let (at_ticks, _) = arm.tool_point_and_approach(&arm.angles_from_ticks(&ticks));
            return ChainReach {
                point_m: [p.x, p.y, p.z],
                asked,
                above_desk,
                witness: Some(ChainWitness {
                    q_rad: s.q,
                    ticks,
                    pitch_rad: pitch
                        .unwrap_or_else(|| arm.approach_pitch(&s.q) + std::f64::consts::FRAC_PI_2),
                    roll_rad: roll,
                    residual_m: residual,
                    tick_error_m: (at_ticks - p).norm(),
                    accuracy_m: arm.tick_error_bound_m(&s.q),
                }),
                why_not: None,
                evaluations,
            };
        }
        branches |= !sols.is_empty();
    }
    let why = match (orientation, off_plane) {
        (ChainOrientation::Approach(_), Some(o)) if o > IN_PLANE_TOL_RAD => format!(
            "the approach is {:.2}° out of the arm's vertical plane at the point: a pitch–roll \
             wrist aims only within it",
            o.to_degrees()
        ),
        _ if below_desk => {
            "inside the limits only with a joint or the tool point below the desk".to_string()
        }
        _ if branches => "every configuration that reaches it breaks a joint limit".to_string(),
        _ => "out of the arm's reach".to_string(),
    };
    ChainReach {
        point_m: [p.x, p.y, p.z],
        asked,
        above_desk,
        witness: None,
        why_not: Some(why),
        evaluations,
    }
}
