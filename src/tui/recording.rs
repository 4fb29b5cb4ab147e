//! A recording read into a [`Playback`] for `emns view` (the one arrow `tui → record`,
//! ARCHITECTURE §2): one streaming pass of the tick reader turns the per-tick channels into
//! frames, decimated to at most [`MAX_FRAMES`] so memory stays bounded for a whole day's
//! file, with each coil's I²t rebuilt ([`crate::runtime::thermal`]); the events come from
//! [`crate::record::events`]; the feasibility margin's configuration from the recording's
//! setup and calibration when both are at hand.

use super::model::RunInfo;
use super::playback::{Frame, Playback, MAX_FRAMES};
use crate::record::reader::{Log, ReadError};
use crate::runtime::thermal::ThermalTrace;
use std::collections::VecDeque;

/// Read a recording into frames and events (the tick reader's pass, [`crate::record::ticks`],
/// and [`crate::record::events`] over the events, log and safety channels).
pub fn load(log: &Log) -> Result<Playback, ReadError> {
    let names = log.agent_names();
    let na = names.len().min(crate::runtime::sample::SAMPLE_MAX_AGENTS);
    let (t0, t1) = log.time_span_s();
    let frame_dt = (0.05f64).max((t1 - t0) / MAX_FRAMES as f64);
    let events = crate::record::events::events_of(log)?;
    let run = log.meta("emns.run");
    let get = |k: &str| run.and_then(|m| m.get(k)).cloned().unwrap_or_default();
    let setup = crate::config::setup::find_setup(&get("setup")).ok();
    // every coil's I²t level, rebuilt tick by tick from the commanded currents with the
    // safety monitor's own model (a recording keeps only the highest level); unknown
    // (NaN) when the setup is not at hand or the recording does not start with the run
    let mut thermal = ThermalTrace::new(setup.as_ref());
    let mut frames: Vec<Frame> = Vec::new();
    let mut next_t = f64::NEG_INFINITY;
    let mut jitter: VecDeque<f64> = VecDeque::with_capacity(201);
    let mut overruns = 0u64;
    let shape = crate::record::ticks::shape(log)?;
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
    })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::reader::field;
    use crate::record::schema as sch;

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
