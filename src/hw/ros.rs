//! The ROS 1 backend (`--rig ros1:master=http://HOST:11311`): emns as a node beside the
//! lab's Tesla stack. It reads `vicon_bridge`'s `geometry_msgs/TransformStamped` per rigid
//! body, publishes the currents as `mag_msgs/CurrentsStamped` (A, coil order) and/or
//! `ecb_msgs/CurrentsBlockStamped` (mA on the system's driver channels, the ECB node's
//! input), and optionally reads measured currents. TCPROS and XML-RPC come from `rosrust`
//! (pure Rust); the message definitions ship in `ros/msg/`, so no ROS installation is needed
//! to build.
//!
//! Invariants: the tick never blocks or allocates on ROS I/O — subscriber threads hand the
//! newest pose to the tick through lock-free seqlock [`Slot`]s, and the tick hands its
//! command to a publisher thread the same way (then `unpark`s it); every way out publishes
//! zero currents (all 320 ECB channels 0) and waits for it to go out before the node shuts
//! down; a dead Vicon bridge or a lost master that stops the data is a staleness fault (the
//! usual ladder); the master itself is watched and its loss reported.

pub use rosrust;

use super::mocap::angles_of_quat;
use crate::config::setup::Setup;
use crate::runtime::backend::{Backend, BackendError, BackendKind, Measurement, SimBackend};
use crate::runtime::realtime::mono_ns;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// The generated message types (from `ros/msg/`).
#[allow(missing_docs, clippy::all)]
pub mod msg {
    rosrust::rosmsg_include!(
        geometry_msgs / TransformStamped,
        mag_msgs / CurrentsStamped,
        ecb_msgs / CurrentsBlockStamped,
        std_msgs / String
    );
}

/// ECB block size (`int32[320] currents_mA`).
pub const ECB_CHANNELS: usize = 320;

/// The most currents a `mag_msgs/CurrentsStamped` may carry (an eMNS has at most 16 coils;
/// the bound keeps a damaged or hostile message from sizing an allocation).
pub const MAX_ROS_CURRENTS: usize = 64;

/// `mag_msgs/CurrentsStamped` as emns receives it: the same message on the wire (same type
/// name, definition and md5), decoded with [`MAX_ROS_CURRENTS`] as the bound on the array.
/// rosrust's generated decoder reserves whatever count the message claims (`float64[]`:
/// 4·10⁹ entries is a 32 GB allocation, an abort; tests/fuzz_regressions.rs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurrentsIn(pub msg::mag_msgs::CurrentsStamped);

impl rosrust::RosMsg for CurrentsIn {
    fn encode<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        self.0.encode(w)
    }
    fn decode<R: std::io::Read>(mut r: R) -> std::io::Result<Self> {
        let header = msg::std_msgs::Header::decode(&mut r)?;
        let n = u32::decode(&mut r)? as usize;
        if n > MAX_ROS_CURRENTS {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("mag_msgs/CurrentsStamped with {n} currents (at most {MAX_ROS_CURRENTS})"),
            ));
        }
        let mut currents = Vec::with_capacity(n);
        for _ in 0..n {
            currents.push(f64::decode(&mut r)?);
        }
        Ok(CurrentsIn(msg::mag_msgs::CurrentsStamped {
            header,
            currents,
        }))
    }
}

impl rosrust::Message for CurrentsIn {
    fn msg_definition() -> String {
        msg::mag_msgs::CurrentsStamped::msg_definition()
    }
    fn md5sum() -> String {
        msg::mag_msgs::CurrentsStamped::md5sum()
    }
    fn msg_type() -> String {
        msg::mag_msgs::CurrentsStamped::msg_type()
    }
}

/// The pose handler: what a `geometry_msgs/TransformStamped` makes of a pose slot (stamp,
/// arrival, quaternion w x y z, then the previous sample's six), or `None` when the pose is
/// dropped: older than `max_latency_s` on arrival (judged only when the clocks plausibly
/// agree), or a quaternion that is not a finite, non-zero rotation.
pub fn pose_sample(
    m: &msg::geometry_msgs::TransformStamped,
    now_unix_s: f64,
    arrival_s: f64,
    max_latency_s: f64,
    previous: &[f64; 12],
) -> Option<[f64; 12]> {
    let stamp = m.header.stamp.nanos() as f64 * 1e-9;
    let lat = now_unix_s - stamp;
    // clocks plainly unsynchronised (or a zero stamp): judge by arrival only
    if (-1e-3..=5.0).contains(&lat) && lat > max_latency_s {
        return None;
    }
    let q = &m.transform.rotation;
    angles_of_quat([q.w, q.x, q.y, q.z])?;
    let o = previous;
    Some([
        stamp, arrival_s, q.w, q.x, q.y, q.z, o[0], o[1], o[2], o[3], o[4], o[5],
    ])
}

