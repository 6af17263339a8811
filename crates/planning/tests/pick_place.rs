//! The pick-and-place planner, on the example task and on random tasks inside the arm's
//! gripper-vertical workspace: every plan is a valid program whose keyframes reach their
//! targets within the quantisation error, whose descents and lifts are straight within
//! the tolerance, as an independent simulation measures, and that touches nothing at tick
//! resolution, as the independent program check finds; the summary's numbers are
//! recomputed from the program; bad tasks fail with the object, the point and the numbers,
//! or with the file's line and key.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::{Arm, IkStatus, Joint, Reach, SERVO_COUNT, Servo, Ticks};
use collision::{Block, Environment};
use nalgebra::Vector3;
use planning::pick_place::{DEFAULT_TARGET_TOLERANCE_M, Plan, PlanError, Task, plan};
use program::{Checks, Keyframe, Program, Trace};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

fn stacking_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.toml"),
    )
    .unwrap()
}

fn task(text: &str) -> Task {
    Task::from_toml_str(text, "task.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn fk(arm: &Arm, t: &Ticks) -> Vector3<f64> {
    let q = arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
    arm.tool_point_and_approach(&q).0
}

/// The tick that opens the fingers to at least `gap` (the calibration, written out).
fn tick_for_gap(arm: &Arm, gap: f64) -> u8 {
    let g = &arm.gripper;
    let (min, max) = (f64::from(g.servo.min), f64::from(g.servo.max));
    let s = ((gap - g.gap_closed_m) / (g.gap_open_m - g.gap_closed_m)).clamp(0.0, 1.0);
    (min + s * (max - min)).ceil().clamp(min, max) as u8
}

/// Keyframes grouped by label, in order: (label, first index, last index).
fn groups(k: &[Keyframe]) -> Vec<(String, usize, usize)> {
    let mut out: Vec<(String, usize, usize)> = Vec::new();
    for (i, f) in k.iter().enumerate() {
        match out.last_mut() {
            Some(g) if g.0 == f.label => g.2 = i,
            _ => out.push((f.label.clone(), i, i)),
        }
    }
    out
}

/// The task's objects as the program check sees them, built here from the task.
fn task_blocks(task: &Task) -> Vec<Block> {
    task.objects
        .iter()
        .map(|o| Block {
            name: o.name.clone(),
            size_m: o.width_m,
            start: Vector3::from(o.pick),
        })
        .collect()
}

/// Every property of a plan, recomputed from its program.
fn check_plan(ctx: &str, task: &Task, arm: &Arm, plan: &Plan) {
    let env = Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    check_plan_in(ctx, task, arm, plan, &env);
}

/// [`check_plan`] among `env`.
fn check_plan_in(ctx: &str, task: &Task, arm: &Arm, plan: &Plan, env: &Environment) {
    let p = &plan.program;
    let s = &plan.summary;
    let k = &p.keyframes;
    let cal = arm.servos();
    let home: Ticks = arm.home_ticks();
    let c = task.clearance_height_m;
    let tol = task.motion.line_tolerance_m;

    // A valid program for the arm, that reads back.
    let faults = p.validate(arm);
    assert!(faults.is_empty(), "{ctx}: {faults:?}");
    assert_eq!(
        &Program::parse(&p.to_csv(), "plan.csv", arm).unwrap(),
        p,
        "{ctx}"
    );
    assert_eq!(p.meta("task"), Some(task.name.as_str()), "{ctx}");
    assert_eq!(
        p.meta("arm-hash"),
        Some(program::arm_hash(arm).as_str()),
        "{ctx}"
    );
    assert_eq!(
        p.meta("line-tolerance-m").unwrap().parse::<f64>().unwrap(),
        tol,
        "{ctx}"
    );

    // Starts and ends at home.
    assert_eq!(k[0].time_s, 0.0, "{ctx}");
    assert_eq!(k[0].ticks, home, "{ctx}: start");
    assert_eq!(k.last().unwrap().ticks, home, "{ctx}: end");

    // The steps, in order.
    let g = groups(k);
    let mut want = vec!["start".to_string()];
    for o in &task.objects {
        let n = &o.name;
        want.extend([
            format!("{n}: to above pick (gripper open)"),
            format!("{n}: down to pick [line]"),
            format!("{n}: close"),
            format!("{n}: lift [line]"),
            format!("{n}: to above place"),
            format!("{n}: down to place [line]"),
            format!("{n}: open"),
            format!("{n}: lift [line]"),
        ]);
    }
    want.push("home".to_string());
    let got: Vec<&str> = g.iter().map(|x| x.0.as_str()).collect();
    assert_eq!(got, want, "{ctx}: the steps");

    // Every segment no faster than the task's fraction of each servo's speed.
    let fraction = task.motion.joint_speed_fraction;
    for (i, w) in k.windows(2).enumerate() {
        let dt = w[1].time_s - w[0].time_s;
        assert!(dt >= 0.001 - 1e-12, "{ctx}: segment {i}");
        for (j, servo) in cal.iter().enumerate() {
            let d = f64::from(w[0].ticks[j].abs_diff(w[1].ticks[j]));
            assert!(
                d / dt <= servo.max_speed_ticks_per_s * fraction * (1.0 + 1e-9),
                "{ctx}: segment {} → {}: servo {j} at {} ticks/s",
                i,
                i + 1,
                d / dt
            );
        }
    }

    // Targets, gripper, quantisation.
    let open = match task.gripper.open_gap_m {
        Some(gap) => tick_for_gap(arm, gap),
        None => arm.gripper.servo.max,
    };
    assert_eq!(s.quantisation.len(), 2 * task.objects.len(), "{ctx}");
    // The tool point of each grasp and release by FK of its ticks, for the verdict.
    let mut errors = Vec::new();
    for (n, o) in task.objects.iter().enumerate() {
        let close = tick_for_gap(arm, (o.width_m - task.gripper.squeeze_m).max(0.0));
        let step = |m: usize| &g[1 + 8 * n + m];
        let last = |m: usize| &k[step(m).2];
        let pick = Vector3::from(o.pick);
        let place = Vector3::from(o.place);
        // The approach heights: the clearance height, or the highest from which the
        // whole vertical descent is reachable (just above it, it is not).
        let mut heights = [0.0; 2];
        for (h, (a, p)) in heights.iter_mut().zip([
            (&s.approach[2 * n], o.pick),
            (&s.approach[2 * n + 1], o.place),
        ]) {
            assert_eq!(a.object, o.name, "{ctx}");
            assert!(
                a.height_m <= c + 1e-12 && a.height_m >= p[2],
                "{ctx}: {a:?}"
            );
            let mut z = p[2];
            while z < a.height_m {
                assert!(reachable(arm, [p[0], p[1], z]), "{ctx}: {a:?} at {z}");
                z += 0.0005;
            }
            assert!(reachable(arm, [p[0], p[1], a.height_m]), "{ctx}: {a:?}");
            match &a.limited_by {
                None => assert!((a.height_m - c).abs() <= 1e-12, "{ctx}: {a:?}"),
                Some(why) => {
                    assert!(a.height_m < c, "{ctx}: {a:?}");
                    assert!(
                        !reachable(arm, [p[0], p[1], a.height_m + 1e-5]),
                        "{ctx}: {a:?}"
                    );
                    assert!(why.contains("m is"), "{ctx}: {why}");
                }
            }
            *h = a.height_m;
        }
        let above_pick = Vector3::new(pick.x, pick.y, heights[0]);
        let above_place = Vector3::new(place.x, place.y, heights[1]);
        // Where each step ends: its target, within the quantisation error (< 3 mm).
        for (m, target, what) in [
            (0, above_pick, "above pick"),
            (1, pick, "pick"),
            (3, above_pick, "above pick (lift)"),
            (4, above_place, "above place"),
            (5, place, "place"),
            (7, above_place, "above place (lift)"),
        ] {
            let err = (fk(arm, &last(m).ticks) - target).norm();
            assert!(err < 0.003, "{ctx}: {}: {what} missed by {err} m", o.name);
        }
        for (m, target, q) in [
            (1, pick, &s.quantisation[2 * n]),
            (5, place, &s.quantisation[2 * n + 1]),
        ] {
            let err = (fk(arm, &last(m).ticks) - target).norm();
            errors.push(err);
            assert_eq!(q.object, o.name, "{ctx}");
            assert_eq!(q.point, if m == 1 { "pick" } else { "place" }, "{ctx}");
            assert!((q.error_m - err).abs() <= 1e-15, "{ctx}: {q:?} vs {err}");
        }
        // The gripper: open above the pick and on the way down, closed to the object's
        // width less the squeeze from "close" until "open".
        for m in 0..8 {
            let (_, a, b) = step(m);
            let want = if (2..6).contains(&m) { close } else { open };
            for f in &k[*a..=*b] {
                assert_eq!(f.ticks[5], want, "{ctx}: gripper at {:?}", f.label);
            }
        }
        // Closing and opening hold the arm still, for at least the dwell.
        for m in [2, 6] {
            let (_, a, b) = step(m);
            assert_eq!(a, b, "{ctx}: one keyframe");
            assert_eq!(
                k[*a].ticks[..5],
                k[a - 1].ticks[..5],
                "{ctx}: {}",
                k[*a].label
            );
            let dt = k[*a].time_s - k[a - 1].time_s;
            assert!(dt >= task.gripper.dwell_s - 1e-9, "{ctx}: dwell {dt}");
        }
        // Descents and lifts: every keyframe near the straight line between the ends,
        // and no faster on the whole than the vertical speed.
        for m in [1, 3, 5, 7] {
            let (_, a, b) = step(m);
            let from = fk(arm, &k[a - 1].ticks);
            let to = fk(arm, &k[*b].ticks);
            for f in &k[*a..=*b] {
                let d = distance_to_segment(&fk(arm, &f.ticks), &from, &to);
                assert!(
                    d <= tol + 1e-9,
                    "{ctx}: {:?} is {d} m off its line",
                    f.label
                );
            }
            let duration = k[*b].time_s - k[a - 1].time_s;
            let v = task.motion.vertical_speed_m_s;
            assert!(
                duration >= (to - from).norm() / v - 1e-9,
                "{ctx}: {} faster than {v} m/s",
                k[*b].label
            );
        }
    }

    // An independent simulation at 200 Hz.
    let trace = Trace::sample(p, arm, 200.0);
    let checks = Checks::measure(p, &trace);
    assert_eq!(checks.lines.len(), 4 * task.objects.len(), "{ctx}");
    for l in &checks.lines {
        assert!(
            l.max_deviation_m <= tol + 1e-9,
            "{ctx}: {} strays {} m (tolerance {tol})",
            l.label,
            l.max_deviation_m
        );
    }
    assert!(
        s.max_line_deviation_m <= tol,
        "{ctx}: {}",
        s.max_line_deviation_m
    );
    assert!(checks.above.is_empty(), "{ctx}: {:?}", checks.above);

    // No contact at tick resolution, by the program check (which knows only the program,
    // the blocks' start and the scene); every block picked up once and left within the
    // quantisation error of its place point.
    let blocks = task_blocks(task);
    let check = collision::check_program(arm, p, env, &blocks, t_margin(task));
    assert!(check.contacts.is_empty(), "{ctx}: {:?}", check.contacts);
    let picked: Vec<usize> = check.grasps.iter().map(|g| g.0).collect();
    assert_eq!(picked, (0..task.objects.len()).collect::<Vec<_>>(), "{ctx}");
    for (o, pose) in task.objects.iter().zip(&check.final_poses) {
        let err = (pose.translation.vector - Vector3::from(o.place)).norm();
        assert!(err < 0.003, "{ctx}: {} left {err} m from its place", o.name);
    }
    assert_eq!(s.checked_configurations, check.samples, "{ctx}");
    assert_eq!(s.moves.len(), k.len() - 1, "{ctx}");
    for (m, c) in s.moves.iter().zip(&check.moves) {
        assert_eq!(m.label, c.label, "{ctx}");
        assert_eq!(m.clearance_m, c.clearance_m, "{ctx}");
        assert!(m.clearance_m >= 0.0, "{ctx}");
    }

    // The summary, recomputed.
    assert_eq!(s.cycle_time_s, p.duration_s(), "{ctx}");
    assert_eq!(s.keyframes, k.len(), "{ctx}");
    assert!(
        s.pace.windows(2).all(|w| w[0].1 >= w[1].1),
        "{ctx}: pace not longest first"
    );
    let paced: f64 = s.pace.iter().map(|(_, t)| t).sum();
    assert!(
        (paced - s.cycle_time_s).abs() <= 1e-9,
        "{ctx}: pace sums to {paced}"
    );
    assert_eq!(s.margins.len(), SERVO_COUNT, "{ctx}");
    for (j, m) in s.margins.iter().enumerate() {
        assert_eq!(m.servo, Servo::ALL[j], "{ctx}");
        let margin = |f: &Keyframe| (f.ticks[j] - cal[j].min).min(cal[j].max - f.ticks[j]);
        let least = k.iter().map(margin).min().unwrap();
        assert_eq!(m.ticks, least, "{ctx}: margin of {}", m.servo);
        assert!(
            k.iter().any(|f| f.label == m.at && margin(f) == least),
            "{ctx}: margin of {} at {:?}",
            m.servo,
            m.at
        );
    }

    // The verdict, from the errors measured here: the points over the task's tolerance,
    // the worst of them, every descent and lift (4 per object) and the margin.
    let v = &s.verdict;
    let tol = task.motion.target_tolerance_m;
    assert_eq!(v.targets, errors.len(), "{ctx}");
    assert_eq!(
        v.targets_over_tolerance,
        errors.iter().filter(|&&e| e > tol).count(),
        "{ctx}"
    );
    let worst = errors.iter().copied().fold(0.0, f64::max);
    let w = v.worst_target.as_ref().unwrap();
    assert!((w.error_m - worst).abs() <= 1e-15, "{ctx}");
    assert_eq!(v.lines, 4 * task.objects.len(), "{ctx}");
    assert_eq!(v.worst_line_deviation_m, s.max_line_deviation_m, "{ctx}");
    assert_eq!(v.lines_over_tolerance, 0, "{ctx}");
    assert!(v.clearance_meets_margin, "{ctx}");
    assert_eq!(v.meets_tolerance, v.targets_over_tolerance == 0, "{ctx}");
}

fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let s = if d.norm_squared() > 0.0 {
        ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + s * d)).norm()
}

