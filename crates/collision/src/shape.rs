//! Convex solids in the base frame and their support functions.

use nalgebra::{UnitQuaternion, Vector3};

/// A convex shape in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box.
    Box {
        /// Its centre \[m\].
        centre: Vector3<f64>,
        /// Its orientation: the columns are the box's local axes in the base frame.
        rotation: UnitQuaternion<f64>,
        /// Half the edge lengths along the local x, y, z axes \[m\].
        half_extents: Vector3<f64>,
    },
    /// A circular cylinder.
    Cylinder {
        /// The centre of one end face \[m\].
        start: Vector3<f64>,
        /// The centre of the other end face \[m\].
        end: Vector3<f64>,
        /// Its radius \[m\].
        radius: f64,
    },
}

impl Shape {
    /// An axis-aligned box from its lowest and highest corners \[m\].
    pub fn aabb(min: [f64; 3], max: [f64; 3]) -> Shape {
        let (lo, hi) = (Vector3::from(min), Vector3::from(max));
        Shape::Box {
            centre: (lo + hi) / 2.0,
            rotation: UnitQuaternion::identity(),
            half_extents: (hi - lo) / 2.0,
        }
    }

    /// The point of the shape farthest along `d` (any of them where several are).
    pub fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        match *self {
            Shape::Box {
                centre,
                rotation,
                half_extents: h,
            } => {
                let local = rotation.inverse_transform_vector(d);
                let s = |v: f64, e: f64| if v >= 0.0 { e } else { -e };
                centre + rotation * Vector3::new(s(local.x, h.x), s(local.y, h.y), s(local.z, h.z))
            }
            Shape::Cylinder { start, end, radius } => {
                let axis = end - start;
                let cap = if d.dot(&axis) >= 0.0 { end } else { start };
                let Some(a) = axis.try_normalize(0.0) else {
                    // A flat disc of no thickness: any direction is radial.
                    return d.try_normalize(0.0).map_or(cap, |u| cap + u * radius);
                };
                // The part of `d` across the axis, projected twice (the first leaves a
                // rounding residue along the axis of about 1e-16 |d|).
                let mut radial = d - a * d.dot(&a);
                radial -= a * radial.dot(&a);
                // Along the axis (to rounding), every point of the cap supports equally
                // well and its centre is one of them. Normalising a residue instead gave a
                // rim point off the cap, up to a radius outside the cylinder.
                if radial.norm() <= 1e-9 * d.norm() {
                    return cap;
                }
                cap + radial.normalize() * radius
            }
        }
    }

    /// The centre of the shape \[m\].
    pub fn centre(&self) -> Vector3<f64> {
        match *self {
            Shape::Box { centre, .. } => centre,
            Shape::Cylinder { start, end, .. } => (start + end) / 2.0,
        }
    }

    /// The radius of the smallest sphere about [`Shape::centre`] that holds the shape \[m\].
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Box { half_extents, .. } => half_extents.norm(),
            Shape::Cylinder { start, end, radius } => ((end - start).norm() / 2.0).hypot(radius),
        }
    }

    /// The height of the lowest point of the shape \[m\] (base-frame z).
    pub fn lowest_z(&self) -> f64 {
        self.support(&-Vector3::z()).z
    }

    /// The same shape moved by `offset` \[m\].
    pub fn translated(&self, offset: &Vector3<f64>) -> Shape {
        match *self {
            Shape::Box {
                centre,
                rotation,
                half_extents,
            } => Shape::Box {
                centre: centre + offset,
                rotation,
                half_extents,
            },
            Shape::Cylinder { start, end, radius } => Shape::Cylinder {
                start: start + offset,
                end: end + offset,
                radius,
            },
        }
    }

    /// Whether the point `p` \[m\] lies inside or on the shape.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        self.point_distance(p) <= 0.0
    }

    /// The distance from the point `p` to the shape \[m\], 0 inside (exact, closed form).
    pub fn point_distance(&self, p: &Vector3<f64>) -> f64 {
        match *self {
            Shape::Box {
                centre,
                rotation,
                half_extents: h,
            } => {
                let l = rotation.inverse_transform_vector(&(p - centre));
                let out = Vector3::new(
                    (l.x.abs() - h.x).max(0.0),
                    (l.y.abs() - h.y).max(0.0),
                    (l.z.abs() - h.z).max(0.0),
                );
                out.norm()
            }
            Shape::Cylinder { start, end, radius } => {
                let axis = end - start;
                let len = axis.norm();
                if len == 0.0 {
                    return (p - start).norm();
                }
                let u = axis / len;
                let t = (p - start).dot(&u);
                let radial = ((p - start) - u * t).norm();
                let along = if t < 0.0 {
                    -t
                } else if t > len {
                    t - len
                } else {
                    0.0
                };
                along.hypot((radial - radius).max(0.0))
            }
        }
    }
}