/// The measured-currents handler: a slot value (count, then up to 16 currents), or `None`
/// when the message holds a non-finite current (ignored: it would poison I²t and the log).
pub fn measured_sample(m: &msg::mag_msgs::CurrentsStamped) -> Option<[f64; 17]> {
    if m.currents.iter().any(|i| !i.is_finite()) {
        return None;
    }
    let mut v = [0.0; 17];
    let k = m.currents.len().min(16);
    v[0] = k as f64;
    v[1..1 + k].copy_from_slice(&m.currents[..k]);
    Some(v)
}

/// One agent's angles `[α, β, φ, θ]` from its actuator and pendulum pose slots: the newest
/// capture both bodies have (vicon_bridge stamps every subject of a frame with the frame's
/// time; when the tick falls between the two messages of a frame, the earlier frame of the
/// one ahead is used). Returns the angles, the agent's freshness (the older arrival), the
/// newer arrival and its stamp, and the capture stamp of the pair (the pendulum's, unix s);
/// `None` when a quaternion is unusable.
pub fn agent_angles(a: &[f64; 12], p: &[f64; 12]) -> Option<([f64; 4], f64, f64, f64, f64)> {
    let same = |x: f64, y: f64| (x - y).abs() < 5e-4;
    let (a, p): (&[f64], &[f64]) = if same(a[0], p[0]) {
        (&a[..6], &p[..6])
    } else if same(a[6], p[0]) {
        (&a[6..], &p[..6])
    } else if same(a[0], p[6]) {
        (&a[..6], &p[6..])
    } else {
        (&a[..6], &p[..6])
    };
    let (al, be) = angles_of_quat([a[2], a[3], a[4], a[5]])?;
    let (ph, th) = angles_of_quat([p[2], p[3], p[4], p[5]])?;
    Some((
        [al, be, ph, th],
        a[1].min(p[1]),
        a[1].max(p[1]),
        a[0].max(p[0]),
        p[0],
    ))
}

/// A latest-value slot for `N` numbers: one writer, any number of readers, no locks (a
/// sequence lock: odd while writing; a reader retries until it saw an even, unchanged one).
pub struct Slot<const N: usize> {
    seq: AtomicU64,
    data: [AtomicU64; N],
}

impl<const N: usize> Default for Slot<N> {
    fn default() -> Self {
        Slot {
            seq: AtomicU64::new(0),
            data: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }
}

impl<const N: usize> Slot<N> {
    /// Publish a new value (single writer).
    pub fn write(&self, v: &[f64; N]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s + 1, Ordering::Release);
        std::sync::atomic::fence(Ordering::Release);
        for (d, x) in self.data.iter().zip(v) {
            d.store(x.to_bits(), Ordering::Relaxed);
        }
        self.seq.store(s + 2, Ordering::Release);
    }

    /// The newest value and its version (0: never written).
    pub fn read(&self) -> ([f64; N], u64) {
        loop {
            let s1 = self.seq.load(Ordering::Acquire);
            if s1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let v: [f64; N] =
                std::array::from_fn(|i| f64::from_bits(self.data[i].load(Ordering::Relaxed)));
            std::sync::atomic::fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == s1 {
                return (v, s1 / 2);
            }
        }
    }
}

/// A pose slot: the newest and the previous sample, each `[stamp_unix_s, arrival_mono_s,
/// qw, qx, qy, qz]` (the tick pairs an agent's two bodies by capture stamp).
pub type PoseSlot = Slot<12>;
/// A currents slot: `[n, i_0 … i_15]`.
pub type CurrentsSlot = Slot<17>;