#[test]
fn the_example_task_plans_a_program_with_every_property() {
    let arm = Arm::nominal();
    let text = stacking_text();
    let t = task(&text);
    let pl = plan(&t, &arm, "stacking.toml").unwrap();
    check_plan("stacking", &t, &arm, &pl);
    // The example's own numbers.
    assert_eq!(arm.gripper.tick_for_gap(0.016), 93);
    assert_eq!(tick_for_gap(&arm, 0.016), 93);
    assert_eq!(pl.summary.cycle_time_s, 34.854);
    assert!(pl.summary.worst_quantisation().unwrap().error_m < 0.003);
}

#[test]
fn planning_is_deterministic() {
    let arm = Arm::nominal();
    let t = task(&stacking_text());
    let a = plan(&t, &arm, "stacking.toml").unwrap();
    let b = plan(&t.clone(), &arm, "stacking.toml").unwrap();
    assert_eq!(a.program.to_csv(), b.program.to_csv());
    assert_eq!(a, b);
    let mut rng = StdRng::seed_from_u64(3);
    for case in 0..5 {
        let (text, t) = random_task(&mut rng, &arm, case);
        let a = plan(&t, &arm, "r.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        let b = plan(&t, &arm, "r.toml").unwrap();
        assert_eq!(
            a.program.to_csv(),
            b.program.to_csv(),
            "case {case}\n{text}"
        );
    }
}

/// Whether the gripper-vertical IK has a valid solution at `p`.
fn reachable(arm: &Arm, p: [f64; 3]) -> bool {
    arm.ik_pitch(&Vector3::from(p), 0.0)
        .valid()
        .next()
        .is_some()
}

/// The box random tasks draw points from: distance from the yaw axis, azimuth, height.
const RHO: (f64, f64) = (0.255, 0.295);
const AZIMUTH_DEG: f64 = 80.0;
const Z_MAX: f64 = 0.063;

#[test]
fn the_gripper_vertical_band_holds_the_box_random_tasks_draw_from() {
    let arm = Arm::nominal();
    // Sample the reachable band: at every height, which distances from the yaw axis work.
    for zi in 0..=21 {
        let z = Z_MAX * f64::from(zi) / 21.0;
        for ri in 0..=40 {
            let rho = RHO.0 + (RHO.1 - RHO.0) * f64::from(ri) / 40.0;
            for ai in -8..=8 {
                let az = (AZIMUTH_DEG * f64::from(ai) / 8.0).to_radians();
                let p = [rho * az.cos(), rho * az.sin(), z];
                assert!(reachable(&arm, p), "{p:?} should be reachable");
            }
        }
    }
    // The band is narrow: too near and too far, too high, behind the arm.
    for p in [
        [0.2, 0.0, 0.01],
        [0.40, 0.0, 0.01],
        [0.27, 0.0, 0.1],
        [-0.27, 0.0, 0.01],
        [0.0, -0.0, 0.0],
    ] {
        assert!(!reachable(&arm, p), "{p:?} should not be reachable");
    }
}

/// Whether the vertical gripper reaches `p` with every solid of the arm above the
/// mounting plane.
fn reachable_and_clear(arm: &Arm, p: [f64; 3]) -> bool {
    let env = Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let world = collision::World::new(&env, &[]);
    arm.ik_pitch(&Vector3::from(p), 0.0)
        .valid()
        .any(|s| world.violation(arm, &s.q, 0.05).is_none())
}

/// A random task and its TOML text (for the failure message): 3 to 5 cubes standing on the
/// mounting plane at points inside the band, each put down on the plane or on a cube
/// already put down; cubes and places at least 60 mm apart (the open fingers fit between).
fn random_task(rng: &mut StdRng, arm: &Arm, case: usize) -> (String, Task) {
    'task: loop {
        let clearance: f64 = rng.random_range(0.05..0.066);
        let tol: f64 = rng.random_range(0.001..0.002);
        let mut text = format!("name = \"random {case}\"\nclearance_height_m = {clearance}\n");
        text += &format!(
            "[gripper]\nsqueeze_m = {}\ndwell_s = {}\n",
            rng.random_range(0.001..0.004),
            rng.random_range(0.0..1.0)
        );
        text += &format!(
            "[motion]\njoint_speed_fraction = {}\nvertical_speed_m_s = {}\nline_tolerance_m = {tol}\n",
            rng.random_range(0.2..=1.0),
            rng.random_range(0.02..0.1)
        );
        let n = rng.random_range(3..=5);
        let widths: Vec<f64> = (0..n).map(|_| rng.random_range(0.015..0.025)).collect();
        // Spots on the plane taken so far (x, y), and the places (x, y, height of the top).
        let mut spots: Vec<[f64; 2]> = Vec::new();
        let mut places: Vec<[f64; 3]> = Vec::new();
        let spot = |rng: &mut StdRng, spots: &mut Vec<[f64; 2]>, w: f64| {
            for _ in 0..200 {
                let rho: f64 = rng.random_range(RHO.0..RHO.1);
                let az: f64 = rng.random_range(-AZIMUTH_DEG..AZIMUTH_DEG).to_radians();
                let xy = [rho * az.cos(), rho * az.sin()];
                let far = spots
                    .iter()
                    .all(|s| (s[0] - xy[0]).hypot(s[1] - xy[1]) >= 0.06);
                if far && reachable_and_clear(arm, [xy[0], xy[1], w / 2.0]) {
                    spots.push(xy);
                    return Some(xy);
                }
            }
            None
        };
        let mut picks = Vec::new();
        for &w in &widths {
            let Some(xy) = spot(rng, &mut spots, w) else {
                continue 'task;
            };
            picks.push([xy[0], xy[1], w / 2.0]);
        }
        let mut objects = String::new();
        for (i, &w) in widths.iter().enumerate() {
            // On top of an earlier place, where that stays in the band and below the
            // clearance height; else a new spot.
            let on = if !places.is_empty() && rng.random_bool(0.4) {
                let j = rng.random_range(0..places.len());
                let top = places[j];
                let p = [top[0], top[1], top[2] + w / 2.0];
                (p[2] + w / 2.0 < clearance.min(Z_MAX) && reachable_and_clear(arm, p))
                    .then_some((j, p))
            } else {
                None
            };
            let p = match on {
                Some((j, p)) => {
                    places[j][2] = p[2] + w / 2.0;
                    p
                }
                None => {
                    let Some(xy) = spot(rng, &mut spots, w) else {
                        continue 'task;
                    };
                    places.push([xy[0], xy[1], w]);
                    [xy[0], xy[1], w / 2.0]
                }
            };
            let a = picks[i];
            objects += &format!(
                "[[object]]\nname = \"o{i}\"\npick = [{}, {}, {}]\nplace = [{}, {}, {}]\nwidth_m = {w}\n",
                a[0], a[1], a[2], p[0], p[1], p[2],
            );
        }
        text += &objects;
        let t = task(&text);
        return (text, t);
    }
}

