//! One closed-loop run on the simulated rig without a script, judged: upright or not,
//! RMS/max angles, largest-coil current statistics and safety stops. The runtime's lockstep
//! driver ticks it (as it does `emns simulate`) until the duration or the coils are off.
//!
//! "Upright" (the contract of `emns simulate`): no angle ever beyond 1 rad, and within the
//! judging window max |φ|, |θ| < 2° and max |α|, |β| < 10°.

use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::runtime::controller::{LoopConfig, LoopError, TickRecord};
use crate::runtime::engine::{Runtime, TickStatus};
use crate::runtime::safety::{SafetyConfig, StopReason};
use crate::sim::rig::SimOptions;

/// What to run.
#[derive(Clone, Debug)]
pub struct SimRun {
    /// The rig.
    pub setup: Setup,
    /// The controller's field model.
    pub controller_model: FieldModel,
    /// The rig's true field model.
    pub true_model: FieldModel,
    /// Controller configuration.
    pub cfg: LoopConfig,
    /// Simulated-rig options.
    pub opts: SimOptions,
    /// Duration (s).
    pub duration_s: f64,
    /// Start of the judging window (s).
    pub judge_from_s: f64,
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
    /// p98 over the window of the largest |actual coil current| (A).
    pub p98_a: f64,
    /// Max over the window of the largest |actual coil current| (A).
    pub max_a: f64,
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

/// The judge's running sums over the ticks of a run (the hooks of the lockstep driver).
struct Judge<'a, K: FnMut(&TickRecord)> {
    rt: Runtime,
    keep: &'a mut K,
    judge_from_s: f64,
    sum2: Vec<[f64; 4]>,
    maxa: Vec<[f64; 4]>,
    fell: Vec<bool>,
    peaks: Vec<f64>,
    coil_max: Vec<f64>,
    saturated_ticks: usize,
    win: usize,
    peak_i2t: f64,
}

impl<K: FnMut(&TickRecord)> crate::runtime::driver::Driven for Judge<'_, K> {
    type Halt = std::convert::Infallible;
    fn runtime(&mut self) -> &mut Runtime {
        &mut self.rt
    }
    fn after_tick(&mut self, _status: TickStatus) -> Result<(), Self::Halt> {
        let n_agents = self.sum2.len();
        self.peak_i2t = self
            .rt
            .safety()
            .thermal_levels()
            .iter()
            .fold(self.peak_i2t, |m, l| m.max(*l));
        let r = self.rt.record();
        (self.keep)(r);
        for (c, i) in r.i_a.iter().enumerate() {
            self.coil_max[c] = self.coil_max[c].max(i.abs());
        }
        if r.sat.iter().any(|&s| s) {
            self.saturated_ticks += 1;
        }
        for k in 0..n_agents {
            if r.true_rad[k]
                .iter()
                .any(|v| v.abs() > 1.0 || !v.is_finite())
            {
                self.fell[k] = true;
            }
        }
        if r.t_s >= self.judge_from_s {
            self.win += 1;
            for k in 0..n_agents {
                for j in 0..4 {
                    let v = r.true_rad[k][j];
                    self.sum2[k][j] += v * v;
                    self.maxa[k][j] = self.maxa[k][j].max(v.abs());
                }
            }
            self.peaks
                .push(r.i_a.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        }
        Ok(())
    }
}

/// Run and judge; `keep` receives every tick record (e.g. for a CSV or a figure).
pub fn run_sim(run: &SimRun, mut keep: impl FnMut(&TickRecord)) -> Result<SimOutcome, LoopError> {
    let rt = Runtime::new_sim(
        &run.setup,
        run.controller_model.clone(),
        run.true_model.clone(),
        &run.cfg,
        run.opts.clone(),
        SafetyConfig::default(),
    )?;
    let n_agents = run.setup.agents.len();
    let n_coils = run.setup.system.coils.len();
    let steps = (run.duration_s / rt.period_s()).round() as usize;
    let mut judge = Judge {
        rt,
        keep: &mut keep,
        judge_from_s: run.judge_from_s,
        sum2: vec![[0.0f64; 4]; n_agents],
        maxa: vec![[0.0f64; 4]; n_agents],
        fell: vec![false; n_agents],
        peaks: Vec::with_capacity(steps),
        coil_max: vec![0.0f64; n_coils],
        saturated_ticks: 0,
        win: 0,
        peak_i2t: 0.0,
    };
    // the judge never halts: the run ends at the duration or when the coils are off
    let _ = crate::runtime::driver::lockstep(&mut judge, steps);
    let Judge {
        mut rt,
        sum2,
        maxa,
        fell,
        mut peaks,
        coil_max,
        saturated_ticks,
        win,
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
    let agents: Vec<AgentOutcome> = (0..n_agents)
        .map(|k| {
            let n = win.max(1) as f64;
            let rms = sum2[k].map(|s| (s / n).sqrt());
            let m = maxa[k];
            let deg2 = 2f64.to_radians();
            let deg10 = 10f64.to_radians();
            AgentOutcome {
                upright: win > 0
                    && !fell[k]
                    && m[2] < deg2
                    && m[3] < deg2
                    && m[0] < deg10
                    && m[1] < deg10,
                rms_rad: rms,
                max_rad: m,
            }
        })
        .collect();
    peaks.sort_by(|a, b| a.total_cmp(b));
    let p98 = percentile_sorted(&peaks, 0.98);
    Ok(SimOutcome {
        upright: !stopped_early && agents.iter().all(|a| a.upright),
        agents,
        p98_a: p98,
        max_a: peaks.last().copied().unwrap_or(0.0),
        coil_max_a: coil_max,
        saturated_ticks,
        stop,
        end_s,
        peak_i2t,
        safety_events: notable_safety_events(&rt.safety().events),
        trips,
    })
}

/// The `q` quantile of sorted values (nearest rank below), 0 for none.
pub fn percentile_sorted(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let i = ((v.len() as f64 * q) as usize).min(v.len() - 1);
    v[i]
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
