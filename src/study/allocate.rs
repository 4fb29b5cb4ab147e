//! The allocation calculator behind `emns allocate` and Python's `emns.allocate`: a
//! request (JSON: `calibration` | `system`, `strategy`, `max_current_a`, `saturation`,
//! `agents`) → the currents, the saturation and conditioning report, and each agent's field,
//! gradient, torque and force. One parser and one evaluation for every face; the errors name
//! the request file, the key and the fix.

use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::{
    AgentTask, Allocation, Allocator, FieldTask, Paradigm, SaturationPolicy, TorqueTask,
};
use crate::config::discovery::system_with;
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::magnet_position;
use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct Request {
    calibration: Option<PathBuf>,
    system: Option<String>,
    #[serde(default = "default_strategy")]
    strategy: String,
    max_current_a: Option<Limit>,
    saturation: Option<String>,
    agents: Vec<AgentReq>,
}

#[derive(Deserialize, Debug)]
#[serde(untagged)]
enum Limit {
    One(f64),
    PerCoil(Vec<f64>),
}

fn default_strategy() -> String {
    "one_step".into()
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct AgentReq {
    magnet: Option<Vec<f64>>,
    pivot: Option<Vec<f64>>,
    alpha: Option<f64>,
    beta: Option<f64>,
    lever_m: Option<f64>,
    moment_am2: Option<f64>,
    torque_body_nm: Option<Vec<f64>>,
    field_t: Option<f64>,
    u_alpha: Option<f64>,
    u_beta: Option<f64>,
}

fn vec3(v: &[f64], what: &str, file: &Path) -> Result<Vector3<f64>, String> {
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!(
            "{}: {what}: expected [x, y, z] (3 finite numbers, m), found {} values",
            file.display(),
            v.len()
        ));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn agent_task(
    a: &AgentReq,
    k: usize,
    paradigm: Paradigm,
    file: &Path,
) -> Result<AgentTask, String> {
    let key = |f: &str| format!("agents[{k}].{f}");
    let need = |v: Option<f64>, f: &str, hint: &str| -> Result<f64, String> {
        v.filter(|x| x.is_finite()).ok_or_else(|| {
            format!(
                "{}: `{}` missing or not a finite number — {hint}",
                file.display(),
                key(f)
            )
        })
    };
    match paradigm {
        Paradigm::Torque => {
            let alpha = a.alpha.unwrap_or(0.0);
            let beta = a.beta.unwrap_or(0.0);
            let lever = need(
                a.lever_m,
                "lever_m",
                "give the pivot→magnet distance in m (e.g. 0.0205)",
            )?;
            let moment = need(
                a.moment_am2,
                "moment_am2",
                "give the dipole moment in A·m² (negative = south pole up)",
            )?;
            let tau = a.torque_body_nm.as_ref().ok_or_else(|| {
                format!(
                    "{}: `{}` missing — give [τx, τy] in N·m",
                    file.display(),
                    key("torque_body_nm")
                )
            })?;
            if tau.len() != 2 || tau.iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "{}: `{}`: expected [τx, τy] (2 finite numbers, N·m), found {} values",
                    file.display(),
                    key("torque_body_nm"),
                    tau.len()
                ));
            }
            let magnet = match (&a.magnet, &a.pivot) {
                (Some(m), None) => vec3(m, &key("magnet"), file)?,
                (None, Some(p)) => {
                    magnet_position(&vec3(p, &key("pivot"), file)?, lever, alpha, beta)
                }
                _ => {
                    return Err(format!(
                        "{}: agents[{k}]: give exactly one of `magnet` and `pivot`",
                        file.display()
                    ))
                }
            };
            Ok(AgentTask::Torque(TorqueTask {
                magnet_m: magnet,
                alpha,
                beta,
                lever_m: lever,
                moment_am2: moment,
                torque_body_nm: [tau[0], tau[1]],
            }))
        }
        Paradigm::Field => {
            let magnet = a.magnet.as_ref().ok_or_else(|| {
                format!(
                    "{}: `{}` missing — field tasks need the magnet position [x, y, z] (m)",
                    file.display(),
                    key("magnet")
                )
            })?;
            Ok(AgentTask::Field(FieldTask {
                magnet_m: vec3(magnet, &key("magnet"), file)?,
                field_t: need(
                    a.field_t,
                    "field_t",
                    "give the field magnitude in T (e.g. 0.025)",
                )?,
                u_alpha: a.u_alpha.unwrap_or(0.0),
                u_beta: a.u_beta.unwrap_or(0.0),
            }))
        }
    }
}

fn resolve(path: &Path, req_file: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    req_file
        .parent()
        .map(|d| d.join(path))
        .filter(|p| p.exists())
        .unwrap_or_else(|| path.to_path_buf())
}

