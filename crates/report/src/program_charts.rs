//! Charts of a servo program: the six inputs over time (the paper's Fig. 5) and the tool
//! path seen from the side and from above.

use arm::Servo;
use program::{Program, Trace};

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

/// The six servo inputs \[ticks\] against time \[s\]. The program interpolates linearly
/// between keyframes, so the keyframes are exactly the polyline's vertices.
pub fn inputs_chart(program: &Program, title: &str) -> Chart {
    let series = Servo::ALL
        .iter()
        .enumerate()
        .map(|(i, s)| Series {
            name: format!("{} (servo {})", s.name(), s.number()),
            points: program
                .keyframes
                .iter()
                .map(|k| (k.time_s, f64::from(k.ticks[i])))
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

fn path_chart(
    trace: &Trace,
    program: &Program,
    title: &str,
    view: &str,
    axes: (usize, usize),
    labels: (&str, &str),
) -> Chart {
    let pick = |p: &nalgebra::Vector3<f64>| (p[axes.0], p[axes.1]);
    let path = trace.samples.iter().map(|s| pick(&s.base_p_tool)).collect();
    // Keyframe markers: the samples at keyframe times (each keyframe time is sampled).
    let mut marks = Vec::new();
    let mut next = 0usize;
    for s in &trace.samples {
        if let Some(k) = program.keyframes.get(next)
            && (s.time_s - k.time_s).abs() < 1e-9
        {
            marks.push(pick(&s.base_p_tool));
            next += 1;
        }
    }
    Chart {
        title: format!("{title}: tool path, {view}"),
        x_label: labels.0.to_string(),
        y_label: labels.1.to_string(),
        series: vec![
            Series {
                name: "tool point".to_string(),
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

/// The tool path in the x–z plane (seen from the robot's right side).
pub fn side_view_chart(trace: &Trace, program: &Program, title: &str) -> Chart {
    path_chart(
        trace,
        program,
        title,
        "side view",
        (0, 2),
        ("x [m]", "z [m]"),
    )
}

/// The tool path in the x–y plane (seen from above).
pub fn top_view_chart(trace: &Trace, program: &Program, title: &str) -> Chart {
    path_chart(
        trace,
        program,
        title,
        "top view",
        (0, 1),
        ("x [m]", "y [m]"),
    )
}
