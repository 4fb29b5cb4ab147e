//! Offline allocation replay (the paper's allocation comparison was computed from a
//! recorded run): rebuild every controlling tick's tasks from the recorded states and
//! controller outputs (magnet position, measured α/β, lever, moment, torque or field
//! command; tripped agents left out), run any strategy on them with the controller's
//! calibration and the recorded limits and saturation policy, and compare norms.
//! Replaying the recorded strategy reproduces the recorded currents (to rounding), which
//! checks the replay itself.

use super::reader::{field, Log, ReadError};
use super::schema as sch;
use crate::allocation::{
    AgentTask, Allocation, Allocator, FieldTask, SaturationPolicy, TorqueTask, STRATEGY_NAMES,
};
use crate::magnetics::FieldModel;
use nalgebra::Vector3;
use std::path::Path;

/// One tick's recorded allocation inputs and output.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTick {
    /// Run time (s).
    pub t_s: f64,
    /// Tasks of the active agents, in setup order.
    pub tasks: Vec<AgentTask>,
    /// Recorded strategy.
    pub strategy: String,
    /// Recorded policy.
    pub policy: SaturationPolicy,
    /// Limits (A).
    pub limits_a: Vec<f64>,
    /// Recorded allocation currents (A).
    pub currents_a: Vec<f64>,
}

/// Replay of one strategy over a run.
#[derive(Clone, Debug, PartialEq)]
pub struct StrategyReplay {
    /// Strategy name.
    pub strategy: String,
    /// Per tick ‖i‖₂ (A), NaN where the allocation failed.
    pub norm2_a: Vec<f64>,
    /// Per tick currents (A).
    pub currents_a: Vec<Vec<f64>>,
    /// Largest relative task error of the delivered currents (0 = the task is met exactly;
    /// e.g. two-step with two agents on eight coils is a least-squares fit).
    pub residual_relative_max: f64,
}

impl StrategyReplay {
    /// RMS of ‖i‖₂ (A) over the finite ticks.
    pub fn rms_norm2_a(&self) -> f64 {
        let v: Vec<f64> = self
            .norm2_a
            .iter()
            .cloned()
            .filter(|x| x.is_finite())
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    }

    /// Largest |i| of any coil (A).
    pub fn max_abs_a(&self) -> f64 {
        self.currents_a
            .iter()
            .flatten()
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    }
}

fn num(log: &Log, v: &serde_json::Value, topic: &str, path: &str) -> Result<f64, ReadError> {
    field(v, path).ok_or_else(|| log.content_error(format!("{topic}: no field `{path}`")))
}

fn nums(log: &Log, v: &serde_json::Value, topic: &str, key: &str) -> Result<Vec<f64>, ReadError> {
    super::reader::numbers(v, key)
        .ok_or_else(|| log.content_error(format!("{topic}: no array `{key}`")))
}

/// The controlling ticks of a recording with their tasks.
pub fn recorded_ticks(log: &Log) -> Result<Vec<RecordedTick>, ReadError> {
    let alloc = log.json(sch::ALLOCATION)?;
    let streams = log.agent_streams()?;
    let len = streams.aligned_len(&[alloc.len()]);
    let (names, states, controls) = (&streams.names, &streams.states, &streams.controls);
    let mut out = Vec::new();
    for i in 0..len {
        let a = &alloc[i];
        if a.get("controlling").and_then(|v| v.as_bool()) != Some(true) {
            continue;
        }
        let mut tasks = Vec::new();
        for k in 0..names.len() {
            let (st, c) = (&states[k][i], &controls[k][i]);
            let topic = sch::agent_state(&names[k]);
            if st.get("active").and_then(|v| v.as_bool()) != Some(true) {
                continue;
            }
            let magnet = Vector3::new(
                num(log, st, &topic, "magnet_m.x")?,
                num(log, st, &topic, "magnet_m.y")?,
                num(log, st, &topic, "magnet_m.z")?,
            );
            let ctopic = sch::agent_control(&names[k]);
            let u = [
                num(log, c, &ctopic, "u_alpha")?,
                num(log, c, &ctopic, "u_beta")?,
            ];
            let torque = c.get("paradigm").and_then(|p| p.as_str()) == Some("torque");
            tasks.push(if torque {
                AgentTask::Torque(TorqueTask {
                    magnet_m: magnet,
                    alpha: num(log, st, &topic, "measured_rad.alpha")?,
                    beta: num(log, st, &topic, "measured_rad.beta")?,
                    lever_m: num(log, c, &ctopic, "lever_m")?,
                    moment_am2: num(log, c, &ctopic, "moment_am2")?,
                    torque_body_nm: [u[1], u[0]],
                })
            } else {
                AgentTask::Field(FieldTask {
                    magnet_m: magnet,
                    field_t: num(log, c, &ctopic, "field_cmd_t")?,
                    u_alpha: u[0],
                    u_beta: u[1],
                })
            });
        }
        let policy = a
            .get("policy")
            .and_then(|p| p.as_str())
            .and_then(SaturationPolicy::from_name)
            .unwrap_or(SaturationPolicy::Report);
        out.push(RecordedTick {
            t_s: num(log, a, sch::ALLOCATION, "t_s")?,
            tasks,
            strategy: a
                .get("strategy")
                .and_then(|s| s.as_str())
                .unwrap_or("")
                .to_string(),
            policy,
            limits_a: nums(log, a, sch::ALLOCATION, "limits_a")?,
            currents_a: nums(log, a, sch::ALLOCATION, "currents_a")?,
        });
    }
    Ok(out)
}

