//! What a fit hands on: the fitted arm description (with its provenance and standard
//! errors, which the description's TOML shows as comments) and the summary rows.

use arm::{Arm, FitProvenance};
use serde::Serialize;

use crate::crossval::CrossValidation;
use crate::fit::{Fit, Loss};
use crate::measurements::Measurements;
use crate::params::{Groups, Param, ParamError};
use crate::verdict::Verdict;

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

/// One parameter of a [`FitReport`], in display units ([`Param::unit`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamReport {
    /// The parameter's name.
    pub parameter: String,
    /// Its display unit.
    pub unit: &'static str,
    /// Value at the start.
    pub start: f64,
    /// Value after the fit.
    pub fitted: f64,
    /// One standard error (fitted parameters only).
    pub standard_error: Option<f64>,
    /// Fitted or held.
    pub status: Status,
}

/// One measured pose of a [`FitReport`]: its residual before and after the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseReport<'a> {
    /// Its line in the measurements file.
    pub line: usize,
    /// Its label.
    pub label: &'a str,
    /// The point residual of the start \[m\].
    pub before_m: f64,
    /// The point residual of the fit \[m\].
    pub after_m: f64,
    /// The point residual under the fit of the folds without it \[m\].
    pub held_out_m: Option<f64>,
    /// Whether the fit flagged it as an outlier.
    pub outlier: bool,
}

impl<'a> PoseReport<'a> {
    /// Pose `i` of `data` under `fit` (held out by `cv`, if made).
    pub fn of(
        data: &'a Measurements,
        fit: &Fit,
        cv: Option<&CrossValidation>,
        i: usize,
    ) -> PoseReport<'a> {
        let p = &data.poses[i];
        PoseReport {
            line: p.line,
            label: &p.label,
            before_m: fit.before_m[i],
            after_m: fit.after_m[i],
            held_out_m: cv.and_then(|c| c.held_out_m[i]),
            outlier: fit.outliers.contains(&i),
        }
    }
}

/// Every number of a fit (`calibrate --fit --json`, after the paths of its files).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport<'a> {
    /// Poses measured.
    pub poses: usize,
    /// The robust loss.
    pub loss: Loss,
    /// Every free parameter.
    pub parameters: Vec<ParamReport>,
    /// What the data cannot determine ([`crate::identify::Undetermined::describe`]).
    pub undetermined: Vec<String>,
    /// RMS point residual per coordinate over the poses not flagged, start \[m\].
    pub rms_before_m: f64,
    /// The same after the fit \[m\].
    pub rms_m: f64,
    /// Largest point residual of the fit, outliers included \[m\].
    pub max_m: f64,
    /// RMS held-out residual per coordinate (k-fold) \[m\].
    pub held_out_rms_m: Option<f64>,
    /// Folds of the held-out residuals, 0 for none.
    pub folds: usize,
    /// The robust scale σ̂ of the final round \[m\].
    pub robust_scale_m: f64,
    /// The verdict first: the held-out RMS against the largest allowed, and the poses
    /// flagged as outliers (`outliers`) by line and pose.
    #[serde(flatten)]
    pub verdict: Verdict<'a>,
    /// Every pose.
    pub per_pose: Vec<PoseReport<'a>>,
    /// The measurement frame's origin in the base frame \[m\].
    pub frame_translation_m: [f64; 3],
    /// Its rotation as a rotation vector \[rad\].
    pub frame_rotation_vector_rad: [f64; 3],
    /// IRLS rounds.
    pub irls_rounds: usize,
    /// Model evaluations.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub termination: String,
    /// How long the fit took \[s\].
    pub fit_time_s: f64,
}

impl<'a> FitReport<'a> {
    /// The report of `fit` to `data` with `loss` (its summary `rows`, the held-out
    /// residuals `cv`, its `verdict`), which took `fit_time_s`.
    pub fn new(
        data: &'a Measurements,
        fit: &Fit,
        cv: Option<&CrossValidation>,
        loss: Loss,
        rows: &[Row],
        fit_time_s: f64,
        verdict: Verdict<'a>,
    ) -> FitReport<'a> {
        let per_pose: Vec<PoseReport<'a>> = (0..data.poses.len())
            .map(|i| PoseReport::of(data, fit, cv, i))
            .collect();
        let frame = fit.frame();
        FitReport {
            poses: data.poses.len(),
            loss,
            parameters: rows
                .iter()
                .map(|r| ParamReport {
                    parameter: r.param.to_string(),
                    unit: r.param.unit(),
                    start: r.start,
                    fitted: r.fitted,
                    standard_error: r.standard_error,
                    status: r.status,
                })
                .collect(),
            undetermined: fit.undetermined.iter().map(|u| u.describe()).collect(),
            rms_before_m: fit.rms_before_m,
            rms_m: fit.rms_m,
            max_m: fit.max_m,
            held_out_rms_m: cv.and_then(|c| c.rms_m),
            folds: cv.map_or(0, |c| c.folds),
            robust_scale_m: fit.solved.scale_m,
            verdict,
            per_pose,
            frame_translation_m: frame.translation.vector.into(),
            frame_rotation_vector_rad: frame.rotation.scaled_axis().into(),
            irls_rounds: fit.solved.rounds,
            evaluations: fit.solved.evaluations,
            termination: fit.solved.termination.clone(),
            fit_time_s,
        }
    }
}

/// `secs` after 1970-01-01T00:00:00Z as UTC ISO 8601 (`2026-12-15T20:41:07Z`), the
/// date a fitted description carries.
pub fn utc_iso8601(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// The current time as UTC ISO 8601 ([`utc_iso8601`]).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_iso8601(secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_the_civil_calendar_in_utc() {
        assert_eq!(utc_iso8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_iso8601(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_iso8601(1_709_251_199), "2024-02-29T23:59:59Z");
        assert_eq!(utc_iso8601(1_797_368_467), "2026-12-15T21:01:07Z");
        // 2100 is no leap year.
        assert_eq!(utc_iso8601(4_107_542_399), "2100-02-28T23:59:59Z");
        assert_eq!(utc_now().len(), "2026-12-15T21:01:07Z".len());
    }
}
