//! One handler for SIGINT, SIGTERM and SIGHUP, installed once for the whole process.
//!
//! A command that drives hardware (`run`, `emulate`) asks for a [`stop_flag`] before it
//! starts: a signal then only raises that flag, and the command stops the arm, writes its
//! log and returns as it does for Ctrl-C. Every other command is ended by a signal at once,
//! after the staged outputs of this process are removed (see the `output` crate), so that
//! an interrupted run leaves every existing file as it was. Exit code 130 (128 + SIGINT).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The exit code of a command ended by a signal.
pub(crate) const EXIT_INTERRUPTED: i32 = 130;

static GRACEFUL: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);

/// Raised when a signal is ending the process (not for `run` and `emulate`).
static ENDING: AtomicBool = AtomicBool::new(false);

/// Installs the handler. Called once, first thing in `main`; a failure (a handler already
/// installed by an embedding process) leaves the default behaviour.
pub(crate) fn install() {
    let _ = ctrlc::set_handler(on_signal);
}

fn on_signal() {
    let flag = GRACEFUL.lock().ok().and_then(|g| g.clone());
    match flag {
        Some(stop) => stop.store(true, Ordering::SeqCst),
        None => {
            ENDING.store(true, Ordering::SeqCst);
            output::abandon_all();
            eprintln!("interrupted");
            std::process::exit(EXIT_INTERRUPTED);
        }
    }
}

/// From now on a signal raises the returned flag instead of ending the process. The
/// caller polls it and stops in order.
pub(crate) fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    if let Ok(mut g) = GRACEFUL.lock() {
        *g = Some(Arc::clone(&stop));
    }
    stop
}

/// Whether a signal is ending the process: an error the command meets now (its staged
/// files vanishing under it) is the signal's doing, and the handler is about to exit
/// with [`EXIT_INTERRUPTED`]; the caller waits for that instead of reporting the error.
pub(crate) fn ending() -> bool {
    ENDING.load(Ordering::SeqCst)
}
