//! Multipole electromagnet model (MPEM) evaluation: field and gradient per ampere of every
//! source, summed per coil, packed into the actuation matrix `A(p)`.
//!
//! The math is exactly the statement in `reference/mpem/README.md` (Petruska, Edelmann,
//! Nelson 2017): a source at `p` with unit axis `ẑ` has the scalar potential per ampere
//! `φ(x) = Σ_n [a_n R^n + b_n R^-(n+1)] P_n(ẑ·û)`, the field is `b = −∇φ` and the gradient
//! `G = ∂b/∂x = −∇∇φ`. No μ0/4π factors: the coefficients carry the units.
//!
//! Invariants: directions are unit vectors (normalised by the loaders), every coefficient is
//! finite, evaluation never allocates (the tick calls it for every agent every period).

use nalgebra::{Matrix3, Vector3};

/// Maximum number of coils a field model may have (fixed-capacity matrices on the tick path).
pub const MAX_COILS: usize = 16;

/// Field (T) and gradient (T/m) packed as `[bx, by, bz, gxx, gxy, gxz, gyy, gyz]`
/// (ARCHITECTURE §1; per ampere when it is a column of `A(p)`).
pub type FieldGradient = [f64; 8];

/// Which family of the multipole expansion a source's coefficients belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Exterior terms `b_n R^-(n+1)` (the `B_Coeff` list): fields of sources outside the
    /// workspace; order 1 is a point dipole with `b_1 = μ0 m / 4π` per ampere (T·m³/A).
    Exterior,
    /// Interior terms `a_n R^n` (the `A_Coeff` list): order 1 is a uniform field `−a_1 ẑ`.
    Interior,
}

/// One multipole source of a coil.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// Source position in the calibration frame W (m).
    pub position_m: [f64; 3],
    /// Unit axis `ẑ` of the expansion (normalised on load).
    pub direction: [f64; 3],
    /// Coefficient family.
    pub family: Family,
    /// Coefficients of orders n = 1, 2, … (entry k has order k + 1); units T·m^(n+2)/A for
    /// the exterior family, T·m^(1−n)/A for the interior family.
    pub coefficients: Vec<f64>,
}

/// Legendre polynomial `P_k(c)` and its first two derivatives.
#[inline]
fn legendre(c: f64, k: usize) -> (f64, f64, f64) {
    // P_{k+1} = ((2k+1) c P_k − k P_{k−1})/(k+1); P'_{k+1} = P'_{k−1} + (2k+1) P_k;
    // P''_{k+1} = P''_{k−1} + (2k+1) P'_k.
    let (mut p0, mut p1) = (1.0, c);
    let (mut d0, mut d1) = (0.0, 1.0);
    let (mut s0, mut s1) = (0.0, 0.0);
    if k == 0 {
        return (1.0, 0.0, 0.0);
    }
    for j in 1..k {
        let jf = j as f64;
        let p2 = ((2.0 * jf + 1.0) * c * p1 - jf * p0) / (jf + 1.0);
        let d2 = d0 + (2.0 * jf + 1.0) * p1;
        let s2 = s0 + (2.0 * jf + 1.0) * d1;
        p0 = p1;
        p1 = p2;
        d0 = d1;
        d1 = d2;
        s0 = s1;
        s1 = s2;
    }
    (p1, d1, s1)
}

impl Source {
    /// Field (T/A) and full 3×3 gradient `G_ik = ∂b_i/∂x_k` (T/m/A) of this source at `x`.
    ///
    /// At the source position itself the exterior terms are singular; the result is then
    /// non-finite and the caller reports it (a point inside a coil is not a valid query).
    pub fn field_and_gradient(&self, x: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        let r = Vector3::new(
            x[0] - self.position_m[0],
            x[1] - self.position_m[1],
            x[2] - self.position_m[2],
        );
        let z = Vector3::new(self.direction[0], self.direction[1], self.direction[2]);
        let rr = r.norm();
        if self.family == Family::Exterior && self.coefficients.len() == 1 {
            return dipole_term(self.coefficients[0], &r, rr, &z);
        }
        let u = r / rr;
        let c = u.dot(&z).clamp(-1.0, 1.0);
        let w = z - c * u;
        let mut grad = Vector3::zeros();
        let mut hess = Matrix3::zeros();
        let uu = u * u.transpose();
        let proj = Matrix3::identity() - uu;
        let uw = u * w.transpose() + w * u.transpose();
        let ww = w * w.transpose();
        for (k, &coef) in self.coefficients.iter().enumerate() {
            if coef == 0.0 {
                continue;
            }
            let n = (k + 1) as f64;
            let (f, f1, f2) = match self.family {
                Family::Exterior => (
                    coef * rr.powf(-(n + 1.0)),
                    -(n + 1.0) * coef * rr.powf(-(n + 2.0)),
                    (n + 1.0) * (n + 2.0) * coef * rr.powf(-(n + 3.0)),
                ),
                Family::Interior => (
                    coef * rr.powf(n),
                    n * coef * rr.powf(n - 1.0),
                    n * (n - 1.0) * coef * rr.powf(n - 2.0),
                ),
            };
            let (p, dp, ddp) = legendre(c, k + 1);
            let g = f / rr;
            let g1 = f1 / rr - f / (rr * rr);
            // ∇(f P) = f' P û + g P' w
            grad += f1 * p * u + g * dp * w;
            // ∇∇(f P) = f'' P ûûᵀ + g' P' (ûwᵀ + wûᵀ) + (g/R) P'' wwᵀ + ((f' P − g c P')/R)(I − ûûᵀ)
            hess += f2 * p * uu
                + g1 * dp * uw
                + (g / rr) * ddp * ww
                + ((f1 * p - g * c * dp) / rr) * proj;
        }
        (-grad, -hess)
    }
}

