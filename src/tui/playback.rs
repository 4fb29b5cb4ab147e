//! `emns view LOG.mcap`: a recording played back in the live view. The recording is read
//! once into [`Frame`]s (one tick every `frame_dt_s` of run time, bounded in number so a
//! long file stays in bounded memory) and its events; the view at time `t` is rebuilt from
//! the frames of the last 10 s and the events up to `t` ([`Playback::model_at`], pure), so
//! play, pause, seek and speed show exactly what the operator saw at that time.

use super::model::{LiveMargin, RunInfo, ViewModel, HISTORY_S};
use crate::runtime::sample::{RunEvent, TickSample};
use crate::runtime::telemetry::{LiveConfig, LiveTick};
use std::time::{Duration, Instant};

/// Frames kept at most (a 60-min recording at 10 Hz).
pub const MAX_FRAMES: usize = 36_000;

/// One recorded tick as the view shows it.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// The tick.
    pub sample: TickSample,
    /// p99 of the wake-up lateness over the second before it (s).
    pub jitter_p99_s: f64,
    /// Overruns up to it.
    pub overruns: u64,
    /// Every coil's I²t level (fraction of the budget; NaN where unknown), rebuilt from the
    /// recorded commanded currents.
    pub thermal: [f64; crate::magnetics::mpem::MAX_COILS],
}

/// A recording ready to play.
#[derive(Clone, Debug)]
pub struct Playback {
    /// Header data.
    pub info: RunInfo,
    /// Frames in time order.
    pub frames: Vec<Frame>,
    /// Events in time order.
    pub events: Vec<RunEvent>,
    /// The configuration for the margin (when the recording's setup and calibration are
    /// available).
    pub config: Option<LiveConfig>,
    /// The recording's size on disk (bytes; all files of a split recording).
    pub recording_bytes: Option<u64>,
}

impl Playback {
    /// (earliest, latest) finite frame time (s); (0, 0) without frames. Always lo ≤ hi,
    /// whatever a damaged recording holds.
    pub fn span_s(&self) -> (f64, f64) {
        let (lo, hi) = self
            .frames
            .iter()
            .map(|f| f.sample.t_s)
            .filter(|t| t.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
                (lo.min(t), hi.max(t))
            });
        if lo <= hi {
            (lo, hi)
        } else {
            (0.0, 0.0)
        }
    }

    /// Index of the last frame at or before `t`.
    fn index_at(&self, t: f64) -> usize {
        self.frames
            .partition_point(|f| f.sample.t_s <= t)
            .saturating_sub(1)
    }

    /// The view at run time `t` (the last frame at or before it).
    pub fn model_at(&self, t: f64) -> ViewModel {
        let mut m = ViewModel::new(self.info.clone());
        if self.frames.is_empty() {
            return m;
        }
        let i = self.index_at(t);
        let now = self.frames[i].sample.t_s;
        let first = self.frames[..=i]
            .partition_point(|f| f.sample.t_s < now - HISTORY_S)
            .min(i);
        for f in &self.frames[first..=i] {
            m.ingest_tick(&live_tick(f));
        }
        for e in self.events.iter().take_while(|e| e.t_s <= now) {
            m.ingest_event(e);
        }
        if let Some(c) = &self.config {
            m.margin = super::live::live_margin(c, &m);
        }
        m.script_at = String::new();
        m.recording_bytes = self.recording_bytes;
        m
    }
}

fn live_tick(f: &Frame) -> LiveTick {
    let mut t = LiveTick {
        sample: f.sample,
        overruns: f.overruns,
        seq: f.sample.tick.saturating_add(1),
        ..LiveTick::default()
    };
    t.thermal = f.thermal;
    t.jitter_s[0] = f.jitter_p99_s;
    t.jitter_len = 1;
    t
}

/// Playback speeds the `+`/`-` keys step through.
pub const SPEEDS: [f64; 9] = [0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0, 30.0, 100.0];

