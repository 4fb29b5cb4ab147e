//! The safety monitor (ARCHITECTURE §7), the last stage of every tick before the coils:
//! (2) clamp to the system's limits and the script's tighter limits; (3) staleness: a
//! measurement older than its budget (default 2 periods) → hold the last command one
//! period, then a controlled ramp-down; (4) per-agent angle trip (default 25°) → that
//! agent is dropped from the allocation, the others continue; (5) coil I²t thermal model
//! (warn at 80 %, stop at 100 %), and the board's own temperature readings where it reports
//! them (warn 10 °C below each coil's and drive's limit, stop at it); (6) NaN/inf → safe state; (7) stop requests (script
//! error, panic, Ctrl-C, watchdog) → ramp-down, a second request → immediate zero.
//! Every event is recorded with its time. After construction `filter` does not allocate
//! (the event log has reserved capacity; events are rare).

use crate::magnetics::system::System;

/// Why a run is stopping.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    /// The experiment finished.
    Completed,
    /// A script error (message).
    ScriptError(String),
    /// A panic in the script thread.
    Panic(String),
    /// Ctrl-C.
    Interrupt,
    /// The real-time watchdog.
    Watchdog,
    /// Measurements too old.
    Stale,
    /// A non-finite number.
    NonFinite(String),
    /// A coil reached 100 % of its thermal budget.
    Thermal(usize),
    /// The board read a coil's (or its drive's) temperature at or above its limit.
    Overtemperature {
        coil: usize,
        drive: bool,
        temp_c: f64,
        limit_c: f64,
    },
    /// Every agent tripped.
    AllTripped,
    /// The hardware backend reported a fault or lost its link (message).
    Backend(String),
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Completed => write!(f, "completed"),
            StopReason::ScriptError(m) => write!(f, "script error: {m}"),
            StopReason::Panic(m) => write!(f, "panic: {m}"),
            StopReason::Interrupt => write!(f, "interrupted (Ctrl-C)"),
            StopReason::Watchdog => {
                write!(f, "watchdog: the real-time loop missed its deadline budget")
            }
            StopReason::Stale => {
                write!(f, "stale measurements: the motion capture stopped updating")
            }
            StopReason::NonFinite(w) => write!(f, "non-finite value in {w}"),
            StopReason::Thermal(c) => write!(f, "coil {c} reached 100 % of its I²t thermal budget"),
            StopReason::Overtemperature {
                coil,
                drive,
                temp_c,
                limit_c,
            } => write!(
                f,
                "{} at {temp_c:.1} °C (the board's reading) reached its limit of {limit_c:.1} °C",
                part_name(*coil, *drive)
            ),
            StopReason::AllTripped => {
                write!(f, "every agent tripped (angle limit or tracking lost)")
            }
            // the simulated rig's own fault says so itself
            StopReason::Backend(m) if m.starts_with("simulation fault") => write!(f, "{m}"),
            StopReason::Backend(m) => write!(f, "hardware: {m}"),
        }
    }
}

/// A safety event.
#[derive(Clone, Debug, PartialEq)]
pub enum SafetyEvent {
    /// A command was clamped to the limits (first occurrence per coil and run).
    Clamped {
        t_s: f64,
        coil: usize,
        requested_a: f64,
        limit_a: f64,
    },
    /// The measurement is older than the budget.
    Stale { t_s: f64, age_s: f64 },
    /// An agent exceeded its angle limit and was dropped.
    AngleTrip {
        t_s: f64,
        agent: usize,
        angle_rad: f64,
    },
    /// An agent's rigid bodies were not tracked for longer than the staleness budget; it
    /// was dropped like an angle trip.
    TrackingLost { t_s: f64, agent: usize, age_s: f64 },
    /// A coil passed 80 % of its thermal budget.
    ThermalWarning { t_s: f64, coil: usize, level: f64 },
    /// The board read a coil's (or its drive's) temperature within the warning margin of
    /// its limit (first occurrence per coil, part and run).
    TemperatureWarning {
        t_s: f64,
        coil: usize,
        drive: bool,
        temp_c: f64,
        limit_c: f64,
    },
    /// A stop began (ramp-down).
    Stop { t_s: f64, reason: StopReason },
    /// Second stop request: currents set to zero at once.
    ImmediateZero { t_s: f64 },
    /// The ramp-down reached zero; the coils are off.
    Off { t_s: f64 },
}

