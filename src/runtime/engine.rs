//! The runtime: the one tick of ARCHITECTURE §3, on any backend.
//!
//! `Measurement ← Backend` → safety check (NaN, staleness, angle trips) → controller
//! (LQRI + allocation for the active agents) → safety filter (limits, hold, ramp-down,
//! thermal) → `Backend.write`. Every path out of a run ends with the coils at zero:
//! [`Runtime::shutdown`] requests a stop and ticks the ramp-down to the end. `tick` does
//! not allocate.
//!
//! The runtime's state is private: callers read it through [`Runtime::controller`],
//! [`Runtime::safety`] and [`Runtime::last_error`], and change it only by
//! [`Runtime::apply`]ing a [`Command`] between ticks.

use super::backend::{Backend, Measurement, SimBackend};
use super::command::{Command, CommandError};
use super::controller::{Controller, LoopConfig, LoopError};
use super::safety::{SafetyConfig, SafetyMonitor, SafetyState, StopReason};
use super::sample::{EventKind, RecordSink, RunEvent, SafetyLevel, TickSample};
use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::sim::rig::{Rig, SimOptions};

/// What the last tick left the run in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickStatus {
    /// Controlling.
    Running,
    /// Holding or ramping down.
    Stopping,
    /// Coils at zero; the run is over.
    Off,
}

/// The runtime of one run.
pub struct Runtime {
    backend: Box<dyn Backend>,
    controller: Controller,
    safety: SafetyMonitor,
    meas: Measurement,
    active: Vec<bool>,
    out: Vec<f64>,
    last_error: Option<String>,
    sink: Option<Box<dyn RecordSink>>,
    sample: TickSample,
    tick_index: u64,
    safety_events_sent: usize,
    /// The board's temperature readings checked so far ([`super::backend::Temperatures`]).
    temperature_readings: u64,
    agent_names: Vec<String>,
    /// (measured period, wake-up lateness, previous tick overran) for the next sample.
    loop_timing: (f64, f64, bool),
    /// The live view's board (`--tui`), published after each tick.
    telemetry: Option<super::telemetry::TelemetryWriter>,
}

impl Runtime {
    /// A runtime over a backend.
    pub fn new(
        setup: &Setup,
        backend: Box<dyn Backend>,
        mut controller: Controller,
        safety: SafetyConfig,
    ) -> Runtime {
        controller.set_backend_command_delay(backend.command_delay_s());
        let na = setup.agents.len();
        let n = setup.system.coils.len();
        Runtime {
            backend,
            controller,
            safety: SafetyMonitor::new(&setup.system, na, safety),
            meas: Measurement::new(na),
            active: vec![true; na],
            out: vec![0.0; n],
            last_error: None,
            sink: None,
            sample: TickSample::default(),
            telemetry: None,
            tick_index: 0,
            safety_events_sent: 0,
            temperature_readings: 0,
            agent_names: setup.agents.iter().map(|a| a.name.clone()).collect(),
            loop_timing: (1.0 / setup.system.control_rate_hz, 0.0, false),
        }
    }

    /// A runtime on the simulated rig (lockstep).
    pub fn new_sim(
        setup: &Setup,
        controller_model: FieldModel,
        true_model: FieldModel,
        cfg: &LoopConfig,
        opts: SimOptions,
        safety: SafetyConfig,
    ) -> Result<Runtime, LoopError> {
        let controller = Controller::new(setup, controller_model, cfg)?;
        let rig = Rig::new(setup, true_model, opts);
        let backend = SimBackend::new(rig, setup.system.coils.len());
        Ok(Runtime::new(setup, Box::new(backend), controller, safety))
    }

    /// Control period (s).
    pub fn period_s(&self) -> f64 {
        self.backend.period_s()
    }

    /// Backend time (s).
    pub fn time_s(&self) -> f64 {
        self.backend.time_s()
    }

    /// The backend.
    pub fn backend(&mut self) -> &mut dyn Backend {
        self.backend.as_mut()
    }

    /// The simulated rig, when the backend is the simulator.
    pub fn sim_rig(&mut self) -> Option<&mut Rig> {
        self.backend.sim().map(|s| &mut s.rig)
    }

    /// The last tick: everything it measured, computed and commanded (what a recording,
    /// the live view, a CSV and a run's statistics read).
    pub fn sample(&self) -> &TickSample {
        &self.sample
    }

    /// The last command sent to the coils (A).
    pub fn last_command(&self) -> &[f64] {
        self.backend.last_command()
    }

