//! What the live status view shows, accumulated from the runtime's snapshots and events
//! (a live run) or from a recording (`emns view`): the latest tick, 10 s of angle history
//! per agent, the run log, marks, expectations, safety events and the live feasibility
//! margin. Pure data: no terminal, no runtime — the panels render it, the tests build it.

use crate::runtime::sample::{EventKind, RunEvent, TickSample};
use crate::runtime::telemetry::LiveTick;
use std::collections::VecDeque;

/// Seconds of angle history the sparklines show.
pub const HISTORY_S: f64 = 10.0;
/// Log lines kept.
pub const LOG_LINES: usize = 200;

/// The run's static description (header).
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    /// Script file (or the recording for `emns view`).
    pub script: String,
    /// Setup name.
    pub setup: String,
    /// Backend description ("simulated rig", "udp …", "ros1 …", "recording").
    pub backend: String,
    /// Clock ("lockstep ×4 paced", "real time", "playback").
    pub clock: String,
    /// Agent names.
    pub agents: Vec<String>,
    /// Coil names.
    pub coils: Vec<String>,
    /// The recording being written (live) or read (view).
    pub recording: Option<String>,
}

/// An agent's live feasibility margin (A) at its present pose, with the worst coil.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveMargin {
    /// Per agent (its share) then the run's task (all agents together).
    pub who: Vec<(String, f64, usize)>,
    /// The task description ("torque control (one_step, ‖τ‖∞ ≤ 10.0 mN·m)").
    pub task: String,
}

/// Keys' pending dialog.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialog {
    /// None open.
    None,
    /// "Abort the run?" after `q`/`Esc`.
    ConfirmAbort,
    /// The help overlay.
    Help,
}

/// The view's state.
#[derive(Clone, Debug)]
pub struct ViewModel {
    /// Header data.
    pub info: RunInfo,
    /// The latest tick (None before the first).
    pub tick: Option<LiveTick>,
    /// Per agent: (t, [φ, θ, α, β]) over the last [`HISTORY_S`].
    pub history: Vec<VecDeque<(f64, [f64; 4])>>,
    /// Log tail ("[t] level file:line: text").
    pub log: VecDeque<String>,
    /// Marks (t, label), newest last.
    pub marks: Vec<(f64, String)>,
    /// Expectations (passed, "file:line: message").
    pub expects: Vec<(bool, String)>,
    /// The last safety event (t, text).
    pub last_safety: Option<(f64, String)>,
    /// Per agent: tripped (a safety event said so).
    pub tripped: Vec<bool>,
    /// Live margin (computed off the tick).
    pub margin: Option<LiveMargin>,
    /// `file:line` the script is at.
    pub script_at: String,
    /// Recording size on disk (bytes).
    pub recording_bytes: Option<u64>,
    /// Samples the recorder dropped.
    pub recorder_dropped: u64,
    /// Events the view missed (it fell behind).
    pub events_dropped: u64,
    /// An operator prompt is open for this agent.
    pub prompt: Option<String>,
    /// Schedules paused.
    pub paused: bool,
    /// Agent with the detailed panel.
    pub focus: usize,
    /// Open dialog.
    pub dialog: Dialog,
    /// Status line (the last key's effect: "abort requested", "zeroed", …).
    pub status: String,
    /// Playback: (position s, speed, playing) for `emns view`.
    pub playback: Option<(f64, f64, bool)>,
    /// A console pane is under the view (`emns repl --tui`): Enter confirms a release.
    pub console: bool,
}

impl ViewModel {
    /// An empty view of a run.
    pub fn new(info: RunInfo) -> ViewModel {
        let n = info.agents.len();
        ViewModel {
            info,
            tick: None,
            history: vec![VecDeque::new(); n],
            log: VecDeque::new(),
            marks: Vec::new(),
            expects: Vec::new(),
            last_safety: None,
            tripped: vec![false; n],
            margin: None,
            script_at: String::new(),
            recording_bytes: None,
            recorder_dropped: 0,
            events_dropped: 0,
            prompt: None,
            paused: false,
            focus: 0,
            dialog: Dialog::None,
            status: String::new(),
            playback: None,
            console: false,
        }
    }

