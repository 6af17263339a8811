//! One self-contained page per job — the program, its summary numbers, the charts of
//! the planning and simulation commands, and the animation: a pick-and-place task or a
//! weld job planned here, or a program as it is.

mod error;
mod overlay;

use std::path::{Path, PathBuf};

use arm::Arm;
use collision::Environment;
use nalgebra::Vector3;
use planning::pick_place::{Order, PlanOptions, Task};
use planning::weld::WeldJob;
use program::{Checks, Program, Trace};

use crate::PathView;
use crate::animation::{AnimatedArm, AnimationOptions, Overlay};
use crate::html::{HtmlReport, HtmlSection};

pub use error::PageError;
pub use overlay::{task_overlay, weld_overlay};

/// The chart size \[px\].
const SIZE: (u32, u32) = (1000, 600);
/// A weld's seam and the wire tip's path \[m\], drawn on the tool-path charts.
pub type WeldPaths = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);
/// Seam samples of a weld's tool-path charts.
const SEAM_SAMPLES: usize = 400;

/// What a page is made from.
pub enum Job {
    /// A pick-and-place task, planned here, and the name of its file (for messages).
    Task(Task, String),
    /// A weld job, planned here, and the name of its file (for messages).
    Weld(WeldJob, String),
    /// A program as it is, and its name.
    Program(Program, String),
}

/// What a page holds, for a page above it.
pub struct Page {
    /// The job's name.
    pub name: String,
    /// The page \[path\].
    pub index: PathBuf,
    /// The headline numbers.
    pub headline: Vec<(String, String)>,
    /// The key-frame strip (relative to the page's directory).
    pub strip: PathBuf,
    /// What the headline's quantities measure, for the text beside its table (empty when
    /// their names say it).
    pub terms: String,
}

impl Page {
    /// The page as JSON (`report --json`, each page of `demo --json`): its name, its path
    /// and its headline numbers as `[name, value]` pairs.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "name": self.name,
            "index": self.index.display().to_string(),
            "headline": self.headline,
        })
    }
}

impl Job {
    /// A program as it is, named by its `task` metadata, else by the stem of its file
    /// `path` (`program` without one).
    pub fn program(program: Program, path: &Path) -> Job {
        let name = program
            .meta("task")
            .map(str::to_string)
            .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "program".to_string());
        Job::Program(program, name)
    }

    /// The steps of making its page, for a progress bar: one per message [`page`] gives
    /// (planning, the weld charts, simulating, animating), and the page itself.
    pub fn steps(&self) -> u64 {
        match self {
            Job::Task(..) => 4,
            Job::Weld(..) => 5,
            Job::Program(..) => 3,
        }
    }

    /// The job's name: the task's or weld's own, or the program's.
    pub fn name(&self) -> String {
        match self {
            Job::Task(t, _) => t.name.clone(),
            Job::Weld(j, _) => j.name.clone(),
            Job::Program(_, n) => n.clone(),
        }
    }
}

/// `p` relative to `dir` (as it is when it is not inside).
fn rel(dir: &Path, p: &Path) -> PathBuf {
    p.strip_prefix(dir)
        .map_or_else(|_| p.to_path_buf(), Path::to_path_buf)
}