    /// The controller in force (read only; change it with [`Runtime::apply`]).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The safety monitor: its state, events, stop reason, limits and thermal levels.
    pub fn safety(&self) -> &SafetyMonitor {
        &self.safety
    }

    /// The last error of the controller or backend (message), if any.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// Apply one command between ticks — the only way to change a running loop. A refused
    /// command changes nothing.
    pub fn apply(&mut self, cmd: Command) -> Result<(), CommandError> {
        let n_agents = self.controller.controllers.len();
        let agent_ok = |agent: usize| {
            if agent < n_agents {
                Ok(agent)
            } else {
                Err(CommandError::NoAgent { agent, n_agents })
            }
        };
        match cmd {
            Command::Setpoint { agent, target_rad } => {
                self.controller.setpoints[agent_ok(agent)?] = target_rad;
            }
            Command::FeedForward { agent, u } => {
                let c = &mut self.controller.controllers[agent_ok(agent)?];
                for (what, v, p) in [
                    ("alpha feed-forward", u[0], &mut c.alpha),
                    ("beta feed-forward", u[1], &mut c.beta),
                ] {
                    if !v.is_finite() {
                        return Err(CommandError::NotFinite { what, value: v });
                    }
                    // as large as the integrator may ever make its own contribution
                    let bound = p.integrator_limit;
                    if v.abs() > bound {
                        return Err(CommandError::Refused(format!(
                            "{what} = {v:e} is beyond the anti-windup bound ±{bound:e} (units of the controller output: N·m in torque control, rad in field alignment)"
                        )));
                    }
                }
                c.alpha.feedforward = u[0];
                c.beta.feedforward = u[1];
            }
            Command::IntegratorMode { agent, mode } => {
                self.controller.controllers[agent_ok(agent)?].set_integrator_mode(mode);
            }
            Command::IntegratorReset { agent } => {
                let c = &mut self.controller.controllers[agent_ok(agent)?];
                c.alpha.reset_integrator();
                c.beta.reset_integrator();
            }
            Command::IntegratorSet { agent, value } => {
                let c = &mut self.controller.controllers[agent_ok(agent)?];
                for (plane, v, lim) in [
                    ("alpha", value[0], c.alpha.integrator_limit),
                    ("beta", value[1], c.beta.integrator_limit),
                ] {
                    if v.is_nan() || v.abs() > lim {
                        return Err(CommandError::Refused(format!(
                            "{plane} = {v:e} is beyond the anti-windup bound ±{lim:e} (units of the controller output: N·m in torque control, rad in field alignment)"
                        )));
                    }
                }
                c.alpha.set_integrator_value(value[0]);
                c.beta.set_integrator_value(value[1]);
            }
            Command::GravityOffset { agent, offset_rad } => {
                for (what, v) in [
                    ("alpha offset", offset_rad[0]),
                    ("beta offset", offset_rad[1]),
                ] {
                    if !v.is_finite() {
                        return Err(CommandError::NotFinite { what, value: v });
                    }
                }
                let c = &mut self.controller.controllers[agent_ok(agent)?];
                c.alpha.offset_rad = offset_rad[0];
                c.beta.offset_rad = offset_rad[1];
                c.alpha.reset_estimator();
                c.beta.reset_estimator();
            }
            Command::Release { agent } => {
                let k = agent_ok(agent)?;
                self.backend.release(k);
                let name = self.agent_names[k].clone();
                self.emit(EventKind::Release, name);
                self.controller.controllers[k].alpha.reset_estimator();
                self.controller.controllers[k].beta.reset_estimator();
            }
            Command::InstallController {
                controller,
                keep_integrators,
            } => {
                let mut c = *controller;
                c.set_backend_command_delay(self.backend.command_delay_s());
                let same_units = c.paradigm() == self.controller.paradigm();
                for (new, old) in c.controllers.iter_mut().zip(&self.controller.controllers) {
                    if same_units {
                        new.alpha.continue_from(&old.alpha);
                        new.beta.continue_from(&old.beta);
                    }
                    if keep_integrators {
                        new.alpha.set_integrator_value(old.alpha.integrator_value());
                        new.beta.set_integrator_value(old.beta.integrator_value());
                        new.set_integrator_mode(old.alpha.mode);
                    }
                    new.alpha.offset_rad = old.alpha.offset_rad;
                    new.beta.offset_rad = old.beta.offset_rad;
                }
                c.setpoints.clone_from(&self.controller.setpoints);
                c.set_limits(self.safety.limits_a());
                self.controller = c;
            }
            Command::TightenLimits { limits_a } => {
                self.safety
                    .tighten_limits(&limits_a)
                    .map_err(CommandError::Refused)?;
                self.controller.set_limits(self.safety.limits_a());
            }
            Command::ShadowStrategy { name } => {
                self.controller
                    .set_shadow(name.as_deref())
                    .map_err(|e| CommandError::Refused(e.to_string()))?;
            }
            Command::Stop { reason } => self.request_stop(reason),
        }
        Ok(())
    }

