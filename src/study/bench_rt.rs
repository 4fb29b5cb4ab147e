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
//! real-time settings buy; a fourth run draws the live view beside the runtime.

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
    /// Overruns of the run without.
    pub overruns: u64,
    /// Samples the recorder dropped.
    pub dropped: u64,
    /// What the reference loop was granted (scheduling, memory lock).
    pub granted: String,
}

/// The real-time run; with `view`, the live view runs beside it, fed from the runtime's
/// board and drawn at 25 Hz into ratatui's test backend (160×48: all the view's work but
/// the terminal's output).
fn runtime_leg(seconds: f64, rt: &RtConfig, view: bool) -> Result<(Vec<f64>, u64, u64), String> {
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
    let opts = RunOptions {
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
    Ok((jitter, overruns, dropped))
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
    let (runtime, overruns, dropped) = runtime_leg(seconds, rt, false)?;
    let (plain, _) = plain
        .join()
        .map_err(|_| String::from("the plain loop panicked"))?;
    let (reference, rep) = reference
        .join()
        .map_err(|_| String::from("the reference loop panicked"))?;
    let (with_view, view_overruns, _) = runtime_leg(seconds, rt, true)?;
    Ok(Leg {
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
