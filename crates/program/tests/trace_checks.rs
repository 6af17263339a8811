//! Sampling a program (`Trace::sample`) and checking its label constraints
//! (`Checks::measure`, `Constraint::from_label`), against values computed independently:
//! closed-form arcs, dense sampling and hand-derived heights.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::path::Path;

use arm::{Arm, JOINT_COUNT, SERVO_COUNT, Servo, Ticks};
use nalgebra::Vector3;
use program::{Checks, Constraint, Keyframe, Program, Trace};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn stacking() -> Program {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.csv");
    Program::read(&path, &Arm::nominal()).unwrap()
}

fn program(frames: &[(f64, Ticks, &str)]) -> Program {
    let p = Program {
        keyframes: frames
            .iter()
            .map(|(t, ticks, l)| Keyframe {
                time_s: *t,
                ticks: *ticks,
                label: (*l).to_string(),
            })
            .collect(),
        ..Program::default()
    };
    let faults = p.validate(&Arm::nominal());
    assert!(faults.is_empty(), "test program invalid: {faults:?}");
    p
}

/// FK of fractional ticks, with the calibration formula written out here.
fn tool_point(arm: &Arm, ticks: &[f64; SERVO_COUNT]) -> Vector3<f64> {
    let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| {
        let j = &arm.joints[i];
        f64::from(j.sign) * (ticks[i] - f64::from(j.servo.center)) * FRAC_PI_2
            / f64::from(j.servo.ticks_per_90)
            + j.angle_at_center
    });
    arm.tool_pose(&q).translation.vector
}

fn tool_point_of(arm: &Arm, ticks: &Ticks) -> Vector3<f64> {
    tool_point(arm, &ticks.map(f64::from))
}

/// Distance from `p` to the segment `a`–`b`, written out here.
fn to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let s = if d.norm_squared() > 0.0 {
        ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + s * d)).norm()
}

fn check_trace(ctx: &str, p: &Program, arm: &Arm, rate: f64) {
    let tr = Trace::sample(p, arm, rate);
    let s = &tr.samples;
    let k = &p.keyframes;
    assert_eq!(s[0].time_s, k[0].time_s, "{ctx}: first sample");
    assert_eq!(
        s.last().unwrap().time_s,
        p.duration_s(),
        "{ctx}: last sample"
    );
    assert_eq!(s[0].segment, 0, "{ctx}");
    for w in s.windows(2) {
        assert!(
            w[1].time_s > w[0].time_s,
            "{ctx}: not increasing {} → {}",
            w[0].time_s,
            w[1].time_s
        );
        assert!(
            w[1].time_s - w[0].time_s <= 1.0 / rate + 1e-9,
            "{ctx}: gap {} > 1/{rate}",
            w[1].time_s - w[0].time_s
        );
    }
    // Every keyframe time, exactly, once, ending its segment.
    for (i, f) in k.iter().enumerate() {
        let at: Vec<_> = s.iter().filter(|x| x.time_s == f.time_s).collect();
        assert_eq!(
            at.len(),
            1,
            "{ctx}: keyframe {i} at {} s sampled {} times",
            f.time_s,
            at.len()
        );
        assert_eq!(at[0].segment, i, "{ctx}: keyframe {i}");
        assert_eq!(at[0].ticks, f.ticks.map(f64::from), "{ctx}: keyframe {i}");
    }
    for x in s {
        // Segment: the keyframe that ends the segment the sample lies in.
        if x.segment > 0 {
            assert!(
                x.time_s > k[x.segment - 1].time_s && x.time_s <= k[x.segment].time_s,
                "{ctx}: sample at {} s in segment {}",
                x.time_s,
                x.segment
            );
        } else {
            assert_eq!(x.time_s, k[0].time_s);
        }
        // Samples that are not keyframes lie on the global grid n / rate.
        if !k.iter().any(|f| f.time_s == x.time_s) {
            let n = x.time_s * rate;
            assert!(
                (n - n.round()).abs() < 1e-6,
                "{ctx}: {} s is off the grid",
                x.time_s
            );
        }
        assert_eq!(
            x.ticks,
            p.ticks_at(x.time_s),
            "{ctx}: ticks at {} s",
            x.time_s
        );
        let fk = tool_point(arm, &x.ticks);
        assert!(
            (x.base_p_tool - fk).norm() <= 1e-12,
            "{ctx}: tool point at {} s: {:?} vs FK {:?}",
            x.time_s,
            x.base_p_tool,
            fk
        );
    }
}

