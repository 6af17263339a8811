//! A chain arm's Feetech bus: `run`, `emulate` and `calibrate --port` with
//! `--protocol feetech`.

use std::io::Write;
use std::path::Path;
use std::time::Duration;

use arm::SERVO_COUNT;
use arm::chain::{ChainArm, TurnServo};
use executor::emulator::feetech::{BusFaults, FeetechConfig, FeetechEmulator};
use executor::feetech::bus::Bus;
use executor::feetech::registers as reg;
use executor::feetech::run::{EndAction, FeetechOptions, run_feetech};
use executor::log::Log;
use executor::run::Progress;
use program::ProgramArm;

use crate::Outcome;
use crate::args::{CalibrateArgs, EmulateArgs, ProtocolArg, RunArgs};
use crate::error::CliError;

/// `--protocol` for a chain arm: only its bus.
fn require_feetech(p: ProtocolArg) -> Result<(), CliError> {
    if p == ProtocolArg::Feetech {
        return Ok(());
    }
    Err(CliError::BadArgument {
        flag: "--protocol",
        reason: "a chain arm's bus servos take ticks up to 4095 on their own bus: use \
                 --protocol feetech (ARCOS and SSC carry a position in one byte, 0..255)"
            .to_string(),
    })
}

/// The six servos' joint names, as the log's columns.
fn names(arm: &ChainArm) -> [String; SERVO_COUNT] {
    arm.servo_columns().map(|c| c.name)
}

/// `run --protocol feetech`.
pub(crate) fn run(
    arm: &ChainArm,
    a: &RunArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    require_feetech(a.protocol)?;
    if a.no_park {
        return Err(CliError::BadArgument {
            flag: "--no-park",
            reason: "is ARCOS's: on the Feetech bus the arm is held where the program ends \
                     unless --park or --torque-off-at-end"
                .to_string(),
        });
    }
    let baud = a.protocol.baud(a.baud)?;
    // Everything is checked before the port is touched: an invalid program sends nothing.
    let (program, from) = super::run::runnable(arm, a)?;
    let faults = program.validate(arm);
    if let Some(f) = faults.first() {
        return Err(CliError::Arm(format!(
            "{}: {f} ({} fault(s)); nothing was sent",
            a.program.display(),
            faults.len()
        )));
    }
    let opts = FeetechOptions {
        baud,
        resume_from: a.resume_from.as_ref().map(|_| from),
        tolerance_ticks: a.tolerance,
        end: match (a.park, a.torque_off_at_end) {
            (true, _) => EndAction::Park,
            (false, true) => EndAction::TorqueOff,
            (false, false) => EndAction::Hold,
        },
        ..FeetechOptions::default()
    };
    opts.validate().map_err(CliError::Arm)?;
    let template = match &a.read_back {
        Some(p) => Some(super::read_back::Template::read(p, arm, &program)?),
        None => None,
    };
    if a.dry_run {
        write!(out, "{}", dry_run(arm, &program, &opts, from))?;
        return Ok(Outcome::Success);
    }
    let port_path = a.port.clone().unwrap_or_default();
    crate::outputs::note_input(Path::new(&port_path));
    let log_path = match &a.log {
        Some(p) => p.clone(),
        None => super::run::default_log(&a.program)?,
    };
    let resolved = super::run::log_destination(&log_path)?;
    let log_path = output::shown(&log_path, &resolved);
    // The read-back goes beside its template (which stays as it was): checked now,
    // written once the run is over.
    let mut outputs = crate::outputs::Outputs::new();
    let read_back_path = template.as_ref().map(|t| t.read_back_path());
    if let Some(p) = &read_back_path {
        let label = crate::outputs::label("the measurements read back", "--read-back", p);
        let dest = outputs.check_file(p, &label)?;
        if dest == resolved {
            return Err(CliError::BadArgument {
                flag: "--read-back",
                reason: format!("{} is also the execution log (-o/--log)", p.display()),
            });
        }
    }
    // The chart of how far each servo strayed, beside the log.
    let chart_path = crate::outputs::as_written(&following_path(&log_path));
    let mut chart_outputs = crate::outputs::Outputs::new();
    let staged_chart = chart_outputs.file(
        &chart_path,
        &crate::outputs::label("the following chart", "-o/--log", &chart_path),
    )?;
    let stop = crate::interrupt::stop_flag();
    let mut port = executor::link::open(&port_path, baud).map_err(|e| CliError::Port {
        port: port_path.clone(),
        reason: e.to_string(),
    })?;
    let columns = names(arm);
    let column_refs: [&str; SERVO_COUNT] = std::array::from_fn(|j| columns[j].as_str());
    let log = Log::create_for(&resolved, &column_refs).map_err(|source| CliError::WriteOutput {
        path: log_path.clone(),
        source,
    })?;
    let bar = super::run::keyframe_bar(&program, program.duration_s());
    let mut progress = |p: Progress| super::run::show_progress(&bar, &program, p);
    let report = run_feetech(&mut *port, &program, arm, &opts, log, &stop, &mut progress);
    let mut written = vec![log_path.clone()];
    // The run is over and its log written: a chart that cannot be drawn is said, and
    // changes nothing else.
    let chart = following_chart(&program, report.log.rows(), &opts, &columns);
    match report::render_png(&chart, &staged_chart, (1100, 560)) {
        Ok(()) => written.extend(chart_outputs.commit()?),
        Err(e) => eprintln!("warning: the following chart was not drawn: {e}"),
    }
    let mut read_back_words = None;
    if let (Some(t), Some(p)) = (template, &read_back_path) {
        // What was read is kept even after a fault: the poses reached are measured.
        let filled = t.fill(report.log.rows());
        read_back_words = Some(filled.summary());
        outputs.text(
            p,
            &crate::outputs::label("the measurements read back", "--read-back", p),
            &filled.text,
        )?;
        written.extend(outputs.commit()?);
    }
    super::run::print_report(
        out, json, &report, &bar, &program, &a.program, &written, true,
    )?;
    if let (Some(words), false) = (read_back_words, json) {
        writeln!(out, "{words}")?;
    }
    Ok(if report.fault.is_some() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}

/// The following chart beside a log: `<log stem>-following.png`.
fn following_path(log: &Path) -> std::path::PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "execution-log".into(), |s| s.to_string_lossy());
    log.with_file_name(format!("{stem}-following.png"))
}

