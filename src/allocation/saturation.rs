//! Saturation policies. Current limits are never applied silently: every policy reports
//! per coil whether it limited that coil.
//!
//! - `report`: the unconstrained solution, flags where it exceeds the limit.
//! - `clip`: each coil clamped to its limit (changes the wrench direction).
//! - `scale`: all currents scaled by one factor ≤ 1 (keeps the direction, shrinks the task).
//! - `box`: the exact minimum-norm currents with `K i = t` and `|i_k| ≤ ī_k` (primal
//!   active-set QP); when no such currents exist, the least-squares task solution under the
//!   box (`min ‖K i − t‖`), flagged `infeasible`.

use super::linalg::{Mat, MAX_COLS};

/// A saturation policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SaturationPolicy {
    /// Unconstrained solution plus flags.
    Report,
    /// Clamp each coil.
    Clip,
    /// Uniform scaling.
    Scale,
    /// Exact box-constrained minimum norm.
    Box,
}

/// Policy names as on the command line.
pub const POLICY_NAMES: [&str; 4] = ["report", "clip", "scale", "box"];

impl SaturationPolicy {
    /// Parse a policy name.
    pub fn from_name(name: &str) -> Option<SaturationPolicy> {
        Some(match name {
            "report" => SaturationPolicy::Report,
            "clip" => SaturationPolicy::Clip,
            "scale" => SaturationPolicy::Scale,
            "box" => SaturationPolicy::Box,
            _ => return None,
        })
    }

