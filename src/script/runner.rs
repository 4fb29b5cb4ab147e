//! Running scripts (`emns script`), scripted tests (`emns test`) and checks (`emns check`).
//! Every path out of a run — success, expectation failure, script error, safety stop,
//! panic — ends with `Runtime::shutdown`, so the coils are at zero.

use super::api::Shared;
use super::engine::{build, render_eval, render_parse, Sources};
use super::handle::{drain_jobs, Handle, Job, Snapshot};
use super::ledger::Ledger;
use super::request::Request;
use super::session::{LoopTiming, Session};
use crate::config::setup::find_setup;
use crate::runtime::driver::{Driven, RealtimeDriven};
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::plan::RunPlan;
use crate::runtime::safety::StopReason;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;
use std::sync::Arc;

/// Builds a run's hardware backend and its safety settings for a setup (`None`: the
/// simulated rig). The CLI makes one from `--rig` (the `hw` layer); the script layer only
/// calls it.
#[derive(Clone)]
pub struct BackendFactory(
    #[allow(clippy::type_complexity)]
    pub  Arc<
        dyn Fn(
                &crate::config::setup::Setup,
            ) -> Result<Option<crate::runtime::backend::Connected>, String>
            + Send
            + Sync,
    >,
);

impl std::fmt::Debug for BackendFactory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BackendFactory")
    }
}

/// Confirms every release at once (`--operator auto`).
pub struct AutoOperator;

impl super::handle::Operator for AutoOperator {
    fn confirm_release(
        &mut self,
        agent: &str,
        _abort: &std::sync::atomic::AtomicBool,
    ) -> Result<(), String> {
        eprintln!("operator: release of `{agent}` confirmed automatically (--operator auto)");
        Ok(())
    }
}

/// Options of a scripted run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Setup override (default: the script's `// setup: NAME` line, else octomag-1x3d).
    pub setup: Option<String>,
    /// Controller calibration.
    pub calibration: Option<PathBuf>,
    /// True calibration of the simulated rig.
    pub true_calibration: Option<PathBuf>,
    /// Seed.
    pub seed: u64,
    /// `--set name=value`.
    pub sets: BTreeMap<String, String>,
    /// Keep every tick (for `--csv`).
    pub keep_rows: bool,
    /// Record the run to this MCAP file.
    pub record: Option<PathBuf>,
    /// Split the recording into files of a size or duration.
    pub record_split: crate::record::writer::Split,
    /// Message encoding of the recording.
    pub record_encoding: crate::record::encode::Encoding,
    /// The scene channels' rate (Hz; `None`: [`crate::record::scene::DEFAULT_SCENE_HZ`],
    /// `Some(0.0)`: no scene channels).
    pub scene_hz: Option<f64>,
    /// The live Foxglove server (`--foxglove`): the run's messages go to it as well (with
    /// or without a recording file).
    pub foxglove: Option<Arc<crate::record::live::LiveServer>>,
    /// Echo the log.
    pub echo: bool,
    /// Energise even when the preflight refuses (non-simulated backends).
    pub force: bool,
    /// `emns test --filter`: run only tests whose `file::fn` name contains this.
    pub filter: Option<String>,
    /// Model error of the simulated rig: its true model is the (true or controller)
    /// calibration perturbed per coil.
    pub true_perturbation: Option<crate::magnetics::perturb::Perturbation>,
    /// The simulated rig reports no measured currents (the commands stand in, as on a ROS
    /// board without a measured topic or `GetActCurrents`).
    pub unmeasured_currents: bool,
    /// The script's path (for the recording's metadata; set by `run_script`).
    pub script_path: Option<PathBuf>,
    /// Real-time clock: the runtime ticks on its own thread at absolute deadlines.
    pub realtime: bool,
    /// The hardware backend (`--rig`), built for the run's setup; `None` or a factory that
    /// returns `None`: the simulated rig. A hardware backend always runs in real time.
    pub backend: Option<BackendFactory>,
    /// Confirm operator releases without asking (`--operator auto`: the rig emulator, or a
    /// rig whose release is mechanical).
    pub auto_release: bool,
    /// The run's maximum duration (s; `None`: a day): no `wait` may run past it.
    pub max_duration_s: Option<f64>,
    /// Keep every tick's largest actual and commanded coil current for the run's
    /// percentiles (`emns sweep`).
    pub trace_peaks: bool,
    /// Real-time settings of the runtime thread (default: SCHED_FIFO 80, memory locked,
    /// 300 µs spin tail).
    pub rt: Option<crate::runtime::realtime::RtConfig>,
    /// The live view's board (`--tui`): the run publishes its ticks and events to it and
    /// takes its pause and release confirmations (abort and zero use `interrupt`).
    pub telemetry: Option<Arc<crate::runtime::telemetry::Telemetry>>,
    /// Pace a lockstep run on the runtime thread at this multiple of real time (`--tui
    /// --speed F`); `--realtime` and hardware backends follow the real clock instead.
    pub pace_speed: Option<f64>,
    /// Interrupt flags (first Ctrl-C: abort the script and ramp down; second: zero at once).
    pub interrupt: Option<(
        Arc<std::sync::atomic::AtomicBool>,
        Arc<std::sync::atomic::AtomicBool>,
    )>,
    /// The console's cancel flag (`emns repl`: its front end holds it before the run opens);
    /// default: the session's own.
    pub cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

