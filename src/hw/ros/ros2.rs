//! The ROS 2 graph (`--rig ros2:domain=N[,services=cyclone|enhanced|basic]`): `ros2-client` on
//! RustDDS (pure Rust; no ROS 2 installation to build or run). The same roles as ROS 1, in
//! ROS 2's names: topics `rt/<name>`, types `pkg::msg::dds_::Type_`, services as the request
//! and reply topics `rq/<name>Request` / `rr/<name>Reply` of `pkg::srv::dds_::Type_Request_` /
//! `…_Response_`, all CDR. The lab's `mag_msgs` and `ecb_msgs` are taken as they would be
//! ported to ROS 2: the same package, message and field names; ROS 1's `Header.seq` is gone
//! (ROS 2's header has none) and a request without fields carries ROS 2's placeholder byte.
//!
//! QoS: poses as a Vicon bridge publishes sensor data (best effort, keep last 1); currents
//! and the release notice reliable (keep last 1: a newer command replaces an older one that
//! was not yet delivered); services reliable. Service calls wait at most 1 s for their reply.
//!
//! Invariants: a subscription's thread only writes its slot; the node (and with it its
//! discovery information, which ROS 2 tools read) lives as long as the backend; every
//! thread here stops when the graph is dropped.

use super::emulator_io::{
    answer, board, command_of_block, command_of_currents_a, push, release_of, Board, EmulatorSide,
    Queue,
};
use super::graph::{eight, EcbAnswer, EcbCalls, EcbRequest, Graph, Publish, PublishRelease};
use super::slot::{CurrentsSlot, PoseSlot};
use super::wire::{
    ecb_block_ma, measured_sample_of, pose_sample_of, ECB_CHANNELS, MAX_ROS_CURRENTS,
};
use crate::config::setup::Setup;
use crate::runtime::realtime::mono_ns;
use ros2_client::{
    Context, ContextOptions, Message, MessageTypeName, Name, Node, NodeName, NodeOptions,
    QosProfile, ServiceMapping, ServiceTypeName,
};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The ROS 2 messages emns speaks (CDR through serde, fields in the definitions' order).
#[allow(missing_docs, non_snake_case)]
pub mod msg {
    use serde::{Deserialize, Serialize};

    /// `builtin_interfaces/msg/Time`.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Time {
        pub sec: i32,
        pub nanosec: u32,
    }

    impl Time {
        /// From unix ns.
        pub fn from_unix_ns(ns: u64) -> Time {
            Time {
                sec: (ns / 1_000_000_000) as i32,
                nanosec: (ns % 1_000_000_000) as u32,
            }
        }
        /// As unix s.
        pub fn unix_s(&self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }

    /// `std_msgs/msg/Header`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Header {
        pub stamp: Time,
        pub frame_id: String,
    }

    /// `geometry_msgs/msg/Vector3`.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Vector3 {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }

    /// `geometry_msgs/msg/Quaternion`.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        pub x: f64,
        pub y: f64,
        pub z: f64,
        pub w: f64,
    }

    /// `geometry_msgs/msg/Transform`.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Transform {
        pub translation: Vector3,
        pub rotation: Quaternion,
    }

    /// `geometry_msgs/msg/TransformStamped`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct TransformStamped {
        pub header: Header,
        pub child_frame_id: String,
        pub transform: Transform,
    }

    /// `mag_msgs/msg/CurrentsStamped` (A, coil order).
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct CurrentsStamped {
        pub header: Header,
        pub currents: Vec<f64>,
    }

    /// `ecb_msgs/msg/CurrentsBlock` (`int32[320] currents_mA`, `bool direct`).
    #[derive(Clone, Debug, PartialEq)]
    pub struct CurrentsBlock {
        pub currents_mA: [i32; super::ECB_CHANNELS],
        pub direct: bool,
    }

    impl Default for CurrentsBlock {
        fn default() -> Self {
            CurrentsBlock {
                currents_mA: [0; super::ECB_CHANNELS],
                direct: false,
            }
        }
    }

    // a fixed array is a CDR tuple (no length); serde's arrays stop at 32 elements
    impl Serialize for CurrentsBlock {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            use serde::ser::SerializeTuple;
            let mut t = s.serialize_tuple(super::ECB_CHANNELS + 1)?;
            for v in &self.currents_mA {
                t.serialize_element(v)?;
            }
            t.serialize_element(&self.direct)?;
            t.end()
        }
    }

    impl<'de> Deserialize<'de> for CurrentsBlock {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = CurrentsBlock;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    write!(f, "int32[320] then a bool")
                }
                fn visit_seq<A: serde::de::SeqAccess<'de>>(
                    self,
                    mut a: A,
                ) -> Result<CurrentsBlock, A::Error> {
                    let mut b = CurrentsBlock::default();
                    for (k, v) in b.currents_mA.iter_mut().enumerate() {
                        *v = a
                            .next_element()?
                            .ok_or_else(|| serde::de::Error::invalid_length(k, &self))?;
                    }
                    b.direct = a
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(320, &self))?;
                    Ok(b)
                }
            }
            d.deserialize_tuple(super::ECB_CHANNELS + 1, V)
        }
    }

    /// `ecb_msgs/msg/CurrentsBlockStamped`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct CurrentsBlockStamped {
        pub header: Header,
        pub block: CurrentsBlock,
    }

    /// `std_msgs/msg/String`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct StringMsg {
        pub data: String,
    }

    /// A request without fields (ROS 2's IDL gives it one placeholder byte).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Empty {
        pub structure_needs_at_least_one_member: u8,
    }

    /// `EnableCurrents` request.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Enable {
        pub enable: bool,
    }

    /// A request of one `uint32` (`SetHeartbeatTimeout.timeout`, `SetMaxCurrent.max_current_mA`).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct U32 {
        pub value: u32,
    }

    /// A response of `uint8 ret_code`.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Code {
        pub ret_code: u8,
    }

    /// A response of `uint8 ret_code`, `uint32 …` (timeout, limit, status).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct CodeU32 {
        pub ret_code: u8,
        pub value: u32,
    }

    /// `GetActCurrents` response (`int32[8] currents_mA`).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct CodeI32x8 {
        pub ret_code: u8,
        pub values: [i32; 8],
    }

    /// `GetCoilTemp` / `GetDriveTemp` response (`uint32[8]`).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct CodeU32x8 {
        pub ret_code: u8,
        pub values: [u32; 8],
    }
}

