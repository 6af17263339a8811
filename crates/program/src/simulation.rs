//! A program simulated: sampled through the arm model ([`Trace`]) at a rate within
//! [`RATE_RANGE_HZ`], and checked against what its labels ask ([`Checks`]).

use std::fmt;

use serde_json::{Value, json};

use crate::check::Checks;
use crate::trace::Trace;
use crate::{DeskCheck, Program, ProgramArm, Tick};

/// The sampling rates a simulation takes \[Hz\]: the fastest is one sample per servo step
/// (the servos step at most once a millisecond).
pub const RATE_RANGE_HZ: (f64, f64) = (0.001, 1000.0);

/// A sampling rate outside [`RATE_RANGE_HZ`] (or not a number).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "the sampling rate must be from {lo} to {hi} Hz (one sample per servo step at most), got {0:?}",
    lo = RATE_RANGE_HZ.0,
    hi = RATE_RANGE_HZ.1
)]
pub struct RateError(pub f64);

/// Refuses a sampling rate outside [`RATE_RANGE_HZ`].
pub fn check_rate(rate_hz: f64) -> Result<(), RateError> {
    if rate_hz >= RATE_RANGE_HZ.0 && rate_hz <= RATE_RANGE_HZ.1 {
        Ok(())
    } else {
        Err(RateError(rate_hz))
    }
}

/// A program's samples, its checks and the tolerance its straight lines are held to.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The rate sampled at \[Hz\] ([`Trace::rate_for`]: lower than asked for a long
    /// program).
    pub rate_hz: f64,
    /// The samples.
    pub trace: Trace,
    /// The straight-line and clearance checks.
    pub checks: Checks,
    /// The program's straight-line tolerance \[m\], when it states one.
    pub line_tolerance_m: Option<f64>,
    /// The desk check of every commanded state, for an arm that gives one
    /// ([`DeskCheck::measure`]).
    pub desk: Option<DeskCheck>,
    /// The label of the keyframe the desk check names (empty without one).
    pub desk_label: String,
}

impl Simulation {
    /// Samples `program` on `arm` at `rate_hz` and checks it.
    pub fn run<A: ProgramArm>(program: &Program<A::Tick>, arm: &A, rate_hz: f64) -> Simulation {
        let trace = Trace::sample(program, arm, rate_hz);
        let desk = DeskCheck::measure(program, arm);
        let desk_label = desk.as_ref().map_or(String::new(), |d| d.label_in(program));
        Simulation {
            rate_hz: Trace::rate_for(program, rate_hz),
            checks: Checks::measure(program, &trace),
            trace,
            line_tolerance_m: program.line_tolerance_m(),
            desk,
            desk_label,
        }
    }

    /// Whether the program keeps what its labels ask for ([`Checks::hold`]).
    pub fn holds(&self) -> bool {
        self.checks.hold(self.line_tolerance_m) && self.desk.as_ref().is_none_or(DeskCheck::holds)
    }

    /// The simulation of `program` as JSON (`simulate --json`, beside its files): the
    /// duration, samples, rate and path length, every straight run and `[above Z]` move.
    pub fn to_json<T: Tick>(&self, program: &Program<T>) -> Value {
        let c = &self.checks;
        json!({
            "duration_s": program.duration_s(),
            "samples": self.trace.samples.len(),
            "rate_hz": self.rate_hz,
            "path_length_m": self.trace.path_length_m(),
            "lines": c.lines.iter().map(|l| json!({"label": l.label, "from_keyframe": l.from_keyframe, "to_keyframe": l.to_keyframe, "max_deviation_m": l.max_deviation_m})).collect::<Vec<_>>(),
            "line_tolerance_m": self.line_tolerance_m,
            "above": c.above.iter().map(|a| json!({"label": a.label, "keyframe": a.keyframe, "required_m": a.required_m, "lowest_m": a.lowest_m, "violated": a.violated()})).collect::<Vec<_>>(),
            "desk": self.desk.as_ref().map(DeskCheck::to_json),
        })
    }
}

impl fmt::Display for Simulation {
    /// The checks in lines, each ending in a newline: the straight runs with the largest
    /// deviation against the tolerance, then the `[above Z]` moves (the smallest margin,
    /// or each move that dips below its height).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.checks;
        match c.worst_line() {
            Some(w) => writeln!(
                f,
                "straight moves: {} runs, largest deviation {:.3} mm ({}){}",
                c.lines.len(),
                w.max_deviation_m * 1e3,
                w.label,
                match self.line_tolerance_m {
                    Some(t) if w.max_deviation_m > t =>
                        format!(" — over the {:.3} mm tolerance", t * 1e3),
                    Some(t) => format!(", within the {:.3} mm tolerance", t * 1e3),
                    None => String::new(),
                }
            )?,
            None => writeln!(f, "straight moves: none asked for")?,
        }
        let violations: Vec<_> = c.clearance_violations().collect();
        if c.above.is_empty() {
            writeln!(f, "clearance: no moves ask for it")?;
        } else if violations.is_empty() {
            writeln!(
                f,
                "clearance: {} moves, all above their height (smallest margin {:.3} mm)",
                c.above.len(),
                c.least_clearance_margin_m() * 1e3
            )?;
        }
        for v in violations {
            writeln!(
                f,
                "clearance violated: {} dips to {:.4} m, below {:.4} m",
                v.label, v.lowest_m, v.required_m
            )?;
        }
        if let Some(d) = &self.desk {
            writeln!(f, "{}", d.describe(&self.desk_label))?;
        }
        Ok(())
    }
}
