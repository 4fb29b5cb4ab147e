//! What `emns inspect` reads from a recording's messages, in one streamed pass (bounded
//! memory: one number per tick for the current percentile): the safety events, the marks,
//! and the summary — per agent while balancing max |φ|, |θ| and RMS α, β; the largest coil
//! current and its p98, commanded (`/coils/command`, what the amplifiers were told) and actual
//! (`/coils/measured`, the drivers' output — or the commands standing in for it when the
//! run's backend measured none, as its `emns.end` record says); the allocation strategies and
//! the controlling and saturated ticks.
//! The command prints the header, channels and metadata around it.

use super::reader::{field, numbers, Log};
use super::schema as sch;
use std::collections::VecDeque;
use std::fmt::Write as _;

/// A metadata value as inspect prints it: itself, or for a long or multi-line value its
/// size and hash.
pub fn short(v: &str) -> String {
    if v.contains('\n') || v.len() > 400 {
        format!(
            "({} lines, {} bytes, fnv1a64 {})",
            v.lines().count(),
            v.len(),
            super::meta::fnv1a64(v.as_bytes())
        )
    } else {
        v.to_string()
    }
}

fn deg(v: f64) -> f64 {
    v.to_degrees()
}

/// What inspect reads from the messages, in one streamed pass: the safety events and the
/// marks (`None` when a message of that channel is unreadable: the section is left out, as
/// before the reader streamed), and the summary's statistics.
pub struct InspectPass {
    /// The safety events (`None`: a message of `/safety` is unreadable).
    pub safety: Option<Vec<String>>,
    /// The marks and events (`None`: a message of `/events` is unreadable).
    pub marks: Option<Vec<String>>,
    /// The per-agent, coil and allocation lines of the summary.
    pub summary: String,
}

/// Per agent while balancing: max |φ|, max |θ|, Σα², Σβ², samples.
#[derive(Clone, Copy, Default)]
struct AgentAcc {
    phi: f64,
    theta: f64,
    sum_a2: f64,
    sum_b2: f64,
    n: usize,
}

/// One state sample waiting for its tick's allocation (`controlling`), which emns writes
/// after the agents' states.
struct PendingState {
    balancing: bool,
    angles_rad: [f64; 4],
}

/// Per tick the largest |current| of one coil channel, and what it is.
struct CoilPeaks {
    /// `commanded`, `actual (drivers' output)`, …
    what: String,
    /// Why there is no number (a run that measured none), instead of the numbers.
    absent: Option<String>,
    maxes: Vec<f64>,
}

impl CoilPeaks {
    fn line(&mut self) -> Option<String> {
        if let Some(why) = &self.absent {
            return Some(format!("  coils, {}: {why}", self.what));
        }
        self.maxes.sort_by(|a, b| a.total_cmp(b));
        let mx = self.maxes.last()?;
        let p98 = self.maxes[((self.maxes.len() as f64 * 0.98) as usize).min(self.maxes.len() - 1)];
        Some(format!(
            "  coils, {}: largest |i| {mx:.3} A, p98 of the largest coil current {p98:.3} A",
            self.what
        ))
    }
}

/// The per-agent, coil and allocation lines of `emns inspect`'s summary.
fn summary_text(
    names: &[String],
    acc: &[AgentAcc],
    coils: &mut [CoilPeaks],
    strategies: std::collections::BTreeSet<String>,
    (ctl, sat): (usize, usize),
) -> String {
    let mut out = String::new();
    for (n, a) in names.iter().zip(acc) {
        let c = a.n.max(1) as f64;
        let _ = writeln!(
            out,
            "  agent {n}: {} balancing samples · max |φ| {:.3}°, max |θ| {:.3}° · RMS α {:.3}°, RMS β {:.3}°",
            a.n,
            deg(a.phi),
            deg(a.theta),
            deg((a.sum_a2 / c).sqrt()),
            deg((a.sum_b2 / c).sqrt())
        );
    }
    for c in coils {
        if let Some(l) = c.line() {
            let _ = writeln!(out, "{l}");
        }
    }
    let _ = writeln!(
        out,
        "  allocation: {} · {ctl} controlling ticks, {sat} with a saturated coil",
        strategies.into_iter().collect::<Vec<_>>().join(", ")
    );
    out
}

