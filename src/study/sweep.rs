//! One run of a study plan ([`super::plan`]) and its row of results: the parameters, the
//! exit status, every expectation, what the script reported, the peak and p98 coil current,
//! the peak I²t, the safety events and trips. A row depends only on the plan and the run's
//! index (deterministic lockstep simulation), never on the machine or the order.
//!
//! Rows are stored one JSON file per run (`DIR/runs/000042.json`, written whole and renamed
//! into place, so a killed sweep leaves no half row) and become the study table
//! ([`super::table`]).

use super::plan::{Level, Plan};
use crate::runtime::controller::{LoopConfig, RunParadigm};
use crate::runtime::peaks::PeakTrace;
use crate::runtime::plan::RunPlan;
use crate::sim::rig::SimOptions;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The result of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Index in the plan.
    pub run: usize,
    /// Axis key → level.
    pub params: Vec<(String, Level)>,
    /// `passed`, `failed` (an expectation or the upright judgement), `stopped` (safety) or
    /// `error` (the run could not be set up or the script failed).
    pub status: String,
    /// As `emns script`/`simulate` would exit: 0 passed, 1 failed or stopped, 2 error.
    pub exit_code: i32,
    /// The error or stop, if any.
    pub message: String,
    /// Simulate runs: every agent stayed upright (`None` for scripts).
    pub upright: Option<bool>,
    /// Every expectation: (file:line, passed, message).
    pub expectations: Vec<(String, bool, String)>,
    /// `report(#{ … })` values of a script.
    pub reports: BTreeMap<String, Value>,
    /// p98 over the run of the largest |actual coil current| (drivers' output; A).
    pub p98_current_a: f64,
    /// Max over the run of the largest |actual coil current| (A).
    pub peak_current_a: f64,
    /// p98 over the run of the largest |commanded coil current| (A).
    pub p98_command_a: f64,
    /// Max over the run of the largest |commanded coil current| (A).
    pub peak_command_a: f64,
    /// Highest coil I²t level (fraction of the budget).
    pub peak_i2t: f64,
    /// Simulate runs: RMS of the actuator angles α, β of every agent over the judging
    /// window (°, the true angles; NaN for scripts).
    pub rms_actuator_deg: f64,
    /// Simulate runs: RMS of the pendulum angles φ, θ likewise (°).
    pub rms_pendulum_deg: f64,
    /// Safety events.
    pub safety_events: usize,
    /// Agents dropped by the safety monitor.
    pub trips: usize,
    /// Run time when it ended (s).
    pub end_s: f64,
    /// Wall time of the run (s; in the run file only, not the table: it is the machine's).
    pub wall_s: f64,
}

/// Run `i` of `plan`; `record` is the folder for its MCAP recording when the plan keeps them.
pub fn run_one(plan: &Plan, i: usize, record: Option<&Path>) -> RunRow {
    let t0 = std::time::Instant::now();
    let params = plan.point(i);
    let mut row = RunRow {
        run: i,
        params: params.clone(),
        status: "error".into(),
        exit_code: 2,
        message: String::new(),
        upright: None,
        expectations: Vec::new(),
        reports: BTreeMap::new(),
        p98_current_a: f64::NAN,
        peak_current_a: f64::NAN,
        p98_command_a: f64::NAN,
        peak_command_a: f64::NAN,
        peak_i2t: f64::NAN,
        rms_actuator_deg: f64::NAN,
        rms_pendulum_deg: f64::NAN,
        safety_events: 0,
        trips: 0,
        end_s: 0.0,
        wall_s: 0.0,
    };
    let rec = record.map(|d| d.join(format!("{i:06}.mcap")));
    let r = match plan.run.kind.as_str() {
        "script" => run_script(plan, &params, rec.as_deref(), &mut row),
        _ => run_simulate(plan, &params, &mut row),
    };
    if let Err(e) = r {
        row.status = "error".into();
        row.exit_code = 2;
        row.message = e;
    }
    row.wall_s = t0.elapsed().as_secs_f64();
    row
}

