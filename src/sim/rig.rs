//! The simulated rig: agents' nonlinear dynamics under the true calibration's wrench at the
//! actual coil currents, first-order coil drivers with zero-order hold and hard clamp,
//! motion capture (rate = control rate, latency, Gaussian noise, constant frame tilt), a
//! hand that holds each pendulum near upright until released, torque pushes, moving
//! pivots, optional dipole–dipole interaction. One seed drives all randomness.
//!
//! Time advances one control period per [`Rig::advance`], in RK4 sub-steps of at most
//! 1 ms. The rig owns its buffers; after construction it does not allocate.

use super::dynamics::{
    actuator_generalised_forces_trig, derivative_trig, rk4, BodyParams, DofMask, Trig,
};
use crate::config::setup::Setup;
use crate::magnetics::dipole::dipole_pair_force_torque;
use crate::magnetics::{FieldModel, FoldedField};
use crate::plant::kinematics::{dipole_axis, rotation_t};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A torque push on an agent's actuator (body frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// Agent index.
    pub agent: usize,
    /// Start (s).
    pub t_s: f64,
    /// Body-frame torque `(τx, τy)` (N·m).
    pub torque_body_nm: [f64; 2],
    /// Duration (s).
    pub duration_s: f64,
}

/// A pivot moving in a straight line to a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PivotMove {
    /// Agent index.
    pub agent: usize,
    /// Target pivot position (m).
    pub target_m: [f64; 3],
    /// Cruise speed (m/s); reached with a 1 s linear speed ramp.
    pub speed_m_s: f64,
    /// Start time (s).
    pub start_s: f64,
}

/// Options of the simulated rig.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Seed of all randomness (noise, hand placement).
    pub seed: u64,
    /// Motion-capture latency (s).
    pub mocap_latency_s: f64,
    /// Gaussian angle noise σ (rad).
    pub noise_rad: f64,
    /// Constant frame tilt of the motion capture relative to gravity `(about y, about x)` (rad).
    pub tilt_rad: [f64; 2],
    /// Extra command delay in control periods.
    pub driver_delay_periods: usize,
    /// Release time per agent (s); the hand holds until then.
    pub release_at_s: Vec<f64>,
    /// σ of the hand's placement error about upright (rad).
    pub hand_jitter_rad: f64,
    /// Model the magnets' dipole–dipole interaction.
    pub dipole_interaction: bool,
    /// Torque pushes.
    pub pushes: Vec<Push>,
    /// Moving pivots.
    pub moves: Vec<PivotMove>,
    /// Maximum internal step (s).
    pub max_step_s: f64,
    /// The rig reports no measured coil currents, as a ROS board without a measured topic or
    /// `GetActCurrents`: the backend's "measured" currents are the commands (the drivers
    /// still lag them in the physics). Rehearses a script's checks for such a lab.
    pub unmeasured_currents: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            seed: 1,
            mocap_latency_s: 0.005,
            noise_rad: 1e-4,
            tilt_rad: [0.0, 0.0],
            driver_delay_periods: 0,
            release_at_s: Vec::new(),
            hand_jitter_rad: 0.005,
            dipole_interaction: true,
            pushes: Vec::new(),
            moves: Vec::new(),
            max_step_s: 1e-3,
            unmeasured_currents: false,
        }
    }
}

const HAND_STIFFNESS: f64 = 1.0; // N·m/rad
const HAND_DAMPING: f64 = 0.05; // N·m·s/rad
/// Hard stops of the rig, from the upward vertical: actuator α, β and pendulum φ, θ (rad).
/// A fallen pendulum comes to rest on them (spring-damper beyond the stop, the hand's
/// constants) instead of spinning into the universal joint's singularity at 90°; they act
/// only after a fall (the safety trip is at 25°).
const HARD_STOP_RAD: [f64; 4] = [0.785, 0.785, 1.047, 1.047];
const HISTORY: usize = 256;

struct AgentSim {
    params: BodyParams,
    mask: DofMask,
    y: [f64; 8],
    hand_target: [f64; 4],
    released: bool,
    release_at_s: f64,
    pivot0: Vector3<f64>,
    pivot: Vector3<f64>,
    pivot_accel: Vector3<f64>,
    lever_m: f64,
    moment_am2: f64,
    /// past true angles (ring buffer, one entry per sub-step)
    history: [[f64; 4]; HISTORY],
}

