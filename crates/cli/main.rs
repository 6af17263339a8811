//! `pioneer-arm`: workspace analysis and offline programming for the Pioneer Arm.
//!
//! Thin glue: parse arguments (clap), build domain values, call the libraries, print a
//! table or JSON, map errors to exit codes (0 success, 1 no solution, 2 bad input).

mod args;
mod commands;
mod error;
mod help;
mod interrupt;
mod outputs;
mod parse;
mod progress;
mod table;
mod work;

use std::io::Write;
use std::process::ExitCode;

use clap::FromArgMatches;

use crate::args::{Cli, Command};
use crate::error::CliError;

/// What a command decided, beyond printing.
pub(crate) enum Outcome {
    /// Exit 0.
    Success,
    /// Exit 1: the command ran, but found no valid solution (the output says why).
    NoSolution,
}

fn run(cli: Cli, out: &mut dyn Write) -> Result<Outcome, CliError> {
    if let Command::ImportUrdf(a) = &cli.command {
        return commands::import_urdf::run(a, cli.json, out);
    }
    let arm = match commands::load_arm(cli.arm.as_deref())? {
        commands::LoadedArm::Pioneer(arm) => *arm,
        commands::LoadedArm::Chain(chain, path) => {
            return commands::chain::run(&chain, &path, cli.command, cli.json, out);
        }
    };
    match cli.command {
        Command::Describe => commands::describe::run(&arm, cli.json, out),
        Command::Fk(a) => commands::fk::run(&arm, &a, cli.json, out),
        Command::Ik(a) => commands::ik::run(&arm, &a, cli.json, out),
        Command::PickPlace(a) => commands::pick_place::run(&arm, &a, cli.json, out),
        Command::Simulate(a) => commands::simulate::run(&arm, &a, cli.json, out),
        Command::Run(a) => commands::run::run(&arm, &a, cli.json, out),
        Command::Calibrate(a) => commands::calibrate::run(&arm, &a, cli.json, out),
        Command::Emulate(a) => commands::emulate::run(&arm, &a, out),
        Command::Workspace(a) => commands::workspace::run(&arm, &a, cli.json, out),
        Command::Reach(a) => commands::reach::run(&arm, &a, cli.json, out),
        Command::Limits(a) => commands::limits::run(&arm, &a, cli.json, out),
        Command::Animate(a) => commands::animate::run(&arm, &a, cli.json, out),
        Command::Urdf(a) => commands::urdf::run(&arm, &a, cli.json, out),
        Command::Weld(a) => commands::weld::run(&arm, &a, cli.json, out),
        Command::Report(a) => commands::report::run(&arm, &a, cli.json, out),
        Command::Demo(a) => commands::demo::run(&arm, &a, cli.json, out),
        Command::ImportUrdf(a) => commands::import_urdf::run(&a, cli.json, out),
        Command::Completions(a) => commands::completions::run(&a, out),
        Command::Man(a) => commands::man::run(&a, cli.json, out),
    }
}

/// Whether `--json` is among the arguments (for an error clap finds before parsing).
fn json_asked() -> bool {
    std::env::args_os().skip(1).any(|a| a == "--json")
}

/// The command line, parsed; a usage error ends the process (exit 2), as JSON on
/// standard error under `--json`.
fn parse() -> Cli {
    let parsed = help::command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() && json_asked() => {
            // clap's message without its usage and hint lines, on one line.
            let rendered = e.render().to_string();
            let message = rendered
                .split("\n\n")
                .next()
                .unwrap_or_default()
                .trim_start_matches("error: ")
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ");
            let flag = e
                .get(clap::error::ContextKind::InvalidArg)
                .map(|v| v.to_string());
            let at = error::Location {
                flag,
                ..error::Location::default()
            };
            let doc = error::error_json(&message, 2, &at);
            eprintln!("{doc}");
            std::process::exit(2);
        }
        Err(e) => e.exit(),
    }
}

fn main() -> ExitCode {
    interrupt::install();
    let cli = parse();
    let json = cli.json;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match run(cli, &mut out) {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::NoSolution) => ExitCode::from(1),
        // A reader that stopped reading (`| head`) is not an error of ours.
        Err(CliError::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        // A signal is ending the run: its handler removes the staged files and exits.
        Err(_) if interrupt::ending() => loop {
            std::thread::park();
        },
        Err(e) => {
            let _ = out.flush();
            if json {
                eprintln!("{}", e.to_json());
            } else {
                eprintln!("error: {e}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
