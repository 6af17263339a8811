//! Reading and writing the program file (CSV: version 1 with the Pioneer's 8-bit ticks,
//! version 2 with a chain arm's 12-bit ticks and its joints' names as columns), and
//! validating it against an arm.

use arm::SERVO_COUNT;

use crate::{Fault, Keyframe, Program, ProgramArm, ProgramError, ServoColumn, Tick};

/// The first line of every Pioneer program file (version 1).
pub const MAGIC: &str = "# pioneer-arm program v1";
/// The first line of a chain arm's program file (version 2: ticks up to 4095).
pub const MAGIC_V2: &str = "# pioneer-arm program v2";
/// The column header of a Pioneer program, exactly.
pub const HEADER: &str = "time_s,base,shoulder,elbow,wrist_roll,wrist_pitch,gripper,label";

/// The first line of a file of `version`.
fn magic(version: u8) -> String {
    format!("# pioneer-arm program v{version}")
}

/// The column header of a program for an arm with these servo columns.
pub fn header(columns: &[ServoColumn; SERVO_COUNT]) -> String {
    let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    format!("time_s,{},label", names.join(","))
}
/// The key of the framing line just before the header: how many keyframes follow.
pub const COUNT_KEY: &str = "keyframes";
/// The last line of every program file written by [`Program::to_csv`]. With the keyframe
/// count before the header it lets a reader refuse a truncated file (a full disk, a copy
/// cut short); to a reader of version 1 files both are comments.
pub const END: &str = "# end of program";
/// The metadata key of the straight-line tolerance \[m\] that `[line]` moves are held to.
pub const LINE_TOLERANCE_KEY: &str = "line-tolerance-m";
/// The loosest straight-line tolerance a program may state \[m\].
const MAX_LINE_TOLERANCE_M: f64 = 0.1;
/// The longest program \[s\]: a week. Later times are refused, so that every tool that
/// walks a program in time (sampling, animation, the executor's schedule) stays bounded.
pub const MAX_DURATION_S: f64 = 604_800.0;
const COLUMNS: usize = 8;

/// Speeds may exceed the limit by this factor before a fault (float rounding only).
const SPEED_SLACK: f64 = 1.0 + 1e-9;

fn fault(line: usize, field: Option<&str>, reason: impl Into<String>) -> Fault {
    Fault {
        line,
        field: field.map(str::to_string),
        reason: reason.into(),
    }
}

/// Parses a time \[s\]: finite, ≥ 0, a whole number of milliseconds. Returns milliseconds.
fn parse_time(text: &str) -> Result<u64, String> {
    let t: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    if !t.is_finite() || t < 0.0 {
        return Err(format!("{text:?} must be a finite time ≥ 0"));
    }
    if t > MAX_DURATION_S {
        return Err(format!(
            "{text:?} is later than the longest program ({MAX_DURATION_S} s, a week)"
        ));
    }
    let ms = (t * 1000.0).round();
    let text = text.trim();
    // Trailing zeros do not count ("1.2340" is a whole millisecond).
    let decimals = text.split_once('.').map_or(0, |(_, f)| {
        let digits: String = f.chars().take_while(char::is_ascii_digit).collect();
        digits.trim_end_matches('0').len()
    });
    let plain = text
        .chars()
        .all(|c| c.is_ascii_digit() || c == '.' || c == '+');
    if (plain && decimals > 3) || (ms / 1000.0 - t).abs() > 1e-12 * t.max(1.0) {
        return Err(format!(
            "{text:?}: the time resolution is 1 ms (at most 3 decimals)"
        ));
    }
    // ms is a non-negative integer below 1e12, exactly representable.
    Ok(ms as u64)
}

impl<T: Tick> Program<T> {
    /// The line on which keyframe `index` is written by [`Program::to_csv`].
    pub fn line_of_keyframe(&self, index: usize) -> usize {
        let comments = self
            .body_comments
            .iter()
            .filter(|(i, _)| *i <= index)
            .count();
        // Magic, preamble, the keyframe count, the header, then rows and comments.
        1 + self.preamble.len() + 1 + 1 + index + comments + 1
    }

