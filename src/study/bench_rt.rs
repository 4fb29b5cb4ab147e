//! The real-time loop against a bare reference loop (`emns bench --realtime`): wake-up
//! lateness measured in one run under the same load (ARCHITECTURE §11: p99 within 1.5× of
//! the reference, idle and with one CPU hog per core, 0 overruns, recorder on).
//!
//! Method: per condition (idle, then one busy-looping hog thread per core at normal
//! priority), run at the same time (a) the reference — a thread with SCHED_FIFO 80,
//! mlockall, `clock_nanosleep` TIMER_ABSTIME to 300 µs before each 5 ms deadline, then a
//! spin, nothing else — and (b) a real-time `emns script` run on the simulated rig
//! (octomag-2x3d, both pendulums balancing, the MCAP recorder writing to a temporary file)
//! with the same settings, both `seconds` long. Running them together exposes both to the
//! same load and the same stalls of this virtual machine. A third loop at the same time,
//! normal priority and sleep only (what the runtime thread did before), shows what the
//! real-time settings buy; a fourth run draws the live view beside the runtime, a fifth
//! serves the run to a Foxglove client (`--foxglove`: the server on, a client connected and
//! subscribed to every channel, counting what it receives).

use crate::runtime::realtime::{reference_loop, RtConfig};
use crate::script::runner::{run_script, RunOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// One condition's numbers.
pub struct Leg {
    /// Wake-up lateness (s) of a normal-priority thread that only sleeps.
    pub plain: Vec<f64>,
    /// Of the reference loop (SCHED_FIFO, spin tail, nothing else).
    pub reference: Vec<f64>,
    /// Of the runtime's real-time loop (recorder on).
    pub runtime: Vec<f64>,
    /// The runtime again, with the live view drawing beside it.
    pub with_view: Vec<f64>,
    /// Overruns of the run with the view.
    pub view_overruns: u64,
    /// The runtime again, serving a connected Foxglove client.
    pub with_foxglove: Vec<f64>,
    /// Overruns of the run with the client.
    pub foxglove_overruns: u64,
    /// Messages the client received, the server published (from the client's subscription
    /// on, or before it), and the hand-off dropped.
    pub foxglove_messages: (u64, u64, u64),
    /// Overruns of the run without.
    pub overruns: u64,
    /// Samples the recorder dropped.
    pub dropped: u64,
    /// What the reference loop was granted (scheduling, memory lock).
    pub granted: String,
}

/// What runs beside the runtime in one of its legs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Beside {
    Nothing,
    /// The live view, fed from the runtime's board and drawn at 25 Hz into ratatui's test
    /// backend (160×48: all the view's work but the terminal's output).
    View,
    /// The Foxglove server with a client subscribed to every channel.
    Foxglove,
}

/// A Foxglove client on `url` (subprotocol `foxglove.sdk.v1`) that subscribes to every
/// advertised channel and counts the messages it receives until the server closes.
fn foxglove_client(url: &str) -> Result<u64, String> {
    use tungstenite::client::IntoClientRequest;
    let mut req = url.into_client_request().map_err(|e| e.to_string())?;
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        tungstenite::http::HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (mut ws, _) = tungstenite::connect(req).map_err(|e| format!("{url}: {e}"))?;
    let mut received = 0u64;
    let mut next_id = 1u64;
    loop {
        match ws.read() {
            Ok(tungstenite::Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap_or_default();
                if v["op"] == "advertise" {
                    let subs: Vec<serde_json::Value> = v["channels"]
                        .as_array()
                        .map(|a| a.as_slice())
                        .unwrap_or_default()
                        .iter()
                        .map(|c| {
                            next_id += 1;
                            serde_json::json!({"id": next_id, "channelId": c["id"]})
                        })
                        .collect();
                    let m = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                    ws.send(tungstenite::Message::text(m.to_string()))
                        .map_err(|e| e.to_string())?;
                }
            }
            Ok(tungstenite::Message::Binary(b)) if b.first() == Some(&1) => received += 1,
            Ok(tungstenite::Message::Close(_)) | Err(_) => return Ok(received),
            Ok(_) => {}
        }
    }
}

/// What one leg of the runtime measured: lateness, overruns, recorder drops, and (with a
/// Foxglove client) the messages it received and the server dropped.
type LegOut = (Vec<f64>, u64, u64, (u64, u64, u64));

