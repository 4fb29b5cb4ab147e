//! The ROS 1 graph (`--rig ros1:master=http://HOST:11311`): TCPROS and XML-RPC from `rosrust`
//! (pure Rust), the message definitions from `ros/msg/` (no ROS installation is needed to
//! build). It implements [`Graph`] and [`EcbCalls`] for the backend; the rig emulator's ROS
//! side ([`super::emulator_io`]) uses the same messages.
//!
//! Invariants: rosrust's subscriber threads only write slots; the node is joined once per
//! process; SIGINT stays emns's (rosrust installs no handler).

pub use rosrust;

use super::emulator_io::{
    answer, board, command_of_block, command_of_currents_a, push, release_of, Board, EmulatorSide,
    Queue,
};
use super::graph::{eight, EcbAnswer, EcbCalls, EcbRequest, Graph, Publish, PublishRelease};
use super::slot::{CurrentsSlot, PoseSlot};
use super::wire::{ecb_block_ma, measured_sample_of, pose_sample_of, MAX_ROS_CURRENTS};
use crate::config::setup::Setup;
use crate::hw::emulator::Incoming;
use crate::runtime::realtime::mono_ns;
use std::sync::Arc;

/// The generated message types (from `ros/msg/`).
#[allow(missing_docs, clippy::all)]
pub mod msg {
    rosrust::rosmsg_include!(
        geometry_msgs / TransformStamped,
        mag_msgs / CurrentsStamped,
        ecb_msgs / CurrentsBlockStamped,
        ecb_msgs / EnableCurrents,
        ecb_msgs / SetHeartbeatTimeout,
        ecb_msgs / GetHeartbeatTimeout,
        ecb_msgs / SetMaxCurrent,
        ecb_msgs / GetMaxCurrent,
        ecb_msgs / GetActCurrents,
        ecb_msgs / GetCoilTemp,
        ecb_msgs / GetDriveTemp,
        ecb_msgs / GetECBStatus,
        std_msgs / String
    );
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

/// [`pose_sample_of`] of a ROS 1 pose.
pub fn pose_sample(
    m: &msg::geometry_msgs::TransformStamped,
    now_unix_s: f64,
    arrival_s: f64,
    max_latency_s: f64,
    previous: &[f64; 12],
) -> Option<[f64; 12]> {
    let q = &m.transform.rotation;
    pose_sample_of(
        m.header.stamp.nanos() as f64 * 1e-9,
        [q.w, q.x, q.y, q.z],
        now_unix_s,
        arrival_s,
        max_latency_s,
        previous,
    )
}

/// [`measured_sample_of`] of a ROS 1 measured-currents message.
pub fn measured_sample(m: &msg::mag_msgs::CurrentsStamped) -> Option<[f64; 17]> {
    measured_sample_of(&m.currents)
}

fn stamp_now() -> rosrust::Time {
    rosrust::Time::from_nanos(crate::hw::protocol::unix_ns() as i64)
}

/// The `ecb_msgs/CurrentsBlockStamped` of a command.
pub fn ecb_block(
    frame_id: &str,
    currents_a: &[f64],
    channels: &[usize],
) -> msg::ecb_msgs::CurrentsBlockStamped {
    let mut m = msg::ecb_msgs::CurrentsBlockStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = stamp_now();
    m.block.currents_mA = ecb_block_ma(currents_a, channels);
    m.block.direct = false;
    m
}

/// The `mag_msgs/CurrentsStamped` of a command.
pub fn currents_msg(frame_id: &str, currents_a: &[f64]) -> msg::mag_msgs::CurrentsStamped {
    let mut m = msg::mag_msgs::CurrentsStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = stamp_now();
    m.currents = currents_a.to_vec();
    m
}

fn unix_s() -> f64 {
    crate::hw::protocol::unix_ns() as f64 * 1e-9
}

/// emns as a ROS 1 node.
pub struct Ros1Graph {
    master: String,
    subs: Vec<rosrust::Subscriber>,
}

impl Ros1Graph {
    /// Join the graph at `master` as `node_name`.
    pub fn join(master: &str, node_name: &str) -> Result<Ros1Graph, String> {
        init_node(master, node_name)?;
        Ok(Ros1Graph {
            master: master.to_string(),
            subs: Vec::new(),
        })
    }
}

impl Graph for Ros1Graph {
    fn kind(&self) -> &'static str {
        "ros1"
    }
    fn describe(&self) -> String {
        format!("master {}", self.master)
    }
    fn subscribe_pose(
        &mut self,
        topic: &str,
        slot: Arc<PoseSlot>,
        mono0_ns: u64,
        max_latency_s: f64,
    ) -> Result<(), String> {
        let sub = rosrust::subscribe(topic, 2, move |m: msg::geometry_msgs::TransformStamped| {
            let arrival = (mono_ns().saturating_sub(mono0_ns)) as f64 * 1e-9;
            // single writer: the previous sample is the newest of the slot
            let (old, _) = slot.read();
            if let Some(v) = pose_sample(&m, unix_s(), arrival, max_latency_s, &old) {
                slot.write(&v);
            }
        })
        .map_err(|e| format!("ros1 rig: cannot subscribe to {topic}: {e}"))?;
        self.subs.push(sub);
        Ok(())
    }
    fn subscribe_measured(&mut self, topic: &str, slot: Arc<CurrentsSlot>) -> Result<(), String> {
        let sub = rosrust::subscribe(topic, 2, move |m: CurrentsIn| {
            if let Some(v) = measured_sample(&m.0) {
                slot.write(&v);
            }
        })
        .map_err(|e| format!("ros1 rig: cannot subscribe to {topic}: {e}"))?;
        self.subs.push(sub);
        Ok(())
    }
    fn currents_publisher(&mut self, setup: &Setup) -> Result<Publish, String> {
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
        let frame = ros.frame_id.clone();
        let channels = setup.system.driver_channels.clone();
        Ok(Box::new(move |currents: &[f64]| {
            if let Some(p) = &mag {
                let _ = p.send(currents_msg(&frame, currents));
            }
            if let Some(p) = &ecb {
                let _ = p.send(ecb_block(&frame, currents, &channels));
            }
        }))
    }
    fn release_publisher(&mut self) -> Option<PublishRelease> {
        let p = rosrust::publish::<msg::std_msgs::String>("/emns/release", 4).ok()?;
        Some(Box::new(move |name: &str| {
            let _ = p.send(msg::std_msgs::String {
                data: name.to_string(),
            });
        }))
    }
    fn ecb_calls(&mut self) -> Result<Box<dyn EcbCalls>, String> {
        Ok(Box::new(Ros1Ecb::default()))
    }
    fn liveness(&self) -> Option<Box<dyn Fn() -> bool + Send>> {
        Some(Box::new(|| rosrust::state().is_ok()))
    }
}

