//! `run_feetech` against the emulated bus of six STS3215: a planned SO-101 program end to
//! end, and every fault stopping it with the arm held (goal = present, torque on).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use arm::chain::ChainArm;
use executor::emulator::feetech::{BusFaults, BusRecord, FeetechConfig, FeetechEmulator};
use executor::feetech::registers as reg;
use executor::feetech::run::{EndAction, FeetechOptions, run_feetech};
use executor::log::Log;
use executor::run::{Fault, RunReport};
use program::{Keyframe, Program, ProgramArm, commanded_states};

fn so101() -> ChainArm {
    let text = std::fs::read_to_string("../../programs/arms/so101.toml").unwrap();
    ChainArm::from_toml_str(&text, "so101.toml").unwrap()
}

fn keyframe(t: f64, ticks: [u16; 6], label: &str) -> Keyframe<u16> {
    Keyframe {
        time_s: t,
        ticks,
        label: label.to_string(),
    }
}

/// Home, a reach forward with every joint moving, a dwell, home: 3 s.
fn short_program() -> Program<u16> {
    Program {
        keyframes: vec![
            keyframe(0.0, [2048; 6], "home"),
            keyframe(1.2, [2300, 2500, 1700, 2200, 2400, 2300], "forward"),
            keyframe(1.7, [2300, 2500, 1700, 2200, 2400, 2300], "dwell"),
            keyframe(3.0, [2048; 6], "back home"),
        ],
        ..Program::default()
    }
}

fn run_with(
    arm: &ChainArm,
    program: &Program<u16>,
    faults: BusFaults,
    opts: &FeetechOptions,
    stop: &Arc<AtomicBool>,
) -> (RunReport, BusRecord, FeetechEmulator) {
    let mut config = FeetechConfig::new(arm.clone());
    config.faults = faults;
    run_on(config, arm, program, opts, stop)
}

/// Runs `program`, written for `arm`, on an emulated bus of `config`.
fn run_on(
    config: FeetechConfig,
    arm: &ChainArm,
    program: &Program<u16>,
    opts: &FeetechOptions,
    stop: &Arc<AtomicBool>,
) -> (RunReport, BusRecord, FeetechEmulator) {
    let emu = FeetechEmulator::start(config).unwrap();
    let mut port = serialport::new(emu.path(), reg::DEFAULT_BAUD)
        .timeout(Duration::from_millis(20))
        .open()
        .unwrap();
    let report = run_feetech(
        &mut *port,
        program,
        arm,
        opts,
        Log::memory(),
        stop,
        &mut |_| {},
    );
    drop(port);
    let record = emu.record();
    (report, record, emu)
}

fn run(
    arm: &ChainArm,
    program: &Program<u16>,
    faults: BusFaults,
) -> (RunReport, BusRecord, FeetechEmulator) {
    run_with(
        arm,
        program,
        faults,
        &FeetechOptions::default(),
        &Arc::new(AtomicBool::new(false)),
    )
}

/// The goals of every SYNC_WRITE to Goal_Position, in order (time, six goals).
fn goal_packets(record: &BusRecord) -> Vec<(f64, Vec<(u8, u16)>)> {
    record
        .packets
        .iter()
        .filter(|p| p.instruction == 0x83 && p.params.first() == Some(&reg::GOAL_POSITION))
        .map(|p| {
            let goals = p.params[2..]
                .chunks(3)
                .map(|c| (c[0], u16::from_le_bytes([c[1], c[2]])))
                .collect();
            (p.time_s, goals)
        })
        .collect()
}

/// Whether `g` lies, servo by servo, between two consecutive commanded states of some
/// move of `program` (the stream sends the one model of intermediate commands).
fn on_the_commanded_path(program: &Program<u16>, g: &[u16; 6]) -> bool {
    program.keyframes.windows(2).any(|w| {
        commanded_states(&w[0].ticks, &w[1].ticks)
            .windows(2)
            .any(|s| (0..6).all(|j| s[0][j].min(s[1][j]) <= g[j] && g[j] <= s[0][j].max(s[1][j])))
            || commanded_states(&w[0].ticks, &w[1].ticks).contains(g)
    })
}

