//! What each figure the toolkit draws shows, by its file name: the alt text and the
//! caption of the figure on a report page. A file of a kind not listed here is described
//! by its name.

use std::path::Path;

/// Figures by file stem: what the reader sees.
const KNOWN: &[(&str, &str)] = &[
    (
        "pitches-side",
        "A chain arm's vertical plane at zero pan, in front of and behind the pan axis: how much of the turn of pitches reaches each cell, the roll at 0, every joint inside its limits",
    ),
    (
        "inputs",
        "The six servo inputs in ticks over the program's time, each named by its servo (the Pioneer's base, shoulder, elbow, wrist roll, wrist pitch and gripper; a chain arm's joints), as the paper's Fig. 5",
    ),
    (
        "path-side",
        "The tool point's path seen from the side (distance from the yaw axis against height), sampled through the servos' interpolation; for a weld also the seam and the wire tip",
    ),
    (
        "path-top",
        "The tool point's path seen from above (x against y in the base frame); for a weld also the seam and the wire tip",
    ),
    (
        "wire-tip-error",
        "A chain arm's weld: the wire tip's distance from the seam at every commanded state of the seam's moves, against the arc length of the nearest seam point, with the job's tolerance",
    ),
    (
        "wire-angle",
        "A chain arm's weld: the angle between the wire (along the roll axis) and the torch direction at every commanded state of the seam, with the job's cone; a pitch–roll wrist aims only within the arm's vertical plane",
    ),
    (
        "animation",
        "Animation of the arm as 3-D solids driven by the program's six inputs, with the task's objects and their place targets (outlines in each object's colour) or, in close-up, the seam; dashed drop lines and shadows on the mounting plane show heights",
    ),
    (
        "keyframes",
        "Key frames of the animation side by side, each labelled with its program time",
    ),
    (
        "fig11-l-star",
        "The paper's Fig. 11 at one seam point: the upper-arm length a pose would need, l*_ČL1, against the gripper direction θ, with the real l_ČL1 as a line and the roots where they meet",
    ),
    (
        "l-star-strip",
        "l*_ČL1 − l_ČL1 as a heat strip over θ and the seam points: where the roots lie along the seam",
    ),
    (
        "wire-top",
        "The wire tip as programmed against the seam, seen from above",
    ),
    (
        "wire-side",
        "The wire tip as programmed against the seam, seen from the side",
    ),
    (
        "errors",
        "The wire tip's distance from its seam point for each seam point's pose alone rounded to ticks, stage 1's and the fit's, against the tolerance (linear, in mm); the error of the angles before rounding to ticks in a note",
    ),
    (
        "theta",
        "The gripper direction θ chosen at each seam point, stage 1 and after the fit",
    ),
    (
        "programmed-error",
        "The path error: the wire tip's distance from the seam at every commanded state of the seam, by its nearest seam point, with each pass's best tube the ticks allow, against the tolerance (linear, in mm); the worst, the RMS and the wire's angle in a note",
    ),
    (
        "azimuths-reached",
        "Side view, r ≥ 0: the share of the circle of azimuths at which each ring about the yaw axis is reached among the scene's boxes (tried every 2°), with each box's shadow swept about the axis",
    ),
    (
        "reachability-index",
        "Reachability index over the arm's plane (distance from the yaw axis against height): the fraction of approach directions the tool point reaches at each cell",
    ),
    (
        "pitch-range",
        "The range of tool pitch available with the wrist roll at 0, over the arm's plane",
    ),
    (
        "quantisation-error",
        "The tool-point error one servo tick on every joint causes, over the arm's plane",
    ),
    (
        "manipulability",
        "The best manipulability of the tool point over the arm's plane: how well the joints can move it in every direction",
    ),
    (
        "programmable-accuracy",
        "Programmable accuracy over the arm's plane: the smallest tool-point error integer ticks reach with the gripper pointing down within the pitch tolerance",
    ),
    (
        "limits-overlay",
        "The base's x–z plane before and after the joint-limit change (r < 0 behind the yaw axis): each point lost, gained or kept at its own azimuth, a kept point marked where its ring reaches over fewer or more azimuths",
    ),
    (
        "limits-rings",
        "Per ring about the yaw axis, the azimuths the joint-limit change takes away (red) or adds (blue), in degrees",
    ),
    (
        "limits-azimuths",
        "The reachable volume per degree of azimuth around the yaw axis, before and after the joint-limit change: where around the arm reach is lost or gained",
    ),
    (
        "residuals",
        "The residual per coordinate (|r|/√3, the quantity of the headline RMS) of every measured pose before and after the calibration fit, outliers marked",
    ),
    (
        "residuals-after",
        "The residual per coordinate (|r|/√3, the quantity of the headline RMS) of every measured pose after the fit, and held out (k-fold cross-validation)",
    ),
];

