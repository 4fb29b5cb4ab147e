//! The LQRI controller of one agent (paper eq. control policy and integrator): decoupled
//! planes (α, φ) and (β, θ), `u = K (x_SP − x) + k_I ∫(α_SP − α) dt` with the setpoint map
//! `Ψ(α_SP) = [α_SP, 0, α̇_SP, 0]`, integrator on the actuator angle only, finite-difference
//! velocities (optional first-order filter), gravity-offset correction of measured angles
//! (notes §10: the per-plane offset is subtracted from actuator and pendulum angle).
//!
//! `step` does not allocate. Outputs: torque paradigm `(u_α, u_β)` = torques about the
//! α and β axes (N·m), i.e. `τ_B = (τx, τy) = (u_β, u_α)`; field paradigm: field angles (rad).

use super::design::PlaneDesign;

/// Integrator state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegratorMode {
    /// Not applied (its value is kept).
    Disabled,
    /// Integrating and applied.
    Enabled,
    /// Frozen value applied.
    Held,
}

/// One plane's controller state.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneController {
    k: [f64; 4],
    k_i: f64,
    dt_s: f64,
    /// Integrated error ∫(α_SP − α) dt (rad·s).
    integral: f64,
    /// Integrator mode.
    pub mode: IntegratorMode,
    /// Anti-windup: |k_I ∫| ≤ this (units of u).
    pub integrator_limit: f64,
    prev: Option<[f64; 2]>,
    vel: [f64; 2],
    /// First-order velocity filter coefficient in (0, 1]; 1 = raw finite differences.
    pub velocity_filter: f64,
    /// Gravity-offset correction subtracted from both angles of the plane (rad).
    pub offset_rad: f64,
}

impl PlaneController {
    /// From a design, with an integrator output limit.
    pub fn new(d: &PlaneDesign, integrator_limit: f64) -> PlaneController {
        PlaneController {
            k: d.k,
            k_i: d.k_i,
            dt_s: d.dt_s,
            integral: 0.0,
            mode: IntegratorMode::Disabled,
            integrator_limit,
            prev: None,
            vel: [0.0; 2],
            velocity_filter: 1.0,
            offset_rad: 0.0,
        }
    }

    /// Set the velocity filter by its cut-off (Hz); `None` = raw finite differences.
    pub fn set_velocity_cutoff(&mut self, cutoff_hz: Option<f64>) {
        self.velocity_filter = match cutoff_hz {
            Some(f) if f > 0.0 => 1.0 - (-2.0 * std::f64::consts::PI * f * self.dt_s).exp(),
            _ => 1.0,
        };
    }

    /// The designed gains: `K` (u = −K x, x = [α, φ, α̇, φ̇]) and `k_I`.
    pub fn gains(&self) -> ([f64; 4], f64) {
        (self.k, self.k_i)
    }

    /// Integrator output `k_I ∫` (units of u).
    pub fn integrator_value(&self) -> f64 {
        self.k_i * self.integral
    }

    /// Set the integrator output (warm start), clamped to the limit.
    pub fn set_integrator_value(&mut self, u: f64) {
        let u = u.clamp(-self.integrator_limit, self.integrator_limit);
        self.integral = if self.k_i != 0.0 { u / self.k_i } else { 0.0 };
    }

    /// Reset the integrator to zero.
    pub fn reset_integrator(&mut self) {
        self.integral = 0.0;
    }

    /// Estimated rates (actuator, pendulum) of the offset-corrected angles (rad/s).
    pub fn velocity_estimate(&self) -> [f64; 2] {
        self.vel
    }

    /// Forget the previous sample (velocities restart at zero).
    pub fn reset_estimator(&mut self) {
        self.prev = None;
        self.vel = [0.0; 2];
    }

    /// One control step from measured absolute angles (actuator, pendulum) in rad and the
    /// setpoint (angle, rate); returns u.
    pub fn step(
        &mut self,
        actuator_rad: f64,
        pendulum_rad: f64,
        sp_angle: f64,
        sp_rate: f64,
    ) -> f64 {
        let a = actuator_rad - self.offset_rad;
        let p = pendulum_rad - self.offset_rad;
        if let Some(prev) = self.prev {
            let raw = [(a - prev[0]) / self.dt_s, (p - prev[1]) / self.dt_s];
            for k in 0..2 {
                self.vel[k] += self.velocity_filter * (raw[k] - self.vel[k]);
            }
        }
        self.prev = Some([a, p]);
        let err = [sp_angle - a, -p, sp_rate - self.vel[0], -self.vel[1]];
        let mut u: f64 = (0..4).map(|i| self.k[i] * err[i]).sum();
        if self.mode == IntegratorMode::Enabled {
            self.integral += self.dt_s * (sp_angle - a);
            let lim = self.integrator_limit / self.k_i.abs().max(f64::MIN_POSITIVE);
            self.integral = self.integral.clamp(-lim, lim);
        }
        if self.mode != IntegratorMode::Disabled {
            u += self.k_i * self.integral;
        }
        u
    }
}

/// Both planes of one agent.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentController {
    /// (α, φ) plane.
    pub alpha: PlaneController,
    /// (β, θ) plane.
    pub beta: PlaneController,
}

impl AgentController {
    /// Step both planes from measured `[α, β, φ, θ]` and setpoints `[α_SP, β_SP, α̇_SP, β̇_SP]`;
    /// returns `(u_α, u_β)`.
    pub fn step(&mut self, meas: &[f64; 4], sp: &[f64; 4]) -> [f64; 2] {
        [
            self.alpha.step(meas[0], meas[2], sp[0], sp[2]),
            self.beta.step(meas[1], meas[3], sp[1], sp[3]),
        ]
    }

    /// Set the integrator mode of both planes.
    pub fn set_integrator_mode(&mut self, mode: IntegratorMode) {
        self.alpha.mode = mode;
        self.beta.mode = mode;
    }
}