#[test]
fn the_example_is_sampled_in_order_with_every_keyframe_and_fk_tool_points() {
    let arm = Arm::nominal();
    let p = stacking();
    for rate in [0.5, 1.0, 7.0, 100.0, 200.0, 333.3] {
        check_trace(&format!("stacking at {rate} Hz"), &p, &arm, rate);
    }
    let t = Trace::sample(&p, &arm, 100.0);
    // 34.854 s at 100 Hz: the grid points plus the keyframes that fall between them.
    let on_grid = (0..=3485).count();
    let off_grid = p
        .keyframes
        .iter()
        .filter(|k| (k.time_s * 100.0).fract().abs() > 1e-6)
        .count();
    assert!(
        t.samples.len() >= on_grid && t.samples.len() <= on_grid + off_grid + 1,
        "{} samples",
        t.samples.len()
    );
}

#[test]
fn random_programs_are_sampled_in_order_with_every_keyframe_and_fk_tool_points() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(77);
    for case in 0..150 {
        let n = rng.random_range(1..=8);
        let mut ms = rng.random_range(0..2000u64);
        let mut frames = Vec::new();
        for _ in 0..n {
            let ticks: Ticks = std::array::from_fn(|_| rng.random_range(25..=235));
            ms += 2110 + rng.random_range(0..500u64); // 210 ticks at 100 ticks/s, and more
            frames.push((ms as f64 / 1000.0, ticks, ""));
        }
        let p = program(&frames);
        let rate = match case % 4 {
            0 => rng.random_range(0.3..5.0),
            1 => f64::from(rng.random_range(1..=200u32)),
            _ => rng.random_range(5.0..150.0),
        };
        check_trace(&format!("case {case} at {rate} Hz"), &p, &arm, rate);
    }
}

#[test]
fn degenerate_inputs_give_empty_or_single_traces() {
    let arm = Arm::nominal();
    let p = stacking();
    for rate in [0.0, -1.0, f64::NAN] {
        assert!(
            Trace::sample(&p, &arm, rate).samples.is_empty(),
            "rate {rate}"
        );
    }
    assert!(
        Trace::sample(&Program::default(), &arm, 100.0)
            .samples
            .is_empty()
    );
    let one = program(&[(1.5, [127; 6], "x")]);
    let t = Trace::sample(&one, &arm, 100.0);
    assert_eq!(t.samples.len(), 1);
    assert_eq!(t.samples[0].time_s, 1.5);
    assert_eq!(t.path_length_m(), 0.0);
}

/// A pose with the arm reaching forward and down (inside every limit).
const POSE: Ticks = [100, 150, 200, 127, 60, 127];

fn with(base: Ticks, servo: usize, tick: u8) -> Ticks {
    let mut t = base;
    t[servo] = tick;
    t
}

#[test]
fn a_pure_base_yaw_move_is_an_arc_not_a_line() {
    let arm = Arm::nominal();
    // 50 ticks of base yaw: the tool point turns by 45° on a circle about the yaw axis.
    let end = with(POSE, 0, 150);
    let p = program(&[(0.0, POSE, "start"), (1.0, end, "turn [line]")]);
    let a = tool_point_of(&arm, &POSE);
    let rho = (a.x * a.x + a.y * a.y).sqrt();
    let turn = 50.0 * FRAC_PI_2 / 100.0;
    let sagitta = rho * (1.0 - (turn / 2.0).cos());
    assert!(sagitta > 0.01, "the arc is far from straight: {sagitta} m");
    // At 4 Hz the middle of the arc (t = 0.5 s) is a sample: the deviation is the sagitta.
    for rate in [4.0, 200.0] {
        let c = Checks::measure(&p, &Trace::sample(&p, &arm, rate));
        assert_eq!(c.lines.len(), 1);
        let l = &c.lines[0];
        assert_eq!((l.from_keyframe, l.to_keyframe), (0, 1));
        assert_eq!(l.label, "turn [line]");
        assert!(
            (l.max_deviation_m - sagitta).abs() <= 1e-9,
            "{rate} Hz: {} vs sagitta {sagitta}",
            l.max_deviation_m
        );
        assert!(c.above.is_empty());
    }
}

