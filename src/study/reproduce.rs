//! The numbers of the paper reproduction report (`emns reproduce`): feasibility-margin maps
//! (single agent upright and ±5° worst case, two agents with p̄₂ fixed, with and without the
//! magnets' dipole–dipole interaction in the task), the Navion far-field line, and the
//! 1×3D torque vs field-alignment runs. The report's rows, figures and the scripted
//! experiments are put together by `cli::reproduce`; this module only computes.
//!
//! Conventions of the maps: magnet positions on the z = 0 plane of the calibration frame,
//! dipoles upright with the OctoMag agent's |m| = 1.815 A·m² and ℓ_m = 33 mm (Navion:
//! 4.821 A·m², 20.5 mm), τ̄ = 10 mN·m, the system's operating limits.

use super::simrun::{run_sim, SimOutcome, SimRun};
use crate::allocation::feasibility::{margin_map, MarginEvaluator, MarginKind};
use crate::config::setup::Setup;
use crate::magnetics::dipole::dipole_pair_force_torque;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::jacobian_tilde;
use crate::runtime::controller::{LoopConfig, RunParadigm};
use crate::runtime::plan::RunPlan;
use nalgebra::Vector3;
use rayon::prelude::*;

/// A map over the z = 0 slice.
#[derive(Clone, Debug)]
pub struct SliceMap {
    /// x coordinates (m).
    pub xs: Vec<f64>,
    /// y coordinates (m).
    pub ys: Vec<f64>,
    /// Margins (A), x fastest.
    pub fm_a: Vec<f64>,
}

impl SliceMap {
    /// Fraction of points with a non-negative margin.
    pub fn feasible_fraction(&self) -> f64 {
        let ok = self.fm_a.iter().filter(|v| **v >= 0.0).count();
        ok as f64 / self.fm_a.len().max(1) as f64
    }

    /// Mean of the finite margins (A).
    pub fn mean_margin_a(&self) -> f64 {
        let v: Vec<f64> = self
            .fm_a
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    /// Points in x-fastest order.
    pub fn points(&self) -> Vec<[f64; 3]> {
        grid_points(&self.xs, &self.ys)
    }
}

fn grid_points(xs: &[f64], ys: &[f64]) -> Vec<[f64; 3]> {
    let mut v = Vec::with_capacity(xs.len() * ys.len());
    for &y in ys {
        for &x in xs {
            v.push([x, y, 0.0]);
        }
    }
    v
}

/// `n` evenly spaced values over [lo, hi].
pub fn axis(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n.max(2) - 1) as f64)
        .collect()
}

/// The agent's magnet data for the maps.
#[derive(Clone, Copy, Debug)]
pub struct MapAgent {
    /// |m| (A·m²).
    pub moment_am2: f64,
    /// ℓ_m (m).
    pub lever_m: f64,
}

/// A margin map over the slice with the given kind, optional second agent.
pub fn slice_map(
    model: &FieldModel,
    kind: MarginKind,
    limits: &[f64],
    second: Option<[f64; 3]>,
    xs: &[f64],
    ys: &[f64],
) -> SliceMap {
    let pts = grid_points(xs, ys);
    let fm = margin_map(model, kind, limits, second, &pts, &|_| {});
    SliceMap {
        xs: xs.to_vec(),
        ys: ys.to_vec(),
        fm_a: fm,
    }
}

/// The worst case of the torque margin over tilts α, β ∈ {−tilt, 0, +tilt} (the paper's
/// footnote: ±5°).
pub fn worst_tilt_map(
    model: &FieldModel,
    kind: MarginKind,
    limits: &[f64],
    tilt_rad: f64,
    xs: &[f64],
    ys: &[f64],
) -> SliceMap {
    let pts = grid_points(xs, ys);
    let tilts = [-tilt_rad, 0.0, tilt_rad];
    let fm: Vec<f64> = pts
        .par_iter()
        .map_init(
            || {
                let mut v = Vec::new();
                for &a in &tilts {
                    for &b in &tilts {
                        v.push(MarginEvaluator::tilted(model, kind, limits, None, a, b));
                    }
                }
                v
            },
            |evs, p| {
                evs.iter_mut()
                    .map(|e| e.margin(model, p))
                    .fold(f64::INFINITY, f64::min)
            },
        )
        .collect();
    SliceMap {
        xs: xs.to_vec(),
        ys: ys.to_vec(),
        fm_a: fm,
    }
}

/// The body-frame torque about each pivot (N·m, x and y; upright dipoles so body = W) that
/// the magnets' interaction exerts: agent 1 at `p1`, agent 2 at `p2`, both `m = |m| e_z`.
pub fn interaction_torques(agent: MapAgent, p1: &[f64; 3], p2: &[f64; 3]) -> [f64; 4] {
    let m = Vector3::new(0.0, 0.0, agent.moment_am2);
    let (a, b) = (Vector3::from(*p1), Vector3::from(*p2));
    let jt = jacobian_tilde(agent.lever_m, 0.0, 0.0);
    // force and torque on 1 from 2, and on 2 from 1; τ_c = τ + J̃ f
    let (f1, t1) = dipole_pair_force_torque(&b, &m, &a, &m);
    let (f2, t2) = dipole_pair_force_torque(&a, &m, &b, &m);
    let c1 = t1 + jt * f1;
    let c2 = t2 + jt * f2;
    [c1.x, c1.y, c2.x, c2.y]
}

