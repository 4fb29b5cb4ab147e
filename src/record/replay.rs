//! Offline allocation replay (the paper's allocation comparison was computed from a
//! recorded run): rebuild every controlling tick's tasks from the recorded states and
//! controller outputs (magnet position, measured α/β, lever, moment, torque or field
//! command; tripped agents left out), run any strategy on them with the controller's
//! calibration and the recorded limits and saturation policy, and compare norms.
//! Replaying the recorded strategy reproduces the recorded currents (to rounding), which
//! checks the replay itself.

use super::reader::{Log, ReadError};
use super::schema as sch;
use crate::allocation::{
    AgentTask, Allocation, Allocator, FieldTask, SaturationPolicy, TorqueTask, STRATEGY_NAMES,
};
use crate::magnetics::FieldModel;
use crate::runtime::sample::TickSample;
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

/// `v`, or an error naming the channel and field a damaged recording lacks.
fn need(log: &Log, v: f64, topic: &str, field: &str) -> Result<f64, ReadError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(log.content_error(format!("{topic}: no value for `{field}`")))
    }
}

/// The allocation task of agent `k` of tick `s` (its measured state and controller output).
fn task_of(log: &Log, s: &TickSample, k: usize, name: &str) -> Result<AgentTask, ReadError> {
    let a = &s.agents[k];
    let (st, ct) = (sch::agent_state(name), sch::agent_control(name));
    let magnet = Vector3::new(
        need(log, a.magnet_m[0], &st, "magnet_m.x")?,
        need(log, a.magnet_m[1], &st, "magnet_m.y")?,
        need(log, a.magnet_m[2], &st, "magnet_m.z")?,
    );
    let u = [
        need(log, a.output[0], &ct, "u_alpha")?,
        need(log, a.output[1], &ct, "u_beta")?,
    ];
    Ok(if s.field_paradigm {
        AgentTask::Field(FieldTask {
            magnet_m: magnet,
            field_t: need(log, a.field_cmd_t, &ct, "field_cmd_t")?,
            u_alpha: u[0],
            u_beta: u[1],
        })
    } else {
        AgentTask::Torque(TorqueTask {
            magnet_m: magnet,
            alpha: need(log, a.meas_rad[0], &st, "measured_rad.alpha")?,
            beta: need(log, a.meas_rad[1], &st, "measured_rad.beta")?,
            lever_m: need(log, a.lever_m, &ct, "lever_m")?,
            moment_am2: need(log, a.moment_am2, &ct, "moment_am2")?,
            torque_body_nm: [u[1], u[0]],
        })
    })
}

/// The controlling ticks of a recording with their tasks, streamed from the tick reader
/// ([`super::ticks`]): `f` per controlling tick (tripped agents left out).
pub fn for_each_recorded_tick(
    log: &Log,
    mut f: impl FnMut(RecordedTick) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    let shape = super::ticks::shape(log)?;
    super::ticks::for_each_tick(log, &shape, |s| {
        if !s.controlling {
            return Ok(());
        }
        let mut tasks = Vec::new();
        for (k, name) in shape.names.iter().enumerate() {
            if s.agents[k].active {
                tasks.push(task_of(log, s, k, name)?);
            }
        }
        let n = s.n_coils;
        f(RecordedTick {
            t_s: need(log, s.t_s, sch::ALLOCATION, "t_s")?,
            tasks,
            strategy: s.strategy.to_string(),
            policy: SaturationPolicy::from_name(s.policy).unwrap_or(SaturationPolicy::Report),
            limits_a: s.limits_a[..n].to_vec(),
            currents_a: s.alloc_a[..n].to_vec(),
        })
    })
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

/// `e`, naming the recording when it does not already (a replay that cannot run says which
/// file).
fn naming(log: &Log, e: String) -> String {
    let file = log.path.display().to_string();
    if e.contains(&file) {
        e
    } else {
        format!("{file}: {e}")
    }
}

/// The strategies checked and the controller's model of a replay of `log`.
fn prepare(
    log: &Log,
    calibration: Option<&std::path::Path>,
    strategies: &[String],
) -> Result<FieldModel, String> {
    for s in strategies {
        check_strategy(s)?;
    }
    controller_model(log, calibration).map_err(|e| naming(log, e))
}

/// The recorded ticks, the recorded strategy recomputed, and each requested strategy.
pub fn run_replay(
    log: &Log,
    calibration: Option<&std::path::Path>,
    strategies: &[String],
) -> Result<(Vec<RecordedTick>, StrategyReplay, Vec<StrategyReplay>), String> {
    let at = |e: String| naming(log, e);
    let model = prepare(log, calibration, strategies)?;
    let ticks = recorded_ticks(log).map_err(|e| at(e.to_string()))?;
    if ticks.is_empty() {
        return Err(format!(
            "{}: no controlling ticks to replay",
            log.path.display()
        ));
    }
    let recorded = ticks[0].strategy.clone();
    let base = replay(&ticks, &model, &recorded).map_err(at)?;
    let mut out = Vec::new();
    for s in strategies {
        out.push(replay(&ticks, &model, s).map_err(at)?);
    }
    Ok((ticks, base, out))
}

/// The outcome of a streamed replay: the recorded strategy's and each requested one's
/// running statistics.
pub struct ReplayRun {
    /// The recorded strategy (recomputed) and its statistics.
    pub base: (String, ReplayStats),
    /// Each requested strategy and its statistics.
    pub reps: Vec<(String, ReplayStats)>,
}

/// One replayed tick as [`stream_replay`] hands it on.
pub struct ReplayedTick<'a> {
    /// The recorded tick.
    pub tick: &'a RecordedTick,
    /// ‖i‖₂ of the recorded strategy, recomputed (A).
    pub base_norm2_a: f64,
    /// Per requested strategy: ‖i‖₂ (A).
    pub norm2_a: &'a [f64],
    /// Per requested strategy: the currents (A).
    pub currents_a: &'a [Vec<f64>],
}

