//! The script's requests to its session (ARCHITECTURE §4): every host call that reads or
//! changes the running loop is one typed [`Request`], served between ticks by
//! [`Session::serve`] — on the script thread in lockstep, on the runtime thread in real
//! time — and answered with one [`Reply`]. Nothing else crosses the threads: no closure runs
//! on the runtime thread.
//!
//! Invariants: serving a request never blocks and never calls Rhai; a refused request
//! changes nothing and answers [`Reply::Refused`] with the message the user sees (the host
//! function prefixes its own name); the heavy work (controller design, the preflight's
//! allocations) is done by the caller off the runtime thread, so a request carries only the
//! finished result.

pub use super::session::PreflightInputs;
use super::session::Session;
use super::trajectory::Trajectory;
use crate::magnetics::FieldModel;
use crate::runtime::command::Command;
use crate::runtime::controller::{Controller, LoopConfig};
use crate::runtime::preflight::Preflight;
use crate::runtime::safety::{SafetyState, StopReason};
use crate::runtime::sample::EventKind;
use crate::sim::rig::{PivotMove, Push};

/// A change to the simulated rig (refused on any other backend).
pub enum SimChange {
    /// A body-frame torque on `agent` from now for `duration_s`.
    Push {
        /// Agent index.
        agent: usize,
        /// Torque about the body x and y axes (N·m).
        torque_body_nm: [f64; 2],
        /// Duration (s).
        duration_s: f64,
    },
    /// Move `agent`'s pivot to `target_m` at `speed_m_s`, from now.
    MovePivot {
        /// Agent index.
        agent: usize,
        /// Target pivot position (m, world frame).
        target_m: [f64; 3],
        /// Speed (m/s).
        speed_m_s: f64,
    },
    /// Tilt of the motion-capture frame (about y, about x; rad).
    TiltMocap([f64; 2]),
    /// Angle noise σ of the motion capture (rad).
    Noise(f64),
    /// The simulated hand takes `agent` back.
    Hold(usize),
}

/// What the script reads from the running loop.
pub enum Read {
    /// Run time, period and maximum duration; `at` (`file:line` of a blocking call) is
    /// shown by the live view.
    Clock {
        /// Where the script waits, if it does.
        at: Option<String>,
    },
    /// The measured angles `[α, β, φ, θ]` (rad) of an agent.
    Angles(usize),
    /// The gravity-offset correction (α plane, β plane; rad) of an agent.
    GravityOffset(usize),
    /// The integrator values (α plane, β plane) of an agent.
    Integrator(usize),
    /// Whether an agent's integrators are enabled.
    IntegratorEnabled(usize),
    /// An agent's statistics over the last `window_s`.
    Stats {
        /// Agent index.
        agent: usize,
        /// Window (s).
        window_s: f64,
    },
    /// The controller model and the loop configuration in force (for a design).
    Design,
    /// The agents' poses and the current limits (for a preflight).
    PreflightInputs,
    /// The simulated rig's true angles of an agent.
    TrueAngles(usize),
    /// An agent's periodic schedule: its last trial, versions, ticks left.
    Trials(usize),
    /// What the learning control's model needs of an agent's loop now.
    LoopState(usize),
    /// The simulated rig's pivot position of an agent (m).
    Pivot(usize),
}

