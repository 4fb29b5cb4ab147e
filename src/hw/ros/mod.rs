//! The ROS backends (`--rig ros1:master=http://HOST:11311`, `--rig ros2:domain=N`): emns as
//! a node beside the lab's Tesla stack. It reads the Vicon bridge's
//! `geometry_msgs/TransformStamped` per rigid body, publishes the currents as
//! `mag_msgs/CurrentsStamped` (A, coil order) and/or `ecb_msgs/CurrentsBlockStamped` (mA on
//! the system's driver channels, the ECB node's input), optionally reads measured currents,
//! and calls the ECB node's safety services. ROS 1 comes from `rosrust` (feature `ros`), ROS 2
//! from `ros2-client` on RustDDS (feature `ros2`); both pure Rust, the message definitions in
//! the repository, so no ROS installation is needed to build.
//!
//! Invariants: the tick never blocks or allocates on ROS I/O — subscriber threads hand the
//! newest pose to the tick through lock-free seqlock [`Slot`]s, and the tick hands its
//! command to a publisher thread the same way (then `unpark`s it); every way out publishes
//! zero currents (all 320 ECB channels 0) and waits for it to go out before the node shuts
//! down; a dead Vicon bridge or a lost master that stops the data is a staleness fault (the
//! usual ladder); the ROS 1 master itself is watched and its loss reported.
//!
//! Rooms: `graph` (what the backend needs of a ROS, whichever), `ros1` / `ros2` (the two
//! implementations and their messages), `wire` (what the messages mean to emns, bounded),
//! `slot` (the lock-free hand-over between ROS threads and the tick), `backend` (the node's
//! tick side), `ecb` (the ECB's safety services), `emulator_io` (the rig emulator's ROS
//! side, which the tests drive emns against).

mod backend;
pub mod ecb;
pub mod emulator_io;
pub mod graph;
#[cfg(feature = "ros")]
pub mod ros1;
#[cfg(feature = "ros2")]
pub mod ros2;
mod slot;
mod wire;

pub use backend::RosBackend;
pub use emulator_io::RosEmulatorIo;
#[cfg(feature = "ros")]
pub use ros1::{
    command_of_currents, command_of_ecb, ecb_block, init_node, measured_sample, msg, pose_sample,
    rosrust, CurrentsIn,
};
pub use slot::{CurrentsSlot, PoseSlot, Slot};
pub use wire::{
    agent_angles, ecb_block_ma, measured_sample_of, pose_sample_of, ECB_CHANNELS, MAX_ROS_CURRENTS,
};

/// Which ROS graph a run joins.
#[derive(Clone, Debug, PartialEq)]
pub enum RosGraph {
    /// ROS 1 through its master (`http://HOST:11311`).
    Ros1 {
        /// The master's URI.
        master: String,
    },
    /// ROS 2 on a DDS domain (no master: discovery finds the peers).
    Ros2 {
        /// `ROS_DOMAIN_ID` (0–232).
        domain: u16,
        /// How services map onto DDS topics: `cyclone` (rmw_cyclonedds), `enhanced`
        /// (rmw_fastrtps / RTI), `basic`.
        services: String,
    },
}

/// Settings of the ROS backend (`--rig ros1:master=URI[,…]` or `--rig ros2:domain=N[,…]`,
/// then `stale_ms`, `max_latency_ms`, `connect_s`, `timeout_ms`); topics come from the setup's
/// `[ros]` table and agents' `vicon`.
#[derive(Clone, Debug, PartialEq)]
pub struct RosConfig {
    /// The graph.
    pub graph: RosGraph,
    /// Staleness budget of the safety monitor (s).
    pub stale_s: f64,
    /// Poses older than this on arrival (header stamp → arrival) are dropped (s).
    pub max_latency_s: f64,
    /// How long to wait at the start for every pose topic (s).
    pub connect_timeout_s: f64,
    /// The ECB's heartbeat timeout emns sets at start (`SetHeartbeatTimeout`, ms): the
    /// board zeroes its outputs when no currents message arrived for this long.
    pub driver_timeout_ms: u32,
    /// `--force`: start without the ECB services a board does not have (warned).
    pub force: bool,
}

/// The ROS 2 service mappings `services=` accepts.
pub const ROS2_SERVICE_MAPPINGS: [&str; 3] = ["cyclone", "enhanced", "basic"];

impl RosConfig {
    /// Parse the part after `ros1:`.
    pub fn parse(spec: &str, period_s: f64) -> Result<RosConfig, String> {
        Self::parse_as("ros1", spec, period_s)
    }

    /// Parse the part after `ros2:`.
    pub fn parse_ros2(spec: &str, period_s: f64) -> Result<RosConfig, String> {
        Self::parse_as("ros2", spec, period_s)
    }