/// The script side of the real-time driver (on the runtime thread, which owns the session):
/// the session's work around each tick, then the queued host calls and the published
/// snapshot between ticks.
struct RealtimeSession<'a> {
    s: Session,
    rx: &'a Receiver<Job>,
    snap: &'a Snapshot,
}

impl Driven for RealtimeSession<'_> {
    type Halt = String;
    fn runtime(&mut self) -> &mut Runtime {
        &mut self.s.rt
    }
    fn before_tick(&mut self) -> Result<(), String> {
        Driven::before_tick(&mut self.s)
    }
    fn after_tick(&mut self, status: TickStatus) -> Result<(), String> {
        Driven::after_tick(&mut self.s, status)
    }
}

impl RealtimeDriven for RealtimeSession<'_> {
    fn timing(&mut self) -> &mut LoopTiming {
        &mut self.s.timing
    }
    fn started(&mut self, report: &crate::runtime::realtime::RtReport) {
        self.snap
            .publish_start(self.s.rt.time_s(), self.s.rt.period_s(), report.summary());
    }
    fn halted(&mut self, why: String) {
        self.s.stopped = Some(why);
    }
    fn before_ramp_tick(&mut self) {
        if self.s.hard_abort.load(std::sync::atomic::Ordering::Relaxed) {
            // second Ctrl-C during the ramp: zero at once
            self.s.rt.request_stop(StopReason::Interrupt);
        }
    }
    fn between_ticks(&mut self) {
        self.snap.publish(self.s.rt.time_s());
        if let Some(why) = &self.s.stopped {
            self.snap.publish_stop(why);
        }
        drain_jobs(self.rx, &mut self.s);
    }
    fn panicked(&mut self) {
        self.s.stopped = Some("internal panic in the control tick".into());
        self.snap.publish_stop("internal panic in the control tick");
    }
    fn finished(&mut self) {
        let why = self
            .s
            .stopped
            .clone()
            .unwrap_or_else(|| "the run is off".into());
        self.snap.publish_stop(&why);
    }
}

/// The real-time loop of a script: the runtime's real-time driver over the session, at
/// `speed` × real time (1 unless a lockstep run is paced for the live view). Ends when the
/// run is off (after the stop ramp) and returns the session.
fn realtime_loop(
    s: Session,
    rx: &Receiver<Job>,
    snap: &Snapshot,
    rt: &crate::runtime::realtime::RtConfig,
    speed: f64,
) -> Session {
    let pace_s = s.rt.period_s() / speed;
    let mut d = RealtimeSession { s, rx, snap };
    crate::runtime::driver::realtime(&mut d, rt, pace_s);
    d.s
}

/// Outcome of a run.
pub struct RunOutcome {
    /// 0 success, 1 experiment failure or safety stop, 2 script error.
    pub exit_code: i32,
    /// Rendered error, if any.
    pub error: Option<String>,
    /// The session after shutdown.
    pub session: Shared,
    /// The recording, when one was written.
    pub recording: Option<Result<crate::record::writer::WriteSummary, String>>,
}