fn as_array(goals: &[(u8, u16)]) -> [u16; 6] {
    std::array::from_fn(|j| goals[j].1)
}

/// The hold: the last goals written equal what the servos read then, and the arm stays
/// there, torque on, for half a second (it does not fall).
fn assert_held(emu: &FeetechEmulator, record: &BusRecord, held: &[usize]) {
    let last = goal_packets(record).pop().unwrap();
    let ids: Vec<u8> = last.1.iter().map(|g| g.0).collect();
    let columns = emu_columns();
    for &j in held {
        assert!(
            ids.contains(&columns[j]),
            "servo {j} not in the hold {ids:?}"
        );
    }
    let before = emu.presents();
    std::thread::sleep(Duration::from_millis(500));
    let after = emu.presents();
    for &j in held {
        assert!(emu.torque()[j], "servo {j}: torque off after a stop");
        // Held mid-move, the motor takes up its gear play once: up to the backlash (1°,
        // 11.4 ticks in the emulator), and then nothing.
        assert!(
            before[j].abs_diff(after[j]) <= 12,
            "servo {j} moved from {} to {} after the hold",
            before[j],
            after[j]
        );
    }
    assert!(record.event_time("fell").is_none(), "{:?}", record.events);
}

fn emu_columns() -> [u8; 6] {
    so101().servo_columns().map(|c| c.number)
}

/// Done when: a program planned for the SO-101 (the shipped weld, 37.6 s) runs through
/// the emulator end to end, every goal on the program's commanded path and no servo told
/// to move faster than the description allows.
#[test]
fn the_planned_so101_weld_runs_end_to_end() {
    let arm = so101();
    let program =
        Program::<u16>::read(std::path::Path::new("../../programs/so101-weld.csv"), &arm).unwrap();
    let (report, record, emu) = run(&arm, &program, BusFaults::default());
    assert!(report.fault.is_none(), "{:?}", report.fault);
    let reached: Vec<usize> = report.reached.iter().map(|r| r.0).collect();
    assert_eq!(reached, (0..program.keyframes.len()).collect::<Vec<_>>());
    assert!(
        report.max_timing_error_s() < 0.3,
        "{}",
        report.max_timing_error_s()
    );
    let packets = goal_packets(&record);
    // The first (goal = present before torque on) and the last (the hold) are not the
    // program's; everything in between is on its commanded path.
    let streamed = &packets[1..packets.len() - 1];
    assert!(streamed.len() > 1000, "{} cycles", streamed.len());
    for (t, goals) in streamed {
        let g = as_array(goals);
        assert!(on_the_commanded_path(&program, &g), "{t:.3} s: {g:?}");
    }
    // No goal moves faster than the servo's speed over the time since the last one.
    let speeds = arm.servo_columns().map(|c| c.max_speed_ticks_per_s);
    for w in streamed.windows(2) {
        let dt = w[1].0 - w[0].0;
        for (j, speed) in speeds.iter().enumerate() {
            let d = f64::from(w[0].1[j].1.abs_diff(w[1].1[j].1));
            assert!(
                d <= speed * dt.max(0.02) * 1.5 + 1.0,
                "servo {j}: {d} ticks in {dt:.3} s"
            );
        }
    }
    // Goal_Velocity caps each servo at the description's speed.
    let velocity = record
        .packets
        .iter()
        .find(|p| p.instruction == 0x83 && p.params.first() == Some(&reg::GOAL_VELOCITY))
        .unwrap();
    for c in velocity.params[2..].chunks(3) {
        assert_eq!(u16::from_le_bytes([c[1], c[2]]), 2048);
    }
    // The end: held where it ends, torque on.
    assert_held(&emu, &record, &[0, 1, 2, 3, 4, 5]);
    // Every cycle of a run that completed read every servo within the tolerance of what
    // it was commanded lately (what the run's chart plots), recomputed from the log.
    let status: Vec<_> = report
        .log
        .rows()
        .iter()
        .filter(|r| r.event == "status")
        .collect();
    assert!(status.len() > 1000);
    let opts = FeetechOptions::default();
    for r in &status {
        let present = r.reported.unwrap();
        for (j, &p) in present.iter().enumerate() {
            let s = executor::feetech::run::straying_ticks(&program, j, r.program_s, opts.lag_s, p);
            assert!(
                s.abs() <= opts.tolerance_ticks,
                "{} s: servo {j} {s}",
                r.program_s
            );
            // Independently: within the tolerance of some commanded tick of the last 0.3 s.
            let near = (0..=30).any(|m| {
                let t = r.program_s - opts.lag_s * f64::from(m) / 30.0;
                (program.ticks_at(t)[j] - f64::from(p)).abs() <= opts.tolerance_ticks + 1.0
            });
            assert!(near, "{} s: servo {j} at {p}", r.program_s);
        }
    }
}

