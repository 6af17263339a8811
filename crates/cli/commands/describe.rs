//! `pioneer-arm describe`: the arm description as commented TOML.

use std::io::Write;

use arm::Arm;

use crate::Outcome;
use crate::error::CliError;

pub(crate) fn run(arm: &Arm, json: bool, out: &mut dyn Write) -> Result<Outcome, CliError> {
    if json {
        super::print_json(out, &arm.description())?;
    } else {
        write!(out, "{}", arm.to_toml())?;
    }
    Ok(Outcome::Success)
}
