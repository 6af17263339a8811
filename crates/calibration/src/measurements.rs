//! The measurements file: one measured pose per row, the five joint ticks and the tool
//! point in the measurement frame \[m\], optionally the approach direction; every fault
//! located by file, line and column.
//!
//! ```text
//! # comments start with '#'
//! label,base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z
//! measure 01,127,160,190,127,80,0.2714,0.0132,0.0815
//! ```
//! Columns are found by their header name, in any order: `base`, `shoulder`, `elbow`,
//! `wrist_roll`, `wrist_pitch` (integer ticks 0..255) and `x`, `y`, `z` are required;
//! `label` (free text) and `ax`, `ay`, `az` (the approach direction z_T, all three or
//! none; normalised on reading) are optional.

use std::fmt;

use arm::JOINT_COUNT;
use nalgebra::Vector3;
use program::Tick;

/// A measured point farther than this from the measurement frame's origin is refused
/// \[m\]: the arm reaches under half a metre, so such a value is a wrong unit (mm for m)
/// or a typing error, not a measurement.
pub const MAX_DISTANCE_M: f64 = 3.0;

const TICK_COLUMNS: [&str; JOINT_COUNT] =
    ["base", "shoulder", "elbow", "wrist_roll", "wrist_pitch"];
const POINT_COLUMNS: [&str; 3] = ["x", "y", "z"];
const APPROACH_COLUMNS: [&str; 3] = ["ax", "ay", "az"];

/// One measured pose (`u8` ticks for the Pioneer, `u16` for a chain arm's servos).
#[derive(Debug, Clone, PartialEq)]
pub struct Pose<T: Tick = u8> {
    /// The line of the file it came from (1-based).
    pub line: usize,
    /// The label column (empty when absent).
    pub label: String,
    /// Ticks of servos 1–5.
    pub ticks: [T; JOINT_COUNT],
    /// The measured tool point in the measurement frame \[m\].
    pub meas_p_tool: Vector3<f64>,
    /// The measured approach direction z_T in the measurement frame (unit), if given.
    pub meas_approach: Option<Vector3<f64>>,
}

/// A measurements file, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements<T: Tick = u8> {
    /// The file name used in messages.
    pub file: String,
    /// The poses in file order.
    pub poses: Vec<Pose<T>>,
}

/// What is wrong with a measurements file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasurementErrorKind {
    /// The CSV itself is malformed.
    #[error("{0}")]
    Csv(String),
    /// The header lacks a required column.
    #[error("the header has no `{0}` column")]
    MissingColumn(String),
    /// A column name appears twice.
    #[error("column `{0}` is {1}")]
    BadColumn(String, &'static str),
    /// A column name that is none of the columns this arm's file takes (listed).
    #[error("not a known column; the columns are {0}")]
    UnknownColumn(String),
    /// Some but not all of `ax`, `ay`, `az` are there.
    #[error("the approach direction needs all of `ax`, `ay`, `az`")]
    ApproachIncomplete,
    /// A row has a different number of fields than the header.
    #[error("expected {expected} fields as in the header, found {found}")]
    FieldCount {
        /// Fields in the header.
        expected: usize,
        /// Fields in the row.
        found: usize,
    },
    /// A required field is empty.
    #[error("the field is empty")]
    Empty,
    /// A tick that is not an integer.
    #[error("{0:?} is not an integer tick")]
    NotATick(String),
    /// A tick outside 0..max (255 for the Pioneer, 4095 for a chain arm).
    #[error("tick {0} is outside 0..{1}")]
    TickOutOfRange(i64, u32),
    /// A coordinate that is not a number.
    #[error("{0:?} is not a number")]
    NotANumber(String),
    /// A coordinate that is not finite.
    #[error("must be a finite number, got {0}")]
    NotFinite(f64),
    /// A point too far away to be a measurement of this arm.
    #[error(
        "the point is {distance_m:.3} m from the measurement frame's origin (at most {max_m} m: \
         coordinates are in metres)"
    )]
    TooFar {
        /// Its distance \[m\].
        distance_m: f64,
        /// The limit \[m\].
        max_m: f64,
    },
    /// A coordinate beyond the distance any measurement of this arm can have, as written.
    #[error(
        "{value} m is outside ±{max_m} m: a measured point lies within {max_m} m of the \
         measurement frame's origin (coordinates are in metres)"
    )]
    CoordinateOutOfRange {
        /// The coordinate as written in the file.
        value: String,
        /// The limit \[m\].
        max_m: f64,
    },
    /// An approach direction of (near) zero length.
    #[error("the approach direction has length {0:e}; it must be a direction")]
    ZeroApproach(f64),
    /// The file holds no pose.
    #[error("the file holds no measured pose")]
    NoPoses,
}

