//! The tick reader (ARCHITECTURE §9): a recording's ticks back as the [`TickSample`]s the
//! runtime handed the writer — the exact inverse of the writer's per-tick emission, in
//! either encoding, used by every command that reads ticks (`export`, `replay`, `view`,
//! the study's measures). One aligned pass over the per-tick channels of the channel table
//! ([`super::channels::Rate::Tick`]), streamed (memory does not grow with the recording),
//! plus a first pass over the `/safety` channel, whose state is recorded every
//! [`super::writer::SAFETY_EVERY_TICKS`] ticks and at each safety event: a tick carries the
//! state and thermal level of the latest `/safety` message at or before its time.
//!
//! What does not round-trip, by the writer's design: `norm_inf_a` is recorded as `null`
//! (read: NaN) on ticks that did not allocate; the safety state and thermal level of ticks
//! between two `/safety` messages are the earlier message's; a name the reader does not
//! know (strategy, policy) reads as empty; numbers that are not finite read as NaN (JSON
//! has neither NaN nor ∞). A value a (damaged) message lacks reads as NaN (numbers) or
//! false / empty.

use super::channels::{self as table, Rate, Topic, ANGLE_NAMES};
use super::reader::{Log, ReadError};
use super::schema as sch;
use crate::magnetics::mpem::MAX_COILS;
use crate::runtime::sample::{SafetyLevel, TickSample, SAMPLE_MAX_AGENTS};
use serde_json::Value;

/// What every tick of a recording has: agents, coils, the paradigm, how many ticks.
#[derive(Clone, Debug, PartialEq)]
pub struct TickShape {
    /// Agent names (setup order; at most [`SAMPLE_MAX_AGENTS`], as a recording holds).
    pub names: Vec<String>,
    /// Coils (entries of the first command).
    pub n_coils: usize,
    /// The field paradigm on the last tick (else torque).
    pub field_paradigm: bool,
    /// Ticks (the shortest per-tick channel).
    pub ticks: usize,
}

/// The per-tick channels for `names`, in the order [`for_each_tick`] aligns them: the
/// run's, then each agent's.
fn tick_topics(names: &[String]) -> (Vec<String>, Vec<&'static str>) {
    let mut topics = Vec::new();
    let mut kinds = Vec::new();
    for c in table::CHANNELS.iter().filter(|c| c.rate == Rate::Tick) {
        if let Topic::Run(t) = c.topic {
            topics.push(t.to_string());
            kinds.push(t);
        }
    }
    for n in names {
        for c in table::CHANNELS.iter().filter(|c| c.rate == Rate::Tick) {
            if let Topic::Agent(s) = c.topic {
                topics.push(c.topic_of(n));
                kinds.push(s);
            }
        }
    }
    (topics, kinds)
}

/// The shape of a recording's ticks: a short pass over the commands and the first agent's
/// controls (coils from the first command, paradigm from the last aligned control). Every
/// per-tick channel must be in the recording (the error names the missing one).
pub fn shape(log: &Log) -> Result<TickShape, ReadError> {
    let mut names = log.agent_names();
    names.truncate(SAMPLE_MAX_AGENTS);
    let (topics, _) = tick_topics(&names);
    for t in &topics {
        log.require(t)?;
    }
    let ticks = topics.iter().map(|t| log.count_of(t)).min().unwrap_or(0);
    let mut n_coils = None;
    let mut field_paradigm = false;
    let mut shape_topics = vec![sch::COILS_COMMAND.to_string()];
    if let Some(n) = names.first() {
        shape_topics.push(sch::agent_control(n));
    }
    let mut controls_seen = 0usize;
    log.scan(&shape_topics, |k, m| {
        if k == 0 {
            if n_coils.is_none() {
                n_coils = Some(array_len(&m, "currents_a").min(MAX_COILS));
            }
        } else {
            if controls_seen + 1 == ticks {
                field_paradigm = text(&m, "paradigm") == "field";
            }
            controls_seen += 1;
        }
        Ok(())
    })?;
    Ok(TickShape {
        names,
        n_coils: n_coils.unwrap_or(0),
        field_paradigm,
        ticks,
    })
}

