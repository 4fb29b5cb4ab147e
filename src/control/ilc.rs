//! Iterative learning control of a repeated trajectory (issue 26, `emns/ilc`): a learned
//! feed-forward per plane, updated between trials from the recorded tracking error by the
//! lifted, norm-optimal law — computed here on the script thread, never in the tick (the tick
//! only looks the learned value up, [`super::lqri::PlaneController::feedforward`]).
//!
//! ## The lifted model (the paper's notation)
//!
//! A trial is one period of a schedule of `N` ticks, and trials follow each other without a
//! pause: the agents keep balancing under the LQRI (`u = K (x_SP − x̂) + k_I ∫(α_SP − α) dt`),
//! and the learned feed-forward `f` is added to its output, `u_k = u_LQRI,k + f_k`. For the
//! linear plane ([`crate::plant::linear`]) in closed loop, the measured actuator angle is
//! `y = y_SP + G f` with `G` the response of `y` to `f` — the error `e = α_SP − y` of the next
//! trial is `e_{j+1} = e_j − G (f_{j+1} − f_j)` whatever the part of `e` the feed-forward did
//! not cause (the reference, gravity, the calibration's error at this pose).
//!
//! `G` is built from the closed loop as it runs, [`PlaneLoop`]: the plane `ẋ = A x + B τ_a`,
//! the drivers' first-order lag `τ̇_a = ω_d (u − τ_a)` (ZOH over a period, as in
//! [`super::predictor`]), the measurement `d` ticks old (the frame's age plus the command
//! delay, rounded to ticks; 0 when the predictor compensates it), the finite-difference
//! rates and their filter, and the integrator when it is enabled. Its impulse response
//! `g_k` (`y_k` for `f = δ_0`) decays (the loop is stable); because trials follow each other,
//! the lifted matrix is the *periodic* one — `G[i][j] = Σ_m g[(i − j) mod N + m N]`, the
//! response in periodic steady state — not the lower-triangular one of a trial from rest.
//!
//! ## The update
//!
//! Norm-optimal ILC (Amann, Owens & Rogers 1996): the next feed-forward minimises
//! `‖e_{j+1}‖² + w ‖f_{j+1} − f_j‖²` on the model, which gives
//!
//! ```text
//! f_{j+1} = Q (f_j + γ L e_j),   L = (GᵀG + w I)⁻¹ Gᵀ,   w = ρ σ_max(G)²
//! ```
//!
//! with the learning gain `γ` (1: the full norm-optimal step), the robustness weight `ρ`
//! (dimensionless: frequencies where the loop's gain is below `√ρ σ_max` are learned slowly —
//! the model is least trusted there) and the Q-filter `Q`, a zero-phase low-pass of cut-off
//! `f_Q` (the magnitude of a 2nd-order Butterworth applied forward and backward, periodic:
//! `q(f) = 1 / (1 + (f/f_Q)⁴)`), which keeps what the model cannot predict — noise, high
//! frequencies — out of the feed-forward. On the model the error contracts every trial by
//! `1 − γ σ²/(σ² + w) ∈ [1 − γ, 1)` per singular direction (monotone for `0 < γ < 2`); the
//! real loop differs by the calibration's gain error and the delay's rounding, which the Q-filter
//! and `ρ` cover. Both matrices are dense `N × N` (nalgebra; `L` by a Cholesky solve); `N` is
//! at most [`MAX_TICKS`] (a 20-s period at 200 Hz).

use super::design::PlaneDesign;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// The longest trial a learner accepts (ticks): the update's matrices are `N × N`.
pub const MAX_TICKS: usize = 4000;

/// The closed loop of one plane as the runtime runs it, for the lifted model.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneLoop {
    /// The plane's design (model, `K`, `k_I`, period).
    pub design: PlaneDesign,
    /// The coil drivers' bandwidth (Hz; not finite or ≤ 0: no lag).
    pub driver_bandwidth_hz: f64,
    /// How old the state the gains act on is (s: frame age + command delay; 0 when the
    /// predictor compensates it).
    pub delay_s: f64,
    /// The velocity filter coefficient in (0, 1] (1: raw finite differences).
    pub velocity_filter: f64,
    /// The integrator is enabled (it integrates the error during the trials).
    pub integrator: bool,
}

