//! Delay compensation of one plane (issue 26): predict the plane's state at the moment the
//! command being computed starts to act, from a measurement that is older, with the plane's
//! linear model, the driver's first-order lag and the commands already sent — and let the
//! LQRI act on the prediction (a predictive LQR; the Smith predictor's idea in the form that
//! works for an open-loop unstable plant, because the prediction starts from the measured
//! state every tick instead of running a parallel model).
//!
//! ## Derivation (the paper's notation)
//!
//! A plane is `ẋ = A x + B τ`, `x = [α, φ, α̇, φ̇]` (paper, "Common Dynamics"; [`PlaneModel`]).
//! The coil drivers follow their commands as first-order systems of bandwidth `ω_d` (the
//! system's `driver_bandwidth_hz`); the wrench is linear in the currents at a fixed pose, so
//! the torque that acts, `τ_a`, follows the commanded one, `τ_c`, as `τ̇_a = ω_d (τ_c − τ_a)`.
//! With `z = [x; τ_a]`:
//!
//! ```text
//! ż = A₅ z + B₅ τ_c,   A₅ = [A  B; 0  −ω_d],   B₅ = [0; ω_d]
//! ```
//!
//! and over a time `s` with the command held (zero-order hold), `z(t+s) = Φ(s) z(t) + Γ(s) τ_c`
//! with `[Φ Γ; 0 1] = exp([A₅ B₅; 0 0] s)`.
//!
//! The loop runs at period `h`. Command `u_j`, computed at tick `j` (time `t_j`), acts on the
//! coils during `[t_j + D, t_{j+1} + D)`: `D` is the command delay (the link to the driver,
//! the driver's own transport; a whole number of periods on the simulated rig). At tick `k`
//! the newest frame was captured at `t_k − L` (`L`: the measurement's age, from its capture
//! stamp). The new command starts to act at `t_k + D`; the LQRI should see the state then:
//!
//! ```text
//! x̂(t_k + D) = first four of  Φ(h)ⁿ … [Φ(f) z(t_k − L) + Γ(f) u_{k−n−1}] … + Σ Γ(h) u_{k−j},
//! H = L + D = n h + f,  0 ≤ f < h
//! ```
//!
//! — a partial step `f` under the command that was acting at the capture (`u_{k−n−1}`), then
//! `n` whole periods under `u_{k−n}, …, u_{k−1}`. The actuator part of `z(t_k − L)` is not
//! measured: it is the driver model run over the commands sent ([`Predictor::push`] keeps it
//! at each period's start). Then `u_k = −K x̂ + k_I ∫(α_SP − α) dt`: for the nominal model the
//! closed loop is the delay-free one (the same `K`, designed by [`super::design`]), shifted in
//! time; model errors (the calibration, the delay estimate) enter only through the `n + 1`
//! commands of the horizon, never accumulate.
//!
//! The measured state: the finite-difference velocity `(α_k − α_{k−1}) / Δ` is the rate at
//! the middle of the frame interval, not at the newest frame; the prediction starts there,
//! from `[(α_k + α_{k−1})/2, (φ_k + φ_{k−1})/2, α̇, φ̇]` at `t_k − L − Δ/2` (second-order
//! accurate in `Δ`; the uncompensated controller pairs the newest angle with the half-period
//! old rate). The velocity filter, when one is set, lags further; that lag is not compensated.
//!
//! Invariants: [`Predictor::predict`] and [`Predictor::push`] do not allocate (fixed-size
//! matrices, a fixed ring of [`HISTORY`] periods); the horizon is clamped to what the ring
//! holds ([`Predictor::max_horizon_s`]); a non-finite horizon predicts nothing (the measured
//! state is used as it is).

use crate::plant::linear::PlaneModel;
use nalgebra::{SMatrix, SVector};

