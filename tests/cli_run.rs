//! `run`, `emulate` and `calibrate` as a user meets them: signals stop the arm through the
//! emulator, a run that cannot start leaves the log as it was, and every number flag is
//! bounded (exit 0, 1 or 2, never a panic or a hang).
//!
//! Waits here only bound from below, or guard against a hang (generously: they end as
//! soon as what they wait for happens).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use arm::Arm;
use executor::arcos::Command as Arcos;
use executor::emulator::{Emulator, EmulatorConfig, Protocol, ReceivedCommand, Record};
use executor::ssc::SscCommand;

use common::{root, run, scratch, stderr};

/// Long enough for any of these commands on a loaded machine; only a hang reaches it.
const HANG_GUARD: Duration = Duration::from_secs(120);

/// Waits for `child` to exit (killing it at the hang guard: a test failure); returns its
/// status, standard output and standard error.
fn finish(mut child: Child, what: &str) -> (ExitStatus, String, String) {
    let until = Instant::now() + HANG_GUARD;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} hung for {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let (mut out, mut err) = (String::new(), String::new());
    if let Some(mut o) = child.stdout.take() {
        o.read_to_string(&mut out).unwrap();
    }
    if let Some(mut e) = child.stderr.take() {
        e.read_to_string(&mut err).unwrap();
    }
    (status, out, err)
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_pioneer-arm"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits (at most the hang guard) until `ready` holds for the emulator's record.
fn wait_for(emu: &Emulator, what: &str, ready: impl Fn(&Record) -> bool) {
    let until = Instant::now() + HANG_GUARD;
    while !ready(&emu.record()) {
        assert!(Instant::now() < until, "the emulator never saw {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name} failed");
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