macro_rules! messages {
    ($($t:ty),*) => { $(impl Message for $t {})* };
}
messages!(
    msg::TransformStamped,
    msg::CurrentsStamped,
    msg::CurrentsBlockStamped,
    msg::StringMsg,
    msg::Empty,
    msg::Enable,
    msg::U32,
    msg::Code,
    msg::CodeU32,
    msg::CodeI32x8,
    msg::CodeU32x8
);

/// A fully qualified name (`/vicon/a/a`) as ros2-client's namespace + base name.
pub fn name(full: &str) -> Result<Name, String> {
    let full = if full.starts_with('/') {
        full.to_string()
    } else {
        format!("/{full}")
    };
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", &full));
    Name::new(if ns.is_empty() { "/" } else { ns }, base)
        .map_err(|e| format!("ros2 rig: `{full}` is not a ROS 2 name: {e:?}"))
}

/// The mapping of `services=`.
pub fn service_mapping(s: &str) -> ServiceMapping {
    match s {
        "enhanced" => ServiceMapping::Enhanced,
        "basic" => ServiceMapping::Basic,
        _ => ServiceMapping::Cyclone,
    }
}

/// Sensor data (poses): best effort, keep last 1.
pub fn sensor_qos() -> QosProfile {
    QosProfile::subscription_default()
}

/// Commands and services: reliable, keep last 1.
pub fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
}

