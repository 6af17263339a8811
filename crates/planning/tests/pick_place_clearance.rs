//! The clearance margin, checked independently of the collision crate's sweep and GJK: the
//! planned programs are replayed state by commanded state (each servo's command linear
//! between keyframes, rounded to the nearest tick, at every tick of the servo that moves
//! most), and between consecutive states at random configurations of the box they span;
//! the carried block is a cube fixed in the tool frame from its grasp to its release; the
//! distances come from alternating projections between the solids (closed-form nearest
//! points), which converge to the distance of two disjoint convex solids.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::Path;

use arm::{Arm, Ticks};
use collision::{Environment, Fixed, Shape, arm_solids};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use planning::pick_place::{Order, PlanError, PlanOptions, Task, plan_with};
use program::Program;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn stacking() -> Task {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.toml"),
    )
    .unwrap();
    Task::from_toml_str(&text, "stacking.toml").unwrap()
}

fn scene(boxes: &[(&str, [f64; 3], [f64; 3])]) -> Environment {
    Environment {
        mounting_plane: true,
        fixed: boxes
            .iter()
            .map(|(name, lo, hi)| Fixed {
                name: (*name).to_string(),
                shape: Shape::aabb(*lo, *hi),
            })
            .collect(),
    }
}

/// The wall of `programs/wall-scene.toml`.
fn wall() -> Environment {
    scene(&[("wall", [0.18, -0.095, 0.0], [0.34, -0.085, 0.08])])
}

/// The point of `s` nearest `p`.
fn nearest_point(s: &Shape, p: &Vector3<f64>) -> Vector3<f64> {
    match *s {
        Shape::Box {
            centre,
            rotation,
            half_extents: h,
        } => {
            let l = rotation.inverse_transform_vector(&(p - centre));
            let c = Vector3::new(
                l.x.clamp(-h.x, h.x),
                l.y.clamp(-h.y, h.y),
                l.z.clamp(-h.z, h.z),
            );
            centre + rotation * c
        }
        Shape::Cylinder { start, end, radius } => {
            let axis = end - start;
            let len = axis.norm();
            let u = axis / len;
            let t = (p - start).dot(&u);
            let across = (p - start) - u * t;
            let r = across.norm();
            let across = if r > radius {
                across * (radius / r)
            } else {
                across
            };
            start + u * t.clamp(0.0, len) + across
        }
    }
}

/// The distance between two convex solids by alternating projections.
fn distance(a: &Shape, b: &Shape) -> f64 {
    let mut p = match *a {
        Shape::Box { centre, .. } => centre,
        Shape::Cylinder { start, end, .. } => (start + end) / 2.0,
    };
    for _ in 0..100_000 {
        let next = nearest_point(a, &nearest_point(b, &p));
        let step = (next - p).norm();
        p = next;
        if step < 1e-13 {
            break;
        }
    }
    (p - nearest_point(b, &p)).norm()
}

fn cube(centre: Vector3<f64>, rotation: UnitQuaternion<f64>, size: f64) -> Shape {
    Shape::Box {
        centre,
        rotation,
        half_extents: Vector3::repeat(size / 2.0),
    }
}

/// The commanded states from `a` to `b`: the test's own rounding of the linear command.
fn states(a: &Ticks, b: &Ticks) -> Vec<[f64; 6]> {
    let n = (0..6).map(|i| a[i].abs_diff(b[i])).max().unwrap();
    (0..=n.max(1))
        .map(|k| {
            std::array::from_fn(|i| {
                let (x, y) = (f64::from(a[i]), f64::from(b[i]));
                if n == 0 {
                    x
                } else {
                    (x + (y - x) * f64::from(k) / f64::from(n)).round()
                }
            })
        })
        .collect()
}

/// The least distance, at servo positions `t`, from the arm's solids and the carried cube
/// to the scene boxes and to the blocks the margin applies to (all but the one whose cycle
/// it is; the carried cube not against the one it is set on).
/// Where the blocks are during one move, whose cycle it is, what is carried and what it
/// is set on.
struct Moment<'a> {
    poses: &'a [Isometry3<f64>],
    cycle: Option<usize>,
    carried: Option<(usize, Isometry3<f64>)>,
    set_on: Option<usize>,
}

