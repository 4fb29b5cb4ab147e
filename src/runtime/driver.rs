//! The runtime's two drivers — the only loops that tick a [`Runtime`] (ARCHITECTURE §4):
//!
//! - [`lockstep`]: up to N ticks as fast as the machine allows. The simulated rig's time
//!   advances one period per tick, so a seed gives the same run on any machine.
//! - [`realtime`]: one tick per absolute deadline `start + k·T` (no drift: a late tick does
//!   not push the next deadline), on a thread that asked for `SCHED_FIFO`, locked memory and
//!   a CPU ([`super::realtime::enter`]), with a spin tail before each deadline. Wake-up
//!   lateness, periods, overruns and the backend's capture → command latency are measured
//!   into [`LoopTiming`]; a panic in a tick is contained and ends the run with the coils
//!   ramped to zero.
//!
//! What a caller does around each tick — schedules that send setpoints, statistics, a
//! script's queued calls between ticks — is its [`Driven`] implementation; it changes the
//! loop only through [`Runtime::apply`]. A driven run has a controlled phase and, once a hook
//! halts it (or the safety monitor stops it), a ramp-down phase in which the real-time
//! driver keeps ticking until the coils are at zero.
//!
//! Invariants: neither driver allocates per tick (the timing vectors are preallocated by
//! the caller and never grow past their capacity); the real-time driver returns only when
//! the safety monitor is `Off` (coils at zero), on every path, panics included.

use super::engine::{Runtime, TickStatus};
use super::realtime::{enter, mono_ns, Pacer, RtConfig, RtReport};
use super::safety::{SafetyState, StopReason};

/// A caller's work around the ticks of a driver.
pub trait Driven {
    /// Why a hook ends the controlled phase.
    type Halt;
    /// The runtime the driver ticks.
    fn runtime(&mut self) -> &mut Runtime;
    /// Before a tick of the controlled phase: this tick's commands (schedules), abort
    /// checks. `Err` ends the controlled phase before this tick.
    fn before_tick(&mut self) -> Result<(), Self::Halt> {
        Ok(())
    }
    /// After a tick of the controlled phase. `Err` ends the controlled phase.
    fn after_tick(&mut self, status: TickStatus) -> Result<(), Self::Halt>;
}

/// Lockstep: up to `ticks` ticks, each `before_tick` → tick → `after_tick`; ends early at
/// the first halt (returned) or when the coils are off. Returns the ticks run.
pub fn lockstep<D: Driven>(d: &mut D, ticks: usize) -> Result<usize, D::Halt> {
    for n in 0..ticks {
        d.before_tick()?;
        let status = d.runtime().tick();
        d.after_tick(status)?;
        if status == TickStatus::Off {
            return Ok(n + 1);
        }
    }
    Ok(ticks)
}

/// Timing of a real-time run, measured by [`realtime`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopTiming {
    /// Ticks run.
    pub ticks: u64,
    /// Sum of the measured periods (s).
    pub period_sum_s: f64,
    /// Wake-up lateness per tick (s), preallocated.
    pub jitter_s: Vec<f64>,
    /// Ticks that finished after the next deadline.
    pub overruns: u64,
    /// Hardware: capture → command latency per tick with a new measurement (s), preallocated.
    pub latency_s: Vec<f64>,
    /// Hardware: the same frames' capture → arrival (s), preallocated like `latency_s`.
    pub frame_age_s: Vec<f64>,
    /// What the OS granted the runtime thread (SCHED_FIFO, memory lock, CPU).
    pub rt_report: Option<String>,
    /// The phase lock at the end: (locked, total shift of the grid in s); `None` when the
    /// loop did not lock (simulated rig, `--no-phase-lock`, no arrival stamps).
    pub phase_lock: Option<(bool, f64)>,
}

impl LoopTiming {
    /// (mean period, p99 jitter, max jitter) in s.
    pub fn summary(&self) -> (f64, f64, f64) {
        let mut j = self.jitter_s.clone();
        j.sort_by(|a, b| a.total_cmp(b));
        let p99 = j
            .get(((j.len() as f64) * 0.99) as usize)
            .or(j.last())
            .copied()
            .unwrap_or(0.0);
        let mean = if self.ticks > 1 {
            self.period_sum_s / (self.ticks - 1) as f64
        } else {
            0.0
        };
        (mean, p99, j.last().copied().unwrap_or(0.0))
    }

