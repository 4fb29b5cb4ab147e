//! Motion and magnetic tasks of one agent, as the allocation receives them.

use nalgebra::Vector3;

/// A torque task: the controller's body-frame torque on a magnet at a known pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueTask {
    /// Magnet centre in W (m).
    pub magnet_m: Vector3<f64>,
    /// Actuator tilt α (rad, absolute from the upward vertical).
    pub alpha: f64,
    /// Actuator tilt β (rad).
    pub beta: f64,
    /// Distance pivot → magnet centre ℓ_m (m, ≥ 0; 0 ignores forces).
    pub lever_m: f64,
    /// Signed dipole moment (A·m²): `m = moment · m̂(α, β)`; negative = south pole up.
    pub moment_am2: f64,
    /// Body-frame control torque `(τx, τy)` (N·m); `τ_B = (τx, τy, 0)`, `τ_c = Rᵀ τ_B`.
    pub torque_body_nm: [f64; 2],
}

/// A field-alignment task: a field of given magnitude and direction at a magnet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldTask {
    /// Magnet centre in W (m).
    pub magnet_m: Vector3<f64>,
    /// Field magnitude |b| (T); negative reverses the field (a south-pole-up magnet).
    pub field_t: f64,
    /// Field angle u_α (rad).
    pub u_alpha: f64,
    /// Field angle u_β (rad).
    pub u_beta: f64,
}

impl FieldTask {
    /// `b_SP = |b| (sin u_α cos u_β, −sin u_β, cos u_α cos u_β)` (paper, field allocation).
    pub fn field_setpoint_t(&self) -> Vector3<f64> {
        let (sa, ca) = self.u_alpha.sin_cos();
        let (sb, cb) = self.u_beta.sin_cos();
        self.field_t * Vector3::new(sa * cb, -sb, ca * cb)
    }
}

/// One agent's task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AgentTask {
    /// Torque/force paradigm.
    Torque(TorqueTask),
    /// Field-alignment paradigm.
    Field(FieldTask),
}

impl AgentTask {
    /// The magnet centre (m).
    pub fn magnet_m(&self) -> Vector3<f64> {
        match self {
            AgentTask::Torque(t) => t.magnet_m,
            AgentTask::Field(f) => f.magnet_m,
        }
    }

    /// Every number of the task is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            AgentTask::Torque(t) => {
                t.magnet_m.iter().all(|v| v.is_finite())
                    && [
                        t.alpha,
                        t.beta,
                        t.lever_m,
                        t.moment_am2,
                        t.torque_body_nm[0],
                        t.torque_body_nm[1],
                    ]
                    .iter()
                    .all(|v| v.is_finite())
            }
            AgentTask::Field(f) => {
                f.magnet_m.iter().all(|v| v.is_finite())
                    && [f.field_t, f.u_alpha, f.u_beta]
                        .iter()
                        .all(|v| v.is_finite())
            }
        }
    }
}
