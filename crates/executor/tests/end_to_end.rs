//! The executor against the emulator, through a real pseudo-terminal: the stacking
//! program arrives on time; each injected fault stops the arm, the log keeps every
//! keyframe reached, and resuming completes the program; invalid programs send nothing.
//!
//! These tests run in real time, but no result hangs on how busy the machine is: the timing
//! test checks that the emulator received the schedule's commands and moved exactly as an
//! independent model of the arm servers (tests/servers) does for them at the times they
//! arrived, and that the median command was on time (a few commands delayed by the
//! operating system cannot move a median); the 20 ms timing target is proved on that model
//! (tests/schedule.rs). The timing test takes
//! the machine to itself (the write side of [`REAL_TIME`]) so that its printed error is the
//! schedule's; the fault tests share the machine among themselves.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, PoisonError, RwLock, RwLockReadGuard};

use arm::Arm;
use executor::arcos::Command;
use executor::emulator::{Emulator, EmulatorConfig, Faults, Protocol, ReceivedCommand, Record};
use executor::log::Log;
use executor::run::{Fault, RunOptions, RunReport, run_arcos, run_ssc};
use executor::ssc::SscCommand;
use program::{Keyframe, Program};

mod servers;

/// Real-time tests share the machine: readers run together, the timing test runs alone.
static REAL_TIME: RwLock<()> = RwLock::new(());

/// A share of the machine for a fault test (a failed test does not hold up the rest).
fn shared() -> RwLockReadGuard<'static, ()> {
    REAL_TIME.read().unwrap_or_else(PoisonError::into_inner)
}

/// The bound on the median lateness of the program's commands at the emulator \[s\]:
/// the runner's loop wakes every few milliseconds and the emulator reads every
/// millisecond; a runner that kept a wrong clock, or sent bursts at wrong times, is late
/// or early by far more. The operating system may delay a few commands by much more on a
/// busy machine: the median does not see them, and the model check below explains
/// whatever they cost.
const MEDIAN_LATENESS_BOUND_S: f64 = 0.005;

fn options() -> RunOptions {
    RunOptions {
        power_up_wait_s: 0.2,
        ..RunOptions::default()
    }
}

fn stacking(arm: &Arm) -> Program {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../programs/stacking.csv");
    Program::read(std::path::Path::new(path), arm).unwrap()
}

/// A short program: home, four moves of several joints, a dwell, home.
fn short_program() -> Program {
    let rows: [(f64, [u8; 6]); 6] = [
        (0.0, [127, 127, 127, 127, 127, 127]),
        (1.2, [150, 140, 170, 127, 100, 200]),
        (2.4, [110, 150, 190, 140, 80, 100]),
        (3.0, [110, 150, 190, 140, 80, 100]),
        (4.5, [90, 120, 160, 120, 110, 150]),
        (6.0, [127, 127, 127, 127, 127, 127]),
    ];
    Program {
        keyframes: rows
            .iter()
            .enumerate()
            .map(|(i, (t, ticks))| Keyframe {
                time_s: *t,
                ticks: *ticks,
                label: format!("k{i}"),
            })
            .collect(),
        ..Program::default()
    }
}

fn run(arm: &Arm, program: &Program, faults: Faults, opts: &RunOptions) -> (RunReport, Record) {
    let mut config = EmulatorConfig::new(Protocol::Arcos, arm.clone());
    config.faults = faults;
    let emu = Emulator::start(config).unwrap();
    let mut port = executor::link::open(emu.path(), 9600).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let report = run_arcos(
        &mut port,
        program,
        arm,
        opts,
        Log::memory(),
        &stop,
        &mut |_| {},
    );
    std::thread::sleep(std::time::Duration::from_millis(150));
    (report, emu.stop())
}

/// The program's SPEED and POS commands as the emulator received them, with the times
/// \[s on the emulator's clock\]: everything of that kind after `from`.
fn program_commands(record: &Record, from: f64) -> Vec<(f64, Command)> {
    record
        .commands
        .iter()
        .filter(|c| c.time_s > from)
        .filter_map(|c| match c.command {
            ReceivedCommand::Arcos(cmd @ (Command::ArmSpeed { .. } | Command::ArmPos { .. })) => {
                Some((c.time_s, cmd))
            }
            _ => None,
        })
        .collect()
}

