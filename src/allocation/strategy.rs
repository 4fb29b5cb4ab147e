//! Allocation strategies (paper: field-alignment allocation, torque/force one-step
//! allocation, and the alternatives of the allocation appendix and its figure).
//!
//! Every strategy reduces, per agent `a`, to a final linear task `X_a A(p_a) i = t_a`: a
//! known `r_a × 8` map `X_a` applied to the actuation matrix, and a target `t_a`. The stacked
//! task `K i = t` is solved by the pseudo-inverse (and the saturation policy). The offset
//! background of a calibration is removed from the target (`t_a − X_a off(p_a)`).
//!
//! | name | paper expression | `X_a` | `t_a` |
//! |---|---|---|---|
//! | `one_step` | `(J M A)^† τ_c` | `R₁₂ J M` | `τ_B[0..2]` |
//! | `torque_one_step` | `(M_b A_b)^† τ` | `R₁₂ [M_b 0]` | `τ_B[0..2]` |
//! | `two_step` | `A_b^† M_b^† τ` | `[I₃ 0]` | `M_b^† τ_c` |
//! | `multi_step` | `A^† M^† J^† τ_c` | `I₈` | `M^† J^† τ_c` |
//! | `multi_step_a_jm` | `A^† (J M)^† τ_c` | `I₈` | `(J M)^† τ_c` |
//! | `multi_step_ma_j` | `(M A)^† J^† τ_c` | `M` | `J^† τ_c` |
//! | `field_alignment` | `A^† [b_SP; 0]` (one agent, ≥ 8 coils) or `[A_b(p₁); …]^† [b_SP,1; …]` | `I₈` or `[I₃ 0]` | `[b_SP; 0]` or `b_SP` |
//!
//! Torque tasks use the body-frame reduction: `τ_c = Rᵀ τ_B` with `τ_B = (τx, τy, 0)` and
//! `R J M A` has an identically zero third row (every achievable torque is ⟂ m̂, appendix
//! B), so `(J M A)^† τ_c = (R₁₂ J M A)^† τ_B[0..2]` exactly (pinv of `Rᵀ X` is `X^† R`).
//! This keeps the task matrix full row rank and its condition number meaningful.

use super::linalg::Mat;
use super::task::{AgentTask, FieldTask, TorqueTask};
use super::AllocationError;
use crate::magnetics::wrench::{m_b, m_full};
use crate::plant::kinematics::{dipole_axis, jacobian, rotation_t};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// The control paradigm a strategy serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Paradigm {
    /// Torque/force tasks.
    Torque,
    /// Field-alignment tasks.
    Field,
}

/// Relative tolerance of the intermediate pseudo-inverses (`M^†`, `J^†`, …).
const RCOND_INTERNAL: f64 = 1e-10;

/// Scratch space of the intermediate pseudo-inverses (kept by the caller so a strategy
/// never allocates).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    a: Mat,
    b: Mat,
    c: Mat,
}

/// An allocation strategy: how one agent's task becomes rows of the stacked task.
pub trait Strategy: Send + Sync {
    /// The name used on the command line and in scripts.
    fn name(&self) -> &'static str;
    /// The paradigm of the tasks it accepts.
    fn paradigm(&self) -> Paradigm;
    /// Number of task rows this strategy uses for one agent, given the number of agents and
    /// coils.
    fn rows_per_agent(&self, n_agents: usize, n_coils: usize) -> usize;
    /// Write `X_a` (`rows × 8`, into `x` starting at row `row0`) and `t_a` (into `target`,
    /// same rows) for one agent.
    fn agent_block(
        &self,
        task: &AgentTask,
        n_agents: usize,
        n_coils: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        scratch: &mut Scratch,
    ) -> Result<(), AllocationError>;
}

/// All strategy names, default first.
pub const STRATEGY_NAMES: [&str; 7] = [
    "one_step",
    "torque_one_step",
    "two_step",
    "multi_step",
    "multi_step_a_jm",
    "multi_step_ma_j",
    "field_alignment",
];

/// Look a strategy up by name.
pub fn strategy_by_name(name: &str) -> Result<Box<dyn Strategy>, AllocationError> {
    Ok(match name {
        "one_step" => Box::new(OneStep),
        "torque_one_step" => Box::new(TorqueOneStep),
        "two_step" => Box::new(TwoStep),
        "multi_step" => Box::new(MultiStep(MultiOrder::Amj)),
        "multi_step_a_jm" => Box::new(MultiStep(MultiOrder::AJm)),
        "multi_step_ma_j" => Box::new(MultiStep(MultiOrder::MaJ)),
        "field_alignment" => Box::new(FieldAlignment),
        other => {
            return Err(AllocationError::UnknownStrategy {
                name: other.to_string(),
            })
        }
    })
}

fn torque_task(task: &AgentTask, strategy: &'static str) -> Result<TorqueTask, AllocationError> {
    match task {
        AgentTask::Torque(t) => Ok(*t),
        AgentTask::Field(_) => Err(AllocationError::WrongTask {
            strategy,
            expected: "a torque task (alpha, beta, lever_m, moment_am2, torque_body_nm)",
        }),
    }
}