/// One pass over safety, events, allocation, commands and the agents' states. A state
/// counts while its agent is released and active and the allocation of the same tick (the
/// i-th of each) is `controlling` (so the stop ramp is left out).
pub fn inspect_pass(log: &Log) -> Result<InspectPass, String> {
    let e = |e: super::reader::ReadError| e.to_string();
    let names = log.agent_names();
    let mut topics = vec![
        sch::SAFETY.to_string(),
        sch::EVENTS.to_string(),
        sch::ALLOCATION.to_string(),
        sch::COILS_COMMAND.to_string(),
        sch::COILS_MEASURED.to_string(),
    ];
    topics.extend(names.iter().map(|n| sch::agent_state(n)));
    let ids: Vec<Option<u16>> = topics.iter().map(|t| log.topic_id(t)).collect();
    for t in topics[2..4].iter().chain(&topics[5..]) {
        log.require(t).map_err(e)?;
    }
    let mut safety: Option<Vec<String>> = ids[0].map(|_| Vec::new());
    let mut marks: Option<Vec<String>> = ids[1].map(|_| Vec::new());
    let (mut ctl, mut sat, mut allocs) = (0usize, 0usize, 0usize);
    let mut strategies = std::collections::BTreeSet::new();
    // the actual currents: measured, or (the run's end record says) the commands again
    let measured = log
        .meta("emns.end")
        .and_then(|m| m.get("currents_measured"))
        .map(|v| v == "true");
    let mut coils = [
        CoilPeaks {
            what: "commanded".into(),
            absent: None,
            maxes: Vec::with_capacity(log.count_of(sch::COILS_COMMAND)),
        },
        CoilPeaks {
            what: "actual (drivers' output)".into(),
            absent: match (ids[3], measured) {
                (None, _) => Some("not recorded (no /coils/measured channel)".into()),
                (_, Some(false)) => Some(
                    "not measured — the run's backend measured none (e.g. ROS without a measured topic or GetActCurrents); /coils/measured repeats the commands"
                        .into(),
                ),
                _ => None,
            },
            maxes: Vec::with_capacity(log.count_of(sch::COILS_MEASURED)),
        },
    ];
    let mut acc = vec![AgentAcc::default(); names.len()];
    let mut pending: Vec<VecDeque<PendingState>> =
        (0..names.len()).map(|_| VecDeque::new()).collect();
    let mut states_seen = vec![0usize; names.len()];
    let settle = |acc: &mut AgentAcc, st: PendingState, controlling: bool| {
        if st.balancing && controlling {
            let [alpha, beta, phi, theta] = st.angles_rad;
            acc.phi = acc.phi.max(phi.abs());
            acc.theta = acc.theta.max(theta.abs());
            acc.sum_a2 += alpha.powi(2);
            acc.sum_b2 += beta.powi(2);
            acc.n += 1;
        }
    };
    let mut it = log.messages_of(Some(&topics)).map_err(e)?;
    for m in it.by_ref() {
        let Some(k) = ids.iter().position(|id| *id == Some(m.channel)) else {
            continue;
        };
        let parsed = log.decode(&m);
        let v = match (k, parsed) {
            (0, Err(_)) => {
                safety = None;
                continue;
            }
            (1, Err(_)) => {
                marks = None;
                continue;
            }
            (_, Err(err)) => {
                return Err(format!(
                    "{}: {}: message {}: {err}",
                    log.path.display(),
                    topics[k],
                    m.sequence
                ))
            }
            (_, Ok(v)) => v,
        };
        match k {
            0 => {
                if let (Some(list), Some(ev)) =
                    (&mut safety, v.get("event").and_then(|x| x.as_str()))
                {
                    if !ev.is_empty() {
                        list.push(format!("  {ev}"));
                    }
                }
            }
            1 => {
                if let Some(list) = &mut marks {
                    if v.get("kind").and_then(|x| x.as_str()) != Some("safety") {
                        list.push(format!(
                            "  t = {:.3} s {}: {}",
                            field(&v, "t_s").unwrap_or(f64::NAN),
                            v.get("kind").and_then(|x| x.as_str()).unwrap_or(""),
                            v.get("label").and_then(|x| x.as_str()).unwrap_or("")
                        ));
                    }
                }
            }
            2 => {
                let c = v.get("controlling").and_then(|x| x.as_bool()) == Some(true);
                ctl += usize::from(c);
                sat += usize::from(v.get("any_saturated").and_then(|x| x.as_bool()) == Some(true));
                if let Some(st) = v.get("strategy").and_then(|x| x.as_str()) {
                    if !strategies.contains(st) {
                        strategies.insert(st.to_string());
                    }
                }
                // the states of this tick (and any earlier) are settled by it
                for (a, q) in pending.iter_mut().enumerate() {
                    let upto = (allocs + 1).saturating_sub(states_seen[a] - q.len());
                    for _ in 0..upto.min(q.len()) {
                        if let Some(st) = q.pop_front() {
                            settle(&mut acc[a], st, c);
                        }
                    }
                }
                allocs += 1;
            }
            3 | 4 => {
                if let Some(a) = numbers(&v, "currents_a") {
                    coils[k - 3]
                        .maxes
                        .push(a.iter().map(|x| x.abs()).fold(0.0, f64::max));
                }
            }
            _ => {
                let a = k - 5;
                let g = |p: &str| field(&v, p).unwrap_or(f64::NAN);
                let st = PendingState {
                    balancing: v.get("released").and_then(|x| x.as_bool()) == Some(true)
                        && v.get("active").and_then(|x| x.as_bool()) == Some(true),
                    angles_rad: ["alpha", "beta", "phi", "theta"]
                        .map(|x| g(&format!("measured_rad.{x}"))),
                };
                states_seen[a] += 1;
                if states_seen[a] <= allocs {
                    // its tick's allocation came first: judged by that one
                    // (never with emns's write order, but a file may differ)
                    settle(&mut acc[a], st, false);
                } else {
                    pending[a].push_back(st);
                    if pending[a].len() > super::reader::MAX_ALIGN_SKEW {
                        return Err(format!(
                            "{}: {} runs far ahead of /allocation (not one message per tick)",
                            log.path.display(),
                            topics[k]
                        ));
                    }
                }
            }
        }
    }
    if let Some(d) = it.damage() {
        let msg = log.content_error(format!(
            "damaged data ({d}) — `emns recover` copies what is readable into a new file"
        ));
        return Err(e(msg));
    }
    let out = summary_text(&names, &acc, &mut coils, strategies, (ctl, sat));
    Ok(InspectPass {
        safety,
        marks,
        summary: out,
    })
}