/// The delay left to the paper's controller by default (s; `[control] tolerated_delay_ms`):
/// it stands up to 15 ms on the 2×3D study, the Navion agent's up to 8 ms, and lab links
/// measure 4.5–6 ms from capture to command — those runs keep the controller they validated.
pub const DEFAULT_TOLERATED_DELAY_S: f64 = 0.010;
/// The prediction switches on when the smoothed horizon passes the tolerated delay by this,
/// and off when it falls this far below it (s): a delay near the threshold, jittering frame
/// by frame, does not toggle the controller.
pub const TOLERANCE_HYSTERESIS_S: f64 = 0.001;
/// Time constant of the smoothed horizon the switch looks at (s).
pub const HORIZON_SMOOTHING_S: f64 = 0.2;

/// Periods of command history kept: the longest horizon is `HISTORY − 2` periods (310 ms
/// at 200 Hz, 496 ms at 125 Hz).
pub const HISTORY: usize = 64;

type M5 = SMatrix<f64, 5, 5>;
type V5 = SVector<f64, 5>;
type M6 = SMatrix<f64, 6, 6>;

/// `(Φ(s), Γ(s))` of the augmented model: `[Φ Γ; 0 1] = exp([A₅ B₅; 0 0] s)`.
fn zoh(a5: &M5, b5: &V5, s: f64) -> (M5, V5) {
    let mut big = M6::zeros();
    big.fixed_view_mut::<5, 5>(0, 0).copy_from(&(a5 * s));
    big.fixed_view_mut::<5, 1>(0, 5).copy_from(&(b5 * s));
    let e = big.exp();
    (
        e.fixed_view::<5, 5>(0, 0).into_owned(),
        e.fixed_view::<5, 1>(0, 5).into_owned(),
    )
}

/// The state predictor of one plane (see the module header).
#[derive(Clone, Debug, PartialEq)]
pub struct Predictor {
    a5: M5,
    b5: V5,
    /// One period: `Φ(h)`, `Γ(h)`.
    ad5: M5,
    bd5: V5,
    period_s: f64,
    /// `ω_d` (rad/s).
    omega_driver: f64,
    /// Commands `u_j`, newest at `head`.
    u: [f64; HISTORY],
    /// The driver model's output at the start of period `j` (when `u_j` starts to act).
    act: [f64; HISTORY],
    head: usize,
    /// The partial step last computed: `(f, Φ(f), Γ(f))`.
    partial: (f64, M5, V5),
}

impl Predictor {
    /// For a plane's continuous model, the loop period `period_s` and the drivers'
    /// bandwidth (Hz; not finite or ≤ 0: drivers without lag).
    pub fn new(model: &PlaneModel, period_s: f64, driver_bandwidth_hz: f64) -> Predictor {
        let lagged = driver_bandwidth_hz.is_finite() && driver_bandwidth_hz > 0.0;
        let omega = if lagged {
            2.0 * std::f64::consts::PI * driver_bandwidth_hz
        } else {
            f64::INFINITY
        };
        let mut a5 = M5::zeros();
        a5.fixed_view_mut::<4, 4>(0, 0).copy_from(&model.a);
        let mut b5 = V5::zeros();
        if lagged {
            a5.fixed_view_mut::<4, 1>(0, 4).copy_from(&model.b);
            a5[(4, 4)] = -omega;
            b5[4] = omega;
        } else {
            // no lag: the command acts directly (the fifth state stays at zero)
            b5.fixed_rows_mut::<4>(0).copy_from(&model.b);
        }
        let (ad5, bd5) = zoh(&a5, &b5, period_s);
        Predictor {
            a5,
            b5,
            ad5,
            bd5,
            period_s,
            omega_driver: omega,
            u: [0.0; HISTORY],
            act: [0.0; HISTORY],
            head: 0,
            partial: (0.0, M5::identity(), V5::zeros()),
        }
    }

    /// The longest horizon the history covers (s).
    pub fn max_horizon_s(&self) -> f64 {
        (HISTORY - 2) as f64 * self.period_s
    }

    /// Record the command `u` computed this tick (it acts from this tick's `+ D` on).
    pub fn push(&mut self, u: f64) {
        let (u_prev, act_prev) = (self.u[self.head], self.act[self.head]);
        let e = (-self.omega_driver * self.period_s).exp();
        self.head = (self.head + 1) % HISTORY;
        self.u[self.head] = u;
        // the driver model at the start of the new command's period
        self.act[self.head] = e * act_prev + (1.0 - e) * u_prev;
    }

