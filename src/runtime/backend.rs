//! The `Backend` trait: where measurements come from and coil commands go. The simulated
//! rig is the first implementation; a UDP driver + motion-capture bridge and a log replay
//! implement the same trait (measurements with timestamps and sequence numbers; commands
//! for the next period; simulation-only controls are `None` there).

use crate::sim::rig::Rig;
use nalgebra::Vector3;

/// A connected hardware backend with the safety settings for its link.
pub type Connected = (Box<dyn Backend>, crate::runtime::safety::SafetyConfig);

/// How a backend's time advances — what the drivers and the shutdown ramp need to know
/// (nothing matches on a backend's kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// Time advances one control period per tick, as fast as the caller ticks (the
    /// simulated rig, a synthetic backend): the caller paces it when it runs in real time.
    Stepped,
    /// The backend's own wall clock (hardware): ticks must be paced at the period.
    Wall,
}

/// One motion-capture sample for all agents (fixed capacity: no allocation per tick).
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// Time the sample was taken (s, backend clock).
    pub stamp_s: f64,
    /// Sequence number, increasing by one per new sample.
    pub seq: u64,
    /// Per agent `[α, β, φ, θ]` in the motion-capture frame (rad).
    pub angles_rad: Vec<[f64; 4]>,
    /// Per agent pivot position (m).
    pub pivots_m: Vec<Vector3<f64>>,
    /// Per agent: the hand has released it (hardware: the operator confirmed).
    pub released: Vec<bool>,
    /// Per agent: when its rigid bodies were last tracked (s, backend clock; equal to
    /// `stamp_s` while tracked). The safety monitor drops an agent untracked for too long.
    pub agent_stamp_s: Vec<f64>,
    /// Per agent: capture stamp of the frame its angles come from (s, the motion capture's
    /// clock, any epoch: only differences matter). The controller's velocity estimate divides
    /// by the interval between frames, not by the loop period.
    pub agent_capture_s: Vec<f64>,
    /// When the measurement was read, on the capture stamps' clock (s; NaN when the backend
    /// cannot relate them to its own clock): `capture_clock_s − agent_capture_s[k]` is the
    /// age of agent k's frame, the delay compensation's measured part.
    pub capture_clock_s: f64,
}

impl Measurement {
    /// A measurement buffer for `n` agents.
    pub fn new(n: usize) -> Measurement {
        Measurement {
            stamp_s: 0.0,
            seq: 0,
            angles_rad: vec![[0.0; 4]; n],
            pivots_m: vec![Vector3::zeros(); n],
            released: vec![false; n],
            agent_stamp_s: vec![0.0; n],
            agent_capture_s: vec![0.0; n],
            capture_clock_s: f64::NAN,
        }
    }

    /// Every number is finite.
    pub fn is_finite(&self) -> bool {
        self.stamp_s.is_finite()
            && self.angles_rad.iter().flatten().all(|v| v.is_finite())
            && self
                .pivots_m
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()))
    }
}

/// The board's newest temperature readings (°C, in coil order; NaN where it reads none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Temperatures {
    /// How many readings have arrived: a new one changes it.
    pub readings: u64,
    /// Per coil, the coil's temperature (°C).
    pub coil_c: Vec<f64>,
    /// Per coil, its drive's (amplifier's) temperature (°C).
    pub drive_c: Vec<f64>,
}

/// Backend failures.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BackendError {
    /// The link is down.
    #[error("link lost: {0}")]
    Link(String),
    /// The driver reports a fault.
    #[error("driver fault: {0}")]
    Driver(String),
    /// The simulated rig cannot go on (its physics left what the model can represent).
    #[error("simulation fault: {0}")]
    Simulation(String),
}