/// The world as a reader of the task reconstructs it at a configuration of object
/// `current`'s steps: the objects before it at their place points, it in the gripper
/// (centred on the tool point) while the fingers are closed on it after its pick, the
/// others at their pick points.
fn reconstructed<'a>(
    task: &Task,
    env: &'a Environment,
    blocks: &'a [Block],
    current: usize,
    step: &str,
    gap_m: f64,
) -> collision::World<'a> {
    let mut w = collision::World::new(env, blocks);
    for (i, o) in task.objects.iter().enumerate().take(current) {
        w.poses[i].translation.vector = Vector3::from(o.place);
    }
    if let Some(o) = task.objects.get(current) {
        let before_pick = [": to above pick", ": down to pick", ": close"]
            .iter()
            .any(|s| step.starts_with(&format!("{}{s}", o.name)));
        if !before_pick && gap_m <= o.width_m + collision::GRASP_MARGIN_M {
            w.held = Some((current, nalgebra::Isometry3::identity()));
        }
    }
    w
}

#[test]
fn two_hundred_random_tasks_are_planned_or_refused_with_a_confirmed_reason() {
    let arm = Arm::nominal();
    let env = Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let mut rng = StdRng::seed_from_u64(0x00c0_ffee);
    let tasks: Vec<(String, Task)> = (0..200)
        .map(|case| random_task(&mut rng, &arm, case))
        .collect();
    let objects: usize = tasks.iter().map(|(_, t)| t.objects.len()).sum();
    // (planned, transfers around obstacles, worst target error) per task, on every core.
    let outcomes: Vec<(bool, usize, f64)> = tasks
        .par_iter()
        .enumerate()
        .map(|(case, (text, t))| {
            let ctx = format!("case {case}:\n{text}\n");
            match plan(t, &arm, "random.toml") {
                Ok(pl) => {
                    check_plan(&ctx, t, &arm, &pl);
                    let around = pl
                        .summary
                        .transfers
                        .iter()
                        .filter(|x| x.waypoints > 0)
                        .count();
                    let worst = pl
                        .summary
                        .verdict
                        .worst_target
                        .as_ref()
                        .map_or(0.0, |w| w.error_m);
                    (true, around, worst)
                }
                Err(e) => {
                    confirm_refusal(&ctx, t, &arm, &env, &e);
                    (false, 0, 0.0)
                }
            }
        })
        .collect();
    let planned = outcomes.iter().filter(|o| o.0).count();
    let refused = outcomes.len() - planned;
    let searched: usize = outcomes.iter().map(|o| o.1).sum();
    let worst = outcomes.iter().map(|o| o.2).fold(0.0, f64::max);
    let missed = outcomes
        .iter()
        .filter(|o| o.2 > DEFAULT_TARGET_TOLERANCE_M)
        .count();
    eprintln!(
        "200 random tasks, {objects} objects: {planned} planned ({searched} transfers around obstacles), {refused} refused; worst target error {:.3} mm, {missed} tasks beyond the default {:.1} mm",
        worst * 1e3,
        DEFAULT_TARGET_TOLERANCE_M * 1e3
    );
    // The default target tolerance is what the best-tick search holds on this arm.
    assert_eq!(missed, 0, "worst {worst}");
    assert!(objects >= 700, "{objects} objects");
    // Every point is reachable and the cubes stand apart: none is refused.
    assert_eq!(refused, 0);
}

