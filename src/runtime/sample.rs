//! What the tick hands to a recorder (ARCHITECTURE §9): one fixed-size [`TickSample`] per tick
//! (plain `Copy` data, no heap), and rare [`RunEvent`]s (marks, log lines, releases,
//! safety events) that are allowed to allocate because they are not on the tick path.
//! The runtime only knows the [`RecordSink`] trait; the MCAP writer lives in `record`.

use crate::magnetics::mpem::MAX_COILS;

/// The safety monitor's state as a tick reports it — the one type from the tick to the
/// recording (`/safety` `state`: its [`SafetyLevel::name`]), the ring's packed flags
/// ([`SafetyLevel::code`]) and the live view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SafetyLevel {
    /// Controlling.
    #[default]
    Normal,
    /// Holding the last command (a stale measurement).
    Holding,
    /// Ramping the coils down.
    RampDown,
    /// Coils at zero.
    Off,
}

impl SafetyLevel {
    /// Every level, in code order.
    pub const ALL: [SafetyLevel; 4] = [
        SafetyLevel::Normal,
        SafetyLevel::Holding,
        SafetyLevel::RampDown,
        SafetyLevel::Off,
    ];

    /// The name a recording stores (`normal`, `holding`, `ramp_down`, `off`).
    pub fn name(self) -> &'static str {
        match self {
            SafetyLevel::Normal => "normal",
            SafetyLevel::Holding => "holding",
            SafetyLevel::RampDown => "ramp_down",
            SafetyLevel::Off => "off",
        }
    }

    /// The level a recording's name stands for; an unknown name reads as `Off` (the
    /// safe reading of a damaged recording).
    pub fn from_name(name: &str) -> SafetyLevel {
        Self::ALL
            .into_iter()
            .find(|l| l.name() == name)
            .unwrap_or(SafetyLevel::Off)
    }

    /// A small code for packed formats (0 normal … 3 off).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The level of a code; anything above 3 reads as `Off`.
    pub fn from_code(code: u8) -> SafetyLevel {
        Self::ALL
            .get(usize::from(code))
            .copied()
            .unwrap_or(SafetyLevel::Off)
    }
}

/// Agents a sample holds. Smaller than the allocation's capacity on purpose: the sample is
/// copied across cores every tick, and its size is most of the recorder's cost on the tick
/// (a recording of a setup with more agents is refused at its start).
pub const SAMPLE_MAX_AGENTS: usize = 4;

/// One agent in one tick. Angles in rad, rates in rad/s, positions in m (W frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AgentSample {
    /// True `[α, β, φ, θ]` (the simulated rig; on hardware a copy of the measurement).
    pub true_rad: [f64; 4],
    /// Measured `[α, β, φ, θ]` (as the controller received them, before offset correction).
    pub meas_rad: [f64; 4],
    /// Estimated rates `[α̇, β̇, φ̇, θ̇]` of the controller (offset-corrected angles).
    pub rate_rad_s: [f64; 4],
    /// Magnet position the allocation used (from the measured angles).
    pub magnet_m: [f64; 3],
    /// Setpoint `[α_SP, β_SP, α̇_SP, β̇_SP]`.
    pub setpoint: [f64; 4],
    /// Controller output `(u_α, u_β)`: torques (N·m) or field angles (rad).
    pub output: [f64; 2],
    /// Integrator contributions `k_I ∫e` per plane (units of u).
    pub integrator: [f64; 2],
    /// Integrator enabled.
    pub integrator_on: bool,
    /// Released from the hand (simulated rig) / by the operator.
    pub released: bool,
    /// In the allocation this tick (not tripped).
    pub active: bool,
    /// Field at the magnet for the allocated currents (T, controller's model).
    pub field_t: [f64; 3],
    /// Lever from pivot to magnet (m) and signed moment (A·m²): the task parameters.
    pub lever_m: f64,
    /// Signed dipole moment (A·m²).
    pub moment_am2: f64,
    /// Field paradigm: commanded |b| with polarity (T); torque paradigm: 0.
    pub field_cmd_t: f64,
}