    /// Reads a program and validates it against `arm` (see [`Program::validate`]).
    /// `file` names the source in errors. Every fault is reported, each with its line.
    pub fn parse<A: ProgramArm<Tick = T>>(
        text: &str,
        file: &str,
        arm: &A,
    ) -> Result<Program<T>, ProgramError> {
        let columns = arm.servo_columns();
        let (program, lines, mut faults) = parse_syntax(text, &columns);
        // Ticks against the limits for every row that parsed; speeds only when no row is
        // missing (a gap would join two segments into one).
        let complete = faults.is_empty();
        faults.extend(program.validate_lines(&columns, &lines, complete));
        if faults.is_empty() {
            Ok(program)
        } else {
            faults.sort_by_key(|f| f.line);
            Err(ProgramError::Invalid {
                file: file.to_string(),
                faults,
            })
        }
    }

    /// Reads a program file from disk and validates it against `arm`.
    pub fn read<A: ProgramArm<Tick = T>>(
        path: &std::path::Path,
        arm: &A,
    ) -> Result<Program<T>, ProgramError> {
        let file = path.display().to_string();
        let text = toml_input::read_text(path).map_err(|source| ProgramError::Io {
            file: file.clone(),
            source,
        })?;
        Program::parse(&text, &file, arm)
    }

    /// Checks an in-memory program against `arm`: ticks inside every servo's
    /// `[min, max]`, no segment faster than a servo's maximum speed, times strictly
    /// increasing from ≥ 0 in whole milliseconds. Lines are those of [`Program::to_csv`].
    pub fn validate<A: ProgramArm<Tick = T>>(&self, arm: &A) -> Vec<Fault> {
        let lines: Vec<usize> = (0..self.keyframes.len())
            .map(|i| self.line_of_keyframe(i))
            .collect();
        let mut faults = Vec::new();
        if self.keyframes.is_empty() {
            faults.push(fault(
                2 + self.preamble.len(),
                None,
                "the program has no keyframes",
            ));
        }
        for (k, &line) in self.keyframes.iter().zip(&lines) {
            if let Err(e) = parse_time(&format!("{}", k.time_s)) {
                faults.push(fault(line, Some("time_s"), e));
            }
        }
        for (i, w) in self.keyframes.windows(2).enumerate() {
            if w[1].time_s <= w[0].time_s {
                faults.push(fault(
                    lines[i + 1],
                    Some("time_s"),
                    format!(
                        "time {:.3} s does not increase (previous keyframe {:.3} s)",
                        w[1].time_s, w[0].time_s
                    ),
                ));
            }
        }
        for (k, &line) in self.keyframes.iter().zip(&lines) {
            if k.label.contains(['\n', '\r']) {
                faults.push(fault(
                    line,
                    Some("label"),
                    "a label must not contain a line break",
                ));
            }
        }
        let complete = faults.is_empty();
        faults.extend(self.validate_lines(&arm.servo_columns(), &lines, complete));
        faults
    }

    fn validate_lines(
        &self,
        servos: &[ServoColumn; SERVO_COUNT],
        lines: &[usize],
        speeds: bool,
    ) -> Vec<Fault> {
        let mut faults = Vec::new();
        for (k, &line) in self.keyframes.iter().zip(lines) {
            for (servo, t) in servos.iter().zip(k.ticks) {
                if servo.min > servo.max {
                    faults.push(fault(
                        line,
                        Some(&servo.name),
                        format!("the arm has no {} servo to command", servo.name),
                    ));
                } else if !servo.contains(t.into()) {
                    faults.push(fault(
                        line,
                        Some(&servo.name),
                        format!(
                            "tick {t} is outside the arm's [min, max] = [{}, {}]",
                            servo.min, servo.max
                        ),
                    ));
                }
            }
        }
        let pairs = if speeds {
            self.keyframes.len().saturating_sub(1)
        } else {
            0
        };
        for (i, w) in self.keyframes.windows(2).take(pairs).enumerate() {
            let dt = w[1].time_s - w[0].time_s;
            // A servo the arm does not have is refused above, row by row.
            for (j, servo) in servos.iter().enumerate().filter(|(_, s)| s.min <= s.max) {
                let dticks = (w[1].ticks[j].to_f64() - w[0].ticks[j].to_f64()).abs();
                let speed = dticks / dt;
                if speed > servo.max_speed_ticks_per_s * SPEED_SLACK {
                    faults.push(fault(
                        lines[i + 1],
                        Some(&servo.name),
                        format!(
                            "{dticks} ticks in {dt:.3} s is {speed:.1} ticks/s, faster than the \
                             servo's maximum {:.1} ticks/s (needs at least {:.3} s)",
                            servo.max_speed_ticks_per_s,
                            dticks / servo.max_speed_ticks_per_s
                        ),
                    ));
                }
            }
        }
        faults
    }

