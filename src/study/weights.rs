//! The LQR weight study (`emns lqr --study`): for every shipped agent × paradigm × control
//! rate, each candidate (actuator-angle weight q_α, torque-equivalent R) runs on the
//! simulated rig WITHOUT integrators, with the dipole interaction, motion-capture latency
//! (5 ms) and noise (1e-4 rad), and a 2 mN·m, 0.1 s torque push on every agent about each
//! body axis. A candidate passes a case when every agent stays upright for the whole run.
//!
//! The choice per agent: among the candidates that pass all of that agent's cases with the
//! actuator never beyond [`MAX_EXCURSION_DEG`] (a margin: "upright" allows 10°), the one
//! with the smallest mean p98 coil current over its torque cases (ties: smaller q_α).

use super::simrun::{run_sim, SimOutcome, SimRun};
use crate::config::setup::find_setup;
use crate::config::setup::Setup;
use crate::control::design::WeightOverride;
use crate::runtime::controller::{LoopConfig, RunParadigm};
use crate::runtime::plan::RunPlan;
use crate::sim::rig::{Push, SimOptions};
use rayon::prelude::*;

/// The largest actuator excursion |α|, |β| a chosen candidate may show in any case (°).
pub const MAX_EXCURSION_DEG: f64 = 4.0;

/// One judging case: an agent's setup, paradigm and rate.
#[derive(Clone, Debug)]
pub struct WeightCase {
    /// The agent file name.
    pub agent: String,
    /// The setup it is judged on.
    pub setup: String,
    /// Paradigm.
    pub paradigm: RunParadigm,
    /// Control rate (Hz).
    pub rate_hz: f64,
}

/// One candidate's result on one case.
#[derive(Clone, Debug)]
pub struct WeightResult {
    /// The case.
    pub case: WeightCase,
    /// q_α.
    pub q_alpha: f64,
    /// Torque-equivalent R.
    pub r: f64,
    /// The judged run (None: the design failed).
    pub outcome: Option<SimOutcome>,
}

/// The shipped agents' judging cases (agent, setup, paradigm) at 125 and 200 Hz.
pub fn shipped_cases() -> Vec<WeightCase> {
    let base: [(&str, &str, RunParadigm); 7] = [
        ("octomag_pendulum", "octomag-2x3d", RunParadigm::Torque),
        ("octomag_pendulum", "octomag-1x3d", RunParadigm::Torque),
        (
            "octomag_pendulum",
            "octomag-1x3d",
            RunParadigm::Field(0.025),
        ),
        ("navion_pendulum", "navion-1x3d", RunParadigm::Torque),
        ("navion_pendulum", "navion-1x3d", RunParadigm::Field(0.005)),
        ("octomag_pendulum_2d", "octomag-2x2d", RunParadigm::Torque),
        // 25 mT, not the paper's 65 mT: at 65 mT a coil sits at its 16 A limit and no
        // weight choice leaves authority to reject a 2 mN·m push (see the agent file)
        (
            "octomag_pendulum_2d",
            "octomag-2x2d",
            RunParadigm::Field(0.025),
        ),
    ];
    let mut v = Vec::new();
    for (agent, setup, paradigm) in base {
        for rate_hz in [125.0, 200.0] {
            v.push(WeightCase {
                agent: agent.into(),
                setup: setup.into(),
                paradigm,
                rate_hz,
            });
        }
    }
    v
}

/// The pushes of the study: 2 mN·m for 0.1 s on each agent, about x then y, spread in time.
pub fn study_pushes(n_agents: usize, duration_s: f64) -> Vec<Push> {
    let mut v = Vec::new();
    for k in 0..n_agents {
        for (j, tau) in [[0.002, 0.0], [0.0, 0.002]].into_iter().enumerate() {
            let t = duration_s * (0.2 + 0.3 * j as f64) + 3.0 * k as f64;
            v.push(Push {
                agent: k,
                t_s: t,
                torque_body_nm: tau,
                duration_s: 0.1,
            });
        }
    }
    v
}

