//! The figures of a joint-limit what-if: the signed section before and after, the change
//! of each ring's azimuths, the reach over azimuth, and one curve chart per joint.

use arm::{Arm, Joint};
use planning::limits::{
    Bound, Comparison, Curves, LimitMap, PointChange, ring_changes, section_changes,
};

use crate::chart::{Chart, Series, SeriesStyle};
use crate::heatmap::{Category, Heatmap, Palette};
use crate::workspace::{R_LABEL, side_overlays};

/// The section's categories: a point's change, its value in the grid, its colour.
/// A section category: the change, its value in the grid, its colour, its legend text.
type SectionCategory = (PointChange, f64, (u8, u8, u8), &'static str);

const CATEGORIES: [SectionCategory; 5] = [
    (PointChange::Lost, -2.0, (178, 24, 43), "lost"),
    (
        PointChange::Fewer,
        -1.0,
        (244, 165, 130),
        "kept, its ring over fewer azimuths",
    ),
    (PointChange::Same, 0.0, (190, 190, 190), "kept"),
    (
        PointChange::More,
        1.0,
        (146, 197, 222),
        "kept, its ring over more azimuths",
    ),
    (PointChange::Gained, 2.0, (33, 102, 172), "gained"),
];

/// The value the section draws for a change.
pub fn section_value(c: PointChange) -> f64 {
    CATEGORIES
        .iter()
        .find(|(k, ..)| *k == c)
        .map_or(0.0, |(_, v, ..)| *v)
}

/// The z axis of every figure over the arm's plane.
const Z_LABEL: &str = "z: height above the mounting plane [m]";

/// The signed section through the base's x–z plane ([`section_changes`]): each point
/// lost, gained or kept at its own azimuth (0 in front of the yaw axis, π behind it), a
/// kept point also saying whether its ring lost or gained azimuths elsewhere; the legend
/// counts the points of each kind.
pub fn section(arm: &Arm, before: &LimitMap, after: &LimitMap) -> Heatmap {
    let values: Vec<Option<f64>> = section_changes(before, after)
        .into_iter()
        .map(|c| c.map(section_value))
        .collect();
    let res = before.spec.resolution_m;
    let r_max = before.r0_m + (before.nr as f64 - 1.0) * res;
    let categories = CATEGORIES
        .iter()
        .map(|&(_, value, color, what)| Category {
            value,
            name: format!(
                "{what} ({} points)",
                values.iter().filter(|v| **v == Some(value)).count()
            ),
            color,
        })
        .collect();
    Heatmap {
        title: "limit change in the base's x–z plane: points lost, kept and gained".to_string(),
        x_label: R_LABEL.to_string(),
        y_label: Z_LABEL.to_string(),
        x0: -r_max,
        dx: res,
        nx: 2 * before.nr,
        y0: before.z0_m,
        dy: res,
        ny: before.nz,
        categories,
        values,
        value_label: "points".to_string(),
        equal_aspect: true,
        overlays: side_overlays(
            arm,
            before.spec.obstacles.mounting_plane,
            (-r_max - res / 2.0, r_max + res / 2.0),
        ),
        ..Heatmap::default()
    }
}

/// Per ring (r ≥ 0), the azimuths the change takes away \[deg\]: positive (red) where
/// the ring is reachable over fewer azimuths after, negative (blue) over more; blank
/// where it is reachable neither before nor after.
pub fn rings(arm: &Arm, before: &LimitMap, after: &LimitMap) -> Heatmap {
    let changes = ring_changes(before, after);
    let values: Vec<Option<f64>> = changes
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.map(|_| (before.cells[i].coverage_rad - after.cells[i].coverage_rad).to_degrees())
        })
        .collect();
    let res = before.spec.resolution_m;
    let changed = changes
        .iter()
        .filter(|c| !matches!(c, None | Some(PointChange::Same)))
        .count();
    Heatmap {
        title: "limit change: the azimuths each ring about the yaw axis loses".to_string(),
        x_label: "r: distance from the yaw axis [m]".to_string(),
        y_label: Z_LABEL.to_string(),
        x0: before.r0_m,
        dx: res,
        nx: before.nr,
        y0: before.z0_m,
        dy: res,
        ny: before.nz,
        values,
        value_label: "azimuth lost [deg] (< 0: gained)".to_string(),
        palette: Palette::Diverging,
        equal_aspect: true,
        overlays: side_overlays(
            arm,
            before.spec.obstacles.mounting_plane,
            (
                before.r0_m - res / 2.0,
                before.r0_m + (before.nr as f64 - 0.5) * res,
            ),
        ),
        notes: vec![format!(
            "{changed} of {} reachable rings change their azimuths",
            changes.iter().filter(|c| c.is_some()).count()
        )],
        ..Heatmap::default()
    }
}

