//! `run --read-back`: the ticks a chain arm's servos reached at each calibration pose,
//! written into a copy of the measurements template `calibrate --plan` wrote beside its
//! program (`<stem>-read-back.csv`; the template stays as it was).
//!
//! The template's rows are `label,<joint ticks>,x,y,z`. A row's pose is the program's
//! keyframe of its label; where the program dwells there (`<label> done`, as
//! `calibrate --plan` writes), the ticks are those the servos report when the dwell is
//! over. The x, y, z a user has filled in are kept; a row the run did not reach keeps
//! its planned ticks and is named in a comment.

use std::path::{Path, PathBuf};

use arm::chain::ChainArm;
use executor::log::Row;
use program::Program;

use crate::error::CliError;

/// The largest template read \[bytes\]: a few hundred rows are a few kilobytes.
const MAX_TEMPLATE_BYTES: u64 = 16 << 20;

/// A measurements template, read and matched to the program's keyframes.
pub(crate) struct Template {
    path: PathBuf,
    /// Every line, as read.
    lines: Vec<String>,
    /// The data rows: (line index, label, the keyframe whose reached ticks fill it).
    rows: Vec<(usize, String, usize)>,
    /// How many joints the rows carry after the label.
    joints: usize,
}

/// A template with the read-back ticks in it.
pub(crate) struct Filled {
    /// The file's new text.
    pub text: String,
    /// The labels read back.
    pub read: Vec<String>,
    /// The labels the run did not reach.
    pub missing: Vec<String>,
}

impl Filled {
    /// In one line.
    pub(crate) fn summary(&self) -> String {
        if self.missing.is_empty() {
            format!(
                "read back the servos' ticks at all {} poses",
                self.read.len()
            )
        } else {
            format!(
                "read back the servos' ticks at {} of {} poses; not reached (planned ticks \
                 kept): {}",
                self.read.len(),
                self.read.len() + self.missing.len(),
                self.missing.join(", ")
            )
        }
    }
}

impl Template {
    /// Where the read-back is written: `<stem>-read-back.csv` beside the template.
    pub(crate) fn read_back_path(&self) -> PathBuf {
        let stem = self
            .path
            .file_stem()
            .map_or_else(|| "measurements".into(), |s| s.to_string_lossy());
        self.path.with_file_name(format!("{stem}-read-back.csv"))
    }

    /// Reads `path` and matches each row to a keyframe of `program`; refused with the
    /// line and the reason when the header does not name the arm's joints, a row has the
    /// wrong number of fields, or a label is not a keyframe.
    pub(crate) fn read(
        path: &Path,
        arm: &ChainArm,
        program: &Program<u16>,
    ) -> Result<Template, CliError> {
        let text = super::read_input_capped(path, MAX_TEMPLATE_BYTES)?;
        let bad = |line: usize, reason: String| CliError::BadArgument {
            flag: "--read-back",
            reason: format!("{}:{}: {reason}", path.display(), line + 1),
        };
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let names: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
        let expected = format!("label,{},x,y,z", names.join(","));
        let mut header = None;
        let mut rows = Vec::new();
        for (i, line) in lines.iter().enumerate() {
            let l = line.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if header.is_none() {
                if l != expected {
                    return Err(bad(
                        i,
                        format!("the header must be {expected:?} (the arm's joints), got {l:?}"),
                    ));
                }
                header = Some(i);
                continue;
            }
            let fields: Vec<&str> = l.split(',').collect();
            if fields.len() != names.len() + 4 {
                return Err(bad(
                    i,
                    format!(
                        "{} fields, the header has {}",
                        fields.len(),
                        names.len() + 4
                    ),
                ));
            }
            let label = fields[0].trim().to_string();
            let at = |want: &str| program.keyframes.iter().position(|k| k.label == want);
            let Some(k) = at(&format!("{label} done")).or_else(|| at(&label)) else {
                return Err(bad(
                    i,
                    format!(
                        "{label:?} is not a keyframe of the program (nor {:?})",
                        format!("{label} done")
                    ),
                ));
            };
            rows.push((i, label, k));
        }
        if header.is_none() {
            return Err(bad(0, format!("no header line {expected:?}")));
        }
        if rows.is_empty() {
            return Err(bad(0, "no poses to read back".to_string()));
        }
        Ok(Template {
            path: path.to_path_buf(),
            lines,
            rows,
            joints: names.len(),
        })
    }

    /// The template with each row's ticks replaced by those the log's `reached` row of
    /// its keyframe reports.
    pub(crate) fn fill(self, log: &[Row]) -> Filled {
        let mut lines = self.lines;
        let mut read = Vec::new();
        let mut missing = Vec::new();
        for (i, label, k) in &self.rows {
            let reported = log
                .iter()
                .filter(|r| r.event == "reached" && r.keyframe == Some(*k))
                .find_map(|r| r.reported);
            let Some(ticks) = reported else {
                missing.push(label.clone());
                continue;
            };
            let fields: Vec<String> = lines[*i].trim().split(',').map(str::to_string).collect();
            let mut new = vec![fields[0].clone()];
            new.extend(ticks.iter().take(self.joints).map(u16::to_string));
            new.extend(fields[1 + self.joints..].iter().cloned());
            lines[*i] = new.join(",");
            read.push(label.clone());
        }
        let mut text = String::from(
            "# Joint ticks read back from the servos (pioneer-arm run --read-back) at the end of\n\
             # each pose's dwell: the positions the arm reached, which the fit uses.\n",
        );
        if !missing.is_empty() {
            text.push_str(&format!(
                "# Not reached by the run (planned ticks kept): {}\n",
                missing.join(", ")
            ));
        }
        for l in lines {
            text.push_str(&l);
            text.push('\n');
        }
        Filled {
            text,
            read,
            missing,
        }
    }
}