/// The emulator's servo steps between `from` and `until`, shifted by `origin`, in the
/// servers' model's form.
fn emulator_steps(
    record: &Record,
    start: [u8; 6],
    from: f64,
    until: f64,
    origin: f64,
) -> Vec<servers::Step> {
    let mut at = start;
    let mut out = Vec::new();
    for m in &record.motions {
        let j = usize::from(m.joint - 1);
        let dir = if m.position > at[j] { 1 } else { -1 };
        at[j] = m.position;
        if m.time_s > from && m.time_s < until {
            out.push(servers::Step {
                time_s: m.time_s - origin,
                joint: j,
                position: m.position,
                dir,
            });
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Stacking, fault-free, in real time. Three things together prove that it arrives on
/// time, and none of them depends on how busy the machine is:
/// - the emulator received exactly the schedule's commands, in order, and the runner kept
///   the schedule's clock (the median command is at most a few ms late);
/// - the emulator's servos moved exactly as the independent servers' model does for the
///   commands at the times they really arrived;
/// - on that model, the schedule meets every keyframe within 20 ms (tests/schedule.rs).
///
/// The measured keyframe error is printed: on a quiet machine it is the model's; a command
/// the operating system delayed adds its delay there, and the model check accounts for it.
#[test]
fn stacking_reaches_every_keyframe_on_time_through_the_emulator() {
    let _alone = REAL_TIME.write().unwrap_or_else(PoisonError::into_inner);
    let arm = Arm::nominal();
    let program = stacking(&arm);
    let (report, record) = run(&arm, &program, Faults::default(), &options());
    assert!(report.fault.is_none(), "{:?}", report.fault);
    assert_eq!(report.last_reached, Some(program.keyframes.len() - 1));
    let start = program.keyframes[0].ticks;
    assert_eq!(
        start,
        arm.home_ticks(),
        "the program starts away from home: the safe move is not empty"
    );

    // The schedule's commands, in order, and nothing else of their kind.
    let schedule = executor::schedule::arcos(&program, 9600);
    let ideal = servers::deliver(&schedule);
    let powered = record
        .event_time(executor::emulator::event::POWER_ON)
        .unwrap();
    let got = program_commands(&record, powered);
    assert_eq!(
        got.iter().map(|c| c.1).collect::<Vec<_>>(),
        ideal.iter().map(|c| c.1).collect::<Vec<_>>(),
        "the emulator did not receive the schedule's commands"
    );
    // Program time 0 on the emulator's clock: the least late command was on time (a
    // command cannot arrive before its time, but a millisecond for the runner's loop).
    let origin = got
        .iter()
        .zip(&ideal)
        .map(|(g, i)| g.0 - i.0)
        .fold(f64::INFINITY, f64::min);
    let late: Vec<f64> = got
        .iter()
        .zip(&ideal)
        .map(|(g, i)| g.0 - origin - i.0)
        .collect();
    let median_late = median(late.clone());
    let max_late = late.iter().copied().fold(0.0, f64::max);

    // The emulator moved as the model does for the commands as they arrived.
    let as_received: Vec<(f64, Command)> = got.iter().map(|&(t, c)| (t - origin, c)).collect();
    let model = servers::servers(start, &as_received);
    let stopped = record
        .commands
        .iter()
        .find(|c| matches!(c.command, ReceivedCommand::Arcos(Command::ArmStop(_))))
        .map(|c| c.time_s)
        .unwrap();
    let emulated = emulator_steps(&record, start, powered, stopped, origin);
    // Joint by joint (steps of two joints due at the same instant come in either order).
    for j in 0..6 {
        let of = |steps: &[servers::Step]| -> Vec<servers::Step> {
            steps.iter().filter(|s| s.joint == j).copied().collect()
        };
        let (e, m) = (of(&emulated), of(&model));
        assert_eq!(e.len(), m.len(), "servo {}: step counts differ", j + 1);
        for (e, m) in e.iter().zip(&m) {
            assert!(
                e.position == m.position && (e.time_s - m.time_s).abs() < 1e-9,
                "servo {}: the emulator stepped {e:?}, the model {m:?}",
                j + 1
            );
        }
    }

    let measured = servers::arrivals(&program, &emulated);
    let on_model = servers::arrivals(&program, &servers::servers(start, &ideal));
    let worst = |a: &[servers::Arrival]| {
        a.iter()
            .map(|x| x.error_s(&program).abs())
            .fold(0.0, f64::max)
    };
    if std::env::var("E2E_DEBUG").is_ok() {
        for (a, b) in measured.iter().zip(&on_model) {
            eprintln!(
                "kf {} joint {} err {:+.1} ms (model {:+.1} ms)",
                a.keyframe,
                a.joint + 1,
                a.error_s(&program) * 1e3,
                b.error_s(&program) * 1e3
            );
        }
    }
    eprintln!(
        "stacking through the emulator: worst keyframe error {:.1} ms ({:.1} ms on the \
         servers' model); commands late by {:.1} ms median, {:.1} ms at most",
        worst(&measured) * 1e3,
        worst(&on_model) * 1e3,
        median_late * 1e3,
        max_late * 1e3
    );
    assert!(
        median_late <= MEDIAN_LATENESS_BOUND_S,
        "the runner is behind its schedule: median lateness {median_late:.4} s"
    );
    assert!(
        measured.iter().all(|a| a.time_s.is_finite()),
        "a joint never arrived"
    );
    // Every position ever commanded lies inside the servos' limits.
    for c in &record.commands {
        if let ReceivedCommand::Arcos(Command::ArmPos { joint, position }) = c.command {
            let s = arm.servos()[usize::from(joint - 1)];
            assert!(s.contains(position), "POS {position} for joint {joint}");
        }
    }
}

/// After the executor's ARM_STOP, no POS follows; returns the STOP's time.
fn no_pos_after_stop(record: &Record) -> Option<f64> {
    let stop = record
        .commands
        .iter()
        .find(|c| matches!(c.command, ReceivedCommand::Arcos(Command::ArmStop(255))))
        .map(|c| c.time_s)?;
    assert!(
        !record.commands.iter().any(|c| c.time_s > stop
            && matches!(c.command, ReceivedCommand::Arcos(Command::ArmPos { .. }))),
        "a POS followed the ARM_STOP"
    );
    Some(stop)
}

fn assert_log_holds_every_reached_keyframe(report: &RunReport) {
    for (i, _, _) in &report.reached {
        assert!(
            report
                .log
                .rows()
                .iter()
                .any(|r| r.event == "reached" && r.keyframe == Some(*i)),
            "keyframe {i} reached but not logged"
        );
    }
    assert!(
        report.log.rows().iter().any(|r| r.event == "fault"),
        "the fault is not logged"
    );
}

/// Resuming after `report` on a healthy emulator completes the program.
fn resume_completes(arm: &Arm, program: &Program, report: &RunReport) {
    let opts = RunOptions {
        resume_from: Some(report.last_reached.unwrap_or(0)),
        ..options()
    };
    let (again, _) = run(arm, program, Faults::default(), &opts);
    assert!(again.fault.is_none(), "resume failed: {:?}", again.fault);
    assert_eq!(again.last_reached, Some(program.keyframes.len() - 1));
}

#[test]
fn a_silent_controller_stops_the_run_and_resume_completes_it() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        stop_answering_after_s: Some(2.5),
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    assert!(
        matches!(report.fault, Some(Fault::StatusTimeout(_))),
        "{:?}",
        report.fault
    );
    assert!(
        no_pos_after_stop(&record).is_some(),
        "ARM_STOP was not sent although the line still carries it"
    );
    assert_log_holds_every_reached_keyframe(&report);
    // As JSON: each keyframe reached, the fault and the stop in words.
    let j = report.to_json();
    assert_eq!(
        j["reached"].as_array().map(Vec::len),
        Some(report.reached.len())
    );
    assert_eq!(
        j["fault"],
        report.fault.as_ref().map(ToString::to_string).unwrap()
    );
    assert!(j["stop"].is_string());
    assert_eq!(j["last_reached"], serde_json::json!(report.last_reached));
    assert_eq!(j["bytes_sent"], report.bytes_sent);
    resume_completes(&arm, &program, &report);
}

#[test]
fn a_hang_up_stops_the_run_and_resume_completes_it() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        disconnect_after_s: Some(2.5),
        ..Faults::default()
    };
    let (report, _) = run(&arm, &program, faults, &options());
    assert!(
        matches!(report.fault, Some(Fault::Link(_) | Fault::StatusTimeout(_))),
        "{:?}",
        report.fault
    );
    assert_log_holds_every_reached_keyframe(&report);
    resume_completes(&arm, &program, &report);
}