/// A fault in a measurements file, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementError {
    /// The file.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column and its header name, when known.
    pub column: Option<(usize, String)>,
    /// What is wrong.
    pub kind: MeasurementErrorKind,
}

impl fmt::Display for MeasurementError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some((c, name)) = &self.column {
            write!(f, ":{c}: column `{name}`")?;
        }
        write!(f, ": {}", self.kind)
    }
}

impl std::error::Error for MeasurementError {}

/// The fields of one CSV line (quotes allowed, fields trimmed).
fn split(line: &str) -> Result<csv::StringRecord, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(line.as_bytes());
    match reader.records().next() {
        Some(Ok(r)) => Ok(r),
        Some(Err(e)) => Err(e.to_string()),
        None => Ok(csv::StringRecord::new()),
    }
}

/// Column positions found in the header.
struct Columns {
    names: Vec<String>,
    ticks: [usize; JOINT_COUNT],
    point: [usize; 3],
    approach: Option<[usize; 3]>,
    label: Option<usize>,
}

fn find(names: &[String], want: &str) -> Option<usize> {
    names.iter().position(|n| n == want)
}

impl Measurements {
    /// Reads a measurements text of the Pioneer (its five joint servos' columns, ticks
    /// 0..255); `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Measurements, MeasurementError> {
        Measurements::parse_columns(text, file, &TICK_COLUMNS)
    }
}

impl<T: Tick> Measurements<T> {
    /// Reads a measurements text whose tick columns are `tick_columns` (a chain arm's
    /// joint names), ticks 0..[`Tick::MAX`]; `file` names it in errors.
    pub fn parse_columns(
        text: &str,
        file: &str,
        tick_columns: &[&str; JOINT_COUNT],
    ) -> Result<Measurements<T>, MeasurementError> {
        let err = |line: Option<usize>, column: Option<(usize, String)>, kind| MeasurementError {
            file: file.to_string(),
            line,
            column,
            kind,
        };
        // A byte order mark is no part of the first line, be it a comment or the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // Lines are counted here, not by the CSV reader (which does not count comment
        // lines): one record per line, comments and blank lines skipped.
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((header_line, header)) = lines.next() else {
            return Err(err(None, None, MeasurementErrorKind::NoPoses));
        };
        let headers = split(header)
            .map_err(|e| err(Some(header_line), None, MeasurementErrorKind::Csv(e)))?;
        let names: Vec<String> = headers.iter().map(str::to_string).collect();
        let known: Vec<&str> = tick_columns
            .iter()
            .chain(&POINT_COLUMNS)
            .chain(&APPROACH_COLUMNS)
            .chain(&["label"])
            .copied()
            .collect();
        for (i, n) in names.iter().enumerate() {
            let at = Some((i + 1, n.clone()));
            if !known.contains(&n.as_str()) {
                return Err(err(
                    Some(header_line),
                    at,
                    MeasurementErrorKind::UnknownColumn(known.join(", ")),
                ));
            }
            if names[..i].contains(n) {
                return Err(err(
                    Some(header_line),
                    at,
                    MeasurementErrorKind::BadColumn(n.clone(), "given twice"),
                ));
            }
        }
        let need = |c: &'static str| {
            find(&names, c).ok_or_else(|| {
                err(
                    Some(header_line),
                    None,
                    MeasurementErrorKind::MissingColumn(c.to_string()),
                )
            })
        };
        let mut ticks = [0; JOINT_COUNT];
        for (slot, c) in ticks.iter_mut().zip(tick_columns) {
            *slot = find(&names, c).ok_or_else(|| {
                err(
                    Some(header_line),
                    None,
                    MeasurementErrorKind::MissingColumn(c.to_string()),
                )
            })?;
        }
        let mut point = [0; 3];
        for (slot, c) in point.iter_mut().zip(POINT_COLUMNS) {
            *slot = need(c)?;
        }
        let approach_found: Vec<Option<usize>> =
            APPROACH_COLUMNS.iter().map(|c| find(&names, c)).collect();
        let approach = match approach_found.as_slice() {
            [Some(a), Some(b), Some(c)] => Some([*a, *b, *c]),
            [None, None, None] => None,
            _ => {
                return Err(err(
                    Some(header_line),
                    None,
                    MeasurementErrorKind::ApproachIncomplete,
                ));
            }
        };
        let cols = Columns {
            label: find(&names, "label"),
            names,
            ticks,
            point,
            approach,
        };
        let mut poses = Vec::new();
        for (line, text) in lines {
            let record =
                split(text).map_err(|e| err(Some(line), None, MeasurementErrorKind::Csv(e)))?;
            poses.push(cols.pose(&record, line, file)?);
        }
        if poses.is_empty() {
            return Err(err(None, None, MeasurementErrorKind::NoPoses));
        }
        Ok(Measurements {
            file: file.to_string(),
            poses,
        })
    }
}

