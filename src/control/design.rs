//! LQR(I) design per plane: linear model (plant::linear) → ZOH at the control rate → DARE →
//! gain K (u = −K x); integrator gain k_I from the closed loop's DC gain so that the slow
//! integrator loop has time constant `integrator_time_s`; the augmented closed loop is
//! checked for stability.
//!
//! Default weights (notes §9, the public swing-up rig at 100 Hz): Q = diag(1, 1, 0.1, 0.1),
//! R = 1e4 for a torque input in N·m. For the field paradigm the input is an angle and
//! τ ≈ |m||b| u, so R is scaled by (|m||b|)² to keep the same torque effort. The same Q, R
//! serve 125 and 200 Hz (continuous-equivalent weights scale with the period on both sides,
//! so the gain changes little); checked in simulation (see the issue note).

use super::dare::{lqr_gain, solve_dare, DareError};
use crate::plant::agent::Agent;
use crate::plant::linear::{discretize_zoh, plane_model, ModelInput, PlaneModel};
use nalgebra::{Complex, DMatrix, Matrix4, Vector4};

/// LQR weights of one plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// State weights for `[α, φ, α̇, φ̇]`.
    pub q: [f64; 4],
    /// Input weight (per N·m² for torque; per rad² for field angles).
    pub r: f64,
    /// Time constant of the integrator loop (s), > 0.
    pub integrator_time_s: f64,
}

/// A partial, torque-equivalent weight choice (setup `[control]` table, `rig.control(#{ q,
/// r })`, `emns lqr --q/--r`): what is given replaces the agent's default.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WeightOverride {
    /// State weights `[q_α, q_φ, q_α̇, q_φ̇]`.
    pub q: Option<[f64; 4]>,
    /// Torque-equivalent input weight (per (N·m)²); the field paradigm scales it.
    pub r: Option<f64>,
}

impl WeightOverride {
    /// `self` where given, else `base`.
    pub fn or(self, base: WeightOverride) -> WeightOverride {
        WeightOverride {
            q: self.q.or(base.q),
            r: self.r.or(base.r),
        }
    }
}

/// The default weights for a paradigm: the agent's `[lqr]` table (see the module header).
pub fn default_weights(agent: &Agent, input: ModelInput) -> Weights {
    weights_for(agent, input, WeightOverride::default())
}

/// The weights for a paradigm: the agent's `[lqr]` table with `over` applied; for the
/// field paradigm the torque-equivalent R is scaled by `(|m||b|)²` (τ ≈ |m||b| u).
pub fn weights_for(agent: &Agent, input: ModelInput, over: WeightOverride) -> Weights {
    let q = over.q.unwrap_or(agent.lqr.q);
    let r_torque = over.r.unwrap_or(agent.lqr.r);
    let r = match input {
        ModelInput::Torque => r_torque,
        ModelInput::Field { field_t } => r_torque * (agent.moment_am2 * field_t).powi(2),
    };
    Weights {
        q,
        r,
        integrator_time_s: 2.0,
    }
}

/// A designed plane controller.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneDesign {
    /// Continuous model.
    pub model: PlaneModel,
    /// Discrete state matrix.
    pub ad: Matrix4<f64>,
    /// Discrete input vector.
    pub bd: Vector4<f64>,
    /// Weights used.
    pub weights: Weights,
    /// Gain, `u = −K x`.
    pub k: [f64; 4],
    /// Integrator gain: `u_I = k_I ∫(α_SP − α) dt` (units of u per rad·s).
    pub k_i: f64,
    /// Eigenvalues of `Ad − Bd K`.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// Spectral radius of the closed loop with the integrator.
    pub spectral_radius_with_integrator: f64,
    /// Control period (s).
    pub dt_s: f64,
}