/// Why a learner cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IlcError {
    /// A parameter out of range (message names it and the fix).
    #[error("{0}")]
    Invalid(String),
    /// The closed loop the model describes does not settle.
    #[error("the closed loop with the measurement {:.1} ms old does not settle (impulse response still {tail:.2e} of its peak after {seconds:.0} s) — reduce the delay or turn delay compensation on (rig.control(#{{ delay_compensation: true }}))", 1e3 * delay_s)]
    Unsettled {
        /// The delay modelled (s).
        delay_s: f64,
        /// The tail's size relative to the peak.
        tail: f64,
        /// How long was simulated (s).
        seconds: f64,
    },
    /// The norm-optimal system could not be factored.
    #[error(
        "the norm-optimal update's matrix is not positive definite (robustness weight too small?)"
    )]
    Singular,
}

impl PlaneLoop {
    /// The response `g_k` of the measured actuator angle to a feed-forward impulse of one
    /// unit at tick 0, for `ticks` ticks. The measurement `L = n h + f` old is the state at
    /// `t_k − L`, exactly under the held commands: `Φ(h − f) z_{k−n−1} + Γ(h − f) u_{k−n−1}`.
    pub fn impulse_response(&self, ticks: usize) -> Vec<f64> {
        let d = &self.design;
        let h = d.dt_s;
        let (phi, gam) = zoh_with_driver(d, self.driver_bandwidth_hz, h);
        let delay = self.delay_s.max(0.0);
        let n_whole = (delay / h + 1e-9).floor() as usize;
        let frac = (delay - n_whole as f64 * h).max(0.0);
        let exact = frac <= 1e-9 * h;
        let (phi_part, gam_part) = zoh_with_driver(d, self.driver_bandwidth_hz, h - frac);
        // the state at each tick's start and the command then, newest last
        let depth = n_whole + 2;
        let mut past: Vec<(SVector<f64, 5>, f64)> = vec![(SVector::zeros(), 0.0); depth];
        let mut z = SVector::<f64, 5>::zeros();
        let mut prev_y: Option<[f64; 2]> = None;
        let mut vel = [0.0f64; 2];
        let mut integral = 0.0;
        let mut out = Vec::with_capacity(ticks);
        for k in 0..ticks {
            past.rotate_left(1);
            past[depth - 1] = (z, 0.0);
            let seen = if exact {
                past[depth - 1 - n_whole].0
            } else {
                let (zo, uo) = past[depth - 2 - n_whole];
                phi_part * zo + gam_part * uo
            };
            let y = [seen[0], seen[1]];
            let yp = prev_y.unwrap_or(y);
            for i in 0..2 {
                let raw = (y[i] - yp[i]) / h;
                vel[i] += self.velocity_filter * (raw - vel[i]);
            }
            prev_y = Some(y);
            out.push(y[0]);
            let x = [y[0], y[1], vel[0], vel[1]];
            let mut u: f64 = -(0..4).map(|i| d.k[i] * x[i]).sum::<f64>();
            if self.integrator {
                integral += h * (-y[0]);
                u += d.k_i * integral;
            }
            if k == 0 {
                u += 1.0;
            }
            past[depth - 1].1 = u;
            z = phi * z + gam * u;
        }
        out
    }

