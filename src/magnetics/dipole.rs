//! Point dipoles: field and gradient of a dipole, and the force and torque one dipole
//! exerts on another (the simulator's magnet–magnet interaction).
//!
//! `B(x) = μ0/(4π) [3 (m·û) û − m] / R³` with `r = x − p`, `R = |r|`, `û = r/R`; the gradient
//! is `G_ij = ∂B_i/∂x_j = 3μ0/(4πR⁴) [m_i u_j + m_j u_i + (m·û) δ_ij − 5 (m·û) u_i u_j]`,
//! symmetric and traceless. The force on a dipole `m2` in that field is `F = ∇(m2·B) = G m2`
//! (G symmetric), the torque about its own centre is `τ = m2 × B`.

use nalgebra::{Matrix3, Vector3};

/// Vacuum permeability μ0 (T·m/A), CODATA 2018.
pub const MU0: f64 = 1.256_637_062_12e-6;

/// Field (T) and gradient `∂B_i/∂x_j` (T/m) at `x_m` of a point dipole `m_am2` (A·m²) at `p_m`.
pub fn dipole_field_gradient(
    p_m: &Vector3<f64>,
    m_am2: &Vector3<f64>,
    x_m: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let r = x_m - p_m;
    let rr = r.norm();
    let u = r / rr;
    let mu = m_am2.dot(&u);
    let k = MU0 / (4.0 * std::f64::consts::PI);
    let b = (k / (rr * rr * rr)) * (3.0 * mu * u - m_am2);
    let mut g = m_am2 * u.transpose() + u * m_am2.transpose() - 5.0 * mu * (u * u.transpose());
    g[(0, 0)] += mu;
    g[(1, 1)] += mu;
    g[(2, 2)] += mu;
    (b, (3.0 * k / (rr * rr * rr * rr)) * g)
}

/// Force (N) and torque about its own centre (N·m) on dipole `m2` at `p2` due to dipole `m1` at `p1`.
pub fn dipole_pair_force_torque(
    p1_m: &Vector3<f64>,
    m1_am2: &Vector3<f64>,
    p2_m: &Vector3<f64>,
    m2_am2: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (b, g) = dipole_field_gradient(p1_m, m1_am2, p2_m);
    (g * m2_am2, m2_am2.cross(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_is_symmetric_traceless_and_matches_finite_differences() {
        let p = Vector3::new(0.01, -0.02, 0.005);
        let m = Vector3::new(0.3, -1.2, 0.8);
        let x = Vector3::new(0.04, 0.03, -0.02);
        let (_, g) = dipole_field_gradient(&p, &m, &x);
        assert!((g - g.transpose()).norm() < 1e-12 * g.norm());
        assert!(g.trace().abs() < 1e-12 * g.norm());
        let h = 1e-6;
        for j in 0..3 {
            let mut e = Vector3::zeros();
            e[j] = h;
            let (bp, _) = dipole_field_gradient(&p, &m, &(x + e));
            let (bm, _) = dipole_field_gradient(&p, &m, &(x - e));
            let fd = (bp - bm) / (2.0 * h);
            for i in 0..3 {
                assert!((fd[i] - g[(i, j)]).abs() < 1e-6 * g.norm());
            }
        }
    }
}