#[test]
fn a_stalled_servo_stops_the_run_and_the_others_are_held() {
    let arm = so101();
    let faults = BusFaults {
        stall: Some((3, 0.8)),
        ..BusFaults::default()
    };
    let (report, record, emu) = run(&arm, &short_program(), faults);
    let fault = report.fault.clone().unwrap();
    let text = fault.to_string();
    assert!(
        matches!(fault, Fault::Bus { .. } | Fault::Diverged { .. }),
        "{text}"
    );
    assert!(text.contains("elbow_flex"), "{text}");
    let stop = report.stop.clone().unwrap().to_string();
    assert!(stop.contains("5 of 6"), "{stop}");
    assert!(stop.contains("elbow_flex"), "{stop}");
    assert_held(&emu, &record, &[0, 1, 3, 4, 5]);
}

#[test]
fn a_servo_that_stops_answering_is_a_lost_bus_and_the_others_are_held() {
    let arm = so101();
    let faults = BusFaults {
        silent: Some((2, 0.8)),
        ..BusFaults::default()
    };
    let (report, record, emu) = run(&arm, &short_program(), faults);
    let text = report.fault.clone().unwrap().to_string();
    assert!(text.contains("shoulder_lift (ID 2)"), "{text}");
    assert!(text.contains("no status packet"), "{text}");
    let stop = report.stop.clone().unwrap().to_string();
    assert!(stop.contains("5 of 6"), "{stop}");
    assert_held(&emu, &record, &[0, 2, 3, 4, 5]);
}

#[test]
fn a_hung_up_bus_is_a_stop_that_could_not_be_sent() {
    let arm = so101();
    let faults = BusFaults {
        disconnect_after_s: Some(0.8),
        ..BusFaults::default()
    };
    let (report, _record, _emu) = run(&arm, &short_program(), faults);
    assert!(report.fault.is_some());
    let stop = report.stop.clone().unwrap();
    assert!(!stop.complete());
    let text = stop.to_string();
    assert!(text.contains("did not reach the controller"), "{text}");
}

#[test]
fn a_wrong_id_is_refused_before_torque_is_on() {
    let arm = so101();
    let faults = BusFaults {
        wrong_id: Some((4, 9)),
        ..BusFaults::default()
    };
    let (report, record, emu) = run(&arm, &short_program(), faults);
    let text = report.fault.clone().unwrap().to_string();
    assert!(text.contains("wrist_flex (ID 4)"), "{text}");
    assert!(text.contains("servo 4 answers as ID 9"), "{text}");
    assert!(report.reached.is_empty());
    assert!(
        record.torque_writes().is_empty(),
        "{:?}",
        record.torque_writes()
    );
    assert_eq!(emu.torque(), [false; 6]);
}