/// Safety settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SafetyConfig {
    /// Staleness budget in control periods.
    pub stale_budget_periods: f64,
    /// Angle trip (rad, on |α|, |β|, |φ|, |θ| as measured).
    pub angle_trip_rad: f64,
    /// Ramp-down duration (s).
    pub ramp_time_s: f64,
    /// Thermal warning level (fraction of the budget).
    pub thermal_warn: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            stale_budget_periods: 2.0,
            angle_trip_rad: 25f64.to_radians(),
            ramp_time_s: 0.25,
            thermal_warn: 0.8,
        }
    }
}

/// The monitor's state machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafetyState {
    /// Commands pass (clamped).
    Normal,
    /// Stale: the last command is held until this time.
    Holding { until_s: f64 },
    /// Ramping from the command at `t0_s` to zero over the ramp time.
    RampDown { t0_s: f64 },
    /// Coils at zero; the run is over.
    Off,
}

/// The safety monitor.
pub struct SafetyMonitor {
    cfg: SafetyConfig,
    period_s: f64,
    system_limits_a: Vec<f64>,
    limits_a: Vec<f64>,
    tau_s: Vec<f64>,
    i2_budget: Vec<f64>,
    thermal: Vec<f64>,
    warned: Vec<bool>,
    /// Per coil: the coil's and its drive's temperature limits (°C).
    temp_limits_c: Vec<[f64; 2]>,
    /// Per coil: the coil's and its drive's temperature warning given.
    temp_warned: Vec<[bool; 2]>,
    clamped_once: Vec<bool>,
    state: SafetyState,
    ramp_from: Vec<f64>,
    last_out: Vec<f64>,
    tripped: Vec<bool>,
    stop_reason: Option<StopReason>,
    /// Events in order.
    pub events: Vec<SafetyEvent>,
}

/// One tick of a coil's I²t thermal model: `θ' = (i² − θ)/τ` integrated exactly over
/// `period_s` with the current held, the level being `θ / i_cont²` (`i2_budget_a2` =
/// `i_cont²`). The safety monitor and `emns view` (which rebuilds every coil's level from
/// a recording's commanded currents) share it, so both give the same numbers.
pub fn i2t_step(level: f64, current_a: f64, period_s: f64, tau_s: f64, i2_budget_a2: f64) -> f64 {
    let a = (-period_s / tau_s).exp();
    let i2 = current_a * current_a;
    let th = i2 + (level * i2_budget_a2 - i2) * a;
    th / i2_budget_a2
}

impl SafetyMonitor {
    /// A monitor for a system and a number of agents.
    pub fn new(system: &System, n_agents: usize, cfg: SafetyConfig) -> SafetyMonitor {
        let n = system.coils.len();
        let lim = system.max_currents_a();
        SafetyMonitor {
            period_s: 1.0 / system.control_rate_hz,
            system_limits_a: lim.clone(),
            limits_a: lim,
            tau_s: system
                .coils
                .iter()
                .map(|c| c.thermal_time_constant_s)
                .collect(),
            i2_budget: system
                .coils
                .iter()
                .map(|c| c.continuous_current_a.powi(2))
                .collect(),
            thermal: vec![0.0; n],
            warned: vec![false; n],
            temp_limits_c: system
                .coils
                .iter()
                .map(|c| [c.temperature_limit_c(), c.drive_temperature_limit_c()])
                .collect(),
            temp_warned: vec![[false; 2]; n],
            clamped_once: vec![false; n],
            state: SafetyState::Normal,
            ramp_from: vec![0.0; n],
            last_out: vec![0.0; n],
            tripped: vec![false; n_agents],
            stop_reason: None,
            events: Vec::with_capacity(1024),
            cfg,
        }
    }

    /// Tighten the current limits (A, per coil); a looser value than the system's is an
    /// error naming the coil.
    pub fn tighten_limits(&mut self, limits_a: &[f64]) -> Result<(), String> {
        for (k, (&want, &sys)) in limits_a.iter().zip(&self.system_limits_a).enumerate() {
            if !(want.is_finite() && want >= 0.0) {
                return Err(format!(
                    "coil {k}: limit {want} A is not a non-negative current"
                ));
            }
            if want > sys {
                return Err(format!("coil {k}: limit {want} A is looser than the system's {sys} A — scripts may only tighten limits"));
            }
        }
        for (l, &w) in self.limits_a.iter_mut().zip(limits_a) {
            *l = l.min(w);
        }
        Ok(())
    }

    /// Current limits in force (A).
    pub fn limits_a(&self) -> &[f64] {
        &self.limits_a
    }

    /// Thermal levels (fraction of budget) per coil.
    pub fn thermal_levels(&self) -> &[f64] {
        &self.thermal
    }

    /// The state.
    pub fn state(&self) -> SafetyState {
        self.state
    }

