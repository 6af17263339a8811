//! The distance between two convex shapes: the GJK algorithm (Gilbert, Johnson and
//! Keerthi 1988) on the Minkowski difference A − B, with the closest-point routines of
//! Ericson, *Real-Time Collision Detection* (2005), §5.1.
//!
//! GJK keeps an upper bound ‖v‖ (v the point of a simplex of A − B nearest the origin) and
//! a lower bound v·w/‖v‖ (w the support point of A − B along −v) on the distance, and stops
//! when they are within [`DISTANCE_TOLERANCE_M`]: the result is exact to that tolerance
//! and never below the true distance by more than it.

use nalgebra::Vector3;

use crate::shape::Shape;

/// How close GJK's upper and lower bounds must come before it stops \[m\].
pub const DISTANCE_TOLERANCE_M: f64 = 1e-9;
/// The most GJK iterations (boxes and cylinders converge in far fewer).
const MAX_ITERATIONS: usize = 64;

/// The distance between `a` and `b` \[m\]; 0 when they touch or overlap.
///
/// ```
/// use collision::{Shape, distance};
/// let a = Shape::aabb([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
/// let b = Shape::aabb([2.0, 0.5, 0.5], [3.0, 1.5, 1.5]);
/// assert!((distance(&a, &b) - 1.0).abs() < 1e-9);
/// ```
pub fn distance(a: &Shape, b: &Shape) -> f64 {
    let support = |d: &Vector3<f64>| a.support(d) - b.support(&-d);
    let mut v = a.centre() - b.centre();
    if v.norm_squared() == 0.0 {
        v = Vector3::x();
    }
    let first = support(&-v);
    let mut simplex = Simplex::of(&[first]);
    v = first;
    for _ in 0..MAX_ITERATIONS {
        let vv = v.norm_squared();
        if vv <= 1e-24 {
            return 0.0;
        }
        let w = support(&-v);
        let norm = vv.sqrt();
        // Lower bound v·w/‖v‖; stop when the bounds meet.
        if norm - v.dot(&w) / norm <= DISTANCE_TOLERANCE_M {
            return norm;
        }
        if simplex
            .points()
            .iter()
            .any(|s| (s - w).norm_squared() <= 1e-30)
        {
            return norm;
        }
        simplex.push(w);
        let (closest, kept) = closest_on_simplex(simplex.points());
        if kept.n == 4 {
            return 0.0; // the origin is inside the tetrahedron: A and B overlap
        }
        simplex = kept;
        if closest.norm_squared() >= vv {
            // No progress (rounding): the previous bound is the answer.
            return norm;
        }
        v = closest;
    }
    v.norm()
}

/// Up to four points of A − B (kept on the stack: GJK runs in the inner loop of every
/// collision check).
#[derive(Debug, Clone, Copy)]
struct Simplex {
    p: [Vector3<f64>; 4],
    n: usize,
}

impl Simplex {
    fn of(points: &[Vector3<f64>]) -> Simplex {
        let mut s = Simplex {
            p: [Vector3::zeros(); 4],
            n: 0,
        };
        for q in points {
            s.push(*q);
        }
        s
    }

    fn push(&mut self, q: Vector3<f64>) {
        if self.n < 4 {
            self.p[self.n] = q;
            self.n += 1;
        }
    }

    fn points(&self) -> &[Vector3<f64>] {
        &self.p[..self.n]
    }
}

/// The point of the simplex (1 to 4 points) nearest the origin, and the smallest subset
/// of its points whose hull holds that point (all four when the origin is inside).
fn closest_on_simplex(s: &[Vector3<f64>]) -> (Vector3<f64>, Simplex) {
    match s.len() {
        1 => (s[0], Simplex::of(s)),
        2 => segment(s[0], s[1]),
        3 => triangle(s[0], s[1], s[2]),
        _ => tetrahedron(s[0], s[1], s[2], s[3]),
    }
}

fn segment(a: Vector3<f64>, b: Vector3<f64>) -> (Vector3<f64>, Simplex) {
    let ab = b - a;
    let l2 = ab.norm_squared();
    if l2 <= 0.0 {
        return (a, Simplex::of(&[a]));
    }
    let t = -a.dot(&ab) / l2;
    if t <= 0.0 {
        (a, Simplex::of(&[a]))
    } else if t >= 1.0 {
        (b, Simplex::of(&[b]))
    } else {
        (a + ab * t, Simplex::of(&[a, b]))
    }
}

/// Ericson's ClosestPtPointTriangle with the query point at the origin.
fn triangle(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> (Vector3<f64>, Simplex) {
    let (ab, ac, ap) = (b - a, c - a, -a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Simplex::of(&[a]));
    }
    let bp = -b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Simplex::of(&[b]));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return (a + ab * t, Simplex::of(&[a, b]));
    }
    let cp = -c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Simplex::of(&[c]));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return (a + ac * t, Simplex::of(&[a, c]));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * t, Simplex::of(&[b, c]));
    }
    let sum = va + vb + vc;
    if sum.abs() <= 1e-300 {
        // A degenerate (flat) triangle: the best of its edges.
        let mut best = segment(a, b);
        for cand in [segment(a, c), segment(b, c)] {
            if cand.0.norm_squared() < best.0.norm_squared() {
                best = cand;
            }
        }
        return best;
    }
    let (v, w) = (vb / sum, vc / sum);
    (a + ab * v + ac * w, Simplex::of(&[a, b, c]))
}

/// Whether the origin and `d` lie on opposite sides of the plane through `a`, `b`, `c`
/// (the origin strictly outside that face of the tetrahedron).
fn outside(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>, d: Vector3<f64>) -> bool {
    let n = (b - a).cross(&(c - a));
    let sign_o = (-a).dot(&n);
    let sign_d = (d - a).dot(&n);
    sign_o * sign_d < 0.0
}

fn tetrahedron(
    a: Vector3<f64>,
    b: Vector3<f64>,
    c: Vector3<f64>,
    d: Vector3<f64>,
) -> (Vector3<f64>, Simplex) {
    let faces = [(a, b, c, d), (a, c, d, b), (a, d, b, c), (b, d, c, a)];
    let mut best: Option<(Vector3<f64>, Simplex)> = None;
    for (p, q, r, opposite) in faces {
        if outside(p, q, r, opposite) {
            let cand = triangle(p, q, r);
            if best
                .as_ref()
                .is_none_or(|b| cand.0.norm_squared() < b.0.norm_squared())
            {
                best = Some(cand);
            }
        }
    }
    // A flat tetrahedron (volume 0) is outside no face: fall back to its faces.
    let volume = (b - a).cross(&(c - a)).dot(&(d - a));
    match best {
        Some(b) => b,
        None if volume.abs() <= 1e-30 => {
            let mut best = triangle(a, b, c);
            for cand in [triangle(a, b, d), triangle(a, c, d), triangle(b, c, d)] {
                if cand.0.norm_squared() < best.0.norm_squared() {
                    best = cand;
                }
            }
            best
        }
        None => (Vector3::zeros(), Simplex::of(&[a, b, c, d])),
    }
}

/// The clearance of `shape` above the mounting plane z = 0 \[m\]: the height of its lowest
/// point, negative below the plane.
pub fn plane_clearance(shape: &Shape) -> f64 {
    shape.lowest_z()
}