/// One request.
pub enum Request {
    /// A runtime command (setpoint, integrators, release, limits, shadow strategy, …).
    Apply(Command),
    /// A fixed setpoint `(α, β)` (rad) for an agent; cancels its schedule.
    Setpoint {
        /// Agent index.
        agent: usize,
        /// Target (α, β) (rad).
        target_rad: [f64; 2],
    },
    /// Let an agent follow a schedule from now on.
    Track {
        /// Agent index.
        agent: usize,
        /// The schedule.
        trajectory: Trajectory,
    },
    /// Let an agent follow a schedule repeated every `ticks` ticks with a learned
    /// feed-forward, its trials kept (`emns/ilc`).
    TrackPeriodic {
        /// Agent index.
        agent: usize,
        /// The schedule.
        trajectory: Trajectory,
        /// Ticks per period.
        ticks: usize,
    },
    /// A feed-forward table for an agent's periodic schedule, in force from its next
    /// period's start, its trials counted after `settle_periods`; answered with its version.
    FeedForward {
        /// Agent index.
        agent: usize,
        /// Per tick of the period `(α plane, β plane)` (units of u).
        table: Vec<[f64; 2]>,
        /// Periods run with it before its trials count.
        settle_periods: usize,
    },
    /// Record a preflight computed by the caller; an infeasible one is refused off the
    /// simulated rig unless forced, else answered with its warning.
    Preflight(Box<Preflight>),
    /// Record the preflight, then (unless refused) install the controller designed for `cfg`.
    Control {
        /// The preflight of the new configuration.
        preflight: Box<Preflight>,
        /// The controller, designed by the caller.
        controller: Box<Controller>,
        /// Its loop configuration.
        cfg: Box<LoopConfig>,
    },
    /// Tighten the current limits (A per coil) and tell the live view.
    TightenLimits(Vec<f64>),
    /// An event for the recording and the live view (a log line, a mark, a parameter, an
    /// expectation), stamped with the runtime's clock.
    Emit(EventKind, String),
    /// A change to the simulated rig.
    Sim(SimChange),
    /// A read.
    Read(Read),
    /// Run ticks for `duration_s` (lockstep only; in real time time passes by itself).
    RunFor(f64),
    /// Ask the loop to stop (ramp down) if it is still in normal operation.
    StopIfRunning(StopReason),
    /// Stop and tick the ramp-down to the end (coils at zero).
    Shutdown(StopReason),
}

/// An agent's statistics over a window (what `agent.stats(window)` returns).
#[derive(Clone, Copy, Debug)]
pub struct AgentStats {
    /// RMS of α, β, φ, θ (rad) and of the two outputs.
    pub rms: [f64; 6],
    /// Largest |·| of the same.
    pub max: [f64; 6],
    /// Largest coil current of any tick (A).
    pub current_max_a: f64,
    /// Largest commanded coil current of any tick (A).
    pub command_max_a: f64,
    /// 98th percentile of the ticks' largest commanded coil current (A).
    pub command_p98_a: f64,
    /// The backend measures the drivers' currents (else the commands stand in for them).
    pub currents_measured: bool,
    /// 98th percentile of the ticks' largest coil current (A).
    pub current_p98_a: f64,
    /// RMS of ‖i‖₂ (A).
    pub norm_rms_a: f64,
    /// RMS of the shadow strategy's ‖i‖₂ (A; NaN without a shadow).
    pub shadow_norm_rms_a: f64,
    /// Fraction of ticks where the shadow needs at least the main strategy's ‖i‖₂.
    pub shadow_ge_fraction: f64,
}

/// An agent's periodic schedule as the script sees it.
#[derive(Clone, Debug)]
pub struct TrialsState {
    /// The last whole trial.
    pub last: Option<super::periodic::Trial>,
    /// The feed-forward version in force and the latest given.
    pub versions: (u64, u64),
    /// Ticks until the period being run ends (0: it has just ended).
    pub ticks_left: usize,
    /// Ticks per period.
    pub ticks: usize,
}

/// What the learning control's model needs of an agent's loop now.
#[derive(Clone, Debug)]
pub struct LoopState {
    /// The integrator is enabled.
    pub integrator: bool,
    /// The delay estimate (s; NaN without one) and whether the controller predicts over it.
    pub horizon_s: f64,
    /// The controller acts on the prediction.
    pub predicting: bool,
    /// The velocity filter's coefficient.
    pub velocity_filter: f64,
    /// The backend's first-order driver bandwidth (Hz), from the system file.
    pub driver_bandwidth_hz: f64,
}