#[test]
fn a_one_tick_shoulder_move_is_nearly_straight_and_measured_exactly() {
    let arm = Arm::nominal();
    let end = with(POSE, 1, 151);
    let p = program(&[(0.0, POSE, "start"), (0.5, end, "nudge [line]")]);
    let a = tool_point_of(&arm, &POSE);
    let b = tool_point_of(&arm, &end);
    // Closed form: the tool point turns about the shoulder axis by one tick.
    let q1 = arm.joints[0].angle(f64::from(POSE[0]));
    let axis = Vector3::new(q1.sin(), -q1.cos(), 0.0);
    let g = &arm.geometry;
    let shoulder = Vector3::new(q1.cos(), q1.sin(), 0.0) * g.r_sk1 + Vector3::z() * g.h_sk1;
    let radius = (a - shoulder).cross(&axis).norm();
    let sagitta = radius * (1.0 - (PI / 400.0).cos());
    // Dense sampling of the interpolated motion.
    let n = 100_000;
    let dense = (0..=n)
        .map(|i| {
            let s = f64::from(i) / f64::from(n);
            let t: [f64; 6] = std::array::from_fn(|j| {
                f64::from(POSE[j]) + s * (f64::from(end[j]) - f64::from(POSE[j]))
            });
            to_segment(&tool_point(&arm, &t), &a, &b)
        })
        .fold(0.0, f64::max);
    assert!(
        (dense - sagitta).abs() <= 1e-12,
        "dense {dense} vs closed form {sagitta}"
    );
    assert!(
        sagitta > 1e-6 && sagitta < 1e-4,
        "nearly straight: {sagitta} m"
    );
    let c = Checks::measure(&p, &Trace::sample(&p, &arm, 200.0));
    assert_eq!(c.lines.len(), 1);
    let got = c.lines[0].max_deviation_m;
    assert!((got - dense).abs() <= 1e-9, "measured {got} vs {dense}");
    assert!((got - sagitta).abs() <= 1e-9, "measured {got} vs {sagitta}");
}

#[test]
fn a_line_the_tool_does_not_leave_has_no_deviation() {
    let arm = Arm::nominal();
    // Gripper only: the tool point stands still.
    let grip = with(POSE, 5, 235);
    // Wrist roll with the wrist pitch straight: the tool point is on the roll axis.
    let straight = with(grip, 4, 127);
    let rolled = with(straight, 3, 200);
    let p = program(&[
        (0.0, POSE, "start"),
        (2.0, grip, "open [line]"),
        (3.0, straight, "straighten"),
        (4.0, rolled, "roll [line]"),
    ]);
    assert!((tool_point_of(&arm, &straight) - tool_point_of(&arm, &rolled)).norm() < 1e-12);
    let c = Checks::measure(&p, &Trace::sample(&p, &arm, 50.0));
    assert_eq!(c.lines.len(), 2);
    assert_eq!(c.lines[0].max_deviation_m, 0.0);
    assert!(
        c.lines[1].max_deviation_m < 1e-12,
        "{}",
        c.lines[1].max_deviation_m
    );
}

