//! The workspace charts against the library's answers at the same points: every cell a
//! top view or a gripper-down view draws reachable is reachable by
//! `planning::workspace::reachable` (what `reach --point` asks), and every cell drawn
//! unreachable is not; the side views draw the map's halves where the tool point is.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::PI;

use arm::Arm;
use nalgebra::Vector3;
use planning::workspace::{
    Behind, Cell, LevelReach, Map, MapSpec, Orientation, down_pitches, reachable,
};
use report::workspace::{
    DOWN_VALUE, REACHED_VALUE, UNREACHED_VALUE, gripper_down_view, side_view, top_view,
};

/// A coarse map of the nominal arm (20 mm cells, 20 directions): fast in debug.
fn coarse() -> (Arm, Map) {
    let arm = Arm::nominal();
    let spec = MapSpec {
        resolution_m: 0.02,
        directions: 20,
        ..MapSpec::default_for_report()
    };
    let map = Map::compute(&arm, &spec).unwrap();
    (arm, map)
}

/// The centre of cell `i` of a top view.
fn centre(h: &report::Heatmap, i: usize, z: f64) -> Vector3<f64> {
    let (ix, iy) = (i % h.nx, i / h.nx);
    Vector3::new(h.x0 + ix as f64 * h.dx, h.y0 + iy as f64 * h.dy, z)
}

#[test]
fn top_and_gripper_down_views_draw_what_reach_answers_at_every_cell() {
    let (arm, map) = coarse();
    let obstacles = &map.spec.obstacles;
    for (z, tol) in [(0.02, 0.0), (0.1, 5f64.to_radians())] {
        let level = LevelReach::compute(&arm, &map, z, tol);
        let top = top_view(&level, map.yaw_limits);
        let down_view = gripper_down_view(&level, obstacles.mounting_plane);
        let (mut yes, mut down) = (0, 0);
        for (i, (t, d)) in top.values.iter().zip(&down_view.values).enumerate() {
            let p = centre(&top, i, z);
            let any = reachable(&arm, obstacles, &p, Orientation::Any).is_some();
            let vertical = reachable(
                &arm,
                obstacles,
                &p,
                Orientation::GripperDown { tolerance_rad: tol },
            )
            .is_some();
            // Drawn reachable ⇔ reachable; drawn unreachable (or blank, outside the
            // disc) ⇔ not.
            assert_eq!(*t == Some(REACHED_VALUE), any, "top view at {p:?}");
            if !any {
                assert!(t.is_none() || *t == Some(UNREACHED_VALUE), "{p:?}: {t:?}");
            }
            let want = if vertical {
                Some(DOWN_VALUE)
            } else if any {
                Some(REACHED_VALUE)
            } else {
                *t
            };
            assert_eq!(*d, want, "gripper-down view at {p:?}");
            yes += usize::from(any);
            down += usize::from(vertical);
        }
        assert!(yes > 0 && down > 0, "z = {z}: {yes} reached, {down} down");
    }
}

#[test]
fn gripper_down_cells_are_reached_with_the_gripper_down_and_every_value_has_a_category() {
    let (arm, map) = coarse();
    for (z, tol) in [(0.02, 0.0), (0.1, 5f64.to_radians())] {
        let h = gripper_down_view(
            &LevelReach::compute(&arm, &map, z, tol),
            map.spec.obstacles.mounting_plane,
        );
        let categories: Vec<f64> = h.categories.iter().map(|c| c.value).collect();
        let mut down = 0;
        for (i, v) in h.values.iter().enumerate() {
            let Some(v) = v else { continue };
            assert!(categories.contains(v), "value {v} has no category");
            if *v != DOWN_VALUE {
                continue;
            }
            down += 1;
            let p = centre(&h, i, z);
            // FK round trip of a solution that puts the tool point there with the
            // approach within the tolerance of straight down.
            let ok = down_pitches(tol).into_iter().any(|phi| {
                arm.ik_pitch(&p, phi).valid().any(|s| {
                    let (tool, approach) = arm.tool_point_and_approach(&s.q);
                    let angle = approach.angle(&-Vector3::z());
                    (tool - p).norm() < 1e-6 && angle <= tol + 1e-6
                })
            });
            assert!(ok, "{p:?} is marked down but no pose reaches it so");
        }
        assert!(down > 0, "z = {z}: no cell with the gripper down");
    }
}