/// How far each servo strayed from its commanded positions, cycle by cycle: the quantity
/// the run stops on ([`executor::feetech::run::straying_ticks`]), with the tolerance.
fn following_chart(
    program: &program::Program<u16>,
    rows: &[executor::log::Row],
    opts: &FeetechOptions,
    names: &[String; SERVO_COUNT],
) -> report::Chart {
    use report::{Chart, Series, SeriesStyle};
    let status: Vec<_> = rows
        .iter()
        .filter(|r| r.event == "status" && r.program_s.is_finite())
        .filter_map(|r| Some((r.program_s, r.reported?)))
        .collect();
    let mut series: Vec<Series> = (0..SERVO_COUNT)
        .map(|j| Series {
            name: names[j].clone(),
            points: status
                .iter()
                .map(|(t, p)| {
                    let s =
                        executor::feetech::run::straying_ticks(program, j, *t, opts.lag_s, p[j]);
                    (*t, s)
                })
                .collect(),
            style: SeriesStyle::Line,
            color: j,
        })
        .collect();
    let (t0, t1) = status
        .first()
        .zip(status.last())
        .map_or((0.0, program.duration_s()), |(a, b)| (a.0, b.0));
    let tol = opts.tolerance_ticks;
    for (sign, name) in [
        (1.0, format!("±{tol:.0} ticks: the run stops beyond")),
        (-1.0, String::new()),
    ] {
        series.push(Series {
            name,
            points: vec![(t0, sign * tol), (t1, sign * tol)],
            style: SeriesStyle::Dashed,
            color: 7,
        });
    }
    let worst = series[..SERVO_COUNT]
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
        .fold(0.0, f64::max);
    let mut notes = vec![format!(
        "0 while a servo reads within the positions it was commanded over the last {:.1} s          (it lags by its own motion); read back every cycle at {:.0} Hz. Largest: {worst:.0} ticks.",
        opts.lag_s, opts.rate_hz
    )];
    if let Some(f) = rows.iter().rfind(|r| r.event == "fault") {
        notes.push(format!("The run stopped: {}", f.label));
    }
    Chart {
        title: "How far each servo strayed from its commanded positions".to_string(),
        x_label: "program time [s]".to_string(),
        y_label: "beyond the commanded positions [ticks]".to_string(),
        series,
        y_range: Some((-1.3 * tol.max(worst), 1.3 * tol.max(worst))),
        notes,
        ..Chart::default()
    }
}

