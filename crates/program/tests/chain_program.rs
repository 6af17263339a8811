#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! Programs for a chain arm (the SO-101): file version 2, 12-bit ticks, the joints' names
//! as columns, checked against the description's servos and sampled through its FK.

use arm::Arm;
use arm::chain::{CHAIN_JOINTS, ChainArm};
use program::{Keyframe, MAGIC_V2, Program, ProgramError, Simulation, Trace, record_arm};
use rand::{Rng, SeedableRng};

const FILE: &str = "so101-test.csv";

fn so101() -> ChainArm {
    let text = include_str!("../../../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "so101.toml").expect("the shipped description reads")
}

/// Random keyframes within every servo's range, 2 s apart (slow enough for any servo).
fn random_program(arm: &ChainArm, n: usize, seed: u64) -> Program<u16> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let servos: Vec<_> = arm
        .joints
        .iter()
        .map(|j| j.servo)
        .chain(arm.gripper.iter().map(|g| g.servo))
        .collect();
    let keyframes = (0..n)
        .map(|i| Keyframe {
            time_s: 2.0 * i as f64,
            ticks: std::array::from_fn(|j| rng.random_range(servos[j].min..=servos[j].max)),
            label: format!("pose {i}"),
        })
        .collect();
    let mut p = Program {
        keyframes,
        ..Program::default()
    };
    record_arm(&mut p, arm);
    p
}

fn faults(text: &str, arm: &ChainArm) -> Vec<program::Fault> {
    match Program::parse(text, FILE, arm) {
        Err(ProgramError::Invalid { faults, .. }) => faults,
        other => panic!("should be refused, got {other:?}\n{text}"),
    }
}

#[test]
fn a_chain_program_is_version_2_with_the_joints_as_columns_and_reads_back_byte_for_byte() {
    let arm = so101();
    let p = random_program(&arm, 40, 1);
    let text = p.to_csv_for(&arm);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(MAGIC_V2));
    assert!(
        text.lines().any(|l| l
            == "time_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper,label"),
        "{text}"
    );
    let back = Program::parse(&text, FILE, &arm).expect("its own file reads");
    assert_eq!(back, p);
    assert_eq!(back.to_csv_for(&arm), text);
    // Ticks above 255 are what makes it version 2.
    assert!(p.keyframes.iter().flat_map(|k| k.ticks).any(|t| t > 255));
}

#[test]
fn a_program_of_one_kind_of_arm_is_refused_for_the_other_naming_both_versions() {
    let arm = so101();
    let chain_text = random_program(&arm, 3, 2).to_csv_for(&arm);
    let pioneer = Arm::nominal();
    let e = Program::parse(&chain_text, FILE, &pioneer).expect_err("v2 on the Pioneer");
    let text = e.to_string();
    assert!(text.contains("a version 2 program"), "{text}");
    assert!(text.contains("# pioneer-arm program v1"), "{text}");
    let pioneer_text = Program {
        keyframes: vec![Keyframe {
            time_s: 0.0,
            ticks: pioneer.home_ticks(),
            label: "home".into(),
        }],
        ..Program::default()
    }
    .to_csv();
    let f = faults(&pioneer_text, &arm);
    assert_eq!(f[0].line, 1, "{f:?}");
    assert!(f[0].reason.contains("a version 1 program"), "{f:?}");
}

#[test]
fn ticks_are_checked_against_the_servos_range_and_the_file_width() {
    let arm = so101();
    let p = random_program(&arm, 2, 3);
    let good = p.to_csv_for(&arm);
    let row = good
        .lines()
        .position(|l| l.starts_with("0.000,"))
        .expect("the first row");
    let with_pan = |tick: &str| {
        let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
        let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
        cells[1] = tick.to_string();
        lines[row] = cells.join(",");
        lines.join("\n") + "\n"
    };
    let pan = &arm.joints[0].servo;
    // Inside the range reads; one past either end is refused, naming the joint.
    for t in [pan.min, pan.max] {
        Program::parse(&with_pan(&t.to_string()), FILE, &arm).expect("in range");
    }
    for t in [pan.min - 1, pan.max + 1] {
        let f = faults(&with_pan(&t.to_string()), &arm);
        assert_eq!(f.len(), 1, "{f:?}");
        assert_eq!(f[0].line, row + 1);
        assert_eq!(f[0].field.as_deref(), Some("shoulder_pan"));
        assert!(
            f[0].reason
                .contains(&format!("[min, max] = [{}, {}]", pan.min, pan.max)),
            "{f:?}"
        );
    }
    for t in ["4096", "65536", "-1", "1e3", "NaN", "2048.5"] {
        let f = faults(&with_pan(t), &arm);
        assert_eq!(f[0].field.as_deref(), Some("shoulder_pan"), "{t}: {f:?}");
        assert!(
            f[0].reason.contains("0..4095") || f[0].reason.contains("not an integer"),
            "{t}: {f:?}"
        );
    }
}

