//! The rig emulator's ROS side: it subscribes to what emns publishes and publishes the
//! simulated rig's poses, so the tests drive emns against a real ROS master.

use super::init_node;
use super::msg;
use super::ros1::{currents_msg, CurrentsIn};
use crate::config::setup::Setup;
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

type Board = Arc<Mutex<EcbBoard>>;

fn board(b: &Board) -> std::sync::MutexGuard<'_, EcbBoard> {
    b.lock().unwrap_or_else(|e| e.into_inner())
}

/// Serve the ECB services of `setup` on `b` (the board's semantics; `ret_code` 0).
fn serve_ecb(setup: &Setup, b: &Board) -> Result<Vec<rosrust::Service>, String> {
    use msg::ecb_msgs as srv;
    let names = &setup.ros.services;
    let mut v = Vec::new();
    let err = |n: &str, e: rosrust::error::Error| format!("rig-emulator: cannot serve {n}: {e}");
    macro_rules! serve {
        ($key:literal, $t:ty, $h:expr) => {{
            let n = names.name($key);
            let b = b.clone();
            let h = $h;
            v.push(
                rosrust::service::<$t, _>(n, move |req| Ok(h(&mut board(&b), req)))
                    .map_err(|e| err(n, e))?,
            );
        }};
    }
    serve!(
        "enable_currents",
        srv::EnableCurrents,
        |g: &mut EcbBoard, r: srv::EnableCurrentsReq| {
            g.enabled = r.enable;
            srv::EnableCurrentsRes { ret_code: 0 }
        }
    );
    serve!(
        "set_heartbeat_timeout",
        srv::SetHeartbeatTimeout,
        |g: &mut EcbBoard, r: srv::SetHeartbeatTimeoutReq| {
            g.heartbeat_timeout_ms = r.timeout;
            srv::SetHeartbeatTimeoutRes { ret_code: 0 }
        }
    );
    serve!(
        "get_heartbeat_timeout",
        srv::GetHeartbeatTimeout,
        |g: &mut EcbBoard, _r: srv::GetHeartbeatTimeoutReq| {
            srv::GetHeartbeatTimeoutRes {
                ret_code: 0,
                timeout: g.heartbeat_timeout_ms,
            }
        }
    );
    serve!(
        "set_max_current",
        srv::SetMaxCurrent,
        |g: &mut EcbBoard, r: srv::SetMaxCurrentReq| {
            g.max_current_ma = r.max_current_mA;
            srv::SetMaxCurrentRes { ret_code: 0 }
        }
    );
    serve!(
        "get_max_current",
        srv::GetMaxCurrent,
        |g: &mut EcbBoard, _r: srv::GetMaxCurrentReq| {
            srv::GetMaxCurrentRes {
                ret_code: 0,
                max_current_mA: g.max_current_ma,
            }
        }
    );
    serve!(
        "get_act_currents",
        srv::GetActCurrents,
        |g: &mut EcbBoard, _r: srv::GetActCurrentsReq| {
            srv::GetActCurrentsRes {
                ret_code: 0,
                currents_mA: g.currents_ma,
            }
        }
    );
    serve!(
        "get_coil_temp",
        srv::GetCoilTemp,
        |g: &mut EcbBoard, _r: srv::GetCoilTempReq| {
            srv::GetCoilTempRes {
                ret_code: 0,
                coil_temps: g.coil_temps,
            }
        }
    );
    serve!(
        "get_drive_temp",
        srv::GetDriveTemp,
        |g: &mut EcbBoard, _r: srv::GetDriveTempReq| {
            srv::GetDriveTempRes {
                ret_code: 0,
                drive_temps: g.drive_temps,
            }
        }
    );
    serve!(
        "get_ecb_status",
        srv::GetECBStatus,
        |g: &mut EcbBoard, _r: srv::GetECBStatusReq| {
            srv::GetECBStatusRes {
                ret_code: 0,
                ecb_status: g.status,
            }
        }
    );
    Ok(v)
}

/// The ROS side of `emns rig-emulator --ros`: publishes one `TransformStamped` per rigid
/// body on the agents' Vicon topics, listens to the currents topic (the ECB block when the
/// setup has one, else `mag_msgs/CurrentsStamped`) and to `/emns/release`, and publishes
/// the measured currents when the setup names a topic for them.
pub struct RosEmulatorIo {
    queue: Arc<std::sync::Mutex<std::collections::VecDeque<crate::hw::emulator::Incoming>>>,
    bodies: Vec<(
        u16,
        String,
        rosrust::Publisher<msg::geometry_msgs::TransformStamped>,
    )>,
    measured: Option<rosrust::Publisher<msg::mag_msgs::CurrentsStamped>>,
    last_frame: Option<crate::hw::protocol::Frame>,
    master: String,
    listening: String,
    board: Board,
    _services: Vec<rosrust::Service>,
    _subs: Vec<rosrust::Subscriber>,
}

/// The emulator's ECB handler: the block's mA on the system's driver channels as a coil
/// command in A (a channel beyond the block reads 0).
pub fn command_of_ecb(
    m: &msg::ecb_msgs::CurrentsBlockStamped,
    channels: &[usize],
) -> crate::hw::emulator::Incoming {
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
) -> crate::hw::emulator::Incoming {
    if m.currents.len() == n_coils && m.currents.iter().all(|i| i.is_finite()) {
        command_from(m.header.seq, &m.currents)
    } else {
        crate::hw::emulator::Incoming::Rejected
    }
}

fn command_from(seq: u32, currents_a: &[f64]) -> crate::hw::emulator::Incoming {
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
    crate::hw::emulator::Incoming::Command(c)
}

impl RosEmulatorIo {
    /// Join the graph at `master` as `emns_rig_emulator` and set up the topics of `setup`.
    pub fn connect(master: &str, setup: &Setup) -> Result<RosEmulatorIo, String> {
        init_node(master, "emns_rig_emulator")?;
        type Queue = std::collections::VecDeque<crate::hw::emulator::Incoming>;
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
                        push(&q, crate::hw::emulator::Incoming::Release(k as u8));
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
        let services = if setup.ros.services.enabled() {
            serve_ecb(setup, &board)?
        } else {
            Vec::new()
        };
        Ok(RosEmulatorIo {
            queue,
            bodies,
            measured,
            last_frame: None,
            master: master.to_string(),
            listening,
            board,
            _services: services,
            _subs: subs,
        })
    }

    fn publish(&self, f: &crate::hw::protocol::Frame) {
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

impl crate::hw::emulator::EmulatorIo for RosEmulatorIo {
    fn recv(&mut self) -> Option<crate::hw::emulator::Incoming> {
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
        if let Some(p) = &self.measured {
            let currents: Vec<f64> = st.currents_a[..st.n_coils]
                .iter()
                .map(|&i| f64::from(i))
                .collect();
            let _ = p.send(currents_msg("mns", &currents));
        }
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
