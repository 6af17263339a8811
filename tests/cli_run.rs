//! `run`, `emulate` and `calibrate` as a user meets them: signals stop the arm through the
//! emulator, a run that cannot start leaves the log as it was, and every number flag is
//! bounded (exit 0, 1 or 2, never a panic or a hang).
//!
//! Waits here only bound from below, or guard against a hang (generously: they end as
//! soon as what they wait for happens).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

use arm::Arm;
use executor::arcos::Command as Arcos;
use executor::emulator::{Emulator, EmulatorConfig, Protocol, ReceivedCommand, Record};
use executor::ssc::SscCommand;

use common::{HANG_GUARD, finish, root, run, scratch, signal, spawn, stderr};

/// Waits (at most the hang guard) until `ready` holds for the emulator's record.
fn wait_for(emu: &Emulator, what: &str, ready: impl Fn(&Record) -> bool) {
    let until = Instant::now() + HANG_GUARD;
    while !ready(&emu.record()) {
        assert!(Instant::now() < until, "the emulator never saw {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn arcos_commands(record: &Record) -> Vec<Arcos> {
    record
        .commands
        .iter()
        .filter_map(|c| match c.command {
            ReceivedCommand::Arcos(a) => Some(a),
            ReceivedCommand::Ssc(_) => None,
        })
        .collect()
}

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

/// The log's rows with `event` (second column), as text.
fn log_rows(log: &Path, event: &str) -> Vec<String> {
    std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .filter(|l| l.split(',').nth(2) == Some(event))
        .map(str::to_string)
        .collect()
}

/// What broke: SIGTERM and SIGHUP killed an ARCOS run with no ARM_STOP, no power down and
/// no fault row in the log. Now they stop it as Ctrl-C does.
#[test]
fn sigterm_and_sighup_stop_an_arcos_run_as_ctrl_c_does() {
    for sig in ["TERM", "HUP"] {
        let dir = scratch("cli_run", &format!("arcos-{sig}"));
        let log = dir.join("log.csv");
        let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, Arm::nominal())).unwrap();
        let child = spawn(&[
            "run",
            "programs/stacking.csv",
            "--port",
            emu.path(),
            "--log",
            log.to_str().unwrap(),
            "--power-up-wait",
            "0.2",
        ]);
        // The program is running once its first POS arrived.
        wait_for(&emu, "a POS", |r| {
            arcos_commands(r)
                .iter()
                .any(|c| matches!(c, Arcos::ArmPos { .. }))
        });
        signal(&child, sig);
        let (status, out, err) = finish(child, "run");
        assert_eq!(status.code(), Some(1), "SIG{sig}: {out}\n{err}");
        assert!(out.contains("stopped: interrupted"), "SIG{sig}: {out}");
        assert!(
            out.contains("stop: sent ARM_STOP all, ARM_POWER 0, CLOSE"),
            "SIG{sig}: {out}"
        );
        std::thread::sleep(Duration::from_millis(200));
        let got = arcos_commands(&emu.stop());
        let stop = got
            .iter()
            .rposition(|c| *c == Arcos::ArmStop(255))
            .unwrap_or_else(|| panic!("SIG{sig}: no ARM_STOP all: {got:?}"));
        assert_eq!(
            &got[stop..],
            &[Arcos::ArmStop(255), Arcos::ArmPower(false), Arcos::Close],
            "SIG{sig}"
        );
        assert!(
            !got[..stop].contains(&Arcos::ArmPark),
            "SIG{sig}: the program did not run to its end before the signal"
        );
        let faults = log_rows(&log, "fault");
        assert_eq!(faults.len(), 1, "SIG{sig}: {faults:?}");
        assert!(faults[0].contains("interrupted"), "SIG{sig}: {faults:?}");
        let stops = log_rows(&log, "stop");
        assert!(
            stops[0].contains("sent ARM_STOP all, ARM_POWER 0, CLOSE (24 bytes"),
            "SIG{sig}: {stops:?}"
        );
    }
}