    /// Fill what the header does not know yet from the run's configuration (a live run's
    /// setup is known only once its session is built).
    pub fn adopt_config(&mut self, c: &crate::runtime::telemetry::LiveConfig) {
        if self.info.agents.is_empty() {
            self.info.agents = c.setup.agents.iter().map(|a| a.name.clone()).collect();
            self.history = vec![VecDeque::new(); self.info.agents.len()];
            self.tripped = vec![false; self.info.agents.len()];
        }
        if self.info.coils.is_empty() {
            self.info.coils = c
                .setup
                .system
                .coils
                .iter()
                .map(|k| k.name.clone())
                .collect();
        }
        if self.info.setup.is_empty() {
            self.info.setup = c.setup.name.clone();
        }
        if self.info.backend.is_empty() {
            self.info.backend = c.backend.clone();
            if c.hardware {
                self.info.clock = "real time".into();
            }
        }
    }

    /// The latest sample, if any.
    pub fn sample(&self) -> Option<&TickSample> {
        self.tick.as_ref().map(|t| &t.sample)
    }

    /// Take a tick: latest state and one history point per agent.
    pub fn ingest_tick(&mut self, t: &LiveTick) {
        let s = &t.sample;
        for (k, h) in self.history.iter_mut().enumerate().take(s.n_agents) {
            let a = &s.agents[k];
            // [α, β, φ, θ] measured → shown as φ, θ, α, β
            let m = a.meas_rad;
            if h.back().is_some_and(|(tb, _)| *tb > s.t_s) {
                h.clear(); // time went back (a seek in `emns view`)
            }
            h.push_back((s.t_s, [m[2], m[3], m[0], m[1]]));
            while h.front().is_some_and(|(t0, _)| *t0 < s.t_s - HISTORY_S) {
                h.pop_front();
            }
        }
        self.tick = Some(*t);
    }

    /// Take a run event.
    pub fn ingest_event(&mut self, e: &RunEvent) {
        match &e.kind {
            EventKind::Mark => {
                self.marks.push((e.t_s, e.text.clone()));
                self.push_log(format!("[{:8.3} s] mark  {}", e.t_s, e.text));
            }
            EventKind::Log { level, file, line } => {
                let at = if *line > 0 {
                    format!("{file}:{line}")
                } else {
                    file.clone()
                };
                self.push_log(format!("[{:8.3} s] {level:<5} {at}: {}", e.t_s, e.text));
            }
            EventKind::Expect { passed } => self.expects.push((*passed, e.text.clone())),
            EventKind::Safety => {
                for (k, name) in self.info.agents.iter().enumerate() {
                    let named = e.text.contains(&format!("agent {name} "))
                        || e.text.contains(&format!("`{name}`"));
                    if named && e.text.contains("tripped") {
                        self.tripped[k] = true;
                    }
                }
                self.last_safety = Some((e.t_s, e.text.clone()));
                self.push_log(format!("[{:8.3} s] safe  {}", e.t_s, e.text));
            }
            EventKind::Release => {
                self.push_log(format!("[{:8.3} s] rel   {} released", e.t_s, e.text));
            }
            EventKind::Control | EventKind::Preflight | EventKind::Param => {
                self.push_log(format!("[{:8.3} s] info  {}", e.t_s, e.text));
            }
        }
    }

    fn push_log(&mut self, line: String) {
        self.log.push_back(line);
        while self.log.len() > LOG_LINES {
            self.log.pop_front();
        }
    }

    /// Agent `k`'s state word: "in hand", "active", "tripped", "off".
    pub fn agent_state(&self, k: usize) -> &'static str {
        let Some(s) = self.sample() else {
            return "—";
        };
        let a = &s.agents[k.min(s.agents.len() - 1)];
        if self.tripped.get(k).copied().unwrap_or(false) || (a.released && !a.active) {
            "tripped"
        } else if !a.released {
            "in hand"
        } else {
            "active"
        }
    }

    /// Move the focus to the next (+1) or previous (−1) agent.
    pub fn move_focus(&mut self, step: i32) {
        let n = self.info.agents.len().max(1) as i32;
        self.focus = ((self.focus as i32 + step).rem_euclid(n)) as usize;
    }
}

/// The safety state's word.
pub fn safety_word(state: crate::runtime::sample::SafetyLevel) -> &'static str {
    use crate::runtime::sample::SafetyLevel;
    match state {
        SafetyLevel::Normal => "normal",
        SafetyLevel::Holding => "holding",
        SafetyLevel::RampDown => "ramp-down",
        SafetyLevel::Off => "off",
    }
}