/// The simulated rig.
pub struct Rig {
    agents: Vec<AgentSim>,
    /// The true calibration's sources, with each sub-step's coil currents folded in.
    field: FoldedField,
    opts: SimOptions,
    gravity: [f64; 3],
    dt_s: f64,
    substeps: usize,
    h_s: f64,
    omega_driver: f64,
    hw_limit_a: Vec<f64>,
    currents_a: Vec<f64>,
    held_cmd_a: Vec<f64>,
    delay_line: Vec<Vec<f64>>,
    delay_head: usize,
    latency_steps: usize,
    hist_head: usize,
    t_s: f64,
    rng: ChaCha8Rng,
    magnets: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The true calibration's sources, checked by strength after each period.
    guard: super::singular::SingularGuard,
    /// The agents' names (for a fault's message).
    names: Vec<String>,
    /// A simulation fault (a singular source reached): the run cannot continue.
    fault: Option<String>,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Rig {
    /// A rig for a setup with the true field model.
    pub fn new(setup: &Setup, true_model: FieldModel, opts: SimOptions) -> Rig {
        let sys = &setup.system;
        let dt = 1.0 / sys.control_rate_hz;
        let substeps = (dt / opts.max_step_s).ceil().max(1.0) as usize;
        let h = dt / substeps as f64;
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mask = if setup.planar {
            DofMask::PLANAR
        } else {
            DofMask::FULL
        };
        let agents = setup
            .agents
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let mut target = a.initial_rad;
                for (i, t) in target.iter_mut().enumerate() {
                    if mask.0[i] {
                        *t += opts.hand_jitter_rad * gauss(&mut rng);
                    } else {
                        *t = 0.0;
                    }
                }
                let y = [
                    target[0], target[1], target[2], target[3], 0.0, 0.0, 0.0, 0.0,
                ];
                AgentSim {
                    params: BodyParams::from_agent(&a.agent),
                    mask,
                    y,
                    hand_target: target,
                    released: false,
                    release_at_s: opts.release_at_s.get(k).copied().unwrap_or(0.5),
                    pivot0: a.pivot_m,
                    pivot: a.pivot_m,
                    pivot_accel: Vector3::zeros(),
                    lever_m: a.agent.magnet_lever_m,
                    moment_am2: a.signed_moment(),
                    history: [[target[0], target[1], target[2], target[3]]; HISTORY],
                }
            })
            .collect::<Vec<_>>();
        let n = sys.coils.len();
        let latency_steps = ((opts.mocap_latency_s / h).round() as usize).min(HISTORY - 1);
        let n_agents = agents.len();
        Rig {
            agents,
            guard: super::singular::SingularGuard::new(&true_model),
            names: setup.agents.iter().map(|a| a.name.clone()).collect(),
            fault: None,
            field: FoldedField::new(&true_model),
            gravity: sys.gravity_m_s2,
            dt_s: dt,
            substeps,
            h_s: h,
            omega_driver: 2.0 * std::f64::consts::PI * sys.driver_bandwidth_hz,
            hw_limit_a: sys.coils.iter().map(|c| c.hardware_limit()).collect(),
            currents_a: vec![0.0; n],
            held_cmd_a: vec![0.0; n],
            delay_line: vec![vec![0.0; n]; opts.driver_delay_periods + 1],
            delay_head: 0,
            latency_steps,
            hist_head: 0,
            t_s: 0.0,
            rng,
            magnets: vec![(Vector3::zeros(), Vector3::zeros()); n_agents],
            opts,
        }
    }

    /// Control period (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// How old a motion-capture frame is when measured (s: the configured latency, in
    /// whole sub-steps).
    pub fn mocap_latency_s(&self) -> f64 {
        self.latency_steps as f64 * self.h_s
    }

    /// How long after a command is written it starts to act (s: the driver delay, whole
    /// control periods).
    pub fn command_delay_s(&self) -> f64 {
        (self.delay_line.len() - 1) as f64 * self.dt_s
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }

    /// True `[α, β, φ, θ]` of agent `k` (rad).
    pub fn true_angles(&self, k: usize) -> [f64; 4] {
        let y = &self.agents[k].y;
        [y[0], y[1], y[2], y[3]]
    }

    /// True rates `[α̇, β̇, φ̇, θ̇]` (rad/s).
    pub fn true_rates(&self, k: usize) -> [f64; 4] {
        let y = &self.agents[k].y;
        [y[4], y[5], y[6], y[7]]
    }

    /// Current pivot position of agent `k` (m).
    pub fn pivot(&self, k: usize) -> Vector3<f64> {
        self.agents[k].pivot
    }

    /// Whether agent `k` has been released by the hand.
    pub fn released(&self, k: usize) -> bool {
        self.agents[k].released
    }

    /// The rig's options.
    pub fn options(&self) -> &SimOptions {
        &self.opts
    }

    /// The drivers' actual currents (A).
    pub fn currents_a(&self) -> &[f64] {
        &self.currents_a
    }

    /// Add a torque push (simulation control; called between ticks, may allocate).
    pub fn add_push(&mut self, push: Push) {
        self.opts.pushes.push(push);
    }

    /// Move a pivot from its current position (simulation control).
    pub fn add_pivot_move(&mut self, mut mv: PivotMove) {
        let k = mv.agent;
        self.agents[k].pivot0 = self.agents[k].pivot;
        mv.start_s = mv.start_s.max(self.t_s);
        self.opts.moves.retain(|m| m.agent != k);
        self.opts.moves.push(mv);
    }

    /// Set the motion-capture frame tilt `(about y, about x)` (rad).
    pub fn set_mocap_tilt(&mut self, tilt_rad: [f64; 2]) {
        self.opts.tilt_rad = tilt_rad;
    }

    /// Set the motion-capture angle noise σ (rad).
    pub fn set_noise(&mut self, sigma_rad: f64) {
        self.opts.noise_rad = sigma_rad;
    }

    /// Put agent `k` back into the hand (held at its initial angles).
    pub fn hold(&mut self, k: usize) {
        let a = &mut self.agents[k];
        a.released = false;
        a.release_at_s = f64::INFINITY;
    }

    /// Release agent `k` now.
    pub fn release(&mut self, k: usize) {
        self.agents[k].released = true;
        self.agents[k].release_at_s = self.t_s;
    }

    /// Motion-capture measurement of agent `k`: absolute angles as seen in the (tilted) mocap
    /// frame, `latency` old, with noise.
    pub fn measure(&mut self, k: usize) -> [f64; 4] {
        let lat = self.latency_steps;
        let idx = (self.hist_head + HISTORY - lat) % HISTORY;
        let q = self.agents[k].history[idx];
        let tilt = rotation_t(self.opts.tilt_rad[0], self.opts.tilt_rad[1]);
        let angles = |a: f64, b: f64| {
            let n = tilt * dipole_axis(a, b);
            (n[0].atan2(n[2]), (-n[1]).clamp(-1.0, 1.0).asin())
        };
        let (ma, mb) = angles(q[0], q[1]);
        let (mp, mt) = angles(q[2], q[3]);
        let mut out = [ma, mb, mp, mt];
        let planar = !self.agents[k].mask.0[1];
        for (i, v) in out.iter_mut().enumerate() {
            if planar && (i == 1 || i == 3) {
                *v = 0.0;
                continue;
            }
            *v += self.opts.noise_rad * gauss(&mut self.rng);
        }
        out
    }

    fn update_pivots(&mut self, t: f64) {
        for (k, a) in self.agents.iter_mut().enumerate() {
            a.pivot_accel = Vector3::zeros();
            for mv in self.opts.moves.iter().filter(|m| m.agent == k) {
                let target = Vector3::from(mv.target_m);
                let d = target - a.pivot0;
                let dist = d.norm();
                if dist == 0.0 || t < mv.start_s {
                    continue;
                }
                let dir = d / dist;
                let (v, ramp) = (mv.speed_m_s, 1.0);
                // s(τ): speed ramps linearly to v over `ramp` s, then constant, stops at dist
                let tau = t - mv.start_s;
                let (s, acc) = if tau < ramp {
                    (0.5 * v / ramp * tau * tau, v / ramp)
                } else {
                    (0.5 * v * ramp + v * (tau - ramp), 0.0)
                };
                if s >= dist {
                    a.pivot = target;
                } else {
                    a.pivot = a.pivot0 + s * dir;
                    a.pivot_accel = acc * dir;
                }
            }
        }
    }

    /// Hold `cmd_a` (clamped at the hardware limits) for one control period and advance.
    pub fn advance(&mut self, cmd_a: &[f64]) {
        // delay line of commands
        let nd = self.delay_line.len();
        for (d, c) in self.delay_line[self.delay_head].iter_mut().zip(cmd_a) {
            *d = *c;
        }
        let out_idx = (self.delay_head + 1) % nd;
        for (k, h) in self.held_cmd_a.iter_mut().enumerate() {
            let c = self.delay_line[out_idx][k];
            let lim = self.hw_limit_a[k];
            *h = if c.is_finite() {
                c.clamp(-lim, lim)
            } else {
                0.0
            };
        }
        self.delay_head = out_idx;
        // driver currents: exact first-order response over a sub-step; the force uses the
        // sub-step's average (both factors the same for every sub-step)
        let e = (-self.omega_driver * self.h_s).exp();
        let avg = (1.0 - e) / (self.omega_driver * self.h_s);
        for _ in 0..self.substeps {
            self.substep(e, avg);
        }
        self.check_sources();
    }

    /// Each magnet against the calibration's singular sources (see [`super::singular`]): the
    /// first one beyond the bound is the rig's fault.
    fn check_sources(&mut self) {
        if self.fault.is_some() {
            return;
        }
        for k in 0..self.agents.len() {
            let a = &self.agents[k];
            let p = a.pivot + a.lever_m * dipole_axis(a.y[0], a.y[1]);
            if let Some(s) = self.guard.check(&p, &self.currents_a) {
                self.fault = Some(format!(
                    "agent `{}` at t = {:.3} s: {s}",
                    self.names[k], self.t_s
                ));
                return;
            }
        }
    }

    /// The simulation's fault, if one happened (a singular source of the true calibration
    /// reached; the run must stop).
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// The largest single-coil field (T) and gradient (T/m) any magnet has met so far.
    pub fn peak_coil_field(&self) -> (f64, f64) {
        self.guard.peak
    }

    /// One RK4 sub-step; the driver's current follows its command as `c + (i − c) e`, and
    /// the force sees `c + (i − c) avg` (the step average).
    fn substep(&mut self, e: f64, avg: f64) {
        let h = self.h_s;
        let t = self.t_s;
        let mut i_avg = [0.0f64; crate::magnetics::MAX_COILS];
        for (k, i) in self.currents_a.iter_mut().enumerate() {
            let c = self.held_cmd_a[k];
            i_avg[k] = c + (*i - c) * avg;
            *i = c + (*i - c) * e;
        }
        self.update_pivots(t);
        for a in self.agents.iter_mut() {
            if !a.released && t >= a.release_at_s {
                a.released = true;
            }
        }
        // magnets at the start of the step (for the interaction)
        for (k, a) in self.agents.iter().enumerate() {
            let n = dipole_axis(a.y[0], a.y[1]);
            self.magnets[k] = (a.pivot + a.lever_m * n, a.moment_am2 * n);
        }
        let n_coils = self.currents_a.len();
        self.field.set_currents(&i_avg[..n_coils]);
        // after a fault the field is not physical: the mechanics stand still (the coils'
        // currents still follow the ramp-down)
        let moving = if self.fault.is_some() {
            0
        } else {
            self.agents.len()
        };
        for k in 0..moving {
            let mut f_ext = Vector3::zeros();
            let mut tau_ext = Vector3::zeros();
            if self.opts.dipole_interaction {
                for (j, (pj, mj)) in self.magnets.iter().enumerate() {
                    if j != k {
                        let (f, tq) = dipole_pair_force_torque(
                            pj,
                            mj,
                            &self.magnets[k].0,
                            &self.magnets[k].1,
                        );
                        f_ext += f;
                        tau_ext += tq;
                    }
                }
            }
            let push = self
                .opts
                .pushes
                .iter()
                .filter(|p| p.agent == k && t >= p.t_s && t < p.t_s + p.duration_s)
                .fold([0.0, 0.0], |acc, p| {
                    [acc[0] + p.torque_body_nm[0], acc[1] + p.torque_body_nm[1]]
                });
            let a = &self.agents[k];
            let g_eff = [
                self.gravity[0] - a.pivot_accel[0],
                self.gravity[1] - a.pivot_accel[1],
                self.gravity[2] - a.pivot_accel[2],
            ];
            let field = &self.field;
            let (params, mask, lever, moment, pivot, released, target) = (
                a.params,
                a.mask,
                a.lever_m,
                a.moment_am2,
                a.pivot,
                a.released,
                a.hand_target,
            );
            let pushed = push != [0.0, 0.0];
            let f = |y: &[f64; 8]| {
                let trig = Trig::of(&[y[0], y[1], y[2], y[3]]);
                let n = trig.actuator_axis();
                let p = pivot + lever * n;
                let m = moment * n;
                let (b, f_mag) = field.field_and_force(&[p[0], p[1], p[2]], &[m[0], m[1], m[2]]);
                let mut tau = m.cross(&b) + tau_ext;
                if pushed {
                    tau += rotation_t(y[0], y[1]) * Vector3::new(push[0], push[1], 0.0);
                }
                let force = f_mag + f_ext;
                let qa = actuator_generalised_forces_trig(&trig, lever, &tau, &force);
                let mut forces = [qa[0], qa[1], 0.0, 0.0];
                if !released {
                    for i in 0..4 {
                        forces[i] -= HAND_STIFFNESS * (y[i] - target[i]) + HAND_DAMPING * y[4 + i];
                    }
                }
                for i in 0..4 {
                    let over = y[i].abs() - HARD_STOP_RAD[i];
                    if over > 0.0 && mask.0[i] {
                        forces[i] -=
                            y[i].signum() * HAND_STIFFNESS * 10.0 * over + HAND_DAMPING * y[4 + i];
                    }
                }
                derivative_trig(&params, &trig, y, &forces, &g_eff, mask)
            };
            let y_new = rk4(&a.y, h, f);
            self.agents[k].y = y_new;
        }
        self.hist_head = (self.hist_head + 1) % HISTORY;
        for a in self.agents.iter_mut() {
            a.history[self.hist_head] = [a.y[0], a.y[1], a.y[2], a.y[3]];
        }
        self.t_s = t + h;
    }
}