#[test]
fn wrong_positions_stop_the_run() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        position_offset: Some((2, 12)),
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    match &report.fault {
        Some(Fault::Diverged {
            servo, tolerance, ..
        }) => {
            assert_eq!(*servo, "shoulder");
            // The tolerance named is the one the run checks with, never 0.
            assert_eq!(*tolerance, options().position_tolerance_ticks);
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert!(no_pos_after_stop(&record).is_some());
    assert!(report.log.rows().iter().any(|r| r.event == "fault"));
}

#[test]
fn lost_command_bytes_are_caught_as_divergence() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    // Drop bytes only once the program runs: every lost POS leaves a joint behind.
    let faults = Faults {
        seed: 3,
        drop_rate: 0.2,
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    assert!(
        report.fault.is_some(),
        "a fifth of the bytes lost went unnoticed"
    );
    if let Some(Fault::Diverged { .. }) = report.fault {
        assert!(no_pos_after_stop(&record).is_some() || record.commands.is_empty());
    }
}

#[test]
fn late_replies_are_refused_before_anything_moves() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        reply_delay_ms: 400,
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    assert!(
        matches!(
            report.fault,
            Some(Fault::SlowReplies { .. } | Fault::NoSync(_))
        ),
        "{:?}",
        report.fault
    );
    assert!(record.motions.is_empty(), "the arm moved");
    assert!(
        !record
            .commands
            .iter()
            .any(|c| matches!(c.command, ReceivedCommand::Arcos(Command::ArmPos { .. })))
    );
}

