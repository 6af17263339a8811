//! A plan's summary as it is reported: its moves grouped by label, and its JSON (the keys
//! of `pick-place --json`).

use serde_json::{Value, json};

use super::plan::Summary;
use super::task::Task;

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

    /// The summary as JSON, the objects of `task` by name: distances in metres (`null`
    /// where nothing was within reach), angles in radians, and whether the clearance
    /// margin is met over the program and over each move.
    pub fn to_json(&self, task: &Task) -> Value {
        let names: Vec<&str> = task.objects.iter().map(|o| o.name.as_str()).collect();
        json!({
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
