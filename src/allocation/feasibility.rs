//! Feasibility margins (paper, "Expansion of Effective Workspace" and its multi-agent
//! counterpart) and workspace maps over lines and grids.
//!
//! - Torque: `FM_τ(p) = ī − max_{‖τ‖∞ ≤ τ̄} ‖(J M A(p))^† τ‖∞`, evaluated in closed form as
//!   `ī − τ̄ · max_k Σ_j |P_kj|` with `P = (J M A)^†` (the max of a linear map's ∞-norm over a
//!   box is attained at a vertex, the sign pattern of row k).
//! - Field: `FM_b(p) = ī − ‖A_b(p)^† b‖∞` with `b = |b| e_z` (the task set is one point).
//! - Two agents: the same with the stacked matrices, the second agent fixed at `p̄₂`.
//!
//! The dipole is upright (`m = |m| e_z`, α = β = 0) as in the paper, or tilted to a given
//! (α, β) ([`MarginEvaluator::tilted`]: torque rows of `R J M` in the body frame, field along
//! `m̂(α, β)`) for the paper's ±5° worst case; positions are magnet positions. A fixed task
//! offset `t₀` (e.g. compensating the other magnet's interaction torque) enters as
//! `need_k = |(P t₀)_k| + τ̄ Σ_j |P_kj|` ([`MarginEvaluator::margin_with_offset`]). With per-coil limits the margin is `min_k (ī_k − …)`. A calibration's offset
//! background is not part of the linear maps and is ignored here.

use super::linalg::Mat;
use crate::magnetics::wrench::m_full;
use crate::magnetics::{ActuationMatrix, FieldModel};
use crate::plant::kinematics::{dipole_axis, jacobian, rotation_t};
use nalgebra::{SMatrix, Vector3};
use rayon::prelude::*;

/// Which margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MarginKind {
    /// `FM_τ` with torque bound τ̄ (N·m).
    Torque {
        /// Dipole moment |m| (A·m²).
        moment_am2: f64,
        /// Pivot → magnet distance ℓ_m (m).
        lever_m: f64,
        /// Torque bound τ̄ per component (N·m).
        tau_max_nm: f64,
    },
    /// `FM_b` with field magnitude |b| (T).
    Field {
        /// Field magnitude (T).
        field_t: f64,
    },
}

/// Margin evaluator with its scratch (one per thread).
#[derive(Clone, Debug)]
pub struct MarginEvaluator {
    kind: MarginKind,
    /// Per-coil current limits ī_k (A).
    limits_a: Vec<f64>,
    /// `X` block (2×8 for torque: rows x, y of `J M` upright; 3×8 for field: `[I₃ 0]`).
    x: SMatrix<f64, 3, 8>,
    rows_per_agent: usize,
    /// Field direction of the field task (unit, W).
    b_dir: Vector3<f64>,
    second: Option<ActuationMatrix>,
    k: Mat,
    p: Mat,
}

impl MarginEvaluator {
    /// A new evaluator; `second_agent_m` fixes a second agent's magnet position.
    pub fn new(
        model: &FieldModel,
        kind: MarginKind,
        limits_a: &[f64],
        second_agent_m: Option<[f64; 3]>,
    ) -> MarginEvaluator {
        Self::tilted(model, kind, limits_a, second_agent_m, 0.0, 0.0)
    }

    /// An evaluator for a dipole tilted to (α, β) (rad); `new` is (0, 0).
    pub fn tilted(
        model: &FieldModel,
        kind: MarginKind,
        limits_a: &[f64],
        second_agent_m: Option<[f64; 3]>,
        alpha: f64,
        beta: f64,
    ) -> MarginEvaluator {
        let mut x = SMatrix::<f64, 3, 8>::zeros();
        let axis = dipole_axis(alpha, beta);
        let rows_per_agent = match kind {
            MarginKind::Torque {
                moment_am2,
                lever_m,
                ..
            } => {
                // body frame τ_B = R J M: the third row is identically zero (torque ⟂ m)
                let jm = rotation_t(alpha, beta).transpose()
                    * jacobian(lever_m, alpha, beta)
                    * m_full(&(moment_am2 * axis));
                x.copy_from(&jm);
                2
            }
            MarginKind::Field { .. } => {
                for r in 0..3 {
                    x[(r, r)] = 1.0;
                }
                3
            }
        };
        MarginEvaluator {
            kind,
            limits_a: limits_a.to_vec(),
            x,
            rows_per_agent,
            b_dir: axis,
            second: second_agent_m.map(|p| model.actuation_matrix(&p)),
            k: Mat::zeros(0, 0),
            p: Mat::zeros(0, 0),
        }
    }