/// Confirms a refusal independently: an unreachable point by the IK; a contact by the
/// solids at the configuration the planner names, in the world the task implies (within
/// 3 mm: the reconstruction puts objects at their task points, not where the quantised
/// ticks left them).
fn confirm_refusal(ctx: &str, t: &Task, arm: &Arm, env: &Environment, e: &PlanError) {
    let blocks = task_blocks(t);
    match e {
        PlanError::Unreachable { target, .. } => {
            assert!(!reachable(arm, *target), "{ctx}{e}: but the IK reaches it");
        }
        PlanError::Collision {
            object,
            step,
            ticks,
            body,
            other,
            required_m,
            ..
        } => {
            let current = t
                .objects
                .iter()
                .position(|o| &o.name == object)
                .unwrap_or(t.objects.len());
            let q: [f64; 5] = std::array::from_fn(|i| arm.joints[i].angle(ticks[i]));
            let gap = arm.gripper.gap(ticks[5]);
            let w = reconstructed(t, env, &blocks, current, step, gap);
            let mut c = collision::Clearances::new(&w, f64::INFINITY);
            w.measure(arm, &q, gap, &mut c);
            let k = (0..w.others())
                .find(|&k| w.other_name(w.other(k)) == *other)
                .unwrap_or_else(|| panic!("{ctx}{e}: no such obstacle"));
            assert!(
                c.distance_m[k] < required_m + 0.003,
                "{ctx}{e}: {body} is {} m from {other}",
                c.distance_m[k]
            );
        }
        other => panic!("{ctx}unexpected refusal: {other}"),
    }
}