fn field_task(task: &AgentTask, strategy: &'static str) -> Result<FieldTask, AllocationError> {
    match task {
        AgentTask::Field(f) => Ok(*f),
        AgentTask::Torque(_) => Err(AllocationError::WrongTask {
            strategy,
            expected: "a field task (field_t, u_alpha, u_beta)",
        }),
    }
}

/// Signed dipole moment vector `m = moment · m̂(α, β)` (A·m²).
pub fn moment_vector(t: &TorqueTask) -> Vector3<f64> {
    t.moment_am2 * dipole_axis(t.alpha, t.beta)
}

/// Inertial control torque `τ_c = Rᵀ (τx, τy, 0)` (N·m).
pub fn torque_inertial(t: &TorqueTask) -> Vector3<f64> {
    rotation_t(t.alpha, t.beta) * Vector3::new(t.torque_body_nm[0], t.torque_body_nm[1], 0.0)
}

fn put<const R: usize, const C: usize>(dst: &mut Mat, row0: usize, m: &SMatrix<f64, R, C>) {
    for r in 0..R {
        for c in 0..C {
            dst.set(row0 + r, c, m[(r, c)]);
        }
    }
}

fn to_mat<const R: usize, const C: usize>(dst: &mut Mat, m: &SMatrix<f64, R, C>) {
    dst.reset(R, C);
    put(dst, 0, m);
}

/// Body-frame torque rows: `X_a = R₁₂ W` for a torque map `W` (3×8, `[b; g]` → τ_c) and
/// `t_a = (τx, τy)`.
fn put_body_rows(
    t: &TorqueTask,
    wrench_map: &SMatrix<f64, 3, 8>,
    row0: usize,
    x: &mut Mat,
    target: &mut [f64],
) {
    let xm: SMatrix<f64, 2, 8> = r12(t) * wrench_map;
    put(x, row0, &xm);
    target[row0] = t.torque_body_nm[0];
    target[row0 + 1] = t.torque_body_nm[1];
}

/// First two rows of `R = (Rᵀ)ᵀ`.
fn r12(t: &TorqueTask) -> SMatrix<f64, 2, 3> {
    let rt = rotation_t(t.alpha, t.beta);
    let r: Matrix3<f64> = rt.transpose();
    r.fixed_rows::<2>(0).into_owned()
}

/// `(J M A)^†` one-step allocation (default; paper eq. one-step with Jacobian).
pub struct OneStep;

impl Strategy for OneStep {
    fn name(&self) -> &'static str {
        "one_step"
    }
    fn paradigm(&self) -> Paradigm {
        Paradigm::Torque
    }
    fn rows_per_agent(&self, _: usize, _: usize) -> usize {
        2
    }
    fn agent_block(
        &self,
        task: &AgentTask,
        _: usize,
        _: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        _: &mut Scratch,
    ) -> Result<(), AllocationError> {
        let t = torque_task(task, self.name())?;
        let wrench_map = jacobian(t.lever_m, t.alpha, t.beta) * m_full(&moment_vector(&t));
        put_body_rows(&t, &wrench_map, row0, x, target);
        Ok(())
    }
}

/// `(M_b A_b)^†` torque-only one-step allocation (paper eq. one-step, appendix D).
pub struct TorqueOneStep;

impl Strategy for TorqueOneStep {
    fn name(&self) -> &'static str {
        "torque_one_step"
    }
    fn paradigm(&self) -> Paradigm {
        Paradigm::Torque
    }
    fn rows_per_agent(&self, _: usize, _: usize) -> usize {
        2
    }
    fn agent_block(
        &self,
        task: &AgentTask,
        _: usize,
        _: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        _: &mut Scratch,
    ) -> Result<(), AllocationError> {
        let t = torque_task(task, self.name())?;
        let mut mb8 = SMatrix::<f64, 3, 8>::zeros();
        mb8.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&m_b(&moment_vector(&t)));
        put_body_rows(&t, &mb8, row0, x, target);
        Ok(())
    }
}

/// `A_b^† M_b^† τ` two-step allocation (paper eq. two-step): the minimum-norm field ⟂ m,
/// then the currents of that field.
pub struct TwoStep;

