//! What a fit hands on: the fitted arm description (with its provenance and standard
//! errors, which the description's TOML shows as comments) and the summary rows.

use arm::{Arm, FitProvenance};

use crate::crossval::CrossValidation;
use crate::fit::Fit;
use crate::params::{Groups, Param, ParamError};

/// What became of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Fitted to the data.
    Fitted,
    /// Undetermined by the data: held at its start value.
    Held,
}

/// One row of the summary table, in display units ([`Param::unit`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The parameter.
    pub param: Param,
    /// Value at the start.
    pub start: f64,
    /// Value after the fit.
    pub fitted: f64,
    /// One standard error (fitted parameters only).
    pub standard_error: Option<f64>,
    /// Fitted or held.
    pub status: Status,
}

/// One row per free parameter, in layout order.
pub fn summary(fit: &Fit, groups: Groups) -> Vec<Row> {
    Param::all()
        .iter()
        .filter(|p| groups.includes(**p))
        .map(|&p| {
            let k = p.index();
            let scale = p.display_scale();
            let se = fit
                .standard_errors
                .iter()
                .find_map(|(q, s)| (*q == p).then_some(*s * scale));
            Row {
                param: p,
                start: fit.theta_start[k] * scale,
                fitted: fit.solved.theta[k] * scale,
                standard_error: se,
                status: if fit.fitted.contains(&p) {
                    Status::Fitted
                } else {
                    Status::Held
                },
            }
        })
        .collect()
}

/// The fitted description: `start` with the fitted values, named as fitted, carrying
/// the fit's provenance (made at `date`, from the measurements file `source`).
pub fn fitted_arm(
    start: &Arm,
    fit: &Fit,
    held_out: Option<&CrossValidation>,
    date: &str,
    source: &str,
    poses: usize,
) -> Result<Arm, ParamError> {
    let mut arm = fit.arm(start)?;
    if !arm.name.ends_with("(fitted)") {
        let base = arm
            .name
            .strip_suffix("(nominal)")
            .unwrap_or(&arm.name)
            .trim_end();
        arm.name = format!("{base} (fitted)");
    }
    let standard_errors = fit
        .standard_errors
        .iter()
        .filter_map(|(p, se)| p.key().map(|k| (k, *se)))
        .collect();
    Ok(arm.with_fit(FitProvenance {
        date: date.to_string(),
        source: source.to_string(),
        poses,
        rms_before_m: fit.rms_before_m,
        rms_m: fit.rms_m,
        max_m: fit.max_m,
        held_out_rms_m: held_out.and_then(|c| c.rms_m),
        standard_errors,
    }))
}
