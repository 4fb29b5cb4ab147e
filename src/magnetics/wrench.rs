//! Wrench maps of a point dipole (paper, "Torque/Force-based Control / Allocation
//! Strategy"): `τ = m × b = M_b b` with `M_b = skew(m)`, `f = (m·∇) b = M_g g` with the
//! 3×5 map of the packed gradient `g = (gxx, gxy, gxz, gyy, gyz)`, and the block-diagonal
//! `M = diag(M_b, M_g)` (6×8) acting on `[b; g]`.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// `skew(v)`: the matrix with `skew(v) w = v × w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// `M_b(m) = skew(m)` (3×3): torque (N·m) from field (T).
pub fn m_b(m_am2: &Vector3<f64>) -> Matrix3<f64> {
    skew(m_am2)
}

/// `M_g(m)` (3×5): force (N) from the packed gradient (T/m), paper's expression:
/// rows `(mx, my, mz, 0, 0)`, `(0, mx, 0, my, mz)`, `(−mz, 0, mx, −mz, my)`.
pub fn m_g(m_am2: &Vector3<f64>) -> SMatrix<f64, 3, 5> {
    let (mx, my, mz) = (m_am2[0], m_am2[1], m_am2[2]);
    SMatrix::<f64, 3, 5>::from_row_slice(&[
        mx, my, mz, 0.0, 0.0, //
        0.0, mx, 0.0, my, mz, //
        -mz, 0.0, mx, -mz, my,
    ])
}

/// `M(m) = diag(M_b, M_g)` (6×8): `[τ; f] = M [b; g]`.
pub fn m_full(m_am2: &Vector3<f64>) -> SMatrix<f64, 6, 8> {
    let mut m = SMatrix::<f64, 6, 8>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&m_b(m_am2));
    m.fixed_view_mut::<3, 5>(3, 3).copy_from(&m_g(m_am2));
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnetics::mpem::unpack_gradient;

    #[test]
    fn skew_is_cross_product() {
        let a = Vector3::new(0.3, -1.0, 2.0);
        let b = Vector3::new(-0.7, 0.2, 0.5);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }

    #[test]
    fn m_g_is_m_dot_nabla_b() {
        let m = Vector3::new(0.4, -0.9, 1.3);
        let g5 = [0.02, -0.01, 0.03, -0.05, 0.015];
        let g = unpack_gradient(&g5);
        let f_direct = g * m; // f_i = Σ_k m_k ∂b_i/∂x_k
        let f_map = m_g(&m) * nalgebra::SVector::<f64, 5>::from_row_slice(&g5);
        assert!((f_direct - f_map).norm() < 1e-15);
    }

    #[test]
    fn m_full_blocks() {
        let m = Vector3::new(0.1, 0.2, 1.8);
        let mm = m_full(&m);
        let bg = nalgebra::SVector::<f64, 8>::from_row_slice(&[
            1e-3, -2e-3, 5e-4, 0.02, -0.01, 0.03, -0.05, 0.015,
        ]);
        let w = mm * bg;
        let b = Vector3::new(bg[0], bg[1], bg[2]);
        assert!((Vector3::new(w[0], w[1], w[2]) - m.cross(&b)).norm() < 1e-15);
        let f = unpack_gradient(&bg.as_slice()[3..]) * m;
        assert!((Vector3::new(w[3], w[4], w[5]) - f).norm() < 1e-15);
    }
}
