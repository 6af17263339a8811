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
    if let Some(path) = &a.output {
        output::check_destination(path)?;
    }
    let mut port = executor::link::open(port_name, a.baud).map_err(|e| CliError::Port {
        port: port_name.clone(),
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
            let mut outputs = crate::outputs::Outputs::new();
            outputs.text(path, &text)?;
            let written = outputs.commit()?;
            if json {
                let doc = serde_json::json!({
                    "firmware": info.version.to_string(),
                    "description": path.display().to_string(),
                    "written": crate::outputs::written_json(&written),
                });
                serde_json::to_writer_pretty(&mut *out, &doc)?;
                writeln!(out)?;
            } else {
                writeln!(out, "firmware: {}", info.version)?;
                crate::outputs::print_written(out, &written)?;
            }
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}

/// The current time as UTC ISO 8601 (`2026-12-15T20:41:07Z`).
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}
