//! Identifiability and uncertainty from the singular values of the Jacobian.
//!
//! The columns of J (residual rows × free parameters) are scaled to unit length, so that
//! the singular values compare parameters of different units. A singular value below
//! [`RELATIVE_TOLERANCE`] × the largest is a direction of θ that moves no residual: the
//! data determine only the other combinations. For each such direction the arm
//! parameter with the largest share of it (a frame parameter only when no arm parameter
//! takes part, since the frame has no prior) is held at its start value, and the SVD is
//! repeated until every direction left is determined.
//!
//! Standard errors: Cov(θ̂) = s²·(JᵀWJ)⁻¹ with s² = Σ w_i|r_i|² / (rows − free), the
//! Gauss–Newton approximation at the solution.

use nalgebra::DMatrix;

use crate::params::{PARAM_COUNT, Param};

/// A singular value below this fraction of the largest (of the column-scaled Jacobian)
/// is a direction the data do not determine.
pub const RELATIVE_TOLERANCE: f64 = 1e-8;

/// A parameter combination the data cannot determine (`P`: the parameters of the
/// Pioneer's fit, or a chain arm's).
#[derive(Debug, Clone, PartialEq)]
pub struct Undetermined<P = Param> {
    /// The parameter held at its start value.
    pub held: P,
    /// Its value (internal unit: ticks, m or rad).
    pub value: f64,
    /// The combination the data do not see: the held parameter (coefficient 1) and the
    /// determined parameters whose change makes up for a change of it, with their
    /// coefficients in column-scaled units (those below 0.05 left out).
    pub combination: Vec<(P, f64)>,
    /// Why it is held.
    pub reason: Reason,
}

/// Why a parameter is held at its start value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reason {
    /// No residual moves with it (a singular value of the Jacobian vanishes).
    Structural,
    /// Fitted, its standard error was above [`weak_limit`] (internal unit).
    Weak {
        /// The standard error it had.
        standard_error: f64,
    },
    /// Fitted, it left the range a description allows.
    OutOfRange {
        /// The value it reached.
        value: f64,
    },
}

/// The largest standard error a fitted parameter may have before it counts as not
/// determined by the data (internal units): 2 ticks of centre or scale, 2 mm of
/// length or frame translation, 2° of frame rotation.
pub fn weak_limit(p: Param) -> f64 {
    match p {
        Param::Center(_) | Param::TicksPer90(_) => 2.0,
        Param::Length(_) | Param::FrameTranslation(_) => 2e-3,
        Param::FrameRotation(_) => 2f64.to_radians(),
    }
}

impl Undetermined {
    /// A sentence naming the held parameter and what it is confounded with.
    pub fn describe(&self) -> String {
        let others: Vec<String> = self
            .combination
            .iter()
            .filter(|(p, _)| *p != self.held)
            .map(|(p, _)| p.to_string())
            .collect();
        let held = format!(
            "{} held at {:.4} {}",
            self.held,
            self.value * self.held.display_scale(),
            self.held.unit()
        );
        let scaled = |x: f64| format!("{:.4} {}", x * self.held.display_scale(), self.held.unit());
        match self.reason {
            Reason::Weak { standard_error } => {
                return format!(
                    "{held}: poorly determined by the data (standard error {}, more than {})",
                    scaled(standard_error),
                    scaled(weak_limit(self.held))
                );
            }
            Reason::OutOfRange { value } => {
                return format!(
                    "{held}: the fit took it to {}, outside its range",
                    scaled(value)
                );
            }
            Reason::Structural => {}
        }
        if others.is_empty() {
            format!("{held}: the data do not move any residual with it")
        } else {
            format!(
                "{held}: the data determine it only in combination with {}",
                others.join(", ")
            )
        }
    }
}

/// Splits `free` (indices into θ) into the parameters the data determine and those held,
/// given the Jacobian `jac` whose columns follow `free`.
pub fn identify(
    jac: &DMatrix<f64>,
    free: &[usize],
    theta: &[f64; PARAM_COUNT],
) -> (Vec<usize>, Vec<Undetermined>) {
    identify_with(jac, free, theta, &Param::from_index, &|k| {
        Param::from_index(k).is_frame()
    })
}

