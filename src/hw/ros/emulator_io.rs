//! The rig emulator's ROS side, whichever ROS (`emns rig-emulator --ros` / `--ros2`): it
//! takes what emns publishes (the ECB block or the currents, the release notice) into the
//! emulator's queue, publishes the simulated rig's poses, and plays the ECB node behind its
//! services with the board's semantics ([`EcbBoard`], [`answer`]) — so the tests drive emns
//! against a real ROS master or a real DDS domain. The transport is an [`EmulatorSide`]
//! (ROS 1: [`super::ros1`], ROS 2: [`super::ros2`]); everything else is this one code.

use super::graph::{EcbAnswer, EcbRequest};
use crate::config::setup::Setup;
use crate::hw::emulator::Incoming;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// The emulated board behind the ECB services: what the services set and read.
#[derive(Clone, Debug)]
pub struct EcbBoard {
    /// `EnableCurrents`: outputs flow only while true.
    pub enabled: bool,
    /// `SetHeartbeatTimeout` (ms; 0: not set, the emulator's own timeout).
    pub heartbeat_timeout_ms: u32,
    /// `SetMaxCurrent` (mA).
    pub max_current_ma: u32,
    /// Driver outputs (mA), coil order.
    pub currents_ma: [i32; 8],
    /// Coil temperatures (°C).
    pub coil_temps: [u32; 8],
    /// Drive temperatures (°C).
    pub drive_temps: [u32; 8],
    /// Latched faults (the emulator's fault bits; 0: none).
    pub status: u32,
}

/// The board, shared with the service handlers.
pub type Board = Arc<Mutex<EcbBoard>>;

/// The board, whatever a handler thread did (a poisoned lock still holds the board).
pub fn board(b: &Board) -> std::sync::MutexGuard<'_, EcbBoard> {
    b.lock().unwrap_or_else(|e| e.into_inner())
}

/// The board's answer to a request (`ret_code` 0; the values of its state).
pub fn answer(g: &mut EcbBoard, req: EcbRequest) -> EcbAnswer {
    let mut a = EcbAnswer::default();
    let wide = |v: &[u32; 8]| v.map(i64::from);
    match req {
        EcbRequest::EnableCurrents(on) => g.enabled = on,
        EcbRequest::SetHeartbeatTimeout(ms) => g.heartbeat_timeout_ms = ms,
        EcbRequest::GetHeartbeatTimeout => a.value = g.heartbeat_timeout_ms,
        EcbRequest::SetMaxCurrent(ma) => g.max_current_ma = ma,
        EcbRequest::GetMaxCurrent => a.value = g.max_current_ma,
        EcbRequest::GetActCurrents => a.values = g.currents_ma.map(i64::from),
        EcbRequest::GetCoilTemp => a.values = wide(&g.coil_temps),
        EcbRequest::GetDriveTemp => a.values = wide(&g.drive_temps),
        EcbRequest::GetEcbStatus => a.value = g.status,
    }
    a
}

/// What the emulator has received and not yet taken (bounded: a flood is dropped).
pub type Queue = Arc<Mutex<VecDeque<Incoming>>>;

/// Put what arrived in the queue (dropped beyond 1024 waiting).
pub fn push(q: &Queue, item: Incoming) {
    let mut g = q.lock().unwrap_or_else(|e| e.into_inner());
    if g.len() < 1024 {
        g.push_back(item);
    }
}

/// The ECB handler: the block's mA on the system's driver channels as a coil command in A
/// (a channel beyond the block reads 0); `seq` counts the blocks from 0.
pub fn command_of_block(currents_ma: &[i32], seq: u32, channels: &[usize]) -> Incoming {
    let currents: Vec<f64> = channels
        .iter()
        .map(|&ch| currents_ma.get(ch).map_or(0.0, |ma| f64::from(*ma) * 1e-3))
        .collect();
    command_from(seq, &currents)
}

/// The currents handler: a command when the message has one finite current per coil, else
/// a rejection (the driver side's duty: never apply a malformed command).
pub fn command_of_currents_a(currents: &[f64], seq: u32, n_coils: usize) -> Incoming {
    if currents.len() == n_coils && currents.iter().all(|i| i.is_finite()) {
        command_from(seq, currents)
    } else {
        Incoming::Rejected
    }
}

fn command_from(seq: u32, currents_a: &[f64]) -> Incoming {
    let mut c = crate::hw::protocol::Command {
        header: crate::hw::protocol::Header {
            kind: 1,
            // ROS sequence numbers start at 0; the driver side applies only newer ones
            seq: u64::from(seq) + 1,
            stamp_ns: 0,
            sent_ns: 0,
        },
        enable: true,
        end: false,
        timeout_ms: u16::MAX,
        n_coils: currents_a.len().min(crate::hw::protocol::MAX_COILS),
        currents_a: [0.0; crate::hw::protocol::MAX_COILS],
    };
    for (o, i) in c.currents_a.iter_mut().zip(currents_a) {
        *o = *i as f32;
    }
    Incoming::Command(c)
}

