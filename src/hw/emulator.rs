//! `emns rig-emulator`: the simulated rig behind the UDP protocol, in real time, as a
//! separate process — what every hardware test and a lab's rehearsal runs against.
//!
//! One loop at `physics_hz` (default 1 kHz) on absolute deadlines: read the driver link
//! (commands: apply only newer sequence numbers, clamp to the coils' hardware limits, zero
//! when disabled; release notices let the simulated hand go), enforce the driver-side
//! command timeout (`min(own, the command's)`: outputs to zero, the TIMEOUT bit set), step
//! the physics (the simulated rig's nonlinear dynamics and first-order drivers), publish a
//! motion-capture frame every `1/mocap_hz` of physics time (stamped with that capture time)
//! with the rig's latency and noise, answer every
//! command with a status (and send one at least every 10 ms), and inject the faults of
//! [`super::faults`]. Events go to the log callback as one line each, prefixed `emulator:`;
//! the command-timeout line carries the measured gap between the last valid command and
//! the zeroing, and the time the coil currents took to fall below 1 % afterwards.
//! Sessions as `docs/protocol.md` §2.1 defines them: an END command disarms the timeout,
//! stops the statuses and puts the pendulums back into the hand; the next command (or one
//! from another source) begins a new session whose sequence numbers start over.

use super::faults::{mangle, FaultSpec, Impairment};
use super::mocap::quat_for_axis;
use super::protocol::{self, fault, Body, Frame, Header, Packet, Status, MAX_COILS, MAX_PACKET};
use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::dipole_axis;
use crate::runtime::realtime::{enter, mono_ns, Pacer, RtConfig};
use crate::sim::rig::{Rig, SimOptions};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};

/// Settings of the emulator.
#[derive(Clone, Debug)]
pub struct EmulatorConfig {
    /// The rig.
    pub setup: Setup,
    /// The true field model of the simulated rig.
    pub true_model: FieldModel,
    /// Seed of noise, hand placement and the fault draws.
    pub seed: u64,
    /// Faults to inject.
    pub faults: FaultSpec,
    /// Where the driver side listens.
    pub driver_bind: SocketAddr,
    /// Where motion-capture frames go.
    pub mocap_to: SocketAddr,
    /// Physics rate (Hz, ≥ 1000 recommended).
    pub physics_hz: f64,
    /// Motion-capture rate (Hz).
    pub mocap_hz: f64,
    /// Motion-capture latency (s).
    pub mocap_latency_s: f64,
    /// Angle noise σ (rad).
    pub noise_rad: f64,
    /// The driver's own command timeout (ms).
    pub driver_timeout_ms: u16,
    /// Stop after this long (s); `None`: until stopped.
    pub duration_s: Option<f64>,
    /// Real-time settings of the loop.
    pub rt: RtConfig,
    /// The rig's true state as ticks (angles, magnets, actual coil currents) at
    /// [`SCENE_HZ`], for a viewer off the loop (`--foxglove`); `try_send`, a full queue skips.
    pub scene: Option<std::sync::mpsc::SyncSender<crate::runtime::sample::TickSample>>,
}

/// How often the rig's state goes to [`EmulatorConfig::scene`] (Hz).
pub const SCENE_HZ: f64 = 30.0;

/// What an emulator run saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EmulatorSummary {
    /// Commands applied.
    pub commands: u64,
    /// Commands rejected (CRC, version, …) or older than the newest.
    pub commands_rejected: u64,
    /// Frames sent.
    pub frames: u64,
    /// Command timeouts (outputs zeroed).
    pub timeouts: u64,
    /// Largest coil current reached (A).
    pub peak_current_a: f64,
    /// Physics steps whose wake-up was more than a step late.
    pub late_steps: u64,
}

struct Pending {
    due_ns: u64,
    to: SocketAddr,
    len: usize,
    buf: [u8; MAX_PACKET],
}

struct Link {
    sock: UdpSocket,
    imp: Impairment,
    queue: Vec<Pending>,
    held: Option<Pending>,
}