#[test]
fn a_crafted_program_outside_the_limits_sends_nothing() {
    let _shared = shared();
    let arm = Arm::nominal();
    let mut program = short_program();
    program.keyframes[2].ticks[1] = 250; // above the shoulder's max of 235
    let (report, record) = run(&arm, &program, Faults::default(), &options());
    assert!(
        matches!(report.fault, Some(Fault::InvalidProgram(_))),
        "{:?}",
        report.fault
    );
    assert_eq!(report.bytes_sent, 0);
    assert!(record.commands.is_empty(), "{:?}", record.commands);
    // The SSC runner refuses it too.
    let mut config = EmulatorConfig::new(Protocol::Ssc, arm.clone());
    config.faults = Faults::default();
    let emu = Emulator::start(config).unwrap();
    let mut port = executor::link::open(emu.path(), 9600).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let r = run_ssc(
        &mut port,
        &program,
        &arm,
        &options(),
        Log::memory(),
        &stop,
        &mut |_| {},
    );
    assert!(matches!(r.fault, Some(Fault::InvalidProgram(_))));
    assert_eq!(r.bytes_sent, 0);
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert!(emu.stop().commands.is_empty());
}

#[test]
fn the_ssc_stream_reaches_every_keyframe() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Ssc, arm.clone())).unwrap();
    let mut port = executor::link::open(emu.path(), 9600).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let r = run_ssc(
        &mut port,
        &program,
        &arm,
        &options(),
        Log::memory(),
        &stop,
        &mut |_| {},
    );
    assert!(r.fault.is_none(), "{:?}", r.fault);
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(emu.positions(), program.keyframes.last().unwrap().ticks);
    let record = emu.stop();
    // Each keyframe's ticks were held by every servo at some time.
    for (i, k) in program.keyframes.iter().enumerate().skip(1) {
        for j in 0..6u8 {
            assert!(
                record
                    .motions_of(j + 1)
                    .iter()
                    .any(|m| m.position == k.ticks[usize::from(j)])
                    || program.keyframes[0].ticks[usize::from(j)] == k.ticks[usize::from(j)],
                "keyframe {i}: servo {} never at {}",
                j + 1,
                k.ticks[usize::from(j)]
            );
        }
    }
}