    /// Why the run is stopping, if it is.
    pub fn stop_reason(&self) -> Option<&StopReason> {
        self.stop_reason.as_ref()
    }

    /// Agents that tripped.
    pub fn tripped(&self) -> &[bool] {
        &self.tripped
    }

    /// Request a stop: ramp-down; a second request while ramping → immediate zero.
    pub fn request_stop(&mut self, t_s: f64, reason: StopReason) {
        match self.state {
            SafetyState::RampDown { .. } => {
                self.state = SafetyState::Off;
                self.last_out.fill(0.0);
                self.events.push(SafetyEvent::ImmediateZero { t_s });
                self.events.push(SafetyEvent::Off { t_s });
            }
            SafetyState::Off => {}
            _ => {
                self.ramp_from.copy_from_slice(&self.last_out);
                self.state = SafetyState::RampDown { t0_s: t_s };
                self.events.push(SafetyEvent::Stop {
                    t_s,
                    reason: reason.clone(),
                });
                if self.stop_reason.is_none() {
                    self.stop_reason = Some(reason);
                }
            }
        }
    }

    /// Check a measurement: returns which agents may be allocated (`active`), and whether
    /// the measurement is fresh. Trips, staleness and NaN are handled here. `agent_stamps_s`
    /// is, per agent, when its bodies were last tracked (an agent untracked for longer than
    /// the budget is dropped, the others go on).
    pub fn check_measurement(
        &mut self,
        t_s: f64,
        stamp_s: f64,
        angles: &[[f64; 4]],
        agent_stamps_s: &[f64],
        active: &mut [bool],
    ) -> bool {
        if self.state == SafetyState::Off {
            active.fill(false);
            return false;
        }
        if angles.iter().flatten().any(|v| !v.is_finite()) || !stamp_s.is_finite() {
            self.request_stop(t_s, StopReason::NonFinite("the measurement".into()));
            active.fill(false);
            return false;
        }
        let budget_s = self.cfg.stale_budget_periods * self.period_s + 1e-9;
        for (k, a) in angles.iter().enumerate() {
            let agent_age = agent_stamps_s.get(k).map_or(0.0, |s| stamp_s - s);
            if !self.tripped[k] && agent_age > budget_s {
                self.tripped[k] = true;
                self.events.push(SafetyEvent::TrackingLost {
                    t_s,
                    agent: k,
                    age_s: agent_age,
                });
            }
            if !self.tripped[k] {
                if let Some(worst) = a
                    .iter()
                    .map(|v| v.abs())
                    .reduce(f64::max)
                    .filter(|&w| w > self.cfg.angle_trip_rad)
                {
                    self.tripped[k] = true;
                    self.events.push(SafetyEvent::AngleTrip {
                        t_s,
                        agent: k,
                        angle_rad: worst,
                    });
                }
            }
            active[k] = !self.tripped[k];
        }
        if !self.tripped.is_empty()
            && self.tripped.iter().all(|&t| t)
            && !matches!(self.state, SafetyState::RampDown { .. })
        {
            self.request_stop(t_s, StopReason::AllTripped);
        }
        let age = t_s - stamp_s;
        let fresh = age <= budget_s;
        if !fresh && self.state == SafetyState::Normal {
            self.events.push(SafetyEvent::Stale { t_s, age_s: age });
            self.state = SafetyState::Holding {
                until_s: t_s + self.period_s,
            };
        }
        fresh
    }

    /// The board's newest temperature readings (°C, per coil; NaN or missing where it reads
    /// none): a reading within the margin of its limit warns once, one at the limit ramps
    /// the run down (the first reason stands).
    pub fn check_temperatures(&mut self, t_s: f64, coil_c: &[f64], drive_c: &[f64]) {
        use crate::magnetics::system::TEMPERATURE_WARN_MARGIN_C;
        for (drive, temps) in [(false, coil_c), (true, drive_c)] {
            let part = usize::from(drive);
            for (coil, &temp_c) in temps.iter().enumerate().take(self.temp_limits_c.len()) {
                let limit_c = self.temp_limits_c[coil][part];
                if !temp_c.is_finite() || temp_c < limit_c - TEMPERATURE_WARN_MARGIN_C {
                    continue;
                }
                if !self.temp_warned[coil][part] {
                    self.temp_warned[coil][part] = true;
                    self.events.push(SafetyEvent::TemperatureWarning {
                        t_s,
                        coil,
                        drive,
                        temp_c,
                        limit_c,
                    });
                }
                if temp_c >= limit_c
                    && matches!(
                        self.state,
                        SafetyState::Normal | SafetyState::Holding { .. }
                    )
                {
                    self.request_stop(
                        t_s,
                        StopReason::Overtemperature {
                            coil,
                            drive,
                            temp_c,
                            limit_c,
                        },
                    );
                }
            }
        }
    }

