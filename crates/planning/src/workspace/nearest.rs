//! The reachable point nearest to one that is not: what `reach --point` offers instead.
//!
//! The map proposes, the answer of [`super::reachable`] decides. Every reachable cell of
//! the map is a ring about the yaw axis; on each ring, the points at the azimuths (in
//! steps of [`AZIMUTH_STEP_DEG`]) where the map says the ring is reached are candidates.
//! They are tried nearest first with the orientation asked for, and the first one the
//! answer reaches is moved towards the target by bisection along the segment between
//! them, to within [`BISECTION_M`] of where the answer turns. The point returned is
//! therefore one `reach` itself calls reachable, with its configuration; it is the
//! nearest such point up to the map's resolution (the cells the map calls unreachable,
//! an under-claim next to box obstacles, are not tried).

use std::f64::consts::TAU;

use arm::{Arm, JointAngles};
use nalgebra::Vector3;

use super::map::Map;
use super::reachable::{Orientation, Reacher, cylindrical};

/// The azimuth step of the candidates on each ring \[deg\].
pub const AZIMUTH_STEP_DEG: f64 = 2.0;

/// How close the bisection comes to where the answer turns \[m\].
pub const BISECTION_M: f64 = 1e-5;

/// A point the answer of [`super::reachable`] reaches, near a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// The point (base frame) \[m\].
    pub point_m: Vector3<f64>,
    /// A configuration that puts the tool point there with the orientation asked for.
    pub configuration: JointAngles,
    /// Its distance from the target \[m\] (0 when the target is reachable).
    pub distance_m: f64,
}

/// The reachable point nearest to `target` (base frame \[m\]) with `orientation`, among
/// the map's obstacles (see the module notes); `None` when no candidate is reached.
///
/// ```
/// use planning::workspace::{Map, MapSpec, Orientation, nearest_reachable, reachable};
/// let arm = arm::Arm::nominal();
/// let spec = MapSpec { resolution_m: 0.04, directions: 20, ..MapSpec::default_for_report() };
/// let map = Map::compute(&arm, &spec).unwrap();
/// let far = nalgebra::Vector3::new(0.8, 0.1, 0.1);
/// let n = nearest_reachable(&arm, &map, &far, Orientation::Any).unwrap();
/// assert!(reachable(&arm, &map.spec.obstacles, &n.point_m, Orientation::Any).is_some());
/// assert!((arm.tool_pose(&n.configuration).translation.vector - n.point_m).norm() < 1e-9);
/// ```
pub fn nearest_reachable(
    arm: &Arm,
    map: &Map,
    target: &Vector3<f64>,
    orientation: Orientation,
) -> Option<Nearest> {
    let reacher = Reacher::new(arm, &map.spec.obstacles);
    if let Some(q) = reacher.reach(target, orientation) {
        return Some(Nearest {
            point_m: *target,
            configuration: q,
            distance_m: 0.0,
        });
    }
    let theta = target.y.atan2(target.x);
    let steps = (360.0 / AZIMUTH_STEP_DEG).round() as usize;
    let mut candidates: Vec<(f64, Vector3<f64>)> = Vec::new();
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let Some(cell) = map.cell(ir, iz).filter(|c| c.reachable()) else {
                continue;
            };
            let (r, z) = map.center(ir, iz);
            for k in 0..steps {
                let a = theta + TAU * k as f64 / steps as f64;
                if cell.reachable_at(a, map.yaw_limits) {
                    let p = cylindrical(r, a, z);
                    candidates.push(((p - target).norm(), p));
                }
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut near, mut q) = candidates
        .iter()
        .find_map(|&(_, p)| reacher.reach(&p, orientation).map(|q| (p, q)))?;
    // Bisection along target → near: `far` is not reached, `near` is.
    let mut far = *target;
    while (near - far).norm() > BISECTION_M {
        let mid = 0.5 * (near + far);
        match reacher.reach(&mid, orientation) {
            Some(w) => (near, q) = (mid, w),
            None => far = mid,
        }
    }
    Some(Nearest {
        point_m: near,
        configuration: q,
        distance_m: (near - target).norm(),
    })
}
