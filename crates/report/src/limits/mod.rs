//! The page of a joint-limit what-if ([`planning::limits::Tuning`]): the changes both
//! ways, the headline numbers, the signed section and the rings before and after, the
//! reach over azimuth, the sensitivity read off the curves at the changed limits, one
//! curve chart per joint (with `--curves`), and the task points whose reachability the
//! change flips.

mod figures;
mod safe;

use std::path::{Path, PathBuf};

use arm::{Arm, Joint};
use planning::limits::{Bound, LimitMap, Tuning};

use crate::error::ReportError;
use crate::heatmap::render_heatmap;
use crate::html::{HtmlReport, HtmlSection, write_index};
use crate::render::render;

pub use figures::{AZIMUTH_BINS, azimuths, curve_chart, rings, section, section_value};
pub use safe::{safe_json, safe_lines, safe_page};

/// "10 mm cells, 500 directions": the grid as computed, without needless decimals.
pub fn grid_line(map: &LimitMap) -> String {
    let mm = format!("{:.2}", map.spec.resolution_m * 1e3);
    let mm = mm.trim_end_matches('0').trim_end_matches('.');
    format!("{mm} mm cells, {} directions", map.spec.directions)
}

/// One row of the sensitivity: a bound relaxed from the changed limits, read off its
/// curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensitivityRow {
    /// The joint.
    pub joint: Joint,
    /// The servo's bound.
    pub bound: Bound,
    /// The bound's tick at the changed limits.
    pub tick: u8,
    /// Ticks relaxed (fewer where 0 or 255 or the centre is reached; 0: it cannot be).
    pub ticks: u8,
    /// Volume gained per tick \[m³/tick\].
    pub volume_per_tick_m3: f64,
}

/// What the limits page is made from.
pub struct Limits<'a> {
    /// The arm before the change.
    pub arm: &'a Arm,
    /// The what-if.
    pub tuning: &'a Tuning,
    /// Ticks each bound is relaxed by for the sensitivity (0: none).
    pub sensitivity_step: u8,
    /// Whether to draw the curve charts and give the curves in the JSON.
    pub show_curves: bool,
    /// The jobs checked (their paths, as shown).
    pub checked: &'a [String],
    /// One line per task point whose reachability the change flips.
    pub task_lines: &'a [String],
}

