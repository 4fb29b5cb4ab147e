//! The runtime side of a scripted run: the runtime, the setpoint schedules, rolling
//! statistics, the loop's timing and what the run's summary needs of the loop (preflights,
//! peak I²t, every tick when asked). It is driven by the lockstep clock the script runs
//! (`wait` ticks as fast as the machine allows) or owned by the real-time thread; scripts
//! reach it only through typed requests ([`super::request`]). The script side of the run —
//! log, marks, parameters, expectations, reports — is the handle's [`super::ledger::Ledger`].

use super::periodic::PeriodicTrack;
use super::trajectory::Trajectory;
use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::runtime::command::{Command, CommandError};
use crate::runtime::controller::{Controller, LoopConfig, RunParadigm};
use crate::runtime::driver::Driven;
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::plan::RunPlan;
use crate::runtime::preflight::{start_poses, Pose, Preflight};
use crate::runtime::sample::EventKind;
use crate::runtime::sample::TickSample;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Rolling history for `stats(window)`: per tick, per agent measured angles and outputs,
/// and the largest coil current; fixed capacity (preallocated ring).
pub struct History {
    cap: usize,
    head: usize,
    len: usize,
    n_agents: usize,
    /// per tick: n_agents × [α, β, φ, θ, u_α, u_β]
    agents: Vec<[f64; 6]>,
    imax: Vec<f64>,
    /// per tick the largest |commanded coil current| (A)
    cmax: Vec<f64>,
    /// per tick (‖i‖₂, shadow ‖i‖₂)
    norms: Vec<[f64; 2]>,
}

impl History {
    fn new(cap: usize, n_agents: usize) -> History {
        History {
            cap,
            head: 0,
            len: 0,
            n_agents,
            agents: vec![[0.0; 6]; cap * n_agents],
            imax: vec![0.0; cap],
            cmax: vec![0.0; cap],
            norms: vec![[0.0; 2]; cap],
        }
    }

    fn push(&mut self, r: &TickSample) {
        let h = self.head;
        for k in 0..self.n_agents {
            let m = r.agents[k].meas_rad;
            let o = r.agents[k].output;
            self.agents[h * self.n_agents + k] = [m[0], m[1], m[2], m[3], o[0], o[1]];
        }
        self.imax[h] = r.peak_measured_a();
        self.cmax[h] = r.peak_command_a();
        self.norms[h] = [r.command_norm2_a(), r.shadow_norm2_a];
        self.head = (h + 1) % self.cap;
        self.len = (self.len + 1).min(self.cap);
    }

    /// Over the last `n` ticks: (RMS ‖i‖₂, RMS shadow ‖i‖₂, fraction of ticks with shadow ≥ main).
    pub fn norm_stats(&self, n: usize) -> (f64, f64, f64) {
        let n = n.min(self.len).max(1);
        let (mut a, mut b, mut ge, mut m) = (0.0, 0.0, 0usize, 0usize);
        for j in 0..n {
            let idx = (self.head + self.cap - 1 - j) % self.cap;
            let [x, y] = self.norms[idx];
            a += x * x;
            if y.is_finite() {
                b += y * y;
                m += 1;
                if y >= x * (1.0 - 1e-9) {
                    ge += 1;
                }
            }
        }
        let shadow = if m > 0 {
            (b / m as f64).sqrt()
        } else {
            f64::NAN
        };
        let frac = if m > 0 {
            ge as f64 / m as f64
        } else {
            f64::NAN
        };
        ((a / n as f64).sqrt(), shadow, frac)
    }