/// A source of measurements and a sink for coil commands, one control period at a time.
pub trait Backend: Send {
    /// How its time advances.
    fn clock(&self) -> Clock;
    /// The simulated rig in this process: a preflight that says the coils cannot do it only
    /// warns, and releases need no operator. Every other backend (hardware, synthetic) is
    /// treated as driving real coils.
    fn simulated(&self) -> bool {
        false
    }
    /// Control period (s).
    fn period_s(&self) -> f64;
    /// Backend time now (s).
    fn time_s(&self) -> f64;
    /// Fill `out` with the latest measurement.
    fn read(&mut self, out: &mut Measurement) -> Result<(), BackendError>;
    /// Send the coil currents (A) for the next period. In lockstep simulation this also
    /// advances the rig by one period.
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError>;
    /// The last command actually sent (A).
    fn last_command(&self) -> &[f64];
    /// Coil currents as measured by the drivers (A).
    fn measured_currents_a(&self) -> &[f64];
    /// Whether [`Backend::measured_currents_a`] are the drivers' (the simulated rig's driver
    /// model, a board that reports them); `false`: the commands stand in for them.
    fn currents_measured(&self) -> bool {
        true
    }
    /// Release agent `k` (simulation: the hand lets go; hardware: after the operator confirms).
    fn release(&mut self, k: usize);
    /// Simulation-only controls; `None` on hardware and replay.
    fn sim(&mut self) -> Option<&mut SimBackend>;
    /// The loop has stopped ticking with the coils at zero: a hardware backend keeps its
    /// driver link alive (disabled zero commands at the control period) until it is dropped
    /// or written again, so the driver's timeout means only a dead emns or a broken link.
    fn idle(&mut self) {}
    /// The preflight passed and nothing nonzero has been sent: a hardware backend enables
    /// the board's outputs (the ECB's `EnableCurrents`). An error refuses the start.
    fn arm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
    /// Latency of the measurement this tick's command was computed from: capture → command
    /// sent (s); NaN when the backend cannot tell or no new measurement arrived.
    fn latency_s(&self) -> f64 {
        f64::NAN
    }
    /// How old the frame this tick's command was computed from was when it arrived: capture
    /// → arrival on this machine (s; NaN when the backend cannot tell or no new frame came).
    /// With [`Backend::latency_s`], what emns itself adds (arrival → command).
    fn frame_age_s(&self) -> f64 {
        f64::NAN
    }
    /// How long after `write` a command acts on the coils, when the backend knows it (the
    /// simulated rig's driver delay); NaN when it cannot tell (hardware: the setup's
    /// `[control] command_delay_ms` says).
    fn command_delay_s(&self) -> f64 {
        f64::NAN
    }
    /// When the newest measurement `read` took in arrived on this machine (ns,
    /// CLOCK_MONOTONIC): what the real-time driver locks the tick's phase to. `None` when
    /// the backend cannot tell (the simulated rig: its frames come with the tick).
    fn arrival_ns(&self) -> Option<u64> {
        None
    }
    /// The board's temperature readings, when it reports any (the ECB's `GetCoilTemp` /
    /// `GetDriveTemp`, the UDP driver's status); `None` otherwise (the simulated rig: its
    /// thermal model is the I²t level).
    fn temperatures(&self) -> Option<&Temperatures> {
        None
    }
    /// Where the backend connects, for the run log and the recording.
    fn describe(&self) -> String;
    /// Counters of the link (packets received, rejected, …) for the end of the run.
    fn link_report(&self) -> Option<String> {
        None
    }
}

/// The simulated rig as a backend, with fault injection for the safety tests.
pub struct SimBackend {
    /// The rig.
    pub rig: Rig,
    last_cmd: Vec<f64>,
    seq: u64,
    stale_from_s: f64,
    stale_until_s: f64,
    nan_at_s: f64,
    frozen: Option<Measurement>,
}

impl SimBackend {
    /// Wrap a rig.
    pub fn new(rig: Rig, n_coils: usize) -> SimBackend {
        SimBackend {
            rig,
            last_cmd: vec![0.0; n_coils],
            seq: 0,
            stale_from_s: f64::INFINITY,
            stale_until_s: f64::NEG_INFINITY,
            nan_at_s: f64::INFINITY,
            frozen: None,
        }
    }

    /// Inject stale measurements: from `from_s` for `duration_s` the motion capture repeats
    /// its last sample (same stamp and sequence number).
    pub fn inject_stale(&mut self, from_s: f64, duration_s: f64) {
        self.stale_from_s = from_s;
        self.stale_until_s = from_s + duration_s;
    }

    /// Inject a NaN angle in the measurement at `at_s`.
    pub fn inject_nan(&mut self, at_s: f64) {
        self.nan_at_s = at_s;
    }
}

