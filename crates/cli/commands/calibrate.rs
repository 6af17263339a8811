//! `pioneer-arm calibrate --port PATH`: an arm description from the arm's ARMINFO.

use std::io::Write;

use arm::Arm;
use executor::run::{RunOptions, read_arm_info};

use crate::Outcome;
use crate::args::CalibrateArgs;
use crate::error::CliError;

pub(crate) fn run(arm: &Arm, a: &CalibrateArgs, out: &mut dyn Write) -> Result<Outcome, CliError> {
    if let Some(path) = &a.output {
        output::check_destination(path)?;
    }
    let mut port = executor::link::open(&a.port, a.baud).map_err(|e| CliError::Port {
        port: a.port.clone(),
        reason: e.to_string(),
    })?;
    let opts = RunOptions {
        baud: a.baud,
        ..RunOptions::default()
    };
    let info = read_arm_info(&mut port, &opts).map_err(|e| CliError::Arm(e.to_string()))?;
    let calibrated =
        executor::calibrate::arm_from_info(arm, &info).map_err(|e| CliError::Arm(e.to_string()))?;
    let text = calibrated.to_toml();
    match &a.output {
        Some(path) => {
            output::write_atomic(path, text.as_bytes())?;
            writeln!(out, "wrote {} (firmware {})", path.display(), info.version)?;
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}