    /// Statistics of agent `k` over the last `n` ticks: (rms[6], max|·|[6], [max, p98] of
    /// the largest actual (driver output) coil current, the same of the commanded one).
    pub fn stats(&self, k: usize, n: usize) -> ([f64; 6], [f64; 6], [f64; 2], [f64; 2]) {
        let n = n.min(self.len).max(1);
        let mut sum = [0.0; 6];
        let mut mx = [0.0f64; 6];
        let mut cur = Vec::with_capacity(n);
        let mut cmd = Vec::with_capacity(n);
        for j in 0..n {
            let idx = (self.head + self.cap - 1 - j) % self.cap;
            let v = self.agents[idx * self.n_agents + k];
            for i in 0..6 {
                sum[i] += v[i] * v[i];
                mx[i] = mx[i].max(v[i].abs());
            }
            cur.push(self.imax[idx]);
            cmd.push(self.cmax[idx]);
        }
        let rms = sum.map(|s| (s / n as f64).sqrt());
        let peaks = |mut v: Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            [
                *v.last().unwrap_or(&0.0),
                v[((n as f64 * 0.98) as usize).min(n - 1)],
            ]
        };
        (rms, mx, peaks(cur), peaks(cmd))
    }
}

/// Timing of the real-time loop (measured by the runtime's real-time driver).
pub use crate::runtime::driver::LoopTiming;

/// What a preflight needs from the run.
pub struct PreflightInputs {
    /// The agents' poses.
    pub poses: Vec<Pose>,
    /// Which poses: "start" before the first measurement, else "present".
    pub label: &'static str,
    /// The current limits in force (A per coil).
    pub limits_a: Vec<f64>,
}

/// The error a cancelled command ends with (`emns repl`'s Ctrl-C during an evaluation).
pub const CANCELLED: &str = "cancelled (Ctrl-C) — the run goes on";

/// A scripted run.
pub struct Session {
    /// The runtime.
    pub rt: Runtime,
    /// The setup.
    pub setup: Setup,
    ctrl_model: FieldModel,
    /// The loop configuration in force.
    pub loop_cfg: LoopConfig,
    schedules: Vec<Option<(Trajectory, f64)>>,
    /// Per agent, the learned feed-forward of a periodic schedule (`emns/ilc`).
    pub periodic: Vec<Option<PeriodicTrack>>,
    /// Rolling history.
    pub history: History,
    /// Set to abort a busy script (first Ctrl-C).
    pub abort: Arc<AtomicBool>,
    /// Set by a second Ctrl-C: currents to zero at once.
    pub hard_abort: Arc<AtomicBool>,
    /// Set to cancel the command being evaluated (`emns repl`'s Ctrl-C): a lockstep `wait`
    /// ends early with an error, the run goes on. Never read by the runtime thread.
    pub cancel: Arc<AtomicBool>,
    /// The real-time loop's timing.
    pub timing: LoopTiming,
    /// Set when the real-time loop has ended (the run stopped).
    pub stopped: Option<String>,
    /// Every tick, when a CSV or the run's envelope is wanted (≈ 1.7 KB per tick).
    pub rows: Option<Vec<TickSample>>,
    /// Energise even when the preflight says the configuration cannot work (`--force`;
    /// matters on backends other than the simulated rig, which only warns).
    pub force: bool,
    /// Every preflight of the run, in order.
    pub preflights: Vec<Preflight>,
    /// Per coil the peak I²t level of the run (fraction of the budget).
    pub peak_thermal: Vec<f64>,
    /// The run may not last longer than this (s, `--max-duration`): a `wait` past it is a
    /// script error at the call.
    pub max_duration_s: f64,
    /// The live view's board (`--tui`): snapshots, events, pause and operator flags.
    pub telemetry: Option<Arc<crate::runtime::telemetry::Telemetry>>,
    /// Per tick the largest |actual| and |commanded| coil current, when a study wants the
    /// run's percentiles (`emns sweep`); `None`: not kept.
    pub peak_trace: Option<crate::runtime::peaks::PeakTrace>,
}

/// The default maximum duration of a run (s): a day.
pub const DEFAULT_MAX_DURATION_S: f64 = 86_400.0;

impl Session {
    /// A lockstep session on the simulated rig. Every agent starts in the hand (released by
    /// the script), torque paradigm with one-step allocation, integrators disabled.
    pub fn new_sim(
        setup: &Setup,
        ctrl_model: FieldModel,
        true_model: FieldModel,
        seed: u64,
    ) -> Result<Session, String> {
        Session::from_plan(
            RunPlan::with_models(setup.clone(), ctrl_model, true_model),
            seed,
        )
    }

