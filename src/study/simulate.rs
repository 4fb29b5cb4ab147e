//! `emns simulate`'s run as a library call: a plan ([`SimRun`]) ticked by the runtime's
//! lockstep driver — or, beside a live view, paced by the real-time driver — with its
//! outputs written as it goes (the tick CSV; the recording, the preflight its first event),
//! the caller's hooks told of the preflight and of every tick, and the judged result. The
//! command (`cli::simulate`) turns its flags into the plan and the outputs and prints;
//! Python's `emns.simulate` keeps the ticks.
//!
//! Invariants: every path out of [`execute`] — the planned end, an interrupt, a safety
//! stop, a failed CSV write — ends with the coils at zero and the recording finalized; the
//! tick's work here (judgement, hooks, CSV row) allocates nothing per tick beyond the CSV
//! writer's buffer.

use crate::config::setup::Setup;
use crate::record::encode::Encoding;
use crate::record::writer::{Split, WriteSummary};
use crate::runtime::controller::RunParadigm;
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::safety::{SafetyState, StopReason};
use crate::runtime::sample::TickSample;
use crate::runtime::telemetry::Telemetry;
use crate::study::simrun::{Judgement, SimRun};
use std::path::Path;
use std::sync::Arc;

/// What a caller of [`execute`] does around the run (the command prints and answers its
/// Ctrl-C; Python keeps the ticks and answers its own). Every method has a do-nothing
/// default.
pub trait SimulateHooks {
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

/// Where the run's recording goes and what its provenance names.
pub struct RecordTo<'a> {
    /// The MCAP file (the first part of a split recording); `None`: only the live server.
    pub path: Option<&'a Path>,
    /// Split into files of a size or duration.
    pub split: Split,
    /// Message encoding.
    pub encoding: Encoding,
    /// The controller's calibration file, if one was given.
    pub calibration: Option<&'a Path>,
    /// The rig's true calibration file, if one was given.
    pub true_calibration: Option<&'a Path>,
    /// The run's seed.
    pub seed: u64,
    /// The scene channels' rate (Hz; 0: none).
    pub scene_hz: f64,
    /// The live Foxglove server, fed with the same messages.
    pub live: Option<Arc<crate::record::live::LiveServer>>,
}

/// A live view beside the run: its board, and the pace (multiple of real time).
pub struct Paced {
    /// The view's board (the run publishes its ticks and configuration to it).
    pub board: Arc<Telemetry>,
    /// Ticks at this multiple of real time.
    pub speed: f64,
}

/// What the run writes as it goes.
#[derive(Default)]
pub struct Outputs<'a> {
    /// Every tick as a CSV row.
    pub csv: Option<&'a Path>,
    /// The recording.
    pub record: Option<RecordTo<'a>>,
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
    /// p98 and max of the largest actual coil current — `*_current_a` — and of the largest
    /// commanded one — `*_command_a` — in A; ticks; the judging window's start).
    pub outcome: serde_json::Value,
    /// One line per safety event.
    pub safety: Vec<String>,
    /// Why the run stopped (`completed` for the planned end).
    pub stop: Option<String>,
    /// The recording's summary (with a recording).
    pub recording: Option<WriteSummary>,
    /// Set when the run stopped before its planned end (the command exits 1 with it).
    pub error: Option<String>,
}

/// The order of the four angles in the outcome's per-agent arrays.
const ANGLE_ORDER: [&str; 4] = ["alpha", "beta", "phi", "theta"];

/// A run ready to tick: its runtime built, the preflight told to the hooks, the recording
/// and the CSV open — nothing energised yet. [`Ready::run`] runs it; dropping it instead
/// leaves the coils as they are: at zero.
pub struct Ready<'p, 'h> {
    plan: &'p SimRun,
    run: SimulateRun<'h>,
    recording: Option<crate::record::writer::Recording>,
    preflight: Vec<String>,
}