/// Everything one tick produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickSample {
    /// Tick index since the start of the run.
    pub tick: u64,
    /// Run time of the sample (s).
    pub t_s: f64,
    /// Agents in use.
    pub n_agents: usize,
    /// Coils in use.
    pub n_coils: usize,
    /// Per agent.
    pub agents: [AgentSample; SAMPLE_MAX_AGENTS],
    /// Allocation output before the safety filter (A).
    pub alloc_a: [f64; MAX_COILS],
    /// Command sent to the coils after the safety filter (A).
    pub cmd_a: [f64; MAX_COILS],
    /// Currents the drivers report (A): their actual output — measured on hardware, the
    /// driver model in simulation, the commands themselves where nothing measures them.
    pub meas_a: [f64; MAX_COILS],
    /// The backend measures the drivers' currents (false: `meas_a` repeats the commands).
    pub currents_measured: bool,
    /// Per coil limited by the saturation policy.
    pub saturated: [bool; MAX_COILS],
    /// Current limits the allocation used (A).
    pub limits_a: [f64; MAX_COILS],
    /// The controller computed an allocation this tick (false while holding/ramping).
    pub controlling: bool,
    /// Allocation strategy and saturation policy names.
    pub strategy: &'static str,
    /// Saturation policy name.
    pub policy: &'static str,
    /// Field paradigm (else torque).
    pub field_paradigm: bool,
    /// ‖alloc‖₂, ‖alloc‖∞ (A).
    pub norm2_a: f64,
    /// ‖alloc‖∞ (A).
    pub norm_inf_a: f64,
    /// Condition number of the stacked task matrix.
    pub condition: f64,
    /// Box policy: infeasible, least-squares fallback used.
    pub infeasible: bool,
    /// Shadow strategy (empty when none) and its ‖i‖₂ (A).
    pub shadow: &'static str,
    /// Shadow ‖i‖₂ (A; NaN when none).
    pub shadow_norm2_a: f64,
    /// The safety monitor's state after this tick.
    pub safety_state: SafetyLevel,
    /// Highest coil thermal level (fraction of the I²t budget).
    pub thermal_max: f64,
    /// The board's newest coil temperature readings (°C; NaN where it reads none: the
    /// simulated rig, a board without the readings).
    pub coil_temp_c: [f64; MAX_COILS],
    /// The board's newest drive temperature readings (°C; NaN where it reads none).
    pub drive_temp_c: [f64; MAX_COILS],
    /// Measured period since the previous tick (s; nominal in lockstep).
    pub period_s: f64,
    /// Wake-up lateness of this tick (s; 0 in lockstep).
    pub jitter_s: f64,
    /// The previous tick finished after this tick's deadline.
    pub overrun: bool,
    /// Hardware: capture of the measurement → command sent (s); NaN when unknown.
    pub latency_s: f64,
}

impl TickSample {
    /// ‖i‖₂ of the command the coils got this tick (after the safety filter; A).
    pub fn command_norm2_a(&self) -> f64 {
        self.cmd_a[..self.n_coils]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    }

    /// The largest |actual coil current| (the drivers' output, `meas_a`) this tick (A).
    pub fn peak_measured_a(&self) -> f64 {
        self.meas_a[..self.n_coils]
            .iter()
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    }

    /// The largest |commanded coil current| (`cmd_a`, after the safety filter) this tick (A).
    pub fn peak_command_a(&self) -> f64 {
        self.cmd_a[..self.n_coils]
            .iter()
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    }
}

impl Default for TickSample {
    fn default() -> Self {
        TickSample {
            tick: 0,
            t_s: 0.0,
            n_agents: 0,
            n_coils: 0,
            agents: [AgentSample::default(); SAMPLE_MAX_AGENTS],
            alloc_a: [0.0; MAX_COILS],
            cmd_a: [0.0; MAX_COILS],
            meas_a: [0.0; MAX_COILS],
            currents_measured: true,
            saturated: [false; MAX_COILS],
            limits_a: [0.0; MAX_COILS],
            controlling: false,
            strategy: "",
            policy: "",
            field_paradigm: false,
            norm2_a: 0.0,
            norm_inf_a: 0.0,
            condition: f64::NAN,
            infeasible: false,
            shadow: "",
            shadow_norm2_a: f64::NAN,
            safety_state: SafetyLevel::Normal,
            thermal_max: 0.0,
            coil_temp_c: [f64::NAN; MAX_COILS],
            drive_temp_c: [f64::NAN; MAX_COILS],
            period_s: 0.0,
            jitter_s: 0.0,
            overrun: false,
            latency_s: f64::NAN,
        }
    }
}

/// Kinds of run events.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// `mark(label)`.
    Mark,
    /// A run-log line (`print`, `debug`, `log`, expectations).
    Log {
        /// debug, info, warn, error, print, pass, FAIL.
        level: String,
        /// Script file.
        file: String,
        /// Line (0 unknown).
        line: u32,
    },
    /// A pendulum was released.
    Release,
    /// `rig.control(...)` switched the loop.
    Control,
    /// A parameter was declared (`param`).
    Param,
    /// An expectation was evaluated.
    Expect {
        /// It held.
        passed: bool,
    },
    /// A safety event.
    Safety,
    /// A preflight (the currents a configuration needs before it is applied).
    Preflight,
}

/// A rare event (allocates; never produced on the tick path except for safety events).
#[derive(Clone, Debug, PartialEq)]
pub struct RunEvent {
    /// Run time (s).
    pub t_s: f64,
    /// Kind.
    pub kind: EventKind,
    /// Label or message.
    pub text: String,
}

/// Where samples and events go. `tick` is called once per tick from the tick path and
/// must neither block nor allocate.
pub trait RecordSink: Send {
    /// One tick.
    fn tick(&mut self, s: &TickSample);
    /// One event.
    fn event(&mut self, e: RunEvent);
}

#[cfg(test)]
mod safety_level_tests {
    use super::SafetyLevel;

    #[test]
    fn names_and_codes_round_trip_and_unknowns_read_as_off() {
        for l in SafetyLevel::ALL {
            assert_eq!(SafetyLevel::from_name(l.name()), l);
            assert_eq!(SafetyLevel::from_code(l.code()), l);
        }
        let names: Vec<&str> = SafetyLevel::ALL.iter().map(|l| l.name()).collect();
        // the names recordings have always carried
        assert_eq!(names, ["normal", "holding", "ramp_down", "off"]);
        assert_eq!(SafetyLevel::from_name("exploded"), SafetyLevel::Off);
        assert_eq!(SafetyLevel::from_code(200), SafetyLevel::Off);
    }
}