    /// The latest measurement.
    pub fn measurement(&self) -> &Measurement {
        &self.meas
    }

    /// Request a stop (ramp-down; a second request zeroes at once).
    pub fn request_stop(&mut self, reason: StopReason) {
        let t = self.backend.time_s();
        self.safety.request_stop(t, reason);
    }

    /// Attach a recorder: every following tick (including the stop ramp) and event goes
    /// to it.
    pub fn set_sink(&mut self, sink: Box<dyn RecordSink>) {
        self.sink = Some(sink);
    }

    /// Detach the recorder (to finish it).
    pub fn take_sink(&mut self) -> Option<Box<dyn RecordSink>> {
        self.sink.take()
    }

    /// A recorder is attached.
    pub fn is_recording(&self) -> bool {
        self.sink.is_some()
    }

    /// Timing of the real-time loop for the next tick's sample (period and lateness in s).
    pub fn note_loop_timing(&mut self, period_s: f64, jitter_s: f64, prev_overrun: bool) {
        self.loop_timing = (period_s, jitter_s, prev_overrun);
    }

    /// Publish every tick and event to the live view's board as well.
    pub fn set_telemetry(&mut self, board: std::sync::Arc<super::telemetry::Telemetry>) {
        self.telemetry = Some(super::telemetry::TelemetryWriter::new(board));
    }

    /// Someone takes the run's events (a recording or the live view).
    pub fn wants_events(&self) -> bool {
        self.sink.is_some() || self.telemetry.is_some()
    }

    /// Send an event to the recorder and the live view (if any).
    pub fn emit(&mut self, kind: EventKind, text: String) {
        let e = RunEvent {
            t_s: self.backend.time_s(),
            kind,
            text,
        };
        if let Some(t) = &self.telemetry {
            t.board.event(e.clone());
        }
        if let Some(sink) = &mut self.sink {
            sink.event(e);
        }
    }

    /// Fill the preallocated sample from this tick (before the backend advances).
    fn fill_sample(&mut self, t: f64, controlling: bool) {
        let s = &mut self.sample;
        s.tick = self.tick_index;
        s.t_s = t;
        s.n_agents = self.active.len().min(s.agents.len());
        s.n_coils = self.out.len().min(s.cmd_a.len());
        let sim = self.backend.sim();
        for k in 0..s.n_agents {
            let a = &mut s.agents[k];
            a.meas_rad = self.meas.angles_rad[k];
            // the simulated rig knows the truth; on hardware it is the measurement
            a.true_rad = sim.as_ref().map_or(a.meas_rad, |b| b.rig.true_angles(k));
            a.released = self.meas.released[k];
            a.active = self.active[k];
        }
        self.controller.fill_sample(s);
        let flags = self.controller.allocation().saturation_flags();
        let measured = self.backend.measured_currents_a();
        s.currents_measured = self.backend.currents_measured();
        for c in 0..s.n_coils {
            s.cmd_a[c] = self.out[c];
            s.meas_a[c] = measured[c];
            s.saturated[c] = controlling && flags.get(c).copied().unwrap_or(false);
        }
        s.controlling = controlling;
        s.norm2_a = if controlling {
            self.controller.allocation().norm2_a
        } else {
            f64::NAN
        };
        s.shadow_norm2_a = if controlling {
            self.controller.shadow_norm2_a()
        } else {
            f64::NAN
        };
    }

    /// A new temperature reading of the board: the safety monitor checks it, the samples
    /// carry it until the next.
    fn check_temperatures(&mut self, t: f64) {
        let Some(temps) = self.backend.temperatures() else {
            return;
        };
        if temps.readings == self.temperature_readings {
            return;
        }
        self.temperature_readings = temps.readings;
        self.safety
            .check_temperatures(t, &temps.coil_c, &temps.drive_c);
        let s = &mut self.sample;
        for (out, src) in [
            (&mut s.coil_temp_c, &temps.coil_c),
            (&mut s.drive_temp_c, &temps.drive_c),
        ] {
            out.fill(f64::NAN);
            for (o, v) in out.iter_mut().zip(src) {
                *o = *v;
            }
        }
    }

