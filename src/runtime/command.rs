//! The runtime's front door: every change a caller makes to a running control loop — the
//! script host API, the live view, a test, any future binding — is one [`Command`], applied
//! between ticks by [`super::engine::Runtime::apply`]. The runtime's state is private; what a
//! caller may read it reads through the runtime's accessors (`controller()`, `safety()`,
//! `last_error()`), what it may change it changes here.
//!
//! Invariants: a command is validated before anything changes (a rejected command leaves
//! the run as it was); applying a setpoint, a feed-forward, an integrator change, a gravity offset or a
//! release does not allocate (schedules send a setpoint every tick); only installing a
//! controller and tightening limits carry heap data (built off the tick's path).

use super::controller::Controller;
use super::safety::StopReason;
use crate::control::lqri::IntegratorMode;

/// One change to a running loop.
pub enum Command {
    /// Agent `agent`'s setpoint `[α, β, φ, θ]` (rad, absolute from the upward vertical).
    Setpoint {
        /// Agent index (setup order).
        agent: usize,
        /// Target angles (rad).
        target_rad: [f64; 4],
    },
    /// A feed-forward `(α plane, β plane)` added to `agent`'s feedback output from the next
    /// step on (units of u: N·m in torque control, rad in field alignment; `emns/ilc` sends
    /// one per tick). Non-finite or beyond the output bound is refused.
    FeedForward {
        /// Agent index.
        agent: usize,
        /// Values (α plane, β plane).
        u: [f64; 2],
    },
    /// Enable, hold or disable both planes' integrators of `agent`.
    IntegratorMode {
        /// Agent index.
        agent: usize,
        /// The mode.
        mode: IntegratorMode,
    },
    /// Set both planes' integrator values to zero.
    IntegratorReset {
        /// Agent index.
        agent: usize,
    },
    /// Set the integrator values `(α plane, β plane)` (the controller output's unit: N·m in
    /// torque control, rad in field alignment); beyond the anti-windup bound it is refused.
    IntegratorSet {
        /// Agent index.
        agent: usize,
        /// Values (α plane, β plane).
        value: [f64; 2],
    },
    /// The gravity-offset correction `(α plane, β plane)` (rad) of `agent`; its velocity
    /// estimators restart (the corrected angle jumps).
    GravityOffset {
        /// Agent index.
        agent: usize,
        /// Offsets (rad).
        offset_rad: [f64; 2],
    },
    /// Release `agent` (the simulated hand lets go; on hardware the operator has already
    /// confirmed) and restart its velocity estimators; an event names it.
    Release {
        /// Agent index.
        agent: usize,
    },
    /// Replace the controller (a new paradigm, allocation or weights). Setpoints and gravity
    /// offsets always carry over; integrator values and modes carry over when
    /// `keep_integrators` (the paradigm is unchanged).
    InstallController {
        /// The new controller (designed off the tick's path).
        controller: Box<Controller>,
        /// Keep the integrators' values and modes.
        keep_integrators: bool,
    },
    /// Tighten the per-coil current limits (A); looser than the system's is refused.
    TightenLimits {
        /// Limits per coil (A).
        limits_a: Vec<f64>,
    },
    /// Compute a shadow strategy's currents beside the real allocation (`None`: stop).
    ShadowStrategy {
        /// Strategy name.
        name: Option<String>,
    },
    /// Stop: ramp the coils down (a second stop while ramping: zero at once).
    Stop {
        /// Why.
        reason: StopReason,
    },
}

/// Why a command was refused (the run is unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// No agent with that index.
    #[error("no agent {agent} (the setup has {n_agents})")]
    NoAgent {
        /// The index given.
        agent: usize,
        /// Agents in the setup.
        n_agents: usize,
    },
    /// A non-finite number.
    #[error("{what} = {value}: give a finite number")]
    NotFinite {
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// The controller refused it (message names the value and the bound).
    #[error("{0}")]
    Refused(String),
}