/// Replay a recording streamed: every controlling tick is recomputed with the recorded
/// strategy and each of `strategies` as it is read, statistics accumulate, and `on_tick`
/// sees each tick (the CSV, a plot). Memory does not grow with the recording.
pub fn stream_replay(
    log: &Log,
    calibration: Option<&std::path::Path>,
    strategies: &[String],
    mut on_tick: impl FnMut(&ReplayedTick) -> Result<(), String>,
) -> Result<ReplayRun, String> {
    let at = |e: String| naming(log, e);
    let model = prepare(log, calibration, strategies)?;
    let mut reps = strategies
        .iter()
        .map(|s| Replayer::new(s).map(|r| (r, ReplayStats::default())))
        .collect::<Result<Vec<_>, _>>()
        .map_err(at)?;
    let mut base: Option<(Replayer, ReplayStats)> = None;
    let mut base_cur = Vec::new();
    let mut norms = vec![0.0; reps.len()];
    let mut currents = vec![Vec::new(); reps.len()];
    for_each_recorded_tick(log, |t| {
        let fail = |m: String| log.content_error(m);
        if base.is_none() {
            base = Some((
                Replayer::new(&t.strategy).map_err(fail)?,
                ReplayStats::default(),
            ));
        }
        let Some((b, bs)) = base.as_mut() else {
            return Ok(());
        };
        let (nb, rb) = b.step(&model, &t, &mut base_cur).map_err(fail)?;
        bs.add(nb, &base_cur, rb);
        bs.max_deviation_a = t
            .currents_a
            .iter()
            .zip(&base_cur)
            .map(|(x, y)| (x - y).abs())
            .fold(bs.max_deviation_a, f64::max);
        for (k, (r, st)) in reps.iter_mut().enumerate() {
            let (n, res) = r.step(&model, &t, &mut currents[k]).map_err(fail)?;
            st.add(n, &currents[k], res);
            if n.is_finite() && nb.is_finite() && n >= nb * (1.0 - 1e-9) {
                st.ge_recorded += 1;
            }
            norms[k] = n;
        }
        on_tick(&ReplayedTick {
            tick: &t,
            base_norm2_a: nb,
            norm2_a: &norms,
            currents_a: &currents,
        })
        .map_err(fail)
    })
    .map_err(|e| at(e.to_string()))?;
    let Some((b, bs)) = base else {
        return Err(format!(
            "{}: no controlling ticks to replay",
            log.path.display()
        ));
    };
    Ok(ReplayRun {
        base: (b.strategy().to_string(), bs),
        reps: reps
            .into_iter()
            .map(|(r, st)| (r.strategy().to_string(), st))
            .collect(),
    })
}