/// Play `p` in the terminal from `start_s` until `q`.
pub fn run(p: &Playback, start_s: f64, speed: f64) -> Result<(), String> {
    use super::live::{on_key, Command, TerminalGuard, FRAME_S};
    use ratatui::crossterm::event::{self, Event};
    let mut guard = TerminalGuard::enter()?;
    let (t0, t1) = p.span_s();
    let mut pos = start_s.clamp(t0, t1);
    let mut speed_i = SPEEDS
        .iter()
        .position(|s| *s >= speed)
        .unwrap_or(SPEEDS.len() - 1);
    let mut playing = true;
    let (mut focus, mut dialog) = (0usize, super::model::Dialog::None);
    let mut last = Instant::now();
    loop {
        let dt = last.elapsed().as_secs_f64();
        last = Instant::now();
        if playing {
            pos = (pos + dt * SPEEDS[speed_i]).min(t1);
        }
        let mut m = p.model_at(pos);
        m.focus = focus;
        m.dialog = dialog;
        m.playback = Some((pos, SPEEDS[speed_i], playing));
        guard
            .terminal
            .draw(|f| super::panels::draw(f, &m))
            .map_err(|e| format!("view: drawing failed: {e}"))?;
        if event::poll(Duration::from_secs_f64(FRAME_S)).map_err(|e| format!("view: {e}"))? {
            if let Event::Key(k) = event::read().map_err(|e| format!("view: {e}"))? {
                let cmd = on_key(&mut m, k);
                focus = m.focus;
                dialog = m.dialog;
                if let Some((_, _, pl)) = m.playback {
                    playing = pl;
                }
                match cmd {
                    Some(Command::Quit) | Some(Command::Abort) => return Ok(()),
                    Some(Command::Seek(s)) => pos = (pos + f64::from(s)).clamp(t0, t1),
                    Some(Command::Speed(d)) => {
                        speed_i = (speed_i as i32 + d).clamp(0, SPEEDS.len() as i32 - 1) as usize
                    }
                    _ => {}
                }
            }
        }
    }
}

/// The margin of a recording's view, as text (for `--at` snapshots in tests and scripts).
pub fn margin_line(m: &Option<LiveMargin>) -> String {
    match m {
        Some(g) => g
            .who
            .iter()
            .map(|(w, v, _)| format!("{w} {v:+.1} A"))
            .collect::<Vec<_>>()
            .join(", "),
        None => "—".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn playback() -> Playback {
        let mut frames = Vec::new();
        for i in 0..400 {
            let mut s = TickSample {
                t_s: 0.05 * i as f64,
                n_agents: 1,
                n_coils: 3,
                tick: 10 * i as u64,
                ..TickSample::default()
            };
            s.agents[0].meas_rad[0] = 0.001 * i as f64;
            s.agents[0].released = true;
            s.agents[0].active = true;
            frames.push(Frame {
                sample: s,
                jitter_p99_s: 1e-5,
                overruns: 0,
                thermal: [0.01 * i as f64; crate::magnetics::mpem::MAX_COILS],
            });
        }
        Playback {
            info: RunInfo {
                agents: vec!["a".into()],
                coils: vec!["c0".into(), "c1".into(), "c2".into()],
                ..RunInfo::default()
            },
            frames,
            recording_bytes: Some(1 << 20),
            events: vec![
                RunEvent {
                    t_s: 2.0,
                    kind: crate::runtime::sample::EventKind::Mark,
                    text: "early".into(),
                },
                RunEvent {
                    t_s: 15.0,
                    kind: crate::runtime::sample::EventKind::Mark,
                    text: "late".into(),
                },
            ],
            config: None,
        }
    }

    #[test]
    fn the_view_at_t_has_the_last_frame_the_last_ten_seconds_and_the_events_so_far() {
        let p = playback();
        let m = p.model_at(12.02);
        let s = m.sample().expect("a frame");
        assert!((s.t_s - 12.0).abs() < 1e-9);
        assert_eq!(m.marks.len(), 1, "only the mark before t");
        let h = &m.history[0];
        assert!((h.front().expect("history").0 - 2.0).abs() < 1e-9);
        assert_eq!(h.len(), 201);
        // the frame's per-coil I²t levels and the file's size reach the view
        assert!((m.tick.expect("tick").thermal[2] - 2.4).abs() < 1e-9);
        assert_eq!(m.recording_bytes, Some(1 << 20));
        let m = p.model_at(19.95);
        assert_eq!(m.marks.len(), 2);
        // seeking back rebuilds from scratch
        let m = p.model_at(1.0);
        assert!(m.marks.is_empty());
        assert_eq!(m.history[0].len(), 21);
    }
}
