//! `emns simulate`: the closed loop on the simulated rig without scripting; CSV of every
//! tick (contract columns) and a summary.

use super::parse::floats;
use super::CliError;
use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::SaturationPolicy;
use crate::config::setup::find_setup;
use crate::config::setup::Setup;
use crate::runtime::controller::{LoopConfig, RunParadigm};
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::safety::{SafetyState, StopReason};
use crate::runtime::sample::TickSample;
use crate::sim::rig::{PivotMove, Push, SimOptions};
use crate::study::simrun::SimRun;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Setup name (calibrations/setups/NAME.toml) or path.
    #[arg(long)]
    setup: String,
    /// Controller's calibration (MSRL YAML); default: the system's field model.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// The rig's true calibration; default: the controller's.
    #[arg(long)]
    true_calibration: Option<PathBuf>,
    /// torque or field.
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: String,
    /// Field magnitude for field alignment (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Allocation strategy (default: one_step for torque, field_alignment for field).
    #[arg(long)]
    allocation: Option<String>,
    /// Saturation policy.
    #[arg(long, default_value = "report")]
    saturation: String,
    /// Simulated duration (s).
    #[arg(long)]
    duration: f64,
    /// Seed of all randomness.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Release time of every agent (s), or a comma list per agent.
    #[arg(long, default_value = "0.5")]
    release_at: String,
    /// Integrator on from release until this time (s), then held (default: on from
    /// release for the whole run — the paper's LQR with integral action).
    #[arg(long, conflicts_with = "no_integrator")]
    integrator_until: Option<f64>,
    /// Run plain LQR: integrators off for the whole run.
    #[arg(long)]
    no_integrator: bool,
    /// Motion-capture frame tilt a,b (degrees, about y and x).
    #[arg(long, allow_hyphen_values = true)]
    tilt_deg: Option<String>,
    /// Gravity-offset correction a,b (degrees) applied to every agent.
    #[arg(long, allow_hyphen_values = true)]
    offset_deg: Option<String>,
    /// Angle noise σ (rad).
    #[arg(long, default_value_t = 1e-4)]
    noise_rad: f64,
    /// Motion-capture latency (s).
    #[arg(long, default_value_t = 0.005)]
    latency_s: f64,
    /// Torque push agent:t:τx,τy:dur (N·m, body frame); repeatable.
    #[arg(long, allow_hyphen_values = true)]
    push: Vec<String>,
    /// Move a pivot agent:x,y,z:speed (m, m/s), starting at release + 2 s; repeatable.
    #[arg(long, allow_hyphen_values = true)]
    move_pivot: Vec<String>,
    /// Judge the summary from this time on (s); default release + 4.5 s.
    #[arg(long)]
    judge_from: Option<f64>,
    /// Extra command delay of the drivers, in control periods.
    #[arg(long, default_value_t = 0)]
    driver_delay_periods: usize,
    /// Leave out the dipole–dipole interaction between the agents' magnets.
    #[arg(long)]
    no_interaction: bool,
    /// Write every tick as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Record the run (MCAP; see `emns inspect`).
    #[arg(long, value_name = "OUT.mcap")]
    record: Option<PathBuf>,
    #[command(flatten)]
    split: super::record_args::SplitArgs,
    /// The live status view in this terminal, the run paced at --speed × real time (keys as
    /// for `emns script --tui`: q abort, z zero, Tab agent, ? help).
    #[arg(long)]
    tui: bool,
    /// With --tui: pace the run at F × real time.
    #[arg(long, value_name = "F", default_value_t = 1.0, requires = "tui")]
    speed: f64,
}

