//! One module per subcommand.

pub(crate) mod animate;
pub(crate) mod calibrate;
pub(crate) mod calibrate_fit;
pub(crate) mod calibrate_plan;
pub(crate) mod completions;
pub(crate) mod demo;
pub(crate) mod describe;
pub(crate) mod emulate;
pub(crate) mod fk;
pub(crate) mod ik;
pub(crate) mod limits;
pub(crate) mod man;
pub(crate) mod pick_place;
pub(crate) mod reach;
pub(crate) mod report;
pub(crate) mod run;
pub(crate) mod simulate;
pub(crate) mod urdf;
pub(crate) mod weld;
pub(crate) mod workspace;

use std::path::Path;

use arm::Arm;

use crate::error::CliError;

/// The arm of `--arm FILE`, or the embedded nominal arm.
pub(crate) fn load_arm(path: Option<&Path>) -> Result<Arm, CliError> {
    match path {
        None => Ok(Arm::nominal()),
        Some(p) => {
            crate::outputs::note_input(p);
            let text = toml_input::read_text(p).map_err(|source| CliError::ReadArm {
                path: p.to_path_buf(),
                source,
            })?;
            Ok(Arm::from_toml_str(&text, &p.display().to_string())?)
        }
    }
}
