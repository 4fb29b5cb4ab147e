//! The UDP backend: coil drivers and motion capture on the lab network (`docs/protocol.md`).
//!
//! Per tick, without allocating and without blocking: drain the motion-capture socket
//! keeping the newest frame by number, turn each agent's two rigid bodies into angles
//! ([`super::mocap`]), drain the driver socket (statuses: measured currents, faults,
//! heartbeat), then — after the runtime's controller and safety — send one command.
//!
//! Time: the backend clock is CLOCK_MONOTONIC since the backend started. A frame's age is
//! judged from its arrival; a frame whose capture time (sender's CLOCK_REALTIME) is more
//! than `max_latency_s` before its arrival is rejected as late, so a delayed link looks
//! stale to the safety monitor instead of feeding it old poses. When the two clocks are
//! plainly not synchronised (capture after arrival, or seconds apart) the latency check is
//! skipped and the link report says so.
//!
//! Invariants: the driver is told `driver_timeout_ms` with every command (it zeroes its
//! outputs when commands stop, so a dead emns cannot leave coils on); from the first
//! command to the last the driver hears one every control period — the tick's while the
//! loop runs, the [`Keepalive`]'s disabled zero commands before and after it — so its
//! timeout trips only when emns dies or the link breaks; dropping the backend ends the
//! session with disabled zero commands flagged END; a driver fault bit or a silent driver
//! is an error of `read` (the runtime stops, ramping down).

use super::keepalive::Keepalive;
use super::mocap::angles_of_quat;
use super::protocol::{self, fault, flag, Header, Packet, MAX_PACKET};
use crate::config::setup::Setup;
use crate::runtime::backend::{Backend, BackendError, Clock, Measurement, SimBackend};
use crate::runtime::realtime::mono_ns;
use nalgebra::Vector3;
use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Settings of the UDP backend (`--rig udp:driver=HOST:PORT,mocap=[ADDR:]PORT,…`).
#[derive(Clone, Debug, PartialEq)]
pub struct UdpConfig {
    /// The driver bridge's address.
    pub driver: SocketAddr,
    /// Where emns listens for motion-capture frames.
    pub mocap_bind: SocketAddr,
    /// The driver zeroes its outputs when no valid command arrived for this long (ms).
    pub driver_timeout_ms: u16,
    /// No status from the driver for this long → link lost (s).
    pub link_timeout_s: f64,
    /// Frames older than this on arrival (capture → arrival) are rejected (s).
    pub max_latency_s: f64,
    /// Staleness budget of the safety monitor on this backend (s): the longest gap between
    /// frames the controller rides through on its last measurement.
    pub stale_s: f64,
    /// How long to wait at the start for the driver's first status and the first frame (s).
    pub connect_timeout_s: f64,
}

impl UdpConfig {
    /// Parse `driver=HOST:PORT,mocap=[ADDR:]PORT[,timeout_ms=50][,link_ms=100]
    /// [,max_latency_ms=20][,stale_ms=20][,connect_s=3]` (the part after `udp:`).
    pub fn parse(spec: &str, period_s: f64) -> Result<UdpConfig, String> {
        let mut driver = None;
        let mut mocap = None;
        let mut c = UdpConfig {
            driver: SocketAddr::from(([127, 0, 0, 1], 0)),
            mocap_bind: SocketAddr::from(([0, 0, 0, 0], 0)),
            driver_timeout_ms: 50,
            link_timeout_s: 0.1,
            max_latency_s: 4.0 * period_s,
            stale_s: 4.0 * period_s,
            connect_timeout_s: 3.0,
        };
        const RIG: &str = "udp rig";
        let ms = |k: &str, v: &str| super::spec::positive(RIG, k, v, " of ms");
        for (k, v) in super::spec::pairs(RIG, spec, "driver=HOST:PORT,mocap=PORT")? {
            match k {
                "driver" => driver = Some(resolve(v, "driver")?),
                "mocap" => {
                    mocap = Some(match v.parse::<u16>() {
                        Ok(p) => SocketAddr::from(([0, 0, 0, 0], p)),
                        Err(_) => resolve(v, "mocap")?,
                    })
                }
                "timeout_ms" => {
                    let t = ms(k, v)?;
                    if t > 1000.0 {
                        return Err(format!(
                            "udp rig: timeout_ms={v} — the driver timeout must be at most 1000 ms (default 50)"
                        ));
                    }
                    c.driver_timeout_ms = t.round() as u16;
                }
                "link_ms" => c.link_timeout_s = 1e-3 * ms(k, v)?,
                "max_latency_ms" => c.max_latency_s = 1e-3 * ms(k, v)?,
                "stale_ms" => c.stale_s = 1e-3 * ms(k, v)?,
                "connect_s" => c.connect_timeout_s = ms(k, v)?,
                _ => {
                    return Err(super::spec::unknown(
                        RIG,
                        k,
                        &[
                            "driver",
                            "mocap",
                            "timeout_ms",
                            "link_ms",
                            "max_latency_ms",
                            "stale_ms",
                            "connect_s",
                        ],
                    ))
                }
            }
        }
        c.driver = driver.ok_or("udp rig: driver=HOST:PORT is missing")?;
        c.mocap_bind = mocap.ok_or("udp rig: mocap=PORT is missing")?;
        Ok(c)
    }
}

