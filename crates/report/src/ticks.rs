//! Axis ticks: where they go (steps of 1, 2 or 5 × 10ⁿ; decades on a log axis) and how
//! they read (no needless decimals, never `-0`, large and small values as `m×10ⁿ`).

/// Values at least this large (in magnitude) are written as `m×10ⁿ`.
const LARGE: f64 = 1e5;
/// Values this small or smaller (in magnitude, not 0) are written as `m×10ⁿ`.
const SMALL: f64 = 1e-3;

/// The ticks of an axis: where they are and what they read.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// The tick positions, increasing (axis units; log10 of the value on a log axis).
    pub values: Vec<f64>,
    /// The text of each tick.
    pub labels: Vec<String>,
}

impl Ticks {
    /// The label of the tick nearest `v` (plotters asks by position).
    pub(crate) fn label_at(&self, v: f64) -> String {
        self.values
            .iter()
            .zip(&self.labels)
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }
}

/// The smallest step of 1, 2 or 5 × 10ⁿ that cuts `span` into at most `max_ticks` parts.
fn nice_step(span: f64, max_ticks: usize) -> f64 {
    let raw = span / max_ticks.max(1) as f64;
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade)
}

/// Ticks on a linear axis over `lo..=hi`: multiples of a step of 1, 2 or 5 × 10ⁿ, at
/// most `max_ticks + 1` of them and, when a step that fine allows it, at least two; labelled
/// by [`tick_labels`]. An empty or non-finite
/// range has no ticks.
pub fn linear_ticks(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(lo.is_finite() && hi.is_finite()) || hi - lo <= 0.0 {
        return Ticks {
            values: Vec::new(),
            labels: Vec::new(),
        };
    }
    let step = nice_step(hi - lo, max_ticks);
    let (first, last) = ((lo / step).ceil(), (hi / step).floor());
    // first..=last are whole numbers, at most max_ticks + 1 apart.
    let values: Vec<f64> = (0..=((last - first).max(0.0) as i64))
        .map(|k| (first + k as f64) * step)
        .map(|v| if v.abs() < step * 1e-9 { 0.0 } else { v })
        .collect();
    if values.len() < 2 && max_ticks < 64 {
        // Two ticks at least, so that the scale can be read.
        return linear_ticks(lo, hi, 2 * max_ticks.max(1));
    }
    let labels = tick_labels(&values);
    Ticks { values, labels }
}

/// The fewest labelled ticks a log axis shows (when its length allows them).
const MIN_LOG_TICKS: usize = 5;

/// The mantissas of a log axis' ticks within each decade, coarsest first.
const LOG_MANTISSAS: [&[f64]; 4] = [
    &[1.0],
    &[1.0, 2.0, 5.0],
    &[1.0, 2.0, 3.0, 5.0, 7.0],
    &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
];

/// The tick positions of one mantissa set over `lo..=hi` (log10 of the values).
fn log_positions(lo: f64, hi: f64, mantissas: &[f64]) -> Vec<f64> {
    let (d0, d1) = (lo.floor() as i32, hi.ceil() as i32);
    (d0..=d1)
        .flat_map(|d| mantissas.iter().map(move |m| f64::from(d) + m.log10()))
        .filter(|v| *v >= lo - 1e-12 && *v <= hi + 1e-12)
        .collect()
}

/// Ticks on a log10 axis whose positions run over `lo..=hi` (log10 of the values), at
/// most `max_ticks + 1` of them (at least six allowed): the decades (every k-th one when
/// they are more), or, where they give fewer than five, the coarsest finer set that gives
/// that many (1, 2 and 5; then 1, 2, 3, 5 and 7; then every whole mantissa and 1.5), else
/// the richest that fits. Where that is fewer than three, linear ticks over the values,
/// placed at their logs: every log axis reads at least three labelled values.
pub fn log_ticks(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Ticks {
            values: Vec::new(),
            labels: Vec::new(),
        };
    }
    let most = max_ticks.max(MIN_LOG_TICKS) + 1;
    let sets: Vec<Vec<f64>> = LOG_MANTISSAS
        .iter()
        .map(|m| log_positions(lo, hi, m))
        .collect();
    let decades = &sets[0];
    let values = if decades.len() > most {
        // More decades than room: every k-th one.
        let k = decades.len().div_ceil(most);
        decades.iter().step_by(k).copied().collect()
    } else if let Some(v) = sets
        .iter()
        .find(|v| v.len() >= MIN_LOG_TICKS && v.len() <= most)
    {
        v.clone()
    } else {
        let richest = sets
            .iter()
            .filter(|v| v.len() <= most)
            .max_by_key(|v| v.len())
            .cloned()
            .unwrap_or_default();
        if richest.len() >= 3 {
            richest
        } else {
            // Narrower than the finest mantissas: linear ticks over the values.
            let t = linear_ticks(10f64.powf(lo), 10f64.powf(hi), MIN_LOG_TICKS);
            let values = t.values.iter().map(|v| v.log10()).collect();
            return Ticks {
                values,
                labels: t.labels,
            };
        }
    };
    let labels = values
        .iter()
        .map(|v| {
            let x = 10f64.powf(*v);
            // The value written plainly; a power of ten alone as `10ⁿ`.
            let label = tick_labels(&[x]).pop().unwrap_or_default();
            label
                .strip_prefix("1×")
                .map_or(label.clone(), str::to_string)
        })
        .collect();
    Ticks { values, labels }
}