#[test]
fn a_move_faster_than_the_servo_is_refused_with_the_time_it_needs() {
    let arm = so101();
    let mut p = random_program(&arm, 2, 4);
    let lift = &arm.joints[1].servo;
    p.keyframes[0].ticks[1] = lift.min;
    p.keyframes[1].ticks[1] = lift.max;
    p.keyframes[1].time_s = 0.5;
    let span = f64::from(lift.max - lift.min);
    assert!(
        span / 0.5 > lift.max_speed_ticks_per_s,
        "the move must be too fast"
    );
    let f = p.validate(&arm);
    let fast: Vec<_> = f
        .iter()
        .filter(|f| f.field.as_deref() == Some("shoulder_lift"))
        .collect();
    assert_eq!(fast.len(), 1, "{f:?}");
    let needs = span / lift.max_speed_ticks_per_s;
    assert!(
        fast[0]
            .reason
            .contains(&format!("needs at least {needs:.3} s")),
        "{f:?}"
    );
    // Slowed to exactly that time it is accepted.
    p.keyframes[1].time_s = (needs * 1000.0).ceil() / 1000.0;
    assert!(
        p.validate(&arm)
            .iter()
            .all(|f| f.field.as_deref() != Some("shoulder_lift")),
        "{:?}",
        p.validate(&arm)
    );
}

#[test]
fn a_chain_without_a_gripper_cannot_have_a_valid_program() {
    let mut arm = so101();
    let p = random_program(&arm, 2, 5);
    arm.gripper = None;
    let f = p.validate(&arm);
    assert_eq!(f.len(), 2, "one fault per row: {f:?}");
    assert!(
        f.iter()
            .all(|f| f.reason.contains("no gripper servo") && f.field.as_deref() == Some("gripper")),
        "{f:?}"
    );
}

#[test]
fn the_trace_is_the_chains_fk_of_the_interpolated_ticks() {
    let arm = so101();
    let p = random_program(&arm, 6, 6);
    let trace = Trace::sample(&p, &arm, 10.0);
    // Every keyframe is sampled, at the FK of its ticks.
    for (i, k) in p.keyframes.iter().enumerate() {
        let s = trace
            .samples
            .iter()
            .find(|s| (s.time_s - k.time_s).abs() < 1e-9)
            .expect("a sample at each keyframe");
        let joints: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| k.ticks[j]);
        let (want, _) = arm.tool_point_and_approach(&arm.angles_from_ticks(&joints));
        assert!((s.base_p_tool - want).norm() < 1e-12, "keyframe {i}");
    }
    // Between keyframes each servo moves linearly in ticks: half way is the mean.
    let mid = trace
        .samples
        .iter()
        .find(|s| (s.time_s - 1.0).abs() < 1e-9)
        .expect("a sample at 1 s");
    let (a, b) = (&p.keyframes[0].ticks, &p.keyframes[1].ticks);
    for j in 0..6 {
        let want = (f64::from(a[j]) + f64::from(b[j])) / 2.0;
        assert!((mid.ticks[j] - want).abs() < 1e-9, "servo {j}");
    }
    let q: [f64; CHAIN_JOINTS] = std::array::from_fn(|j| arm.joints[j].servo.angle(mid.ticks[j]));
    assert!((mid.base_p_tool - arm.tool_point_and_approach(&q).0).norm() < 1e-12);
    // A simulation measures the same trace, and a `[above Z]` label is checked on it.
    let mut p = p;
    p.keyframes[2].label = "move [above -1]".into();
    let sim = Simulation::run(&p, &arm, 10.0);
    assert_eq!(sim.trace, Trace::sample(&p, &arm, 10.0));
    assert!(sim.checks.hold(None));
    p.keyframes[2].label = "move [above 1]".into();
    assert!(
        !Simulation::run(&p, &arm, 10.0).checks.hold(None),
        "nothing reaches 1 m"
    );
}

#[test]
fn a_program_names_what_changed_in_the_description_it_was_written_for() {
    let arm = so101();
    let p = random_program(&arm, 2, 7);
    assert_eq!(p.written_for_other(&arm), None);
    let mut other = arm.clone();
    other.joints[2].servo.sign = -other.joints[2].servo.sign;
    let o = p.written_for_other(&other).expect("another description");
    let changed = o.changed.expect("the values are recorded");
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert_eq!(changed[0].key, "joint.elbow_flex.servo.sign");
    assert_eq!(changed[0].recorded.as_deref(), Some("1"));
    assert_eq!(changed[0].now.as_deref(), Some("-1"));
}