impl Link {
    /// Send through the impairments (`frame`: reordering applies).
    fn send(&mut self, to: SocketAddr, pkt: &[u8], now_ns: u64, frame: bool) {
        let fate = self.imp.draw();
        if fate.lost {
            return;
        }
        let mut p = Pending {
            due_ns: now_ns + (fate.delay_s * 1e9) as u64,
            to,
            len: pkt.len(),
            buf: [0; MAX_PACKET],
        };
        p.buf[..pkt.len()].copy_from_slice(pkt);
        p.len = mangle(&mut p.buf, p.len, &fate);
        if fate.duplicate {
            let mut d = Pending { ..p };
            d.buf = p.buf;
            self.queue.push(d);
        }
        if frame && fate.reorder && self.held.is_none() {
            self.held = Some(p);
            return;
        }
        self.queue.push(p);
        if frame {
            if let Some(mut h) = self.held.take() {
                h.due_ns = h.due_ns.max(now_ns + 1);
                self.queue.push(h);
            }
        }
    }

    fn flush(&mut self, now_ns: u64) {
        let sock = &self.sock;
        self.queue.retain(|p| {
            if p.due_ns <= now_ns {
                let _ = sock.send_to(&p.buf[..p.len], p.to);
                false
            } else {
                true
            }
        });
    }
}

/// What the emulator's driver side receives.
pub enum Incoming {
    /// A coil command (the UDP protocol's, or one made from a ROS message).
    Command(protocol::Command),
    /// The operator released agent k.
    Release(u8),
    /// A datagram or message that was not a valid command.
    Rejected,
}

/// The emulator's two links, so the same rig serves the UDP protocol and ROS.
pub trait EmulatorIo {
    /// The next thing received, if any (never blocks).
    fn recv(&mut self) -> Option<Incoming>;
    /// An incoming command is lost (link impairment).
    fn command_lost(&mut self) -> bool {
        false
    }
    /// Whether the board lets currents flow (the ECB's `EnableCurrents`; always on UDP).
    fn outputs_enabled(&self) -> bool {
        true
    }
    /// The board's heartbeat timeout as a service set it (ms).
    fn heartbeat_timeout_ms(&self) -> Option<u16> {
        None
    }
    /// The board's current limit as a service set it (A).
    fn max_current_a(&self) -> Option<f64> {
        None
    }
    /// The command just received comes from another source than the session's (UDP: a
    /// new address and port — another emns): true once per change.
    fn new_source(&mut self) -> bool {
        false
    }
    /// Send a driver status to whoever commands.
    fn status(&mut self, st: &Status, now_ns: u64);
    /// Publish a motion-capture frame.
    fn frame(&mut self, f: &Frame, now_ns: u64);
    /// Publish the previous frame again, unchanged (frozen motion capture).
    fn repeat_frame(&mut self, now_ns: u64);
    /// Send what is due (delayed packets).
    fn flush(&mut self, _now_ns: u64) {}
    /// Where the links go, for the first log line.
    fn describe(&self) -> String;
}

/// The UDP protocol's side of the emulator.
pub struct UdpIo {
    sock: UdpSocket,
    link: Link,
    peer: Option<SocketAddr>,
    source_changed: bool,
    mocap_to: SocketAddr,
    driver_bind: SocketAddr,
    last_frame: Option<([u8; MAX_PACKET], usize)>,
    buf: [u8; 2048],
    out: [u8; MAX_PACKET],
}

impl UdpIo {
    /// Listen on `cfg.driver_bind`, send frames to `cfg.mocap_to`, impair per `cfg.faults`.
    pub fn bind(cfg: &EmulatorConfig) -> Result<UdpIo, String> {
        let sock = UdpSocket::bind(cfg.driver_bind)
            .map_err(|e| format!("rig-emulator: cannot listen on {}: {e}", cfg.driver_bind))?;
        sock.set_nonblocking(true)
            .map_err(|e| format!("rig-emulator: {e}"))?;
        let out_sock = sock.try_clone().map_err(|e| format!("rig-emulator: {e}"))?;
        Ok(UdpIo {
            sock,
            link: Link {
                sock: out_sock,
                imp: Impairment::new(cfg.faults.clone(), cfg.seed),
                queue: Vec::with_capacity(256),
                held: None,
            },
            peer: None,
            source_changed: false,
            mocap_to: cfg.mocap_to,
            driver_bind: cfg.driver_bind,
            last_frame: None,
            buf: [0; 2048],
            out: [0; MAX_PACKET],
        })
    }
}

