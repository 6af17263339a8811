//! Servo calibration: the conversion between ticks and model angles, and the limits.
//!
//! model angle \[rad\] = sign · (ticks − center) · (π/2) / ticks_per_90 + angle_at_center
//! (the robot servers' convention, docs/conventions.md "Servo calibration"). A joint
//! calibrated from measured poses (`pioneer-arm calibrate --fit`) carries its centre and
//! ticks per 90° as real numbers ([`FittedServo`]), which then take the place of the
//! integer ones in the formula.

use std::f64::consts::FRAC_PI_2;

/// The tick-level facts of one servo, as the arm's FLASH (ARMINFO) holds them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoCalibration {
    /// Tick of the servo's centre position.
    pub center: u8,
    /// Ticks per 90° of rotation (≥ 1).
    pub ticks_per_90: u8,
    /// Lowest tick the firmware accepts.
    pub min: u8,
    /// Highest tick the firmware accepts.
    pub max: u8,
    /// Tick of the home (park) position.
    pub home: u8,
    /// Fastest allowed motion \[ticks/s\].
    pub max_speed_ticks_per_s: f64,
}

impl ServoCalibration {
    /// `tick` clamped into `[min, max]`.
    pub fn clamp(&self, tick: i64) -> u8 {
        // The clamp bounds are u8, so the cast cannot truncate.
        tick.clamp(i64::from(self.min), i64::from(self.max)) as u8
    }

    /// Whether `tick` lies inside `[min, max]`.
    pub fn contains(&self, tick: u8) -> bool {
        (self.min..=self.max).contains(&tick)
    }
}

/// The real-valued centre and scale of a joint fitted to measured poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedServo {
    /// Tick of the centre position (a real number) \[ticks\].
    pub center: f64,
    /// Ticks per 90° of rotation (a real number, > 0).
    pub ticks_per_90: f64,
}

/// Calibration of a rotary joint: ticks ↔ model angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCalibration {
    /// Tick-level servo facts.
    pub servo: ServoCalibration,
    /// +1 or −1: the direction of increasing ticks in model angle.
    pub sign: i8,
    /// Model angle at the centre tick \[rad\].
    pub angle_at_center: f64,
    /// The fitted real centre and scale, when the joint was calibrated from measured
    /// poses; they replace `servo.center` and `servo.ticks_per_90` in the conversion.
    pub fitted: Option<FittedServo>,
}

impl JointCalibration {
    /// The centre tick used by the conversion: the fitted real value, or `servo.center`.
    pub fn center(&self) -> f64 {
        self.fitted
            .map_or(f64::from(self.servo.center), |f| f.center)
    }

    /// Ticks per 90° used by the conversion: the fitted real value, or
    /// `servo.ticks_per_90`.
    pub fn ticks_per_90(&self) -> f64 {
        self.fitted
            .map_or(f64::from(self.servo.ticks_per_90), |f| f.ticks_per_90)
    }

    /// Model angle \[rad\] of a (possibly fractional) tick value.
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// let base = arm::Arm::nominal().joints[0];
    /// // Nominal: centre 127, 100 ticks per 90°, sign −1.
    /// assert_relative_eq!(base.angle(227.0), -std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    /// ```
    pub fn angle(&self, tick: f64) -> f64 {
        f64::from(self.sign) * (tick - self.center()) * FRAC_PI_2 / self.ticks_per_90()
            + self.angle_at_center
    }

    /// The fractional tick value of a model angle \[rad\] (no rounding, no clamping).
    pub fn tick_exact(&self, angle: f64) -> f64 {
        self.center()
            + f64::from(self.sign) * (angle - self.angle_at_center) * self.ticks_per_90()
                / FRAC_PI_2
    }

    /// The nearest tick to a model angle \[rad\], clamped into `[min, max]`.
    pub fn nearest_tick(&self, angle: f64) -> u8 {
        let exact = self.tick_exact(angle);
        if exact.is_nan() {
            return self.servo.center;
        }
        // Saturating float → int cast, then clamped into the servo's u8 range.
        self.servo.clamp(exact.round() as i64)
    }

    /// Model angle of one tick \[rad\].
    pub fn rad_per_tick(&self) -> f64 {
        FRAC_PI_2 / self.ticks_per_90()
    }

    /// The joint's limits as model angles `(lowest, highest)` \[rad\].
    pub fn limits(&self) -> (f64, f64) {
        let a = self.angle(f64::from(self.servo.min));
        let b = self.angle(f64::from(self.servo.max));
        (a.min(b), a.max(b))
    }
}

/// Calibration of the gripper: ticks ↔ finger gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperCalibration {
    /// Tick-level servo facts: `min` closes the fingers, `max` opens them.
    pub servo: ServoCalibration,
    /// Finger gap at `min` ticks \[m\].
    pub gap_closed_m: f64,
    /// Finger gap at `max` ticks \[m\].
    pub gap_open_m: f64,
}

impl GripperCalibration {
    /// Finger gap \[m\] at a tick value (linear between the closed and open ends).
    pub fn gap(&self, tick: f64) -> f64 {
        let (min, max) = (f64::from(self.servo.min), f64::from(self.servo.max));
        if max <= min {
            return self.gap_closed_m;
        }
        let s = ((tick - min) / (max - min)).clamp(0.0, 1.0);
        self.gap_closed_m + s * (self.gap_open_m - self.gap_closed_m)
    }

    /// The tick that opens the fingers to at least `gap_m` (clamped to the servo range).
    pub fn tick_for_gap(&self, gap_m: f64) -> u8 {
        let (min, max) = (f64::from(self.servo.min), f64::from(self.servo.max));
        let span = self.gap_open_m - self.gap_closed_m;
        if span <= 0.0 || gap_m.is_nan() {
            return self.servo.max;
        }
        let s = ((gap_m - self.gap_closed_m) / span).clamp(0.0, 1.0);
        // The smallest tick whose gap is at least `gap_m`; the 1e-9 absorbs the rounding
        // of `min + s·span` (105.00000000000001 must give 105, not 106).
        self.servo
            .clamp((min + s * (max - min) - 1e-9).ceil() as i64)
    }
}