fn resolve(v: &str, what: &str) -> Result<SocketAddr, String> {
    v.to_socket_addrs()
        .map_err(|e| format!("udp rig: {what}={v}: {e} — write HOST:PORT"))?
        .next()
        .ok_or_else(|| format!("udp rig: {what}={v} resolves to no address"))
}

/// Counters of the two links.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkCounters {
    /// Frames accepted.
    pub frames: u64,
    /// Frames not newer than the newest (duplicates, reordered).
    pub frames_old: u64,
    /// Frames rejected as late (capture → arrival over the budget).
    pub frames_late: u64,
    /// Statuses accepted.
    pub statuses: u64,
    /// Datagrams rejected by the decoder (CRC, version, length, …).
    pub rejected: u64,
    /// Commands sent.
    pub commands: u64,
    /// Send errors.
    pub send_errors: u64,
}

/// The UDP backend.
pub struct UdpBackend {
    cfg: UdpConfig,
    driver: UdpSocket,
    mocap: UdpSocket,
    period_s: f64,
    mono0_ns: u64,
    unix0_ns: u64,
    bodies: Vec<[u16; 2]>,
    pivots: Vec<Vector3<f64>>,
    released: Vec<bool>,
    angles: Vec<[f64; 4]>,
    agent_stamp_s: Vec<f64>,
    /// Per agent: capture stamp of its frame (s since `unix0_ns` on the sender's clock).
    agent_capture_s: Vec<f64>,
    newest_frame: u64,
    frame_arrival_s: f64,
    /// The kernel's arrival stamp of the newest frame (CLOCK_MONOTONIC ns; 0: none).
    frame_arrival_ns: u64,
    frame_capture_ns: u64,
    frame_used_ns: u64,
    latency_s: f64,
    frame_age_s: f64,
    /// The commands' sequence number, shared with the heartbeat (which sends only while the
    /// tick does not: the numbers stay in order on the wire).
    cmd_seq: Arc<AtomicU64>,
    keepalive: Keepalive,
    last_cmd: Vec<f64>,
    measured: Vec<f64>,
    /// The coil temperatures the driver's statuses carry (no drive temperatures).
    temperatures: crate::runtime::backend::Temperatures,
    /// The hottest coil a status reported (°C; −∞ before the first).
    coil_temp_max_c: f64,
    faults: u32,
    faults_seen: u32,
    last_status_s: f64,
    applied_seq: u64,
    clocks_unsynced: bool,
    prev_drain_unix_ns: u64,
    counters: LinkCounters,
    buf: [u8; 2048],
    out: [u8; MAX_PACKET],
}