/// The answer to one request.
pub enum Reply {
    /// Done.
    Done,
    /// Refused: nothing changed; the message says why and the fix.
    Refused(String),
    /// Done, with a warning for the run log.
    Warned(String),
    /// Run time, period and maximum duration (s).
    Clock {
        /// Run time (s).
        time_s: f64,
        /// Control period (s).
        period_s: f64,
        /// The run's maximum duration (s).
        max_duration_s: f64,
    },
    /// A flag.
    Flag(bool),
    /// Four angles (rad).
    Angles([f64; 4]),
    /// Two values.
    Pair([f64; 2]),
    /// Three values (a position, m).
    Triple([f64; 3]),
    /// Statistics.
    Stats(Box<AgentStats>),
    /// The controller model and the loop configuration.
    Design(Box<(FieldModel, LoopConfig)>),
    /// Poses and limits.
    PreflightInputs(Box<PreflightInputs>),
    /// A count (a feed-forward's version).
    Count(u64),
    /// A periodic schedule's state.
    Trials(Box<TrialsState>),
    /// An agent's loop, for a learning model.
    LoopState(Box<LoopState>),
}

const MISMATCH: &str = "internal: the session answered a different request";

impl Reply {
    /// Done (a warning counts as done), or the refusal.
    pub fn done(self) -> Result<Option<String>, String> {
        match self {
            Reply::Done => Ok(None),
            Reply::Warned(w) => Ok(Some(w)),
            Reply::Refused(e) => Err(e),
            _ => Err(MISMATCH.into()),
        }
    }

    /// The clock `(time, period, maximum duration)` (s).
    pub fn clock(self) -> Result<(f64, f64, f64), String> {
        match self {
            Reply::Clock {
                time_s,
                period_s,
                max_duration_s,
            } => Ok((time_s, period_s, max_duration_s)),
            other => Err(other.refusal()),
        }
    }

    /// A flag.
    pub fn flag(self) -> Result<bool, String> {
        match self {
            Reply::Flag(b) => Ok(b),
            other => Err(other.refusal()),
        }
    }

    /// Four angles.
    pub fn angles(self) -> Result<[f64; 4], String> {
        match self {
            Reply::Angles(a) => Ok(a),
            other => Err(other.refusal()),
        }
    }

    /// Two values.
    pub fn pair(self) -> Result<[f64; 2], String> {
        match self {
            Reply::Pair(p) => Ok(p),
            other => Err(other.refusal()),
        }
    }

    /// Three values.
    pub fn triple(self) -> Result<[f64; 3], String> {
        match self {
            Reply::Triple(p) => Ok(p),
            other => Err(other.refusal()),
        }
    }

    /// Statistics.
    pub fn stats(self) -> Result<AgentStats, String> {
        match self {
            Reply::Stats(s) => Ok(*s),
            other => Err(other.refusal()),
        }
    }

    /// The controller model and loop configuration.
    pub fn design(self) -> Result<(FieldModel, LoopConfig), String> {
        match self {
            Reply::Design(d) => Ok(*d),
            other => Err(other.refusal()),
        }
    }

    /// Poses and limits.
    pub fn preflight_inputs(self) -> Result<PreflightInputs, String> {
        match self {
            Reply::PreflightInputs(p) => Ok(*p),
            other => Err(other.refusal()),
        }
    }

    /// A count.
    pub fn count(self) -> Result<u64, String> {
        match self {
            Reply::Count(n) => Ok(n),
            other => Err(other.refusal()),
        }
    }

    /// A periodic schedule's state.
    pub fn trials(self) -> Result<TrialsState, String> {
        match self {
            Reply::Trials(t) => Ok(*t),
            other => Err(other.refusal()),
        }
    }

    /// An agent's loop state.
    pub fn loop_state(self) -> Result<LoopState, String> {
        match self {
            Reply::LoopState(l) => Ok(*l),
            other => Err(other.refusal()),
        }
    }

    fn refusal(self) -> String {
        match self {
            Reply::Refused(e) => e,
            _ => MISMATCH.into(),
        }
    }
}

