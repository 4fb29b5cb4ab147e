//! The live view's window into a run (ARCHITECTURE §2: the `tui` touches runtime state only
//! through snapshots and commands).
//!
//! - **Snapshot:** after each tick the runtime copies its [`TickSample`], the per-coil I²t
//!   levels and the wake-up lateness of the last second into a board the view reads at its
//!   own rate. The tick takes the board with `try_lock`: should the view be copying it at
//!   that instant (a few hundred nanoseconds), the tick skips this publish and the next one
//!   publishes — the tick never waits on the view and never allocates here.
//! - **Events:** marks, log lines, expectations, releases and safety events go through a
//!   bounded channel with `try_send`; when the view falls behind, events are dropped and
//!   counted, never queued without bound.
//! - **Commands:** pause of the setpoint schedules and the confirmation of an operator
//!   release prompt are flags the session reads between ticks; abort and immediate zero use
//!   the Ctrl-C flags of the run, so they take exactly the Ctrl-C paths.
//! - **Configuration:** the loop configuration and limits in force (changed by
//!   `rig.control` and friends, never on the tick) so the view can compute the feasibility
//!   margin off the tick.

use super::controller::LoopConfig;
use super::sample::{RunEvent, TickSample};
use crate::config::setup::Setup;
use crate::magnetics::mpem::MAX_COILS;
use crate::magnetics::FieldModel;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Mutex, MutexGuard};

/// Ticks of wake-up lateness kept for the view's "jitter p99 over the last second".
pub const JITTER_WINDOW: usize = 200;

/// Events the channel holds before it drops.
pub const EVENT_QUEUE: usize = 4096;

/// A controlled abort asked for from outside the script (the live view's q, the Foxglove
/// `/emns/abort` service; the first Ctrl-C): the script stops and the coils ramp down. Asked
/// again while it is under way: zero at once (the second Ctrl-C).
pub fn request_abort(abort: &AtomicBool, hard: &AtomicBool) {
    if abort.swap(true, Ordering::SeqCst) {
        hard.store(true, Ordering::SeqCst);
    }
}

/// Immediate zero asked for from outside the script (the live view's z, the Foxglove
/// `/emns/zero` service; the second Ctrl-C).
pub fn request_zero(abort: &AtomicBool, hard: &AtomicBool) {
    abort.store(true, Ordering::SeqCst);
    hard.store(true, Ordering::SeqCst);
}

/// What one publish carries (plain `Copy` data).
#[derive(Clone, Copy, Debug)]
pub struct LiveTick {
    /// The tick's sample (as the recorder gets it).
    pub sample: TickSample,
    /// Per coil the I²t level (fraction of the budget).
    pub thermal: [f64; MAX_COILS],
    /// Wake-up lateness of the last ticks (s; a ring, order irrelevant).
    pub jitter_s: [f64; JITTER_WINDOW],
    /// Valid entries of `jitter_s`.
    pub jitter_len: usize,
    /// Overruns since the start of the run.
    pub overruns: u64,
    /// Publishes since the start (0: nothing published yet).
    pub seq: u64,
}

impl Default for LiveTick {
    fn default() -> Self {
        LiveTick {
            sample: TickSample::default(),
            thermal: [0.0; MAX_COILS],
            jitter_s: [0.0; JITTER_WINDOW],
            jitter_len: 0,
            overruns: 0,
            seq: 0,
        }
    }
}

impl LiveTick {
    /// p99 of the wake-up lateness over the window (s; 0 when empty).
    pub fn jitter_p99_s(&self) -> f64 {
        let mut v: Vec<f64> = self.jitter_s[..self.jitter_len].to_vec();
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(|a, b| a.total_cmp(b));
        let i = ((v.len() as f64 - 1.0) * 0.99).round() as usize;
        v[i.min(v.len() - 1)]
    }
}

/// The configuration the live margin is computed with.
#[derive(Clone, Debug)]
pub struct LiveConfig {
    /// The setup.
    pub setup: Setup,
    /// The controller's field model.
    pub model: FieldModel,
    /// The loop configuration in force.
    pub cfg: LoopConfig,
    /// Current limits in force (A).
    pub limits_a: Vec<f64>,
    /// The backend ("simulated rig", "udp", "ros1").
    pub backend: String,
    /// A hardware backend (real clock).
    pub hardware: bool,
}