impl EmulatorIo for UdpIo {
    fn recv(&mut self) -> Option<Incoming> {
        let (len, from) = self.sock.recv_from(&mut self.buf).ok()?;
        Some(match protocol::decode(&self.buf[..len]) {
            Ok(Packet::Command(c)) => {
                self.source_changed = self.peer.is_some_and(|p| p != from);
                self.peer = Some(from);
                Incoming::Command(c)
            }
            Ok(Packet::Release(r)) => Incoming::Release(r.agent),
            _ => Incoming::Rejected,
        })
    }
    fn command_lost(&mut self) -> bool {
        self.link.imp.command_lost()
    }
    fn new_source(&mut self) -> bool {
        std::mem::take(&mut self.source_changed)
    }
    fn status(&mut self, st: &Status, now_ns: u64) {
        if let Some(to) = self.peer {
            let len = protocol::encode_status(&mut self.out, st);
            self.link.send(to, &self.out[..len], now_ns, false);
        }
    }
    fn frame(&mut self, f: &Frame, now_ns: u64) {
        let len = protocol::encode_frame(&mut self.out, f);
        let mut keep = [0u8; MAX_PACKET];
        keep[..len].copy_from_slice(&self.out[..len]);
        self.last_frame = Some((keep, len));
        self.link
            .send(self.mocap_to, &self.out[..len], now_ns, true);
    }
    fn repeat_frame(&mut self, now_ns: u64) {
        if let Some((b, len)) = &self.last_frame {
            self.link.send(self.mocap_to, &b[..*len], now_ns, true);
        }
    }
    fn flush(&mut self, now_ns: u64) {
        self.link.flush(now_ns);
    }
    fn describe(&self) -> String {
        format!(
            "driver on {} · frames to {}",
            self.driver_bind, self.mocap_to
        )
    }
}

/// Run the emulator behind the UDP protocol until `stop` is set or the duration has passed.
pub fn run(
    cfg: &EmulatorConfig,
    stop: &AtomicBool,
    log: &mut dyn FnMut(&str),
) -> Result<EmulatorSummary, String> {
    let mut io = UdpIo::bind(cfg)?;
    run_with(cfg, &mut io, stop, log)
}