/// The run of one case with weights `w`, no integrators, `duration_s` long.
pub fn case_run(setup: &Setup, case: &WeightCase, w: WeightOverride, duration_s: f64) -> SimRun {
    let mut setup = setup.clone();
    setup.system.control_rate_hz = case.rate_hz;
    let n = setup.agents.len();
    let mut plan = RunPlan::new(setup);
    plan.cfg = LoopConfig {
        weights: w,
        ..LoopConfig::new(case.paradigm, n)
    };
    plan.sim = SimOptions {
        release_at_s: vec![0.5; n],
        pushes: study_pushes(n, duration_s),
        ..SimOptions::default()
    };
    SimRun {
        plan,
        duration_s,
        judge_from_s: 0.5,
    }
}

/// Run every candidate on every case (in parallel).
pub fn run_study(
    cases: &[WeightCase],
    q_alphas: &[f64],
    rs: &[f64],
    duration_s: f64,
) -> Result<Vec<WeightResult>, crate::magnetics::CalibrationError> {
    let mut setups = std::collections::BTreeMap::new();
    for c in cases {
        if !setups.contains_key(&c.setup) {
            setups.insert(c.setup.clone(), find_setup(&c.setup)?);
        }
    }
    let mut jobs = Vec::new();
    for c in cases {
        for &qa in q_alphas {
            for &r in rs {
                jobs.push((c.clone(), qa, r));
            }
        }
    }
    Ok(jobs
        .into_par_iter()
        .map(|(case, q_alpha, r)| {
            let setup = &setups[&case.setup];
            let q0 = setup.agents[0].agent.lqr.q;
            let w = WeightOverride {
                q: Some([q_alpha, q0[1], q0[2], q0[3]]),
                r: Some(r),
            };
            let outcome = run_sim(&case_run(setup, &case, w, duration_s), |_| {}).ok();
            WeightResult {
                case,
                q_alpha,
                r,
                outcome,
            }
        })
        .collect())
}

/// The choice per agent (see the module header): `(agent, q_α, r)`, `None` when no
/// candidate passes every case of the agent.
pub fn choose(results: &[WeightResult]) -> Vec<(String, Option<(f64, f64)>)> {
    let mut agents: Vec<String> = results.iter().map(|r| r.case.agent.clone()).collect();
    agents.dedup();
    agents.sort();
    agents.dedup();
    let mut out = Vec::new();
    for a in agents {
        let mine: Vec<&WeightResult> = results.iter().filter(|r| r.case.agent == a).collect();
        let mut cands: Vec<(f64, f64)> = mine.iter().map(|r| (r.q_alpha, r.r)).collect();
        cands.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        cands.dedup();
        let mut best: Option<(f64, f64, f64)> = None;
        for (qa, r) in cands {
            let runs: Vec<&&WeightResult> = mine
                .iter()
                .filter(|x| x.q_alpha == qa && x.r == r)
                .collect();
            let pass = runs.iter().all(|x| {
                x.outcome.as_ref().is_some_and(|o| {
                    o.upright
                        && o.agents.iter().all(|g| {
                            g.max_rad[0].max(g.max_rad[1]).to_degrees() <= MAX_EXCURSION_DEG
                        })
                })
            });
            if !pass {
                continue;
            }
            let torque: Vec<f64> = runs
                .iter()
                .filter(|x| x.case.paradigm == RunParadigm::Torque)
                .filter_map(|x| x.outcome.as_ref().map(|o| o.p98_a))
                .collect();
            let cost = torque.iter().sum::<f64>() / torque.len().max(1) as f64;
            if best.is_none_or(|b| cost < b.2 - 1e-12) {
                best = Some((qa, r, cost));
            }
        }
        out.push((a, best.map(|b| (b.0, b.1))));
    }
    out
}