#[test]
fn the_colour_scales_of_the_side_views_are_the_data_ranges() {
    let (arm, map) = coarse();
    let index = side_view(
        &arm,
        &map,
        "index",
        "index",
        |h| h.reached.then_some(h.index),
        None,
    );
    let yaw = map.yaw_limits;
    let drawn: Vec<f64> = map
        .cells
        .iter()
        .filter(|c| c.reachable_at(0.0, yaw))
        .map(|c| c.index)
        .chain(
            map.cells
                .iter()
                .filter(|c| c.reachable_at(PI, yaw))
                .map(|c| c.behind.index),
        )
        .collect();
    let lo = drawn.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = drawn.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(hi <= 1.0 && hi > lo, "index {lo}..{hi}");
    assert_eq!(index.value_range(), (lo, hi));
    for (name, h) in report::workspace::side_views(&arm, &map) {
        let vals: Vec<f64> = h.values.iter().flatten().copied().collect();
        let want = (
            vals.iter().copied().fold(f64::INFINITY, f64::min),
            vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        assert_eq!(h.value_range(), want, "{name}");
        // The base and the mounting plane are drawn over it, inside the frame.
        assert_eq!(h.overlays.len(), 2, "{name}");
        let ((x0, x1), (y0, y1)) = h.extent();
        for p in h.overlays.iter().flat_map(|s| &s.points) {
            assert!(p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1, "{p:?}");
        }
    }
}

#[test]
fn cells_behind_the_yaw_axis_are_drawn_at_their_side() {
    // A hand-made map whose only reachable cells are reached behind the yaw axis (a
    // roll-0 pitch solution with the base turned back): the side view draws them at
    // r < 0 with their index behind.
    let res = 0.02;
    let spec = MapSpec {
        resolution_m: res,
        ..MapSpec::default_for_report()
    };
    let (nr, nz) = (10, 3);
    let mut cells = vec![Cell::default(); nr * nz];
    for ir in 3..8 {
        cells[nr + ir].behind = Behind {
            index: 0.25,
            pitch_range: Some((0.0, 0.0)),
            ..Default::default()
        };
    }
    let map = Map {
        spec,
        r0_m: res / 2.0,
        z0_m: 0.0,
        nr,
        nz,
        cells,
        yaw_limits: (-0.5, 0.5),
        evaluations: 0,
        behind: true,
    };
    let arm = Arm::nominal();
    let side = side_view(&arm, &map, "t", "i", |h| h.reached.then_some(h.index), None);
    assert_eq!(side.nx, 2 * nr);
    let drawn: Vec<(f64, f64)> = side
        .values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (side.x0 + (i % side.nx) as f64 * side.dx, v)))
        .collect();
    assert_eq!(drawn.len(), 5, "{drawn:?}");
    for (r, v) in &drawn {
        assert!(*r < 0.0 && *v == 0.25, "drawn at r = {r} with {v}");
    }
    // Mirrored: column centres at ±(res/2 + k res), none on the axis.
    let centres: Vec<f64> = (0..side.nx).map(|j| side.x0 + j as f64 * res).collect();
    assert!((centres[nr - 1] + res / 2.0).abs() < 1e-12 && (centres[nr] - res / 2.0).abs() < 1e-12);
    let ((x0, x1), _) = side.extent();
    assert!(
        x0 < -0.1 && x1 > 0.0,
        "the r < 0 cells and the base are shown: {x0}..{x1}"
    );
    // A version 1 map has no half behind: only r > 0 columns, and a note says so.
    let v1 = Map {
        behind: false,
        ..map.clone()
    };
    let side = side_view(&arm, &v1, "t", "i", |h| h.reached.then_some(h.index), None);
    assert_eq!(side.nx, nr);
    assert!(side.notes.iter().any(|n| n.contains("version 1")));
}