/// Runs `program` over SSC against an emulator with `faults`; when `interrupt_after` is
/// given, raises the stop flag once the emulator has received that many position
/// commands (as Ctrl-C, SIGTERM or SIGHUP do).
fn run_ssc_emulated(
    arm: &Arm,
    program: &Program,
    faults: Faults,
    interrupt_after: Option<usize>,
) -> (RunReport, Record) {
    let mut config = EmulatorConfig::new(Protocol::Ssc, arm.clone());
    config.faults = faults;
    let emu = Emulator::start(config).unwrap();
    let mut port = executor::link::open(emu.path(), 9600).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let done = AtomicBool::new(false);
    let report = std::thread::scope(|scope| {
        if let Some(n) = interrupt_after {
            let (emu, stop, done) = (&emu, &stop, &done);
            scope.spawn(move || {
                // Generous: ends as soon as the positions have arrived.
                let until = std::time::Instant::now() + std::time::Duration::from_secs(60);
                while !done.load(Ordering::SeqCst) && std::time::Instant::now() < until {
                    let positions = emu
                        .record()
                        .commands
                        .iter()
                        .filter(|c| {
                            matches!(c.command, ReceivedCommand::Ssc(SscCommand::Position { .. }))
                        })
                        .count();
                    if positions >= n {
                        stop.store(true, Ordering::SeqCst);
                        return;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(5));
                }
            });
        }
        let r = run_ssc(
            &mut port,
            program,
            arm,
            &options(),
            Log::memory(),
            &stop,
            &mut |_| {},
        );
        done.store(true, Ordering::SeqCst);
        r
    });
    std::thread::sleep(std::time::Duration::from_millis(150));
    (report, emu.stop())
}

/// The SSC commands the emulator received, in order.
fn ssc_commands(record: &Record) -> Vec<SscCommand> {
    record
        .commands
        .iter()
        .filter_map(|c| match c.command {
            ReceivedCommand::Ssc(s) => Some(s),
            ReceivedCommand::Arcos(_) => None,
        })
        .collect()
}

/// What broke: an interrupted SSC run sent no servo power off (the servos stayed powered
/// at wherever the stream stopped).
#[test]
fn an_interrupted_ssc_run_powers_the_servos_off_after_the_last_position() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let (report, record) = run_ssc_emulated(&arm, &program, Faults::default(), Some(20));
    assert_eq!(report.fault, Some(Fault::Interrupted));
    let stop = report.stop.clone().unwrap();
    assert!(stop.complete(), "{stop}");
    assert_eq!(stop.sent, ["servo power off (255 12 0)"]);
    let got = ssc_commands(&record);
    // Powered on first, powered off last, and no position after the power off.
    assert_eq!(got.first(), Some(&SscCommand::Power(true)));
    assert_eq!(got.last(), Some(&SscCommand::Power(false)), "{got:?}");
    assert_eq!(
        got.iter()
            .filter(|c| **c == SscCommand::Power(false))
            .count(),
        1
    );
    assert!(
        record
            .event_time(executor::emulator::event::POWER_OFF)
            .is_some()
    );
    // The program was cut short: the last keyframe was never sent.
    assert!(report.last_reached < Some(program.keyframes.len() - 1));
    let rows = report.log.rows();
    assert!(
        rows.iter()
            .any(|r| r.event == "fault" && r.label == "interrupted")
    );
    let stop_row = rows.iter().find(|r| r.event == "stop").unwrap();
    assert!(
        stop_row.label.starts_with("sent servo power off"),
        "{}",
        stop_row.label
    );
    // Everything the port accepted reached the controller: 3 bytes a command.
    assert_eq!(report.bytes_sent, 3 * got.len());
}

/// What broke: after the line hung up, the SSC runner sent nothing and logged nothing
/// about the servos; now it tries servo power off and logs that it could not be sent.
#[test]
fn an_ssc_hang_up_logs_that_the_power_off_could_not_be_sent() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        disconnect_after_s: Some(1.0),
        ..Faults::default()
    };
    let (report, record) = run_ssc_emulated(&arm, &program, faults, None);
    assert!(
        matches!(report.fault, Some(Fault::Link(_))),
        "{:?}",
        report.fault
    );
    let stop = report.stop.clone().unwrap();
    assert!(
        !stop.complete(),
        "a stop on a dead line reported as sent: {stop}"
    );
    assert!(stop.sent.is_empty());
    let stop_row = report
        .log
        .rows()
        .iter()
        .find(|r| r.event == "stop")
        .unwrap();
    assert!(
        stop_row.label.starts_with("could not send servo power off"),
        "{}",
        stop_row.label
    );
    assert!(!ssc_commands(&record).contains(&SscCommand::Power(false)));
}