/// What broke: SSC runs stopped by a signal sent no servo power off. Now SIGTERM (as
/// Ctrl-C) stops the stream and powers the servos off after the last position, and the
/// run says at its start that SSC cannot see dropped bytes or a silent controller.
#[test]
fn sigterm_powers_the_ssc_servos_off_after_the_last_position() {
    let dir = scratch("cli_run", "ssc-TERM");
    let log = dir.join("log.csv");
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Ssc, Arm::nominal())).unwrap();
    let child = spawn(&[
        "run",
        "programs/stacking.csv",
        "--protocol",
        "ssc",
        "--port",
        emu.path(),
        "--log",
        log.to_str().unwrap(),
    ]);
    wait_for(&emu, "20 positions", |r| {
        ssc_commands(r)
            .iter()
            .filter(|c| matches!(c, SscCommand::Position { .. }))
            .count()
            >= 20
    });
    signal(&child, "TERM");
    let (status, out, err) = finish(child, "run");
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(
        out.lines()
            .next()
            .unwrap_or("")
            .starts_with("SSC has no read-back"),
        "{out}"
    );
    assert!(
        out.contains("stop: sent servo power off (255 12 0)"),
        "{out}"
    );
    std::thread::sleep(Duration::from_millis(200));
    let got = ssc_commands(&emu.stop());
    assert_eq!(got.first(), Some(&SscCommand::Power(true)));
    assert_eq!(got.last(), Some(&SscCommand::Power(false)), "{got:?}");
    let faults = log_rows(&log, "fault");
    assert!(
        faults.len() == 1 && faults[0].contains("interrupted"),
        "{faults:?}"
    );
    assert!(log_rows(&log, "stop")[0].contains("sent servo power off"));
}

/// What broke: `run --log existing.csv --port /nonexistent` truncated the log (and created
/// its directories) before the port failed.
#[test]
fn a_run_that_cannot_open_its_port_leaves_the_log_as_it_was() {
    let dir = scratch("cli_run", "log-untouched");
    let existing = dir.join("execution-log.csv");
    let before = "wall_s,program_s,event\n1.000,0.000,done\n";
    std::fs::write(&existing, before).unwrap();
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--log",
        existing.to_str().unwrap(),
        "--port",
        "/nonexistent/tty",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/nonexistent/tty"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), before);
    // A log in directories that do not exist yet: none is created.
    let fresh = dir.join("new").join("deeper").join("log.csv");
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--log",
        fresh.to_str().unwrap(),
        "--port",
        "/nonexistent/tty",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("new").exists(), "a directory was created");
    // A log that is the program itself is refused before the port is touched.
    let program = dir.join("program.csv");
    std::fs::copy(root().join("programs/stacking.csv"), &program).unwrap();
    let text = std::fs::read(&program).unwrap();
    let o = run(&[
        "run",
        program.to_str().unwrap(),
        "--log",
        program.to_str().unwrap(),
        "--port",
        "/nonexistent/tty",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--log"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&program).unwrap(), text);
}

/// What broke: `run --power-up-wait 1e19` panicked after ARM_POWER 1, leaving the arm
/// powered with no stop and no fault row. Now it is refused, naming the flag, before a
/// byte is sent.
#[test]
fn a_power_up_wait_beyond_a_minute_is_refused_before_a_byte_is_sent() {
    let dir = scratch("cli_run", "power-up-wait");
    let log = dir.join("log.csv");
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, Arm::nominal())).unwrap();
    for wait in ["1e19", "61", "inf", "NaN", "-1"] {
        let o = run(&[
            "run",
            "programs/stacking.csv",
            "--port",
            emu.path(),
            "--log",
            log.to_str().unwrap(),
            &format!("--power-up-wait={wait}"),
        ]);
        assert_eq!(o.status.code(), Some(2), "{wait}: {}", stderr(&o));
        assert!(stderr(&o).contains("--power-up-wait"), "{}", stderr(&o));
        assert!(stderr(&o).contains("[0, 60]"), "{}", stderr(&o));
    }
    std::thread::sleep(Duration::from_millis(100));
    assert!(emu.stop().commands.is_empty());
    assert!(!log.exists());
}