/// Closed-form order-1 exterior term (a point dipole): `b = b1 (3 c û − ẑ)/R³`,
/// `G = (3 b1/R⁴)[û ẑᵀ + ẑ ûᵀ + c I − 5 c û ûᵀ]` (reference README, "One source").
#[inline]
fn dipole_term(
    b1: f64,
    r: &Vector3<f64>,
    rr: f64,
    z: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let u = r / rr;
    let c = u.dot(z).clamp(-1.0, 1.0);
    let r3 = rr * rr * rr;
    let b = (b1 / r3) * (3.0 * c * u - z);
    let k = 3.0 * b1 / (r3 * rr);
    let mut g = u * z.transpose() + z * u.transpose() - 5.0 * c * (u * u.transpose());
    g[(0, 0)] += c;
    g[(1, 1)] += c;
    g[(2, 2)] += c;
    (b, k * g)
}

/// Pack a field and a symmetric gradient into `[b; g5]` with
/// `g5 = (G_xx, G_xy, G_xz, G_yy, G_yz)` (paper order; ARCHITECTURE §1).
#[inline]
pub fn pack(b: &Vector3<f64>, g: &Matrix3<f64>) -> FieldGradient {
    [
        b[0],
        b[1],
        b[2],
        g[(0, 0)],
        g[(0, 1)],
        g[(0, 2)],
        g[(1, 1)],
        g[(1, 2)],
    ]
}

/// Unpack the 5-vector gradient into the full symmetric, traceless 3×3 matrix.
pub fn unpack_gradient(g5: &[f64]) -> Matrix3<f64> {
    let (xx, xy, xz, yy, yz) = (g5[0], g5[1], g5[2], g5[3], g5[4]);
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, -(xx + yy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legendre_matches_closed_forms() {
        for &c in &[-1.0, -0.3, 0.0, 0.42, 1.0] {
            let (p2, d2, s2) = legendre(c, 2);
            assert!((p2 - 0.5 * (3.0 * c * c - 1.0)).abs() < 1e-15);
            assert!((d2 - 3.0 * c).abs() < 1e-15);
            assert!((s2 - 3.0).abs() < 1e-15);
            let (p3, d3, s3) = legendre(c, 3);
            assert!((p3 - 0.5 * (5.0 * c * c * c - 3.0 * c)).abs() < 1e-15);
            assert!((d3 - 0.5 * (15.0 * c * c - 3.0)).abs() < 1e-14);
            assert!((s3 - 15.0 * c).abs() < 1e-14);
        }
    }

    #[test]
    fn general_path_equals_dipole_closed_form() {
        let s = Source {
            position_m: [0.1, -0.05, 0.2],
            direction: [0.0, 0.6, 0.8],
            family: Family::Exterior,
            coefficients: vec![1e-6],
        };
        // force the general path with a trailing zero order-2 coefficient
        let s2 = Source {
            coefficients: vec![1e-6, 0.0],
            ..s.clone()
        };
        let x = [0.01, 0.02, -0.03];
        let (b1, g1) = s.field_and_gradient(&x);
        let (b2, g2) = s2.field_and_gradient(&x);
        assert!((b1 - b2).norm() < 1e-14 * b1.norm());
        assert!((g1 - g2).norm() < 1e-13 * g1.norm());
    }

    #[test]
    fn positive_dipole_points_along_axis_on_axis() {
        let s = Source {
            position_m: [0.0; 3],
            direction: [0.0, 0.0, 1.0],
            family: Family::Exterior,
            coefficients: vec![1e-6],
        };
        let (b, _) = s.field_and_gradient(&[0.0, 0.0, 0.1]);
        assert!(b[2] > 0.0);
        assert!((b[2] - 2e-6 / 1e-3).abs() < 1e-12);
    }

    #[test]
    fn interior_order_one_is_uniform() {
        let s = Source {
            position_m: [0.0; 3],
            direction: [0.0, 1.0, 0.0],
            family: Family::Interior,
            coefficients: vec![2e-3],
        };
        let (b, g) = s.field_and_gradient(&[0.01, 0.03, -0.02]);
        assert!((b - Vector3::new(0.0, -2e-3, 0.0)).norm() < 1e-15);
        assert!(g.norm() < 1e-12);
    }
}