/// What broke: after a hang-up the ARCOS log claimed "ARM_STOP all" although nothing
/// could be written; the stop row now says what the port accepted.
#[test]
fn an_arcos_hang_up_logs_what_the_port_accepted() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        disconnect_after_s: Some(2.5),
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    let stop = report.stop.clone().unwrap();
    let stop_row = report
        .log
        .rows()
        .iter()
        .find(|r| r.event == "stop")
        .unwrap();
    assert_eq!(stop_row.label, stop.to_string());
    let stops_received = record
        .commands
        .iter()
        .filter(|c| matches!(c.command, ReceivedCommand::Arcos(Command::ArmStop(255))))
        .count();
    assert_eq!(
        stops_received, 0,
        "the emulator hung up, yet received a stop"
    );
    assert!(
        !stop.complete(),
        "a stop on a dead line reported as sent: {stop}"
    );
    assert!(stop.sent.is_empty(), "{stop}");
    assert!(
        stop_row.label.contains("did not reach the controller"),
        "{}",
        stop_row.label
    );
}

/// What broke: a constant +3-tick reporting offset, inside the 4-tick tolerance the running
/// check allows, failed the run 3 s after its end with "tolerance 0.0".
#[test]
fn a_reporting_offset_inside_the_tolerance_completes_the_run() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let faults = Faults {
        position_offset: Some((2, 3)),
        ..Faults::default()
    };
    let (report, record) = run(&arm, &program, faults, &options());
    assert!(report.fault.is_none(), "{:?}", report.fault);
    assert_eq!(report.last_reached, Some(program.keyframes.len() - 1));
    assert!(
        record
            .event_time(executor::emulator::event::FAULT_POSITION_OFFSET)
            .is_some(),
        "the offset was never injected"
    );
    // The arm really is at the last keyframe when the run stops it.
    assert_eq!(
        final_true_positions(&record, &arm),
        program.keyframes.last().unwrap().ticks
    );
}

/// The servos' true positions after the last motion before the park began.
fn final_true_positions(record: &Record, arm: &Arm) -> [u8; 6] {
    let park = record
        .event_time(executor::emulator::event::PARK)
        .unwrap_or(f64::INFINITY);
    let mut at = arm.home_ticks();
    for m in record.motions.iter().filter(|m| m.time_s < park) {
        at[usize::from(m.joint - 1)] = m.position;
    }
    at
}

/// What broke: `run --power-up-wait 1e19` panicked after ARM_POWER 1, with no stop, no
/// CLOSE and no fault row. Options out of range are refused before a byte is sent, by
/// both runners and by the calibration read.
#[test]
fn options_out_of_range_are_refused_before_a_byte_is_sent() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    for bad in [
        RunOptions {
            power_up_wait_s: 1e19,
            ..options()
        },
        RunOptions {
            power_up_wait_s: f64::NAN,
            ..options()
        },
        RunOptions {
            status_timeout_s: f64::INFINITY,
            ..options()
        },
        RunOptions {
            safe_speed_fraction: 0.0,
            ..options()
        },
        RunOptions {
            ssc_rate_hz: f64::NAN,
            ..options()
        },
        RunOptions {
            baud: 0,
            ..options()
        },
    ] {
        let (report, record) = run(&arm, &program, Faults::default(), &bad);
        assert!(
            matches!(report.fault, Some(Fault::InvalidOptions(_))),
            "{:?}",
            report.fault
        );
        assert_eq!(report.bytes_sent, 0);
        assert!(report.stop.is_none());
        assert!(record.commands.is_empty(), "{:?}", record.commands);
        let rows = report.log.rows();
        assert!(rows.iter().any(|r| r.event == "fault"));
        assert!(
            rows.iter()
                .any(|r| r.event == "stop" && r.label.starts_with("nothing sent"))
        );
        let mut sink = Vec::new();
        let stop = Arc::new(AtomicBool::new(false));
        let r = run_ssc(
            &mut ReadNothing(&mut sink),
            &program,
            &arm,
            &bad,
            Log::memory(),
            &stop,
            &mut |_| {},
        );
        assert!(matches!(r.fault, Some(Fault::InvalidOptions(_))));
        assert!(sink.is_empty(), "{sink:?}");
        let mut sink = Vec::new();
        let e = executor::run::read_arm_info(&mut ReadNothing(&mut sink), &bad);
        assert!(matches!(e, Err(Fault::InvalidOptions(_))), "{e:?}");
        assert!(sink.is_empty());
    }
}

