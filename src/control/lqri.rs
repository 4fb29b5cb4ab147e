//! The LQRI controller of one agent (paper eq. control policy and integrator): decoupled
//! planes (α, φ) and (β, θ), `u = K (x_SP − x) + k_I ∫(α_SP − α) dt` with the setpoint map
//! `Ψ(α_SP) = [α_SP, 0, α̇_SP, 0]`, integrator on the actuator angle only, finite-difference
//! velocities (optional first-order filter), gravity-offset correction of measured angles
//! (notes §10: the per-plane offset is subtracted from actuator and pendulum angle).
//!
//! Velocities are differences between motion-capture *frames*, divided by the time between
//! their capture stamps ([`sample_interval_s`]): a tick that sees no new frame (the frame
//! arrived late) holds the estimate instead of reading zero, and the tick after it does
//! not read twice the rate. With one frame per tick (the simulated rig) the divisor is
//! exactly the loop period, as before.
//!
//! Delay compensation ([`super::predictor`]): with a predictor set, the state the gains act
//! on is the plane predicted `horizon_s` ahead — from the middle of the newest frame
//! interval (where the finite-difference rate belongs) to the moment the command starts to
//! act — under the commands already sent; without one, the newest angles and rates as
//! measured (the paper's controller).
//!
//! A feed-forward ([`PlaneController::feedforward`], units of u: what `emns/ilc` learns) is
//! added to the feedback output; it is part of the command the predictor's history holds.
//!
//! `step` does not allocate. Outputs: torque paradigm `(u_α, u_β)` = torques about the
//! α and β axes (N·m), i.e. `τ_B = (τx, τy) = (u_β, u_α)`; field paradigm: field angles (rad).

use super::design::PlaneDesign;
use super::predictor::Predictor;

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

