//! Servo programs: what the planners write, the simulator samples and the executor replays.
//!
//! A program is a list of keyframes: at `time_s` the six servos are at these ticks;
//! between keyframes every servo moves linearly in ticks, as the arm servers step one tick
//! per SPEED ms. The file is CSV (version 1), readable in a spreadsheet:
//!
//! ```text
//! # pioneer-arm program v1
//! # arm: Pioneer Arm (nominal)
//! # arm-hash: fnv1a64:…
//! # generator: pioneer-arm pick-place programs/stacking.toml
//! # keyframes: 3
//! time_s,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,label
//! 0.000,127,127,127,127,127,127,home
//! 1.250,100,180,210,127,60,235,red: above pick
//! 1.850,100,190,214,127,55,235,red: down to pick [line]
//! # end of program
//! ```
//!
//! The `# keyframes: N` line just before the header and the `# end of program` line at
//! the end frame the file: a file that declares a count must end with the marker and hold
//! that many keyframes, so a truncated file (a full disk, a copy cut short) is refused.
//! Both are comments to a reader of version 1, and files without them (written before
//! they were added) are read as before.
//!
//! A chain arm's programs (the SO-101's) are version 2: `# pioneer-arm program v2`, ticks
//! up to 4095 (`Program<u16>`), and the header names its joints
//! (`time_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper,label`).
//! [`ProgramArm`] is what either kind of file is read, checked and sampled against.
//!
//! Times are seconds with millisecond resolution, strictly increasing, at most
//! [`MAX_DURATION_S`] (a week). A label may end in
//! a segment constraint that the simulator checks for the move that ends at its keyframe:
//! `[line]` (a straight line, consecutive tagged moves forming one line) or `[above Z]`
//! (the tool stays at or above height Z \[m\]). Comment lines start with `#`.

mod check;
mod commanded;
mod constraint;
mod desk;
mod error;
mod file;
mod hash;
mod servo_arm;
mod simulation;
mod trace;
mod written_for;

pub use check::{AboveCheck, Checks, LineCheck, distance_to_segment};
pub use commanded::{commanded_at, commanded_states, commanded_tick, is_step};
pub use constraint::Constraint;
pub use desk::{DeskCheck, MAX_DESK_STATES};
pub use error::{Fault, ProgramError};
pub use file::{
    COUNT_KEY, END, HEADER, LINE_TOLERANCE_KEY, MAGIC, MAGIC_V2, MAX_DURATION_S, header,
};
pub use hash::arm_hash;
pub use servo_arm::{ProgramArm, ServoColumn, Tick};
pub use simulation::{RATE_RANGE_HZ, RateError, Simulation, check_rate};
pub use trace::{MAX_GRID_SAMPLES, Sample, Trace};
pub use written_for::{ARM_VALUES_KEY, Changed, OtherArm, arm_values, record_arm};

use arm::SERVO_COUNT;

/// One keyframe: the servos' ticks at a time (`u8` ticks for the Pioneer, `u16` for a
/// chain arm's bus servos).
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframe<T: Tick = u8> {
    /// Time from the start of the program \[s\], a whole number of milliseconds.
    pub time_s: f64,
    /// Ticks of servos 1–6.
    pub ticks: [T; SERVO_COUNT],
    /// Free text (may be empty), optionally ending in a [`Constraint`] tag.
    pub label: String,
}

impl<T: Tick> Keyframe<T> {
    /// The constraint tag at the end of the label, if any.
    pub fn constraint(&self) -> Option<Constraint> {
        Constraint::from_label(&self.label)
    }
}

/// Why no keyframe of a program is the one asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyframeError {
    /// A number past the last keyframe.
    #[error("keyframe {number} does not exist (the program has {keyframes})")]
    NoSuchNumber {
        /// The number asked for.
        number: usize,
        /// The program's keyframes.
        keyframes: usize,
    },
    /// Neither a label of the program nor a number.
    #[error("no keyframe is labelled {0:?}, and it is not a keyframe number")]
    NoSuchLabel(String),
    /// A label that several keyframes share: which one is meant is not said.
    #[error(
        "{} keyframes are labelled {label:?}: {}; give the keyframe number instead",
        keyframes.len(),
        list_keyframes(keyframes)
    )]
    Ambiguous {
        /// The label.
        label: String,
        /// Each keyframe of that label: its number (0 = the first row) and time \[s\].
        keyframes: Vec<(usize, f64)>,
    },
}

