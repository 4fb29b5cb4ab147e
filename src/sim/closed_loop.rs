//! The closed loop on the simulated rig without scripting (`emns simulate`): per control
//! period, measure → LQRI per agent → allocation with the controller's calibration →
//! limits → drivers. The runtime issue moves this tick into `runtime`.

use super::rig::{Rig, SimOptions};
use super::setup::Setup;
use crate::allocation::{
    AgentTask, Allocation, AllocationError, Allocator, FieldTask, SaturationPolicy, TorqueTask,
};
use crate::control::design::{default_weights, design_plane, DesignError, Weights};
use crate::control::lqri::{AgentController, IntegratorMode, PlaneController};
use crate::magnetics::FieldModel;
use crate::plant::kinematics::magnet_position;
use crate::plant::linear::ModelInput;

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
    /// LQR weights override (default per paradigm).
    pub weights: Option<Weights>,
    /// Velocity filter cut-off (Hz), `None` = raw finite differences.
    pub velocity_cutoff_hz: Option<f64>,
}

/// One tick's record.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TickRecord {
    /// Time (s).
    pub t_s: f64,
    /// Per agent true `[α, β, φ, θ]`.
    pub true_rad: Vec<[f64; 4]>,
    /// Per agent measured angles.
    pub meas_rad: Vec<[f64; 4]>,
    /// Per agent controller output `(u_α, u_β)`: torques (N·m) or field angles (rad).
    pub output: Vec<[f64; 2]>,
    /// Commanded currents (A).
    pub i_cmd_a: Vec<f64>,
    /// Actual currents (A).
    pub i_a: Vec<f64>,
    /// Saturation flags.
    pub sat: Vec<bool>,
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

/// The closed loop.
pub struct ClosedLoop {
    /// The rig.
    pub rig: Rig,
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
    /// Pivot positions the controller uses (m), per agent.
    pub pivots: Vec<nalgebra::Vector3<f64>>,
    meas: Vec<[f64; 4]>,
    released: Vec<bool>,
    record: TickRecord,
}

impl ClosedLoop {
    /// Build controllers, allocator and rig.
    pub fn new(
        setup: &Setup,
        controller_model: FieldModel,
        true_model: FieldModel,
        cfg: &LoopConfig,
        opts: SimOptions,
    ) -> Result<ClosedLoop, LoopError> {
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
        let g = (sys.gravity_m_s2.iter().map(|v| v * v).sum::<f64>()).sqrt();
        let mut controllers = Vec::new();
        for (k, a) in setup.agents.iter().enumerate() {
            let input = match cfg.paradigm {
                RunParadigm::Torque => ModelInput::Torque,
                RunParadigm::Field(b) => ModelInput::Field { field_t: b },
            };
            let w = cfg
                .weights
                .unwrap_or_else(|| default_weights(&a.agent, input));
            let d = design_plane(&a.agent, input, g, sys.control_rate_hz, &w).map_err(|e| {
                LoopError::Design {
                    agent: a.name.clone(),
                    source: e,
                }
            })?;
            let limit = match cfg.paradigm {
                RunParadigm::Torque => 0.02,
                RunParadigm::Field(_) => 0.5,
            };
            let mut pa = PlaneController::new(&d, limit);
            let mut pb = PlaneController::new(&d, limit);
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
        Ok(ClosedLoop {
            rig: Rig::new(setup, true_model, opts),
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
            pivots: setup.agents.iter().map(|a| a.pivot_m).collect(),
            meas: vec![[0.0; 4]; na],
            released: vec![false; na],
            record: TickRecord {
                true_rad: vec![[0.0; 4]; na],
                meas_rad: vec![[0.0; 4]; na],
                output: vec![[0.0; 2]; na],
                i_cmd_a: vec![0.0; n],
                i_a: vec![0.0; n],
                sat: vec![false; n],
                t_s: 0.0,
            },
        })
    }

    /// The last tick's record.
    pub fn record(&self) -> &TickRecord {
        &self.record
    }

    /// The last allocation.
    pub fn allocation(&self) -> &Allocation {
        &self.out
    }

    /// The controller's half of a tick (the same code will run on hardware): measured
    /// angles per agent → LQRI → allocation with the controller's calibration → currents.
    /// Does not allocate. On an allocation error the command is zero.
    pub fn control_step(
        &mut self,
        t_s: f64,
        meas: &[[f64; 4]],
        released: &[bool],
    ) -> Result<&[f64], LoopError> {
        for k in 0..self.controllers.len() {
            let c = &mut self.controllers[k];
            // integrator schedule: on from release until `integrator_until_s`, then held
            if let Some(until) = self.integrator_until_s {
                let mode = if !released[k] {
                    IntegratorMode::Disabled
                } else if t_s < until {
                    IntegratorMode::Enabled
                } else {
                    IntegratorMode::Held
                };
                c.set_integrator_mode(mode);
            }
            let m = meas[k];
            let u = c.step(&m, &self.setpoints[k]);
            let a = &self.setup.agents[k];
            let magnet = magnet_position(&self.pivots[k], a.agent.magnet_lever_m, m[0], m[1]);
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
            self.record.output[k] = u;
        }
        match self.allocator.allocate(
            &self.model,
            &self.tasks,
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

    /// One control period: measure, control, drive the rig.
    pub fn tick(&mut self) -> Result<(), LoopError> {
        let t = self.rig.time_s();
        self.record.t_s = t;
        for k in 0..self.controllers.len() {
            self.meas[k] = self.rig.measure(k);
            self.released[k] = self.rig.released(k);
            self.pivots[k] = self.rig.pivot(k);
            self.record.true_rad[k] = self.rig.true_angles(k);
        }
        let meas = std::mem::take(&mut self.meas);
        let released = std::mem::take(&mut self.released);
        let r = self.control_step(t, &meas, &released).map(|_| ());
        self.meas = meas;
        self.released = released;
        for k in 0..self.controllers.len() {
            self.record.meas_rad[k] = self.meas[k];
        }
        self.record.i_cmd_a.copy_from_slice(&self.cmd);
        self.record.i_a.copy_from_slice(self.rig.currents_a());
        self.record.sat.copy_from_slice(self.out.saturation_flags());
        self.rig.advance(&self.cmd);
        r
    }
}
