//! One closed-loop run on the simulated rig without a script, judged: upright or not,
//! RMS/max angles, largest-coil current statistics and safety stops. The runtime's lockstep
//! driver ticks it (as it does `emns simulate`) until the duration or the coils are off.
//!
//! "Upright" (the contract of `emns simulate`): no angle ever beyond 1 rad, and within the
//! judging window max |φ|, |θ| < 2° and max |α|, |β| < 10°.

use crate::config::setup::Setup;
use crate::runtime::controller::LoopError;
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::plan::RunPlan;
use crate::runtime::safety::StopReason;
use crate::runtime::sample::TickSample;

pub use crate::runtime::peaks::percentile_sorted;
use crate::runtime::peaks::{CurrentPeaks, PeakTrace};

/// What to run: a run plan on the simulated rig, how long, and from when it is judged.
#[derive(Clone, Debug)]
pub struct SimRun {
    /// The run (setup, models, loop configuration, the simulated rig's options).
    pub plan: RunPlan,
    /// Duration (s).
    pub duration_s: f64,
    /// Start of the judging window (s).
    pub judge_from_s: f64,
}

impl SimRun {
    /// The runtime of this run on the simulated rig (lockstep), controllers designed.
    pub fn runtime(&self) -> Result<Runtime, LoopError> {
        self.plan.simulated_runtime()
    }
}

/// Per-agent judged statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentOutcome {
    /// Stayed upright (see the module header).
    pub upright: bool,
    /// RMS of the true `[α, β, φ, θ]` in the window (rad).
    pub rms_rad: [f64; 4],
    /// Max |·| of the true `[α, β, φ, θ]` in the window (rad).
    pub max_rad: [f64; 4],
}

/// The judged run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutcome {
    /// Per agent.
    pub agents: Vec<AgentOutcome>,
    /// Every agent upright and the run completed.
    pub upright: bool,
    /// p98 over the window of the largest |actual coil current| (drivers' output; A).
    pub p98_a: f64,
    /// Max over the window of the largest |actual coil current| (A).
    pub max_a: f64,
    /// p98 over the window of the largest |commanded coil current| (A).
    pub command_p98_a: f64,
    /// Max over the window of the largest |commanded coil current| (A).
    pub command_max_a: f64,
    /// Per coil max |actual current| over the whole run (A).
    pub coil_max_a: Vec<f64>,
    /// Ticks with a saturated coil (whole run).
    pub saturated_ticks: usize,
    /// Why the run stopped (`None` or `Completed` = ran to the end).
    pub stop: Option<StopReason>,
    /// Time when the run ended (s).
    pub end_s: f64,
    /// Highest I²t level of any coil over the run (fraction of its budget).
    pub peak_i2t: f64,
    /// Safety events of the run (clamps, trips, warnings, an early stop and its ramp; not
    /// the normal end).
    pub safety_events: usize,
    /// Agents dropped by the safety monitor (angle or tracking trips).
    pub trips: usize,
}

/// The running judgement of a run, tick by tick (what `emns simulate` prints and a study
/// measures): sums and maxima of the true angles in the judging window, whether an agent
/// ever fell past 1 rad (or lost its angles), the largest actual and commanded coil current
/// per tick in the window, per coil maxima, saturated ticks. Memory: two numbers per judged
/// tick.
#[derive(Clone, Debug)]
pub struct Judgement {
    judge_from_s: f64,
    sum2: Vec<[f64; 4]>,
    maxa: Vec<[f64; 4]>,
    fell: Vec<bool>,
    peaks: PeakTrace,
    coil_max: Vec<f64>,
    saturated_ticks: usize,
    saturated_judged: usize,
    win: usize,
    ticks: usize,
    last_t_s: f64,
}

impl Judgement {
    /// A judgement of `n_agents` on `n_coils` from `judge_from_s` on (`capacity`: the
    /// expected ticks).
    pub fn new(n_agents: usize, n_coils: usize, judge_from_s: f64, capacity: usize) -> Judgement {
        Judgement {
            judge_from_s,
            sum2: vec![[0.0f64; 4]; n_agents],
            maxa: vec![[0.0f64; 4]; n_agents],
            fell: vec![false; n_agents],
            peaks: PeakTrace::with_capacity(capacity),
            coil_max: vec![0.0f64; n_coils],
            saturated_ticks: 0,
            saturated_judged: 0,
            win: 0,
            ticks: 0,
            last_t_s: 0.0,
        }
    }