    /// The file text for `arm` (its version and its servos' names in the header). A
    /// program read from a file written by this function writes back byte for byte.
    pub fn to_csv_for<A: ProgramArm<Tick = T>>(&self, arm: &A) -> String {
        self.csv_text(&header(&arm.servo_columns()))
    }

    fn csv_text(&self, header: &str) -> String {
        let mut out = String::with_capacity(64 * (self.keyframes.len() + 8));
        out.push_str(&magic(T::VERSION));
        out.push('\n');
        for l in &self.preamble {
            out.push_str(l);
            out.push('\n');
        }
        out.push_str(&format!("# {COUNT_KEY}: {}\n", self.keyframes.len()));
        out.push_str(header);
        out.push('\n');
        let mut comments = self.body_comments.iter().peekable();
        for (i, k) in self.keyframes.iter().enumerate() {
            while let Some((_, c)) = comments.next_if(|(at, _)| *at <= i) {
                out.push_str(c);
                out.push('\n');
            }
            out.push_str(&format!("{:.3}", k.time_s));
            for t in k.ticks {
                out.push(',');
                out.push_str(&t.to_string());
            }
            out.push(',');
            out.push_str(&quote(&k.label));
            out.push('\n');
        }
        for (_, c) in comments {
            out.push_str(c);
            out.push('\n');
        }
        out.push_str(END);
        out.push('\n');
        out
    }

    /// The file text, after validating the program against `arm`.
    pub fn checked_csv<A: ProgramArm<Tick = T>>(
        &self,
        arm: &A,
        file: &str,
    ) -> Result<String, ProgramError> {
        let faults = self.validate(arm);
        if faults.is_empty() {
            Ok(self.to_csv_for(arm))
        } else {
            Err(ProgramError::Invalid {
                file: file.to_string(),
                faults,
            })
        }
    }

    /// Writes the program to `path` after validating it against `arm`; nothing is written
    /// when it is invalid. The write is atomic (a temporary file in the same directory,
    /// renamed over `path`): on any failure an existing `path` is as it was.
    pub fn write<A: ProgramArm<Tick = T>>(
        &self,
        path: &std::path::Path,
        arm: &A,
    ) -> Result<(), ProgramError> {
        let file = path.display().to_string();
        let text = self.checked_csv(arm, &file)?;
        output::write_atomic(path, text.as_bytes()).map_err(|e| ProgramError::Write {
            file,
            reason: e.to_string(),
        })
    }
}

impl Program {
    /// The file text of a Pioneer program (version 1, [`HEADER`]). A program read from a
    /// file written by this function writes back byte for byte.
    pub fn to_csv(&self) -> String {
        self.csv_text(HEADER)
    }
}

/// A label as a CSV field: quoted only when it must be (comma, quote, line break, or
/// leading `#` or blank that a reader could mistake).
fn quote(label: &str) -> String {
    let needs = label.contains([',', '"', '\n', '\r'])
        || label.starts_with('#')
        || label.starts_with(' ')
        || label.ends_with(' ');
    if needs {
        format!("\"{}\"", label.replace('"', "\"\""))
    } else {
        label.to_string()
    }
}