/// Prepare `plan` with its outputs (the CSV, the recording); an error here (the
/// controllers, the preflight, a file that cannot be written) leaves nothing energised.
pub fn prepare<'p, 'h>(
    plan: &'p SimRun,
    out: &Outputs<'_>,
    hooks: &'h mut dyn SimulateHooks,
) -> Result<Ready<'p, 'h>, String> {
    let (setup, cfg) = (&plan.plan.setup, &plan.plan.cfg);
    let mut rt = plan.runtime().map_err(|e| e.to_string())?;
    // preflight: what the coils will have to do, before the first tick (the simulated rig
    // warns; hardware backends refuse)
    let pre = crate::runtime::preflight::preflight(
        setup,
        &plan.plan.controller_model,
        cfg,
        &setup.system.max_currents_a(),
        &crate::runtime::preflight::start_poses(setup),
        "start",
    )
    .map_err(|e| e.to_string())?;
    let preflight = pre.lines();
    hooks.preflight(&preflight, pre.verdict().as_deref());
    let recording = match &out.record {
        Some(to) => Some(start_recording(to, plan, &mut rt, &pre)?),
        None => None,
    };
    let steps = (plan.duration_s / rt.period_s()).round() as usize;
    let judgement = Judgement::new(
        setup.agents.len(),
        setup.system.coils.len(),
        plan.judge_from_s,
        steps,
    );
    let names: Vec<String> = setup.agents.iter().map(|g| g.name.clone()).collect();
    let field_paradigm = matches!(cfg.paradigm, RunParadigm::Field(_));
    hooks.started(&names, setup.system.coils.len(), field_paradigm);
    // the CSV is written as the run goes (memory does not grow with the run)
    let csv = match out.csv {
        Some(path) => Some(
            crate::record::csv::CsvWriter::create(
                path,
                &names,
                setup.system.coils.len(),
                field_paradigm,
            )
            .map_err(|e| format!("{e} — check --csv"))?,
        ),
        None => None,
    };
    Ok(Ready {
        plan,
        run: SimulateRun {
            rt,
            judgement,
            csv,
            csv_error: None,
            hooks,
            steps,
            ticks: 0,
            timing: crate::runtime::driver::LoopTiming::default(),
        },
        recording,
        preflight,
    })
}

