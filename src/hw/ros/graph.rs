//! What the ROS backend needs of a ROS graph, whichever ROS it is: pose subscriptions that
//! fill [`PoseSlot`]s, a measured-currents subscription, the currents and release
//! publishers, the ECB node's services, and (ROS 1) whether the master still answers. ROS 1
//! (`rosrust`, [`super::ros1`]) and ROS 2 (`ros2-client` on RustDDS, [`super::ros2`])
//! implement it; the tick side ([`super::RosBackend`]), the ECB link ([`super::ecb`]) and
//! everything the runtime sees are one code for both.
//!
//! Invariants: every callback a graph runs (subscriber threads) only writes slots — it never
//! blocks the tick; a publisher closure is called from the backend's publisher thread only.

use super::slot::{CurrentsSlot, PoseSlot};
use crate::config::setup::Setup;
use std::sync::Arc;

/// A request to the ECB node, by role (the service's name comes from the setup).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EcbRequest {
    /// `EnableCurrents(enable)`.
    EnableCurrents(bool),
    /// `SetHeartbeatTimeout(timeout ms)`.
    SetHeartbeatTimeout(u32),
    /// `GetHeartbeatTimeout`.
    GetHeartbeatTimeout,
    /// `SetMaxCurrent(max_current_mA)`.
    SetMaxCurrent(u32),
    /// `GetMaxCurrent`.
    GetMaxCurrent,
    /// `GetActCurrents`.
    GetActCurrents,
    /// `GetCoilTemp`.
    GetCoilTemp,
    /// `GetDriveTemp`.
    GetDriveTemp,
    /// `GetECBStatus`.
    GetEcbStatus,
}

impl EcbRequest {
    /// The role's key in [`crate::config::setup::ECB_SERVICES`].
    pub fn key(self) -> &'static str {
        match self {
            EcbRequest::EnableCurrents(_) => "enable_currents",
            EcbRequest::SetHeartbeatTimeout(_) => "set_heartbeat_timeout",
            EcbRequest::GetHeartbeatTimeout => "get_heartbeat_timeout",
            EcbRequest::SetMaxCurrent(_) => "set_max_current",
            EcbRequest::GetMaxCurrent => "get_max_current",
            EcbRequest::GetActCurrents => "get_act_currents",
            EcbRequest::GetCoilTemp => "get_coil_temp",
            EcbRequest::GetDriveTemp => "get_drive_temp",
            EcbRequest::GetEcbStatus => "get_ecb_status",
        }
    }
}

/// The ECB node's answer: `ret_code`, the one number a `Get…` returns (timeout ms, limit
/// mA, status), and the eight a `Get…Currents`/`…Temp` returns (mA or °C, coil order).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EcbAnswer {
    /// 0: success.
    pub ret_code: u8,
    /// The single value of the answer (0 when it has none).
    pub value: u32,
    /// The eight values of the answer (0 when it has none).
    pub values: [i64; 8],
}

/// The eight values of an answer (`int32[8]`, `uint32[8]`) as [`EcbAnswer::values`].
pub fn eight<T: Copy + Into<i64>>(v: &[T]) -> [i64; 8] {
    let mut out = [0; 8];
    for (o, x) in out.iter_mut().zip(v) {
        *o = (*x).into();
    }
    out
}

/// Calls to the ECB node's services.
pub trait EcbCalls: Send {
    /// The service names of `wanted` the graph offers now.
    fn offered(&self, wanted: &[&str]) -> Vec<String>;
    /// Call the service `name` (an `Err` is a call that did not complete: no answer in
    /// time, a broken connection).
    fn call(&mut self, name: &str, req: EcbRequest) -> Result<EcbAnswer, String>;
}

/// A publisher closure: called with the currents (A, coil order) from the publisher thread.
pub type Publish = Box<dyn FnMut(&[f64]) + Send>;

/// The release notice's publisher: called with the agent's name.
pub type PublishRelease = Box<dyn FnMut(&str) + Send>;

/// A ROS graph the backend joined as a node.
pub trait Graph: Send {
    /// `ros1` or `ros2`, for messages.
    fn kind(&self) -> &'static str;
    /// Where it is (the master's URI, the DDS domain).
    fn describe(&self) -> String;
    /// Subscribe a `geometry_msgs/TransformStamped` topic: its thread writes each pose that
    /// [`super::wire::pose_sample_of`] keeps into `slot`.
    fn subscribe_pose(
        &mut self,
        topic: &str,
        slot: Arc<PoseSlot>,
        mono0_ns: u64,
        max_latency_s: f64,
    ) -> Result<(), String>;
    /// Subscribe the drivers' measured currents (`mag_msgs/CurrentsStamped`) into `slot`.
    fn subscribe_measured(&mut self, topic: &str, slot: Arc<CurrentsSlot>) -> Result<(), String>;
    /// Advertise the setup's currents topics; the closure publishes one command on each.
    fn currents_publisher(&mut self, setup: &Setup) -> Result<Publish, String>;
    /// Advertise `/emns/release` (`std_msgs/String`, the agent's name); `None` if it cannot.
    fn release_publisher(&mut self) -> Option<PublishRelease>;
    /// A client for the ECB node's services.
    fn ecb_calls(&mut self) -> Result<Box<dyn EcbCalls>, String>;
    /// A check the backend's watcher thread calls every 0.5 s: false once the graph's
    /// centre stopped answering (ROS 1's master); `None` when there is none (ROS 2).
    fn liveness(&self) -> Option<Box<dyn Fn() -> bool + Send>>;
}
