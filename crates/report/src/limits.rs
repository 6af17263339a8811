//! The page of a joint-limit change: the overlay of the cells it loses, keeps and gains
//! (from [`planning::workspace::cell_changes`]), the headline numbers, the sensitivity
//! of the volume to each limit, and the task points whose reachability it flips.

use std::path::{Path, PathBuf};

use arm::Arm;
use planning::workspace::{CellChange, Comparison, LimitChange, Map, Sensitivity, Summary};

use crate::error::ReportError;
use crate::heatmap::{Category, Heatmap, render_heatmap};
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::workspace::{R_LABEL, side_overlays};

/// The overlay's categories: the value of a cell, its colour.
const LOST: (f64, (u8, u8, u8)) = (-1.0, (178, 24, 43));
const KEPT: (f64, (u8, u8, u8)) = (0.0, (190, 190, 190));
const GAINED: (f64, (u8, u8, u8)) = (1.0, (33, 102, 172));

/// The value the overlay draws for a change.
pub fn overlay_value(c: CellChange) -> f64 {
    match c {
        CellChange::Lost => LOST.0,
        CellChange::Kept => KEPT.0,
        CellChange::Gained => GAINED.0,
    }
}

/// The cells of the arm's plane of `before`'s grid that a limit change loses, keeps and
/// gains (`changes`, per cell), as three categories (unreachable before and after:
/// blank), with the base and the mounting plane; the legend counts the cells of each.
pub fn overlay(arm: &Arm, before: &Map, changes: &[Option<CellChange>]) -> Heatmap {
    let values: Vec<Option<f64>> = changes.iter().map(|c| c.map(overlay_value)).collect();
    let count = |v: f64| values.iter().filter(|c| **c == Some(v)).count();
    let category = |(value, color): (f64, (u8, u8, u8)), what: &str| Category {
        value,
        name: format!("{what} ({} cells)", count(value)),
        color,
    };
    let res = before.spec.resolution_m;
    Heatmap {
        title: "limit change: cells lost, kept and gained (side view)".to_string(),
        x_label: R_LABEL.to_string(),
        y_label: "z: height above the mounting plane [m]".to_string(),
        x0: before.r0_m,
        dx: res,
        nx: before.nr,
        y0: before.z0_m,
        dy: res,
        ny: before.nz,
        categories: vec![
            category(LOST, "lost"),
            category(KEPT, "kept"),
            category(GAINED, "gained"),
        ],
        values,
        value_label: "reachable cells".to_string(),
        equal_aspect: true,
        overlays: side_overlays(arm, before.spec.obstacles.mounting_plane, before.r_span()),
        ..Heatmap::default()
    }
}

/// "10 mm cells, 500 directions": the grid as computed, without needless decimals.
pub fn grid_line(map: &Map) -> String {
    let mm = format!("{:.2}", map.spec.resolution_m * 1e3);
    let mm = mm.trim_end_matches('0').trim_end_matches('.');
    format!("{mm} mm cells, {} directions", map.spec.directions)
}

/// What the limits page is made from.
pub struct Limits<'a> {
    /// The arm before the change.
    pub arm: &'a Arm,
    /// The changes (the intro and the JSON give each both ways, the model's bound in
    /// degrees and the servo's in ticks).
    pub changes: &'a [LimitChange],
    /// The map before the change.
    pub before: &'a Map,
    /// The summaries before and after.
    pub summaries: (Summary, Summary),
    /// How the maps differ.
    pub comparison: &'a Comparison,
    /// Per cell of `before`'s grid, what the change does ([`planning::workspace::cell_changes`]).
    pub cells: &'a [Option<CellChange>],
    /// The sensitivity of the volume to each limit (empty when not asked).
    pub sensitivity: &'a [Sensitivity],
    /// The jobs checked (their paths, as shown).
    pub checked: &'a [String],
    /// One line per task point whose reachability the change flips.
    pub task_lines: &'a [String],
}