impl Backend for SimBackend {
    fn clock(&self) -> Clock {
        Clock::Stepped
    }
    fn simulated(&self) -> bool {
        true
    }
    fn describe(&self) -> String {
        if self.rig.options().unmeasured_currents {
            "simulated rig (no measured currents: the commands stand in)".into()
        } else {
            "simulated rig".into()
        }
    }
    fn period_s(&self) -> f64 {
        self.rig.dt_s()
    }
    fn time_s(&self) -> f64 {
        self.rig.time_s()
    }
    fn read(&mut self, out: &mut Measurement) -> Result<(), BackendError> {
        if let Some(f) = self.rig.fault() {
            return Err(BackendError::Simulation(f.to_string()));
        }
        let t = self.rig.time_s();
        if t >= self.stale_from_s && t < self.stale_until_s {
            if let Some(f) = &self.frozen {
                out.clone_from(f);
                return Ok(());
            }
        }
        self.seq += 1;
        out.stamp_s = t;
        out.seq = self.seq;
        // the frame was captured the motion capture's latency ago
        out.capture_clock_s = t;
        let capture_s = t - self.rig.mocap_latency_s();
        for k in 0..self.rig.n_agents() {
            out.agent_stamp_s[k] = t;
            out.agent_capture_s[k] = capture_s;
            out.angles_rad[k] = self.rig.measure(k);
            out.pivots_m[k] = self.rig.pivot(k);
            out.released[k] = self.rig.released(k);
        }
        if t >= self.nan_at_s {
            out.angles_rad[0][0] = f64::NAN;
            self.nan_at_s = f64::INFINITY;
        }
        if t + self.rig.dt_s() >= self.stale_from_s && self.frozen.is_none() {
            self.frozen = Some(out.clone());
        }
        Ok(())
    }
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError> {
        self.last_cmd.copy_from_slice(currents_a);
        self.rig.advance(currents_a);
        Ok(())
    }
    fn last_command(&self) -> &[f64] {
        &self.last_cmd
    }
    fn measured_currents_a(&self) -> &[f64] {
        if self.rig.options().unmeasured_currents {
            &self.last_cmd // the commands stand in, as on a board that measures none
        } else {
            self.rig.currents_a()
        }
    }
    fn currents_measured(&self) -> bool {
        !self.rig.options().unmeasured_currents
    }
    fn command_delay_s(&self) -> f64 {
        self.rig.command_delay_s()
    }
    fn release(&mut self, k: usize) {
        self.rig.release(k);
    }
    fn sim(&mut self) -> Option<&mut SimBackend> {
        Some(self)
    }
}

/// A backend without physics (the shape of a log replay): every agent released near upright,
/// angles wobbling by ±`wobble_rad` in a 17-tick pattern (0 = exactly upright), commands
/// echoed as the measured currents. For benchmarks of the runtime tick alone and tests of
/// the non-sim paths.
pub struct SyntheticBackend {
    t_s: f64,
    period_s: f64,
    seq: u64,
    last: Vec<f64>,
    pivots: Vec<Vector3<f64>>,
    wobble_rad: f64,
}

impl SyntheticBackend {
    /// For a setup's agents and coils at its control rate.
    pub fn new(setup: &crate::config::setup::Setup, wobble_rad: f64) -> SyntheticBackend {
        SyntheticBackend {
            t_s: 0.0,
            period_s: 1.0 / setup.system.control_rate_hz,
            seq: 0,
            last: vec![0.0; setup.system.coils.len()],
            pivots: setup.agents.iter().map(|a| a.pivot_m).collect(),
            wobble_rad,
        }
    }
}

impl Backend for SyntheticBackend {
    fn clock(&self) -> Clock {
        Clock::Stepped
    }
    fn describe(&self) -> String {
        "replay".into()
    }
    fn period_s(&self) -> f64 {
        self.period_s
    }
    fn time_s(&self) -> f64 {
        self.t_s
    }
    fn read(&mut self, out: &mut Measurement) -> Result<(), BackendError> {
        self.seq += 1;
        let w = self.wobble_rad * ((self.seq % 17) as f64 - 8.0) / 8.0;
        out.stamp_s = self.t_s;
        out.seq = self.seq;
        for (k, a) in out.angles_rad.iter_mut().enumerate() {
            *a = [w, -w, 0.5 * w, 0.2 * w];
            out.agent_stamp_s[k] = self.t_s;
            out.agent_capture_s[k] = self.t_s;
            out.capture_clock_s = self.t_s;
            out.pivots_m[k] = self.pivots[k];
            out.released[k] = true;
        }
        Ok(())
    }
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError> {
        self.last.copy_from_slice(currents_a);
        self.t_s += self.period_s;
        Ok(())
    }
    fn last_command(&self) -> &[f64] {
        &self.last
    }
    fn measured_currents_a(&self) -> &[f64] {
        &self.last
    }
    fn currents_measured(&self) -> bool {
        false // the commands stand in
    }
    fn release(&mut self, _k: usize) {}
    fn sim(&mut self) -> Option<&mut SimBackend> {
        None
    }
}