/// Azimuth bins of the reach-over-azimuth chart (1°).
pub const AZIMUTH_BINS: usize = 360;

/// The reachable volume per degree of azimuth before and after \[cm³/°\], over the
/// azimuth \[deg\]: where around the yaw axis the change loses or gains reach.
pub fn azimuths(before: &LimitMap, after: &LimitMap, cmp: &Comparison) -> Chart {
    let per_degree = std::f64::consts::PI / 180.0 * 1e6;
    let line = |m: &LimitMap| -> Vec<(f64, f64)> {
        m.azimuth_profile(AZIMUTH_BINS)
            .into_iter()
            .map(|(theta, d)| (theta.to_degrees(), d * per_degree))
            .collect()
    };
    let (vb, va) = (before.summary().volume_m3, after.summary().volume_m3);
    let (b, a) = (line(before), line(after));
    let top = b.iter().chain(&a).map(|p| p.1).fold(0.0f64, f64::max);
    Chart {
        title: "reach over azimuth before and after the limit change".to_string(),
        x_label: "azimuth about the yaw axis [deg] (0: the base's x axis)".to_string(),
        y_label: "reachable volume per degree of azimuth [cm³/°]".to_string(),
        series: vec![
            Series {
                name: format!("before ({vb:.4} m³)"),
                points: b,
                style: SeriesStyle::Line,
                color: 0,
            },
            Series {
                name: format!("after ({va:.4} m³)"),
                points: a,
                style: SeriesStyle::Dashed,
                color: 3,
            },
        ],
        x_range: Some((-180.0, 180.0)),
        // From 0: the share of reach lost reads off the height.
        y_range: Some((0.0, if top > 0.0 { top * 1.08 } else { 1.0 })),
        notes: vec![format!(
            "each curve integrates to its volume (to the 1° bins); {:.4} m³ lost, {:.4} m³ gained",
            cmp.volume_lost_m3, cmp.volume_gained_m3
        )],
        ..Chart::default()
    }
}

/// The curve chart of `joint`: the reachable volume against each of its two model bounds
/// \[deg\], the other bounds at their current values, the current limits marked.
pub fn curve_chart(arm: &Arm, curves: &Curves, joint: Joint) -> Chart {
    let j = &arm.joints[joint.index()];
    let mut series = Vec::new();
    let mut current = Vec::new();
    for (k, c) in curves
        .curves
        .iter()
        .filter(|c| c.joint == joint)
        .enumerate()
    {
        let model = c.change(c.current).model_bound(arm);
        let points: Vec<(f64, f64)> = c
            .ticks
            .iter()
            .zip(&c.volume_m3)
            .map(|(&t, &v)| (j.angle(f64::from(t)).to_degrees(), v))
            .collect();
        series.push(Series {
            name: format!(
                "model {} (servo {} tick)",
                model.name(),
                if c.bound == Bound::Min { "min" } else { "max" }
            ),
            points,
            style: SeriesStyle::Line,
            color: k,
        });
        if let Some(v) = c.volume_at(c.current) {
            current.push((j.angle(f64::from(c.current)).to_degrees(), v));
        }
    }
    series.push(Series {
        name: "current limits".to_string(),
        points: current,
        style: SeriesStyle::Hollow,
        color: 2,
    });
    Chart {
        title: format!(
            "{}: reachable volume against each limit",
            joint.servo().name()
        ),
        x_label: format!("{} limit, model angle [deg]", joint.servo().name()),
        y_label: "reachable volume [m³]".to_string(),
        series,
        notes: vec!["the other limits at their current values".to_string()],
        ..Chart::default()
    }
}
