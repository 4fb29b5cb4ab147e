//! The controller half of the tick (ARCHITECTURE §3), the same code on every backend: measured
//! angles → LQRI per agent (gravity-offset correction, finite-difference velocities) →
//! allocation with the controller's calibration for the active agents → currents.
//! Delay compensation (issue 26, [`crate::control::predictor`]): each agent's horizon is the
//! age of its frame (the measurement's capture stamp against the capture clock) plus the
//! command delay (the backend's when it knows it — the simulated rig — else the setup's
//! `[control] command_delay_ms`), or a fixed `[control] delay_ms`; an age the clocks cannot
//! give (NaN, negative, beyond the predictor's history) falls back to the last valid one.
//! `control_step` does not allocate.

use super::backend::Measurement;
use crate::allocation::{
    AgentTask, Allocation, AllocationError, Allocator, FieldTask, SaturationPolicy, TorqueTask,
};
use crate::config::setup::Setup;
use crate::control::design::{design_plane, weights_for, DesignError, PlaneDesign, WeightOverride};
use crate::control::lqri::{AgentController, IntegratorMode, PlaneController};
pub use crate::control::predictor::DelayCompensation;
use crate::control::predictor::{HORIZON_SMOOTHING_S, TOLERANCE_HYSTERESIS_S};
use crate::magnetics::dipole::dipole_pair_force_torque;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::{dipole_axis, magnet_position};
use crate::plant::linear::ModelInput;
use crate::sim::dynamics::actuator_generalised_forces;
use nalgebra::Vector3;

/// A frame older than this (s) is not a delay to compensate but a clock the capture stamps do
/// not share (or a stale frame the safety monitor handles).
pub const MAX_FRAME_AGE_S: f64 = 0.25;

/// Control paradigm of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunParadigm {
    /// Torque/force control.
    Torque,
    /// Field alignment with |b| (T).
    Field(f64),
}

/// Loop configuration.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// Paradigm.
    pub paradigm: RunParadigm,
    /// Allocation strategy name.
    pub allocation: String,
    /// Saturation policy.
    pub saturation: SaturationPolicy,
    /// Integrator enabled from each agent's release until this time, then held (s).
    pub integrator_until_s: Option<f64>,
    /// Per-agent gravity-offset correction `(α plane, β plane)` (rad).
    pub gravity_offset_rad: Vec<[f64; 2]>,
    /// LQR weights override, torque-equivalent (applied over the setup's `[control]`
    /// table, which applies over each agent's `[lqr]` defaults).
    pub weights: WeightOverride,
    /// Velocity filter cut-off (Hz), `None` = raw finite differences.
    pub velocity_cutoff_hz: Option<f64>,
    /// Delay compensation; `None`: the setup's `[control]`.
    pub delay: Option<DelayCompensation>,
}

impl LoopConfig {
    /// A plain configuration for `n_agents`: the paradigm's default strategy (`one_step`
    /// for torque, `field_alignment` for field), `report` saturation, integrators off, no
    /// gravity offset, the default weights, raw finite-difference velocities.
    pub fn new(paradigm: RunParadigm, n_agents: usize) -> LoopConfig {
        LoopConfig {
            paradigm,
            allocation: match paradigm {
                RunParadigm::Torque => "one_step".into(),
                RunParadigm::Field(_) => "field_alignment".into(),
            },
            saturation: SaturationPolicy::Report,
            integrator_until_s: None,
            gravity_offset_rad: vec![[0.0; 2]; n_agents],
            weights: WeightOverride::default(),
            velocity_cutoff_hz: None,
            delay: None,
        }
    }
}

/// Errors building or running the loop.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    /// Controller design failed.
    #[error("agent `{agent}`: {source}")]
    Design {
        agent: String,
        #[source]
        source: DesignError,
    },
    /// Allocation failed.
    #[error("allocation: {0}")]
    Allocation(#[from] AllocationError),
    /// Paradigm and strategy do not fit.
    #[error("{0}")]
    Mismatch(String),
}

