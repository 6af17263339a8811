//! The demo's index: one page linking every job's page (each with its numbers and its
//! key-frame strip) and the workspace report.

use std::path::{Path, PathBuf};

use arm::Arm;
use arm::chain::ChainArm;
use planning::chain_workspace::ChainMap;
use planning::pick_place::Task;
use planning::weld::WeldJob;
use planning::workspace::Summary;
use toml_input::InputError;

use crate::error::ReportError;
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::job::{Job, Page, PageError};

/// The example jobs, embedded so that the demo runs from any directory.
const STACKING: &str = include_str!("../../../programs/stacking.toml");
const WELD_LINE: &str = include_str!("../../../programs/weld-line.toml");
const WELD_ARC: &str = include_str!("../../../programs/weld-arc.toml");
/// The SO-101's description, made from its URDF (`programs/arms/`).
const SO101: &str = include_str!("../../../programs/arms/so101.toml");

/// The SO-101 of `programs/arms/so101.toml`, embedded: the demo's second arm.
pub fn so101() -> Result<ChainArm, arm::DescriptionError> {
    ChainArm::from_toml_str(SO101, "programs/arms/so101.toml")
}

/// The heights of the SO-101's gripper-down views in the demo \[m\] (it points straight
/// down only below about 95 mm).
pub const SO101_HEIGHTS_M: [f64; 3] = [0.02, 0.05, 0.08];

/// The SO-101's directory below the demo's index.
pub const SO101_DIR: &str = "so101-workspace";
/// The SO-101's stacking task (`programs/so101-pick-place.toml`), embedded.
const SO101_STACKING: &str = include_str!("../../../programs/so101-pick-place.toml");
/// The SO-101's weld job (`programs/so101-weld.toml`), embedded.
const SO101_WELD: &str = include_str!("../../../programs/so101-weld.toml");

/// The SO-101's surroundings in the demo: the desk it stands on, no boxes.
fn desk() -> collision::Environment {
    collision::Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    }
}

/// The SO-101's weld job: a straight seam, the wire along the roll axis within a cone.
pub fn so101_weld_job() -> Result<WeldJob, InputError> {
    WeldJob::from_toml_str(SO101_WELD, "programs/so101-weld.toml")
}