fn get<'a>(params: &'a [(String, Level)], key: &str) -> Option<&'a Level> {
    params.iter().find(|(k, _)| k == key).map(|(_, l)| l)
}

fn num(params: &[(String, Level)], key: &str, default: f64) -> f64 {
    get(params, key).map_or(default, Level::num)
}

/// The run's seed: the `seed` axis, else 1.
fn seed(params: &[(String, Level)]) -> u64 {
    num(params, "seed", 1.0).round().max(0.0) as u64
}

/// A calibration named by a plan: a path, or a file in the bundled `calibrations/msrl/`.
fn calibration_file(name: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(name);
    if crate::bundled::is_file(&p) {
        return Ok(p);
    }
    if let Some(f) = crate::config::paths::find(
        crate::config::paths::Kind::Calibrations,
        &format!("msrl/{name}"),
    ) {
        return Ok(f);
    }
    Err(format!(
        "calibration.true = {name:?}: no such file here or in calibrations/msrl/ (e.g. OctoMag_Calibration.yaml)"
    ))
}

/// The true-model perturbation of the `calibration.*` axes (its draws seeded by the run).
fn perturbation(params: &[(String, Level)]) -> Option<crate::magnetics::perturb::Perturbation> {
    let gain = num(params, "calibration.gain_error", 0.0);
    let shift = num(params, "calibration.shift_mm", 0.0) * 1e-3;
    (gain != 0.0 || shift != 0.0).then(|| crate::magnetics::perturb::Perturbation {
        gain_sigma: gain,
        shift_sigma_m: shift,
        seed: seed(params),
    })
}

/// The setup with the `setup.AGENT.FIELD` axes applied.
fn setup_for(
    name: &str,
    params: &[(String, Level)],
) -> Result<crate::config::setup::Setup, String> {
    let mut setup = crate::config::setup::find_setup(name).map_err(|e| e.to_string())?;
    for (k, l) in params {
        let Some(rest) = k.strip_prefix("setup.") else {
            continue;
        };
        let Some((agent, field)) = rest.rsplit_once('.') else {
            continue;
        };
        let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
        let a = setup
            .agents
            .iter_mut()
            .find(|a| a.name == agent)
            .ok_or_else(|| {
                format!(
                    "{k}: setup {name} has no agent `{agent}` (agents: {})",
                    names.join(", ")
                )
            })?;
        let v = l.num();
        match field {
            "lever_m" => a.agent.magnet_lever_m = v,
            "moment_am2" => a.agent.moment_am2 = v,
            "pivot_x_m" => a.pivot_m.x = v,
            "pivot_y_m" => a.pivot_m.y = v,
            "pivot_z_m" => a.pivot_m.z = v,
            _ => return Err(format!("{k}: unknown agent field")),
        }
    }
    Ok(setup)
}