/// Run `strategy` on every recorded tick.
pub fn replay(
    ticks: &[RecordedTick],
    model: &FieldModel,
    strategy: &str,
) -> Result<StrategyReplay, String> {
    let mut alloc = Allocator::by_name(strategy).map_err(|e| e.to_string())?;
    let mut out = Allocation::default();
    let mut r = StrategyReplay {
        strategy: strategy.to_string(),
        norm2_a: Vec::with_capacity(ticks.len()),
        currents_a: Vec::with_capacity(ticks.len()),
        residual_relative_max: 0.0,
    };
    for t in ticks {
        if t.tasks.is_empty() {
            r.norm2_a.push(0.0);
            r.currents_a.push(vec![0.0; t.currents_a.len()]);
            continue;
        }
        match alloc.allocate(model, &t.tasks, &t.limits_a, t.policy, &mut out) {
            Ok(()) => {
                if out.residual_relative.is_finite() {
                    r.residual_relative_max = r.residual_relative_max.max(out.residual_relative);
                }
                r.norm2_a.push(out.norm2_a);
                r.currents_a.push(out.currents().to_vec());
            }
            Err(e) => {
                if e.to_string().contains("needs") {
                    return Err(format!(
                        "strategy `{strategy}` does not fit the recorded paradigm: {e}"
                    ));
                }
                r.norm2_a.push(f64::NAN);
                r.currents_a.push(vec![f64::NAN; t.currents_a.len()]);
            }
        }
    }
    Ok(r)
}

/// Largest |recomputed − recorded| current over the run (A).
pub fn max_deviation_a(ticks: &[RecordedTick], r: &StrategyReplay) -> f64 {
    ticks
        .iter()
        .zip(&r.currents_a)
        .flat_map(|(t, c)| t.currents_a.iter().zip(c).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

/// The controller's calibration of a recording: `override_path` if given, else the
/// attached calibration file, else the recorded system file; checked against the
/// recorded model hash.
pub fn controller_model(log: &Log, override_path: Option<&Path>) -> Result<FieldModel, String> {
    let cal = log.meta("emns.calibration");
    let want = cal.and_then(|m| m.get("controller_model_fnv1a64")).cloned();
    let model = if let Some(p) = override_path {
        crate::magnetics::yaml::load_mpem_yaml(p).map_err(|e| e.to_string())?
    } else {
        let att = cal.and_then(|m| m.get("controller_attachment"));
        match (cal.and_then(|m| m.get("controller_source")), att) {
            (Some(src), Some(name)) if src == "file" => {
                let bytes = log
                    .attachments
                    .iter()
                    .find(|(n, _, _)| n == name)
                    .map(|(_, _, b)| b)
                    .ok_or_else(|| {
                        format!(
                            "{}: the calibration attachment `{name}` is missing — pass --calibration FILE",
                            log.path.display()
                        )
                    })?;
                let text = String::from_utf8_lossy(bytes);
                crate::magnetics::yaml::parse_mpem_yaml(&text, Path::new(name))
                    .map_err(|e| e.to_string())?
            }
            (Some(src), None) if src == "file" => {
                let p = cal
                    .and_then(|m| m.get("controller_path"))
                    .ok_or("the recording names no calibration path — pass --calibration FILE")?;
                crate::magnetics::yaml::load_mpem_yaml(Path::new(p)).map_err(|e| e.to_string())?
            }
            _ => {
                let setup = log.meta("emns.setup");
                let text = setup.and_then(|m| m.get("system_toml")).ok_or_else(|| {
                    format!(
                        "{}: the recording has no system file in its metadata — pass --calibration FILE",
                        log.path.display()
                    )
                })?;
                let path = setup
                    .and_then(|m| m.get("system_path"))
                    .cloned()
                    .unwrap_or_default();
                crate::magnetics::system::System::parse(text, Path::new(&path))
                    .map_err(|e| e.to_string())?
                    .field
            }
        }
    };
    let got = crate::magnetics::field_model::model_hash(&model);
    if let Some(w) = want {
        if w != got {
            return Err(format!(
                "{}: this calibration (model hash {got}) is not the one the run used ({w}) — pass --calibration with the run's file",
                log.path.display()
            ));
        }
    }
    Ok(model)
}

/// Check a strategy name.
pub fn check_strategy(name: &str) -> Result<(), String> {
    if STRATEGY_NAMES.contains(&name) {
        Ok(())
    } else {
        Err(format!(
            "--allocation {name}: unknown strategy — use one of: {}",
            STRATEGY_NAMES.join(", ")
        ))
    }
}