    /// A lockstep session on the simulated rig of `plan` (its configuration and models),
    /// with the rig's random streams seeded by `seed` and every agent in the hand until
    /// the script releases it.
    pub fn from_plan(mut plan: RunPlan, seed: u64) -> Result<Session, String> {
        plan.sim.seed = seed;
        plan.sim.release_at_s = vec![f64::INFINITY; plan.setup.agents.len()];
        let rt = plan.simulated_runtime().map_err(|e| e.to_string())?;
        Ok(Session::with_runtime(
            &plan.setup,
            plan.controller_model,
            plan.cfg,
            rt,
        ))
    }

    /// A session over any runtime (hardware or replay backends, tests).
    pub fn with_runtime(
        setup: &Setup,
        ctrl_model: FieldModel,
        loop_cfg: LoopConfig,
        rt: Runtime,
    ) -> Session {
        let cap = (60.0 / rt.period_s()) as usize;
        Session {
            rt,
            setup: setup.clone(),
            ctrl_model,
            loop_cfg,
            schedules: vec![None; setup.agents.len()],
            periodic: vec![None; setup.agents.len()],
            history: History::new(cap, setup.agents.len()),
            abort: Arc::new(AtomicBool::new(false)),
            hard_abort: Arc::new(AtomicBool::new(false)),
            cancel: Arc::new(AtomicBool::new(false)),
            timing: LoopTiming::default(),
            stopped: None,
            rows: None,
            force: false,
            preflights: Vec::new(),
            peak_thermal: vec![0.0; setup.system.coils.len()],
            max_duration_s: DEFAULT_MAX_DURATION_S,
            telemetry: None,
            peak_trace: None,
        }
    }

    /// What a controller design needs besides the setup (so a real-time script designs off
    /// the runtime thread and sends only the finished controller).
    pub fn design_inputs(&self) -> (FieldModel, LoopConfig) {
        (self.ctrl_model.clone(), self.loop_cfg.clone())
    }

    /// Swap in a controller designed for `cfg` (integrator values carry over when the
    /// paradigm is unchanged; gravity offsets and setpoints always do).
    pub fn install_controller(&mut self, c: Controller, cfg: LoopConfig) {
        // the gains in force from now on, per agent (recorded with the change)
        let gains: Vec<String> = c
            .controllers
            .iter()
            .zip(&self.setup.agents)
            .map(|(pc, a)| {
                let (k, ki) = pc.alpha.gains();
                format!(
                    "{}: K = [{:.4e}, {:.4e}, {:.4e}, {:.4e}], k_I = {:.4e}",
                    a.name, k[0], k[1], k[2], k[3], ki
                )
            })
            .collect();
        let keep_integrators = cfg.paradigm == self.loop_cfg.paradigm;
        // an installed controller is never refused (it was designed for this setup)
        let _ = self.rt.apply(Command::InstallController {
            controller: Box::new(c),
            keep_integrators,
        });
        let w = cfg.weights.or(self.setup.control.weights);
        let what = format!(
            "control: {} · allocation {} · saturation {} · weights q = {} r = {} · {}",
            match cfg.paradigm {
                RunParadigm::Torque => "torque".to_string(),
                RunParadigm::Field(b) => format!("field {:.1} mT", 1e3 * b),
            },
            cfg.allocation,
            cfg.saturation.name(),
            w.q.map(|q| format!("{q:?}"))
                .unwrap_or_else(|| "agent default".into()),
            w.r.map(|r| format!("{r:e}"))
                .unwrap_or_else(|| "agent default".into()),
            gains.join("; ")
        );
        self.rt.emit(EventKind::Control, what);
        self.loop_cfg = cfg;
        self.publish_config();
    }

    /// Attach the live view's board: ticks, events and the configuration go to it.
    pub fn attach_telemetry(&mut self, board: Arc<crate::runtime::telemetry::Telemetry>) {
        self.rt.set_telemetry(board.clone());
        self.telemetry = Some(board);
        self.publish_config();
    }

