//! The limits overlay against the two maps: a cell drawn lost is reachable before and
//! not after, gained the reverse, kept both, blank neither; the legend counts what
//! `compare` counts.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::{Arm, Joint};
use planning::workspace::{
    Bound, Cell, LimitChange, Map, MapSpec, cell_changes, compare, with_limits,
};

fn map(reachable: &[bool]) -> Map {
    Map {
        spec: MapSpec::default_for_report(),
        r0_m: 0.0,
        z0_m: 0.0,
        nr: reachable.len(),
        nz: 1,
        cells: reachable
            .iter()
            .map(|&r| Cell {
                pitch_range: r.then_some((0.0, 0.0)),
                ..Cell::default()
            })
            .collect(),
        yaw_limits: (-1.0, 1.0),
        evaluations: 0,
        behind: false,
    }
}

/// "kept" was white on white: the overlay of an unchanged map was blank.
#[test]
fn the_overlay_draws_lost_kept_and_gained_as_three_visible_categories() {
    let before = map(&[true, true, false, true, false]);
    let after = map(&[true, false, true, true, false]);
    let h = report::limits::overlay(&Arm::nominal(), &before, &cell_changes(&before, &after));
    assert_eq!(
        h.values,
        [Some(0.0), Some(-1.0), Some(1.0), Some(0.0), None]
    );
    let names: Vec<&str> = h.categories.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["lost (1 cells)", "kept (2 cells)", "gained (1 cells)"]
    );
    // Distinct colours, none of them the white of the background.
    for (i, c) in h.categories.iter().enumerate() {
        assert_ne!(c.color, (255, 255, 255), "{}", c.name);
        for d in &h.categories[i + 1..] {
            assert_ne!(c.color, d.color);
        }
    }
}

#[test]
fn every_cell_drawn_agrees_with_the_two_maps() {
    let arm = Arm::nominal();
    let spec = MapSpec {
        resolution_m: 0.02,
        directions: 20,
        ..MapSpec::default_for_report()
    };
    // The elbow's range cut by a quarter at one end: cells are lost.
    let s = arm.joints[Joint::Elbow.index()].servo;
    let after_arm = with_limits(
        &arm,
        &[LimitChange {
            joint: Joint::Elbow,
            bound: Bound::Min,
            tick: s.min + (s.max - s.min) / 4,
            asked_deg: None,
        }],
    )
    .unwrap();
    let before = Map::compute(&arm, &spec).unwrap();
    let after = Map::compute(&after_arm, &spec).unwrap();
    let h = report::limits::overlay(&arm, &before, &cell_changes(&before, &after));
    assert_eq!((h.nx, h.ny), (before.nr, before.nz));
    let mut counts = [0usize; 3];
    for iz in 0..before.nz {
        for ir in 0..before.nr {
            let (b, a) = (
                before.cell(ir, iz).unwrap().reachable(),
                after.cell(ir, iz).unwrap().reachable(),
            );
            let drawn = h.values[iz * h.nx + ir];
            let want = match (b, a) {
                (true, false) => Some(-1.0),
                (true, true) => Some(0.0),
                (false, true) => Some(1.0),
                (false, false) => None,
            };
            assert_eq!(drawn, want, "cell ({ir}, {iz})");
            // The cell is drawn at its centre.
            let (r, z) = before.center(ir, iz);
            assert!((h.x0 + ir as f64 * h.dx - r).abs() < 1e-12);
            assert!((h.y0 + iz as f64 * h.dy - z).abs() < 1e-12);
            if let Some(v) = drawn {
                counts[(v + 1.0) as usize] += 1;
            }
        }
    }
    let cmp = compare(&before, &after);
    assert!(cmp.cells_lost > 0, "the change loses cells");
    assert_eq!(counts[0], cmp.cells_lost);
    assert_eq!(counts[2], cmp.cells_gained);
    assert_eq!(
        h.categories[0].name,
        format!("lost ({} cells)", cmp.cells_lost)
    );
}

#[test]
fn the_json_holds_the_changes_the_comparison_the_sensitivity_and_the_task_points() {
    let before = map(&[true, true, false, true, false]);
    let after = map(&[true, false, true, true, false]);
    let cmp = compare(&before, &after);
    let cells = cell_changes(&before, &after);
    let changes = [LimitChange::parse(&Arm::nominal(), "elbow.min=40", false).unwrap()];
    let sens = [planning::workspace::Sensitivity {
        joint: Joint::Elbow,
        bound: Bound::Min,
        ticks: 5,
        volume_per_tick_m3: 2e-6,
    }];
    let lines = ["t.toml: object `red` pick becomes reachable".to_string()];
    let l = report::limits::Limits {
        arm: &Arm::nominal(),
        changes: &changes,
        before: &before,
        summaries: (before.summary(), after.summary()),
        comparison: &cmp,
        cells: &cells,
        sensitivity: &sens,
        checked: &[],
        task_lines: &lines,
    };
    let j = l.to_json();
    // Both ways: the elbow's servo min (tick 40) is its model max (sign −1).
    let c = &j["changes"][0];
    assert_eq!(
        (&c["joint"], &c["bound"], &c["servo_bound"], &c["tick"]),
        (
            &serde_json::json!("elbow"),
            &serde_json::json!("max"),
            &serde_json::json!("min"),
            &serde_json::json!(40)
        )
    );
    let deg = Arm::nominal().joints[Joint::Elbow.index()]
        .angle(40.0)
        .to_degrees();
    assert_eq!(c["deg"], deg);
    assert!(c["asked_deg"].is_null());
    assert_eq!(
        (j["cells_lost"].as_u64(), j["cells_gained"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(j["volume_lost_m3"], cmp.volume_lost_m3);
    assert_eq!(j["before"]["volume_m3"], before.summary().volume_m3);
    assert_eq!(j["directions"], before.spec.directions);
    assert_eq!(j["sensitivity"][0]["joint"], "elbow");
    assert_eq!(j["sensitivity"][0]["bound"], "min");
    assert_eq!(j["task_points"][0], lines[0]);
    // In words: the grid first, then the volumes and the cells.
    let words = l.summary_lines();
    assert_eq!(
        words[0],
        format!("grid: {}", report::limits::grid_line(&before))
    );
    assert!(
        words[3].starts_with("cells lost: 1, gained: 1;"),
        "{}",
        words[3]
    );
    assert!(words[1].starts_with("reachable volume: "));
}
