//! A plan's summary as it is reported: its verdict, its moves grouped by label, and its
//! JSON (the keys of `pick-place --json`).
//!
//! The verdict measures what the arm executes: the tool point of the written ticks at
//! every grasp and release against its pick or place point and the task's target
//! tolerance, every descent and lift (the joint-interpolated motion of its written ticks)
//! against the line tolerance, and the clearance the program check proved against the
//! margin. A plan meets its tolerance when all three hold; one that does not is still
//! written, and the verdict says so.

use std::fmt;

use arm::Arm;
use nalgebra::Vector3;
use program::{Constraint, Program};
use serde_json::{Value, json};

use super::plan::{QuantisationError, Summary};
use super::task::Task;
use crate::path::max_deviation_from_line;

/// The pick or place point farthest from the tool point of its written ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstTarget {
    /// The object.
    pub object: String,
    /// "pick" or "place".
    pub point: &'static str,
    /// Distance between the point and the tool point of the written ticks \[m\].
    pub error_m: f64,
}

/// A plan against its tolerances. Lengths \[m\].
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The task's tolerance on the pick and place points (`[motion] target_tolerance_m`).
    pub tolerance_m: f64,
    /// Pick and place points (two per object).
    pub targets: usize,
    /// Points farther than the tolerance from the tool point of their written ticks.
    pub targets_over_tolerance: usize,
    /// The farthest of them (`None` for a task without objects).
    pub worst_target: Option<WorstTarget>,
    /// The task's tolerance on the straight descents and lifts (`[motion]
    /// line_tolerance_m`).
    pub line_tolerance_m: f64,
    /// Descents and lifts in the program.
    pub lines: usize,
    /// Those whose motion strays farther than the line tolerance from the straight line.
    pub lines_over_tolerance: usize,
    /// The largest distance from its straight line over every descent and lift.
    pub worst_line_deviation_m: f64,
    /// The clearance margin (`[motion] clearance_m`).
    pub clearance_margin_m: f64,
    /// The least clearance the margin applies to, at the commanded states (infinite where
    /// nothing it applies to is within reach).
    pub least_clearance_at_states_m: f64,
    /// The proven lower bound on it between the commanded states too.
    pub least_clearance_bound_m: f64,
    /// The bound at or above the margin.
    pub clearance_meets_margin: bool,
    /// Every point within the tolerance, every line within its tolerance and the
    /// clearance at or above the margin.
    pub meets_tolerance: bool,
}

impl Verdict {
    /// The verdict of `program`, planned for `task` on `arm`: `targets` the tool point's
    /// distance from each pick and place point (FK of the written ticks), the clearances
    /// those the program check found (at the commanded states, and the bound between
    /// them). Each descent and lift is measured here, the same way the planner holds it:
    /// from the tool point of the keyframe before it to that of its last keyframe.
    pub fn measure(
        arm: &Arm,
        task: &Task,
        program: &Program,
        targets: &[QuantisationError],
        least_clearance_at_states_m: f64,
        least_clearance_bound_m: f64,
    ) -> Verdict {
        let tolerance_m = task.motion.target_tolerance_m;
        let line_tolerance_m = task.motion.line_tolerance_m;
        let worst_target = targets
            .iter()
            .max_by(|a, b| a.error_m.total_cmp(&b.error_m))
            .map(|q| WorstTarget {
                object: q.object.clone(),
                point: q.point,
                error_m: q.error_m,
            });
        let targets_over_tolerance = targets.iter().filter(|q| q.error_m > tolerance_m).count();
        let (lines, lines_over_tolerance, worst_line_deviation_m) = line_deviations(arm, program)
            .into_iter()
            .fold((0, 0, 0.0_f64), |(n, over, worst), d| {
                (
                    n + 1,
                    over + usize::from(d > line_tolerance_m),
                    worst.max(d),
                )
            });
        let clearance_margin_m = task.motion.clearance_m;
        let clearance_meets_margin = least_clearance_bound_m >= clearance_margin_m;
        Verdict {
            tolerance_m,
            targets: targets.len(),
            targets_over_tolerance,
            worst_target,
            line_tolerance_m,
            lines,
            lines_over_tolerance,
            worst_line_deviation_m,
            clearance_margin_m,
            least_clearance_at_states_m,
            least_clearance_bound_m,
            clearance_meets_margin,
            meets_tolerance: targets_over_tolerance == 0
                && lines_over_tolerance == 0
                && clearance_meets_margin,
        }
    }

    /// The verdict as the `verdict` object of the JSON: its parts, lengths in metres
    /// (`null` where nothing was within reach).
    pub fn to_json(&self) -> Value {
        json!({
            "meets_tolerance": self.meets_tolerance,
            "targets": {
                "count": self.targets,
                "tolerance_m": self.tolerance_m,
                "over": self.targets_over_tolerance,
                "worst": self.worst_target.as_ref().map(|w| json!({
                    "object": w.object,
                    "point": w.point,
                    "error_m": w.error_m,
                })),
                "meets": self.targets_over_tolerance == 0,
            },
            "lines": {
                "count": self.lines,
                "tolerance_m": self.line_tolerance_m,
                "over": self.lines_over_tolerance,
                "worst_deviation_m": self.worst_line_deviation_m,
                "meets": self.lines_over_tolerance == 0,
            },
            "clearance": {
                "margin_m": self.clearance_margin_m,
                "least_at_states_m": json_m(self.least_clearance_at_states_m),
                "proven_bound_m": json_m(self.least_clearance_bound_m),
                "meets": self.clearance_meets_margin,
            },
        })
    }