fn run_simulate(plan: &Plan, params: &[(String, Level)], row: &mut RunRow) -> Result<(), String> {
    let spec = &plan.run;
    let setup = setup_for(spec.setup.as_deref().unwrap_or_default(), params)?;
    let n = setup.agents.len();
    let ctrl = setup.system.field.clone();
    let mut truth = match get(params, "calibration.true") {
        Some(l) => crate::config::models::load_for(&setup, &calibration_file(&l.text())?)
            .map_err(|e| format!("calibration.true: {e}"))?,
        None => ctrl.clone(),
    };
    let scale = num(params, "calibration.scale", 1.0);
    if scale != 1.0 {
        truth = crate::magnetics::perturb::scaled(&truth, scale);
    }
    if let Some(p) = perturbation(params) {
        truth = p.apply(&truth);
    }
    let paradigm = match spec.paradigm.as_str() {
        "field" => RunParadigm::Field(spec.field_mt * 1e-3),
        _ => RunParadigm::Torque,
    };
    let mut cfg = LoopConfig::new(paradigm, n);
    if let Some(a) = &spec.allocation {
        cfg.allocation = a.clone();
    }
    cfg.integrator_until_s = spec.integrator.then_some(f64::INFINITY);
    let mut delay = setup.control.delay;
    delay.predictor = num(
        params,
        "control.predictor",
        f64::from(u8::from(delay.predictor)),
    ) != 0.0;
    delay.estimate_error = num(params, "control.delay_error", 0.0);
    delay.interaction = num(
        params,
        "control.interaction",
        f64::from(u8::from(delay.interaction)),
    ) != 0.0;
    cfg.delay = Some(delay);
    let period_s = 1.0 / setup.system.control_rate_hz;
    let (driver_ms, mocap_ms) = match get(params, "rig.delay_ms") {
        // whole periods at the driver, the rest at the motion capture
        Some(l) => {
            let d = l.num().max(0.0);
            let k = (d * 1e-3 / period_s + 1e-9).floor();
            (k * period_s * 1e3, d - k * period_s * 1e3)
        }
        None => (
            num(params, "rig.driver_delay_ms", 0.0),
            num(params, "rig.latency_ms", 0.0),
        ),
    };
    let deg = std::f64::consts::PI / 180.0;
    let opts = SimOptions {
        seed: seed(params),
        mocap_latency_s: mocap_ms.max(0.0) * 1e-3,
        noise_rad: num(params, "rig.noise_deg", 0.0) * deg,
        tilt_rad: [
            num(params, "rig.tilt_y_deg", 0.0) * deg,
            num(params, "rig.tilt_x_deg", 0.0) * deg,
        ],
        driver_delay_periods: (driver_ms.max(0.0) * 1e-3 / period_s + 1e-9).floor() as usize,
        release_at_s: vec![spec.release_s; n],
        hand_jitter_rad: get(params, "rig.hand_jitter_deg")
            .map_or(SimOptions::default().hand_jitter_rad, |l| l.num() * deg),
        ..SimOptions::default()
    };
    let mut plan = RunPlan::with_models(setup, ctrl, truth);
    plan.cfg = cfg;
    plan.sim = opts;
    let run = super::simrun::SimRun {
        plan,
        duration_s: spec.duration_s,
        judge_from_s: spec.judge_from_s.unwrap_or(spec.release_s + 4.5),
    };
    let mut trace = PeakTrace::with_capacity((spec.duration_s / period_s) as usize + 1);
    let out = super::simrun::run_sim(&run, |r| trace.push(r)).map_err(|e| e.to_string())?;
    row.set_peaks(&trace);
    row.peak_i2t = out.peak_i2t;
    // RMS over agents and both planes: √(mean of the squared per-axis RMS values)
    let rms = |i: usize, j: usize| {
        let n = out.agents.len().max(1) as f64;
        let s: f64 = out
            .agents
            .iter()
            .map(|a| a.rms_rad[i].powi(2) + a.rms_rad[j].powi(2))
            .sum();
        (s / (2.0 * n)).sqrt().to_degrees()
    };
    // a run that ended before the judging window has no RMS to give
    let judged = out.end_s > run.judge_from_s;
    row.rms_actuator_deg = if judged { rms(0, 1) } else { f64::NAN };
    row.rms_pendulum_deg = if judged { rms(2, 3) } else { f64::NAN };
    row.safety_events = out.safety_events;
    row.trips = out.trips;
    row.end_s = out.end_s;
    row.upright = Some(out.upright);
    let stopped = !matches!(
        out.stop,
        None | Some(crate::runtime::safety::StopReason::Completed)
    );
    (row.status, row.exit_code) = if stopped {
        ("stopped".into(), 1)
    } else if out.upright {
        ("passed".into(), 0)
    } else {
        ("failed".into(), 1)
    };
    if let Some(r) = out.stop.filter(|_| stopped) {
        row.message = r.to_string();
    }
    Ok(())
}