/// Plans (when needed), simulates, charts and animates `job` into `dir`, and writes
/// `dir/index.html`. `dir` exists (the caller decides where and when its files land). `progress(message)` is told each step; `frames(done, all)` the
/// animation's progress. `up` is the page above this one (the demo's index), if any.
pub fn page(
    arm: &Arm,
    job: Job,
    dir: &Path,
    up: Option<(String, PathBuf)>,
    opts: &AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, PageError> {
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
pub fn page_in(
    arm: &Arm,
    job: Job,
    env: &Environment,
    (dir, up): (&Path, Option<(String, PathBuf)>),
    opts: &AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, PageError> {
    let mut headline: Vec<(String, String)> = vec![("arm".to_string(), arm.name.clone())];
    let mut sections = Vec::new();
    let program_path = dir.join("program.csv");
    let mut weld_charts_written = false;
    // A weld's seam and wire-tip path, for the tool-path charts.
    let mut weld_paths: Option<WeldPaths> = None;
    let mut terms = String::new();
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
            // The verdict first (after the arm, which the demo's index shows once for
            // all pages), as `pick-place` prints it, then its three parts.
            headline.push(("verdict".to_string(), s.verdict.headline()));
            let [targets, lines, clearance] = s.verdict.parts();
            for part in [targets, lines, clearance] {
                let (what, words) = part.split_once(": ").unwrap_or(("", part.as_str()));
                headline.push((format!("verdict: {what}"), words.to_string()));
            }
            // The planner refuses a task that breaks the margin, so a page exists only for
            // a program that keeps it.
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
            headline.push(("scene".to_string(), scene_words(env)));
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
            let mut overlay = task_overlay(&task);
            overlay.tool_path = Some(crate::tool_path(arm, &plan.program));
            (task.name.clone(), plan.program, overlay)
        }
        Job::Weld(job, source) => {
            progress(&format!("{}: planning the weld", job.name));
            let plan = planning::weld::plan::plan(arm, &job, &Default::default(), &source)?;
            headline.extend(crate::weld::headline(&job, &plan));
            terms = crate::weld::TERMS.to_string();
            // The program first: it is validated as it is written, before any chart.
            plan.program.write(&program_path, arm)?;
            progress(&format!("{}: weld charts", job.name));
            let files = crate::weld::write(arm, &job, &plan, None, dir)?;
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
                text: "The paper's Fig. 11 at the middle point (l*_ČL1 against the gripper direction θ, the real l_ČL1 as a line, the roots marked), the same as a heat strip over the seam, the wire tip as programmed against the seam, the seam points' errors and θ along the seam, and the path error: the wire tip at every commanded state of the seam against the tolerance, with each pass's best tube.".to_string(),
                images: pngs,
                links: vec![("every seam point (CSV)".to_string(), PathBuf::from("points.csv"))],
                ..Default::default()
            });
            weld_paths = Some((
                planning::weld::figures::seam_samples(&job, SEAM_SAMPLES),
                planning::weld::figures::wire_tip_path(arm, &job, &plan)
                    .into_iter()
                    .map(|(p, _)| p)
                    .collect(),
            ));
            let overlay = weld_overlay(&job);
            (job.name.clone(), plan.program, overlay)
        }
        Job::Program(p, name) => (name, p, Overlay::default()),
    };
    let done = Parts {
        headline,
        sections,
        weld_paths,
        weld_charts_written,
        terms,
    };
    program_page(
        arm,
        &name,
        &program,
        overlay,
        env,
        (dir, up),
        opts,
        done,
        progress,
        frames,
    )
}