    /// Give the live view the configuration in force (for its feasibility margin).
    pub fn publish_config(&mut self) {
        let Some(t) = self.telemetry.clone() else {
            return;
        };
        let backend = self.rt.backend().describe();
        let hardware = !self.rt.backend().simulated();
        t.set_config(crate::runtime::telemetry::LiveConfig {
            setup: self.setup.clone(),
            model: self.ctrl_model.clone(),
            cfg: self.loop_cfg.clone(),
            limits_a: self.rt.controller().limits().to_vec(),
            backend,
            hardware,
        });
    }

    /// Note where the script is (`file:line` of a blocking call) for the live view.
    pub fn note_script_at(&self, at: &str) {
        if let Some(t) = &self.telemetry {
            t.set_script_at(at);
        }
    }

    /// What a preflight needs from the run: the agents' poses ("start" before the first
    /// measurement, else "present") and the current limits in force. The computation itself
    /// needs none of the session, so the script does it on its own thread.
    pub fn preflight_inputs(&self) -> PreflightInputs {
        let meas = self.rt.measurement();
        let label = if meas.seq == 0 { "start" } else { "present" };
        let poses: Vec<Pose> = if meas.seq == 0 {
            start_poses(&self.setup)
        } else {
            (0..self.setup.agents.len())
                .map(|k| Pose {
                    pivot_m: meas.pivots_m[k],
                    alpha: meas.angles_rad[k][0],
                    beta: meas.angles_rad[k][1],
                })
                .collect()
        };
        PreflightInputs {
            poses,
            label,
            limits_a: self.rt.controller().limits().to_vec(),
        }
    }

    /// Record a computed preflight (the recording's preflight event, the run's list): an
    /// infeasible one is an error (nothing may be applied) on backends other than the
    /// simulated rig unless `force`, else its verdict is returned as a warning.
    pub fn record_preflight(&mut self, p: Preflight) -> Result<Option<String>, String> {
        self.rt.emit(EventKind::Preflight, p.lines().join("\n"));
        let verdict = p.verdict();
        self.preflights.push(p);
        match verdict {
            Some(v) if !self.rt.backend().simulated() && !self.force => Err(format!(
                "{v} — refusing to energise the coils on this backend (pass --force to run anyway)"
            )),
            v => {
                // the board's outputs on only now (idempotent: once per run)
                self.rt
                    .backend()
                    .arm()
                    .map_err(|e| format!("{e} — refusing to energise the coils"))?;
                Ok(v)
            }
        }
    }

    /// Let agent `k` follow a schedule from now on (a learned feed-forward ends).
    pub fn track(&mut self, k: usize, t: Trajectory) {
        let now = self.rt.time_s();
        self.schedules[k] = Some((t, now));
        self.end_periodic(k);
    }

    /// Let agent `k` follow a schedule from now on, repeated every `ticks` ticks with a
    /// learned feed-forward (none until a table is given) and its trials kept.
    pub fn track_periodic(&mut self, k: usize, t: Trajectory, ticks: usize) {
        self.track(k, t);
        self.periodic[k] = Some(PeriodicTrack::new(ticks));
    }

    /// The learned feed-forward of agent `k` ends (its output back to the feedback alone).
    fn end_periodic(&mut self, k: usize) {
        if self.periodic[k].take().is_some() {
            let _ = self.rt.apply(Command::FeedForward {
                agent: k,
                u: [0.0; 2],
            });
        }
    }

    /// Fixed setpoint (cancels a schedule).
    pub fn setpoint(&mut self, k: usize, alpha: f64, beta: f64) -> Result<(), CommandError> {
        self.rt.apply(Command::Setpoint {
            agent: k,
            target_rad: [alpha, beta, 0.0, 0.0],
        })?;
        self.schedules[k] = None;
        self.end_periodic(k);
        Ok(())
    }