fn run_script(
    plan: &Plan,
    params: &[(String, Level)],
    record: Option<&Path>,
    row: &mut RunRow,
) -> Result<(), String> {
    let path = plan
        .script_path()
        .ok_or_else(|| "[run] script is missing".to_string())?;
    let mut sets: BTreeMap<String, String> = plan
        .run
        .params
        .iter()
        .map(|(k, v)| {
            let t = match v {
                toml::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            (k.clone(), t)
        })
        .collect();
    for (k, l) in params {
        if let Some(name) = k.strip_prefix("param.") {
            sets.insert(name.to_string(), l.text());
        }
    }
    let opts = crate::script::runner::RunOptions {
        setup: plan.run.setup.clone(),
        true_calibration: get(params, "calibration.true")
            .map(|l| calibration_file(&l.text()))
            .transpose()?,
        true_perturbation: perturbation(params),
        seed: seed(params),
        sets,
        record: record.map(Path::to_path_buf),
        trace_peaks: true,
        ..Default::default()
    };
    let out = crate::script::runner::run_script(&path, &opts)?;
    row.exit_code = out.exit_code;
    row.message = out.error.clone().unwrap_or_default();
    let ledger = out.session.ledger();
    out.session.local(|g| {
        row.expectations = ledger
            .expects
            .iter()
            .map(|e| (e.at.clone(), e.passed, e.message.clone()))
            .collect();
        row.reports = ledger.reports.clone();
        if let Some(trace) = g.peak_trace.take() {
            row.set_peaks(&trace);
        }
        row.peak_i2t = g.peak_thermal.iter().fold(0.0, |m: f64, l| m.max(*l));
        row.safety_events = super::simrun::notable_safety_events(&g.rt.safety().events);
        row.trips = g.rt.safety().tripped().iter().filter(|t| **t).count();
        row.end_s = g.rt.time_s();
        let stopped =
            g.rt.safety()
                .stop_reason()
                .is_some_and(|r| *r != crate::runtime::safety::StopReason::Completed);
        row.status = match out.exit_code {
            0 => "passed",
            1 if stopped && row.expectations.iter().all(|e| e.1) => "stopped",
            1 => "failed",
            _ => "error",
        }
        .into();
    })?;
    Ok(())
}

impl RunRow {
    /// The run's current columns from its trace: actual (`*_current_a`) and commanded
    /// (`*_command_a`).
    fn set_peaks(&mut self, trace: &PeakTrace) {
        let p = trace.peaks();
        self.p98_current_a = p.actual_p98_a;
        self.peak_current_a = p.actual_max_a;
        self.p98_command_a = p.command_p98_a;
        self.peak_command_a = p.command_max_a;
    }

    /// The run file's JSON.
    pub fn to_json(&self) -> Value {
        // [key, value] pairs: the plan's axis order survives the file
        let params: Vec<Value> = self
            .params
            .iter()
            .map(|(k, l)| match l {
                Level::Num(v) => json!([k, v]),
                Level::Int(i) => json!([k, i]),
                Level::Text(t) => json!([k, t]),
            })
            .collect();
        let f = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
        json!({
            "run": self.run,
            "params": params,
            "status": self.status,
            "exit_code": self.exit_code,
            "message": self.message,
            "upright": self.upright,
            "expectations": self.expectations.iter()
                .map(|(at, ok, m)| json!({"at": at, "passed": ok, "message": m}))
                .collect::<Vec<_>>(),
            "reports": self.reports,
            "p98_current_a": f(self.p98_current_a),
            "peak_current_a": f(self.peak_current_a),
            "p98_command_a": f(self.p98_command_a),
            "peak_command_a": f(self.peak_command_a),
            "peak_i2t": f(self.peak_i2t),
            "rms_actuator_deg": f(self.rms_actuator_deg),
            "rms_pendulum_deg": f(self.rms_pendulum_deg),
            "safety_events": self.safety_events,
            "trips": self.trips,
            "end_s": f(self.end_s),
            "wall_s": f(self.wall_s),
        })
    }

    /// Read a run file's JSON back (`what` names it in errors).
    pub fn from_json(v: &Value, what: &str) -> Result<RunRow, String> {
        let bad = |k: &str| {
            format!("{what}: `{k}` is missing or of the wrong type (a damaged run file: delete it and run the sweep again)")
        };
        let n = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
        let u = |k: &str| v.get(k).and_then(Value::as_u64).ok_or_else(|| bad(k));
        let params = v
            .get("params")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("params"))?
            .iter()
            .map(|p| {
                let k = p[0].as_str().ok_or_else(|| bad("params"))?;
                let l = match &p[1] {
                    Value::String(s) => Level::Text(s.clone()),
                    Value::Number(n) if n.is_i64() => Level::Int(n.as_i64().unwrap_or(0)),
                    other => Level::Num(other.as_f64().unwrap_or(f64::NAN)),
                };
                Ok((k.to_string(), l))
            })
            .collect::<Result<Vec<_>, String>>()?;
        let expectations = v
            .get("expectations")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("expectations"))?
            .iter()
            .map(|e| {
                (
                    e["at"].as_str().unwrap_or("").to_string(),
                    e["passed"].as_bool().unwrap_or(false),
                    e["message"].as_str().unwrap_or("").to_string(),
                )
            })
            .collect();
        let reports = v
            .get("reports")
            .and_then(Value::as_object)
            .map(|m| m.iter().map(|(k, x)| (k.clone(), x.clone())).collect())
            .unwrap_or_default();
        Ok(RunRow {
            run: u("run")? as usize,
            params,
            status: v["status"]
                .as_str()
                .ok_or_else(|| bad("status"))?
                .to_string(),
            exit_code: v["exit_code"].as_i64().ok_or_else(|| bad("exit_code"))? as i32,
            message: v["message"].as_str().unwrap_or("").to_string(),
            upright: v["upright"].as_bool(),
            expectations,
            reports,
            p98_current_a: n("p98_current_a"),
            peak_current_a: n("peak_current_a"),
            p98_command_a: n("p98_command_a"),
            peak_command_a: n("peak_command_a"),
            peak_i2t: n("peak_i2t"),
            rms_actuator_deg: n("rms_actuator_deg"),
            rms_pendulum_deg: n("rms_pendulum_deg"),
            safety_events: u("safety_events")? as usize,
            trips: u("trips")? as usize,
            end_s: n("end_s"),
            wall_s: n("wall_s"),
        })
    }
}

