//! The script's handle to its session (ARCHITECTURE §4, clocks and threads).
//!
//! In **lockstep** the session lives in the handle and the script thread runs every call on
//! it directly (`wait` ticks the rig). In **real time** the session — runtime, schedules,
//! history — is owned by the runtime thread; the handle then holds only
//! - a bounded command channel: each host call is a typed [`Request`] sent to the runtime
//!   thread, which serves the requests between ticks (never inside one) and replies on a
//!   one-shot channel (events for the recording need no reply); the runtime thread only ever
//!   `try_recv`s, so a slow script can never delay a tick;
//! - a latest-state [`Snapshot`] (run time, tick count, stop reason) the runtime thread
//!   publishes after every tick with atomics, so `wait` sleeps on runtime time without a
//!   round trip.
//!
//! The script side of the run — its [`Ledger`] (log, marks, parameters, expectations,
//! reports) and the setup it was built for — stays in the handle, on the script thread.
//!
//! Invariant: when the runtime thread ends it first serves every request already queued,
//! then returns the session to the handle under the link lock, so no call is ever lost: a
//! call either reaches the thread or finds the session back in the handle.

use super::ledger::Ledger;
use super::request::{Read, Reply, Request};
use super::session::Session;
use crate::config::setup::Setup;
use crate::runtime::controller::{Controller, LoopConfig};
use crate::runtime::preflight::Preflight;
use crate::runtime::sample::EventKind;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, MutexGuard};

/// A request on its way to the runtime thread, with the channel its reply goes back on
/// (`None`: nobody waits for it, e.g. an event for the recording).
pub struct Job {
    request: Request,
    reply: Option<SyncSender<Reply>>,
}

/// Requests the runtime thread serves per period at most (the rest wait for the next gap).
pub const MAX_JOBS_PER_TICK: usize = 64;
/// Capacity of the command channel.
pub const COMMAND_QUEUE: usize = 256;

/// Latest runtime state, published by the runtime thread after every tick.
#[derive(Debug, Default)]
pub struct Snapshot {
    time_bits: AtomicU64,
    period_bits: AtomicU64,
    ticks: AtomicU64,
    started: Mutex<Option<String>>,
    stopped: Mutex<Option<String>>,
}

impl Snapshot {
    /// Run time of the last tick (s).
    pub fn time_s(&self) -> f64 {
        f64::from_bits(self.time_bits.load(Ordering::Acquire))
    }

    /// Control period (s), published when the runtime thread starts.
    pub fn period_s(&self) -> f64 {
        f64::from_bits(self.period_bits.load(Ordering::Acquire))
    }

    /// Publish the start of a real-time run with its real-time settings (a summary).
    pub fn publish_start(&self, time_s: f64, period_s: f64, settings: String) {
        self.period_bits
            .store(period_s.to_bits(), Ordering::Release);
        self.time_bits.store(time_s.to_bits(), Ordering::Release);
        *lock_ok(&self.stopped) = None;
        *lock_ok(&self.started) = Some(settings);
    }

    /// The real-time settings the runtime thread entered, once it has started.
    pub fn started(&self) -> Option<String> {
        lock_ok(&self.started).clone()
    }

    /// Ticks run by the runtime thread.
    pub fn ticks(&self) -> u64 {
        self.ticks.load(Ordering::Acquire)
    }

    /// Why the run stopped, once it has.
    pub fn stopped(&self) -> Option<String> {
        lock_ok(&self.stopped).clone()
    }

    /// Publish one tick (runtime thread; lock-free).
    pub fn publish(&self, time_s: f64) {
        self.time_bits.store(time_s.to_bits(), Ordering::Release);
        self.ticks.fetch_add(1, Ordering::AcqRel);
    }

    /// Publish the stop (once per run, outside the tick).
    pub fn publish_stop(&self, why: &str) {
        let mut g = lock_ok(&self.stopped);
        if g.is_none() {
            *g = Some(why.to_string());
        }
    }
}

