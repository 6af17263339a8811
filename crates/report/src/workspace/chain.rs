//! The workspace page of a chain arm (a pitch–roll wrist, such as the SO-101): the side
//! view's pitch range, the gripper-down top views coloured by the accuracy at the servos,
//! and the headline figures (reach radius and height, the desk reached, the accuracy).

use std::path::{Path, PathBuf};

use arm::chain::ChainArm;
use planning::chain_workspace::{ChainMap, TopView};

use super::page::size_for;
use super::top::height_mm;
use crate::error::ReportError;
use crate::heatmap::{Heatmap, render_heatmap};
use crate::html::{HtmlReport, HtmlSection, write_index};

/// The side view: the pitch range reached at each cell \[deg\].
pub fn chain_side_view(arm: &ChainArm, m: &ChainMap) -> Heatmap {
    let g = &m.side;
    let step = m.spec.pitch_step_rad.to_degrees();
    Heatmap {
        title: format!(
            "{}: pitches reached (roll 0, side view at zero pan)",
            arm.name
        ),
        x_label: "r: forward of the pan axis [m]".to_string(),
        y_label: "z [m]".to_string(),
        x0: g.x0_m,
        dx: g.step_m,
        nx: g.nx,
        y0: g.y0_m,
        dy: g.step_m,
        ny: g.ny,
        values: g
            .cells
            .iter()
            .map(|c| {
                c.filter(|c| c.pitches > 0)
                    .map(|c| f64::from(c.pitches) * step)
            })
            .collect(),
        value_label: format!("pitches reached [deg, sampled every {step:.0}°]"),
        equal_aspect: true,
        ..Heatmap::default()
    }
}

/// A top view: the accuracy at the servos where the gripper points down \[mm\].
pub fn chain_top_view(arm: &ChainArm, top: &TopView, range_mm: (f64, f64)) -> Heatmap {
    let g = &top.grid;
    let [px, py] = arm.structure().pan_point_m();
    Heatmap {
        title: format!(
            "{}: gripper down at z = {} mm (roll 0), accuracy at the servos",
            arm.name,
            height_mm(top.height_m)
        ),
        x_label: "x [m]".to_string(),
        y_label: "y [m]".to_string(),
        x0: g.x0_m + px,
        dx: g.step_m,
        nx: g.nx,
        y0: g.y0_m + py,
        dy: g.step_m,
        ny: g.ny,
        values: g.cells.iter().map(|c| c.map(|a| a * 1e3)).collect(),
        value_label: "tool point within [mm] (every servo within ½ tick)".to_string(),
        range: Some(range_mm),
        equal_aspect: true,
        ..Heatmap::default()
    }
}

/// The charts of `m`, each with its file stem: the side view, and a top view for each
/// height reached with the gripper pointing down.
pub fn chain_charts(arm: &ChainArm, m: &ChainMap) -> Vec<(String, Heatmap)> {
    let mut out = vec![("pitches-side".to_string(), chain_side_view(arm, m))];
    // One colour scale for every height, so the views compare.
    let (lo, hi) = m
        .tops
        .iter()
        .filter_map(|t| t.accuracy_m)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), [a, _, b]| {
            (lo.min(a), hi.max(b))
        });
    let range = if lo.is_finite() {
        (lo * 1e3, hi * 1e3)
    } else {
        (0.0, 1.0)
    };
    // A height the gripper does not reach pointing down has no picture: the figures say so.
    for t in m.tops.iter().filter(|t| t.accuracy_m.is_some()) {
        out.push((
            format!("accuracy-down-z{}mm", height_mm(t.height_m)),
            chain_top_view(arm, t, range),
        ));
    }
    out
}

/// The page's files.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainFiles {
    /// The charts' PNGs, relative to the page's directory.
    pub charts: Vec<PathBuf>,
    /// The page.
    pub index: PathBuf,
}