    /// What the sample learns after the command went out: the safety state (a failed write
    /// stops the run), the thermal level, the loop timing and the backend's latency.
    fn finish_sample(&mut self) {
        let s = &mut self.sample;
        s.safety_state = match self.safety.state() {
            SafetyState::Normal => SafetyLevel::Normal,
            SafetyState::Holding { .. } => SafetyLevel::Holding,
            SafetyState::RampDown { .. } => SafetyLevel::RampDown,
            SafetyState::Off => SafetyLevel::Off,
        };
        s.thermal_max = self
            .safety
            .thermal_levels()
            .iter()
            .fold(0.0, |m: f64, v| m.max(*v));
        (s.period_s, s.jitter_s, s.overrun) = self.loop_timing;
        s.latency_s = self.backend.latency_s();
    }

    /// Hand the sample to the sink and the live view; safety events since the last tick
    /// follow as events (they allocate, but only when they happen).
    fn push_sample(&mut self) {
        if self.sink.is_none() && self.telemetry.is_none() {
            return;
        }
        let s = &self.sample;
        if let Some(sink) = &mut self.sink {
            sink.tick(s);
        }
        if let Some(t) = &mut self.telemetry {
            t.publish(s, self.safety.thermal_levels());
        }
        while self.safety_events_sent < self.safety.events.len() {
            let e = &self.safety.events[self.safety_events_sent];
            let names = &self.agent_names;
            let text = super::safety::describe(e, |k| {
                names.get(k).cloned().unwrap_or_else(|| k.to_string())
            });
            let e = RunEvent {
                t_s: e.t_s(),
                kind: EventKind::Safety,
                text,
            };
            if let Some(t) = &self.telemetry {
                t.board.event(e.clone());
            }
            if let Some(sink) = &mut self.sink {
                sink.event(e);
            }
            self.safety_events_sent += 1;
        }
    }

    /// A backend error stops the run once (ramp-down); while the stop is in progress a
    /// persisting error does not turn the ramp into an immediate zero.
    fn backend_failed(&mut self, t: f64, e: &super::backend::BackendError) {
        if matches!(
            self.safety.state(),
            SafetyState::Normal | SafetyState::Holding { .. }
        ) {
            self.last_error = Some(e.to_string());
            self.safety
                .request_stop(t, StopReason::Backend(e.to_string()));
        }
    }

    /// One control period.
    pub fn tick(&mut self) -> TickStatus {
        let t = self.backend.time_s();
        if let Err(e) = self.backend.read(&mut self.meas) {
            self.backend_failed(t, &e);
        }
        self.check_temperatures(t);
        let fresh = self.safety.check_measurement(
            t,
            self.meas.stamp_s,
            &self.meas.angles_rad,
            &self.meas.agent_stamp_s,
            &mut self.active,
        );
        let controlling = fresh && self.safety.state() == SafetyState::Normal;
        let cmd = if controlling {
            match self.controller.control_step(t, &self.meas, &self.active) {
                Ok(c) => Some(c),
                Err(e) => {
                    self.last_error = Some(e.to_string());
                    self.safety
                        .request_stop(t, StopReason::NonFinite(format!("the allocation ({e})")));
                    None
                }
            }
        } else {
            // the command held (or ramped): the predictors' histories go on
            self.controller.hold_step();
            None
        };
        self.safety.filter(t, cmd, &mut self.out);
        // the sample before the backend advances
        self.fill_sample(t, controlling);
        if let Err(e) = self.backend.write(&self.out) {
            self.backend_failed(t, &e);
        }
        self.finish_sample();
        self.push_sample();
        self.tick_index += 1;
        match self.safety.state() {
            SafetyState::Normal => TickStatus::Running,
            SafetyState::Off => {
                // nobody may tick again: the backend keeps its link alive on its own
                self.backend.idle();
                TickStatus::Off
            }
            _ => TickStatus::Stopping,
        }
    }

