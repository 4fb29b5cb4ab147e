//! The predicted envelope of a scripted run (`emns check FILE --preflight`): per coil the
//! largest and p98 |commanded current| (what the amplifiers are told, after the safety
//! filter) and |actual current| (the simulated drivers' output: what heats the coils), the
//! limit, the peak I²t level, saturated ticks; the run's preflights, safety events and
//! trips, run time. "A limit is reached" when any coil is saturated or clamped at any tick,
//! its commanded or actual current reaches the limit, any I²t level reaches 100 %, any agent
//! trips, the run stops early, or a preflight of the run is infeasible.

use super::session::Session;
use crate::runtime::safety::{SafetyEvent, StopReason};
use std::fmt::Write as _;

/// One coil's envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct CoilEnvelope {
    /// max |commanded i| over the run (A).
    pub command_max_a: f64,
    /// p98 of |commanded i| over the run (A).
    pub command_p98_a: f64,
    /// max |actual i| (drivers' output) over the run (A).
    pub max_a: f64,
    /// p98 of |actual i| over the run (A).
    pub p98_a: f64,
    /// The operating limit (A).
    pub limit_a: f64,
    /// Peak I²t level (fraction of the budget).
    pub peak_thermal: f64,
    /// Ticks where this coil was saturated (allocation) .
    pub saturated_ticks: usize,
}

impl CoilEnvelope {
    /// Saturated at a tick, or its commanded or actual current at the limit.
    pub fn at_limit(&self) -> bool {
        self.saturated_ticks > 0
            || self.command_max_a >= self.limit_a - 1e-9
            || self.max_a >= self.limit_a - 1e-9
    }
}

/// (p98, max) of |x| over a run (0 for none).
fn p98_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut v: Vec<f64> = v.map(f64::abs).collect();
    v.sort_by(f64::total_cmp);
    (
        crate::runtime::peaks::percentile_sorted(&v, 0.98),
        v.last().copied().unwrap_or(0.0),
    )
}

/// The whole envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// Per coil.
    pub coils: Vec<CoilEnvelope>,
    /// Run time (s).
    pub run_time_s: f64,
    /// Ticks.
    pub ticks: usize,
    /// Safety events, described.
    pub safety: Vec<String>,
    /// Agents that tripped their angle limit.
    pub trips: Vec<String>,
    /// The run stopped before the script ended (reason).
    pub early_stop: Option<String>,
    /// Preflights of the run: (feasible, first line of the verdict or the total line).
    pub preflights: Vec<(bool, String)>,
}

impl Envelope {
    /// From a finished lockstep session that kept its rows.
    pub fn from_session(g: &Session) -> Envelope {
        let rows = g.rows.as_deref().unwrap_or(&[]);
        let limits = g.setup.system.max_currents_a();
        let coils = (0..limits.len())
            .map(|c| {
                let (command_p98_a, command_max_a) = p98_max(rows.iter().map(|r| r.cmd_a[c]));
                let (p98_a, max_a) = p98_max(rows.iter().map(|r| r.meas_a[c]));
                CoilEnvelope {
                    command_max_a,
                    command_p98_a,
                    max_a,
                    p98_a,
                    limit_a: limits[c],
                    peak_thermal: g.peak_thermal.get(c).copied().unwrap_or(0.0),
                    saturated_ticks: rows.iter().filter(|r| r.saturated[c]).count(),
                }
            })
            .collect();
        let name = |k: usize| {
            g.setup
                .agents
                .get(k)
                .map(|a| a.name.clone())
                .unwrap_or_else(|| k.to_string())
        };
        let mut trips = Vec::new();
        let mut safety = Vec::new();
        for e in &g.rt.safety().events {
            if let SafetyEvent::AngleTrip { agent, .. } = e {
                trips.push(name(*agent));
            }
            safety.push(crate::runtime::safety::describe(e, name));
        }
        let early_stop = match g.rt.safety().stop_reason() {
            None | Some(StopReason::Completed) => None,
            Some(r) => Some(r.to_string()),
        };
        let preflights = g
            .preflights
            .iter()
            .map(|p| {
                let text = p
                    .verdict()
                    .unwrap_or_else(|| p.lines().last().cloned().unwrap_or_default());
                (p.feasible(), text)
            })
            .collect();
        Envelope {
            coils,
            run_time_s: g.rt.time_s(),
            ticks: rows.len(),
            safety,
            trips,
            early_stop,
            preflights,
        }
    }

    /// Largest actual coil current of the run (drivers' output; A).
    pub fn peak_a(&self) -> f64 {
        self.coils.iter().map(|c| c.max_a).fold(0.0, f64::max)
    }

    /// Largest commanded coil current of the run (A).
    pub fn peak_command_a(&self) -> f64 {
        self.coils
            .iter()
            .map(|c| c.command_max_a)
            .fold(0.0, f64::max)
    }

    /// Whether any limit is reached (see the module header).
    pub fn limit_reached(&self) -> bool {
        self.coils
            .iter()
            .any(|c| c.at_limit() || c.peak_thermal >= 1.0)
            || !self.trips.is_empty()
            || self.early_stop.is_some()
            || self.preflights.iter().any(|p| !p.0)
            || self.safety.iter().any(|s| s.contains("clamped"))
    }

    /// The report.
    pub fn report(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "predicted envelope: run time {:.2} s ({} ticks)",
            self.run_time_s, self.ticks
        );
        let _ = writeln!(s, "      commanded (A)       actual (A)");
        let _ = writeln!(
            s,
            "coil  max |i|  p98 |i|    max |i|  p98 |i|   limit (A)  peak I²t  saturated ticks"
        );
        for (k, c) in self.coils.iter().enumerate() {
            let _ = writeln!(
                s,
                "{k:>4}  {:>7.3}  {:>7.3}    {:>7.3}  {:>7.3}   {:>9.2}  {:>7.1} %  {:>15}{}",
                c.command_max_a,
                c.command_p98_a,
                c.max_a,
                c.p98_a,
                c.limit_a,
                100.0 * c.peak_thermal,
                c.saturated_ticks,
                if c.at_limit() {
                    "  ← at the limit"
                } else {
                    ""
                }
            );
        }
        let _ = writeln!(
            s,
            "largest: commanded {:.3} A, actual {:.3} A (commanded: what the amplifiers are told; actual: the simulated drivers' output, which lags it)",
            self.peak_command_a(),
            self.peak_a()
        );
        let _ = writeln!(s, "preflights: {}", self.preflights.len());
        for (ok, text) in &self.preflights {
            let _ = writeln!(s, "  {} {text}", if *ok { "ok  " } else { "FAIL" });
        }
        let _ = writeln!(
            s,
            "trips: {}",
            if self.trips.is_empty() {
                "none".to_string()
            } else {
                self.trips.join(", ")
            }
        );
        if let Some(r) = &self.early_stop {
            let _ = writeln!(s, "stopped early: {r}");
        }
        let _ = writeln!(s, "safety events: {}", self.safety.len());
        for e in &self.safety {
            let _ = writeln!(s, "  {e}");
        }
        let _ = writeln!(
            s,
            "verdict: {}",
            if self.limit_reached() {
                "a limit would be reached (exit 1)"
            } else {
                "no limit would be reached (exit 0)"
            }
        );
        s
    }
}
