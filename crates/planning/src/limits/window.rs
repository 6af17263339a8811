//! A set of limits as ten tick bounds, and which of them a sample lies outside.

use arm::{Arm, JOINT_COUNT, Joint};

use super::change::Bound;
use super::samples::{Sample, TICK_EPS};

/// The number of bounds: a min and a max for each of the five joints.
pub const BOUNDS: usize = 2 * JOINT_COUNT;

/// The bit of bound `(joint, bound)` in a violation mask: `2·joint` for a servo min,
/// `2·joint + 1` for a max.
pub(crate) fn bit(joint: usize, bound: Bound) -> u16 {
    1 << (2 * joint + usize::from(bound == Bound::Max))
}

/// The bounds of joints 2–5: the ones that decide which samples reach a cell (the base's
/// decide over which azimuths).
pub(crate) const ARM_BOUNDS: u16 = !0b11 & ((1 << BOUNDS) - 1);

/// The servo tick bounds of an arm's five joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Window {
    pub min: [f64; JOINT_COUNT],
    pub max: [f64; JOINT_COUNT],
}

impl Window {
    /// The limits of `arm`.
    pub fn of(arm: &Arm) -> Window {
        let mut w = Window {
            min: [0.0; JOINT_COUNT],
            max: [0.0; JOINT_COUNT],
        };
        for j in Joint::ALL {
            let s = arm.joints[j.index()].servo;
            w.min[j.index()] = f64::from(s.min);
            w.max[j.index()] = f64::from(s.max);
        }
        w
    }

    /// The mask of the bounds `s` lies outside ([`bit`]).
    pub fn violations(&self, s: &Sample) -> u16 {
        let mut v = 0;
        for j in 0..JOINT_COUNT {
            if s.tick[j] < self.min[j] - TICK_EPS {
                v |= bit(j, Bound::Min);
            }
            if s.tick[j] > self.max[j] + TICK_EPS {
                v |= bit(j, Bound::Max);
            }
        }
        v
    }
}