/// [`identify`] for any parameter vector: `param` names the parameter at an index of θ,
/// `is_frame` says whether it belongs to the measurement frame (an arm parameter is held
/// in preference, so that the frame absorbs what the data cannot tell apart).
pub fn identify_with<P: Clone>(
    jac: &DMatrix<f64>,
    free: &[usize],
    theta: &[f64],
    param: &dyn Fn(usize) -> P,
    is_frame: &dyn Fn(usize) -> bool,
) -> (Vec<usize>, Vec<Undetermined<P>>) {
    // Each held parameter with its index in θ.
    let mut held_at: Vec<usize> = Vec::new();
    let mut cols: Vec<usize> = (0..free.len()).collect();
    let mut held = Vec::new();
    let norms: Vec<f64> = (0..free.len()).map(|c| jac.column(c).norm()).collect();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    // A column that moves nothing is undetermined on its own.
    cols.retain(|&c| {
        let dead = norms[c].is_nan() || norms[c] <= 1e-12 * largest;
        if dead {
            let p = param(free[c]);
            held.push(Undetermined {
                held: p.clone(),
                value: theta[free[c]],
                combination: vec![(p, 1.0)],
                reason: Reason::Structural,
            });
            held_at.push(free[c]);
        }
        !dead
    });
    while !cols.is_empty() {
        let scaled = DMatrix::from_fn(jac.nrows(), cols.len(), |r, c| {
            jac[(r, cols[c])] / norms[cols[c]]
        });
        if scaled.nrows() < cols.len() {
            // More unknowns than residual rows: the fit refuses such data before this.
            break;
        }
        let svd = scaled.svd(false, true);
        let Some(v_t) = svd.v_t else { break };
        let (imin, smin) =
            svd.singular_values
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |(i, s), (j, &v)| if v < s { (j, v) } else { (i, s) },
                );
        let smax = svd.singular_values.max();
        if smin > RELATIVE_TOLERANCE * smax {
            break;
        }
        let v = v_t.row(imin.min(v_t.nrows() - 1));
        let share: Vec<(usize, f64)> = cols
            .iter()
            .enumerate()
            .map(|(c, &col)| (col, v[c]))
            .collect();
        // Prefer an arm parameter; among equal shares (within 1e-6) the later in θ.
        let pick = share
            .iter()
            .filter(|(col, _)| !is_frame(free[*col]))
            .chain(share.iter())
            .fold(None::<(usize, f64, bool)>, |best, &(col, s)| {
                let arm = !is_frame(free[col]);
                match best {
                    None => Some((col, s.abs(), arm)),
                    Some((_, _, true)) if !arm => best,
                    Some((_, bs, _)) if s.abs() > bs - 1e-6 => Some((col, s.abs(), arm)),
                    _ => best,
                }
            });
        let Some((col, _, _)) = pick else { break };
        held.push(Undetermined {
            held: param(free[col]),
            value: theta[free[col]],
            combination: Vec::new(),
            reason: Reason::Structural,
        });
        held_at.push(free[col]);
        cols.retain(|&c| c != col);
    }
    // Name each held parameter's partners: the change of the kept parameters that
    // makes up exactly for a change of the held one (least squares in scaled columns).
    let kept = DMatrix::from_fn(jac.nrows(), cols.len(), |r, c| {
        jac[(r, cols[c])] / norms[cols[c]]
    });
    let svd = kept.svd(true, true);
    for (u, &at) in held.iter_mut().zip(&held_at) {
        let Some(c) = free.iter().position(|&k| k == at) else {
            continue;
        };
        if norms[c].is_nan() || norms[c] <= 1e-12 * largest {
            continue;
        }
        let target = -jac.column(c) / norms[c];
        let Ok(x) = svd.solve(&target, 1e-12) else {
            continue;
        };
        u.combination = std::iter::once((u.held.clone(), 1.0))
            .chain(
                cols.iter()
                    .zip(x.iter())
                    .filter(|(_, v)| v.abs() >= 0.05)
                    .map(|(&col, &v)| (param(free[col]), v)),
            )
            .collect();
    }
    (cols.iter().map(|&c| free[c]).collect(), held)
}

/// One standard error per free parameter (internal units), from the weighted Jacobian
/// `jac` (columns follow `free`) and the weighted residuals.
pub fn standard_errors(jac: &DMatrix<f64>, weighted: &[f64], free: &[usize]) -> Vec<(Param, f64)> {
    standard_errors_with(jac, weighted, free, &Param::from_index)
}

