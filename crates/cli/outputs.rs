//! The output files of one command, staged and then committed together (the `output`
//! crate): a command that fails at any step, after any number of files, leaves every
//! existing file as it was and creates no directory.
//!
//! The rule for output paths, the same for every command, is [`RULE`]: `-o FILE` names
//! the main file (a program, a GIF, a description), `--out DIR` the directory of charts
//! and pages (for a command whose main output is a page, `-o` is `--out`); without
//! `--out`, charts and pages go to `reports/<name>/` beside the main file (the one `-o`
//! names, or its default), or under the current directory for a command without one
//! ([`side_dir`]). Every path written is printed
//! ([`print_written`]) or listed under `--json` ([`written_json`]) once the files are in
//! place.

use std::io::Write;
use std::path::{Path, PathBuf};

use program::Program;

use crate::error::CliError;

/// The rule for output paths, as every command's long help states it.
pub(crate) const RULE: &str = "\
Output paths (one rule for every command):
  -o FILE    the main file of a command that makes one: the program (pick-place,
             weld, calibrate --plan), the GIF (animate), the description
             (calibrate), the URDF (urdf), the execution log (run, also --log)
  --out DIR  the directory of charts and pages; for simulate, workspace, limits,
             report and demo, whose main output is that directory, -o DIR is the
             same flag
Without --out, charts and pages go to reports/<name>/ beside the main file (the
one -o names, or its default), or under the current directory for a command
without one. Missing directories are made; the files of a run land together or
not at all. No output may be one of the run's inputs (by any path or link), nor
another output of the run, nor a device; `..` is followed as the system follows
it. Every path written is printed on standard output, one `wrote PATH` line
each, after the summary; with --json they are listed under \"written\"
instead.";

/// The directory of a command's charts and pages: `--out DIR` when given, else
/// `reports/<name>` in the directory of the main file (as `-o` names it or by its
/// default), else, for a command without a main file, `reports/<name>` under the
/// current directory. `name` comes from the input `source` (its file stem, or a name it
/// holds); where it names the directory it is checked as task and job names are.
pub(crate) fn side_dir(
    out: Option<&Path>,
    main: Option<&Path>,
    name: &str,
    source: &Path,
) -> Result<PathBuf, CliError> {
    if let Some(dir) = out {
        return Ok(dir.to_path_buf());
    }
    let beside = main.and_then(Path::parent).unwrap_or(Path::new(""));
    reports_dir(beside, name, source, "--out")
}

/// `reports/<name>` below `beside`: `name` (taken from the input `source`) must be a
/// name as task and job names are ([`toml_input::bad_name`]), or the reports would land
/// elsewhere (a program file `...csv` has the stem `..`); `flag` is the flag that names
/// the place instead.
pub(crate) fn reports_dir(
    beside: &Path,
    name: &str,
    source: &Path,
    flag: &'static str,
) -> Result<PathBuf, CliError> {
    if let Some(reason) = toml_input::bad_name(name) {
        return Err(CliError::ReportName {
            input: source.to_path_buf(),
            name: name.to_string(),
            reason,
            flag,
        });
    }
    Ok(beside.join("reports").join(name))
}

/// The path an output named `path` is written at, to print: `path` itself, unless it
/// holds `..` (followed after a symbolic link as the system follows it): then the
/// resolved path.
pub(crate) fn as_written(path: &Path) -> PathBuf {
    output::resolve(path).map_or_else(|_| path.to_path_buf(), |r| output::shown(path, &r))
}

/// An output as messages describe it: what it is, the flag that names it and its path
/// ("the program (-o jobs/line.csv)").
pub(crate) fn label(what: &str, flag: &str, path: &Path) -> String {
    format!("{what} ({flag} {})", path.display())
}

/// Prints each path written, `wrote PATH` on a line of its own.
pub(crate) fn print_written(out: &mut dyn Write, written: &[PathBuf]) -> std::io::Result<()> {
    for path in written {
        writeln!(out, "wrote {}", path.display())?;
    }
    Ok(())
}

/// The paths written, for the `"written"` list of a JSON document.
pub(crate) fn written_json(written: &[PathBuf]) -> serde_json::Value {
    written
        .iter()
        .map(|p| serde_json::Value::String(p.display().to_string()))
        .collect()
}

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

    /// The path to write the file `dest` to now; `label` describes it in messages
    /// ([`label`]).
    pub(crate) fn file(&mut self, dest: &Path, label: &str) -> Result<PathBuf, CliError> {
        Ok(self.staging.path_as(dest, label)?)
    }

    /// The directory to write the contents of the directory `dest` into now.
    pub(crate) fn dir(&mut self, dest: &Path, label: &str) -> Result<PathBuf, CliError> {
        Ok(self.staging.dir_as(dest, label)?)
    }

    /// Stages `text` as the file `dest`.
    pub(crate) fn text(&mut self, dest: &Path, label: &str, text: &str) -> Result<(), CliError> {
        Ok(self.staging.write_as(dest, label, text.as_bytes())?)
    }

    /// Stages `program` as the file `dest`, after validating it against `arm`.
    pub(crate) fn program<A: program::ProgramArm>(
        &mut self,
        program: &Program<A::Tick>,
        dest: &Path,
        label: &str,
        arm: &A,
    ) -> Result<(), CliError> {
        let text = program.checked_csv(arm, &dest.display().to_string())?;
        self.text(dest, label, &text)
    }

    /// Checks that `dest` could be one of these outputs (not an input, not another
    /// output, a regular file or a new one) without staging it, for a file written as a
    /// run goes (`run`'s log); returns the path to write, resolved as the system
    /// resolves it.
    pub(crate) fn check_file(&self, dest: &Path, label: &str) -> Result<PathBuf, CliError> {
        Ok(self.staging.check_as(dest, label)?)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_go_to_out_else_beside_the_main_file_else_under_the_current_directory() {
        let out = Path::new("/tmp/charts");
        let main = Path::new("/data/jobs/line.csv");
        let src = Path::new("line.toml");
        let dir = |out, main, name| side_dir(out, main, name, src).ok();
        assert_eq!(dir(Some(out), Some(main), "line").as_deref(), Some(out));
        assert_eq!(
            dir(None, Some(main), "line").as_deref(),
            Some(Path::new("/data/jobs/reports/line"))
        );
        assert_eq!(
            dir(None, Some(Path::new("line.csv")), "line").as_deref(),
            Some(Path::new("reports/line"))
        );
        assert_eq!(
            dir(None, None, "line").as_deref(),
            Some(Path::new("reports/line"))
        );
        // A name that would put the reports elsewhere is refused where it names them.
        for bad in ["..", ".", "a/b"] {
            assert!(dir(None, None, bad).is_none(), "{bad}");
        }
        assert_eq!(dir(Some(out), None, "..").as_deref(), Some(out));
    }

    #[test]
    fn every_written_path_is_printed_once_in_order() {
        let written = vec![PathBuf::from("a/b.csv"), PathBuf::from("a b/c.png")];
        let mut text = Vec::new();
        print_written(&mut text, &written).ok();
        assert_eq!(
            String::from_utf8_lossy(&text),
            "wrote a/b.csv\nwrote a b/c.png\n"
        );
        assert_eq!(
            written_json(&written),
            serde_json::json!(["a/b.csv", "a b/c.png"])
        );
    }
}
