//! Allocation: turning agents' motion (torque) or magnetic (field) tasks into coil currents.
//!
//! [`Allocator`] owns every buffer an allocation needs, so the runtime can call
//! [`Allocator::allocate`] every tick without touching the heap. Strategies
//! ([`strategy`]) describe the linear task; the pseudo-inverse ([`linalg`]) solves it; the
//! saturation policy ([`saturation`]) enforces the current limits and always reports which
//! coils it limited. Feasibility margins and workspace maps are in [`feasibility`].

pub mod feasibility;
pub mod linalg;
pub mod saturation;
pub mod strategy;
pub mod task;

use crate::magnetics::mpem::{unpack_gradient, MAX_COILS};
use crate::magnetics::{ActuationMatrix, FieldModel};
use linalg::{Mat, SvdInfo, MAX_ROWS};
use nalgebra::Vector3;
pub use saturation::SaturationPolicy;
use saturation::{box_min_norm, BoxScratch};
use strategy::{moment_vector, torque_inertial, Scratch};
pub use strategy::{strategy_by_name, Paradigm, Strategy, STRATEGY_NAMES};
pub use task::{AgentTask, FieldTask, TorqueTask};

/// Maximum number of agents in one allocation.
pub const MAX_AGENTS: usize = 8;

/// Default relative tolerance of the task pseudo-inverse: singular values below
/// `RCOND · σ_max` count as zero (reported as rank deficiency).
pub const DEFAULT_RCOND: f64 = 1e-9;

/// Why an allocation could not be computed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AllocationError {
    /// Unknown strategy name.
    #[error("unknown allocation strategy `{name}` — use one of: {}", STRATEGY_NAMES.join(", "))]
    UnknownStrategy { name: String },
    /// The task kind does not fit the strategy.
    #[error("strategy `{strategy}` needs {expected} for every agent")]
    WrongTask {
        strategy: &'static str,
        expected: &'static str,
    },
    /// A non-finite number in the request or the model at the magnet position.
    #[error("non-finite value: {what} — check the request and that the magnet is not at a source of the field model")]
    NonFinite { what: String },
    /// The task cannot be solved (zero moment or field, coincident agents, …).
    #[error("singular request: {what}")]
    Singular { what: String },
    /// Too many agents or task rows for the fixed-capacity buffers.
    #[error("request too large: {what}")]
    TooLarge { what: String },
}

/// Achieved field, gradient and wrench at one agent's magnet for the allocated currents.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentWrench {
    /// Field at the magnet (T), including a calibration's offset background.
    pub field_t: [f64; 3],
    /// Packed gradient `(gxx, gxy, gxz, gyy, gyz)` (T/m).
    pub gradient_t_per_m: [f64; 5],
    /// Magnetic torque `m × b` (N·m, W frame); zero for field tasks (no moment given).
    pub torque_nm: [f64; 3],
    /// Magnetic force `(m·∇) b` (N, W frame).
    pub force_n: [f64; 3],
    /// Effective torque about the pivot `τ_c = τ + J̃ f` (N·m, W frame).
    pub torque_pivot_nm: [f64; 3],
}

/// The outcome of one allocation (fixed size; read the first `n_coils`/`n_agents` entries).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Allocation {
    /// Number of coils.
    pub n_coils: usize,
    /// Number of agents.
    pub n_agents: usize,
    /// Currents after the saturation policy (A).
    pub currents_a: [f64; MAX_COILS],
    /// The unconstrained pseudo-inverse solution (A).
    pub unconstrained_a: [f64; MAX_COILS],
    /// Per coil: the policy limited this coil (report: the unconstrained current exceeds
    /// the limit; box: the coil sits at its bound).
    pub saturated: [bool; MAX_COILS],
    /// ‖i‖₂ (A).
    pub norm2_a: f64,
    /// ‖i‖∞ (A).
    pub norm_inf_a: f64,
    /// Pseudo-inverse diagnostics of the stacked task matrix.
    pub svd: SvdInfo,
    /// Rank the task should have (rows, or coils if fewer).
    pub expected_rank: usize,
    /// Task error of the delivered currents: torque paradigm ‖τ_c,achieved − τ_c‖ (N·m,
    /// stacked over agents); field paradigm ‖b_achieved − b_SP‖ (T).
    pub residual: f64,
    /// `residual` relative to the requested torque/field norm.
    pub residual_relative: f64,
    /// Box policy only: the task is not achievable within the limits; the least-squares
    /// fallback was used.
    pub infeasible: bool,
    /// The policy used.
    pub policy: Option<SaturationPolicy>,
    /// Per agent achieved field and wrench.
    pub agents: [AgentWrench; MAX_AGENTS],
}

impl Allocation {
    /// Delivered currents (A), `n_coils` entries.
    pub fn currents(&self) -> &[f64] {
        &self.currents_a[..self.n_coils]
    }

    /// Saturation flags, `n_coils` entries.
    pub fn saturation_flags(&self) -> &[bool] {
        &self.saturated[..self.n_coils]
    }