impl Limits<'_> {
    /// The comparison in lines (`limits`' summary): the grid, the volume and the mean
    /// index before and after with their change, the cells lost, gained, narrowed and
    /// widened, and the volume lost and gained.
    pub fn summary_lines(&self) -> [String; 5] {
        let (sb, sa) = self.summaries;
        let cmp = self.comparison;
        [
            format!("grid: {}", grid_line(self.before)),
            format!(
                "reachable volume: {:.4} → {:.4} m³ ({:+.4} m³)",
                sb.volume_m3, sa.volume_m3, cmp.volume_change_m3
            ),
            format!(
                "mean reachability index: {:.3} → {:.3} ({:+.3})",
                sb.mean_index, sa.mean_index, cmp.mean_index_change
            ),
            format!(
                "cells lost: {}, gained: {}; reachable over fewer azimuths: {}, more: {}",
                cmp.cells_lost, cmp.cells_gained, cmp.cells_narrowed, cmp.cells_widened
            ),
            format!(
                "volume lost: {:.4} m³, gained: {:.4} m³",
                cmp.volume_lost_m3, cmp.volume_gained_m3
            ),
        ]
    }

    /// The numbers as JSON (`limits --json`, beside the page's path): the changes, the
    /// volumes and indices before and after, the grid, the cells and volume lost and
    /// gained, the sensitivity and the task points.
    pub fn to_json(&self) -> serde_json::Value {
        let (sb, sa) = self.summaries;
        let cmp = self.comparison;
        let spec = &self.before.spec;
        serde_json::json!({
            "changes": self.changes.iter().map(|c| c.to_json(self.arm)).collect::<Vec<_>>(),
            "before": {"volume_m3": sb.volume_m3, "mean_index": sb.mean_index, "max_reach_m": sb.max_reach_m},
            "after": {"volume_m3": sa.volume_m3, "mean_index": sa.mean_index, "max_reach_m": sa.max_reach_m},
            "resolution_m": spec.resolution_m,
            "directions": spec.directions,
            "cells_lost": cmp.cells_lost,
            "cells_gained": cmp.cells_gained,
            "cells_narrowed": cmp.cells_narrowed,
            "cells_widened": cmp.cells_widened,
            "volume_lost_m3": cmp.volume_lost_m3,
            "volume_gained_m3": cmp.volume_gained_m3,
            "sensitivity": self.sensitivity.iter().map(|s| serde_json::json!({"joint": s.joint, "bound": s.bound.name(), "ticks": s.ticks, "volume_per_tick_m3": s.volume_per_tick_m3})).collect::<Vec<_>>(),
            "task_points": self.task_lines,
        })
    }
}

/// Writes the overlay (PNG and SVG) and `index.html` into `dir` (which exists); returns
/// the page's path.
pub fn page(l: &Limits<'_>, dir: &Path) -> Result<PathBuf, ReportError> {
    let [png, _] = render_heatmap(
        &overlay(l.arm, l.before, l.cells),
        &dir.join("limits-overlay"),
        (900, 800),
    )?;
    let (sb, sa) = l.summaries;
    let cmp = l.comparison;
    let page = HtmlReport {
        title: format!("Joint-limit change for {}", l.arm.name),
        intro: format!(
            "Changed: {}",
            if l.changes.is_empty() {
                "nothing".to_string()
            } else {
                l.changes
                    .iter()
                    .map(|c| c.describe(l.arm))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        ),
        headline: vec![
            (
                "volume before / after".to_string(),
                format!("{:.4} / {:.4} m³", sb.volume_m3, sa.volume_m3),
            ),
            (
                "mean index before / after".to_string(),
                format!("{:.3} / {:.3}", sb.mean_index, sa.mean_index),
            ),
            (
                "cells lost / gained".to_string(),
                format!("{} / {}", cmp.cells_lost, cmp.cells_gained),
            ),
            (
                "cells reachable over fewer / more azimuths".to_string(),
                format!("{} / {}", cmp.cells_narrowed, cmp.cells_widened),
            ),
            (
                "volume lost / gained".to_string(),
                format!("{:.4} / {:.4} m³", cmp.volume_lost_m3, cmp.volume_gained_m3),
            ),
            ("grid".to_string(), grid_line(l.before)),
        ]
        .into_iter()
        .chain(l.sensitivity.iter().map(|s| {
            (
                format!(
                    "volume gained per tick, {}.{} relaxed by {} ticks alone",
                    s.joint,
                    s.bound.name(),
                    s.ticks
                ),
                format!("{:.2} cm³/tick", s.volume_per_tick_m3 * 1e6),
            )
        }))
        .collect(),
        sections: vec![
            HtmlSection {
                heading: "Before and after".to_string(),
                text: "Cells in the arm's plane (r, z) that the change loses (red), keeps (grey) and gains (blue); blank cells are unreachable before and after. The arm's base and the mounting plane are drawn for reference.".to_string(),
                images: vec![png.file_name().map(PathBuf::from).unwrap_or_default()],
                links: Vec::new(),
                ..Default::default()
            },
            HtmlSection {
                heading: "Task checks".to_string(),
                text: if l.checked.is_empty() {
                    "No task was checked (--check TASK.toml names one).".to_string()
                } else if l.task_lines.is_empty() {
                    format!(
                        "Checked {}: no task point changes reachability.",
                        l.checked.join(", ")
                    )
                } else {
                    l.task_lines.join("\n\n")
                },
                images: Vec::new(),
                links: Vec::new(),
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    write_index(&page, dir)
}
