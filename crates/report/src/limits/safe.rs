//! The page, the lines and the JSON of safe limits ([`planning::limits::SafeLimits`]).

use std::path::{Path, PathBuf};

use arm::Arm;
use planning::limits::{Binding, SafeLimits, compare};

use super::figures::{rings, section};
use super::grid_line;
use crate::chart::{Series, SeriesStyle};
use crate::error::ReportError;
use crate::heatmap::render_heatmap;
use crate::html::{HtmlReport, HtmlSection, write_index};

/// A bound in words, with its old tick where it moved:
/// `shoulder model max 30.6° (servo min tick 93), was tick 25`.
fn bound_words(arm: &Arm, b: &planning::limits::SafeBound) -> String {
    let words = b.change().bound_words(arm);
    if b.tick == b.from {
        words
    } else {
        format!("{words}, was tick {}", b.from)
    }
}

/// The result in lines: the volumes kept, then each bound that moved or is held, with
/// what binds it.
pub fn safe_lines(arm: &Arm, safe: &SafeLimits) -> Vec<String> {
    let (b, a) = (safe.before.summary(), safe.after.summary());
    let mut lines = vec![
        format!("grid: {}", grid_line(&safe.before)),
        format!(
            "reachable volume: {:.4} → {:.4} m³ ({:.1} % kept); mean reachability index: {:.3} → {:.3}",
            b.volume_m3,
            a.volume_m3,
            if b.volume_m3 > 0.0 {
                100.0 * a.volume_m3 / b.volume_m3
            } else {
                0.0
            },
            b.mean_index,
            a.mean_index
        ),
        format!(
            "proved clear of {} by branch and bound: {} configurations measured, {} cut(s)",
            safe.scene.join(", "),
            safe.measured,
            safe.cuts
        ),
    ];
    for bound in &safe.bounds {
        if bound.binding != Binding::Unchanged {
            lines.push(format!(
                "{}: {}",
                bound_words(arm, bound),
                bound.binding.describe()
            ));
        }
    }
    lines
}

/// The result as JSON: the volumes before and after, every bound both ways with what
/// binds it, the cuts and the configurations the proof measured.
pub fn safe_json(arm: &Arm, safe: &SafeLimits) -> serde_json::Value {
    let (b, a) = (safe.before.summary(), safe.after.summary());
    let bounds: Vec<serde_json::Value> = safe
        .bounds
        .iter()
        .map(|bound| {
            let c = bound.change();
            serde_json::json!({
                "joint": bound.joint.servo().name(),
                "bound": c.model_bound(arm).name(),
                "deg": c.tick_deg(arm),
                "servo_bound": bound.bound.name(),
                "tick": bound.tick,
                "was_tick": bound.from,
                "binding": bound.binding.to_json(),
            })
        })
        .collect();
    serde_json::json!({
        "before": {"volume_m3": b.volume_m3, "mean_index": b.mean_index},
        "after": {"volume_m3": a.volume_m3, "mean_index": a.mean_index},
        "resolution_m": safe.before.spec.resolution_m,
        "directions": safe.before.spec.directions,
        "bounds": bounds,
        "scene": safe.scene,
        "kept": safe.kept,
        "carried_m": safe.carried_m,
        "cuts": safe.cuts,
        "measured": safe.measured,
    })
}

/// Writes the section and ring figures (the reach before and after the safe limits) and
/// `index.html` into `dir`; returns the page's path.
pub fn safe_page(arm: &Arm, safe: &SafeLimits, dir: &Path) -> Result<PathBuf, ReportError> {
    let name = |p: &Path| p.file_name().map(PathBuf::from).unwrap_or_default();
    let mut h = section(arm, &safe.before, &safe.after);
    // The scene's boxes, projected on the x–z plane (r = x here).
    for (name, (lo, hi)) in safe.scene.iter().zip(&safe.scene_boxes) {
        h.overlays.push(Series {
            name: format!("scene box `{name}` (projected on x–z)"),
            points: vec![
                (lo[0], lo[2]),
                (hi[0], lo[2]),
                (hi[0], hi[2]),
                (lo[0], hi[2]),
                (lo[0], lo[2]),
            ],
            // Purple: apart from every category colour and the base's orange.
            style: SeriesStyle::Line,
            color: 4,
        });
    }
    let [section_png, _] = render_heatmap(&h, &dir.join("limits-overlay"), (1000, 760))?;
    let [rings_png, _] = render_heatmap(
        &rings(arm, &safe.before, &safe.after),
        &dir.join("limits-rings"),
        (760, 760),
    )?;
    let (b, a) = (safe.before.summary(), safe.after.summary());
    let cmp = compare(&safe.before, &safe.after);
    let page = HtmlReport {
        title: format!("Safe limits for {}", arm.name),
        intro: format!(
            "No configuration inside these limits puts a solid of the arm{} into the scene's boxes ({}): proved by branch and bound over the servo positions (the gripper over its whole range), {} configurations measured. The mounting plane is left to the planners. Kept: {}.",
            safe.carried_m
                .map_or(String::new(), |m| format!(" or a carried {:.0} mm block", m * 1e3)),
            safe.scene.join(", "),
            safe.measured,
            if safe.kept.is_empty() {
                "no program".to_string()
            } else {
                safe.kept.join(", ")
            }
        ),
        headline: vec![
            (
                "volume before / after".to_string(),
                format!("{:.4} / {:.4} m³", b.volume_m3, a.volume_m3),
            ),
            (
                "mean index before / after".to_string(),
                format!("{:.3} / {:.3}", b.mean_index, a.mean_index),
            ),
            (
                "cells lost / reachable over fewer azimuths".to_string(),
                format!("{} / {}", cmp.cells_lost, cmp.cells_narrowed),
            ),
            ("cuts".to_string(), safe.cuts.to_string()),
            ("grid".to_string(), grid_line(&safe.before)),
        ],
        sections: vec![
            HtmlSection {
                heading: "The limits and what binds them".to_string(),
                text: "Each bound of the safe limits, both ways, with the reason it is there.".to_string(),
                table: safe
                    .bounds
                    .iter()
                    .map(|bound| (bound_words(arm, bound), bound.binding.describe()))
                    .collect(),
                ..Default::default()
            },
            HtmlSection {
                heading: "Reach kept".to_string(),
                text: "The base's x–z plane before and after the safe limits (r < 0 behind the yaw axis), and per ring the azimuths they take away.".to_string(),
                images: vec![name(&section_png), name(&rings_png)],
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    write_index(&page, dir)
}
