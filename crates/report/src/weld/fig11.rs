//! The paper's Fig. 11 for one seam point, and as a heat strip over the seam.

use planning::weld::figures::{Fig11, LStarStrip, THETA_REFERENCE, THETA_SAMPLES};
use planning::weld::plan::WeldPlan;
use planning::weld::{BRANCHES, SweepBranch};

use super::{chart, series};
use crate::chart::{Chart, SeriesStyle};
use crate::heatmap::{Heatmap, Palette};

/// One branch's curve as a line in degrees, broken (by a NaN point) where the branch
/// does not exist at a sample or jumps.
fn branch_line(f: &Fig11, b: &SweepBranch) -> Vec<(f64, f64)> {
    let step = 360.0 / THETA_SAMPLES as f64;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (t, _, l) in f.curve.iter().filter(|(_, br, _)| br == b) {
        let (x, y) = (t.to_degrees(), *l);
        if let Some(&(px, py)) = out.last()
            && (x - px > 1.5 * step || (y - py).abs() > 0.25 * f.l_cl1_m)
        {
            out.push((f64::NAN, f64::NAN));
        }
        out.push((x, y));
    }
    out
}

/// The paper's Fig. 11 of [`Fig11`] data: l*_ČL1 against θ per branch, the real l_ČL1,
/// every root (inside the limits or blocked by one), and the roots chosen by stage 1 and
/// by the fit.
pub fn fig11_chart(f: &Fig11) -> Chart {
    let l = f.l_cl1_m;
    let top = 3.0 * l;
    let mut out = Vec::new();
    for (n, b) in BRANCHES.iter().enumerate() {
        out.push(series(
            &format!(
                "l*_ČL1, {} yaw, forearm {:+}",
                format!("{:?}", b.yaw).to_lowercase(),
                b.forearm_sign
            ),
            branch_line(f, b),
            SeriesStyle::Line,
            n,
        ));
    }
    out.push(series(
        "l_ČL1 (the real upper arm)",
        vec![(-180.0, l), (180.0, l)],
        SeriesStyle::Dashed,
        7,
    ));
    let roots = |inside: bool| -> Vec<(f64, f64)> {
        f.roots
            .iter()
            .filter(|r| r.inside_limits == inside)
            .map(|r| (r.theta_rad.to_degrees(), l))
            .collect()
    };
    out.push(series(
        "root inside the joint limits",
        roots(true),
        SeriesStyle::Hollow,
        2,
    ));
    out.push(series(
        "root blocked by a joint limit",
        roots(false),
        SeriesStyle::Cross,
        7,
    ));
    out.push(series(
        "stage 1's root (sweep + interpolation)",
        vec![(f.stage1.0.to_degrees(), f.stage1.1)],
        SeriesStyle::Cross,
        3,
    ));
    out.push(series(
        "the fit's root (chosen)",
        vec![(f.fitted_theta_rad.to_degrees(), l)],
        SeriesStyle::Points,
        3,
    ));
    let mut c = chart(
        format!(
            "l*_ČL1(θ) at seam point {} (s = {:.1} mm), the paper's Fig. 11",
            f.point,
            f.s_m * 1e3
        ),
        "θ: gripper direction around the wire [deg]",
        "l*_ČL1 [m]",
        out,
        false,
    );
    c.y_range = Some((0.0, top));
    c.x_range = Some((-180.0, 180.0));
    c.notes.push(THETA_REFERENCE.to_string());
    let above = f.curve.iter().filter(|(_, _, v)| *v > top).count();
    if above > 0 {
        c.notes.push(format!(
            "Clipped: l*_ČL1 above {top:.3} m (3 l_ČL1) runs off the top ({above} of {} samples).",
            f.curve.len()
        ));
    }
    let branches_missing = BRANCHES
        .iter()
        .any(|b| f.curve.iter().filter(|(_, br, _)| br == b).count() < THETA_SAMPLES);
    if f.planar {
        c.notes.push("Planar point: the wire–gripper plane is the arm's vertical plane, eq. 11's cross product vanishes; the pose is solved like pick and place with the tool pitch.".to_string());
    } else if branches_missing {
        c.notes.push(
            "Gaps: where eq. 11 degenerates (the wire–gripper plane is the arm's plane, the planar case) a branch does not exist.".to_string(),
        );
    }
    c
}

/// The heat strip of `strip` (of `plan`'s points): log10 of the least |l*_ČL1(θ) −
/// l_ČL1| in mm, θ across, the seam along.
pub fn strip_chart(strip: &LStarStrip, plan: &WeldPlan) -> Heatmap {
    let rows = &strip.rows;
    let nx = strip.bins;
    let values = strip
        .values_m
        .iter()
        .map(|v| v.map(|v| (v * 1e3).max(1e-6).log10()))
        .collect();
    let s = |k: usize| {
        rows.get(k)
            .and_then(|&i| plan.points.get(i))
            .map_or(0.0, |p| p.s_m)
    };
    let ds = if rows.len() > 1 {
        (s(rows.len() - 1) - s(0)) / (rows.len() - 1) as f64
    } else {
        1e-3
    };
    Heatmap {
        title: "l*_ČL1(θ) along the seam: log10 |l* − l_ČL1| [mm], least over the branches"
            .to_string(),
        x_label: "θ: gripper direction around the wire [deg]".to_string(),
        y_label: "s: along the seam [mm]".to_string(),
        x0: -180.0 + 180.0 / nx as f64,
        dx: 360.0 / nx as f64,
        nx,
        y0: if rows.is_empty() { 0.0 } else { s(0) * 1e3 },
        dy: (ds * 1e3).max(1e-6),
        ny: rows.len(),
        values,
        value_label: "log10 |l* − l_ČL1| [mm]".to_string(),
        range: Some((-3.0, 2.0)),
        palette: Palette::Sequential,
        equal_aspect: false,
        notes: vec![THETA_REFERENCE.to_string()],
        ..Heatmap::default()
    }
}
