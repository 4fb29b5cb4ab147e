//! Backends that leave the process (ARCHITECTURE §2 `hw`): the UDP protocol for coil drivers and
//! motion capture ([`protocol`], [`udp`]), the pose → angle convention they share
//! ([`mocap`]), and the rig emulator that serves the protocol ([`emulator`], with
//! [`faults`]). Nothing here blocks or allocates in the tick, and nothing is energised
//! that the preflight refuses (the script runner checks before the first tick).

pub mod emulator;
pub mod faults;
pub mod keepalive;
pub mod mocap;
pub mod protocol;
#[cfg(any(feature = "ros", feature = "ros2"))]
pub mod ros;
pub mod rxstamp;
pub mod spec;
pub mod udp;

use crate::config::setup::Setup;
use crate::runtime::backend::Connected;
use crate::runtime::safety::SafetyConfig;

/// Every form a rig spec takes: (prefix, example, what it is). The `--rig` help, the
/// parser's error and the docs are written from this one list.
pub const RIG_FORMS: &[(&str, &str, &str)] = &[
    (
        "sim",
        "sim",
        "the simulated rig in this process (the default)",
    ),
    (
        "udp",
        "udp:driver=HOST:PORT,mocap=PORT",
        "coil drivers and motion capture over UDP (docs/protocol.md); real-time clock",
    ),
    (
        "ros1",
        "ros1:master=http://HOST:11311",
        "the lab's ROS 1 stack (ECB currents, Vicon poses); real-time clock",
    ),
    (
        "ros2",
        "ros2:domain=0",
        "a ROS 2 graph on a DDS domain (the same topics and ECB services); real-time clock",
    ),
];

/// The `--rig` help text, from [`RIG_FORMS`].
pub const RIG_HELP: &str = "The rig: `sim` (default, or the setup's `rig = \"…\"`), \
    `udp:driver=HOST:PORT,mocap=PORT` (coil drivers and motion capture over UDP, docs/protocol.md) \
    `ros1:master=http://HOST:11311` (the lab's ROS 1 stack) or `ros2:domain=0` (a ROS 2 graph); \
    hardware rigs run on the real-time clock";

/// `write sim, udp:…, or ros1:…` — the forms of [`RIG_FORMS`] as one phrase.
pub fn rig_forms_phrase() -> String {
    let forms: Vec<String> = RIG_FORMS
        .iter()
        .map(|(_, ex, _)| format!("`{ex}`"))
        .collect();
    match forms.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => forms.join(""),
    }
}

/// Which rig a run drives (`--rig`, or the setup's `rig = "…"`).
#[derive(Clone, Debug, PartialEq)]
pub enum RigSpec {
    /// The simulated rig in this process.
    Sim,
    /// Drivers and motion capture over UDP.
    Udp(udp::UdpConfig),
    /// The lab's ROS 1 stack, or a ROS 2 graph.
    #[cfg(any(feature = "ros", feature = "ros2"))]
    Ros(ros::RosConfig),
}

impl RigSpec {
    /// Parse one of the [`RIG_FORMS`] for a setup's control period.
    pub fn parse(spec: &str, period_s: f64) -> Result<RigSpec, String> {
        let spec = spec.trim();
        if spec == "sim" {
            return Ok(RigSpec::Sim);
        }
        match spec.split_once(':') {
            Some(("udp", rest)) => Ok(RigSpec::Udp(udp::UdpConfig::parse(rest, period_s)?)),
            #[cfg(feature = "ros")]
            Some(("ros1", rest)) => Ok(RigSpec::Ros(ros::RosConfig::parse(rest, period_s)?)),
            #[cfg(not(feature = "ros"))]
            Some(("ros1", _)) => Err("rig `ros1:…`: this emns was built without the `ros` feature — rebuild with default features".into()),
            #[cfg(feature = "ros2")]
            Some(("ros2", rest)) => Ok(RigSpec::Ros(ros::RosConfig::parse_ros2(rest, period_s)?)),
            #[cfg(not(feature = "ros2"))]
            Some(("ros2", _)) => Err("rig `ros2:…`: this emns was built without the `ros2` feature — rebuild with default features".into()),
            _ => Err(format!(
                "rig `{spec}`: write {} (see `emns script --help`)",
                rig_forms_phrase()
            )),
        }
    }

    /// The rig for a run: `--rig` if given, else the setup's `rig`, else the simulated rig.
    pub fn choose(cli: Option<&str>, setup: &Setup) -> Result<RigSpec, String> {
        let period = 1.0 / setup.system.control_rate_hz;
        match cli.or(setup.rig.as_deref()) {
            Some(s) => RigSpec::parse(s, period).map_err(|e| match (cli, &setup.rig) {
                (None, Some(_)) => format!("{}: rig: {e}", setup.path.display()),
                _ => format!("--rig: {e}"),
            }),
            None => Ok(RigSpec::Sim),
        }
    }

    /// Connect a hardware rig: the backend and the safety settings for it (the staleness
    /// budget of the link). `None` for the simulated rig.
    /// `force`: a ROS rig starts without the ECB services its board lacks (warned).
    pub fn connect(&self, setup: &Setup, force: bool) -> Result<Option<Connected>, String> {
        #[cfg(not(any(feature = "ros", feature = "ros2")))]
        let _ = force;
        match self {
            RigSpec::Sim => Ok(None),
            RigSpec::Udp(cfg) => {
                let period = 1.0 / setup.system.control_rate_hz;
                let safety = SafetyConfig {
                    stale_budget_periods: cfg.stale_s / period,
                    ..SafetyConfig::default()
                };
                let b = udp::UdpBackend::connect(cfg.clone(), setup)?;
                Ok(Some((Box::new(b), safety)))
            }
            #[cfg(any(feature = "ros", feature = "ros2"))]
            RigSpec::Ros(cfg) => {
                let period = 1.0 / setup.system.control_rate_hz;
                let safety = SafetyConfig {
                    stale_budget_periods: cfg.stale_s / period,
                    ..SafetyConfig::default()
                };
                let b = ros::RosBackend::connect(
                    ros::RosConfig {
                        force,
                        ..cfg.clone()
                    },
                    setup,
                    cfg.join(setup)?,
                )?;
                Ok(Some((Box::new(b), safety)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_help_and_the_error_name_every_rig_form() {
        let err = RigSpec::parse("tcp:x", 0.005).expect_err("unknown form");
        for (prefix, example, _) in RIG_FORMS {
            assert!(RIG_HELP.contains(example), "--rig help lacks {example}");
            assert!(err.contains(example), "{err}");
            // each form's prefix is one the parser knows
            let known = *prefix == "sim"
                || RigSpec::parse(&format!("{prefix}:"), 0.005)
                    .err()
                    .is_none_or(|e| !e.contains("see `emns script --help`"));
            assert!(known, "{prefix}");
        }
    }
}