#[test]
fn dropped_and_corrupted_bytes_are_retried_and_the_run_completes() {
    let arm = so101();
    for (drop_rate, corrupt_rate) in [(0.0005, 0.0), (0.0, 0.0005)] {
        let faults = BusFaults {
            seed: 7,
            drop_rate,
            corrupt_rate,
            ..BusFaults::default()
        };
        let (report, _record, _emu) = run(&arm, &short_program(), faults);
        assert!(report.fault.is_none(), "{:?}", report.fault);
        assert!(
            report.retries >= 1,
            "drop {drop_rate} corrupt {corrupt_rate}"
        );
    }
}

#[test]
fn an_interrupt_holds_the_arm_with_torque_on() {
    let arm = so101();
    let stop = Arc::new(AtomicBool::new(false));
    let raise = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(1300));
            stop.store(true, Ordering::SeqCst);
        })
    };
    let (report, record, emu) = run_with(
        &arm,
        &short_program(),
        BusFaults::default(),
        &FeetechOptions::default(),
        &stop,
    );
    raise.join().unwrap();
    assert_eq!(report.fault, Some(Fault::Interrupted));
    let outcome = report.stop.clone().unwrap();
    assert!(outcome.complete(), "{outcome}");
    assert!(outcome.to_string().contains("6 of 6"), "{outcome}");
    // Mid-move: the hold is where the arm was, not where the program was going.
    let hold = as_array(&goal_packets(&record).pop().unwrap().1);
    assert_ne!(hold, short_program().keyframes[1].ticks);
    assert_held(&emu, &record, &[0, 1, 2, 3, 4, 5]);
}

#[test]
fn an_invalid_program_sends_nothing() {
    let arm = so101();
    let mut program = short_program();
    program.keyframes[1].ticks[0] = 4000; // beyond shoulder_pan's max
    let (report, record, _emu) = run(&arm, &program, BusFaults::default());
    assert!(matches!(report.fault, Some(Fault::InvalidProgram(_))));
    assert_eq!(report.bytes_sent, 0);
    assert!(report.stop.is_none());
    assert!(record.packets.is_empty(), "{:?}", record.packets.first());
}

#[test]
fn a_program_beyond_a_servos_own_limits_moves_nothing() {
    // The servos' Min_Position_Limit is narrower than the description the program was
    // written for.
    let arm = so101();
    let mut narrow = arm.clone();
    narrow.joints[1].servo.min = 2400;
    let (report, record, _emu) = run_on(
        FeetechConfig::new(narrow),
        &arm,
        &short_program(),
        &FeetechOptions::default(),
        &Arc::new(AtomicBool::new(false)),
    );
    let text = report.fault.clone().unwrap().to_string();
    assert!(text.contains("shoulder_lift tick 2048"), "{text}");
    assert!(text.contains("[2400, "), "{text}");
    assert!(record.torque_writes().is_empty());
}

#[test]
fn resume_from_a_keyframe_moves_there_safely_and_goes_on() {
    let arm = so101();
    let opts = FeetechOptions {
        resume_from: Some(2),
        ..FeetechOptions::default()
    };
    let (report, record, _emu) = run_with(
        &arm,
        &short_program(),
        BusFaults::default(),
        &opts,
        &Arc::new(AtomicBool::new(false)),
    );
    assert!(report.fault.is_none(), "{:?}", report.fault);
    let reached: Vec<usize> = report.reached.iter().map(|r| r.0).collect();
    assert_eq!(reached, [2, 3]);
    // The safe move at a quarter of the speed: no goal step beyond it per cycle.
    let packets = goal_packets(&record);
    for w in packets.windows(2) {
        let dt = (w[1].0 - w[0].0).max(0.02);
        for j in 0..6 {
            let d = f64::from(w[0].1[j].1.abs_diff(w[1].1[j].1));
            assert!(d <= 2048.0 * dt * 1.5 + 1.0, "{d} in {dt}");
        }
    }
}