/// Asks the operator to let go of a pendulum (hardware backends: the pendulum is held by a
/// person, not by a simulated hand).
pub trait Operator: Send {
    /// Block until the operator has released `agent`, or fail (no operator, aborted).
    fn confirm_release(&mut self, agent: &str, abort: &AtomicBool) -> Result<(), String>;
}

/// The live view as the release operator (`--tui`): the prompt is shown in the view's
/// footer and `r` confirms; an abort (q, Ctrl-C) ends the wait.
pub struct BoardOperator(pub Arc<crate::runtime::telemetry::Telemetry>);

impl Operator for BoardOperator {
    fn confirm_release(&mut self, agent: &str, abort: &AtomicBool) -> Result<(), String> {
        self.0.ask(agent);
        loop {
            if abort.load(Ordering::Relaxed) {
                self.0.close_prompt();
                return Err("aborted (Ctrl-C) while waiting for the operator".into());
            }
            if self.0.take_confirmation() {
                return Ok(());
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

/// The terminal operator: a prompt on stderr, confirmed with Enter on stdin. Ctrl-C aborts
/// the wait; a closed stdin is an error (nobody there to release the pendulum).
pub struct TerminalOperator;

impl Operator for TerminalOperator {
    fn confirm_release(&mut self, agent: &str, abort: &AtomicBool) -> Result<(), String> {
        eprintln!("operator: release the pendulum of agent `{agent}` now, then press Enter");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let r = std::io::stdin().read_line(&mut line);
            let _ = tx.send(r);
        });
        loop {
            if abort.load(Ordering::Relaxed) {
                return Err("aborted (Ctrl-C) while waiting for the operator".into());
            }
            match rx.recv_timeout(std::time::Duration::from_millis(20)) {
                Ok(Ok(n)) if n > 0 => return Ok(()),
                Ok(_) => {
                    return Err(format!(
                        "release of `{agent}`: no operator (stdin is closed) — on hardware run emns from a terminal"
                    ))
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                Err(_) => return Err("release: the operator prompt failed".into()),
            }
        }
    }
}

struct Link {
    tx: SyncSender<Job>,
}

struct Inner {
    local: Mutex<Option<Session>>,
    ledger: Mutex<Ledger>,
    setup: Setup,
    simulated: bool,
    link: Mutex<Option<Link>>,
    snapshot: Snapshot,
    operator: Mutex<Box<dyn Operator>>,
    abort: Arc<AtomicBool>,
    cancel: Arc<AtomicBool>,
}

/// The script's handle (cheap to clone; every host-API object holds one).
#[derive(Clone)]
pub struct Handle(Arc<Inner>);

/// Lock a mutex, recovering it if an earlier panic poisoned it (the session must stay
/// reachable so the coils can be brought to zero).
fn lock_ok<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Handle {
    /// A lockstep handle owning `session`, with an empty ledger.
    pub fn new(session: Session) -> Handle {
        Handle::with_ledger(session, Ledger::default())
    }

    /// A lockstep handle owning `session`, with `ledger` (the run's `--set` overrides).
    pub fn with_ledger(mut session: Session, ledger: Ledger) -> Handle {
        let abort = session.abort.clone();
        let cancel = session.cancel.clone();
        let setup = session.setup.clone();
        let simulated = session.rt.backend().simulated();
        Handle(Arc::new(Inner {
            local: Mutex::new(Some(session)),
            ledger: Mutex::new(ledger),
            setup,
            simulated,
            link: Mutex::new(None),
            snapshot: Snapshot::default(),
            operator: Mutex::new(Box::new(TerminalOperator)),
            abort,
            cancel,
        }))
    }

    /// Replace the operator (tests, a TUI prompt).
    pub fn set_operator(&self, op: Box<dyn Operator>) {
        *lock_ok(&self.0.operator) = op;
    }

    /// Ask the operator to release `agent` (runs on the script thread; the runtime keeps
    /// ticking meanwhile).
    pub fn confirm_release(&self, agent: &str) -> Result<(), String> {
        lock_ok(&self.0.operator).confirm_release(agent, &self.0.abort)
    }

    /// The first Ctrl-C was pressed.
    pub fn aborted(&self) -> bool {
        self.0.abort.load(Ordering::Relaxed)
    }

    /// The command being evaluated was cancelled (`emns repl`'s Ctrl-C).
    pub fn cancelled(&self) -> bool {
        self.0.cancel.load(Ordering::Relaxed)
    }

    /// The flag that cancels the command being evaluated (set by `emns repl`'s Ctrl-C, reset
    /// before each command).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.0.cancel.clone()
    }

    /// The latest-state snapshot (meaningful in real time).
    pub fn snapshot(&self) -> &Snapshot {
        &self.0.snapshot
    }

    /// True while the runtime thread owns the session.
    pub fn is_realtime(&self) -> bool {
        lock_ok(&self.0.link).is_some()
    }

    /// The setup the run was built for.
    pub fn setup(&self) -> &Setup {
        &self.0.setup
    }

    /// The run is on the simulated rig (not hardware, not a replay).
    pub fn simulated(&self) -> bool {
        self.0.simulated
    }

    /// The script side of the run (script thread; never held across a request).
    pub fn ledger(&self) -> MutexGuard<'_, Ledger> {
        lock_ok(&self.0.ledger)
    }

    /// Index of an agent by name, or an error listing the setup's names.
    pub fn agent_index(&self, name: &str) -> Result<usize, String> {
        let setup = self.setup();
        setup
            .agents
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| {
                let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
                let hint = super::check::did_you_mean(name, names.iter())
                    .map(|k| format!("did you mean `{k}`? "))
                    .unwrap_or_default();
                format!(
                    "unknown agent `{name}` — {hint}setup {} has: {}",
                    setup.name,
                    setup
                        .agents
                        .iter()
                        .map(|a| format!("`{}`", a.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }

    /// Serve `request` and wait for its reply: directly in lockstep, between two ticks in
    /// real time (at most about one period).
    pub fn call(&self, request: Request) -> Result<Reply, String> {
        let (rtx, rrx) = sync_channel::<Reply>(1);
        if let Some(reply) = self.submit(request, Some(rtx))? {
            return Ok(reply);
        }
        rrx.recv().map_err(|_| {
            "internal: a host call panicked on the runtime thread (the run is stopping)".to_string()
        })
    }

    /// Serve `request` without waiting for its reply (events for the recording; a refusal
    /// is not reported).
    pub fn send(&self, request: Request) -> Result<(), String> {
        self.submit(request, None).map(|_| ())
    }

    /// Serve here when the session is local (returns the reply), else queue it for the
    /// runtime thread (returns `None`; the reply goes to `reply`).
    fn submit(
        &self,
        request: Request,
        reply: Option<SyncSender<Reply>>,
    ) -> Result<Option<Reply>, String> {
        let mut job = Job { request, reply };
        loop {
            {
                let link = lock_ok(&self.0.link);
                let Some(l) = link.as_ref() else {
                    // lockstep, or the run ended meanwhile: the session is in the handle
                    drop(link);
                    let mut g = lock_ok(&self.0.local);
                    let s = g.as_mut().ok_or(
                        "internal: the session is neither local nor on the runtime thread",
                    )?;
                    return Ok(Some(s.serve(job.request)));
                };
                match l.tx.try_send(job) {
                    Ok(()) => return Ok(None),
                    Err(TrySendError::Full(j)) => job = j,
                    Err(TrySendError::Disconnected(_)) => {
                        return Err(
                            "internal: the runtime thread ended without returning the session"
                                .into(),
                        )
                    }
                }
            }
            // the queue is full: the runtime drains it between ticks
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
    }

    /// Run `f` on the session only if it is local (before or after the run; no `Send`
    /// needed).
    pub fn local<R>(&self, f: impl FnOnce(&mut Session) -> R) -> Result<R, String> {
        let mut g = lock_ok(&self.0.local);
        match g.as_mut() {
            Some(s) => Ok(f(s)),
            None => Err("internal: the session is on the runtime thread".into()),
        }
    }

    /// Run time, period and the run's maximum duration (s); `at` (where the script waits)
    /// goes to the live view.
    pub fn clock(&self, at: Option<String>) -> Result<(f64, f64, f64), String> {
        self.call(Request::Read(Read::Clock { at }))?.clock()
    }

    /// Run time (s): in real time the last tick's, from the snapshot (no round trip).
    pub fn time_s(&self) -> Result<f64, String> {
        if self.is_realtime() {
            return Ok(self.0.snapshot.time_s());
        }
        Ok(self.clock(None)?.0)
    }

    /// A run-log line, also an event of the recording and the live view.
    pub fn log(&self, level: &str, at: &str, msg: &str) -> Result<(), String> {
        let t = self.time_s()?;
        self.ledger().log_line(t, level, at, msg);
        self.emit_log(level, at, msg)
    }

    /// A line for the recording's `/script/log` only (not the run log): the console's
    /// commands and results.
    pub fn record_log(&self, level: &str, at: &str, msg: &str) -> Result<(), String> {
        self.emit_log(level, at, msg)
    }

    fn emit_log(&self, level: &str, at: &str, msg: &str) -> Result<(), String> {
        let (file, line) = match at.rsplit_once(':') {
            Some((f, l)) if l.parse::<u32>().is_ok() => (f, l.parse().unwrap_or(0)),
            _ => (at, 0),
        };
        self.send(Request::Emit(
            EventKind::Log {
                level: level.to_string(),
                file: file.to_string(),
                line,
            },
            msg.to_string(),
        ))
    }

    /// An expectation (logged as pass/FAIL, recorded).
    pub fn expect(&self, passed: bool, at: String, message: String) -> Result<(), String> {
        let t = self.time_s()?;
        let level = if passed { "pass" } else { "FAIL" };
        self.emit_log(level, &at, &message)?;
        let text = format!("{at}: {message}");
        self.ledger().expectation(t, passed, at, message);
        self.send(Request::Emit(EventKind::Expect { passed }, text))
    }

    /// A mark at the present run time.
    pub fn mark(&self, label: String) -> Result<(), String> {
        let t = self.time_s()?;
        self.ledger().marks.push((t, label.clone()));
        self.send(Request::Emit(EventKind::Mark, label))
    }

    /// A declared parameter: the `--set` override or the default (recorded).
    pub fn param(&self, name: &str, default: &str) -> Result<String, String> {
        let v = self.ledger().param(name, default);
        self.send(Request::Emit(EventKind::Param, format!("{name}={v}")))?;
        Ok(v)
    }

    /// `report(#{ name: value })` from the script at `at`: kept for the study's table and
    /// written to the run log.
    pub fn report(&self, at: &str, name: &str, value: serde_json::Value) -> Result<(), String> {
        self.log("info", at, &format!("report: {name} = {value}"))?;
        self.ledger().reports.insert(name.to_string(), value);
        Ok(())
    }

    /// The preflight of the configuration in force at the agents' poses (the start of a
    /// run): computed here, logged, recorded; refused off the simulated rig unless forced.
    pub fn start_preflight(&self) -> Result<(), String> {
        let input = self
            .call(Request::Read(Read::PreflightInputs))?
            .preflight_inputs()?;
        let (model, cfg) = self.call(Request::Read(Read::Design))?.design()?;
        let p = crate::runtime::preflight::preflight(
            self.setup(),
            &model,
            &cfg,
            &input.limits_a,
            &input.poses,
            input.label,
        )
        .map_err(|e| format!("preflight: {e}"))?;
        self.log_preflight(&p)?;
        let warning = self.call(Request::Preflight(Box::new(p)))?.done()?;
        self.warn_preflight(warning)
    }

    /// Log the preflight `p` of `cfg`, then (unless it is refused) install `controller`.
    pub fn control(
        &self,
        p: Preflight,
        controller: Controller,
        cfg: LoopConfig,
    ) -> Result<(), String> {
        self.log_preflight(&p)?;
        let warning = self
            .call(Request::Control {
                preflight: Box::new(p),
                controller: Box::new(controller),
                cfg: Box::new(cfg),
            })?
            .done()?;
        self.warn_preflight(warning)
    }

    fn log_preflight(&self, p: &Preflight) -> Result<(), String> {
        for l in p.lines() {
            self.log("info", "preflight", &l)?;
        }
        Ok(())
    }

    fn warn_preflight(&self, warning: Option<String>) -> Result<(), String> {
        match warning {
            Some(w) => self.log("warn", "preflight", &w),
            None => Ok(()),
        }
    }

    /// Move the session onto a runtime thread running `body` (which gets the session and
    /// the request receiver and must return the session when the run is off). Errors if
    /// the session is not local.
    pub fn spawn_runtime<B>(&self, body: B) -> Result<std::thread::JoinHandle<()>, String>
    where
        B: FnOnce(Session, &Receiver<Job>, &Snapshot) -> Session + Send + 'static,
    {
        let mut link = lock_ok(&self.0.link);
        let session = lock_ok(&self.0.local)
            .take()
            .ok_or("internal: the session is already on a runtime thread")?;
        let (tx, rx) = sync_channel::<Job>(COMMAND_QUEUE);
        *link = Some(Link { tx });
        drop(link);
        let me = self.clone();
        std::thread::Builder::new()
            .name("emns-runtime".into())
            .spawn(move || {
                let mut s = body(session, &rx, &me.0.snapshot);
                // hand the session back: under the link lock no new request can be queued,
                // so serving what is queued now loses nothing
                let mut link = lock_ok(&me.0.link);
                while let Ok(job) = rx.try_recv() {
                    run_job(job, &mut s);
                }
                *link = None;
                *lock_ok(&me.0.local) = Some(s);
            })
            .map_err(|e| format!("cannot start the runtime thread: {e}"))
    }
}

/// Serve one queued request and send its reply; a panic inside it stops the run instead
/// of killing the runtime thread (the caller's reply channel is dropped, so the script sees
/// an error).
pub fn run_job(job: Job, s: &mut Session) {
    let Job { request, reply } = job;
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| s.serve(request)));
    match r {
        Ok(answer) => {
            if let Some(tx) = reply {
                let _ = tx.send(answer);
            }
        }
        Err(_) => {
            s.rt.request_stop(crate::runtime::safety::StopReason::Panic(
                "a host call panicked".into(),
            ));
            if s.stopped.is_none() {
                s.stopped = Some("internal panic in a host call".into());
            }
        }
    }
}

/// Serve the queued requests (at most [`MAX_JOBS_PER_TICK`]); never blocks.
pub fn drain_jobs(rx: &Receiver<Job>, s: &mut Session) {
    for _ in 0..MAX_JOBS_PER_TICK {
        match rx.try_recv() {
            Ok(job) => run_job(job, s),
            Err(_) => return,
        }
    }
}

/// Let `secs` of run time pass: in lockstep by ticking, in real time by sleeping on the
/// runtime thread's published clock (no round trip, the session is not touched).
pub fn wait_for(h: &Handle, secs: f64) -> Result<(), String> {
    if !h.is_realtime() {
        return h.call(Request::RunFor(secs))?.done().map(|_| ());
    }
    let snap = h.snapshot();
    let end_s = snap.time_s() + secs - 0.5 * snap.period_s();
    loop {
        if let Some(why) = snap.stopped() {
            return Err(why);
        }
        if h.aborted() {
            return Err("aborted (Ctrl-C)".into());
        }
        if h.cancelled() {
            return Err(super::session::CANCELLED.into());
        }
        if snap.time_s() >= end_s || !h.is_realtime() {
            return Ok(());
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}
