//! Height guides, so that heights read at a glance: for each object and for the tool point
//! (or, with a welding wire, the wire tip) a vertical drop line to the mounting plane
//! z = 0 and a shadow on it (an object's footprint, a small mark under a point). Pure
//! geometry; the renderer draws the shadows on the floor, under every solid.

use nalgebra::Vector3;

use super::mesh::faces;
use super::scene::Shape;

/// The side of the square mark under the tool point or the wire tip \[m\].
pub const POINT_MARK_M: f64 = 0.008;
/// Drop lines shorter than this are not drawn \[m\].
const MIN_DROP_M: f64 = 1e-4;

/// What casts a height guide.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Caster {
    /// A pick-and-place object, by its index in [`Overlay::objects`](super::Overlay).
    Object(usize),
    /// The tool point (between the fingertips).
    ToolPoint,
    /// The tip of the welding wire.
    WireTip,
}

/// A drop line and a shadow on the mounting plane z = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightGuide {
    /// What casts it.
    pub caster: Caster,
    /// The drop line, from its top (an object's lowest point below its centre, or the
    /// point itself) straight down to z = 0 \[m\]; `None` when that is not above z = 0.
    pub drop: Option<[Vector3<f64>; 2]>,
    /// The shadow: a convex polygon on z = 0, corners in order \[m\] (an object's
    /// footprint, or a square of [`POINT_MARK_M`] centred under the point).
    pub shadow: Vec<Vector3<f64>>,
}

/// A line from `top` straight down to z = 0, if `top` is above it.
fn drop_line(top: Vector3<f64>) -> Option<[Vector3<f64>; 2]> {
    (top.z > MIN_DROP_M).then(|| [top, Vector3::new(top.x, top.y, 0.0)])
}

impl HeightGuide {
    /// The guide of a solid object: its footprint, and a drop line from its lowest point,
    /// below its centre.
    pub fn of_shape(caster: Caster, shape: &Shape) -> HeightGuide {
        let corners: Vec<Vector3<f64>> = faces(shape).into_iter().flat_map(|f| f.points).collect();
        let lowest = corners.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let centre = corners.iter().sum::<Vector3<f64>>() / corners.len().max(1) as f64;
        HeightGuide {
            caster,
            drop: drop_line(Vector3::new(centre.x, centre.y, lowest)),
            shadow: convex_hull_on_floor(&corners),
        }
    }

    /// The guide of a point: a drop line from it and a small square mark under it.
    pub fn of_point(caster: Caster, p: Vector3<f64>) -> HeightGuide {
        let h = POINT_MARK_M / 2.0;
        let shadow = [(-h, -h), (h, -h), (h, h), (-h, h)]
            .iter()
            .map(|&(dx, dy)| Vector3::new(p.x + dx, p.y + dy, 0.0))
            .collect();
        HeightGuide {
            caster,
            drop: drop_line(p),
            shadow,
        }
    }
}

/// The convex hull of `points` projected straight down onto z = 0, counter-clockwise seen
/// from above (Andrew's monotone chain).
fn convex_hull_on_floor(points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .filter(|v| v.x.is_finite() && v.y.is_finite())
        .map(|v| (v.x, v.y))
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
    if p.len() < 3 {
        return p.iter().map(|&(x, y)| Vector3::new(x, y, 0.0)).collect();
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(p.len() + 1);
    for &q in &p {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 1e-15 {
            hull.pop();
        }
        hull.push(q);
    }
    let lower = hull.len() + 1;
    for &q in p.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 1e-15 {
            hull.pop();
        }
        hull.push(q);
    }
    hull.pop(); // the first point again
    hull.iter().map(|&(x, y)| Vector3::new(x, y, 0.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_of_a_turned_square_is_its_four_corners() {
        let a = 30f64.to_radians();
        let (c, s) = (a.cos() * 0.01, a.sin() * 0.01);
        let corners: Vec<Vector3<f64>> = [(c, s), (-s, c), (-c, -s), (s, -c)]
            .iter()
            .flat_map(|&(x, y)| [Vector3::new(x, y, 0.1), Vector3::new(x, y, 0.2)])
            .chain([Vector3::new(0.0, 0.0, 0.15)])
            .collect();
        let hull = convex_hull_on_floor(&corners);
        assert_eq!(hull.len(), 4);
        assert!(
            hull.iter()
                .all(|p| p.z == 0.0 && (p.xy().norm() - 0.01).abs() < 1e-12)
        );
    }
}