/// A fixed two-agent OctoMag snapshot for the widget tests and the README screenshot.
pub fn fixture() -> ViewModel {
    use crate::runtime::sample::AgentSample;
    let info = RunInfo {
        script: "experiments/octomag_2x3d_circles.rhai".into(),
        setup: "octomag-2x3d".into(),
        backend: "simulated rig".into(),
        clock: "lockstep, paced ×4".into(),
        agents: vec!["left".into(), "right".into()],
        coils: (0..8).map(|k| format!("coil{k}")).collect(),
        recording: Some("circles.mcap".into()),
    };
    let mut m = ViewModel::new(info);
    let mut t = LiveTick::default();
    let s = &mut t.sample;
    s.tick = 4210;
    s.t_s = 21.05;
    s.n_agents = 2;
    s.n_coils = 8;
    s.strategy = "one_step";
    s.policy = "scale";
    s.shadow = "two_step";
    s.shadow_norm2_a = 212.4;
    s.controlling = true;
    s.condition = 3.71;
    s.period_s = 0.005;
    s.jitter_s = 3.1e-5;
    s.thermal_max = 0.031;
    let cmd = [0.84, -0.61, 0.33, -1.02, 0.47, 0.12, -0.29, 25.9];
    for c in 0..8 {
        s.cmd_a[c] = cmd[c];
        s.alloc_a[c] = if c == 7 { 31.0 } else { cmd[c] };
        s.meas_a[c] = cmd[c] * 0.98;
        s.limits_a[c] = 26.0;
        s.saturated[c] = c == 7;
        t.thermal[c] = 0.001 * (c as f64 + 1.0);
    }
    t.thermal[7] = 0.031;
    s.norm2_a = s.alloc_a[..8].iter().map(|v| v * v).sum::<f64>().sqrt();
    s.norm_inf_a = 31.0;
    for (k, a) in s.agents.iter_mut().take(2).enumerate() {
        let sign = if k == 0 { 1.0 } else { -1.0 };
        *a = AgentSample {
            meas_rad: [sign * 0.0152, 0.0087, sign * 0.0021, -0.0011],
            setpoint: [sign * 0.0175, 0.0, 0.0, 0.0],
            rate_rad_s: [0.01, 0.0, 0.0, 0.0],
            output: [1.2e-3, -0.4e-3],
            integrator: [0.21e-3, -0.05e-3],
            integrator_on: true,
            released: true,
            active: true,
            lever_m: 0.0255,
            moment_am2: 0.177,
            ..AgentSample::default()
        };
    }
    for j in 0..t.jitter_s.len() {
        t.jitter_s[j] = 1e-6 * (j % 40) as f64;
    }
    t.jitter_len = t.jitter_s.len();
    t.overruns = 2;
    t.seq = 4210;
    for i in 0..200 {
        let ti = 11.05 + 0.05 * i as f64;
        let w = std::f64::consts::TAU * 0.2 * ti;
        let mut tt = t;
        tt.sample.t_s = ti;
        for k in 0..2 {
            let sign = if k == 0 { 1.0 } else { -1.0 };
            tt.sample.agents[k].meas_rad = [
                sign * 0.0175 * w.cos(),
                0.0175 * w.sin(),
                0.002 * (3.0 * w).sin(),
                0.0015 * (2.0 * w).cos(),
            ];
        }
        m.ingest_tick(&tt);
    }
    m.ingest_tick(&t);
    let ev = |t_s: f64, kind: EventKind, text: &str| RunEvent {
        t_s,
        kind,
        text: text.into(),
    };
    m.ingest_event(&ev(0.0, EventKind::Release, "left"));
    m.ingest_event(&ev(3.0, EventKind::Release, "right"));
    m.ingest_event(&ev(6.0, EventKind::Mark, "tracking"));
    m.ingest_event(&ev(
        6.0,
        EventKind::Log {
            level: "print".into(),
            file: "experiments/octomag_2x3d_circles.rhai".into(),
            line: 23,
        },
        "α max: left 1.0°, right 1.0°",
    ));
    m.ingest_event(&ev(
        6.1,
        EventKind::Expect { passed: true },
        "experiments/octomag_2x3d_circles.rhai:24: left upright while tracking",
    ));
    m.margin = Some(LiveMargin {
        who: vec![
            ("left".into(), 18.7, 3),
            ("right".into(), 18.2, 6),
            ("left+right".into(), 11.4, 3),
        ],
        task: "torque control (one_step, ‖τ‖∞ ≤ 10.0 mN·m)".into(),
    });
    m.script_at = "experiments/octomag_2x3d_circles.rhai:20".into();
    m.recording_bytes = Some(3_480_000);
    m
}
