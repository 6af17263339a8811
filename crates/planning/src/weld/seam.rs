//! The seam: a polyline or a circular arc in the base frame, parametrised by arc length.

use std::f64::consts::TAU;

use nalgebra::{Unit, UnitVector3, Vector3};

/// The seam's shape.
#[derive(Debug, Clone, PartialEq)]
pub enum SeamShape {
    /// Straight pieces through the points (a line is a polyline of two points).
    Polyline(Vec<Vector3<f64>>),
    /// A circular arc: `center + radius·(cos φ·u + sin φ·v)` for φ from `from_rad` to
    /// `to_rad` (either way round); `u`, `v` span the arc's plane, `u × v` its normal.
    Arc {
        /// Centre \[m\].
        center: Vector3<f64>,
        /// Radius \[m\].
        radius: f64,
        /// In-plane unit vector at φ = 0.
        u: Vector3<f64>,
        /// In-plane unit vector at φ = 90°.
        v: Vector3<f64>,
        /// Start angle \[rad\].
        from_rad: f64,
        /// End angle \[rad\].
        to_rad: f64,
    },
}

/// A seam with its arc-length parametrisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Seam {
    shape: SeamShape,
    /// Arc length at each polyline vertex (empty for arcs) \[m\].
    cumulative: Vec<f64>,
    length: f64,
    /// Half-width of the zone around a polyline corner over which the tangent turns \[m\].
    corner_blend_m: f64,
}

/// The largest half-width of the tangent blend at a polyline corner \[m\].
pub const CORNER_BLEND_M: f64 = 0.01;

/// The in-plane basis of a plane with normal `n`: `u` is x̂ made ⊥ `n` (or ŷ when `n`
/// is along x̂), `v = n × u`.
pub fn plane_basis(n: &UnitVector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let n = n.into_inner();
    let mut u = Vector3::x() - n * n.x;
    if u.norm() < 1e-6 {
        u = Vector3::y() - n * n.y;
    }
    let u = u.normalize();
    (u, n.cross(&u))
}

impl Seam {
    /// A polyline seam through `points` (at least two, consecutive points distinct).
    pub fn polyline(points: Vec<Vector3<f64>>) -> Option<Seam> {
        if points.len() < 2 {
            return None;
        }
        let mut cumulative = vec![0.0];
        for w in points.windows(2) {
            let d = (w[1] - w[0]).norm();
            if d.is_nan() || d < 1e-9 {
                return None;
            }
            cumulative.push(cumulative[cumulative.len() - 1] + d);
        }
        let length = cumulative[cumulative.len() - 1];
        // The blend never takes more than a quarter of a piece.
        let shortest = cumulative
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        Some(Seam {
            shape: SeamShape::Polyline(points),
            cumulative,
            length,
            corner_blend_m: CORNER_BLEND_M.min(shortest / 4.0),
        })
    }

    /// An arc about `center` in the plane with normal `normal`, from `from_rad` to
    /// `to_rad` (angles about the normal from [`plane_basis`]'s `u`).
    pub fn arc(
        center: Vector3<f64>,
        radius: f64,
        normal: &UnitVector3<f64>,
        from_rad: f64,
        to_rad: f64,
    ) -> Option<Seam> {
        let length = radius * (to_rad - from_rad).abs();
        if !(radius > 0.0 && length.is_finite() && length > 1e-9) {
            return None;
        }
        let (u, v) = plane_basis(normal);
        Some(Seam {
            shape: SeamShape::Arc {
                center,
                radius,
                u,
                v,
                from_rad,
                to_rad,
            },
            cumulative: Vec::new(),
            length,
            corner_blend_m: 0.0,
        })
    }

    /// A full circle starting at `start_rad`, counter-clockwise about `normal`.
    pub fn circle(
        center: Vector3<f64>,
        radius: f64,
        normal: &UnitVector3<f64>,
        start_rad: f64,
    ) -> Option<Seam> {
        Seam::arc(center, radius, normal, start_rad, start_rad + TAU)
    }

    /// The shape.
    pub fn shape(&self) -> &SeamShape {
        &self.shape
    }

    /// Total arc length \[m\].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The arc lengths of the polyline's interior corners \[m\] (none for an arc).
    pub fn corners(&self) -> &[f64] {
        match self.cumulative.len() {
            0..=2 => &[],
            n => &self.cumulative[1..n - 1],
        }
    }

