//! Where a fitted description came from: the `[fit]` table that
//! `pioneer-arm calibrate --fit` writes, and `describe` shows as comments.

/// The provenance of a description fitted to measured poses.
#[derive(Debug, Clone, PartialEq)]
pub struct FitProvenance {
    /// When the fit was made (UTC, ISO 8601).
    pub date: String,
    /// The measurements file the fit read.
    pub source: String,
    /// Number of measured poses used.
    pub poses: usize,
    /// RMS tool-point residual of the starting description \[m\].
    pub rms_before_m: f64,
    /// RMS tool-point residual of the fitted description \[m\].
    pub rms_m: f64,
    /// Largest tool-point residual of the fitted description \[m\], outliers included.
    pub max_m: f64,
    /// RMS residual on held-out poses (k-fold cross-validation) \[m\], when computed.
    pub held_out_rms_m: Option<f64>,
    /// One standard error of each fitted value, by its key in the description
    /// (`geometry.l_cl1` \[m\], `servo.base.center_fitted` \[ticks\], …).
    pub standard_errors: Vec<(String, f64)>,
}

impl FitProvenance {
    /// The standard error of the value under `key`, if the fit gave one.
    pub fn standard_error(&self, key: &str) -> Option<f64> {
        self.standard_errors
            .iter()
            .find_map(|(k, v)| (k == key).then_some(*v))
    }
}

/// The keys a fit may give a standard error for.
pub(crate) fn fitted_keys() -> Vec<String> {
    let mut keys: Vec<String> = ["r_sk1", "h_sk1", "l_cl1", "l_cl2", "l_cl3", "l_cl4", "l_pr"]
        .iter()
        .map(|k| format!("geometry.{k}"))
        .collect();
    for j in ["base", "shoulder", "elbow", "wrist_roll", "wrist_pitch"] {
        keys.push(format!("servo.{j}.center_fitted"));
        keys.push(format!("servo.{j}.ticks_per_90_fitted"));
    }
    keys
}
