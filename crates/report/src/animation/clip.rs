//! Clipping to the camera's axis box: what lies outside it is cut at the box's walls, so
//! the picture outside the box keeps only the axes, labels and captions. Lines and
//! shadows are cut; a solid that crosses the walls is cut too (the parked pose above a
//! box framed on the work, a deck wider than it) or, in the seam close-up, left out
//! whole, as [`Crossing`] says: a gripper sliced at a close-up's walls reads as flat
//! sheets. Faces are clipped by Sutherland–Hodgman, segments by Liang–Barsky.

use nalgebra::Vector3;

use super::camera::Camera;
use super::mesh::faces;
use super::scene::{Scene, Shape, Solid};

/// What the renderer does with a solid that crosses the axis box's walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Crossing {
    /// Cut at the walls.
    #[default]
    Cut,
    /// Left out whole: only the solids wholly inside the box are drawn.
    LeftOut,
}

/// The solids of `scene` that the camera draws, in the scene's order: all of them (each
/// cut at the walls) or, when solids crossing the walls are left out, those wholly
/// inside the box (every corner of their faces).
pub fn drawn_solids<'a>(cam: &Camera, scene: &'a Scene) -> Vec<&'a Solid> {
    let bounds = Bounds::of(cam);
    scene
        .solids
        .iter()
        .filter(|s| cam.crossing == Crossing::Cut || bounds.holds_shape(&s.shape))
        .collect()
}

/// How far outside the box a point still counts as inside \[m\] (points on the walls,
/// such as shadows on the floor z = 0, stay).
const SLACK_M: f64 = 1e-9;

/// An axis-aligned box \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Bounds {
    /// The axis box of a camera.
    pub fn of(cam: &Camera) -> Bounds {
        Bounds {
            lo: Vector3::new(cam.x.0, cam.y.0, cam.z.0).add_scalar(-SLACK_M),
            hi: Vector3::new(cam.x.1, cam.y.1, cam.z.1).add_scalar(SLACK_M),
        }
    }

    /// Whether `p` is inside.
    pub fn holds(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.lo[k] && p[k] <= self.hi[k])
    }

    /// Whether every corner of the faces of `shape` is inside.
    pub fn holds_shape(&self, shape: &Shape) -> bool {
        faces(shape)
            .iter()
            .all(|f| f.points.iter().all(|p| self.holds(p)))
    }

    /// The six walls as (axis, bound, whether the inside is above the bound).
    fn walls(&self) -> [(usize, f64, bool); 6] {
        [
            (0, self.lo.x, true),
            (0, self.hi.x, false),
            (1, self.lo.y, true),
            (1, self.hi.y, false),
            (2, self.lo.z, true),
            (2, self.hi.z, false),
        ]
    }

    /// The part of the convex polygon `points` inside the box (empty if none).
    pub fn clip_polygon(&self, points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let mut out = points.to_vec();
        for (k, bound, above) in self.walls() {
            if out.is_empty() {
                break;
            }
            let inside = |p: &Vector3<f64>| if above { p[k] >= bound } else { p[k] <= bound };
            let input = std::mem::take(&mut out);
            for (i, p) in input.iter().enumerate() {
                let q = &input[(i + 1) % input.len()];
                match (inside(p), inside(q)) {
                    (true, true) => out.push(*q),
                    (true, false) => out.push(crossing(p, q, k, bound)),
                    (false, true) => {
                        out.push(crossing(p, q, k, bound));
                        out.push(*q);
                    }
                    (false, false) => {}
                }
            }
        }
        out
    }

    /// The part of the segment from `a` to `b` inside the box, if any.
    pub fn clip_segment(&self, a: Vector3<f64>, b: Vector3<f64>) -> Option<[Vector3<f64>; 2]> {
        let d = b - a;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (k, bound, above) in self.walls() {
            // Inside: s·(p_k − bound) ≥ 0 with s = +1 above the bound, −1 below it.
            let s = if above { 1.0 } else { -1.0 };
            let (start, rate) = (s * (a[k] - bound), s * d[k]);
            if rate.abs() < 1e-15 {
                if start < 0.0 {
                    return None;
                }
            } else {
                let t = -start / rate;
                if rate > 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        (t0 <= t1).then(|| [a + d * t0, a + d * t1])
    }
}

/// Where the segment from `p` to `q` crosses the plane `coordinate k = bound`.
fn crossing(p: &Vector3<f64>, q: &Vector3<f64>, k: usize, bound: f64) -> Vector3<f64> {
    let t = (bound - p[k]) / (q[k] - p[k]);
    p + (q - p) * t
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure
    use super::*;
    use crate::animation::View;

    fn unit_box() -> Bounds {
        Bounds::of(&Camera {
            view: View::Iso,
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            z: (0.0, 1.0),
            crossing: Crossing::Cut,
        })
    }

    #[test]
    fn a_square_across_a_wall_is_cut_at_it() {
        let square = [
            Vector3::new(0.5, 0.2, 0.5),
            Vector3::new(1.5, 0.2, 0.5),
            Vector3::new(1.5, 0.8, 0.5),
            Vector3::new(0.5, 0.8, 0.5),
        ];
        let cut = unit_box().clip_polygon(&square);
        assert_eq!(cut.len(), 4);
        assert!(cut.iter().all(|p| p.x <= 1.0 + 1e-9 && p.x >= 0.5 - 1e-12));
        let outside = square.map(|p| p + Vector3::new(2.0, 0.0, 0.0));
        assert!(unit_box().clip_polygon(&outside).is_empty());
    }

    #[test]
    fn a_segment_through_the_box_keeps_its_inside() {
        let b = unit_box();
        let [p, q] = b
            .clip_segment(Vector3::new(-1.0, 0.5, 0.5), Vector3::new(2.0, 0.5, 0.5))
            .unwrap();
        assert!((p.x - 0.0).abs() < 1e-6 && (q.x - 1.0).abs() < 1e-6);
        assert!(
            b.clip_segment(Vector3::new(-1.0, 2.0, 0.5), Vector3::new(2.0, 2.0, 0.5))
                .is_none()
        );
    }
}