/// The page of the SO-101's weld `job` ([`so101_weld_job`]) in `dir`, one level below
/// the demo's index.
pub fn so101_weld_page(
    arm: &ChainArm,
    job: &WeldJob,
    dir: &Path,
    opts: &crate::AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, PageError> {
    progress(&format!("{}: planning the weld", job.name));
    let plan = planning::chain_weld::plan_chain_weld(arm, job, "so101-weld.toml")?;
    progress(&format!("{}: weld charts", job.name));
    let parts = crate::job::chain_weld_parts(arm, job, &plan, dir)?;
    let env = desk();
    crate::job::program_page(
        arm,
        &job.name,
        &plan.program,
        crate::job::weld_overlay(job),
        &env,
        (dir, up()),
        opts,
        parts,
        progress,
        frames,
    )
}

/// The SO-101's stacking task: three cubes moved into a stack, the gripper down.
pub fn so101_task() -> Result<Task, InputError> {
    Task::from_toml_str(SO101_STACKING, "programs/so101-pick-place.toml")
}

/// The page of the SO-101's stacking `task` ([`so101_task`]: planned with the gripper
/// down, checked, simulated and animated) in `dir`, one level below the demo's index.
pub fn so101_stacking_page(
    arm: &ChainArm,
    task: &Task,
    dir: &Path,
    opts: &crate::AnimationOptions,
    progress: &dyn Fn(&str),
    frames: &(dyn Fn(usize, usize) + Sync),
) -> Result<Page, PageError> {
    let env = desk();
    progress(&format!("{}: planning", task.name));
    let plan = planning::chain_pick_place::plan_chain(arm, task, &env, "so101-pick-place.toml")?;
    let mut overlay = crate::job::task_overlay(task);
    overlay.tool_path = Some(crate::tool_path(arm, &plan.program));
    let parts = crate::job::Parts {
        headline: crate::job::chain_task_headline(arm, task, &plan, &env),
        ..crate::job::Parts::default()
    };
    crate::job::program_page(
        arm,
        &task.name,
        &plan.program,
        overlay,
        &env,
        (dir, up()),
        opts,
        parts,
        progress,
        frames,
    )
}

/// The demo's jobs: the stacking task, the weld along a line and along an arc (the
/// committed examples of `programs/`).
pub fn jobs() -> Result<Vec<Job>, InputError> {
    Ok(vec![
        Job::Task(
            Task::from_toml_str(STACKING, "programs/stacking.toml")?,
            "stacking.toml".to_string(),
        ),
        Job::Weld(
            WeldJob::from_toml_str(WELD_LINE, "programs/weld-line.toml")?,
            "weld-line.toml".to_string(),
        ),
        Job::Weld(
            WeldJob::from_toml_str(WELD_ARC, "programs/weld-arc.toml")?,
            "weld-arc.toml".to_string(),
        ),
    ])
}

/// The link back from each report of the demo (one directory below the index) to the
/// index.
pub fn up() -> Option<(String, PathBuf)> {
    Some((
        "all of the demo".to_string(),
        PathBuf::from("../index.html"),
    ))
}

/// What each job of the demo is, for its section of the index.
pub fn about(name: &str) -> &'static str {
    match name {
        "stacking" => {
            "Pick and place (the paper's section 6): three blocks moved into a stack with the gripper vertical, straight descents and lifts, transfers above the clearance height."
        }
        "weld-line" => {
            "Welding along a straight seam (the paper's section 7): the sweep of the gripper direction θ, refined by a continuous fit; the program is the chain of one-tick steps that keeps the wire tip nearest the seam, found by an exact search on the tick lattice."
        }
        "weld-arc" => "Welding along an arc (the paper's section 7), planned as the line is.",
        "so101-stacking" => {
            "Three cubes moved into a stack by the SO-101, the gripper pointing down: poses from its closed-form IK, straight descents and lifts, the jaws' ticks from the gripper's geometry in its description, and every commanded state and the motion between them checked for collisions with its links' boxes."
        }
        "so101-weld" => {
            "A straight seam welded by the SO-101 with the wire held along its roll axis: a pitch–roll wrist aims that axis only within the arm's vertical plane, and the job's cone lets the wire lean off the torch direction as far as the plane needs; the wire tip and the wire's angle measured at every commanded state."
        }
        _ => "",
    }
}