    /// End the run: request a stop for `reason` (unless one is in progress) and tick until
    /// the coils are at zero. Returns the number of ticks it took.
    ///
    /// On a wall clock (hardware backends) the ramp takes its time in seconds, so the ticks are paced at the control period (unpaced, a fast
    /// backend ran out of ticks mid-ramp and left a residue on the coils); should the ramp
    /// still not end within 10 s, a second stop request sets the coils to zero at once.
    pub fn shutdown(&mut self, reason: StopReason) -> usize {
        if self.safety.state() == SafetyState::Normal
            || matches!(self.safety.state(), SafetyState::Holding { .. })
        {
            self.request_stop(reason.clone());
        }
        // the simulated rig's (and a replay's) clock advances one period per tick, also
        // under --realtime where the runner paces it; the hardware backends' is the wall clock
        let lockstep = self.backend.clock() == super::backend::Clock::Stepped;
        let period = std::time::Duration::from_secs_f64(self.backend.period_s());
        let cap = if lockstep {
            100_000
        } else {
            (10.0 / self.backend.period_s()) as usize
        };
        let mut n = 0;
        while self.tick() != TickStatus::Off {
            n += 1;
            if n >= cap {
                self.request_stop(reason);
                while self.tick() != TickStatus::Off && n < cap + 10 {
                    n += 1;
                }
                break;
            }
            if !lockstep {
                std::thread::sleep(period);
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::lqri::IntegratorMode;
    use crate::runtime::controller::RunParadigm;

    fn runtime() -> (Setup, Runtime) {
        let setup = crate::config::setup::find_setup("octomag-2x3d").expect("ships");
        let model = setup.system.field.clone();
        let cfg = LoopConfig::new(RunParadigm::Torque, setup.agents.len());
        let rt = Runtime::new_sim(
            &setup,
            model.clone(),
            model,
            &cfg,
            SimOptions::default(),
            SafetyConfig::default(),
        )
        .expect("designs");
        (setup, rt)
    }

    #[test]
    fn commands_change_the_loop_and_refused_ones_change_nothing() {
        let (setup, mut rt) = runtime();
        rt.apply(Command::Setpoint {
            agent: 1,
            target_rad: [0.01, -0.02, 0.0, 0.0],
        })
        .expect("setpoint");
        assert_eq!(rt.controller().setpoints[1], [0.01, -0.02, 0.0, 0.0]);
        // an agent that does not exist, and a value beyond the anti-windup bound
        let e = rt
            .apply(Command::Setpoint {
                agent: 2,
                target_rad: [0.0; 4],
            })
            .expect_err("two agents");
        assert_eq!(
            e,
            CommandError::NoAgent {
                agent: 2,
                n_agents: 2
            }
        );
        let lim = rt.controller().controllers[0].alpha.integrator_limit;
        let e = rt
            .apply(Command::IntegratorSet {
                agent: 0,
                value: [0.5 * lim, 2.0 * lim],
            })
            .expect_err("beyond the bound");
        assert!(e.to_string().contains("anti-windup"), "{e}");
        assert_eq!(rt.controller().controllers[0].alpha.integrator_value(), 0.0);
        rt.apply(Command::IntegratorSet {
            agent: 0,
            value: [0.5 * lim, -0.25 * lim],
        })
        .expect("within the bound");
        rt.apply(Command::IntegratorMode {
            agent: 0,
            mode: IntegratorMode::Held,
        })
        .expect("mode");
        rt.apply(Command::GravityOffset {
            agent: 0,
            offset_rad: [0.001, -0.002],
        })
        .expect("offset");
        assert!(rt
            .apply(Command::GravityOffset {
                agent: 0,
                offset_rad: [f64::NAN, 0.0],
            })
            .is_err());
        assert_eq!(rt.controller().controllers[0].alpha.offset_rad, 0.001);
        // a new controller of the same paradigm keeps integrators, offsets and setpoints
        let cfg = LoopConfig::new(RunParadigm::Torque, setup.agents.len());
        let c = Controller::new(&setup, setup.system.field.clone(), &cfg).expect("designs");
        rt.apply(Command::InstallController {
            controller: Box::new(c),
            keep_integrators: true,
        })
        .expect("install");
        let a = &rt.controller().controllers[0];
        assert_eq!(a.alpha.integrator_value(), 0.5 * lim);
        assert_eq!(a.beta.integrator_value(), -0.25 * lim);
        assert_eq!(a.alpha.mode, IntegratorMode::Held);
        assert_eq!(a.beta.offset_rad, -0.002);
        assert_eq!(rt.controller().setpoints[1], [0.01, -0.02, 0.0, 0.0]);
        // limits: tighter is taken (and reaches the allocation), looser is refused
        assert!(rt
            .apply(Command::TightenLimits {
                limits_a: vec![99.0; 8]
            })
            .is_err());
        rt.apply(Command::TightenLimits {
            limits_a: vec![2.0; 8],
        })
        .expect("tighter");
        assert_eq!(rt.controller().limits(), &[2.0; 8]);
        assert!(rt
            .apply(Command::ShadowStrategy {
                name: Some("no_such_strategy".into())
            })
            .is_err());
        rt.apply(Command::Stop {
            reason: StopReason::Completed,
        })
        .expect("stop");
        assert_eq!(rt.tick(), TickStatus::Stopping);
    }
}
