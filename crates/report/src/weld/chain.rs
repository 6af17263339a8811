//! A chain arm's weld charts: the wire tip's distance from the seam and the wire's angle
//! to the torch direction at every commanded state of the seam, against the arc length.

use planning::chain_weld::ChainWeldPlan;
use planning::weld::WeldJob;

use crate::chart::{Chart, Series, SeriesStyle};

/// The charts by file stem: `wire-tip-error` and `wire-angle`.
pub fn chain_weld_charts(job: &WeldJob, plan: &ChainWeldPlan) -> [(&'static str, Chart); 2] {
    let length_mm = job.seam.length() * 1e3;
    let line = |y: f64| vec![(0.0, y), (length_mm, y)];
    let states = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        plan.seam_states
            .iter()
            .map(|x| (x.0 * 1e3, f(x)))
            .collect::<Vec<_>>()
    };
    let error = Chart {
        title: format!("{}: wire tip to seam at every commanded state", job.name),
        x_label: "along the seam [mm]".into(),
        y_label: "distance [mm]".into(),
        series: vec![
            Series {
                name: "wire tip".into(),
                points: states(&|x| x.1 * 1e3),
                style: SeriesStyle::Points,
                color: 0,
            },
            Series {
                name: format!("tolerance {:.2} mm", job.tolerance_m * 1e3),
                points: line(job.tolerance_m * 1e3),
                style: SeriesStyle::Dashed,
                color: 3,
            },
        ],
        y_range: Some((0.0, job.tolerance_m * 1e3 * 1.15)),
        x_range: Some((0.0, length_mm)),
        ..Chart::default()
    };
    let cone = job.cone_rad.to_degrees();
    let angle = Chart {
        title: format!("{}: wire to torch direction at every commanded state", job.name),
        x_label: "along the seam [mm]".into(),
        y_label: "angle [deg]".into(),
        series: vec![
            Series {
                name: "wire".into(),
                points: states(&|x| x.2.to_degrees()),
                style: SeriesStyle::Points,
                color: 1,
            },
            Series {
                name: format!("cone {cone:.1}°"),
                points: line(cone),
                style: SeriesStyle::Dashed,
                color: 3,
            },
        ],
        y_range: Some((0.0, (cone * 1.15).max(0.1))),
        x_range: Some((0.0, length_mm)),
        notes: vec![
            "The wire is along the roll axis; a pitch–roll wrist aims it only within the arm's vertical plane.".into(),
        ],
        ..Chart::default()
    };
    [("wire-tip-error", error), ("wire-angle", angle)]
}