/// Settings of the ROS backend (`--rig ros1:master=URI[,stale_ms=…][,max_latency_ms=…]
/// [,connect_s=…]`); topics come from the setup's `[ros]` table and agents' `vicon`.
#[derive(Clone, Debug, PartialEq)]
pub struct RosConfig {
    /// The master (`http://HOST:11311`).
    pub master: String,
    /// Staleness budget of the safety monitor (s).
    pub stale_s: f64,
    /// Poses older than this on arrival (header stamp → arrival) are dropped (s).
    pub max_latency_s: f64,
    /// How long to wait at the start for every pose topic (s).
    pub connect_timeout_s: f64,
}

impl RosConfig {
    /// Parse the part after `ros1:`.
    pub fn parse(spec: &str, period_s: f64) -> Result<RosConfig, String> {
        let mut c = RosConfig {
            master: String::new(),
            stale_s: 4.0 * period_s,
            max_latency_s: 4.0 * period_s,
            connect_timeout_s: 5.0,
        };
        let num = |k: &str, v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("ros1 rig: {k}={v} is not a positive number"))
        };
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = part.split_once('=').ok_or_else(|| {
                format!("ros1 rig: `{part}` — write key=value (master=http://HOST:11311)")
            })?;
            match (k.trim(), v.trim()) {
                ("master", v) => {
                    if !v.starts_with("http://") {
                        return Err(format!(
                            "ros1 rig: master={v} — write the ROS_MASTER_URI form http://HOST:11311"
                        ));
                    }
                    c.master = v.to_string();
                }
                ("stale_ms", v) => c.stale_s = 1e-3 * num("stale_ms", v)?,
                ("max_latency_ms", v) => c.max_latency_s = 1e-3 * num("max_latency_ms", v)?,
                ("connect_s", v) => c.connect_timeout_s = num("connect_s", v)?,
                (k, _) => {
                    return Err(format!(
                        "ros1 rig: unknown key `{k}` — known: master, stale_ms, max_latency_ms, connect_s"
                    ))
                }
            }
        }
        if c.master.is_empty() {
            c.master = std::env::var("ROS_MASTER_URI").map_err(|_| {
                "ros1 rig: master=http://HOST:11311 is missing (and ROS_MASTER_URI is not set)"
                    .to_string()
            })?;
        }
        Ok(c)
    }
}

/// Join the ROS graph as `name` at `master` (once per process). On a loopback master the
/// node advertises 127.0.0.1 unless ROS_IP/ROS_HOSTNAME say otherwise. SIGINT stays emns's.
pub fn init_node(master: &str, name: &str) -> Result<(), String> {
    if rosrust::is_initialized() {
        return Ok(());
    }
    std::env::set_var("ROS_MASTER_URI", master);
    let loopback = master.contains("://127.") || master.contains("://localhost");
    if loopback
        && std::env::var_os("ROS_IP").is_none()
        && std::env::var_os("ROS_HOSTNAME").is_none()
    {
        std::env::set_var("ROS_IP", "127.0.0.1");
    }
    rosrust::try_init_with_options(name, false).map_err(|e| {
        format!("ros1 rig: cannot join the ROS graph at {master} as `{name}`: {e} — is roscore running there?")
    })
}