/// The task's clearance margin.
fn t_margin(task: &Task) -> f64 {
    task.motion.clearance_m
}

fn plan_err(text: &str) -> PlanError {
    match plan(&task(text), &Arm::nominal(), "t.toml") {
        Ok(_) => panic!("expected a plan error for\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn an_object_out_of_reach_is_named_with_its_point_and_distance() {
    let arm = Arm::nominal();
    let text = stacking_text().replace("pick = [0.275, -0.03, 0.010]", "pick = [0.5, 0.0, 0.010]");
    let e = plan_err(&text);
    let PlanError::Unreachable {
        object,
        point,
        target,
        status,
    } = &e
    else {
        panic!("expected Unreachable, got {e:?}");
    };
    assert_eq!(
        (object.as_str(), *point, *target),
        ("green", "pick", [0.5, 0.0, 0.01])
    );
    // The wrist pitch joint straight above the target, against the stretched arm.
    let g = &arm.geometry;
    let d = ((0.5 - g.r_sk1).powi(2) + (0.01 + g.hand() - g.h_sk1).powi(2)).sqrt();
    let beyond = d - (g.l_cl1 + g.forearm());
    match status {
        IkStatus::OutOfReach {
            reach: Reach::TooFar { beyond_m },
        } => {
            assert!(*beyond_m > 0.0);
            assert!((beyond_m - beyond).abs() <= 1e-12, "{beyond_m} vs {beyond}");
        }
        other => panic!("expected TooFar, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("`green`") && msg.contains("pick") && msg.contains("out of reach"),
        "{msg}"
    );
    assert!(msg.contains(&format!("{beyond:.4} m beyond")), "{msg}");
}

#[test]
fn an_object_blocked_by_the_joint_limits_says_so() {
    let arm = Arm::nominal();
    for (edit, object, point, joint) in [
        (
            ("pick = [0.22, -0.14, 0.010]", "pick = [0.2, 0.0, 0.010]"),
            "red",
            "pick",
            Joint::Elbow,
        ),
        (
            ("place = [0.26, 0.05, 0.030]", "place = [-0.27, 0.0, 0.010]"),
            "green",
            "place",
            Joint::Base,
        ),
    ] {
        let text = stacking_text().replace(edit.0, edit.1);
        assert_ne!(text, stacking_text());
        let e = plan_err(&text);
        let PlanError::Unreachable {
            object: o,
            point: p,
            target,
            status,
        } = &e
        else {
            panic!("expected Unreachable, got {e:?}");
        };
        assert_eq!((o.as_str(), *p), (object, point), "{e}");
        assert_eq!(*status, arm.ik_pitch(&Vector3::from(*target), 0.0).status());
        match status {
            IkStatus::LimitBlocked { least, .. } => {
                assert_eq!(least.joint, joint, "{e}");
                assert!(least.by_rad > 0.0);
            }
            other => panic!("expected LimitBlocked, got {other:?}"),
        }
        assert!(e.to_string().contains("blocked by the joint limits"), "{e}");
    }
}

#[test]
fn a_pick_reachable_only_below_the_clearance_descends_from_as_high_as_it_reaches() {
    // What broke: the task was refused because the point above the pick at the clearance
    // height was out of reach, though the pick itself was reachable.
    let arm = Arm::nominal();
    let pick = [0.33, 0.0, 0.010];
    assert!(reachable(&arm, pick));
    assert!(!reachable(&arm, [0.33, 0.0, 0.065]));
    let text = stacking_text().replace("pick = [0.22, -0.14, 0.010]", "pick = [0.33, 0.0, 0.010]");
    let t = task(&text);
    let pl = plan(&t, &arm, "t.toml").unwrap();
    check_plan("lowered approach", &t, &arm, &pl);
    let a = &pl.summary.approach[0];
    assert_eq!((a.object.as_str(), a.point), ("red", "pick"));
    assert!(a.height_m < 0.065 && a.height_m > 0.0, "{a:?}");
    assert!(
        a.limited_by
            .as_deref()
            .unwrap()
            .contains("blocked by the joint limits")
            || a.limited_by.as_deref().unwrap().contains("out of reach"),
        "{a:?}"
    );
}

fn input_err(text: &str) -> toml_input::InputError {
    match Task::from_toml_str(text, "bad.toml") {
        Ok(_) => panic!("expected an input error for\n{text}"),
        Err(e) => {
            assert_eq!(e.file, "bad.toml");
            e
        }
    }
}

#[test]
fn bad_task_files_name_the_line_and_key() {
    let base = stacking_text();
    let edit = |from: &str, to: &str| {
        let t = base.replacen(from, to, 1);
        assert_ne!(t, base, "edit {from:?} did not apply");
        t
    };
    // (text, line holding this, key, message part)
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            edit("place = [0.26, 0.05, 0.050]", "place = [0.26, 0.05, 0.070]"),
            "place = [0.26, 0.05, 0.070]",
            "object[2].place",
            "not below the clearance height",
        ),
        (
            edit(
                "pick = [0.275, -0.03, 0.010]",
                "pick = [0.275, -0.03, 0.065]",
            ),
            "pick = [0.275, -0.03, 0.065]",
            "object[1].pick",
            "not below the clearance height",
        ),
        (
            edit("width_m = 0.020", "width_m = 0.0"),
            "width_m = 0.0\n",
            "object[0].width_m",
            "above 0 and at most 0.2 m",
        ),
        // 3-vectors accepted extra elements of any type.
        (
            edit(
                "pick = [0.275, -0.03, 0.010]",
                "pick = [0.275, -0.03, 0.010, 99, \"junk\"]",
            ),
            "pick = [0.275, -0.03, 0.010, 99",
            // Found while the file is read, where the array index is not known.
            "object.pick",
            "exactly three numbers",
        ),
        (
            edit("pick = [0.275, -0.03, 0.010]", "pick = [0.275, -0.03]"),
            "pick = [0.275, -0.03]",
            "object.pick",
            "exactly three numbers",
        ),
        (
            edit(
                "pick = [0.275, -0.03, 0.010]",
                "pick = [1e308, -0.03, 0.010]",
            ),
            "pick = [1e308, -0.03, 0.010]",
            "object[1].pick",
            "within ±10 m",
        ),
        // An object wider than the fingers open was planned; it is never gripped.
        (
            edit("width_m = 0.020", "width_m = 0.30"),
            "width_m = 0.30",
            "object[0].width_m",
            "at most 0.2 m",
        ),
        (
            edit("squeeze_m = 0.004", "squeeze_m = 0.03"),
            "width_m = 0.020\n\n[[object]]\nname = \"green\"",
            "object[0].width_m",
            "close the fingers through it",
        ),
        (
            edit("joint_speed_fraction = 0.5", "joint_speed_fraction = 0"),
            "joint_speed_fraction = 0 ",
            "motion.joint_speed_fraction",
            "[0.01, 1]",
        ),
        (
            edit("joint_speed_fraction = 0.5", "joint_speed_fraction = 1.5"),
            "joint_speed_fraction = 1.5",
            "motion.joint_speed_fraction",
            "[0.01, 1]",
        ),
        (
            edit("name = \"green\"", "name = \"red\""),
            "name = \"red\"\npick = [0.275",
            "object[1].name",
            "unique",
        ),
        (
            edit("vertical_speed_m_s = 0.05", "vertical_speed_m_s = -0.05"),
            "vertical_speed_m_s",
            "motion.vertical_speed_m_s",
            "from 0.0001 to 0.5 m/s",
        ),
        (
            edit("line_tolerance_m = 0.001", "line_tolerance_m = 0.0"),
            "line_tolerance_m",
            "motion.line_tolerance_m",
            "from 0.01 mm to 50 mm",
        ),
        (
            edit("dwell_s = 0.5", "dwell_s = -1.0"),
            "dwell_s",
            "gripper.dwell_s",
            "from 0 to 60 s",
        ),
        (
            edit("dwell_s = 0.5", "dwell_s = 0.5\npitch_tolerance_deg = nan"),
            "pitch_tolerance_deg",
            "gripper.pitch_tolerance_deg",
            "[0, 45] degrees",
        ),
        (
            edit("dwell_s = 0.5", "dwell_s = 0.5\npitch_tolerance_deg = -1"),
            "pitch_tolerance_deg",
            "gripper.pitch_tolerance_deg",
            "[0, 45] degrees",
        ),
        (
            edit("dwell_s = 0.5", "dwell_s = 0.5\npitch_tolerance_deg = 45.5"),
            "pitch_tolerance_deg",
            "gripper.pitch_tolerance_deg",
            "[0, 45] degrees",
        ),
        (
            edit("dwell_s = 0.5", "dwell_s = 0.5\npitch_tolerance_deg = inf"),
            "pitch_tolerance_deg",
            "gripper.pitch_tolerance_deg",
            "[0, 45] degrees",
        ),
        (
            edit(
                "dwell_s = 0.5",
                "dwell_s = 0.5\npitch_tolerance_deg = 1e308",
            ),
            "pitch_tolerance_deg",
            "gripper.pitch_tolerance_deg",
            "[0, 45] degrees",
        ),
        (
            edit("name = \"stacking\"", "name = \"  \""),
            "name = \"  \"",
            "name",
            "must not be empty",
        ),
    ];
    for (text, at, key, says) in &cases {
        let e = input_err(text);
        // The line of the needle (for a needle over two lines, of its first line).
        let line = line_of_start(text, at);
        assert_eq!(e.line, Some(line), "{e}");
        assert_eq!(e.key.as_deref(), Some(*key), "{e}");
        assert!(e.message.contains(says), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("bad.toml:{line}: `{key}`")),
            "{e}"
        );
    }
}