/// Parses the text without an arm: structure, numbers, columns, time order.
/// Returns the program, the line of each keyframe, and the faults.
fn parse_syntax<T: Tick>(
    text: &str,
    columns: &[ServoColumn; SERVO_COUNT],
) -> (Program<T>, Vec<usize>, Vec<Fault>) {
    let mut program = Program::default();
    let magic = magic(T::VERSION);
    let header = header(columns);
    let mut lines_of = Vec::new();
    let mut faults = Vec::new();
    let mut lines = text.split_inclusive('\n').enumerate().peekable();
    let strip = |l: &str| l.trim_end_matches(['\n', '\r']).to_string();

    match lines.next() {
        Some((_, l)) if strip(l) == magic => {}
        Some((_, l)) => faults.push(fault(1, None, wrong_magic::<T>(&strip(l)))),
        None => {
            faults.push(fault(1, None, "the file is empty"));
            return (program, lines_of, faults);
        }
    }
    while let Some((_, l)) = lines.next_if(|(_, l)| l.starts_with('#')) {
        program.preamble.push(strip(l));
    }
    let header_line = 2 + program.preamble.len();
    // The framing of files written since the keyframe count was added: the count is the
    // last preamble line and the end marker the last line (checked below).
    let framing = program.preamble.last().and_then(|l| declared_count(l));
    if framing.is_some() {
        program.preamble.pop();
    }
    let declared = match framing {
        Some(Ok(count)) => Some(count),
        Some(Err(value)) => {
            faults.push(fault(
                header_line - 1,
                Some(COUNT_KEY),
                format!(
                    "the keyframe count must be a whole number from 0 to {}, got {value:?}",
                    usize::MAX
                ),
            ));
            None
        }
        None => None,
    };
    // The metadata the tools act on must hold what it says.
    for (i, l) in program.preamble.iter().enumerate() {
        if let Some((k, v)) = l.strip_prefix('#').and_then(|m| m.split_once(':'))
            && k.trim() == LINE_TOLERANCE_KEY
            && !v
                .trim()
                .parse::<f64>()
                .is_ok_and(|t| t > 0.0 && t <= MAX_LINE_TOLERANCE_M)
        {
            faults.push(fault(
                2 + i,
                Some(LINE_TOLERANCE_KEY),
                format!(
                    "the straight-line tolerance must be a length above 0 and at most {MAX_LINE_TOLERANCE_M} m, got {:?}",
                    v.trim()
                ),
            ));
        }
    }
    match lines.next() {
        Some((_, l)) if strip(l) == header => {}
        Some((_, l)) => {
            faults.push(fault(
                header_line,
                Some("header"),
                format!(
                    "the header must be exactly {header:?}, found {:?}",
                    strip(l)
                ),
            ));
            return (program, lines_of, faults);
        }
        None => {
            faults.push(fault(
                header_line,
                Some("header"),
                "the header line is missing",
            ));
            return (program, lines_of, faults);
        }
    }
    // The body, line by line from the line after the header: a comment line is kept as
    // it is, a blank line is skipped, a data line is one CSV record (quoted labels).
    let mut previous_ms: Option<u64> = None;
    for (index, raw) in lines {
        let line = index + 1;
        let raw = raw.trim_end_matches(['\n', '\r']);
        if raw.starts_with('#') {
            program
                .body_comments
                .push((program.keyframes.len(), raw.to_string()));
            continue;
        }
        if raw.trim().is_empty() {
            continue;
        }
        // A line without quotes (or a stray carriage return) is its fields split at the
        // commas, as a CSV reader splits it; only the others need the reader, which is
        // slow to set up (made for every line, it took 85 % of reading 100 000 rows).
        let record = if raw.contains(['"', '\r']) {
            let mut reader = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .from_reader(raw.as_bytes());
            let mut record = csv::StringRecord::new();
            match reader.read_record(&mut record) {
                Ok(true) => record,
                Ok(false) => continue,
                Err(e) => {
                    faults.push(fault(line, None, format!("malformed CSV: {e}")));
                    continue;
                }
            }
        } else {
            csv::StringRecord::from(raw.split(',').collect::<Vec<&str>>())
        };
        // A quoted field must close on its own line (labels hold no line breaks).
        if raw.matches('"').count() % 2 == 1 {
            faults.push(fault(
                line,
                Some("label"),
                "a quoted field is not closed on its line",
            ));
            continue;
        }
        if record.len() != COLUMNS {
            let what = if record.len() < COLUMNS {
                "missing"
            } else {
                "extra"
            };
            faults.push(fault(
                line,
                None,
                format!(
                    "{what} columns: expected {COLUMNS} ({header}), found {}",
                    record.len()
                ),
            ));
            continue;
        }
        let mut ok = true;
        let ms = match parse_time(&record[0]) {
            Ok(ms) => Some(ms),
            Err(e) => {
                faults.push(fault(line, Some("time_s"), e));
                ok = false;
                None
            }
        };
        let mut ticks = [T::default(); SERVO_COUNT];
        for (j, servo) in columns.iter().enumerate() {
            let cell = record[j + 1].trim();
            match cell.parse::<i64>() {
                Ok(v) => match u32::try_from(v)
                    .ok()
                    .filter(|v| *v <= T::MAX)
                    .and_then(|v| T::try_from(v).ok())
                {
                    Some(t) => ticks[j] = t,
                    None => {
                        faults.push(fault(
                            line,
                            Some(&servo.name),
                            format!("tick {v} is outside 0..{}", T::MAX),
                        ));
                        ok = false;
                    }
                },
                Err(_) => {
                    faults.push(fault(
                        line,
                        Some(&servo.name),
                        format!("{cell:?} is not an integer tick"),
                    ));
                    ok = false;
                }
            }
        }
        if let (Some(ms), Some(prev)) = (ms, previous_ms)
            && ms <= prev
        {
            faults.push(fault(
                line,
                Some("time_s"),
                format!(
                    "time {:.3} s does not increase (previous keyframe {:.3} s)",
                    ms as f64 / 1000.0,
                    prev as f64 / 1000.0
                ),
            ));
            ok = false;
        }
        if let Some(ms) = ms {
            previous_ms = Some(ms);
        }
        if ok && let Some(ms) = ms {
            program.keyframes.push(Keyframe {
                time_s: ms as f64 / 1000.0,
                ticks,
                label: record[7].to_string(),
            });
            lines_of.push(line);
        }
    }
    // The end marker is framing, not a comment of the program.
    let ended = program
        .body_comments
        .last()
        .is_some_and(|(at, c)| *at == program.keyframes.len() && c.trim_end() == END);
    if ended {
        program.body_comments.pop();
    }
    if let Some(count) = declared {
        let last_line = text.lines().count().max(1);
        if !ended {
            faults.push(fault(
                last_line,
                None,
                format!(
                    "the file is truncated: it does not end with {END:?} \
                     ({} of the {count} keyframes it declares were read)",
                    program.keyframes.len()
                ),
            ));
        } else if faults.is_empty() && count != program.keyframes.len() {
            faults.push(fault(
                header_line - 1,
                Some(COUNT_KEY),
                format!(
                    "the file declares {count} keyframes but holds {}",
                    program.keyframes.len()
                ),
            ));
        }
    }
    if program.keyframes.is_empty() && faults.is_empty() {
        faults.push(fault(header_line, None, "the program has no keyframes"));
    }
    (program, lines_of, faults)
}

