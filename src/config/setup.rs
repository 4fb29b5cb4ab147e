//! Setup files (`calibrations/setups/*.toml`): a rig = a system + agents with their pivot
//! positions, polarities and initial angles, optionally planar (2×2D platform).

use crate::config::discovery::{find_agent, find_system};
use crate::control::design::WeightOverride;
use crate::magnetics::error::{parse_toml, read_text};
use crate::magnetics::system::System;
use crate::magnetics::CalibrationError;
use crate::plant::agent::Agent;
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AgentEntry {
    name: String,
    agent: String,
    pivot_m: [f64; 3],
    #[serde(default = "one")]
    polarity: f64,
    #[serde(default)]
    initial_deg: [f64; 4],
    #[serde(default)]
    mocap_bodies: Option<[u16; 2]>,
    #[serde(default)]
    vicon: Option<[String; 2]>,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SetupSpec {
    name: String,
    #[serde(default)]
    description: String,
    system: String,
    #[serde(default)]
    planar: bool,
    agents: Vec<AgentEntry>,
    #[serde(default)]
    control: ControlEntry,
    #[serde(default)]
    rig: Option<RigEntry>,
    #[serde(default)]
    ros: RosEntry,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RosEntry {
    node_name: Option<String>,
    currents_topic: Option<String>,
    ecb_topic: Option<String>,
    measured_topic: Option<String>,
    frame_id: Option<String>,
    ecb_services: Option<String>,
    max_current_a: Option<f64>,
    #[serde(default)]
    services: std::collections::BTreeMap<String, String>,
}

/// The ECB node's services emns calls (`ecb_msgs/srv`), by role: (key in `[ros.services]`,
/// the service's name under the `ecb_services` namespace by default).
pub const ECB_SERVICES: [(&str, &str); 9] = [
    ("enable_currents", "enable_currents"),
    ("set_heartbeat_timeout", "set_heartbeat_timeout"),
    ("get_heartbeat_timeout", "get_heartbeat_timeout"),
    ("set_max_current", "set_max_current"),
    ("get_max_current", "get_max_current"),
    ("get_act_currents", "get_act_currents"),
    ("get_coil_temp", "get_coil_temp"),
    ("get_drive_temp", "get_drive_temp"),
    ("get_ecb_status", "get_ecb_status"),
];

/// The ECB node's service names (resolved), in the order of [`ECB_SERVICES`]; empty when the
/// setup turns the services off (`ecb_services = ""`).
#[derive(Clone, Debug, PartialEq)]
pub struct EcbServiceNames(pub Vec<String>);

impl EcbServiceNames {
    /// The name of the service with `key` (one of [`ECB_SERVICES`]).
    pub fn name(&self, key: &str) -> &str {
        ECB_SERVICES
            .iter()
            .position(|(k, _)| *k == key)
            .and_then(|i| self.0.get(i))
            .map_or("", String::as_str)
    }

    /// Whether the setup uses the services at all.
    pub fn enabled(&self) -> bool {
        !self.0.is_empty()
    }
}

/// The setup's `[ros]` table: what the ROS 1 backend publishes and reads (plain data; the
/// backend lives in `hw`). An empty topic name turns that output off.
#[derive(Clone, Debug, PartialEq)]
pub struct RosTopics {
    /// Node name (default `emns`).
    pub node_name: String,
    /// `mag_msgs/CurrentsStamped` out, currents in A in coil order (default `/emns/currents`).
    pub currents_topic: String,
    /// `ecb_msgs/CurrentsBlockStamped` out, mA on the system's driver channels (default
    /// `/ECB/desired_currents_block`, the ECB node's input).
    pub ecb_topic: String,
    /// `mag_msgs/CurrentsStamped` in: the drivers' measured currents (default: none).
    pub measured_topic: String,
    /// `header.frame_id` of what emns publishes (default `mns`).
    pub frame_id: String,
    /// The ECB node's safety services (default under `/ECB`: `/ECB/enable_currents`, …;
    /// `ecb_services = ""` turns them off, `[ros.services]` renames one).
    pub services: EcbServiceNames,
    /// `SetMaxCurrent` at start to this (A), read back (default: not set, only read).
    pub max_current_a: Option<f64>,
}

/// `rig = "udp:driver=…,mocap=…"` or a `[rig]` table (`kind = "udp"`, then the same keys).
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RigEntry {
    Spec(String),
    Table(std::collections::BTreeMap<String, toml::Value>),
}

impl RigEntry {
    /// The `--rig` syntax of this entry.
    fn spec(&self, path: &Path) -> Result<String, CalibrationError> {
        match self {
            RigEntry::Spec(s) => Ok(s.clone()),
            RigEntry::Table(t) => {
                let kind = t.get("kind").and_then(|v| v.as_str()).ok_or_else(|| {
                    CalibrationError::invalid(
                        path,
                        None,
                        "rig.kind",
                        "missing",
                        "write kind = \"udp\" (or kind = \"sim\")",
                    )
                })?;
                let mut parts = Vec::new();
                for (k, v) in t.iter().filter(|(k, _)| k.as_str() != "kind") {
                    let v = match v {
                        toml::Value::String(s) => s.clone(),
                        toml::Value::Integer(i) => i.to_string(),
                        toml::Value::Float(f) => f.to_string(),
                        other => {
                            return Err(CalibrationError::invalid(
                                path,
                                None,
                                format!("rig.{k}"),
                                format!("{other} is not a string or a number"),
                                "write e.g. driver = \"192.168.1.20:9870\", mocap = 9871",
                            ))
                        }
                    };
                    parts.push(format!("{k}={v}"));
                }
                Ok(if parts.is_empty() {
                    kind.to_string()
                } else {
                    format!("{kind}:{}", parts.join(","))
                })
            }
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControlEntry {
    #[serde(default)]
    q: Option<[f64; 4]>,
    #[serde(default)]
    r: Option<f64>,
    #[serde(default)]
    tau_max_nm: Option<f64>,
    /// Delay compensation on (default) or off.
    #[serde(default)]
    predictor: Option<bool>,
    /// A fixed prediction horizon (ms) instead of the measured age + command delay.
    #[serde(default)]
    delay_ms: Option<f64>,
    /// The command delay (ms) added to the frames' measured age (hardware; the simulated
    /// rig knows its own).
    #[serde(default)]
    command_delay_ms: Option<f64>,
    /// The delay (ms) left to the paper's controller: only the excess is predicted.
    #[serde(default)]
    tolerated_delay_ms: Option<f64>,
    /// Cancel the agents' mutual dipole torques (default) or not.
    #[serde(default)]
    interaction: Option<bool>,
}

/// The setup's `[control]` table: LQR weights for this rig (over the agents' defaults) and
/// the torque bound τ̄ of the preflight's task set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetupControl {
    /// Torque-equivalent weights (`q`, `r`) replacing the agents' `[lqr]` defaults.
    pub weights: WeightOverride,
    /// τ̄ (N·m, > 0): the preflight checks `‖τ_B‖∞ ≤ τ̄` per agent (paper: 10 mN·m).
    pub tau_max_nm: f64,
    /// Delay compensation (`predictor`, `delay_ms`, `command_delay_ms`).
    pub delay: DelayCompensation,
}

impl Default for SetupControl {
    fn default() -> Self {
        SetupControl {
            weights: WeightOverride::default(),
            tau_max_nm: DEFAULT_TAU_MAX_NM,
            delay: DelayCompensation::default(),
        }
    }
}

use crate::control::predictor::DelayCompensation;

/// The paper's torque bound of the feasibility margin, τ̄ = 10 mN·m.
pub const DEFAULT_TAU_MAX_NM: f64 = 0.01;

/// One agent placed in a rig.
#[derive(Clone, Debug)]
pub struct PlacedAgent {
    /// Name in the setup (used in CSV columns and scripts).
    pub name: String,
    /// The pendulum parameters.
    pub agent: Agent,
    /// Pivot position in W (m).
    pub pivot_m: Vector3<f64>,
    /// +1 north pole up (m along the actuator axis), −1 south pole up.
    pub polarity: f64,
    /// Initial `[α, β, φ, θ]` (rad).
    pub initial_rad: [f64; 4],
    /// Motion-capture rigid-body ids of the actuator and the pendulum (default agent k:
    /// `2k+1`, `2k+2`).
    pub mocap_bodies: [u16; 2],
    /// ROS: the `vicon_bridge` topics (`geometry_msgs/TransformStamped`) of the actuator and
    /// the pendulum (setup `vicon = [a, p]`: a subject name `s` means `/vicon/s/s`, a name
    /// starting with `/` is the topic; default `<name>_actuator`, `<name>_pendulum`).
    pub vicon_topics: [String; 2],
}

impl PlacedAgent {
    /// Signed moment (A·m²).
    pub fn signed_moment(&self) -> f64 {
        self.polarity * self.agent.moment_am2
    }
}

/// A loaded setup.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The eMNS.
    pub system: System,
    /// Planar (β, θ locked).
    pub planar: bool,
    /// Agents.
    pub agents: Vec<PlacedAgent>,
    /// The `[control]` table (weights, preflight τ̄).
    pub control: SetupControl,
    /// The `[ros]` table.
    pub ros: RosTopics,
    /// The hardware this setup is wired to, in the `--rig` syntax (from `rig =
    /// "udp:driver=…,mocap=…"` or a `[rig]` table with `kind = "udp"` and the same keys);
    /// `None`: the simulated rig unless `--rig` says otherwise.
    pub rig: Option<String>,
    /// The file.
    pub path: PathBuf,
}

impl Setup {
    /// The name of agent `k` (its index when there is none: a message never panics).
    pub fn agent_name(&self, k: usize) -> String {
        self.agents
            .get(k)
            .map(|a| a.name.clone())
            .unwrap_or_else(|| k.to_string())
    }

    /// Load a setup file.
    pub fn load(path: &Path) -> Result<Setup, CalibrationError> {
        let text = read_text(path)?;
        let spec: SetupSpec = parse_toml(&text, path)?;
        // the error names the setup (the file the user gave) and the system's own problem
        let system = find_system(&spec.system).map_err(|e| {
            CalibrationError::invalid(
                path,
                None,
                "system",
                e.to_string(),
                "name a system in calibrations/systems/ or give a path to a system TOML",
            )
        })?;
        if spec.agents.is_empty() {
            return Err(CalibrationError::invalid(
                path,
                None,
                "agents",
                "no agents",
                "add [[agents]] tables",
            ));
        }
        let mut agents = Vec::new();
        for (k, a) in spec.agents.iter().enumerate() {
            let agent = find_agent(&a.agent).map_err(|e| {
                CalibrationError::invalid(
                    path,
                    None,
                    format!("agents[{k}].agent"),
                    e.to_string(),
                    "name a file in calibrations/agents/",
                )
            })?;
            if a.polarity != 1.0 && a.polarity != -1.0 {
                return Err(CalibrationError::invalid(
                    path,
                    None,
                    format!("agents[{k}].polarity"),
                    format!("{} is not ±1", a.polarity),
                    "write 1 (north pole up) or -1 (south pole up)",
                ));
            }
            if a.pivot_m
                .iter()
                .chain(&a.initial_deg)
                .any(|v| !v.is_finite())
            {
                return Err(CalibrationError::invalid(
                    path,
                    None,
                    format!("agents[{k}]"),
                    "non-finite pivot or initial angle",
                    "use finite numbers",
                ));
            }
            if agents.iter().any(|p: &PlacedAgent| p.name == a.name) {
                return Err(CalibrationError::invalid(
                    path,
                    None,
                    format!("agents[{k}].name"),
                    format!("duplicate agent name `{}`", a.name),
                    "give every agent its own name",
                ));
            }
            let mocap_bodies = a
                .mocap_bodies
                .unwrap_or([2 * k as u16 + 1, 2 * k as u16 + 2]);
            if mocap_bodies[0] == mocap_bodies[1]
                || agents
                    .iter()
                    .any(|p: &PlacedAgent| p.mocap_bodies.iter().any(|b| mocap_bodies.contains(b)))
            {
                return Err(CalibrationError::invalid(
                    path,
                    None,
                    format!("agents[{k}].mocap_bodies"),
                    format!("bodies {mocap_bodies:?} are used twice"),
                    "give every actuator and pendulum its own rigid-body id",
                ));
            }
            let topic = |s: &str| {
                if s.starts_with('/') {
                    s.to_string()
                } else {
                    format!("/vicon/{s}/{s}")
                }
            };
            let vicon_topics = match &a.vicon {
                Some([x, y]) => [topic(x), topic(y)],
                None => [
                    topic(&format!("{}_actuator", a.name)),
                    topic(&format!("{}_pendulum", a.name)),
                ],
            };
            agents.push(PlacedAgent {
                vicon_topics,
                mocap_bodies,
                name: a.name.clone(),
                agent,
                pivot_m: Vector3::from(a.pivot_m),
                polarity: a.polarity,
                initial_rad: a.initial_deg.map(f64::to_radians),
            });
        }
        let c = &spec.control;
        if c.q
            .is_some_and(|q| q.iter().any(|v| !(v.is_finite() && *v >= 0.0)))
            || c.r.is_some_and(|r| !(r.is_finite() && r > 0.0))
            || c.tau_max_nm.is_some_and(|t| !(t.is_finite() && t > 0.0))
        {
            return Err(CalibrationError::invalid(
                path,
                None,
                "control",
                format!(
                    "q = {:?}, r = {:?}, tau_max_nm = {:?} are not valid",
                    c.q, c.r, c.tau_max_nm
                ),
                "give four finite q ≥ 0, a finite r > 0 and a positive tau_max_nm (N·m)",
            ));
        }
        let ms_ok = |v: Option<f64>| v.is_none_or(|v| v.is_finite() && (0.0..250.0).contains(&v));
        if !ms_ok(c.delay_ms) || !ms_ok(c.command_delay_ms) || !ms_ok(c.tolerated_delay_ms) {
            return Err(CalibrationError::invalid(
                path,
                None,
                "control",
                format!(
                    "delay_ms = {:?}, command_delay_ms = {:?}, tolerated_delay_ms = {:?} are not valid",
                    c.delay_ms, c.command_delay_ms, c.tolerated_delay_ms
                ),
                "give delays in milliseconds, 0 ≤ d < 250 (the predictor's history), or leave them out: the frames' measured age is used",
            ));
        }
        let control = SetupControl {
            weights: WeightOverride { q: c.q, r: c.r },
            tau_max_nm: c.tau_max_nm.unwrap_or(DEFAULT_TAU_MAX_NM),
            delay: DelayCompensation {
                predictor: c.predictor.unwrap_or(true),
                fixed_s: c.delay_ms.map(|v| 1e-3 * v),
                command_delay_s: c.command_delay_ms.map(|v| 1e-3 * v),
                estimate_error: 0.0,
                tolerated_s: c
                    .tolerated_delay_ms
                    .map_or(crate::control::predictor::DEFAULT_TOLERATED_DELAY_S, |v| {
                        1e-3 * v
                    }),
                interaction: c.interaction.unwrap_or(true),
            },
        };
        let rig = spec.rig.as_ref().map(|r| r.spec(path)).transpose()?;
        let r = &spec.ros;
        let ros = RosTopics {
            node_name: r.node_name.clone().unwrap_or_else(|| "emns".into()),
            currents_topic: r
                .currents_topic
                .clone()
                .unwrap_or_else(|| "/emns/currents".into()),
            ecb_topic: r
                .ecb_topic
                .clone()
                .unwrap_or_else(|| "/ECB/desired_currents_block".into()),
            measured_topic: r.measured_topic.clone().unwrap_or_default(),
            frame_id: r.frame_id.clone().unwrap_or_else(|| "mns".into()),
            services: ecb_service_names(path, r)?,
            max_current_a: r.max_current_a,
        };
        if let Some(m) = ros.max_current_a {
            if !(m.is_finite() && m > 0.0) {
                return Err(CalibrationError::invalid(
                    path,
                    None,
                    "ros.max_current_a",
                    format!("{m} is not a positive current"),
                    "give the board's limit in A (e.g. 16.0), or leave it out to keep the board's",
                ));
            }
        }
        if ros.currents_topic.is_empty() && ros.ecb_topic.is_empty() {
            return Err(CalibrationError::invalid(
                path,
                None,
                "ros",
                "both currents_topic and ecb_topic are empty: the currents would go nowhere",
                "keep at least one (default ecb_topic = \"/ECB/desired_currents_block\")",
            ));
        }
        Ok(Setup {
            ros,
            rig,
            control,
            name: spec.name,
            description: spec.description,
            system,
            planar: spec.planar,
            agents,
            path: path.to_path_buf(),
        })
    }
}

/// Resolve a setup name (`calibrations/setups/NAME.toml`) or a path.
pub fn find_setup(name_or_path: &str) -> Result<Setup, CalibrationError> {
    let what = super::discovery::Named {
        sub: "setups",
        flag: "--setup",
        also: "",
    };
    super::discovery::find_named(name_or_path, what, Setup::load)
}

/// Names of the shipped setups.
pub fn shipped_setup_names() -> Vec<String> {
    super::paths::names(super::paths::Kind::Calibrations, "setups", "toml")
}

/// The ECB service names of a `[ros]` table: `ecb_services` (namespace, default `/ECB`; empty:
/// none) joined with each role's name, `[ros.services]` overriding one by its key.
fn ecb_service_names(path: &Path, r: &RosEntry) -> Result<EcbServiceNames, CalibrationError> {
    for k in r.services.keys() {
        if !ECB_SERVICES.iter().any(|(key, _)| key == k) {
            let known: Vec<&str> = ECB_SERVICES.iter().map(|(k, _)| *k).collect();
            return Err(CalibrationError::invalid(
                path,
                None,
                format!("ros.services.{k}"),
                "is not a service emns calls",
                format!("use one of: {}", known.join(", ")),
            ));
        }
    }
    let ns = r.ecb_services.clone().unwrap_or_else(|| "/ECB".into());
    if ns.is_empty() {
        return Ok(EcbServiceNames(Vec::new()));
    }
    let ns = ns.trim_end_matches('/');
    Ok(EcbServiceNames(
        ECB_SERVICES
            .iter()
            .map(|(k, n)| {
                r.services
                    .get(*k)
                    .cloned()
                    .unwrap_or_else(|| format!("{ns}/{n}"))
            })
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup_with(dir: &str, ros: &str) -> Result<Setup, CalibrationError> {
        let d = std::env::temp_dir().join(format!("emns-setup-{dir}-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("dir");
        let p = d.join("s.toml");
        std::fs::write(
            &p,
            format!(
                "name = \"s\"\nsystem = \"octomag\"\n\n[[agents]]\nname = \"a\"\n\
                 agent = \"octomag_pendulum\"\npivot_m = [0.0, 0.0, -0.033]\n\n{ros}"
            ),
        )
        .expect("write");
        find_setup(p.to_str().expect("utf8"))
    }

    #[test]
    fn the_ecb_service_names_default_under_ecb_and_each_can_be_renamed_or_all_turned_off() {
        let s = find_setup("octomag-2x3d").expect("ships");
        assert!(s.ros.services.enabled());
        assert_eq!(
            s.ros.services.name("enable_currents"),
            "/ECB/enable_currents"
        );
        assert_eq!(s.ros.services.name("get_ecb_status"), "/ECB/get_ecb_status");
        assert_eq!(s.ros.max_current_a, None);
        let s = setup_with(
            "rename",
            "[ros]\necb_services = \"/board/\"\nmax_current_a = 12.5\n\n[ros.services]\n\
             get_act_currents = \"/x/act\"\n",
        )
        .expect("parses");
        assert_eq!(s.ros.services.name("get_act_currents"), "/x/act");
        assert_eq!(
            s.ros.services.name("enable_currents"),
            "/board/enable_currents"
        );
        assert_eq!(s.ros.max_current_a, Some(12.5));
        let s = setup_with("off", "[ros]\necb_services = \"\"\n").expect("parses");
        assert!(!s.ros.services.enabled());
        // a key that is not a service emns calls names the table and the choices
        let e = setup_with("bad", "[ros.services]\nget_currents = \"/x\"\n")
            .expect_err("unknown")
            .to_string();
        assert!(
            e.contains("ros.services.get_currents") && e.contains("get_act_currents"),
            "{e}"
        );
        let e = setup_with("badmax", "[ros]\nmax_current_a = -1.0\n")
            .expect_err("negative")
            .to_string();
        assert!(e.contains("ros.max_current_a"), "{e}");
    }

    #[test]
    fn the_delay_compensation_is_on_by_default_and_its_keys_are_checked() {
        let s = find_setup("octomag-2x3d").expect("ships");
        let d = s.control.delay;
        assert!(d.predictor && d.interaction);
        assert_eq!((d.fixed_s, d.command_delay_s), (None, None));
        assert_eq!(
            d.tolerated_s,
            crate::control::predictor::DEFAULT_TOLERATED_DELAY_S
        );
        let s = setup_with(
            "delay",
            "[control]\npredictor = false\ninteraction = false\ndelay_ms = 30.0\n\
             command_delay_ms = 1.5\ntolerated_delay_ms = 0.0\n",
        )
        .expect("parses");
        let d = s.control.delay;
        assert!(!d.predictor && !d.interaction);
        assert_eq!(d.fixed_s, Some(0.030));
        assert_eq!(d.command_delay_s, Some(0.0015));
        assert_eq!(d.tolerated_s, 0.0);
        let e = setup_with("baddelay", "[control]\ndelay_ms = 400.0\n")
            .expect_err("beyond the history")
            .to_string();
        assert!(
            e.contains("control") && e.contains("delay_ms") && e.contains("250"),
            "{e}"
        );
    }
}