    /// Any coil limited.
    pub fn any_saturated(&self) -> bool {
        self.saturation_flags().iter().any(|&s| s)
    }

    /// The task matrix lost rank (near-singular configuration).
    pub fn rank_deficient(&self) -> bool {
        self.svd.rank < self.expected_rank
    }
}

/// Reusable allocation state (all buffers preallocated; `allocate` does not allocate).
pub struct Allocator {
    strategy: Box<dyn Strategy>,
    /// Relative pseudo-inverse tolerance.
    pub rcond: f64,
    x: Mat,
    k: Mat,
    p: Mat,
    target: [f64; MAX_ROWS],
    scratch: Scratch,
    box_scratch: BoxScratch,
    a_mats: [ActuationMatrix; MAX_AGENTS],
    offsets: [[f64; 8]; MAX_AGENTS],
}

impl Allocator {
    /// An allocator for a strategy.
    pub fn new(strategy: Box<dyn Strategy>) -> Allocator {
        Allocator {
            strategy,
            rcond: DEFAULT_RCOND,
            x: Mat::zeros(0, 0),
            k: Mat::zeros(0, 0),
            p: Mat::zeros(0, 0),
            target: [0.0; MAX_ROWS],
            scratch: Scratch::default(),
            box_scratch: BoxScratch::default(),
            a_mats: [ActuationMatrix::zeros(); MAX_AGENTS],
            offsets: [[0.0; 8]; MAX_AGENTS],
        }
    }

    /// An allocator for a strategy name.
    pub fn by_name(name: &str) -> Result<Allocator, AllocationError> {
        Ok(Allocator::new(strategy_by_name(name)?))
    }

    /// The strategy.
    pub fn strategy(&self) -> &dyn Strategy {
        self.strategy.as_ref()
    }

    /// The stacked task matrix `K` of the last allocation.
    pub fn task_matrix(&self) -> &Mat {
        &self.k
    }

    /// The pseudo-inverse `K^†` of the last allocation.
    pub fn task_pinv(&self) -> &Mat {
        &self.p
    }

    /// The stacked target `t` of the last allocation.
    pub fn task_target(&self) -> &[f64] {
        &self.target[..self.k.rows()]
    }

    /// Evaluate `A(p)` at every agent's magnet and allocate.
    pub fn allocate(
        &mut self,
        model: &FieldModel,
        tasks: &[AgentTask],
        limits_a: &[f64],
        policy: SaturationPolicy,
        out: &mut Allocation,
    ) -> Result<(), AllocationError> {
        if tasks.len() > MAX_AGENTS || tasks.is_empty() {
            return Err(AllocationError::TooLarge {
                what: format!("{} agents; 1..={MAX_AGENTS} supported", tasks.len()),
            });
        }
        for (a, t) in tasks.iter().enumerate() {
            let p = t.magnet_m();
            let pa = [p[0], p[1], p[2]];
            self.a_mats[a] = model.actuation_matrix(&pa);
            self.offsets[a] = model.offset_field_gradient(&pa);
        }
        self.allocate_with_matrices(model.n_coils(), tasks, limits_a, policy, out)
    }

