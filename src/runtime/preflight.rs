//! Preflight: the currents a run's paradigm needs at the agents' present poses, computed
//! before the coils are energised (at the start of `emns simulate` / `emns script` and at
//! every `rig.control`), with the allocation and current limits in force.
//!
//! - Torque: the task set of the feasibility margin, `‖τ_B‖∞ ≤ τ̄` per agent (τ̄ from the
//!   setup, default the paper's 10 mN·m). The strategies are linear (affine with an offset
//!   background) in τ_B, so the worst current of coil k over the box is
//!   `i_k(0) ± τ̄ Σ_j |P_kj|`, `P_kj` = the unconstrained current of coil k for a unit
//!   torque on task column j (computed by allocating unit tasks: column j = i(e_j) − i(0)).
//! - Field alignment: the one task `|b|` along the agent's present axis; the need is
//!   `|i_k|` of the unconstrained allocation. Currents scale with |b|, so the largest
//!   feasible field is `|b| · min_k ī_k / |i_k|`; likewise the largest feasible τ̄.
//!
//! The run allocates all agents stacked, so that is the task checked; with several agents
//! each agent's line is its share of it (torque: its columns of P; field: by linearity,
//! `(i(all) − i(its field reversed)) / 2`). Margin = `min_k (ī_k − need_k)` (A; negative =
//! infeasible).

use super::controller::{LoopConfig, RunParadigm};
use crate::allocation::{
    AgentTask, Allocation, AllocationError, Allocator, FieldTask, SaturationPolicy, TorqueTask,
};
use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::magnet_position;
use nalgebra::Vector3;

/// An agent's pose for the preflight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Pivot in W (m).
    pub pivot_m: Vector3<f64>,
    /// Actuator angles α, β (rad).
    pub alpha: f64,
    /// β (rad).
    pub beta: f64,
}

/// The need of one task set (one agent alone, or all together).
#[derive(Clone, Debug, PartialEq)]
pub struct Need {
    /// Which agents (names, joined by "+").
    pub who: String,
    /// Per coil: the largest |current| the task set needs (A).
    pub need_a: Vec<f64>,
    /// The coil with the smallest margin.
    pub worst_coil: usize,
    /// Its need (A).
    pub worst_need_a: f64,
    /// Its limit (A).
    pub worst_limit_a: f64,
    /// `min_k (ī_k − need_k)` (A).
    pub margin_a: f64,
    /// The largest task that fits: τ̄ (N·m) for torque, |b| (T) for field alignment.
    pub largest_feasible: f64,
}

impl Need {
    /// Every coil within its limit.
    pub fn feasible(&self) -> bool {
        self.margin_a >= 0.0
    }
}

/// The preflight of a configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Preflight {
    /// Setup name.
    pub setup: String,
    /// Paradigm.
    pub paradigm: RunParadigm,
    /// Allocation strategy.
    pub allocation: String,
    /// τ̄ of the torque task set (N·m).
    pub tau_max_nm: f64,
    /// With several agents each agent's share, then all together (the run's task); with
    /// one agent its need.
    pub needs: Vec<Need>,
    /// Which pose: "start" (the setup's) or "present" (measured).
    pub pose: &'static str,
}

impl Preflight {
    /// The run's task (all agents together) fits within the limits.
    pub fn feasible(&self) -> bool {
        self.needs.last().is_none_or(Need::feasible)
    }

    /// The need of the run's task (all agents together).
    pub fn total(&self) -> Option<&Need> {
        self.needs.last()
    }

    /// The task description, e.g. "torque (one_step, ‖τ‖∞ ≤ 10.0 mN·m)".
    pub fn task(&self) -> String {
        match self.paradigm {
            RunParadigm::Torque => format!(
                "torque control ({}, ‖τ‖∞ ≤ {:.1} mN·m)",
                self.allocation,
                self.tau_max_nm * 1e3
            ),
            RunParadigm::Field(b) => format!("field alignment at {:.1} mT", b * 1e3),
        }
    }

    /// One line per task set.
    pub fn lines(&self) -> Vec<String> {
        self.needs
            .iter()
            .map(|n| {
                format!(
                    "preflight {}: {} · worst coil {} needs {:.2} A of {:.2} A · margin {:+.2} A · {}",
                    n.who,
                    self.task(),
                    n.worst_coil,
                    n.worst_need_a,
                    n.worst_limit_a,
                    n.margin_a,
                    if n.feasible() { "feasible" } else { "INFEASIBLE" }
                )
            })
            .collect()
    }

