//! Errors of reading an arm description.

use std::fmt;

/// What is wrong with an arm description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DescriptionErrorKind {
    /// The text is not valid TOML, or a key is unknown, missing or of the wrong type.
    #[error("{0}")]
    Syntax(String),
    /// A length that must be positive (or, for offsets, not negative) is not.
    #[error("length must be {expected}, got {value:?} m")]
    BadLength {
        /// The value read \[m\].
        value: f64,
        /// "positive" or "zero or positive".
        expected: &'static str,
    },
    /// A number that must be finite is not.
    #[error("must be a finite number, got {0:?}")]
    NotFinite(f64),
    /// A tick value outside 0..=255.
    #[error("tick {0} is outside 0..255")]
    TickOutOfRange(i64),
    /// `ticks_per_90` is 0.
    #[error("ticks_per_90 must be at least 1 (a servo that does not move cannot be calibrated)")]
    ZeroTicksPer90,
    /// `min` is above `max`.
    #[error("min {min} is greater than max {max}")]
    MinAboveMax {
        /// The servo's min \[ticks\].
        min: i64,
        /// The servo's max \[ticks\].
        max: i64,
    },
    /// A position (center or home) outside `[min, max]`.
    #[error("{what} {value} is outside [min, max] = [{min}, {max}]")]
    OutsideRange {
        /// "center" or "home".
        what: &'static str,
        /// The value \[ticks\].
        value: i64,
        /// The servo's min \[ticks\].
        min: i64,
        /// The servo's max \[ticks\].
        max: i64,
    },
    /// `sign` is neither +1 nor −1.
    #[error("sign must be 1 or -1, got {0}")]
    BadSign(i64),
    /// A speed below one tick a second, or faster than the servos step (1 tick per ms).
    #[error(
        "max_speed_ticks_per_s must be in [1, 1000] (the servers step at most one tick per ms), got {0:?}"
    )]
    BadSpeed(f64),
    /// The name is empty.
    #[error("name must not be empty")]
    EmptyName,
    /// The name cannot stand on one line of a program's metadata.
    #[error("name {0}")]
    BadName(&'static str),
    /// The model angle at the centre tick is not an angle in [−180°, 180°].
    #[error("angle_at_center_deg must be in [-180, 180], got {0:?}")]
    BadAngle(f64),
    /// The gripper's closed gap is not narrower than its open gap.
    #[error("gap_closed_m {closed} must be smaller than gap_open_m {open}")]
    BadGaps {
        /// The closed gap \[m\].
        closed: f64,
        /// The open gap \[m\].
        open: f64,
    },
    /// A fitted value (or a number of the `[fit]` table) is out of its range.
    #[error("must be {expected}, got {value:?}")]
    BadFitted {
        /// The value read.
        value: f64,
        /// The range it must lie in, in words.
        expected: &'static str,
    },
    /// One of `center_fitted` and `ticks_per_90_fitted` is given without the other.
    #[error("{present} is given without {missing}; a fitted joint needs both")]
    FitIncomplete {
        /// The key that is there.
        present: &'static str,
        /// The key that is missing.
        missing: &'static str,
    },
    /// A fault of a chain arm's description (its joints, servos, tool or structure).
    #[error("{0}")]
    Chain(String),
    /// A `[fit.standard_error]` key that is not a fitted value of the description.
    #[error("`{0}` is not a value a fit determines")]
    UnknownFitKey(String),
}

/// An error in an arm description, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct DescriptionError {
    /// The file the text came from (`<embedded>` for the built-in description).
    pub file: String,
    /// 1-based line of the offending key or value, when known.
    pub line: Option<usize>,
    /// Dotted key path (`servo.base.min`), when known.
    pub key: Option<String>,
    /// What is wrong.
    pub kind: DescriptionErrorKind,
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        toml_input::write_located(f, &self.file, self.line, self.key.as_deref(), &self.kind)
    }
}

impl std::error::Error for DescriptionError {}