/// The time between two frames whose capture stamps are `gap_s` apart, for a loop of period
/// `period_s`: a whole number of periods when the gap is within a quarter period of one (the
/// stamps of a fixed-rate motion capture jitter; one frame per tick gives exactly
/// `period_s`), else the gap itself (a capture rate that is not the loop's) but never less
/// than half a period (stamps bunched by a sender that stalled would otherwise turn a small
/// step into a huge rate).
pub fn sample_interval_s(gap_s: f64, period_s: f64) -> f64 {
    let n = (gap_s / period_s).round();
    if n >= 1.0 && (gap_s - n * period_s).abs() <= 0.25 * period_s {
        n * period_s
    } else {
        gap_s.max(0.5 * period_s)
    }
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
    /// Previous frame: offset-corrected (actuator, pendulum) angles and its capture stamp (s).
    prev: Option<([f64; 2], f64)>,
    vel: [f64; 2],
    /// First-order velocity filter coefficient in (0, 1]; 1 = raw finite differences.
    pub velocity_filter: f64,
    /// Gravity-offset correction subtracted from both angles of the plane (rad).
    pub offset_rad: f64,
    /// Delay compensation; `None`: the gains act on the measured state.
    pub predictor: Option<Predictor>,
    /// The middle of the newest frame interval: offset-corrected angles there and how long
    /// before the newest frame's capture it lies (s).
    mid: ([f64; 2], f64),
    /// The state `[α, φ, α̇, φ̇]` the gains acted on at the last step (offset-corrected;
    /// the prediction when there is a predictor).
    acted: [f64; 4],
    /// Added to the feedback output at every step (units of u; 0 unless a learned
    /// feed-forward is in force).
    pub feedforward: f64,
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
            predictor: None,
            mid: ([0.0; 2], 0.0),
            acted: [0.0; 4],
            feedforward: 0.0,
        }
    }

    /// The state `[α, φ, α̇, φ̇]` the gains acted on at the last step (rad, rad/s; offset
    /// corrected; with a predictor, the prediction).
    pub fn acted_state(&self) -> [f64; 4] {
        self.acted
    }

    /// Compensate a loop delay: predict with the design's model through drivers of
    /// `driver_bandwidth_hz` (see [`super::predictor`]).
    pub fn enable_predictor(&mut self, d: &PlaneDesign, driver_bandwidth_hz: f64) {
        self.predictor = Some(Predictor::new(&d.model, d.dt_s, driver_bandwidth_hz));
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

    /// One control step from measured absolute angles (actuator, pendulum) in rad, captured
    /// at `capture_s` (s, the motion capture's clock: only differences matter), and the
    /// setpoint (angle, rate); returns u. A frame not newer than the previous one leaves the
    /// velocity estimate as it was. `horizon_s`: how long after the capture the command
    /// starts to act (used only with a predictor; not finite: no prediction).
    pub fn step(
        &mut self,
        actuator_rad: f64,
        pendulum_rad: f64,
        capture_s: f64,
        sp_angle: f64,
        sp_rate: f64,
        horizon_s: f64,
    ) -> f64 {
        let a = actuator_rad - self.offset_rad;
        let p = pendulum_rad - self.offset_rad;
        match self.prev {
            None => {
                self.prev = Some(([a, p], capture_s));
                self.mid = ([a, p], 0.0);
            }
            Some((prev, prev_capture_s)) => {
                let gap_s = capture_s - prev_capture_s;
                // an unknown stamp counts as one period (the behaviour before stamps)
                let dt = if gap_s.is_finite() {
                    (gap_s > 0.0).then(|| sample_interval_s(gap_s, self.dt_s))
                } else {
                    Some(self.dt_s)
                };
                if let Some(dt) = dt {
                    let raw = [(a - prev[0]) / dt, (p - prev[1]) / dt];
                    for k in 0..2 {
                        self.vel[k] += self.velocity_filter * (raw[k] - self.vel[k]);
                    }
                    self.mid = ([0.5 * (a + prev[0]), 0.5 * (p + prev[1])], 0.5 * dt);
                    self.prev = Some(([a, p], capture_s));
                }
            }
        }
        let x = match &mut self.predictor {
            Some(pr) if horizon_s.is_finite() => {
                // the frame interval's middle, `mid.1` before the newest capture (a
                // filtered rate belongs further back: not compensated)
                let (m, back_s) = self.mid;
                pr.predict([m[0], m[1], self.vel[0], self.vel[1]], horizon_s + back_s)
            }
            _ => [a, p, self.vel[0], self.vel[1]],
        };
        self.acted = x;
        let err = [sp_angle - x[0], -x[1], sp_rate - x[2], -x[3]];
        let mut u: f64 = (0..4).map(|i| self.k[i] * err[i]).sum();
        if self.mode == IntegratorMode::Enabled {
            self.integral += self.dt_s * (sp_angle - a);
            let lim = self.integrator_limit / self.k_i.abs().max(f64::MIN_POSITIVE);
            self.integral = self.integral.clamp(-lim, lim);
        }
        if self.mode != IntegratorMode::Disabled {
            u += self.k_i * self.integral;
        }
        u += self.feedforward;
        if let Some(pr) = &mut self.predictor {
            pr.push(u);
        }
        u
    }

    /// A new design replacing `old` (same paradigm): the predictor keeps the commands
    /// already sent.
    pub fn continue_from(&mut self, old: &PlaneController) {
        if let (Some(new), Some(old)) = (&mut self.predictor, &old.predictor) {
            new.continue_from(old);
        }
    }

    /// A tick without a control step (the last command held, a stale measurement): the
    /// predictor's history advances with the command that stays on.
    pub fn hold(&mut self, u: f64) {
        if let Some(pr) = &mut self.predictor {
            pr.push(u);
        }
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
    /// `capture_s` is the frame's capture stamp, `horizon_s` the time from it to the moment
    /// the command acts (see [`PlaneController::step`]).
    pub fn step(
        &mut self,
        meas: &[f64; 4],
        capture_s: f64,
        sp: &[f64; 4],
        horizon_s: f64,
    ) -> [f64; 2] {
        [
            self.alpha
                .step(meas[0], meas[2], capture_s, sp[0], sp[2], horizon_s),
            self.beta
                .step(meas[1], meas[3], capture_s, sp[1], sp[3], horizon_s),
        ]
    }

    /// A tick without a control step: the commands `u` stay on (see [`PlaneController::hold`]).
    pub fn hold(&mut self, u: [f64; 2]) {
        self.alpha.hold(u[0]);
        self.beta.hold(u[1]);
    }

    /// Set the integrator mode of both planes.
    pub fn set_integrator_mode(&mut self, mode: IntegratorMode) {
        self.alpha.mode = mode;
        self.beta.mode = mode;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(dt_s: f64) -> PlaneController {
        PlaneController {
            k: [0.0, 0.0, 0.0, 1.0],
            k_i: 0.0,
            dt_s,
            integral: 0.0,
            mode: IntegratorMode::Disabled,
            integrator_limit: 1.0,
            prev: None,
            vel: [0.0; 2],
            velocity_filter: 1.0,
            offset_rad: 0.0,
            predictor: None,
            mid: ([0.0; 2], 0.0),
            acted: [0.0; 4],
            feedforward: 0.0,
        }
    }

    #[test]
    fn the_sample_interval_snaps_to_whole_periods_only_near_them() {
        assert_eq!(sample_interval_s(0.005 + 1e-12, 0.005), 0.005);
        assert_eq!(sample_interval_s(0.0101, 0.005), 0.010);
        assert_eq!(sample_interval_s(0.0061, 0.005), 0.005);
        // a 300 Hz capture under a 200 Hz loop: the true gaps
        assert_eq!(sample_interval_s(0.00333, 0.005), 0.00333);
        assert_eq!(sample_interval_s(0.00667, 0.005), 0.00667);
        // bunched stamps: at most a 2× overestimate
        assert_eq!(sample_interval_s(1e-5, 0.005), 0.0025);
    }

    #[test]
    fn a_late_frame_neither_zeroes_nor_doubles_the_velocity_estimate() {
        // the pendulum turns at 0.2 rad/s, frames every 5 ms; the loop sees frames
        // 0, 1, 1 (frame 2 late), 3, 4, 6 (frame 5 missed)
        let mut c = plane(0.005);
        let rate = 0.2;
        for frame in [0u32, 1, 1, 3, 4, 6] {
            let t = f64::from(frame) * 0.005;
            c.step(0.0, rate * t, t, 0.0, 0.0, f64::NAN);
            if frame > 0 {
                let v = c.velocity_estimate()[1];
                assert!((v - rate).abs() < 1e-9, "frame {frame}: {v} rad/s");
            }
        }
    }

    #[test]
    fn one_frame_per_tick_divides_by_exactly_the_period() {
        let mut c = plane(0.005);
        c.step(0.0, 0.0, 0.0, 0.0, 0.0, f64::NAN);
        c.step(0.0, 1e-3, 0.005 * 3.0 - 0.005 * 2.0, 0.0, 0.0, f64::NAN);
        assert_eq!(c.velocity_estimate()[1], 1e-3 / 0.005);
    }
}
