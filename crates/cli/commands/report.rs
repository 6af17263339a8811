//! `pioneer-arm report`: one self-contained page per job — the program, its summary
//! numbers, the charts of the planning and simulation commands, and the animation.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use collision::Environment;
use planning::pick_place::{Order, PlanOptions, Task};
use planning::weld::WeldJob;
use program::{Checks, Program, Trace};
use report::{AnimationOptions, HtmlReport, HtmlSection, Overlay};

use crate::Outcome;
use crate::args::ReportArgs;
use crate::commands::{animate, weld, weld_charts};
use crate::error::CliError;
use crate::outputs::Outputs;

/// The chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);

/// What a page is made from.
pub(crate) enum Job {
    /// A pick-and-place task, planned here.
    Task(Task, String),
    /// A weld job, planned here.
    Weld(WeldJob, String),
    /// A program as it is.
    Program(Program, String),
}

/// What a page holds, for a page above it.
pub(crate) struct Page {
    /// The job's name.
    pub name: String,
    /// The page \[path\].
    pub index: PathBuf,
    /// The headline numbers.
    pub headline: Vec<(String, String)>,
    /// The key-frame strip (relative to the page's directory).
    pub strip: PathBuf,
}

fn rel(dir: &Path, p: &Path) -> PathBuf {
    p.strip_prefix(dir)
        .map_or_else(|_| p.to_path_buf(), Path::to_path_buf)
}

