//! The states the servos are commanded through between two keyframes.
//!
//! Every servo's command moves linearly from one keyframe's ticks to the next, all servos
//! arriving together, rounded to the nearest tick: what SSC streaming sends. Sampled at
//! every tick of the servo that moves most (n = max |Δticks|, states at s = k/n), no
//! servo changes by more than one tick from one state to the next, and every rounded
//! state the linear command passes through at any s lies between two consecutive states
//! (each servo's rounding is monotone in s).

use arm::{SERVO_COUNT, Ticks};

/// The commanded states from `a` to `b`, both included: `max |b − a| + 1` states (one
/// when they are equal).
///
/// ```
/// let states = program::commanded_states(&[10, 0, 0, 0, 0, 0], &[13, 1, 0, 0, 0, 0]);
/// let base: Vec<u8> = states.iter().map(|s| s[0]).collect();
/// let shoulder: Vec<u8> = states.iter().map(|s| s[1]).collect();
/// assert_eq!(base, [10, 11, 12, 13]);
/// assert_eq!(shoulder, [0, 0, 1, 1]); // 1/3 rounds to 0, 2/3 to 1
/// ```
pub fn commanded_states(a: &Ticks, b: &Ticks) -> Vec<Ticks> {
    let n = (0..SERVO_COUNT)
        .map(|i| a[i].abs_diff(b[i]))
        .max()
        .unwrap_or(0);
    if n == 0 {
        return vec![*a];
    }
    (0..=u32::from(n))
        .map(|k| {
            std::array::from_fn(|i| {
                let (x, y) = (f64::from(a[i]), f64::from(b[i]));
                // Within [min(x, y), max(x, y)] ⊂ [0, 255]: the cast keeps the value.
                (x + (y - x) * f64::from(k) / f64::from(n)).round() as u8
            })
        })
        .collect()
}