    /// Take one tick.
    pub fn push(&mut self, r: &TickSample) {
        self.ticks += 1;
        self.last_t_s = r.t_s;
        let n = r.n_coils.min(self.coil_max.len());
        for (m, i) in self.coil_max.iter_mut().zip(&r.meas_a[..n]) {
            *m = m.max(i.abs());
        }
        let saturated = r.saturated[..n].iter().any(|&s| s);
        self.saturated_ticks += usize::from(saturated);
        for (k, a) in r.agents[..self.fell.len().min(r.n_agents)]
            .iter()
            .enumerate()
        {
            if a.true_rad.iter().any(|v| v.abs() > 1.0 || !v.is_finite()) {
                self.fell[k] = true;
            }
        }
        if r.t_s >= self.judge_from_s {
            self.win += 1;
            self.saturated_judged += usize::from(saturated);
            for (k, a) in r.agents[..self.sum2.len().min(r.n_agents)]
                .iter()
                .enumerate()
            {
                for j in 0..4 {
                    let v = a.true_rad[j];
                    self.sum2[k][j] += v * v;
                    self.maxa[k][j] = self.maxa[k][j].max(v.abs());
                }
            }
            self.peaks.push(r);
        }
    }

    /// Ticks taken.
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// Ticks in the judging window with a saturated coil.
    pub fn saturated_ticks_judged(&self) -> usize {
        self.saturated_judged
    }

    /// Every agent upright in a judging window the run reached (what the summary's last
    /// line says).
    pub fn upright(&self) -> bool {
        self.win > 0 && self.agents().iter().all(|o| o.upright)
    }

    /// Per agent: upright (see the module header), RMS and max of the true angles.
    pub fn agents(&self) -> Vec<AgentOutcome> {
        let n = self.win.max(1) as f64;
        let deg2 = 2f64.to_radians();
        let deg10 = 10f64.to_radians();
        (0..self.fell.len())
            .map(|k| {
                let m = self.maxa[k];
                AgentOutcome {
                    upright: self.win > 0
                        && !self.fell[k]
                        && m[2] < deg2
                        && m[3] < deg2
                        && m[0] < deg10
                        && m[1] < deg10,
                    rms_rad: self.sum2[k].map(|s| (s / n).sqrt()),
                    max_rad: m,
                }
            })
            .collect()
    }

    /// p98 and max over the window of the largest |actual| and |commanded| coil current.
    pub fn peak_currents(&self) -> CurrentPeaks {
        self.peaks.peaks()
    }

    /// `emns simulate`'s summary: ticks, the window, per agent upright, RMS and max angles
    /// (degrees), the largest coil current, ticks with saturation in the window, and the
    /// verdict line `upright: yes|NO`.
    pub fn summary(&self, setup: &Setup) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "setup {} · {} ticks · judged from t = {:.2} s ({} ticks)",
            setup.name, self.ticks, self.judge_from_s, self.win
        );
        if self.win == 0 {
            let _ = writeln!(
                s,
                "the run ended at t = {:.3} s, before the judging window",
                self.last_t_s
            );
            let _ = writeln!(s, "upright: NO");
            return s;
        }
        let outcomes = self.agents();
        for (a, o) in setup.agents.iter().zip(&outcomes) {
            let rms = o.rms_rad.map(f64::to_degrees);
            let max = o.max_rad.map(f64::to_degrees);
            let _ = writeln!(s, "agent {}: upright {} · RMS α {:.3}° β {:.3}° φ {:.3}° θ {:.3}° · max |φ| {:.3}° |θ| {:.3}°", a.name, if o.upright { "yes" } else { "NO" }, rms[0], rms[1], rms[2], rms[3], max[2], max[3]);
        }
        let p = self.peak_currents();
        let _ = writeln!(
            s,
            "largest coil current, actual (drivers' output): p98 {:.4} A · max {:.4} A · ticks with saturation: {}",
            p.actual_p98_a, p.actual_max_a, self.saturated_judged
        );
        let _ = writeln!(
            s,
            "largest coil current, commanded: p98 {:.4} A · max {:.4} A",
            p.command_p98_a, p.command_max_a
        );
        let all_up = outcomes.iter().all(|o| o.upright);
        let _ = writeln!(s, "upright: {}", if all_up { "yes" } else { "NO" });
        s
    }
}