/// An evaluated request.
#[derive(Clone, Debug)]
pub struct Evaluated {
    /// Strategy name.
    pub strategy: &'static str,
    /// Saturation policy.
    pub policy: SaturationPolicy,
    /// Where the field model came from.
    pub source: String,
    /// Coil names in column order.
    pub coil_names: Vec<String>,
    /// Per-coil limits used (A).
    pub limits_a: Vec<f64>,
    /// The allocation.
    pub out: Allocation,
}

impl Evaluated {
    /// What `emns allocate --json` prints.
    pub fn to_json(&self) -> Value {
        let out = &self.out;
        let n = self.coil_names.len();
        let agents: Vec<Value> = (0..out.n_agents)
            .map(|k| {
                let w = &out.agents[k];
                json!({ "torque_nm": w.torque_nm, "force_n": w.force_n, "torque_pivot_nm": w.torque_pivot_nm, "field_t": w.field_t, "gradient_t_per_m": w.gradient_t_per_m })
            })
            .collect();
        json!({
            "strategy": self.strategy,
            "saturation_policy": self.policy.name(),
            "field_model": self.source,
            "max_current_a": self.limits_a,
            "currents_a": out.currents(),
            "unconstrained_currents_a": &out.unconstrained_a[..n],
            "saturated": out.saturation_flags(),
            "infeasible": out.infeasible,
            "norm2_a": out.norm2_a,
            "norm_inf_a": out.norm_inf_a,
            "condition_number": out.svd.condition_number,
            "rank": out.svd.rank,
            "residual": out.residual,
            "residual_relative": out.residual_relative,
            "agents": agents,
        })
    }
}

/// Evaluate the request `text` read from `file` (which names it in errors; relative
/// calibration paths resolve against the working directory, then the file's folder).
pub fn evaluate(text: &str, file: &Path) -> Result<Evaluated, String> {
    let req: Request = serde_json::from_str(text).map_err(|e| {
        format!(
            "{}:{}:{}: {e} — see `emns allocate --help` for the request keys",
            file.display(),
            e.line(),
            e.column()
        )
    })?;
    let mut alloc = Allocator::by_name(&req.strategy)
        .map_err(|e| format!("{}: `strategy`: {e}", file.display()))?;
    let policy = match &req.saturation {
        None => SaturationPolicy::Report,
        Some(n) => SaturationPolicy::from_name(n).ok_or_else(|| {
            format!(
                "{}: `saturation`: unknown policy `{n}` — use one of: {}",
                file.display(),
                POLICY_NAMES.join(", ")
            )
        })?,
    };
    let calibration = req.calibration.as_ref().map(|c| resolve(c, file));
    let (model, limits, source): (FieldModel, Vec<f64>, String) =
        match (&calibration, &req.system, &req.max_current_a) {
            (Some(c), None, Some(_)) => {
                let m = load_mpem_yaml(c).map_err(|e| e.to_string())?;
                let n = m.n_coils();
                (m, vec![0.0; n], format!("calibration {}", c.display()))
            }
            _ => {
                let s = system_with(&calibration, &req.system)
                    .map_err(|e| format!("{}: {e}", file.display()))?;
                let lim = s.max_currents_a();
                let d = s.field_description();
                (s.field, lim, d)
            }
        };
    let n = model.n_coils();
    let limits = match &req.max_current_a {
        None => limits,
        Some(Limit::One(v)) => vec![*v; n],
        Some(Limit::PerCoil(v)) if v.len() == n => v.clone(),
        Some(Limit::PerCoil(v)) => {
            return Err(format!(
                "{}: `max_current_a`: {} values for {n} coils — give one number or one per coil",
                file.display(),
                v.len()
            ))
        }
    };
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(format!(
            "{}: `max_current_a`: limits must be positive finite currents (A)",
            file.display()
        ));
    }
    if req.agents.is_empty() {
        return Err(format!(
            "{}: `agents`: empty — give at least one agent",
            file.display()
        ));
    }
    let paradigm = alloc.strategy().paradigm();
    let tasks = req
        .agents
        .iter()
        .enumerate()
        .map(|(k, ag)| agent_task(ag, k, paradigm, file))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Allocation::default();
    alloc
        .allocate(&model, &tasks, &limits, policy, &mut out)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    if out.rank_deficient() {
        return Err(format!(
            "{}: singular request: the task matrix has rank {} < {} (condition number {:.3e}) — the agents' tasks cannot be produced independently here (coincident agents, zero moment, or a magnetic singularity); move the agents apart or change the task",
            file.display(), out.svd.rank, out.expected_rank, out.svd.condition_number
        ));
    }
    Ok(Evaluated {
        strategy: alloc.strategy().name(),
        policy,
        source,
        coil_names: model.coils.iter().map(|c| c.name.clone()).collect(),
        limits_a: limits,
        out,
    })
}