    /// Latency (p50, p99) in s, when the backend measured it.
    pub fn latency_summary(&self) -> Option<(f64, f64)> {
        if self.latency_s.is_empty() {
            return None;
        }
        let (p50, p99, _) = super::realtime::lateness_stats(&self.latency_s);
        Some((p50, p99))
    }

    /// Capture → arrival (p50, p99) in s, when the backend measured it.
    pub fn frame_age_summary(&self) -> Option<(f64, f64)> {
        if self.frame_age_s.is_empty() {
            return None;
        }
        let (p50, p99, _) = super::realtime::lateness_stats(&self.frame_age_s);
        Some((p50, p99))
    }

    fn push_bounded(v: &mut Vec<f64>, x: f64) {
        if v.len() < v.capacity() {
            v.push(x);
        }
    }
}

/// A caller's work around the ticks of the real-time driver (beyond [`Driven`]).
pub trait RealtimeDriven: Driven {
    /// Where the driver measures the loop's timing.
    fn timing(&mut self) -> &mut LoopTiming;
    /// The thread entered its real-time settings (log them, publish the start).
    fn started(&mut self, _report: &RtReport) {}
    /// A hook halted the controlled phase (the ramp-down follows).
    fn halted(&mut self, halt: Self::Halt);
    /// Before each tick of the ramp-down (e.g. a second stop request: zero at once).
    fn before_ramp_tick(&mut self) {}
    /// After each tick, before the next deadline: publish a snapshot, take queued work.
    fn between_ticks(&mut self) {}
    /// A tick panicked (the driver then shuts the runtime down and returns).
    fn panicked(&mut self) {}
    /// The coils are at zero; the driver returns after this.
    fn finished(&mut self) {}
}

/// How long after its frame's arrival a phase-locked tick starts (s): the arrival's jitter
/// quantile is already in the lock's estimate; this covers the reading.
pub const PHASE_MARGIN_S: f64 = 300e-6;