/// The ECB services over ROS 1: one client per service, made at its first call (its lookup
/// at the master is not repeated per call).
#[derive(Default)]
struct Ros1Ecb {
    clients: std::collections::HashMap<String, Box<dyn std::any::Any + Send>>,
}

fn call<T: rosrust::ServicePair>(
    clients: &mut std::collections::HashMap<String, Box<dyn std::any::Any + Send>>,
    name: &str,
    req: &T::Request,
) -> Result<T::Response, String> {
    if !clients.contains_key(name) {
        let c = rosrust::client::<T>(name)
            .map_err(|e| format!("the ECB service {name} cannot be called: {e}"))?;
        clients.insert(name.to_string(), Box::new(c));
    }
    let c = clients
        .get(name)
        .and_then(|c| c.downcast_ref::<rosrust::Client<T>>())
        .ok_or_else(|| format!("the ECB service {name} is used with two types"))?;
    match c.req(req) {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(format!("the ECB service {name} failed: {e}")),
        Err(e) => Err(format!("the ECB service {name} cannot be called: {e}")),
    }
}

impl EcbCalls for Ros1Ecb {
    fn offered(&self, wanted: &[&str]) -> Vec<String> {
        let known: Vec<String> = rosrust::state()
            .map(|s| s.services.into_iter().map(|t| t.name).collect())
            .unwrap_or_default();
        wanted
            .iter()
            .filter(|w| known.iter().any(|k| k == *w))
            .map(|w| w.to_string())
            .collect()
    }
    fn call(&mut self, name: &str, req: EcbRequest) -> Result<EcbAnswer, String> {
        use msg::ecb_msgs as srv;
        let a = |ret_code: u8, value: u32, values: [i64; 8]| EcbAnswer {
            ret_code,
            value,
            values,
        };
        Ok(match req {
            EcbRequest::EnableCurrents(enable) => {
                let r = call::<srv::EnableCurrents>(
                    &mut self.clients,
                    name,
                    &srv::EnableCurrentsReq { enable },
                )?;
                a(r.ret_code, 0, [0; 8])
            }
            EcbRequest::SetHeartbeatTimeout(timeout) => {
                let r = call::<srv::SetHeartbeatTimeout>(
                    &mut self.clients,
                    name,
                    &srv::SetHeartbeatTimeoutReq { timeout },
                )?;
                a(r.ret_code, 0, [0; 8])
            }
            EcbRequest::GetHeartbeatTimeout => {
                let r = call::<srv::GetHeartbeatTimeout>(
                    &mut self.clients,
                    name,
                    &srv::GetHeartbeatTimeoutReq {},
                )?;
                a(r.ret_code, r.timeout, [0; 8])
            }
            EcbRequest::SetMaxCurrent(ma) => {
                let r = call::<srv::SetMaxCurrent>(
                    &mut self.clients,
                    name,
                    &srv::SetMaxCurrentReq { max_current_mA: ma },
                )?;
                a(r.ret_code, 0, [0; 8])
            }
            EcbRequest::GetMaxCurrent => {
                let r =
                    call::<srv::GetMaxCurrent>(&mut self.clients, name, &srv::GetMaxCurrentReq {})?;
                a(r.ret_code, r.max_current_mA, [0; 8])
            }
            EcbRequest::GetActCurrents => {
                let r = call::<srv::GetActCurrents>(
                    &mut self.clients,
                    name,
                    &srv::GetActCurrentsReq {},
                )?;
                a(r.ret_code, 0, eight(&r.currents_mA))
            }
            EcbRequest::GetCoilTemp => {
                let r = call::<srv::GetCoilTemp>(&mut self.clients, name, &srv::GetCoilTempReq {})?;
                a(r.ret_code, 0, eight(&r.coil_temps))
            }
            EcbRequest::GetDriveTemp => {
                let r =
                    call::<srv::GetDriveTemp>(&mut self.clients, name, &srv::GetDriveTempReq {})?;
                a(r.ret_code, 0, eight(&r.drive_temps))
            }
            EcbRequest::GetEcbStatus => {
                let r =
                    call::<srv::GetECBStatus>(&mut self.clients, name, &srv::GetECBStatusReq {})?;
                a(r.ret_code, r.ecb_status, [0; 8])
            }
        })
    }
}

