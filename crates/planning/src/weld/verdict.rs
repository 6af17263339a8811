//! The weld's verdict, measured on what the arm executes.
//!
//! Every commanded state between two consecutive seam keyframes
//! ([`program::commanded_states`], the model of intermediate commands), the keyframes
//! included, by FK of its ticks: the wire tip's distance from the seam curve, and the
//! wire's angle from the torch direction at the nearest seam point. The travel speed:
//! the nearest seam point's advance over the keyframes' times, over each pass and over
//! every window of [`TRAVEL_WINDOW_S`]. The weld meets its job when the tip stays within
//! the tolerance, the wire inside the cone (with one), and the speed within
//! [`TRAVEL_SPEED_MARGIN`] of the job's.

use std::fmt;

use arm::{Arm, JointAngles, Ticks};
use program::{Program, commanded_states};

use super::job::WeldJob;
use super::pose::wire_of;

/// The window over which the travel speed is measured \[s\] (20 mm at the default
/// 5 mm/s, several steps of the ticks).
pub const TRAVEL_WINDOW_S: f64 = 4.0;

/// How far the travel speed may differ from the job's (a fraction).
pub const TRAVEL_SPEED_MARGIN: f64 = 0.25;

/// A tick vector measured against the seam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Arc length of the nearest seam point \[m\].
    pub s_m: f64,
    /// The wire tip's distance from the seam \[m\].
    pub distance_m: f64,
    /// The wire's angle from the torch direction at the nearest seam point \[rad\].
    pub wire_rad: f64,
}

/// How far ahead of the furthest point a pass has reached the nearest point of its next
/// state is looked for \[m\]: the states of a pass follow the seam, so a seam that closes
/// or folds on itself is followed round, not jumped across.
pub const FOLLOW_WINDOW_M: f64 = 0.01;

/// `ticks` against `job`'s seam, by FK of their angles: the distance from the whole seam;
/// the arc length of the nearest point from the furthest point the pass has reached
/// (`furthest`), back by as much as a path may fall behind it
/// ([`super::lattice::FALL_BACK_M`] on its grid) and ahead by [`FOLLOW_WINDOW_M`]; or, for
/// a pass's first state, anywhere (the lowest where the seam passes within a millimetre
/// of the nearest twice).
pub fn measure(arm: &Arm, job: &WeldJob, ticks: &Ticks, furthest: Option<f64>) -> Measured {
    let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(f64::from(ticks[j])));
    let (tip, wire) = wire_of(arm, &q, job.stick_out_m);
    let len = job.seam.length();
    let (s_all, distance_m) = job.seam.nearest_between(&tip, 0.0, len);
    let s_m = match furthest {
        Some(m) => {
            let back = super::lattice::FALL_BACK_M + super::lattice::PROGRESS_GRID_M;
            job.seam
                .nearest_between(&tip, m - back, m + FOLLOW_WINDOW_M)
                .0
        }
        None => {
            let (s_lo, d_lo) = job.seam.nearest_between(&tip, 0.0, 0.5 * len);
            if d_lo <= distance_m + 1e-3 {
                s_lo
            } else {
                s_all
            }
        }
    };
    let torch = job.torch_at(s_m).into_inner();
    Measured {
        s_m,
        distance_m,
        wire_rad: wire.cross(&torch).norm().atan2(wire.dot(&torch)),
    }
}

/// The travel speed reached along the seam \[m/s\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Travel {
    /// The job's travel speed.
    pub asked_m_s: f64,
    /// Over each pass, first seam keyframe to last: the slowest pass.
    pub mean_m_s: f64,
    /// The slowest over any window of [`TRAVEL_WINDOW_S`] (the mean where a pass is
    /// shorter).
    pub min_m_s: f64,
    /// The fastest over any such window.
    pub max_m_s: f64,
    /// Every window within [`TRAVEL_SPEED_MARGIN`] of the job's speed.
    pub within_margin: bool,
}