#[test]
fn consecutive_line_moves_form_one_run() {
    let arm = Arm::nominal();
    let k1 = with(POSE, 0, 120);
    let k2 = with(POSE, 0, 140);
    let k3 = with(k2, 5, 200);
    let k4 = with(k3, 0, 160);
    let p = program(&[
        (0.0, POSE, "start [line]"), // no move ends here: ignored
        (1.0, k1, "a [line]"),
        (2.0, k2, "b [line]"),
        (3.0, k3, "grip"),
        (4.0, k4, "c [line]"),
    ]);
    let c = Checks::measure(&p, &Trace::sample(&p, &arm, 4.0));
    let runs: Vec<_> = c
        .lines
        .iter()
        .map(|l| (l.from_keyframe, l.to_keyframe, l.label.as_str()))
        .collect();
    assert_eq!(runs, vec![(0, 2, "b [line]"), (3, 4, "c [line]")]);
    // Run 1 is one 40-tick arc from keyframe 0 to 2 (keyframe 1 is its middle), measured
    // against the chord from keyframe 0 to keyframe 2.
    let a = tool_point_of(&arm, &POSE);
    let rho = (a.x * a.x + a.y * a.y).sqrt();
    let sagitta = |ticks: f64| rho * (1.0 - (ticks * FRAC_PI_2 / 100.0 / 2.0).cos());
    assert!((c.lines[0].max_deviation_m - sagitta(40.0)).abs() <= 1e-12);
    assert!((c.lines[1].max_deviation_m - sagitta(20.0)).abs() <= 1e-12);
    assert_eq!(c.worst_line().unwrap().to_keyframe, 2);
    // Held to the tolerance the program states: within it, or not.
    let worst = c.lines[0].max_deviation_m;
    let mut p = p;
    assert_eq!(p.line_tolerance_m(), None);
    assert!(c.hold(p.line_tolerance_m()));
    p.set_meta(program::LINE_TOLERANCE_KEY, &format!("{:?}", worst * 0.5));
    assert_eq!(p.line_tolerance_m(), Some(worst * 0.5));
    assert!(!c.hold(p.line_tolerance_m()));
    assert!(c.hold(Some(worst)));
    assert_eq!(c.least_clearance_margin_m(), f64::INFINITY);
}

/// Forearm pointing 45° below horizontal (shoulder −45°, elbow −90°), wrist pitch from
/// straight (tool at −135° elevation) to −90° (tool at −225°): both ends at the same
/// height, the tool pointing straight down halfway, 113.21 mm below the wrist pitch joint.
fn dip() -> (Ticks, Ticks, Ticks, f64, f64, f64) {
    let top_a: Ticks = [127, 177, 227, 127, 127, 127];
    let bottom = with(top_a, 4, 77);
    let top_b = with(top_a, 4, 27);
    let g = Arm::nominal().geometry;
    let wrist_z = g.h_sk1 + g.l_cl1 * (-FRAC_PI_4).cos() + g.forearm() * (-3.0 * FRAC_PI_4).cos();
    let low = wrist_z - g.hand();
    let end_z = wrist_z + g.hand() * (-3.0 * FRAC_PI_4).cos();
    (top_a, bottom, top_b, wrist_z, low, end_z)
}

#[test]
fn the_dip_is_where_the_hand_computation_says() {
    let arm = Arm::nominal();
    let (a, m, b, _, low, end_z) = dip();
    assert!((tool_point_of(&arm, &a).z - end_z).abs() < 1e-12);
    assert!((tool_point_of(&arm, &b).z - end_z).abs() < 1e-12);
    assert!((tool_point_of(&arm, &m).z - low).abs() < 1e-12);
    assert!(end_z - low > 0.03);
}

#[test]
fn an_above_move_that_dips_below_its_height_is_violated_with_its_lowest_point() {
    let arm = Arm::nominal();
    let (a, _, b, _, low, end_z) = dip();
    let z = (low + end_z) / 2.0;
    let label = format!("swing [above {z}]");
    let p = program(&[(0.0, a, "start"), (2.0, b, &label)]);
    // At 4 Hz the middle (t = 1 s) is sampled: the lowest point exactly.
    let tr = Trace::sample(&p, &arm, 4.0);
    let c = Checks::measure(&p, &tr);
    assert_eq!(c.above.len(), 1);
    let v = &c.above[0];
    assert_eq!(
        (v.keyframe, v.label.as_str(), v.required_m),
        (1, label.as_str(), z)
    );
    assert!((v.lowest_m - low).abs() <= 1e-12, "{} vs {low}", v.lowest_m);
    assert!(v.violated());
    assert_eq!(c.clearance_violations().count(), 1);
    assert!(!c.hold(None));
    assert_eq!(c.least_clearance_margin_m(), v.lowest_m - z);
    let sim = program::Simulation {
        rate_hz: 4.0,
        trace: tr.clone(),
        checks: c.clone(),
        line_tolerance_m: None,
        desk: None,
        desk_label: String::new(),
    };
    assert!(!sim.holds());
    assert_eq!(
        sim.to_string(),
        format!(
            "straight moves: none asked for\nclearance violated: {label} dips to {:.4} m, below {z:.4} m\n",
            v.lowest_m
        )
    );
    // At 200 Hz: the lowest sample of the move, and within a sample step of the true low.
    let tr = Trace::sample(&p, &arm, 200.0);
    let c = Checks::measure(&p, &tr);
    let lowest_sample = tr
        .samples
        .iter()
        .filter(|s| s.time_s > 0.0)
        .map(|s| s.base_p_tool.z)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(c.above[0].lowest_m, lowest_sample);
    assert!((c.above[0].lowest_m - low).abs() <= 1e-6);
    assert!(c.above[0].violated());
    assert!(c.lines.is_empty());
}

