//! Errors of the command line, each with its exit code.

use std::path::PathBuf;

/// Bad input: exit code 2.
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// The arm description could not be read.
    #[error("cannot read arm description {path}: {source}")]
    ReadArm {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The arm description is invalid (the error names file, line, key).
    #[error("{0}")]
    Description(#[from] arm::DescriptionError),
    /// An input file could not be read.
    #[error("cannot read {path}: {source}")]
    ReadInput {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An input file (task, job) is invalid (the error names file, line, key).
    #[error("{0}")]
    Input(#[from] toml_input::InputError),
    /// A task cannot be planned (the error says which object and why, with numbers).
    #[error("{0}")]
    Plan(#[from] planning::pick_place::PlanError),
    /// A weld cannot be planned (the error names the first point that cannot be welded).
    #[error("{0}")]
    Weld(#[from] planning::weld::plan::WeldError),
    /// A program is invalid or cannot be written.
    #[error("{0}")]
    Program(#[from] program::ProgramError),
    /// A chart could not be drawn or written.
    #[error("{0}")]
    Report(#[from] report::ReportError),
    /// A measurements file is invalid (the error names file, line and column).
    #[error("{0}")]
    Measurements(#[from] calibration::measurements::MeasurementError),
    /// A fit cannot be made from the data (too few poses) or gave no valid description.
    #[error("{0}")]
    Fit(#[from] calibration::fit::FitError),
    /// No calibration plan can be made (too few clear poses).
    #[error("{0}")]
    CalibrationPlan(#[from] calibration::plan::PlanError),
    /// The serial port could not be opened.
    #[error("cannot open {port}: {reason}")]
    Port { port: String, reason: String },
    /// Talking to the arm failed before anything moved.
    #[error("{0}")]
    Arm(String),
    /// A command-line value is malformed or out of range.
    #[error("{flag}: {reason}")]
    BadArgument { flag: &'static str, reason: String },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    WriteOutput {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An output file could not be staged or put in place (the message names it); every
    /// existing file is as it was.
    #[error("{0}")]
    Write(#[from] output::OutputError),
    /// A writer failed on a staged file (the message names the destination).
    #[error("{0}")]
    Staged(String),
    /// Writing the output failed.
    #[error("cannot write to standard output: {0}")]
    Output(#[from] std::io::Error),
    /// JSON serialisation failed.
    #[error("cannot write JSON: {0}")]
    Json(#[from] serde_json::Error),
}

impl CliError {
    pub(crate) fn exit_code(&self) -> u8 {
        match self {
            // The job is valid, but the arm cannot do it: no solution.
            CliError::Weld(_) | CliError::Plan(_) => 1,
            CliError::CalibrationPlan(_) => 1,
            CliError::Fit(calibration::fit::FitError::Invalid(_)) => 1,
            _ => 2,
        }
    }
}