/// Plans (when needed), simulates, charts and animates `job` into `dir`, and writes
/// `dir/index.html`. `dir` is a staged directory (see `outputs`): it exists, and what
/// lands in it is committed by the caller. `progress(message)` is told each step; `frames(done, all)` the
/// animation's progress. `up` is the page above this one (the demo's index), if any.
pub(crate) fn page(
    arm: &Arm,
    job: Job,
    dir: &Path,
    up: Option<(String, PathBuf)>,
    opts: &AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, CliError> {
    page_in(
        arm,
        job,
        &PlanOptions::default().env,
        (dir, up),
        opts,
        progress,
        frames,
    )
}

/// [`page`] among the surroundings `env` (a task is planned among them; their boxes are
/// drawn).
pub(crate) fn page_in(
    arm: &Arm,
    job: Job,
    env: &Environment,
    (dir, up): (&Path, Option<(String, PathBuf)>),
    opts: &AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, CliError> {
    let mut headline: Vec<(String, String)> = vec![("arm".to_string(), arm.name.clone())];
    let mut sections = Vec::new();
    let program_path = dir.join("program.csv");
    let mut weld_charts_written = false;
    let (name, program, overlay): (String, Program, Overlay) = match job {
        Job::Task(task, source) => {
            progress(&format!("{}: planning", task.name));
            let plan = planning::pick_place::plan_with(
                &task,
                arm,
                &source,
                &PlanOptions {
                    env: env.clone(),
                    order: Order::File,
                },
            )?;
            let s = &plan.summary;
            // The verdict first: the planner refuses a task that breaks the margin, so a
            // page exists only for a program that keeps it.
            headline.push((
                "clearance margin".to_string(),
                if s.least_margin_bound_m.is_finite() {
                    format!(
                        "kept: {:.1} mm at the nearest commanded state, at least {:.1} mm between states (margin {:.1} mm, from scene boxes and other objects)",
                        s.least_margin_clearance_m * 1e3,
                        s.least_margin_bound_m * 1e3,
                        s.clearance_margin_m * 1e3
                    )
                } else {
                    format!(
                        "kept: no scene box or other object is near (margin {:.1} mm)",
                        s.clearance_margin_m * 1e3
                    )
                },
            ));
            headline.push((
                "scene".to_string(),
                if env.fixed.is_empty() {
                    "no boxes".to_string()
                } else {
                    env.fixed
                        .iter()
                        .map(|f| format!("`{}`", f.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            ));
            headline.push(("cycle time".to_string(), format!("{:.3} s", s.cycle_time_s)));
            headline.push(("keyframes".to_string(), s.keyframes.to_string()));
            headline.push((
                "straight descents and lifts within".to_string(),
                format!("{:.3} mm", s.max_line_deviation_m * 1e3),
            ));
            if let Some(w) = s.worst_quantisation() {
                headline.push((
                    "worst quantisation error at a pick or place point".to_string(),
                    format!("{:.3} mm ({} {})", w.error_m * 1e3, w.object, w.point),
                ));
            }
            for h in s.approach.iter().filter(|h| h.limited_by.is_some()) {
                headline.push((
                    format!("{} {}: descent from", h.object, h.point),
                    format!(
                        "{:.4} m, below the clearance height {:.4} m",
                        h.height_m, task.clearance_height_m
                    ),
                ));
            }
            let around = s.transfers.iter().filter(|t| t.waypoints > 0).count();
            headline.push((
                "transfers".to_string(),
                format!(
                    "{} straight in joint space, {around} around obstacles",
                    s.transfers.len() - around
                ),
            ));
            for o in &s.objects {
                headline.push((
                    format!("smallest clearance to {}", o.object),
                    format!("{:.1} mm ({})", o.clearance_m * 1e3, o.at),
                ));
            }
            for b in &s.scene {
                headline.push((
                    format!("smallest clearance to scene box `{}`", b.name),
                    format!("{:.1} mm ({})", b.clearance_m * 1e3, b.at),
                ));
            }
            headline.push((
                "collision check".to_string(),
                format!(
                    "every commanded state and the motion between them, {} configurations measured: clear",
                    s.checked_configurations
                ),
            ));
            let mut overlay = animate::task_overlay(&task);
            overlay.tool_path = Some(report::tool_path(arm, &plan.program));
            (task.name.clone(), plan.program, overlay)
        }
        Job::Weld(job, source) => {
            progress(&format!("{}: planning the weld", job.name));
            let plan = planning::weld::plan::plan(arm, &job, &Default::default(), &source)?;
            headline.push((
                "seam".to_string(),
                format!(
                    "{:.1} mm, {} points, {} pass(es)",
                    job.seam.length() * 1e3,
                    plan.points.len(),
                    plan.passes.len()
                ),
            ));
            headline.push(("program".to_string(), format!("{:.2} s", plan.duration_s)));
            headline.push((
                "max |l* − l_ČL1|: stage 1 → final".to_string(),
                format!(
                    "{:.2e} m → {:.2e} m",
                    plan.stage1.residual_m.max, plan.fitted.residual_m.max
                ),
            ));
            headline.push((
                "wire tip off the seam, max: angles / ticks".to_string(),
                format!(
                    "{:.2e} mm / {:.3} mm",
                    plan.fitted.tip_error_m.max * 1e3,
                    plan.fitted.tip_error_quantised_m.max * 1e3
                ),
            ));
            headline.push((
                "wire tip as programmed in ticks: max / rms (best in the searched box, max)"
                    .to_string(),
                format!(
                    "{:.3} / {:.3} mm ({:.3} mm)",
                    plan.programmed.programmed_tip_error_m.max * 1e3,
                    plan.programmed.programmed_tip_error_m.rms * 1e3,
                    plan.programmed.lattice_bound_m.max * 1e3
                ),
            ));
            headline.push((
                "wire tip between keyframes, tick by tick: max / rms".to_string(),
                format!(
                    "{:.3} / {:.3} mm",
                    plan.programmed.interpolated_tip_error_m.max * 1e3,
                    plan.programmed.interpolated_tip_error_m.rms * 1e3
                ),
            ));
            headline.push((
                "fit".to_string(),
                format!(
                    "{} SCP iterations, {:.1} ms",
                    plan.fit.iterations,
                    plan.stage_times_s[2] * 1e3
                ),
            ));
            // The program first: it is validated as it is written, before any chart.
            plan.program.write(&program_path, arm)?;
            progress(&format!("{}: weld charts", job.name));
            let files = weld_charts::write(arm, &job, &plan, None, dir)?;
            weld_charts_written = true;
            let pngs: Vec<PathBuf> = files
                .iter()
                .filter(|p| p.extension().is_some_and(|e| e == "png"))
                // The inputs are charted with the simulation below.
                .filter(|p| p.file_stem().is_some_and(|s| s != "inputs"))
                .map(|p| rel(dir, p))
                .collect();
            sections.push(HtmlSection {
                heading: "Welding: the three stages".to_string(),
                text: "The paper's Fig. 11 at the middle point (l*_ČL1 against the gripper direction θ, the real l_ČL1 as a line, the roots marked), the same as a heat strip over the seam, the wire tip as programmed against the seam, the errors and θ along the seam, and the wire tip as programmed in ticks against the tolerance (with the best tick vector of each point's searched box and the tick-by-tick motion to the next keyframe).".to_string(),
                images: pngs,
                links: vec![("every seam point (CSV)".to_string(), PathBuf::from("points.csv"))],
                ..Default::default()
            });
            let overlay = animate::weld_overlay(&job);
            (job.name.clone(), plan.program, overlay)
        }
        Job::Program(p, name) => (name, p, Overlay::default()),
    };
    let mut overlay = overlay;
    overlay.boxes = env.fixed.iter().map(|f| f.shape).collect();
    // As `animate` frames it by default: a weld's seam in close-up.
    let opts = AnimationOptions {
        framing: report::Framing::for_overlay(&overlay),
        ..*opts
    };
    opts.check_program(&program)
        .map_err(|reason| CliError::BadArgument {
            flag: "--speed",
            reason,
        })?;
    program.write(&program_path, arm)?;
    progress(&format!("{name}: simulating"));
    let trace = Trace::sample(&program, arm, 100.0);
    let checks = Checks::measure(&program, &trace);
    headline.push((
        "tool path".to_string(),
        format!(
            "{:.3} m in {:.2} s",
            trace.path_length_m(),
            program.duration_s()
        ),
    ));
    if let Some(w) = checks.worst_line() {
        headline.push((
            "worst straight-line deviation".to_string(),
            format!("{:.3} mm ({})", w.max_deviation_m * 1e3, w.label),
        ));
    }
    let mut sim = Vec::new();
    for (file, chart) in [
        ("inputs", report::inputs_chart(&program, &name)),
        (
            "path-side",
            report::side_view_chart(&trace, &program, &name),
        ),
        ("path-top", report::top_view_chart(&trace, &program, &name)),
    ] {
        let png = dir.join(file).with_extension("png");
        // The weld charts already drew the inputs.
        if !(file == "inputs" && weld_charts_written) {
            report::render(&chart, &dir.join(file), SIZE)?;
        }
        sim.push(rel(dir, &png));
    }
    progress(&format!("{name}: animating"));
    let gif = dir.join("animation.gif");
    let strip = dir.join("keyframes.png");
    let a = report::animate_gif_with_progress(arm, &program, &overlay, &opts, &gif, frames)?;
    let k = report::key_frame_strip(arm, &program, &overlay, &opts, &strip)?;
    headline.push((
        "animation".to_string(),
        format!(
            "{} frames, {:.1} s at {}× speed",
            a.frames, a.playback_s, a.speed
        ),
    ));
    sections.insert(
        0,
        HtmlSection {
            heading: "Animation".to_string(),
            text: format!(
                "The arm as 3D solids from its description, driven by the six inputs (the paper's Figs. 7 and 9); key frames at t = {} s.",
                k.times_s.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", ")
            ),
            images: vec![PathBuf::from("animation.gif"), PathBuf::from("keyframes.png")],
            links: vec![("the program (CSV)".to_string(), PathBuf::from("program.csv"))],
            ..Default::default()
        },
    );
    sections.insert(
        1,
        HtmlSection {
            heading: "Inputs and tool path".to_string(),
            text: "The six servo inputs over time (the paper's Fig. 5) and the tool point's path, sampled at 100 Hz through the same interpolation the servos follow.".to_string(),
            images: sim,
            links: Vec::new(),
            ..Default::default()
        },
    );
    let page = HtmlReport {
        title: format!("{name}: pioneer-arm report"),
        intro: format!("Generated by pioneer-arm for {}.", arm.name),
        headline: headline.clone(),
        sections,
        up,
    };
    let index = report::write_index(&page, dir)?;
    Ok(Page {
        name,
        index,
        headline,
        strip: PathBuf::from("keyframes.png"),
    })
}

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

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

pub(crate) fn run(
    arm: &Arm,
    a: &ReportArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let job = match (&a.task, &a.weld, &a.program) {
        (Some(t), None, None) => Job::Task(animate::load_task(t)?, file_name(t)),
        (None, Some(w), None) => Job::Weld(weld::load_job(w)?, file_name(w)),
        (None, None, Some(p)) => {
            crate::outputs::note_input(p);
            let program = Program::read(p, arm)?;
            let name = program
                .meta("task")
                .map(str::to_string)
                .or_else(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .unwrap_or_else(|| "program".to_string());
            Job::Program(program, name)
        }
        _ => {
            return Err(CliError::BadArgument {
                flag: "--task/--weld/--program",
                reason: "give exactly one of them".to_string(),
            });
        }
    };
    let name = match &job {
        Job::Task(t, _) => t.name.clone(),
        Job::Weld(j, _) => j.name.clone(),
        Job::Program(_, n) => n.clone(),
    };
    let dir = crate::outputs::side_dir(a.out.as_deref(), None, &name);
    let opts = animation_options(a.speed)?;
    // The program, the charts, the animation and the page land together, or not at all.
    let mut outputs = Outputs::new();
    let staged = outputs.dir(&dir)?;
    // One step per message of `page`, and the page itself.
    let steps = match &job {
        Job::Task(..) => 4,
        Job::Weld(..) => 5,
        Job::Program(..) => 3,
    };
    let bar = crate::progress::steps(steps);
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
    let mut page = outputs.check(page)?;
    page.index = outputs.dest(&page.index);
    let written = outputs.commit()?;
    if json {
        let doc = serde_json::json!({
            "name": page.name,
            "index": page.index.display().to_string(),
            "headline": page.headline,
            "written": crate::outputs::written_json(&written),
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    for (k, v) in &page.headline {
        writeln!(out, "{k}: {v}")?;
    }
    writeln!(out, "report: {}", page.index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