    /// The three parts in words, one line each: the pick and place points, the descents
    /// and lifts, the clearance.
    pub fn parts(&self) -> [String; 3] {
        let tol = self.tolerance_m * 1e3;
        let worst = self.worst_target.as_ref().map_or(String::new(), |w| {
            format!(
                " (worst {:.3} mm, {} {})",
                w.error_m * 1e3,
                w.object,
                w.point
            )
        });
        let targets = if self.targets_over_tolerance == 0 {
            format!(
                "pick and place points: all {} within {tol:.3} mm of the tool point of their ticks{worst}",
                self.targets
            )
        } else {
            format!(
                "pick and place points: {} of {} farther than {tol:.3} mm from the tool point of their ticks{worst}",
                self.targets_over_tolerance, self.targets
            )
        };
        let lines = format!(
            "descents and lifts: {} of {} farther than {:.3} mm from straight (worst {:.3} mm)",
            self.lines_over_tolerance,
            self.lines,
            self.line_tolerance_m * 1e3,
            self.worst_line_deviation_m * 1e3
        );
        let lines = if self.lines_over_tolerance == 0 {
            format!(
                "descents and lifts: all {} within {:.3} mm of straight (worst {:.3} mm)",
                self.lines,
                self.line_tolerance_m * 1e3,
                self.worst_line_deviation_m * 1e3
            )
        } else {
            lines
        };
        let margin = self.clearance_margin_m * 1e3;
        let clearance = if !self.least_clearance_bound_m.is_finite() {
            format!("clearance: no scene box or other object within reach (margin {margin:.1} mm)")
        } else {
            format!(
                "clearance: {} the {margin:.1} mm margin: at least {:.1} mm between commanded states, {:.1} mm at the nearest",
                if self.clearance_meets_margin {
                    "keeps"
                } else {
                    "does NOT keep"
                },
                self.least_clearance_bound_m * 1e3,
                self.least_clearance_at_states_m * 1e3
            )
        };
        [targets, lines, clearance]
    }

    /// The verdict's first line: `verdict: …`, met or not, and what is not.
    pub fn headline(&self) -> String {
        if self.meets_tolerance {
            format!(
                "within tolerance: the pick and place points within {:.3} mm, the descents and lifts within {:.3} mm, the clearance margin {:.1} mm kept",
                self.tolerance_m * 1e3,
                self.line_tolerance_m * 1e3,
                self.clearance_margin_m * 1e3
            )
        } else {
            let mut not = Vec::new();
            if self.targets_over_tolerance > 0 {
                not.push(format!(
                    "{} of {} pick and place points farther than {:.3} mm",
                    self.targets_over_tolerance,
                    self.targets,
                    self.tolerance_m * 1e3
                ));
            }
            if self.lines_over_tolerance > 0 {
                not.push(format!(
                    "{} of {} descents and lifts farther than {:.3} mm from straight",
                    self.lines_over_tolerance,
                    self.lines,
                    self.line_tolerance_m * 1e3
                ));
            }
            if !self.clearance_meets_margin {
                not.push(format!(
                    "the clearance margin {:.1} mm not kept",
                    self.clearance_margin_m * 1e3
                ));
            }
            format!("NOT within tolerance: {}", not.join("; "))
        }
    }
}

impl fmt::Display for Verdict {
    /// `verdict: …` (met or not), then its three parts indented, one line each.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "verdict: {}", self.headline())?;
        for p in self.parts() {
            write!(f, "\n  {p}")?;
        }
        Ok(())
    }
}

/// The largest distance of each descent and lift from its straight line \[m\], in
/// program order: consecutive keyframes with the same `[line]` label form one line, from
/// the tool point of the keyframe before them to that of the last of them.
pub fn line_deviations(arm: &Arm, program: &Program) -> Vec<f64> {
    let tool = |t: &arm::Ticks| -> Vector3<f64> {
        let q = arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        arm.tool_point_and_approach(&q).0
    };
    let k = &program.keyframes;
    let mut out = Vec::new();
    let mut i = 1;
    while i < k.len() {
        if k[i].constraint() != Some(Constraint::Line) {
            i += 1;
            continue;
        }
        let mut end = i;
        while end + 1 < k.len() && k[end + 1].label == k[i].label {
            end += 1;
        }
        let (from, to) = (tool(&k[i - 1].ticks), tool(&k[end].ticks));
        let worst = (i..=end)
            .map(|j| max_deviation_from_line(arm, &k[j - 1].ticks, &k[j].ticks, &from, &to))
            .fold(0.0, f64::max);
        out.push(worst);
        i = end + 1;
    }
    out
}