/// Start recording a session (metadata first, then the sink on the runtime): to the file
/// `opts.record` and/or the live server `opts.foxglove`.
fn start_recording(
    session: &Shared,
    src: &str,
    opts: &RunOptions,
) -> Result<crate::record::writer::Recording, String> {
    use crate::record::{meta, scene, writer};
    let setup = session.setup().clone();
    let hardware = !session.simulated();
    let (model_hash, model) = session.local(|g| {
        let m = g.design_inputs().0;
        (crate::magnetics::field_model::model_hash(&m), m.clone())
    })?;
    let hz = opts.scene_hz.unwrap_or(scene::DEFAULT_SCENE_HZ);
    let outputs = writer::RunOutputs {
        path: opts.record.clone(),
        split: opts.record_split,
        encoding: opts.record_encoding,
        scene: (hz > 0.0).then(|| {
            let geo = scene::SceneGeometry::of_setup(&setup, Arc::new(model), !hardware);
            (geo, hz)
        }),
        live: opts.foxglove.clone(),
    };
    let (rec, sink) = writer::start_run(
        &outputs,
        &meta::RunInfo {
            command: "script",
            script: Some((path_of_script(opts), src)),
            setup: &setup,
            calibration: opts.calibration.as_deref(),
            true_calibration: opts.true_calibration.as_deref(),
            controller_model_hash: model_hash,
            seed: opts.seed,
            clock: if opts.realtime || hardware {
                "realtime"
            } else {
                "lockstep"
            },
        },
    )
    .map_err(|e| e.to_string())?;
    session.local(move |g| g.rt.set_sink(Box::new(sink)))?;
    Ok(rec)
}

fn path_of_script(opts: &RunOptions) -> &Path {
    opts.script_path.as_deref().unwrap_or(Path::new("script"))
}

/// Close a recording: detach the sink, write the outcome, finish the file.
fn finish_recording(
    session: &Shared,
    rec: crate::record::writer::Recording,
    exit_code: i32,
    error: Option<&str>,
) -> Result<crate::record::writer::WriteSummary, String> {
    let ledger = session.ledger();
    let end = session.local(|g| {
        drop(g.rt.take_sink());
        let mut m = crate::record::meta::end_record(&mut g.rt, &g.timing);
        for (k, v) in &ledger.params {
            m.insert(format!("param.{k}"), v.clone());
        }
        let passed = ledger.passed();
        m.insert("expectations_passed".into(), passed.to_string());
        m.insert(
            "expectations_failed".into(),
            (ledger.expects.len() - passed).to_string(),
        );
        m.insert("exit_code".into(), exit_code.to_string());
        m.insert("max_duration_s".into(), g.max_duration_s.to_string());
        if let Some(e) = error {
            m.insert("error".into(), e.to_string());
        }
        vec![("emns.end".to_string(), m)]
    })?;
    rec.finish(end).map_err(|e| e.to_string())
}

/// The setup a script names in a `// setup: NAME` line.
pub fn setup_directive(src: &str) -> Option<String> {
    setup_directive_at(src).map(|(_, n)| n)
}

/// The `// setup: NAME` line: its number (1-based) and the name.
fn setup_directive_at(src: &str) -> Option<(usize, String)> {
    src.lines().take(30).enumerate().find_map(|(i, l)| {
        let t = l.trim_start_matches(['/', '!', ' ']);
        t.strip_prefix("setup:")
            .map(|s| (i + 1, s.trim().to_string()))
    })
}

/// The `// perturb-true: gain=…,shift_mm=…,seed=…` line (the simulated rig's true model
/// perturbed, as `--perturb-true` does; the option wins): its number (1-based) and text.
fn perturbation_directive(src: &str) -> Option<(usize, String)> {
    src.lines().take(30).enumerate().find_map(|(i, l)| {
        let t = l.trim_start_matches(['/', '!', ' ']);
        t.strip_prefix("perturb-true:")
            .map(|s| (i + 1, s.trim().to_string()))
    })
}