/// The 1-based line where the only occurrence of `needle` starts.
fn line_of_start(text: &str, needle: &str) -> usize {
    assert_eq!(text.matches(needle).count(), 1, "{needle:?}");
    let at = text.find(needle).unwrap();
    text[..at].matches('\n').count() + 1
}

#[test]
fn unknown_and_missing_keys_name_the_line_and_key() {
    let base = stacking_text();
    // An unknown key in an object.
    let text = base.replacen(
        "width_m = 0.020\n",
        "width_m = 0.020\ncolour = \"red\"\n",
        1,
    );
    let e = input_err(&text);
    assert_eq!(e.line, Some(line_of_start(&text, "colour")), "{e}");
    assert!(
        e.key
            .as_deref()
            .is_some_and(|k| k.starts_with("object") && k.ends_with("colour")),
        "{e}"
    );
    assert!(e.message.contains("unknown field `colour`"), "{e}");
    // An unknown key at the top and in [motion].
    let text = base.replacen(
        "clearance_height_m = 0.065",
        "clearance_height_m = 0.065\nspeed = 3",
        1,
    );
    let e = input_err(&text);
    assert_eq!(
        (e.line, e.key.as_deref()),
        (Some(line_of_start(&text, "speed = 3")), Some("speed")),
        "{e}"
    );
    let text = base.replacen(
        "line_tolerance_m = 0.001",
        "line_tolerance_m = 0.001\nfoo = 2",
        1,
    );
    let e = input_err(&text);
    assert_eq!(
        (e.line, e.key.as_deref()),
        (Some(line_of_start(&text, "foo = 2")), Some("motion.foo")),
        "{e}"
    );
    // A missing key in the first object: located at that object's table.
    let text = base.replacen("width_m = 0.020\n", "", 1);
    let e = input_err(&text);
    let first_object = text.lines().position(|l| l == "[[object]]").unwrap() + 1;
    assert_eq!(
        (e.line, e.key.as_deref()),
        (Some(first_object), Some("object")),
        "{e}"
    );
    assert!(e.message.contains("missing field `width_m`"), "{e}");
    // A missing top-level key names the key.
    let text = base.replacen("clearance_height_m = 0.065\n", "", 1);
    let e = input_err(&text);
    assert!(
        e.message.contains("missing field `clearance_height_m`"),
        "{e}"
    );
}