    /// The policy's name.
    pub fn name(self) -> &'static str {
        match self {
            SaturationPolicy::Report => "report",
            SaturationPolicy::Clip => "clip",
            SaturationPolicy::Scale => "scale",
            SaturationPolicy::Box => "box",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// Scratch of the box QP (kept by the caller; no heap).
#[derive(Clone, Debug, Default)]
pub struct BoxScratch {
    kf: Mat,
    pf: Mat,
}

/// Result of the box QP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxOutcome {
    /// No currents within the box achieve the task; the least-squares fallback was used.
    pub infeasible: bool,
    /// The active-set iterations did not converge within the cap (result is the last
    /// feasible iterate).
    pub iteration_cap_hit: bool,
}

const MAX_ITER: usize = 200;

/// `min ‖i‖ s.t. K i = t, |i_k| ≤ lim_k`; fallback `min ‖K i − t‖ s.t. box`.
/// `i` holds `K.cols()` currents on return.
pub fn box_min_norm(
    k: &Mat,
    t: &[f64],
    lim: &[f64],
    feas_tol: f64,
    i: &mut [f64],
    s: &mut BoxScratch,
) -> BoxOutcome {
    let n = k.cols();
    let mut state = [Bound::Free; MAX_COLS];
    i[..n].fill(0.0);
    // Phase 1: least squares under the box from i = 0 (feasible for the box).
    let cap1 = active_set(k, t, lim, i, &mut state, Phase::LeastSquares, s);
    let tn = t[..k.rows()].iter().map(|v| v * v).sum::<f64>().sqrt();
    let rn = task_residual(k, t, i);
    if rn > 1e-6 * tn.max(f64::MIN_POSITIVE) {
        return BoxOutcome {
            infeasible: true,
            iteration_cap_hit: cap1,
        };
    }
    // Phase 2: minimum norm on the task's solution set within the box, from that point.
    let mut start = [0.0f64; MAX_COLS];
    start[..n].copy_from_slice(&i[..n]);
    let cap2 = active_set(k, t, lim, i, &mut state, Phase::MinNorm, s);
    let rn2 = task_residual(k, t, i);
    if rn2 > feas_tol * tn.max(f64::MIN_POSITIVE) {
        // phase 2 could not keep the task exact: keep the least-squares point
        i[..n].copy_from_slice(&start[..n]);
        return BoxOutcome {
            infeasible: true,
            iteration_cap_hit: cap1 || cap2,
        };
    }
    BoxOutcome {
        infeasible: false,
        iteration_cap_hit: cap1 || cap2,
    }
}

/// `‖K i − t‖₂`.
fn task_residual(k: &Mat, t: &[f64], i: &[f64]) -> f64 {
    let mut res = [0.0f64; MAX_COLS];
    k.mul_vec(i, &mut res);
    res[..k.rows()]
        .iter()
        .zip(t)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// Solve `H x = g` in place for the leading `n × n` SPD block (Cholesky; `g` becomes `x`).
fn cholesky_solve(h: &mut [[f64; MAX_COLS]; MAX_COLS], g: &mut [f64; MAX_COLS], n: usize) {
    for j in 0..n {
        let mut d = h[j][j];
        for k in 0..j {
            d -= h[j][k] * h[j][k];
        }
        let d = d.max(f64::MIN_POSITIVE).sqrt();
        h[j][j] = d;
        for i in (j + 1)..n {
            let mut v = h[i][j];
            for k in 0..j {
                v -= h[i][k] * h[j][k];
            }
            h[i][j] = v / d;
        }
    }
    for i in 0..n {
        let mut v = g[i];
        for k in 0..i {
            v -= h[i][k] * g[k];
        }
        g[i] = v / h[i][i];
    }
    for i in (0..n).rev() {
        let mut v = g[i];
        for k in (i + 1)..n {
            v -= h[k][i] * g[k];
        }
        g[i] = v / h[i][i];
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    LeastSquares,
    MinNorm,
}

/// Primal active-set iterations; returns true if the iteration cap was hit.
fn active_set(
    k: &Mat,
    t: &[f64],
    lim: &[f64],
    i: &mut [f64],
    state: &mut [Bound; MAX_COLS],
    phase: Phase,
    s: &mut BoxScratch,
) -> bool {
    let (r, n) = (k.rows(), k.cols());
    // Tikhonov weight of phase 1: makes the least-squares subproblems strictly convex (the
    // active-set method can cycle otherwise) while biasing the residual by ~1e-12 relative.
    let kk_max = (0..n)
        .map(|c| (0..r).map(|row| k.get(row, c).powi(2)).sum::<f64>())
        .fold(0.0, f64::max);
    let eps = 1e-12 * kk_max;
    let mut free_idx = [0usize; MAX_COLS];
    let mut cand = [0.0f64; MAX_COLS];
    for _ in 0..MAX_ITER {
        // free subproblem: K_F i_F = t − K_W i_W, minimum-norm (least-squares) solution
        let mut nf = 0;
        for c in 0..n {
            if state[c] == Bound::Free {
                free_idx[nf] = c;
                nf += 1;
            }
        }
        let mut rhs = [0.0f64; MAX_COLS];
        for row in 0..r {
            let mut v = t[row];
            for c in 0..n {
                if state[c] != Bound::Free {
                    v -= k.get(row, c) * i[c];
                }
            }
            rhs[row] = v;
        }
        s.kf.reset(r, nf);
        for row in 0..r {
            for (jf, &c) in free_idx[..nf].iter().enumerate() {
                s.kf.set(row, jf, k.get(row, c));
            }
        }
        match phase {
            Phase::LeastSquares => {
                // strictly convex subproblem: (K_FᵀK_F + εI) i_F = K_Fᵀ rhs (Cholesky)
                let mut h = [[0.0f64; MAX_COLS]; MAX_COLS];
                let mut g = [0.0f64; MAX_COLS];
                for a in 0..nf {
                    for b in 0..=a {
                        let v: f64 = (0..r).map(|row| s.kf.get(row, a) * s.kf.get(row, b)).sum();
                        h[a][b] = v;
                        h[b][a] = v;
                    }
                    h[a][a] += eps;
                    g[a] = (0..r).map(|row| s.kf.get(row, a) * rhs[row]).sum();
                }
                cholesky_solve(&mut h, &mut g, nf);
                cand[..nf].copy_from_slice(&g[..nf]);
            }
            Phase::MinNorm => {
                s.kf.pinv_into(1e-12, &mut s.pf);
                s.pf.mul_vec(&rhs, &mut cand);
            }
        }
        // step towards the candidate, stopping at the first bound
        let mut step = 1.0f64;
        let mut block: Option<(usize, Bound)> = None;
        for (jf, &c) in free_idx[..nf].iter().enumerate() {
            let d = cand[jf] - i[c];
            if d > 0.0 && cand[jf] > lim[c] {
                let a = ((lim[c] - i[c]) / d).max(0.0);
                if a < step {
                    step = a;
                    block = Some((c, Bound::Upper));
                }
            } else if d < 0.0 && cand[jf] < -lim[c] {
                let a = ((-lim[c] - i[c]) / d).max(0.0);
                if a < step {
                    step = a;
                    block = Some((c, Bound::Lower));
                }
            }
        }
        for (jf, &c) in free_idx[..nf].iter().enumerate() {
            i[c] += step * (cand[jf] - i[c]);
        }
        if let Some((c, b)) = block {
            state[c] = b;
            i[c] = if b == Bound::Upper { lim[c] } else { -lim[c] };
            continue;
        }
        // candidate accepted: check the multipliers of the bounds
        let mut worst = 0.0f64;
        let mut release: Option<usize> = None;
        match phase {
            Phase::LeastSquares => {
                // gradient of ½‖K i − t‖²: g = Kᵀ (K i − t); at an upper bound need g ≤ 0,
                // at a lower bound g ≥ 0.
                let mut res = [0.0f64; MAX_COLS];
                k.mul_vec(i, &mut res);
                for (rv, tv) in res[..r].iter_mut().zip(t) {
                    *rv -= tv;
                }
                let mut g = [0.0f64; MAX_COLS];
                k.mul_t_vec(&res, &mut g);
                for c in 0..n {
                    g[c] += eps * i[c];
                }
                let scale = g[..n]
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()))
                    .max(f64::MIN_POSITIVE);
                for c in 0..n {
                    let viol = match state[c] {
                        Bound::Upper => g[c],
                        Bound::Lower => -g[c],
                        Bound::Free => 0.0,
                    };
                    if viol > 1e-12 * scale && viol > worst {
                        worst = viol;
                        release = Some(c);
                    }
                }
            }
            Phase::MinNorm => {
                // free coils: i_F = −K_Fᵀ ν  ⇒ ν = −(K_F^†)ᵀ i_F; bound multipliers
                // μ_upper = −(ī + K_cᵀ ν) ≥ 0, μ_lower = K_cᵀ ν − ī ≥ 0.
                let mut nu = [0.0f64; MAX_COLS];
                let mut i_f = [0.0f64; MAX_COLS];
                for (jf, &c) in free_idx[..nf].iter().enumerate() {
                    i_f[jf] = i[c];
                }
                s.pf.mul_t_vec(&i_f, &mut nu);
                for v in nu[..r].iter_mut() {
                    *v = -*v;
                }
                let scale = lim[..n].iter().fold(0.0f64, |m, v| m.max(*v));
                for c in 0..n {
                    if state[c] == Bound::Free {
                        continue;
                    }
                    let kn: f64 = (0..r).map(|row| k.get(row, c) * nu[row]).sum();
                    let mu = match state[c] {
                        Bound::Upper => -(lim[c] + kn),
                        Bound::Lower => kn - lim[c],
                        Bound::Free => 0.0,
                    };
                    if mu < -1e-12 * scale && -mu > worst {
                        worst = -mu;
                        release = Some(c);
                    }
                }
            }
        }
        match release {
            Some(c) => state[c] = Bound::Free,
            None => return false,
        }
    }
    true
}
