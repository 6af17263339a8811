//! Errors of the command line, each with its exit code, and their JSON form: under
//! `--json` an error is one JSON object on standard error (standard output stays empty
//! or a whole result document).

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
    /// A URDF could not be imported (the message names the file and the joint).
    #[error("{0}")]
    Import(#[from] arm::chain::ImportError),
    /// A command that works on the Pioneer Arm's structure only, given a chain arm.
    #[error(
        "{command} works on the Pioneer Arm's roll–pitch structure only{why}; {} describes a \
         {structure} arm, for which the commands are: {supported}",
        arm.display()
    )]
    Unsupported {
        command: &'static str,
        /// Why, where there is more to say than the structure (begins with a space).
        why: &'static str,
        arm: PathBuf,
        structure: &'static str,
        supported: &'static str,
    },
    /// A command-line value is malformed or out of range.
    #[error("{flag}: {reason}")]
    BadArgument { flag: &'static str, reason: String },
    /// `run` of a program written for another arm description (nothing is sent).
    #[error(
        "{0}. The same ticks put this arm elsewhere: plan the program again for it (pick-place or weld with the same --arm; a calibrated arm should), or pass --allow-other-arm to run it as it is"
    )]
    OtherArm(String),
    /// A name taken from an input (a program's file stem) cannot name its reports
    /// directory.
    #[error("cannot name the reports of {}: {name:?} {reason}; give {flag}", input.display())]
    ReportName {
        input: PathBuf,
        name: String,
        reason: &'static str,
        flag: &'static str,
    },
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

/// Where an error is, as far as it is known: the file, line and key of an input, or the
/// flag of a command-line value.
#[derive(Debug, Default, Clone, PartialEq)]
pub(crate) struct Location {
    /// The file at fault (an input, or an output that could not be written).
    pub file: Option<String>,
    /// Its 1-based line.
    pub line: Option<usize>,
    /// The dotted key, or the column, at fault.
    pub key: Option<String>,
    /// The command-line flag at fault.
    pub flag: Option<String>,
}

impl From<report::job::PageError> for CliError {
    /// A page's error as the error of what failed (the same message and exit code).
    fn from(e: report::job::PageError) -> CliError {
        use report::job::PageError;
        match e {
            PageError::Plan(e) => CliError::Plan(e),
            PageError::Weld(e) => CliError::Weld(e),
            PageError::Program(e) => CliError::Program(e),
            PageError::Report(e) => CliError::Report(e),
            PageError::Speed(reason) => CliError::BadArgument {
                flag: "--speed",
                reason,
            },
            PageError::ChainPlan(e) => CliError::BadArgument {
                flag: "--task",
                reason: e.to_string(),
            },
            PageError::ChainWeld(e) => CliError::BadArgument {
                flag: "--weld",
                reason: e.to_string(),
            },
        }
    }
}

impl CliError {
    /// Where the error is, as far as it is known.
    pub(crate) fn location(&self) -> Location {
        let file = |f: &dyn std::fmt::Display| Some(f.to_string());
        match self {
            CliError::ReadArm { path, .. }
            | CliError::ReadInput { path, .. }
            | CliError::ReportName { input: path, .. }
            | CliError::WriteOutput { path, .. } => Location {
                file: file(&path.display()),
                ..Location::default()
            },
            CliError::Description(e) => Location {
                file: file(&e.file),
                line: e.line,
                key: e.key.clone(),
                flag: None,
            },
            CliError::Input(e) => Location {
                file: file(&e.file),
                line: e.line,
                key: e.key.clone(),
                flag: None,
            },
            CliError::Measurements(e) => Location {
                file: file(&e.file),
                line: e.line,
                key: e.column.as_ref().map(|(_, name)| name.clone()),
                flag: None,
            },
            CliError::Program(program::ProgramError::Invalid { file: f, faults }) => Location {
                file: file(f),
                line: faults.first().map(|x| x.line),
                key: faults.first().and_then(|x| x.field.clone()),
                flag: None,
            },
            CliError::Program(
                program::ProgramError::Io { file: f, .. }
                | program::ProgramError::Write { file: f, .. },
            ) => Location {
                file: file(f),
                ..Location::default()
            },
            CliError::Write(e) => Location {
                file: file(&e.path().display()),
                ..Location::default()
            },
            CliError::BadArgument { flag, .. } => Location {
                flag: Some((*flag).to_string()),
                ..Location::default()
            },
            CliError::Import(
                arm::chain::ImportError::Parse { file: f, .. }
                | arm::chain::ImportError::Chain { file: f, .. },
            ) => Location {
                file: file(f),
                ..Location::default()
            },
            CliError::Unsupported { arm, .. } => Location {
                file: file(&arm.display()),
                flag: Some("--arm".to_string()),
                ..Location::default()
            },
            _ => Location::default(),
        }
    }

    /// The error as one JSON object: `error` (the message as printed without `--json`),
    /// `exit_code`, and `file`, `line`, `key`, `flag` where known; a program's faults
    /// also as a `faults` list.
    pub(crate) fn to_json(&self) -> serde_json::Value {
        let mut doc = error_json(&self.to_string(), self.exit_code(), &self.location());
        if let CliError::Program(program::ProgramError::Invalid { faults, .. }) = self {
            doc["faults"] = faults
                .iter()
                .map(|f| serde_json::json!({"line": f.line, "field": f.field, "reason": f.reason}))
                .collect();
        }
        doc
    }
}

/// An error as a JSON object: the message, the exit code and what is known of where.
pub(crate) fn error_json(message: &str, exit_code: u8, at: &Location) -> serde_json::Value {
    let mut doc = serde_json::json!({"error": message, "exit_code": exit_code});
    for (k, v) in [("file", &at.file), ("key", &at.key), ("flag", &at.flag)] {
        if let Some(v) = v {
            doc[k] = serde_json::Value::String(v.clone());
        }
    }
    if let Some(line) = at.line {
        doc["line"] = line.into();
    }
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_located_input_error_carries_file_line_and_key_in_json() {
        let text = "[geometry]\nl_cl1 = \"long\"\n";
        let Err(e) = arm::Arm::from_toml_str(text, "bad-arm.toml") else {
            panic!("a string length is refused");
        };
        let doc = CliError::from(e).to_json();
        assert_eq!(doc["file"], "bad-arm.toml");
        assert_eq!(doc["line"], 2);
        assert_eq!(doc["exit_code"], 2);
        assert!(
            doc["error"]
                .as_str()
                .is_some_and(|m| m.starts_with("bad-arm.toml:2"))
        );
    }

    #[test]
    fn a_bad_flag_is_named_and_no_file_is_claimed() {
        let e = CliError::BadArgument {
            flag: "--rate",
            reason: "must be positive".to_string(),
        };
        let doc = e.to_json();
        assert_eq!(doc["flag"], "--rate");
        assert_eq!(doc["error"], "--rate: must be positive");
        assert!(doc.get("file").is_none() && doc.get("line").is_none());
    }
}