/// Join a DDS domain as a ROS 2 node (its spinner thread serves ROS 2's node services and
/// stops with the node).
pub fn join_node(domain: u16, node_name: &str) -> Result<(Context, Node), String> {
    let ctx = Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|e| format!("ros2 rig: cannot join DDS domain {domain}: {e:?}"))?;
    let (ns, base) = match node_name.rsplit_once('/') {
        Some((ns, b)) if !ns.is_empty() => (ns.to_string(), b.to_string()),
        _ => (
            "/".to_string(),
            node_name.trim_start_matches('/').to_string(),
        ),
    };
    let mut node = ctx
        .new_node(
            NodeName::new(&ns, &base)
                .map_err(|e| format!("ros2 rig: node name `{node_name}`: {e:?}"))?,
            NodeOptions::new(),
        )
        .map_err(|e| format!("ros2 rig: cannot create the node `{node_name}`: {e:?}"))?;
    let spinner = node
        .spinner()
        .map_err(|e| format!("ros2 rig: cannot start the node's spinner: {e:?}"))?;
    std::thread::Builder::new()
        .name("emns-ros2-spin".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .map_err(|e| format!("ros2 rig: cannot start the node's spinner: {e}"))?;
    Ok((ctx, node))
}

/// Run `on_message` for every message of `sub` on its own thread until `stop`.
pub fn spawn_reader<M: Message + 'static>(
    what: &str,
    mut sub: ros2_client::Subscription<M>,
    stop: Arc<AtomicBool>,
    mut on_message: impl FnMut(M) + Send + 'static,
) -> Result<(), String>
where
    ros2_client::Subscription<M>: Send,
{
    use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
    let mut poll = Poll::new().map_err(|e| format!("ros2 rig: {what}: {e}"))?;
    poll.registry()
        .register(&mut sub, Token(0), Interest::READABLE)
        .map_err(|e| format!("ros2 rig: {what}: {e}"))?;
    std::thread::Builder::new()
        .name("emns-ros2-rx".into())
        .spawn(move || {
            let mut events = Events::with_capacity(8);
            while !stop.load(Ordering::Relaxed) {
                let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
                // edge-triggered: take everything that has arrived
                while let Ok(Some((m, _))) = sub.take() {
                    on_message(m);
                }
            }
        })
        .map(|_| ())
        .map_err(|e| format!("ros2 rig: {what}: {e}"))
}

fn unix_s() -> f64 {
    crate::hw::protocol::unix_ns() as f64 * 1e-9
}

fn header(frame_id: &str) -> msg::Header {
    msg::Header {
        stamp: msg::Time::from_unix_ns(crate::hw::protocol::unix_ns()),
        frame_id: frame_id.to_string(),
    }
}

/// emns as a ROS 2 node.
pub struct Ros2Graph {
    domain: u16,
    services: String,
    ctx: Context,
    node: Arc<Mutex<Node>>,
    stop: Arc<AtomicBool>,
}