    /// For an infeasible preflight: what cannot work, with the numbers and the way out.
    pub fn verdict(&self) -> Option<String> {
        let n = self.total().filter(|n| !n.feasible())?;
        let way_out = match self.paradigm {
            RunParadigm::Field(_) => format!(
                "use --paradigm torque (rig.control(#{{ paradigm: \"torque\" }})), or --field-t ≤ {:.1} mT",
                n.largest_feasible * 1e3
            ),
            RunParadigm::Torque => format!(
                "tasks up to ‖τ‖∞ ≤ {:.2} mN·m fit here: move the agent closer to the coils, or lower tau_max_nm in the setup's [control] table",
                n.largest_feasible * 1e3
            ),
        };
        Some(format!(
            "{} on {} needs {:.1} A on coil {} at the {} pose of {} (limit {:.0} A): the coils cannot deliver this task, it saturates and may not balance — {}",
            self.task(),
            self.setup,
            n.worst_need_a,
            n.worst_coil,
            self.pose,
            n.who,
            n.worst_limit_a,
            way_out
        ))
    }
}

/// The agents' start poses from the setup (pivots and initial angles).
pub fn start_poses(setup: &Setup) -> Vec<Pose> {
    setup
        .agents
        .iter()
        .map(|a| Pose {
            pivot_m: a.pivot_m,
            alpha: a.initial_rad[0],
            beta: a.initial_rad[1],
        })
        .collect()
}

