//! The side views of a workspace map: heat maps over the (r, z) plane, r signed, with the
//! arm's base and the mounting plane drawn over them.

use arm::Arm;
use planning::workspace::{AZIMUTH_SAMPLES, AccuracyLayer, AzimuthReach, Half, Map};

use crate::animation::BASE_RADIUS_M;
use crate::chart::{Series, SeriesStyle};
use crate::heatmap::{Heatmap, Palette};

/// The r axis of the side views: signed, so that the half-plane behind the yaw axis
/// (where the base is turned back) has its own side.
pub const R_LABEL: &str = "r: signed distance from the yaw axis [m] (r < 0: behind it)";

/// The palette index of the base's outline (orange: apart from every category colour).
pub(crate) const BASE_COLOR: usize = 1;

/// The arm's base (a cylinder about the yaw axis up to the shoulder height, then the
/// shoulder offset) and, when it is an obstacle, the mounting plane at z = 0, as seen in
/// the (r, z) plane, over `r` (the r range shown).
pub fn side_overlays(arm: &Arm, mounting_plane: bool, r: (f64, f64)) -> Vec<Series> {
    let g = &arm.geometry;
    let b = BASE_RADIUS_M;
    let mut out = vec![Series {
        name: "arm base and shoulder offset".to_string(),
        points: vec![
            (-b, 0.0),
            (-b, g.h_sk1),
            (b, g.h_sk1),
            (b, 0.0),
            (-b, 0.0),
            (-b, g.h_sk1),
            (g.r_sk1, g.h_sk1),
        ],
        style: SeriesStyle::Line,
        color: BASE_COLOR,
    }];
    if mounting_plane {
        out.push(Series {
            name: "mounting plane (z = 0, an obstacle)".to_string(),
            points: vec![(r.0.min(-b), 0.0), (r.1.max(b), 0.0)],
            style: SeriesStyle::Dashed,
            color: 7,
        });
    }
    out
}

/// The halves of the side views' columns, left to right, and the r of the first one's
/// centre \[m\]: with [`Map::mirrors`], the map's columns mirrored behind the yaw axis,
/// then its own; otherwise its own.
fn side_columns(map: &Map) -> (Vec<(usize, bool)>, f64) {
    let res = map.spec.resolution_m;
    let front = (0..map.nr).map(|ir| (ir, false));
    if map.mirrors() {
        let behind = (0..map.nr).rev().map(|ir| (ir, true));
        (
            behind.chain(front).collect(),
            -(map.r0_m + (map.nr as f64 - 1.0) * res),
        )
    } else {
        (front.collect(), map.r0_m)
    }
}

/// A heat map over the map's (r, z) plane of `value(half)`: the section through the
/// base's x–z plane, r signed (behind the yaw axis at r < 0, where the map holds that
/// half), with the base and the mounting plane drawn over it; the colour scale is fitted
/// to the data unless `range`.
pub fn side_view(
    arm: &Arm,
    map: &Map,
    title: &str,
    label: &str,
    value: impl Fn(&Half) -> Option<f64>,
    range: Option<(f64, f64)>,
) -> Heatmap {
    let (columns, x0) = side_columns(map);
    let values = (0..map.nz)
        .flat_map(|iz| {
            columns
                .iter()
                .map(move |&(ir, behind)| map.half(ir, iz, behind))
        })
        .map(|h| h.and_then(|h| value(&h)))
        .collect();
    let mut notes = Vec::new();
    if !map.behind {
        notes.push(
            "The map file (version 1) holds no data behind the yaw axis: only r > 0 is drawn."
                .to_string(),
        );
    }
    let h = Heatmap {
        title: title.to_string(),
        x_label: R_LABEL.to_string(),
        y_label: "z: height above the mounting plane [m]".to_string(),
        x0,
        dx: map.spec.resolution_m,
        nx: columns.len(),
        y0: map.z0_m,
        dy: map.spec.resolution_m,
        ny: map.nz,
        values,
        value_label: label.to_string(),
        range,
        palette: Palette::Sequential,
        equal_aspect: true,
        notes,
        ..Heatmap::default()
    };
    with_base(h, arm, map)
}

/// `h` (a side view of `map`) with the base drawn over it, and the mounting plane under
/// the cells drawn (so that the plane does not widen the frame).
fn with_base(mut h: Heatmap, arm: &Arm, map: &Map) -> Heatmap {
    let res = h.dx;
    let drawn = h
        .values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_some_and(f64::is_finite))
        .map(|(i, _)| h.x0 + (i % h.nx.max(1)) as f64 * res);
    let r = drawn.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
        (lo.min(r - res / 2.0), hi.max(r + res / 2.0))
    });
    let r = if r.0.is_finite() { r } else { map.r_span() };
    h.overlays = side_overlays(arm, map.spec.obstacles.mounting_plane, r);
    h
}