/// "1 (at 1.000 s), 3 (at 3.000 s)", the first 20 and how many more.
fn list_keyframes(keyframes: &[(usize, f64)]) -> String {
    let shown: Vec<String> = keyframes
        .iter()
        .take(20)
        .map(|(i, t)| format!("{i} (at {t:.3} s)"))
        .collect();
    match keyframes.len().saturating_sub(shown.len()) {
        0 => shown.join(", "),
        more => format!("{} and {more} more", shown.join(", ")),
    }
}

/// A servo program: metadata comments and keyframes. `Program` is the Pioneer's (8-bit
/// ticks, file version 1); `Program<u16>` a chain arm's (version 2).
#[derive(Debug, Clone, PartialEq)]
pub struct Program<T: Tick = u8> {
    /// The comment lines after the magic line and before the header, each starting with
    /// `#` (metadata lines read `# key: value`).
    pub preamble: Vec<String>,
    /// The keyframes in time order.
    pub keyframes: Vec<Keyframe<T>>,
    /// Comment lines among the keyframes: (index of the keyframe they precede, the line
    /// starting with `#`), kept so that reading and writing loses nothing.
    pub body_comments: Vec<(usize, String)>,
}

impl<T: Tick> Default for Program<T> {
    fn default() -> Self {
        Program {
            preamble: Vec::new(),
            keyframes: Vec::new(),
            body_comments: Vec::new(),
        }
    }
}

