//! The help beyond the flags: examples for every command, what it writes, and the rule
//! for output paths. Added to the clap definitions at run time, so that `--help`, the man
//! page and the shell completions come from one definition.

use clap::CommandFactory;

use crate::args::Cli;
use crate::outputs::RULE;

/// For a command that writes no file.
const WRITES_NOTHING: &str = "Writes no file: everything goes to standard output.";

/// How errors look, for the top-level help.
pub(crate) const ERRORS: &str = "\
Errors: a message on standard error naming the flag, or the file, line and key,
and exit code 2 (1: no valid solution or a broken constraint; 130: ended by a
signal). With --json an error is one JSON object on standard error instead:
{\"error\": MESSAGE, \"exit_code\": N} with \"file\", \"line\", \"key\" and
\"flag\" where they are known; standard output then stays empty.";

/// Each command's examples, and whether it writes files (then [`RULE`] is added).
pub(crate) const EXAMPLES: &[(&str, &str, bool)] = &[
    (
        "describe",
        "pioneer-arm describe > my-arm.toml\n\
         pioneer-arm --arm my-arm.toml fk --joints 0,0,0,0,0",
        false,
    ),
    (
        "fk",
        "pioneer-arm fk --deg --joints 30,-45,-60,0,-75\n\
         pioneer-arm fk --ticks --joints 127,127,127,127,127\n\
         pioneer-arm --json fk --joints 0.5,-0.8,-1.0,0,-1.3",
        false,
    ),
    (
        "ik",
        "pioneer-arm ik --target 0.25,0.05,0.02 --pitch 0\n\
         pioneer-arm ik --target 0.25,0.05,0.02 --pitch 0 --all\n\
         pioneer-arm ik --target 0.2,0.1,0.15 --approach 1,0,0\n\
         pioneer-arm --arm so101.toml ik --target 0.25,0.05,0.05 --pitch 0 --roll 30",
        false,
    ),
    (
        "pick-place",
        "pioneer-arm pick-place programs/stacking.toml -o programs/stacking.csv\n\
         pioneer-arm --json pick-place programs/stacking-tol.toml -o /tmp/tol.csv",
        true,
    ),
    (
        "simulate",
        "pioneer-arm simulate programs/stacking.csv\n\
         pioneer-arm simulate programs/weld-line.csv --rate 50 -o /tmp/weld-line-charts",
        true,
    ),
    (
        "run",
        "pioneer-arm run programs/stacking.csv --dry-run\n\
         pioneer-arm run programs/stacking.csv --port /dev/ttyUSB0\n\
         pioneer-arm run programs/stacking.csv --port /dev/ttyUSB0 --resume-from 12",
        true,
    ),
    (
        "calibrate",
        "pioneer-arm calibrate --port /dev/ttyUSB0 -o my-arm.toml\n\
         pioneer-arm calibrate --plan 40 -o calibration.csv\n\
         pioneer-arm calibrate --fit measured.csv --geometry --frame -o fitted.toml\n\
         pioneer-arm --arm so101.toml calibrate --plan 30 -o so101-poses.csv",
        true,
    ),
    (
        "emulate",
        "pioneer-arm emulate\n\
         pioneer-arm emulate --protocol ssc --drop-rate 0.01 --seconds 60",
        false,
    ),
    (
        "workspace",
        "pioneer-arm workspace\n\
         pioneer-arm workspace --resolution 10mm --directions 100 -o /tmp/workspace\n\
         pioneer-arm workspace --deck -0.2,-0.15,-0.1,0.05,0.15,0 --pitch-tolerance 10",
        true,
    ),
    (
        "reach",
        "pioneer-arm reach --map reports/workspace/reach-map.txt --point 0.25,0.05,0.02\n\
         pioneer-arm reach --map map.txt --point 0.25,0.05,0.02 --approach 0,0,-1\n\
         pioneer-arm --arm so101.toml reach --point 0.2,0.05,0.02 --approach 0,0,-1",
        false,
    ),
    (
        "limits",
        "pioneer-arm limits --set shoulder.min=60 --check programs/stacking.toml\n\
         pioneer-arm limits --deg --set elbow.max=45 --curves -o /tmp/limits\n\
         pioneer-arm limits --safe --scene programs/pack-scene.toml -o safe.toml\n\
         pioneer-arm --arm so101.toml limits --deg --set wrist_flex.max=80",
        true,
    ),
    (
        "animate",
        "pioneer-arm animate programs/stacking.csv --task programs/stacking.toml\n\
         pioneer-arm animate programs/weld-arc.csv --weld programs/weld-arc.toml\n\
         pioneer-arm animate programs/stacking.csv --view side -o /tmp/stacking.gif\n\
         pioneer-arm --arm so101.toml animate so101-poses.csv --speed 10",
        true,
    ),
    (
        "urdf",
        "pioneer-arm urdf -o pioneer_arm.urdf\n\
         pioneer-arm --arm my-arm.toml urdf > my-arm.urdf",
        true,
    ),
    (
        "import-urdf",
        "pioneer-arm import-urdf so101_new_calib.urdf --name SO-101 -o so101.toml\n\
         pioneer-arm import-urdf so100.urdf --tool-link gripper > so100.toml\n\
         pioneer-arm --arm so101.toml ik --target 0.25,0.05,0.05 --pitch 0",
        true,
    ),
    (
        "weld",
        "pioneer-arm weld programs/weld-arc.toml -o programs/weld-arc.csv\n\
         pioneer-arm weld programs/weld-line.toml --points --no-charts\n\
         pioneer-arm weld programs/weld-arc.toml -o /tmp/a.csv  # charts: /tmp/reports",
        true,
    ),
    (
        "report",
        "pioneer-arm report --task programs/stacking.toml\n\
         pioneer-arm report --weld programs/weld-arc.toml -o /tmp/arc-report\n\
         pioneer-arm report --program programs/stacking.csv --speed 2",
        true,
    ),
    (
        "demo",
        "pioneer-arm demo\n\
         pioneer-arm demo --resolution 10mm --directions 100 -o /tmp/demo",
        true,
    ),
    (
        "completions",
        "pioneer-arm completions bash >> ~/.bash_completion\n\
         pioneer-arm completions zsh > ~/.zfunc/_pioneer-arm\n\
         pioneer-arm completions fish > ~/.config/fish/completions/pioneer-arm.fish",
        false,
    ),
    (
        "man",
        "pioneer-arm man > pioneer-arm.1 && man ./pioneer-arm.1\n\
         pioneer-arm man --out /tmp/man   # pioneer-arm.1 and one page per command",
        true,
    ),
];

/// The `--resolution` help of `limits`, whose default differs from the other map
/// commands' (`crate::commands::limits`).
const LIMITS_RESOLUTION_HELP: &str =
    "Cell size in r and z (`10mm`, `1cm`, `0.01` = metres) [default: 10mm: one map per limit end]";

/// The examples indented for a help text.
fn indented(examples: &str) -> String {
    examples
        .lines()
        .map(|l| format!("  {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The whole command line: the clap definitions with every command's examples, what it
/// writes, and the rules for output paths and errors.
pub(crate) fn command() -> clap::Command {
    // Help wraps at 80 columns whatever the terminal, so that it reads the same in a
    // terminal, a pipe, the README and the man page.
    let mut cmd = Cli::command()
        .term_width(80)
        .after_help("See --help for the rule for output paths and the form of errors.")
        .after_long_help(format!("{RULE}\n\n{ERRORS}"));
    // `limits` computes a map per limit change, on a coarser grid by default.
    cmd = cmd.mut_subcommand("limits", |c| {
        c.mut_arg("resolution", |a| {
            a.help(LIMITS_RESOLUTION_HELP)
                .long_help(LIMITS_RESOLUTION_HELP)
        })
    });
    for (name, examples, writes) in EXAMPLES {
        let tail = if *writes { RULE } else { WRITES_NOTHING };
        let text = format!("Examples:\n{}\n\n{tail}", indented(examples));
        cmd = cmd.mut_subcommand(*name, |c| {
            c.after_help("See --help for examples and the rule for output paths.")
                .after_long_help(text)
        });
    }
    cmd
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_has_examples_and_every_example_parses() {
        let cmd = command();
        for sub in cmd.get_subcommands() {
            let name = sub.get_name();
            let Some((_, examples, _)) = EXAMPLES.iter().find(|(n, _, _)| *n == name) else {
                panic!("`{name}` has no examples");
            };
            let help = sub
                .get_after_long_help()
                .map(ToString::to_string)
                .unwrap_or_default();
            assert!(help.starts_with("Examples:"), "{name}: {help}");
            assert!(
                examples.lines().next().is_some_and(|l| l.contains(name)),
                "{name}: the first example is of another command"
            );
            for line in examples.lines() {
                // The command line itself, without a redirection or a comment.
                let words: Vec<&str> = line
                    .split(['>', '#', '&'])
                    .next()
                    .unwrap_or_default()
                    .split_whitespace()
                    .collect();
                assert_eq!(words.first(), Some(&"pioneer-arm"), "{line}");
                if let Err(e) = command().try_get_matches_from(&words) {
                    panic!("{line}: {e}");
                }
            }
        }
        for (name, _, _) in EXAMPLES {
            assert!(cmd.find_subcommand(name).is_some(), "no command `{name}`");
        }
    }

    #[test]
    fn each_map_command_states_the_one_resolution_it_uses_by_default() {
        let cmd = command();
        let help = |name: &str| {
            let c = cmd
                .find_subcommand(name)
                .unwrap_or_else(|| panic!("{name}"));
            let a = c
                .get_arguments()
                .find(|a| a.get_id() == "resolution")
                .unwrap_or_else(|| panic!("{name} --resolution"));
            [a.get_help(), a.get_long_help()]
                .into_iter()
                .flatten()
                .map(|h| h.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let limits = help("limits");
        assert!(limits.contains("[default: 10mm"), "{limits}");
        assert!(!limits.contains("5mm"), "{limits}");
        assert_eq!(crate::commands::limits::DEFAULT_RESOLUTION, "10mm");
        for name in ["workspace", "demo"] {
            let h = help(name);
            assert!(h.contains("[default: 5mm]"), "{name}: {h}");
            assert!(!h.contains("10mm"), "{name}: {h}");
        }
        assert_eq!(crate::commands::workspace::DEFAULT_RESOLUTION, "5mm");
    }

    #[test]
    fn the_texts_fit_80_columns_as_written() {
        // As written, not only as clap wraps them: the man pages keep their lines.
        for text in [RULE, ERRORS, WRITES_NOTHING] {
            for line in text.lines() {
                assert!(line.chars().count() <= 80, "{line}");
            }
        }
        // The examples are indented by two.
        for (_, examples, _) in EXAMPLES {
            for line in examples.lines() {
                assert!(line.chars().count() <= 78, "{line}");
            }
        }
    }

    #[test]
    fn commands_that_write_state_the_output_rule_and_the_others_say_they_write_nothing() {
        let cmd = command();
        for (name, _, writes) in EXAMPLES {
            let sub = cmd.find_subcommand(name).map(|c| {
                c.get_after_long_help()
                    .map(ToString::to_string)
                    .unwrap_or_default()
            });
            let help = sub.unwrap_or_default();
            assert_eq!(help.contains(RULE), *writes, "{name}");
            assert_eq!(help.contains(WRITES_NOTHING), !*writes, "{name}");
        }
    }
}
