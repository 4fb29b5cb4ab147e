//! `emns allocate --request REQ.json`: currents for the agents' tasks with a strategy and a
//! saturation policy; JSON (contract keys) or a readable table.

use super::parse::system_with;
use super::CliError;
use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::{
    AgentTask, Allocation, Allocator, FieldTask, Paradigm, SaturationPolicy, TorqueTask,
};
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::magnet_position;
use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct AllocateArgs {
    /// Request file (JSON): calibration|system, strategy, max_current_a, saturation, agents.
    #[arg(long)]
    request: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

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

fn vec3(v: &[f64], what: &str, file: &Path) -> Result<Vector3<f64>, CliError> {
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(CliError::input(format!(
            "{}: {what}: expected [x, y, z] (3 finite numbers, m), found {} values",
            file.display(),
            v.len()
        )));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn agent_task(
    a: &AgentReq,
    k: usize,
    paradigm: Paradigm,
    file: &Path,
) -> Result<AgentTask, CliError> {
    let key = |f: &str| format!("agents[{k}].{f}");
    let need = |v: Option<f64>, f: &str, hint: &str| -> Result<f64, CliError> {
        v.filter(|x| x.is_finite()).ok_or_else(|| {
            CliError::input(format!(
                "{}: `{}` missing or not a finite number — {hint}",
                file.display(),
                key(f)
            ))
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
                CliError::input(format!(
                    "{}: `{}` missing — give [τx, τy] in N·m",
                    file.display(),
                    key("torque_body_nm")
                ))
            })?;
            if tau.len() != 2 || tau.iter().any(|x| !x.is_finite()) {
                return Err(CliError::input(format!(
                    "{}: `{}`: expected [τx, τy] (2 finite numbers, N·m), found {} values",
                    file.display(),
                    key("torque_body_nm"),
                    tau.len()
                )));
            }
            let magnet = match (&a.magnet, &a.pivot) {
                (Some(m), None) => vec3(m, &key("magnet"), file)?,
                (None, Some(p)) => {
                    magnet_position(&vec3(p, &key("pivot"), file)?, lever, alpha, beta)
                }
                _ => {
                    return Err(CliError::input(format!(
                        "{}: agents[{k}]: give exactly one of `magnet` and `pivot`",
                        file.display()
                    )))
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
                CliError::input(format!(
                    "{}: `{}` missing — field tasks need the magnet position [x, y, z] (m)",
                    file.display(),
                    key("magnet")
                ))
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

pub fn run(a: AllocateArgs) -> Result<(), CliError> {
    let file = &a.request;
    let text = std::fs::read_to_string(file).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read the request: {e} — check --request",
            file.display()
        ))
    })?;
    let req: Request = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!(
            "{}:{}:{}: {e} — see `emns allocate --help` for the request keys",
            file.display(),
            e.line(),
            e.column()
        ))
    })?;
    let mut alloc = Allocator::by_name(&req.strategy)
        .map_err(|e| CliError::input(format!("{}: `strategy`: {e}", file.display())))?;
    let policy = match &req.saturation {
        None => SaturationPolicy::Report,
        Some(n) => SaturationPolicy::from_name(n).ok_or_else(|| {
            CliError::input(format!(
                "{}: `saturation`: unknown policy `{n}` — use one of: {}",
                file.display(),
                POLICY_NAMES.join(", ")
            ))
        })?,
    };
    let calibration = req.calibration.as_ref().map(|c| resolve(c, file));
    let (model, limits, source): (FieldModel, Vec<f64>, String) =
        match (&calibration, &req.system, &req.max_current_a) {
            (Some(c), None, Some(_)) => {
                let m = load_mpem_yaml(c)?;
                let n = m.n_coils();
                (m, vec![0.0; n], format!("calibration {}", c.display()))
            }
            _ => {
                let s = system_with(&calibration, &req.system)
                    .map_err(|e| CliError::input(format!("{}: {}", file.display(), e.message)))?;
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
            return Err(CliError::input(format!(
                "{}: `max_current_a`: {} values for {n} coils — give one number or one per coil",
                file.display(),
                v.len()
            )))
        }
    };
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(CliError::input(format!(
            "{}: `max_current_a`: limits must be positive finite currents (A)",
            file.display()
        )));
    }
    if req.agents.is_empty() {
        return Err(CliError::input(format!(
            "{}: `agents`: empty — give at least one agent",
            file.display()
        )));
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
        .map_err(|e| CliError::input(format!("{}: {e}", file.display())))?;
    if out.rank_deficient() {
        return Err(CliError::input(format!(
            "{}: singular request: the task matrix has rank {} < {} (condition number {:.3e}) — the agents' tasks cannot be produced independently here (coincident agents, zero moment, or a magnetic singularity); move the agents apart or change the task",
            file.display(), out.svd.rank, out.expected_rank, out.svd.condition_number
        )));
    }
    let agents: Vec<Value> = (0..out.n_agents)
        .map(|k| {
            let w = &out.agents[k];
            json!({ "torque_nm": w.torque_nm, "force_n": w.force_n, "torque_pivot_nm": w.torque_pivot_nm, "field_t": w.field_t, "gradient_t_per_m": w.gradient_t_per_m })
        })
        .collect();
    if a.json {
        let v = json!({
            "strategy": alloc.strategy().name(),
            "saturation_policy": policy.name(),
            "field_model": source,
            "max_current_a": limits,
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
        });
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(());
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "strategy {} · saturation {} · {}",
        alloc.strategy().name(),
        policy.name(),
        source
    );
    let _ = writeln!(
        s,
        "{:<8} {:>12} {:>10} {:>6}",
        "coil", "current A", "limit A", "sat"
    );
    for c in 0..n {
        let _ = writeln!(
            s,
            "{:<8} {:>12.5} {:>10.2} {:>6}",
            model.coils[c].name,
            out.currents_a[c],
            limits[c],
            if out.saturated[c] { "SAT" } else { "" }
        );
    }
    let _ = writeln!(s, "‖i‖₂ = {:.5} A   ‖i‖∞ = {:.5} A   condition number {:.3e}   residual {:.3e} ({:.2e} relative){}", out.norm2_a, out.norm_inf_a, out.svd.condition_number, out.residual, out.residual_relative, if out.infeasible { "   INFEASIBLE within the limits: least-squares fallback" } else { "" });
    for k in 0..out.n_agents {
        let w = &out.agents[k];
        let _ = writeln!(s, "agent {k}: b = ({:.3}, {:.3}, {:.3}) mT   τ = ({:.4}, {:.4}, {:.4}) mN·m   f = ({:.4}, {:.4}, {:.4}) mN", 1e3 * w.field_t[0], 1e3 * w.field_t[1], 1e3 * w.field_t[2], 1e3 * w.torque_nm[0], 1e3 * w.torque_nm[1], 1e3 * w.torque_nm[2], 1e3 * w.force_n[0], 1e3 * w.force_n[1], 1e3 * w.force_n[2]);
    }
    print!("{s}");
    Ok(())
}
