//! Checking a sampled program against the constraints its labels carry.

use nalgebra::Vector3;

use crate::{Constraint, Program, Tick, Trace};

/// A run of consecutive `[line]` moves and how straight the tool really moved.
#[derive(Debug, Clone, PartialEq)]
pub struct LineCheck {
    /// Label of the run's last keyframe.
    pub label: String,
    /// Index of the keyframe where the line starts (the one before the first tagged).
    pub from_keyframe: usize,
    /// Index of the run's last keyframe.
    pub to_keyframe: usize,
    /// The largest distance of a sample from the straight segment between the tool
    /// points of the two end keyframes \[m\].
    pub max_deviation_m: f64,
}

/// One `[above Z]` move and the lowest the tool went.
#[derive(Debug, Clone, PartialEq)]
pub struct AboveCheck {
    /// Label of the keyframe that ends the move.
    pub label: String,
    /// Index of that keyframe.
    pub keyframe: usize,
    /// The height asked for \[m\].
    pub required_m: f64,
    /// The lowest sampled tool height \[m\].
    pub lowest_m: f64,
}

impl AboveCheck {
    /// Whether the tool dipped below the height asked for.
    pub fn violated(&self) -> bool {
        self.lowest_m < self.required_m - 1e-12
    }
}

/// What a simulation measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Checks {
    /// Every `[line]` run.
    pub lines: Vec<LineCheck>,
    /// Every `[above Z]` move.
    pub above: Vec<AboveCheck>,
}

/// Distance from `p` to the segment `a`–`b` \[m\].
pub fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * s)).norm()
}

impl Checks {
    /// Measures `trace` (sampled from `program`) against the program's label constraints.
    pub fn measure<T: Tick>(program: &Program<T>, trace: &Trace) -> Checks {
        let k = &program.keyframes;
        let samples = &trace.samples;
        // One pass over the samples (they are in time order, their segments
        // non-decreasing): the first sample of each segment, and the tool point at each
        // keyframe (the sample at its time; the trace includes them). Linear in samples
        // plus keyframes, whatever the spacing.
        let mut first_of = vec![samples.len(); k.len() + 1];
        let mut at_key = vec![None; k.len()];
        for (j, s) in samples.iter().enumerate() {
            if s.segment < first_of.len() && first_of[s.segment] == samples.len() {
                first_of[s.segment] = j;
            }
            if let Some(f) = k.get(s.segment)
                && (f.time_s - s.time_s).abs() < 1e-9
                && at_key[s.segment].is_none()
            {
                at_key[s.segment] = Some(s.base_p_tool);
            }
        }
        // Segments that hold no sample start where the next one does.
        for i in (0..k.len()).rev() {
            first_of[i] = first_of[i].min(first_of[i + 1]);
        }
        // The samples of segments a..=b (a ≥ 1).
        let segments = |a: usize, b: usize| &samples[first_of[a]..first_of[(b + 1).min(k.len())]];
        let mut lines = Vec::new();
        let mut above = Vec::new();
        let mut i = 1;
        while i < k.len() {
            match k[i].constraint() {
                Some(Constraint::Line) => {
                    let start = i - 1;
                    let mut end = i;
                    while end + 1 < k.len() && k[end + 1].constraint() == Some(Constraint::Line) {
                        end += 1;
                    }
                    if let (Some(a), Some(b)) = (at_key[start], at_key[end]) {
                        let dev = segments(start + 1, end)
                            .iter()
                            .map(|s| distance_to_segment(&s.base_p_tool, &a, &b))
                            .fold(0.0, f64::max);
                        lines.push(LineCheck {
                            label: k[end].label.clone(),
                            from_keyframe: start,
                            to_keyframe: end,
                            max_deviation_m: dev,
                        });
                    }
                    i = end + 1;
                }
                Some(Constraint::Above { z_m }) => {
                    // The move from keyframe i − 1 (its start included) to keyframe i.
                    let lowest = segments(i, i)
                        .iter()
                        .map(|s| s.base_p_tool.z)
                        .chain(at_key[i - 1].map(|p| p.z))
                        .fold(f64::INFINITY, f64::min);
                    above.push(AboveCheck {
                        label: k[i].label.clone(),
                        keyframe: i,
                        required_m: z_m,
                        lowest_m: lowest,
                    });
                    i += 1;
                }
                None => i += 1,
            }
        }
        Checks { lines, above }
    }

    /// The straightest-worst run.
    pub fn worst_line(&self) -> Option<&LineCheck> {
        self.lines
            .iter()
            .max_by(|a, b| a.max_deviation_m.total_cmp(&b.max_deviation_m))
    }

    /// Moves that dipped below their height.
    pub fn clearance_violations(&self) -> impl Iterator<Item = &AboveCheck> {
        self.above.iter().filter(|a| a.violated())
    }

    /// The least height over their required height of the `[above Z]` moves \[m\]
    /// (negative where one dips below; infinite where none asks).
    pub fn least_clearance_margin_m(&self) -> f64 {
        self.above
            .iter()
            .map(|c| c.lowest_m - c.required_m)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the program keeps what its labels ask for: every straight run within
    /// `line_tolerance_m` (when the program states one, [`Program::line_tolerance_m`])
    /// and every `[above Z]` move above its height.
    pub fn hold(&self, line_tolerance_m: Option<f64>) -> bool {
        let line_ok = match (self.worst_line(), line_tolerance_m) {
            (Some(w), Some(t)) => w.max_deviation_m <= t,
            _ => true,
        };
        line_ok && self.clearance_violations().next().is_none()
    }
}
