//! Channel names and JSON Schemas of an emns recording (ARCHITECTURE §9), generated from
//! the channel table ([`super::channels`]). Every message carries `timestamp: {sec, nsec}`
//! (run time) so Foxglove places and plots it without plugins; the script log uses
//! Foxglove's own `foxglove.Log` schema. Units are in the field names or descriptions (SI:
//! rad, rad/s, m, A, T, N·m, s).

use super::channels::{Kind, MsgDef, TIMESTAMP};
use serde_json::{json, Map, Value};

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

fn with_doc(mut v: Value, doc: &str) -> Value {
    if !doc.is_empty() {
        if let Some(o) = v.as_object_mut() {
            o.insert("description".into(), Value::from(doc));
        }
    }
    v
}

fn number(nullable: bool) -> Value {
    if nullable {
        json!({ "type": ["number", "null"] })
    } else {
        json!({ "type": "number" })
    }
}

/// The schema of a nested message: an object of its fields (the timestamp is Foxglove's
/// `time`).
fn object(def: &'static MsgDef) -> Value {
    if std::ptr::eq(def, &TIMESTAMP) {
        return json!({
            "type": "object",
            "title": "time",
            "properties": { "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0 } }
        });
    }
    json!({ "type": "object", "properties": properties(def) })
}

fn properties(def: &'static MsgDef) -> Value {
    let mut props = Map::new();
    for fd in def.fields {
        let v = match fd.kind {
            Kind::Double => number(fd.nullable),
            Kind::Uint64 | Kind::Int64 | Kind::Int32 => json!({ "type": "integer" }),
            Kind::Fixed32 => json!({ "type": "integer", "minimum": 0 }),
            Kind::Bool => json!({ "type": "boolean" }),
            Kind::Str if fd.values.is_empty() => json!({ "type": "string" }),
            Kind::Str => json!({ "type": "string", "enum": fd.values }),
            // a number of an array is `null` when not finite (JSON has no NaN)
            Kind::Doubles => json!({ "type": "array", "items": number(true) }),
            Kind::Bools => json!({ "type": "array", "items": { "type": "boolean" } }),
            Kind::Rows3 => {
                json!({ "type": "array", "items": { "type": "array", "items": number(true) } })
            }
            Kind::Msg(m) => object(m),
            Kind::Enum(e) => {
                let one_of: Vec<Value> = e
                    .values
                    .iter()
                    .map(|(name, n)| json!({ "const": n, "title": name }))
                    .collect();
                json!({ "type": "integer", "oneOf": one_of })
            }
        };
        props.insert(fd.json.into(), with_doc(v, fd.doc));
    }
    Value::Object(props)
}

/// The JSON Schema of a channel's message (draft 2020-12; the title is the message's full
/// name, which is also the MCAP schema name).
pub fn json_schema(def: &'static MsgDef) -> Value {
    with_doc(
        json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": def.full_name,
            "type": "object",
            "properties": properties(def),
        }),
        def.doc,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::channels::{AGENT_CONTROL, ALLOCATION, CHANNELS, LOG, LOOP};

    #[test]
    fn every_field_of_a_channel_is_a_property_of_its_schema() {
        for c in &CHANNELS {
            let s = json_schema(c.msg);
            assert_eq!(s["title"], c.msg.full_name);
            for fd in c.msg.fields {
                assert!(
                    s["properties"].get(fd.json).is_some(),
                    "{}: {}",
                    c.msg.full_name,
                    fd.json
                );
            }
        }
    }

    #[test]
    fn types_units_and_enums_come_from_the_table() {
        let a = json_schema(&ALLOCATION);
        assert_eq!(
            a["properties"]["norm2_a"]["type"],
            json!(["number", "null"])
        );
        assert_eq!(a["properties"]["norm2_a"]["description"], "‖i‖₂ (A)");
        assert_eq!(a["properties"]["timestamp"]["title"], "time");
        let c = json_schema(&AGENT_CONTROL);
        assert_eq!(
            c["properties"]["paradigm"]["enum"],
            json!(["torque", "field"])
        );
        assert_eq!(c["properties"]["u_alpha"]["type"], "number");
        assert_eq!(json_schema(&LOOP)["properties"]["tick"]["type"], "integer");
        let l = json_schema(&LOG);
        assert_eq!(l["description"], "A log message");
        assert_eq!(l["properties"]["level"]["oneOf"][3]["title"], "WARNING");
        assert!(l["properties"].get("t_s").is_none());
    }
}
