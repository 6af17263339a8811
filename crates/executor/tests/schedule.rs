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
            let expect = p.ticks_at(st.at_s)[usize::from(s)].round();
            assert_eq!(f64::from(pos), expect.min(254.0));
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
