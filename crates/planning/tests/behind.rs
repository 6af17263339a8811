//! The half-plane behind the yaw axis (`Cell::behind`): the index, pitch range and
//! manipulability of the point (−r, 0, z) at azimuth π, against the closed-form IK re-run
//! there with the direction sample turned by π; the azimuth queries at π against it; and
//! the map file's version 2 columns, with version 1 files still read.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::PI;

use arm::{Arm, JointAngles};
use nalgebra::{Rotation3, Unit, Vector3};
use planning::workspace::{Behind, BoxObstacle, Map, MapSpec, Obstacles, fibonacci_sphere};

fn spec(res: f64, directions: usize) -> MapSpec {
    MapSpec {
        resolution_m: res,
        directions,
        pitch_step_rad: 5f64.to_radians(),
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        },
    }
}

/// A deck in front of the yaw axis (so that it matters behind the arm only when the
/// base turns back), and the plane.
fn deck_in_front() -> Obstacles {
    Obstacles {
        mounting_plane: true,
        boxes: vec![BoxObstacle {
            min: [0.0, -0.2, -0.05],
            max: [0.3, 0.2, 0.04],
        }],
    }
}

/// Inside every limit (the map's slack, 1e-12 rad), every joint point above the plane
/// and no link through a box.
fn valid_and_clear(arm: &Arm, q: &JointAngles, obstacles: &Obstacles) -> bool {
    let p = arm.joint_points(q);
    arm.within_limits(q, 1e-12)
        && p.iter().all(|p| p.z >= 0.0)
        && !p
            .windows(2)
            .any(|w| obstacles.boxes.iter().any(|b| b.hits_segment(&w[0], &w[1])))
}

/// What the map should hold behind the yaw axis at (r, z), computed at (−r, 0, z)
/// directly: the directions (the map's sample turned by π about z) that some valid, clear
/// branch reaches, the pitches of the roll-0 sweep that some valid, clear branch reaches,
/// and the best manipulability among the direction solutions.
fn behind_by_ik(arm: &Arm, map: &Map, r: f64, z: f64) -> Behind {
    let p = Vector3::new(-r, 0.0, z);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), PI);
    let dirs = fibonacci_sphere(map.spec.directions);
    let mut hits = 0;
    let mut best: Option<f64> = None;
    for d in &dirs {
        let a = Unit::new_normalize(turn * d.into_inner());
        let mut hit = false;
        for s in arm.ik_approach(&p, &a).iter() {
            // The branch puts the tool at p along a (FK round trip) …
            let (tool, approach) = arm.tool_point_and_approach(&s.q);
            if (tool - p).norm() > 1e-9 || (approach - a.into_inner()).norm() > 1e-9 {
                continue;
            }
            // … and counts when it is valid and clear.
            if valid_and_clear(arm, &s.q, &map.spec.obstacles) {
                hit = true;
                let m = arm.jacobian(&s.q).position_manipulability();
                best = Some(best.map_or(m, |b: f64| b.max(m)));
            }
        }
        hits += usize::from(hit);
    }
    let steps = (std::f64::consts::TAU / map.spec.pitch_step_rad).round() as usize;
    let mut pitch: Option<(f64, f64)> = None;
    for k in 0..steps {
        let phi = -PI + k as f64 * map.spec.pitch_step_rad;
        if arm
            .ik_pitch(&p, phi)
            .iter()
            .any(|s| valid_and_clear(arm, &s.q, &map.spec.obstacles))
        {
            pitch = Some(pitch.map_or((phi, phi), |(lo, hi)| (lo.min(phi), hi.max(phi))));
        }
    }
    Behind {
        index: hits as f64 / dirs.len() as f64,
        pitch_range: pitch,
        manipulability: best.unwrap_or(0.0),
        tick_error_m: 0.0,
    }
}

#[test]
fn every_cell_behind_the_axis_agrees_with_ik_at_minus_r() {
    agrees_behind(spec(0.02, 40));
}

#[test]
fn with_a_box_the_half_behind_sees_it_turned() {
    agrees_behind(MapSpec {
        obstacles: deck_in_front(),
        ..spec(0.02, 40)
    });
}

