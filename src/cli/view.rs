//! `emns view LOG.mcap`: play a recording back in the live status view. One streaming pass
//! turns the recording's per-tick channels into the view's frames (decimated to at most
//! [`MAX_FRAMES`], so memory stays bounded for a whole day's file) and collects its events;
//! `--at S --print` prints the view at one time as text instead (no terminal needed).

use super::window::WindowArgs;
use super::CliError;
use crate::record::reader::{field, Log};
use crate::record::schema as sch;
use crate::runtime::sample::{EventKind, RunEvent};
use crate::tui::model::RunInfo;
use crate::tui::playback::{Frame, Playback, MAX_FRAMES};
use std::collections::VecDeque;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// The recording (or the files of a split recording).
    #[arg(required = true)]
    log: Vec<PathBuf>,
    #[command(flatten)]
    window: WindowArgs,
    /// Start (or, with --print, show) at this run time (s).
    #[arg(long, value_name = "S")]
    at: Option<f64>,
    /// Playback speed (× real time).
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    speed: f64,
    /// Print the view at --at as text (COLSxROWS, default 100x30) and exit.
    #[arg(long, value_name = "COLSxROWS", num_args = 0..=1, default_missing_value = "100x30")]
    print: Option<String>,
    /// Render the view at --at into a PNG (the size of --print, default 100x30) and exit.
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
}

/// The events of a recording in time order: marks, releases, phases, parameters,
/// expectations and preflights (`/events`), the script log (`/script/log`) and the safety
/// events with their text (`/safety`).
fn events_of(log: &Log) -> Result<Vec<RunEvent>, CliError> {
    let e = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    let mut events: Vec<RunEvent> = Vec::new();
    let mut side = Vec::new();
    for t in [sch::SAFETY, sch::EVENTS, sch::SCRIPT_LOG] {
        if log.topic_id(t).is_some() {
            side.push(t.to_string());
        }
    }
    log.scan(&side, |k, v| {
        let t = field(&v, "t_s")
            .or_else(|| {
                field(&v, "timestamp.sec")
                    .map(|s| s + field(&v, "timestamp.nsec").unwrap_or(0.0) * 1e-9)
            })
            .unwrap_or(0.0);
        let s = |key: &str| {
            v.get(key)
                .and_then(|x| x.as_str())
                .unwrap_or("")
                .to_string()
        };
        match side[k].as_str() {
            sch::SAFETY => {
                let text = s("event");
                if !text.is_empty() {
                    events.push(RunEvent {
                        t_s: t,
                        kind: EventKind::Safety,
                        text,
                    });
                }
            }
            sch::EVENTS => {
                let kind = match s("kind").as_str() {
                    "mark" => EventKind::Mark,
                    "release" => EventKind::Release,
                    "control" => EventKind::Control,
                    "param" => EventKind::Param,
                    "preflight" => EventKind::Preflight,
                    "expect" => EventKind::Expect {
                        passed: v.get("passed").and_then(|b| b.as_bool()).unwrap_or(false),
                    },
                    // safety events come from the safety channel (with the text)
                    _ => return Ok(()),
                };
                events.push(RunEvent {
                    t_s: t,
                    kind,
                    text: s("label"),
                });
            }
            _ => events.push(RunEvent {
                t_s: t,
                kind: EventKind::Log {
                    level: s("name"),
                    file: s("file"),
                    line: field(&v, "line").unwrap_or(0.0) as u32,
                },
                text: s("message"),
            }),
        }
        Ok(())
    })
    .map_err(e)?;
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(events)
}