#[test]
fn a_task_without_objects_is_an_input_error() {
    let head = stacking_text()
        .split("[[object]]")
        .next()
        .unwrap()
        .to_string();
    // An empty list, at its line.
    let text = head.replacen(
        "clearance_height_m = 0.065\n",
        "clearance_height_m = 0.065\nobject = []\n",
        1,
    );
    let e = input_err(&text);
    assert_eq!(
        (e.line, e.key.as_deref()),
        (Some(line_of_start(&text, "object = []")), Some("object")),
        "{e}"
    );
    assert!(e.message.contains("no objects"), "{e}");
    // No object tables at all.
    let e = input_err(&head);
    assert!(e.message.contains("missing field `object`"), "{e}");
}

/// A pitch tolerance: every pick and place point's approach (FK of the written ticks)
/// stays within it of straight down, the tool point is no further from the point than
/// with the vertical gripper, and the descent keeps its line tolerance.
#[test]
fn a_pitch_tolerance_tilts_the_grasp_within_it_and_never_loses_accuracy() {
    let arm = Arm::nominal();
    let vertical = plan(&task(&stacking_text()), &arm, "t").unwrap();
    for tol_deg in [1e-320f64, 3.0, 10.0] {
        let text = stacking_text().replacen(
            "dwell_s = 0.5",
            &format!("dwell_s = 0.5\npitch_tolerance_deg = {tol_deg:e}"),
            1,
        );
        let t = task(&text);
        let p = plan(&t, &arm, "t").unwrap();
        check_plan(&format!("tolerance {tol_deg}"), &t, &arm, &p);
        for (q, v) in p
            .summary
            .quantisation
            .iter()
            .zip(&vertical.summary.quantisation)
        {
            let ticks = p
                .program
                .keyframes
                .iter()
                .rev()
                .find(|k| {
                    k.label
                        .starts_with(&format!("{}: down to {}", q.object, q.point))
                })
                .unwrap()
                .ticks;
            let pose = arm.tool_pose(
                &arm.angles_from_ticks(&[ticks[0], ticks[1], ticks[2], ticks[3], ticks[4]]),
            );
            let z = pose.rotation * Vector3::z();
            let a = z.cross(&-Vector3::z()).norm().atan2(-z.z);
            assert!((a - q.approach_from_vertical_rad).abs() < 1e-12);
            if tol_deg >= 1.0 {
                assert!(
                    a <= tol_deg.to_radians() + 1e-12,
                    "{}: {} deg",
                    q.object,
                    a.to_degrees()
                );
                assert!(
                    q.error_m <= v.error_m + 1e-12,
                    "{} {}: {} vs {}",
                    q.object,
                    q.point,
                    q.error_m,
                    v.error_m
                );
            }
        }
    }
}