/// Superscript digits of `n` (`-3` → `⁻³`).
fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        // A decimal digit: its value indexes DIGITS.
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// The fewest decimals (at most 9) that write every value of `values` exactly to a
/// millionth of `step`.
fn decimals(values: &[f64], step: f64) -> usize {
    (0..=9)
        .find(|&d| {
            let p = 10f64.powi(d as i32);
            values
                .iter()
                .all(|v| (v - (v * p).round() / p).abs() <= step.abs() * 1e-6)
        })
        .unwrap_or(9)
}

/// Labels for a set of tick values, one per value, in one format: as many decimals as the
/// values need and no more (`250`, not `250.0`; `0.25` and `0.50` side by side), never
/// `-0`; when the largest magnitude is at least 10⁵ or below 10⁻³ every label is a
/// mantissa times a common power of ten (`1.5×10⁷`), 0 stays `0`.
pub fn tick_labels(values: &[f64]) -> Vec<String> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let largest = finite.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let exponent = if largest >= LARGE || (largest > 0.0 && largest < SMALL) {
        largest.log10().floor() as i32
    } else {
        0
    };
    let scale = 10f64.powi(-exponent);
    let scaled: Vec<f64> = finite.iter().map(|v| v * scale).collect();
    // The step between ticks sets the precision; one value alone is written to 3
    // significant digits.
    let step = scaled
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let step = if step.is_finite() {
        step
    } else {
        scaled.first().map_or(1.0, |v| v.abs().max(1e-300)) * 1e-3
    };
    let d = decimals(&scaled, step);
    values
        .iter()
        .map(|v| {
            if !v.is_finite() {
                return v.to_string();
            }
            let m = v * scale;
            let mut text = format!("{m:.d$}");
            if text
                .trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                // Zero, however it rounded: no sign, no decimals, no power of ten.
                return "0".to_string();
            }
            if exponent != 0 {
                text.push_str("×10");
                text.push_str(&superscript(exponent));
            }
            text
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::{linear_ticks, log_ticks, tick_labels};

    fn labels(v: &[f64]) -> Vec<String> {
        tick_labels(v)
    }

    #[test]
    fn whole_values_have_no_decimals_and_fractions_only_those_they_need() {
        assert_eq!(
            labels(&[0.0, 50.0, 100.0, 250.0]),
            ["0", "50", "100", "250"]
        );
        assert_eq!(
            labels(&[0.0, 0.25, 0.5, 0.75]),
            ["0", "0.25", "0.50", "0.75"]
        );
        assert_eq!(
            labels(&[0.1, 0.2, 0.30000000000000004]),
            ["0.1", "0.2", "0.3"]
        );
        assert_eq!(
            labels(&[-0.2, -0.1, 0.0, 0.1]),
            ["-0.2", "-0.1", "0", "0.1"]
        );
    }

    #[test]
    fn minus_zero_never_shows() {
        assert_eq!(labels(&[-0.0, 1.0]), ["0", "1"]);
        assert_eq!(labels(&[-1e-17, 0.1, 0.2]), ["0", "0.1", "0.2"]);
        for t in [linear_ticks(-0.3, 0.3, 6), linear_ticks(-1e-9, 1.0, 5)] {
            let signed_zero =
                |l: &String| l.starts_with('-') && !l.contains(|c: char| ('1'..='9').contains(&c));
            assert!(!t.labels.iter().any(signed_zero), "{t:?}");
        }
    }

    #[test]
    fn large_and_small_values_take_a_common_power_of_ten() {
        assert_eq!(
            labels(&[0.0, 5e6, 1e7, 1.5e7]),
            ["0", "0.5×10⁷", "1.0×10⁷", "1.5×10⁷"]
        );
        assert_eq!(labels(&[15_000_000.0]), ["1.5×10⁷"]);
        assert_eq!(labels(&[2e-4, 4e-4, 6e-4]), ["2×10⁻⁴", "4×10⁻⁴", "6×10⁻⁴"]);
        // Below 10⁵ values are written out.
        assert_eq!(labels(&[20_000.0, 40_000.0]), ["20000", "40000"]);
    }

    #[test]
    fn linear_ticks_are_nice_steps_inside_the_range() {
        let t = linear_ticks(-0.037, 0.412, 10);
        assert_eq!(t.values.len(), t.labels.len());
        assert!(t.values.len() >= 4 && t.values.len() <= 11, "{t:?}");
        assert!(
            t.values.iter().all(|v| (-0.037..=0.412).contains(v)),
            "{t:?}"
        );
        assert_eq!(
            t.labels,
            [
                "0", "0.05", "0.10", "0.15", "0.20", "0.25", "0.30", "0.35", "0.40"
            ]
        );
        let t = linear_ticks(0.0, 255.0, 6);
        assert_eq!(t.labels, ["0", "50", "100", "150", "200", "250"]);
        assert!(linear_ticks(1.0, 1.0, 5).values.is_empty());
        assert!(linear_ticks(0.0, f64::NAN, 5).values.is_empty());
        // Every step is 1, 2 or 5 × 10ⁿ and the count stays bounded, over many ranges.
        for k in 1..200 {
            let hi = f64::from(k) * 0.0137;
            for n in [3, 5, 10] {
                let t = linear_ticks(-hi / 3.0, hi, n);
                assert!(
                    t.values.len() <= n + 1 && t.values.len() >= 2,
                    "{hi} {n} {t:?}"
                );
                let step = t.values[1] - t.values[0];
                let m = step / 10f64.powf(step.log10().floor());
                assert!(
                    [1.0, 2.0, 5.0].iter().any(|x| (m - x).abs() < 1e-6),
                    "{step}"
                );
            }
        }
    }

    #[test]
    fn log_ticks_are_decades_with_finer_mantissas_when_few() {
        let t = log_ticks(-3.2, 1.4, 10);
        assert_eq!(t.labels, ["0.001", "0.01", "0.1", "1", "10"]);
        assert_eq!(t.values, [-3.0, -2.0, -1.0, 0.0, 1.0]);
        let t = log_ticks(-1.5, 0.5, 10);
        assert_eq!(t.labels, ["0.05", "0.1", "0.2", "0.5", "1", "2"]);
        // Four decades give five ticks; three give four, so 2 and 5 times them join.
        assert_eq!(
            log_ticks(-7.0, -3.0, 10).labels,
            ["10⁻⁷", "10⁻⁶", "10⁻⁵", "10⁻⁴", "0.001"]
        );
        assert_eq!(log_ticks(-7.0, -4.0, 10).values.len(), 10);
        assert_eq!(
            log_ticks(-6.8, -5.2, 10).labels,
            ["2×10⁻⁷", "5×10⁻⁷", "10⁻⁶", "2×10⁻⁶", "5×10⁻⁶"]
        );
        // Many decades on a short axis: no more than it has room for.
        let t = log_ticks(-13.0, 0.5, 10);
        assert_eq!(t.values, [-13.0, -11.0, -9.0, -7.0, -5.0, -3.0, -1.0]);
    }

    #[test]
    fn a_log_axis_under_two_decades_reads_at_least_four_values() {
        // The programmed-error chart's range: 0.19 mm to 2.6 mm.
        let (lo, hi) = (0.19f64.log10(), 2.6f64.log10());
        let t = log_ticks(lo, hi, 10);
        assert!(t.values.len() >= 4, "{t:?}");
        assert_eq!(t.labels, ["0.2", "0.3", "0.5", "0.7", "1", "2"]);
        // Narrower still: every whole mantissa, then linear ticks over the values.
        for (a, b) in [(0.6f64, 1.4f64), (0.42, 0.58), (1.01, 1.09)] {
            let t = log_ticks(a.log10(), b.log10(), 10);
            assert!(t.values.len() >= 3, "{a}..{b}: {t:?}");
            assert!(t.values.windows(2).all(|w| w[0] < w[1]), "{a}..{b}: {t:?}");
            for (v, l) in t.values.iter().zip(&t.labels) {
                let x: f64 = l.parse().unwrap();
                assert!((x.log10() - v).abs() < 1e-9, "{l} at {v}");
            }
        }
    }
}