/// The folder a script's local imports come from (its own; `.` for a bare name).
fn script_dir(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Build a fresh session for the script `path` with source `src`.
pub fn new_session(src: &str, path: &Path, opts: &RunOptions) -> Result<Shared, String> {
    let directive = setup_directive_at(src);
    let name = opts
        .setup
        .clone()
        .or_else(|| directive.as_ref().map(|(_, n)| n.clone()))
        .unwrap_or_else(|| "octomag-1x3d".into());
    let setup = find_setup(&name).map_err(|e| match (&opts.setup, &directive) {
        // the script's own line chose it: the error points there
        (None, Some((line, n))) => {
            format!("{}:{line}: `// setup: {n}`: {e}", path.display())
        }
        _ => e.to_string(),
    })?;
    // the simulated rig's model error: --perturb-true, else the script's own line
    let perturbation = match opts.true_perturbation {
        Some(p) => Some(p),
        None => perturbation_directive(src)
            .map(|(line, text)| {
                crate::magnetics::perturb::Perturbation::parse(&text).map_err(|e| {
                    format!("{}:{line}: `// perturb-true: {text}`: {e}", path.display())
                })
            })
            .transpose()?,
    };
    // the plan is checked (calibrations against the setup's coils) before a backend connects
    let mut plan = RunPlan::load(
        setup,
        opts.calibration.as_deref(),
        opts.true_calibration.as_deref(),
        perturbation.as_ref(),
    )?;
    plan.sim.unmeasured_currents = opts.unmeasured_currents;
    let hardware = match &opts.backend {
        Some(f) => (f.0)(&plan.setup)?,
        None => None,
    };
    let mut s = match hardware {
        None => Session::from_plan(plan, opts.seed)?,
        Some((backend, safety)) => {
            plan.safety = safety;
            let rt = plan.runtime_on(backend).map_err(|e| e.to_string())?;
            Session::with_runtime(&plan.setup, plan.controller_model, plan.cfg, rt)
        }
    };
    s.force = opts.force;
    if let Some(m) = opts.max_duration_s {
        s.max_duration_s = m;
    }
    if opts.trace_peaks {
        s.peak_trace = Some(crate::runtime::peaks::PeakTrace::with_capacity(0));
    }
    if let Some((a, h)) = &opts.interrupt {
        s.abort = a.clone();
        s.hard_abort = h.clone();
    }
    if let Some(c) = &opts.cancel {
        s.cancel = c.clone();
    }
    if opts.keep_rows {
        s.rows = Some(Vec::new());
    }
    if let Some(t) = &opts.telemetry {
        s.attach_telemetry(t.clone());
    }
    let mut ledger = Ledger::new(opts.sets.clone());
    ledger.echo = opts.echo;
    let h = Handle::with_ledger(s, ledger);
    if let Some(t) = &opts.telemetry {
        h.set_operator(Box::new(super::handle::BoardOperator(t.clone())));
    }
    Ok(h)
}

/// Log the real-time loop's settings once the runtime thread has entered them (it publishes
/// them first thing; the wait ends early if the thread is already gone).
fn log_realtime_start(session: &Shared) -> Result<(), String> {
    let summary = loop {
        if let Some(s) = session.snapshot().started() {
            break s;
        }
        if !session.is_realtime() {
            return Ok(());
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    session.log("info", "runtime", &format!("real-time loop: {summary}"))
}

/// End a session: the coils ramp down to zero, the recording (if any) is finalized after.
pub(crate) fn shutdown(session: &Shared, reason: StopReason) {
    let _ = session.call(Request::Shutdown(reason));
}

fn is_safety_stop(msg: &str) -> bool {
    msg.contains("the run stopped at t =")
}

/// A run that ends before the script starts (parse error, refused preflight): coils at
/// zero, recording finalized, exit code 2.
fn ended_before_start(
    session: Shared,
    recording: Option<crate::record::writer::Recording>,
    why: &str,
    error: String,
) -> RunOutcome {
    shutdown(&session, StopReason::ScriptError(why.into()));
    let recording = recording.map(|r| finish_recording(&session, r, 2, Some(&error)));
    RunOutcome {
        exit_code: 2,
        error: Some(error),
        session,
        recording,
    }
}

/// A run opened for a script or a console: the session (preflight of the start
/// configuration passed), its recording, the engine, and — once [`OpenRun::start_clock`]
/// ran — the runtime thread. Every path out of it goes through [`OpenRun::close`]: coils at
/// zero, recording finalized.
pub struct OpenRun {
    /// The script's handle.
    pub session: Shared,
    /// The engine, built for the session.
    pub engine: rhai::Engine,
    /// What error messages quote (the script's text, its folder, the callable names).
    pub sources: Sources,
    recording: Option<crate::record::writer::Recording>,
    ticker: Option<std::thread::JoinHandle<()>>,
}

impl OpenRun {
    /// Open a run of `src` (named `path`, whose folder local imports come from): session,
    /// recording, the start preflight, the engine. `Ok(Err(outcome))`: the run ended before
    /// it started (the preflight refused), already closed.
    pub fn open(
        path: &Path,
        src: &str,
        opts: &RunOptions,
    ) -> Result<Result<OpenRun, RunOutcome>, String> {
        let session = new_session(src, path, opts)?;
        let recording = if opts.record.is_some() || opts.foxglove.is_some() {
            let mut o = opts.clone();
            o.script_path = Some(path.to_path_buf());
            Some(start_recording(&session, src, &o).inspect_err(|_| {
                shutdown(&session, StopReason::ScriptError("recording".into()));
            })?)
        } else {
            None
        };
        if let (Some(t), Some(r)) = (&opts.telemetry, &recording) {
            t.attach_recorder(r.dropped_counter());
        }
        // the preflight of the start configuration, before any coil is energised
        if let Err(e) = session.start_preflight() {
            return Ok(Err(ended_before_start(
                session,
                recording,
                "preflight refused",
                format!("error: {e}"),
            )));
        }
        let dir = script_dir(path);
        let engine = build(&session, &dir);
        let sources = Sources {
            functions: super::check::callable_names(&engine, src),
            main: (path.display().to_string(), src.to_string()),
            dir,
        };
        if opts.auto_release {
            session.set_operator(Box::new(AutoOperator));
        }
        Ok(Ok(OpenRun {
            session,
            engine,
            sources,
            recording,
            ticker: None,
        }))
    }

    /// End a run that never started its clock (a parse error): coils at zero, recording
    /// finalized, exit code 2.
    pub fn end_before_start(self, why: &str, error: String) -> RunOutcome {
        ended_before_start(self.session, self.recording, why, error)
    }

    /// Start the run's clock: the runtime thread in real time (`--realtime`, hardware) or
    /// paced; nothing in lockstep (time advances with `wait`).
    pub fn start_clock(&mut self, opts: &RunOptions) -> Result<(), String> {
        let session = &self.session;
        let hardware = !session.simulated();
        if hardware {
            let delay = session.local(|g| g.rt.controller().describe_delay())?;
            session.log("info", "control", &delay)?;
        }
        let real_clock = opts.realtime || hardware;
        let paced = !real_clock && opts.pace_speed.is_some();
        if !(real_clock || paced) {
            return Ok(());
        }
        session.local(move |g| {
            g.timing.jitter_s = Vec::with_capacity(1 << 20);
            g.timing.latency_s = Vec::with_capacity(if hardware { 1 << 20 } else { 0 });
            g.timing.frame_age_s = Vec::with_capacity(if hardware { 1 << 20 } else { 0 });
        })?;
        let (rt, speed) = if paced {
            // a paced simulation needs no real-time privileges: normal scheduling, no spin
            let rt = crate::runtime::realtime::RtConfig::plain();
            (rt, opts.pace_speed.unwrap_or(1.0).clamp(0.01, 1000.0))
        } else {
            (opts.rt.clone().unwrap_or_default(), 1.0)
        };
        let t = session.spawn_runtime(move |s, rx, snap| realtime_loop(s, rx, snap, &rt, speed))?;
        self.ticker = Some(t);
        log_realtime_start(session)
    }

    /// Close the run: every path ends with the coils at zero (in real time the runtime
    /// thread ramps down at the control rate and then ends; in lockstep the ramp is ticked
    /// here), then the recording is finalized with `code` and `error`.
    pub fn close(self, code: i32, error: Option<String>, reason: StopReason) -> RunOutcome {
        let session = self.session;
        if let Some(t) = self.ticker {
            let _ = session.call(Request::StopIfRunning(reason.clone()));
            let _ = t.join();
        }
        // the session is local again (the runtime thread returned it, even after a panic)
        shutdown(&session, reason);
        let recording = self
            .recording
            .map(|r| finish_recording(&session, r, code, error.as_deref()));
        RunOutcome {
            exit_code: code,
            error,
            session,
            recording,
        }
    }
}

/// What ended a script's evaluation: exit code, rendered error, stop reason.
pub fn classify(
    result: std::thread::Result<Result<(), Box<rhai::EvalAltResult>>>,
    session: &Shared,
    sources: &Sources,
) -> (i32, Option<String>, StopReason) {
    match result {
        Ok(Ok(())) => {
            let failed = session.ledger().failures().next().is_some();
            (if failed { 1 } else { 0 }, None, StopReason::Completed)
        }
        Ok(Err(e)) => {
            let text = render_eval(&e, sources);
            let safety = is_safety_stop(&text);
            let reason = if text.contains("aborted (Ctrl-C)") {
                StopReason::Interrupt
            } else if safety {
                StopReason::Completed
            } else {
                StopReason::ScriptError(text.lines().next().unwrap_or("").to_string())
            };
            let code = if safety || reason == StopReason::Interrupt {
                1
            } else {
                2
            };
            (code, Some(text), reason)
        }
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into());
            (
                2,
                Some(format!("error: internal panic: {msg}")),
                StopReason::Panic(msg),
            )
        }
    }
}

/// Run a script file.
pub fn run_script(path: &Path, opts: &RunOptions) -> Result<RunOutcome, String> {
    let src = crate::bundled::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the script: {e}", path.display()))?;
    let mut run = match OpenRun::open(path, &src, opts)? {
        Ok(r) => r,
        Err(ended) => return Ok(ended),
    };
    let mut ast = match run.engine.compile(&src) {
        Ok(a) => a,
        Err(e) => {
            let error = render_parse(&e, &run.sources);
            return Ok(run.end_before_start("parse error", error));
        }
    };
    ast.set_source(path.display().to_string());
    run.start_clock(opts)?;
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run.engine.run_ast(&ast)));
    let (code, error, reason) = classify(result, &run.session, &run.sources);
    Ok(run.close(code, error, reason))
}