/// A port that records writes and never has anything to read.
struct ReadNothing<'a>(&'a mut Vec<u8>);

impl std::io::Read for ReadNothing<'_> {
    fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
        Err(std::io::ErrorKind::TimedOut.into())
    }
}

impl std::io::Write for ReadNothing<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// What broke: an interrupt while connecting to a controller that does not answer was
/// ignored until the handshake gave up (three attempts of three syncs), and the run then
/// reported "no sync" instead of the interrupt.
#[test]
fn an_interrupt_while_connecting_ends_the_handshake() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let mut config = EmulatorConfig::new(Protocol::Arcos, arm.clone());
    // Every byte lost: no sync is ever echoed.
    config.faults = Faults {
        drop_rate: 1.0,
        ..Faults::default()
    };
    let emu = Emulator::start(config).unwrap();
    let mut port = executor::link::open(emu.path(), 9600).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let report = std::thread::scope(|scope| {
        let flag = Arc::clone(&stop);
        scope.spawn(move || {
            // The handshake takes several seconds to give up; the interrupt comes first.
            std::thread::sleep(std::time::Duration::from_millis(200));
            flag.store(true, Ordering::SeqCst);
        });
        run_arcos(
            &mut port,
            &program,
            &arm,
            &options(),
            Log::memory(),
            &stop,
            &mut |_| {},
        )
    });
    assert_eq!(report.fault, Some(Fault::Interrupted));
    let stop = report.stop.unwrap();
    assert_eq!(stop.sent, ["ARM_STOP all", "ARM_POWER 0", "CLOSE"]);
    drop(emu);
}

/// A port that, once `armed`, stops the runner for `pause` inside its next read (or write,
/// for SSC, which never reads), as SIGSTOP and SIGCONT do, and notes when it went on.
struct Pausing<P> {
    inner: P,
    armed: Arc<AtomicBool>,
    pause: std::time::Duration,
    on_read: bool,
    resumed: Arc<std::sync::Mutex<Option<std::time::Instant>>>,
}

impl<P> Pausing<P> {
    fn hold(&mut self) {
        if self.armed.swap(false, Ordering::SeqCst) {
            std::thread::sleep(self.pause);
            *self.resumed.lock().unwrap() = Some(std::time::Instant::now());
        }
    }
}

impl<P: std::io::Read> std::io::Read for Pausing<P> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.on_read {
            self.hold();
        }
        self.inner.read(buf)
    }
}