fn least_clearance(arm: &Arm, task: &Task, env: &Environment, t: &[f64; 6], m: &Moment<'_>) -> f64 {
    let Moment {
        poses,
        cycle,
        carried,
        set_on,
    } = *m;
    let q: [f64; 5] = std::array::from_fn(|i| arm.joints[i].angle(t[i]));
    let (solids, tool) = arm_solids(arm, &q, arm.gripper.gap(t[5]));
    let carried_cube = carried.map(|(j, tool_t_block)| {
        let pose = tool * tool_t_block;
        (
            j,
            cube(
                pose.translation.vector,
                pose.rotation,
                task.objects[j].width_m,
            ),
        )
    });
    let mut least = f64::INFINITY;
    let movers = solids
        .iter()
        .map(|s| (s.shape, false))
        .chain(carried_cube.map(|(_, c)| (c, true)));
    for (m, is_block) in movers {
        for f in &env.fixed {
            least = least.min(distance(&m, &f.shape));
        }
        for (i, o) in task.objects.iter().enumerate() {
            if Some(i) == cycle || (is_block && Some(i) == set_on) {
                continue;
            }
            let c = cube(poses[i].translation.vector, poses[i].rotation, o.width_m);
            least = least.min(distance(&m, &c));
        }
    }
    least
}

/// Replays `program` and returns the least clearance at the commanded states and at
/// `between` random configurations per step between them (where the state is within 10 mm
/// of the margin).
fn replay(
    arm: &Arm,
    task: &Task,
    env: &Environment,
    program: &Program,
    between: usize,
) -> (f64, f64) {
    let margin = task.motion.clearance_m;
    let mut rng = StdRng::seed_from_u64(17);
    let mut poses: Vec<Isometry3<f64>> = task
        .objects
        .iter()
        .map(|o| {
            Isometry3::from_parts(
                Translation3::from(Vector3::from(o.pick)),
                UnitQuaternion::identity(),
            )
        })
        .collect();
    let mut carried: Option<(usize, Isometry3<f64>)> = None;
    let (mut at_states, mut between_states) = (f64::INFINITY, f64::INFINITY);
    let k = &program.keyframes;
    for w in k.windows(2) {
        let label = &w[1].label;
        let cycle = task
            .objects
            .iter()
            .position(|o| label.starts_with(&format!("{}:", o.name)));
        // The block below the place point, while the carried one is set on it.
        let set_on = cycle
            .filter(|_| label.contains("down to place") || label.ends_with(": open"))
            .and_then(|j| {
                let p = task.objects[j].place;
                task.objects.iter().position(|o| {
                    o.place[0] == p[0]
                        && o.place[1] == p[1]
                        && (p[2] - o.place[2] - o.width_m).abs() < 1e-9
                })
            });
        let s = states(&w[0].ticks, &w[1].ticks);
        let moment = Moment {
            poses: &poses,
            cycle,
            carried,
            set_on,
        };
        for (idx, t) in s.iter().enumerate() {
            let d = least_clearance(arm, task, env, t, &moment);
            at_states = at_states.min(d);
            if idx + 1 < s.len() && d < margin + 0.01 {
                let next = s[idx + 1];
                for _ in 0..between {
                    let u: [f64; 6] = std::array::from_fn(|i| {
                        let (lo, hi) = (t[i].min(next[i]), t[i].max(next[i]));
                        if hi > lo {
                            rng.random_range(lo..=hi)
                        } else {
                            lo
                        }
                    });
                    let d = least_clearance(arm, task, env, &u, &moment);
                    between_states = between_states.min(d);
                }
            }
        }
        // Grasps and releases, by the labels.
        let tool = arm.tool_pose_from_ticks(&[
            w[1].ticks[0],
            w[1].ticks[1],
            w[1].ticks[2],
            w[1].ticks[3],
            w[1].ticks[4],
        ]);
        if let Some(j) = cycle {
            if label.ends_with(": close") {
                carried = Some((j, tool.inverse() * poses[j]));
            } else if label.ends_with(": open")
                && let Some((h, tool_t_block)) = carried.take()
            {
                poses[h] = tool * tool_t_block;
            }
        }
    }
    (at_states, between_states)
}

