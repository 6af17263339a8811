//! The top views of a workspace: the reachable area at a height, and where the gripper
//! can point down there, drawn from a [`LevelReach`] (the answers of
//! [`planning::workspace::reachable`] at the cell centres).

use planning::workspace::LevelReach;

use super::side::BASE_COLOR;
use crate::animation::BASE_RADIUS_M;
use crate::chart::{Series, SeriesStyle};
use crate::heatmap::{Category, Heatmap};

/// Colours of the categories of yes/no and three-way maps.
const YES: (u8, u8, u8) = (33, 145, 140);
const NO: (u8, u8, u8) = (225, 225, 225);
const DOWN: (u8, u8, u8) = (253, 231, 37);

/// The value of a top-view cell reached with the gripper down.
pub const DOWN_VALUE: f64 = 2.0;
/// The value of a top-view cell reached (in the gripper-down view: only otherwise).
pub const REACHED_VALUE: f64 = 1.0;
/// The value of a top-view cell not reached, within the grid's reach of the yaw axis
/// (farther out, an unreached cell is blank).
pub const UNREACHED_VALUE: f64 = 0.0;

/// Points of a circle of `radius` about the origin, closed.
fn circle(radius: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 72.0;
            (radius * a.cos(), radius * a.sin())
        })
        .collect()
}

/// The base seen from above.
fn top_overlays() -> Vec<Series> {
    vec![Series {
        name: "arm base".to_string(),
        points: circle(BASE_RADIUS_M),
        style: SeriesStyle::Line,
        color: BASE_COLOR,
    }]
}

/// A level's height as every title, note, file name and caption gives it \[mm, whole\].
pub fn height_mm(z_m: f64) -> String {
    format!("{:.0}", z_m * 1e3)
}

/// A heat map of the level's grid with `values`, seen from above.
fn level_map(l: &LevelReach, title: String, values: Vec<Option<f64>>) -> Heatmap {
    let g = &l.level;
    Heatmap {
        title,
        x_label: "x [m]".to_string(),
        y_label: "y [m]".to_string(),
        x0: g.x0_m,
        dx: g.step_m,
        nx: g.n,
        y0: g.x0_m,
        dy: g.step_m,
        ny: g.n,
        values,
        value_label: "tool point".to_string(),
        equal_aspect: true,
        overlays: top_overlays(),
        ..Heatmap::default()
    }
}

/// The value of cell `i` of `l`: `yes` where `reached`, otherwise not reached (blank
/// beyond the level's reach).
fn answer(l: &LevelReach, i: usize, reached: Option<f64>) -> Option<f64> {
    let n = l.level.n;
    reached.or_else(|| {
        l.level
            .within_reach(i % n, i / n)
            .then_some(UNREACHED_VALUE)
    })
}

/// The reachable area at the level's height, seen from above, the base inside its limits
/// `yaw_limits` \[rad\] (for the note).
pub fn top_view(l: &LevelReach, yaw_limits: (f64, f64)) -> Heatmap {
    let z = l.level.z_m;
    let values = (0..l.any.len())
        .map(|i| answer(l, i, l.any[i].then_some(REACHED_VALUE)))
        .collect();
    let mut h = level_map(
        l,
        format!("reachable area at z = {} mm (top view)", height_mm(z)),
        values,
    );
    h.categories = vec![
        Category {
            value: REACHED_VALUE,
            name: "reachable".to_string(),
            color: YES,
        },
        Category {
            value: UNREACHED_VALUE,
            name: "not reachable".to_string(),
            color: NO,
        },
    ];
    h.notes = vec![format!(
        "Seen from above at z = {} mm; the base swept over its range ({:.0}° to {:.0}°).",
        height_mm(z),
        yaw_limits.0.to_degrees(),
        yaw_limits.1.to_degrees()
    )];
    h
}

/// The pick-and-place view at the level's height: where the gripper can point down
/// (within the level's tolerance), where the tool point is reachable only otherwise, and
/// where not at all; `mounting_plane` says whether the plane was an obstacle (for the note).
pub fn gripper_down_view(l: &LevelReach, mounting_plane: bool) -> Heatmap {
    let z = l.level.z_m;
    let tol = l.pitch_tolerance_rad;
    let values = (0..l.any.len())
        .map(|i| {
            let v = if l.down[i] {
                Some(DOWN_VALUE)
            } else {
                l.any[i].then_some(REACHED_VALUE)
            };
            answer(l, i, v)
        })
        .collect();
    let within = if tol > 0.0 {
        format!("within {:.1}°", tol.to_degrees())
    } else {
        "straight".to_string()
    };
    let mut h = level_map(
        l,
        format!(
            "where the gripper can point down at z = {} mm (top view)",
            height_mm(z)
        ),
        values,
    );
    h.categories = vec![
        Category {
            value: DOWN_VALUE,
            name: format!("gripper down {within}"),
            color: DOWN,
        },
        Category {
            value: REACHED_VALUE,
            name: "reachable, gripper not down".to_string(),
            color: YES,
        },
        Category {
            value: UNREACHED_VALUE,
            name: "not reachable".to_string(),
            color: NO,
        },
    ];
    h.notes = vec![format!(
        "Pick and place: the tool point at z = {} mm with the gripper vertical {within} (wrist roll 0), inside every joint limit{}.",
        height_mm(z),
        if mounting_plane {
            ", links above the mounting plane"
        } else {
            ""
        }
    )];
    h
}
