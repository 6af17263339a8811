//! The page of a chain arm's limit change (planning::chain_limits): the side view's
//! cells lost, kept at fewer or more pitches, and gained; each gripper-down top view's
//! cells lost and gained; the figures before and after.

use std::path::{Path, PathBuf};

use arm::chain::ChainArm;
use planning::chain_limits::{CellChange, ChainBound, ChainLimitsWhatIf};
use planning::chain_workspace::Grid;

use super::page::size_for;
use super::top::height_mm;
use crate::error::ReportError;
use crate::heatmap::{Category, Heatmap, render_heatmap};
use crate::html::{HtmlReport, HtmlSection, write_index};

/// A change, its value in the grid, its colour, its legend text.
type Kind = (CellChange, f64, (u8, u8, u8), &'static str);

const CATEGORIES: [Kind; 5] = [
    (CellChange::Lost, -2.0, (178, 24, 43), "lost"),
    (
        CellChange::Fewer,
        -1.0,
        (244, 165, 130),
        "kept, at fewer pitches",
    ),
    (CellChange::Same, 0.0, (190, 190, 190), "kept"),
    (
        CellChange::More,
        1.0,
        (146, 197, 222),
        "kept, at more pitches",
    ),
    (CellChange::Gained, 2.0, (33, 102, 172), "gained"),
];

fn value(c: CellChange) -> f64 {
    CATEGORIES
        .iter()
        .find(|(k, ..)| *k == c)
        .map_or(0.0, |(_, v, ..)| *v)
}

/// A categorical map of `cells` over `grid`, offset by `(dx, dy)` \[m\]; the legend counts
/// each kind (and leaves out the kinds a view cannot have).
fn categorical<T>(
    title: String,
    labels: (&str, &str),
    grid: &Grid<T>,
    offset: (f64, f64),
    cells: &[Option<CellChange>],
    kinds: &[CellChange],
) -> Heatmap {
    let values: Vec<Option<f64>> = cells.iter().map(|c| c.map(value)).collect();
    let categories = CATEGORIES
        .iter()
        .filter(|(k, ..)| kinds.contains(k))
        .map(|&(k, v, color, what)| Category {
            value: v,
            name: format!(
                "{what} ({} cells)",
                cells.iter().filter(|c| **c == Some(k)).count()
            ),
            color,
        })
        .collect();
    Heatmap {
        title,
        x_label: labels.0.to_string(),
        y_label: labels.1.to_string(),
        x0: grid.x0_m + offset.0,
        dx: grid.step_m,
        nx: grid.nx,
        y0: grid.y0_m + offset.1,
        dy: grid.step_m,
        ny: grid.ny,
        values,
        categories,
        value_label: "cells".to_string(),
        equal_aspect: true,
        ..Heatmap::default()
    }
}

/// The change in words: `shoulder_lift.min 911 → 1100 (−80.0° → −63.4°)`.
pub fn describe_sets(w: &ChainLimitsWhatIf) -> Vec<String> {
    w.sets
        .iter()
        .map(|s| {
            format!(
                "{}.{} {} → {} ({:.2}° → {:.2}°)",
                s.joint,
                match s.bound {
                    ChainBound::Min => "min",
                    ChainBound::Max => "max",
                },
                s.from_tick,
                s.to_tick,
                s.from_rad.to_degrees(),
                s.to_rad.to_degrees()
            )
        })
        .collect()
}

/// The charts, each with its file stem: the side view, then each height's top view.
pub fn chain_limits_charts(arm: &ChainArm, w: &ChainLimitsWhatIf) -> Vec<(String, Heatmap)> {
    let all = [
        CellChange::Lost,
        CellChange::Fewer,
        CellChange::Same,
        CellChange::More,
        CellChange::Gained,
    ];
    let mut out = vec![(
        "limits-side".to_string(),
        categorical(
            format!(
                "{}: limit change over the side view (zero pan, roll 0)",
                arm.name
            ),
            ("r: forward of the pan axis [m]", "z [m]"),
            &w.before.side,
            (0.0, 0.0),
            &w.side,
            &all,
        ),
    )];
    let [px, py] = arm.structure().pan_point_m();
    for (t, top) in w.tops.iter().zip(&w.before.tops) {
        out.push((
            format!("limits-down-z{}mm", height_mm(t.height_m)),
            categorical(
                format!(
                    "{}: limit change, gripper down at z = {} mm",
                    arm.name,
                    height_mm(t.height_m)
                ),
                ("x [m]", "y [m]"),
                &top.grid,
                (px, py),
                &t.cells,
                &[CellChange::Lost, CellChange::Same, CellChange::Gained],
            ),
        ));
    }
    out
}

/// The figures before and after: `(quantity, value)`.
pub fn chain_limits_headline(w: &ChainLimitsWhatIf) -> Vec<(String, String)> {
    let mut rows = vec![
        ("changed".to_string(), describe_sets(w).join("; ")),
        (
            "side view cells reached".to_string(),
            format!(
                "{} → {} ({} lost, {} at fewer pitches, {} at more, {} gained)",
                w.side_reached[0],
                w.side_reached[1],
                w.side_lost,
                w.side_fewer,
                w.side_more,
                w.side_gained
            ),
        ),
        (
            "pitches reached over the side view".to_string(),
            format!(
                "{} → {} cell-pitches ({:+.1} %)",
                w.side_pitches[0],
                w.side_pitches[1],
                percent(w.side_pitches[0] as f64, w.side_pitches[1] as f64)
            ),
        ),
        (
            "reach radius".to_string(),
            format!("{:.3} → {:.3} m", w.reach_radius_m[0], w.reach_radius_m[1]),
        ),
        (
            "reach height".to_string(),
            format!("{:.3} → {:.3} m", w.reach_height_m[0], w.reach_height_m[1]),
        ),
    ];
    for t in &w.tops {
        rows.push((
            format!("gripper down at z = {} mm", height_mm(t.height_m)),
            format!(
                "{:.4} → {:.4} m² ({} cells lost, {} gained)",
                t.area_before_m2, t.area_after_m2, t.lost, t.gained
            ),
        ));
    }
    rows
}

/// The relative change from `a` to `b` \[%\] (0 when both are 0).
fn percent(a: f64, b: f64) -> f64 {
    if a > 0.0 { 100.0 * (b - a) / a } else { 0.0 }
}

/// Writes the charts and `index.html` into `dir`; returns the page's path.
pub fn chain_limits_page(
    arm: &ChainArm,
    w: &ChainLimitsWhatIf,
    compute_s: f64,
    dir: &Path,
) -> Result<PathBuf, ReportError> {
    let mut images = Vec::new();
    for (stem, h) in chain_limits_charts(arm, w) {
        let [png, _] = render_heatmap(&h, &dir.join(&stem), size_for(&h))?;
        images.push(PathBuf::from(
            png.file_name()
                .map(|n| n.to_os_string())
                .unwrap_or_default(),
        ));
    }
    let mut headline = chain_limits_headline(w);
    headline.push(("computed in".to_string(), format!("{compute_s:.2} s")));
    let page = HtmlReport {
        title: format!("Limit change of {}", arm.name),
        intro: format!(
            "What the change does to where {} reaches: its workspace map ({:.0} mm cells, \
             pitches every {:.0}°, the roll at 0{}) computed with the description's limits \
             and with the changed ones, cell by cell. A limit only decides which of a \
             cell's IK branches count, so a narrowed limit never gains a cell and a widened \
             one never loses one. The side view is at zero pan: a pan limit shows in the \
             top views only.",
            arm.name,
            w.before.spec.resolution_m * 1e3,
            w.before.spec.pitch_step_rad.to_degrees(),
            if w.before.spec.mounting_plane {
                ", every joint and the tool point above the desk"
            } else {
                ""
            }
        ),
        headline,
        sections: vec![HtmlSection {
            heading: "Cells lost and gained".to_string(),
            text: "The side view over the arm's vertical plane (in front of the pan axis, r > \
                   0, and behind it), then where the gripper points down at each height."
                .to_string(),
            images,
            ..Default::default()
        }],
        ..Default::default()
    };
    write_index(&page, dir)
}