/// Why a design failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DesignError {
    /// Invalid weights or rate.
    #[error("LQR design: {0}")]
    Invalid(String),
    /// Riccati failure.
    #[error(transparent)]
    Dare(#[from] DareError),
    /// The resulting loop is not stable.
    #[error("LQR design is unstable: closed-loop spectral radius {0:.6} ≥ 1 — use weights of normal magnitude (defaults: Q = diag(1,1,0.1,0.1), R = 1e4 for torque)")]
    Unstable(f64),
}

/// Design one plane.
pub fn design_plane(
    agent: &Agent,
    input: ModelInput,
    g_m_s2: f64,
    rate_hz: f64,
    w: &Weights,
) -> Result<PlaneDesign, DesignError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(DesignError::Invalid(format!(
            "rate {rate_hz} Hz is not positive"
        )));
    }
    if w.q.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || !(w.r.is_finite() && w.r > 0.0) {
        return Err(DesignError::Invalid(format!(
            "weights must be finite with Q ≥ 0 and R > 0 (Q = {:?}, R = {})",
            w.q, w.r
        )));
    }
    if !(w.integrator_time_s.is_finite() && w.integrator_time_s > 0.0) {
        return Err(DesignError::Invalid(format!(
            "integrator time {} s must be positive",
            w.integrator_time_s
        )));
    }
    if let ModelInput::Field { field_t } = input {
        if !(field_t.is_finite() && field_t > 0.0) {
            return Err(DesignError::Invalid(format!(
                "field magnitude {field_t} T must be positive"
            )));
        }
    }
    let dt = 1.0 / rate_hz;
    let model = plane_model(agent, input, g_m_s2);
    let (ad, bd) = discretize_zoh(&model, dt);
    let a = DMatrix::from_fn(4, 4, |i, j| ad[(i, j)]);
    let b = DMatrix::from_fn(4, 1, |i, _| bd[i]);
    let q = DMatrix::from_fn(4, 4, |i, j| if i == j { w.q[i] } else { 0.0 });
    let r = DMatrix::from_element(1, 1, w.r);
    let p = solve_dare(&a, &b, &q, &r)?;
    let kd = lqr_gain(&a, &b, &r, &p)?;
    let k = [kd[(0, 0)], kd[(0, 1)], kd[(0, 2)], kd[(0, 3)]];
    let acl = &a - &b * &kd;
    let eig: Vec<Complex<f64>> = acl.complex_eigenvalues().iter().cloned().collect();
    let rho = eig.iter().map(|c| c.norm()).fold(0.0, f64::max);
    if rho.is_nan() || rho >= 1.0 {
        return Err(DesignError::Unstable(rho));
    }
    // DC gain from an input offset v (u = −Kx + v) to α: e₁ᵀ (I − Acl)⁻¹ Bd
    let eye = DMatrix::<f64>::identity(4, 4);
    let g_dc = (&eye - &acl)
        .try_inverse()
        .map(|m| (m * &b)[(0, 0)])
        .unwrap_or(0.0);
    if g_dc == 0.0 || !g_dc.is_finite() {
        return Err(DesignError::Invalid(
            "the closed loop has no DC gain from input to α: no integrator possible".into(),
        ));
    }
    // slow loop: z' = −α = −G k_I z ⇒ time constant 1/(G k_I)
    let k_i = 1.0 / (g_dc * w.integrator_time_s);
    // augmented closed loop: state [x; z], z⁺ = z − dt α, u = −K x + k_I z
    let mut aug = DMatrix::<f64>::zeros(5, 5);
    aug.view_mut((0, 0), (4, 4)).copy_from(&acl);
    for i in 0..4 {
        aug[(i, 4)] = bd[i] * k_i;
    }
    aug[(4, 0)] = -dt;
    aug[(4, 4)] = 1.0;
    let rho_i = super::dare::spectral_radius(&aug);
    if rho_i.is_nan() || rho_i >= 1.0 {
        return Err(DesignError::Unstable(rho_i));
    }
    Ok(PlaneDesign {
        model,
        ad,
        bd,
        weights: *w,
        k,
        k_i,
        closed_loop_eigenvalues: eig,
        spectral_radius_with_integrator: rho_i,
        dt_s: dt,
    })
}
