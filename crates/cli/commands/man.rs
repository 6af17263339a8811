//! `pioneer-arm man [--out DIR]`: the manual pages, generated from the clap definitions
//! (clap_mangen) with the same examples and rules as `--help`.

use std::io::Write;
use std::path::PathBuf;

use crate::Outcome;
use crate::args::ManArgs;
use crate::error::CliError;
use crate::outputs::Outputs;

/// `text` as roff lines kept as they are (no filling): backslashes escaped, and a line
/// that would start with a control character protected.
fn verbatim(text: &str) -> String {
    let mut out = String::from(".nf\n");
    for line in text.lines() {
        let line = line.replace('\\', "\\e");
        if line.starts_with(['.', '\'']) {
            out.push_str("\\&");
        }
        out.push_str(&line);
        out.push('\n');
    }
    out.push_str(".fi\n");
    out
}

/// The roff text of the page for `cmd`: clap_mangen's page, with the examples and the
/// rules of the long help as a section of their own, laid out as `--help` shows them.
fn page(cmd: clap::Command) -> Result<String, CliError> {
    let extra = cmd.get_after_long_help().map(ToString::to_string);
    let cmd = cmd
        .after_help(None::<&'static str>)
        .after_long_help(None::<&'static str>);
    let mut roff = Vec::new();
    clap_mangen::Man::new(cmd).render(&mut roff)?;
    let mut page = String::from_utf8_lossy(&roff).into_owned();
    if let Some(extra) = extra {
        let heading = if extra.starts_with("Examples:") {
            "EXAMPLES"
        } else {
            "NOTES"
        };
        page.push_str(&format!(".SH {heading}\n{}", verbatim(&extra)));
    }
    Ok(page)
}

/// Every page: `pioneer-arm.1`, then `pioneer-arm-COMMAND.1` for each command.
pub(crate) fn pages() -> Result<Vec<(String, String)>, CliError> {
    let cmd = crate::help::command();
    let mut pages = vec![("pioneer-arm.1".to_string(), page(cmd.clone())?)];
    for sub in cmd.get_subcommands() {
        let name = format!("pioneer-arm-{}", sub.get_name());
        let sub = sub.clone().name(name.clone()).bin_name(name.clone());
        pages.push((format!("{name}.1"), page(sub)?));
    }
    Ok(pages)
}

pub(crate) fn run(a: &ManArgs, json: bool, out: &mut dyn Write) -> Result<Outcome, CliError> {
    let pages = pages()?;
    let Some(dir) = &a.out else {
        let (_, main) = &pages[0];
        write!(out, "{main}")?;
        return Ok(Outcome::Success);
    };
    // The pages land together, or not at all.
    let mut outputs = Outputs::new();
    for (file, text) in &pages {
        let page = dir.join(file);
        outputs.text(
            &page,
            &crate::outputs::label("a page", "--out", &page),
            text,
        )?;
    }
    let written: Vec<PathBuf> = outputs.commit()?;
    if json {
        let doc = serde_json::json!({"written": crate::outputs::written_json(&written)});
        super::print_json(out, &doc)?;
    } else {
        crate::outputs::print_written(out, &written)?;
    }
    Ok(Outcome::Success)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_help_text_is_kept_line_for_line_and_escaped() {
        let roff = verbatim("Examples:\n  pioneer-arm fk\n.hidden \\ back\n'quote");
        assert_eq!(
            roff,
            ".nf\nExamples:\n  pioneer-arm fk\n\\&.hidden \\e back\n\\&'quote\n.fi\n"
        );
        let pages = pages().unwrap_or_default();
        let (_, weld) = pages
            .iter()
            .find(|(n, _)| n == "pioneer-arm-weld.1")
            .cloned()
            .unwrap_or_default();
        assert!(weld.contains(".SH EXAMPLES\n.nf\nExamples:\n  pioneer-arm weld"));
        assert!(weld.contains("Output paths (one rule for every command):\n  -o FILE"));
        assert!(!weld.contains("EXTRA"), "the help's text only once");
    }
}