    /// Turn the controller's command into what goes to the coils (`out`). `cmd` may be
    /// `None` when the controller produced nothing usable this tick.
    pub fn filter(&mut self, t_s: f64, cmd: Option<&[f64]>, out: &mut [f64]) {
        if let Some(c) = cmd {
            if c.iter().any(|v| !v.is_finite()) {
                self.request_stop(t_s, StopReason::NonFinite("the coil command".into()));
            }
        }
        match self.state {
            SafetyState::Normal => match cmd {
                Some(c) => {
                    for k in 0..out.len() {
                        let lim = self.limits_a[k];
                        let v = c[k].clamp(-lim, lim);
                        if v != c[k] && !self.clamped_once[k] {
                            self.clamped_once[k] = true;
                            self.events.push(SafetyEvent::Clamped {
                                t_s,
                                coil: k,
                                requested_a: c[k],
                                limit_a: lim,
                            });
                        }
                        out[k] = v;
                    }
                }
                None => out.copy_from_slice(&self.last_out),
            },
            SafetyState::Holding { until_s } => {
                out.copy_from_slice(&self.last_out);
                if t_s + 1e-12 >= until_s {
                    self.request_stop(t_s, StopReason::Stale);
                }
            }
            SafetyState::RampDown { t0_s } => {
                let s = (1.0 - (t_s - t0_s) / self.cfg.ramp_time_s).clamp(0.0, 1.0);
                for k in 0..out.len() {
                    out[k] = self.ramp_from[k] * s;
                }
                if s == 0.0 {
                    self.state = SafetyState::Off;
                    self.events.push(SafetyEvent::Off { t_s });
                }
            }
            SafetyState::Off => out.fill(0.0),
        }
        for k in 0..out.len() {
            self.thermal[k] = i2t_step(
                self.thermal[k],
                out[k],
                self.period_s,
                self.tau_s[k],
                self.i2_budget[k],
            );
            if self.thermal[k] >= self.cfg.thermal_warn && !self.warned[k] {
                self.warned[k] = true;
                self.events.push(SafetyEvent::ThermalWarning {
                    t_s,
                    coil: k,
                    level: self.thermal[k],
                });
            }
            if self.thermal[k] >= 1.0 && self.state == SafetyState::Normal {
                self.request_stop(t_s, StopReason::Thermal(k));
            }
        }
        self.last_out.copy_from_slice(out);
    }
}

impl SafetyEvent {
    /// When it happened (s).
    pub fn t_s(&self) -> f64 {
        match self {
            SafetyEvent::Clamped { t_s, .. }
            | SafetyEvent::Stale { t_s, .. }
            | SafetyEvent::AngleTrip { t_s, .. }
            | SafetyEvent::TrackingLost { t_s, .. }
            | SafetyEvent::ThermalWarning { t_s, .. }
            | SafetyEvent::TemperatureWarning { t_s, .. }
            | SafetyEvent::Stop { t_s, .. }
            | SafetyEvent::ImmediateZero { t_s }
            | SafetyEvent::Off { t_s } => *t_s,
        }
    }
}

/// "coil 3" or "coil 3's drive".
fn part_name(coil: usize, drive: bool) -> String {
    if drive {
        format!("coil {coil}'s drive")
    } else {
        format!("coil {coil}")
    }
}

/// One line per event of a whole run, in order. A pendulum that falls (angle trip, or its
/// rigid body lost) after the run's planned end began its ramp-down is the expected end of
/// a run, and reads so — not as a fault.
pub fn describe_run(events: &[SafetyEvent], agent: impl Fn(usize) -> String) -> Vec<String> {
    let mut planned_end = false;
    events
        .iter()
        .map(|e| {
            if let SafetyEvent::Stop { reason: StopReason::Completed, .. } = e {
                planned_end = true;
            }
            match e {
                SafetyEvent::AngleTrip { t_s, agent: k, angle_rad } if planned_end => format!(
                    "t = {t_s:.3} s: agent {} fell past {:.1}° after the planned ramp-down — the expected end of a run",
                    agent(*k),
                    angle_rad.to_degrees()
                ),
                SafetyEvent::TrackingLost { t_s, agent: k, .. } if planned_end => format!(
                    "t = {t_s:.3} s: agent {} left the tracked volume after the planned ramp-down — the expected end of a run",
                    agent(*k)
                ),
                _ => describe(e, &agent),
            }
        })
        .collect()
}

