//! The ARCOS schedule against a model of the arm servers: every joint reaches every
//! keyframe at its time; only moving joints are commanded; nothing leaves \[min, max\].
//! The SSC schedule fits the line.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::Arm;
use executor::arcos::Command;
use executor::link::transmit_time_s;
use executor::schedule;
use program::{Keyframe, Program};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

mod servers;

fn stacking() -> Program {
    let arm = Arm::nominal();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../programs/stacking.csv");
    Program::read(std::path::Path::new(path), &arm).unwrap()
}

/// Random valid programs for the nominal arm (speeds within 100 ticks/s).
fn random_program(rng: &mut StdRng) -> Program {
    let mut ticks = [127u8; 6];
    let mut t_ms = 0u64;
    let mut keyframes = vec![Keyframe {
        time_s: 0.0,
        ticks,
        label: "start".into(),
    }];
    for i in 0..rng.random_range(1..12) {
        let mut most = 0u32;
        for t in ticks.iter_mut() {
            if rng.random_bool(0.6) {
                let to = rng.random_range(25..=235u8);
                most = most.max(u32::from(t.abs_diff(to)));
                *t = to;
            }
        }
        // At most 100 ticks/s, sometimes much slower, sometimes a pure dwell.
        let min_ms = u64::from(most) * 10;
        t_ms += min_ms.max(1) + rng.random_range(0..2000);
        keyframes.push(Keyframe {
            time_s: t_ms as f64 / 1000.0,
            ticks,
            label: format!("k{i}"),
        });
    }
    Program {
        keyframes,
        ..Program::default()
    }
}

/// Per keyframe (from 1), the worst over the joints that move into it of (arrival − the
/// keyframe's time) on the servers' model with ideal delivery \[s\]; `None` for dwells.
fn arrival_errors(program: &Program, sched: &schedule::Schedule) -> Vec<Option<f64>> {
    let steps = servers::servers(program.keyframes[0].ticks, &servers::deliver(sched));
    let mut worst: Vec<Option<f64>> = vec![None; program.keyframes.len() - 1];
    for a in servers::arrivals(program, &steps) {
        let e = a.error_s(program);
        let w = &mut worst[a.keyframe - 1];
        *w = Some(match *w {
            Some(w) if w.abs() >= e.abs() => w,
            _ => e,
        });
    }
    worst
}

#[test]
fn stacking_reaches_every_keyframe_within_20_ms_on_the_server_model() {
    let p = stacking();
    let sched = schedule::arcos(&p, 9600);
    let errors = arrival_errors(&p, &sched);
    let worst = errors.iter().flatten().map(|e| e.abs()).fold(0.0, f64::max);
    assert!(worst <= 0.020, "worst timing error {worst:.4} s");
}

#[test]
fn random_programs_reach_their_keyframes_on_time() {
    let mut rng = StdRng::seed_from_u64(31);
    for case in 0..200 {
        let p = random_program(&mut rng);
        let sched = schedule::arcos(&p, 9600);
        let errors = arrival_errors(&p, &sched);
        for (i, w) in p.keyframes.windows(2).enumerate() {
            let Some(err) = errors[i] else { continue };
            let moves: Vec<u8> = (0..6)
                .map(|j| w[0].ticks[j].abs_diff(w[1].ticks[j]))
                .collect();
            assert!(
                err.abs() <= 0.020,
                "case {case} keyframe {}: error {err:.4} s (segment {:.3} s, moves {moves:?})",
                i + 1,
                w[1].time_s - w[0].time_s
            );
        }
    }
}