/// The emulator's ECB handler of a ROS 1 block (see [`command_of_block`]).
pub fn command_of_ecb(m: &msg::ecb_msgs::CurrentsBlockStamped, channels: &[usize]) -> Incoming {
    command_of_block(&m.block.currents_mA, m.header.seq, channels)
}

/// The emulator's currents handler of a ROS 1 message (see [`command_of_currents_a`]).
pub fn command_of_currents(m: &msg::mag_msgs::CurrentsStamped, n_coils: usize) -> Incoming {
    command_of_currents_a(&m.currents, m.header.seq, n_coils)
}

/// Serve the ECB services of `setup` on `b` (the board's semantics: [`answer`]).
fn serve_ecb(setup: &Setup, b: &Board) -> Result<Vec<rosrust::Service>, String> {
    use msg::ecb_msgs as srv;
    let names = &setup.ros.services;
    let mut v = Vec::new();
    macro_rules! serve {
        ($key:literal, $t:ty, |$r:ident| $req:expr, |$a:ident| $res:expr) => {{
            let n = names.name($key);
            let b = b.clone();
            v.push(
                rosrust::service::<$t, _>(n, move |$r| {
                    let $a = answer(&mut board(&b), $req);
                    Ok($res)
                })
                .map_err(|e| format!("rig-emulator: cannot serve {n}: {e}"))?,
            );
        }};
    }
    let eight_i32 = |v: [i64; 8]| v.map(|x| x as i32);
    let eight_u32 = |v: [i64; 8]| v.map(|x| x as u32);
    serve!(
        "enable_currents",
        srv::EnableCurrents,
        |r| EcbRequest::EnableCurrents(r.enable),
        |a| srv::EnableCurrentsRes {
            ret_code: a.ret_code
        }
    );
    serve!(
        "set_heartbeat_timeout",
        srv::SetHeartbeatTimeout,
        |r| EcbRequest::SetHeartbeatTimeout(r.timeout),
        |a| srv::SetHeartbeatTimeoutRes {
            ret_code: a.ret_code
        }
    );
    serve!(
        "get_heartbeat_timeout",
        srv::GetHeartbeatTimeout,
        |_r| EcbRequest::GetHeartbeatTimeout,
        |a| srv::GetHeartbeatTimeoutRes {
            ret_code: a.ret_code,
            timeout: a.value
        }
    );
    serve!(
        "set_max_current",
        srv::SetMaxCurrent,
        |r| EcbRequest::SetMaxCurrent(r.max_current_mA),
        |a| srv::SetMaxCurrentRes {
            ret_code: a.ret_code
        }
    );
    serve!(
        "get_max_current",
        srv::GetMaxCurrent,
        |_r| EcbRequest::GetMaxCurrent,
        |a| srv::GetMaxCurrentRes {
            ret_code: a.ret_code,
            max_current_mA: a.value
        }
    );
    serve!(
        "get_act_currents",
        srv::GetActCurrents,
        |_r| EcbRequest::GetActCurrents,
        |a| srv::GetActCurrentsRes {
            ret_code: a.ret_code,
            currents_mA: eight_i32(a.values)
        }
    );
    serve!(
        "get_coil_temp",
        srv::GetCoilTemp,
        |_r| EcbRequest::GetCoilTemp,
        |a| srv::GetCoilTempRes {
            ret_code: a.ret_code,
            coil_temps: eight_u32(a.values)
        }
    );
    serve!(
        "get_drive_temp",
        srv::GetDriveTemp,
        |_r| EcbRequest::GetDriveTemp,
        |a| srv::GetDriveTempRes {
            ret_code: a.ret_code,
            drive_temps: eight_u32(a.values)
        }
    );
    serve!(
        "get_ecb_status",
        srv::GetECBStatus,
        |_r| EcbRequest::GetEcbStatus,
        |a| srv::GetECBStatusRes {
            ret_code: a.ret_code,
            ecb_status: a.value
        }
    );
    Ok(v)
}