fn agrees_behind(spec: MapSpec) {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec).unwrap();
    assert!(map.behind);
    let (mut reached, mut only_behind, mut index_mismatches) = (0, 0, Vec::new());
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let c = map.cell(ir, iz).unwrap();
            let (r, z) = map.center(ir, iz);
            let want = behind_by_ik(&arm, &map, r, z);
            let b = &c.behind;
            if b.index != want.index {
                index_mismatches.push(format!(
                    "({r:.3}, {z:.3}): {} vs {} by IK at −r",
                    b.index, want.index
                ));
            }
            if map.spec.obstacles.boxes.is_empty() {
                assert_eq!(
                    b.pitch_range, want.pitch_range,
                    "({r:.3}, {z:.3}): pitch range behind"
                );
            } else if let Some((lo, hi)) = b.pitch_range {
                // With boxes, only the configurations clear at every azimuth: within.
                let (wlo, whi) = want.pitch_range.unwrap();
                assert!(
                    lo >= wlo && hi <= whi,
                    "({r:.3}, {z:.3}): pitch range behind"
                );
            }
            if want.manipulability > 0.0 {
                let rel = (b.manipulability - want.manipulability).abs() / want.manipulability;
                assert!(
                    rel < 1e-9,
                    "({r:.3}, {z:.3}): {} vs {}",
                    b.manipulability,
                    want.manipulability
                );
                assert!(b.tick_error_m > 0.0 && b.tick_error_m < 0.05);
            } else {
                assert_eq!((b.manipulability, b.tick_error_m), (0.0, 0.0));
            }
            // A point reached behind is reachable at azimuth π, and counted reachable
            // (with boxes the sweep keeps only what is clear at every azimuth).
            if b.index > 0.0 || b.pitch_range.is_some() {
                reached += 1;
                let symmetric = map.spec.obstacles.boxes.is_empty();
                assert!(!symmetric || (c.reachable() && c.reachable_at(PI, map.yaw_limits)));
                if !c.reachable_at(0.0, map.yaw_limits) {
                    only_behind += 1;
                }
            }
        }
    }
    // The same IK on a turned input may put a branch a rounding error on the other side
    // of a limit; none did on this grid.
    assert!(
        index_mismatches.is_empty(),
        "{} cells: {}",
        index_mismatches.len(),
        index_mismatches.join("; ")
    );
    assert!(reached > 50, "only {reached} cells reached behind");
    assert!(
        only_behind > 0,
        "some cells of the nominal arm are reached only with the base turned back"
    );
}

/// At azimuth π the sweep's answer (some solution's base angle turned by π inside the
/// limits, or a pitch solution behind) agrees with the behind numbers, except for cells
/// settled by the position-only problem (index 0, reached by no sample).
#[test]
fn reachable_at_pi_iff_reached_behind() {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.02, 40)).unwrap();
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let c = map.cell(ir, iz).unwrap();
            if c.settled_by_position() {
                continue;
            }
            let by_numbers = c.behind.index > 0.0 || c.behind.pitch_range.is_some();
            assert_eq!(
                c.reachable_at(PI, map.yaw_limits),
                by_numbers,
                "cell ({ir}, {iz}): {c:?}"
            );
        }
    }
}

