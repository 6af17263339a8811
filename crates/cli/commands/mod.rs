//! One module per subcommand.

pub(crate) mod animate;
pub(crate) mod calibrate;
pub(crate) mod calibrate_fit;
pub(crate) mod calibrate_plan;
pub(crate) mod chain;
pub(crate) mod chain_calibrate;
pub(crate) mod chain_limits;
pub(crate) mod chain_pick_place;
pub(crate) mod chain_reach;
pub(crate) mod chain_weld;
pub(crate) mod chain_workspace;
pub(crate) mod completions;
pub(crate) mod demo;
pub(crate) mod describe;
pub(crate) mod emulate;
pub(crate) mod feetech;
pub(crate) mod fk;
pub(crate) mod ik;
pub(crate) mod import_urdf;
pub(crate) mod limits;
pub(crate) mod limits_safe;
pub(crate) mod man;
pub(crate) mod pick_place;
pub(crate) mod reach;
pub(crate) mod read_back;
pub(crate) mod report;
pub(crate) mod run;
pub(crate) mod simulate;
pub(crate) mod urdf;
pub(crate) mod weld;
pub(crate) mod workspace;

use std::path::Path;

use arm::Arm;
use arm::chain::ChainArm;

use crate::error::CliError;

/// An arm of `--arm FILE`: the Pioneer Arm's description, or a URDF chain's.
pub(crate) enum LoadedArm {
    /// The Pioneer Arm (roll–pitch wrist): every command.
    Pioneer(Box<Arm>),
    /// A URDF chain (pitch–roll wrist), read from the path.
    Chain(Box<ChainArm>, std::path::PathBuf),
}

/// The arm of `--arm FILE`, or the embedded nominal arm.
pub(crate) fn load_arm(path: Option<&Path>) -> Result<LoadedArm, CliError> {
    match path {
        None => Ok(LoadedArm::Pioneer(Box::new(Arm::nominal()))),
        Some(p) => {
            crate::outputs::note_input(p);
            let text = toml_input::read_text(p).map_err(|source| CliError::ReadArm {
                path: p.to_path_buf(),
                source,
            })?;
            let file = p.display().to_string();
            if arm::chain::is_chain_description(&text) {
                let chain = ChainArm::from_toml_str(&text, &file)?;
                Ok(LoadedArm::Chain(Box::new(chain), p.to_path_buf()))
            } else {
                Ok(LoadedArm::Pioneer(Box::new(Arm::from_toml_str(
                    &text, &file,
                )?)))
            }
        }
    }
}

/// The text of the input file `path` (at most [`toml_input::MAX_INPUT_BYTES`]), noted as
/// an input (no output of the run may be it).
pub(crate) fn read_input(path: &Path) -> Result<String, CliError> {
    read_input_capped(path, toml_input::MAX_INPUT_BYTES)
}

/// [`read_input`] for a file of at most `limit` bytes.
pub(crate) fn read_input_capped(path: &Path, limit: u64) -> Result<String, CliError> {
    crate::outputs::note_input(path);
    toml_input::read_text_capped(path, limit).map_err(|source| CliError::ReadInput {
        path: path.to_path_buf(),
        source,
    })
}

/// The program file `path`, read and checked against `arm`, and noted as an input (no
/// output of the run may be it).
pub(crate) fn read_program<A: program::ProgramArm>(
    path: &Path,
    arm: &A,
) -> Result<program::Program<A::Tick>, CliError> {
    crate::outputs::note_input(path);
    Ok(program::Program::read(path, arm)?)
}

/// The file name of a path, for metadata that must not depend on where it was run.
pub(crate) fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The stem of a path's file name, or `default` where it has none.
pub(crate) fn stem(path: &Path, default: &str) -> String {
    path.file_stem()
        .map_or_else(|| default.to_string(), |s| s.to_string_lossy().into_owned())
}

/// Prints `doc` as a command's `--json` document: pretty, and a newline after it.
pub(crate) fn print_json(
    out: &mut dyn std::io::Write,
    doc: &impl serde::Serialize,
) -> Result<(), CliError> {
    serde_json::to_writer_pretty(&mut *out, doc)?;
    writeln!(out)?;
    Ok(())
}