impl<P: std::io::Write> std::io::Write for Pausing<P> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        if !self.on_read {
            self.hold();
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Arms `flag` once the emulator has received `n` commands that `count` accepts.
fn arm_after(
    emu: &Emulator,
    flag: &AtomicBool,
    n: usize,
    done: &AtomicBool,
    count: impl Fn(&ReceivedCommand) -> bool,
) {
    let until = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !done.load(Ordering::SeqCst) && std::time::Instant::now() < until {
        if emu
            .record()
            .commands
            .iter()
            .filter(|c| count(&c.command))
            .count()
            >= n
        {
            flag.store(true, Ordering::SeqCst);
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// What broke: an SSC run paused (SIGSTOP) and resumed (SIGCONT) sent every position due
/// in the pause at once: the servos jumped from keyframe 3 to 9. Now the program clock is
/// held: measured at the controller, no servo is ever sent farther from its last position
/// than its speed covers in the time between them, and the program still completes.
#[test]
fn a_paused_ssc_run_holds_its_clock_and_never_jumps_a_servo() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Ssc, arm.clone())).unwrap();
    let armed = Arc::new(AtomicBool::new(false));
    let resumed = Arc::new(std::sync::Mutex::new(None));
    let mut port = Pausing {
        inner: executor::link::open(emu.path(), 9600).unwrap(),
        armed: Arc::clone(&armed),
        pause: std::time::Duration::from_millis(1500),
        on_read: false,
        resumed: Arc::clone(&resumed),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let done = AtomicBool::new(false);
    let report = std::thread::scope(|scope| {
        scope.spawn(|| {
            arm_after(&emu, &armed, 40, &done, |c| {
                matches!(c, ReceivedCommand::Ssc(SscCommand::Position { .. }))
            });
        });
        let r = run_ssc(
            &mut port,
            &program,
            &arm,
            &options(),
            Log::memory(),
            &stop,
            &mut |_| {},
        );
        done.store(true, Ordering::SeqCst);
        r
    });
    std::thread::sleep(std::time::Duration::from_millis(150));
    assert!(resumed.lock().unwrap().is_some(), "the pause never came");
    assert!(report.fault.is_none(), "{:?}", report.fault);
    assert_eq!(report.last_reached, Some(program.keyframes.len() - 1));
    let longest = report.holds.iter().map(|h| h.held_s).fold(0.0, f64::max);
    assert!(longest >= 1.4, "{:?}", report.holds);
    assert!(
        report.log.rows().iter().any(|r| r.event == "hold"),
        "no hold row in the log"
    );
    let record = emu.stop();
    // Per servo, consecutive positions as the controller received them: the step is
    // within the servo's speed over the time between them (50 ms of line and scheduling
    // jitter, a tick of rounding).
    for j in 0..6u8 {
        let speed = if j < 5 {
            arm.joints[usize::from(j)].servo.max_speed_ticks_per_s
        } else {
            arm.gripper.servo.max_speed_ticks_per_s
        };
        let mut last: Option<(f64, u8)> = None;
        for c in &record.commands {
            let ReceivedCommand::Ssc(SscCommand::Position { servo, position }) = c.command else {
                continue;
            };
            if servo != j {
                continue;
            }
            if let Some((t, p)) = last {
                let step = f64::from(position.abs_diff(p));
                let allowed = speed * (c.time_s - t + 0.05) + 1.0;
                assert!(
                    step <= allowed,
                    "servo {j}: {p} → {position} in {:.3} s (at most {allowed:.1} ticks)",
                    c.time_s - t
                );
            }
            last = Some((c.time_s, position));
        }
    }
}

/// A paused ARCOS run does not catch up: the first turn of its loop after the pause stops
/// the arm (ARM_STOP all) before any late burst is sent, and says why.
#[test]
fn a_paused_arcos_run_stops_before_sending_a_late_burst() {
    let _shared = shared();
    let arm = Arm::nominal();
    let program = short_program();
    let before = std::time::Instant::now();
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, arm.clone())).unwrap();
    let armed = Arc::new(AtomicBool::new(false));
    let resumed = Arc::new(std::sync::Mutex::new(None));
    let mut port = Pausing {
        inner: executor::link::open(emu.path(), 9600).unwrap(),
        armed: Arc::clone(&armed),
        pause: std::time::Duration::from_millis(1500),
        on_read: true,
        resumed: Arc::clone(&resumed),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let done = AtomicBool::new(false);
    let report = std::thread::scope(|scope| {
        scope.spawn(|| {
            // The first burst of the program is out: the next is due within 1.2 s.
            arm_after(&emu, &armed, 1, &done, |c| {
                matches!(c, ReceivedCommand::Arcos(Command::ArmPos { .. }))
            });
        });
        let r = run_arcos(
            &mut port,
            &program,
            &arm,
            &options(),
            Log::memory(),
            &stop,
            &mut |_| {},
        );
        done.store(true, Ordering::SeqCst);
        r
    });
    std::thread::sleep(std::time::Duration::from_millis(150));
    let resumed = resumed.lock().unwrap().expect("the pause never came");
    assert!(
        matches!(report.fault, Some(Fault::HeldUp { gap_s, .. }) if gap_s >= 1.4),
        "{:?}",
        report.fault
    );
    assert_eq!(report.stop.clone().unwrap().sent, ["ARM_STOP all", "CLOSE"]);
    let record = emu.stop();
    // Nothing of the program arrived after the pause (the emulator's clock started after
    // `before`, so this bound is late by a hair, never early).
    let resumed_s = resumed.duration_since(before).as_secs_f64();
    let late: Vec<_> = program_commands(&record, resumed_s).into_iter().collect();
    assert!(late.is_empty(), "sent after the pause: {late:?}");
    assert!(no_pos_after_stop(&record).is_some(), "no ARM_STOP all");
}