#[test]
fn version_2_files_round_trip_and_version_1_files_are_read_without_the_half_behind() {
    let arm = Arm::nominal();
    let hash = program::arm_hash(&arm);
    let map = Map::compute(&arm, &spec(0.03, 20)).unwrap();
    let text = map.to_text(&arm.name, &hash);
    assert!(text.starts_with("# pioneer-arm reach map v2\n"));
    let (back, _) = Map::from_text(&text, "m.txt").unwrap();
    assert_eq!(back, map);
    assert_eq!(back.to_text(&arm.name, &hash), text);
    assert!(map.cells.iter().any(|c| c.behind.index > 0.0));

    // The same map as version 1 wrote it: the old first line and header, nine fields.
    let v1: String = text
        .lines()
        .map(|l| {
            if l == "# pioneer-arm reach map v2" {
                "# pioneer-arm reach map v1".to_string()
            } else if l.starts_with('#') {
                l.to_string()
            } else {
                l.split(',').take(9).collect::<Vec<_>>().join(",")
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    let (old, _) = Map::from_text(&v1, "old.txt").unwrap();
    assert!(!old.behind);
    for (a, b) in old.cells.iter().zip(&map.cells) {
        assert_eq!(a.behind, Behind::default());
        assert_eq!(
            (
                a.index,
                a.pitch_range,
                a.yaw_range,
                a.manipulability,
                a.tick_error_m
            ),
            (
                b.index,
                b.pitch_range,
                b.yaw_range,
                b.manipulability,
                b.tick_error_m
            )
        );
    }
    // Written back as version 1, and read back equal.
    let again = old.to_text(&arm.name, &hash);
    assert!(again.starts_with("# pioneer-arm reach map v1\n"));
    assert!(Map::from_text(&again, "again.txt").unwrap().0 == old);

    // A version 2 row with version 1's fields is refused with its line.
    let first_row = text
        .lines()
        .position(|l| l.starts_with(|ch: char| ch.is_ascii_digit()))
        .unwrap();
    let cut: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == first_row {
                l.split(',').take(9).collect::<Vec<_>>().join(",")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let e = Map::from_text(&cut, "m.txt").unwrap_err();
    assert_eq!(e.line, first_row + 1, "{e}");
    assert!(e.reason.contains("expected 14 fields"), "{e}");
    // A behind index outside [0, 1] is named.
    let bad: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == first_row {
                let mut f: Vec<&str> = l.split(',').collect();
                f[9] = "1.5";
                f.join(",")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let e = Map::from_text(&bad, "m.txt").unwrap_err();
    assert!(e.reason.contains("behind_index 1.5"), "{e}");
}

#[test]
fn a_point_takes_the_numbers_of_its_side_of_the_yaw_axis() {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.03, 20)).unwrap();
    // A cell reached on both sides, with different indices.
    let (i, c) = map
        .cells
        .iter()
        .enumerate()
        .find(|(_, c)| c.index > 0.0 && c.behind.index > 0.0 && c.index != c.behind.index)
        .unwrap();
    let (r, z) = map.center(i % map.nr, i / map.nr);
    let front = map.at_point(&Vector3::new(r, 0.0, z));
    assert_eq!(
        (front.behind, front.index, front.pitch_range),
        (false, c.index, c.pitch_range)
    );
    assert_eq!(front.cell, Some((r, z)));
    assert!((front.r - r).abs() < 1e-15);
    let back = map.at_point(&Vector3::new(-r, 0.0, z));
    assert_eq!(
        (back.behind, back.index, back.pitch_range),
        (true, c.behind.index, c.behind.pitch_range)
    );
    // Off the grid: no cell, index 0.
    let far = map.at_point(&Vector3::new(5.0, 0.0, 0.1));
    assert_eq!((far.cell, far.index, far.pitch_range), (None, 0.0, None));
    // A version 1 map holds nothing behind the axis: a point there takes the front's numbers.
    let mut old = map.clone();
    old.behind = false;
    let back = old.at_point(&Vector3::new(-r, 0.0, z));
    assert_eq!((back.behind, back.index), (false, c.index));
}

#[test]
fn a_point_is_decided_by_solving_with_the_numbers_of_its_cell() {
    use planning::workspace::{Orientation, reachable};
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.03, 20)).unwrap();
    let down = Unit::new_normalize(Vector3::new(0.0, 0.0, -1.0));
    for (p, approach) in [
        (Vector3::new(0.25, 0.05, 0.05), None),
        (Vector3::new(0.25, 0.05, 0.05), Some(down)),
        (Vector3::new(-0.2, 0.0, 0.3), None),
        (Vector3::new(3.0, 0.0, 0.0), None),
    ] {
        let a = map.reach(&arm, &p, approach);
        let orientation = approach.map_or(Orientation::Any, Orientation::Approach);
        assert_eq!(
            a.witness,
            reachable(&arm, &map.spec.obstacles, &p, orientation)
        );
        assert_eq!(a.at, map.at_point(&p));
        let j = a.to_json();
        assert_eq!(j["reachable"], a.witness.is_some());
        assert_eq!(j["cell_behind_the_yaw_axis"], a.at.behind);
        assert_eq!(j["approach"].is_null(), approach.is_none());
        assert_eq!(j["point_m"], serde_json::json!([p.x, p.y, p.z]));
    }
    assert!(
        map.reach(&arm, &Vector3::new(0.25, 0.05, 0.05), None)
            .reachable()
    );
    assert!(
        !map.reach(&arm, &Vector3::new(3.0, 0.0, 0.0), None)
            .reachable()
    );
}

#[test]
fn the_answer_in_words_says_the_verdict_the_side_and_the_nearest_point() {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.03, 20)).unwrap();
    let near = map
        .reach(&arm, &Vector3::new(0.25, 0.05, 0.05), None)
        .to_string();
    let lines: Vec<&str> = near.lines().collect();
    assert_eq!(lines[0], "(0.2500, 0.0500, 0.0500) m: reachable");
    assert!(lines[1].starts_with("for example at ("), "{near}");
    assert!(lines[2].contains("in front of the yaw axis (azimuth 0): reachability index"));
    let far = map
        .reach(&arm, &Vector3::new(3.0, 0.0, 0.0), None)
        .to_string();
    assert!(far.starts_with("(3.0000, 0.0000, 0.0000) m: not reachable\ncell at r = 3.0000 m"));
    let last = far.lines().last().unwrap();
    assert!(last.starts_with("nearest reachable point: ("), "{far}");
    let a = map.reach(&arm, &Vector3::new(3.0, 0.0, 0.0), None);
    let n = a.nearest.unwrap();
    assert!(
        last.contains(&format!("{:.1} mm away", n.distance_m * 1e3)),
        "{far}"
    );
    // Where the point is reached, nothing is offered instead.
    assert!(!near.contains("nearest reachable point"));
    let back = map
        .reach(&arm, &Vector3::new(-0.2, 0.0, 0.3), None)
        .to_string();
    assert!(
        back.contains("behind the yaw axis (azimuth 180 deg)"),
        "{back}"
    );
    let mut old = map.clone();
    old.behind = false;
    let back = old
        .reach(&arm, &Vector3::new(-0.2, 0.0, 0.3), None)
        .to_string();
    assert!(
        back.contains("(azimuth 0; the map file holds nothing behind it)"),
        "{back}"
    );
    assert!(near.ends_with('\n') && far.ends_with('\n'));
}