    /// The periodic lifted matrix of a trial of `n` ticks (see the module header), from an
    /// impulse response long enough to settle.
    pub fn lifted(&self, n: usize) -> Result<DMatrix<f64>, IlcError> {
        let h = self.design.dt_s;
        // long enough for the slowest loop (the integrator's time constant is seconds)
        let periods = ((60.0 / h) / n as f64).ceil().max(4.0) as usize;
        let g = self.impulse_response(periods * n);
        let peak = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tail = g[g.len() - n..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
            / peak.max(f64::MIN_POSITIVE);
        if tail.is_nan() || tail >= 1e-6 {
            return Err(IlcError::Unsettled {
                delay_s: self.delay_s,
                tail,
                seconds: g.len() as f64 * h,
            });
        }
        // the periodic kernel: c[m] = Σ_p g[m + p n]
        let mut c = vec![0.0; n];
        for (i, v) in g.iter().enumerate() {
            c[i % n] += v;
        }
        Ok(DMatrix::from_fn(n, n, |i, j| c[(i + n - j) % n]))
    }
}

/// `(Φ(h), Γ(h))` over a time `h` of the plane with the drivers' lag (`[x; τ_a]`); without a
/// lag the actuator state follows the command at once.
fn zoh_with_driver(
    d: &PlaneDesign,
    bandwidth_hz: f64,
    h: f64,
) -> (SMatrix<f64, 5, 5>, SVector<f64, 5>) {
    if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
        let (ad, bd) = crate::plant::linear::discretize_zoh(&d.model, h);
        let mut phi = SMatrix::<f64, 5, 5>::zeros();
        phi.fixed_view_mut::<4, 4>(0, 0).copy_from(&ad);
        let mut gam = SVector::<f64, 5>::zeros();
        gam.fixed_rows_mut::<4>(0).copy_from(&bd);
        return (phi, gam);
    }
    let w = 2.0 * std::f64::consts::PI * bandwidth_hz;
    let mut big = SMatrix::<f64, 6, 6>::zeros();
    big.fixed_view_mut::<4, 4>(0, 0).copy_from(&(d.model.a * h));
    big.fixed_view_mut::<4, 1>(0, 4).copy_from(&(d.model.b * h));
    big[(4, 4)] = -w * h;
    big[(4, 5)] = w * h;
    let e = big.exp();
    (
        e.fixed_view::<5, 5>(0, 0).into_owned(),
        e.fixed_view::<5, 1>(0, 5).into_owned(),
    )
}

/// The learner's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IlcParams {
    /// Learning gain `γ` in (0, 2).
    pub gain: f64,
    /// Robustness weight `ρ` ≥ 0 (relative to `σ_max(G)²`).
    pub robustness: f64,
    /// Q-filter cut-off (Hz); not finite: no Q-filter.
    pub q_cutoff_hz: f64,
}

impl Default for IlcParams {
    fn default() -> IlcParams {
        IlcParams {
            gain: 1.0,
            robustness: 1e-3,
            q_cutoff_hz: 5.0,
        }
    }
}

/// The norm-optimal update of one plane (both planes of an agent share it: the same model).
#[derive(Clone, Debug)]
pub struct NormOptimal {
    /// `Q`.
    q: DMatrix<f64>,
    /// `γ Q L`.
    qgl: DMatrix<f64>,
    /// `σ_max(G)` (rad per unit of u).
    sigma_max: f64,
}

impl NormOptimal {
    /// The update for a trial of `n` ticks of `plane`.
    pub fn new(plane: &PlaneLoop, n: usize, p: IlcParams) -> Result<NormOptimal, IlcError> {
        if !(2..=MAX_TICKS).contains(&n) {
            return Err(IlcError::Invalid(format!(
                "a trial of {n} ticks: give a period of 2 to {MAX_TICKS} ticks ({:.1} s at this rate)",
                MAX_TICKS as f64 * plane.design.dt_s
            )));
        }
        if !(p.gain > 0.0 && p.gain < 2.0) {
            return Err(IlcError::Invalid(format!(
                "gain = {}: the learning gain must be in (0, 2) (1 = the full norm-optimal step; 0.5 is cautious)",
                p.gain
            )));
        }
        if !(p.robustness.is_finite() && p.robustness >= 0.0) {
            return Err(IlcError::Invalid(format!(
                "robustness = {}: give a weight ≥ 0 (relative to the loop's largest gain squared; e.g. 1e-3)",
                p.robustness
            )));
        }
        if p.q_cutoff_hz.is_finite() && p.q_cutoff_hz <= 0.0 {
            return Err(IlcError::Invalid(format!(
                "q_cutoff_hz = {}: give a positive cut-off in Hz (or none for no Q-filter)",
                p.q_cutoff_hz
            )));
        }
        let g = plane.lifted(n)?;
        let gtg = g.transpose() * &g;
        let sigma_max = largest_eigenvalue(&gtg).sqrt();
        let w = (p.robustness * sigma_max * sigma_max).max(1e-12 * sigma_max * sigma_max);
        let mut a = gtg;
        for i in 0..n {
            a[(i, i)] += w;
        }
        let chol = a.cholesky().ok_or(IlcError::Singular)?;
        let l = chol.solve(&g.transpose());
        let q = q_filter(n, plane.design.dt_s, p.q_cutoff_hz);
        let qgl = &q * l * p.gain;
        Ok(NormOptimal { q, qgl, sigma_max })
    }