/// The board shared by the runtime (writer) and the view (reader).
#[derive(Debug)]
pub struct Telemetry {
    board: Mutex<LiveTick>,
    seq: AtomicU64,
    skipped: AtomicU64,
    events_tx: SyncSender<RunEvent>,
    events_rx: Mutex<Receiver<RunEvent>>,
    events_dropped: AtomicU64,
    script_at: Mutex<String>,
    pause: AtomicBool,
    prompt: Mutex<Option<String>>,
    confirmed: AtomicBool,
    config: Mutex<Option<LiveConfig>>,
    recorder_dropped: Mutex<Option<std::sync::Arc<AtomicU64>>>,
}

fn lock_ok<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Default for Telemetry {
    fn default() -> Self {
        let (tx, rx) = sync_channel(EVENT_QUEUE);
        Telemetry {
            board: Mutex::new(LiveTick::default()),
            seq: AtomicU64::new(0),
            skipped: AtomicU64::new(0),
            events_tx: tx,
            events_rx: Mutex::new(rx),
            events_dropped: AtomicU64::new(0),
            script_at: Mutex::new(String::new()),
            pause: AtomicBool::new(false),
            prompt: Mutex::new(None),
            confirmed: AtomicBool::new(false),
            config: Mutex::new(None),
            recorder_dropped: Mutex::new(None),
        }
    }
}

impl Telemetry {
    /// A new board.
    pub fn new() -> Telemetry {
        Telemetry::default()
    }