impl Ready<'_, '_> {
    /// Run to the planned end (or an interrupt, or a safety stop): lockstep as fast as the
    /// machine allows, or, `paced`, by the real-time driver on a plain thread (no
    /// privileges) beside a live view. The coils end at zero and the recording is
    /// finalized on every path.
    pub fn run(self, paced: Option<Paced>) -> Result<Simulated, String> {
        let Ready {
            plan,
            mut run,
            recording,
            preflight,
        } = self;
        let (setup, cfg) = (&plan.plan.setup, &plan.plan.cfg);
        if let Some(p) = &paced {
            run.rt.set_telemetry(p.board.clone());
            p.board.set_config(crate::runtime::telemetry::LiveConfig {
                setup: setup.clone(),
                model: plan.plan.controller_model.clone(),
                cfg: cfg.clone(),
                limits_a: setup.system.max_currents_a(),
                backend: "simulated rig".into(),
                hardware: false,
            });
            let plain = crate::runtime::realtime::RtConfig {
                spin_s: 0.0,
                ..crate::runtime::realtime::RtConfig::plain()
            };
            let pace_s = run.rt.period_s() / p.speed;
            crate::runtime::driver::realtime(&mut run, &plain, pace_s);
        } else {
            let steps = run.steps;
            if let Err(reason) = crate::runtime::driver::lockstep(&mut run, steps) {
                run.stop(reason);
            }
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
        let mut summary = None;
        if let Some(rec) = recording {
            drop(rt.take_sink());
            let end = crate::record::meta::end_record(&mut rt, &timing);
            summary = Some(
                rec.finish(vec![("emns.end".to_string(), end)])
                    .map_err(|e| e.to_string())?,
            );
        }
        if let Some(e) = csv_error {
            return Err(format!("{e} — check --csv"));
        }
        if let Some(w) = csv {
            w.finish().map_err(|e| format!("{e} — check --csv"))?;
        }
        Ok(judged(plan, setup, &rt, &judgement, preflight, summary))
    }
}

/// Prepare and run `plan` without a view (see [`prepare`] and [`Ready::run`]).
pub fn execute(
    plan: &SimRun,
    out: &Outputs<'_>,
    hooks: &mut dyn SimulateHooks,
) -> Result<Simulated, String> {
    prepare(plan, out, hooks)?.run(None)
}

/// The result of a finished run.
fn judged(
    plan: &SimRun,
    setup: &Setup,
    rt: &Runtime,
    judgement: &Judgement,
    preflight: Vec<String>,
    recording: Option<WriteSummary>,
) -> Simulated {
    let agents = judgement.agents();
    let peaks = judgement.peak_currents();
    let outcome = serde_json::json!({
        "agents": setup.agents.iter().zip(&agents).map(|(g, o)| serde_json::json!({
            "name": g.name,
            "upright": o.upright,
            "rms_deg": o.rms_rad.map(f64::to_degrees),
            "max_deg": o.max_rad.map(f64::to_degrees),
        })).collect::<Vec<_>>(),
        "angles": ANGLE_ORDER,
        "p98_largest_current_a": peaks.actual_p98_a,
        "max_largest_current_a": peaks.actual_max_a,
        "p98_largest_command_a": peaks.command_p98_a,
        "max_largest_command_a": peaks.command_max_a,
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
    Simulated {
        preflight,
        summary: judgement.summary(setup),
        upright: judgement.upright(),
        outcome,
        safety: crate::runtime::safety::describe_run(&rt.safety().events, |k| setup.agent_name(k)),
        stop: stop.map(|r| r.to_string()),
        recording,
        error,
    }
}

/// Start the recording (the run's provenance, the preflight as its first event and, when
/// it warns, a log line) and attach it to the runtime.
fn start_recording(
    to: &RecordTo<'_>,
    plan: &SimRun,
    rt: &mut Runtime,
    pre: &crate::runtime::preflight::Preflight,
) -> Result<crate::record::writer::Recording, String> {
    use crate::record::{scene, writer};
    let outputs = writer::RunOutputs {
        path: to.path.map(Path::to_path_buf),
        split: to.split,
        encoding: to.encoding,
        scene: (to.scene_hz > 0.0).then(|| {
            let model = Arc::new(plan.plan.controller_model.clone());
            (
                scene::SceneGeometry::of_setup(&plan.plan.setup, model, true),
                to.scene_hz,
            )
        }),
        live: to.live.clone(),
    };
    let (rec, sink) = writer::start_run(
        &outputs,
        &crate::record::meta::RunInfo {
            command: "simulate",
            script: None,
            setup: &plan.plan.setup,
            calibration: to.calibration,
            true_calibration: to.true_calibration,
            controller_model_hash: crate::magnetics::field_model::model_hash(
                &plan.plan.controller_model,
            ),
            seed: to.seed,
            clock: "lockstep",
        },
    )
    .map_err(|e| e.to_string())?;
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
    Ok(rec)
}

/// The run's work around each tick: the hooks' interrupt (ramp down, or zero at once), the
/// planned end, every tick's sample to the judgement, the hooks and the CSV.
struct SimulateRun<'h> {
    rt: Runtime,
    /// The caller's hooks (ticks, interrupts).
    hooks: &'h mut dyn SimulateHooks,
    judgement: Judgement,
    csv: Option<crate::record::csv::CsvWriter>,
    /// The first failed CSV write (the run goes on; the call fails at the end).
    csv_error: Option<String>,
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
        if self.ticks >= self.steps {
            return Err(StopReason::Completed);
        }
        match self.hooks.interrupt() {
            Some(true) => {
                // a second Ctrl-C: zero at once
                self.rt.request_stop(StopReason::Interrupt);
                self.rt.request_stop(StopReason::Interrupt);
                return Err(StopReason::Interrupt);
            }
            // Ctrl-C, SIGTERM, SIGHUP: ramp down, keep the recording
            Some(false) => return Err(StopReason::Interrupt),
            None => {}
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