/// Read a recording into frames and events (the tick reader's pass, [`crate::record::ticks`],
/// and one over the events, log and safety channels).
pub fn load(log: &Log) -> Result<Playback, CliError> {
    let e = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    let names = log.agent_names();
    let na = names.len().min(crate::runtime::sample::SAMPLE_MAX_AGENTS);
    let (t0, t1) = log.time_span_s();
    let frame_dt = (0.05f64).max((t1 - t0) / MAX_FRAMES as f64);
    let events = events_of(log)?;
    let run = log.meta("emns.run");
    let get = |k: &str| run.and_then(|m| m.get(k)).cloned().unwrap_or_default();
    let setup = crate::config::setup::find_setup(&get("setup")).ok();
    // every coil's I²t level, rebuilt tick by tick from the commanded currents with the
    // safety monitor's own model (a recording keeps only the highest level); unknown
    // (NaN) when the setup is not at hand or the recording does not start with the run
    let mut thermal = Thermal::new(setup.as_ref());
    let mut frames: Vec<Frame> = Vec::new();
    let mut next_t = f64::NEG_INFINITY;
    let mut jitter: VecDeque<f64> = VecDeque::with_capacity(201);
    let mut overruns = 0u64;
    let shape = crate::record::ticks::shape(log).map_err(e)?;
    crate::record::ticks::for_each_tick(log, &shape, |s| {
        let t = s.t_s;
        if jitter.len() == 200 {
            jitter.pop_front();
        }
        jitter.push_back(s.jitter_s);
        overruns += u64::from(s.overrun);
        thermal.step(t, &s.cmd_a[..s.n_coils]);
        if t < next_t {
            return Ok(());
        }
        next_t = t + frame_dt;
        let mut v: Vec<f64> = jitter.iter().copied().collect();
        v.sort_by(|a, b| a.total_cmp(b));
        let p99 = v[((v.len() as f64 - 1.0) * 0.99).round() as usize];
        if frames.len() < MAX_FRAMES + 1 {
            frames.push(Frame {
                sample: *s,
                jitter_p99_s: p99,
                overruns,
                thermal: thermal.levels,
            });
        }
        Ok(())
    })
    .map_err(e)?;
    let coils = match &setup {
        Some(s) if s.system.coils.len() == frames.first().map_or(0, |f| f.sample.n_coils) => {
            s.system.coils.iter().map(|c| c.name.clone()).collect()
        }
        _ => (0..frames.first().map_or(0, |f| f.sample.n_coils))
            .map(|k| format!("coil{k}"))
            .collect(),
    };
    let config = setup.and_then(|setup| {
        let model = crate::record::replay::controller_model(log, None).ok()?;
        let last = frames.last()?;
        let paradigm = if last.sample.field_paradigm {
            crate::runtime::controller::RunParadigm::Field(last.sample.agents[0].field_cmd_t.abs())
        } else {
            crate::runtime::controller::RunParadigm::Torque
        };
        let mut cfg = crate::runtime::controller::LoopConfig::new(paradigm, setup.agents.len());
        if !last.sample.strategy.is_empty() {
            cfg.allocation = last.sample.strategy.to_string();
        }
        // the margin only when setup, calibration and recording agree on agents and coils
        let n = setup.system.coils.len();
        let fits = setup.agents.len() == na && model.n_coils() == n && last.sample.n_coils == n;
        fits.then(|| crate::runtime::telemetry::LiveConfig {
            limits_a: last.sample.limits_a[..last.sample.n_coils].to_vec(),
            model,
            cfg,
            backend: "recording".into(),
            hardware: false,
            setup,
        })
    });
    let script = log
        .meta("emns.script")
        .and_then(|m| m.get("path"))
        .cloned()
        .unwrap_or_else(|| get("command"));
    Ok(Playback {
        info: RunInfo {
            script,
            setup: get("setup"),
            backend: format!("recording ({})", get("clock")),
            clock: "playback".into(),
            agents: names[..na].to_vec(),
            coils,
            recording: Some(log.name()),
        },
        recording_bytes: log.bytes_on_disk(),
        frames,
        events,
        config,
    })
}

fn render_buffer(p: &Playback, t: f64, size: &str) -> Result<ratatui::buffer::Buffer, CliError> {
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u16>().ok()?, h.parse::<u16>().ok()?)))
        .filter(|(w, h)| *w >= 40 && *h >= 12 && *w <= 500 && *h <= 200)
        .ok_or_else(|| CliError::input(format!("--print {size}: write COLSxROWS, e.g. 100x30")))?;
    let mut m = p.model_at(t);
    m.playback = Some((t, 1.0, false));
    let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h))
        .map_err(|e| CliError::input(e.to_string()))?;
    term.draw(|f| crate::tui::panels::draw(f, &m))
        .map_err(|e| CliError::input(e.to_string()))?;
    Ok(term.backend().buffer().clone())
}

