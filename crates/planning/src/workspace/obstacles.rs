//! Obstacles: the mounting surface and, optionally, the Pioneer 3-AT's deck as a box.

use nalgebra::Vector3;

/// An axis-aligned box in the base frame \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// The lowest corner \[m\].
    pub min: [f64; 3],
    /// The highest corner \[m\].
    pub max: [f64; 3],
}

/// Clips the parameter range `t` of the segment `a + t·d` to the slab lo ≤ x ≤ hi of one
/// axis; `None` when nothing is left.
fn clip(t: (f64, f64), a: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d.abs() < 1e-15 {
        return (a >= lo && a <= hi).then_some(t);
    }
    let (mut u, mut v) = ((lo - a) / d, (hi - a) / d);
    if u > v {
        std::mem::swap(&mut u, &mut v);
    }
    let (t0, t1) = (t.0.max(u), t.1.min(v));
    (t0 <= t1).then_some((t0, t1))
}

impl BoxObstacle {
    /// Whether the segment `a`–`b` touches the box (slab test).
    pub fn hits_segment(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        let d = b - a;
        (0..3)
            .try_fold((0.0, 1.0), |t, i| {
                clip(t, a[i], d[i], self.min[i], self.max[i])
            })
            .is_some()
    }
}

impl BoxObstacle {
    /// The box swept about the yaw axis: (ρ_min, ρ_max, z_min, z_max), ρ the horizontal
    /// distance from the axis.
    pub fn ring(&self) -> (f64, f64, f64, f64) {
        let clamp0 = |lo: f64, hi: f64| {
            if lo <= 0.0 && hi >= 0.0 {
                0.0
            } else {
                lo.abs().min(hi.abs())
            }
        };
        let (dx, dy) = (
            clamp0(self.min[0], self.max[0]),
            clamp0(self.min[1], self.max[1]),
        );
        let far_x = self.min[0].abs().max(self.max[0].abs());
        let far_y = self.min[1].abs().max(self.max[1].abs());
        (dx.hypot(dy), far_x.hypot(far_y), self.min[2], self.max[2])
    }

    /// Whether the segment `a`–`b` touches the box swept about the yaw axis (the solid
    /// ring every azimuth of the box fills).
    pub fn ring_hits_segment(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        let (r0, r1, z0, z1) = self.ring();
        // Clip the segment to the slab z0 ≤ z ≤ z1.
        let d = b - a;
        let Some((t0, t1)) = clip((0.0, 1.0), a.z, d.z, z0, z1) else {
            return false;
        };
        // The distance to the axis along the clipped piece is convex: its range is from
        // the closest point (in the xy plane) to the larger end.
        let rho = |t: f64| (a.x + d.x * t).hypot(a.y + d.y * t);
        let dxy = d.x * d.x + d.y * d.y;
        let t_near = if dxy > 0.0 {
            (-(a.x * d.x + a.y * d.y) / dxy).clamp(t0, t1)
        } else {
            t0
        };
        let (near, far) = (rho(t_near), rho(t0).max(rho(t1)));
        near <= r1 && far >= r0
    }
}

/// What the links must stay clear of.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obstacles {
    /// No link point may go below the mounting plane z = 0.
    pub mounting_plane: bool,
    /// Boxes no link may enter (e.g. the robot's deck).
    pub boxes: Vec<BoxObstacle>,
}

impl Obstacles {
    /// Clear at every azimuth: the points above the plane and clear of every box swept
    /// about the yaw axis (what the base-yaw sweep of a map may assume).
    pub fn clear_at_every_azimuth(&self, points: &[Vector3<f64>]) -> bool {
        if self.mounting_plane && points.iter().any(|p| p.z < 0.0) {
            return false;
        }
        !points
            .windows(2)
            .any(|w| self.boxes.iter().any(|b| b.ring_hits_segment(&w[0], &w[1])))
    }

    /// Clear of everything: the chain's joint points `points` (shoulder → tool, joined by
    /// straight links) above the plane and outside every box.
    pub fn clear(&self, points: &[Vector3<f64>]) -> bool {
        if self.mounting_plane && points.iter().any(|p| p.z < 0.0) {
            return false;
        }
        !points
            .windows(2)
            .any(|w| self.boxes.iter().any(|b| b.hits_segment(&w[0], &w[1])))
    }
}