    fn fill_rows(&mut self, row0: usize, a: &ActuationMatrix, n: usize) {
        for r in 0..self.rows_per_agent {
            for c in 0..n {
                let mut v = 0.0;
                for q in 0..8 {
                    v += self.x[(r, q)] * a[(q, c)];
                }
                self.k.set(row0 + r, c, v);
            }
        }
    }

    /// The margin (A) at magnet position `p` (negative = infeasible), from `A(p)`.
    pub fn margin_from_matrix(&mut self, a: &ActuationMatrix, n: usize) -> f64 {
        self.margin_from_matrix_offset(a, n, &[])
    }

    /// The torque margin with a fixed task offset `t₀` (body-frame N·m, two per agent, the
    /// second agent's after the first's), from `A(p)`.
    pub fn margin_with_offset(&mut self, model: &FieldModel, p: &[f64; 3], t0: &[f64]) -> f64 {
        let a = model.actuation_matrix(p);
        self.margin_from_matrix_offset(&a, model.n_coils(), t0)
    }

    fn margin_from_matrix_offset(&mut self, a: &ActuationMatrix, n: usize, t0: &[f64]) -> f64 {
        let agents = if self.second.is_some() { 2 } else { 1 };
        let rows = self.rows_per_agent * agents;
        self.k.reset(rows, n);
        self.fill_rows(0, a, n);
        if let Some(a2) = self.second {
            self.fill_rows(self.rows_per_agent, &a2, n);
        }
        let info = self.k.pinv_into(super::DEFAULT_RCOND, &mut self.p);
        if info.rank < rows.min(n) || !info.sigma_max.is_finite() {
            return f64::NEG_INFINITY;
        }
        let mut margin = f64::INFINITY;
        for k in 0..n {
            let need = match self.kind {
                MarginKind::Torque { tau_max_nm, .. } => {
                    let row = self.p.row(k);
                    let offset: f64 = row.iter().zip(t0).map(|(p, t)| p * t).sum();
                    offset.abs() + tau_max_nm * row.iter().map(|v| v.abs()).sum::<f64>()
                }
                MarginKind::Field { field_t } => {
                    // b = |b| m̂ at every agent: the columns of P along m̂
                    let mut s = 0.0;
                    for a in 0..agents {
                        for r in 0..3 {
                            s += self.p.get(k, a * 3 + r) * self.b_dir[r] * field_t;
                        }
                    }
                    s.abs()
                }
            };
            margin = margin.min(self.limits_a[k] - need);
        }
        margin
    }

    /// The margin (A) at magnet position `p`.
    pub fn margin(&mut self, model: &FieldModel, p: &[f64; 3]) -> f64 {
        let a = model.actuation_matrix(p);
        self.margin_from_matrix(&a, model.n_coils())
    }
}

/// Evaluate the margin at many points in parallel (rayon), calling `progress(done)` now
/// and then (from worker threads).
pub fn margin_map(
    model: &FieldModel,
    kind: MarginKind,
    limits_a: &[f64],
    second_agent_m: Option<[f64; 3]>,
    points: &[[f64; 3]],
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<f64> {
    const CHUNK: usize = 4096;
    let proto = MarginEvaluator::new(model, kind, limits_a, second_agent_m);
    let mut out = vec![0.0; points.len()];
    out.par_chunks_mut(CHUNK)
        .zip(points.par_chunks(CHUNK))
        .for_each_init(
            || proto.clone(),
            |ev, (o, pts)| {
                for (v, p) in o.iter_mut().zip(pts) {
                    *v = ev.margin(model, p);
                }
                progress(pts.len() as u64);
            },
        );
    out
}