/// The weld against its job. Lengths \[m\], angles \[rad\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// The job's tolerance on the wire tip.
    pub tolerance_m: f64,
    /// The job's cone (0: none).
    pub cone_rad: f64,
    /// Seam keyframes.
    pub points: usize,
    /// Seam keyframes whose wire tip is farther than the tolerance from the seam.
    pub points_over_tolerance: usize,
    /// The largest of those distances, over every seam keyframe.
    pub worst_at_points_m: f64,
    /// Motions between consecutive seam keyframes.
    pub segments: usize,
    /// Motions with a commanded state whose wire tip is farther than the tolerance from
    /// the seam.
    pub segments_over_tolerance: usize,
    /// The largest distance of a commanded state's wire tip from the seam.
    pub worst_between_m: f64,
    /// The root mean square of those distances over the commanded states.
    pub rms_m: f64,
    /// Commanded states measured.
    pub states: usize,
    /// The largest angle of a commanded state's wire from the torch direction.
    pub worst_wire_rad: f64,
    /// Commanded states whose wire leaves the cone (0 without one).
    pub states_outside_cone: usize,
    /// The travel speed reached.
    pub travel: Travel,
    /// The tip within the tolerance at every commanded state.
    pub meets_tolerance: bool,
    /// Within the tolerance, inside the cone and at the travel speed.
    pub meets_job: bool,
}

/// The seam point's index of a keyframe labelled `seam N`.
pub(crate) fn seam_index(label: &str) -> Option<usize> {
    label
        .strip_prefix("seam ")
        .and_then(|n| n.parse::<usize>().ok())
}

/// The verdict of `program` (as written, in ticks) on `job` for `arm`.
pub fn verdict(arm: &Arm, job: &WeldJob, program: &Program) -> Verdict {
    let tolerance_m = job.tolerance_m;
    let k = &program.keyframes;
    let (mut segments, mut over, mut worst, mut states, mut sum2) = (0, 0, 0.0_f64, 0, 0.0);
    let (mut worst_wire, mut outside) = (0.0_f64, 0);
    let mut note = |m: &Measured| {
        sum2 += m.distance_m * m.distance_m;
        states += 1;
        worst_wire = worst_wire.max(m.wire_rad);
        outside += usize::from(job.cone_rad > 0.0 && m.wire_rad > job.cone_rad + 1e-12);
        m.distance_m
    };
    let mut at_points = Vec::new();
    // Each pass's seam keyframes: (time, arc length).
    let mut passes: Vec<Vec<(f64, f64)>> = Vec::new();
    for (i, kf) in k.iter().enumerate() {
        if seam_index(&kf.label).is_none() {
            continue;
        }
        let continues = i > 0 && seam_index(&k[i - 1].label).is_some();
        let after = passes
            .last()
            .map(|p| p.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max));
        let m = measure(arm, job, &kf.ticks, after.filter(|_| continues));
        at_points.push(m.distance_m);
        match passes.last_mut() {
            Some(p) if continues => p.push((kf.time_s, m.s_m)),
            _ => passes.push(vec![(kf.time_s, m.s_m)]),
        }
        if !continues {
            let d = note(&m);
            worst = worst.max(d);
            continue;
        }
        // The states after the previous keyframe, this one included.
        segments += 1;
        let mut here: f64 = 0.0;
        for s in commanded_states(&k[i - 1].ticks, &kf.ticks).iter().skip(1) {
            here = here.max(note(&measure(arm, job, s, after)));
        }
        over += usize::from(here > tolerance_m);
        worst = worst.max(here);
    }
    let points_over = at_points.iter().filter(|&&e| e > tolerance_m).count();
    let worst_at = at_points.iter().copied().fold(0.0, f64::max);
    let travel = travel(job, &passes);
    let meets_tolerance = points_over == 0 && over == 0 && worst <= tolerance_m;
    Verdict {
        tolerance_m,
        cone_rad: job.cone_rad,
        points: at_points.len(),
        points_over_tolerance: points_over,
        worst_at_points_m: worst_at,
        segments,
        segments_over_tolerance: over,
        worst_between_m: worst,
        rms_m: if states == 0 {
            0.0
        } else {
            (sum2 / states as f64).sqrt()
        },
        states,
        worst_wire_rad: worst_wire,
        states_outside_cone: outside,
        travel,
        meets_tolerance,
        meets_job: meets_tolerance && outside == 0 && travel.within_margin,
    }
}

