//! The output files of one command, staged and then committed together (the `output`
//! crate): a command that fails at any step, after any number of files, leaves every
//! existing file as it was and creates no directory.
//!
//! The rule for output paths, the same for every command: `-o FILE` names the main file
//! (a program, a GIF, a description), `--out DIR` the directory of charts and pages; each
//! has a default the command's `--help` states. Every path written is printed (or listed
//! under `--json`) once the files are in place.

use std::path::{Path, PathBuf};

use arm::Arm;
use program::Program;

use crate::error::CliError;

/// The files this run reads: no output may be one of them.
static INPUTS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Notes that this run reads `path`, so that no output of it is written over it.
pub(crate) fn note_input(path: &Path) {
    if let Ok(mut inputs) = INPUTS.lock() {
        inputs.push(path.to_path_buf());
    }
}

/// Staged outputs of a command.
#[derive(Debug, Default)]
pub(crate) struct Outputs {
    staging: output::Staging,
}

impl Outputs {
    /// Outputs that may not be any input noted so far (nor, at the commit, any noted
    /// later).
    pub(crate) fn new() -> Outputs {
        let mut outputs = Outputs::default();
        outputs.protect_inputs();
        outputs
    }

    fn protect_inputs(&mut self) {
        if let Ok(inputs) = INPUTS.lock() {
            for input in inputs.iter() {
                self.staging.protect(input);
            }
        }
    }

    /// The path to write the file `dest` to now.
    pub(crate) fn file(&mut self, dest: &Path) -> Result<PathBuf, CliError> {
        Ok(self.staging.path(dest)?)
    }

    /// The directory to write the contents of the directory `dest` into now.
    pub(crate) fn dir(&mut self, dest: &Path) -> Result<PathBuf, CliError> {
        Ok(self.staging.dir(dest)?)
    }

    /// Stages `text` as the file `dest`.
    pub(crate) fn text(&mut self, dest: &Path, text: &str) -> Result<(), CliError> {
        Ok(self.staging.write(dest, text.as_bytes())?)
    }

    /// Stages `program` as the file `dest`, after validating it against `arm`.
    pub(crate) fn program(
        &mut self,
        program: &Program,
        dest: &Path,
        arm: &Arm,
    ) -> Result<(), CliError> {
        let text = program.checked_csv(arm, &dest.display().to_string())?;
        self.text(dest, &text)
    }

    /// The destination of a staged path (or the path itself when it is not staged).
    pub(crate) fn dest(&self, staged: &Path) -> PathBuf {
        self.staging
            .destination_of(staged)
            .unwrap_or_else(|| staged.to_path_buf())
    }

    /// `text` with every staged path replaced by its (absolute) destination.
    pub(crate) fn unstage(&self, text: &str) -> String {
        self.staging.unstage_message(text)
    }

    /// A writer's result, its error naming destinations instead of staged paths.
    pub(crate) fn check<T, E: std::fmt::Display + Into<CliError>>(
        &self,
        result: Result<T, E>,
    ) -> Result<T, CliError> {
        result.map_err(|e| {
            let text = e.to_string();
            let unstaged = self.staging.unstage_message(&text);
            if unstaged == text {
                e.into()
            } else {
                CliError::Staged(unstaged)
            }
        })
    }

    /// Puts every staged file in place; returns their destinations in staging order.
    pub(crate) fn commit(mut self) -> Result<Vec<PathBuf>, CliError> {
        self.protect_inputs();
        Ok(self.staging.commit()?)
    }
}
