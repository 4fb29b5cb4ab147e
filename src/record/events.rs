//! A recording's events read back as the runtime emitted them (the inverse of the writer's
//! event channels): marks, releases, control changes, parameters, expectations and
//! preflights (`/events`), the script log (`/script/log`) and the safety events with their
//! text (`/safety`), in time order — what `emns view` plays back beside the ticks.

use super::reader::{field, Log, ReadError};
use super::schema as sch;
use crate::runtime::sample::{EventKind, RunEvent};

/// The events of a recording in time order: marks, releases, phases, parameters,
/// expectations and preflights (`/events`), the script log (`/script/log`) and the safety
/// events with their text (`/safety`).
pub fn events_of(log: &Log) -> Result<Vec<RunEvent>, ReadError> {
    let mut events: Vec<RunEvent> = Vec::new();
    let mut side = Vec::new();
    for t in [sch::SAFETY, sch::EVENTS, sch::SCRIPT_LOG] {
        if log.topic_id(t).is_some() {
            side.push(t.to_string());
        }
    }
    log.scan(&side, |k, v| {
        let t = field(&v, "t_s")
            .or_else(|| {
                field(&v, "timestamp.sec")
                    .map(|s| s + field(&v, "timestamp.nsec").unwrap_or(0.0) * 1e-9)
            })
            .unwrap_or(0.0);
        let s = |key: &str| {
            v.get(key)
                .and_then(|x| x.as_str())
                .unwrap_or("")
                .to_string()
        };
        match side[k].as_str() {
            sch::SAFETY => {
                let text = s("event");
                if !text.is_empty() {
                    events.push(RunEvent {
                        t_s: t,
                        kind: EventKind::Safety,
                        text,
                    });
                }
            }
            sch::EVENTS => {
                let kind = match s("kind").as_str() {
                    "mark" => EventKind::Mark,
                    "release" => EventKind::Release,
                    "control" => EventKind::Control,
                    "param" => EventKind::Param,
                    "preflight" => EventKind::Preflight,
                    "expect" => EventKind::Expect {
                        passed: v.get("passed").and_then(|b| b.as_bool()).unwrap_or(false),
                    },
                    // safety events come from the safety channel (with the text)
                    _ => return Ok(()),
                };
                events.push(RunEvent {
                    t_s: t,
                    kind,
                    text: s("label"),
                });
            }
            _ => events.push(RunEvent {
                t_s: t,
                kind: EventKind::Log {
                    level: s("name"),
                    file: s("file"),
                    line: field(&v, "line").unwrap_or(0.0) as u32,
                },
                text: s("message"),
            }),
        }
        Ok(())
    })?;
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(events)
}