#[test]
fn the_end_parks_or_switches_torque_off_only_on_request() {
    let arm = so101();
    for end in [EndAction::TorqueOff, EndAction::Park] {
        let opts = FeetechOptions {
            end,
            ..FeetechOptions::default()
        };
        let mut program = short_program();
        // End away from home, so that the park has somewhere to go.
        program.keyframes[3].ticks = [2200; 6];
        let (report, record, emu) = run_with(
            &arm,
            &program,
            BusFaults::default(),
            &opts,
            &Arc::new(AtomicBool::new(false)),
        );
        assert!(report.fault.is_none(), "{end:?}: {:?}", report.fault);
        assert_eq!(emu.torque(), [false; 6], "{end:?}");
        let offs: Vec<u8> = record
            .torque_writes()
            .iter()
            .filter(|w| w.2 == 0)
            .map(|w| w.1)
            .collect();
        assert_eq!(offs.len(), 6, "{end:?}: {offs:?}");
        if end == EndAction::Park {
            // At the rest pose (home) within backlash and droop when torque went off.
            let off_at = record.torque_writes().iter().find(|w| w.2 == 0).unwrap().0;
            let sample = record.trace.iter().rfind(|s| s.time_s <= off_at).unwrap();
            for j in 0..6 {
                assert!(
                    sample.present[j].abs_diff(2048) <= 40,
                    "servo {j} at {}",
                    sample.present[j]
                );
            }
        }
    }
}

/// The SYNC_WRITE of docs/protocol.md §3, as the runner's bus sends it: the emulator
/// records a packet only when its checksum holds, with these parameters.
#[test]
fn a_sync_write_of_two_goals_is_the_documented_packet() {
    let emu = FeetechEmulator::start(FeetechConfig::new(so101())).unwrap();
    let mut port = serialport::new(emu.path(), reg::DEFAULT_BAUD)
        .timeout(Duration::from_millis(20))
        .open()
        .unwrap();
    let mut bus =
        executor::feetech::bus::Bus::new(&mut *port, Duration::from_millis(20), 3).unwrap();
    bus.sync_write_u16(&[1, 2], reg::GOAL_POSITION, &[2048, 2100], "Goal_Position")
        .unwrap();
    // FF FF FE 0A 83 | 2A 02 01 00 08 02 34 08 | 01
    assert_eq!(bus.bytes_sent, 14);
    bus.ping(1).unwrap();
    drop(port);
    let record = emu.stop();
    let p = &record.packets[0];
    assert_eq!((p.id, p.instruction), (0xFE, 0x83));
    assert_eq!(p.params, [0x2A, 0x02, 0x01, 0x00, 0x08, 0x02, 0x34, 0x08]);
    let sum: u32 = [0xFE, 0x0A, 0x83]
        .iter()
        .chain(&p.params)
        .map(|&b| u32::from(b))
        .sum();
    assert_eq!(!(sum as u8), 0x01);
}

/// A servo re-homed since the description was calibrated is refused at connect, before
/// torque goes on; the offset the description records runs.
#[test]
fn a_re_homed_servo_is_refused_and_a_matching_one_runs() {
    let mut arm = so101();
    arm.joints[0].servo.homing_offset = Some(100);
    for (offset, runs) in [(0i16, false), (100, true)] {
        let mut config = FeetechConfig::new(so101());
        config.homing_offsets = [offset, 0, 0, 0, 0, 0];
        let (report, record, _emu) = run_on(
            config,
            &arm,
            &short_program(),
            &FeetechOptions::default(),
            &Arc::new(AtomicBool::new(false)),
        );
        if runs {
            assert!(report.fault.is_none(), "{:?}", report.fault);
        } else {
            let text = report.fault.clone().unwrap().to_string();
            assert!(
                text.contains("shoulder_pan (ID 1) has been re-homed"),
                "{text}"
            );
            assert!(text.contains("-100 ticks (-8.8°)"), "{text}");
            assert!(record.torque_writes().is_empty());
        }
    }
}
