//! Charts of a servo program: the six inputs over time (the paper's Fig. 5) and the tool
//! path seen from the side and from above (with a weld's seam and wire tip).

use arm::{Arm, SERVO_COUNT};
use nalgebra::Vector3;
use program::{Program, ProgramArm, ServoColumn, Tick, Trace};

use crate::chart::{Chart, Series, SeriesStyle};

/// The charts of a program's simulation by their file stems: the inputs, and the tool
/// path of `trace` from the side and from above.
pub fn simulation_charts(
    program: &Program,
    trace: &Trace,
    title: &str,
) -> [(&'static str, Chart); 3] {
    [
        ("inputs", inputs_chart(program, title)),
        ("path-side", side_view_chart(trace, program, title)),
        ("path-top", top_view_chart(trace, program, title)),
    ]
}

/// [`simulation_charts`] for a program of any arm: its servos' names on the inputs, the
/// side view measured from its yaw axis.
pub fn arm_simulation_charts<A: ProgramArm>(
    arm: &A,
    program: &Program<A::Tick>,
    trace: &Trace,
    title: &str,
) -> [(&'static str, Chart); 3] {
    let axis = arm.yaw_axis_xy();
    [
        (
            "inputs",
            servo_inputs_chart(&arm.servo_columns(), program, title),
        ),
        (
            "path-side",
            path_chart(trace, program, title, PathView::Side, axis),
        ),
        (
            "path-top",
            path_chart(trace, program, title, PathView::Top, axis),
        ),
    ]
}

/// The six servo inputs \[ticks\] against time \[s\]. The program interpolates linearly
/// between keyframes, so the keyframes are exactly the polyline's vertices.
pub fn inputs_chart(program: &Program, title: &str) -> Chart {
    servo_inputs_chart(&Arm::nominal().servo_columns(), program, title)
}

/// The inputs chart of servos named by `columns`.
fn servo_inputs_chart<T: Tick>(
    columns: &[ServoColumn; SERVO_COUNT],
    program: &Program<T>,
    title: &str,
) -> Chart {
    let series = columns
        .iter()
        .enumerate()
        .map(|(i, s)| Series {
            name: format!("{} (servo {})", s.name, s.number),
            points: program
                .keyframes
                .iter()
                .map(|k| (k.time_s, k.ticks[i].to_f64()))
                .collect(),
            style: SeriesStyle::Line,
            color: i,
        })
        .collect();
    Chart {
        title: format!("{title}: servo inputs"),
        x_label: "time [s]".to_string(),
        y_label: "input [ticks]".to_string(),
        series,
        y_range: None,
        equal_aspect: false,
        ..Chart::default()
    }
}

/// A view of a path: from the side (the distance from the yaw axis against the height,
/// the arm's plane as the workspace maps draw it) or from above (x against y).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathView {
    /// r = √(x² + y²) against z.
    Side,
    /// x against y.
    Top,
}

impl PathView {
    /// The point \[m\] as drawn in this view.
    pub fn project(self, p: &Vector3<f64>) -> (f64, f64) {
        self.project_about([0.0, 0.0], p)
    }

    /// The point \[m\] as drawn in this view of an arm whose yaw axis crosses z = 0 at
    /// `axis` (the side view's r is measured from it).
    pub fn project_about(self, axis: [f64; 2], p: &Vector3<f64>) -> (f64, f64) {
        match self {
            PathView::Side => ((p.x - axis[0]).hypot(p.y - axis[1]), p.z),
            PathView::Top => (p.x, p.y),
        }
    }

    /// The axis labels (x, y).
    pub fn labels(self) -> (&'static str, &'static str) {
        match self {
            PathView::Side => ("r: from the yaw axis [m]", "z [m]"),
            PathView::Top => ("x [m]", "y [m]"),
        }
    }

    /// Its name in a chart's title.
    fn name(self) -> &'static str {
        match self {
            PathView::Side => "side view",
            PathView::Top => "top view",
        }
    }
}

fn path_chart<T: Tick>(
    trace: &Trace,
    program: &Program<T>,
    title: &str,
    view: PathView,
    axis: [f64; 2],
) -> Chart {
    let path = trace
        .samples
        .iter()
        .map(|s| view.project_about(axis, &s.base_p_tool))
        .collect();
    // Keyframe markers: the samples at keyframe times (each keyframe time is sampled).
    let mut marks = Vec::new();
    let mut next = 0usize;
    for s in &trace.samples {
        if let Some(k) = program.keyframes.get(next)
            && (s.time_s - k.time_s).abs() < 1e-9
        {
            marks.push(view.project_about(axis, &s.base_p_tool));
            next += 1;
        }
    }
    let (x_label, y_label) = view.labels();
    Chart {
        title: format!("{title}: tool path, {}", view.name()),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        series: vec![
            Series {
                name: "tool point (the grip point)".to_string(),
                points: path,
                style: SeriesStyle::Line,
                color: 0,
            },
            Series {
                name: "keyframes".to_string(),
                points: marks,
                style: SeriesStyle::Points,
                color: 3,
            },
        ],
        y_range: None,
        equal_aspect: true,
        ..Chart::default()
    }
}

/// The tool path seen from the side: its distance from the yaw axis against its height.
pub fn side_view_chart(trace: &Trace, program: &Program, title: &str) -> Chart {
    path_chart(trace, program, title, PathView::Side, [0.0, 0.0])
}

/// The tool path in the x–y plane (seen from above).
pub fn top_view_chart(trace: &Trace, program: &Program, title: &str) -> Chart {
    path_chart(trace, program, title, PathView::Top, [0.0, 0.0])
}

/// Adds a weld's `seam` and the `wire_tip` path (base frame \[m\]) to a tool-path chart
/// drawn in `view`, after the tool point's path and its keyframes: the wire tip, then the
/// seam (drawn over it: the tip runs within millimetres of it).
pub fn add_weld_paths(
    chart: &mut Chart,
    view: PathView,
    seam: &[Vector3<f64>],
    wire_tip: &[Vector3<f64>],
) {
    let line = |name: &str, points: &[Vector3<f64>], color: usize| Series {
        name: name.to_string(),
        points: points.iter().map(|p| view.project(p)).collect(),
        style: SeriesStyle::Line,
        color,
    };
    chart.series.push(line("wire tip", wire_tip, 2));
    chart.series.push(line("seam", seam, 6));
    chart.title = chart
        .title
        .replace("tool path", "tool path, wire tip and seam");
}