/// Real time: one tick per deadline of period `pace_s` (the control period, or the period
/// divided by a playback speed for a paced simulation) until the coils are off.
pub fn realtime<D: RealtimeDriven>(d: &mut D, cfg: &RtConfig, pace_s: f64) {
    use std::panic::{catch_unwind, AssertUnwindSafe};
    // the hold (the CPUs' wake-up latency) lasts until the coils are off and the loop returns
    let (report, _hold) = enter(cfg);
    d.timing().rt_report = Some(report.summary());
    d.started(&report);
    let nominal_s = d.runtime().period_s();
    let mut pacer = Pacer::new(pace_s, cfg.spin_s);
    // the tick's phase follows the frames' on a wall clock (hardware), never in simulation
    let mut phase = (cfg.phase_lock
        && d.runtime().backend().clock() == super::backend::Clock::Wall)
        // past the spin tail too: a spinning tick must not hold the CPU a subscriber needs to
        // take the frame in (its stamp would come late and pull the lock after it)
        .then(|| super::phase::PhaseLock::new(pace_s, PHASE_MARGIN_S.max(cfg.spin_s + 100e-6)));
    let mut last_wake: Option<u64> = None;
    let mut overran = false;
    let mut controlled = true;
    loop {
        let lateness = pacer.wait();
        let wake = mono_ns();
        let period_s = last_wake.map_or(nominal_s, |l| (wake - l) as f64 * 1e-9);
        {
            let t = d.timing();
            LoopTiming::push_bounded(&mut t.jitter_s, lateness);
            if last_wake.is_some() {
                t.period_sum_s += period_s;
            }
            t.ticks += 1;
        }
        last_wake = Some(wake);
        d.runtime().note_loop_timing(period_s, lateness, overran);
        let ticked = catch_unwind(AssertUnwindSafe(|| {
            if controlled {
                let r = d.before_tick().and_then(|()| {
                    let status = d.runtime().tick();
                    d.after_tick(status)
                });
                if let Err(h) = r {
                    controlled = false;
                    d.halted(h);
                }
            } else {
                d.before_ramp_tick();
                d.runtime().tick();
            }
        }));
        if ticked.is_err() {
            d.panicked();
            let _ = catch_unwind(AssertUnwindSafe(|| {
                d.runtime()
                    .shutdown(StopReason::Panic("control tick".into()))
            }));
            return;
        }
        let lat = d.runtime().backend().latency_s();
        if lat.is_finite() {
            LoopTiming::push_bounded(&mut d.timing().latency_s, lat);
            let age = d.runtime().backend().frame_age_s();
            if age.is_finite() {
                LoopTiming::push_bounded(&mut d.timing().frame_age_s, age);
            }
        }
        if let Some(p) = &mut phase {
            if let Some(a) = d.runtime().backend().arrival_ns() {
                p.observe(a, pacer.grid_ns());
            }
            pacer.shift(p.step_ns());
            if p.shifted_ns != 0 {
                d.timing().phase_lock = Some((p.locked(), p.shifted_ns as f64 * 1e-9));
            }
        }
        d.between_ticks();
        overran = pacer.overran();
        if overran {
            d.timing().overruns += 1;
        }
        if d.runtime().safety().state() == SafetyState::Off {
            d.finished();
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::setup::find_setup;
    use crate::runtime::controller::{LoopConfig, RunParadigm};
    use crate::runtime::safety::SafetyConfig;
    use crate::sim::rig::SimOptions;

    struct Count {
        rt: Runtime,
        before: usize,
        after: usize,
        halt_at: usize,
        timing: LoopTiming,
        halts: Vec<&'static str>,
        finished: bool,
    }

    impl Driven for Count {
        type Halt = &'static str;
        fn runtime(&mut self) -> &mut Runtime {
            &mut self.rt
        }
        fn before_tick(&mut self) -> Result<(), &'static str> {
            self.before += 1;
            if self.before > self.halt_at {
                return Err("halted by the hook");
            }
            Ok(())
        }
        fn after_tick(&mut self, _status: TickStatus) -> Result<(), &'static str> {
            self.after += 1;
            Ok(())
        }
    }

    impl RealtimeDriven for Count {
        fn timing(&mut self) -> &mut LoopTiming {
            &mut self.timing
        }
        fn halted(&mut self, halt: &'static str) {
            self.halts.push(halt);
            self.rt.request_stop(StopReason::Completed);
        }
        fn finished(&mut self) {
            self.finished = true;
        }
    }

    fn count(halt_at: usize) -> Count {
        let setup = find_setup("octomag-1x3d").expect("ships");
        let m = setup.system.field.clone();
        let rt = Runtime::new_sim(
            &setup,
            m.clone(),
            m,
            &LoopConfig::new(RunParadigm::Torque, 1),
            SimOptions::default(),
            SafetyConfig::default(),
        )
        .expect("designs");
        Count {
            rt,
            before: 0,
            after: 0,
            halt_at,
            timing: LoopTiming {
                jitter_s: Vec::with_capacity(8),
                ..LoopTiming::default()
            },
            halts: Vec::new(),
            finished: false,
        }
    }

    #[test]
    fn lockstep_runs_the_hooks_around_every_tick_and_stops_at_a_halt() {
        let mut c = count(usize::MAX);
        assert_eq!(lockstep(&mut c, 40), Ok(40));
        assert_eq!((c.before, c.after), (40, 40));
        assert!((c.rt.time_s() - 40.0 * c.rt.period_s()).abs() < 1e-9);
        let mut c = count(5);
        assert_eq!(lockstep(&mut c, 40), Err("halted by the hook"));
        assert_eq!((c.before, c.after), (6, 5));
    }

    #[test]
    fn realtime_ramps_down_after_a_halt_and_returns_with_the_coils_off() {
        let mut c = count(10);
        let period = c.rt.period_s();
        // paced 50× faster than real time, plain thread (no privileges asked for)
        realtime(&mut c, &RtConfig::plain(), period / 50.0);
        assert_eq!(c.halts, vec!["halted by the hook"]);
        assert!(c.finished);
        assert_eq!(c.rt.safety().state(), SafetyState::Off);
        assert!(c.rt.last_command().iter().all(|&i| i == 0.0));
        // 10 controlled ticks, then the ramp-down; the jitter vector never grew
        assert_eq!(c.after, 10);
        assert!(c.timing.ticks > 11);
        assert!(c.timing.jitter_s.len() <= 8);
    }
}