/// The two-agent torque map with the interaction in the task: the coils must also cancel
/// the torque each magnet exerts on the other (t₀ = −interaction).
pub fn two_agent_interaction_map(
    model: &FieldModel,
    agent: MapAgent,
    tau_max_nm: f64,
    limits: &[f64],
    second: [f64; 3],
    xs: &[f64],
    ys: &[f64],
) -> SliceMap {
    let kind = MarginKind::Torque {
        moment_am2: agent.moment_am2,
        lever_m: agent.lever_m,
        tau_max_nm,
    };
    let pts = grid_points(xs, ys);
    let fm: Vec<f64> = pts
        .par_iter()
        .map_init(
            || MarginEvaluator::new(model, kind, limits, Some(second)),
            |ev, p| interaction_margin(ev, model, agent, p, &second),
        )
        .collect();
    SliceMap {
        xs: xs.to_vec(),
        ys: ys.to_vec(),
        fm_a: fm,
    }
}

/// The two-agent torque margin at `p1` (agent 2 at `p2`) with the interaction cancelled by
/// the coils (t₀ = −interaction); `ev` is a two-agent torque evaluator with agent 2 at `p2`.
pub fn interaction_margin(
    ev: &mut MarginEvaluator,
    model: &FieldModel,
    agent: MapAgent,
    p1: &[f64; 3],
    p2: &[f64; 3],
) -> f64 {
    let t0 = interaction_torques(agent, p1, p2).map(|v| -v);
    if t0.iter().any(|v| !v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    ev.margin_with_offset(model, p1, &t0)
}

/// The distance along a line (from its first point) where the margin first turns negative,
/// linearly interpolated; `None` if it never does.
pub fn first_crossing_m(points: &[[f64; 3]], fm: &[f64]) -> Option<f64> {
    let d = |p: &[f64; 3]| {
        ((p[0] - points[0][0]).powi(2)
            + (p[1] - points[0][1]).powi(2)
            + (p[2] - points[0][2]).powi(2))
        .sqrt()
    };
    for k in 1..fm.len() {
        if fm[k - 1] >= 0.0 && fm[k] < 0.0 {
            let s = fm[k - 1] / (fm[k - 1] - fm[k]);
            return Some(d(&points[k - 1]) + s * (d(&points[k]) - d(&points[k - 1])));
        }
    }
    None
}

/// One judged run of the 1×3D comparison, with its largest coil current per tick.
pub struct ComparedRun {
    /// The judged outcome.
    pub outcome: SimOutcome,
    /// (t, max |i|) per tick.
    pub peak_a: Vec<(f64, f64)>,
}

/// The 1×3D run on `setup` in `paradigm` (integrators from release, as `emns simulate`).
pub fn single_agent_run(
    setup: &Setup,
    paradigm: RunParadigm,
    duration_s: f64,
    judge_from_s: f64,
) -> Result<ComparedRun, String> {
    let n = setup.agents.len();
    let mut plan = RunPlan::new(setup.clone());
    plan.cfg = LoopConfig {
        integrator_until_s: Some(f64::INFINITY),
        ..LoopConfig::new(paradigm, n)
    };
    plan.sim.release_at_s = vec![0.5; n];
    let run = SimRun {
        plan,
        duration_s,
        judge_from_s,
    };
    let mut peak = Vec::new();
    let outcome = run_sim(&run, |r| {
        peak.push((r.t_s, r.peak_measured_a()));
    })
    .map_err(|e| e.to_string())?;
    Ok(ComparedRun {
        outcome,
        peak_a: peak,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnetics::dipole::MU0;

    #[test]
    fn interaction_torque_of_two_upright_dipoles_side_by_side() {
        // coaxially parallel dipoles side by side along x: no torque (m ∥ b), force along
        // x (repulsive, 3μ0 m²/(4π d⁴)), which the lever turns into a torque about y
        let a = MapAgent {
            moment_am2: 1.8,
            lever_m: 0.033,
        };
        let d = 0.065;
        let t = interaction_torques(a, &[-d / 2.0, 0.0, 0.0], &[d / 2.0, 0.0, 0.0]);
        let f = 3.0 * MU0 * 1.8 * 1.8 / (4.0 * std::f64::consts::PI * d.powi(4));
        // on agent 1 (left) the force points to −x: τ = ℓ e_z × (−f e_x) = −ℓ f e_y
        assert!(
            (t[1] + a.lever_m * f).abs() < 1e-9 * f,
            "{t:?} vs {}",
            a.lever_m * f
        );
        assert!((t[3] - a.lever_m * f).abs() < 1e-9 * f, "{t:?}");
        assert!(t[0].abs() < 1e-12 && t[2].abs() < 1e-12);
    }

    #[test]
    fn zero_tilt_and_zero_offset_are_the_plain_margin() {
        let sys = crate::config::discovery::find_system("octomag").expect("ships");
        let kind = MarginKind::Torque {
            moment_am2: 1.815,
            lever_m: 0.033,
            tau_max_nm: 0.01,
        };
        let lim = sys.max_currents_a();
        let p = [0.004, -0.003, 0.0];
        let plain = MarginEvaluator::new(&sys.field, kind, &lim, None).margin(&sys.field, &p);
        let tilted =
            MarginEvaluator::tilted(&sys.field, kind, &lim, None, 0.0, 0.0).margin(&sys.field, &p);
        let off = MarginEvaluator::new(&sys.field, kind, &lim, None).margin_with_offset(
            &sys.field,
            &p,
            &[0.0, 0.0],
        );
        assert_eq!(plain, tilted);
        assert_eq!(plain, off);
        // a 5° tilt changes the margin but not by much at the centre
        let t5 = MarginEvaluator::tilted(&sys.field, kind, &lim, None, 5f64.to_radians(), 0.0)
            .margin(&sys.field, &p);
        assert!(
            t5 != plain && (t5 - plain).abs() < 0.5 * plain.abs(),
            "{t5} vs {plain}"
        );
    }
}