/// The controller of all agents.
pub struct Controller {
    /// Controllers, one per agent.
    pub controllers: Vec<AgentController>,
    setup: Setup,
    model: FieldModel,
    allocator: Allocator,
    paradigm: RunParadigm,
    policy: SaturationPolicy,
    limits: Vec<f64>,
    integrator_until_s: Option<f64>,
    tasks: Vec<AgentTask>,
    out: Allocation,
    cmd: Vec<f64>,
    /// Setpoints per agent `[α_SP, β_SP, α̇_SP, β̇_SP]`.
    pub setpoints: Vec<[f64; 4]>,
    active_tasks: Vec<AgentTask>,
    /// Per agent controller output `(u_α, u_β)` of the last step.
    pub outputs: Vec<[f64; 2]>,
    shadow: Option<(Allocator, Allocation)>,
    delay: DelayCompensation,
    /// The command delay in use (s).
    command_delay_s: f64,
    /// Per agent, the last horizon estimate (s; NaN before the first).
    horizons_s: Vec<f64>,
    /// Per agent, this step predicted (its smoothed horizon is over the tolerated delay).
    predicting: Vec<bool>,
    /// Per agent, the smoothed horizon the switch looks at (s; NaN before the first).
    smoothed_s: Vec<f64>,
    /// Control period (s).
    period_s: f64,
}