    /// Publish a tick (runtime; never blocks: skipped when the view holds the board).
    pub fn publish(&self, t: &LiveTick) {
        match self.board.try_lock() {
            Ok(mut g) => {
                *g = *t;
                g.seq = self.seq.fetch_add(1, Ordering::AcqRel) + 1;
            }
            Err(_) => {
                self.skipped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// The latest tick (view), or `None` when nothing newer than `seen` was published.
    pub fn latest_after(&self, seen: u64) -> Option<LiveTick> {
        if self.seq.load(Ordering::Acquire) <= seen {
            return None;
        }
        let g = lock_ok(&self.board);
        Some(*g)
    }

    /// Publishes the tick skipped because the view was reading.
    pub fn skipped(&self) -> u64 {
        self.skipped.load(Ordering::Relaxed)
    }

    /// Send an event (never blocks; dropped and counted when the view is behind).
    pub fn event(&self, e: RunEvent) {
        match self.events_tx.try_send(e) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.events_dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Take the events sent since the last call (view).
    pub fn drain_events(&self) -> Vec<RunEvent> {
        let rx = lock_ok(&self.events_rx);
        let mut v = Vec::new();
        while let Ok(e) = rx.try_recv() {
            v.push(e);
        }
        v
    }

    /// Events dropped because the view fell behind.
    pub fn events_dropped(&self) -> u64 {
        self.events_dropped.load(Ordering::Relaxed)
    }

    /// The script position the script is at (`file:line` of its last blocking call).
    pub fn set_script_at(&self, at: &str) {
        let mut g = lock_ok(&self.script_at);
        if *g != at {
            g.clear();
            g.push_str(at);
        }
    }

    /// The script position.
    pub fn script_at(&self) -> String {
        lock_ok(&self.script_at).clone()
    }

    /// Pause (`true`) or resume the setpoint schedules (view).
    pub fn set_paused(&self, on: bool) {
        self.pause.store(on, Ordering::Release);
    }

    /// The schedules are paused.
    pub fn paused(&self) -> bool {
        self.pause.load(Ordering::Acquire)
    }

    /// Ask the operator (a release prompt shown by the view); clears an old confirmation.
    pub fn ask(&self, agent: &str) {
        self.confirmed.store(false, Ordering::Release);
        *lock_ok(&self.prompt) = Some(agent.to_string());
    }

    /// The open prompt (the agent to release), if any.
    pub fn prompt(&self) -> Option<String> {
        lock_ok(&self.prompt).clone()
    }

    /// The operator confirmed the open prompt (view).
    pub fn confirm(&self) {
        if lock_ok(&self.prompt).is_some() {
            self.confirmed.store(true, Ordering::Release);
        }
    }

    /// Take a confirmation of the open prompt (closes it).
    pub fn take_confirmation(&self) -> bool {
        if self.confirmed.swap(false, Ordering::AcqRel) {
            *lock_ok(&self.prompt) = None;
            return true;
        }
        false
    }

    /// Close the prompt without a confirmation (aborted).
    pub fn close_prompt(&self) {
        *lock_ok(&self.prompt) = None;
    }

    /// Publish the configuration in force (session, outside the tick).
    pub fn set_config(&self, c: LiveConfig) {
        *lock_ok(&self.config) = Some(c);
    }

    /// The configuration in force.
    pub fn config(&self) -> Option<LiveConfig> {
        lock_ok(&self.config).clone()
    }

    /// Share the recorder's dropped-sample counter (when the run records).
    pub fn attach_recorder(&self, dropped: std::sync::Arc<AtomicU64>) {
        *lock_ok(&self.recorder_dropped) = Some(dropped);
    }

    /// Samples the recorder dropped (0 when not recording).
    pub fn recorder_dropped(&self) -> u64 {
        lock_ok(&self.recorder_dropped)
            .as_ref()
            .map_or(0, |d| d.load(Ordering::Relaxed))
    }
}

/// The runtime's side: the lateness ring and overrun count it publishes with each tick.
#[derive(Debug)]
pub struct TelemetryWriter {
    /// The board.
    pub board: std::sync::Arc<Telemetry>,
    tick: Box<LiveTick>,
    ring_pos: usize,
}

impl TelemetryWriter {
    /// A writer to `board`.
    pub fn new(board: std::sync::Arc<Telemetry>) -> TelemetryWriter {
        TelemetryWriter {
            board,
            tick: Box::default(),
            ring_pos: 0,
        }
    }

    /// Publish one tick (no allocation).
    pub fn publish(&mut self, s: &TickSample, thermal: &[f64]) {
        let t = &mut self.tick;
        t.sample = *s;
        for (d, v) in t.thermal.iter_mut().zip(thermal) {
            *d = *v;
        }
        t.jitter_s[self.ring_pos] = s.jitter_s;
        self.ring_pos = (self.ring_pos + 1) % JITTER_WINDOW;
        t.jitter_len = (t.jitter_len + 1).min(JITTER_WINDOW);
        if s.overrun {
            t.overruns += 1;
        }
        self.board.publish(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runtime::sample::EventKind;
    use std::sync::Arc;

    #[test]
    fn a_publish_is_read_once_and_a_held_board_skips_instead_of_blocking() {
        let b = Arc::new(Telemetry::new());
        let mut w = TelemetryWriter::new(b.clone());
        assert!(b.latest_after(0).is_none());
        let mut s = TickSample {
            t_s: 1.5,
            jitter_s: 2e-5,
            ..TickSample::default()
        };
        w.publish(&s, &[0.25, 0.5]);
        let t = b.latest_after(0).expect("published");
        assert_eq!(t.seq, 1);
        assert_eq!(t.sample.t_s, 1.5);
        assert_eq!(t.thermal[1], 0.5);
        assert!(b.latest_after(t.seq).is_none());
        // the view holds the board: the tick skips, it does not wait
        let g = b.board.lock().expect("lock");
        s.t_s = 2.0;
        w.publish(&s, &[]);
        drop(g);
        assert_eq!(b.skipped(), 1);
        w.publish(&s, &[]);
        let t = b.latest_after(1).expect("published");
        assert_eq!(t.sample.t_s, 2.0);
        assert_eq!(t.jitter_len, 3);
    }

    #[test]
    fn jitter_p99_covers_the_last_window_only() {
        let b = Arc::new(Telemetry::new());
        let mut w = TelemetryWriter::new(b.clone());
        for k in 0..(2 * JITTER_WINDOW) {
            let s = TickSample {
                jitter_s: if k < JITTER_WINDOW {
                    1.0
                } else {
                    1e-6 * k as f64
                },
                ..TickSample::default()
            };
            w.publish(&s, &[]);
        }
        let t = b.latest_after(0).expect("published");
        assert_eq!(t.jitter_len, JITTER_WINDOW);
        let p99 = t.jitter_p99_s();
        assert!(p99 < 1e-3 && p99 > 1e-6 * (JITTER_WINDOW as f64), "{p99}");
    }

    #[test]
    fn a_full_event_queue_drops_and_counts() {
        let b = Telemetry::new();
        for k in 0..(EVENT_QUEUE + 3) {
            b.event(RunEvent {
                t_s: k as f64,
                kind: EventKind::Mark,
                text: "m".into(),
            });
        }
        assert_eq!(b.events_dropped(), 3);
        assert_eq!(b.drain_events().len(), EVENT_QUEUE);
        assert!(b.drain_events().is_empty());
    }

    #[test]
    fn a_prompt_is_confirmed_once() {
        let b = Telemetry::new();
        b.confirm();
        b.ask("left");
        assert!(!b.take_confirmation());
        assert_eq!(b.prompt().as_deref(), Some("left"));
        b.confirm();
        assert!(b.take_confirmation());
        assert!(b.prompt().is_none());
        assert!(!b.take_confirmation());
    }
}