impl Columns {
    fn pose<T: Tick>(
        &self,
        record: &csv::StringRecord,
        line: usize,
        file: &str,
    ) -> Result<Pose<T>, MeasurementError> {
        let at = |i: usize, kind| MeasurementError {
            file: file.to_string(),
            line: Some(line),
            column: Some((i + 1, self.names[i].clone())),
            kind,
        };
        if record.len() != self.names.len() {
            return Err(MeasurementError {
                file: file.to_string(),
                line: Some(line),
                column: None,
                kind: MeasurementErrorKind::FieldCount {
                    expected: self.names.len(),
                    found: record.len(),
                },
            });
        }
        let field = |i: usize| -> Result<&str, MeasurementError> {
            let s = record.get(i).unwrap_or("");
            if s.is_empty() {
                Err(at(i, MeasurementErrorKind::Empty))
            } else {
                Ok(s)
            }
        };
        let number = |i: usize| -> Result<f64, MeasurementError> {
            let s = field(i)?;
            let v: f64 = s
                .parse()
                .map_err(|_| at(i, MeasurementErrorKind::NotANumber(s.to_string())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(at(i, MeasurementErrorKind::NotFinite(v)))
            }
        };
        let mut ticks = [T::default(); JOINT_COUNT];
        for (slot, &i) in ticks.iter_mut().zip(&self.ticks) {
            let s = field(i)?;
            let v: i64 = s
                .parse()
                .map_err(|_| at(i, MeasurementErrorKind::NotATick(s.to_string())))?;
            *slot = u32::try_from(v)
                .ok()
                .filter(|v| *v <= T::MAX)
                .and_then(|v| T::try_from(v).ok())
                .ok_or_else(|| at(i, MeasurementErrorKind::TickOutOfRange(v, T::MAX)))?;
        }
        let p = Vector3::new(
            number(self.point[0])?,
            number(self.point[1])?,
            number(self.point[2])?,
        );
        // Each coordinate first, as written: the norm of 1e308 overflows to inf.
        for &i in &self.point {
            if number(i)?.abs() > MAX_DISTANCE_M {
                return Err(at(
                    i,
                    MeasurementErrorKind::CoordinateOutOfRange {
                        value: field(i)?.to_string(),
                        max_m: MAX_DISTANCE_M,
                    },
                ));
            }
        }
        if p.norm().is_nan() || p.norm() > MAX_DISTANCE_M {
            // Located at the coordinate with the largest magnitude.
            let worst = (0..3)
                .max_by(|&a, &b| p[a].abs().total_cmp(&p[b].abs()))
                .unwrap_or(0);
            return Err(at(
                self.point[worst],
                MeasurementErrorKind::TooFar {
                    distance_m: p.norm(),
                    max_m: MAX_DISTANCE_M,
                },
            ));
        }
        let approach = match self.approach {
            None => None,
            Some(c) => {
                let a = Vector3::new(number(c[0])?, number(c[1])?, number(c[2])?);
                let n = a.norm();
                // Scaled by its largest component before it is normalised: the squares of
                // 1e308 overflow; a length below 1e-6 is no direction.
                let scale = a.amax();
                if !(scale > 0.0 && n > 1e-6) {
                    return Err(at(c[0], MeasurementErrorKind::ZeroApproach(n)));
                }
                Some((a / scale).normalize())
            }
        };
        Ok(Pose {
            line,
            label: self
                .label
                .and_then(|i| record.get(i))
                .unwrap_or("")
                .to_string(),
            ticks,
            meas_p_tool: p,
            meas_approach: approach,
        })
    }
}

/// The measurement template header (no approach columns).
pub const TEMPLATE_HEADER: &str = "label,base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z";

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# a comment\nlabel,base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z\n\
                        p1,127,160,190,127,80,0.27,0.01,0.08\n# between\n\
                        p2,100,150,180,140,90,0.25,-0.02,0.1\n";