/// Watches the master (every 0.5 s): false once it stops answering.
fn watch_master(alive: Arc<AtomicBool>, stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::Relaxed) {
        let ok = rosrust::state().is_ok();
        alive.store(ok, Ordering::Relaxed);
        for _ in 0..5 {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
}

fn unix_s() -> f64 {
    super::protocol::unix_ns() as f64 * 1e-9
}

/// Subscribe to a pose topic; the callback (a rosrust thread) writes the newest pose,
/// dropping poses whose stamp is older than `max_latency_s` on arrival.
pub fn subscribe_pose(
    topic: &str,
    slot: Arc<PoseSlot>,
    mono0_ns: u64,
    max_latency_s: f64,
) -> Result<rosrust::Subscriber, String> {
    rosrust::subscribe(topic, 2, move |m: msg::geometry_msgs::TransformStamped| {
        let arrival = (mono_ns().saturating_sub(mono0_ns)) as f64 * 1e-9;
        // single writer: the previous sample is the newest of the slot
        let (old, _) = slot.read();
        if let Some(v) = pose_sample(&m, unix_s(), arrival, max_latency_s, &old) {
            slot.write(&v);
        }
    })
    .map_err(|e| format!("ros1 rig: cannot subscribe to {topic}: {e}"))
}

/// The publisher half: a thread that publishes what the tick left in `cmd` (woken by
/// `unpark`), and zero currents when told to stop, before it returns.
struct CurrentsOut {
    cmd: Arc<CurrentsSlot>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<u64>>,
}

fn ecb_block(
    frame_id: &str,
    currents_a: &[f64],
    channels: &[usize],
) -> msg::ecb_msgs::CurrentsBlockStamped {
    let mut m = msg::ecb_msgs::CurrentsBlockStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = rosrust::Time::from_nanos(super::protocol::unix_ns() as i64);
    for (i, &ch) in currents_a.iter().zip(channels) {
        if ch < ECB_CHANNELS {
            m.block.currents_mA[ch] = (i * 1000.0).round() as i32;
        }
    }
    m.block.direct = false;
    m
}

fn currents_msg(frame_id: &str, currents_a: &[f64]) -> msg::mag_msgs::CurrentsStamped {
    let mut m = msg::mag_msgs::CurrentsStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = rosrust::Time::from_nanos(super::protocol::unix_ns() as i64);
    m.currents = currents_a.to_vec();
    m
}

impl CurrentsOut {
    fn start(setup: &Setup) -> Result<CurrentsOut, String> {
        let ros = &setup.ros;
        let mag = if ros.currents_topic.is_empty() {
            None
        } else {
            Some(
                rosrust::publish::<msg::mag_msgs::CurrentsStamped>(&ros.currents_topic, 4)
                    .map_err(|e| {
                        format!("ros1 rig: cannot advertise {}: {e}", ros.currents_topic)
                    })?,
            )
        };
        let ecb = if ros.ecb_topic.is_empty() {
            None
        } else {
            Some(
                rosrust::publish::<msg::ecb_msgs::CurrentsBlockStamped>(&ros.ecb_topic, 4)
                    .map_err(|e| format!("ros1 rig: cannot advertise {}: {e}", ros.ecb_topic))?,
            )
        };
        let cmd = Arc::new(CurrentsSlot::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (c2, s2) = (cmd.clone(), stop.clone());
        let frame = ros.frame_id.clone();
        let channels = setup.system.driver_channels.clone();
        let n = setup.system.coils.len();
        let thread = std::thread::Builder::new()
            .name("emns-ros-publish".into())
            .spawn(move || {
                let mut last = 0u64;
                let mut sent = 0u64;
                let publish = |currents: &[f64]| {
                    if let Some(p) = &mag {
                        let _ = p.send(currents_msg(&frame, currents));
                    }
                    if let Some(p) = &ecb {
                        let _ = p.send(ecb_block(&frame, currents, &channels));
                    }
                };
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
                // the way out: zero, published, and time for TCPROS to deliver it
                let zero = vec![0.0; n];
                for _ in 0..3 {
                    publish(&zero);
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                std::thread::sleep(std::time::Duration::from_millis(100));
                sent + 3
            })
            .map_err(|e| format!("ros1 rig: cannot start the publisher thread: {e}"))?;
        Ok(CurrentsOut {
            cmd,
            stop,
            thread: Some(thread),
        })
    }

    fn send(&self, currents_a: &[f64]) {
        let mut v = [0.0; 17];
        let k = currents_a.len().min(16);
        v[0] = k as f64;
        v[1..1 + k].copy_from_slice(&currents_a[..k]);
        self.cmd.write(&v);
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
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

/// The ROS 1 backend.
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
    seq: u64,
    last_cmd: Vec<f64>,
    measured: Vec<f64>,
    measured_slot: Option<Arc<CurrentsSlot>>,
    out: CurrentsOut,
    release_pub: Option<rosrust::Publisher<msg::std_msgs::String>>,
    master_alive: Arc<AtomicBool>,
    master_lost_seen: bool,
    stop_watch: Arc<AtomicBool>,
    names: Vec<String>,
    _subs: Vec<rosrust::Subscriber>,
}

impl RosBackend {
    /// Join the graph, subscribe to every agent's two pose topics (and the measured
    /// currents), advertise the currents, and wait until every pose topic has delivered.
    pub fn connect(cfg: RosConfig, setup: &Setup) -> Result<RosBackend, String> {
        init_node(&cfg.master, &setup.ros.node_name)?;
        let mono0_ns = mono_ns();
        let mut subs = Vec::new();
        let mut poses = Vec::new();
        let mut topics = Vec::new();
        for a in &setup.agents {
            let pair = [Arc::new(PoseSlot::default()), Arc::new(PoseSlot::default())];
            for (slot, topic) in pair.iter().zip(&a.vicon_topics) {
                subs.push(subscribe_pose(
                    topic,
                    slot.clone(),
                    mono0_ns,
                    cfg.max_latency_s,
                )?);
            }
            poses.push(pair);
            topics.push(a.vicon_topics.clone());
        }
        let measured_slot = if setup.ros.measured_topic.is_empty() {
            None
        } else {
            let slot = Arc::new(CurrentsSlot::default());
            let s2 = slot.clone();
            subs.push(
                rosrust::subscribe(&setup.ros.measured_topic, 2, move |m: CurrentsIn| {
                    if let Some(v) = measured_sample(&m.0) {
                        s2.write(&v);
                    }
                })
                .map_err(|e| {
                    format!(
                        "ros1 rig: cannot subscribe to {}: {e}",
                        setup.ros.measured_topic
                    )
                })?,
            );
            Some(slot)
        };
        let out = CurrentsOut::start(setup)?;
        let release_pub = rosrust::publish::<msg::std_msgs::String>("/emns/release", 4).ok();
        let master_alive = Arc::new(AtomicBool::new(true));
        let stop_watch = Arc::new(AtomicBool::new(false));
        {
            let (a, s) = (master_alive.clone(), stop_watch.clone());
            let _ = std::thread::Builder::new()
                .name("emns-ros-master".into())
                .spawn(move || watch_master(a, s));
        }
        let n = setup.system.coils.len();
        let na = setup.agents.len();
        let mut b = RosBackend {
            period_s: 1.0 / setup.system.control_rate_hz,
            mono0_ns,
            unix0_s: unix_s(),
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
            seq: 0,
            last_cmd: vec![0.0; n],
            measured: vec![0.0; n],
            measured_slot,
            out,
            release_pub,
            master_alive,
            master_lost_seen: false,
            stop_watch,
            names: setup.agents.iter().map(|a| a.name.clone()).collect(),
            _subs: subs,
            cfg,
        };
        let end =
            std::time::Instant::now() + std::time::Duration::from_secs_f64(b.cfg.connect_timeout_s);
        loop {
            b.out.send(&vec![0.0; n]);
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
                return Err(format!(
                    "ros1 rig: no pose on {m} within {:.1} s — is vicon_bridge (or `emns rig-emulator --ros`) publishing? check `rostopic list` and the setup's `vicon = [actuator, pendulum]`",
                    b.cfg.connect_timeout_s
                ));
            }
        }
        Ok(b)
    }

    fn now_s(&self) -> f64 {
        (mono_ns() - self.mono0_ns) as f64 * 1e-9
    }

    fn finish(&mut self) -> u64 {
        self.stop_watch.store(true, Ordering::Relaxed);
        self.out.finish()
    }
}

impl Backend for RosBackend {
    fn kind(&self) -> BackendKind {
        BackendKind::Ros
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
        out.seq = self.versions.iter().map(|v| v[0] + v[1]).sum();
        if let Some(slot) = &self.measured_slot {
            let (v, version) = slot.read();
            if version > 0 {
                let k = (v[0] as usize).min(self.measured.len());
                self.measured[..k].copy_from_slice(&v[1..1 + k]);
            }
        }
        if !self.master_alive.load(Ordering::Relaxed) {
            self.master_lost_seen = true;
        }
        Ok(())
    }
    fn write(&mut self, currents_a: &[f64]) -> Result<(), BackendError> {
        self.last_cmd.copy_from_slice(currents_a);
        self.seq += 1;
        self.out.send(currents_a);
        if self.measured_slot.is_none() {
            self.measured.copy_from_slice(currents_a);
        }
        self.latency_s = if self.newest_stamp_unix_s != self.used_stamp_unix_s {
            self.used_stamp_unix_s = self.newest_stamp_unix_s;
            let l = unix_s() - self.newest_stamp_unix_s;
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
    fn release(&mut self, k: usize) {
        self.released[k] = true;
        if let Some(p) = &self.release_pub {
            let _ = p.send(msg::std_msgs::String {
                data: self.names[k].clone(),
            });
        }
    }
    fn sim(&mut self) -> Option<&mut SimBackend> {
        None
    }
    fn latency_s(&self) -> f64 {
        self.latency_s
    }
    fn describe(&self) -> String {
        format!("ros1: master {}", self.cfg.master)
    }
    fn link_report(&self) -> Option<String> {
        let mut s = format!(
            "ros1 link: {} commands published; pose topics {}",
            self.seq,
            self.topics
                .iter()
                .flatten()
                .map(String::as_str)
                .collect::<Vec<_>>()
                .join(", ")
        );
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

/// The ROS side of `emns rig-emulator --ros`: publishes one `TransformStamped` per rigid
/// body on the agents' Vicon topics, listens to the currents topic (the ECB block when the
/// setup has one, else `mag_msgs/CurrentsStamped`) and to `/emns/release`, and publishes
/// the measured currents when the setup names a topic for them.
pub struct RosEmulatorIo {
    queue: Arc<std::sync::Mutex<std::collections::VecDeque<super::emulator::Incoming>>>,
    bodies: Vec<(
        u16,
        String,
        rosrust::Publisher<msg::geometry_msgs::TransformStamped>,
    )>,
    measured: Option<rosrust::Publisher<msg::mag_msgs::CurrentsStamped>>,
    last_frame: Option<super::protocol::Frame>,
    master: String,
    listening: String,
    _subs: Vec<rosrust::Subscriber>,
}

/// The emulator's ECB handler: the block's mA on the system's driver channels as a coil
/// command in A (a channel beyond the block reads 0).
pub fn command_of_ecb(
    m: &msg::ecb_msgs::CurrentsBlockStamped,
    channels: &[usize],
) -> super::emulator::Incoming {
    let currents: Vec<f64> = channels
        .iter()
        .map(|&ch| {
            m.block
                .currents_mA
                .get(ch)
                .map_or(0.0, |ma| f64::from(*ma) * 1e-3)
        })
        .collect();
    command_from(m.header.seq, &currents)
}

/// The emulator's currents handler: a command when the message has one finite current per
/// coil, else a rejection (the driver side's duty: never apply a malformed command).
pub fn command_of_currents(
    m: &msg::mag_msgs::CurrentsStamped,
    n_coils: usize,
) -> super::emulator::Incoming {
    if m.currents.len() == n_coils && m.currents.iter().all(|i| i.is_finite()) {
        command_from(m.header.seq, &m.currents)
    } else {
        super::emulator::Incoming::Rejected
    }
}

fn command_from(seq: u32, currents_a: &[f64]) -> super::emulator::Incoming {
    let mut c = super::protocol::Command {
        header: super::protocol::Header {
            kind: 1,
            // ROS sequence numbers start at 0; the driver side applies only newer ones
            seq: u64::from(seq) + 1,
            stamp_ns: 0,
            sent_ns: 0,
        },
        enable: true,
        timeout_ms: u16::MAX,
        n_coils: currents_a.len().min(super::protocol::MAX_COILS),
        currents_a: [0.0; super::protocol::MAX_COILS],
    };
    for (o, i) in c.currents_a.iter_mut().zip(currents_a) {
        *o = *i as f32;
    }
    super::emulator::Incoming::Command(c)
}

impl RosEmulatorIo {
    /// Join the graph at `master` as `emns_rig_emulator` and set up the topics of `setup`.
    pub fn connect(master: &str, setup: &Setup) -> Result<RosEmulatorIo, String> {
        init_node(master, "emns_rig_emulator")?;
        type Queue = std::collections::VecDeque<super::emulator::Incoming>;
        let queue: Arc<std::sync::Mutex<Queue>> = Arc::default();
        let push = |q: &Arc<std::sync::Mutex<Queue>>, item| {
            let mut g = q.lock().unwrap_or_else(|e| e.into_inner());
            if g.len() < 1024 {
                g.push_back(item);
            }
        };
        let mut subs = Vec::new();
        let n = setup.system.coils.len();
        let listening = if !setup.ros.ecb_topic.is_empty() {
            let q = queue.clone();
            let channels = setup.system.driver_channels.clone();
            subs.push(
                rosrust::subscribe(
                    &setup.ros.ecb_topic,
                    4,
                    move |m: msg::ecb_msgs::CurrentsBlockStamped| {
                        push(&q, command_of_ecb(&m, &channels));
                    },
                )
                .map_err(|e| {
                    format!(
                        "rig-emulator: cannot subscribe to {}: {e}",
                        setup.ros.ecb_topic
                    )
                })?,
            );
            format!("{} (ecb_msgs/CurrentsBlockStamped)", setup.ros.ecb_topic)
        } else {
            let q = queue.clone();
            subs.push(
                rosrust::subscribe(&setup.ros.currents_topic, 4, move |m: CurrentsIn| {
                    push(&q, command_of_currents(&m.0, n));
                })
                .map_err(|e| {
                    format!(
                        "rig-emulator: cannot subscribe to {}: {e}",
                        setup.ros.currents_topic
                    )
                })?,
            );
            format!("{} (mag_msgs/CurrentsStamped)", setup.ros.currents_topic)
        };
        {
            let q = queue.clone();
            let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
            subs.push(
                rosrust::subscribe("/emns/release", 4, move |m: msg::std_msgs::String| {
                    if let Some(k) = names.iter().position(|n| *n == m.data) {
                        push(&q, super::emulator::Incoming::Release(k as u8));
                    }
                })
                .map_err(|e| format!("rig-emulator: cannot subscribe to /emns/release: {e}"))?,
            );
        }
        let mut bodies = Vec::new();
        for a in &setup.agents {
            for (id, topic) in a.mocap_bodies.iter().zip(&a.vicon_topics) {
                let p = rosrust::publish::<msg::geometry_msgs::TransformStamped>(topic, 4)
                    .map_err(|e| format!("rig-emulator: cannot advertise {topic}: {e}"))?;
                let child = topic.trim_start_matches('/').to_string();
                bodies.push((*id, child, p));
            }
        }
        let measured = if setup.ros.measured_topic.is_empty() {
            None
        } else {
            Some(
                rosrust::publish::<msg::mag_msgs::CurrentsStamped>(&setup.ros.measured_topic, 4)
                    .map_err(|e| {
                        format!(
                            "rig-emulator: cannot advertise {}: {e}",
                            setup.ros.measured_topic
                        )
                    })?,
            )
        };
        Ok(RosEmulatorIo {
            queue,
            bodies,
            measured,
            last_frame: None,
            master: master.to_string(),
            listening,
            _subs: subs,
        })
    }

    fn publish(&self, f: &super::protocol::Frame) {
        for (id, child, p) in &self.bodies {
            let Some(b) = f.body(*id) else { continue };
            if !b.valid {
                // vicon_bridge publishes nothing for an occluded subject
                continue;
            }
            let mut m = msg::geometry_msgs::TransformStamped::default();
            m.header.stamp = rosrust::Time::from_nanos(f.header.stamp_ns as i64);
            m.header.frame_id = "world".into();
            m.child_frame_id = child.clone();
            m.transform.translation.x = b.position_m[0];
            m.transform.translation.y = b.position_m[1];
            m.transform.translation.z = b.position_m[2];
            let [w, x, y, z] = b.quat_wxyz;
            m.transform.rotation.w = w;
            m.transform.rotation.x = x;
            m.transform.rotation.y = y;
            m.transform.rotation.z = z;
            let _ = p.send(m);
        }
    }
}

impl super::emulator::EmulatorIo for RosEmulatorIo {
    fn recv(&mut self) -> Option<super::emulator::Incoming> {
        self.queue
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop_front()
    }
    fn status(&mut self, st: &super::protocol::Status, _now_ns: u64) {
        if let Some(p) = &self.measured {
            let currents: Vec<f64> = st.currents_a[..st.n_coils]
                .iter()
                .map(|&i| f64::from(i))
                .collect();
            let _ = p.send(currents_msg("mns", &currents));
        }
    }
    fn frame(&mut self, f: &super::protocol::Frame, _now_ns: u64) {
        self.publish(f);
        self.last_frame = Some(*f);
    }
    fn repeat_frame(&mut self, _now_ns: u64) {
        if let Some(f) = self.last_frame {
            self.publish(&f);
        }
    }
    fn describe(&self) -> String {
        format!(
            "ROS master {} · currents from {} · poses on {}",
            self.master,
            self.listening,
            self.bodies
                .iter()
                .map(|(_, c, _)| format!("/{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_never_hands_out_a_torn_value() {
        let slot = Arc::new(Slot::<12>::default());
        assert_eq!(slot.read().1, 0);
        let w = slot.clone();
        let writer = std::thread::spawn(move || {
            for k in 1..=200_000u32 {
                w.write(&[f64::from(k); 12]);
            }
        });
        let mut last = 0u64;
        while last < 200_000 {
            let (v, version) = slot.read();
            assert!(v.iter().all(|x| *x == v[0]), "torn: {v:?}");
            assert!(version >= last);
            last = version;
        }
        writer.join().expect("writer");
        assert_eq!(slot.read().0[0], 200_000.0);
    }

    #[test]
    fn currents_decode_is_bounded_and_agrees_with_the_generated_decoder() {
        use rosrust::RosMsg;
        let mut m = msg::mag_msgs::CurrentsStamped::default();
        m.header.seq = 7;
        m.header.frame_id = "emns".into();
        m.currents = vec![1.5, -2.0, 0.25];
        let bytes = m.encode_vec().expect("encode");
        let ours = CurrentsIn::decode_slice(&bytes).expect("decode");
        assert_eq!(
            ours.0,
            msg::mag_msgs::CurrentsStamped::decode_slice(&bytes).expect("gen")
        );
        assert_eq!(ours.encode_vec().expect("re-encode"), bytes);
        assert_eq!(
            <CurrentsIn as rosrust::Message>::md5sum(),
            <msg::mag_msgs::CurrentsStamped as rosrust::Message>::md5sum()
        );
        // a count of 4·10⁹ (the generated decoder would reserve 32 GB and abort)
        let mut bad = msg::mag_msgs::CurrentsStamped::default();
        bad.header.frame_id = "x".into();
        let mut b = bad.encode_vec().expect("encode");
        let n = b.len();
        b[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = CurrentsIn::decode_slice(&b).expect_err("refused");
        assert!(e.to_string().contains("at most 64"), "{e}");
    }

    #[test]
    fn handlers_drop_unusable_samples() {
        let mut m = msg::mag_msgs::CurrentsStamped {
            currents: vec![1.0, f64::NAN],
            ..Default::default()
        };
        assert!(measured_sample(&m).is_none());
        m.currents = vec![1.0; 40];
        let v = measured_sample(&m).expect("finite");
        assert_eq!(v[0], 16.0);
        let mut t = msg::geometry_msgs::TransformStamped::default();
        t.transform.rotation.w = f64::NAN;
        assert!(pose_sample(&t, 0.0, 0.0, 0.05, &[0.0; 12]).is_none());
        t.transform.rotation.w = 1.0;
        let s = pose_sample(&t, 0.0, 0.5, 0.05, &[0.0; 12]).expect("a zero stamp is accepted");
        assert_eq!(s[1], 0.5);
        assert!(matches!(
            command_of_currents(&m, 8),
            super::super::emulator::Incoming::Rejected
        ));
    }

    #[test]
    fn ros_rig_specs_parse_and_bad_ones_say_the_fix() {
        let c =
            RosConfig::parse("master=http://127.0.0.1:11311,stale_ms=40", 0.005).expect("parses");
        assert_eq!(c.master, "http://127.0.0.1:11311");
        assert!((c.stale_s - 0.04).abs() < 1e-12 && (c.max_latency_s - 0.02).abs() < 1e-12);
        assert!(RosConfig::parse("master=127.0.0.1:11311", 0.005)
            .unwrap_err()
            .contains("http://HOST:11311"));
        assert!(RosConfig::parse("master=http://x:1,bogus=2", 0.005)
            .unwrap_err()
            .contains("known: master"));
        // the ECB block: mA, rounded, on the channel map, the rest 0
        let b = ecb_block("mns", &[1.2345, -0.0004, 2.0], &[0, 1, 7]);
        assert_eq!(
            &b.block.currents_mA[..9],
            &[1235, 0, 0, 0, 0, 0, 0, 2000, 0]
        );
        assert!(b.block.currents_mA[9..].iter().all(|&v| v == 0));
        assert_eq!(b.header.frame_id, "mns");
    }
}