/// What the figure in `file` shows, for its alt text and caption: never empty.
pub fn caption(file: &Path) -> String {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if let Some((_, text)) = KNOWN.iter().find(|(k, _)| *k == stem) {
        return (*text).to_string();
    }
    // A top view at a height: `top-z20mm`.
    if let Some(mm) = stem
        .strip_prefix("top-z")
        .and_then(|rest| rest.strip_suffix("mm"))
    {
        return format!(
            "Top view at {mm} mm height: where the tool point can reach with the base swept over its range"
        );
    }
    // A chain arm's gripper-down view at a height: `accuracy-down-z20mm`.
    if let Some(mm) = stem
        .strip_prefix("accuracy-down-z")
        .and_then(|rest| rest.strip_suffix("mm"))
    {
        return format!(
            "Top view at {mm} mm height: where the gripper points straight down (the roll at 0), coloured by how far the tool point can be from the target with every servo within half a tick"
        );
    }
    // The pick-and-place view at a height: `down-z20mm`.
    if let Some(mm) = stem
        .strip_prefix("down-z")
        .and_then(|rest| rest.strip_suffix("mm"))
    {
        return format!(
            "Top view at {mm} mm height: where the gripper can point straight down (within the pitch tolerance), where the point is reached only with the gripper tilted, and where not at all"
        );
    }
    // A joint's limit curves: `limits-curve-elbow`.
    if let Some(joint) = stem.strip_prefix("limits-curve-") {
        let joint = joint.replace('_', " ");
        return format!(
            "The reachable volume against each of the {joint}'s two limits in model degrees, the other limits at their current values, the current limits marked"
        );
    }
    // An animation's own key-frame strip: `<GIF name>-keyframes`.
    if stem.ends_with("-keyframes") {
        return caption(Path::new("keyframes.png"));
    }
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if name.is_empty() {
        "figure".to_string()
    } else {
        format!("figure {name}")
    }
}

/// Whether [`caption`] knows what the figure in `file` shows (it does not only name it).
pub fn is_described(file: &Path) -> bool {
    !caption(file).starts_with("figure")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_figures_are_described_and_others_named() {
        assert!(caption(Path::new("weld/fig11-l-star.png")).contains("Fig. 11"));
        assert!(caption(Path::new("top-z100mm.png")).contains("100 mm"));
        assert!(caption(Path::new("down-z20mm.png")).contains("straight down"));
        assert!(caption(Path::new("accuracy-down-z50mm.png")).contains("half a tick"));
        assert!(caption(Path::new("pitches-side.png")).contains("pitches"));
        assert!(is_described(Path::new("stacking/keyframes.png")));
        assert!(is_described(Path::new("a/s-keyframes.png")));
        assert_eq!(caption(Path::new("odd.png")), "figure odd.png");
        assert!(!is_described(Path::new("odd.png")));
        for (stem, text) in KNOWN {
            assert!(!text.is_empty() && !text.ends_with('.'), "{stem}");
        }
    }
}