/// The scene's boxes by name for a headline (`no boxes` without any).
fn scene_words(env: &Environment) -> String {
    if env.fixed.is_empty() {
        "no boxes".to_string()
    } else {
        env.fixed
            .iter()
            .map(|f| format!("`{}`", f.name))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The headline of a chain arm's pick and place `plan` of `task` among `env`, after the
/// arm: the verdict, the cycle time, the jaws, the lines, the targets, the transfers and
/// the clearances, as `pick-place` prints them.
pub fn chain_task_headline(
    arm: &arm::chain::ChainArm,
    task: &Task,
    plan: &planning::chain_pick_place::ChainPlan,
    env: &Environment,
) -> Vec<(String, String)> {
    let mm = |d: f64| {
        if d.is_finite() {
            format!("{:.1} mm", d * 1e3)
        } else {
            "nothing near".to_string()
        }
    };
    let (states, bound) = plan.least_margin_m();
    let worst = plan
        .target_errors_m
        .iter()
        .map(|(o, p, q)| (o.clone(), p.max(*q)))
        .max_by(|x, y| x.1.total_cmp(&y.1));
    let mut h = vec![
        ("arm".to_string(), arm.name.clone()),
        (
            "verdict".to_string(),
            if plan.holds(task) {
                format!(
                    "holds: every pick and place point within {:.1} mm, no contact",
                    task.motion.target_tolerance_m * 1e3
                )
            } else {
                format!(
                    "misses its target tolerance {:.1} mm",
                    task.motion.target_tolerance_m * 1e3
                )
            },
        ),
        (
            "cycle time".to_string(),
            format!("{:.3} s", plan.cycle_time_s()),
        ),
        (
            "keyframes".to_string(),
            plan.program.keyframes.len().to_string(),
        ),
        (
            "straight descents and lifts within".to_string(),
            format!("{:.3} mm", plan.max_line_deviation_m * 1e3),
        ),
        (
            "jaws".to_string(),
            format!(
                "open at tick {}, {:.1} mm",
                plan.jaw_open,
                arm.jaw_gap_m(arm.jaw_angle(f64::from(plan.jaw_open))) * 1e3
            ),
        ),
    ];
    if let Some((o, e)) = worst {
        h.push((
            "worst tool point error at a pick or place point".to_string(),
            format!("{:.3} mm ({o})", e * 1e3),
        ));
    }
    h.push((
        "transfers".to_string(),
        if plan.via_home.is_empty() {
            "straight in ticks".to_string()
        } else {
            format!("through home: {}", plan.via_home.join("; "))
        },
    ));
    h.push(("scene".to_string(), scene_words(env)));
    h.push((
        "clearance margin".to_string(),
        format!(
            "kept: {} at the nearest commanded state, at least {} between states (margin {:.1} mm, from scene boxes and other objects)",
            mm(states),
            mm(bound),
            plan.check.margin_m * 1e3
        ),
    ));
    for (c, o) in plan.check.block_clearances().iter().zip(&task.objects) {
        if let Some((d, at)) = c {
            h.push((
                format!("smallest clearance to {}", o.name),
                format!("{} ({at})", mm(*d)),
            ));
        }
    }
    h.push((
        "collision check".to_string(),
        format!(
            "every commanded state and the motion between them, {} configurations measured: {}",
            plan.check.samples,
            if plan.check.contacts.is_empty() {
                "clear"
            } else {
                "contact"
            }
        ),
    ));
    h
}

/// The parts of a chain arm's weld page before its program is simulated: the headline
/// (after the arm: the verdict, the tip's error, the wire's angle, the speed) and the
/// section of its two charts, written into `dir`.
pub fn chain_weld_parts(
    arm: &arm::chain::ChainArm,
    job: &WeldJob,
    plan: &planning::chain_weld::ChainWeldPlan,
    dir: &Path,
) -> Result<Parts, PageError> {
    let headline = vec![
        ("arm".to_string(), arm.name.clone()),
        (
            "verdict".to_string(),
            if plan.holds(job) {
                format!(
                    "holds: the wire tip within {:.2} mm of the seam and the wire within {:.1}° of the torch at every commanded state",
                    job.tolerance_m * 1e3,
                    job.cone_rad.to_degrees()
                )
            } else {
                "misses its tolerance".to_string()
            },
        ),
        (
            "wire tip to seam".to_string(),
            format!(
                "at most {:.3} mm over {} commanded states",
                plan.max_tip_error_m * 1e3,
                plan.seam_states.len()
            ),
        ),
        (
            "wire to torch".to_string(),
            format!(
                "at most {:.2}° (the arm's plane forces up to {:.2}°; cone {:.1}°)",
                plan.max_wire_angle_rad.to_degrees(),
                plan.max_plane_angle_rad.to_degrees(),
                job.cone_rad.to_degrees()
            ),
        ),
        (
            "travel speed".to_string(),
            format!(
                "{:.2} to {:.2} mm/s (the job asks {:.2})",
                plan.travel_speed_m_s.0 * 1e3,
                plan.travel_speed_m_s.1 * 1e3,
                job.travel_speed_m_s * 1e3
            ),
        ),
        (
            "keyframes".to_string(),
            format!(
                "{} ({} on the seam)",
                plan.program.keyframes.len(),
                plan.seam_keyframes
            ),
        ),
    ];
    let mut images = Vec::new();
    for (name, chart) in crate::weld::chain_weld_charts(job, plan) {
        crate::render(&chart, &dir.join(name), SIZE)?;
        images.push(PathBuf::from(name).with_extension("png"));
    }
    let seam: Vec<Vector3<f64>> = planning::weld::figures::seam_samples(job, SEAM_SAMPLES);
    let tip = plan
        .program
        .keyframes
        .iter()
        .map(|k| planning::chain_weld::wire_tip(arm, &k.ticks.map(f64::from), job.stick_out_m).0)
        .collect();
    Ok(Parts {
        headline,
        sections: vec![HtmlSection {
            heading: "Welding with a cone".to_string(),
            text: "The wire is held along the roll axis, which a pitch–roll wrist aims only within the arm's vertical plane: at each seam point the wire takes the plane's direction nearest the torch, within the job's cone. Measured at every commanded state of the seam: the wire tip's distance from the seam, and the wire's angle to the torch direction.".to_string(),
            images,
            links: Vec::new(),
            ..Default::default()
        }],
        weld_paths: Some((seam, tip)),
        weld_charts_written: false,
        terms: String::new(),
    })
}

/// What a page has before its program is simulated and animated: the headline and the
/// sections so far, a weld's paths for the tool-path charts and whether the weld charts
/// drew the inputs already, and the terms beside the headline.
#[derive(Default)]
pub struct Parts {
    /// The headline numbers so far (the arm first).
    pub headline: Vec<(String, String)>,
    /// The sections so far.
    pub sections: Vec<HtmlSection>,
    /// A weld's seam and wire-tip path.
    pub weld_paths: Option<WeldPaths>,
    /// Whether the inputs chart is written already.
    pub weld_charts_written: bool,
    /// What the headline's quantities measure.
    pub terms: String,
}

/// The page of `program` on any arm the animation draws, named `name`, into `dir`:
/// the program file, its simulation (the tool path, `[line]` labels and, for a chain
/// arm, the desk at every commanded state), the charts, the animation with `overlay`
/// (and the boxes of `env`), and `dir/index.html`, after what `parts` holds already.
#[allow(clippy::too_many_arguments)] // each is a separate input of the page; a struct would only rename them
pub fn program_page<A: AnimatedArm>(
    arm: &A,
    name: &str,
    program: &Program<A::Tick>,
    overlay: Overlay,
    env: &Environment,
    (dir, up): (&Path, Option<(String, PathBuf)>),
    opts: &AnimationOptions,
    parts: Parts,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, PageError> {
    let Parts {
        mut headline,
        mut sections,
        weld_paths,
        weld_charts_written,
        terms,
    } = parts;
    let program_path = dir.join("program.csv");
    let mut overlay = overlay;
    overlay.boxes = env.fixed.iter().map(|f| f.shape).collect();
    // As `animate` frames it by default: a weld's seam in close-up.
    let opts = AnimationOptions {
        framing: crate::Framing::for_overlay(&overlay),
        ..*opts
    };
    opts.check_program(program).map_err(PageError::Speed)?;
    program.write(&program_path, arm)?;
    progress(&format!("{name}: simulating"));
    let trace = Trace::sample(program, arm, 100.0);
    let checks = Checks::measure(program, &trace);
    headline.push((
        "tool path".to_string(),
        format!(
            "{:.3} m in {:.2} s",
            trace.path_length_m(),
            program.duration_s()
        ),
    ));
    if let Some(desk) = program::DeskCheck::measure(program, arm) {
        let line = desk.describe(&desk.label_in(program));
        let (what, words) = line.split_once(": ").unwrap_or(("desk", line.as_str()));
        headline.push((what.to_string(), words.to_string()));
    }
    if let Some(w) = checks.worst_line() {
        headline.push((
            "worst straight-line deviation".to_string(),
            format!("{:.3} mm ({})", w.max_deviation_m * 1e3, w.label),
        ));
    }
    let mut sim = Vec::new();
    for (file, mut chart) in crate::arm_simulation_charts(arm, program, &trace, name) {
        let view = match file {
            "path-side" => Some(PathView::Side),
            "path-top" => Some(PathView::Top),
            _ => None,
        };
        if let (Some(view), Some((seam, tip))) = (view, &weld_paths) {
            crate::add_weld_paths(&mut chart, view, seam, tip);
        }
        let png = dir.join(file).with_extension("png");
        // The weld charts already drew the inputs.
        if !(file == "inputs" && weld_charts_written) {
            crate::render(&chart, &dir.join(file), SIZE)?;
        }
        sim.push(rel(dir, &png));
    }
    progress(&format!("{name}: animating"));
    let gif = dir.join("animation.gif");
    let strip = dir.join("keyframes.png");
    let a = crate::animate_gif_with_progress(arm, program, &overlay, &opts, &gif, frames)?;
    let k = crate::key_frame_strip(arm, program, &overlay, &opts, &strip)?;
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
        intro: if terms.is_empty() {
            format!("Generated by pioneer-arm for {}.", arm.arm_name())
        } else {
            format!(
                "Generated by pioneer-arm for {}.\n\n{terms}",
                arm.arm_name()
            )
        },
        headline: headline.clone(),
        sections,
        up,
    };
    let index = crate::write_index(&page, dir)?;
    Ok(Page {
        name: name.to_string(),
        index,
        headline,
        strip: PathBuf::from("keyframes.png"),
        terms,
    })
}