impl<T: Tick> Program<T> {
    /// The value of a `key: value` preamble line.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.preamble.iter().find_map(|l| {
            let (k, v) = l.strip_prefix('#')?.split_once(':')?;
            (k.trim() == key).then_some(v.trim())
        })
    }

    /// The straight-line tolerance \[m\] its `[line]` moves are held to, when it states one
    /// ([`LINE_TOLERANCE_KEY`]).
    pub fn line_tolerance_m(&self) -> Option<f64> {
        self.meta(LINE_TOLERANCE_KEY).and_then(|v| v.parse().ok())
    }

    /// Sets (or adds) a `key: value` preamble line.
    pub fn set_meta(&mut self, key: &str, value: &str) {
        let line = format!("# {key}: {value}");
        match self.preamble.iter_mut().find(|l| {
            l.strip_prefix('#')
                .and_then(|l| l.split_once(':'))
                .is_some_and(|(k, _)| k.trim() == key)
        }) {
            Some(l) => *l = line,
            None => self.preamble.push(line),
        }
    }

    /// The keyframe `spec` names: the one whose label it is, else the keyframe of that
    /// number (0 = the first row), as `run --resume-from` and the execution log name them.
    /// A label several keyframes share is refused with their numbers and times.
    pub fn keyframe_index(&self, spec: &str) -> Result<usize, KeyframeError> {
        let labelled: Vec<(usize, f64)> = self
            .keyframes
            .iter()
            .enumerate()
            .filter(|(_, k)| k.label == spec)
            .map(|(i, k)| (i, k.time_s))
            .collect();
        match labelled.as_slice() {
            [] => {}
            [(i, _)] => return Ok(*i),
            _ => {
                return Err(KeyframeError::Ambiguous {
                    label: spec.to_string(),
                    keyframes: labelled,
                });
            }
        }
        match spec.parse::<usize>() {
            Ok(i) if i < self.keyframes.len() => Ok(i),
            Ok(i) => Err(KeyframeError::NoSuchNumber {
                number: i,
                keyframes: self.keyframes.len(),
            }),
            Err(_) => Err(KeyframeError::NoSuchLabel(spec.to_string())),
        }
    }

    /// Total duration \[s\] (the last keyframe's time).
    pub fn duration_s(&self) -> f64 {
        self.keyframes.last().map_or(0.0, |k| k.time_s)
    }

    /// The servo positions at time `t` \[s\] as fractional ticks: linear between keyframes,
    /// held before the first and after the last.
    pub fn ticks_at(&self, t: f64) -> [f64; SERVO_COUNT] {
        let k = &self.keyframes;
        let as_f = |t: &[T; SERVO_COUNT]| t.map(T::to_f64);
        match k.len() {
            0 => [0.0; SERVO_COUNT],
            _ if t <= k[0].time_s => as_f(&k[0].ticks),
            n if t >= k[n - 1].time_s => as_f(&k[n - 1].ticks),
            _ => {
                // First keyframe strictly after t; it exists and is not the first.
                let i = k.partition_point(|f| f.time_s <= t);
                let (a, b) = (&k[i - 1], &k[i]);
                let s = (t - a.time_s) / (b.time_s - a.time_s);
                std::array::from_fn(|j| {
                    let (x, y) = (a.ticks[j].to_f64(), b.ticks[j].to_f64());
                    x + s * (y - x)
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn program(labels: &[&str]) -> Program {
        Program::<u8> {
            keyframes: labels
                .iter()
                .enumerate()
                .map(|(i, l)| Keyframe {
                    time_s: i as f64,
                    ticks: [127; SERVO_COUNT],
                    label: (*l).to_string(),
                })
                .collect(),
            ..Program::default()
        }
    }

    #[test]
    fn a_program_for_another_arm_names_it() {
        let arm = arm::Arm::nominal();
        let mut p = program(&["start"]);
        assert_eq!(p.written_for_other(&arm), None);
        p.set_meta("arm-hash", &arm_hash(&arm));
        assert_eq!(p.written_for_other(&arm), None);
        p.set_meta("arm-hash", "0123456789abcdef");
        let name = |p: &Program| p.written_for_other(&arm).map(|o| o.recorded_name);
        assert_eq!(name(&p).as_deref(), Some("unnamed"));
        p.set_meta("arm", "my arm");
        assert_eq!(name(&p).as_deref(), Some("my arm"));
    }

    #[test]
    fn a_keyframe_is_named_by_its_label_first_then_its_number() {
        let p = program(&["start", "red: above pick", "2", "red: lift"]);
        assert_eq!(p.keyframe_index("red: above pick"), Ok(1));
        assert_eq!(p.keyframe_index("0"), Ok(0));
        assert_eq!(p.keyframe_index("3"), Ok(3));
        // A label that reads as a number is the label.
        let p = program(&["start", "0"]);
        assert_eq!(p.keyframe_index("0"), Ok(1));
        assert_eq!(
            p.keyframe_index("2"),
            Err(KeyframeError::NoSuchNumber {
                number: 2,
                keyframes: 2
            })
        );
        assert_eq!(
            p.keyframe_index("2").map_err(|e| e.to_string()),
            Err("keyframe 2 does not exist (the program has 2)".to_string())
        );
        assert_eq!(
            p.keyframe_index("-1").map_err(|e| e.to_string()),
            Err("no keyframe is labelled \"-1\", and it is not a keyframe number".to_string())
        );
    }

    #[test]
    fn a_label_of_several_keyframes_is_refused_with_their_numbers_and_times() {
        let p = program(&["start", "red: lift [line]", "x", "red: lift [line]"]);
        let err = p.keyframe_index("red: lift [line]");
        assert_eq!(
            err,
            Err(KeyframeError::Ambiguous {
                label: "red: lift [line]".to_string(),
                keyframes: vec![(1, 1.0), (3, 3.0)],
            })
        );
        let Err(e) = err else {
            panic!("a shared label is refused")
        };
        let text = e.to_string();
        assert!(text.contains("2 keyframes"), "{text}");
        assert!(text.contains("1 (at 1.000 s), 3 (at 3.000 s)"), "{text}");
        assert!(text.contains("give the keyframe number"), "{text}");
        // A shared label that reads as a number is a label too.
        let p = program(&["0", "0", "x"]);
        assert!(matches!(
            p.keyframe_index("0"),
            Err(KeyframeError::Ambiguous { .. })
        ));
    }
}