/// Run the emulator over any links.
pub fn run_with(
    cfg: &EmulatorConfig,
    io: &mut dyn EmulatorIo,
    stop: &AtomicBool,
    log: &mut dyn FnMut(&str),
) -> Result<EmulatorSummary, String> {
    let mut fast = cfg.setup.clone();
    fast.system.control_rate_hz = cfg.physics_hz;
    let na = fast.agents.len();
    let mut rig = Rig::new(
        &fast,
        cfg.true_model.clone(),
        SimOptions {
            seed: cfg.seed,
            mocap_latency_s: cfg.mocap_latency_s,
            noise_rad: cfg.noise_rad,
            release_at_s: vec![f64::INFINITY; na],
            ..SimOptions::default()
        },
    );
    let sys = &cfg.setup.system;
    let n = sys.coils.len().min(MAX_COILS);
    let limits: Vec<f64> = sys.coils.iter().map(|c| c.hardware_limit()).collect();
    let step_s = 1.0 / cfg.physics_hz;
    let (report, _hold) = enter(&cfg.rt);
    log(&format!(
        "emulator: {} ({} coils, {} agents) · {} · frames at {} Hz · physics {} Hz · {}",
        cfg.setup.name,
        n,
        na,
        io.describe(),
        cfg.mocap_hz,
        cfg.physics_hz,
        report.summary()
    ));
    let mono0 = mono_ns();
    let unix0 = protocol::unix_ns();
    let unix_now = || unix0 + (mono_ns() - mono0);
    let mut pacer = Pacer::new(step_s, cfg.rt.spin_s);
    let mut sum = EmulatorSummary::default();
    let mut target = vec![0.0f64; n];
    let mut peer = false;
    let mut applied_seq = 0u64;
    let mut last_cmd_ns: Option<u64> = None;
    let mut ended = false;
    let mut board_enabled = io.outputs_enabled();
    let mut cmd_timeout_ms = cfg.driver_timeout_ms;
    let mut faults = 0u32;
    let mut latched = 0u32;
    let mut heartbeat = 0u32;
    let mut last_status_ns = 0u64;
    let mut t0_ns: Option<u64> = None;
    let mut frame_no = 0u64;
    let frame_every_ns = (1e9 / cfg.mocap_hz) as u64;
    // frames are taken on the physics clock: after a stall of this process the physics
    // catches up in a burst, and the frames of that burst carry the capture times of the
    // states they show (a camera does not stall; its frames only arrive late)
    let step_ns = (step_s * 1e9).round() as u64;
    let mut phys_ns = mono0;
    let mut next_frame_ns = mono0;
    let mut have_frame = false;
    let mut thermal = vec![0.0f64; n];
    let mut temps = [25.0f32; MAX_COILS];
    let mut zeroing: Option<(u64, f64)> = None; // (zeroed at, |i|max then)
    let scene_every_ns = (1e9 / SCENE_HZ) as u64;
    let mut next_scene_ns = mono0;
    let end_ns = cfg.duration_s.map(|d| mono0 + (d * 1e9) as u64);
    let silent_from = cfg.faults.driver_silent_s;
    let send_status = |io: &mut dyn EmulatorIo, st: &Status, now: u64, t_run: Option<f64>| {
        if silent_from.is_some_and(|s| t_run.is_some_and(|t| t >= s)) {
            return;
        }
        io.status(st, now);
    };
    while !stop.load(Ordering::Relaxed) && end_ns.is_none_or(|e| mono_ns() < e) {
        let now = mono_ns();
        let t_run = t0_ns.map(|t0| (now - t0) as f64 * 1e-9);
        // the driver link
        while let Some(incoming) = io.recv() {
            match incoming {
                Incoming::Command(c) => {
                    if io.command_lost() {
                        continue;
                    }
                    // a new session (after END, or from another source): its numbers start over
                    if (ended && !c.end) || io.new_source() {
                        if applied_seq > 0 {
                            log("emulator: a new session: its sequence numbers start over");
                        }
                        applied_seq = 0;
                        ended = false;
                    }
                    if c.header.seq <= applied_seq || c.n_coils != n {
                        sum.commands_rejected += 1;
                        continue;
                    }
                    if t0_ns.is_none() {
                        t0_ns = Some(now);
                        log("emulator: first command (t = 0 of the fault schedule)");
                    }
                    peer = true;
                    applied_seq = c.header.seq;
                    // the session's last command: outputs off, no timeout armed, emns gone
                    last_cmd_ns = (!c.end).then_some(now);
                    if c.end && !ended {
                        ended = true;
                        // as the lab's operator does: the pendulums back into the hand
                        for k in 0..na {
                            rig.hold(k);
                        }
                        log("emulator: emns ended its session (outputs off); the hand holds every pendulum again");
                    }
                    cmd_timeout_ms = cfg
                        .driver_timeout_ms
                        .min(c.timeout_ms.max(1))
                        .min(io.heartbeat_timeout_ms().unwrap_or(u16::MAX).max(1));
                    if faults & fault::TIMEOUT != 0 {
                        faults &= !fault::TIMEOUT;
                        log("emulator: commands again after a timeout");
                    }
                    faults &= !fault::CLAMPED;
                    let off = !c.enable || latched != 0 || !io.outputs_enabled();
                    let board_limit = io.max_current_a().unwrap_or(f64::INFINITY);
                    for k in 0..n {
                        let v = f64::from(c.currents_a[k]);
                        let v = if v.is_finite() { v } else { 0.0 };
                        let lim = limits[k].min(board_limit);
                        if v.abs() > lim {
                            faults |= fault::CLAMPED;
                        }
                        target[k] = if off { 0.0 } else { v.clamp(-lim, lim) };
                    }
                    sum.commands += 1;
                    heartbeat = heartbeat.wrapping_add(1);
                    let st = status(
                        &rig,
                        n,
                        applied_seq,
                        heartbeat,
                        faults | latched,
                        !off,
                        &temps,
                        unix_now(),
                    );
                    send_status(io, &st, now, t_run);
                    last_status_ns = now;
                }
                Incoming::Release(agent) => {
                    let k = agent as usize;
                    if k < na {
                        rig.release(k);
                        log(&format!(
                            "emulator: the hand releases agent `{}`",
                            cfg.setup.agents[k].name
                        ));
                    }
                }
                Incoming::Rejected => sum.commands_rejected += 1,
            }
        }
        // the board's enable (ROS: EnableCurrents): off ends a session, on begins one
        let enabled = io.outputs_enabled();
        if enabled != board_enabled {
            board_enabled = enabled;
            if enabled {
                applied_seq = 0;
                ended = false;
                log("emulator: the board's currents enabled (a session begins)");
            } else {
                target.fill(0.0);
                last_cmd_ns = None;
                if !ended {
                    ended = true;
                    for k in 0..na {
                        rig.hold(k);
                    }
                }
                log("emulator: the board's currents disabled (outputs off; the hand holds every pendulum again)");
            }
        }
        // the driver's command timeout (while the board's outputs are on)
        if let (Some(last), true) = (last_cmd_ns, enabled) {
            let gap_ns = now - last;
            if gap_ns > u64::from(cmd_timeout_ms) * 1_000_000 && faults & fault::TIMEOUT == 0 {
                faults |= fault::TIMEOUT;
                let imax = rig.currents_a().iter().fold(0.0f64, |m, i| m.max(i.abs()));
                target.fill(0.0);
                sum.timeouts += 1;
                zeroing = Some((now, imax));
                log(&format!(
                    "emulator: command timeout: outputs zeroed {:.1} ms after the last valid command (timeout {} ms), |i|max {:.3} A, unix_ns {}",
                    gap_ns as f64 * 1e-6,
                    cmd_timeout_ms,
                    imax,
                    unix_now()
                ));
            }
        }
        // scheduled driver faults (latched: the outputs stay off)
        if let Some(t) = t_run {
            if cfg.faults.driver_fault_s.is_some_and(|f| t >= f) && latched & fault::DRIVER == 0 {
                latched |= fault::DRIVER;
                target.fill(0.0);
                log(&format!(
                    "emulator: injected driver fault at t = {t:.3} s: outputs off"
                ));
            }
            if cfg.faults.overtemp_s.is_some_and(|f| t >= f)
                && latched & fault::OVER_TEMPERATURE == 0
            {
                latched |= fault::OVER_TEMPERATURE;
                target.fill(0.0);
                log(&format!(
                    "emulator: injected over-temperature of coil 0 at t = {t:.3} s: outputs off"
                ));
            }
        }
        // physics
        rig.advance(&target);
        phys_ns += step_ns;
        for k in 0..n {
            let i = rig.currents_a()[k];
            sum.peak_current_a = sum.peak_current_a.max(i.abs());
            let c = &sys.coils[k];
            let a = (-step_s / c.thermal_time_constant_s).exp();
            thermal[k] = i * i + (thermal[k] - i * i) * a;
            temps[k] = (25.0 + 30.0 * thermal[k] / c.continuous_current_a.powi(2)) as f32;
        }
        if let (Some(h), Some(t)) = (cfg.faults.heating_s, t_run) {
            if t >= h {
                temps[0] += (super::faults::HEATING_C_PER_S * (t - h)) as f32;
                if f64::from(temps[0]) >= super::faults::BOARD_OVERTEMP_C
                    && latched & fault::OVER_TEMPERATURE == 0
                {
                    latched |= fault::OVER_TEMPERATURE;
                    target.fill(0.0);
                    log(&format!(
                        "emulator: coil 0 at {:.1} °C at t = {t:.3} s: the board's own over-temperature latch, outputs off",
                        temps[0]
                    ));
                }
            }
        }
        if latched & fault::OVER_TEMPERATURE != 0 {
            temps[0] = temps[0].max(super::faults::BOARD_OVERTEMP_C as f32);
        }
        if let Some((at, imax)) = zeroing {
            let now_max = rig.currents_a().iter().fold(0.0f64, |m, i| m.max(i.abs()));
            if now_max <= 0.01 * imax.max(1e-3) {
                log(&format!(
                    "emulator: coil currents below 1 % ({:.4} A) {:.1} ms after the zeroing",
                    now_max,
                    (mono_ns() - at) as f64 * 1e-6
                ));
                zeroing = None;
            }
        }
        if let Some(tx) = &cfg.scene {
            if phys_ns >= next_scene_ns {
                next_scene_ns += scene_every_ns;
                let _ = tx.try_send(scene_sample(
                    &rig,
                    &cfg.setup,
                    (phys_ns - mono0) as f64 * 1e-9,
                ));
            }
        }
        // motion capture
        if phys_ns >= next_frame_ns {
            next_frame_ns += frame_every_ns;
            frame_no += 1;
            let in_window = |w: Option<super::faults::Window>| {
                t_run.is_some_and(|t| w.is_some_and(|w| w.contains(t)))
            };
            if in_window(cfg.faults.dropout) {
                // nothing this frame
            } else if in_window(cfg.faults.freeze) && have_frame {
                io.repeat_frame(now);
            } else {
                let mut f = Frame::empty();
                f.header = Header {
                    kind: 0,
                    seq: frame_no,
                    stamp_ns: unix0 + (phys_ns - mono0) - (cfg.mocap_latency_s * 1e9) as u64,
                    sent_ns: unix_now(),
                };
                for k in 0..na {
                    let m = rig.measure(k);
                    let a = &cfg.setup.agents[k];
                    let na_ = dipole_axis(m[0], m[1]);
                    let np = dipole_axis(m[2], m[3]);
                    let pivot = rig.pivot(k);
                    let tip = pivot + na_ * a.agent.magnet_lever_m;
                    for (j, (id, n_, p)) in [
                        (a.mocap_bodies[0], na_, pivot),
                        (a.mocap_bodies[1], np, tip),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        let lost = cfg
                            .faults
                            .body_lost
                            .is_some_and(|(b, w)| b == id && t_run.is_some_and(|t| w.contains(t)));
                        f.bodies[2 * k + j] = Body {
                            id,
                            valid: !lost,
                            position_m: [p.x, p.y, p.z],
                            quat_wxyz: quat_for_axis(&n_),
                        };
                    }
                }
                f.n_bodies = 2 * na;
                io.frame(&f, now);
                have_frame = true;
                sum.frames += 1;
            }
        }
        // heartbeat
        if peer && !ended && now - last_status_ns > 10_000_000 {
            heartbeat = heartbeat.wrapping_add(1);
            let on = target.iter().any(|&v| v != 0.0);
            let st = status(
                &rig,
                n,
                applied_seq,
                heartbeat,
                faults | latched,
                on,
                &temps,
                unix_now(),
            );
            send_status(io, &st, now, t_run);
            last_status_ns = now;
        }
        io.flush(mono_ns());
        if pacer.wait() > step_s {
            sum.late_steps += 1;
        }
    }
    log(&format!(
        "emulator: stopped: {} commands applied, {} rejected, {} frames, {} timeouts, peak |i| {:.3} A, {} late steps",
        sum.commands, sum.commands_rejected, sum.frames, sum.timeouts, sum.peak_current_a, sum.late_steps
    ));
    Ok(sum)
}