/// `run --dry-run --protocol feetech`: what would be streamed.
fn dry_run(
    arm: &ChainArm,
    program: &program::Program<u16>,
    opts: &FeetechOptions,
    from: usize,
) -> String {
    let columns = arm.servo_columns();
    // One SYNC_WRITE of six goals, six READs and their status packets.
    let sync = 6 + 2 + SERVO_COUNT * 3;
    let reads = SERVO_COUNT * (8 + 8);
    let cycle_s = executor::link::transmit_time_s(sync + reads, opts.baud);
    let mut s = format!(
        "Feetech bus at {} baud, {} Hz: each cycle one SYNC_WRITE of {SERVO_COUNT} goals \
         ({sync} bytes) and a read-back of every servo ({reads} bytes), {:.2} ms of line \
         time of the {:.1} ms cycle\n",
        opts.baud,
        opts.rate_hz,
        cycle_s * 1e3,
        1e3 / opts.rate_hz
    );
    s.push_str(&format!(
        "servos (IDs): {}\n",
        columns
            .iter()
            .map(|c| format!("{} ({})", c.name, c.number))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    s.push_str(&format!(
        "a safe move at {:.0} % of each servo's speed to keyframe {from}, then {} keyframes \
         over {:.3} s; at the end: {}\n",
        opts.safe_speed_fraction * 100.0,
        program.keyframes.len() - from,
        program.duration_s() - program.keyframes[from].time_s,
        match opts.end {
            EndAction::Hold => "hold (goal = present), torque on",
            EndAction::TorqueOff => "hold, then torque off",
            EndAction::Park => "move to the rest pose, hold, then torque off",
        }
    ));
    for (i, k) in program.keyframes.iter().enumerate().skip(from) {
        let ticks: Vec<String> = k.ticks.iter().map(u16::to_string).collect();
        s.push_str(&format!(
            "{i:>4}  {:>9.3} s  {}  {}\n",
            k.time_s,
            ticks.join(" "),
            k.label
        ));
    }
    s
}

/// `emulate --protocol feetech`.
pub(crate) fn emulate(
    arm: &ChainArm,
    a: &EmulateArgs,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    require_feetech(a.protocol)?;
    let mut config = FeetechConfig::new(arm.clone());
    config.baud = a.protocol.baud(a.baud)?;
    config.faults = BusFaults {
        seed: a.seed,
        drop_rate: a.drop_rate,
        corrupt_rate: a.corrupt_rate,
        silent: a.silent_servo,
        stall: a.stall_servo,
        wrong_id: a.wrong_id,
        disconnect_after_s: a.disconnect_after,
    };
    for (given, flag) in [
        (a.reply_delay_ms > 0, "--reply-delay-ms"),
        (a.stop_answering_after.is_some(), "--stop-answering-after"),
    ] {
        if given {
            return Err(CliError::BadArgument {
                flag,
                reason: "is ARCOS's and SSC's: on the Feetech bus use --silent-servo ID@S \
                         (one servo) or --disconnect-after S (the bus)"
                    .to_string(),
            });
        }
    }
    let emulator = FeetechEmulator::start(config)
        .map_err(|e| CliError::Arm(format!("cannot start the emulator: {e}")))?;
    writeln!(
        out,
        "emulated Feetech bus of {SERVO_COUNT} STS3215 servos for {:?} on {}",
        arm.name,
        emulator.path()
    )?;
    writeln!(
        out,
        "connect with: pioneer-arm --arm ARM.toml run PROGRAM.csv --protocol feetech --port {}",
        emulator.path()
    )?;
    writeln!(out, "Ctrl-C, SIGTERM or SIGHUP stops the emulator.")?;
    out.flush()?;
    super::emulate::wait_until_stopped(a.seconds);
    let presents = emulator.presents();
    let record = emulator.stop();
    writeln!(
        out,
        "{} packets received, {} events; present positions {:?}",
        record.packets.len(),
        record.events.len(),
        presents
    )?;
    for (t, e) in &record.events {
        writeln!(out, "  {t:8.3} s  {e}")?;
    }
    Ok(Outcome::Success)
}

/// What one servo's registers say.
struct ServoRead {
    homing_offset: i16,
    min: u16,
    max: u16,
    present: u16,
}

/// Reads one servo: PING, model, Homing_Offset, Min/Max_Position_Limit, present.
fn read_servo(bus: &mut Bus, name: &str, id: u8) -> Result<ServoRead, CliError> {
    let fail = |e: executor::feetech::bus::BusError| CliError::Arm(format!("{name}: {e}"));
    bus.ping(id).map_err(fail)?;
    let model = bus.read_u16(id, reg::MODEL, "Model").map_err(fail)?;
    if model != reg::STS3215_MODEL {
        return Err(CliError::Arm(format!(
            "{name}: the servo at ID {id} is model {model}, not an STS3215 ({})",
            reg::STS3215_MODEL
        )));
    }
    let raw = bus
        .read_u16(id, reg::HOMING_OFFSET, "Homing_Offset")
        .map_err(fail)?;
    Ok(ServoRead {
        homing_offset: reg::homing_offset_from_raw(raw),
        min: bus
            .read_u16(id, reg::MIN_POSITION_LIMIT, "Min_Position_Limit")
            .map_err(fail)?,
        max: bus
            .read_u16(id, reg::MAX_POSITION_LIMIT, "Max_Position_Limit")
            .map_err(fail)?,
        present: bus
            .read_u16(id, reg::PRESENT_POSITION, "Present_Position")
            .map_err(fail)?,
    })
}

/// `servo` with the limits and rest pose the servo holds; refused when they do not make
/// a servo of the description (min above max, the present outside them).
fn calibrated(servo: &TurnServo, read: &ServoRead, name: &str) -> Result<TurnServo, CliError> {
    let top = servo.ticks_per_turn.saturating_sub(1);
    if read.min > read.max || read.max > top {
        return Err(CliError::Arm(format!(
            "{name} (ID {}): its limits [{}, {}] are not a range of ticks 0..{top}",
            servo.id, read.min, read.max
        )));
    }
    if read.present < read.min || read.present > read.max {
        return Err(CliError::Arm(format!(
            "{name} (ID {}): it is at {}, outside its own limits [{}, {}]; move it inside \
             and calibrate again",
            servo.id, read.present, read.min, read.max
        )));
    }
    Ok(TurnServo {
        min: read.min,
        max: read.max,
        home: read.present,
        homing_offset: Some(read.homing_offset),
        ..*servo
    })
}

/// `calibrate --port P --protocol feetech`: the description with each servo's limits and
/// rest pose as the servos hold them.
pub(crate) fn calibrate(
    arm: &ChainArm,
    a: &CalibrateArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    require_feetech(a.protocol)?;
    let Some(port_name) = &a.port else {
        return Err(CliError::BadArgument {
            flag: "--port",
            reason: "give --port, --fit or --plan".to_string(),
        });
    };
    let baud = a.protocol.baud(a.baud)?;
    crate::outputs::note_input(Path::new(port_name));
    if let Some(path) = &a.output {
        let label = crate::outputs::label("the description", "-o", path);
        crate::outputs::Outputs::new().check_file(path, &label)?;
    }
    let mut port = executor::link::open(port_name, baud).map_err(|e| CliError::Port {
        port: port_name.clone(),
        reason: e.to_string(),
    })?;
    let mut bus = Bus::new(&mut *port, Duration::from_millis(20), 3)
        .map_err(|e| CliError::Arm(e.to_string()))?;
    let mut calibrated_arm = arm.clone();
    let mut reads = Vec::new();
    for j in 0..calibrated_arm.joints.len() {
        let (name, servo) = {
            let joint = &calibrated_arm.joints[j];
            (joint.name.clone(), joint.servo)
        };
        let read = read_servo(&mut bus, &name, servo.id)?;
        calibrated_arm.joints[j].servo = calibrated(&servo, &read, &name)?;
        reads.push((name, servo.id, read));
    }
    if let Some(g) = calibrated_arm.gripper.as_mut() {
        let read = read_servo(&mut bus, &g.name, g.servo.id)?;
        g.servo = calibrated(&g.servo, &read, &g.name)?;
        reads.push((g.name.clone(), g.servo.id, read));
    }
    calibrated_arm.name = format!("{} (limits and rest pose from its servos)", arm.name);
    let mut text = String::from(
        "# Limits (Min/Max_Position_Limit), rest pose (the present position) and\n\
         # Homing_Offset read from the servos by `pioneer-arm calibrate --port …\n\
         # --protocol feetech`. Present_Position = actual − Homing_Offset: `run` refuses a\n\
         # servo re-homed since (its ticks now point elsewhere); calibrate again and\n\
         # re-plan its programs.\n",
    );
    text.push_str(&calibrated_arm.to_toml());
    // The same checks as a description file gets.
    ChainArm::from_toml_str(&text, "<the servos' registers>")
        .map_err(|e| CliError::Arm(format!("the servos' values do not make a description: {e}")))?;
    let servos_json: Vec<_> = reads
        .iter()
        .map(|(name, id, r)| {
            serde_json::json!({"joint": name, "id": id, "homing_offset": r.homing_offset,
                "min": r.min, "max": r.max, "present": r.present})
        })
        .collect();
    match &a.output {
        Some(path) => {
            let mut outputs = crate::outputs::Outputs::new();
            outputs.text(
                path,
                &crate::outputs::label("the description", "-o", path),
                &text,
            )?;
            let written = outputs.commit()?;
            if json {
                let doc = serde_json::json!({
                    "servos": servos_json,
                    "description": path.display().to_string(),
                    "written": crate::outputs::written_json(&written),
                });
                super::print_json(out, &doc)?;
            } else {
                for (name, id, r) in &reads {
                    writeln!(
                        out,
                        "{name} (ID {id}): limits [{}, {}], at {}, Homing_Offset {}",
                        r.min, r.max, r.present, r.homing_offset
                    )?;
                }
                crate::outputs::print_written(out, &written)?;
            }
        }
        None if json => {
            let doc = serde_json::json!({"servos": servos_json, "description_toml": text});
            super::print_json(out, &doc)?;
        }
        None => write!(out, "{text}")?,
    }
    Ok(Outcome::Success)
}
