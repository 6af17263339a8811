//! Sampling a program through its interpolation model and the arm's FK.

use arm::SERVO_COUNT;
use nalgebra::Vector3;

use crate::{Program, ProgramArm, Tick};

/// One sample of a program's motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub time_s: f64,
    /// Servo positions \[fractional ticks\] (linear between keyframes).
    pub ticks: [f64; SERVO_COUNT],
    /// The tool point in the base frame \[m\].
    pub base_p_tool: Vector3<f64>,
    /// Index of the keyframe that ends the segment this sample lies in (0 before it).
    pub segment: usize,
}

/// A program sampled at a fixed rate, every keyframe time included.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The samples in time order.
    pub samples: Vec<Sample>,
}

/// The most samples a [`Trace`] takes on the fixed-rate grid (keyframes come on top):
/// about 90 MB of samples. [`Trace::sample`] lowers the rate where a long program would
/// need more; [`Trace::rate_for`] says to what.
pub const MAX_GRID_SAMPLES: f64 = 1_000_000.0;

impl Trace {
    /// The rate [`Trace::sample`] uses for `program` when asked for `rate_hz`: the rate
    /// itself, or lower where the program's duration times the rate would exceed
    /// [`MAX_GRID_SAMPLES`].
    pub fn rate_for<T: Tick>(program: &Program<T>, rate_hz: f64) -> f64 {
        let duration = program.duration_s();
        if duration * rate_hz > MAX_GRID_SAMPLES {
            MAX_GRID_SAMPLES / duration
        } else {
            rate_hz
        }
    }

    /// Samples `program` at `rate_hz` (plus every keyframe time), with FK of the model
    /// angles of the interpolated ticks. The rate is lowered to [`Trace::rate_for`], so
    /// that the work and the memory stay bounded for any program; a rate that is not a
    /// positive number gives no samples.
    pub fn sample<A: ProgramArm>(program: &Program<A::Tick>, arm: &A, rate_hz: f64) -> Trace {
        let k = &program.keyframes;
        let mut samples = Vec::new();
        if k.is_empty() || rate_hz.is_nan() || rate_hz <= 0.0 {
            return Trace { samples };
        }
        let rate_hz = Trace::rate_for(program, rate_hz);
        let dt = 1.0 / rate_hz;
        let sample = |t: f64, segment: usize| {
            let ticks = program.ticks_at(t);
            let p = arm.tool_point(&ticks);
            Sample {
                time_s: t,
                ticks,
                base_p_tool: p,
                segment,
            }
        };
        samples.push(sample(k[0].time_s, 0));
        for i in 1..k.len() {
            let (t0, t1) = (k[i - 1].time_s, k[i].time_s);
            // Samples strictly inside the segment on the global grid, then its end. The
            // grid index is a float: exact for the at most 2^53 points a bounded rate gives.
            let mut n = (t0 / dt).floor() + 1.0;
            loop {
                let t = n * dt;
                if t >= t1 - 1e-12 {
                    break;
                }
                if t > t0 + 1e-12 {
                    samples.push(sample(t, i));
                }
                n += 1.0;
            }
            samples.push(sample(t1, i));
        }
        Trace { samples }
    }

    /// The length of the tool path \[m\] (sum of distances between samples).
    pub fn path_length_m(&self) -> f64 {
        self.samples
            .windows(2)
            .map(|w| (w[1].base_p_tool - w[0].base_p_tool).norm())
            .sum()
    }
}