impl UdpBackend {
    /// Bind the sockets, announce emns to the driver with a disabled zero command and wait
    /// (at most `connect_timeout_s`) for its first status and a first frame with every
    /// agent's bodies. Errors name what is missing and how to fix it.
    pub fn connect(cfg: UdpConfig, setup: &Setup) -> Result<UdpBackend, String> {
        let n = setup.system.coils.len();
        let any = if cfg.driver.is_ipv4() {
            SocketAddr::from(([0, 0, 0, 0], 0))
        } else {
            SocketAddr::from(([0u16; 8], 0))
        };
        let driver = UdpSocket::bind(any).map_err(|e| format!("udp rig: cannot bind: {e}"))?;
        driver
            .connect(cfg.driver)
            .map_err(|e| format!("udp rig: driver {}: {e}", cfg.driver))?;
        let mocap = UdpSocket::bind(cfg.mocap_bind).map_err(|e| {
            format!(
                "udp rig: cannot listen for motion capture on {}: {e} — is another emns running? choose another mocap=PORT",
                cfg.mocap_bind
            )
        })?;
        for s in [&driver, &mocap] {
            s.set_nonblocking(true)
                .map_err(|e| format!("udp rig: {e}"))?;
        }
        // the frames' arrival, for the tick's phase lock (without it: no lock)
        super::rxstamp::enable(&mocap);
        let na = setup.agents.len();
        let period_s = 1.0 / setup.system.control_rate_hz;
        let (mono0_ns, unix0_ns) = (mono_ns(), protocol::unix_ns());
        let cmd_seq = Arc::new(AtomicU64::new(0));
        let keepalive = {
            let sock = driver.try_clone().map_err(|e| format!("udp rig: {e}"))?;
            let seq = cmd_seq.clone();
            let timeout_ms = cfg.driver_timeout_ms;
            let zero = vec![0.0; n];
            let mut out = [0u8; MAX_PACKET];
            Keepalive::start("emns-udp-heartbeat", period_s, move || {
                let now = unix0_ns + (mono_ns() - mono0_ns);
                let h = Header {
                    kind: 0,
                    seq: seq.fetch_add(1, Ordering::Relaxed) + 1,
                    stamp_ns: now,
                    sent_ns: now,
                };
                let len = protocol::encode_command(&mut out, &h, 0, timeout_ms, &zero);
                let _ = sock.send(&out[..len]);
            })
            .map_err(|e| format!("udp rig: {e}"))?
        };
        let mut b = UdpBackend {
            period_s,
            mono0_ns,
            unix0_ns,
            bodies: setup.agents.iter().map(|a| a.mocap_bodies).collect(),
            pivots: setup.agents.iter().map(|a| a.pivot_m).collect(),
            released: vec![false; na],
            angles: vec![[0.0; 4]; na],
            agent_stamp_s: vec![f64::NEG_INFINITY; na],
            agent_capture_s: vec![0.0; na],
            newest_frame: 0,
            frame_arrival_s: f64::NEG_INFINITY,
            frame_arrival_ns: 0,
            frame_capture_ns: 0,
            frame_used_ns: 0,
            latency_s: f64::NAN,
            frame_age_s: f64::NAN,
            cmd_seq,
            keepalive,
            last_cmd: vec![0.0; n],
            measured: vec![0.0; n],
            temperatures: crate::runtime::backend::Temperatures {
                readings: 0,
                coil_c: vec![f64::NAN; n],
                drive_c: Vec::new(),
            },
            coil_temp_max_c: f64::NEG_INFINITY,
            faults: 0,
            faults_seen: 0,
            last_status_s: f64::NEG_INFINITY,
            applied_seq: 0,
            clocks_unsynced: false,
            prev_drain_unix_ns: 0,
            counters: LinkCounters::default(),
            buf: [0; 2048],
            out: [0; MAX_PACKET],
            driver,
            mocap,
            cfg,
        };
        let t_end = b.now_s() + b.cfg.connect_timeout_s;
        // the heartbeat announces emns (disabled zero commands at the control rate)
        loop {
            std::thread::sleep(std::time::Duration::from_millis(2));
            b.drain();
            let status = b.counters.statuses > 0;
            let tracked = b.agent_stamp_s.iter().all(|s| s.is_finite());
            if status && tracked {
                break;
            }
            if b.now_s() > t_end {
                let mut missing = Vec::new();
                if !status {
                    missing.push(format!(
                        "no status from the driver at {} — is the bridge (or `emns rig-emulator`) running there?",
                        b.cfg.driver
                    ));
                }
                if !tracked {
                    let which: Vec<String> = setup
                        .agents
                        .iter()
                        .zip(&b.agent_stamp_s)
                        .filter(|(_, s)| !s.is_finite())
                        .map(|(a, _)| {
                            format!(
                                "`{}` (bodies {} and {})",
                                a.name, a.mocap_bodies[0], a.mocap_bodies[1]
                            )
                        })
                        .collect();
                    missing.push(format!(
                        "no motion-capture frame on {} tracking {} ({} frames seen) — check mocap=PORT and the setup's mocap_bodies",
                        b.cfg.mocap_bind,
                        which.join(", "),
                        b.counters.frames
                    ));
                }
                return Err(format!(
                    "udp rig: after {:.1} s: {}",
                    b.cfg.connect_timeout_s,
                    missing.join("; ")
                ));
            }
        }
        if b.measured.len() != n {
            return Err(format!(
                "udp rig: the driver reports {} coils, setup {} has {n}",
                b.measured.len(),
                setup.name
            ));
        }
        Ok(b)
    }