/// The judge over the ticks of a run (the hooks of the lockstep driver).
struct Judge<'a, K: FnMut(&TickSample)> {
    rt: Runtime,
    keep: &'a mut K,
    judgement: Judgement,
    peak_i2t: f64,
}

impl<K: FnMut(&TickSample)> crate::runtime::driver::Driven for Judge<'_, K> {
    type Halt = std::convert::Infallible;
    fn runtime(&mut self) -> &mut Runtime {
        &mut self.rt
    }
    fn after_tick(&mut self, _status: TickStatus) -> Result<(), Self::Halt> {
        self.peak_i2t = self
            .rt
            .safety()
            .thermal_levels()
            .iter()
            .fold(self.peak_i2t, |m, l| m.max(*l));
        let r = self.rt.sample();
        (self.keep)(r);
        self.judgement.push(r);
        Ok(())
    }
}

/// Run and judge; `keep` receives every tick (e.g. for a CSV or a figure).
pub fn run_sim(run: &SimRun, mut keep: impl FnMut(&TickSample)) -> Result<SimOutcome, LoopError> {
    let rt = run.runtime()?;
    let n_agents = run.plan.setup.agents.len();
    let n_coils = run.plan.setup.system.coils.len();
    let steps = (run.duration_s / rt.period_s()).round() as usize;
    let mut judge = Judge {
        rt,
        keep: &mut keep,
        judgement: Judgement::new(n_agents, n_coils, run.judge_from_s, steps),
        peak_i2t: 0.0,
    };
    // the judge never halts: the run ends at the duration or when the coils are off
    let _ = crate::runtime::driver::lockstep(&mut judge, steps);
    let Judge {
        mut rt,
        judgement,
        peak_i2t,
        ..
    } = judge;
    let end_s = rt.time_s();
    let stopped_early = rt.safety().stop_reason().is_some();
    rt.shutdown(StopReason::Completed);
    let stop = rt.safety().stop_reason().cloned();
    let trips = rt
        .safety()
        .events
        .iter()
        .filter(|e| {
            matches!(
                e,
                crate::runtime::safety::SafetyEvent::AngleTrip { .. }
                    | crate::runtime::safety::SafetyEvent::TrackingLost { .. }
            )
        })
        .count();
    let agents = judgement.agents();
    let peaks = judgement.peak_currents();
    Ok(SimOutcome {
        upright: !stopped_early && agents.iter().all(|a| a.upright),
        agents,
        p98_a: peaks.actual_p98_a,
        max_a: peaks.actual_max_a,
        command_p98_a: peaks.command_p98_a,
        command_max_a: peaks.command_max_a,
        coil_max_a: judgement.coil_max.clone(),
        saturated_ticks: judgement.saturated_ticks,
        stop,
        end_s,
        peak_i2t,
        safety_events: notable_safety_events(&rt.safety().events),
        trips,
    })
}

/// Safety events other than the normal end of a run (its `Stop { Completed }` and `Off`).
pub fn notable_safety_events(events: &[crate::runtime::safety::SafetyEvent]) -> usize {
    use crate::runtime::safety::SafetyEvent;
    let completed = events.iter().any(|e| {
        matches!(
            e,
            SafetyEvent::Stop {
                reason: StopReason::Completed,
                ..
            }
        )
    });
    events
        .iter()
        .filter(|e| match e {
            SafetyEvent::Stop {
                reason: StopReason::Completed,
                ..
            } => false,
            SafetyEvent::Off { .. } => !completed,
            _ => true,
        })
        .count()
}
