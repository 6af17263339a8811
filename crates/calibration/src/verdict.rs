//! A fit's verdict: its held-out RMS residual per coordinate (k-fold cross-validation:
//! each pose predicted by a fit that did not see it) against the largest RMS allowed
//! (`calibrate --fit --max-rms`), with the poses flagged as outliers named by their line
//! in the measurements file and their pose (ticks, joint angles under the fitted
//! description, measured point). Without a held-out error (`--folds 0`, or no fold could be
//! fitted) the verdict is on the fit's own RMS, and says so.

use std::fmt;

use arm::{Arm, JOINT_COUNT};
use serde::Serialize;

use crate::crossval::CrossValidation;
use crate::fit::{Fit, OUTLIER_THRESHOLD};
use crate::measurements::Measurements;
use crate::output::PoseReport;

/// What the verdict's RMS is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// The held-out RMS of k-fold cross-validation.
    HeldOut,
    /// The fit's own RMS over the poses it fitted: no held-out error was computed.
    Fit,
}

/// A pose the fit flagged as an outlier, as the verdict names it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier<'a> {
    /// Its line, label and residuals.
    #[serde(flatten)]
    pub pose: PoseReport<'a>,
    /// The commanded ticks of servos 1–5.
    pub ticks: [u8; JOINT_COUNT],
    /// The joint angles of those ticks under the fitted description \[rad\].
    pub angles_rad: [f64; JOINT_COUNT],
    /// The measured tool point, in the measurement frame \[m\].
    pub measured_m: [f64; 3],
    /// Its point residual |measured − predicted| under the fit \[m\] (a 3-D norm).
    pub residual_m: f64,
}

/// A fit against the largest RMS residual allowed. Lengths \[m\]; RMS per coordinate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict<'a> {
    /// The largest RMS residual per coordinate allowed (`--max-rms`).
    pub max_rms_m: f64,
    /// The RMS judged ([`Verdict::verdict_based_on`]) at or below [`Verdict::max_rms_m`].
    pub meets_tolerance: bool,
    /// The held-out RMS per coordinate over the poses not flagged (`None` without
    /// cross-validation, or when no fold could be fitted).
    pub heldout_rms_m: Option<f64>,
    /// The RMS the verdict judges: the held-out one, else the fit's own.
    pub verdict_rms_m: f64,
    /// Which RMS that is.
    pub verdict_based_on: Basis,
    /// Folds of the held-out error, 0 for none.
    pub verdict_folds: usize,
    /// The residual above which a pose is flagged (4.033 σ̂) \[m\].
    pub outlier_threshold_m: f64,
    /// The poses flagged as outliers, in file order.
    pub outliers: Vec<Outlier<'a>>,
    /// The measurements file, as its outliers are named.
    #[serde(skip)]
    pub file: &'a str,
    /// Whether a cross-validation was made (its RMS may still be missing: no fold could
    /// be fitted).
    #[serde(skip)]
    pub cross_validated: bool,
}

impl<'a> Verdict<'a> {
    /// The verdict on `fit` to `data` (its cross-validation `cv`, if made) against
    /// `max_rms_m`; the outliers' angles under `fitted`, the fitted description.
    pub fn new(
        fitted: &Arm,
        data: &'a Measurements,
        fit: &Fit,
        cv: Option<&CrossValidation>,
        max_rms_m: f64,
    ) -> Verdict<'a> {
        let heldout_rms_m = cv.and_then(|c| c.rms_m);
        let (verdict_rms_m, verdict_based_on) = match heldout_rms_m {
            Some(r) => (r, Basis::HeldOut),
            None => (fit.rms_m, Basis::Fit),
        };
        let mut flagged = fit.outliers.clone();
        flagged.sort_unstable();
        let outliers = flagged
            .into_iter()
            .map(|i| {
                let p = &data.poses[i];
                Outlier {
                    pose: PoseReport::of(data, fit, cv, i),
                    ticks: p.ticks,
                    angles_rad: fitted.angles_from_ticks(&p.ticks),
                    measured_m: p.meas_p_tool.into(),
                    residual_m: fit.after_m[i],
                }
            })
            .collect();
        Verdict {
            max_rms_m,
            meets_tolerance: verdict_rms_m <= max_rms_m,
            heldout_rms_m,
            verdict_rms_m,
            verdict_based_on,
            verdict_folds: if verdict_based_on == Basis::HeldOut {
                cv.map_or(0, |c| c.folds)
            } else {
                0
            },
            outlier_threshold_m: OUTLIER_THRESHOLD * fit.solved.scale_m,
            outliers,
            file: &data.file,
            cross_validated: cv.is_some(),
        }
    }

    /// The verdict in one line, without the `verdict: ` prefix: met or not, the RMS
    /// judged and what it is.
    pub fn headline(&self) -> String {
        let basis = match self.verdict_based_on {
            Basis::HeldOut => format!(
                "held-out RMS {:.3} mm per coordinate ({}-fold cross-validation)",
                self.verdict_rms_m * 1e3,
                self.verdict_folds
            ),
            Basis::Fit => format!(
                "RMS {:.3} mm per coordinate of the fit itself ({})",
                self.verdict_rms_m * 1e3,
                if self.cross_validated {
                    "no held-out error: no fold could be fitted with the poses left"
                } else {
                    "no held-out error: cross-validation off, --folds 0"
                }
            ),
        };
        format!(
            "{} --max-rms {:.3} mm: {basis}",
            if self.meets_tolerance {
                "within"
            } else {
                "NOT within"
            },
            self.max_rms_m * 1e3
        )
    }

    /// The outliers in words: a line saying how many and the threshold, then one line per
    /// outlier, `file:line label: ticks …, angles … deg, measured … mm: residual … mm`.
    pub fn outlier_lines(&self) -> Vec<String> {
        let threshold = format!(
            "|r| > {OUTLIER_THRESHOLD} σ = {:.3} mm",
            self.outlier_threshold_m * 1e3
        );
        if self.outliers.is_empty() {
            return vec![format!("outliers: none ({threshold})")];
        }
        let mut out = vec![format!(
            "outliers: {} {} ({threshold}), left out of the final fit:",
            self.outliers.len(),
            if self.outliers.len() == 1 {
                "pose"
            } else {
                "poses"
            }
        )];
        for o in &self.outliers {
            out.push(format!("  {}", self.describe(o)));
        }
        out
    }

    /// One outlier: `file:line label: ticks (…), angles (…) deg, measured (…) mm:
    /// residual … mm` (and held out, when it was).
    pub fn describe(&self, o: &Outlier<'_>) -> String {
        let t = o.ticks.map(|t| t.to_string()).join(", ");
        let a = o
            .angles_rad
            .map(|a| format!("{:.2}", a.to_degrees()))
            .join(", ");
        let m = o.measured_m.map(|x| format!("{:.2}", x * 1e3)).join(", ");
        let label = if o.pose.label.is_empty() {
            String::new()
        } else {
            format!(" {}", o.pose.label)
        };
        format!(
            "{}:{}{label}: ticks ({t}), angles ({a}) deg, measured ({m}) mm: residual {:.3} mm{}",
            self.file,
            o.pose.line,
            o.residual_m * 1e3,
            o.pose
                .held_out_m
                .map_or(String::new(), |h| format!(" ({:.3} mm held out)", h * 1e3))
        )
    }
}

impl fmt::Display for Verdict<'_> {
    /// `verdict: …`, then the outliers, one line each.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "verdict: {}", self.headline())?;
        for l in self.outlier_lines() {
            write!(f, "\n{l}")?;
        }
        Ok(())
    }
}
