//! Channel names and JSON Schemas of an emns recording (ARCHITECTURE §9). Every message carries
//! `timestamp: {sec, nsec}` (run time) so Foxglove places and plots it without plugins;
//! the script log uses Foxglove's own `foxglove.Log` schema. Units are in the field names
//! or descriptions (SI: rad, rad/s, m, A, T, N·m, s).

use serde_json::{json, Value};

/// Topic of an agent's state.
pub fn agent_state(name: &str) -> String {
    format!("/agent/{name}/state")
}
/// Topic of an agent's setpoint.
pub fn agent_setpoint(name: &str) -> String {
    format!("/agent/{name}/setpoint")
}
/// Topic of an agent's controller output.
pub fn agent_control(name: &str) -> String {
    format!("/agent/{name}/control")
}
/// Commanded coil currents.
pub const COILS_COMMAND: &str = "/coils/command";
/// Driver-reported coil currents.
pub const COILS_MEASURED: &str = "/coils/measured";
/// Allocation diagnostics.
pub const ALLOCATION: &str = "/allocation";
/// Safety state and events.
pub const SAFETY: &str = "/safety";
/// Loop timing.
pub const LOOP: &str = "/loop";
/// Script log (foxglove.Log).
pub const SCRIPT_LOG: &str = "/script/log";
/// Marks, releases, phase changes, parameters, expectations.
pub const EVENTS: &str = "/events";

