//! `pioneer-arm urdf [-o FILE]`: the arm as URDF (ROS, RViz, MoveIt), with the toolkit's
//! frames and limits; the joint positions are the model angles (docs/urdf.md).

use std::io::Write;

use arm::Arm;

use crate::Outcome;
use crate::args::UrdfArgs;
use crate::error::CliError;

pub(crate) fn run(arm: &Arm, a: &UrdfArgs, out: &mut dyn Write) -> Result<Outcome, CliError> {
    let text = arm.to_urdf();
    match &a.output {
        Some(path) => {
            output::write_atomic(path, text.as_bytes())?;
            writeln!(out, "wrote {}", path.display())?;
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}
