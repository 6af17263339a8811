//! GJK distances against two independent references: the distance from a dense grid of
//! points on one solid's surface to the other (exact point-to-solid distances) brackets the
//! true distance from above, within the grid's half diagonal; and alternating projections
//! (von Neumann; closed-form nearest points of a box and of a cylinder, no support
//! function) converge to the nearest pair of two disjoint convex solids, so they give the
//! distance to rounding.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use collision::{Shape, distance, plane_clearance};
use nalgebra::{UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Points on the surface of `s`, about `h` apart \[m\].
fn surface(s: &Shape, h: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    match *s {
        Shape::Box {
            centre,
            rotation,
            half_extents: e,
        } => {
            for k in 0..3 {
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                let na = ((2.0 * e[a] / h).ceil() as usize).max(1);
                let nb = ((2.0 * e[b] / h).ceil() as usize).max(1);
                for side in [-1.0, 1.0] {
                    for i in 0..=na {
                        for j in 0..=nb {
                            let mut l = Vector3::zeros();
                            l[k] = side * e[k];
                            l[a] = -e[a] + 2.0 * e[a] * i as f64 / na as f64;
                            l[b] = -e[b] + 2.0 * e[b] * j as f64 / nb as f64;
                            out.push(centre + rotation * l);
                        }
                    }
                }
            }
        }
        Shape::Cylinder { start, end, radius } => {
            let axis = end - start;
            let u = axis.normalize();
            let e1 = u
                .cross(&Vector3::new(0.3, 0.5, 0.7).normalize())
                .normalize();
            let e2 = u.cross(&e1);
            let nt = ((std::f64::consts::TAU * radius / h).ceil() as usize).max(8);
            let nl = ((axis.norm() / h).ceil() as usize).max(1);
            let nr = ((radius / h).ceil() as usize).max(1);
            for i in 0..nt {
                let a = std::f64::consts::TAU * i as f64 / nt as f64;
                let d = e1 * a.cos() + e2 * a.sin();
                for j in 0..=nl {
                    out.push(start + axis * (j as f64 / nl as f64) + d * radius);
                }
                for r in 0..=nr {
                    let rr = radius * r as f64 / nr as f64;
                    out.push(start + d * rr);
                    out.push(end + d * rr);
                }
            }
        }
    }
    out
}

fn random_shape(rng: &mut StdRng) -> Shape {
    let centre = Vector3::new(
        rng.random_range(-0.07..0.07),
        rng.random_range(-0.07..0.07),
        rng.random_range(-0.07..0.07),
    );
    if rng.random_bool(0.7) {
        Shape::Box {
            centre,
            rotation: UnitQuaternion::from_euler_angles(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ),
            half_extents: Vector3::new(
                rng.random_range(0.005..0.06),
                rng.random_range(0.005..0.06),
                rng.random_range(0.005..0.06),
            ),
        }
    } else {
        let d = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize()
            * rng.random_range(0.01..0.1);
        Shape::Cylinder {
            start: centre - d / 2.0,
            end: centre + d / 2.0,
            radius: rng.random_range(0.005..0.04),
        }
    }
}

#[test]
fn gjk_distance_is_bracketed_by_brute_force_over_random_solids() {
    let mut rng = StdRng::seed_from_u64(7);
    let h = 0.003;
    let slack = h * std::f64::consts::FRAC_1_SQRT_2 + 1e-9;
    let (mut apart, mut overlapping) = (0, 0);
    for case in 0..200 {
        let (a, b) = (random_shape(&mut rng), random_shape(&mut rng));
        let d = distance(&a, &b);
        assert!(
            (d - distance(&b, &a)).abs() < 1e-8,
            "case {case}: not symmetric"
        );
        // Both ways: points of A against B and of B against A.
        let brute = surface(&a, h)
            .iter()
            .map(|p| b.point_distance(p))
            .chain(surface(&b, h).iter().map(|p| a.point_distance(p)))
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= brute + 1e-8 && d >= brute - slack,
            "case {case}: GJK {d} m, brute force {brute} m ({a:?} / {b:?})"
        );
        if d == 0.0 {
            overlapping += 1;
        } else {
            apart += 1;
        }
    }
    // Both kinds were tested.
    assert!(
        apart > 40 && overlapping > 20,
        "{apart} apart, {overlapping} overlapping"
    );
}

/// The point of `s` nearest `p` (closed form: clamping in the box's frame, or along and
/// across the cylinder's axis).
fn nearest_point(s: &Shape, p: &Vector3<f64>) -> Vector3<f64> {
    match *s {
        Shape::Box {
            centre,
            rotation,
            half_extents: h,
        } => {
            let l = rotation.inverse_transform_vector(&(p - centre));
            let c = Vector3::new(
                l.x.clamp(-h.x, h.x),
                l.y.clamp(-h.y, h.y),
                l.z.clamp(-h.z, h.z),
            );
            centre + rotation * c
        }
        Shape::Cylinder { start, end, radius } => {
            let axis = end - start;
            let len = axis.norm();
            let u = axis / len;
            let t = (p - start).dot(&u);
            let across = (p - start) - u * t;
            let r = across.norm();
            let across = if r > radius {
                across * (radius / r)
            } else {
                across
            };
            start + u * t.clamp(0.0, len) + across
        }
    }
}