fn stem_of(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// One scripted test's result.
pub struct TestResult {
    /// Skipped (`skip(reason)`, e.g. reference data absent): the reason.
    pub skipped: Option<String>,
    /// `file::fn`.
    pub name: String,
    /// Passed.
    pub passed: bool,
    /// Wall time (s).
    pub wall_s: f64,
    /// Failure details.
    pub detail: String,
}

/// Run every `fn test_*()` of a file, each in a fresh lockstep rig.
pub fn run_test_file(path: &Path, opts: &RunOptions) -> Result<Vec<TestResult>, String> {
    let src = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let dir = script_dir(path);
    let name = path.display().to_string();
    // discover the tests with a throw-away session
    let probe = new_session(&src, path, opts)?;
    let probe_engine = build(&probe, &dir);
    let sources = Sources {
        functions: super::check::callable_names(&probe_engine, &src),
        main: (name.clone(), src.clone()),
        dir: dir.clone(),
    };
    let ast = probe_engine
        .compile(&src)
        .map_err(|e| render_parse(&e, &sources))?;
    shutdown(&probe, StopReason::Completed);
    let tests: Vec<String> = ast
        .iter_functions()
        .filter(|f| f.name.starts_with("test_") && f.params.is_empty())
        .map(|f| f.name.to_string())
        .filter(|t| {
            opts.filter
                .as_deref()
                .is_none_or(|pat| format!("{}::{t}", stem_of(path)).contains(pat))
        })
        .collect();
    let mut out = Vec::new();
    for t in tests {
        let start = std::time::Instant::now();
        let session = new_session(&src, path, opts)?;
        let engine = build(&session, &dir);
        let mut ast = engine
            .compile(&src)
            .map_err(|e| render_parse(&e, &sources))?;
        ast.set_source(name.clone());
        let mut scope = rhai::Scope::new();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            engine.call_fn::<rhai::Dynamic>(&mut scope, &ast, &t, ())
        }));
        let mut skipped = None;
        let (passed, detail) = match r {
            Ok(Ok(_)) => {
                let fails: Vec<String> = session
                    .ledger()
                    .failures()
                    .map(|e| format!("{}: {}", e.at, e.message))
                    .collect();
                (fails.is_empty(), fails.join("; "))
            }
            Ok(Err(e)) => {
                let text = render_eval(&e, &sources);
                match text.find(super::api::util::SKIP_PREFIX) {
                    Some(i) => {
                        let why = text[i + super::api::util::SKIP_PREFIX.len()..]
                            .lines()
                            .next()
                            .unwrap_or("")
                            .to_string();
                        skipped = Some(why);
                        (true, String::new())
                    }
                    None => (false, text),
                }
            }
            Err(_) => (false, "panic".into()),
        };
        shutdown(&session, StopReason::Completed);
        let zero = session
            .local(|g| g.rt.last_command().iter().all(|&i| i == 0.0))
            .unwrap_or(false);
        out.push(TestResult {
            name: format!("{}::{t}", stem_of(path)),
            skipped,
            passed: passed && zero,
            wall_s: start.elapsed().as_secs_f64(),
            detail: if zero {
                detail
            } else {
                format!("{detail}; coils not at zero after the test")
            },
        });
    }
    Ok(out)
}

