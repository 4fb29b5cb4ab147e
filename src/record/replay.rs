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

/// The controlling ticks of a recording with their tasks, streamed: one aligned pass over
/// the allocation and every agent's state and control, `f` per controlling tick.
pub fn for_each_recorded_tick(
    log: &Log,
    mut f: impl FnMut(RecordedTick) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    let names = log.agent_names();
    let na = names.len();
    let mut topics = vec![sch::ALLOCATION.to_string()];
    topics.extend(names.iter().map(|n| sch::agent_state(n)));
    topics.extend(names.iter().map(|n| sch::agent_control(n)));
    log.aligned(&topics, |_, row| {
        let a = &row[0];
        if a.get("controlling").and_then(|v| v.as_bool()) != Some(true) {
            return Ok(());
        }
        let mut tasks = Vec::new();
        for k in 0..names.len() {
            let (st, c) = (&row[1 + k], &row[1 + na + k]);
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
        f(RecordedTick {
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
        })
    })?;
    Ok(())
}

/// The controlling ticks of a recording with their tasks, in memory (short recordings;
/// `emns replay` streams with [`for_each_recorded_tick`]).
pub fn recorded_ticks(log: &Log) -> Result<Vec<RecordedTick>, ReadError> {
    let mut out = Vec::new();
    for_each_recorded_tick(log, |t| {
        out.push(t);
        Ok(())
    })?;
    Ok(out)
}

/// One strategy, tick by tick.
pub struct Replayer {
    strategy: String,
    alloc: Allocator,
    out: Allocation,
}

impl Replayer {
    /// A replayer of `strategy`.
    pub fn new(strategy: &str) -> Result<Replayer, String> {
        Ok(Replayer {
            strategy: strategy.to_string(),
            alloc: Allocator::by_name(strategy).map_err(|e| e.to_string())?,
            out: Allocation::default(),
        })
    }

    /// The strategy's name.
    pub fn strategy(&self) -> &str {
        &self.strategy
    }

    /// Allocate tick `t` into `currents_a`; returns ‖i‖₂ (NaN where the allocation failed)
    /// and the relative task error (NaN when not computed). A strategy that does not fit the
    /// recorded paradigm is an error.
    pub fn step(
        &mut self,
        model: &FieldModel,
        t: &RecordedTick,
        currents_a: &mut Vec<f64>,
    ) -> Result<(f64, f64), String> {
        currents_a.clear();
        if t.tasks.is_empty() {
            currents_a.resize(t.currents_a.len(), 0.0);
            return Ok((0.0, f64::NAN));
        }
        match self
            .alloc
            .allocate(model, &t.tasks, &t.limits_a, t.policy, &mut self.out)
        {
            Ok(()) => {
                currents_a.extend_from_slice(self.out.currents());
                Ok((self.out.norm2_a, self.out.residual_relative))
            }
            Err(e) => {
                if e.to_string().contains("needs") {
                    return Err(format!(
                        "strategy `{}` does not fit the recorded paradigm: {e}",
                        self.strategy
                    ));
                }
                currents_a.resize(t.currents_a.len(), f64::NAN);
                Ok((f64::NAN, f64::NAN))
            }
        }
    }
}

/// Running statistics of one strategy's replay (what `emns replay` prints), in constant
/// memory.
#[derive(Clone, Debug, Default)]
pub struct ReplayStats {
    /// Ticks replayed.
    pub ticks: usize,
    sum_sq_norm2: f64,
    finite: usize,
    /// Largest |i| of any coil (A).
    pub max_abs_a: f64,
    /// Largest relative task error.
    pub residual_relative_max: f64,
    /// Ticks where ‖i‖₂ ≥ the recorded strategy's (both finite).
    pub ge_recorded: usize,
    /// Largest |recomputed − recorded| current (A; for the recorded strategy).
    pub max_deviation_a: f64,
}

impl ReplayStats {
    /// Add one tick.
    pub fn add(&mut self, norm2_a: f64, currents_a: &[f64], residual_relative: f64) {
        self.ticks += 1;
        if norm2_a.is_finite() {
            self.sum_sq_norm2 += norm2_a * norm2_a;
            self.finite += 1;
        }
        self.max_abs_a = currents_a
            .iter()
            .fold(self.max_abs_a, |m, v| m.max(v.abs()));
        if residual_relative.is_finite() {
            self.residual_relative_max = self.residual_relative_max.max(residual_relative);
        }
    }

    /// RMS of ‖i‖₂ (A) over the finite ticks.
    pub fn rms_norm2_a(&self) -> f64 {
        (self.sum_sq_norm2 / self.finite.max(1) as f64).sqrt()
    }
}

/// Run `strategy` on every recorded tick.
pub fn replay(
    ticks: &[RecordedTick],
    model: &FieldModel,
    strategy: &str,
) -> Result<StrategyReplay, String> {
    let mut rep = Replayer::new(strategy)?;
    let mut r = StrategyReplay {
        strategy: strategy.to_string(),
        norm2_a: Vec::with_capacity(ticks.len()),
        currents_a: Vec::with_capacity(ticks.len()),
        residual_relative_max: 0.0,
    };
    let mut cur = Vec::new();
    for t in ticks {
        let (norm2, residual) = rep.step(model, t, &mut cur)?;
        if residual.is_finite() {
            r.residual_relative_max = r.residual_relative_max.max(residual);
        }
        r.norm2_a.push(norm2);
        r.currents_a.push(cur.clone());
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