    /// The settings.
    pub fn config(&self) -> &UdpConfig {
        &self.cfg
    }

    /// The link counters.
    pub fn counters(&self) -> LinkCounters {
        self.counters
    }

    fn now_s(&self) -> f64 {
        (mono_ns() - self.mono0_ns) as f64 * 1e-9
    }

    fn unix_now_ns(&self) -> u64 {
        self.unix0_ns + (mono_ns() - self.mono0_ns)
    }

    fn send(&mut self, currents_a: &[f64], flags: u8) {
        let now = self.unix_now_ns();
        let h = Header {
            kind: 0,
            seq: self.cmd_seq.fetch_add(1, Ordering::Relaxed) + 1,
            stamp_ns: now,
            sent_ns: now,
        };
        let n = protocol::encode_command(
            &mut self.out,
            &h,
            flags,
            self.cfg.driver_timeout_ms,
            currents_a,
        );
        match self.driver.send(&self.out[..n]) {
            Ok(_) => self.counters.commands += 1,
            Err(_) => self.counters.send_errors += 1,
        }
    }

    fn on_frame(
        &mut self,
        f: &protocol::Frame,
        arrival_s: f64,
        arrival_unix_ns: u64,
        kernel_ns: Option<u64>,
    ) {
        if f.header.seq <= self.newest_frame {
            self.counters.frames_old += 1;
            return;
        }
        let lat_s = (arrival_unix_ns as f64 - f.header.stamp_ns as f64) * 1e-9;
        // the datagram arrived at some time after the previous drain: judge its lateness by
        // that lower bound, not by when this tick happened to read it
        let lat_lower_s =
            (self.prev_drain_unix_ns as f64 - f.header.stamp_ns as f64).max(0.0) * 1e-9;
        if !(-1e-3..=5.0).contains(&lat_s) {
            // the sender's clock is not this machine's: judge by arrival only
            self.clocks_unsynced = true;
        } else if lat_lower_s > self.cfg.max_latency_s {
            self.counters.frames_late += 1;
            return;
        }
        self.newest_frame = f.header.seq;
        self.counters.frames += 1;
        self.frame_arrival_ns = kernel_ns.unwrap_or(0);
        self.frame_arrival_s = arrival_s;
        self.frame_capture_ns = f.header.stamp_ns;
        let capture_s = f.header.stamp_ns.wrapping_sub(self.unix0_ns) as i64 as f64 * 1e-9;
        for k in 0..self.bodies.len() {
            let [ia, ip] = self.bodies[k];
            let pose = |id: u16| {
                f.body(id)
                    .filter(|b| b.valid)
                    .and_then(|b| angles_of_quat(b.quat_wxyz))
            };
            if let (Some((a, b)), Some((p, t))) = (pose(ia), pose(ip)) {
                self.angles[k] = [a, b, p, t];
                self.agent_stamp_s[k] = arrival_s;
                self.agent_capture_s[k] = capture_s;
            }
        }
    }

    fn on_status(&mut self, s: &protocol::Status, arrival_s: f64) {
        self.counters.statuses += 1;
        self.last_status_s = arrival_s;
        self.applied_seq = self.applied_seq.max(s.applied_seq);
        self.faults = s.faults;
        self.faults_seen |= s.faults;
        if s.n_coils != self.measured.len() {
            self.measured.resize(s.n_coils, 0.0);
        }
        for (m, v) in self.measured.iter_mut().zip(&s.currents_a) {
            *m = f64::from(*v);
        }
        if let Some(t) = &s.temperatures_c {
            self.temperatures.readings += 1;
            for (m, v) in self.temperatures.coil_c.iter_mut().zip(t) {
                *m = f64::from(*v);
                self.coil_temp_max_c = self.coil_temp_max_c.max(*m);
            }
        }
    }