/// Check a script without running it: syntax and strict variables (compiler), then calls,
/// agent names, paradigms and allocation names (see `script::check`). `Err` joins the
/// findings as `file:line: message — fix` lines (a parse error with its excerpt).
pub fn check_script(path: &Path) -> Result<(), String> {
    let report = check_report(path);
    match report.rendered_parse_error {
        Some(text) => Err(text),
        None if report.findings.is_empty() => Ok(()),
        None => Err(report
            .findings
            .iter()
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join("\n")),
    }
}

/// What `emns check` found in one script.
pub struct CheckReport {
    /// Every finding (a parse error, an unreadable file or an unknown setup is one).
    pub findings: Vec<super::check::Finding>,
    /// A parse error as the run would print it (message, excerpt), for the text form.
    pub rendered_parse_error: Option<String>,
}

/// Check `path` and return the findings (see [`check_script`]).
pub fn check_report(path: &Path) -> CheckReport {
    use super::check::{Finding, Severity};
    let file = path.display().to_string();
    let whole = |message: String| {
        // an error that already names `file:line:` keeps its line
        let line = message
            .strip_prefix(&format!("{file}:"))
            .and_then(|r| r.split(':').next())
            .and_then(|l| l.parse().ok())
            .unwrap_or(0);
        CheckReport {
            findings: vec![Finding {
                file: file.clone(),
                line,
                column: 0,
                severity: Severity::Error,
                message,
                suggestion: None,
            }],
            rendered_parse_error: None,
        }
    };
    let src = match crate::bundled::read_to_string(path) {
        Ok(s) => s,
        Err(e) => return whole(format!("{file}: cannot read the script: {e}")),
    };
    let opts = RunOptions::default();
    let session = match new_session(&src, path, &opts) {
        Ok(s) => s,
        Err(e) => return whole(e),
    };
    let dir = script_dir(path);
    let engine = build(&session, &dir);
    let sources = Sources {
        functions: super::check::callable_names(&engine, &src),
        main: (file.clone(), src.clone()),
        dir: dir.clone(),
    };
    let compiled = engine.compile(&src);
    let setup = session.setup().clone();
    shutdown(&session, StopReason::Completed);
    if let Err(e) = compiled {
        let rendered = render_parse(&e, &sources);
        let pos = e.position();
        let mut message = rendered.lines().next().unwrap_or("").to_string();
        let mut suggestion = None;
        if let Some((m, fix)) = message.split_once(" — ") {
            suggestion = Some(fix.to_string());
            message = m.to_string();
        }
        return CheckReport {
            findings: vec![Finding {
                file,
                line: pos.line().unwrap_or(0),
                column: pos.position().unwrap_or(0),
                severity: Severity::Error,
                message,
                suggestion,
            }],
            rendered_parse_error: Some(rendered),
        };
    }
    let mut known = super::check::names_from_signatures(&engine.gen_fn_signatures(true));
    known.extend(super::check::defined_functions(&src));
    // functions of the stdlib modules and of modules beside the script
    let mut dirs = crate::config::paths::dirs(crate::config::paths::Kind::Stdlib);
    dirs.push(dir);
    for d in dirs {
        for f in crate::bundled::read_dir_names(&d)
            .into_iter()
            .filter(|n| n.ends_with(".rhai"))
        {
            if let Ok(t) = crate::bundled::read_to_string(&d.join(f)) {
                known.extend(super::check::defined_functions(&t));
            }
        }
    }
    CheckReport {
        findings: super::check::check_source(&src, &file, &known, &setup),
        rendered_parse_error: None,
    }
}