/// Compute the preflight of `cfg` at `poses` with `limits_a`.
pub fn preflight(
    setup: &Setup,
    model: &FieldModel,
    cfg: &LoopConfig,
    limits_a: &[f64],
    poses: &[Pose],
    pose: &'static str,
) -> Result<Preflight, AllocationError> {
    let mut alloc = Allocator::by_name(&cfg.allocation)?;
    let tau_max = setup.control.tau_max_nm;
    let tasks: Vec<AgentTask> = setup
        .agents
        .iter()
        .zip(poses)
        .map(|(a, p)| {
            let magnet = magnet_position(&p.pivot_m, a.agent.magnet_lever_m, p.alpha, p.beta);
            match cfg.paradigm {
                RunParadigm::Torque => AgentTask::Torque(TorqueTask {
                    magnet_m: magnet,
                    alpha: p.alpha,
                    beta: p.beta,
                    lever_m: a.agent.magnet_lever_m,
                    moment_am2: a.signed_moment(),
                    torque_body_nm: [0.0; 2],
                }),
                RunParadigm::Field(b) => AgentTask::Field(FieldTask {
                    magnet_m: magnet,
                    field_t: b * a.polarity,
                    u_alpha: p.alpha,
                    u_beta: p.beta,
                }),
            }
        })
        .collect();
    let n_agents = tasks.len();
    let n = model.n_coils();
    let mut out = Allocation::default();
    let mut run = |t: &[AgentTask], out: &mut Allocation| -> Result<Vec<f64>, AllocationError> {
        alloc.allocate(model, t, limits_a, SaturationPolicy::Report, out)?;
        Ok(out.unconstrained_a[..n].to_vec())
    };
    // per task set: the need of each coil; the run's task is all agents stacked, and each
    // agent's line is its share of that task
    let all = run(&tasks, &mut out)?;
    let mut shares: Vec<Vec<f64>> = vec![vec![0.0; n]; n_agents];
    let (joint, scale_ref): (Vec<f64>, f64) = match cfg.paradigm {
        RunParadigm::Field(b) => {
            // linear in the agents' fields: agent a's share = (i(all) − i(a reversed)) / 2
            for a in 0..n_agents {
                let mut t = tasks.clone();
                if let AgentTask::Field(f) = &mut t[a] {
                    f.field_t = -f.field_t;
                }
                let rev = run(&t, &mut out)?;
                for k in 0..n {
                    shares[a][k] = ((all[k] - rev[k]) / 2.0).abs();
                }
            }
            (all.iter().map(|v| v.abs()).collect(), b)
        }
        RunParadigm::Torque => {
            let mut t = tasks.clone();
            for a in 0..n_agents {
                for c in 0..2 {
                    if let AgentTask::Torque(tt) = &mut t[a] {
                        tt.torque_body_nm = [0.0; 2];
                        tt.torque_body_nm[c] = 1.0;
                    }
                    let col = run(&t, &mut out)?;
                    for k in 0..n {
                        shares[a][k] += tau_max * (col[k] - all[k]).abs();
                    }
                    if let AgentTask::Torque(tt) = &mut t[a] {
                        tt.torque_body_nm = [0.0; 2];
                    }
                }
            }
            // the box's worst vertex per coil: |i_k(0)| + τ̄ Σ_j |P_kj|
            let joint = (0..n)
                .map(|k| all[k].abs() + shares.iter().map(|s| s[k]).sum::<f64>())
                .collect();
            (joint, tau_max)
        }
    };
    let summarise = |who: String, need: Vec<f64>| {
        let mut worst = 0;
        let mut margin = f64::INFINITY;
        let mut scale = f64::INFINITY;
        for k in 0..n {
            let m = limits_a[k] - need[k];
            if m < margin {
                margin = m;
                worst = k;
            }
            if need[k] > 0.0 {
                scale = scale.min(limits_a[k] / need[k]);
            }
        }
        Need {
            who,
            worst_coil: worst,
            worst_need_a: need[worst],
            worst_limit_a: limits_a[worst],
            margin_a: margin,
            largest_feasible: scale_ref * scale,
            need_a: need,
        }
    };
    let mut needs = Vec::new();
    if n_agents > 1 {
        for (a, share) in setup.agents.iter().zip(shares) {
            needs.push(summarise(format!("{} (its share)", a.name), share));
        }
        let all_names = setup
            .agents
            .iter()
            .map(|a| a.name.as_str())
            .collect::<Vec<_>>()
            .join("+");
        needs.push(summarise(all_names, joint));
    } else {
        needs.push(summarise(setup.agents[0].name.clone(), joint));
    }
    Ok(Preflight {
        setup: setup.name.clone(),
        paradigm: cfg.paradigm,
        allocation: cfg.allocation.clone(),
        tau_max_nm: tau_max,
        needs,
        pose,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::setup::find_setup;

    /// The preflight of `paradigm` (its default strategy) at the setup's start poses.
    fn at_start(setup: &Setup, paradigm: RunParadigm) -> Preflight {
        let c = LoopConfig::new(paradigm, setup.agents.len());
        let lim = setup.system.max_currents_a();
        preflight(
            setup,
            &setup.system.field,
            &c,
            &lim,
            &start_poses(setup),
            "start",
        )
        .expect("preflight")
    }

    #[test]
    fn the_torque_need_is_the_worst_vertex_of_the_task_box() {
        // brute force: allocate every vertex of ‖τ‖∞ ≤ τ̄ for both agents (16 vertices)
        let setup = find_setup("octomag-2x3d").expect("ships");
        let lim = setup.system.max_currents_a();
        let p = at_start(&setup, RunParadigm::Torque);
        let tau = setup.control.tau_max_nm;
        let mut alloc = Allocator::by_name("one_step").expect("strategy");
        let mut out = Allocation::default();
        let mut worst = [0.0f64; 8];
        for v in 0..16u32 {
            let tasks: Vec<AgentTask> = setup
                .agents
                .iter()
                .enumerate()
                .map(|(k, a)| {
                    let s = |b: u32| if v >> b & 1 == 1 { tau } else { -tau };
                    AgentTask::Torque(TorqueTask {
                        magnet_m: magnet_position(&a.pivot_m, a.agent.magnet_lever_m, 0.0, 0.0),
                        alpha: 0.0,
                        beta: 0.0,
                        lever_m: a.agent.magnet_lever_m,
                        moment_am2: a.signed_moment(),
                        torque_body_nm: [s(2 * k as u32), s(2 * k as u32 + 1)],
                    })
                })
                .collect();
            alloc
                .allocate(
                    &setup.system.field,
                    &tasks,
                    &lim,
                    SaturationPolicy::Report,
                    &mut out,
                )
                .expect("allocates");
            for k in 0..8 {
                worst[k] = worst[k].max(out.unconstrained_a[k].abs());
            }
        }
        let total = p.total().expect("total");
        for k in 0..8 {
            assert!(
                (total.need_a[k] - worst[k]).abs() < 1e-9 * (1.0 + worst[k]),
                "coil {k}: preflight {} vs brute force {}",
                total.need_a[k],
                worst[k]
            );
        }
        assert!(p.feasible() && p.needs.len() == 3);
    }

    #[test]
    fn infeasible_field_alignment_names_the_coil_the_limit_and_the_largest_field() {
        let setup = find_setup("navion-1x3d").expect("ships");
        let p = at_start(&setup, RunParadigm::Field(0.025));
        assert!(!p.feasible());
        let n = p.total().expect("total");
        // the largest feasible field is exactly at the limit (currents are linear in |b|)
        let p2 = at_start(&setup, RunParadigm::Field(n.largest_feasible));
        let n2 = p2.total().expect("total");
        assert!(n2.margin_a.abs() < 1e-9, "margin at X: {}", n2.margin_a);
        let v = p.verdict().expect("infeasible");
        assert!(
            v.contains("navion-1x3d")
                && v.contains("limit 25 A")
                && v.contains("--paradigm torque"),
            "{v}"
        );
    }

    #[test]
    fn field_shares_add_up_for_two_agents() {
        // stacked field alignment is linear in the agents' fields: the shares' sum bounds
        // the total and equals it where the shares have one sign
        let setup = find_setup("octomag-2x2d").expect("ships");
        let p = at_start(&setup, RunParadigm::Field(0.065));
        let total = p.total().expect("total");
        for k in 0..8 {
            let s = p.needs[0].need_a[k] + p.needs[1].need_a[k];
            assert!(total.need_a[k] <= s + 1e-9);
        }
        // the paper's result: one coil over 16 A (16.65 A on coil 0)
        assert!(!p.feasible() && total.worst_coil == 0);
        assert!(
            (total.worst_need_a - 16.65).abs() < 0.01,
            "{}",
            total.worst_need_a
        );
    }
}