/// The distance between `a` and `b` by alternating projections, and the iterations taken.
fn alternating_projections(a: &Shape, b: &Shape) -> (f64, usize) {
    let mut p = a.centre();
    for k in 0..200_000 {
        let q = nearest_point(b, &p);
        let next = nearest_point(a, &q);
        let step = (next - p).norm();
        p = next;
        if step < 1e-15 {
            return ((p - nearest_point(b, &p)).norm(), k);
        }
    }
    ((p - nearest_point(b, &p)).norm(), 200_000)
}

fn random_box(rng: &mut StdRng) -> Shape {
    Shape::Box {
        centre: Vector3::new(
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
        ),
        rotation: UnitQuaternion::from_euler_angles(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        ),
        half_extents: Vector3::new(
            rng.random_range(0.005..0.06),
            rng.random_range(0.005..0.06),
            rng.random_range(0.005..0.06),
        ),
    }
}

fn random_cylinder(rng: &mut StdRng) -> Shape {
    let centre = Vector3::new(
        rng.random_range(-0.1..0.1),
        rng.random_range(-0.1..0.1),
        rng.random_range(-0.1..0.1),
    );
    let d = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .normalize()
        * rng.random_range(0.01..0.1);
    Shape::Cylinder {
        start: centre - d / 2.0,
        end: centre + d / 2.0,
        radius: rng.random_range(0.005..0.04),
    }
}

/// 1000 seeded random pairs of each kind, apart and overlapping: GJK equals alternating
/// projections to 1e-8 m. (A cylinder's support along its axis once returned a rim point
/// off the cap, outside the cylinder, and GJK fell up to 0.59 mm short on 4 of 1000
/// box–cylinder pairs of this seed.)
#[test]
fn gjk_equals_alternating_projections_for_box_box_and_box_cylinder_pairs() {
    let mut rng = StdRng::seed_from_u64(1);
    for kind in ["box–box", "box–cylinder"] {
        let (mut apart, mut overlapping, mut worst) = (0, 0, 0.0_f64);
        for case in 0..1000 {
            let a = random_box(&mut rng);
            let b = if kind == "box–box" {
                random_box(&mut rng)
            } else {
                random_cylinder(&mut rng)
            };
            let d = distance(&a, &b);
            let (reference, iterations) = alternating_projections(&a, &b);
            assert!(iterations < 200_000, "{kind} {case}: no convergence");
            assert!(
                (d - reference).abs() <= 1e-8,
                "{kind} {case}: GJK {d} m, alternating projections {reference} m ({a:?} / {b:?})"
            );
            worst = worst.max((d - reference).abs());
            if d == 0.0 {
                overlapping += 1;
            } else {
                apart += 1;
            }
        }
        assert!(
            apart > 300 && overlapping > 50,
            "{kind}: {apart} apart, {overlapping} overlapping"
        );
        assert!(worst <= 1e-8, "{kind}: worst {worst}");
    }
}

/// The support point along a cylinder's axis (and within rounding of it) lies on the cap.
#[test]
fn a_cylinder_supports_along_its_axis_on_its_cap() {
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..1000 {
        let c = random_cylinder(&mut rng);
        let Shape::Cylinder { start, end, .. } = c else {
            unreachable!()
        };
        let axis = end - start;
        let scale = rng.random_range(1e-3..1e3);
        for d in [axis * scale, -axis * scale] {
            let s = c.support(&d);
            assert!(c.point_distance(&s) <= 1e-15, "{c:?} along {d:?}: {s:?}");
            // The most any point of the cylinder reaches along d.
            let top = if d.dot(&axis) > 0.0 { end } else { start };
            assert!((s - top).dot(&d).abs() <= 1e-15 * d.norm());
        }
    }
}

#[test]
fn axis_aligned_boxes_match_the_closed_form() {
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..500 {
        let corner = |rng: &mut StdRng| {
            let lo: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.2..0.2));
            let hi: [f64; 3] = std::array::from_fn(|i| lo[i] + rng.random_range(0.01..0.1));
            (lo, hi)
        };
        let (a, b) = (corner(&mut rng), corner(&mut rng));
        let gap: f64 = (0..3)
            .map(|i| (a.0[i] - b.1[i]).max(b.0[i] - a.1[i]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt();
        let d = distance(&Shape::aabb(a.0, a.1), &Shape::aabb(b.0, b.1));
        assert!((d - gap).abs() <= 1e-8, "{d} vs {gap}");
    }
}

#[test]
fn plane_clearance_is_the_lowest_surface_point() {
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..200 {
        let s = random_shape(&mut rng);
        let lowest = surface(&s, 0.001)
            .iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        let c = plane_clearance(&s);
        assert!(
            c <= lowest + 1e-12 && c >= lowest - 0.001,
            "{c} vs {lowest}"
        );
    }
}
