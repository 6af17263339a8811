//! A point decided with a map (`reach --map`): by solving for a configuration
//! ([`reachable`]), never from the map's sample of directions, with the numbers the map
//! holds for the point's cell on its side of the yaw axis and, where the point is not
//! reached, the nearest point that is ([`nearest_reachable`]); as JSON and in words.

use std::fmt;

use arm::{Arm, JointAngles};
use nalgebra::{UnitVector3, Vector3};
use serde_json::{Value, json};

use super::map::{Map, MapPoint};
use super::nearest::{Nearest, nearest_reachable};
use super::reachable::{Orientation, reachable};

/// The answer for one point (base frame \[m\]), with or without an approach direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachAnswer {
    /// The point.
    pub point: Vector3<f64>,
    /// The approach direction asked for, if any.
    pub approach: Option<UnitVector3<f64>>,
    /// A configuration reaching it so, inside every limit and clear of the map's
    /// obstacles; `None` when none does.
    pub witness: Option<JointAngles>,
    /// What the map holds for it.
    pub at: MapPoint,
    /// Where the point is not reached: the nearest point that is, with the same
    /// orientation ([`nearest_reachable`]).
    pub nearest: Option<Nearest>,
}

impl Map {
    /// Decides `p` for `arm` (the arm the map was computed for), along `approach` or
    /// with any orientation, among the map's obstacles.
    pub fn reach(
        &self,
        arm: &Arm,
        p: &Vector3<f64>,
        approach: Option<UnitVector3<f64>>,
    ) -> ReachAnswer {
        let orientation = approach.map_or(Orientation::Any, Orientation::Approach);
        let witness = reachable(arm, &self.spec.obstacles, p, orientation);
        ReachAnswer {
            point: *p,
            approach,
            witness,
            at: self.at_point(p),
            nearest: witness
                .is_none()
                .then(|| nearest_reachable(arm, self, p, orientation))
                .flatten(),
        }
    }
}

impl ReachAnswer {
    /// Whether the point is reached.
    pub fn reachable(&self) -> bool {
        self.witness.is_some()
    }

    /// The answer as JSON (`reach --json`): the point and approach, the verdict and a
    /// configuration in degrees, the cell (r, z) and its side, its index and pitch range
    /// \[rad\], and the nearest reachable point (base frame \[m\]), its distance \[m\] and
    /// a configuration reaching it \[deg\] (null where the point is reached).
    pub fn to_json(&self) -> Value {
        let (p, at) = (self.point, &self.at);
        json!({
            "point_m": [p.x, p.y, p.z],
            "approach": self.approach.map(|u| [u.x, u.y, u.z]),
            "reachable": self.reachable(),
            "configuration_deg": self.witness.map(|q| q.map(f64::to_degrees)),
            "cell_r_z_m": at.cell,
            "cell_behind_the_yaw_axis": at.behind,
            "reachability_index": at.index,
            "pitch_range_rad": at.pitch_range,
            "nearest_reachable_point_m": self.nearest.map(|n| [n.point_m.x, n.point_m.y, n.point_m.z]),
            "nearest_reachable_distance_m": self.nearest.map(|n| n.distance_m),
            "nearest_reachable_configuration_deg": self.nearest.map(|n| n.configuration.map(f64::to_degrees)),
        })
    }
}

impl fmt::Display for ReachAnswer {
    /// The answer in lines: the point and the verdict, a configuration reaching it, the
    /// cell and its side of the yaw axis with its index, its pitch range, and where the
    /// point is not reached the nearest point that is; each line ends in a newline.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (p, at) = (self.point, &self.at);
        let approach = self.approach.map_or(String::new(), |u| {
            format!(" approached along ({:.3}, {:.3}, {:.3})", u.x, u.y, u.z)
        });
        let verdict = if self.reachable() {
            "reachable"
        } else {
            "not reachable"
        };
        writeln!(
            f,
            "({:.4}, {:.4}, {:.4}) m{approach}: {verdict}",
            p.x, p.y, p.z
        )?;
        if let Some(q) = self.witness {
            let q: Vec<String> = q.iter().map(|a| format!("{:.2}", a.to_degrees())).collect();
            writeln!(f, "for example at ({}) deg", q.join(", "))?;
        }
        let side = if at.behind {
            "behind the yaw axis (azimuth 180 deg)"
        } else if p.x < 0.0 {
            "in front of the yaw axis (azimuth 0; the map file holds nothing behind it)"
        } else {
            "in front of the yaw axis (azimuth 0)"
        };
        writeln!(
            f,
            "cell at r = {:.4} m, z = {:.4} m {side}: reachability index {:.3}",
            at.r, p.z, at.index
        )?;
        if let Some((lo, hi)) = at.pitch_range {
            writeln!(
                f,
                "pitch with the wrist roll at 0: {:.1} to {:.1} deg",
                lo.to_degrees(),
                hi.to_degrees()
            )?;
        }
        if let Some(n) = &self.nearest {
            let (q, x) = (n.configuration, n.point_m);
            let q: Vec<String> = q.iter().map(|a| format!("{:.2}", a.to_degrees())).collect();
            writeln!(
                f,
                "nearest reachable point{}: ({:.4}, {:.4}, {:.4}) m, {:.1} mm away, at ({}) deg",
                if self.approach.is_some() {
                    " with that approach"
                } else {
                    ""
                },
                x.x,
                x.y,
                x.z,
                n.distance_m * 1e3,
                q.join(", ")
            )?;
        }
        Ok(())
    }
}