impl Strategy for TwoStep {
    fn name(&self) -> &'static str {
        "two_step"
    }
    fn paradigm(&self) -> Paradigm {
        Paradigm::Torque
    }
    fn rows_per_agent(&self, _: usize, _: usize) -> usize {
        3
    }
    fn agent_block(
        &self,
        task: &AgentTask,
        _: usize,
        _: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        _: &mut Scratch,
    ) -> Result<(), AllocationError> {
        let t = torque_task(task, self.name())?;
        let m = moment_vector(&t);
        let m2 = m.norm_squared();
        if m2 == 0.0 {
            return Err(AllocationError::Singular {
                what: "two_step: the dipole moment is zero, M_b = skew(m) has no pseudo-inverse direction".into(),
            });
        }
        // skew(m)^† = −skew(m)/|m|² (appendix D), so b = −(m × τ)/|m|² = (τ × m)/|m|².
        let b = torque_inertial(&t).cross(&m) / m2;
        for r in 0..3 {
            for c in 0..8 {
                x.set(row0 + r, c, if r == c { 1.0 } else { 0.0 });
            }
            target[row0 + r] = b[r];
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug)]
enum MultiOrder {
    /// `A^† M^† J^† τ_c`: torques → torques/forces → fields/gradients → currents.
    Amj,
    /// `A^† (J M)^† τ_c`.
    AJm,
    /// `(M A)^† J^† τ_c`.
    MaJ,
}

/// The multi-step orders of the allocation-comparison figure.
struct MultiStep(MultiOrder);

impl Strategy for MultiStep {
    fn name(&self) -> &'static str {
        match self.0 {
            MultiOrder::Amj => "multi_step",
            MultiOrder::AJm => "multi_step_a_jm",
            MultiOrder::MaJ => "multi_step_ma_j",
        }
    }
    fn paradigm(&self) -> Paradigm {
        Paradigm::Torque
    }
    fn rows_per_agent(&self, _: usize, _: usize) -> usize {
        match self.0 {
            MultiOrder::MaJ => 6,
            _ => 8,
        }
    }
    fn agent_block(
        &self,
        task: &AgentTask,
        _: usize,
        _: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        s: &mut Scratch,
    ) -> Result<(), AllocationError> {
        let t = torque_task(task, self.name())?;
        let j = jacobian(t.lever_m, t.alpha, t.beta);
        let mm = m_full(&moment_vector(&t));
        let tau = torque_inertial(&t);
        let tau3 = [tau[0], tau[1], tau[2]];
        let mut w = [0.0f64; 8];
        match self.0 {
            MultiOrder::Amj => {
                // f = J^† τ (6), w = M^† f (8)
                to_mat(&mut s.a, &j);
                s.a.pinv_into(RCOND_INTERNAL, &mut s.b);
                let mut f = [0.0f64; 6];
                s.b.mul_vec(&tau3, &mut f);
                to_mat(&mut s.a, &mm);
                s.a.pinv_into(RCOND_INTERNAL, &mut s.c);
                s.c.mul_vec(&f, &mut w);
            }
            MultiOrder::AJm => {
                let jm: SMatrix<f64, 3, 8> = j * mm;
                to_mat(&mut s.a, &jm);
                s.a.pinv_into(RCOND_INTERNAL, &mut s.b);
                s.b.mul_vec(&tau3, &mut w);
            }
            MultiOrder::MaJ => {
                to_mat(&mut s.a, &j);
                s.a.pinv_into(RCOND_INTERNAL, &mut s.b);
                let mut f = [0.0f64; 6];
                s.b.mul_vec(&tau3, &mut f);
                put(x, row0, &mm);
                target[row0..row0 + 6].copy_from_slice(&f);
                return Ok(());
            }
        }
        for r in 0..8 {
            for c in 0..8 {
                x.set(row0 + r, c, if r == c { 1.0 } else { 0.0 });
            }
            target[row0 + r] = w[r];
        }
        Ok(())
    }
}

/// Field alignment (paper eq. field allocation and multi-agent field allocation).
/// One agent on a system with ≥ 8 coils: `A^† [b_SP; 0]` (field and zero gradient). Several
/// agents, or fewer coils than the 8 field/gradient rows (Navion): the stacked field rows
/// `[A_b(p₁); …]^† [b_SP,1; …]`, the paper's multi-agent form and feasibility-margin map.
pub struct FieldAlignment;

impl Strategy for FieldAlignment {
    fn name(&self) -> &'static str {
        "field_alignment"
    }
    fn paradigm(&self) -> Paradigm {
        Paradigm::Field
    }
    fn rows_per_agent(&self, n_agents: usize, n_coils: usize) -> usize {
        if n_agents == 1 && n_coils >= 8 {
            8
        } else {
            3
        }
    }
    fn agent_block(
        &self,
        task: &AgentTask,
        n_agents: usize,
        n_coils: usize,
        row0: usize,
        x: &mut Mat,
        target: &mut [f64],
        _: &mut Scratch,
    ) -> Result<(), AllocationError> {
        let f = field_task(task, self.name())?;
        if f.field_t.is_nan() || f.field_t == 0.0 {
            return Err(AllocationError::Singular {
                what: format!(
                    "field_alignment: field magnitude {} T is not positive",
                    f.field_t
                ),
            });
        }
        let rows = self.rows_per_agent(n_agents, n_coils);
        let b = f.field_setpoint_t();
        for r in 0..rows {
            for c in 0..8 {
                x.set(row0 + r, c, if r == c { 1.0 } else { 0.0 });
            }
            target[row0 + r] = if r < 3 { b[r] } else { 0.0 };
        }
        Ok(())
    }
}