/// Writes the demo's `index.html` into `dir`: the jobs' `pages` (each in the directory of
/// its name), the workspace report (in `workspace/`) with its map's numbers `ws`, the
/// SO-101's workspace (in [`SO101_DIR`]) with its map `so101`, and `elapsed_s`, how long
/// the demo took. Returns the page's path.
pub fn index(
    arm: &Arm,
    pages: &[Page],
    ws: &Summary,
    so101: (&ChainArm, &ChainMap, &[Page]),
    elapsed_s: f64,
    dir: &Path,
) -> Result<PathBuf, ReportError> {
    let mut sections: Vec<HtmlSection> = pages
        .iter()
        .map(|p| HtmlSection {
            heading: p.name.clone(),
            text: if p.terms.is_empty() {
                about(&p.name).to_string()
            } else {
                format!("{}\n\n{}", about(&p.name), p.terms)
            },
            // The arm is the index's own headline.
            table: p.headline.iter().skip(1).cloned().collect(),
            images: vec![PathBuf::from(&p.name).join(&p.strip)],
            links: vec![
                (
                    format!("the {} report: charts, animation, every number", p.name),
                    PathBuf::from(&p.name).join("index.html"),
                ),
                (
                    format!("the {} program (CSV)", p.name),
                    PathBuf::from(&p.name).join("program.csv"),
                ),
            ],
        })
        .collect();
    sections.push(HtmlSection {
        heading: "workspace".to_string(),
        text: "Where the tool point can go and with which approach directions, in the arm's plane, the base swept over its range.".to_string(),
        table: vec![
            (
                "reachable volume".to_string(),
                format!("{:.4} m³", ws.volume_m3),
            ),
            (
                "mean reachability index".to_string(),
                format!("{:.3}", ws.mean_index),
            ),
            (
                "maximum reach".to_string(),
                format!("{:.4} m", ws.max_reach_m),
            ),
        ],
        images: vec![PathBuf::from("workspace/reachability-index.png")],
        links: vec![
            (
                "the workspace report: every map and top view".to_string(),
                PathBuf::from("workspace/index.html"),
            ),
            (
                "the map (text; `pioneer-arm reach --map` reads it)".to_string(),
                PathBuf::from("workspace/reach-map.txt"),
            ),
        ],
    });
    let (chain, map, so101_pages) = so101;
    let desk = map.tops.iter().find(|t| t.accuracy_m.is_some()).map(|t| {
        PathBuf::from(SO101_DIR).join(format!(
            "accuracy-down-z{}mm.png",
            crate::workspace::height_mm(t.height_m)
        ))
    });
    sections.push(HtmlSection {
        heading: format!("{}: another arm, from its URDF", chain.name),
        text: format!(
            "The {} (LeRobot's arm) pitches its wrist and then rolls it, the Pioneer's rolls and then pitches. Its description is made from its URDF by `pioneer-arm import-urdf`; its FK is the URDF's, its IK closed form. Its workspace: where it reaches at each pitch, and where it points the gripper down with the accuracy its servos (4096 ticks a turn) allow there.",
            chain.name
        ),
        table: crate::workspace::chain_headline(chain, map)
            .into_iter()
            .skip(1)
            .collect(),
        images: desk.into_iter().collect(),
        links: vec![(
            format!("the {} workspace report", chain.name),
            PathBuf::from(SO101_DIR).join("index.html"),
        )],
    });
    for page in so101_pages {
        sections.push(HtmlSection {
            heading: format!("{}: {}", chain.name, page.name),
            text: about(&page.name).to_string(),
            table: page.headline.iter().skip(1).cloned().collect(),
            images: vec![PathBuf::from(&page.name).join(&page.strip)],
            links: vec![
                (
                    format!("the {} report: charts, animation, every number", page.name),
                    PathBuf::from(&page.name).join("index.html"),
                ),
                (
                    format!("the {} program (CSV)", page.name),
                    PathBuf::from(&page.name).join("program.csv"),
                ),
            ],
        });
    }
    write_index(
        &HtmlReport {
            title: "pioneer-arm demo: the paper's cases end to end".to_string(),
            intro: "Stacking (pick and place, the paper's section 6), welding along a line and along an arc (section 7: the sweep of the gripper direction, refined by a continuous fit), and the workspace with its orientation limits, all on the embedded nominal arm description; then the SO-101, modelled from its URDF: its workspace, a stacking and a weld.".to_string(),
            headline: vec![
                ("arm".to_string(), arm.name.clone()),
                ("programs".to_string(), pages.len().to_string()),
                ("reachable volume".to_string(), format!("{:.4} m³", ws.volume_m3)),
                ("made in".to_string(), format!("{elapsed_s:.1} s")),
            ],
            sections,
            up: None,
        },
        dir,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_runs_the_three_examples_each_described() {
        let Ok(jobs) = jobs() else {
            panic!("the embedded examples are valid");
        };
        let names: Vec<String> = jobs.iter().map(Job::name).collect();
        assert_eq!(names, ["stacking", "weld-line", "weld-arc"]);
        assert!(names.iter().all(|n| !about(n).is_empty()));
        assert!(matches!(jobs[0], Job::Task(..)));
        assert!(matches!(jobs[2], Job::Weld(..)));
        // Each page is one directory below the index.
        assert_eq!(up().map(|(_, p)| p), Some(PathBuf::from("../index.html")));
    }
}
