//! GJK distances against brute force: the distance from a dense grid of points on one
//! solid's surface to the other (exact point-to-solid distances) brackets the true
//! distance from above, within the grid's half diagonal.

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