fn from_result<E: std::fmt::Display>(r: Result<(), E>) -> Reply {
    match r {
        Ok(()) => Reply::Done,
        Err(e) => Reply::Refused(e.to_string()),
    }
}

const NOT_SIMULATED: &str = "rig.sim(): not a simulated rig";
const NOT_PERIODIC: &str =
    "the agent does not track a periodic schedule (start one with agent.track_periodic(trajectory, period_s))";

impl Session {
    /// Serve one request (between ticks; never blocks).
    pub fn serve(&mut self, request: Request) -> Reply {
        match request {
            Request::Apply(c) => from_result(self.rt.apply(c)),
            Request::Setpoint { agent, target_rad } => {
                from_result(self.setpoint(agent, target_rad[0], target_rad[1]))
            }
            Request::Track { agent, trajectory } => {
                self.track(agent, trajectory);
                Reply::Done
            }
            Request::TrackPeriodic {
                agent,
                trajectory,
                ticks,
            } => {
                self.track_periodic(agent, trajectory, ticks);
                Reply::Done
            }
            Request::FeedForward {
                agent,
                table,
                settle_periods,
            } => self.queue_feedforward(agent, table, settle_periods),
            Request::Preflight(p) => match self.record_preflight(*p) {
                Ok(Some(w)) => Reply::Warned(w),
                Ok(None) => Reply::Done,
                Err(e) => Reply::Refused(e),
            },
            Request::Control {
                preflight,
                controller,
                cfg,
            } => match self.record_preflight(*preflight) {
                Ok(warning) => {
                    self.install_controller(*controller, *cfg);
                    warning.map_or(Reply::Done, Reply::Warned)
                }
                Err(e) => Reply::Refused(e),
            },
            Request::TightenLimits(limits_a) => {
                let r = self.rt.apply(Command::TightenLimits { limits_a });
                self.publish_config();
                from_result(r)
            }
            Request::Emit(kind, text) => {
                self.rt.emit(kind, text);
                Reply::Done
            }
            Request::Sim(change) => self.change_sim(change),
            Request::Read(r) => self.read(r),
            Request::RunFor(s) => from_result(self.run_for(s)),
            Request::StopIfRunning(reason) => {
                if self.rt.safety().state() == SafetyState::Normal {
                    self.rt.request_stop(reason);
                }
                Reply::Done
            }
            Request::Shutdown(reason) => {
                self.rt.shutdown(reason);
                Reply::Done
            }
        }
    }

    /// A feed-forward table for agent `k`'s periodic schedule: every value finite and within
    /// the controller's output bound, one per tick of the period.
    fn queue_feedforward(&mut self, k: usize, table: Vec<[f64; 2]>, settle: usize) -> Reply {
        let Some(p) = &self.periodic[k] else {
            return Reply::Refused(NOT_PERIODIC.into());
        };
        if table.len() != p.ticks {
            return Reply::Refused(format!(
                "{} values for a period of {} ticks: give one per tick",
                table.len(),
                p.ticks
            ));
        }
        let c = &self.rt.controller().controllers[k];
        let bound = c.alpha.integrator_limit;
        if let Some((i, v)) = table
            .iter()
            .enumerate()
            .find(|(_, v)| v.iter().any(|x| !x.is_finite() || x.abs() > bound))
        {
            return Reply::Refused(format!(
                "tick {i}: ({:e}, {:e}) is not finite or beyond the anti-windup bound ±{bound:e} (units of the controller output: N·m in torque control, rad in field alignment)",
                v[0], v[1]
            ));
        }
        match &mut self.periodic[k] {
            Some(p) => Reply::Count(p.queue(table, settle)),
            None => Reply::Refused(NOT_PERIODIC.into()),
        }
    }

