//! Parsing of command-line values: lists of numbers, with messages naming the flag.

use crate::error::CliError;

/// Parses exactly `N` comma-separated finite numbers.
pub(crate) fn numbers<const N: usize>(
    flag: &'static str,
    text: &str,
) -> Result<[f64; N], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(CliError::BadArgument {
            flag,
            reason: format!(
                "expected {N} comma-separated numbers, got {} in {text:?}",
                parts.len()
            ),
        });
    }
    let mut out = [0.0; N];
    for (i, (slot, part)) in out.iter_mut().zip(&parts).enumerate() {
        let v: f64 = part.parse().map_err(|_| CliError::BadArgument {
            flag,
            reason: format!("value {} ({part:?}) is not a number", i + 1),
        })?;
        if !v.is_finite() {
            return Err(CliError::BadArgument {
                flag,
                reason: format!("value {} ({part:?}) is not finite", i + 1),
            });
        }
        *slot = v;
    }
    Ok(out)
}

/// Parses one finite number.
pub(crate) fn number(flag: &'static str, text: &str) -> Result<f64, CliError> {
    Ok(numbers::<1>(flag, text)?[0])
}

/// Parses exactly `N` comma-separated servo ticks (integers 0..=255).
pub(crate) fn ticks<const N: usize>(flag: &'static str, text: &str) -> Result<[u8; N], CliError> {
    // Every value is at most 255, so the narrowing cannot truncate.
    Ok(ticks_up_to::<N>(flag, text, u16::from(u8::MAX))?.map(|t| t as u8))
}

/// Parses exactly `N` comma-separated servo ticks (integers 0..=`max`).
pub(crate) fn ticks_up_to<const N: usize>(
    flag: &'static str,
    text: &str,
    max: u16,
) -> Result<[u16; N], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(CliError::BadArgument {
            flag,
            reason: format!(
                "expected {N} comma-separated ticks, got {} in {text:?}",
                parts.len()
            ),
        });
    }
    let mut out = [0u16; N];
    for (i, (slot, part)) in out.iter_mut().zip(&parts).enumerate() {
        let v: i64 = part.parse().map_err(|_| CliError::BadArgument {
            flag,
            reason: format!("tick {} ({part:?}) is not an integer", i + 1),
        })?;
        *slot =
            u16::try_from(v)
                .ok()
                .filter(|&t| t <= max)
                .ok_or_else(|| CliError::BadArgument {
                    flag,
                    reason: format!("tick {} ({v}) is outside 0..{max}", i + 1),
                })?;
    }
    Ok(out)
}

pub(crate) fn length(flag: &'static str, text: &str) -> Result<f64, CliError> {
    let t = text.trim();
    let (num, scale) = if let Some(v) = t.strip_suffix("mm") {
        (v, 1e-3)
    } else if let Some(v) = t.strip_suffix("cm") {
        (v, 1e-2)
    } else if let Some(v) = t.strip_suffix('m') {
        (v, 1.0)
    } else {
        (t, 1.0)
    };
    let v: f64 = num.trim().parse().map_err(|_| CliError::BadArgument {
        flag,
        reason: format!("{text:?} is not a length (e.g. 5mm, 0.5cm, 0.005)"),
    })?;
    if !v.is_finite() || v <= 0.0 {
        return Err(CliError::BadArgument {
            flag,
            reason: format!("{text:?} must be a positive length"),
        });
    }
    Ok(v * scale)
}

/// Parses comma-separated finite numbers (any count ≥ 1).
pub(crate) fn number_list(flag: &'static str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|p| {
            let v: f64 = p.trim().parse().map_err(|_| CliError::BadArgument {
                flag,
                reason: format!("{p:?} is not a number"),
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(CliError::BadArgument {
                    flag,
                    reason: format!("{p:?} is not finite"),
                })
            }
        })
        .collect()
}

/// `values`, each within ±`max_abs` (in the flag's unit, named by `unit`): a bound from
/// what the arm can do, so that no computation meets an absurd magnitude.
pub(crate) fn within<const N: usize>(
    flag: &'static str,
    values: [f64; N],
    max_abs: f64,
    unit: &str,
) -> Result<[f64; N], CliError> {
    match values.iter().find(|v| v.abs() > max_abs) {
        Some(v) => Err(CliError::BadArgument {
            flag,
            reason: format!("{v} is outside ±{max_abs} {unit}"),
        }),
        None => Ok(values),
    }
}

/// A direction given as three comma-separated numbers, normalised. It is scaled by its
/// largest component first, so that neither `0,0,-1e155` (whose squares overflow) nor
/// `0,0,1e-320` (whose squares vanish) loses its direction; the zero vector is refused.
pub(crate) fn direction(
    flag: &'static str,
    text: &str,
) -> Result<nalgebra::UnitVector3<f64>, CliError> {
    let v = nalgebra::Vector3::from(numbers::<3>(flag, text)?);
    let scale = v.amax();
    if scale == 0.0 {
        return Err(CliError::BadArgument {
            flag,
            reason: "the direction must not be the zero vector".to_string(),
        });
    }
    Ok(nalgebra::Unit::new_normalize(v / scale))
}
