//! Rigid-body poses → pendulum angles, by the convention of the lab's nodes
//! (`pendulum-notes.md` §5.1): a body's axis is n = −(third column of its rotation matrix);
//! α = atan2(n_x, n_z) (about world y), β = asin(−n_y) (about world x); the pendulum's φ, θ
//! the same way from its own body. All angles absolute, from the upward vertical.
//!
//! The same function serves the UDP and the ROS backends; the inverse
//! ([`quat_for_axis`]) serves the rig emulator.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The body axis n = −R e_z of a unit quaternion `[w, x, y, z]` (normalised here).
pub fn axis_of(quat_wxyz: [f64; 4]) -> Vector3<f64> {
    let [w, x, y, z] = quat_wxyz;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    -(q * Vector3::z())
}

/// `(α, β)` (or `(φ, θ)`) of a body axis (rad).
pub fn angles_of_axis(n: &Vector3<f64>) -> (f64, f64) {
    let n = n.normalize();
    (n.x.atan2(n.z), (-n.y).clamp(-1.0, 1.0).asin())
}

/// `(α, β)` of a body's orientation; `None` for a quaternion that is not finite or has
/// (near) zero norm.
pub fn angles_of_quat(quat_wxyz: [f64; 4]) -> Option<(f64, f64)> {
    let norm2: f64 = quat_wxyz.iter().map(|v| v * v).sum();
    if !norm2.is_finite() || norm2 < 1e-12 {
        return None;
    }
    Some(angles_of_axis(&axis_of(quat_wxyz)))
}

/// A unit quaternion `[w, x, y, z]` whose body axis (−third column) is `n`: the body turned
/// upside down (z down along the rod, as the lab's markers are defined) and then by the
/// shortest rotation from up to `n`.
pub fn quat_for_axis(n: &Vector3<f64>) -> [f64; 4] {
    let base = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let turn = UnitQuaternion::rotation_between(&Vector3::z(), n).unwrap_or_else(|| {
        // n straight down: half a turn about x
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let q = turn * base;
    [q.w, q.i, q.j, q.k]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::kinematics::dipole_axis;

    #[test]
    fn known_quaternions() {
        // identity: the body's z axis is up, so its axis n points down: α = ±π, β = 0
        let (a, b) = angles_of_quat([1.0, 0.0, 0.0, 0.0]).expect("unit");
        assert!((a.abs() - std::f64::consts::PI).abs() < 1e-12 && b.abs() < 1e-12);
        // half a turn about x: z down, n up: upright
        let (a, b) = angles_of_quat([0.0, 1.0, 0.0, 0.0]).expect("unit");
        assert!(a.abs() < 1e-12 && b.abs() < 1e-12);
        // upright, then 10° about world y: n = (sin 10°, 0, cos 10°) → α = 10°, β = 0
        let t = 10f64.to_radians();
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), t)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let (a, b) = angles_of_quat([q.w, q.i, q.j, q.k]).expect("unit");
        assert!((a - t).abs() < 1e-12 && b.abs() < 1e-12, "{a} {b}");
        // upright, then 5° about world x: n = (0, −sin 5°, cos 5°) → α = 0, β = 5°
        let t = 5f64.to_radians();
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), t)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let (a, b) = angles_of_quat([q.w, q.i, q.j, q.k]).expect("unit");
        assert!(a.abs() < 1e-12 && (b - t).abs() < 1e-12, "{a} {b}");
        // a non-normalised quaternion gives the same angles; a zero or NaN one none
        let (a2, b2) = angles_of_quat([2.0 * q.w, 2.0 * q.i, 2.0 * q.j, 2.0 * q.k]).expect("q");
        assert!((a2 - a).abs() < 1e-12 && (b2 - b).abs() < 1e-12);
        assert!(angles_of_quat([0.0; 4]).is_none());
        assert!(angles_of_quat([f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn the_emulators_quaternions_invert_the_simulators_axis() {
        for &(a, b) in &[
            (0.0, 0.0),
            (0.1, -0.05),
            (-0.3, 0.2),
            (0.7, 0.6),
            (-1.2, -0.4),
        ] {
            let n = dipole_axis(a, b);
            let (ra, rb) = angles_of_quat(quat_for_axis(&n)).expect("unit");
            assert!(
                (ra - a).abs() < 1e-12 && (rb - b).abs() < 1e-12,
                "{a} {b}: {ra} {rb}"
            );
        }
        let (ra, _) = angles_of_quat(quat_for_axis(&-Vector3::z())).expect("unit");
        assert!((ra.abs() - std::f64::consts::PI).abs() < 1e-9);
    }
}
