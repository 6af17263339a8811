//! Progress bars on standard error (indicatif), one style for every command: the total
//! is known when the bar is drawn (no `0/0`), the bar stays full when it is done, and a
//! line never passes 80 columns (messages are cut to fit). Bars draw only when
//! standard error is a terminal: piped or redirected, they are hidden.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Cells of a map: `what` (cut to 14 columns), the bar, `pos/len cells`, elapsed, and the
/// estimate of the whole run (the prefix, [`crate::work::short`]: `~12 min`).
const CELLS: &str = "{msg:14!} {bar:20} {pos:>7}/{len} cells {elapsed:>4} of ~{prefix:7!}";
/// Frames of an animation.
const FRAMES: &str = "{msg:24!} {bar:24} {pos:>5}/{len} frames {elapsed:>4}";
/// Keyframes of a run: the bar, `pos/len`, then program time and the label heading to.
const KEYFRAMES: &str = "{bar:16} {pos:>6}/{len} {msg:44!}";
/// Work whose total is not known before it ends: what, a spinner, the count and its unit.
const COUNTER: &str = "{msg:32!} {spinner} {pos:>9} {prefix:12!} {elapsed:>4}";
/// Steps of a job made of steps (`demo`, `report`): `[k/n]`, what is being done.
const STEPS: &str = "[{pos}/{len}] {bar:16} {msg:48!} {elapsed:>4}";

fn bar(template: &str, len: u64, target: ProgressDrawTarget) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), target);
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// A bar over the `cells` cells of a map.
pub(crate) fn cells(what: &str, cells: u64) -> ProgressBar {
    cells_to(what, cells, ProgressDrawTarget::stderr())
}

fn cells_to(what: &str, cells: u64, target: ProgressDrawTarget) -> ProgressBar {
    let b = bar(CELLS, cells, target);
    b.set_message(what.to_string());
    b
}

/// A bar over the `frames` frames of an animation.
pub(crate) fn frames(what: &str, frames: u64) -> ProgressBar {
    frames_to(what, frames, ProgressDrawTarget::stderr())
}

fn frames_to(what: &str, frames: u64, target: ProgressDrawTarget) -> ProgressBar {
    let b = bar(FRAMES, frames, target);
    b.set_message(what.to_string());
    b
}

/// A bar over the keyframes of a program being run.
pub(crate) fn keyframes(keyframes: u64) -> ProgressBar {
    bar(KEYFRAMES, keyframes, ProgressDrawTarget::stderr())
}

/// The message of a run's bar: program time, and the label of the keyframe the arm is
/// heading to (or the last one, at the end).
pub(crate) fn keyframe_message(program_s: f64, duration_s: f64, label: &str) -> String {
    format!("{program_s:.1}/{duration_s:.1} s -> {label}")
}

/// A counter of `unit`s of work whose total is not known in advance (a search).
pub(crate) fn counter(what: &str, unit: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(COUNTER).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(what.to_string());
    b.set_prefix(unit.to_string());
    // The spinner and the clock move while a long step gives no count.
    b.enable_steady_tick(std::time::Duration::from_millis(250));
    b
}

/// A bar over `steps` steps.
pub(crate) fn steps(steps: u64) -> ProgressBar {
    bar(STEPS, steps, ProgressDrawTarget::stderr())
}

/// Ends `bar` full: its last line shows every step done, and what follows starts on a
/// line of its own.
pub(crate) fn finish(bar: &ProgressBar) {
    if let Some(len) = bar.length() {
        bar.set_position(len);
    }
    bar.finish();
    end_line(bar);
}

/// Ends `bar` where it is (a run that stopped), on a line of its own.
pub(crate) fn abandon(bar: &ProgressBar) {
    bar.abandon();
    end_line(bar);
}