/// Why a first line is not this version's: another version's program (for another kind
/// of arm), or not a program at all.
fn wrong_magic<T: Tick>(found: &str) -> String {
    let expected = magic(T::VERSION);
    let kind = |v: u8| match v {
        1 => "the Pioneer's 8-bit ticks",
        _ => "a chain arm's 12-bit ticks",
    };
    match [1u8, 2].into_iter().find(|v| found == magic(*v)) {
        Some(v) => format!(
            "the first line must be {expected:?} for this arm ({}), found {found:?}: a \
             version {v} program ({}), for another kind of arm; give the --arm it was \
             written for",
            kind(T::VERSION),
            kind(v),
        ),
        None => format!("the first line must be {expected:?}, found {found:?}"),
    }
}

/// The keyframe count of a framing line `# keyframes: N`: `None` when the line is not
/// one, `Err` with the value as written when its value is not a count (`-1`, a number
/// beyond `usize`, text).
fn declared_count(line: &str) -> Option<Result<usize, String>> {
    let (k, v) = line.strip_prefix('#')?.split_once(':')?;
    if k.trim() != COUNT_KEY {
        return None;
    }
    let v = v.trim();
    Some(
        v.parse()
            .ok()
            .filter(|_| v.bytes().all(|b| b.is_ascii_digit()))
            .ok_or_else(|| v.to_string()),
    )
}