#[test]
fn the_nearest_point_offered_is_one_the_answer_reaches_with_the_same_approach() {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.02, 20)).unwrap();
    let down = Unit::new_normalize(Vector3::new(0.0, 0.0, -1.0));
    // (0.10, 0, 0.05): the nearest cell in the arm's plane is reached only behind the yaw
    // axis; the point offered is reached where it is.
    for (p, approach) in [
        (Vector3::new(0.10, 0.0, 0.05), None),
        (Vector3::new(0.10, 0.0, 0.05), Some(down)),
        (Vector3::new(0.6, -0.2, 0.3), Some(down)),
    ] {
        let a = map.reach(&arm, &p, approach);
        assert!(!a.reachable(), "{p:?}");
        let n = a.nearest.unwrap();
        let again = map.reach(&arm, &n.point_m, approach);
        assert!(again.reachable(), "{p:?}: {:?}", n.point_m);
        assert!(again.nearest.is_none());
        let (tool, z) = arm.tool_point_and_approach(&n.configuration);
        assert!((tool - n.point_m).norm() < 1e-9);
        if let Some(u) = approach {
            assert!(z.angle(&u) < 1e-9);
        }
        let j = a.to_json();
        assert_eq!(
            j["nearest_reachable_point_m"],
            serde_json::json!([n.point_m.x, n.point_m.y, n.point_m.z])
        );
        assert_eq!(
            j["nearest_reachable_distance_m"],
            serde_json::json!(n.distance_m)
        );
        assert!((n.distance_m - (n.point_m - p).norm()).abs() < 1e-12);
    }
}
