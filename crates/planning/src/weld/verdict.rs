//! The weld's verdict against its job's tolerance, measured on what the arm executes.
//!
//! At each seam keyframe: the wire tip of the written ticks, from its seam point. Between
//! two consecutive seam keyframes: every commanded state the servos pass through
//! ([`program::commanded_states`]: each servo linear in ticks, rounded to the nearest
//! tick), its wire tip from the seam curve. The job meets its tolerance when both stay
//! within it everywhere.

use std::fmt;

use arm::{Arm, JointAngles};
use program::{Program, commanded_states};

use super::job::WeldJob;
use super::pose::wire_of;

/// The weld against its tolerance. Lengths \[m\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// The job's tolerance on the wire tip.
    pub tolerance_m: f64,
    /// Seam keyframes (seam points welded).
    pub points: usize,
    /// Seam keyframes whose wire tip is farther than the tolerance from its seam point.
    pub points_over_tolerance: usize,
    /// The largest of those distances, over every seam keyframe.
    pub worst_at_points_m: f64,
    /// Motions between consecutive seam keyframes.
    pub segments: usize,
    /// Motions with a commanded state whose wire tip is farther than the tolerance from
    /// the seam.
    pub segments_over_tolerance: usize,
    /// The largest distance of a commanded state's wire tip from the seam, between seam
    /// keyframes.
    pub worst_between_m: f64,
    /// Commanded states measured between seam keyframes.
    pub states: usize,
    /// Within the tolerance at every seam keyframe and every commanded state between.
    pub meets_tolerance: bool,
}

/// The seam point's index of a keyframe labelled `seam N`.
fn seam_index(label: &str) -> Option<usize> {
    label
        .strip_prefix("seam ")
        .and_then(|n| n.parse::<usize>().ok())
}

/// The verdict of `program` (as written, in ticks) on `job` for `arm`; `at_points_m`
/// gives each seam keyframe's tip distance from its seam point, in keyframe order.
pub fn verdict(arm: &Arm, job: &WeldJob, program: &Program, at_points_m: &[f64]) -> Verdict {
    let tolerance_m = job.tolerance_m;
    let tip = |t: &arm::Ticks| {
        let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(f64::from(t[j])));
        wire_of(arm, &q, job.stick_out_m).0
    };
    let (mut segments, mut over, mut worst, mut states) = (0, 0, 0.0_f64, 0);
    for w in program.keyframes.windows(2) {
        let (Some(a), Some(b)) = (seam_index(&w[0].label), seam_index(&w[1].label)) else {
            continue;
        };
        if b != a + 1 {
            continue;
        }
        segments += 1;
        let mut here: f64 = 0.0;
        for s in commanded_states(&w[0].ticks, &w[1].ticks) {
            here = here.max(job.seam.distance_between(&tip(&s), 0.0, job.seam.length()));
            states += 1;
        }
        over += usize::from(here > tolerance_m);
        worst = worst.max(here);
    }
    let points_over = at_points_m.iter().filter(|&&e| e > tolerance_m).count();
    let worst_at = at_points_m.iter().copied().fold(0.0, f64::max);
    Verdict {
        tolerance_m,
        points: at_points_m.len(),
        points_over_tolerance: points_over,
        worst_at_points_m: worst_at,
        segments,
        segments_over_tolerance: over,
        worst_between_m: worst,
        states,
        meets_tolerance: points_over == 0 && over == 0,
    }
}

impl fmt::Display for Verdict {
    /// One line: `verdict: …`, whether the tolerance is met, at the seam keyframes and
    /// between them.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tol = self.tolerance_m * 1e3;
        if self.meets_tolerance {
            write!(
                f,
                "verdict: within the {tol:.3} mm tolerance: the wire tip at all {} seam keyframes (worst {:.3} mm) and at every commanded state between them (worst {:.3} mm)",
                self.points,
                self.worst_at_points_m * 1e3,
                self.worst_between_m * 1e3
            )
        } else {
            write!(
                f,
                "verdict: NOT within the {tol:.3} mm tolerance: the wire tip is farther at {} of {} seam keyframes (worst {:.3} mm) and between keyframes on {} of {} motions (worst {:.3} mm off the seam)",
                self.points_over_tolerance,
                self.points,
                self.worst_at_points_m * 1e3,
                self.segments_over_tolerance,
                self.segments,
                self.worst_between_m * 1e3
            )
        }
    }
}
