//! The configurations the map's sampling reaches a cell with, whatever the limits: the
//! closed-form IK of every approach direction and every pitch of the roll-0 sweep, solved
//! for the arm with each servo over its whole tick range 0..255. A set of limits keeps the
//! samples inside it; nothing else about a sample depends on the limits, which is what
//! makes every answer of [`super`] monotone in them.

use std::f64::consts::{PI, TAU};

use arm::{Arm, IkSolutions, JOINT_COUNT, JointAngles};
use nalgebra::{Unit, Vector3};

use crate::workspace::MapSpec;
use crate::workspace::map::wrap;

/// The tolerance of a tick comparison: a sample exactly at a limit is inside it.
pub(crate) const TICK_EPS: f64 = 1e-9;

/// The direction index of a configuration from the pitch sweep (no direction).
pub(crate) const SWEEP: u32 = u32::MAX;

/// One configuration reaching a cell's point (r, 0, z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sample {
    /// The base angle, wrapped into (−π, π] \[rad\].
    pub q1: f64,
    /// The fractional servo tick of each joint (the base's for the representative of
    /// `q1` nearest the servo's centre).
    pub tick: [f64; JOINT_COUNT],
    /// The approach direction it reaches the point along, or [`SWEEP`].
    pub direction: u32,
    /// Clear of the obstacles where it is, at azimuth 0 (what the index counts).
    pub clear_here: bool,
    /// Clear at every azimuth (what the volume counts; the same as `clear_here` without
    /// boxes).
    pub clear_everywhere: bool,
}

/// The arm with every servo over its whole tick range: the IK of the sampling is solved
/// for it, so that its joint angles do not depend on the limits.
pub(crate) fn full_range(arm: &Arm) -> Arm {
    let mut joints = arm.joints;
    for j in &mut joints {
        j.servo.min = 0;
        j.servo.max = 255;
    }
    Arm::new(arm.name.clone(), arm.geometry, joints, arm.gripper)
}

/// Per-thread scratch of the sampling.
#[derive(Default)]
pub(crate) struct Scratch {
    sols: IkSolutions,
    /// The samples of the cell last sampled.
    pub samples: Vec<Sample>,
}

/// The ticks of `q` on `full`'s servos, `None` when a joint lies outside 0..255.
fn ticks(full: &Arm, q: &JointAngles) -> Option<[f64; JOINT_COUNT]> {
    let mut out = [0.0; JOINT_COUNT];
    for (i, t) in out.iter_mut().enumerate() {
        let j = &full.joints[i];
        *t = if i == 0 {
            // The base turns freely in the sweep: its tick is that of the angle's
            // representative nearest the servo's centre.
            let centre = j.angle(127.5);
            j.tick_exact(centre + wrap(q[0] - centre))
        } else {
            let t = j.tick_exact(q[i]);
            if !(-TICK_EPS..=255.0 + TICK_EPS).contains(&t) {
                return None;
            }
            t
        };
    }
    Some(out)
}

/// Samples the cell at (r, z) into `scratch.samples` (in direction order, the sweep's
/// last) and returns the kinematic evaluations made. `full` is [`full_range`] of the
/// arm, `dirs` the map's approach directions. Out of reach: no samples.
pub(crate) fn sample_cell(
    full: &Arm,
    spec: &MapSpec,
    dirs: &[Unit<Vector3<f64>>],
    (r, z): (f64, f64),
    scratch: &mut Scratch,
) -> u64 {
    scratch.samples.clear();
    let g = &full.geometry;
    let to_shoulder = ((r - g.r_sk1).powi(2) + (z - g.h_sk1).powi(2)).sqrt();
    if to_shoulder - g.hand() > g.l_cl1 + g.forearm() + 1e-9 {
        return 0;
    }
    let target = Vector3::new(r, 0.0, z);
    let symmetric = spec.obstacles.boxes.is_empty();
    let mut evals = 0u64;
    let keep = |sols: &IkSolutions, direction: u32, out: &mut Vec<Sample>, evals: &mut u64| {
        for s in sols.iter() {
            let Some(tick) = ticks(full, &s.q) else {
                continue;
            };
            *evals += 1;
            let points = full.joint_points(&s.q);
            let clear_here = spec.obstacles.clear(&points);
            let clear_everywhere = if symmetric {
                clear_here
            } else {
                spec.obstacles.clear_at_every_azimuth(&points)
            };
            // A sweep configuration serves only the volume.
            let useful = if direction == SWEEP {
                clear_everywhere
            } else {
                clear_here || clear_everywhere
            };
            if useful {
                out.push(Sample {
                    q1: wrap(s.q[0]),
                    tick,
                    direction,
                    clear_here,
                    clear_everywhere,
                });
            }
        }
    };
    for (d, a) in dirs.iter().enumerate() {
        full.ik_approach_into(&target, a, &mut scratch.sols);
        evals += scratch.sols.len() as u64;
        keep(&scratch.sols, d as u32, &mut scratch.samples, &mut evals);
    }
    let steps = (TAU / spec.pitch_step_rad).round().max(1.0) as usize;
    for k in 0..steps {
        let phi = -PI + k as f64 * spec.pitch_step_rad;
        full.ik_pitch_into(&target, phi, &mut scratch.sols);
        evals += scratch.sols.len() as u64;
        keep(&scratch.sols, SWEEP, &mut scratch.samples, &mut evals);
    }
    evals
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::fibonacci_sphere;

    /// Every sample reaches its cell's point: FK of its angles, from its ticks, lands on
    /// (r, 0, z); and its ticks lie in the servo's whole range.
    #[test]
    fn every_sample_reaches_its_point_by_forward_kinematics() {
        let arm = Arm::nominal();
        let full = full_range(&arm);
        let spec = MapSpec {
            directions: 40,
            pitch_step_rad: 10f64.to_radians(),
            ..MapSpec::default_for_report()
        };
        let dirs = fibonacci_sphere(spec.directions);
        let mut scratch = Scratch::default();
        let mut total = 0;
        for (r, z) in [(0.2, 0.1), (0.3, 0.25), (0.1, 0.35), (0.05, 0.05)] {
            sample_cell(&full, &spec, &dirs, (r, z), &mut scratch);
            total += scratch.samples.len();
            for s in &scratch.samples {
                let mut q = [0.0; JOINT_COUNT];
                for (i, qi) in q.iter_mut().enumerate() {
                    *qi = full.joints[i].angle(s.tick[i]);
                }
                let (p, _) = full.tool_point_and_approach(&q);
                assert!(
                    (p - Vector3::new(r, 0.0, z)).norm() < 1e-6,
                    "{r} {z}: {p:?} from {s:?}"
                );
                assert!(
                    s.tick[1..]
                        .iter()
                        .all(|t| (-1e-9..=255.0 + 1e-9).contains(t))
                );
            }
        }
        assert!(total > 100, "{total} samples");
    }
}