    /// Continue `old`'s history of commands (a new design swapped in: the commands already
    /// sent are the same; same units required — the same paradigm).
    pub fn continue_from(&mut self, old: &Predictor) {
        self.u = old.u;
        self.act = old.act;
        self.head = old.head;
    }

    /// Forget the commands (coils at zero, e.g. a new session).
    pub fn reset(&mut self) {
        self.u = [0.0; HISTORY];
        self.act = [0.0; HISTORY];
    }

    /// `(u_{k−i}, act_{k−i})` for `i ≥ 1` periods back from the command being computed.
    fn back(&self, i: usize) -> (f64, f64) {
        let j = (self.head + HISTORY + 1 - i) % HISTORY;
        (self.u[j], self.act[j])
    }

    /// The plane's state `horizon_s` after `x0` (the measured state), under the commands
    /// pushed so far: `x0` is `horizon_s` older than the moment the next command starts to
    /// act. A horizon that is not finite or not positive returns `x0`.
    pub fn predict(&mut self, x0: [f64; 4], horizon_s: f64) -> [f64; 4] {
        if !(horizon_s.is_finite() && horizon_s > 0.0) {
            return x0;
        }
        let h = self.horizon_clamped(horizon_s);
        let n = ((h / self.period_s) + 1e-9).floor();
        let f = (h - n * self.period_s).max(0.0);
        let n = n as usize;
        if (f - self.partial.0).abs() > 1e-6 {
            let (pf, gf) = zoh(&self.a5, &self.b5, f);
            self.partial = (f, pf, gf);
        }
        // the command acting at the capture, and the driver model then
        let (u0, act0) = self.back(n + 1);
        let into = self.period_s - f;
        let e = (-self.omega_driver * into).exp();
        let act_capture = if self.omega_driver.is_finite() {
            e * act0 + (1.0 - e) * u0
        } else {
            0.0
        };
        let mut z = V5::new(x0[0], x0[1], x0[2], x0[3], act_capture);
        z = self.partial.1 * z + self.partial.2 * u0;
        for i in (1..=n).rev() {
            z = self.ad5 * z + self.bd5 * self.back(i).0;
        }
        [z[0], z[1], z[2], z[3]]
    }

    fn horizon_clamped(&self, horizon_s: f64) -> f64 {
        horizon_s.min(self.max_horizon_s())
    }
}

/// How the controller compensates the loop's delay (setup `[control]`: `predictor`,
/// `delay_ms`, `command_delay_ms`; the study's `control.*` keys; applied by
/// `runtime::controller`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayCompensation {
    /// Predict the state at the moment the command acts (default on).
    pub predictor: bool,
    /// A fixed horizon (s) replacing the measured age plus the command delay.
    pub fixed_s: Option<f64>,
    /// The command delay (s) added to the measured age; `None`: the backend's (the simulated
    /// rig's driver delay), else 0.
    pub command_delay_s: Option<f64>,
    /// The horizon used is the estimate × (1 + this): a deliberately wrong estimate, for
    /// robustness studies (0 in a normal run).
    pub estimate_error: f64,
    /// The delay the paper's controller is left to absorb (s): while the smoothed horizon is
    /// up to this (with [`TOLERANCE_HYSTERESIS_S`]), nothing is predicted (the gains act on the
    /// measured state, exactly as without a predictor); over it, the frame's horizon is
    /// predicted in full. Measured: predicting small delays can cost more (measurement noise
    /// through the prediction: the Navion agent at 5 ms, +52 % p98 current) than it gains.
    pub tolerated_s: f64,
    /// Cancel the agents' mutual dipole–dipole torques at the predicted poses (torque
    /// paradigm, two or more agents), when predicting (over the tolerated delay).
    pub interaction: bool,
}

impl Default for DelayCompensation {
    fn default() -> Self {
        DelayCompensation {
            predictor: true,
            fixed_s: None,
            command_delay_s: None,
            estimate_error: 0.0,
            tolerated_s: DEFAULT_TOLERATED_DELAY_S,
            interaction: true,
        }
    }
}