/// The run file of run `i` in a sweep folder.
pub fn run_file(dir: &Path, i: usize) -> PathBuf {
    dir.join("runs").join(format!("{i:06}.json"))
}

/// Write a row's run file whole (temporary file, then rename).
pub fn save(dir: &Path, row: &RunRow) -> Result<(), String> {
    let f = run_file(dir, row.run);
    let tmp = f.with_extension(format!("json.tmp{}", std::process::id()));
    let text = serde_json::to_string(&row.to_json()).map_err(|e| e.to_string())?;
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, &f))
        .map_err(|e| format!("{}: cannot write the run file: {e}", f.display()))
}

/// Every run file in a sweep folder, in run order.
pub fn load_rows(dir: &Path) -> Result<Vec<RunRow>, String> {
    let runs = dir.join("runs");
    let rd = std::fs::read_dir(&runs).map_err(|e| {
        format!(
            "{}: cannot read the runs: {e} (is this a folder written by emns sweep run?)",
            runs.display()
        )
    })?;
    let mut rows = Vec::new();
    for e in rd.flatten() {
        let p = e.path();
        if p.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&p)
            .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        let v: Value = serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}: {e} (a damaged run file: delete it and run the sweep again)",
                p.display()
            )
        })?;
        rows.push(RunRow::from_json(&v, &p.display().to_string())?);
    }
    rows.sort_by_key(|r| r.run);
    Ok(rows)
}
