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
//!
//! Rooms: `wire` (the messages as emns decodes and encodes them, bounded), `slot` (the
//! lock-free hand-over between ROS threads and the tick), `backend` (the node's tick side),
//! `emulator_io` (the rig emulator's ROS side, which the tests drive emns against).

pub use rosrust;

mod backend;
pub mod ecb;
mod emulator_io;
mod slot;
mod wire;

pub use backend::{subscribe_pose, RosBackend};
pub use emulator_io::{command_of_currents, command_of_ecb, RosEmulatorIo};
pub use slot::{CurrentsSlot, PoseSlot, Slot};
pub use wire::{
    agent_angles, measured_sample, pose_sample, CurrentsIn, ECB_CHANNELS, MAX_ROS_CURRENTS,
};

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
    /// The ECB's heartbeat timeout emns sets at start (`SetHeartbeatTimeout`, ms): the
    /// board zeroes its outputs when no currents message arrived for this long.
    pub driver_timeout_ms: u32,
    /// `--force`: start without the ECB services a board does not have (warned).
    pub force: bool,
}

impl RosConfig {
    /// Parse the part after `ros1:`.
    pub fn parse(spec: &str, period_s: f64) -> Result<RosConfig, String> {
        let mut c = RosConfig {
            master: String::new(),
            stale_s: 4.0 * period_s,
            max_latency_s: 4.0 * period_s,
            connect_timeout_s: 5.0,
            driver_timeout_ms: 50,
            force: false,
        };
        const RIG: &str = "ros1 rig";
        let num = |k: &str, v: &str| super::spec::positive(RIG, k, v, "");
        for (k, v) in super::spec::pairs(RIG, spec, "master=http://HOST:11311")? {
            match (k, v) {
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
                ("timeout_ms", v) => {
                    let t = num("timeout_ms", v)?;
                    if t > 1000.0 {
                        return Err(format!(
                            "ros1 rig: timeout_ms={v} — the ECB heartbeat timeout must be at most 1000 ms (default 50)"
                        ));
                    }
                    c.driver_timeout_ms = t.round() as u32;
                }
                (k, _) => {
                    return Err(super::spec::unknown(
                        RIG,
                        k,
                        &[
                            "master",
                            "stale_ms",
                            "max_latency_ms",
                            "connect_s",
                            "timeout_ms",
                        ],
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

#[cfg(test)]
mod tests {
    use super::wire::ecb_block;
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
