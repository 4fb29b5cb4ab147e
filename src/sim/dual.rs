//! A minimal forward-mode dual number (value + one derivative) and the scalar trait the
//! simulator's Lagrangian is written against, so the same code gives `M(q)`, `U(q)` and
//! their exact partial derivatives (automatic differentiation, no finite differences).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Scalar operations the dynamics need.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant.
    fn c(v: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Product with a constant (cheaper than `self * Self::c(k)` for multi-lane duals).
    fn scale(self, k: f64) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn c(v: f64) -> f64 {
        v
    }
    #[inline]
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> f64 {
        f64::cos(self)
    }
    #[inline]
    fn scale(self, k: f64) -> f64 {
        self * k
    }
}

/// `v + d ε` with `ε² = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// Value.
    pub v: f64,
    /// Derivative.
    pub d: f64,
}

impl Dual {
    /// A variable with derivative seed `d`.
    pub fn new(v: f64, d: f64) -> Dual {
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: self.d + o.d,
        }
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual {
            v: self.v - o.v,
            d: self.d - o.d,
        }
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
        }
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        Dual {
            v: self.v / o.v,
            d: (self.d * o.v - self.v * o.d) / (o.v * o.v),
        }
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual {
            v: -self.v,
            d: -self.d,
        }
    }
}
impl Scalar for Dual {
    #[inline]
    fn c(v: f64) -> Dual {
        Dual { v, d: 0.0 }
    }
    #[inline]
    fn sin(self) -> Dual {
        Dual {
            v: self.v.sin(),
            d: self.d * self.v.cos(),
        }
    }
    #[inline]
    fn cos(self) -> Dual {
        Dual {
            v: self.v.cos(),
            d: -self.d * self.v.sin(),
        }
    }
    #[inline]
    fn scale(self, k: f64) -> Dual {
        Dual {
            v: self.v * k,
            d: self.d * k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn derivative_of_a_product_of_trig() {
        let x = Dual::new(0.7, 1.0);
        let y = x.sin() * x.cos() / (Dual::c(2.0) + x);
        let f = |x: f64| x.sin() * x.cos() / (2.0 + x);
        let h = 1e-6;
        assert!((y.d - (f(0.7 + h) - f(0.7 - h)) / (2.0 * h)).abs() < 1e-9);
    }
}

/// A dual number with four derivative lanes (all partial derivatives of a function of the
/// four coordinates in one pass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual4 {
    /// Value.
    pub v: f64,
    /// ∂/∂q_k, k = 0..4.
    pub d: [f64; 4],
}

impl Dual4 {
    /// The coordinate `k` with value `v`.
    pub fn var(v: f64, k: usize) -> Dual4 {
        let mut d = [0.0; 4];
        d[k] = 1.0;
        Dual4 { v, d }
    }
}

impl Add for Dual4 {
    type Output = Dual4;
    #[inline]
    fn add(self, o: Dual4) -> Dual4 {
        Dual4 {
            v: self.v + o.v,
            d: [
                self.d[0] + o.d[0],
                self.d[1] + o.d[1],
                self.d[2] + o.d[2],
                self.d[3] + o.d[3],
            ],
        }
    }
}
impl Sub for Dual4 {
    type Output = Dual4;
    #[inline]
    fn sub(self, o: Dual4) -> Dual4 {
        Dual4 {
            v: self.v - o.v,
            d: [
                self.d[0] - o.d[0],
                self.d[1] - o.d[1],
                self.d[2] - o.d[2],
                self.d[3] - o.d[3],
            ],
        }
    }
}
impl Mul for Dual4 {
    type Output = Dual4;
    #[inline]
    fn mul(self, o: Dual4) -> Dual4 {
        let (a, b) = (self.v, o.v);
        Dual4 {
            v: a * b,
            d: [
                self.d[0] * b + a * o.d[0],
                self.d[1] * b + a * o.d[1],
                self.d[2] * b + a * o.d[2],
                self.d[3] * b + a * o.d[3],
            ],
        }
    }
}
impl Div for Dual4 {
    type Output = Dual4;
    #[inline]
    fn div(self, o: Dual4) -> Dual4 {
        let inv = 1.0 / o.v;
        let q = self.v * inv;
        Dual4 {
            v: q,
            d: [
                (self.d[0] - q * o.d[0]) * inv,
                (self.d[1] - q * o.d[1]) * inv,
                (self.d[2] - q * o.d[2]) * inv,
                (self.d[3] - q * o.d[3]) * inv,
            ],
        }
    }
}
impl Neg for Dual4 {
    type Output = Dual4;
    #[inline]
    fn neg(self) -> Dual4 {
        Dual4 {
            v: -self.v,
            d: [-self.d[0], -self.d[1], -self.d[2], -self.d[3]],
        }
    }
}
impl Scalar for Dual4 {
    #[inline]
    fn c(v: f64) -> Dual4 {
        Dual4 { v, d: [0.0; 4] }
    }
    #[inline]
    fn sin(self) -> Dual4 {
        let (s, c) = self.v.sin_cos();
        Dual4 {
            v: s,
            d: [self.d[0] * c, self.d[1] * c, self.d[2] * c, self.d[3] * c],
        }
    }
    #[inline]
    fn cos(self) -> Dual4 {
        let (s, c) = self.v.sin_cos();
        Dual4 {
            v: c,
            d: [
                -self.d[0] * s,
                -self.d[1] * s,
                -self.d[2] * s,
                -self.d[3] * s,
            ],
        }
    }
    #[inline]
    fn scale(self, k: f64) -> Dual4 {
        Dual4 {
            v: self.v * k,
            d: [self.d[0] * k, self.d[1] * k, self.d[2] * k, self.d[3] * k],
        }
    }
}
