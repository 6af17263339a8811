//! The work limit: a command whose work grows with its flags and inputs (`workspace`,
//! `limits` and `demo` with the map's cells, directions and boxes; `calibrate --plan` with
//! candidates × poses; `calibrate --fit` with the measured rows) estimates it before it
//! starts, from counts of the work calibrated on this project's 2-core machine, and
//! refuses beyond [`LIMIT_S`] unless given `--no-work-limit`. The estimate is shown on
//! the progress bar of the work it accepts.

use crate::error::CliError;

/// The most work a command starts without `--no-work-limit` \[s\]: ten minutes.
pub(crate) const LIMIT_S: f64 = 600.0;

/// Refuses work estimated at `seconds` beyond [`LIMIT_S`] (unless `no_limit`), naming
/// `flag` (what sets its size), `what` is being estimated and how to make it smaller.
pub(crate) fn check(
    flag: &'static str,
    what: &str,
    seconds: f64,
    no_limit: bool,
    smaller: &str,
) -> Result<(), CliError> {
    if no_limit || seconds <= LIMIT_S {
        return Ok(());
    }
    Err(CliError::BadArgument {
        flag,
        reason: format!(
            "{what} would take about {} minutes on a 2-core machine ({}), more than the \
             work limit of {} minutes: {smaller}, or pass --no-work-limit to run it anyway",
            minutes(seconds),
            short(seconds),
            minutes(LIMIT_S)
        ),
    })
}

/// Whole minutes, at least 1.
fn minutes(seconds: f64) -> String {
    format!("{:.0}", (seconds / 60.0).max(1.0))
}

/// A duration in a few characters for a progress bar: `3 s`, `12 min`, `4.5 h`.
pub(crate) fn short(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{:.0} s", seconds.max(1.0))
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_beyond_the_limit_is_refused_in_minutes_with_the_flag_that_accepts_it() {
        assert!(check("--directions", "the map", 599.0, false, "fewer").is_ok());
        assert!(check("--directions", "the map", 1e6, true, "fewer").is_ok());
        let Err(e) = check(
            "--directions",
            "the map",
            14_400.0,
            false,
            "fewer directions",
        ) else {
            panic!("four hours are refused");
        };
        let text = e.to_string();
        assert!(
            text.starts_with("--directions: the map would take about 240 minutes"),
            "{text}"
        );
        assert!(
            text.contains("(4.0 h)") && text.contains("limit of 10 minutes"),
            "{text}"
        );
        assert!(
            text.contains("fewer directions, or pass --no-work-limit"),
            "{text}"
        );
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            (short(2.0), short(700.0), short(9000.0)),
            ("2 s".into(), "12 min".into(), "2.5 h".into())
        );
    }
}