impl DelayCompensation {
    /// No prediction (the paper's controller).
    pub fn off() -> DelayCompensation {
        DelayCompensation {
            predictor: false,
            interaction: false,
            ..DelayCompensation::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::linear::discretize_zoh;
    use nalgebra::{Matrix4, Vector4};

    /// An unstable plane (an inverted pendulum's numbers, the 2×3D agent's magnitude).
    fn model() -> PlaneModel {
        PlaneModel {
            a: Matrix4::new(
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 99.8, -34.7, 0.0, 0.0, -82.0, 64.8, 0.0,
                0.0,
            ),
            b: Vector4::new(0.0, 0.0, 4783.7, -3933.3),
        }
    }

    /// The true plane with its drivers, integrated finely: the state `steps·dt` on, with the
    /// command `u(t)` (a function of time) through a first-order lag of `bw` Hz.
    fn truth(
        x0: [f64; 4],
        act0: f64,
        t0: f64,
        t1: f64,
        bw: f64,
        u: impl Fn(f64) -> f64,
    ) -> [f64; 4] {
        let m = model();
        let dt = 1e-6;
        let mut x = Vector4::from(x0);
        let mut act = act0;
        let w = 2.0 * std::f64::consts::PI * bw;
        let mut t = t0;
        while t < t1 - 0.5 * dt {
            let c = u(t + 0.5 * dt);
            let dx = m.a * x + m.b * act;
            act += dt * w * (c - act);
            x += dt * dx;
            t += dt;
        }
        [x[0], x[1], x[2], x[3]]
    }

    #[test]
    fn the_prediction_is_the_plane_driven_by_the_commands_already_sent() {
        // commands u_j on [t_j + D, t_{j+1} + D), t_j = j h; D = 2 periods, L = 7.3 ms
        let (h, bw) = (0.005, 26.4);
        let (d, l) = (2.0 * h, 0.0073);
        let cmd = |j: i64| 1e-4 * ((j as f64) * 0.7).sin();
        let mut p = Predictor::new(&model(), h, bw);
        let k: i64 = 20;
        for j in 0..k {
            p.push(cmd(j));
        }
        // the command acting at time t: u_j with j = floor((t − D)/h), zero before 0
        let acting = |t: f64| {
            let j = ((t - d) / h).floor() as i64;
            if j < 0 {
                0.0
            } else {
                cmd(j)
            }
        };
        let t_k = k as f64 * h;
        let x_capture = [0.01, -0.004, 0.2, -0.1];
        // the driver's state at the capture: run the truth of the actuator alone from 0
        let mut act = 0.0;
        let w = 2.0 * std::f64::consts::PI * bw;
        let mut t = 0.0;
        while t < t_k - l - 0.5e-6 {
            act += 1e-6 * w * (acting(t + 0.5e-6) - act);
            t += 1e-6;
        }
        let want = truth(x_capture, act, t_k - l, t_k + d, bw, acting);
        let got = p.predict(x_capture, l + d);
        for i in 0..4 {
            let scale = want[i].abs().max(1e-3);
            assert!(
                (got[i] - want[i]).abs() < 2e-4 * scale,
                "state {i}: predicted {} vs {} (integrated)",
                got[i],
                want[i]
            );
        }
    }

    #[test]
    fn a_whole_period_without_lag_is_one_zoh_step() {
        let h = 0.005;
        let mut p = Predictor::new(&model(), h, f64::INFINITY);
        p.push(2e-4);
        let x0 = [0.01, 0.0, 0.0, 0.1];
        let got = p.predict(x0, h);
        let (ad, bd) = discretize_zoh(&model(), h);
        let want = ad * Vector4::from(x0) + bd * 2e-4;
        for i in 0..4 {
            assert!(
                (got[i] - want[i]).abs() < 1e-12 * want[i].abs().max(1.0),
                "{i}"
            );
        }
        // no horizon, no prediction
        assert_eq!(p.predict(x0, 0.0), x0);
        assert_eq!(p.predict(x0, f64::NAN), x0);
    }
}
