//! `pioneer-arm report`: one self-contained page per job — the program, its summary
//! numbers, the charts of the planning and simulation commands, and the animation.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use arm::chain::ChainArm;
use report::job::{Job, Page, PageError, Parts, page_in, program_page};
use report::{AnimationOptions, Overlay};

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
    let env = crate::commands::pick_place::environment(a.scene.as_deref(), a.deck.as_deref())?;
    let steps = job.steps();
    write_page(a, &name, steps, json, out, |dir, opts, progress, frames| {
        page_in(arm, job, &env, (dir, None), opts, progress, frames)
    })
}

/// `report` for a chain arm: a task's page (planned with the gripper down), a weld's
/// (the wire along the roll axis, within the job's cone) or a program's.
pub(crate) fn run_chain(
    arm: &ChainArm,
    a: &ReportArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let env = crate::commands::pick_place::environment(a.scene.as_deref(), a.deck.as_deref())?;
    match (&a.task, &a.weld, &a.program) {
        (Some(t), None, None) => {
            let task = animate::load_task(t)?;
            let plan =
                planning::chain_pick_place::plan_chain(arm, &task, &env, &super::file_name(t))
                    .map_err(|e| CliError::BadArgument {
                        flag: "--task",
                        reason: format!("{}: {e}", t.display()),
                    })?;
            let parts = Parts {
                headline: report::job::chain_task_headline(arm, &task, &plan, &env),
                ..Parts::default()
            };
            let mut overlay = report::job::task_overlay(&task);
            overlay.tool_path = Some(report::tool_path(arm, &plan.program));
            write_page(
                a,
                &task.name,
                3,
                json,
                out,
                |dir, opts, progress, frames| {
                    program_page(
                        arm,
                        &task.name,
                        &plan.program,
                        overlay,
                        &env,
                        (dir, None),
                        opts,
                        parts,
                        progress,
                        frames,
                    )
                },
            )
        }
        (None, None, Some(path)) => {
            let program = super::read_program(path, arm)?;
            let name = program
                .meta("task")
                .map(str::to_string)
                .unwrap_or_else(|| super::stem(path, "program"));
            let parts = Parts {
                headline: vec![("arm".to_string(), arm.name.clone())],
                ..Parts::default()
            };
            write_page(a, &name, 3, json, out, |dir, opts, progress, frames| {
                // As the Pioneer's page of a program: the arm alone.
                program_page(
                    arm,
                    &name,
                    &program,
                    Overlay::default(),
                    &env,
                    (dir, None),
                    opts,
                    parts,
                    progress,
                    frames,
                )
            })
        }
        (None, Some(w), None) => {
            let job = weld::load_job(w)?;
            let plan = planning::chain_weld::plan_chain_weld(arm, &job, &super::file_name(w))
                .map_err(|e| CliError::BadArgument {
                    flag: "--weld",
                    reason: format!("{}: {e}", w.display()),
                })?;
            let overlay = report::job::weld_overlay(&job);
            write_page(a, &job.name, 4, json, out, |dir, opts, progress, frames| {
                progress(&format!("{}: weld charts", job.name));
                let parts = report::job::chain_weld_parts(arm, &job, &plan, dir)?;
                program_page(
                    arm,
                    &job.name,
                    &plan.program,
                    overlay,
                    &env,
                    (dir, None),
                    opts,
                    parts,
                    progress,
                    frames,
                )
            })
        }
        _ => Err(CliError::BadArgument {
            flag: "--task/--weld/--program",
            reason: "give exactly one of them".to_string(),
        }),
    }
}

/// Makes the page `page` draws into the staged directory of job `name` (`--out`, or
/// reports/<name>/), with a progress bar of `steps`, and prints its headline and files.
fn write_page(
    a: &ReportArgs,
    name: &str,
    steps: u64,
    json: bool,
    out: &mut dyn Write,
    page: impl FnOnce(
        &Path,
        &AnimationOptions,
        &dyn Fn(&str),
        &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Page, PageError>,
) -> Result<Outcome, CliError> {
    let source = [&a.task, &a.weld, &a.program]
        .into_iter()
        .flatten()
        .next()
        .map_or_else(PathBuf::new, Clone::clone);
    let dir = crate::outputs::side_dir(a.out.as_deref(), None, name, &source)?;
    let opts = animation_options(a.speed)?;
    // The program, the charts, the animation and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let staged = outputs.dir(&dir, &crate::outputs::label("the report", "--out", &dir))?;
    let bar = crate::progress::steps(steps);
    let step = std::sync::Mutex::new(String::new());
    let page = page(
        &staged,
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
