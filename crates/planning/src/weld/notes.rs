//! What a weld plan does otherwise than its job asks, in words: the travel speed the
//! joints cannot keep, a tolerance the ticks cannot hold, a cone they cannot keep, approaches and retreats
//! shortened, branch flips and the points left out.

use std::fmt;

use super::job::WeldJob;
use super::plan::{Shortened, Unreachable, WeldPlan};

/// One thing a plan does otherwise than its job asks.
#[derive(Debug, Clone, PartialEq)]
pub enum Note<'a> {
    /// Over some window the wire tip advances slower or faster than the travel speed
    /// asked, by more than the verdict's margin.
    Slowed {
        /// The slowest over a window \[m/s\].
        slowest_m_s: f64,
        /// The fastest over a window \[m/s\].
        fastest_m_s: f64,
        /// The travel speed asked \[m/s\].
        asked_m_s: f64,
    },
    /// The path leaves the tolerance somewhere.
    OffSeam {
        /// The path's largest distance from the seam \[m\].
        worst_m: f64,
        /// The search's least error over the widest pass \[m\].
        best_tube_m: f64,
        /// Whether that error is proved the least any chain has, as a tip distance (a
        /// cone kept, the pass in one piece); else it is the tip distance plus the wire's
        /// weighed angle, or pieces chained one after another.
        proved: bool,
        /// The job's tolerance \[m\].
        tolerance_m: f64,
    },
    /// No chain of ticks keeps the wire inside the cone on a pass: its wire angle was
    /// weighed instead.
    ConeLeft {
        /// The pass (from 1).
        pass: usize,
        /// The largest wire angle from the torch direction \[rad\].
        worst_rad: f64,
        /// The job's cone \[rad\].
        cone_rad: f64,
    },
    /// An approach or retreat shortened, with the length the job asks \[m\].
    Shortened(&'a Shortened, f64),
    /// No continuous branch reaches a seam point: the arm retreats, flips and approaches
    /// again (the point's index and arc length \[m\]).
    Flip(usize, f64),
    /// A point left out (`skip_unreachable`).
    Skipped(&'a Unreachable),
}

impl WeldPlan {
    /// Everything this plan does otherwise than `job` asks, in this order: the travel
    /// speed, the tolerance between keyframes, then each shortened approach or retreat,
    /// each flip and each point left out.
    pub fn notes<'a>(&'a self, job: &WeldJob) -> Vec<Note<'a>> {
        let mut notes = Vec::new();
        let t = &self.verdict.travel;
        if !t.within_margin {
            notes.push(Note::Slowed {
                slowest_m_s: t.min_m_s,
                fastest_m_s: t.max_m_s,
                asked_m_s: job.travel_speed_m_s,
            });
        }
        if !self.verdict.meets_tolerance {
            let proved = job.cone_rad > 0.0
                && self
                    .path
                    .passes
                    .iter()
                    .all(|p| p.cone_kept && p.pieces == 1);
            notes.push(Note::OffSeam {
                worst_m: self.verdict.worst_between_m,
                best_tube_m: self.path.best_tube_m,
                proved,
                tolerance_m: job.tolerance_m,
            });
        }
        for p in self.path.passes.iter().filter(|p| !p.cone_kept) {
            notes.push(Note::ConeLeft {
                pass: p.pass,
                worst_rad: self
                    .path
                    .states
                    .iter()
                    .filter(|s| s.pass == p.pass)
                    .map(|s| s.wire_rad)
                    .fold(0.0, f64::max),
                cone_rad: job.cone_rad,
            });
        }
        notes.extend(
            self.shortened
                .iter()
                .map(|s| Note::Shortened(s, job.approach_m)),
        );
        notes.extend(
            self.flips
                .iter()
                .map(|&i| Note::Flip(i, self.points[i].s_m)),
        );
        notes.extend(self.skipped.iter().map(Note::Skipped));
        notes
    }
}

impl fmt::Display for Note<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Note::Slowed {
                slowest_m_s,
                fastest_m_s,
                asked_m_s,
            } => write!(
                f,
                "warning: travel speed: over {:.0} s windows the tip advances at {:.2} to {:.2} mm/s (asked {:.2} mm/s ± {:.0} %)",
                super::verdict::TRAVEL_WINDOW_S,
                slowest_m_s * 1e3,
                fastest_m_s * 1e3,
                asked_m_s * 1e3,
                super::verdict::TRAVEL_SPEED_MARGIN * 100.0
            ),
            Note::OffSeam {
                worst_m,
                best_tube_m,
                proved: true,
                tolerance_m,
            } => write!(
                f,
                "warning: the ticks allow no path within the {:.3} mm tolerance: the best chain of one-tick steps keeps the wire tip within {:.3} mm of the seam (this one: {:.3} mm)",
                tolerance_m * 1e3,
                best_tube_m * 1e3,
                worst_m * 1e3
            ),
            Note::OffSeam {
                worst_m,
                best_tube_m,
                proved: false,
                tolerance_m,
            } => write!(
                f,
                "warning: the path leaves the {:.3} mm tolerance, by up to {:.3} mm off the seam; the search's least error is {:.3} mm, the tip distance plus the wire's weighed angle or over pieces chained one after another, not proved the least a chain of ticks allows",
                tolerance_m * 1e3,
                worst_m * 1e3,
                best_tube_m * 1e3
            ),
            Note::ConeLeft {
                pass,
                worst_rad,
                cone_rad,
            } => write!(
                f,
                "warning: no chain of one-tick steps keeps the wire inside the {:.1}° cone on pass {pass}: its angle was weighed instead (worst {:.2}°)",
                cone_rad.to_degrees(),
                worst_rad.to_degrees()
            ),
            Note::Shortened(s, asked_m) => write!(
                f,
                "{} of pass {} shortened to {:.1} mm: {:.1} mm along the torch axis is out of reach",
                s.what,
                s.pass,
                s.length_m * 1e3,
                asked_m * 1e3
            ),
            Note::Flip(i, s_m) => write!(
                f,
                "flip: no continuous branch reaches seam point {i} (s = {:.1} mm); the arm retreats, changes branch and approaches again",
                s_m * 1e3
            ),
            Note::Skipped(u) => write!(
                f,
                "skipped: point at s = {:.1} mm ({:.4}, {:.4}, {:.4}): {}",
                u.s_m * 1e3,
                u.tip[0],
                u.tip[1],
                u.tip[2],
                u.reason
            ),
        }
    }
}
