//! `pioneer-arm report`: one self-contained page per job — the program, its summary
//! numbers, the charts of the planning and simulation commands, and the animation.

use std::io::Write;
use std::path::PathBuf;

use arm::Arm;
use report::AnimationOptions;
use report::job::{Job, page_in};

use crate::Outcome;
use crate::args::ReportArgs;
use crate::commands::{animate, weld};
use crate::error::CliError;
use crate::outputs::Outputs;

/// The default animation at playback `speed` (the `--speed` flag), checked.
pub(crate) fn animation_options(speed: f64) -> Result<AnimationOptions, CliError> {
    let opts = AnimationOptions {
        speed,
        ..AnimationOptions::default()
    };
    opts.check().map_err(|reason| CliError::BadArgument {
        flag: "--speed",
        reason,
    })?;
    Ok(opts)
}

pub(crate) fn run(
    arm: &Arm,
    a: &ReportArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let job = match (&a.task, &a.weld, &a.program) {
        (Some(t), None, None) => Job::Task(animate::load_task(t)?, super::file_name(t)),
        (None, Some(w), None) => Job::Weld(weld::load_job(w)?, super::file_name(w)),
        (None, None, Some(p)) => Job::program(super::read_program(p, arm)?, p),
        _ => {
            return Err(CliError::BadArgument {
                flag: "--task/--weld/--program",
                reason: "give exactly one of them".to_string(),
            });
        }
    };
    let name = job.name();
    let source = [&a.task, &a.weld, &a.program]
        .into_iter()
        .flatten()
        .next()
        .map_or_else(PathBuf::new, Clone::clone);
    let dir = crate::outputs::side_dir(a.out.as_deref(), None, &name, &source)?;
    let opts = animation_options(a.speed)?;
    // The program, the charts, the animation and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let staged = outputs.dir(&dir, &crate::outputs::label("the report", "--out", &dir))?;
    let bar = crate::progress::steps(job.steps());
    let step = std::sync::Mutex::new(String::new());
    let env = crate::commands::pick_place::environment(a.scene.as_deref(), a.deck.as_deref())?;
    let page = page_in(
        arm,
        job,
        &env,
        (&staged, None),
        &opts,
        &|m| {
            if let Ok(mut s) = step.lock() {
                if !s.is_empty() {
                    bar.inc(1);
                }
                *s = m.to_string();
            }
            bar.set_message(m.to_string());
        },
        &|done, all| {
            if let Ok(s) = step.lock() {
                bar.set_message(format!("{s} {done}/{all} frames"));
            }
        },
    );
    match &page {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => bar.finish_and_clear(),
    }
    let mut page = outputs.check(page.map_err(CliError::from))?;
    page.index = outputs.dest(&page.index);
    let written = outputs.commit()?;
    if json {
        let mut doc = page.to_json();
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for (k, v) in &page.headline {
        writeln!(out, "{k}: {v}")?;
    }
    writeln!(out, "report: {}", page.index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
