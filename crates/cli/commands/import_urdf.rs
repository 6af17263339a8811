//! `pioneer-arm import-urdf FILE [-o ARM.toml]`: an arm description from a URDF.

use std::io::Write;

use crate::Outcome;
use crate::args::ImportUrdfArgs;
use crate::error::CliError;

pub(crate) fn run(
    a: &ImportUrdfArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let text = super::read_input(&a.urdf)?;
    let file = a.urdf.display().to_string();
    let imported =
        arm::chain::import_urdf_report(&text, &file, a.tool_link.as_deref(), a.name.as_deref())?;
    let toml = imported.to_toml();
    let arm = &imported.arm;
    let s = arm.structure();
    match &a.output {
        Some(path) => {
            let path = &crate::outputs::as_written(path);
            let mut outputs = crate::outputs::Outputs::new();
            outputs.text(
                path,
                &crate::outputs::label("the arm description", "-o", path),
                &toml,
            )?;
            let written = outputs.commit()?;
            if json {
                let doc = serde_json::json!({
                    "arm": arm.name,
                    "structure": s.kind(),
                    "joints": arm.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
                    "tool_link": arm.tool.link,
                    "gripper": arm.gripper.as_ref().map(|g| g.name.as_str()),
                    "bodies": arm.bodies().iter().map(|b| b.link.as_str()).collect::<Vec<_>>(),
                    "bodies_left_out": imported.left_out.iter().map(|l| serde_json::json!({
                        "link": l.link,
                        "reason": l.reason.to_string(),
                    })).collect::<Vec<_>>(),
                    "description": path.display().to_string(),
                    "written": crate::outputs::written_json(&written),
                });
                super::print_json(out, &doc)?;
            } else {
                let names: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
                writeln!(
                    out,
                    "{}: {} arm, joints {}, tool link {}",
                    arm.name,
                    s.kind(),
                    names.join(", "),
                    arm.tool.link
                )?;
                for l in &imported.left_out {
                    writeln!(out, "no body for {}: {}", l.link, l.reason)?;
                }
                crate::outputs::print_written(out, &written)?;
            }
        }
        None => write!(out, "{toml}")?,
    }
    Ok(Outcome::Success)
}
