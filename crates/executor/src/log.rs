//! The execution log: a CSV row for everything that happened, flushed as it happens.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The log's column header.
pub const HEADER: &str = "wall_s,program_s,event,keyframe,label,cmd_base,cmd_shoulder,cmd_elbow,cmd_wrist_roll,cmd_wrist_pitch,cmd_gripper,rep_base,rep_shoulder,rep_elbow,rep_wrist_roll,rep_wrist_pitch,rep_gripper";

/// One log row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Seconds since the run started.
    pub wall_s: f64,
    /// Program time \[s\] (negative before the program starts).
    pub program_s: f64,
    /// `status`, `sent`, `reached`, `hold`, `fault`, `stop`, `connect`, `done`…
    pub event: String,
    /// The keyframe concerned.
    pub keyframe: Option<usize>,
    /// Its label, or the event's detail.
    pub label: String,
    /// Commanded positions (the program's interpolation at `program_s`) \[ticks\].
    pub commanded: Option<[f64; 6]>,
    /// Reported positions (last status, or the servos' read-back) \[ticks\].
    pub reported: Option<[u16; 6]>,
}

impl Row {
    /// A row with no positions.
    pub fn new(
        wall_s: f64,
        program_s: f64,
        event: &str,
        keyframe: Option<usize>,
        label: impl Into<String>,
    ) -> Row {
        Row {
            wall_s,
            program_s,
            event: event.to_string(),
            keyframe,
            label: label.into(),
            commanded: None,
            reported: None,
        }
    }

    /// The row with the commanded positions \[ticks\].
    pub fn commanded(mut self, commanded: Option<[f64; 6]>) -> Row {
        self.commanded = commanded;
        self
    }

    /// The row with the reported positions \[ticks\].
    pub fn reported<T: Copy + Into<u16>>(mut self, reported: Option<[T; 6]>) -> Row {
        self.reported = reported.map(|r| r.map(Into::into));
        self
    }
}

/// Where the rows go: a file (flushed row by row) and memory.
#[derive(Debug)]
pub struct Log {
    file: Option<BufWriter<File>>,
    rows: Vec<Row>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl Log {
    /// A log kept in memory only.
    pub fn memory() -> Log {
        Log {
            file: None,
            rows: Vec::new(),
        }
    }

    /// A log written to `path` (created or truncated) and kept in memory.
    pub fn to_file(path: &Path) -> std::io::Result<Log> {
        Log::to_file_with(path, HEADER)
    }

    /// The column header of a log of servos named `servos` (a chain arm's joints):
    /// `cmd_<name>` and `rep_<name>` for each.
    pub fn header_for(servos: &[&str; 6]) -> String {
        let mut h = "wall_s,program_s,event,keyframe,label".to_string();
        for prefix in ["cmd", "rep"] {
            for s in servos {
                h.push_str(&format!(",{prefix}_{}", csv_field(s)));
            }
        }
        h
    }

    /// [`Log::create`] with the columns named for `servos` ([`Log::header_for`]).
    pub fn create_for(path: &Path, servos: &[&str; 6]) -> std::io::Result<Log> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        Log::to_file_with(path, &Log::header_for(servos))
    }

    fn to_file_with(path: &Path, header: &str) -> std::io::Result<Log> {
        let mut f = BufWriter::new(File::create(path)?);
        writeln!(f, "{header}")?;
        f.flush()?;
        Ok(Log {
            file: Some(f),
            rows: Vec::new(),
        })
    }

    /// [`Log::to_file`], making the file's directory first when it is missing.
    pub fn create(path: &Path) -> std::io::Result<Log> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        Log::to_file(path)
    }

    /// Appends a row (and writes it through to the file).
    pub fn push(&mut self, row: Row) {
        if let Some(f) = &mut self.file {
            let cmd = row.commanded.map_or_else(
                || vec![String::new(); 6],
                |c| c.iter().map(|v| format!("{v:.2}")).collect(),
            );
            let rep = row.reported.map_or_else(
                || vec![String::new(); 6],
                |r| r.iter().map(u16::to_string).collect(),
            );
            let line = format!(
                "{:.3},{:.3},{},{},{},{},{}",
                row.wall_s,
                row.program_s,
                csv_field(&row.event),
                row.keyframe.map(|k| k.to_string()).unwrap_or_default(),
                csv_field(&row.label),
                cmd.join(","),
                rep.join(",")
            );
            // A failing log write must not stop the arm mid-move; the rows stay in memory.
            let _ = writeln!(f, "{line}").and_then(|()| f.flush());
        }
        self.rows.push(row);
    }

    /// Every row so far.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }
}