/// The cursor stays at the end of a finished bar's line: the next output starts a new one.
fn end_line(bar: &ProgressBar) {
    if !bar.is_hidden() {
        eprintln!();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// The widest a progress line may be \[columns\].
    const COLUMNS: usize = 80;

    /// A terminal that keeps every line drawn on it.
    #[derive(Debug, Clone, Default)]
    struct Screen {
        lines: Arc<Mutex<Vec<String>>>,
        current: Arc<Mutex<String>>,
    }

    impl Screen {
        fn drawn(&self) -> Vec<String> {
            let mut all = self.lines.lock().map(|l| l.clone()).unwrap_or_default();
            if let Ok(c) = self.current.lock()
                && !c.is_empty()
            {
                all.push(c.clone());
            }
            all
        }
    }

    impl indicatif::TermLike for Screen {
        fn width(&self) -> u16 {
            // Wider than the bars may be: the limit is ours, not the terminal's.
            200
        }
        fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> std::io::Result<()> {
            let mut current = self
                .current
                .lock()
                .map_err(|_| std::io::Error::other("lock"))?;
            current.push_str(s);
            if let Ok(mut lines) = self.lines.lock() {
                lines.push(std::mem::take(&mut *current));
            }
            Ok(())
        }
        fn write_str(&self, s: &str) -> std::io::Result<()> {
            if let Ok(mut current) = self.current.lock() {
                current.push_str(s);
            }
            Ok(())
        }
        fn clear_line(&self) -> std::io::Result<()> {
            if let Ok(mut current) = self.current.lock() {
                current.clear();
            }
            Ok(())
        }
        fn flush(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn screen() -> (Screen, ProgressDrawTarget) {
        let s = Screen::default();
        let target = ProgressDrawTarget::term_like_with_hz(Box::new(s.clone()), 255);
        (s, target)
    }

    /// Every line drawn fits, and the last one shows `done`.
    fn check(s: &Screen, done: &str) {
        let drawn = s.drawn();
        assert!(!drawn.is_empty());
        for line in &drawn {
            let width = console_width(line);
            assert!(width <= COLUMNS, "{width} columns: {line:?}");
            assert!(!line.contains(" 0/0 "), "{line:?}");
        }
        let last = drawn.last().map(String::as_str).unwrap_or_default();
        assert!(last.contains(done), "{last:?}");
    }

    /// Columns a line fills (the bars are ASCII but the messages may not be; indicatif
    /// pads each line with blanks to the terminal's width, which fill nothing).
    fn console_width(line: &str) -> usize {
        line.trim_end().chars().count()
    }

    #[test]
    fn the_widest_bars_fit_80_columns_and_end_full() {
        let (s, target) = screen();
        let b = cells_to("a description far longer than the room", 4_000_000, target);
        b.set_prefix(crate::work::short(35_999.0));
        b.set_position(1_234_567);
        b.tick();
        finish(&b);
        check(&s, "4000000/4000000 cells");

        let (s, target) = screen();
        let b = frames_to("weld-line: animating, a long message", 5000, target);
        b.set_position(17);
        finish(&b);
        check(&s, "5000/5000 frames");

        let (s, target) = screen();
        let b = bar(KEYFRAMES, 100_000, target);
        b.set_message(keyframe_message(
            604_799.9,
            604_800.0,
            "a very long keyframe label with ünïcode: above the green block [line]",
        ));
        b.set_position(12);
        finish(&b);
        check(&s, "100000/100000");

        let (s, target) = screen();
        let b = bar(STEPS, 5, target);
        b.set_message("weld-arc: animating, frame 1234/5000 of a long job".to_string());
        b.set_position(2);
        b.tick();
        finish(&b);
        check(&s, "[5/5]");
    }

    #[test]
    fn a_map_shows_its_estimate() {
        let (s, target) = screen();
        let b = cells_to("workspace", 16_005, target);
        b.set_prefix(crate::work::short(754.0));
        b.set_position(8_000);
        b.tick();
        let drawn = s.drawn();
        let last = drawn.last().map(String::as_str).unwrap_or_default();
        assert!(
            last.contains(" 8000/16005 cells ") && last.contains(" of ~13 min"),
            "{last:?}"
        );
    }

    #[test]
    fn a_run_shows_the_label_it_is_heading_to() {
        let (s, target) = screen();
        let b = bar(KEYFRAMES, 38, target);
        b.set_message(keyframe_message(3.25, 35.086, "red: above pick"));
        b.set_position(4);
        b.tick();
        let drawn = s.drawn();
        let last = drawn.last().map(String::as_str).unwrap_or_default();
        assert!(
            last.contains(" 4/38 3.2/35.1 s -> red: above pick"),
            "{last:?}"
        );
    }
}