/// The release notice's handler: the agent's index by name.
pub fn release_of(names: &[String], agent: &str) -> Option<Incoming> {
    names
        .iter()
        .position(|n| n == agent)
        .map(|k| Incoming::Release(k as u8))
}

/// One ROS's publishers for the emulator (its subscriptions and services push into the
/// [`Queue`] and answer from the [`Board`] on their own threads).
pub trait EmulatorSide {
    /// Publish body `index` (in the setup's order of agents' bodies) of a frame.
    fn pose(&mut self, index: usize, body: &crate::hw::protocol::Body, stamp_ns: u64);
    /// Publish the measured currents (A) when the setup names a topic for them.
    fn measured(&mut self, currents_a: &[f64]);
    /// Where it publishes and listens.
    fn describe(&self) -> String;
}

/// The ROS side of the rig emulator: the board, the queue, the side.
pub struct RosEmulatorIo {
    queue: Queue,
    board: Board,
    side: Box<dyn EmulatorSide>,
    /// The body ids, in the order the side publishes them.
    body_ids: Vec<u16>,
    last_frame: Option<crate::hw::protocol::Frame>,
}

impl RosEmulatorIo {
    /// The emulator's side for `setup` on `join`'s transport: `join` subscribes and serves
    /// (given the queue and the board) and returns its publishers.
    pub fn connect(
        setup: &Setup,
        join: impl FnOnce(&Queue, &Board) -> Result<Box<dyn EmulatorSide>, String>,
    ) -> Result<RosEmulatorIo, String> {
        let queue: Queue = Arc::default();
        let limit_ma = setup
            .system
            .coils
            .iter()
            .map(|c| c.hardware_limit())
            .fold(0.0f64, f64::max);
        let board: Board = Arc::new(Mutex::new(EcbBoard {
            // a board with services starts disabled; without them, as the UDP driver does
            enabled: !setup.ros.services.enabled(),
            heartbeat_timeout_ms: 0,
            max_current_ma: (limit_ma * 1e3).round() as u32,
            currents_ma: [0; 8],
            coil_temps: [25; 8],
            drive_temps: [25; 8],
            status: 0,
        }));
        let side = join(&queue, &board)?;
        Ok(RosEmulatorIo {
            queue,
            board,
            side,
            body_ids: setup.agents.iter().flat_map(|a| a.mocap_bodies).collect(),
            last_frame: None,
        })
    }

    fn publish(&mut self, f: &crate::hw::protocol::Frame) {
        for (k, id) in self.body_ids.iter().enumerate() {
            let Some(b) = f.body(*id) else { continue };
            if !b.valid {
                // vicon_bridge publishes nothing for an occluded subject
                continue;
            }
            self.side.pose(k, b, f.header.stamp_ns);
        }
    }
}

impl crate::hw::emulator::EmulatorIo for RosEmulatorIo {
    fn recv(&mut self) -> Option<Incoming> {
        self.queue
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop_front()
    }
    fn outputs_enabled(&self) -> bool {
        board(&self.board).enabled
    }
    fn heartbeat_timeout_ms(&self) -> Option<u16> {
        let t = board(&self.board).heartbeat_timeout_ms;
        (t > 0).then(|| t.min(u32::from(u16::MAX)) as u16)
    }
    fn max_current_a(&self) -> Option<f64> {
        Some(f64::from(board(&self.board).max_current_ma) * 1e-3)
    }
    fn status(&mut self, st: &crate::hw::protocol::Status, _now_ns: u64) {
        {
            let mut g = board(&self.board);
            for k in 0..st.n_coils.min(8) {
                g.currents_ma[k] = (f64::from(st.currents_a[k]) * 1e3).round() as i32;
                if let Some(t) = &st.temperatures_c {
                    // the drive's own rise: half its coil's (the emulator's model)
                    let c = f64::from(t[k]).max(0.0);
                    g.coil_temps[k] = c.round() as u32;
                    g.drive_temps[k] = (25.0 + 0.5 * (c - 25.0)).max(0.0).round() as u32;
                }
            }
            g.status = st.faults & crate::hw::protocol::fault::STOPPING;
        }
        let currents: Vec<f64> = st.currents_a[..st.n_coils]
            .iter()
            .map(|&i| f64::from(i))
            .collect();
        self.side.measured(&currents);
    }
    fn frame(&mut self, f: &crate::hw::protocol::Frame, _now_ns: u64) {
        self.publish(f);
        self.last_frame = Some(*f);
    }
    fn repeat_frame(&mut self, _now_ns: u64) {
        if let Some(f) = self.last_frame {
            self.publish(&f);
        }
    }
    fn describe(&self) -> String {
        self.side.describe()
    }
}