/// Every tick of the recording as a [`TickSample`], in order, streamed: `f` per tick (the
/// first error it returns ends the pass).
pub fn for_each_tick(
    log: &Log,
    shape: &TickShape,
    mut f: impl FnMut(&TickSample) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    let safety = safety_states(log)?;
    let (topics, kinds) = tick_topics(&shape.names);
    let na = shape.names.len();
    let n_run = kinds.len() - table_agent_channels() * na;
    let mut next_safety = 0usize;
    // the run's end record says whether /coils/measured holds measurements or the commands
    let currents_measured = log
        .meta("emns.end")
        .and_then(|m| m.get("currents_measured"))
        .is_none_or(|v| v == "true");
    let mut s = TickSample::default();
    log.aligned(&topics, |i, row| {
        if i >= shape.ticks {
            return Ok(());
        }
        s = TickSample {
            n_agents: na,
            n_coils: shape.n_coils,
            currents_measured,
            ..TickSample::default()
        };
        for (m, kind) in row[..n_run].iter().zip(&kinds) {
            run_message(&mut s, kind, m);
        }
        for (k, (ms, ks)) in row[n_run..]
            .chunks(table_agent_channels())
            .zip(kinds[n_run..].chunks(table_agent_channels()))
            .enumerate()
        {
            for (m, kind) in ms.iter().zip(ks) {
                agent_message(&mut s, k, kind, m);
            }
        }
        while next_safety < safety.len() && safety[next_safety].t_s <= s.t_s {
            next_safety += 1;
        }
        if let Some(m) = next_safety.checked_sub(1).map(|k| &safety[k]) {
            s.safety_state = m.level;
            s.thermal_max = m.thermal;
            for (out, src) in [
                (&mut s.coil_temp_c, &m.coil_temp_c),
                (&mut s.drive_temp_c, &m.drive_temp_c),
            ] {
                out.fill(f64::NAN);
                for (o, v) in out.iter_mut().zip(src) {
                    *o = *v;
                }
            }
        }
        f(&s)
    })?;
    Ok(())
}

fn table_agent_channels() -> usize {
    table::CHANNELS
        .iter()
        .filter(|c| c.rate == Rate::Tick && matches!(c.topic, Topic::Agent(_)))
        .count()
}

/// One `/safety` message: what the ticks after it carry until the next.
struct SafetyMessage {
    t_s: f64,
    level: SafetyLevel,
    thermal: f64,
    coil_temp_c: Vec<f64>,
    drive_temp_c: Vec<f64>,
}

/// Every `/safety` message, in order (few: one per
/// [`super::writer::SAFETY_EVERY_TICKS`] ticks and one per safety event).
fn safety_states(log: &Log) -> Result<Vec<SafetyMessage>, ReadError> {
    let mut out = Vec::new();
    if log.topic_id(sch::SAFETY).is_none() {
        return Ok(out);
    }
    let numbers = |m: &Value, key: &str| -> Vec<f64> {
        m.get(key)
            .and_then(Value::as_array)
            .map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect())
            .unwrap_or_default()
    };
    log.scan(&[sch::SAFETY.to_string()], |_, m| {
        out.push(SafetyMessage {
            t_s: num(&m, "t_s"),
            level: SafetyLevel::from_name(text(&m, "state")),
            thermal: num(&m, "thermal_max"),
            coil_temp_c: numbers(&m, "coil_temp_c"),
            drive_temp_c: numbers(&m, "drive_temp_c"),
        });
        Ok(())
    })?;
    Ok(out)
}

fn num(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn flag(v: &Value, key: &str) -> bool {
    v.get(key).and_then(Value::as_bool).unwrap_or(false)
}

fn text<'v>(v: &'v Value, key: &str) -> &'v str {
    v.get(key).and_then(Value::as_str).unwrap_or("")
}

fn array_len(v: &Value, key: &str) -> usize {
    v.get(key).and_then(Value::as_array).map_or(0, Vec::len)
}

/// Fill `dst` from the numbers of array `key` (missing entries: NaN).
fn numbers_into(dst: &mut [f64], v: &Value, key: &str) {
    let xs = v.get(key).and_then(Value::as_array);
    for (k, d) in dst.iter_mut().enumerate() {
        *d = xs
            .and_then(|a| a.get(k))
            .and_then(Value::as_f64)
            .unwrap_or(f64::NAN);
    }
}

