//! `pioneer-arm calibrate`: an arm description from the arm's ARMINFO (`--port`), fitted
//! to measured poses (`--fit`, in `calibrate_fit`), or the poses to measure (`--plan`, in
//! `calibrate_plan`).

use std::io::Write;

use arm::Arm;
use executor::run::{RunOptions, read_arm_info};

use crate::Outcome;
use crate::args::CalibrateArgs;
use crate::error::CliError;

pub(crate) fn run(
    arm: &Arm,
    a: &CalibrateArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if let Some(path) = &a.fit {
        return super::calibrate_fit::run(arm, a, path, json, out);
    }
    if let Some(n) = a.plan {
        return super::calibrate_plan::run(arm, a, n, json, out);
    }
    let Some(port_name) = &a.port else {
        return Err(CliError::BadArgument {
            flag: "--port",
            reason: "give --port, --fit or --plan".to_string(),
        });
    };
    // The port is read and written: the description may not be it, nor any input.
    crate::outputs::note_input(std::path::Path::new(port_name));
    if let Some(path) = &a.output {
        let label = crate::outputs::label("the description", "-o", path);
        crate::outputs::Outputs::new().check_file(path, &label)?;
    }
    super::run::pioneer_protocol(a.protocol)?;
    let baud = a.protocol.baud(a.baud)?;
    let mut port = executor::link::open(port_name, baud).map_err(|e| CliError::Port {
        port: port_name.clone(),
        reason: e.to_string(),
    })?;
    let opts = RunOptions {
        baud,
        ..RunOptions::default()
    };
    let info = read_arm_info(&mut port, &opts).map_err(|e| CliError::Arm(e.to_string()))?;
    let calibrated =
        executor::calibrate::arm_from_info(arm, &info).map_err(|e| CliError::Arm(e.to_string()))?;
    let text = calibrated.to_toml();
    match &a.output {
        Some(path) => {
            let mut outputs = crate::outputs::Outputs::new();
            outputs.text(
                path,
                &crate::outputs::label("the description", "-o", path),
                &text,
            )?;
            let written = outputs.commit()?;
            if json {
                let doc = serde_json::json!({
                    "firmware": info.version.to_string(),
                    "description": path.display().to_string(),
                    "written": crate::outputs::written_json(&written),
                });
                super::print_json(out, &doc)?;
            } else {
                writeln!(out, "firmware: {}", info.version)?;
                crate::outputs::print_written(out, &written)?;
            }
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}