    fn change_sim(&mut self, change: SimChange) -> Reply {
        let Some(r) = self.rt.sim_rig() else {
            return Reply::Refused(match change {
                SimChange::Hold(_) => "agent.hold(): only the simulated hand can take a pendulum back; on hardware ask the operator".into(),
                _ => NOT_SIMULATED.into(),
            });
        };
        let t_s = r.time_s();
        match change {
            SimChange::Push {
                agent,
                torque_body_nm,
                duration_s,
            } => r.add_push(Push {
                agent,
                t_s,
                torque_body_nm,
                duration_s,
            }),
            SimChange::MovePivot {
                agent,
                target_m,
                speed_m_s,
            } => r.add_pivot_move(PivotMove {
                agent,
                target_m,
                speed_m_s,
                start_s: t_s,
            }),
            SimChange::TiltMocap(tilt) => r.set_mocap_tilt(tilt),
            SimChange::Noise(sigma) => r.set_noise(sigma),
            SimChange::Hold(agent) => r.hold(agent),
        }
        Reply::Done
    }

    fn read(&mut self, r: Read) -> Reply {
        match r {
            Read::Clock { at } => {
                if let Some(at) = at {
                    self.note_script_at(&at);
                }
                Reply::Clock {
                    time_s: self.rt.time_s(),
                    period_s: self.rt.period_s(),
                    max_duration_s: self.max_duration_s,
                }
            }
            Read::Angles(k) => Reply::Angles(self.rt.measurement().angles_rad[k]),
            Read::GravityOffset(k) => {
                let c = &self.rt.controller().controllers[k];
                Reply::Pair([c.alpha.offset_rad, c.beta.offset_rad])
            }
            Read::Integrator(k) => {
                let c = &self.rt.controller().controllers[k];
                Reply::Pair([c.alpha.integrator_value(), c.beta.integrator_value()])
            }
            Read::IntegratorEnabled(k) => Reply::Flag(
                self.rt.controller().controllers[k].alpha.mode
                    == crate::control::lqri::IntegratorMode::Enabled,
            ),
            Read::Stats { agent, window_s } => {
                let n = (window_s / self.rt.period_s()).round().max(1.0) as usize;
                let (rms, max, [current_max_a, current_p98_a], [command_max_a, command_p98_a]) =
                    self.history.stats(agent, n);
                let currents_measured = self.rt.backend().currents_measured();
                let (norm_rms_a, shadow_norm_rms_a, shadow_ge_fraction) =
                    self.history.norm_stats(n);
                Reply::Stats(Box::new(AgentStats {
                    rms,
                    max,
                    current_max_a,
                    current_p98_a,
                    command_max_a,
                    command_p98_a,
                    currents_measured,
                    norm_rms_a,
                    shadow_norm_rms_a,
                    shadow_ge_fraction,
                }))
            }
            Read::Design => Reply::Design(Box::new(self.design_inputs())),
            Read::PreflightInputs => Reply::PreflightInputs(Box::new(self.preflight_inputs())),
            Read::Trials(k) => match &self.periodic[k] {
                Some(p) => Reply::Trials(Box::new(TrialsState {
                    last: p.last_trial().cloned(),
                    versions: p.versions(),
                    ticks_left: p.ticks_left(),
                    ticks: p.ticks,
                })),
                None => Reply::Refused(NOT_PERIODIC.into()),
            },
            Read::LoopState(k) => {
                let c = self.rt.controller();
                let pc = &c.controllers[k];
                Reply::LoopState(Box::new(LoopState {
                    integrator: pc.alpha.mode == crate::control::lqri::IntegratorMode::Enabled,
                    horizon_s: c.horizons_s()[k],
                    predicting: c.predicting()[k],
                    velocity_filter: pc.alpha.velocity_filter,
                    driver_bandwidth_hz: self.setup.system.driver_bandwidth_hz,
                }))
            }
            Read::TrueAngles(k) => match self.rt.sim_rig() {
                Some(r) => Reply::Angles(r.true_angles(k)),
                None => Reply::Refused(NOT_SIMULATED.into()),
            },
            Read::Pivot(k) => match self.rt.sim_rig() {
                Some(r) => {
                    let p = r.pivot(k);
                    Reply::Triple([p[0], p[1], p[2]])
                }
                None => Reply::Refused(NOT_SIMULATED.into()),
            },
        }
    }
}
