//! `pioneer-arm --arm so101.toml weld JOB.toml`: a chain arm's weld, the wire along the
//! roll axis within the job's cone (planning::chain_weld), and its two charts.

use std::io::Write;

use arm::chain::ChainArm;
use planning::chain_weld::plan_chain_weld;

use crate::Outcome;
use crate::args::WeldArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

/// The chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);

pub(crate) fn run(
    arm: &ChainArm,
    a: &WeldArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    for (set, flag) in [
        (a.skip_unreachable, "--skip-unreachable"),
        (a.points, "--points"),
        (a.fig11_point.is_some(), "--fig11-point"),
    ] {
        if set {
            return Err(CliError::BadArgument {
                flag,
                reason: format!(
                    "{} is a chain arm: its weld has no θ sweep (the paper's Fig. 11 and seam \
                     points are the Pioneer Arm's); the whole seam is welded or refused",
                    arm.name
                ),
            });
        }
    }
    let job = super::weld::load_job(&a.job)?;
    let plan = plan_chain_weld(arm, &job, &super::file_name(&a.job)).map_err(|e| {
        CliError::BadArgument {
            flag: "JOB",
            reason: format!("{}: {e}", a.job.display()),
        }
    })?;
    let path =
        crate::outputs::as_written(a.output.as_deref().unwrap_or(&a.job.with_extension("csv")));
    let dir = crate::outputs::side_dir(a.out.as_deref(), Some(&path), &job.name, &a.job)?;
    // The program and the charts land together, or not at all.
    let mut outputs = Outputs::new();
    outputs.program(
        &plan.program,
        &path,
        &crate::outputs::label("the program", "-o", &path),
        arm,
    )?;
    let mut files = Vec::new();
    if !a.no_charts {
        let staged = outputs.dir(&dir, &crate::outputs::label("the charts", "--out", &dir))?;
        for (name, chart) in report::weld::chain_weld_charts(&job, &plan) {
            let drawn = outputs.check(report::render(&chart, &staged.join(name), SIZE))?;
            files.extend(drawn.iter().map(|f| outputs.dest(f)));
        }
    }
    let written = outputs.commit()?;
    if json {
        let mut doc = plan.to_json(&job);
        doc["program"] = serde_json::json!(path.display().to_string());
        doc["charts"] = files.iter().map(|p| p.display().to_string()).collect();
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    writeln!(
        out,
        "{}",
        if plan.holds(&job) {
            format!(
                "verdict: holds: the wire tip within {:.2} mm of the seam and the wire within {:.1}° of the torch at every commanded state",
                job.tolerance_m * 1e3,
                job.cone_rad.to_degrees()
            )
        } else {
            "verdict: misses its tolerance or goes below the desk (written all the same)"
                .to_string()
        }
    )?;
    writeln!(
        out,
        "program: {} ({} keyframes, {} on the seam), {:.3} s",
        path.display(),
        plan.program.keyframes.len(),
        plan.seam_keyframes,
        plan.program.duration_s()
    )?;
    writeln!(
        out,
        "wire tip to seam: at most {:.3} mm over {} commanded states",
        plan.max_tip_error_m * 1e3,
        plan.seam_states.len()
    )?;
    writeln!(
        out,
        "wire to torch: at most {:.2}° (the arm's plane forces up to {:.2}°; cone {:.1}°)",
        plan.max_wire_angle_rad.to_degrees(),
        plan.max_plane_angle_rad.to_degrees(),
        job.cone_rad.to_degrees()
    )?;
    writeln!(
        out,
        "travel speed: {:.2} to {:.2} mm/s (the job asks {:.2})",
        plan.travel_speed_m_s.0 * 1e3,
        plan.travel_speed_m_s.1 * 1e3,
        job.travel_speed_m_s * 1e3
    )?;
    if let Some(desk) = &plan.desk {
        writeln!(out, "{}", desk.describe(&desk.label_in(&plan.program)))?;
    }
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
