//! What a Foxglove client may see and do on a live run besides the channels
//! ([`super::live`]): the run's parameters (read-only: the values `param` gave, as the
//! recording's `param` events carry them) and, only with `--foxglove-control`, the
//! operator's actions as services, guarded as the live view's keys are:
//!
//! | service | request (JSON) | the view's key | what it does |
//! |---|---|---|---|
//! | `/emns/pause` | `{"paused": true}` | space | pause (or resume) the setpoint schedules |
//! | `/emns/release_confirm` | `{}` | r, Enter | confirm the open release prompt (hardware) |
//! | `/emns/abort` | `{"confirm": true}` | q, then y | controlled abort: ramp down (asked again: zero at once) |
//! | `/emns/zero` | `{}` | z | immediate zero |
//!
//! An abort without `"confirm": true` is refused with the reason (the view asks once too); a
//! confirmation with no prompt open is refused. Setting a parameter is refused (the values
//! are sent back unchanged): a script's parameters are fixed when it reads them.

use crate::runtime::telemetry::{request_abort, request_zero, Telemetry};
use foxglove::websocket::service::{Request, Service, ServiceSchema};
use foxglove::websocket::{
    AnyClient, GetParametersResponder, Parameter, ParameterHandler, ParameterValue,
    SetParametersResponder,
};
use foxglove::Schema;
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

/// The flags and board the operator's actions act on (the live view's own).
#[derive(Clone)]
pub struct RunControls {
    /// The run's board (pause, release prompt).
    pub telemetry: Arc<Telemetry>,
    /// First Ctrl-C flag.
    pub abort: Arc<AtomicBool>,
    /// Second Ctrl-C flag.
    pub hard: Arc<AtomicBool>,
}

/// The run's parameters as Foxglove parameters (read-only).
#[derive(Default)]
pub struct Params {
    values: Mutex<BTreeMap<String, String>>,
}

impl Params {
    /// Record `name = value` (from a `param` event); returns it as a Foxglove parameter.
    pub fn set(&self, name: &str, value: &str) -> Parameter {
        if let Ok(mut v) = self.values.lock() {
            v.insert(name.to_string(), value.to_string());
        }
        parameter(name, value)
    }

    fn get(&self, names: &[String]) -> Vec<Parameter> {
        let v = self.values.lock().map(|v| v.clone()).unwrap_or_default();
        v.iter()
            .filter(|(k, _)| names.is_empty() || names.contains(k))
            .map(|(k, x)| parameter(k, x))
            .collect()
    }
}

/// A value as Foxglove shows it: a number, a bool, or the text.
fn parameter(name: &str, value: &str) -> Parameter {
    let v = if let Ok(b) = value.parse::<bool>() {
        ParameterValue::Bool(b)
    } else if let Ok(x) = value.parse::<f64>() {
        ParameterValue::Float64(x)
    } else {
        ParameterValue::String(value.to_string())
    };
    Parameter {
        name: name.to_string(),
        r#type: None,
        value: Some(v),
    }
}

impl ParameterHandler for Params {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        responder.respond(Params::get(self, &names));
    }

    fn set(
        &self,
        _client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        // read-only: the values in force, unchanged
        let names: Vec<String> = parameters.into_iter().map(|p| p.name).collect();
        responder.respond(Params::get(self, &names));
    }
}

fn json_schema(name: &str, schema: &str) -> Schema {
    Schema::new(name, "jsonschema", schema.as_bytes().to_vec())
}

fn request_json(r: &Request) -> Result<serde_json::Value, String> {
    if r.payload().is_empty() {
        return Ok(serde_json::json!({}));
    }
    serde_json::from_slice(r.payload())
        .map_err(|e| format!("{}: the request is not JSON ({e})", r.service_name()))
}

fn service(
    name: &str,
    request: &str,
    call: impl Fn(serde_json::Value) -> Result<serde_json::Value, String> + Send + Sync + 'static,
) -> Service {
    let schema = ServiceSchema::new(format!("emns{}", name.replace('/', ".")))
        .with_request("json", json_schema(&format!("{name} request"), request))
        .with_response(
            "json",
            json_schema(&format!("{name} response"), r#"{"type":"object"}"#),
        );
    Service::builder(name, schema).handler_fn(move |r: Request| -> Result<Vec<u8>, String> {
        let v = call(request_json(&r)?)?;
        Ok(v.to_string().into_bytes())
    })
}

/// The operator's services on `c`.
pub fn services(c: &RunControls) -> Vec<Service> {
    let (p, r, a, z) = (c.clone(), c.clone(), c.clone(), c.clone());
    vec![
        service(
            "/emns/pause",
            r#"{"type":"object","properties":{"paused":{"type":"boolean"}},"required":["paused"]}"#,
            move |v| {
                let on = v["paused"]
                    .as_bool()
                    .ok_or("/emns/pause: send {\"paused\": true} or {\"paused\": false}")?;
                p.telemetry.set_paused(on);
                Ok(serde_json::json!({ "paused": p.telemetry.paused() }))
            },
        ),
        service(
            "/emns/release_confirm",
            r#"{"type":"object"}"#,
            move |_| match r.telemetry.prompt() {
                Some(agent) => {
                    r.telemetry.confirm();
                    Ok(serde_json::json!({ "confirmed": agent }))
                }
                None => Err("/emns/release_confirm: no release prompt is open".to_string()),
            },
        ),
        service(
            "/emns/abort",
            r#"{"type":"object","properties":{"confirm":{"type":"boolean"}},"required":["confirm"]}"#,
            move |v| {
                if v["confirm"].as_bool() != Some(true) {
                    return Err(
                        "/emns/abort ramps the coils down and ends the run: send {\"confirm\": true}"
                            .to_string(),
                    );
                }
                request_abort(&a.abort, &a.hard);
                Ok(serde_json::json!({ "abort": "requested: ramping down" }))
            },
        ),
        service("/emns/zero", r#"{"type":"object"}"#, move |_| {
            request_zero(&z.abort, &z.hard);
            Ok(serde_json::json!({ "zero": "requested: coils to zero at once" }))
        }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_keep_their_type_and_only_the_asked_ones_come_back() {
        let p = Params::default();
        p.set("amplitude_deg", "1.5");
        p.set("async", "false");
        p.set("name", "left");
        let all = p.get(&[]);
        assert_eq!(all.len(), 3);
        let v = |n: &str| {
            all.iter()
                .find(|x| x.name == n)
                .and_then(|x| x.value.clone())
        };
        assert_eq!(v("amplitude_deg"), Some(ParameterValue::Float64(1.5)));
        assert_eq!(v("async"), Some(ParameterValue::Bool(false)));
        assert_eq!(v("name"), Some(ParameterValue::String("left".into())));
        assert_eq!(p.get(&["async".to_string()]).len(), 1);
        // a later value replaces the first
        p.set("async", "true");
        assert_eq!(
            p.get(&["async".to_string()])[0].value,
            Some(ParameterValue::Bool(true))
        );
    }
}