/// The design of agent `k`'s planes (both alike) under `cfg`: what [`Controller::new`]
/// installs, for a caller that needs the model (the learning control's lifted model).
pub fn plane_design(setup: &Setup, cfg: &LoopConfig, k: usize) -> Result<PlaneDesign, LoopError> {
    let sys = &setup.system;
    let g = (sys.gravity_m_s2.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let a = &setup.agents[k];
    let input = match cfg.paradigm {
        RunParadigm::Torque => ModelInput::Torque,
        RunParadigm::Field(b) => ModelInput::Field { field_t: b },
    };
    let w = weights_for(&a.agent, input, cfg.weights.or(setup.control.weights));
    design_plane(&a.agent, input, g, sys.control_rate_hz, &w).map_err(|e| LoopError::Design {
        agent: a.name.clone(),
        source: e,
    })
}

impl Controller {
    /// Design the controllers and build the allocator.
    pub fn new(
        setup: &Setup,
        controller_model: FieldModel,
        cfg: &LoopConfig,
    ) -> Result<Controller, LoopError> {
        let allocator = Allocator::by_name(&cfg.allocation)?;
        let want = match cfg.paradigm {
            RunParadigm::Torque => crate::allocation::Paradigm::Torque,
            RunParadigm::Field(_) => crate::allocation::Paradigm::Field,
        };
        if allocator.strategy().paradigm() != want {
            return Err(LoopError::Mismatch(format!(
                "allocation `{}` does not serve the {} paradigm — use {}",
                cfg.allocation,
                if want == crate::allocation::Paradigm::Torque {
                    "torque"
                } else {
                    "field"
                },
                if want == crate::allocation::Paradigm::Torque {
                    "one_step (or torque_one_step, two_step, multi_step*)"
                } else {
                    "field_alignment"
                }
            )));
        }
        let sys = &setup.system;
        let delay = cfg.delay.unwrap_or(setup.control.delay);
        let mut controllers = Vec::new();
        for k in 0..setup.agents.len() {
            let d = plane_design(setup, cfg, k)?;
            let limit = match cfg.paradigm {
                RunParadigm::Torque => 0.02,
                RunParadigm::Field(_) => 0.5,
            };
            let mut pa = PlaneController::new(&d, limit);
            let mut pb = PlaneController::new(&d, limit);
            if delay.predictor {
                pa.enable_predictor(&d, sys.driver_bandwidth_hz);
                pb.enable_predictor(&d, sys.driver_bandwidth_hz);
            }
            pa.set_velocity_cutoff(cfg.velocity_cutoff_hz);
            pb.set_velocity_cutoff(cfg.velocity_cutoff_hz);
            if let Some(off) = cfg.gravity_offset_rad.get(k) {
                pa.offset_rad = off[0];
                pb.offset_rad = off[1];
            }
            controllers.push(AgentController {
                alpha: pa,
                beta: pb,
            });
        }
        let n = sys.coils.len();
        let na = setup.agents.len();
        let placeholder = AgentTask::Torque(TorqueTask {
            magnet_m: Default::default(),
            alpha: 0.0,
            beta: 0.0,
            lever_m: 0.0,
            moment_am2: 1.0,
            torque_body_nm: [0.0; 2],
        });
        Ok(Controller {
            controllers,
            setup: setup.clone(),
            model: controller_model,
            allocator,
            paradigm: cfg.paradigm,
            policy: cfg.saturation,
            limits: sys.max_currents_a(),
            integrator_until_s: cfg.integrator_until_s,
            tasks: vec![placeholder; na],
            out: Allocation::default(),
            cmd: vec![0.0; n],
            setpoints: vec![[0.0; 4]; na],
            active_tasks: Vec::with_capacity(na),
            outputs: vec![[0.0; 2]; na],
            shadow: None,
            delay,
            command_delay_s: delay.command_delay_s.unwrap_or(0.0),
            horizons_s: vec![f64::NAN; na],
            predicting: vec![false; na],
            smoothed_s: vec![f64::NAN; na],
            period_s: 1.0 / sys.control_rate_hz,
        })
    }

    /// The backend's command delay (s; NaN: it cannot tell), used unless the configuration
    /// gives one.
    pub fn set_backend_command_delay(&mut self, delay_s: f64) {
        if self.delay.command_delay_s.is_none() && delay_s.is_finite() && delay_s >= 0.0 {
            self.command_delay_s = delay_s;
        }
    }

    /// Per agent, the horizon estimate of the last step (s; NaN without a predictor or
    /// before the first step; predicted only when over the tolerated delay).
    pub fn horizons_s(&self) -> &[f64] {
        &self.horizons_s
    }

    /// Per agent, whether the last step acted on the prediction.
    pub fn predicting(&self) -> &[bool] {
        &self.predicting
    }

    /// The delay compensation in use, in words (the run log).
    pub fn describe_delay(&self) -> String {
        if !self.delay.predictor {
            return "delay compensation off (the gains act on the measured state)".into();
        }
        let err = if self.delay.estimate_error != 0.0 {
            format!(", the estimate × {:.2}", 1.0 + self.delay.estimate_error)
        } else {
            String::new()
        };
        let what = match self.delay.fixed_s {
            Some(h) => format!(
                "delay compensation: a fixed horizon of {:.1} ms{err}",
                1e3 * h
            ),
            None => format!(
                "delay compensation: each frame's age + {:.1} ms command delay{err}",
                1e3 * self.command_delay_s
            ),
        };
        format!(
            "{what}, predicted when over {:.1} ms",
            1e3 * self.delay.tolerated_s
        )
    }

    /// The horizon of agent `k` for this measurement: the frame's age plus the command
    /// delay (or the fixed one), × (1 + estimate error); an age the clocks cannot give
    /// keeps the last valid horizon.
    fn horizon_s(&mut self, k: usize, meas: &Measurement) -> f64 {
        if !self.delay.predictor {
            return f64::NAN;
        }
        let h = match self.delay.fixed_s {
            Some(h) => h,
            None => {
                let age = meas.capture_clock_s - meas.agent_capture_s[k];
                if age.is_finite() && (0.0..MAX_FRAME_AGE_S).contains(&age) {
                    age + self.command_delay_s
                } else {
                    return self.horizons_s[k];
                }
            }
        };
        let h = h * (1.0 + self.delay.estimate_error);
        self.horizons_s[k] = h;
        // a delay the paper's controller absorbs is not predicted: the switch looks at the
        // smoothed horizon, with hysteresis (a delay near the threshold does not toggle it)
        let s = &mut self.smoothed_s[k];
        *s = if s.is_finite() {
            let a = (self.period_s / HORIZON_SMOOTHING_S).min(1.0);
            *s + a * (h - *s)
        } else {
            h
        };
        let tol = self.delay.tolerated_s;
        let on = if self.predicting[k] {
            *s > tol - TOLERANCE_HYSTERESIS_S
        } else {
            *s > tol + TOLERANCE_HYSTERESIS_S
        };
        if on {
            h
        } else {
            f64::NAN
        }
    }

    /// The generalised forces `(Q_α, Q_β)` (N·m) the other active agents' magnets exert on
    /// agent `k`'s, at the angles the gains acted on (the prediction, with a predictor).
    fn interaction_q(&self, k: usize, meas: &Measurement, active: &[bool]) -> [f64; 2] {
        let pose = |j: usize| {
            let c = &self.controllers[j];
            let (a, b) = (
                c.alpha.acted_state()[0] + c.alpha.offset_rad,
                c.beta.acted_state()[0] + c.beta.offset_rad,
            );
            let ag = &self.setup.agents[j];
            let n = dipole_axis(a, b);
            (
                a,
                b,
                meas.pivots_m[j] + ag.agent.magnet_lever_m * n,
                ag.signed_moment() * n,
            )
        };
        let (a, b, p, m) = pose(k);
        let (mut f, mut tau) = (Vector3::zeros(), Vector3::zeros());
        for j in (0..self.controllers.len()).filter(|&j| j != k && active[j]) {
            let (_, _, pj, mj) = pose(j);
            let (fj, tj) = dipole_pair_force_torque(&pj, &mj, &p, &m);
            f += fj;
            tau += tj;
        }
        actuator_generalised_forces(a, b, self.setup.agents[k].agent.magnet_lever_m, &tau, &f)
    }

    /// A tick without a control step (a held command, a stale measurement): the
    /// predictors' histories advance with the outputs that stay on.
    pub fn hold_step(&mut self) {
        for (c, u) in self.controllers.iter_mut().zip(&self.outputs) {
            c.hold(*u);
        }
    }

    /// The last allocation.
    pub fn allocation(&self) -> &Allocation {
        &self.out
    }

    /// Compute a second strategy on the same tasks every tick, without applying it (the
    /// paper's allocation comparison on one run); `None` turns it off.
    pub fn set_shadow(&mut self, strategy: Option<&str>) -> Result<(), LoopError> {
        self.shadow = match strategy {
            None => None,
            Some(name) => {
                let a = Allocator::by_name(name)?;
                if a.strategy().paradigm() != self.allocator.strategy().paradigm() {
                    return Err(LoopError::Mismatch(format!(
                        "shadow allocation `{name}` serves another paradigm than `{}`",
                        self.allocator.strategy().name()
                    )));
                }
                Some((a, Allocation::default()))
            }
        };
        Ok(())
    }

    /// ‖i‖₂ of the shadow strategy at the last step (NaN when there is none).
    pub fn shadow_norm2_a(&self) -> f64 {
        self.shadow
            .as_ref()
            .map(|(_, o)| o.norm2_a)
            .unwrap_or(f64::NAN)
    }

    /// Fill the per-agent and allocation parts of a recorder sample from the last step.
    pub fn fill_sample(&self, s: &mut super::sample::TickSample) {
        s.strategy = self.allocator.strategy().name();
        s.policy = self.policy.name();
        s.field_paradigm = matches!(self.paradigm, RunParadigm::Field(_));
        s.shadow = self
            .shadow
            .as_ref()
            .map(|(a, _)| a.strategy().name())
            .unwrap_or("");
        s.condition = self.out.svd.condition_number;
        s.infeasible = self.out.infeasible;
        s.norm_inf_a = self.out.norm_inf_a;
        s.alloc_a = self.out.currents_a;
        for (l, v) in s.limits_a.iter_mut().zip(&self.limits) {
            *l = *v;
        }
        let mut slot = 0;
        for k in 0..self.controllers.len().min(s.agents.len()) {
            let c = &self.controllers[k];
            let a = &mut s.agents[k];
            let (va, vb) = (c.alpha.velocity_estimate(), c.beta.velocity_estimate());
            a.rate_rad_s = [va[0], vb[0], va[1], vb[1]];
            a.setpoint = self.setpoints[k];
            a.output = self.outputs[k];
            a.integrator = [c.alpha.integrator_value(), c.beta.integrator_value()];
            a.integrator_on = c.alpha.mode == IntegratorMode::Enabled;
            let (magnet, lever, moment, field) = match &self.tasks[k] {
                AgentTask::Torque(t) => (t.magnet_m, t.lever_m, t.moment_am2, 0.0),
                AgentTask::Field(t) => (t.magnet_m, 0.0, 0.0, t.field_t),
            };
            a.magnet_m = [magnet.x, magnet.y, magnet.z];
            a.lever_m = lever;
            a.moment_am2 = moment;
            a.field_cmd_t = field;
            // the allocation's agents are the active ones, in order
            a.field_t = if a.active && slot < self.out.n_agents {
                slot += 1;
                self.out.agents[slot - 1].field_t
            } else {
                [f64::NAN; 3]
            };
        }
    }

    /// The paradigm.
    pub fn paradigm(&self) -> RunParadigm {
        self.paradigm
    }

    /// Current limits the allocation uses (A), one per coil.
    pub fn limits(&self) -> &[f64] {
        &self.limits
    }

    /// Set the current limits the allocation uses (A).
    pub fn set_limits(&mut self, limits_a: &[f64]) {
        self.limits.copy_from_slice(limits_a);
    }

    /// One control step from a measurement; only agents with `active[k]` are allocated
    /// (tripped agents get no current). On an allocation error the command is zero.
    pub fn control_step(
        &mut self,
        t_s: f64,
        meas: &Measurement,
        active: &[bool],
    ) -> Result<&[f64], LoopError> {
        self.active_tasks.clear();
        for k in 0..self.controllers.len() {
            let c = &mut self.controllers[k];
            // integrator schedule: on from release until `integrator_until_s`, then held
            if let Some(until) = self.integrator_until_s {
                let mode = if !meas.released[k] {
                    IntegratorMode::Disabled
                } else if t_s < until {
                    IntegratorMode::Enabled
                } else {
                    IntegratorMode::Held
                };
                c.set_integrator_mode(mode);
            }
            let m = meas.angles_rad[k];
            let horizon = self.horizon_s(k, meas);
            self.predicting[k] = horizon.is_finite();
            let c = &mut self.controllers[k];
            let u = c.step(&m, meas.agent_capture_s[k], &self.setpoints[k], horizon);
            let a = &self.setup.agents[k];
            let magnet = magnet_position(&meas.pivots_m[k], a.agent.magnet_lever_m, m[0], m[1]);
            self.tasks[k] = match self.paradigm {
                RunParadigm::Torque => AgentTask::Torque(TorqueTask {
                    magnet_m: magnet,
                    alpha: m[0],
                    beta: m[1],
                    lever_m: a.agent.magnet_lever_m,
                    moment_am2: a.signed_moment(),
                    torque_body_nm: [u[1], u[0]],
                }),
                RunParadigm::Field(b) => AgentTask::Field(FieldTask {
                    magnet_m: magnet,
                    field_t: b * a.polarity,
                    u_alpha: u[0],
                    u_beta: u[1],
                }),
            };
            self.outputs[k] = u;
        }
        let cancel = self.delay.interaction && self.paradigm == RunParadigm::Torque;
        for k in 0..self.controllers.len() {
            if !active[k] {
                continue;
            }
            // with the prediction only: below the tolerated delay the controller is the paper's
            if cancel && self.predicting[k] {
                let q = self.interaction_q(k, meas, active);
                if let AgentTask::Torque(t) = &mut self.tasks[k] {
                    t.torque_body_nm[0] -= q[1];
                    t.torque_body_nm[1] -= q[0];
                }
            }
            self.active_tasks.push(self.tasks[k]);
        }
        if self.active_tasks.is_empty() {
            self.cmd.fill(0.0);
            return Ok(&self.cmd);
        }
        if let Some((a, o)) = &mut self.shadow {
            if a.allocate(
                &self.model,
                &self.active_tasks,
                &self.limits,
                SaturationPolicy::Report,
                o,
            )
            .is_err()
            {
                o.norm2_a = f64::NAN;
            }
        }
        match self.allocator.allocate(
            &self.model,
            &self.active_tasks,
            &self.limits,
            self.policy,
            &mut self.out,
        ) {
            Ok(()) => {
                self.cmd.copy_from_slice(self.out.currents());
                Ok(&self.cmd)
            }
            Err(e) => {
                // a failed allocation (NaN, singular pose) must not leave currents on
                self.cmd.fill(0.0);
                Err(e.into())
            }
        }
    }
}