/// Consecutive moves with the same label (one straight line, one transfer's waypoints),
/// together.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveGroup {
    /// The label.
    pub label: String,
    /// The least clearance the margin applies to at the commanded states \[m\] (infinite
    /// where none is within reach), and that pair: `body – other`.
    pub margin: (f64, String),
    /// The least proven bound on it over the moves \[m\].
    pub bound: f64,
    /// The least distance to each object \[m\], in the task's order (`None` while it is
    /// carried throughout).
    pub objects: Vec<Option<f64>>,
}

/// A distance for JSON: `null` when nothing was within reach (infinite).
fn json_m(d: f64) -> Value {
    if d.is_finite() { json!(d) } else { Value::Null }
}

impl Summary {
    /// The moves, consecutive ones with the same label together.
    pub fn move_groups(&self) -> Vec<MoveGroup> {
        let mut rows: Vec<MoveGroup> = Vec::new();
        for m in &self.moves {
            let margin = (
                m.margin_clearance_m,
                format!("{} – {}", m.margin_pair.0, m.margin_pair.1),
            );
            match rows.last_mut() {
                Some(r) if r.label == m.label => {
                    if margin.0 < r.margin.0 {
                        r.margin = margin;
                    }
                    r.bound = r.bound.min(m.margin_bound_m);
                    for (a, b) in r.objects.iter_mut().zip(&m.objects_m) {
                        *a = match (*a, *b) {
                            (Some(x), Some(y)) => Some(x.min(y)),
                            (x, y) => x.or(y),
                        };
                    }
                }
                _ => rows.push(MoveGroup {
                    label: m.label.clone(),
                    margin,
                    bound: m.margin_bound_m,
                    objects: m.objects_m.clone(),
                }),
            }
        }
        rows
    }

    /// The summary as JSON, the objects of `task` by name: the verdict first
    /// (`tolerance_m` on the pick and place points, `meets_tolerance`,
    /// `targets_over_tolerance`, and its parts in `verdict`), distances in metres (`null`
    /// where nothing was within reach), angles in radians, and whether the clearance
    /// margin is met over the program and over each move.
    pub fn to_json(&self, task: &Task) -> Value {
        let names: Vec<&str> = task.objects.iter().map(|o| o.name.as_str()).collect();
        json!({
            "tolerance_m": self.verdict.tolerance_m,
            "meets_tolerance": self.verdict.meets_tolerance,
            "targets_over_tolerance": self.verdict.targets_over_tolerance,
            "verdict": self.verdict.to_json(),
            "cycle_time_s": self.cycle_time_s,
            "keyframes": self.keyframes,
            "order": self.order,
            "order_search": self.search.as_ref().map(super::OrderSearch::to_json),
            "pace": self.pace.iter().map(|(l, t)| json!({"limiter": l.to_string(), "time_s": t})).collect::<Vec<_>>(),
            "margins": self.margins.iter().map(|m| json!({"servo": m.servo.name(), "ticks": m.ticks, "at": m.at})).collect::<Vec<_>>(),
            "quantisation": self.quantisation.iter().map(|q| json!({"object": q.object, "point": q.point, "error_m": q.error_m, "approach_from_vertical_rad": q.approach_from_vertical_rad, "pitch_rad": q.pitch_rad})).collect::<Vec<_>>(),
            "max_line_deviation_m": self.max_line_deviation_m,
            "min_transfer_height_m": self.min_transfer_height_m,
            "approach": self.approach.iter().map(|a| json!({"object": a.object, "point": a.point, "height_m": a.height_m, "limited_by": a.limited_by})).collect::<Vec<_>>(),
            "transfers": self.transfers.iter().map(|t| json!({"label": t.label, "waypoints": t.waypoints})).collect::<Vec<_>>(),
            "checked_configurations": self.checked_configurations,
            "clearance_margin_m": self.clearance_margin_m,
            "least_margin_clearance_m": json_m(self.least_margin_clearance_m),
            "least_margin_bound_m": json_m(self.least_margin_bound_m),
            "meets_margin": self.least_margin_bound_m >= self.clearance_margin_m,
            "moves": self.moves.iter().map(|m| json!({
                "label": m.label,
                "margin_clearance_m": json_m(m.margin_clearance_m),
                "margin_nearest_body": m.margin_pair.0,
                "margin_nearest": m.margin_pair.1,
                "margin_bound_m": json_m(m.margin_bound_m),
                "meets_margin": m.margin_bound_m >= self.clearance_margin_m,
                "clearance_m": json_m(m.clearance_m),
                "nearest_body": m.body,
                "nearest": m.other,
                "objects_m": names.iter().zip(&m.objects_m).map(|(n, d)| ((*n).to_string(), d.map_or(Value::Null, json_m))).collect::<serde_json::Map<_, _>>(),
            })).collect::<Vec<_>>(),
            "objects": self.objects.iter().map(|o| json!({"object": o.object, "clearance_m": json_m(o.clearance_m), "at": o.at})).collect::<Vec<_>>(),
            "scene": self.scene.iter().map(|b| json!({"box": b.name, "clearance_m": json_m(b.clearance_m), "at": b.at})).collect::<Vec<_>>(),
        })
    }
}
