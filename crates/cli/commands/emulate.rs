//! `pioneer-arm emulate`: a simulated arm controller on a pseudo-terminal.

use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::Duration;

use arm::Arm;
use executor::emulator::{Emulator, EmulatorConfig, Faults, Protocol};

use crate::Outcome;
use crate::args::EmulateArgs;
use crate::error::CliError;

pub(crate) fn run(arm: &Arm, a: &EmulateArgs, out: &mut dyn Write) -> Result<Outcome, CliError> {
    // Every number is bounded as it is parsed (args.rs), so the emulator's own checks
    // cannot fail on a flag.
    let protocol = match super::run::pioneer_protocol(a.protocol)? {
        executor::run::Protocol::Arcos => Protocol::Arcos,
        executor::run::Protocol::Ssc => Protocol::Ssc,
    };
    let mut config = EmulatorConfig::new(protocol, arm.clone());
    config.baud = a.protocol.baud(a.baud)?;
    config.faults = Faults {
        seed: a.seed,
        drop_rate: a.drop_rate,
        corrupt_rate: a.corrupt_rate,
        reply_delay_ms: a.reply_delay_ms,
        stop_answering_after_s: a.stop_answering_after,
        disconnect_after_s: a.disconnect_after,
        ..Faults::default()
    };
    let emulator = Emulator::start(config)
        .map_err(|e| CliError::Arm(format!("cannot start the emulator: {e}")))?;
    writeln!(
        out,
        "emulated {} controller for {:?} on {}",
        match protocol {
            Protocol::Arcos => "ARCOS",
            Protocol::Ssc => "SSC",
        },
        arm.name,
        emulator.path()
    )?;
    writeln!(
        out,
        "connect with: pioneer-arm run PROGRAM.csv --port {}{}",
        emulator.path(),
        if protocol == Protocol::Ssc {
            " --protocol ssc"
        } else {
            ""
        }
    )?;
    writeln!(out, "Ctrl-C, SIGTERM or SIGHUP stops the emulator.")?;
    out.flush()?;
    wait_until_stopped(a.seconds);
    let record = emulator.stop();
    writeln!(
        out,
        "{} commands received, {} servo steps, {} events",
        record.commands.len(),
        record.motions.len(),
        record.events.len()
    )?;
    for (t, e) in &record.events {
        writeln!(out, "  {t:8.3} s  {e}")?;
    }
    Ok(Outcome::Success)
}

/// Waits for Ctrl-C, SIGTERM or SIGHUP, or `seconds` (`--seconds`, at most 1e6 by
/// args.rs; a deadline that would not fit is no deadline).
pub(crate) fn wait_until_stopped(seconds: Option<f64>) {
    let stop = crate::interrupt::stop_flag();
    let deadline = seconds
        .and_then(|s| std::time::Instant::now().checked_add(Duration::try_from_secs_f64(s).ok()?));
    while !stop.load(Ordering::SeqCst) && deadline.is_none_or(|d| std::time::Instant::now() < d) {
        std::thread::sleep(Duration::from_millis(50));
    }
}