#[test]
fn an_above_move_that_stays_above_its_height_is_not_violated() {
    let arm = Arm::nominal();
    let (a, _, b, _, low, _) = dip();
    // Just below the lowest point, and exactly at it.
    for (z, text) in [
        (low - 0.001, format!("{}", low - 0.001)),
        (low, format!("{low:?}")),
    ] {
        let label = format!("swing [above {text}]");
        let p = program(&[(0.0, a, "start"), (2.0, b, &label)]);
        let c = Checks::measure(&p, &Trace::sample(&p, &arm, 4.0));
        assert_eq!(c.above[0].required_m, z);
        assert!(!c.above[0].violated(), "{:?}", c.above[0]);
        assert_eq!(c.clearance_violations().count(), 0);
        assert!(c.hold(None) && c.least_clearance_margin_m() >= 0.0);
    }
    // A level move (base yaw only) stays at its height.
    let level = with(a, 0, 180);
    let h = tool_point_of(&arm, &a).z;
    let p = program(&[
        (0.0, a, "start"),
        (1.0, level, &format!("turn [above {h:?}]")),
    ]);
    let c = Checks::measure(&p, &Trace::sample(&p, &arm, 10.0));
    assert!((c.above[0].lowest_m - h).abs() < 1e-12);
    assert!(!c.above[0].violated());
}

/// The move that ends at an `[above Z]` keyframe starts at the keyframe before it: a move
/// that starts below Z breaks the constraint, however coarsely it is sampled.
#[test]
fn an_above_move_that_starts_below_its_height_is_violated() {
    let arm = Arm::nominal();
    let (_, bottom, b, _, low, end_z) = dip();
    let z = (low + end_z) / 2.0;
    let p = program(&[(0.0, bottom, "low"), (0.6, b, &format!("rise [above {z}]"))]);
    for rate in [1.0, 100.0] {
        let c = Checks::measure(&p, &Trace::sample(&p, &arm, rate));
        let v = &c.above[0];
        assert!(v.violated(), "{rate} Hz: {v:?}");
        assert!(
            (v.lowest_m - low).abs() <= 1e-12,
            "{rate} Hz: lowest {} vs start {low}",
            v.lowest_m
        );
    }
}

#[test]
fn the_example_keeps_its_lines_and_heights() {
    let arm = Arm::nominal();
    let p = stacking();
    let c = Checks::measure(&p, &Trace::sample(&p, &arm, 200.0));
    assert_eq!(c.lines.len(), 12);
    // Its transfers are collision-checked by the planner; none asks to stay above a height.
    assert!(c.above.is_empty());
    for l in &c.lines {
        assert!(l.max_deviation_m <= 0.001, "{l:?}");
        assert!(
            p.keyframes[l.from_keyframe + 1..=l.to_keyframe]
                .iter()
                .all(|k| k.constraint() == Some(Constraint::Line))
        );
        assert_ne!(
            p.keyframes[l.from_keyframe].constraint(),
            Some(Constraint::Line)
        );
    }
}