/// The rig emulator's ROS 1 side: one `TransformStamped` publisher per rigid body on the
/// agents' Vicon topics, the measured currents when the setup names a topic; it listens to
/// the ECB block (or `mag_msgs/CurrentsStamped` when the setup has no block topic) and
/// `/emns/release`, and serves the ECB services.
pub struct Ros1EmulatorSide {
    master: String,
    listening: String,
    bodies: Vec<(
        String,
        rosrust::Publisher<msg::geometry_msgs::TransformStamped>,
    )>,
    measured: Option<rosrust::Publisher<msg::mag_msgs::CurrentsStamped>>,
    _services: Vec<rosrust::Service>,
    _subs: Vec<rosrust::Subscriber>,
}

impl Ros1EmulatorSide {
    /// Join the graph at `master` as `emns_rig_emulator` with the topics of `setup`.
    pub fn join(
        master: &str,
        setup: &Setup,
        queue: &Queue,
        b: &Board,
    ) -> Result<Box<dyn EmulatorSide>, String> {
        init_node(master, "emns_rig_emulator")?;
        let mut subs = Vec::new();
        let n = setup.system.coils.len();
        let cant = |t: &str, e: rosrust::error::Error| {
            format!("rig-emulator: cannot subscribe to {t}: {e}")
        };
        let ros = &setup.ros;
        let listening = if !ros.ecb_topic.is_empty() {
            let q = queue.clone();
            let channels = setup.system.driver_channels.clone();
            subs.push(
                rosrust::subscribe(
                    &ros.ecb_topic,
                    4,
                    move |m: msg::ecb_msgs::CurrentsBlockStamped| {
                        push(&q, command_of_ecb(&m, &channels));
                    },
                )
                .map_err(|e| cant(&ros.ecb_topic, e))?,
            );
            format!("{} (ecb_msgs/CurrentsBlockStamped)", ros.ecb_topic)
        } else {
            let q = queue.clone();
            subs.push(
                rosrust::subscribe(&ros.currents_topic, 4, move |m: CurrentsIn| {
                    push(&q, command_of_currents(&m.0, n));
                })
                .map_err(|e| cant(&ros.currents_topic, e))?,
            );
            format!("{} (mag_msgs/CurrentsStamped)", ros.currents_topic)
        };
        let q = queue.clone();
        let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
        subs.push(
            rosrust::subscribe("/emns/release", 4, move |m: msg::std_msgs::String| {
                if let Some(r) = release_of(&names, &m.data) {
                    push(&q, r);
                }
            })
            .map_err(|e| cant("/emns/release", e))?,
        );
        let mut bodies = Vec::new();
        for a in &setup.agents {
            for topic in &a.vicon_topics {
                let p = rosrust::publish::<msg::geometry_msgs::TransformStamped>(topic, 4)
                    .map_err(|e| format!("rig-emulator: cannot advertise {topic}: {e}"))?;
                bodies.push((topic.trim_start_matches('/').to_string(), p));
            }
        }
        let measured = if ros.measured_topic.is_empty() {
            None
        } else {
            Some(
                rosrust::publish::<msg::mag_msgs::CurrentsStamped>(&ros.measured_topic, 4)
                    .map_err(|e| {
                        format!("rig-emulator: cannot advertise {}: {e}", ros.measured_topic)
                    })?,
            )
        };
        let services = if ros.services.enabled() {
            serve_ecb(setup, b)?
        } else {
            Vec::new()
        };
        Ok(Box::new(Ros1EmulatorSide {
            master: master.to_string(),
            listening,
            bodies,
            measured,
            _services: services,
            _subs: subs,
        }))
    }
}

impl EmulatorSide for Ros1EmulatorSide {
    fn pose(&mut self, index: usize, body: &crate::hw::protocol::Body, stamp_ns: u64) {
        let Some((child, p)) = self.bodies.get(index) else {
            return;
        };
        let mut m = msg::geometry_msgs::TransformStamped::default();
        m.header.stamp = rosrust::Time::from_nanos(stamp_ns as i64);
        m.header.frame_id = "world".into();
        m.child_frame_id = child.clone();
        let [x, y, z] = body.position_m;
        m.transform.translation.x = x;
        m.transform.translation.y = y;
        m.transform.translation.z = z;
        let [w, qx, qy, qz] = body.quat_wxyz;
        m.transform.rotation.w = w;
        m.transform.rotation.x = qx;
        m.transform.rotation.y = qy;
        m.transform.rotation.z = qz;
        let _ = p.send(m);
    }
    fn measured(&mut self, currents_a: &[f64]) {
        if let Some(p) = &self.measured {
            let _ = p.send(currents_msg("mns", currents_a));
        }
    }
    fn describe(&self) -> String {
        format!(
            "ROS master {} · currents from {} · poses on {}",
            self.master,
            self.listening,
            self.bodies
                .iter()
                .map(|(c, _)| format!("/{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}