    /// The polyline piece holding arc length `s` and the fraction along it.
    fn piece(&self, s: f64) -> (usize, f64) {
        let n = self.cumulative.len() - 1;
        let k = self.cumulative[1..n]
            .partition_point(|&c| c <= s)
            .min(n - 1);
        let (a, b) = (self.cumulative[k], self.cumulative[k + 1]);
        (k, ((s - a) / (b - a)).clamp(0.0, 1.0))
    }

    /// An arc's angle at arc length `s` \[rad\].
    fn arc_angle(&self, s: f64, from_rad: f64, to_rad: f64) -> f64 {
        from_rad + (to_rad - from_rad) * s / self.length
    }

    /// The point at arc length `s` (clamped to the seam) \[m\].
    pub fn point(&self, s: f64) -> Vector3<f64> {
        let s = s.clamp(0.0, self.length);
        match &self.shape {
            SeamShape::Polyline(p) => {
                let (k, f) = self.piece(s);
                p[k] + (p[k + 1] - p[k]) * f
            }
            SeamShape::Arc {
                center,
                radius,
                u,
                v,
                from_rad,
                to_rad,
            } => {
                let phi = self.arc_angle(s, *from_rad, *to_rad);
                center + (u * phi.cos() + v * phi.sin()) * *radius
            }
        }
    }

    /// The travel direction at arc length `s`. At a polyline corner the direction turns
    /// linearly between the two pieces' over ±`corner_blend` of arc length, so that a
    /// torch set by work and travel angles turns smoothly instead of jumping.
    pub fn tangent(&self, s: f64) -> UnitVector3<f64> {
        let s = s.clamp(0.0, self.length);
        match &self.shape {
            SeamShape::Polyline(p) => {
                let dir = |k: usize| (p[k + 1] - p[k]).normalize();
                let (k, _) = self.piece(s);
                let b = self.corner_blend_m;
                let own = dir(k);
                let mut t = own;
                if k + 2 < p.len() && s > self.cumulative[k + 1] - b {
                    let w = (s - (self.cumulative[k + 1] - b)) / (2.0 * b);
                    t = own * (1.0 - w) + dir(k + 1) * w;
                } else if k > 0 && s < self.cumulative[k] + b {
                    let w = (s - (self.cumulative[k] - b)) / (2.0 * b);
                    t = dir(k - 1) * (1.0 - w) + own * w;
                }
                // A seam that turns straight back has no blend half-way: keep the piece's
                // own direction there.
                if t.norm() < 1e-9 {
                    t = own;
                }
                Unit::new_normalize(t)
            }
            SeamShape::Arc {
                u,
                v,
                from_rad,
                to_rad,
                ..
            } => {
                let phi = self.arc_angle(s, *from_rad, *to_rad);
                let sense = (to_rad - from_rad).signum();
                Unit::new_normalize((v * phi.cos() - u * phi.sin()) * sense)
            }
        }
    }

    /// The distance from `p` to the part of the seam between arc lengths `s0` and `s1`
    /// \[m\] (exact: segments of a polyline, the circle of an arc within its span).
    pub fn distance_between(&self, p: &Vector3<f64>, s0: f64, s1: f64) -> f64 {
        self.nearest_between(p, s0, s1).1
    }