fn time() -> Value {
    json!({
        "type": "object",
        "title": "time",
        "properties": { "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0 } }
    })
}

fn angles(desc: &str) -> Value {
    json!({
        "type": "object",
        "description": desc,
        "properties": {
            "alpha": { "type": "number" }, "beta": { "type": "number" },
            "phi": { "type": "number" }, "theta": { "type": "number" }
        }
    })
}

fn schema(title: &str, props: Value) -> Value {
    let mut p = props;
    if let Some(o) = p.as_object_mut() {
        o.insert("timestamp".into(), time());
        o.insert(
            "t_s".into(),
            json!({ "type": "number", "description": "run time (s)" }),
        );
    }
    json!({ "$schema": "https://json-schema.org/draft/2020-12/schema", "title": title, "type": "object", "properties": p })
}

fn num_array(desc: &str) -> Value {
    json!({ "type": "array", "items": { "type": ["number", "null"] }, "description": desc })
}

/// (schema name, JSON Schema) per channel kind.
pub fn agent_state_schema() -> (&'static str, Value) {
    (
        "emns.AgentState",
        schema(
            "emns.AgentState",
            json!({
                "true_rad": angles("true angles (rad): actuator α, β; pendulum φ, θ (simulated rig; on hardware = measured)"),
                "measured_rad": angles("motion-capture angles as the controller received them (rad)"),
                "rate_rad_s": angles("controller's velocity estimates (rad/s)"),
                "magnet_m": { "type": "object", "description": "magnet position used by the allocation (m, W frame)",
                    "properties": { "x": {"type":"number"}, "y": {"type":"number"}, "z": {"type":"number"} } },
                "released": { "type": "boolean" },
                "active": { "type": "boolean", "description": "in the allocation (not tripped)" }
            }),
        ),
    )
}

/// Setpoint schema.
pub fn agent_setpoint_schema() -> (&'static str, Value) {
    (
        "emns.AgentSetpoint",
        schema(
            "emns.AgentSetpoint",
            json!({
                "alpha": { "type": "number", "description": "rad" },
                "beta": { "type": "number", "description": "rad" },
                "alpha_rate": { "type": "number", "description": "rad/s" },
                "beta_rate": { "type": "number", "description": "rad/s" }
            }),
        ),
    )
}

/// Controller output schema.
pub fn agent_control_schema() -> (&'static str, Value) {
    (
        "emns.AgentControl",
        schema(
            "emns.AgentControl",
            json!({
                "paradigm": { "type": "string", "enum": ["torque", "field"] },
                "u_alpha": { "type": "number", "description": "torque paradigm: N·m about the α axis; field: field angle (rad)" },
                "u_beta": { "type": "number", "description": "as u_alpha for the β plane" },
                "integrator_alpha": { "type": "number", "description": "k_I·∫e of the α plane (units of u)" },
                "integrator_beta": { "type": "number" },
                "integrator_on": { "type": "boolean" },
                "lever_m": { "type": "number", "description": "pivot-to-magnet lever of the torque task (m)" },
                "moment_am2": { "type": "number", "description": "signed dipole moment of the torque task (A·m²)" },
                "field_cmd_t": { "type": "number", "description": "field paradigm: |b| with polarity (T)" }
            }),
        ),
    )
}

/// Coil currents schema.
pub fn coils_schema() -> (&'static str, Value) {
    (
        "emns.CoilCurrents",
        schema(
            "emns.CoilCurrents",
            json!({ "currents_a": num_array("per coil (A)") }),
        ),
    )
}

/// Allocation schema.
pub fn allocation_schema() -> (&'static str, Value) {
    (
        "emns.Allocation",
        schema(
            "emns.Allocation",
            json!({
                "strategy": { "type": "string" },
                "policy": { "type": "string" },
                "controlling": { "type": "boolean", "description": "an allocation was computed this tick" },
                "currents_a": num_array("allocation output before the safety filter (A)"),
                "norm2_a": { "type": ["number", "null"], "description": "‖i‖₂ (A)" },
                "norm_inf_a": { "type": ["number", "null"], "description": "‖i‖∞ (A)" },
                "condition": { "type": ["number", "null"], "description": "condition number of the stacked task matrix" },
                "limits_a": num_array("per coil current limits the allocation used (A)"),
                "saturated": { "type": "array", "items": { "type": "boolean" } },
                "any_saturated": { "type": "boolean" },
                "infeasible": { "type": "boolean" },
                "field_t": { "type": "array", "description": "per agent field at the magnet (T): [bx, by, bz]", "items": num_array("T") },
                "shadow_strategy": { "type": "string" },
                "shadow_norm2_a": { "type": ["number", "null"] }
            }),
        ),
    )
}

/// Safety schema.
pub fn safety_schema() -> (&'static str, Value) {
    (
        "emns.Safety",
        schema(
            "emns.Safety",
            json!({
                "state": { "type": "string", "enum": ["normal", "holding", "ramp_down", "off"] },
                "thermal_max": { "type": "number", "description": "highest coil I²t level (fraction of the budget)" },
                "event": { "type": "string", "description": "what happened (empty for periodic state messages)" }
            }),
        ),
    )
}

/// Loop schema.
pub fn loop_schema() -> (&'static str, Value) {
    (
        "emns.Loop",
        schema(
            "emns.Loop",
            json!({
                "tick": { "type": "integer" },
                "period_s": { "type": "number" },
                "jitter_s": { "type": "number", "description": "wake-up lateness (s); 0 in lockstep" },
                "overrun": { "type": "boolean" },
                "latency_s": { "type": ["number", "null"], "description": "hardware: capture of the measurement → command sent (s); null on the simulated rig" }
            }),
        ),
    )
}

/// Event schema.
pub fn events_schema() -> (&'static str, Value) {
    (
        "emns.Event",
        schema(
            "emns.Event",
            json!({
                "kind": { "type": "string", "enum": ["mark", "release", "control", "param", "expect", "safety", "preflight"] },
                "label": { "type": "string" },
                "passed": { "type": "boolean", "description": "expectations only" }
            }),
        ),
    )
}

/// `foxglove.Log` (Foxglove's schema, so its Log panel shows the script log).
pub fn log_schema() -> (&'static str, Value) {
    (
        "foxglove.Log",
        json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "foxglove.Log",
            "description": "A log message",
            "type": "object",
            "properties": {
                "timestamp": time(),
                "level": { "type": "integer", "description": "1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL",
                    "oneOf": [ {"const": 0, "title": "UNKNOWN"}, {"const": 1, "title": "DEBUG"}, {"const": 2, "title": "INFO"},
                               {"const": 3, "title": "WARNING"}, {"const": 4, "title": "ERROR"}, {"const": 5, "title": "FATAL"} ] },
                "message": { "type": "string" },
                "name": { "type": "string" },
                "file": { "type": "string" },
                "line": { "type": "integer", "minimum": 0 }
            }
        }),
    )
}
