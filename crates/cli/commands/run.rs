//! `pioneer-arm run program.csv --port PATH`: replay a program on the arm.

use std::io::Write;
use std::path::{Path, PathBuf};

use arm::Arm;
use executor::arcos::StatusLayout;
use executor::log::Log;
use executor::run::{Progress, RunOptions, run_arcos, run_ssc};
use executor::schedule::{self, Schedule};
use program::Program;

use crate::Outcome;
use crate::args::{LayoutArg, ProtocolArg, RunArgs};
use crate::error::CliError;

/// The keyframe of `--resume-from`: a label (first match) or a keyframe number.
fn resume_index(program: &Program, spec: &str) -> Result<usize, CliError> {
    if let Some(i) = program.keyframes.iter().position(|k| k.label == spec) {
        return Ok(i);
    }
    match spec.parse::<usize>() {
        Ok(i) if i < program.keyframes.len() => Ok(i),
        Ok(i) => Err(CliError::BadArgument {
            flag: "--resume-from",
            reason: format!(
                "keyframe {i} does not exist (the program has {})",
                program.keyframes.len()
            ),
        }),
        Err(_) => Err(CliError::BadArgument {
            flag: "--resume-from",
            reason: format!("no keyframe is labelled {spec:?}, and it is not a keyframe number"),
        }),
    }
}