impl Ros2Graph {
    /// Join `domain` as `node_name`; `services` is the service mapping (`cyclone`, …).
    pub fn join(domain: u16, services: &str, node_name: &str) -> Result<Ros2Graph, String> {
        let (ctx, node) = join_node(domain, node_name)?;
        Ok(Ros2Graph {
            domain,
            services: services.to_string(),
            ctx,
            node: Arc::new(Mutex::new(node)),
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    fn with_node<T>(&self, f: impl FnOnce(&mut Node) -> Result<T, String>) -> Result<T, String> {
        let mut n = self
            .node
            .lock()
            .map_err(|_| "ros2 rig: the node's lock is poisoned".to_string())?;
        f(&mut n)
    }

    fn publisher<M: Message + Serialize>(
        &self,
        topic: &str,
        pkg: &str,
        ty: &str,
    ) -> Result<ros2_client::Publisher<M>, String> {
        self.with_node(|n| {
            let t = n
                .create_topic(
                    &name(topic)?,
                    MessageTypeName::new(pkg, ty),
                    &reliable_qos(),
                )
                .map_err(|e| format!("ros2 rig: cannot create {topic}: {e:?}"))?;
            n.create_publisher::<M>(&t, None)
                .map_err(|e| format!("ros2 rig: cannot advertise {topic}: {e:?}"))
        })
    }

    fn subscription<M: Message + for<'de> Deserialize<'de> + 'static>(
        &self,
        topic: &str,
        pkg: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<ros2_client::Subscription<M>, String> {
        self.with_node(|n| {
            let t = n
                .create_topic(&name(topic)?, MessageTypeName::new(pkg, ty), &qos)
                .map_err(|e| format!("ros2 rig: cannot create {topic}: {e:?}"))?;
            n.create_subscription::<M>(&t, Some(qos))
                .map_err(|e| format!("ros2 rig: cannot subscribe to {topic}: {e:?}"))
        })
    }
}

impl Drop for Ros2Graph {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl Graph for Ros2Graph {
    fn kind(&self) -> &'static str {
        "ros2"
    }
    fn describe(&self) -> String {
        format!(
            "DDS domain {}, services mapped as {}",
            self.domain, self.services
        )
    }
    fn subscribe_pose(
        &mut self,
        topic: &str,
        slot: Arc<PoseSlot>,
        mono0_ns: u64,
        max_latency_s: f64,
    ) -> Result<(), String> {
        let sub = self.subscription::<msg::TransformStamped>(
            topic,
            "geometry_msgs",
            "TransformStamped",
            sensor_qos(),
        )?;
        spawn_reader(topic, sub, self.stop.clone(), move |m| {
            let arrival = (mono_ns().saturating_sub(mono0_ns)) as f64 * 1e-9;
            let q = &m.transform.rotation;
            let (old, _) = slot.read();
            if let Some(v) = pose_sample_of(
                m.header.stamp.unix_s(),
                [q.w, q.x, q.y, q.z],
                unix_s(),
                arrival,
                max_latency_s,
                &old,
            ) {
                slot.write(&v);
            }
        })
    }
    fn subscribe_measured(&mut self, topic: &str, slot: Arc<CurrentsSlot>) -> Result<(), String> {
        let sub = self.subscription::<msg::CurrentsStamped>(
            topic,
            "mag_msgs",
            "CurrentsStamped",
            reliable_qos(),
        )?;
        spawn_reader(topic, sub, self.stop.clone(), move |m| {
            if m.currents.len() <= MAX_ROS_CURRENTS {
                if let Some(v) = measured_sample_of(&m.currents) {
                    slot.write(&v);
                }
            }
        })
    }
    fn currents_publisher(&mut self, setup: &Setup) -> Result<Publish, String> {
        let ros = &setup.ros;
        let mag = if ros.currents_topic.is_empty() {
            None
        } else {
            Some(self.publisher::<msg::CurrentsStamped>(
                &ros.currents_topic,
                "mag_msgs",
                "CurrentsStamped",
            )?)
        };
        let ecb = if ros.ecb_topic.is_empty() {
            None
        } else {
            Some(self.publisher::<msg::CurrentsBlockStamped>(
                &ros.ecb_topic,
                "ecb_msgs",
                "CurrentsBlockStamped",
            )?)
        };
        let frame = ros.frame_id.clone();
        let channels = setup.system.driver_channels.clone();
        Ok(Box::new(move |currents: &[f64]| {
            if let Some(p) = &mag {
                let _ = p.publish(msg::CurrentsStamped {
                    header: header(&frame),
                    currents: currents.to_vec(),
                });
            }
            if let Some(p) = &ecb {
                let _ = p.publish(msg::CurrentsBlockStamped {
                    header: header(&frame),
                    block: msg::CurrentsBlock {
                        currents_mA: ecb_block_ma(currents, &channels),
                        direct: false,
                    },
                });
            }
        }))
    }
    fn release_publisher(&mut self) -> Option<PublishRelease> {
        let p = self
            .publisher::<msg::StringMsg>("/emns/release", "std_msgs", "String")
            .ok()?;
        Some(Box::new(move |agent: &str| {
            let _ = p.publish(msg::StringMsg {
                data: agent.to_string(),
            });
        }))
    }
    fn ecb_calls(&mut self) -> Result<Box<dyn EcbCalls>, String> {
        Ok(Box::new(Ros2Ecb {
            ctx: self.ctx.clone(),
            node: self.node.clone(),
            mapping: service_mapping(&self.services),
            clients: Default::default(),
        }))
    }
    fn liveness(&self) -> Option<Box<dyn Fn() -> bool + Send>> {
        None
    }
}

/// The ECB services over ROS 2: one client per service, made at its first call.
struct Ros2Ecb {
    ctx: Context,
    node: Arc<Mutex<Node>>,
    mapping: ServiceMapping,
    clients: std::collections::HashMap<String, Box<dyn std::any::Any + Send>>,
}

/// The `ecb_msgs/srv` type name of a request.
fn service_type(req: EcbRequest) -> &'static str {
    match req {
        EcbRequest::EnableCurrents(_) => "EnableCurrents",
        EcbRequest::SetHeartbeatTimeout(_) => "SetHeartbeatTimeout",
        EcbRequest::GetHeartbeatTimeout => "GetHeartbeatTimeout",
        EcbRequest::SetMaxCurrent(_) => "SetMaxCurrent",
        EcbRequest::GetMaxCurrent => "GetMaxCurrent",
        EcbRequest::GetActCurrents => "GetActCurrents",
        EcbRequest::GetCoilTemp => "GetCoilTemp",
        EcbRequest::GetDriveTemp => "GetDriveTemp",
        EcbRequest::GetEcbStatus => "GetECBStatus",
    }
}

impl Ros2Ecb {
    fn call_typed<Req, Resp>(&mut self, service: &str, ty: &str, req: Req) -> Result<Resp, String>
    where
        Req: Message + Clone + Serialize + Send + 'static,
        Resp: Message + for<'de> Deserialize<'de> + Send + 'static,
        ros2_client::Client<Req, Resp>: Send,
    {
        let fresh = !self.clients.contains_key(service);
        if fresh {
            let mut node = self
                .node
                .lock()
                .map_err(|_| "ros2 rig: the node's lock is poisoned".to_string())?;
            let c = node
                .create_client::<Req, Resp>(
                    self.mapping,
                    &name(service)?,
                    &ServiceTypeName::new("ecb_msgs", ty),
                    reliable_qos(),
                    reliable_qos(),
                )
                .map_err(|e| format!("the ECB service {service} cannot be called: {e:?}"))?;
            self.clients.insert(service.to_string(), Box::new(c));
        }
        let c = self
            .clients
            .get(service)
            .and_then(|c| c.downcast_ref::<ros2_client::Client<Req, Resp>>())
            .ok_or_else(|| format!("the ECB service {service} is used with two types"))?;
        // a new client's request writer matches the server's reader only after discovery
        // (a reliable, volatile writer drops what it sent before): the request is sent again
        // every 250 ms until its reply comes (the ECB's requests are idempotent), for up to 3 s
        // on a new client and 1 s after
        let budget = Duration::from_secs(if fresh { 3 } else { 1 });
        let end = Instant::now() + budget;
        while Instant::now() < end {
            let id = c
                .send_request(req.clone())
                .map_err(|e| format!("the ECB service {service} cannot be called: {e:?}"))?;
            let resend = (Instant::now() + Duration::from_millis(250)).min(end);
            while Instant::now() < resend {
                match c.receive_response() {
                    Ok(Some((rid, r))) if rid == id => return Ok(r),
                    Ok(Some(_)) => {}
                    Ok(None) => std::thread::sleep(Duration::from_micros(200)),
                    Err(e) => return Err(format!("the ECB service {service} failed: {e:?}")),
                }
            }
        }
        Err(format!(
            "the ECB service {service} did not answer within {} s",
            budget.as_secs()
        ))
    }
}

impl EcbCalls for Ros2Ecb {
    fn offered(&self, wanted: &[&str]) -> Vec<String> {
        // a server is a reader of the service's request topic
        let readers: Vec<String> = self
            .ctx
            .domain_participant()
            .discovered_readers()
            .iter()
            .map(|r| r.subscription_topic_data.topic_name().clone())
            .collect();
        wanted
            .iter()
            .filter(|w| {
                let rq = format!(
                    "rq{}Request",
                    if w.starts_with('/') {
                        w.to_string()
                    } else {
                        format!("/{w}")
                    }
                );
                readers.contains(&rq)
            })
            .map(|w| w.to_string())
            .collect()
    }
    fn call(&mut self, service: &str, req: EcbRequest) -> Result<EcbAnswer, String> {
        use msg::*;
        let ty = service_type(req);
        let empty = Empty::default();
        let a = |ret_code: u8, value: u32, values: [i64; 8]| EcbAnswer {
            ret_code,
            value,
            values,
        };
        Ok(match req {
            EcbRequest::EnableCurrents(enable) => {
                let r: Code = self.call_typed(service, ty, Enable { enable })?;
                a(r.ret_code, 0, [0; 8])
            }
            EcbRequest::SetHeartbeatTimeout(value) | EcbRequest::SetMaxCurrent(value) => {
                let r: Code = self.call_typed(service, ty, U32 { value })?;
                a(r.ret_code, 0, [0; 8])
            }
            EcbRequest::GetHeartbeatTimeout
            | EcbRequest::GetMaxCurrent
            | EcbRequest::GetEcbStatus => {
                let r: CodeU32 = self.call_typed(service, ty, empty)?;
                a(r.ret_code, r.value, [0; 8])
            }
            EcbRequest::GetActCurrents => {
                let r: CodeI32x8 = self.call_typed(service, ty, empty)?;
                a(r.ret_code, 0, eight(&r.values))
            }
            EcbRequest::GetCoilTemp | EcbRequest::GetDriveTemp => {
                let r: CodeU32x8 = self.call_typed(service, ty, empty)?;
                a(r.ret_code, 0, eight(&r.values))
            }
        })
    }
}

/// One service of the emulated board: answer every waiting request (returns how many).
type Serve = Box<dyn FnMut() -> usize + Send>;

fn serve<Req, Resp>(
    node: &mut Node,
    service: &str,
    ty: &str,
    b: &Board,
    request: fn(Req) -> EcbRequest,
    response: fn(EcbAnswer) -> Resp,
) -> Result<Serve, String>
where
    Req: Message + Clone + for<'de> Deserialize<'de> + Send + 'static,
    Resp: Message + Serialize + Send + 'static,
    ros2_client::Server<Req, Resp>: Send,
{
    let server = node
        .create_server::<Req, Resp>(
            ServiceMapping::Cyclone,
            &name(service)?,
            &ServiceTypeName::new("ecb_msgs", ty),
            reliable_qos(),
            reliable_qos(),
        )
        .map_err(|e| format!("rig-emulator: cannot serve {service}: {e:?}"))?;
    let b = b.clone();
    Ok(Box::new(move || {
        let mut n = 0;
        while let Ok(Some((id, req))) = server.receive_request() {
            let a = answer(&mut board(&b), request(req));
            let _ = server.send_response(id, response(a));
            n += 1;
        }
        n
    }))
}

/// The emulated board's nine services (rmw_cyclonedds's mapping).
fn serve_ecb(node: &mut Node, setup: &Setup, b: &Board) -> Result<Vec<Serve>, String> {
    use msg::*;
    let n = |key: &str| setup.ros.services.name(key).to_string();
    let code = |a: EcbAnswer| Code {
        ret_code: a.ret_code,
    };
    let code_u32 = |a: EcbAnswer| CodeU32 {
        ret_code: a.ret_code,
        value: a.value,
    };
    let code_u32x8 = |a: EcbAnswer| CodeU32x8 {
        ret_code: a.ret_code,
        values: a.values.map(|v| v as u32),
    };
    Ok(vec![
        serve(
            node,
            &n("enable_currents"),
            "EnableCurrents",
            b,
            |r: Enable| EcbRequest::EnableCurrents(r.enable),
            code,
        )?,
        serve(
            node,
            &n("set_heartbeat_timeout"),
            "SetHeartbeatTimeout",
            b,
            |r: U32| EcbRequest::SetHeartbeatTimeout(r.value),
            code,
        )?,
        serve(
            node,
            &n("get_heartbeat_timeout"),
            "GetHeartbeatTimeout",
            b,
            |_: Empty| EcbRequest::GetHeartbeatTimeout,
            code_u32,
        )?,
        serve(
            node,
            &n("set_max_current"),
            "SetMaxCurrent",
            b,
            |r: U32| EcbRequest::SetMaxCurrent(r.value),
            code,
        )?,
        serve(
            node,
            &n("get_max_current"),
            "GetMaxCurrent",
            b,
            |_: Empty| EcbRequest::GetMaxCurrent,
            code_u32,
        )?,
        serve(
            node,
            &n("get_act_currents"),
            "GetActCurrents",
            b,
            |_: Empty| EcbRequest::GetActCurrents,
            |a| CodeI32x8 {
                ret_code: a.ret_code,
                values: a.values.map(|v| v as i32),
            },
        )?,
        serve(
            node,
            &n("get_coil_temp"),
            "GetCoilTemp",
            b,
            |_: Empty| EcbRequest::GetCoilTemp,
            code_u32x8,
        )?,
        serve(
            node,
            &n("get_drive_temp"),
            "GetDriveTemp",
            b,
            |_: Empty| EcbRequest::GetDriveTemp,
            code_u32x8,
        )?,
        serve(
            node,
            &n("get_ecb_status"),
            "GetECBStatus",
            b,
            |_: Empty| EcbRequest::GetEcbStatus,
            code_u32,
        )?,
    ])
}

/// The rig emulator's ROS 2 side (`emns rig-emulator --ros2`): the same topics and services
/// as ROS 1's ([`super::ros1::Ros1EmulatorSide`]), in ROS 2's names.
pub struct Ros2EmulatorSide {
    domain: u16,
    listening: String,
    bodies: Vec<(String, ros2_client::Publisher<msg::TransformStamped>)>,
    measured: Option<ros2_client::Publisher<msg::CurrentsStamped>>,
    stop: Arc<AtomicBool>,
    _node: Node,
}

impl Drop for Ros2EmulatorSide {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl Ros2EmulatorSide {
    /// Join `domain` as `emns_rig_emulator` with the topics and services of `setup`.
    pub fn join(
        domain: u16,
        setup: &Setup,
        queue: &Queue,
        b: &Board,
    ) -> Result<Box<dyn EmulatorSide>, String> {
        let (_ctx, mut node) = join_node(domain, "emns_rig_emulator")?;
        let stop = Arc::new(AtomicBool::new(false));
        let ros = &setup.ros;
        let topic = |node: &mut Node, t: &str, pkg: &str, ty: &str, qos: &QosProfile| {
            node.create_topic(&name(t)?, MessageTypeName::new(pkg, ty), qos)
                .map_err(|e| format!("rig-emulator: cannot create {t}: {e:?}"))
        };
        let cant = |t: &str, e: ros2_client::CreateError| {
            format!("rig-emulator: cannot subscribe to {t}: {e:?}")
        };
        let listening = if !ros.ecb_topic.is_empty() {
            let t = topic(
                &mut node,
                &ros.ecb_topic,
                "ecb_msgs",
                "CurrentsBlockStamped",
                &reliable_qos(),
            )?;
            let sub = node
                .create_subscription::<msg::CurrentsBlockStamped>(&t, None)
                .map_err(|e| cant(&ros.ecb_topic, e))?;
            let (q, channels, mut seq) =
                (queue.clone(), setup.system.driver_channels.clone(), 0u32);
            spawn_reader(&ros.ecb_topic, sub, stop.clone(), move |m| {
                push(&q, command_of_block(&m.block.currents_mA, seq, &channels));
                seq = seq.wrapping_add(1);
            })?;
            format!("{} (ecb_msgs/CurrentsBlockStamped)", ros.ecb_topic)
        } else {
            let t = topic(
                &mut node,
                &ros.currents_topic,
                "mag_msgs",
                "CurrentsStamped",
                &reliable_qos(),
            )?;
            let sub = node
                .create_subscription::<msg::CurrentsStamped>(&t, None)
                .map_err(|e| cant(&ros.currents_topic, e))?;
            let (q, n, mut seq) = (queue.clone(), setup.system.coils.len(), 0u32);
            spawn_reader(&ros.currents_topic, sub, stop.clone(), move |m| {
                push(&q, command_of_currents_a(&m.currents, seq, n));
                seq = seq.wrapping_add(1);
            })?;
            format!("{} (mag_msgs/CurrentsStamped)", ros.currents_topic)
        };
        {
            let t = topic(
                &mut node,
                "/emns/release",
                "std_msgs",
                "String",
                &reliable_qos(),
            )?;
            let sub = node
                .create_subscription::<msg::StringMsg>(&t, None)
                .map_err(|e| cant("/emns/release", e))?;
            let q = queue.clone();
            let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
            spawn_reader("/emns/release", sub, stop.clone(), move |m| {
                if let Some(r) = release_of(&names, &m.data) {
                    push(&q, r);
                }
            })?;
        }
        let mut bodies = Vec::new();
        for a in &setup.agents {
            for t in &a.vicon_topics {
                let topic = topic(
                    &mut node,
                    t,
                    "geometry_msgs",
                    "TransformStamped",
                    &sensor_qos(),
                )?;
                let p = node
                    .create_publisher::<msg::TransformStamped>(&topic, None)
                    .map_err(|e| format!("rig-emulator: cannot advertise {t}: {e:?}"))?;
                bodies.push((t.trim_start_matches('/').to_string(), p));
            }
        }
        let measured = if ros.measured_topic.is_empty() {
            None
        } else {
            let t = topic(
                &mut node,
                &ros.measured_topic,
                "mag_msgs",
                "CurrentsStamped",
                &reliable_qos(),
            )?;
            Some(
                node.create_publisher::<msg::CurrentsStamped>(&t, None)
                    .map_err(|e| {
                        format!(
                            "rig-emulator: cannot advertise {}: {e:?}",
                            ros.measured_topic
                        )
                    })?,
            )
        };
        if ros.services.enabled() {
            let mut servers = serve_ecb(&mut node, setup, b)?;
            let s = stop.clone();
            std::thread::Builder::new()
                .name("emns-ros2-ecb".into())
                .spawn(move || {
                    while !s.load(Ordering::Relaxed) {
                        let answered: usize = servers.iter_mut().map(|f| f()).sum();
                        if answered == 0 {
                            std::thread::sleep(Duration::from_micros(300));
                        }
                    }
                })
                .map_err(|e| format!("rig-emulator: cannot start the ECB services: {e}"))?;
        }
        Ok(Box::new(Ros2EmulatorSide {
            domain,
            listening,
            bodies,
            measured,
            stop,
            _node: node,
        }))
    }
}

impl EmulatorSide for Ros2EmulatorSide {
    fn pose(&mut self, index: usize, body: &crate::hw::protocol::Body, stamp_ns: u64) {
        let Some((child, p)) = self.bodies.get(index) else {
            return;
        };
        let [x, y, z] = body.position_m;
        let [w, qx, qy, qz] = body.quat_wxyz;
        let _ = p.publish(msg::TransformStamped {
            header: msg::Header {
                stamp: msg::Time::from_unix_ns(stamp_ns),
                frame_id: "world".into(),
            },
            child_frame_id: child.clone(),
            transform: msg::Transform {
                translation: msg::Vector3 { x, y, z },
                rotation: msg::Quaternion {
                    x: qx,
                    y: qy,
                    z: qz,
                    w,
                },
            },
        });
    }
    fn measured(&mut self, currents_a: &[f64]) {
        if let Some(p) = &self.measured {
            let _ = p.publish(msg::CurrentsStamped {
                header: header("mns"),
                currents: currents_a.to_vec(),
            });
        }
    }
    fn describe(&self) -> String {
        format!(
            "ROS 2 DDS domain {} · currents from {} · poses on {}",
            self.domain,
            self.listening,
            self.bodies
                .iter()
                .map(|(c, _)| format!("/{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}
