//! `pioneer-arm weld JOB.toml -o program.csv`: plan a weld along a seam.

use std::io::Write;
use std::path::Path;

use arm::Arm;
use planning::weld::WeldJob;
use planning::weld::plan::{self, StageSummary, WeldOptions, WeldPlan};

use crate::Outcome;
use crate::args::WeldArgs;
use crate::error::CliError;
use crate::outputs::Outputs;
use crate::table::{Table, f};

/// Reads and checks a weld job file.
pub(crate) fn load_job(path: &Path) -> Result<WeldJob, CliError> {
    let text = super::read_input(path)?;
    Ok(WeldJob::from_toml_str(&text, &path.display().to_string())?)
}

pub(crate) fn run(
    arm: &Arm,
    a: &WeldArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let job = load_job(&a.job)?;
    let opts = WeldOptions {
        skip_unreachable: a.skip_unreachable,
        ..WeldOptions::default()
    };
    let plan = plan::plan(arm, &job, &opts, &super::file_name(&a.job))?;
    if let Some(i) = a.fig11_point
        && i >= plan.points.len()
    {
        return Err(CliError::BadArgument {
            flag: "--fig11-point",
            reason: format!(
                "the seam has points 0..{}, got {i}",
                plan.points.len().saturating_sub(1)
            ),
        });
    }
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
    let files = if a.no_charts {
        Vec::new()
    } else {
        let staged = outputs.dir(&dir, &crate::outputs::label("the charts", "--out", &dir))?;
        let files = outputs.check(report::weld::write(
            arm,
            &job,
            &plan,
            a.fig11_point,
            &staged,
        ))?;
        files.iter().map(|f| outputs.dest(f)).collect()
    };
    let written = outputs.commit()?;
    if json {
        let mut doc = plan.to_json();
        doc["program"] = serde_json::json!(path.display().to_string());
        doc["charts"] = files.iter().map(|p| p.display().to_string()).collect();
        doc["written"] = crate::outputs::written_json(&written);
        doc["fig11"] = serde_json::json!(
            a.fig11_point
                .and_then(|i| planning::weld::figures::fig11(arm, &job, &plan, i))
                .map(|f| f.to_json())
        );
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    summary(&job, &plan, &path, out)?;
    if a.points {
        writeln!(out)?;
        points_table(&plan, out)?;
    }
    writeln!(out)?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}

fn stage_rows(t: &mut Table, name: &str, s: &StageSummary) {
    for (what, spread, scale, unit) in [
        ("|l* - l_CL1|", s.residual_m, 1e3, "mm"),
        ("tip error", s.tip_error_m, 1e3, "mm"),
        (
            "torch error",
            s.torch_error_rad,
            180.0 / std::f64::consts::PI,
            "deg",
        ),
        ("tip error, ticks", s.tip_error_quantised_m, 1e3, "mm"),
        (
            "torch error, ticks",
            s.torch_error_quantised_rad,
            180.0 / std::f64::consts::PI,
            "deg",
        ),
    ] {
        t.row([
            name.to_string(),
            format!("{what} [{unit}]"),
            format!("{:.3e}", spread.max * scale),
            format!("{:.3e}", spread.rms * scale),
        ]);
    }
}

fn summary(
    job: &WeldJob,
    plan: &WeldPlan,
    path: &Path,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    writeln!(out, "{}", plan.verdict)?;
    writeln!(
        out,
        "program: {} ({} keyframes, {:.2} s)",
        path.display(),
        plan.program.keyframes.len(),
        plan.duration_s
    )?;
    writeln!(
        out,
        "seam: {:.1} mm, {} points in {} pass(es) after {} densification round(s); {} planar",
        job.seam.length() * 1e3,
        plan.points.len(),
        plan.passes.len(),
        plan.rounds,
        plan.points.iter().filter(|p| p.planar).count()
    )?;
    writeln!(
        out,
        "wire tip off the seam between keyframes, the fitted angles before ticks: {:.3} mm (tolerance {:.3} mm)",
        plan.max_interpolation_error_m * 1e3,
        job.tolerance_m * 1e3,
    )?;
    writeln!(
        out,
        "fit: {} SCP iterations ({} accepted), {} variables, {} rows; max |l* - l_CL1| {:.2e} m",
        plan.fit.iterations,
        plan.fit.accepted,
        plan.fit.variables,
        plan.fit.rows,
        plan.fit.max_residual_m
    )?;
    let [t1, t3, t2] = plan.stage_times_s;
    writeln!(
        out,
        "stage times: sweep {:.1} ms, fit {:.1} ms, branch choice {:.2} ms",
        t1 * 1e3,
        t2 * 1e3,
        t3 * 1e3
    )?;
    let v = &plan.verdict;
    writeln!(
        out,
        "path: {} seam states; the wire tip {:.3} mm max, {:.3} mm RMS off the seam at every commanded state; best tube the ticks allow {:.3} mm; the wire {:.2} deg max from the torch{}",
        v.states,
        v.worst_between_m * 1e3,
        v.rms_m * 1e3,
        plan.path.best_tube_m * 1e3,
        v.worst_wire_rad.to_degrees(),
        if job.cone_rad > 0.0 {
            format!(" (cone {:.1} deg)", job.cone_rad.to_degrees())
        } else {
            String::new()
        }
    )?;
    writeln!(out, "{}", v.travel_words())?;
    writeln!(
        out,
        "search: {} tick vectors evaluated in {:.1} ms",
        plan.path.passes.iter().map(|p| p.evaluated).sum::<usize>(),
        plan.path.search_s * 1e3
    )?;
    for note in plan.notes(job) {
        writeln!(out, "{note}")?;
    }
    writeln!(out)?;
    let mut t = Table::new(["stage", "quantity", "max", "rms"]);
    stage_rows(&mut t, "1: sweep", &plan.stage1);
    stage_rows(&mut t, "final", &plan.fitted);
    write!(out, "{}", t.render())?;
    Ok(())
}

fn points_table(plan: &WeldPlan, out: &mut dyn Write) -> Result<(), CliError> {
    let mut t = Table::new([
        "point",
        "s [mm]",
        "theta1 [deg]",
        "theta [deg]",
        "res1 [m]",
        "res [m]",
        "tip [mm]",
        "tip ticks [mm]",
        "torch ticks [deg]",
        "motion [deg]",
    ]);
    for p in &plan.points {
        t.row([
            p.index.to_string(),
            f(p.s_m * 1e3, 2),
            f(p.theta_rad[0].to_degrees(), 3),
            f(p.theta_rad[1].to_degrees(), 3),
            format!("{:.1e}", p.stage1.residual_m),
            format!("{:.1e}", p.fitted.residual_m),
            format!("{:.1e}", p.fitted.tip_error_m * 1e3),
            f(p.fitted.tip_error_quantised_m * 1e3, 3),
            f(p.fitted.torch_error_quantised_rad.to_degrees(), 3),
            f(p.joint_motion_rad.to_degrees(), 3),
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(())
}
