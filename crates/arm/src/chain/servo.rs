//! Servos counted in ticks per turn (bus servos such as the Feetech STS3215, 4096 ticks
//! a turn): the conversion between ticks and a joint's model angle, and the limits.
//!
//! model angle \[rad\] = sign · (tick − center) · 2π / ticks_per_turn + angle_at_center.
//! An imported arm's model angle is its URDF joint position, so with LeRobot's convention
//! (tick 2048 at the middle of the range is the URDF's zero, increasing ticks increase the
//! joint position) `center = 2048`, `sign = 1`, `angle_at_center = 0`.

use std::f64::consts::TAU;

/// The highest tick a description may name (a 12-bit position register).
pub const MAX_TICK: u16 = 4095;

/// One servo of a chain arm: its ticks and how they map to the joint's model angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnServo {
    /// The servo's bus ID.
    pub id: u8,
    /// Ticks per full turn (4096 on an STS3215).
    pub ticks_per_turn: u16,
    /// The tick at which the joint is at `angle_at_center`.
    pub center: u16,
    /// The lowest tick the servo is allowed.
    pub min: u16,
    /// The highest tick the servo is allowed.
    pub max: u16,
    /// The tick of the rest (home) pose.
    pub home: u16,
    /// +1 or −1: the direction of increasing ticks in model angle.
    pub sign: i8,
    /// The model angle at `center` \[rad\].
    pub angle_at_center: f64,
    /// The fastest allowed motion \[ticks/s\].
    pub max_speed_ticks_per_s: f64,
    /// The servo's Homing_Offset register when its ticks were calibrated (`calibrate
    /// --port … --protocol feetech`), if they were: `Present_Position = actual −
    /// Homing_Offset`, so a servo re-homed since puts every tick elsewhere, and `run`
    /// refuses it.
    pub homing_offset: Option<i16>,
}

impl TurnServo {
    /// One tick as an angle \[rad\].
    pub fn rad_per_tick(&self) -> f64 {
        TAU / f64::from(self.ticks_per_turn)
    }

    /// The model angle \[rad\] of a (possibly fractional) tick.
    pub fn angle(&self, tick: f64) -> f64 {
        f64::from(self.sign) * (tick - f64::from(self.center)) * self.rad_per_tick()
            + self.angle_at_center
    }

    /// The fractional tick of a model angle \[rad\] (no rounding, no clamping).
    pub fn tick_exact(&self, angle: f64) -> f64 {
        f64::from(self.center)
            + f64::from(self.sign) * (angle - self.angle_at_center) / self.rad_per_tick()
    }

    /// The nearest tick to a model angle, clamped into `[min, max]` (the centre for NaN).
    pub fn nearest_tick(&self, angle: f64) -> u16 {
        let exact = self.tick_exact(angle);
        if exact.is_nan() {
            return self.center;
        }
        // A saturating float → int cast, then clamped into the servo's range.
        (exact.round() as i64).clamp(i64::from(self.min), i64::from(self.max)) as u16
    }

    /// The joint's limits as model angles `(lowest, highest)` \[rad\].
    pub fn limits(&self) -> (f64, f64) {
        let a = self.angle(f64::from(self.min));
        let b = self.angle(f64::from(self.max));
        (a.min(b), a.max(b))
    }

    /// Whether `tick` lies in `[min, max]`.
    pub fn contains(&self, tick: u16) -> bool {
        (self.min..=self.max).contains(&tick)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sts() -> TurnServo {
        TurnServo {
            id: 1,
            ticks_per_turn: 4096,
            center: 2048,
            min: 0,
            max: 4095,
            home: 2048,
            sign: 1,
            angle_at_center: 0.0,
            max_speed_ticks_per_s: 2048.0,
            homing_offset: None,
        }
    }

    #[test]
    fn ticks_and_angles_invert_each_other() {
        for sign in [1, -1] {
            let s = TurnServo {
                sign,
                angle_at_center: 0.3,
                ..sts()
            };
            for t in [0u16, 1, 1000, 2048, 4095] {
                let a = s.angle(f64::from(t));
                assert!((s.tick_exact(a) - f64::from(t)).abs() < 1e-9);
                assert_eq!(s.nearest_tick(a), t);
            }
        }
    }

    #[test]
    fn a_tick_is_0_088_degrees_and_a_quarter_turn_is_1024_ticks() {
        let s = sts();
        assert!((s.rad_per_tick().to_degrees() - 0.087890625).abs() < 1e-12);
        assert!((s.angle(3072.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(s.nearest_tick(f64::NAN), 2048);
        assert_eq!(s.nearest_tick(1e308), 4095);
        assert_eq!(s.nearest_tick(-1e308), 0);
    }
}