    /// Read every datagram waiting on both sockets.
    fn drain(&mut self) {
        let started = self.unix_now_ns();
        loop {
            match super::rxstamp::recv(&self.mocap, &mut self.buf) {
                Ok((n, kernel_ns)) => {
                    let (arr_s, arr_ns) = (self.now_s(), self.unix_now_ns());
                    match protocol::decode(&self.buf[..n]) {
                        Ok(Packet::Frame(f)) => self.on_frame(&f, arr_s, arr_ns, kernel_ns),
                        _ => self.counters.rejected += 1,
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => {
                    self.counters.rejected += 1;
                    break;
                }
            }
        }
        self.prev_drain_unix_ns = started;
        // until nothing is waiting, or the driver's port is closed (ICMP port unreachable):
        // the status timeout judges the link
        while let Ok(n) = self.driver.recv(&mut self.buf) {
            let arr_s = self.now_s();
            match protocol::decode(&self.buf[..n]) {
                Ok(Packet::Status(s)) => self.on_status(&s, arr_s),
                _ => self.counters.rejected += 1,
            }
        }
    }
}

impl Backend for UdpBackend {
    fn clock(&self) -> Clock {
        Clock::Wall
    }
    fn period_s(&self) -> f64 {
        self.period_s
    }
    fn time_s(&self) -> f64 {
        self.now_s()
    }
    fn read(&mut self, out: &mut Measurement) -> Result<(), BackendError> {
        self.drain();
        out.stamp_s = self.frame_arrival_s;
        out.seq = self.newest_frame;
        for k in 0..self.angles.len() {
            out.angles_rad[k] = self.angles[k];
            out.pivots_m[k] = self.pivots[k];
            out.released[k] = self.released[k];
            out.agent_stamp_s[k] = self.agent_stamp_s[k];
            out.agent_capture_s[k] = self.agent_capture_s[k];
        }
        // capture stamps are Unix time since `unix0_ns`, as is this clock
        out.capture_clock_s = if self.clocks_unsynced {
            f64::NAN
        } else {
            self.now_s()
        };
        if self.faults & fault::STOPPING != 0 {
            return Err(BackendError::Driver(format!(
                "the driver reports {} (fault bits {:#06x})",
                fault::describe(self.faults),
                self.faults
            )));
        }
        let silent = self.now_s() - self.last_status_s;
        if silent > self.cfg.link_timeout_s {
            return Err(BackendError::Link(format!(
                "no status from the driver at {} for {:.0} ms",
                self.cfg.driver,
                1e3 * silent
            )));
        }
        Ok(())
    }
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError> {
        self.last_cmd.copy_from_slice(currents_a);
        let enable = currents_a.iter().any(|&i| i != 0.0);
        self.keepalive.ticking();
        self.send(currents_a, if enable { flag::ENABLE } else { 0 });
        self.latency_s = if self.frame_capture_ns != self.frame_used_ns && !self.clocks_unsynced {
            self.frame_used_ns = self.frame_capture_ns;
            // the kernel's arrival stamp on this backend's Unix timeline
            self.frame_age_s = if self.frame_arrival_ns > self.mono0_ns {
                let arrival_unix = self.unix0_ns + (self.frame_arrival_ns - self.mono0_ns);
                (arrival_unix as f64 - self.frame_capture_ns as f64) * 1e-9
            } else {
                f64::NAN
            };
            (self.unix_now_ns() as f64 - self.frame_capture_ns as f64) * 1e-9
        } else {
            f64::NAN
        };
        Ok(())
    }
    fn last_command(&self) -> &[f64] {
        &self.last_cmd
    }
    fn measured_currents_a(&self) -> &[f64] {
        &self.measured
    }
    fn release(&mut self, k: usize) {
        self.released[k] = true;
        let now = self.unix_now_ns();
        let h = Header {
            kind: 0,
            seq: self.cmd_seq.load(Ordering::Relaxed),
            stamp_ns: now,
            sent_ns: now,
        };
        let n = protocol::encode_release(&mut self.out, &h, k as u8);
        let _ = self.driver.send(&self.out[..n]);
    }
    fn sim(&mut self) -> Option<&mut SimBackend> {
        None
    }
    fn idle(&mut self) {
        self.keepalive.idle();
    }
    fn temperatures(&self) -> Option<&crate::runtime::backend::Temperatures> {
        (self.temperatures.readings > 0).then_some(&self.temperatures)
    }
    fn arrival_ns(&self) -> Option<u64> {
        (self.frame_arrival_ns > 0).then_some(self.frame_arrival_ns)
    }
    fn frame_age_s(&self) -> f64 {
        self.frame_age_s
    }
    fn latency_s(&self) -> f64 {
        self.latency_s
    }
    fn describe(&self) -> String {
        format!(
            "udp: driver {}, motion capture on {}, driver timeout {} ms",
            self.cfg.driver, self.cfg.mocap_bind, self.cfg.driver_timeout_ms
        )
    }
    fn link_report(&self) -> Option<String> {
        let c = &self.counters;
        let mut s = format!(
            "udp link: {} frames ({} old or duplicate, {} late), {} statuses, {} rejected (CRC/version/length), {} commands sent ({} send errors), driver faults seen: {}",
            c.frames, c.frames_old, c.frames_late, c.statuses, c.rejected, c.commands, c.send_errors,
            fault::describe(self.faults_seen)
        );
        if self.coil_temp_max_c.is_finite() {
            s.push_str(&format!(
                ", hottest coil {:.1} °C (the driver's reading)",
                self.coil_temp_max_c
            ));
        }
        if self.clocks_unsynced {
            s.push_str("; motion-capture clock not synchronised with this machine's — latency judged from arrival only");
        }
        Some(s)
    }
}

impl Drop for UdpBackend {
    fn drop(&mut self) {
        // every path out ends with the outputs disabled (the runtime already ramped to zero):
        // the heartbeat stops, then the session's last commands say so
        self.keepalive.stop();
        let zero = vec![0.0; self.last_cmd.len()];
        for _ in 0..3 {
            self.send(&zero, flag::END);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rig_specs_parse_with_defaults_and_bad_ones_say_the_fix() {
        let c = UdpConfig::parse("driver=127.0.0.1:9870,mocap=9871", 0.005).expect("parses");
        assert_eq!(c.driver, SocketAddr::from(([127, 0, 0, 1], 9870)));
        assert_eq!(c.mocap_bind, SocketAddr::from(([0, 0, 0, 0], 9871)));
        assert_eq!(c.driver_timeout_ms, 50);
        assert!((c.stale_s - 0.02).abs() < 1e-12 && (c.max_latency_s - 0.02).abs() < 1e-12);
        let c = UdpConfig::parse(
            "driver=127.0.0.1:1,mocap=127.0.0.1:2,timeout_ms=20,stale_ms=40,connect_s=0.5",
            0.005,
        )
        .expect("parses");
        assert_eq!(c.mocap_bind, SocketAddr::from(([127, 0, 0, 1], 2)));
        assert_eq!(c.driver_timeout_ms, 20);
        assert!((c.stale_s - 0.04).abs() < 1e-12 && (c.connect_timeout_s - 0.5).abs() < 1e-12);
        assert!(UdpConfig::parse("mocap=1", 0.005)
            .unwrap_err()
            .contains("driver=HOST:PORT is missing"));
        assert!(
            UdpConfig::parse("driver=127.0.0.1:1,mocap=2,timeout_ms=5000", 0.005)
                .unwrap_err()
                .contains("at most 1000 ms")
        );
        assert!(
            UdpConfig::parse("driver=127.0.0.1:1,mocap=2,bogus=1", 0.005)
                .unwrap_err()
                .contains("known: driver")
        );
        assert!(crate::hw::RigSpec::parse("tcp:x", 0.005)
            .unwrap_err()
            .contains("udp:driver=HOST:PORT"));
        assert_eq!(
            crate::hw::RigSpec::parse("sim", 0.005),
            Ok(crate::hw::RigSpec::Sim)
        );
    }
}
