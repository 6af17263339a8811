//! The demo's index: one page linking every job's page (each with its numbers and its
//! key-frame strip) and the workspace report.

use std::path::{Path, PathBuf};

use arm::Arm;

use crate::error::ReportError;
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::job::Page;

/// The workspace's headline numbers, as the index shows them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceNumbers {
    /// Reachable volume \[m³\].
    pub volume_m3: f64,
    /// Mean reachability index.
    pub mean_index: f64,
    /// Maximum reach \[m\].
    pub max_reach_m: f64,
}

/// What each job of the demo is, for its section of the index.
pub fn about(name: &str) -> &'static str {
    match name {
        "stacking" => {
            "Pick and place (the paper's section 6): three blocks moved into a stack with the gripper vertical, straight descents and lifts, transfers above the clearance height."
        }
        "weld-line" => {
            "Welding along a straight seam (the paper's section 7): the sweep of the gripper direction θ, refined by a continuous fit, the ticks chosen by an exact search."
        }
        "weld-arc" => "Welding along an arc (the paper's section 7), planned as the line is.",
        _ => "",
    }
}

/// Writes the demo's `index.html` into `dir`: the jobs' `pages` (each in the directory of
/// its name), the workspace report (in `workspace/`) with its numbers `ws`, and
/// `elapsed_s`, how long the demo took. Returns the page's path.
pub fn index(
    arm: &Arm,
    pages: &[Page],
    ws: &WorkspaceNumbers,
    elapsed_s: f64,
    dir: &Path,
) -> Result<PathBuf, ReportError> {
    let mut sections: Vec<HtmlSection> = pages
        .iter()
        .map(|p| HtmlSection {
            heading: p.name.clone(),
            text: about(&p.name).to_string(),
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
    write_index(
        &HtmlReport {
            title: "pioneer-arm demo: the paper's cases end to end".to_string(),
            intro: "Stacking (pick and place, the paper's section 6), welding along a line and along an arc (section 7: the sweep of the gripper direction, refined by a continuous fit), and the workspace with its orientation limits, all on the embedded nominal arm description.".to_string(),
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