/// Fill `dst` from the named numbers of object `key`.
fn named_into(dst: &mut [f64], v: &Value, key: &str, names: &[&str]) {
    let o = v.get(key);
    for (d, n) in dst.iter_mut().zip(names) {
        *d = o
            .and_then(|o| o.get(*n))
            .and_then(Value::as_f64)
            .unwrap_or(f64::NAN);
    }
}

/// The `&'static` name among `known` that `name` is ("" when none).
fn known_name(name: &str, known: &[&'static str]) -> &'static str {
    known.iter().find(|k| **k == name).copied().unwrap_or("")
}

fn run_message(s: &mut TickSample, topic: &str, m: &Value) {
    let n = s.n_coils;
    match topic {
        sch::COILS_COMMAND => {
            s.t_s = num(m, "t_s");
            numbers_into(&mut s.cmd_a[..n], m, "currents_a");
        }
        sch::COILS_MEASURED => numbers_into(&mut s.meas_a[..n], m, "currents_a"),
        sch::ALLOCATION => {
            s.strategy = known_name(text(m, "strategy"), &crate::allocation::STRATEGY_NAMES);
            s.policy = crate::allocation::SaturationPolicy::from_name(text(m, "policy"))
                .map_or("", |p| p.name());
            s.controlling = flag(m, "controlling");
            numbers_into(&mut s.alloc_a[..n], m, "currents_a");
            s.norm2_a = num(m, "norm2_a");
            s.norm_inf_a = num(m, "norm_inf_a");
            s.condition = num(m, "condition");
            numbers_into(&mut s.limits_a[..n], m, "limits_a");
            let sat = m.get("saturated").and_then(Value::as_array);
            for (k, d) in s.saturated[..n].iter_mut().enumerate() {
                *d = sat
                    .and_then(|a| a.get(k))
                    .and_then(Value::as_bool)
                    .unwrap_or(false);
            }
            s.infeasible = flag(m, "infeasible");
            s.shadow = known_name(
                text(m, "shadow_strategy"),
                &crate::allocation::STRATEGY_NAMES,
            );
            s.shadow_norm2_a = num(m, "shadow_norm2_a");
            let rows = m.get("field_t").and_then(Value::as_array);
            for (k, a) in s.agents[..s.n_agents].iter_mut().enumerate() {
                let row = rows.and_then(|r| r.get(k)).and_then(Value::as_array);
                for (c, d) in a.field_t.iter_mut().enumerate() {
                    *d = row
                        .and_then(|r| r.get(c))
                        .and_then(Value::as_f64)
                        .unwrap_or(f64::NAN);
                }
            }
        }
        sch::LOOP => {
            s.tick = m.get("tick").and_then(Value::as_u64).unwrap_or(0);
            s.period_s = num(m, "period_s");
            s.jitter_s = num(m, "jitter_s");
            s.overrun = flag(m, "overrun");
            s.latency_s = num(m, "latency_s");
        }
        _ => {}
    }
}

fn agent_message(s: &mut TickSample, k: usize, suffix: &str, m: &Value) {
    let a = &mut s.agents[k];
    match suffix {
        "state" => {
            named_into(&mut a.true_rad, m, "true_rad", &ANGLE_NAMES);
            named_into(&mut a.meas_rad, m, "measured_rad", &ANGLE_NAMES);
            named_into(&mut a.rate_rad_s, m, "rate_rad_s", &ANGLE_NAMES);
            named_into(&mut a.magnet_m, m, "magnet_m", &["x", "y", "z"]);
            a.released = flag(m, "released");
            a.active = flag(m, "active");
        }
        "setpoint" => {
            for (d, key) in a
                .setpoint
                .iter_mut()
                .zip(["alpha", "beta", "alpha_rate", "beta_rate"])
            {
                *d = num(m, key);
            }
        }
        "control" => {
            if k == 0 {
                s.field_paradigm = text(m, "paradigm") == "field";
            }
            a.output = [num(m, "u_alpha"), num(m, "u_beta")];
            a.integrator = [num(m, "integrator_alpha"), num(m, "integrator_beta")];
            a.integrator_on = flag(m, "integrator_on");
            a.lever_m = num(m, "lever_m");
            a.moment_am2 = num(m, "moment_am2");
            a.field_cmd_t = num(m, "field_cmd_t");
        }
        _ => {}
    }
}