#[test]
fn only_moving_joints_are_commanded_and_nothing_leaves_the_program_range() {
    let mut rng = StdRng::seed_from_u64(8);
    for case in 0..300 {
        let p = random_program(&mut rng);
        let sched = schedule::arcos(&p, 9600);
        for st in &sched.steps {
            let (a, b) = (&p.keyframes[st.keyframe - 1], &p.keyframes[st.keyframe]);
            for c in &st.commands {
                match *c {
                    Command::ArmPos { joint, position } => {
                        let j = usize::from(joint - 1);
                        assert_ne!(
                            a.ticks[j], b.ticks[j],
                            "case {case}: a still joint was commanded"
                        );
                        let (lo, hi) = (a.ticks[j].min(b.ticks[j]), a.ticks[j].max(b.ticks[j]));
                        assert!(
                            (lo..=hi).contains(&position),
                            "case {case}: POS {position} outside the segment {lo}..{hi}"
                        );
                    }
                    Command::ArmSpeed { ms_per_tick, .. } => {
                        assert!((1..=127).contains(&ms_per_tick))
                    }
                    other => panic!("case {case}: unexpected {other} in a program schedule"),
                }
            }
            assert_eq!(
                st.bytes,
                st.commands
                    .iter()
                    .flat_map(Command::encode)
                    .collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn ssc_schedule_fits_the_line_and_sends_only_changes() {
    let p = stacking();
    let sched = schedule::ssc(&p, 9600, 50.0);
    let mut last = [None; 6];
    for w in sched.steps.windows(2) {
        let busy = transmit_time_s(w[0].bytes.len(), 9600);
        assert!(
            w[0].at_s + busy <= w[1].at_s + 1e-9,
            "burst at {} overruns the next",
            w[0].at_s
        );
    }
    for st in &sched.steps {
        for &(s, pos) in &st.ssc {
            assert_ne!(
                last[usize::from(s)],
                Some(pos),
                "servo {s} resent an unchanged position"
            );
            last[usize::from(s)] = Some(pos);
            // The nearest tick of the linear command (at a half tick, within rounding of
            // the time, either neighbour: the schedule sends the one toward the target).
            let v = p.ticks_at(st.at_s)[usize::from(s)];
            let tie = (v - v.floor() - 0.5).abs() < 1e-9;
            let expect = if tie && f64::from(pos) == v.ceil() {
                v.ceil()
            } else if tie {
                v.floor()
            } else {
                v.round()
            };
            assert_eq!(
                f64::from(pos),
                expect.min(254.0),
                "servo {s} at {} s: {v}",
                st.at_s
            );
        }
    }
    // The last keyframe is sent exactly.
    let end = p.keyframes.last().unwrap().ticks;
    for s in 0..6 {
        assert_eq!(last[s], Some(end[s].min(254)));
    }
}

#[test]
fn the_dry_run_lists_every_burst_from_the_resumed_keyframe_with_its_bytes() {
    let p = stacking();
    let s = schedule::arcos(&p, 9600);
    let text = s.listing(&p, 0);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with(&format!(
        "dry run: {} keyframes, {:.3} s; {} bursts, {} bytes,",
        p.keyframes.len(),
        p.duration_s(),
        s.steps.len(),
        s.bytes()
    )));
    let listed: Vec<&schedule::Step> = s.from_keyframe(0).collect();
    assert_eq!(lines.len(), 1 + 2 * listed.len());
    for (pair, st) in lines[1..].chunks(2).zip(&listed) {
        assert!(pair[0].contains(&format!("→ keyframe {:3}  {}", st.keyframe, st.describe())));
        // The hex line reads back as the burst's bytes.
        let bytes: Vec<u8> = pair[1]
            .split_whitespace()
            .map(|h| u8::from_str_radix(h, 16).unwrap())
            .collect();
        assert_eq!(bytes, st.bytes);
    }
    // Resumed, the bursts up to that keyframe are left out.
    let from = p.keyframes.len() / 2;
    let resumed = s.listing(&p, from);
    assert_eq!(
        resumed.lines().count(),
        1 + 2 * s.steps.iter().filter(|st| st.keyframe > from).count()
    );
    assert!(resumed.lines().count() < lines.len());
    // SSC bursts say which servo goes where.
    let ssc = schedule::ssc(&p, 9600, 50.0);
    assert!(
        ssc.steps
            .iter()
            .all(|st| st.describe().starts_with("servo "))
    );
}

/// On the servers' model with the line's delivery, each servo following the servers'
/// steps no faster than its maximum speed (a step is made at the later of the servers'
/// step and the servo's previous step plus its tick time): the worst keyframe error \[s\].
fn followed_error(program: &Program, sched: &schedule::Schedule, arm: &Arm) -> f64 {
    let servos = arm.servos();
    let mut steps = servers::servers(program.keyframes[0].ticks, &servers::deliver(sched));
    let mut last = [f64::NEG_INFINITY; 6];
    for st in &mut steps {
        let tick_s = 1.0 / servos[st.joint].max_speed_ticks_per_s;
        st.time_s = st.time_s.max(last[st.joint] + tick_s);
        last[st.joint] = st.time_s;
    }
    servers::arrivals(program, &steps)
        .iter()
        .map(|a| a.error_s(program).abs())
        .fold(0.0, f64::max)
}

/// What broke: at a low `--baud` the schedule asked for 1 ms per tick (1000 ticks/s,
/// against the servos' 100) and more than the line carries. Now a schedule is checked:
/// at every baud it either is refused or, slowed as it says, every servo, following the
/// servers' model fed by the line (a model the check does not use) no faster than its
/// maximum speed, reaches every keyframe of the slowed program within the 20 ms timing
/// target plus the lag the check allows.
#[test]
fn at_every_baud_the_program_runs_within_the_servos_and_the_line_or_is_refused() {
    let p = stacking();
    let arm = Arm::nominal();
    // The defect, seen on the model: as written at 1200 baud the keyframes are missed by
    // far more than 20 ms and joints step at 1 ms.
    let bound = 0.020 + schedule::servo_late_limit_s();
    let as_written = schedule::arcos(&p, 1200);
    let worst = followed_error(&p, &as_written, &arm);
    assert!(worst > 5.0 * bound, "{worst} s");
    assert!(!as_written.strain(&arm).fits());
    let mut ran = Vec::new();
    for baud in [300, 600, 1200, 2400, 4800, 9600, 19_200, 115_200] {
        match schedule::arcos_fitted(&p, &arm, baud) {
            Ok(f) => {
                let worst = followed_error(&f.program, &f.schedule, &arm);
                assert!(worst <= bound, "{baud} baud ×{}: {worst} s", f.factor);
                assert_eq!(f.program.keyframes.len(), p.keyframes.len());
                assert!(
                    (f.program.duration_s() - f.factor * p.duration_s()).abs() < 1e-9,
                    "{baud}"
                );
                ran.push((baud, f.factor));
            }
            Err(e) => {
                assert!(!e.as_written.fits() && !e.at_slowest.fits(), "{baud}");
                // The faster baud it names does run the program.
                let (b, factor) = e.faster.expect("a faster baud runs it");
                let f = schedule::arcos_fitted(&p, &arm, b).expect("the named baud runs it");
                assert_eq!(f.factor, factor);
            }
        }
    }
    // As written from 4800 baud up; below, refused (slowing only adds one-tick POS of
    // the slow moves to the line), naming 4800.
    assert_eq!(
        ran,
        [(4800, 1.0), (9600, 1.0), (19_200, 1.0), (115_200, 1.0)]
    );
    let e = schedule::arcos_fitted(&p, &arm, 1200).unwrap_err();
    assert_eq!(e.faster, Some((4800, 1.0)));
    assert!(
        e.to_string().ends_with("; --baud 4800 runs it as written"),
        "{e}"
    );
}

/// Every joint moving 100 ticks in a second, at its servos' maximum: at 2400 baud the
/// burst's line time (0.45 s) leaves the last joints too little, so the program runs
/// slowed, as little as it must be, and then every servo makes every keyframe.
#[test]
fn a_fast_program_on_a_slow_line_runs_slowed_just_enough() {
    let arm = Arm::nominal();
    let p = Program {
        keyframes: vec![
            Keyframe {
                time_s: 0.0,
                ticks: [77; 6],
                label: "start".into(),
            },
            Keyframe {
                time_s: 1.0,
                ticks: [177; 6],
                label: "there".into(),
            },
        ],
        ..Program::default()
    };
    let bound = 0.020 + schedule::servo_late_limit_s();
    assert!(followed_error(&p, &schedule::arcos(&p, 2400), &arm) > bound);
    let f = schedule::arcos_fitted(&p, &arm, 2400).unwrap();
    assert!(f.factor > 1.0 && f.factor < 2.0, "{}", f.factor);
    assert!(followed_error(&f.program, &f.schedule, &arm) <= bound);
    // One step of 1.05 less does not fit: the slowing is the least of its steps.
    let less = schedule::slowed(&p, f.factor / 1.05);
    assert!(!schedule::arcos(&less, 2400).strain(&arm).fits());
    let words = f.describe(2400).unwrap();
    assert!(
        words.starts_with("at 2400 baud the program runs"),
        "{words}"
    );
    assert_eq!(schedule::arcos_fitted(&p, &arm, 9600).unwrap().factor, 1.0);
}

/// Random valid programs at the default line run as written, and at 4800 baud each is
/// either slowed into the servers' model's 20 ms or refused.
#[test]
fn random_programs_run_as_written_at_9600_and_fit_when_slowed() {
    let arm = Arm::nominal();
    let mut rng = StdRng::seed_from_u64(5);
    for case in 0..40 {
        let p = random_program(&mut rng);
        let f = schedule::arcos_fitted(&p, &arm, 9600).unwrap();
        assert_eq!(f.factor, 1.0, "case {case}: {}", f.as_written);
        let bound = 0.020 + schedule::servo_late_limit_s();
        for baud in [9600, 4800] {
            if let Ok(f) = schedule::arcos_fitted(&p, &arm, baud) {
                let worst = followed_error(&f.program, &f.schedule, &arm);
                assert!(worst <= bound, "case {case} at {baud}: {worst} s");
            }
        }
    }
}

/// The committed weld programs, whose seam, approach and retreat are chains of one-tick
/// steps, through both schedules at the default 9600 baud. Over SSC each step's changed
/// servos go in one burst, and replaying the bursts in order commands exactly the
/// program's rows at every step. Over ARCOS the program fits the line and the servos as
/// written; each step's POS name exactly its changed joints, and on the servers' model
/// every changed joint lands on its tick before the next row is due, the joints of a step
/// within 2 ms of each other.
#[test]
fn a_weld_program_of_steps_is_commanded_through_exactly_its_rows() {
    let arm = Arm::nominal();
    for name in ["weld-line-cone", "weld-arc-cone", "weld-line", "weld-arc"] {
        let path = format!("{}/../../programs/{name}.csv", env!("CARGO_MANIFEST_DIR"));
        let program = Program::read(std::path::Path::new(&path), &arm).unwrap();
        let k = &program.keyframes;
        let steps: Vec<usize> = (1..k.len())
            .filter(|&i| {
                program::is_step(&k[i - 1].ticks, &k[i].ticks) && k[i - 1].ticks != k[i].ticks
            })
            .collect();
        assert!(steps.len() > 30, "{name}: {} steps", steps.len());
        let changed = |i: usize| -> Vec<(usize, u8)> {
            (0..6)
                .filter(|&j| k[i - 1].ticks[j] != k[i].ticks[j])
                .map(|j| (j, k[i].ticks[j]))
                .collect()
        };
        // SSC: at 9600 baud and above every step is sent; at 2400 the ones that are not
        // are named.
        for baud in [2400, 4800] {
            let slow = schedule::ssc(&program, baud, f64::INFINITY);
            for st in &slow.steps {
                let mid_of = |i: usize| 0.5 * (k[i - 1].time_s + k[i].time_s);
                if steps.contains(&st.keyframe) && (st.at_s - mid_of(st.keyframe)).abs() < 1e-9 {
                    assert!(
                        !slow.unsent_steps.contains(&st.keyframe),
                        "{name} at {baud}"
                    );
                }
            }
            for &i in &steps {
                let sent_at_middle = slow.steps.iter().any(|st| {
                    st.keyframe == i
                        && (st.at_s - 0.5 * (k[i - 1].time_s + k[i].time_s)).abs() < 1e-9
                });
                assert_eq!(
                    !sent_at_middle,
                    slow.unsent_steps.contains(&i),
                    "{name} at {baud}: {i}"
                );
            }
            assert_eq!(slow.unsent_words().is_some(), !slow.unsent_steps.is_empty());
        }
        let ssc = schedule::ssc(&program, 9600, f64::INFINITY);
        assert!(
            ssc.unsent_steps.is_empty(),
            "{name}: {:?}",
            ssc.unsent_steps
        );
        assert!(ssc.line_utilisation() < 0.5, "{name}");
        let mut state = [None; 6];
        let mut at_end_of: Vec<[Option<u8>; 6]> = vec![[None; 6]; k.len()];
        for st in &ssc.steps {
            for &(s, p) in &st.ssc {
                state[usize::from(s)] = Some(p);
            }
            at_end_of[st.keyframe] = state;
        }
        for &i in &steps {
            let bursts: Vec<_> = ssc.steps.iter().filter(|s| s.keyframe == i).collect();
            assert_eq!(bursts.len(), 1, "{name}: keyframe {i} ({})", k[i].label);
            let sent: Vec<(usize, u8)> = bursts[0]
                .ssc
                .iter()
                .map(|&(s, p)| (usize::from(s), p))
                .collect();
            assert_eq!(sent, changed(i), "{name}: keyframe {i}");
            assert_eq!(at_end_of[i], k[i].ticks.map(Some), "{name}: keyframe {i}");
            // Sent at the middle of the move, where the commanded ticks switch.
            let mid = 0.5 * (k[i - 1].time_s + k[i].time_s);
            assert!((bursts[0].at_s - mid).abs() < 1e-9, "{name}: keyframe {i}");
        }
        // ARCOS.
        let fitted = schedule::arcos_fitted(&program, &arm, 9600).unwrap();
        assert_eq!(fitted.factor, 1.0, "{name}: {}", fitted.as_written);
        let sched = fitted.schedule;
        let moved = servers::servers(k[0].ticks, &servers::deliver(&sched));
        let mut worst_spread = 0.0f64;
        for &i in &steps {
            let mut pos: Vec<(usize, u8)> = sched
                .steps
                .iter()
                .filter(|s| s.keyframe == i)
                .flat_map(|s| s.commands.iter())
                .filter_map(|c| match *c {
                    Command::ArmPos { joint, position } => Some((usize::from(joint) - 1, position)),
                    _ => None,
                })
                .collect();
            pos.sort_unstable();
            assert_eq!(pos, changed(i), "{name}: keyframe {i}");
            let (t0, t1) = (k[i - 1].time_s, k[i].time_s);
            let landed: Vec<f64> = changed(i)
                .iter()
                .map(|&(j, p)| {
                    moved
                        .iter()
                        .find(|s| s.joint == j && s.position == p && s.time_s > t0 - 1e-9)
                        .map_or(f64::INFINITY, |s| s.time_s)
                })
                .collect();
            let next = k.get(i + 1).map_or(f64::INFINITY, |n| n.time_s);
            let spread = landed.iter().copied().fold(0.0, f64::max)
                - landed.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                landed.iter().all(|&t| t <= t1.max(t0) + 0.02 && t < next),
                "{name}: keyframe {i} at {t1} s: {landed:?}"
            );
            // Together: within 2 ms (a servo at its 100 ticks/s needs 10 ms for a tick).
            assert!(spread <= 0.002, "{name}: keyframe {i}: {spread} s");
            worst_spread = worst_spread.max(spread);
        }
        eprintln!(
            "{name}: {} steps; over ARCOS the joints of a step land at most {:.1} ms apart",
            steps.len(),
            worst_spread * 1e3
        );
    }
}