fn agent_index(setup: &Setup, name: &str) -> Result<usize, CliError> {
    setup
        .agents
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| {
            CliError::input(format!(
                "unknown agent `{name}` — setup {} has: {}",
                setup.name,
                setup
                    .agents
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

/// The run `emns simulate` asks for, built and checked before anything runs: the setup,
/// the controller's and the rig's models, the loop configuration, the rig's options, the
/// duration and the judging window (`study::simrun::SimRun`, the plan sweeps and
/// `emns reproduce` run too).
pub fn plan(a: &SimulateArgs) -> Result<SimRun, CliError> {
    let setup = find_setup(&a.setup)?;
    let models = crate::config::models::run_models(
        &setup,
        a.calibration.as_deref(),
        a.true_calibration.as_deref(),
    )
    .map_err(CliError::input)?;
    let (ctrl_model, true_model) = (models.controller, models.truth);
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 3600.0) {
        return Err(CliError::input(format!(
            "--duration {}: give 0 < S ≤ 3600 seconds",
            a.duration
        )));
    }
    let paradigm = match a.paradigm.as_str() {
        "torque" => RunParadigm::Torque,
        _ => {
            if !(a.field_t.is_finite() && a.field_t > 0.0) {
                return Err(CliError::input(
                    "--field-t: a positive field magnitude in T",
                ));
            }
            RunParadigm::Field(a.field_t)
        }
    };
    let saturation = SaturationPolicy::from_name(&a.saturation).ok_or_else(|| {
        CliError::input(format!(
            "--saturation {}: use one of {}",
            a.saturation,
            POLICY_NAMES.join(", ")
        ))
    })?;
    let n_agents = setup.agents.len();
    let rel = super::parse::float_list(&a.release_at, "--release-at")?;
    let release: Vec<f64> = match rel.len() {
        1 => vec![rel[0]; n_agents],
        n if n == n_agents => rel,
        n => {
            return Err(CliError::input(format!(
                "--release-at: {n} values for {n_agents} agents"
            )))
        }
    };
    let deg2 = |s: &Option<String>, flag: &str| -> Result<[f64; 2], CliError> {
        Ok(match s {
            Some(t) => {
                let v = floats(t, 2, flag)?;
                [v[0].to_radians(), v[1].to_radians()]
            }
            None => [0.0, 0.0],
        })
    };
    let tilt = deg2(&a.tilt_deg, "--tilt-deg")?;
    let offset = deg2(&a.offset_deg, "--offset-deg")?;
    let mut pushes = Vec::new();
    for p in &a.push {
        let parts: Vec<&str> = p.split(':').collect();
        if parts.len() != 4 {
            return Err(CliError::input(format!(
                "--push {p:?}: expected agent:t:τx,τy:dur"
            )));
        }
        let t = floats(parts[1], 1, "--push t")?[0];
        let tau = floats(parts[2], 2, "--push τx,τy")?;
        let dur = floats(parts[3], 1, "--push dur")?[0];
        pushes.push(Push {
            agent: agent_index(&setup, parts[0])?,
            t_s: t,
            torque_body_nm: [tau[0], tau[1]],
            duration_s: dur,
        });
    }
    let mut moves = Vec::new();
    for m in &a.move_pivot {
        let parts: Vec<&str> = m.split(':').collect();
        if parts.len() != 3 {
            return Err(CliError::input(format!(
                "--move-pivot {m:?}: expected agent:x,y,z:speed"
            )));
        }
        let k = agent_index(&setup, parts[0])?;
        let target = floats(parts[1], 3, "--move-pivot x,y,z")?;
        let speed = floats(parts[2], 1, "--move-pivot speed")?[0];
        if speed <= 0.0 {
            return Err(CliError::input(
                "--move-pivot: speed must be positive (m/s)",
            ));
        }
        moves.push(PivotMove {
            agent: k,
            target_m: [target[0], target[1], target[2]],
            speed_m_s: speed,
            start_s: release[k] + 2.0,
        });
    }
    let opts = SimOptions {
        seed: a.seed,
        mocap_latency_s: a.latency_s,
        noise_rad: a.noise_rad,
        tilt_rad: tilt,
        release_at_s: release.clone(),
        pushes,
        moves,
        dipole_interaction: !a.no_interaction,
        driver_delay_periods: a.driver_delay_periods,
        ..SimOptions::default()
    };
    // the paradigm's defaults (strategy, weights, raw velocities), then the flags
    let mut cfg = LoopConfig::new(paradigm, n_agents);
    if let Some(strategy) = &a.allocation {
        cfg.allocation = strategy.clone();
    }
    cfg.saturation = saturation;
    cfg.integrator_until_s = if a.no_integrator {
        None
    } else {
        Some(a.integrator_until.unwrap_or(f64::INFINITY))
    };
    cfg.gravity_offset_rad = vec![offset; n_agents];
    let judge_from_s = a
        .judge_from
        .unwrap_or(release.iter().cloned().fold(0.0, f64::max) + 4.5);
    Ok(SimRun {
        setup,
        controller_model: ctrl_model,
        true_model,
        cfg,
        opts,
        duration_s: a.duration,
        judge_from_s,
    })
}

/// What a caller of [`execute`] does around the run (the command prints; Python keeps the
/// ticks and lets its own Ctrl-C in). Every method has a do-nothing default.
pub trait SimulateHooks {
    /// Install the process's Ctrl-C/SIGTERM/SIGHUP handler for the run (the command does;
    /// an embedding interpreter keeps its own and answers [`interrupt`](Self::interrupt)).
    fn signal_handlers(&self) -> bool {
        false
    }
    /// Before the first tick: the preflight's lines and, when it warns, its verdict.
    fn preflight(&mut self, _lines: &[String], _verdict: Option<&str>) {}
    /// Before the first tick: the tick table's agents, coils and paradigm.
    fn started(&mut self, _agents: &[String], _n_coils: usize, _field_paradigm: bool) {}
    /// After every tick: its sample.
    fn tick(&mut self, _sample: &TickSample) {}
    /// Before every tick: `Some(false)` ramps the run down (Ctrl-C), `Some(true)` zeroes
    /// the coils at once (a second Ctrl-C).
    fn interrupt(&mut self) -> Option<bool> {
        None
    }
}

/// A finished `emns simulate` run: what the command prints, and the judged numbers.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The preflight's lines.
    pub preflight: Vec<String>,
    /// The summary the command prints.
    pub summary: String,
    /// Every agent upright in the judging window.
    pub upright: bool,
    /// The judged numbers (JSON: per agent upright, RMS and max true angles in degrees;
    /// p98 and max of the largest coil current in A; ticks; the judging window's start).
    pub outcome: serde_json::Value,
    /// One line per safety event.
    pub safety: Vec<String>,
    /// Why the run stopped (`completed` for the planned end).
    pub stop: Option<String>,
    /// The recording's report line (with `--record`).
    pub recording: Option<String>,
    /// Set when the run stopped before its planned end (the command exits 1 with it).
    pub error: Option<String>,
}

/// The hooks of the command: the preflight printed before the run, the process's signal
/// handlers.
struct PrintHooks;

impl SimulateHooks for PrintHooks {
    fn signal_handlers(&self) -> bool {
        true
    }
    fn preflight(&mut self, lines: &[String], verdict: Option<&str>) {
        for l in lines {
            println!("{l}");
        }
        if let Some(v) = verdict {
            println!("warning: {v}");
        }
    }
}

/// `emns simulate`: the run, then its recording's report, the summary and the safety
/// events; exit 1 when it stopped early.
pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let done = execute(&a, &mut PrintHooks)?;
    if let Some(r) = &done.recording {
        println!("{r}");
    }
    print!("{}", done.summary);
    for line in &done.safety {
        println!("safety: {line}");
    }
    match done.error {
        None => Ok(()),
        Some(message) => Err(CliError { message, code: 1 }),
    }
}

/// Run the simulation: the plan on the lockstep driver (or, with --tui, paced by the
/// real-time driver), its CSV and recording written as it goes, `hooks` told of the
/// preflight and of every tick; every path out ends with the coils at zero and the
/// recording finalized.
pub fn execute(a: &SimulateArgs, hooks: &mut dyn SimulateHooks) -> Result<Simulated, CliError> {
    super::tui_run::check_args(a.tui, a.speed)?;
    a.split.split(a.record.is_some())?;
    a.split.encoding(a.record.is_some())?;
    let plan = plan(a)?;
    let (setup, cfg) = (&plan.setup, &plan.cfg);
    let mut rt = plan.runtime().map_err(|e| CliError::input(e.to_string()))?;
    // preflight: what the coils will have to do, before the first tick (the simulated rig
    // warns; hardware backends refuse)
    let pre = crate::runtime::preflight::preflight(
        setup,
        &plan.controller_model,
        cfg,
        &setup.system.max_currents_a(),
        &crate::runtime::preflight::start_poses(setup),
        "start",
    )?;
    let pre_lines = pre.lines();
    hooks.preflight(&pre_lines, pre.verdict().as_deref());
    let recording = start_recording(a, &plan, &mut rt, &pre)?;
    let steps = (plan.duration_s / rt.period_s()).round() as usize;
    let judgement = crate::study::simrun::Judgement::new(
        setup.agents.len(),
        setup.system.coils.len(),
        plan.judge_from_s,
        steps,
    );
    let names: Vec<String> = setup.agents.iter().map(|g| g.name.clone()).collect();
    let field_paradigm = matches!(cfg.paradigm, RunParadigm::Field(_));
    hooks.started(&names, setup.system.coils.len(), field_paradigm);
    // the CSV is written as the run goes (memory does not grow with the run)
    let csv = match &a.csv {
        Some(path) => Some(
            crate::record::csv::CsvWriter::create(
                path,
                &names,
                setup.system.coils.len(),
                field_paradigm,
            )
            .map_err(|e| CliError::input(format!("{e} — check --csv")))?,
        ),
        None => None,
    };
    // --tui: the view beside the run, the ticks paced at --speed × real time; q and z
    // take the Ctrl-C paths (flags checked between ticks)
    let flags = if hooks.signal_handlers() {
        super::interrupt::install_ctrl_c()
    } else {
        Default::default()
    };
    let view = if a.tui {
        let v = super::tui_run::start(
            std::path::Path::new("simulate"),
            format!("lockstep, paced ×{}", a.speed),
            a.record.as_deref(),
            &flags,
        )?;
        rt.set_telemetry(v.board.clone());
        v.board.set_config(crate::runtime::telemetry::LiveConfig {
            setup: setup.clone(),
            model: plan.controller_model.clone(),
            cfg: cfg.clone(),
            limits_a: setup.system.max_currents_a(),
            backend: "simulated rig".into(),
            hardware: false,
        });
        Some(v)
    } else {
        None
    };
    // the run on the runtime's drivers: lockstep as fast as the machine allows, or (--tui)
    // the real-time driver paced at --speed × real time, a plain thread (no privileges)
    let mut run = SimulateRun {
        rt,
        judgement,
        csv,
        csv_error: None,
        flags,
        hooks,
        steps,
        ticks: 0,
        timing: crate::runtime::driver::LoopTiming::default(),
    };
    if view.is_some() {
        let plain = crate::runtime::realtime::RtConfig {
            spin_s: 0.0,
            ..crate::runtime::realtime::RtConfig::plain()
        };
        let pace_s = run.rt.period_s() / a.speed;
        crate::runtime::driver::realtime(&mut run, &plain, pace_s);
    } else if let Err(reason) = crate::runtime::driver::lockstep(&mut run, steps) {
        run.stop(reason);
    }
    // every path out of a run ends with the coils at zero
    let SimulateRun {
        mut rt,
        judgement,
        csv,
        csv_error,
        timing,
        ..
    } = run;
    rt.shutdown(StopReason::Completed);
    if let Some(v) = view {
        if let Err(e) = v.finish() {
            eprintln!("warning: {e}");
        }
    }
    let mut report = None;
    if let Some(rec) = recording {
        drop(rt.take_sink());
        let end = crate::record::meta::end_record(&mut rt, &timing);
        let r = rec
            .finish(vec![("emns.end".to_string(), end)])
            .map_err(|e| CliError::input(e.to_string()))?;
        report = Some(super::record_args::report(&r));
    }
    if let Some(e) = csv_error {
        return Err(CliError::input(format!("{e} — check --csv")));
    }
    if let Some(w) = csv {
        w.finish()
            .map_err(|e| CliError::input(format!("{e} — check --csv")))?;
    }
    let agents = judgement.agents();
    let (p98_a, max_a) = judgement.peak_currents_a();
    let outcome = serde_json::json!({
        "agents": setup.agents.iter().zip(&agents).map(|(g, o)| serde_json::json!({
            "name": g.name,
            "upright": o.upright,
            "rms_deg": o.rms_rad.map(f64::to_degrees),
            "max_deg": o.max_rad.map(f64::to_degrees),
        })).collect::<Vec<_>>(),
        "angles": ANGLE_ORDER,
        "p98_largest_current_a": p98_a,
        "max_largest_current_a": max_a,
        "judge_from_s": plan.judge_from_s,
        "ticks": judgement.ticks(),
        "saturated_ticks_judged": judgement.saturated_ticks_judged(),
    });
    let stop = rt.safety().stop_reason();
    let error = match &stop {
        Some(StopReason::Completed) | None => None,
        Some(r) => Some(format!(
            "the run stopped early: {r}{} (coils ramped to zero)",
            rt.last_error()
                .as_ref()
                .map(|m| format!(" — {m}"))
                .unwrap_or_default()
        )),
    };
    Ok(Simulated {
        preflight: pre_lines,
        summary: judgement.summary(setup),
        upright: judgement.upright(),
        outcome,
        safety: crate::runtime::safety::describe_run(&rt.safety().events, |k| setup.agent_name(k)),
        stop: stop.map(|r| r.to_string()),
        recording: report,
        error,
    })
}

/// The order of the four angles in the outcome's per-agent arrays.
const ANGLE_ORDER: [&str; 4] = ["alpha", "beta", "phi", "theta"];

/// Start the recording of `--record` (the run's provenance, the preflight as its first
/// event and, when it warns, a log line) and attach it to the runtime.
fn start_recording(
    a: &SimulateArgs,
    plan: &SimRun,
    rt: &mut Runtime,
    pre: &crate::runtime::preflight::Preflight,
) -> Result<Option<crate::record::writer::Recording>, CliError> {
    let Some(path) = &a.record else {
        return Ok(None);
    };
    let (rec, sink) = crate::record::writer::start_run(
        path,
        &crate::record::meta::RunInfo {
            command: "simulate",
            script: None,
            setup: &plan.setup,
            calibration: a.calibration.as_deref(),
            true_calibration: a.true_calibration.as_deref(),
            controller_model_hash: crate::magnetics::field_model::model_hash(
                &plan.controller_model,
            ),
            seed: a.seed,
            clock: "lockstep",
        },
        a.split.split(true)?,
        a.split.encoding(true)?,
    )
    .map_err(|e| CliError::input(e.to_string()))?;
    rt.set_sink(Box::new(sink));
    rt.emit(
        crate::runtime::sample::EventKind::Preflight,
        pre.lines().join("\n"),
    );
    if let Some(v) = pre.verdict() {
        rt.emit(
            crate::runtime::sample::EventKind::Log {
                level: "warn".into(),
                file: "preflight".into(),
                line: 0,
            },
            v,
        );
    }
    Ok(Some(rec))
}

/// `emns simulate`'s work around each tick: the interrupt flags (q, Ctrl-C, SIGTERM,
/// SIGHUP: ramp down; z or a second Ctrl-C: zero at once), the planned end, every tick's
/// record for the CSV and the summary.
struct SimulateRun<'h> {
    rt: Runtime,
    /// The caller's hooks (ticks, interrupts).
    hooks: &'h mut dyn SimulateHooks,
    judgement: crate::study::simrun::Judgement,
    csv: Option<crate::record::csv::CsvWriter>,
    /// The first failed CSV write (the run goes on; the command fails at the end).
    csv_error: Option<String>,
    flags: (
        std::sync::Arc<std::sync::atomic::AtomicBool>,
        std::sync::Arc<std::sync::atomic::AtomicBool>,
    ),
    steps: usize,
    ticks: usize,
    /// The paced loop's timing; the view shows it from the samples, so nothing is kept
    /// (no capacity: nothing is pushed).
    timing: crate::runtime::driver::LoopTiming,
}

