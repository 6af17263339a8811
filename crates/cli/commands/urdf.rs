//! `pioneer-arm urdf [-o FILE]`: the arm as URDF (ROS, RViz, MoveIt), with the toolkit's
//! frames and limits; the joint positions are the model angles (docs/urdf.md).

use std::io::Write;

use arm::Arm;

use crate::Outcome;
use crate::args::UrdfArgs;
use crate::error::CliError;

pub(crate) fn run(
    arm: &Arm,
    a: &UrdfArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    write_urdf(&arm.to_urdf(), a, json, out)
}

/// Writes a URDF to `-o FILE` (or standard output).
pub(crate) fn write_urdf(
    text: &str,
    a: &UrdfArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    match &a.output {
        Some(path) => {
            let path = &crate::outputs::as_written(path);
            let mut outputs = crate::outputs::Outputs::new();
            outputs.text(path, &crate::outputs::label("the URDF", "-o", path), text)?;
            let written = outputs.commit()?;
            if json {
                let doc = serde_json::json!({
                    "urdf": path.display().to_string(),
                    "written": crate::outputs::written_json(&written),
                });
                super::print_json(out, &doc)?;
            } else {
                crate::outputs::print_written(out, &written)?;
            }
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}