/// [`standard_errors`] for any parameter vector, `param` naming the parameter at an
/// index of θ.
pub fn standard_errors_with<P>(
    jac: &DMatrix<f64>,
    weighted: &[f64],
    free: &[usize],
    param: &dyn Fn(usize) -> P,
) -> Vec<(P, f64)> {
    if free.is_empty() {
        return Vec::new();
    }
    let dof = jac.nrows().saturating_sub(jac.ncols()).max(1) as f64;
    let s2 = weighted.iter().map(|r| r * r).sum::<f64>() / dof;
    let norms: Vec<f64> = (0..jac.ncols())
        .map(|c| jac.column(c).norm().max(f64::MIN_POSITIVE))
        .collect();
    let scaled = DMatrix::from_fn(jac.nrows(), jac.ncols(), |r, c| jac[(r, c)] / norms[c]);
    let svd = scaled.svd(false, true);
    let Some(v_t) = svd.v_t else {
        return free.iter().map(|&k| (param(k), f64::INFINITY)).collect();
    };
    let s = &svd.singular_values;
    free.iter()
        .enumerate()
        .map(|(c, &k)| {
            // (JᵀJ)⁻¹ in scaled coordinates = V Σ⁻² Vᵀ; undo the column scaling.
            let var: f64 = (0..s.len())
                .map(|i| {
                    let v = v_t[(i, c)];
                    if s[i] > 0.0 {
                        v * v / (s[i] * s[i])
                    } else {
                        f64::INFINITY
                    }
                })
                .sum();
            (param(k), (s2 * var).sqrt() / norms[c])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm::Joint;

    #[test]
    fn a_column_that_is_a_combination_of_others_is_held_and_its_partners_named() {
        // Columns: θ0, θ5, θ10 (= 2·θ0 − θ5 exactly), θ17 (frame), θ11 (all zero).
        let free = [0, 5, 10, 17, 11];
        let jac = DMatrix::from_fn(12, 5, |r, c| {
            let a = (r as f64 * 0.7).sin();
            let b = (r as f64 * 1.3).cos() + 0.1 * r as f64;
            let f = (r as f64 * 0.31).cos() * r as f64;
            match c {
                0 => a,
                1 => b,
                2 => 2.0 * a - b,
                3 => f,
                _ => 0.0,
            }
        });
        let theta = [1.5; PARAM_COUNT];
        let (kept, held) = identify(&jac, &free, &theta);
        assert_eq!(held.len(), 2, "{held:?}");
        assert_eq!(held[0].held, Param::Length(1));
        assert_eq!(held[0].combination, vec![(Param::Length(1), 1.0)]);
        // Of the three dependent arm columns the later one in θ is held.
        assert_eq!(held[1].held, Param::Length(0));
        let partners: Vec<Param> = held[1].combination.iter().skip(1).map(|c| c.0).collect();
        assert_eq!(
            partners,
            vec![Param::Center(Joint::Base), Param::TicksPer90(Joint::Base)]
        );
        assert_eq!(kept, vec![0, 5, 17]);
        assert!(
            held[1]
                .describe()
                .contains("base.center, base.ticks_per_90"),
            "{}",
            held[1].describe()
        );
    }

    #[test]
    fn standard_errors_match_the_closed_form_of_a_line_fit() {
        // y = a + b·x at x = 0..10 with residuals r: s.e.(b) = s / sqrt(Σ(x − x̄)²).
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let jac = DMatrix::from_fn(10, 2, |r, c| if c == 0 { 1.0 } else { x[r] });
        let res: Vec<f64> = (0..10)
            .map(|i| if i % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        let se = standard_errors(&jac, &res, &[0, 5]);
        let s = (res.iter().map(|r| r * r).sum::<f64>() / 8.0).sqrt();
        let sxx: f64 = x.iter().map(|v| (v - 4.5) * (v - 4.5)).sum();
        assert!((se[1].1 - s / sxx.sqrt()).abs() < 1e-12);
        assert!((se[0].1 - s * (1.0 / 10.0 + 4.5 * 4.5 / sxx).sqrt()).abs() < 1e-12);
    }
}