    fn parse_as(kind: &str, spec: &str, period_s: f64) -> Result<RosConfig, String> {
        let ros2 = kind == "ros2";
        let mut master = String::new();
        let mut domain: Option<u16> = None;
        let mut services = "cyclone".to_string();
        let mut c = RosConfig {
            graph: RosGraph::Ros1 {
                master: String::new(),
            },
            stale_s: 4.0 * period_s,
            max_latency_s: 4.0 * period_s,
            connect_timeout_s: if ros2 { 10.0 } else { 5.0 },
            driver_timeout_ms: 50,
            force: false,
        };
        let rig = format!("{kind} rig");
        let example = if ros2 {
            "domain=0"
        } else {
            "master=http://HOST:11311"
        };
        let num = |k: &str, v: &str| super::spec::positive(&rig, k, v, "");
        for (k, v) in super::spec::pairs(&rig, spec, example)? {
            match (k, v) {
                ("master", v) if !ros2 => {
                    if !v.starts_with("http://") {
                        return Err(format!(
                            "ros1 rig: master={v} — write the ROS_MASTER_URI form http://HOST:11311"
                        ));
                    }
                    master = v.to_string();
                }
                ("domain", v) if ros2 => domain = Some(domain_id(v)?),
                ("services", v) if ros2 => {
                    if !ROS2_SERVICE_MAPPINGS.contains(&v) {
                        return Err(format!(
                            "ros2 rig: services={v} — write cyclone (rmw_cyclonedds), enhanced (rmw_fastrtps) or basic"
                        ));
                    }
                    services = v.to_string();
                }
                ("stale_ms", v) => c.stale_s = 1e-3 * num("stale_ms", v)?,
                ("max_latency_ms", v) => c.max_latency_s = 1e-3 * num("max_latency_ms", v)?,
                ("connect_s", v) => c.connect_timeout_s = num("connect_s", v)?,
                ("timeout_ms", v) => {
                    let t = num("timeout_ms", v)?;
                    if t > 1000.0 {
                        return Err(format!(
                            "{rig}: timeout_ms={v} — the ECB heartbeat timeout must be at most 1000 ms (default 50)"
                        ));
                    }
                    c.driver_timeout_ms = t.round() as u32;
                }
                (k, _) => {
                    let first: &[&str] = if ros2 {
                        &["domain", "services"]
                    } else {
                        &["master"]
                    };
                    let rest = ["stale_ms", "max_latency_ms", "connect_s", "timeout_ms"];
                    let known: Vec<&str> = first.iter().chain(&rest).copied().collect();
                    return Err(super::spec::unknown(&rig, k, &known));
                }
            }
        }
        if ros2 {
            let domain = match domain {
                Some(d) => d,
                None => match std::env::var("ROS_DOMAIN_ID") {
                    Ok(v) => domain_id(&v)?,
                    Err(_) => 0,
                },
            };
            c.graph = RosGraph::Ros2 { domain, services };
            return Ok(c);
        }
        if master.is_empty() {
            master = std::env::var("ROS_MASTER_URI").map_err(|_| {
                "ros1 rig: master=http://HOST:11311 is missing (and ROS_MASTER_URI is not set)"
                    .to_string()
            })?;
        }
        c.graph = RosGraph::Ros1 { master };
        Ok(c)
    }

    /// Join the graph as the setup's node.
    pub fn join(
        &self,
        setup: &crate::config::setup::Setup,
    ) -> Result<Box<dyn graph::Graph>, String> {
        match &self.graph {
            #[cfg(feature = "ros")]
            RosGraph::Ros1 { master } => Ok(Box::new(ros1::Ros1Graph::join(
                master,
                &setup.ros.node_name,
            )?)),
            #[cfg(feature = "ros2")]
            RosGraph::Ros2 { domain, services } => Ok(Box::new(ros2::Ros2Graph::join(
                *domain,
                services,
                &setup.ros.node_name,
            )?)),
            #[allow(unreachable_patterns)]
            other => Err(format!(
                "{other:?}: this emns was built without that ROS (cargo features `ros`, `ros2`)"
            )),
        }
    }
}

/// A DDS domain id (`ROS_DOMAIN_ID`: 0–232).
fn domain_id(v: &str) -> Result<u16, String> {
    v.parse::<u16>()
        .ok()
        .filter(|d| *d <= 232)
        .ok_or_else(|| format!("ros2 rig: domain={v} — a ROS_DOMAIN_ID is a whole number 0–232"))
}

#[cfg(all(test, feature = "ros"))]
mod tests {
    use super::*;
    use std::sync::Arc;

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
            crate::hw::emulator::Incoming::Rejected
        ));
    }

    #[test]
    fn ros_rig_specs_parse_and_bad_ones_say_the_fix() {
        let c =
            RosConfig::parse("master=http://127.0.0.1:11311,stale_ms=40", 0.005).expect("parses");
        assert_eq!(
            c.graph,
            RosGraph::Ros1 {
                master: "http://127.0.0.1:11311".into()
            }
        );
        let c2 = RosConfig::parse_ros2("domain=7,timeout_ms=40", 0.005).expect("parses");
        assert_eq!(
            c2.graph,
            RosGraph::Ros2 {
                domain: 7,
                services: "cyclone".into()
            }
        );
        assert_eq!(c2.driver_timeout_ms, 40);
        for (bad, says) in [
            ("domain=300", "0–232"),
            ("services=zenoh", "cyclone"),
            ("master=http://x:1", "known: domain, services"),
        ] {
            let e = RosConfig::parse_ros2(bad, 0.005).expect_err(bad);
            assert!(e.contains(says), "{bad}: {e}");
        }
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
