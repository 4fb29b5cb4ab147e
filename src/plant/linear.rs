//! Linearised decoupled 2D models of one plane (α, φ) of an agent at the upright, for both
//! control paradigms (paper, "Common Dynamics", torque/force and field-alignment sections):
//!
//! `T = ½ (J + Mℓ²) α̇² + ½ J_p φ̇² + ½ MℓL α̇ φ̇ cos(α − φ)`, `U = (η + Mℓ) g cos α + ½ M g L cos φ`
//! with `J_p = ⅓ M L²` (the rod's own inertia included; the paper's `⅛ML²φ̇²` term leaves it
//! out). Inputs: torque `τ_c` on α (torque paradigm), or the field angle `u_α` with the
//! magnetic stiffness `|m||b|(u_α − α)` (the paper's linearised field-alignment equation).
//! State `x = [α, φ, α̇, φ̇]`. The β-plane model is the same (symmetric joints).

use super::agent::Agent;
use nalgebra::{Matrix2, Matrix4, SMatrix, Vector4};

/// The control paradigm of a linear model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelInput {
    /// Input: torque on α (N·m).
    Torque,
    /// Input: field angle u_α (rad), field magnitude |b| (T).
    Field {
        /// |b| (T).
        field_t: f64,
    },
}

/// Continuous-time model `ẋ = A x + B u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneModel {
    /// State matrix.
    pub a: Matrix4<f64>,
    /// Input vector.
    pub b: Vector4<f64>,
}

/// The linear plane model of `agent` under gravity magnitude `g_m_s2`.
pub fn plane_model(agent: &Agent, input: ModelInput, g_m_s2: f64) -> PlaneModel {
    let (l, ll, mp) = (
        agent.actuator_length_m,
        agent.pendulum_length_m,
        agent.pendulum_mass_kg,
    );
    let mass = Matrix2::new(
        agent.j_actuator_kgm2() + mp * l * l,
        0.5 * mp * l * ll,
        0.5 * mp * l * ll,
        agent.j_pendulum_kgm2(),
    );
    let k_grav_a = (agent.eta_kgm() + mp * l) * g_m_s2;
    let k_grav_p = 0.5 * mp * g_m_s2 * ll;
    let (k_mag, b_in) = match input {
        ModelInput::Torque => (0.0, 1.0),
        ModelInput::Field { field_t } => (agent.moment_am2 * field_t, agent.moment_am2 * field_t),
    };
    let stiff = Matrix2::new(k_grav_a - k_mag, 0.0, 0.0, k_grav_p);
    let inv = mass.try_inverse().unwrap_or_else(Matrix2::zeros);
    let acc = inv * stiff;
    let bu = inv * nalgebra::Vector2::new(b_in, 0.0);
    let mut a = Matrix4::zeros();
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    a.fixed_view_mut::<2, 2>(2, 0).copy_from(&acc);
    PlaneModel {
        a,
        b: Vector4::new(0.0, 0.0, bu[0], bu[1]),
    }
}

/// Zero-order-hold discretisation at period `dt_s`: `[Ad Bd; 0 1] = exp([A B; 0 0] dt)`.
pub fn discretize_zoh(m: &PlaneModel, dt_s: f64) -> (Matrix4<f64>, Vector4<f64>) {
    let mut big = SMatrix::<f64, 5, 5>::zeros();
    big.fixed_view_mut::<4, 4>(0, 0).copy_from(&(m.a * dt_s));
    big.fixed_view_mut::<4, 1>(0, 4).copy_from(&(m.b * dt_s));
    let e = big.exp();
    (
        e.fixed_view::<4, 4>(0, 0).into_owned(),
        e.fixed_view::<4, 1>(0, 4).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_a_double_integrator() {
        let m = PlaneModel {
            a: Matrix4::new(
                0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 0., 0., 0., 0.,
            ),
            b: Vector4::new(0., 0., 1., 0.),
        };
        let (ad, bd) = discretize_zoh(&m, 0.1);
        assert!((ad[(0, 2)] - 0.1).abs() < 1e-14);
        assert!((bd[0] - 0.005).abs() < 1e-14 && (bd[2] - 0.1).abs() < 1e-14);
    }
}
