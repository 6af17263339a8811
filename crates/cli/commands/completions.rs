//! `pioneer-arm completions SHELL`: a shell completion script generated from the clap
//! definitions (clap_complete), so that it always matches the flags.

use std::io::Write;

use crate::Outcome;
use crate::args::CompletionsArgs;
use crate::error::CliError;

pub(crate) fn run(a: &CompletionsArgs, out: &mut dyn Write) -> Result<Outcome, CliError> {
    let mut cmd = crate::help::command();
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "pioneer-arm", &mut script);
    out.write_all(&script)?;
    Ok(Outcome::Success)
}
