//! `emns bench --realtime`: wake-up lateness of the runtime loop against a bare reference
//! loop, measured in one run under the same load (ARCHITECTURE §11: p99 within 1.5× of the
//! reference, idle and with one CPU hog per core, 0 overruns, recorder on).
//!
//! Method: per condition (idle, then one busy-looping hog thread per core at normal
//! priority), run at the same time (a) the reference — a thread with SCHED_FIFO 80,
//! mlockall, `clock_nanosleep` TIMER_ABSTIME to 300 µs before each 5 ms deadline, then a
//! spin, nothing else — and (b) a real-time `emns script` run on the simulated rig
//! (octomag-2x3d, both pendulums balancing, the MCAP recorder writing to a temporary file)
//! with the same settings, both `seconds` long. Running them together exposes both to the
//! same load and the same stalls of this virtual machine. A third loop at the same time,
//! normal priority and sleep only (what the runtime thread did before), shows what the
//! real-time settings buy. Reported: p50, p99 and max lateness per loop,
//! the p99 ratio, overruns and recorder drops.

use super::CliError;
use crate::runtime::realtime::{lateness_stats, reference_loop, RtConfig};
use crate::script::runner::{run_script, RunOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// One condition's numbers.
struct Leg {
    plain: Vec<f64>,
    reference: Vec<f64>,
    runtime: Vec<f64>,
    /// The runtime again, with the live view drawing beside it.
    with_view: Vec<f64>,
    view_overruns: u64,
    overruns: u64,
    dropped: u64,
    granted: String,
}

/// The real-time run; with `view`, the live view runs beside it, fed from the runtime's
/// board and drawn at 25 Hz into ratatui's test backend (160×48: all the view's work but
/// the terminal's output).
fn runtime_leg(seconds: f64, rt: &RtConfig, view: bool) -> Result<(Vec<f64>, u64, u64), CliError> {
    let dir = std::env::temp_dir().join(format!("emns-bench-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CliError::input(e.to_string()))?;
    let script = dir.join("balance.rhai");
    std::fs::write(
        &script,
        format!(
            "// setup: octomag-2x3d\nlet l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\n\
             l.release();\nr.release();\nwait({seconds});\n"
        ),
    )
    .map_err(|e| CliError::input(e.to_string()))?;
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
        let frames = v
            .join()
            .map_err(|_| CliError::input("the view panicked"))?
            .map_err(CliError::input)?;
        if (frames as f64) < 10.0 * seconds {
            return Err(CliError::input(format!(
                "the view drew only {frames} frames in {seconds} s"
            )));
        }
    }
    let out = out.map_err(CliError::input)?;
    let dropped = match &out.recording {
        Some(Ok(r)) => r.dropped,
        _ => 0,
    };
    let (jitter, overruns) = out
        .session
        .local(|g| (g.timing.jitter_s.clone(), g.timing.overruns))
        .map_err(CliError::input)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((jitter, overruns, dropped))
}

fn leg(seconds: f64, rt: &RtConfig) -> Result<Leg, CliError> {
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
        .map_err(|_| CliError::input("the plain loop panicked"))?;
    let (reference, rep) = reference
        .join()
        .map_err(|_| CliError::input("the reference loop panicked"))?;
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

fn row(name: &str, v: &[f64]) -> String {
    let (p50, p99, max) = lateness_stats(v);
    format!(
        "| {name} | {} | {:.2} | {:.1} | {:.1} |",
        v.len(),
        1e6 * p50,
        1e6 * p99,
        1e6 * max
    )
}

/// Run the comparison and print a Markdown table.
pub fn run(seconds: f64, rt: &RtConfig) -> Result<(), CliError> {
    let mut text = String::from(
        "| loop | wake-ups | p50 lateness (µs) | p99 (µs) | max (µs) |\n|---|---|---|---|---|\n",
    );
    let mut verdicts = Vec::new();
    for loaded in [false, true] {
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
        let l = leg(seconds, rt);
        stop.store(true, Ordering::Relaxed);
        for h in hogs {
            let _ = h.join();
        }
        let l = l?;
        let cond = if loaded {
            "one CPU hog per core"
        } else {
            "idle"
        };
        text.push_str(&row(
            &format!("plain thread: normal priority, sleep only (emns before), {cond}"),
            &l.plain,
        ));
        text.push('\n');
        text.push_str(&row(
            &format!("reference: SCHED_FIFO + spin, {cond}"),
            &l.reference,
        ));
        text.push('\n');
        text.push_str(&row(
            &format!("emns runtime (recorder on), {cond}"),
            &l.runtime,
        ));
        text.push('\n');
        text.push_str(&row(
            &format!("emns runtime (recorder on) + live view drawing at 25 Hz, {cond}"),
            &l.with_view,
        ));
        text.push('\n');
        let (_, r99, _) = lateness_stats(&l.reference);
        let (_, e99, _) = lateness_stats(&l.runtime);
        let (_, v99, _) = lateness_stats(&l.with_view);
        verdicts.push(format!(
            "{cond}: p99 ratio emns/reference {:.2} (goal ≤ 1.5), {} overruns, {} recorder drops; with the live view p99 {:.1} µs vs {:.1} µs without, {} overruns; granted: {}",
            e99 / r99.max(1e-9),
            l.overruns,
            l.dropped,
            1e6 * v99,
            1e6 * e99,
            l.view_overruns,
            l.granted
        ));
    }
    println!("{text}");
    for v in verdicts {
        println!("{v}");
    }
    Ok(())
}