fn planned(task: &Task, env: &Environment) -> Result<planning::pick_place::Plan, PlanError> {
    let opts = PlanOptions {
        env: env.clone(),
        order: Order::File,
    };
    plan_with(task, &Arm::nominal(), "t.toml", &opts)
}

#[test]
fn the_wall_example_keeps_the_margin_at_every_commanded_state_and_between() {
    let arm = Arm::nominal();
    let t = stacking();
    assert_eq!(t.motion.clearance_m, 0.005, "the default margin");
    let env = wall();
    let plan = planned(&t, &env).unwrap();
    let (states, between) = replay(&arm, &t, &env, &plan.program, 4);
    let margin = t.motion.clearance_m;
    assert!(
        states >= margin - 1e-9,
        "at the commanded states: {states} m"
    );
    assert!(between >= margin - 1e-9, "between them: {between} m");
    // The summary's figures hold under the replay: the least clearance it reports is at
    // most what the replay finds (the planner's pairs include these), and at least the
    // margin.
    let s = &plan.summary;
    assert!(s.least_margin_clearance_m >= margin);
    assert!(
        s.least_margin_clearance_m <= states + 1e-6,
        "{} vs {states}",
        s.least_margin_clearance_m
    );
    assert_eq!(s.scene.len(), 1);
    assert_eq!(s.scene[0].name, "wall");
    assert!(s.scene[0].clearance_m >= margin);
    // The committed program was planned this way.
    let committed = Program::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking-wall.csv"),
        &arm,
    )
    .unwrap();
    assert_eq!(committed.keyframes, plan.program.keyframes);
}

#[test]
fn a_post_beside_the_stack_and_a_larger_margin_are_kept() {
    let arm = Arm::nominal();
    let mut t = stacking();
    // A post of our own between the blue block's pick point and the stack, 90 mm tall.
    let env = scene(&[
        ("wall", [0.18, -0.095, 0.0], [0.34, -0.085, 0.08]),
        ("post", [0.30, 0.085, 0.0], [0.32, 0.105, 0.09]),
    ]);
    for margin in [0.005, 0.008] {
        t.motion.clearance_m = margin;
        let plan = planned(&t, &env).unwrap();
        let (states, between) = replay(&arm, &t, &env, &plan.program, 3);
        assert!(
            states >= margin - 1e-9,
            "margin {margin}: {states} m at the states"
        );
        assert!(
            between >= margin - 1e-9,
            "margin {margin}: {between} m between"
        );
        assert_eq!(plan.summary.scene[1].name, "post");
    }
}

#[test]
fn the_old_wall_program_is_refused_by_the_check_naming_the_wall() {
    // Planned before the margin (its carried block sat on the wall's top edge): the check
    // finds the carried block inside the margin, by name.
    let arm = Arm::nominal();
    let t = stacking();
    let text = include_str!("data/stacking-wall-without-margin.csv");
    let old = Program::parse(text, "stacking-wall-without-margin.csv", &arm).unwrap();
    let blocks = planning::pick_place::blocks(&t);
    let check = collision::check_program(&arm, &old, &wall(), &blocks, 0.005);
    let first = check.contacts.first().unwrap();
    assert_eq!(first.other, "scene box `wall`", "{first:?}");
    assert_eq!(first.label, "red: to above place");
    assert!(
        first.distance_m < 0.005 && first.required_m == 0.005,
        "{first:?}"
    );
    // The replay agrees: closer than the margin there.
    let (states, _) = replay(&arm, &t, &wall(), &old, 0);
    assert!(states < 0.005, "{states}");
    // With no margin it still touches: the carried block strikes the wall.
    let check = collision::check_program(&arm, &old, &wall(), &blocks, 0.0);
    let first = check.contacts.first().unwrap();
    assert_eq!(first.body, "the carried object `red`", "{first:?}");
    assert_eq!(first.other, "scene box `wall`", "{first:?}");
    assert_eq!(
        first.description,
        "the carried object `red` strikes scene box `wall`"
    );
}
