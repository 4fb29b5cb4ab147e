//! Actuator kinematics (paper Fig. 3 and appendices B–C): rotation `Rᵀ(α, β)` from the body
//! frame to W, dipole axis `m̂ = Rᵀ e_z = (sinα cosβ, −sinβ, cosα cosβ)`, magnet position
//! `p = pivot + ℓ_m m̂`, mechanical Jacobian `J̃(α, β)` (force at the magnet → torque about the
//! pivot; `J̃ f = ℓ_m m̂ × f`) and `J = [I  J̃]` (3×6) acting on `[τ; f]`.
//! Angles in rad, absolute from the upward vertical; lengths in m.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// `Rᵀ(α, β)` (paper appendix B): maps body-frame vectors to W, `z = Rᵀ z_B`.
pub fn rotation_t(alpha: f64, beta: f64) -> Matrix3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    Matrix3::new(ca, sa * sb, sa * cb, 0.0, cb, -sb, -sa, ca * sb, ca * cb)
}

/// Unit dipole axis `m̂(α, β) = Rᵀ e_z`.
pub fn dipole_axis(alpha: f64, beta: f64) -> Vector3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    Vector3::new(sa * cb, -sb, ca * cb)
}

/// Magnet centre `p = pivot + ℓ_m m̂(α, β)` (m).
pub fn magnet_position(
    pivot_m: &Vector3<f64>,
    lever_m: f64,
    alpha: f64,
    beta: f64,
) -> Vector3<f64> {
    pivot_m + lever_m * dipole_axis(alpha, beta)
}

/// Mechanical Jacobian `J̃(α, β)` (paper, torque/force allocation), in metres.
pub fn jacobian_tilde(lever_m: f64, alpha: f64, beta: f64) -> Matrix3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    lever_m * Matrix3::new(0.0, -cb * ca, -sb, cb * ca, 0.0, -cb * sa, sb, cb * sa, 0.0)
}

/// `J = [I  J̃]` (3×6): `τ_c = τ + J̃ f`.
pub fn jacobian(lever_m: f64, alpha: f64, beta: f64) -> SMatrix<f64, 3, 6> {
    let mut j = SMatrix::<f64, 3, 6>::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    j.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&jacobian_tilde(lever_m, alpha, beta));
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnetics::wrench::skew;

    const ANGLES: [(f64, f64); 5] = [
        (0.0, 0.0),
        (0.1, -0.2),
        (-0.7, 0.4),
        (1.2, 1.0),
        (-2.0, -0.5),
    ];

    #[test]
    fn rotation_is_orthonormal_and_maps_ez_to_axis() {
        for &(a, b) in &ANGLES {
            let r = rotation_t(a, b);
            assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
            assert!((r.determinant() - 1.0).abs() < 1e-15);
            assert!((r * Vector3::z() - dipole_axis(a, b)).norm() < 1e-15);
        }
    }

    #[test]
    fn rotation_is_ry_alpha_times_rx_minus_beta() {
        // Rᵀ = R_y(α) R_x(−β): tilt about x by −β (β tilts the axis towards −y), then about y by α.
        for &(a, b) in &ANGLES {
            let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), a);
            let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), b);
            assert!((rotation_t(a, b) - (ry * rx).into_inner()).norm() < 1e-15);
        }
    }

    #[test]
    fn jacobian_tilde_is_lever_cross() {
        for &(a, b) in &ANGLES {
            let jt = jacobian_tilde(0.033, a, b);
            assert!((jt - 0.033 * skew(&dipole_axis(a, b))).norm() < 1e-15);
            // a force at the magnet gives the torque r × f about the pivot
            let f = Vector3::new(0.3, -0.1, 0.7);
            let r = magnet_position(&Vector3::zeros(), 0.033, a, b);
            assert!((jt * f - r.cross(&f)).norm() < 1e-15);
        }
    }

    #[test]
    fn upright_values() {
        assert_eq!(dipole_axis(0.0, 0.0), Vector3::z());
        let p = magnet_position(&Vector3::new(0.0, 0.0, -0.02), 0.02, 0.0, 0.0);
        assert!(p.norm() < 1e-15);
        let j = jacobian(0.02, 0.0, 0.0);
        assert_eq!(j[(0, 0)], 1.0);
        assert!((j[(0, 4)] + 0.02).abs() < 1e-15);
        assert!((j[(1, 3)] - 0.02).abs() < 1e-15);
    }
}
