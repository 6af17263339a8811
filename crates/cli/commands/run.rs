//! `pioneer-arm run program.csv --port PATH`: replay a program on the arm.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use executor::arcos::StatusLayout;
use executor::log::Log;
use executor::run::{Progress, Protocol, RunOptions, run_arcos, run_ssc};
use executor::schedule;

use crate::Outcome;
use crate::args::{LayoutArg, ProtocolArg, RunArgs};
use crate::error::CliError;

/// The log without `-o`: `reports/<program stem>/execution-log.csv`.
pub(crate) fn default_log(program: &Path) -> Result<PathBuf, CliError> {
    let name = super::stem(program, "program");
    let dir = crate::outputs::reports_dir(Path::new(""), &name, program, "-o")?;
    Ok(dir.join("execution-log.csv"))
}

/// The path to write the log at, checked before the port is opened: not one of the
/// run's inputs (the program, the arm description, the port itself, through any path or
/// link), a regular file or a new one (not a directory, a terminal or a device), and not
/// under a regular file. Resolved as the system resolves it.
pub(crate) fn log_destination(log: &Path) -> Result<PathBuf, CliError> {
    let label = crate::outputs::label("the execution log", "-o/--log", log);
    crate::outputs::Outputs::new().check_file(log, &label)
}

/// The Pioneer's protocol named by `--protocol`: the Feetech bus is a chain arm's.
pub(crate) fn pioneer_protocol(p: ProtocolArg) -> Result<Protocol, CliError> {
    match p {
        ProtocolArg::Arcos => Ok(Protocol::Arcos),
        ProtocolArg::Ssc => Ok(Protocol::Ssc),
        ProtocolArg::Feetech => Err(CliError::BadArgument {
            flag: "--protocol",
            reason: "the Pioneer Arm's RC servos are not on a Feetech bus: feetech runs a \
                     chain arm's description (--arm programs/arms/so101.toml)"
                .to_string(),
        }),
    }
}

/// The Feetech bus's own flags, refused for the Pioneer's protocols.
fn refuse_bus_flags(a: &RunArgs) -> Result<(), CliError> {
    for (given, flag) in [
        (a.park, "--park"),
        (a.torque_off_at_end, "--torque-off-at-end"),
        (a.read_back.is_some(), "--read-back"),
    ] {
        if given {
            return Err(CliError::BadArgument {
                flag,
                reason: "is for a chain arm's Feetech bus (--protocol feetech); ARCOS parks \
                         at the end unless --no-park, SSC holds the last keyframe"
                    .to_string(),
            });
        }
    }
    Ok(())
}

