//! The desk check of a program: the lowest point of the arm (its joint origins, the tool
//! point and the corners of its links' boxes) over every state the servos are commanded
//! through ([`crate::commanded_states`]), for an arm whose model gives it
//! ([`ProgramArm::lowest_point_m`]: a chain arm; the Pioneer's programs are checked
//! against its solids by the collision crate).

use serde_json::{Value, json};

use crate::{Program, ProgramArm, Tick, commanded_states};

/// The most commanded states the check visits (at about 0.5 µs each for the SO-101's
/// FK and seven boxes, some seconds): a longer program is reported unchecked, with its
/// count.
pub const MAX_DESK_STATES: u64 = 10_000_000;

/// What the desk check found.
#[derive(Debug, Clone, PartialEq)]
pub enum DeskCheck {
    /// Every commanded state was measured.
    Measured {
        /// The lowest height of the arm \[m\].
        lowest_m: f64,
        /// What is there: a joint, the tool point or a body (`the wrist_link body`).
        part: String,
        /// The keyframe that ends the move where it is (0: the first keyframe).
        keyframe: usize,
        /// The commanded state there.
        ticks: Vec<u32>,
        /// How many states were measured.
        states: u64,
    },
    /// Too many states to measure.
    TooLong {
        /// How many there are.
        states: u64,
    },
}

impl DeskCheck {
    /// Measures `program` on `arm`; `None` when the arm's model gives no skeleton.
    pub fn measure<A: ProgramArm>(program: &Program<A::Tick>, arm: &A) -> Option<DeskCheck> {
        let k = &program.keyframes;
        let first = k.first()?;
        let lowest_at = |t: &[A::Tick; 6]| arm.lowest_point_m(&t.map(Tick::to_f64));
        let mut best = (lowest_at(&first.ticks)?, 0usize, first.ticks);
        let states: u64 = 1 + k
            .windows(2)
            .map(|w| {
                (0..6)
                    .map(|j| {
                        let (a, b): (u32, u32) = (w[0].ticks[j].into(), w[1].ticks[j].into());
                        u64::from(a.abs_diff(b))
                    })
                    .max()
                    .unwrap_or(0)
            })
            .sum::<u64>();
        if states > MAX_DESK_STATES {
            return Some(DeskCheck::TooLong { states });
        }
        for (i, w) in k.windows(2).enumerate() {
            for s in commanded_states(&w[0].ticks, &w[1].ticks).iter().skip(1) {
                if let Some(z) = lowest_at(s)
                    && z.0 < best.0.0
                {
                    best = (z, i + 1, *s);
                }
            }
        }
        let ((lowest_m, part), keyframe, ticks) = best;
        Some(DeskCheck::Measured {
            lowest_m,
            part,
            keyframe,
            ticks: ticks.iter().map(|t| (*t).into()).collect(),
            states,
        })
    }

    /// The label of the keyframe that ends the move where the lowest point is, in
    /// `program` (empty when unchecked).
    pub fn label_in<T: Tick>(&self, program: &Program<T>) -> String {
        match self {
            DeskCheck::Measured { keyframe, .. } => program
                .keyframes
                .get(*keyframe)
                .map_or(String::new(), |k| k.label.clone()),
            DeskCheck::TooLong { .. } => String::new(),
        }
    }

    /// Whether every state keeps the arm at or above the desk (z ≥ 0).
    pub fn holds(&self) -> bool {
        match self {
            DeskCheck::Measured { lowest_m, .. } => *lowest_m >= 0.0,
            DeskCheck::TooLong { .. } => true,
        }
    }

    /// As JSON.
    pub fn to_json(&self) -> Value {
        match self {
            DeskCheck::Measured {
                lowest_m,
                part,
                keyframe,
                ticks,
                states,
            } => json!({
                "lowest_m": lowest_m,
                "lowest_part": part,
                "keyframe": keyframe,
                "ticks": ticks,
                "states": states,
                "above_desk": *lowest_m >= 0.0,
            }),
            DeskCheck::TooLong { states } => json!({
                "checked": false,
                "states": states,
                "limit": MAX_DESK_STATES,
            }),
        }
    }

    /// In words, one line without its newline, naming the keyframe by `label`.
    pub fn describe(&self, label: &str) -> String {
        match self {
            DeskCheck::Measured {
                lowest_m,
                part,
                keyframe,
                states,
                ..
            } if *lowest_m >= 0.0 => format!(
                "desk: every one of the {states} commanded states keeps the arm above it \
                 (lowest {:.1} mm, {part}, in the move to keyframe {keyframe}, {label})",
                lowest_m * 1e3
            ),
            DeskCheck::Measured {
                lowest_m,
                part,
                keyframe,
                ..
            } => format!(
                "desk violated: {part} goes {:.1} mm below the desk in the move to keyframe \
                 {keyframe} ({label})",
                -lowest_m * 1e3
            ),
            DeskCheck::TooLong { states } => format!(
                "desk: not checked ({states} commanded states, more than {MAX_DESK_STATES})"
            ),
        }
    }
}