/// What broke: `emulate --seconds inf` (or 1e20) panicked converting the time, and bad
/// fault times were reported by internal field names (`stop_answering_after_s`).
#[test]
fn emulator_times_are_bounded_and_named_by_their_flags() {
    for (flag, value) in [
        ("--seconds", "inf"),
        ("--seconds", "1e20"),
        ("--stop-answering-after", "inf"),
        ("--disconnect-after", "-1"),
        ("--drop-rate", "NaN"),
        ("--reply-delay-ms", "1000000"),
        ("--baud", "0"),
    ] {
        let mut args = vec!["emulate".to_string(), format!("{flag}={value}")];
        if flag != "--seconds" {
            // Ends the emulator at once if the value were accepted.
            args.push("--seconds=0".to_string());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(flag), "{flag} {value}: {e}");
        assert!(
            !e.contains('_'),
            "{flag} {value} names an internal field: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
    // The largest time accepted runs (and here ends at once with --seconds 0).
    let o = run(&["emulate", "--stop-answering-after=1e6", "--seconds=0"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Every number flag of `run`, `emulate` and `calibrate` with the values that break
/// conversions: each run exits 0, 1 or 2 within the hang guard, and never panics.
#[test]
fn every_number_flag_survives_extreme_values() {
    const VALUES: [&str; 8] = ["NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "-0", "0"];
    let mut cases: Vec<Vec<String>> = Vec::new();
    let owned = |v: &[&str]| v.iter().map(|s| (*s).to_string()).collect::<Vec<_>>();
    for value in VALUES {
        for flag in ["--baud", "--power-up-wait"] {
            for port in [vec!["--dry-run"], vec!["--port", "/nonexistent/tty"]] {
                let mut c = owned(&["run", "programs/stacking.csv", &format!("{flag}={value}")]);
                c.extend(owned(&port));
                cases.push(c);
            }
        }
        for flag in [
            "--baud",
            "--seconds",
            "--drop-rate",
            "--corrupt-rate",
            "--reply-delay-ms",
            "--stop-answering-after",
            "--disconnect-after",
            "--seed",
        ] {
            for protocol in ["arcos", "ssc"] {
                let mut c = owned(&["emulate", "--protocol", protocol]);
                c.push(format!("{flag}={value}"));
                if flag != "--seconds" {
                    // Ends the emulator at once when the value is accepted.
                    c.push("--seconds=0".to_string());
                }
                cases.push(c);
            }
        }
        cases.push(owned(&[
            "calibrate",
            "--port",
            "/nonexistent/tty",
            &format!("--baud={value}"),
        ]));
    }
    // A few at a time: the machine is shared.
    for batch in cases.chunks(8) {
        let children: Vec<(String, Child)> = batch
            .iter()
            .map(|c| {
                let args: Vec<&str> = c.iter().map(String::as_str).collect();
                (c.join(" "), spawn(&args))
            })
            .collect();
        for (what, child) in children {
            let (status, out, err) = finish(child, &what);
            let code = status.code();
            assert!(
                matches!(code, Some(0..=2)),
                "{what}: exit {code:?}\n{out}\n{err}"
            );
            assert!(!err.contains("panicked"), "{what}: {err}");
        }
    }
}

/// Positions per servo as the SSC controller received them: every step within the
/// servo's speed over the time since that servo's last position (50 ms of line and
/// scheduling jitter, a tick of rounding). The first violation, if any.
fn ssc_jump(record: &Record, arm: &Arm) -> Option<String> {
    let mut last: [Option<(f64, u8)>; 6] = [None; 6];
    for c in &record.commands {
        let ReceivedCommand::Ssc(SscCommand::Position { servo, position }) = c.command else {
            continue;
        };
        let j = usize::from(servo);
        if j >= 6 {
            continue;
        }
        let speed = if j < 5 {
            arm.joints[j].servo.max_speed_ticks_per_s
        } else {
            arm.gripper.servo.max_speed_ticks_per_s
        };
        if let Some((t, p)) = last[j] {
            let allowed = speed * (c.time_s - t + 0.05) + 1.0;
            if f64::from(position.abs_diff(p)) > allowed {
                return Some(format!(
                    "servo {j}: {p} → {position} in {:.3} s at {:.3} s",
                    c.time_s - t,
                    c.time_s
                ));
            }
        }
        last[j] = Some((c.time_s, position));
    }
    None
}

fn positions(r: &Record) -> usize {
    ssc_commands(r)
        .iter()
        .filter(|c| matches!(c, SscCommand::Position { .. }))
        .count()
}

/// What broke: `run --protocol ssc`, stopped with SIGSTOP and resumed with SIGCONT, sent
/// every position due in the pause at once: 48 ticks of base and 142 of gripper in one
/// go, skipping the close and the lift. Now the program clock is held: no servo is sent
/// farther than its speed allows, and the run says how long it was held.
#[test]
fn sigstop_and_sigcont_hold_an_ssc_run_without_a_jump() {
    let dir = scratch("cli_run", "ssc-STOP");
    let log = dir.join("log.csv");
    let arm = Arm::nominal();
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Ssc, arm.clone())).unwrap();
    let child = spawn(&[
        "run",
        "programs/stacking.csv",
        "--protocol",
        "ssc",
        "--port",
        emu.path(),
        "--log",
        log.to_str().unwrap(),
    ]);
    wait_for(&emu, "60 positions", |r| positions(r) >= 60);
    signal(&child, "STOP");
    std::thread::sleep(Duration::from_millis(1500));
    let before = positions(&emu.record());
    signal(&child, "CONT");
    wait_for(&emu, "60 positions after the pause", |r| {
        positions(r) >= before + 60
    });
    signal(&child, "TERM");
    let (status, out, err) = finish(child, "run");
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("the stream was held up "), "{out}\n{err}");
    std::thread::sleep(Duration::from_millis(200));
    let record = emu.stop();
    assert_eq!(ssc_jump(&record, &arm), None);
    // The pause is one hold of about its length (a busy machine may add short ones).
    let held: Vec<f64> = log_rows(&log, "hold")
        .iter()
        .filter_map(|r| {
            let rest = r.split("the stream was held up ").nth(1)?;
            rest.split(' ').next()?.parse().ok()
        })
        .collect();
    assert!(held.iter().any(|&s| s >= 1.4), "{held:?}");
}

/// An ARCOS run stopped with SIGSTOP and resumed does not catch up either: it stops the
/// arm at once, naming the pause.
#[test]
fn sigstop_and_sigcont_stop_an_arcos_run() {
    let dir = scratch("cli_run", "arcos-STOP");
    let log = dir.join("log.csv");
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, Arm::nominal())).unwrap();
    let child = spawn(&[
        "run",
        "programs/stacking.csv",
        "--port",
        emu.path(),
        "--log",
        log.to_str().unwrap(),
        "--power-up-wait",
        "0.2",
    ]);
    wait_for(&emu, "a POS", |r| {
        arcos_commands(r)
            .iter()
            .any(|c| matches!(c, Arcos::ArmPos { .. }))
    });
    signal(&child, "STOP");
    std::thread::sleep(Duration::from_millis(1500));
    let sent_before = arcos_commands(&emu.record()).len();
    signal(&child, "CONT");
    let (status, out, err) = finish(child, "run");
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("stopped: the run was held up for"), "{out}");
    std::thread::sleep(Duration::from_millis(200));
    let got = arcos_commands(&emu.stop());
    // After the pause: the stop, and nothing of the program.
    assert_eq!(
        &got[sent_before..],
        &[Arcos::ArmStop(255), Arcos::Close],
        "{got:?}"
    );
    assert!(log_rows(&log, "fault")[0].contains("held up"));
}