    /// Allocate with `A(p_a)` already in `self` (see [`Allocator::set_actuation`]).
    pub fn allocate_with_matrices(
        &mut self,
        n_coils: usize,
        tasks: &[AgentTask],
        limits_a: &[f64],
        policy: SaturationPolicy,
        out: &mut Allocation,
    ) -> Result<(), AllocationError> {
        let n_agents = tasks.len();
        for (a, t) in tasks.iter().enumerate() {
            if !t.is_finite() {
                return Err(AllocationError::NonFinite {
                    what: format!("agent {a} task"),
                });
            }
            if self.a_mats[a].iter().any(|v| !v.is_finite()) {
                return Err(AllocationError::NonFinite {
                    what: format!("A(p) at agent {a}'s magnet"),
                });
            }
        }
        if limits_a.len() < n_coils
            || limits_a[..n_coils]
                .iter()
                .any(|l| !(l.is_finite() && *l > 0.0))
        {
            return Err(AllocationError::NonFinite {
                what: "current limits (need one positive finite limit per coil)".into(),
            });
        }
        let rpa = self.strategy.rows_per_agent(n_agents, n_coils);
        let rows = rpa * n_agents;
        if rows > MAX_ROWS {
            return Err(AllocationError::TooLarge {
                what: format!(
                    "{rows} task rows ({} × {n_agents} agents); at most {MAX_ROWS}",
                    rpa
                ),
            });
        }
        // per-agent blocks X_a and targets, then K = X A, t ← t − X off
        self.x.reset(rows, 8);
        for (a, t) in tasks.iter().enumerate() {
            self.strategy.agent_block(
                t,
                n_agents,
                n_coils,
                a * rpa,
                &mut self.x,
                &mut self.target,
                &mut self.scratch,
            )?;
        }
        self.k.reset(rows, n_coils);
        for a in 0..n_agents {
            let am = &self.a_mats[a];
            let off = &self.offsets[a];
            for r in a * rpa..(a + 1) * rpa {
                let xr = self.x.row(r);
                let mut toff = 0.0;
                for (q, &xq) in xr.iter().enumerate() {
                    if xq == 0.0 {
                        continue;
                    }
                    toff += xq * off[q];
                    for c in 0..n_coils {
                        let v = self.k.get(r, c) + xq * am[(q, c)];
                        self.k.set(r, c, v);
                    }
                }
                self.target[r] -= toff;
            }
        }
        let svd = self.k.pinv_into(self.rcond, &mut self.p);
        out.n_coils = n_coils;
        out.n_agents = n_agents;
        out.svd = svd;
        out.expected_rank = rows.min(n_coils);
        out.policy = Some(policy);
        self.p.mul_vec(&self.target, &mut out.unconstrained_a);
        out.currents_a = out.unconstrained_a;
        out.saturated = [false; MAX_COILS];
        out.infeasible = false;
        let lim = &limits_a[..n_coils];
        for c in 0..n_coils {
            out.saturated[c] = out.unconstrained_a[c].abs() > lim[c];
        }
        match policy {
            SaturationPolicy::Report => {}
            SaturationPolicy::Clip => {
                for c in 0..n_coils {
                    out.currents_a[c] = out.unconstrained_a[c].clamp(-lim[c], lim[c]);
                }
            }
            SaturationPolicy::Scale => {
                let s = (0..n_coils)
                    .map(|c| lim[c] / out.unconstrained_a[c].abs())
                    .fold(1.0f64, f64::min);
                for c in 0..n_coils {
                    out.currents_a[c] = out.unconstrained_a[c] * s;
                }
            }
            SaturationPolicy::Box => {
                if out.saturation_flags().iter().any(|&s| s) {
                    let o = box_min_norm(
                        &self.k,
                        &self.target[..rows],
                        lim,
                        1e-9,
                        &mut out.currents_a,
                        &mut self.box_scratch,
                    );
                    out.infeasible = o.infeasible || o.iteration_cap_hit;
                    for c in 0..n_coils {
                        out.currents_a[c] = out.currents_a[c].clamp(-lim[c], lim[c]);
                        out.saturated[c] = out.currents_a[c].abs() >= lim[c] * (1.0 - 1e-12);
                    }
                }
            }
        }
        let i = &out.currents_a[..n_coils];
        out.norm2_a = i.iter().map(|v| v * v).sum::<f64>().sqrt();
        out.norm_inf_a = i.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.evaluate_wrenches(tasks, out);
        Ok(())
    }

    /// Store `A(p)` and the offset for agent `a` (for callers that evaluate `A(p)` themselves).
    pub fn set_actuation(&mut self, a: usize, a_mat: &ActuationMatrix, offset: &[f64; 8]) {
        self.a_mats[a] = *a_mat;
        self.offsets[a] = *offset;
    }

    fn evaluate_wrenches(&self, tasks: &[AgentTask], out: &mut Allocation) {
        let n = out.n_coils;
        let mut err2 = 0.0;
        let mut req2 = 0.0;
        for (a, t) in tasks.iter().enumerate() {
            let am = &self.a_mats[a];
            let mut bg = self.offsets[a];
            for (q, v) in bg.iter_mut().enumerate() {
                for c in 0..n {
                    *v += am[(q, c)] * out.currents_a[c];
                }
            }
            let b = Vector3::new(bg[0], bg[1], bg[2]);
            let g = unpack_gradient(&bg[3..]);
            let mut w = AgentWrench {
                field_t: [bg[0], bg[1], bg[2]],
                gradient_t_per_m: [bg[3], bg[4], bg[5], bg[6], bg[7]],
                ..AgentWrench::default()
            };
            match t {
                AgentTask::Torque(tt) => {
                    let m = moment_vector(tt);
                    let tau = m.cross(&b);
                    let f = g * m;
                    let tc = tau
                        + crate::plant::kinematics::jacobian_tilde(tt.lever_m, tt.alpha, tt.beta)
                            * f;
                    w.torque_nm = [tau[0], tau[1], tau[2]];
                    w.force_n = [f[0], f[1], f[2]];
                    w.torque_pivot_nm = [tc[0], tc[1], tc[2]];
                    let want = torque_inertial(tt);
                    // the strategy's own task: torque-only strategies ignore the force
                    let got = match self.strategy.name() {
                        "torque_one_step" | "two_step" => tau,
                        _ => tc,
                    };
                    err2 += (got - want).norm_squared();
                    req2 += want.norm_squared();
                }
                AgentTask::Field(ft) => {
                    let want = ft.field_setpoint_t();
                    err2 += (b - want).norm_squared();
                    req2 += want.norm_squared();
                }
            }
            out.agents[a] = w;
        }
        out.residual = err2.sqrt();
        out.residual_relative = if req2 > 0.0 {
            (err2 / req2).sqrt()
        } else {
            0.0
        };
    }
}