    /// The point of the seam between arc lengths `s0` and `s1` nearest `p`: its arc
    /// length and its distance \[m\] (exact: segments of a polyline, the circle of an arc
    /// within its span, else the nearer end).
    pub fn nearest_between(&self, p: &Vector3<f64>, s0: f64, s1: f64) -> (f64, f64) {
        let (s0, s1) = (s0.min(s1).max(0.0), s0.max(s1).min(self.length));
        match &self.shape {
            SeamShape::Polyline(_) => {
                let (k0, _) = self.piece(s0);
                let (k1, _) = self.piece(s1);
                let mut best = (s0, f64::INFINITY);
                for k in k0..=k1 {
                    let (sa, sb) = (s0.max(self.cumulative[k]), s1.min(self.cumulative[k + 1]));
                    let (a, b) = (self.point(sa), self.point(sb));
                    let ab = b - a;
                    let len2 = ab.norm_squared();
                    let f = if len2 > 0.0 {
                        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d = (p - (a + ab * f)).norm();
                    if d < best.1 {
                        best = (sa + (sb - sa) * f, d);
                    }
                }
                best
            }
            SeamShape::Arc {
                center,
                radius,
                u,
                v,
                from_rad,
                to_rad,
            } => {
                let d = p - center;
                let (x, y) = (d.dot(u), d.dot(v));
                let h = d - u * x - v * y;
                let (pa, pb) = (
                    self.arc_angle(s0, *from_rad, *to_rad),
                    self.arc_angle(s1, *from_rad, *to_rad),
                );
                let (lo, hi) = (pa.min(pb), pa.max(pb));
                let phi = lo + (y.atan2(x) - lo).rem_euclid(TAU);
                let (e0, e1) = ((p - self.point(s0)).norm(), (p - self.point(s1)).norm());
                let end = if e0 <= e1 { (s0, e0) } else { (s1, e1) };
                if phi <= hi {
                    let on = ((x.hypot(y) - radius).powi(2) + h.norm_squared()).sqrt();
                    if on <= end.1 {
                        let s = (phi - from_rad) / (to_rad - from_rad) * self.length;
                        return (s.clamp(s0, s1), on);
                    }
                }
                end
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure
    use super::*;

    #[test]
    fn polyline_arc_length_points_and_tangents() {
        let s = Seam::polyline(vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.1, 0.2, 0.0),
        ])
        .unwrap();
        assert!((s.length() - 0.3).abs() < 1e-15);
        assert!((s.point(0.15) - Vector3::new(0.1, 0.05, 0.0)).norm() < 1e-15);
        assert!((s.tangent(0.02).into_inner() - Vector3::x()).norm() < 1e-15);
        assert!((s.tangent(0.2).into_inner() - Vector3::y()).norm() < 1e-15);
        // Half-way through the corner blend: the bisector.
        let t = s.tangent(0.1).into_inner();
        assert!((t - Vector3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-12);
        assert_eq!(s.corners(), &[0.1]);
        assert!(Seam::polyline(vec![Vector3::zeros(), Vector3::zeros()]).is_none());
    }

    #[test]
    fn a_seam_that_turns_straight_back_keeps_a_direction() {
        let s = Seam::polyline(vec![
            Vector3::new(0.0, -0.015, 0.0),
            Vector3::new(0.0, 0.015, 0.0),
            Vector3::new(0.0, -0.015, 0.0),
        ])
        .unwrap();
        for k in 0..=600 {
            let t = s.tangent(s.length() * f64::from(k) / 600.0).into_inner();
            assert!(
                t.iter().all(|c| c.is_finite()) && (t.norm() - 1.0).abs() < 1e-12,
                "{k}: {t:?}"
            );
        }
    }

    #[test]
    fn arc_points_lie_on_the_circle_and_tangents_follow_the_travel() {
        let n = Unit::new_normalize(Vector3::new(0.2, -0.1, 1.0));
        let c = Vector3::new(0.25, 0.02, 0.05);
        let s = Seam::arc(c, 0.04, &n, 1.0, -0.5).unwrap();
        assert!((s.length() - 0.06).abs() < 1e-15);
        for k in 0..=20 {
            let l = s.length() * f64::from(k) / 20.0;
            let p = s.point(l);
            assert!(((p - c).norm() - 0.04).abs() < 1e-15);
            assert!((p - c).dot(&n).abs() < 1e-15);
            // The tangent is the derivative of the point by arc length (central
            // differences, so inside the arc).
            let h = 1e-6;
            let l = l.clamp(h, s.length() - h);
            let fd = (s.point(l + h) - s.point(l - h)) / (2.0 * h);
            assert!(
                (fd - s.tangent(l).into_inner()).norm() < 1e-6,
                "{l}: {fd:?} vs {:?}",
                s.tangent(l)
            );
            assert!(s.distance_between(&p, 0.0, s.length()) < 1e-12);
        }
    }

    #[test]
    fn distance_to_the_seam_between_two_arc_lengths() {
        let s = Seam::arc(Vector3::zeros(), 1.0, &Vector3::z_axis(), 0.0, 1.0).unwrap();
        // 0.1 above the circle and 0.2 outside it, inside the span.
        let p = Vector3::new(1.2 * 0.5f64.cos(), 1.2 * 0.5f64.sin(), 0.1);
        assert!((s.distance_between(&p, 0.0, 1.0) - 0.05f64.sqrt()).abs() < 1e-12);
        // Outside the span [0, 0.25]: the nearer end point.
        let end = s.point(0.25);
        assert!((s.distance_between(&p, 0.0, 0.25) - (p - end).norm()).abs() < 1e-12);
        let l = Seam::polyline(vec![Vector3::zeros(), Vector3::x()]).unwrap();
        assert!((l.distance_between(&Vector3::new(0.5, 0.3, 0.0), 0.0, 1.0) - 0.3).abs() < 1e-15);
        assert!(
            (l.distance_between(&Vector3::new(0.5, 0.3, 0.0), 0.0, 0.2) - 0.3f64.hypot(0.3)).abs()
                < 1e-15
        );
    }
}