/// What broke: `--arm flipped.toml run programs/stacking.csv` ran a program planned for
/// another description without a word. Now it is refused before the port is opened
/// (exit 2), naming both descriptions and the value that differs; `--allow-other-arm`
/// runs it with a warning.
#[test]
fn a_program_for_another_arm_is_refused_naming_what_changed() {
    let dir = scratch("cli_run", "other-arm");
    let nominal = String::from_utf8(run(&["describe"]).stdout).unwrap();
    let flipped = nominal
        .replacen("sign = -1", "sign = 1", 1)
        .replace("name = \"Pioneer Arm (nominal)\"", "name = \"flipped\"");
    let arm = dir.join("flipped.toml");
    std::fs::write(&arm, flipped).unwrap();
    let log = dir.join("log.csv");
    let args = [
        "--arm",
        arm.to_str().unwrap(),
        "run",
        "programs/stacking.csv",
        "--port",
        "/nonexistent/port",
        "--log",
        log.to_str().unwrap(),
    ];
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    for part in [
        "programs/stacking.csv was written for the arm description \"Pioneer Arm (nominal)\"",
        "not \"flipped\"",
        "1 value(s) differ: servo.base.sign -1 → 1",
        "--allow-other-arm",
    ] {
        assert!(err.contains(part), "{part:?} missing from {err}");
    }
    assert!(!log.exists(), "nothing may be written");
    // Overridden: the run goes on to the port (which does not exist: exit 2 naming it).
    let mut allowed = args.to_vec();
    allowed.push("--allow-other-arm");
    let o = run(&allowed);
    let err = stderr(&o);
    assert!(
        err.contains("running it as it is (--allow-other-arm)"),
        "{err}"
    );
    assert!(err.contains("/nonexistent/port"), "{err}");
    // The description the program was planned for runs it without a word.
    let o = run(&["run", "programs/stacking.csv", "--dry-run"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// What broke: at 1200 baud the ARCOS schedule asked joints for 1 ms per tick (1000
/// ticks/s) and oversubscribed the line. Now a program the line cannot carry, even
/// slowed, is refused before the port is touched, with the numbers and the slowest baud
/// that runs it.
#[test]
fn a_line_too_slow_for_the_program_is_refused_with_the_numbers() {
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--baud",
        "1200",
        "--port",
        "/nonexistent/port",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    for part in [
        "--baud: at 1200 baud the program cannot run",
        "the line 57 % used",
        "ms late",
        "--baud 4800 runs it as written",
    ] {
        assert!(err.contains(part), "{part:?} missing from {err}");
    }
    assert!(!err.contains("/nonexistent/port"), "{err}");
}

/// A program the line carries only slowed runs slowed, and `run` says so first.
#[test]
fn a_program_the_line_carries_only_slowed_runs_slowed_and_says_so() {
    let dir = scratch("cli_run", "slowed");
    let program = dir.join("fast.csv");
    std::fs::write(
        &program,
        "# pioneer-arm program v1\n\
         time_s,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,label\n\
         0.000,77,77,77,77,77,77,start\n\
         1.000,177,177,177,177,177,177,there\n\
         # end of program\n",
    )
    .unwrap();
    let p = program.to_str().unwrap();
    let o = run(&["run", p, "--dry-run", "--baud", "2400"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let mut lines = out.lines();
    let first = lines.next().unwrap_or_default();
    assert!(
        first.starts_with(
            "at 2400 baud the program runs 1.34× slower than written, 1.340 s instead of 1.000 s"
        ),
        "{out}"
    );
    assert!(
        lines
            .next()
            .unwrap_or_default()
            .starts_with("dry run: 2 keyframes, 1.340 s")
    );
    // The default line runs it as written, without a word about it.
    let o = run(&["run", p, "--dry-run"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("dry run: 2 keyframes, 1.000 s"));
}

/// What broke: `run --port /dev/pts/N -o /dev/pts/N` took the serial port for its log.
/// Now a log that is the port, or any existing file that is not a regular file, is
/// refused before a byte is sent.
#[test]
fn the_log_is_never_the_serial_port_nor_a_device() {
    let emu = Emulator::start(EmulatorConfig::new(Protocol::Arcos, Arm::nominal())).unwrap();
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--port",
        emu.path(),
        "-o",
        emu.path(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(emu.path()) && err.contains("not a regular file"),
        "{err}"
    );
    std::thread::sleep(Duration::from_millis(100));
    let record = emu.stop();
    assert!(record.commands.is_empty(), "{:?}", record.commands);
}

#[test]
fn a_resume_label_of_several_keyframes_is_refused_listing_them() {
    // Both lifts of the red block share their label: the port is never opened.
    let dir = scratch("cli_run", "resume-shared-label");
    let log = dir.join("log.csv");
    let port = dir.join("no-such-port");
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--port",
        port.to_str().unwrap(),
        "--resume-from",
        "red: lift [line]",
        "-o",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--resume-from"), "{e}");
    assert!(
        e.contains("keyframes are labelled \"red: lift [line]\""),
        "{e}"
    );
    assert!(e.contains(" s), "), "{e}");
    assert!(e.contains("give the keyframe number"), "{e}");
    assert!(!log.exists());
}