    /// The next feed-forward from the one in force and the trial's error `α_SP − α`.
    pub fn update(&self, feedforward: &[f64], error: &[f64]) -> Vec<f64> {
        let f = DVector::from_column_slice(feedforward);
        let e = DVector::from_column_slice(error);
        (&self.q * f + &self.qgl * e).as_slice().to_vec()
    }

    /// The model's largest gain `σ_max(G)` (rad per unit of u).
    pub fn sigma_max(&self) -> f64 {
        self.sigma_max
    }
}

/// The largest eigenvalue of a symmetric positive semi-definite matrix (power iteration).
fn largest_eigenvalue(m: &DMatrix<f64>) -> f64 {
    let n = m.nrows();
    let mut v = DVector::from_fn(n, |i, _| 1.0 + (i % 7) as f64 * 0.1);
    let mut lambda = 0.0;
    for _ in 0..200 {
        let w = m * &v;
        let norm = w.norm();
        if norm == 0.0 {
            return 0.0;
        }
        let next = v.dot(&w) / v.dot(&v);
        v = w / norm;
        if (next - lambda).abs() <= 1e-10 * next.abs() {
            return next;
        }
        lambda = next;
    }
    lambda
}

/// The periodic zero-phase low-pass `q(f) = 1 / (1 + (f/f_Q)⁴)` over `n` samples of period
/// `dt_s`, as a circulant matrix; not finite `f_Q`: the identity.
pub fn q_filter(n: usize, dt_s: f64, cutoff_hz: f64) -> DMatrix<f64> {
    if !cutoff_hz.is_finite() {
        return DMatrix::identity(n, n);
    }
    let df = 1.0 / (n as f64 * dt_s);
    let gains: Vec<f64> = (0..n)
        .map(|k| {
            let f = k.min(n - k) as f64 * df;
            1.0 / (1.0 + (f / cutoff_hz).powi(4))
        })
        .collect();
    // kernel c[m] = (1/n) Σ_k q_k cos(2π k m / n) (q real and even: a real, symmetric kernel)
    let c: Vec<f64> = (0..n)
        .map(|m| {
            gains
                .iter()
                .enumerate()
                .map(|(k, q)| q * (std::f64::consts::TAU * ((k * m) % n) as f64 / n as f64).cos())
                .sum::<f64>()
                / n as f64
        })
        .collect();
    DMatrix::from_fn(n, n, |i, j| c[(i + n - j) % n])
}

/// RMS of a trial's error (its unit).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The prefix of a trial's run-log line.
pub const PREFIX: &str = "ilc trial:";

/// One trial as recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialPoint {
    /// The agent's name.
    pub agent: String,
    /// The feed-forward's version (as `agent.set_feedforward` numbered it).
    pub version: u64,
    /// RMS of `α_SP − α` and `β_SP − β` over the trial (rad).
    pub rms_rad: [f64; 2],
}

/// The run-log line of a trial (machine-readable after [`PREFIX`], readable as it is).
pub fn trial_line(p: &TrialPoint) -> String {
    format!(
        "{PREFIX} agent={} feedforward={} rms_alpha_deg={:.6} rms_beta_deg={:.6}",
        p.agent,
        p.version,
        p.rms_rad[0].to_degrees(),
        p.rms_rad[1].to_degrees()
    )
}