impl Limits<'_> {
    /// The sensitivity, read off the curves at the changed limits (empty when not
    /// asked).
    pub fn sensitivity(&self) -> Vec<SensitivityRow> {
        let Some(curves) = &self.tuning.curves else {
            return Vec::new();
        };
        if self.sensitivity_step == 0 {
            return Vec::new();
        }
        curves
            .curves
            .iter()
            .map(|c| {
                let (ticks, per_tick) = c.sensitivity(self.sensitivity_step);
                SensitivityRow {
                    joint: c.joint,
                    bound: c.bound,
                    tick: c.current,
                    ticks,
                    volume_per_tick_m3: per_tick,
                }
            })
            .collect()
    }

    /// A sensitivity row's bound in words, at the changed limits.
    pub fn row_words(&self, row: &SensitivityRow) -> String {
        planning::limits::LimitChange {
            joint: row.joint,
            bound: row.bound,
            tick: row.tick,
            asked_deg: None,
        }
        .bound_words(&self.tuning.after_arm)
    }

    /// The comparison in lines (`limits`' summary): the grid, the volume and the mean
    /// index before and after with their change, the cells lost, gained, narrowed and
    /// widened, and the volume lost and gained.
    pub fn summary_lines(&self) -> [String; 5] {
        let t = self.tuning;
        let (sb, sa) = (t.before.summary(), t.after.summary());
        let cmp = &t.comparison;
        [
            format!("grid: {}", grid_line(&t.before)),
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

    /// The numbers as JSON (`limits --json`, beside the page's path): the changes both
    /// ways, the volumes and indices before and after, the grid, the cells and volume
    /// lost and gained, the sensitivity, the curves (with `--curves`), the reach over
    /// azimuth (the chart's, per 1° bin) and the task points.
    pub fn to_json(&self) -> serde_json::Value {
        let t = self.tuning;
        let (sb, sa) = (t.before.summary(), t.after.summary());
        let cmp = &t.comparison;
        let spec = &t.before.spec;
        let after = &t.after_arm;
        let sensitivity: Vec<serde_json::Value> = self
            .sensitivity()
            .iter()
            .map(|s| {
                let c = planning::limits::LimitChange {
                    joint: s.joint,
                    bound: s.bound,
                    tick: s.tick,
                    asked_deg: None,
                };
                serde_json::json!({
                    "joint": s.joint.servo().name(),
                    "bound": c.model_bound(after).name(),
                    "servo_bound": s.bound.name(),
                    "tick": s.tick,
                    "deg": c.tick_deg(after),
                    "ticks": s.ticks,
                    "volume_per_tick_m3": s.volume_per_tick_m3,
                })
            })
            .collect();
        let curves: Option<Vec<serde_json::Value>> = self
            .show_curves
            .then_some(t.curves.as_ref())
            .flatten()
            .map(|cs| {
                cs.curves
                    .iter()
                    .map(|c| {
                        let j = &after.joints[c.joint.index()];
                        serde_json::json!({
                            "joint": c.joint.servo().name(),
                            "bound": c.change(c.current).model_bound(after).name(),
                            "servo_bound": c.bound.name(),
                            "current_tick": c.current,
                            "ticks": c.ticks,
                            "deg": c.ticks.iter().map(|&k| j.angle(f64::from(k)).to_degrees()).collect::<Vec<_>>(),
                            "volume_m3": c.volume_m3,
                            "mean_index": c.mean_index,
                        })
                    })
                    .collect()
            });
        let chart = azimuths(&t.before, &t.after, cmp);
        let column = |k: usize| {
            chart.series[k]
                .points
                .iter()
                .map(|p| p.1)
                .collect::<Vec<_>>()
        };
        let reach_over_azimuth = serde_json::json!({
            "deg": chart.series[0].points.iter().map(|p| p.0).collect::<Vec<_>>(),
            "before_cm3_per_deg": column(0),
            "after_cm3_per_deg": column(1),
        });
        serde_json::json!({
            "changes": t.changes.iter().map(|c| c.to_json(self.arm)).collect::<Vec<_>>(),
            "before": {"volume_m3": sb.volume_m3, "mean_index": sb.mean_index, "max_reach_m": sb.max_reach_m, "reachable_cells": sb.reachable_cells},
            "after": {"volume_m3": sa.volume_m3, "mean_index": sa.mean_index, "max_reach_m": sa.max_reach_m, "reachable_cells": sa.reachable_cells},
            "resolution_m": spec.resolution_m,
            "directions": spec.directions,
            "cells_lost": cmp.cells_lost,
            "cells_gained": cmp.cells_gained,
            "cells_narrowed": cmp.cells_narrowed,
            "cells_widened": cmp.cells_widened,
            "volume_lost_m3": cmp.volume_lost_m3,
            "volume_gained_m3": cmp.volume_gained_m3,
            "sensitivity": sensitivity,
            "curves": curves,
            "reach_over_azimuth": reach_over_azimuth,
            "task_points": self.task_lines,
        })
    }
}

/// The file name of `joint`'s curve chart (`limits-curve-elbow`).
pub fn curve_stem(joint: Joint) -> String {
    format!("limits-curve-{}", joint.servo().name())
}

/// Writes the figures (PNG and SVG) and `index.html` into `dir` (which exists); returns
/// the page's path.
pub fn page(l: &Limits<'_>, dir: &Path) -> Result<PathBuf, ReportError> {
    let t = l.tuning;
    let name = |p: &Path| p.file_name().map(PathBuf::from).unwrap_or_default();
    let [section_png, _] = render_heatmap(
        &section(l.arm, &t.before, &t.after),
        &dir.join("limits-overlay"),
        (1000, 760),
    )?;
    let [rings_png, _] = render_heatmap(
        &rings(l.arm, &t.before, &t.after),
        &dir.join("limits-rings"),
        (760, 760),
    )?;
    let [azimuth_png, _] = render(
        &azimuths(&t.before, &t.after, &t.comparison),
        &dir.join("limits-azimuths"),
        (900, 520),
    )?;
    let mut curve_pngs = Vec::new();
    if let (true, Some(curves)) = (l.show_curves, &t.curves) {
        for joint in Joint::ALL {
            let [png, _] = render(
                &curve_chart(&t.after_arm, curves, joint),
                &dir.join(curve_stem(joint)),
                (760, 480),
            )?;
            curve_pngs.push(name(&png));
        }
    }
    let (sb, sa) = (t.before.summary(), t.after.summary());
    let cmp = &t.comparison;
    let sensitivity = l.sensitivity();
    let mut sections = vec![
        HtmlSection {
            heading: "Before and after".to_string(),
            text: "The base's x–z plane, r < 0 behind the yaw axis: each point lost (red), gained (dark blue) or kept at its own azimuth; a kept point is light red where its ring about the yaw axis is reachable over fewer azimuths after the change, light blue over more. The second figure gives, per ring, the azimuths it loses (red) or gains (blue) in degrees, which shows the rings whose points in this plane do not change. The chart below gives the reachable volume per degree around the yaw axis, before and after.".to_string(),
            images: vec![name(&section_png), name(&rings_png), name(&azimuth_png)],
            ..Default::default()
        },
    ];
    if !sensitivity.is_empty() {
        sections.push(HtmlSection {
            heading: "Sensitivity".to_string(),
            text: format!(
                "The volume gained per tick of relaxing each limit by {} ticks from the changed limits, read off its curve (fewer ticks where the servo's range or its centre ends it; 0 where it cannot be relaxed).",
                l.sensitivity_step
            ),
            table: sensitivity
                .iter()
                .map(|s| {
                    (
                        format!("{}, relaxed by {} ticks", l.row_words(s), s.ticks),
                        format!("{:.2} cm³/tick", s.volume_per_tick_m3 * 1e6),
                    )
                })
                .collect(),
            ..Default::default()
        });
    }
    if !curve_pngs.is_empty() {
        sections.push(HtmlSection {
            heading: "Limit curves".to_string(),
            text: "For each joint, the reachable volume against each of its two limits in model degrees over the servo's whole range, the other limits at their changed values; the circles mark the current limits. A curve never falls as its limit loosens.".to_string(),
            images: curve_pngs,
            ..Default::default()
        });
    }
    sections.push(HtmlSection {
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
        ..Default::default()
    });
    let page = HtmlReport {
        title: format!("Joint-limit change for {}", l.arm.name),
        intro: format!(
            "Changed: {}. Volumes are those of the map's sampling inside the limits (docs/limits.md): widening a limit never loses any.",
            if t.changes.is_empty() {
                "nothing".to_string()
            } else {
                t.changes
                    .iter()
                    .map(|c| c.describe(l.arm))
                    .collect::<Vec<_>>()
                    .join("; ")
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
            ("grid".to_string(), grid_line(&t.before)),
        ],
        sections,
        ..Default::default()
    };
    write_index(&page, dir)
}