#[test]
fn the_nominal_map_draws_cells_reached_only_behind_at_negative_r() {
    let (arm, map) = coarse();
    let yaw = map.yaw_limits;
    let only_behind = map
        .cells
        .iter()
        .filter(|c| !c.reachable_at(0.0, yaw) && c.reachable_at(PI, yaw))
        .count();
    assert!(
        only_behind > 0,
        "the nominal arm reaches some cells only behind"
    );
    let side = side_view(&arm, &map, "t", "i", |h| h.reached.then_some(h.index), None);
    let (behind, front) = side
        .values
        .iter()
        .enumerate()
        .fold((0, 0), |(b, f), (i, v)| {
            let r = side.x0 + (i % side.nx) as f64 * side.dx;
            match v {
                Some(_) if r < 0.0 => (b + 1, f),
                Some(_) => (b, f + 1),
                None => (b, f),
            }
        });
    let at = |theta: f64| {
        map.cells
            .iter()
            .filter(|c| c.reachable_at(theta, yaw))
            .count()
    };
    assert_eq!(front, at(0.0));
    assert_eq!(behind, at(PI));
}

#[test]
fn titles_notes_and_captions_give_one_height_for_each_top_view() {
    let (arm, map) = coarse();
    for z in [0.02, 0.0304, 0.1] {
        let level = LevelReach::compute(&arm, &map, z, 0.0);
        let mm = report::workspace::height_mm(z);
        let stem = format!("top-z{mm}mm");
        let caption = report::captions::caption(std::path::Path::new(&format!("{stem}.png")));
        assert!(
            caption.starts_with(&format!("Top view at {mm} mm height")),
            "{caption}"
        );
        for h in [
            top_view(&level, map.yaw_limits),
            gripper_down_view(&level, true),
        ] {
            assert!(h.title.contains(&format!("at z = {mm} mm")), "{}", h.title);
            assert!(
                h.notes[0].contains(&format!("at z = {mm} mm")),
                "{}",
                h.notes[0]
            );
        }
    }
}

#[test]
fn the_azimuth_chart_draws_each_rings_share_and_each_boxs_shadow() {
    use planning::workspace::{AzimuthReach, BoxObstacle, Obstacles};
    let arm = Arm::nominal();
    let wall = BoxObstacle {
        min: [0.18, -0.095, 0.0],
        max: [0.34, -0.085, 0.08],
    };
    let spec = MapSpec {
        resolution_m: 0.02,
        directions: 20,
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: vec![wall],
        },
        ..MapSpec::default_for_report()
    };
    let map = Map::compute(&arm, &spec).unwrap();
    let az = AzimuthReach::compute(&arm, &map);
    let h = report::workspace::azimuth_view(&arm, &map, &az);
    // Each cell its ring's share, in per cent, where it is reached at all.
    assert_eq!((h.nx, h.ny), (map.nr, map.nz));
    for (i, v) in h.values.iter().enumerate() {
        let f = az.fraction[i];
        assert_eq!(*v, (f > 0.0).then_some(100.0 * f));
    }
    assert_eq!(h.range, Some((0.0, 100.0)));
    // The wall's shadow: the ring it fills about the yaw axis.
    let (r0, r1, z0, z1) = wall.ring();
    assert!((r0 - 0.18f64.hypot(0.085)).abs() < 1e-12);
    assert!((r1 - 0.34f64.hypot(0.095)).abs() < 1e-12);
    let shadow = h
        .overlays
        .iter()
        .find(|s| s.name.contains("swept about the yaw axis"))
        .unwrap();
    assert!(shadow.points.contains(&(r0, z0)) && shadow.points.contains(&(r1, z1)));
    // Nothing is drawn behind the axis: a ring has no sign.
    assert!(
        h.overlays
            .iter()
            .all(|s| s.points.iter().all(|p| p.0 >= 0.0))
    );
    // The ring through the wall's foot is reached at some azimuths, not all.
    let (ir, iz) = map.locate(0.25, 0.02).unwrap();
    let f = az.fraction[iz * map.nr + ir];
    assert!(f > 0.0 && f < 1.0, "{f}");
}