    /// Run `duration_s` of ticks (lockstep). Errors when the run stops (safety) or is aborted.
    pub fn run_for(&mut self, duration_s: f64) -> Result<(), String> {
        if !(duration_s.is_finite() && duration_s >= 0.0)
            || self.rt.time_s() + duration_s > self.max_duration_s
        {
            return Err(format!(
                "running {duration_s} s more would pass the run's maximum duration of {} s",
                self.max_duration_s
            ));
        }
        let n = (duration_s / self.rt.period_s()).round() as usize;
        // in slices of 0.1 s, so that a cancelled command (emns repl's Ctrl-C) ends soon
        let slice = ((0.1 / self.rt.period_s()).round() as usize).max(1);
        let mut left = n;
        while left > 0 {
            if self.cancel.load(Ordering::Relaxed) {
                return Err(CANCELLED.into());
            }
            let k = left.min(slice);
            if crate::runtime::driver::lockstep(self, k)? < k {
                return Ok(()); // the coils are off
            }
            left -= k;
        }
        Ok(())
    }
}

/// The script side of every tick, for both drivers: before it the stop flags, the live
/// view's pause and the schedules' setpoints (commands); after it the run's statistics.
impl Driven for Session {
    type Halt = String;

    fn runtime(&mut self) -> &mut Runtime {
        &mut self.rt
    }

    fn before_tick(&mut self) -> Result<(), String> {
        if self.hard_abort.load(Ordering::Relaxed) {
            // second Ctrl-C: request twice → immediate zero
            self.rt
                .request_stop(crate::runtime::safety::StopReason::Interrupt);
            self.rt
                .request_stop(crate::runtime::safety::StopReason::Interrupt);
        }
        if self.abort.load(Ordering::Relaxed) {
            return Err("aborted (Ctrl-C)".into());
        }
        if let Some(why) = &self.stopped {
            return Err(why.clone());
        }
        let now = self.rt.time_s();
        if self.telemetry.as_ref().is_some_and(|t| t.paused()) {
            // paused (the live view): the schedules' clocks stand still, the agents keep
            // balancing at the setpoints they have now
            let dt = self.rt.period_s();
            for (_, t0) in self.schedules.iter_mut().flatten() {
                *t0 += dt;
            }
        }
        let dt = self.rt.period_s();
        for (k, s) in self.schedules.iter().enumerate() {
            if let Some((t, t0)) = s {
                let target_rad = t.eval(now - t0);
                self.rt
                    .apply(Command::Setpoint {
                        agent: k,
                        target_rad,
                    })
                    .map_err(|e| e.to_string())?;
                if let Some(p) = &mut self.periodic[k] {
                    let tick = ((now - t0) / dt).round().max(0.0) as u64;
                    let u = p.before_tick(tick);
                    self.rt
                        .apply(Command::FeedForward { agent: k, u })
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(())
    }

    fn after_tick(&mut self, status: TickStatus) -> Result<(), String> {
        for (p, l) in self
            .peak_thermal
            .iter_mut()
            .zip(self.rt.safety().thermal_levels())
        {
            *p = p.max(*l);
        }
        let sample = self.rt.sample();
        self.history.push(sample);
        for (k, p) in self.periodic.iter_mut().enumerate() {
            if let Some(p) = p {
                let (a, c) = (&sample.agents[k], &self.rt.controller().controllers[k]);
                let error_rad = [
                    a.setpoint[0] - (a.meas_rad[0] - c.alpha.offset_rad),
                    a.setpoint[1] - (a.meas_rad[1] - c.beta.offset_rad),
                ];
                p.after_tick(error_rad, sample.t_s);
            }
        }
        if let Some(trace) = &mut self.peak_trace {
            trace.push(sample);
        }
        if let Some(rows) = &mut self.rows {
            rows.push(*sample);
        }
        if status != TickStatus::Running {
            let why = self
                .rt
                .safety()
                .stop_reason()
                .map(|r| r.to_string())
                .unwrap_or_else(|| "safety stop".into());
            return Err(format!(
                "the run stopped at t = {:.3} s: {why}",
                self.rt.time_s()
            ));
        }
        Ok(())
    }
}