/// One line per safety event; `agent` names agent `k`.
pub fn describe(e: &SafetyEvent, agent: impl Fn(usize) -> String) -> String {
    match e {
        SafetyEvent::Clamped { t_s, coil, requested_a, limit_a } => format!("t = {t_s:.3} s: coil {coil} clamped: {requested_a:.3} A requested, limit {limit_a:.3} A"),
        SafetyEvent::Stale { t_s, age_s } => format!("t = {t_s:.3} s: measurement {:.1} ms old — holding the last command one period", 1e3 * age_s),
        SafetyEvent::AngleTrip { t_s, agent: k, angle_rad } => format!("t = {t_s:.3} s: agent {} tripped at {:.1}° — its currents are off", agent(*k), angle_rad.to_degrees()),
        SafetyEvent::TrackingLost { t_s, agent: k, age_s } => format!("t = {t_s:.3} s: agent {} not tracked for {:.1} ms (rigid body lost) — its currents are off", agent(*k), 1e3 * age_s),
        SafetyEvent::ThermalWarning { t_s, coil, level } => format!("t = {t_s:.3} s: coil {coil} at {:.0} % of its thermal budget", 100.0 * level),
        SafetyEvent::TemperatureWarning { t_s, coil, drive, temp_c, limit_c } => format!("t = {t_s:.3} s: {} at {temp_c:.1} °C (the board's reading), limit {limit_c:.1} °C", part_name(*coil, *drive)),
        SafetyEvent::Stop { t_s, reason } => format!("t = {t_s:.3} s: stopping ({reason}) — ramping the coils down"),
        SafetyEvent::ImmediateZero { t_s } => format!("t = {t_s:.3} s: second stop request — coils set to zero"),
        SafetyEvent::Off { t_s } => format!("t = {t_s:.3} s: coils at zero"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_boards_temperatures_warn_below_the_limit_and_stop_at_it() {
        let setup = crate::config::setup::find_setup("octomag-1x3d").expect("ships");
        let mut m = SafetyMonitor::new(&setup.system, 1, SafetyConfig::default());
        let n = setup.system.coils.len();
        let cool = vec![40.0; n];
        let mut hot = cool.clone();
        // unknown readings (NaN) and cool ones do nothing
        m.check_temperatures(0.1, &vec![f64::NAN; n], &cool);
        assert!(m.events.is_empty(), "{:?}", m.events);
        // the drive of coil 3 within 10 °C of its 70 °C: one warning, however often read
        hot[3] = 61.0;
        m.check_temperatures(0.2, &cool, &hot);
        m.check_temperatures(0.4, &cool, &hot);
        assert_eq!(m.events.len(), 1, "{:?}", m.events);
        assert_eq!(m.state(), SafetyState::Normal);
        let line = describe(&m.events[0], |k| k.to_string());
        assert!(
            line.contains("coil 3's drive at 61.0 °C") && line.contains("limit 70.0 °C"),
            "{line}"
        );
        // coil 5 at its 80 °C: the run ramps down, the reason names it
        let mut coils = cool.clone();
        coils[5] = 80.0;
        m.check_temperatures(0.6, &coils, &cool);
        assert!(matches!(m.state(), SafetyState::RampDown { .. }));
        let why = m.stop_reason().expect("a stop").to_string();
        assert_eq!(
            why,
            "coil 5 at 80.0 °C (the board's reading) reached its limit of 80.0 °C"
        );
    }

    #[test]
    fn a_fall_after_the_planned_end_reads_as_the_expected_end() {
        let name = |k: usize| ["left", "right"][k].to_string();
        let trip = |t_s: f64, k: usize| SafetyEvent::AngleTrip {
            t_s,
            agent: k,
            angle_rad: 0.45,
        };
        let events = vec![
            trip(3.0, 1),
            SafetyEvent::Stop {
                t_s: 10.0,
                reason: StopReason::Completed,
            },
            trip(10.2, 0),
            SafetyEvent::Off { t_s: 10.25 },
        ];
        let lines = describe_run(&events, name);
        assert!(
            lines[0].contains("agent right tripped at 25.8°"),
            "{}",
            lines[0]
        );
        assert!(
            lines[2].contains("agent left fell past 25.8° after the planned ramp-down")
                && lines[2].contains("expected end"),
            "{}",
            lines[2]
        );
        assert!(!lines[2].contains("tripped"), "{}", lines[2]);
        // a stop for another reason keeps a later trip a trip
        let events = vec![
            SafetyEvent::Stop {
                t_s: 1.0,
                reason: StopReason::Interrupt,
            },
            trip(1.1, 0),
        ];
        assert!(describe_run(&events, name)[1].contains("tripped"));
    }
}