#[test]
fn constraints_parse_from_the_end_of_a_label() {
    let cases: &[(&str, Option<Constraint>)] = &[
        ("[line]", Some(Constraint::Line)),
        ("red: down to pick [line]", Some(Constraint::Line)),
        ("x [ line ]", Some(Constraint::Line)),
        ("x [line]  ", Some(Constraint::Line)),
        ("[above 0.065]", Some(Constraint::Above { z_m: 0.065 })),
        (
            "to above pick [above 0.0650]",
            Some(Constraint::Above { z_m: 0.065 }),
        ),
        ("[above -0.01]", Some(Constraint::Above { z_m: -0.01 })),
        ("[above 1e-2]", Some(Constraint::Above { z_m: 0.01 })),
        ("[above0.5]", Some(Constraint::Above { z_m: 0.5 })),
        ("[above x]", None),
        ("[above]", None),
        ("[above inf]", None),
        ("[above NaN]", None),
        ("[lines]", None),
        ("[Line]", None),
        ("[line", None),
        ("line]", None),
        ("[line] then more", None),
        ("no tag", None),
        ("", None),
        ("[]", None),
        ("[below 0.1]", None),
    ];
    for (label, want) in cases {
        assert_eq!(Constraint::from_label(label), *want, "{label:?}");
        let k = Keyframe::<u8> {
            time_s: 0.0,
            ticks: [127; 6],
            label: (*label).to_string(),
        };
        assert_eq!(k.constraint(), *want, "{label:?}");
    }
    // Display reads back.
    for c in [
        Constraint::Line,
        Constraint::Above { z_m: 0.065 },
        Constraint::Above { z_m: -0.5 },
    ] {
        assert_eq!(Constraint::from_label(&format!("label {c}")), Some(c));
    }
    assert_eq!(
        Constraint::Above { z_m: 0.065 }.to_string(),
        "[above 0.0650]"
    );
}

#[test]
fn servo_names_are_the_csv_header_columns() {
    let names: Vec<&str> = Servo::ALL.iter().map(|s| s.name()).collect();
    assert_eq!(
        format!("time_s,{},label", names.join(",")),
        program::HEADER,
        "the header columns follow the servo order"
    );
}

#[test]
fn a_simulation_samples_checks_and_says_both_in_json() {
    let arm = Arm::nominal();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.csv");
    let p = Program::read(&path, &arm).unwrap();
    let sim = program::Simulation::run(&p, &arm, 20.0);
    assert_eq!(sim.rate_hz, Trace::rate_for(&p, 20.0));
    assert_eq!(sim.trace, Trace::sample(&p, &arm, 20.0));
    assert_eq!(sim.checks, Checks::measure(&p, &sim.trace));
    assert_eq!(sim.line_tolerance_m, Some(0.001));
    assert_eq!(sim.holds(), sim.checks.hold(Some(0.001)));
    let j = sim.to_json(&p);
    assert_eq!(j["samples"], sim.trace.samples.len());
    assert_eq!(j["duration_s"], p.duration_s());
    assert_eq!(j["lines"].as_array().unwrap().len(), sim.checks.lines.len());
    assert_eq!(j["above"].as_array().unwrap().len(), sim.checks.above.len());
    assert_eq!(j["line_tolerance_m"], 0.001);
    // In words: the worst straight run against the tolerance, then the clearance.
    let text = sim.to_string();
    let w = sim.checks.worst_line().unwrap();
    let verdict = if w.max_deviation_m > 0.001 {
        " — over"
    } else {
        ", within"
    };
    assert!(
        text.starts_with(&format!(
            "straight moves: {} runs, largest deviation {:.3} mm ({}){verdict} the 1.000 mm tolerance\n",
            sim.checks.lines.len(),
            w.max_deviation_m * 1e3,
            w.label
        )),
        "{text}"
    );
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(
        text.lines().nth(1).unwrap().starts_with("clearance: "),
        "{text}"
    );
    // The rates a simulation takes.
    for ok in [0.001, 1.0, 1000.0] {
        assert_eq!(program::check_rate(ok), Ok(()));
    }
    for bad in [0.0, 0.0009, 1000.5, f64::NAN, f64::INFINITY, -1.0] {
        assert!(program::check_rate(bad).is_err(), "{bad}");
    }
    assert_eq!(
        program::check_rate(0.0).map_err(|e| e.to_string()),
        Err("the sampling rate must be from 0.001 to 1000 Hz (one sample per servo step at most), got 0.0".to_string())
    );
}
