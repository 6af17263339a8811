//! The flat faces of the solids, with outward normals (what the painter's algorithm sorts).

use nalgebra::Vector3;

use super::scene::Shape;

/// Sides of a cylinder's polygonal approximation.
const CYLINDER_SIDES: usize = 16;
/// Sides of a thin cylinder (radius below [`THIN_RADIUS_M`]).
const THIN_CYLINDER_SIDES: usize = 6;
/// Cylinders thinner than this are drawn with fewer sides \[m\].
const THIN_RADIUS_M: f64 = 0.004;

/// A planar convex face in the base frame.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Face {
    /// Its corners in order around it \[m\].
    pub points: Vec<Vector3<f64>>,
    /// Its outward unit normal.
    pub normal: Vector3<f64>,
}

impl Face {
    /// The mean of `points` (the origin for none).
    pub fn centroid_of(points: &[Vector3<f64>]) -> Vector3<f64> {
        points.iter().sum::<Vector3<f64>>() / points.len().max(1) as f64
    }
}

/// The faces of a shape (6 for a box; sides and two caps for a cylinder).
pub(crate) fn faces(shape: &Shape) -> Vec<Face> {
    match *shape {
        Shape::Box {
            centre,
            rotation,
            half_extents: h,
        } => {
            let axes = [
                rotation * Vector3::x() * h.x,
                rotation * Vector3::y() * h.y,
                rotation * Vector3::z() * h.z,
            ];
            let mut out = Vec::with_capacity(6);
            for k in 0..3 {
                let (a, b) = (axes[(k + 1) % 3], axes[(k + 2) % 3]);
                for s in [-1.0, 1.0] {
                    let c = centre + axes[k] * s;
                    let normal = (axes[k] * s)
                        .try_normalize(0.0)
                        .unwrap_or(rotation * Vector3::z());
                    out.push(Face {
                        points: vec![c - a - b, c + a - b, c + a + b, c - a + b],
                        normal,
                    });
                }
            }
            out
        }
        Shape::Cylinder { start, end, radius } => {
            let Some(u) = (end - start).try_normalize(1e-12) else {
                return Vec::new();
            };
            // A unit vector perpendicular to the axis, from the base axis least along it.
            let pick = if u.x.abs() <= u.y.abs() && u.x.abs() <= u.z.abs() {
                Vector3::x()
            } else if u.y.abs() <= u.z.abs() {
                Vector3::y()
            } else {
                Vector3::z()
            };
            let e1 = u.cross(&pick).normalize();
            let e2 = u.cross(&e1);
            let n = if radius < THIN_RADIUS_M {
                THIN_CYLINDER_SIDES
            } else {
                CYLINDER_SIDES
            };
            let dir = |j: usize| {
                let a = std::f64::consts::TAU * j as f64 / n as f64;
                e1 * a.cos() + e2 * a.sin()
            };
            let ring: Vec<Vector3<f64>> = (0..n).map(|j| dir(j) * radius).collect();
            let mut out = Vec::with_capacity(n + 2);
            for j in 0..n {
                let (a, b) = (ring[j], ring[(j + 1) % n]);
                out.push(Face {
                    points: vec![start + a, start + b, end + b, end + a],
                    normal: (a + b).normalize(),
                });
            }
            out.push(Face {
                points: ring.iter().map(|r| start + r).collect(),
                normal: -u,
            });
            out.push(Face {
                points: ring.iter().map(|r| end + r).collect(),
                normal: u,
            });
            out
        }
    }
}

/// The 12 edges of an axis-aligned cube of side `side` centred at `centre` \[m\] (an
/// outline, drawn as lines).
pub(crate) fn cube_edges(centre: Vector3<f64>, side: f64) -> Vec<[Vector3<f64>; 2]> {
    let h = side / 2.0;
    let corner = |i: usize| {
        let s = |bit: usize| if i & bit == 0 { -h } else { h };
        centre + Vector3::new(s(1), s(2), s(4))
    };
    // Corners whose indices differ in one bit share an edge.
    (0..8)
        .flat_map(|i| {
            [1, 2, 4]
                .into_iter()
                .filter(move |&bit| i & bit == 0)
                .map(move |bit| [corner(i), corner(i | bit)])
        })
        .collect()
}
