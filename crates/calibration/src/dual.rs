//! Forward-mode automatic differentiation: a value with its gradient with respect to
//! every calibration parameter, so that the model's Jacobian comes out of the same code
//! that computes its prediction.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::params::PARAM_COUNT;

/// A scalar the kinematic model can be evaluated in: plain `f64`, or [`Dual`].
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant (zero gradient).
    fn cst(x: f64) -> Self;
    /// The value.
    fn value(self) -> f64;
    /// Sine and cosine.
    fn sin_cos(self) -> (Self, Self);
    /// Square root (of a positive value).
    fn sqrt(self) -> Self;
    /// Product with a constant.
    fn scale(self, k: f64) -> Self;
}

impl Real for f64 {
    fn cst(x: f64) -> f64 {
        x
    }
    fn value(self) -> f64 {
        self
    }
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    fn scale(self, k: f64) -> f64 {
        self * k
    }
}

/// A value and its partial derivatives with respect to the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// ∂value/∂θ_k for every parameter k.
    pub d: [f64; PARAM_COUNT],
}

impl Dual {
    /// The parameter `k` itself, with value `v` (∂/∂θ_k = 1).
    pub fn variable(v: f64, k: usize) -> Dual {
        let mut d = [0.0; PARAM_COUNT];
        d[k] = 1.0;
        Dual { v, d }
    }

    /// `self·a + other·b` for the gradients (the chain rule's common form).
    fn combine(v: f64, x: &Dual, a: f64, y: &Dual, b: f64) -> Dual {
        let mut d = [0.0; PARAM_COUNT];
        for ((o, p), q) in d.iter_mut().zip(&x.d).zip(&y.d) {
            *o = a * p + b * q;
        }
        Dual { v, d }
    }

    fn map(self, v: f64, k: f64) -> Dual {
        let mut d = self.d;
        for o in &mut d {
            *o *= k;
        }
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual::combine(self.v + o.v, &self, 1.0, &o, 1.0)
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual::combine(self.v - o.v, &self, 1.0, &o, -1.0)
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual::combine(self.v * o.v, &self, o.v, &o, self.v)
    }
}

impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        Dual::combine(q, &self, 1.0 / o.v, &o, -q / o.v)
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        self.map(-self.v, -1.0)
    }
}

impl Real for Dual {
    fn cst(x: f64) -> Dual {
        Dual {
            v: x,
            d: [0.0; PARAM_COUNT],
        }
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sin_cos(self) -> (Dual, Dual) {
        let (s, c) = self.v.sin_cos();
        (self.map(s, c), self.map(c, -s))
    }
    fn sqrt(self) -> Dual {
        let r = self.v.sqrt();
        self.map(r, 0.5 / r)
    }
    fn scale(self, k: f64) -> Dual {
        self.map(self.v * k, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_composite_match_finite_differences() {
        // f(a, b) = sin(a)·b / sqrt(a² + b), at a = 0.7, b = 1.3.
        let f = |a: f64, b: f64| a.sin() * b / (a * a + b).sqrt();
        let (a, b) = (0.7, 1.3);
        let (da, db) = (Dual::variable(a, 0), Dual::variable(b, 1));
        let y = da.sin_cos().0 * db / (da * da + db).sqrt();
        let h = 1e-6;
        let fa = (f(a + h, b) - f(a - h, b)) / (2.0 * h);
        let fb = (f(a, b + h) - f(a, b - h)) / (2.0 * h);
        assert!((y.v - f(a, b)).abs() < 1e-15);
        assert!((y.d[0] - fa).abs() < 1e-9, "{} vs {fa}", y.d[0]);
        assert!((y.d[1] - fb).abs() < 1e-9, "{} vs {fb}", y.d[1]);
        assert!(y.d[2..].iter().all(|&x| x == 0.0));
        let n = -(da - Dual::cst(2.0)).scale(3.0);
        assert!((n.v - 3.9).abs() < 1e-12 && (n.d[0] + 3.0).abs() < 1e-15);
    }
}