fn default_log(program: &Path) -> PathBuf {
    let stem = program.file_stem().map_or_else(
        || "program".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    PathBuf::from("reports")
        .join(stem)
        .join("execution-log.csv")
}

/// The line an SSC run starts with.
pub(crate) const SSC_NO_READ_BACK: &str = "SSC has no read-back: dropped bytes, a silent or \
unplugged controller and servos that do not follow go undetected; only failed writes and \
interrupts stop this run (each then sends servo power off, 255 12 0)";

/// Refuses a log that would overwrite the program, that is a directory, or that lies under
/// a regular file: checked before the port is opened.
fn refuse_log_path(log: &Path, program: &Path) -> Result<(), CliError> {
    let same = match (std::fs::canonicalize(log), std::fs::canonicalize(program)) {
        (Ok(l), Ok(p)) => l == p,
        _ => false,
    };
    if same {
        return Err(CliError::BadArgument {
            flag: "--log",
            reason: format!("{} is the program itself", log.display()),
        });
    }
    if log.is_dir() {
        return Err(CliError::BadArgument {
            flag: "--log",
            reason: format!("{} is a directory", log.display()),
        });
    }
    // A log under a regular file can never be made: refused before any byte is sent.
    output::check_destination(log)?;
    Ok(())
}

/// The one place `run` writes a file: its log, created (with its directory) once the port
/// is open, and flushed row by row as the run goes (a record of what the arm did, so it is
/// not staged).
fn open_log(path: &Path) -> Result<Log, CliError> {
    let write_error = |source| CliError::WriteOutput {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(write_error)?;
    }
    Log::to_file(path).map_err(write_error)
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn dry_run(
    program: &Program,
    schedule: &Schedule,
    from: usize,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    writeln!(
        out,
        "dry run: {} keyframes, {:.3} s; {} bursts, {} bytes, {:.1} % of the {}-baud line",
        program.keyframes.len(),
        program.duration_s(),
        schedule.steps.len(),
        schedule.bytes(),
        100.0 * schedule.line_utilisation(),
        schedule.baud
    )?;
    for st in schedule.from_keyframe(from) {
        let what: Vec<String> = if st.commands.is_empty() {
            st.ssc
                .iter()
                .map(|(s, p)| format!("servo {s} → {p}"))
                .collect()
        } else {
            st.commands.iter().map(ToString::to_string).collect()
        };
        writeln!(
            out,
            "{:9.3} s  → keyframe {:3}  {}\n             {}",
            st.at_s,
            st.keyframe,
            what.join(", "),
            hex(&st.bytes)
        )?;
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
    let program = Program::read(&a.program, arm)?;
    let from = match &a.resume_from {
        Some(spec) => resume_index(&program, spec)?,
        None => 0,
    };
    // --baud and --power-up-wait are bounded as they are parsed (args.rs).
    let opts = RunOptions {
        baud: a.baud,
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
    let schedule = match a.protocol {
        ProtocolArg::Arcos => schedule::arcos(&program, a.baud),
        ProtocolArg::Ssc => schedule::ssc(&program, a.baud, opts.ssc_rate_hz),
    };
    if a.dry_run {
        dry_run(&program, &schedule, from, out)?;
        return Ok(Outcome::Success);
    }
    let port_path = a.port.clone().unwrap_or_default();
    let log_path = a.log.clone().unwrap_or_else(|| default_log(&a.program));
    refuse_log_path(&log_path, &a.program)?;
    // From here Ctrl-C, SIGTERM and SIGHUP raise this flag: the arm is stopped in order.
    let stop = crate::interrupt::stop_flag();
    // The port first: a run that cannot start leaves an existing log as it was and creates
    // no directory.
    let mut port = executor::link::open(&port_path, a.baud).map_err(|e| CliError::Port {
        port: port_path.clone(),
        reason: e.to_string(),
    })?;
    let log = open_log(&log_path)?;
    if a.protocol == ProtocolArg::Ssc {
        if json {
            // Standard output stays one JSON document (it has "read_back": false).
            eprintln!("{SSC_NO_READ_BACK}");
        } else {
            writeln!(out, "{SSC_NO_READ_BACK}")?;
            out.flush()?;
        }
    }
    let bar = crate::progress::keyframes(program.keyframes.len() as u64);
    bar.set_message(crate::progress::keyframe_message(
        0.0,
        program.duration_s(),
        program.keyframes.first().map_or("", |k| k.label.as_str()),
    ));
    let mut progress = |p: Progress| {
        bar.set_position(p.reached as u64);
        // The keyframe the arm is heading to (the last one once it is there).
        let next = p.reached.min(program.keyframes.len().saturating_sub(1));
        let label = program.keyframes.get(next).map_or("", |k| k.label.as_str());
        bar.set_message(crate::progress::keyframe_message(
            p.program_s,
            p.duration_s,
            label,
        ));
    };
    let report = match a.protocol {
        ProtocolArg::Arcos => run_arcos(&mut port, &program, arm, &opts, log, &stop, &mut progress),
        ProtocolArg::Ssc => run_ssc(&mut port, &program, arm, &opts, log, &stop, &mut progress),
    };
    // Full only when every keyframe was reached; a stopped run keeps where it stopped.
    if report.fault.is_none() {
        crate::progress::finish(&bar);
    } else {
        crate::progress::abandon(&bar);
    }
    let k = &program.keyframes;
    if json {
        let doc = serde_json::json!({
            "program": a.program.display().to_string(),
            "log": log_path.display().to_string(),
            "reached": report.reached.iter().map(|(i, due, at)| serde_json::json!({"keyframe": i, "due_s": due, "at_s": at})).collect::<Vec<_>>(),
            "max_timing_error_s": report.max_timing_error_s(),
            "bytes_sent": report.bytes_sent,
            "fault": report.fault.as_ref().map(ToString::to_string),
            "stop": report.stop.as_ref().map(ToString::to_string),
            "last_reached": report.last_reached,
            "read_back": a.protocol == ProtocolArg::Arcos,
            "written": crate::outputs::written_json(std::slice::from_ref(&log_path)),
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "reached {} of {} keyframes; largest timing error {:.1} ms; {} bytes sent",
            report.reached.len(),
            k.len(),
            report.max_timing_error_s() * 1e3,
            report.bytes_sent
        )?;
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
        crate::outputs::print_written(out, std::slice::from_ref(&log_path))?;
    }
    Ok(if report.fault.is_some() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}
