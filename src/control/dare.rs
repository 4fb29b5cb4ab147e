//! Discrete algebraic Riccati equation `P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q` by the
//! structure-preserving doubling algorithm (Chu, Fan, Lin 2005), and the LQR gain
//! `K = (R + BᵀPB)⁻¹ BᵀPA` (u = −K x). Design-time code: heap allocation is fine here.
//!
//! SDA: `A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q`; `W = I + G H`;
//! `A ← A W⁻¹ A`, `G ← G + A W⁻¹ G Aᵀ`, `H ← H + Aᵀ H W⁻¹ A`; `H → P` quadratically.

use nalgebra::DMatrix;

/// Why a Riccati solve failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DareError {
    /// Shapes do not fit.
    #[error("DARE: inconsistent shapes ({0})")]
    Shape(String),
    /// A matrix that must be invertible is not (R not positive definite, or no stabilising solution).
    #[error(
        "DARE: singular matrix in {0} — check that R is positive definite and (A, B) stabilisable"
    )]
    Singular(&'static str),
    /// No convergence.
    #[error("DARE: no convergence after {0} doubling steps — (A, B) may not be stabilisable or Q, R are badly scaled")]
    NoConvergence(usize),
}

/// Solve the DARE; returns P.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DareError> {
    let n = a.nrows();
    if a.ncols() != n
        || b.nrows() != n
        || q.shape() != (n, n)
        || r.shape() != (b.ncols(), b.ncols())
    {
        return Err(DareError::Shape(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    let rinv = r.clone().try_inverse().ok_or(DareError::Singular("R"))?;
    let mut ak = a.clone();
    let mut gk = b * &rinv * b.transpose();
    let mut hk = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    for it in 0..100 {
        let w = &eye + &gk * &hk;
        let winv = w.try_inverse().ok_or(DareError::Singular("I + G H"))?;
        let a_new = &ak * &winv * &ak;
        let g_new = &gk + &ak * &winv * &gk * ak.transpose();
        let h_new = &hk + ak.transpose() * &hk * &winv * &ak;
        let change = (&h_new - &hk).norm() / h_new.norm().max(f64::MIN_POSITIVE);
        ak = a_new;
        gk = g_new;
        hk = h_new;
        if change < 1e-15 && it > 0 {
            let p = (&hk + hk.transpose()) * 0.5;
            return Ok(refine(a, b, q, r, p));
        }
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(DareError::NoConvergence(it));
        }
    }
    Err(DareError::NoConvergence(100))
}

/// Polish a stabilising solution with Newton–Hewer steps: with `K` from P, solve the
/// Lyapunov equation `P = (A − BK)ᵀ P (A − BK) + Q + KᵀRK` (Kronecker form). Keeps the input
/// when a step does not reduce the Riccati residual (badly scaled cases, e.g. tiny R).
fn refine(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    mut p: DMatrix<f64>,
) -> DMatrix<f64> {
    let n = a.nrows();
    let residual = |p: &DMatrix<f64>| -> f64 {
        let s = r + b.transpose() * p * b;
        match s.try_inverse() {
            Some(si) => {
                (a.transpose() * p * a - a.transpose() * p * b * si * b.transpose() * p * a + q - p)
                    .norm()
                    / p.norm().max(f64::MIN_POSITIVE)
            }
            None => f64::INFINITY,
        }
    };
    let mut res = residual(&p);
    for _ in 0..3 {
        let Ok(k) = lqr_gain(a, b, r, &p) else { break };
        let acl = a - b * &k;
        let rhs = q + k.transpose() * r * &k;
        // vec(P) − (Aclᵀ ⊗ Aclᵀ) vec(P) = vec(rhs)
        let kron = acl.transpose().kronecker(&acl.transpose());
        let lhs = DMatrix::<f64>::identity(n * n, n * n) - kron;
        let v = DMatrix::from_column_slice(n * n, 1, rhs.as_slice());
        let Some(sol) = lhs.lu().solve(&v) else { break };
        let pn = DMatrix::from_column_slice(n, n, sol.as_slice());
        let pn = (&pn + pn.transpose()) * 0.5;
        let rn = residual(&pn);
        if rn.is_nan() || rn >= res {
            break;
        }
        p = pn;
        res = rn;
    }
    p
}

/// LQR gain `K = (R + BᵀPB)⁻¹ BᵀPA` for the solution P.
pub fn lqr_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DareError> {
    let s = r + b.transpose() * p * b;
    let sinv = s.try_inverse().ok_or(DareError::Singular("R + BᵀPB"))?;
    Ok(sinv * b.transpose() * p * a)
}

/// Spectral radius of a square matrix.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|c| c.norm())
        .fold(0.0, f64::max)
}