/// A trial from a run-log line, if it is one.
pub fn parse_trial_line(text: &str) -> Option<TrialPoint> {
    let rest = text.strip_prefix(PREFIX)?;
    let mut agent = None;
    let mut version = None;
    let mut rms = [None, None];
    for kv in rest.split_whitespace() {
        let (k, v) = kv.split_once('=')?;
        match k {
            "agent" => agent = Some(v.to_string()),
            "feedforward" => version = v.parse().ok(),
            "rms_alpha_deg" => rms[0] = v.parse::<f64>().ok().map(f64::to_radians),
            "rms_beta_deg" => rms[1] = v.parse::<f64>().ok().map(f64::to_radians),
            _ => {}
        }
    }
    Some(TrialPoint {
        agent: agent?,
        version: version?,
        rms_rad: [rms[0]?, rms[1]?],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::{default_weights, design_plane};
    use crate::plant::agent::Agent;
    use crate::plant::linear::ModelInput;

    fn plane(delay_ticks: usize, integrator: bool) -> PlaneLoop {
        plane_s(delay_ticks as f64 * 0.005, integrator)
    }

    fn plane_s(delay_s: f64, integrator: bool) -> PlaneLoop {
        let agent = Agent::load(&crate::bundled::path(
            "calibrations/agents/octomag_pendulum.toml",
        ))
        .expect("bundled agent");
        let w = default_weights(&agent, ModelInput::Torque);
        let design = design_plane(&agent, ModelInput::Torque, 9.81, 200.0, &w).expect("design");
        PlaneLoop {
            design,
            driver_bandwidth_hz: 40.0,
            delay_s,
            velocity_filter: 1.0,
            integrator,
        }
    }

    /// A direct simulation of the loop under a periodic feed-forward, run until periodic.
    fn periodic_response(p: &PlaneLoop, f: &[f64]) -> Vec<f64> {
        let n = f.len();
        let g = p.impulse_response(400 * n);
        // superposition of the impulses of 400 periods of f: the last period is periodic
        (0..n)
            .map(|i| {
                let t = 399 * n + i;
                (0..=t).map(|s| g[t - s] * f[s % n]).sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn the_lifted_matrix_is_the_loops_periodic_response() {
        for (delay, integ) in [(1, true), (0, false), (2, true)] {
            let p = plane(delay, integ);
            let n = 100;
            let g = p.lifted(n).expect("settles");
            let f: Vec<f64> = (0..n)
                .map(|i| 1e-4 * (std::f64::consts::TAU * i as f64 / n as f64).sin())
                .collect();
            let direct = periodic_response(&p, &f);
            let lifted = &g * DVector::from_column_slice(&f);
            let scale = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!(
                    (direct[i] - lifted[i]).abs() < 1e-9 * scale,
                    "delay {delay}, tick {i}: {} vs {}",
                    direct[i],
                    lifted[i]
                );
            }
        }
    }

    #[test]
    fn the_impulse_response_is_causal_and_delayed() {
        let p = plane(2, true);
        let g = p.impulse_response(10);
        // the impulse acts during tick 0 → the state moves at tick 1, seen 2 ticks later
        assert_eq!(g[0], 0.0);
        assert_eq!(g[1], 0.0);
        assert_eq!(g[2], 0.0);
        assert!(g[3] > 0.0, "a positive torque on α tilts α positive: {g:?}");
    }

    #[test]
    fn a_fractional_delay_lies_between_the_whole_ones() {
        // the response seen 7.5 ms late lies between the 5-ms and the 10-ms ones (and is
        // exactly theirs at the ends)
        let g5 = plane_s(0.005, false).impulse_response(40);
        let g10 = plane_s(0.010, false).impulse_response(40);
        let g5b = plane_s(0.005 + 1e-13, false).impulse_response(40);
        let g75 = plane_s(0.0075, false).impulse_response(5);
        for k in 0..40 {
            assert!(
                (g5[k] - g5b[k]).abs() <= 1e-9 * g5[k].abs().max(1e-12),
                "tick {k}"
            );
        }
        for k in 0..5 {
            let (a, b) = (g5[k].min(g10[k]), g5[k].max(g10[k]));
            assert!(
                g75[k] >= a - 1e-15 && g75[k] <= b + 1e-15,
                "tick {k}: {a} {} {b}",
                g75[k]
            );
        }
        assert!(
            g75[2] > 0.0 && g10[2] == 0.0,
            "7.5 ms: the impulse is seen at tick 2"
        );
    }

    #[test]
    fn on_the_model_one_full_step_removes_the_error_the_filter_passes() {
        let p = plane(1, true);
        let n = 200;
        let params = IlcParams {
            gain: 1.0,
            robustness: 1e-9,
            q_cutoff_hz: f64::INFINITY,
        };
        let no = NormOptimal::new(&p, n, params).expect("learner");
        let g = p.lifted(n).expect("settles");
        let e0: Vec<f64> = (0..n)
            .map(|i| 0.01 * (std::f64::consts::TAU * 2.0 * i as f64 / n as f64).cos())
            .collect();
        let f1 = no.update(&vec![0.0; n], &e0);
        let e1 = DVector::from_column_slice(&e0) - &g * DVector::from_column_slice(&f1);
        assert!(
            rms(e1.as_slice()) < 1e-4 * rms(&e0),
            "{} → {}",
            rms(&e0),
            rms(e1.as_slice())
        );
    }

    #[test]
    fn with_a_wrong_gain_the_error_still_falls_every_trial() {
        // the true loop acts 20 % stronger and one tick later than the model says
        let model = plane(1, true);
        let mut truth = plane(2, true);
        truth.design.model.b *= 1.2;
        let (ad, bd) = crate::plant::linear::discretize_zoh(&truth.design.model, 0.005);
        truth.design.ad = ad;
        truth.design.bd = bd;
        let n = 400; // a 2-s period
        let no = NormOptimal::new(&model, n, IlcParams::default()).expect("learner");
        let g_true = truth.lifted(n).expect("settles");
        // the error a 0.5-Hz circle leaves without feed-forward
        let mut e: Vec<f64> = (0..n)
            .map(|i| 0.005 * (std::f64::consts::TAU * i as f64 / n as f64).sin())
            .collect();
        let e0 = e.clone();
        let mut f = vec![0.0; n];
        let mut last = rms(&e);
        for trial in 1..=8 {
            let next = no.update(&f, &e);
            let df = DVector::from_column_slice(&next) - DVector::from_column_slice(&f);
            let en = DVector::from_column_slice(&e) - &g_true * df;
            e = en.as_slice().to_vec();
            f = next;
            let r = rms(&e);
            // monotone until the floor the Q-filter leaves (1e-4 of the start)
            assert!(
                r < last || r < 1e-3 * rms(&e0),
                "trial {trial}: {r} ≥ {last}"
            );
            last = r;
        }
        assert!(last < rms(&e0) / 20.0, "{} → {last}", rms(&e0));
    }

    #[test]
    fn the_q_filter_passes_low_and_stops_high_frequencies_without_phase() {
        let n = 400;
        let q = q_filter(n, 0.005, 5.0);
        let tone = |hz: f64| -> Vec<f64> {
            (0..n)
                .map(|i| (std::f64::consts::TAU * hz * i as f64 * 0.005).sin())
                .collect()
        };
        // 0.5 Hz (a whole number of cycles in 2 s): through, in phase
        let low = tone(0.5);
        let out = &q * DVector::from_column_slice(&low);
        let gain = 1.0 / (1.0 + (0.5f64 / 5.0).powi(4));
        for i in 0..n {
            assert!((out[i] - gain * low[i]).abs() < 1e-9, "tick {i}");
        }
        let high = tone(20.0);
        let out = &q * DVector::from_column_slice(&high);
        assert!(rms(out.as_slice()) < 0.01 * rms(&high));
    }

    #[test]
    fn bad_parameters_say_which_and_the_fix() {
        let p = plane(1, true);
        let e = NormOptimal::new(
            &p,
            100,
            IlcParams {
                gain: 2.5,
                ..IlcParams::default()
            },
        )
        .expect_err("refused");
        assert!(e.to_string().contains("gain = 2.5"), "{e}");
        let e = NormOptimal::new(&p, 1, IlcParams::default()).expect_err("refused");
        assert!(e.to_string().contains("2 to 4000 ticks"), "{e}");
    }

    #[test]
    fn a_trial_line_reads_back() {
        let p = TrialPoint {
            agent: "left".into(),
            version: 3,
            rms_rad: [0.001, 0.0005],
        };
        let line = trial_line(&p);
        let q = parse_trial_line(&line).expect("parses");
        assert_eq!(q.agent, "left");
        assert_eq!(q.version, 3);
        assert!(
            (q.rms_rad[0] - 0.001).abs() < 1e-7,
            "six decimals of a degree"
        );
        assert!(parse_trial_line("ilc trial: agent=left").is_none());
        assert!(parse_trial_line("print: hello").is_none());
    }
}
