//! The node's tick side: pose subscribers and the currents publisher thread around the
//! [`RosBackend`] the runtime ticks. From the first currents message to the last the
//! drivers hear one every control period: the tick's while the loop runs, the
//! [`Keepalive`]'s zero currents while emns connects, computes its preflight, and after the
//! loop has ramped the coils down.

use super::graph::{Graph, Publish};
use super::slot::{CurrentsSlot, PoseSlot};
use super::wire::agent_angles;
use super::RosConfig;
use crate::config::setup::Setup;
use crate::hw::keepalive::Keepalive;
use crate::runtime::backend::{Backend, BackendError, Clock, Measurement, SimBackend};
use crate::runtime::realtime::mono_ns;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Watches the graph's centre (every 0.5 s): false once it stops answering.
fn watch(check: Box<dyn Fn() -> bool + Send>, alive: Arc<AtomicBool>, stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::Relaxed) {
        alive.store(check(), Ordering::Relaxed);
        for _ in 0..5 {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
}

fn unix_s() -> f64 {
    crate::hw::protocol::unix_ns() as f64 * 1e-9
}

/// The publisher half: a thread that publishes what the tick left in `cmd` (woken by
/// `unpark`), and zero currents when told to stop, before it returns.
struct CurrentsOut {
    cmd: Arc<CurrentsSlot>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<u64>>,
}

impl CurrentsOut {
    fn start(mut publish: Publish, n: usize, kind: &str) -> Result<CurrentsOut, String> {
        let cmd = Arc::new(CurrentsSlot::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (c2, s2) = (cmd.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("emns-ros-publish".into())
            .spawn(move || {
                let mut last = 0u64;
                let mut sent = 0u64;
                while !s2.load(Ordering::Acquire) {
                    std::thread::park_timeout(std::time::Duration::from_millis(20));
                    let (v, version) = c2.read();
                    if version != last {
                        last = version;
                        let k = (v[0] as usize).min(16);
                        publish(&v[1..1 + k]);
                        sent += 1;
                    }
                }
                // the way out: zero, published, and time for the transport to deliver it
                let zero = vec![0.0; n];
                for _ in 0..3 {
                    publish(&zero);
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                std::thread::sleep(std::time::Duration::from_millis(100));
                sent + 3
            })
            .map_err(|e| format!("{kind} rig: cannot start the publisher thread: {e}"))?;
        Ok(CurrentsOut {
            cmd,
            stop,
            thread: Some(thread),
        })
    }

    fn send(&self, currents_a: &[f64]) {
        self.cmd.write(&slot_value(currents_a));
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
    }

    /// The heartbeat: zero currents through the same slot and publisher thread, at the
    /// period while the tick does not write (the keepalive's lock orders the two writers).
    fn keepalive(&self, period_s: f64, n: usize, kind: &str) -> Result<Keepalive, String> {
        let (cmd, publisher) = (
            self.cmd.clone(),
            self.thread.as_ref().map(|t| t.thread().clone()),
        );
        let zero = slot_value(&vec![0.0; n]);
        Keepalive::start("emns-ros-heartbeat", period_s, move || {
            cmd.write(&zero);
            if let Some(t) = &publisher {
                t.unpark();
            }
        })
        .map_err(|e| format!("{kind} rig: {e}"))
    }

    fn finish(&mut self) -> u64 {
        self.stop.store(true, Ordering::Release);
        match self.thread.take() {
            Some(t) => {
                t.thread().unpark();
                t.join().unwrap_or(0)
            }
            None => 0,
        }
    }
}

/// `[n, i_0 … i_15]` of a command.
fn slot_value(currents_a: &[f64]) -> [f64; 17] {
    let mut v = [0.0; 17];
    let k = currents_a.len().min(16);
    v[0] = k as f64;
    v[1..1 + k].copy_from_slice(&currents_a[..k]);
    v
}

/// The ROS backend (ROS 1 or ROS 2: the [`Graph`] it joined).
pub struct RosBackend {
    cfg: RosConfig,
    period_s: f64,
    mono0_ns: u64,
    /// Unix time at start (s): capture stamps are kept relative to it (f64 precision).
    unix0_s: f64,
    poses: Vec<[Arc<PoseSlot>; 2]>,
    topics: Vec<[String; 2]>,
    pivots: Vec<Vector3<f64>>,
    released: Vec<bool>,
    angles: Vec<[f64; 4]>,
    agent_stamp_s: Vec<f64>,
    /// Per agent: capture stamp of its pair of poses (s since `unix0_s`).
    agent_capture_s: Vec<f64>,
    versions: Vec<[u64; 2]>,
    newest_arrival_s: f64,
    newest_stamp_unix_s: f64,
    used_stamp_unix_s: f64,
    latency_s: f64,
    frame_age_s: f64,
    seq: u64,
    last_cmd: Vec<f64>,
    measured: Vec<f64>,
    measured_slot: Option<Arc<CurrentsSlot>>,
    /// The board's newest temperatures, copied from the ECB poller's.
    temperatures: crate::runtime::backend::Temperatures,
    out: CurrentsOut,
    keepalive: Keepalive,
    /// The ECB node's safety services (none when the setup turns them off).
    ecb: Option<super::ecb::EcbLink>,
    release_pub: Option<super::graph::PublishRelease>,
    master_alive: Arc<AtomicBool>,
    master_lost_seen: bool,
    stop_watch: Arc<AtomicBool>,
    names: Vec<String>,
    /// The node (its subscriptions live as long as it).
    graph: Box<dyn Graph>,
}

impl RosBackend {
    /// Join the graph, subscribe to every agent's two pose topics (and the measured
    /// currents), advertise the currents, and wait until every pose topic has delivered.
    pub fn connect(
        cfg: RosConfig,
        setup: &Setup,
        mut graph: Box<dyn Graph>,
    ) -> Result<RosBackend, String> {
        let kind = graph.kind();
        // the two clocks' origins taken together (a frame's age compares them)
        let (mono0_ns, unix0_s) = (mono_ns(), unix_s());
        let mut poses = Vec::new();
        let mut topics = Vec::new();
        for a in &setup.agents {
            let pair = [Arc::new(PoseSlot::default()), Arc::new(PoseSlot::default())];
            for (slot, topic) in pair.iter().zip(&a.vicon_topics) {
                graph.subscribe_pose(topic, slot.clone(), mono0_ns, cfg.max_latency_s)?;
            }
            poses.push(pair);
            topics.push(a.vicon_topics.clone());
        }
        let measured_slot = if setup.ros.measured_topic.is_empty() {
            None
        } else {
            let slot = Arc::new(CurrentsSlot::default());
            graph.subscribe_measured(&setup.ros.measured_topic, slot.clone())?;
            Some(slot)
        };
        let n = setup.system.coils.len();
        let out = CurrentsOut::start(graph.currents_publisher(setup)?, n, kind)?;
        let period_s = 1.0 / setup.system.control_rate_hz;
        let keepalive = out.keepalive(period_s, n, kind)?;
        let release_pub = graph.release_publisher();
        let master_alive = Arc::new(AtomicBool::new(true));
        let stop_watch = Arc::new(AtomicBool::new(false));
        if let Some(check) = graph.liveness() {
            let (a, s) = (master_alive.clone(), stop_watch.clone());
            let _ = std::thread::Builder::new()
                .name("emns-ros-master".into())
                .spawn(move || watch(check, a, s));
        }
        let na = setup.agents.len();
        let mut b = RosBackend {
            period_s,
            mono0_ns,
            unix0_s,
            poses,
            topics,
            pivots: setup.agents.iter().map(|a| a.pivot_m).collect(),
            released: vec![false; na],
            angles: vec![[0.0; 4]; na],
            agent_stamp_s: vec![f64::NEG_INFINITY; na],
            agent_capture_s: vec![0.0; na],
            versions: vec![[0; 2]; na],
            newest_arrival_s: f64::NEG_INFINITY,
            newest_stamp_unix_s: 0.0,
            used_stamp_unix_s: 0.0,
            latency_s: f64::NAN,
            frame_age_s: f64::NAN,
            seq: 0,
            last_cmd: vec![0.0; n],
            measured: vec![0.0; n],
            measured_slot,
            temperatures: Default::default(),
            out,
            keepalive,
            ecb: None,
            release_pub,
            master_alive,
            master_lost_seen: false,
            stop_watch,
            names: setup.agents.iter().map(|a| a.name.clone()).collect(),
            graph,
            cfg,
        };
        let end =
            std::time::Instant::now() + std::time::Duration::from_secs_f64(b.cfg.connect_timeout_s);
        // the heartbeat publishes zero currents meanwhile
        loop {
            std::thread::sleep(std::time::Duration::from_millis(20));
            let missing: Vec<&str> = b
                .poses
                .iter()
                .zip(&b.topics)
                .flat_map(|(p, t)| p.iter().zip(t.iter()))
                .filter(|(slot, _)| slot.read().1 == 0)
                .map(|(_, t)| t.as_str())
                .collect();
            if missing.is_empty() {
                break;
            }
            if std::time::Instant::now() > end {
                let m = missing.join(", ");
                b.finish();
                let (bridge, list) = if kind == "ros2" {
                    (
                        "a Vicon bridge (or `emns rig-emulator --ros2`)",
                        "`ros2 topic list`",
                    )
                } else {
                    (
                        "vicon_bridge (or `emns rig-emulator --ros`)",
                        "`rostopic list`",
                    )
                };
                return Err(format!(
                    "{kind} rig: no pose on {m} within {:.1} s — is {bridge} publishing? check {list} and the setup's `vicon = [actuator, pendulum]`",
                    b.cfg.connect_timeout_s
                ));
            }
        }
        if setup.ros.services.enabled() {
            let poll = b.measured_slot.is_none();
            let (timeout, force) = (b.cfg.driver_timeout_ms, b.cfg.force);
            match super::ecb::EcbLink::connect(b.graph.as_mut(), setup, timeout, force, poll) {
                Ok(l) => b.ecb = Some(l),
                Err(e) => {
                    b.finish();
                    return Err(e);
                }
            }
        }
        Ok(b)
    }

    fn now_s(&self) -> f64 {
        (mono_ns() - self.mono0_ns) as f64 * 1e-9
    }

    /// Whether the board's GetActCurrents has answered (the measured currents come from it).
    fn polled_currents(&self) -> bool {
        self.ecb
            .as_ref()
            .is_some_and(|l| l.readings.act_answers.load(Ordering::Relaxed) > 0)
    }

    fn finish(&mut self) -> u64 {
        self.stop_watch.store(true, Ordering::Relaxed);
        // the zero blocks keep coming (the heartbeat) while the board's outputs go off, so
        // its timeout never trips between the last block and the disable
        self.keepalive.idle();
        std::thread::sleep(std::time::Duration::from_secs_f64(2.0 * self.period_s));
        if let Some(mut l) = self.ecb.take() {
            if let Err(e) = l.disarm() {
                eprintln!("warning: {} rig: {e}", self.graph.kind());
            }
        }
        self.keepalive.stop();
        self.out.finish()
    }
}

impl Backend for RosBackend {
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
        for k in 0..self.poses.len() {
            let (a, va) = self.poses[k][0].read();
            let (p, vp) = self.poses[k][1].read();
            // a consistent pair: the newest capture both bodies have (vicon_bridge stamps
            // every subject of a frame with the frame's time); when the tick falls between
            // the two messages of a frame, the earlier frame of the one ahead is used
            if va != self.versions[k][0] || vp != self.versions[k][1] {
                self.versions[k] = [va, vp];
                if let Some((angles, fresh_s, newest, stamp, capture)) = agent_angles(&a, &p) {
                    self.angles[k] = angles;
                    self.agent_capture_s[k] = capture - self.unix0_s;
                    // the agent is as fresh as the older of its two bodies
                    self.agent_stamp_s[k] = fresh_s;
                    if newest > self.newest_arrival_s {
                        self.newest_arrival_s = newest;
                        self.newest_stamp_unix_s = stamp;
                    }
                }
            }
            out.angles_rad[k] = self.angles[k];
            out.pivots_m[k] = self.pivots[k];
            out.released[k] = self.released[k];
            out.agent_stamp_s[k] = self.agent_stamp_s[k];
            out.agent_capture_s[k] = self.agent_capture_s[k];
        }
        out.stamp_s = self.newest_arrival_s;
        // capture stamps are Unix time since `unix0_s`, as is this clock
        out.capture_clock_s = self.now_s();
        out.seq = self.versions.iter().map(|v| v[0] + v[1]).sum();
        let from_service = self.ecb.as_ref().map(|l| &l.readings.currents);
        if let Some(slot) = self.measured_slot.as_deref().or(from_service) {
            let (v, version) = slot.read();
            if version > 0 {
                let k = (v[0] as usize).min(self.measured.len());
                self.measured[..k].copy_from_slice(&v[1..1 + k]);
            }
        }
        if let Some(Ok(t)) = self
            .ecb
            .as_ref()
            .map(|l| l.readings.temperatures.try_lock())
        {
            if t.readings != self.temperatures.readings {
                self.temperatures.clone_from(&t);
            }
        }
        if let Some((status, name)) = self.ecb.as_ref().and_then(|l| l.fault()) {
            return Err(BackendError::Driver(format!(
                "the ECB reports status {status:#x} ({name})"
            )));
        }
        if !self.master_alive.load(Ordering::Relaxed) {
            self.master_lost_seen = true;
        }
        Ok(())
    }
    fn temperatures(&self) -> Option<&crate::runtime::backend::Temperatures> {
        (self.temperatures.readings > 0).then_some(&self.temperatures)
    }
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError> {
        self.last_cmd.copy_from_slice(currents_a);
        self.seq += 1;
        self.keepalive.ticking();
        self.out.send(currents_a);
        if self.measured_slot.is_none() && !self.polled_currents() {
            // nothing measures them: the commands stand in (said in the link report)
            self.measured.copy_from_slice(currents_a);
        }
        self.latency_s = if self.newest_stamp_unix_s != self.used_stamp_unix_s {
            self.used_stamp_unix_s = self.newest_stamp_unix_s;
            let l = unix_s() - self.newest_stamp_unix_s;
            self.frame_age_s = self.unix0_s + self.newest_arrival_s - self.newest_stamp_unix_s;
            if (0.0..5.0).contains(&l) {
                l
            } else {
                f64::NAN
            }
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
    fn currents_measured(&self) -> bool {
        self.measured_slot.is_some() || self.polled_currents()
    }
    fn release(&mut self, k: usize) {
        self.released[k] = true;
        if let Some(p) = &mut self.release_pub {
            p(&self.names[k]);
        }
    }
    fn sim(&mut self) -> Option<&mut SimBackend> {
        None
    }
    fn idle(&mut self) {
        self.keepalive.idle();
    }
    fn frame_age_s(&self) -> f64 {
        self.frame_age_s
    }
    fn arrival_ns(&self) -> Option<u64> {
        // the later body of the newest pair, as its subscriber took it in
        self.newest_arrival_s
            .is_finite()
            .then(|| self.mono0_ns + (self.newest_arrival_s * 1e9) as u64)
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        match &mut self.ecb {
            Some(l) => l.arm().map_err(BackendError::Driver),
            None => Ok(()),
        }
    }
    fn latency_s(&self) -> f64 {
        self.latency_s
    }
    fn describe(&self) -> String {
        format!("{}: {}", self.graph.kind(), self.graph.describe())
    }
    fn link_report(&self) -> Option<String> {
        let mut s = format!(
            "{} link: {} commands published; pose topics {}",
            self.graph.kind(),
            self.seq,
            self.topics
                .iter()
                .flatten()
                .map(String::as_str)
                .collect::<Vec<_>>()
                .join(", ")
        );
        match &self.ecb {
            Some(l) => {
                s.push_str("; ");
                s.push_str(&l.report());
            }
            None => s.push_str("; ECB services off (the setup's ecb_services = \"\")"),
        }
        if self.measured_slot.is_none() && !self.polled_currents() {
            s.push_str("; no measured currents (no measured_topic, no GetActCurrents): the commands stand in for them");
        }
        if self.master_lost_seen {
            s.push_str("; the ROS master stopped answering during the run (connections between nodes stayed up)");
        }
        Some(s)
    }
}

impl Drop for RosBackend {
    fn drop(&mut self) {
        // zero published (ECB: all channels) before the node goes
        self.finish();
    }
}
