//! The states the servos are commanded through between two keyframes: the one model of
//! intermediate commands that the planners check and the executors send.
//!
//! Every servo's command moves linearly from one keyframe's ticks to the next, all servos
//! arriving together, rounded to the nearest tick, a half tick rounding toward the
//! target ([`commanded_tick`]); the SSC stream sends exactly these values. Sampled at every
//! tick of the servo that moves most (n = max |Δticks|, states at s = k/n), no servo changes
//! by more than one tick from one state to the next, and every rounded state the linear
//! command passes through at any s lies between two consecutive states (each servo's
//! rounding is monotone in s).
//!
//! A *step* is a move in which no servo changes by more than one tick: its commanded
//! states are its two keyframes, every changed servo switching at the same instant (half
//! way), so a program of steps is commanded through exactly its keyframes, in order.

use arm::SERVO_COUNT;

use crate::Tick;

/// A servo's command at fraction `s` ∈ \[0, 1\] of the move from tick `from` to `to`:
/// `from + sign(Δ)·⌊|Δ|·s + ½⌋`, the nearest tick with a half tick rounding toward `to`,
/// so that the servos of a step switch together.
///
/// ```
/// assert_eq!(program::commanded_tick(4u8, 5, 0.5), 5);
/// assert_eq!(program::commanded_tick(5u8, 4, 0.5), 4); // toward the target, not up
/// assert_eq!(program::commanded_tick(5u8, 4, 0.49), 5);
/// assert_eq!(program::commanded_tick(4000u16, 1000, 0.5), 2500); // 12-bit ticks
/// assert_eq!(program::commanded_tick(10u8, 13, 1.0 / 3.0), 11);
/// ```
pub fn commanded_tick<T: Tick>(from: T, to: T, s: f64) -> T {
    let (a, b): (u32, u32) = (from.into(), to.into());
    let d = f64::from(a.abs_diff(b));
    // ⌊d·s + ½⌋ lies in [0, d] for s in [0, 1]: the cast keeps the value.
    let k = (d * s.clamp(0.0, 1.0) + 0.5).floor().min(d) as u32;
    let c = if b >= a { a + k } else { a - k };
    // c lies between two ticks of type T, so it is one.
    T::try_from(c).unwrap_or(from)
}

/// Every servo's [`commanded_tick`] at fraction `s` of the move from `a` to `b`.
pub fn commanded_at<T: Tick>(
    a: &[T; SERVO_COUNT],
    b: &[T; SERVO_COUNT],
    s: f64,
) -> [T; SERVO_COUNT] {
    std::array::from_fn(|i| commanded_tick(a[i], b[i], s))
}

/// Whether the move from `a` to `b` is a step: no servo changes by more than one tick.
pub fn is_step<T: Tick>(a: &[T; SERVO_COUNT], b: &[T; SERVO_COUNT]) -> bool {
    a.iter().zip(b).all(|(x, y)| {
        let (x, y): (u32, u32) = ((*x).into(), (*y).into());
        x.abs_diff(y) <= 1
    })
}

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
pub fn commanded_states<T: Tick>(
    a: &[T; SERVO_COUNT],
    b: &[T; SERVO_COUNT],
) -> Vec<[T; SERVO_COUNT]> {
    let n = (0..SERVO_COUNT)
        .map(|i| {
            let (x, y): (u32, u32) = (a[i].into(), b[i].into());
            x.abs_diff(y)
        })
        .max()
        .unwrap_or(0);
    if n == 0 {
        return vec![*a];
    }
    (0..=n)
        .map(|k| commanded_at(a, b, f64::from(k) / f64::from(n)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm::Ticks;

    #[test]
    fn a_step_is_commanded_through_its_two_ends_only() {
        let a: Ticks = [10, 20, 30, 40, 50, 60];
        let b: Ticks = [11, 19, 30, 41, 49, 60];
        assert!(is_step(&a, &b));
        assert_eq!(commanded_states(&a, &b), vec![a, b]);
        // At any fraction the command is one end or the other, never a mix.
        for k in 0..=1000 {
            let c = commanded_at(&a, &b, f64::from(k) / 1000.0);
            assert!(c == a || c == b, "{k}: {c:?}");
            assert_eq!(c == b, k >= 500, "{k}");
        }
    }

    #[test]
    fn commands_stay_between_the_ends_and_are_monotone() {
        for (from, to) in [(0u8, 255u8), (255, 0), (7, 7), (100, 97)] {
            let mut last = from;
            for k in 0..=997 {
                let c = commanded_tick(from, to, f64::from(k) / 997.0);
                assert!(c >= from.min(to) && c <= from.max(to));
                assert!(c.abs_diff(last) <= 1);
                assert!((to >= from && c >= last) || (to < from && c <= last));
                last = c;
            }
            assert_eq!(last, to);
        }
    }
}