impl SimulateRun<'_> {
    /// End the controlled phase for `reason` (the ramp-down follows; a stop already under
    /// way keeps its reason).
    fn stop(&mut self, reason: StopReason) {
        if matches!(
            self.rt.safety().state(),
            SafetyState::Normal | SafetyState::Holding { .. }
        ) {
            self.rt.request_stop(reason);
        }
    }
}

impl crate::runtime::driver::Driven for SimulateRun<'_> {
    type Halt = StopReason;
    fn runtime(&mut self) -> &mut Runtime {
        &mut self.rt
    }
    fn before_tick(&mut self) -> Result<(), StopReason> {
        use std::sync::atomic::Ordering;
        if self.ticks >= self.steps {
            return Err(StopReason::Completed);
        }
        let asked = self.hooks.interrupt();
        if asked == Some(true) || self.flags.1.load(Ordering::SeqCst) {
            // z or a second Ctrl-C: zero at once
            self.rt.request_stop(StopReason::Interrupt);
            self.rt.request_stop(StopReason::Interrupt);
            return Err(StopReason::Interrupt);
        }
        if asked.is_some() || self.flags.0.load(Ordering::SeqCst) {
            // q, Ctrl-C, SIGTERM, SIGHUP: ramp down, keep the recording
            return Err(StopReason::Interrupt);
        }
        self.ticks += 1;
        Ok(())
    }
    fn after_tick(&mut self, _status: TickStatus) -> Result<(), StopReason> {
        let sample = self.rt.sample();
        self.judgement.push(sample);
        self.hooks.tick(sample);
        if let Some(w) = &mut self.csv {
            if let Err(e) = w.push(sample) {
                self.csv_error.get_or_insert(e);
                self.csv = None;
            }
        }
        Ok(())
    }
}

impl crate::runtime::driver::RealtimeDriven for SimulateRun<'_> {
    fn timing(&mut self) -> &mut crate::runtime::driver::LoopTiming {
        &mut self.timing
    }
    fn halted(&mut self, reason: StopReason) {
        self.stop(reason);
    }
}