/// The lowest point that moves of `arm` at `ticks`: the joint origins from the elbow on,
/// the tool point and the corners of the moving links' boxes, from its frames and boxes.
fn lowest(arm: &ChainArm, ticks: &[u16; 6]) -> f64 {
    let t: [u16; CHAIN_JOINTS] = std::array::from_fn(|j| ticks[j]);
    let q = arm.angles_from_ticks(&t);
    let f = arm.frames(&q);
    let boxes = arm.body_boxes(&q, arm.jaw_angle(f64::from(ticks[CHAIN_JOINTS])));
    let corners = arm
        .bodies()
        .iter()
        .zip(boxes)
        .enumerate()
        .filter(|&(i, _)| arm.body_moves_vertically(i))
        .flat_map(|(_, (b, (r, c)))| {
            let h = b.half_extents();
            (0..8).map(move |k| {
                let s = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
                (c + r * nalgebra::Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)).z
            })
        });
    f.joint_points()[2..]
        .iter()
        .map(|p| p.z)
        .chain([f.tool_point().z])
        .chain(corners)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_desk_check_is_the_lowest_point_over_every_commanded_state() {
    use program::{DeskCheck, commanded_states};
    let arm = so101();
    let p = random_program(&arm, 8, 8);
    let sim = Simulation::run(&p, &arm, 10.0);
    let Some(DeskCheck::Measured {
        lowest_m,
        keyframe,
        states,
        ..
    }) = sim.desk
    else {
        panic!("a chain arm's program is checked against the desk")
    };
    // Brute force over the same states.
    let mut all = vec![(lowest(&arm, &p.keyframes[0].ticks), 0)];
    for (i, w) in p.keyframes.windows(2).enumerate() {
        for s in commanded_states(&w[0].ticks, &w[1].ticks).iter().skip(1) {
            all.push((lowest(&arm, s), i + 1));
        }
    }
    let (want, at) = all
        .iter()
        .copied()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert_eq!(states as usize, all.len());
    assert!((lowest_m - want).abs() < 1e-15, "{lowest_m} vs {want}");
    assert_eq!(keyframe, at);
    // Random poses of the SO-101 reach below its desk: the check says so, and fails.
    assert_eq!(sim.holds(), want >= 0.0 && sim.checks.hold(None));
    let text = sim.to_string();
    if want < 0.0 {
        assert!(text.contains("desk violated"), "{text}");
    }
    // The Pioneer's programs have no such check (its solids are the collision crate's).
    let pioneer = arm::Arm::nominal();
    let pp = Program {
        keyframes: vec![Keyframe {
            time_s: 0.0,
            ticks: pioneer.home_ticks(),
            label: "home".into(),
        }],
        ..Program::default()
    };
    assert!(Simulation::run(&pp, &pioneer, 10.0).desk.is_none());
}

#[test]
fn a_program_that_stays_above_the_desk_holds_and_one_that_dips_does_not() {
    let arm = so101();
    let home: [u16; 6] = std::array::from_fn(|j| {
        if j < CHAIN_JOINTS {
            arm.joints[j].servo.home
        } else {
            arm.gripper.as_ref().map_or(0, |g| g.servo.home)
        }
    });
    let mut p = Program::<u16> {
        keyframes: vec![
            Keyframe {
                time_s: 0.0,
                ticks: home,
                label: "home".into(),
            },
            Keyframe {
                time_s: 2.0,
                ticks: home,
                label: "stay".into(),
            },
        ],
        ..Program::default()
    };
    assert!(lowest(&arm, &home) > 0.0);
    assert!(Simulation::run(&p, &arm, 10.0).holds());
    // A pose with a joint or the tool point under the desk: the lift and the elbow
    // searched over their ranges.
    let (l, e) = (&arm.joints[1].servo, &arm.joints[2].servo);
    let down = (l.min..=l.max)
        .step_by(50)
        .flat_map(|a| (e.min..=e.max).step_by(50).map(move |b| (a, b)))
        .map(|(a, b)| {
            let mut t = home;
            t[1] = a;
            t[2] = b;
            t
        })
        .find(|t| lowest(&arm, t) < -0.01)
        .expect("some pose of the lift and the elbow is under the desk");
    p.keyframes[1].ticks = down;
    p.keyframes[1].time_s = 4.0;
    p.keyframes[1].label = "into the desk".into();
    let sim = Simulation::run(&p, &arm, 10.0);
    assert!(!sim.holds());
    let text = sim.to_string();
    assert!(text.contains("desk violated"), "{text}");
    assert!(text.contains("(into the desk)"), "{text}");
}