    fn fault(text: &str) -> MeasurementError {
        match Measurements::parse(text, "m.csv") {
            Ok(m) => panic!("accepted: {m:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn a_good_file_reads_with_its_lines() {
        let m = Measurements::parse(GOOD, "m.csv").expect("valid");
        assert_eq!(m.poses.len(), 2);
        assert_eq!(m.poses[0].line, 3);
        assert_eq!(m.poses[1].line, 5);
        assert_eq!(m.poses[1].ticks, [100, 150, 180, 140, 90]);
        assert_eq!(m.poses[1].meas_p_tool, Vector3::new(0.25, -0.02, 0.1));
        assert_eq!(m.poses[1].label, "p2");
    }

    #[test]
    fn columns_in_another_order_with_an_approach_are_read() {
        let t = "z,y,x,wrist_pitch,wrist_roll,elbow,shoulder,base,az,ay,ax\n0.1,0.2,0.3,1,2,3,4,5,0,0,-2\n";
        let m = Measurements::parse(t, "m.csv").expect("valid");
        assert_eq!(m.poses[0].ticks, [5, 4, 3, 2, 1]);
        assert_eq!(m.poses[0].meas_p_tool, Vector3::new(0.3, 0.2, 0.1));
        assert_eq!(m.poses[0].meas_approach, Some(Vector3::new(-1.0, 0.0, 0.0)));
    }

    #[test]
    fn every_bad_field_is_located_by_line_and_column() {
        let h = "label,base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z\n";
        let cases: [(&str, usize, usize, &str); 10] = [
            ("a,127,160,,127,80,0.2,0.0,0.1", 2, 4, "empty"),
            ("a,127,160,1x0,127,80,0.2,0.0,0.1", 2, 4, "integer"),
            ("a,127,160,190,256,80,0.2,0.0,0.1", 2, 5, "outside 0..255"),
            ("a,127,160,190,-1,80,0.2,0.0,0.1", 2, 5, "outside 0..255"),
            ("a,127,160,190,127,80,0.2,abc,0.1", 2, 8, "not a number"),
            ("a,127,160,190,127,80,0.2,NaN,0.1", 2, 8, "finite"),
            ("a,127,160,190,127,80,0.2,inf,0.1", 2, 8, "finite"),
            ("a,127,160,190,127,80,0.2,0.0,10.0", 2, 9, "outside ±3 m"),
            (
                "a,127,160,190,127,80,2.0,2.0,2.5",
                2,
                9,
                "from the measurement frame",
            ),
            ("a,127,160,190,127,80,1e308,0.0,0.1", 2, 7, "outside ±3 m"),
        ];
        for (row, line, col, words) in cases {
            let e = fault(&format!("{h}{row}\n"));
            assert_eq!(e.line, Some(line), "{row}: {e}");
            assert_eq!(e.column.as_ref().map(|c| c.0), Some(col), "{row}: {e}");
            assert!(e.to_string().contains(words), "{row}: {e}");
            assert!(
                e.to_string()
                    .starts_with(&format!("m.csv:{line}:{col}: column `")),
                "{e}"
            );
        }
        // Tiny numbers are numbers.
        let m =
            Measurements::parse(&format!("{h}a,1,2,3,4,5,1e-320,0,0\n"), "m.csv").expect("valid");
        assert_eq!(m.poses[0].meas_p_tool.x, 1e-320);
    }

    #[test]
    fn a_byte_order_mark_before_a_comment_line_is_not_part_of_the_file() {
        let m = Measurements::parse(&format!("\u{feff}{GOOD}"), "m.csv").expect("valid");
        assert_eq!(m.poses.len(), 2);
        assert_eq!(m.poses[0].line, 3);
        // Before the header itself too.
        let header = GOOD.trim_start_matches("# a comment\n");
        let m = Measurements::parse(&format!("\u{feff}{header}"), "m.csv").expect("valid");
        assert_eq!(m.poses[1].line, 4);
    }

    #[test]
    fn a_huge_coordinate_is_reported_as_given_with_the_range() {
        let h = "label,base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z,ax,ay,az\n";
        for (row, col) in [
            ("a,1,2,3,4,5,1e308,0.0,0.1,0,0,1", 7),
            ("a,1,2,3,4,5,0.1,-1.7976931348623157e308,0.1,0,0,1", 8),
            ("a,1,2,3,4,5,1e200,1e200,1e200,0,0,1", 7),
        ] {
            let e = fault(&format!("{h}{row}\n")).to_string();
            assert!(!e.contains("inf"), "{e}");
            assert!(e.starts_with(&format!("m.csv:2:{col}: column `")), "{e}");
            assert!(e.contains("outside ±3 m"), "{e}");
            assert!(e.contains("e308") || e.contains("e200"), "{e}");
        }
        // An approach of huge components is a direction, scaled before it is normalised.
        let m = Measurements::parse(&format!("{h}a,1,2,3,4,5,0.1,0.1,0.1,0,0,-1e308\n"), "m.csv")
            .expect("valid");
        assert_eq!(m.poses[0].meas_approach, Some(Vector3::new(0.0, 0.0, -1.0)));
    }

    #[test]
    fn bad_headers_and_rows_are_refused() {
        let e = fault("base,shoulder,elbow,wrist_roll,x,y,z\n1,2,3,4,5,6,7\n");
        assert_eq!(
            e.kind,
            MeasurementErrorKind::MissingColumn("wrist_pitch".into())
        );
        let e = fault("base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z,q\n");
        assert!(
            matches!(e.kind, MeasurementErrorKind::UnknownColumn(ref known)
            if known == "base, shoulder, elbow, wrist_roll, wrist_pitch, x, y, z, ax, ay, az, label")
        );
        assert_eq!(e.column, Some((9, "q".to_string())));
        let e = fault("base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z,ax\n");
        assert_eq!(e.kind, MeasurementErrorKind::ApproachIncomplete);
        let e = fault("base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z\n1,2,3,4,5,0.1,0.1\n");
        assert_eq!(e.line, Some(2));
        assert!(matches!(
            e.kind,
            MeasurementErrorKind::FieldCount {
                expected: 8,
                found: 7
            }
        ));
        let e = fault("base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z\n# nothing\n");
        assert_eq!(e.kind, MeasurementErrorKind::NoPoses);
        let e = fault(
            "base,shoulder,elbow,wrist_roll,wrist_pitch,x,y,z,ax,ay,az\n1,2,3,4,5,0.1,0.1,0.1,0,0,0\n",
        );
        assert!(matches!(e.kind, MeasurementErrorKind::ZeroApproach(_)));
    }
}