/// The travel speed over each pass's (time, arc length) keyframes.
fn travel(job: &WeldJob, passes: &[Vec<(f64, f64)>]) -> Travel {
    let v = job.travel_speed_m_s;
    let (mut mean, mut min, mut max) = (f64::INFINITY, f64::INFINITY, 0.0_f64);
    for p in passes {
        let (Some(a), Some(b)) = (p.first(), p.last()) else {
            continue;
        };
        if b.0 <= a.0 {
            continue;
        }
        let pass_mean = (b.1 - a.1) / (b.0 - a.0);
        mean = mean.min(pass_mean);
        let mut windows = 0;
        for (i, x) in p.iter().enumerate() {
            if let Some(y) = p[i..].iter().find(|y| y.0 - x.0 >= TRAVEL_WINDOW_S) {
                let w = (y.1 - x.1) / (y.0 - x.0);
                min = min.min(w);
                max = max.max(w);
                windows += 1;
            }
        }
        if windows == 0 {
            min = min.min(pass_mean);
            max = max.max(pass_mean);
        }
    }
    if !mean.is_finite() {
        (mean, min, max) = (0.0, 0.0, 0.0);
    }
    let within = |x: f64| (x - v).abs() <= TRAVEL_SPEED_MARGIN * v;
    Travel {
        asked_m_s: v,
        mean_m_s: mean,
        min_m_s: min,
        max_m_s: max,
        within_margin: passes.iter().all(|p| p.len() < 2) || (within(min) && within(max)),
    }
}

impl Verdict {
    /// One line on the travel speed.
    pub fn travel_words(&self) -> String {
        let t = &self.travel;
        format!(
            "travel speed {:.2} mm/s over the seam ({:.2}–{:.2} mm/s over {TRAVEL_WINDOW_S:.0} s windows; {:.2} mm/s asked, {})",
            t.mean_m_s * 1e3,
            t.min_m_s * 1e3,
            t.max_m_s * 1e3,
            t.asked_m_s * 1e3,
            if t.within_margin {
                format!("within {:.0} %", TRAVEL_SPEED_MARGIN * 100.0)
            } else {
                format!("NOT within {:.0} %", TRAVEL_SPEED_MARGIN * 100.0)
            }
        )
    }
}

impl fmt::Display for Verdict {
    /// One line: `verdict: …`, whether the tolerance is met at every commanded state,
    /// and the cone.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tol = self.tolerance_m * 1e3;
        let cone = if self.cone_rad > 0.0 {
            if self.states_outside_cone == 0 {
                format!(
                    "; the wire inside the {:.1}° cone (worst {:.2}°)",
                    self.cone_rad.to_degrees(),
                    self.worst_wire_rad.to_degrees()
                )
            } else {
                format!(
                    "; the wire OUTSIDE the {:.1}° cone at {} states (worst {:.2}°)",
                    self.cone_rad.to_degrees(),
                    self.states_outside_cone,
                    self.worst_wire_rad.to_degrees()
                )
            }
        } else {
            String::new()
        };
        if self.meets_tolerance {
            write!(
                f,
                "verdict: within the {tol:.3} mm tolerance at all {} commanded states of the seam (worst {:.3} mm, RMS {:.3} mm){cone}",
                self.states,
                self.worst_between_m * 1e3,
                self.rms_m * 1e3
            )
        } else {
            write!(
                f,
                "verdict: NOT within the {tol:.3} mm tolerance: the wire tip is farther on {} of {} motions between seam keyframes (worst {:.3} mm off the seam, RMS {:.3} mm){cone}",
                self.segments_over_tolerance,
                self.segments,
                self.worst_between_m * 1e3,
                self.rms_m * 1e3
            )
        }
    }
}
