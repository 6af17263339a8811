//! What a weld plan does otherwise than its job asks, in words: the travel speed the
//! joints cannot keep, a tolerance densification could not hold, approaches and retreats
//! shortened, branch flips and the points left out.

use std::fmt;

use super::job::WeldJob;
use super::plan::{Shortened, Unreachable, WeldPlan};

/// One thing a plan does otherwise than its job asks.
#[derive(Debug, Clone, PartialEq)]
pub enum Note<'a> {
    /// The joints' speed limits slow the wire tip below the travel speed asked.
    Slowed {
        /// The slowest tip speed along the seam \[m/s\].
        slowest_m_s: f64,
        /// The travel speed asked \[m/s\].
        asked_m_s: f64,
    },
    /// After every densification round the tip still leaves the seam between keyframes
    /// by more than the tolerance.
    OffSeam {
        /// Densification rounds made.
        rounds: usize,
        /// The largest distance from the seam between keyframes \[m\].
        error_m: f64,
        /// The job's tolerance \[m\].
        tolerance_m: f64,
    },
    /// An approach or retreat shortened, with the length the job asks \[m\].
    Shortened(&'a Shortened, f64),
    /// No continuous branch reaches a seam point: the arm retreats, flips and approaches
    /// again (the point's index and arc length \[m\]).
    Flip(usize, f64),
    /// A point left out (`skip_unreachable`).
    Skipped(&'a Unreachable),
}

/// The tip is slowed when it falls this far below the travel speed asked (rounding of
/// the keyframes' whole milliseconds aside).
const SLOWED: f64 = 0.999;

impl WeldPlan {
    /// Everything this plan does otherwise than `job` asks, in this order: the travel
    /// speed, the tolerance between keyframes, then each shortened approach or retreat,
    /// each flip and each point left out.
    pub fn notes<'a>(&'a self, job: &WeldJob) -> Vec<Note<'a>> {
        let mut notes = Vec::new();
        if self.slowest_travel_m_s < job.travel_speed_m_s * SLOWED {
            notes.push(Note::Slowed {
                slowest_m_s: self.slowest_travel_m_s,
                asked_m_s: job.travel_speed_m_s,
            });
        }
        if self.max_interpolation_error_m > job.tolerance_m {
            notes.push(Note::OffSeam {
                rounds: self.rounds,
                error_m: self.max_interpolation_error_m,
                tolerance_m: job.tolerance_m,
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
                asked_m_s,
            } => write!(
                f,
                "travel speed: the joints' speed limits slow the tip to {:.2} mm/s in places (asked {:.2} mm/s)",
                slowest_m_s * 1e3,
                asked_m_s * 1e3
            ),
            Note::OffSeam {
                rounds,
                error_m,
                tolerance_m,
            } => write!(
                f,
                "warning: after {rounds} densification rounds the wire tip still leaves the seam by {:.3} mm between keyframes (tolerance {:.3} mm)",
                error_m * 1e3,
                tolerance_m * 1e3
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