/// The four side views of a map, each with the stem of its file: the reachability index,
/// the roll-0 pitch range, the tool-point error of one tick and the manipulability.
pub fn side_views(arm: &Arm, map: &Map) -> Vec<(String, Heatmap)> {
    vec![
        (
            "reachability-index".to_string(),
            side_view(
                arm,
                map,
                "reachability index (fraction of approach directions), side view",
                "reachability index",
                |h| h.reached.then_some(h.index),
                None,
            ),
        ),
        (
            "pitch-range".to_string(),
            side_view(
                arm,
                map,
                "tool pitch range with the wrist roll at 0",
                "pitch range [deg]",
                |h| h.pitch_range.map(|(a, b)| (b - a).to_degrees()),
                None,
            ),
        ),
        (
            "quantisation-error".to_string(),
            side_view(
                arm,
                map,
                "tool-point error of one tick on every joint",
                "error [mm]",
                |h| (h.index > 0.0).then_some(h.tick_error_m * 1e3),
                None,
            ),
        ),
        (
            "manipulability".to_string(),
            side_view(
                arm,
                map,
                "best manipulability of the tool point",
                "manipulability [mm³/rad³]",
                |h| (h.index > 0.0).then_some(h.manipulability * 1e9),
                None,
            ),
        ),
    ]
}

/// The "programmable accuracy" side view of `layer` (computed in front of the yaw axis).
pub fn accuracy_view(arm: &Arm, map: &Map, layer: &AccuracyLayer) -> Heatmap {
    let mut h = side_view(
        arm,
        map,
        &format!(
            "programmable accuracy: best tool-point error by ticks, gripper down within {:.1}°",
            layer.pitch_tolerance_rad.to_degrees()
        ),
        "error [mm]",
        |h| {
            (!h.behind)
                .then(|| layer.values_m.get(h.cell).copied().flatten())
                .flatten()
                .map(|e| e * 1e3)
        },
        None,
    );
    h.notes.push(
        "Computed in front of the yaw axis only (r > 0), the median over 9 azimuths across the base range; r < 0 is not computed."
            .to_string(),
    );
    h
}

/// The palette index of the boxes' swept shadows (apart from the base's orange).
pub(crate) const SHADOW_COLOR: usize = 3;

/// The fraction of azimuths at which each ring cell is reached among the map's boxes, over
/// (r, z) with r ≥ 0 (a cell is a ring about the yaw axis), with each box's shadow swept
/// about the axis (the ring it fills at some azimuth) and the base and the plane drawn
/// over it.
pub fn azimuth_view(arm: &Arm, map: &Map, reach: &AzimuthReach) -> Heatmap {
    let values = (0..map.nz)
        .flat_map(|iz| (0..map.nr).map(move |ir| iz * map.nr + ir))
        .map(|i| {
            let f = reach.fraction[i];
            (f > 0.0).then_some(100.0 * f)
        })
        .collect();
    let mut h = Heatmap {
        title: format!(
            "azimuths at which each ring is reached, among {} box{} (every {:.0}°)",
            map.spec.obstacles.boxes.len(),
            if map.spec.obstacles.boxes.len() == 1 { "" } else { "es" },
            360.0 / AZIMUTH_SAMPLES as f64
        ),
        x_label: "r: distance from the yaw axis [m] (each cell a ring about it)".to_string(),
        y_label: "z: height above the mounting plane [m]".to_string(),
        x0: map.r0_m,
        dx: map.spec.resolution_m,
        nx: map.nr,
        y0: map.z0_m,
        dy: map.spec.resolution_m,
        ny: map.nz,
        values,
        value_label: "azimuths reached [% of the circle]".to_string(),
        range: Some((0.0, 100.0)),
        palette: Palette::Sequential,
        equal_aspect: true,
        notes: vec![
            "The share of the circle each ring is reached at: a box in the way, or the base range, leaves out the rest.".to_string(),
        ],
        ..Heatmap::default()
    };
    let (r_lo, r_hi) = map.r_span();
    h.overlays = side_overlays(
        arm,
        map.spec.obstacles.mounting_plane,
        (r_lo.max(0.0), r_hi),
    );
    // The base's outline reaches behind the axis: keep r ≥ 0 in the frame.
    for o in &mut h.overlays {
        for p in &mut o.points {
            p.0 = p.0.max(0.0);
        }
    }
    for (k, b) in map.spec.obstacles.boxes.iter().enumerate() {
        let (r0, r1, z0, z1) = b.ring();
        h.overlays.push(Series {
            name: if k == 0 {
                "box swept about the yaw axis (its shadow)".to_string()
            } else {
                String::new()
            },
            points: vec![(r0, z0), (r1, z0), (r1, z1), (r0, z1), (r0, z0)],
            style: SeriesStyle::Dashed,
            color: SHADOW_COLOR,
        });
    }
    h
}