pub(crate) fn run(
    arm: &Arm,
    a: &RunArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    // Everything is checked before the port is touched: an invalid program sends nothing.
    let (program, from) = runnable(arm, a)?;
    // --power-up-wait is bounded as it is parsed (args.rs), --baud by its protocol.
    let protocol = pioneer_protocol(a.protocol)?;
    refuse_bus_flags(a)?;
    let baud = a.protocol.baud(a.baud)?;
    let opts = RunOptions {
        baud,
        layout: match a.layout {
            LayoutArg::Aria => StatusLayout::Aria,
            LayoutArg::Manual => StatusLayout::Manual,
        },
        power_up_wait_s: a.power_up_wait,
        resume_from: a.resume_from.as_ref().map(|_| from),
        park_at_end: !a.no_park,
        ..RunOptions::default()
    };
    opts.validate().map_err(CliError::Arm)?;
    // ARCOS at a slow line: the program slowed to what the line and the servos carry
    // (said before anything is sent), or refused. SSC's stream fits the line; where a
    // one-tick step finds no room on it, that is said.
    let (schedule, slowing, running) = match protocol {
        Protocol::Arcos => {
            let fitted =
                schedule::arcos_fitted(&program, arm, baud).map_err(|e| CliError::BadArgument {
                    flag: "--baud",
                    reason: e.to_string(),
                })?;
            let slowing = fitted.describe(baud);
            (fitted.schedule, slowing, fitted.program)
        }
        Protocol::Ssc => {
            let schedule = schedule::ssc(&program, baud, opts.ssc_rate_hz);
            let words = schedule.unsent_words();
            (schedule, words, program.clone())
        }
    };
    if let Some(words) = &slowing {
        if json {
            eprintln!("{words}");
        } else {
            writeln!(out, "{words}")?;
        }
    }
    if a.dry_run {
        write!(out, "{}", schedule.listing(&running, from))?;
        return Ok(Outcome::Success);
    }
    let port_path = a.port.clone().unwrap_or_default();
    // The port is read and written: no log may be it.
    crate::outputs::note_input(Path::new(&port_path));
    let log_path = match &a.log {
        Some(p) => p.clone(),
        None => default_log(&a.program)?,
    };
    let resolved = log_destination(&log_path)?;
    let log_path = output::shown(&log_path, &resolved);
    // From here Ctrl-C, SIGTERM and SIGHUP raise this flag: the arm is stopped in order.
    let stop = crate::interrupt::stop_flag();
    // The port first: a run that cannot start leaves an existing log as it was and creates
    // no directory.
    let mut port = executor::link::open(&port_path, baud).map_err(|e| CliError::Port {
        port: port_path.clone(),
        reason: e.to_string(),
    })?;
    // The one place `run` writes a file: its log, created (with its directory) once the
    // port is open, and flushed row by row as the run goes (a record of what the arm did,
    // so it is not staged).
    let log = Log::create(&resolved).map_err(|source| CliError::WriteOutput {
        path: log_path.clone(),
        source,
    })?;
    if protocol == Protocol::Ssc {
        if json {
            // Standard output stays one JSON document (it has "read_back": false).
            eprintln!("{}", executor::ssc::NO_READ_BACK);
        } else {
            writeln!(out, "{}", executor::ssc::NO_READ_BACK)?;
            out.flush()?;
        }
    }
    let bar = keyframe_bar(&program, running.duration_s());
    let mut progress = |p: Progress| show_progress(&bar, &program, p);
    let report = match protocol {
        Protocol::Arcos => run_arcos(&mut port, &program, arm, &opts, log, &stop, &mut progress),
        Protocol::Ssc => run_ssc(&mut port, &program, arm, &opts, log, &stop, &mut progress),
    };
    print_report(
        out,
        json,
        &report,
        &bar,
        &program,
        &a.program,
        std::slice::from_ref(&log_path),
        protocol == Protocol::Arcos,
    )?;
    Ok(if report.fault.is_some() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}

/// The program `run` is given, read and checked against `arm` (a program recorded for
/// another description refused unless `--allow-other-arm`), and the keyframe it starts
/// at (`--resume-from`), for any arm.
pub(crate) fn runnable<A: program::ProgramArm>(
    arm: &A,
    a: &RunArgs,
) -> Result<(program::Program<A::Tick>, usize), CliError> {
    let program = super::read_program(&a.program, arm)?;
    // A program planned for another description moves this arm elsewhere.
    if let Some(other) = program.written_for_other(arm) {
        let what = format!("{} was {other}", a.program.display());
        if !a.allow_other_arm {
            return Err(CliError::OtherArm(what));
        }
        eprintln!("warning: {what}; running it as it is (--allow-other-arm)");
    }
    let from = match &a.resume_from {
        Some(spec) => program
            .keyframe_index(spec)
            .map_err(|e| CliError::BadArgument {
                flag: "--resume-from",
                reason: e.to_string(),
            })?,
        None => 0,
    };
    Ok((program, from))
}

/// A run's progress bar, at its first keyframe.
pub(crate) fn keyframe_bar<T: program::Tick>(
    program: &program::Program<T>,
    duration_s: f64,
) -> indicatif::ProgressBar {
    let bar = crate::progress::keyframes(program.keyframes.len() as u64);
    bar.set_message(crate::progress::keyframe_message(
        0.0,
        duration_s,
        program.keyframes.first().map_or("", |k| k.label.as_str()),
    ));
    bar
}

/// Moves a run's progress bar to `p`, naming the keyframe the arm is heading to (the
/// last one once it is there).
pub(crate) fn show_progress<T: program::Tick>(
    bar: &indicatif::ProgressBar,
    program: &program::Program<T>,
    p: Progress,
) {
    bar.set_position(p.reached as u64);
    let next = p.reached.min(program.keyframes.len().saturating_sub(1));
    let label = program.keyframes.get(next).map_or("", |k| k.label.as_str());
    bar.set_message(crate::progress::keyframe_message(
        p.program_s,
        p.duration_s,
        label,
    ));
}

/// Ends the progress bar and prints what a run did (`--json`: one document), for any
/// protocol.
#[allow(clippy::too_many_arguments)] // the report and what it is about, once each
pub(crate) fn print_report<T: program::Tick>(
    out: &mut dyn Write,
    json: bool,
    report: &executor::run::RunReport,
    bar: &indicatif::ProgressBar,
    program: &program::Program<T>,
    program_path: &Path,
    written: &[PathBuf],
    read_back: bool,
) -> Result<(), CliError> {
    let log_path = written.first().map_or(Path::new(""), PathBuf::as_path);
    // Full only when every keyframe was reached; a stopped run keeps where it stopped.
    if report.fault.is_none() {
        crate::progress::finish(bar);
    } else {
        crate::progress::abandon(bar);
    }
    let k = &program.keyframes;
    if json {
        let mut doc = report.to_json();
        doc["program"] = serde_json::json!(program_path.display().to_string());
        doc["log"] = serde_json::json!(log_path.display().to_string());
        doc["read_back"] = serde_json::json!(read_back);
        doc["written"] = crate::outputs::written_json(written);
        super::print_json(out, &doc)?;
    } else {
        writeln!(
            out,
            "reached {} of {} keyframes; largest timing error {:.1} ms; {} bytes sent",
            report.reached.len(),
            k.len(),
            report.max_timing_error_s() * 1e3,
            report.bytes_sent
        )?;
        if let Some(h) = report.holds_summary() {
            writeln!(out, "{h}")?;
        }
        if report.retries > 0 {
            writeln!(
                out,
                "{} bus transaction(s) needed a second attempt (a packet lost or garbled)",
                report.retries
            )?;
        }
        if let Some(f) = &report.fault {
            writeln!(out, "stopped: {f}")?;
            if let Some(s) = &report.stop {
                writeln!(out, "stop: {s}")?;
            }
            match report.last_reached {
                Some(i) => writeln!(
                    out,
                    "resume with: --resume-from {i}   (last keyframe reached: {:?})",
                    k[i].label
                )?,
                None => writeln!(out, "nothing was reached; run again from the start")?,
            }
        }
        crate::outputs::print_written(out, written)?;
    }
    Ok(())
}