pub fn run(a: ViewArgs) -> Result<(), CliError> {
    if !(a.speed.is_finite() && a.speed > 0.0) {
        return Err(CliError::input(format!(
            "--speed {}: a positive factor",
            a.speed
        )));
    }
    let log = a.window.open(&a.log)?;
    let p = load(&log)?;
    if p.frames.is_empty() {
        return Err(CliError::input(format!(
            "{}: no ticks to show (the recording has no per-tick channels in this window)",
            log.name()
        )));
    }
    let (t0, t1) = p.span_s();
    let at = a.at.unwrap_or(t0);
    if !(at.is_finite()) {
        return Err(CliError::input("--at: a run time in s"));
    }
    if a.print.is_some() || a.png.is_some() {
        let size = a.print.as_deref().unwrap_or("100x30");
        let b = render_buffer(&p, at.clamp(t0, t1), size)?;
        if let Some(out) = &a.png {
            crate::figure::terminal::buffer_png(&b, out)?;
            println!(
                "{}: the view at t = {:.2} s",
                out.display(),
                at.clamp(t0, t1)
            );
        }
        if a.print.is_some() {
            print!("{}", crate::figure::terminal::buffer_text(&b));
        }
        return Ok(());
    }
    super::tui_run::check_terminal("emns view")?;
    crate::tui::playback::run(&p, at, a.speed).map_err(CliError::input)
}

/// Every coil's I²t level through a recording (fractions of the budget).
struct Thermal {
    /// Per coil (τ s, i_cont² A²); empty without a setup.
    coils: Vec<(f64, f64)>,
    period_s: f64,
    levels: [f64; crate::magnetics::mpem::MAX_COILS],
    started: bool,
}

impl Thermal {
    fn new(setup: Option<&crate::config::setup::Setup>) -> Thermal {
        let coils = setup.map_or_else(Vec::new, |s| {
            s.system
                .coils
                .iter()
                .map(|c| (c.thermal_time_constant_s, c.continuous_current_a.powi(2)))
                .take(crate::magnetics::mpem::MAX_COILS)
                .collect()
        });
        Thermal {
            period_s: setup.map_or(f64::NAN, |s| 1.0 / s.system.control_rate_hz),
            coils,
            levels: [f64::NAN; crate::magnetics::mpem::MAX_COILS],
            started: false,
        }
    }

    /// The tick at `t_s` with these commanded currents.
    fn step(&mut self, t_s: f64, currents_a: &[f64]) {
        if !self.started {
            self.started = true;
            // the levels start at zero with the run: known only from its first ticks on
            if currents_a.len() != self.coils.len()
                || t_s.partial_cmp(&(1.5 * self.period_s)) != Some(std::cmp::Ordering::Less)
            {
                return;
            }
            self.levels[..self.coils.len()].fill(0.0);
        }
        if currents_a.len() != self.coils.len() {
            self.levels.fill(f64::NAN);
            return;
        }
        for ((l, (tau_s, budget)), i) in self.levels.iter_mut().zip(&self.coils).zip(currents_a) {
            *l = crate::runtime::safety::i2t_step(*l, *i, self.period_s, *tau_s, *budget);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_coils_i2t_rebuilt_from_a_recording_matches_the_safety_monitors_highest_level() {
        let dir = std::env::temp_dir().join(format!("emns-view-i2t-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let rec = dir.join("run.mcap");
        crate::cli::run_args([
            "emns",
            "simulate",
            "--setup",
            "octomag-2x3d",
            "--paradigm",
            "torque",
            "--duration",
            "4",
            "--record",
            rec.to_str().expect("utf-8"),
        ])
        .expect("runs");
        let log = Log::read_emns(&rec, None).expect("reads");
        let p = load(&log).expect("loads");
        assert_eq!(
            p.recording_bytes,
            Some(std::fs::metadata(&rec).expect("file").len())
        );
        let mut recorded = std::collections::BTreeMap::new();
        log.scan(&[sch::SAFETY.to_string()], |_, v| {
            let t = field(&v, "t_s").expect("t_s");
            recorded.insert(t.to_bits(), field(&v, "thermal_max").expect("thermal_max"));
            Ok(())
        })
        .expect("scans");
        let mut compared = 0;
        for f in &p.frames {
            let Some(want) = recorded.get(&f.sample.t_s.to_bits()) else {
                continue;
            };
            let n = f.sample.n_coils;
            assert_eq!(n, 8);
            let got = f.thermal[..n].iter().copied().fold(0.0, f64::max);
            assert!(
                (got - want).abs() <= 1e-12 + 1e-9 * want,
                "t = {}: rebuilt max I²t {got} vs recorded {want}",
                f.sample.t_s
            );
            compared += 1;
        }
        assert!(compared > 10, "only {compared} frames met a safety record");
        let last = p.frames.last().expect("frames");
        assert!(last.thermal[..8].iter().all(|l| l.is_finite() && *l >= 0.0));
        assert!(last.thermal[..8].iter().any(|l| *l > 0.0));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