/// The real-time run, with `beside` beside it.
fn runtime_leg(seconds: f64, rt: &RtConfig, beside: Beside) -> Result<LegOut, String> {
    let view = beside == Beside::View;
    let dir = std::env::temp_dir().join(format!("emns-bench-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let script = dir.join("balance.rhai");
    std::fs::write(
        &script,
        format!(
            "// setup: octomag-2x3d\nlet l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\n\
             l.release();\nr.release();\nwait({seconds});\n"
        ),
    )
    .map_err(|e| e.to_string())?;
    let board = Arc::new(crate::runtime::telemetry::Telemetry::new());
    // the server and its client start before the run opens (as `--foxglove` does)
    let server = if beside == Beside::Foxglove {
        Some(
            crate::record::live::LiveServer::start("127.0.0.1:0", "bench")
                .map_err(|e| e.to_string())?,
        )
    } else {
        None
    };
    let client = server.as_ref().map(|s| {
        let url = s.url();
        std::thread::spawn(move || foxglove_client(&url))
    });
    let opts = RunOptions {
        foxglove: server.clone(),
        realtime: true,
        record: Some(dir.join("bench.mcap")),
        rt: Some(rt.clone()),
        seed: 1,
        telemetry: view.then(|| board.clone()),
        ..RunOptions::default()
    };
    let done = Arc::new(AtomicBool::new(false));
    let viewer = view.then(|| {
        let c = crate::tui::live::Controls {
            telemetry: board.clone(),
            abort: Arc::new(AtomicBool::new(false)),
            hard: Arc::new(AtomicBool::new(false)),
            done: done.clone(),
            recording: Some(dir.join("bench.mcap")),
        };
        std::thread::spawn(move || {
            crate::tui::live::run_headless(crate::tui::model::RunInfo::default(), c, 160, 48)
        })
    });
    let out = run_script(&script, &opts);
    done.store(true, Ordering::Release);
    let mut foxglove = (0, 0, 0);
    if let Some(s) = &server {
        let st = s.stop();
        let got = match client.map(|c| c.join()) {
            Some(Ok(r)) => r?,
            _ => return Err("the Foxglove client panicked".into()),
        };
        if got == 0 {
            return Err("the Foxglove client received nothing".into());
        }
        foxglove = (got, st.published, st.dropped);
    }
    if let Some(v) = viewer {
        let frames = v.join().map_err(|_| String::from("the view panicked"))??;
        if (frames as f64) < 10.0 * seconds {
            return Err(format!("the view drew only {frames} frames in {seconds} s"));
        }
    }
    let out = out?;
    let dropped = match &out.recording {
        Some(Ok(r)) => r.dropped,
        _ => 0,
    };
    let (jitter, overruns) = out
        .session
        .local(|g| (g.timing.jitter_s.clone(), g.timing.overruns))?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((jitter, overruns, dropped, foxglove))
}

/// One condition: the three loops together, then the runtime again with the live view;
/// with `loaded`, one busy-looping hog thread per core at normal priority all along.
pub fn leg(seconds: f64, rt: &RtConfig, loaded: bool) -> Result<Leg, String> {
    let stop = Arc::new(AtomicBool::new(false));
    let hogs: Vec<_> = if loaded {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        (0..cores)
            .map(|_| {
                let s = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !s.load(Ordering::Relaxed) {
                        x = std::hint::black_box(
                            x.wrapping_mul(6364136223846793005).wrapping_add(1),
                        );
                    }
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let l = unloaded_leg(seconds, rt);
    stop.store(true, Ordering::Relaxed);
    for h in hogs {
        let _ = h.join();
    }
    l
}

fn unloaded_leg(seconds: f64, rt: &RtConfig) -> Result<Leg, String> {
    let period = 0.005;
    let n = (seconds / period) as usize;
    // both loops at once: whatever the machine does to one in these seconds (the hogs, a
    // stalled virtual CPU) it does to the other
    let cfg = rt.clone();
    let reference = std::thread::spawn(move || reference_loop(&cfg, period, n));
    let plain = std::thread::spawn(move || reference_loop(&RtConfig::plain(), period, n));
    let (runtime, overruns, dropped, _) = runtime_leg(seconds, rt, Beside::Nothing)?;
    let (plain, _) = plain
        .join()
        .map_err(|_| String::from("the plain loop panicked"))?;
    let (reference, rep) = reference
        .join()
        .map_err(|_| String::from("the reference loop panicked"))?;
    let (with_view, view_overruns, _, _) = runtime_leg(seconds, rt, Beside::View)?;
    let (with_foxglove, foxglove_overruns, _, foxglove_messages) =
        runtime_leg(seconds, rt, Beside::Foxglove)?;
    Ok(Leg {
        with_foxglove,
        foxglove_overruns,
        foxglove_messages,
        plain,
        reference,
        runtime,
        with_view,
        view_overruns,
        overruns,
        dropped,
        granted: rep.summary(),
    })
}