/// The rig's true state as a tick: true angles (also as the measurement), magnets, the
/// drivers' actual currents; `t_s` from the emulator's start.
fn scene_sample(rig: &Rig, setup: &Setup, t_s: f64) -> crate::runtime::sample::TickSample {
    use crate::runtime::sample::{TickSample, SAMPLE_MAX_AGENTS};
    let i = rig.currents_a();
    let mut s = TickSample {
        t_s,
        n_agents: rig.n_agents().min(SAMPLE_MAX_AGENTS),
        n_coils: i.len().min(crate::magnetics::mpem::MAX_COILS),
        ..TickSample::default()
    };
    s.cmd_a[..s.n_coils].copy_from_slice(&i[..s.n_coils]);
    s.meas_a = s.cmd_a;
    for k in 0..s.n_agents {
        let a = &mut s.agents[k];
        a.true_rad = rig.true_angles(k);
        a.meas_rad = a.true_rad;
        let lever = setup.agents[k].agent.magnet_lever_m;
        let m = rig.pivot(k) + lever * dipole_axis(a.true_rad[0], a.true_rad[1]);
        a.magnet_m = [m.x, m.y, m.z];
        a.released = rig.released(k);
        a.active = true;
    }
    s
}

fn status(
    rig: &Rig,
    n: usize,
    applied_seq: u64,
    heartbeat: u32,
    faults: u32,
    enabled: bool,
    temps: &[f32; MAX_COILS],
    now_ns: u64,
) -> Status {
    let mut currents_a = [0f32; MAX_COILS];
    for (c, i) in currents_a.iter_mut().zip(rig.currents_a()) {
        *c = *i as f32;
    }
    Status {
        header: Header {
            kind: 0,
            seq: u64::from(heartbeat),
            stamp_ns: now_ns,
            sent_ns: now_ns,
        },
        applied_seq,
        heartbeat,
        faults,
        enabled,
        n_coils: n,
        currents_a,
        temperatures_c: Some(*temps),
    }
}