/// Writes the charts of `m` and `index.html` into `dir`, linking `up` (the page above,
/// its text and relative path) if given.
pub fn chain_page(
    arm: &ChainArm,
    m: &ChainMap,
    compute_s: f64,
    up: Option<(String, PathBuf)>,
    dir: &Path,
) -> Result<ChainFiles, ReportError> {
    let mut charts = Vec::new();
    for (stem, h) in chain_charts(arm, m) {
        let [png, _] = render_heatmap(&h, &dir.join(&stem), size_for(&h))?;
        charts.push(PathBuf::from(
            png.file_name()
                .map(|n| n.to_os_string())
                .unwrap_or_default(),
        ));
    }
    let mut page = html(arm, m, compute_s, &charts);
    page.up = up;
    let index = write_index(&page, dir)?;
    Ok(ChainFiles { charts, index })
}

/// The figures in words: `(quantity, value)`.
pub fn chain_headline(arm: &ChainArm, m: &ChainMap) -> Vec<(String, String)> {
    let mut rows = vec![
        (
            "arm".to_string(),
            format!("{} (pitch–roll wrist)", arm.name),
        ),
        (
            "reach radius".to_string(),
            format!(
                "{:.3} m from the pan axis ({:.0} mm cells)",
                m.reach_radius_m,
                m.spec.resolution_m * 1e3
            ),
        ),
        (
            "reach height".to_string(),
            format!("{:.3} m above the base frame", m.reach_height_m),
        ),
        (
            "one servo tick".to_string(),
            format!("{:.4}°", m.rad_per_tick.to_degrees()),
        ),
    ];
    for t in &m.tops {
        let h = height_mm(t.height_m);
        match (t.accuracy_m, t.radius_range_m) {
            (Some([lo, med, hi]), Some([r0, r1])) => {
                rows.push((
                    format!("gripper down at z = {h} mm"),
                    format!(
                        "{:.3} m², {:.3} to {:.3} m from the pan axis",
                        t.area_m2, r0, r1
                    ),
                ));
                rows.push((
                    format!("accuracy at the servos, z = {h} mm"),
                    format!(
                        "{:.2} mm median ({:.2} to {:.2} mm)",
                        med * 1e3,
                        lo * 1e3,
                        hi * 1e3
                    ),
                ));
            }
            _ => rows.push((
                format!("gripper down at z = {h} mm"),
                "not reached".to_string(),
            )),
        }
    }
    rows
}

fn html(arm: &ChainArm, m: &ChainMap, compute_s: f64, charts: &[PathBuf]) -> HtmlReport {
    let mut headline = chain_headline(arm, m);
    headline.push((
        "computed in".to_string(),
        format!("{compute_s:.2} s ({} IK calls)", m.evaluations),
    ));
    let (side, tops) = charts
        .split_first()
        .map_or((&[][..], &[][..]), |(s, t)| (std::slice::from_ref(s), t));
    HtmlReport {
        title: format!("Workspace of {}", arm.name),
        intro: format!(
            "Where {} reaches, solved by its closed-form IK at every cell centre, the roll \
             at 0, every joint inside its limits{}.",
            arm.name,
            if m.spec.mounting_plane {
                " and every joint and the tool point above the desk (z = 0)"
            } else {
                ""
            }
        ),
        headline,
        sections: vec![
            HtmlSection {
                heading: "Side view: the pitches reached".to_string(),
                text: format!(
                    "The arm's vertical plane at zero pan, in front of (r > 0) and behind \
                     (r < 0) the pan axis. A cell's colour is how much of the turn of pitches \
                     (sampled every {:.0}°) reaches it.",
                    m.spec.pitch_step_rad.to_degrees()
                ),
                images: side.to_vec(),
                ..HtmlSection::default()
            },
            HtmlSection {
                heading: "Top views: the gripper pointing down".to_string(),
                text: "Where the gripper reaches pointing straight down, coloured by the \
                       accuracy at the servos there: how far the tool point can be from \
                       the target when every servo stands within half a tick of its angle \
                       (the best branch). Backlash and droop come on top."
                    .to_string(),
                images: tops.to_vec(),
                ..HtmlSection::default()
            },
        ],
        up: None,
    }
}
