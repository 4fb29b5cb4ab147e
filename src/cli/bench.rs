//! `emns bench`: the benchmarks of [`crate::study::bench`] (the numerical core, the tick,
//! the recording encodings, the simulator, the real-time loop) and of
//! [`crate::study::bench_rt`] (`--realtime`), printed as a table or JSON.

use super::CliError;
use crate::config::discovery::find_system;
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::FieldModel;
use crate::record::encode::Encoding;
use crate::record::writer::EncodingCost;
use crate::runtime::realtime::{lateness_stats, RtConfig};
use crate::study::bench;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print a JSON list of {name, ns_per_iter}.
    #[arg(long)]
    json: bool,
    /// OctoMag calibration YAML (default: the bundled `octomag` system's field model, the
    /// MSRL calibration).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Instead: the real-time loop against a bare SCHED_FIFO + spin reference loop, idle and
    /// with one CPU hog per core (wake-up lateness p50/p99/max, overruns, recorder drops).
    #[arg(long)]
    realtime: bool,
    /// Seconds per loop and condition for `--realtime`.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Only the lockstep simulation rows (wall time per simulated second, best of 3).
    #[arg(long, conflicts_with = "realtime")]
    sim: bool,
    /// Instead: capture → command latency over the hardware links side by side — UDP and
    /// (when `roscore` is installed) ROS 1 on `emns rig-emulator`, each phase-locked and on
    /// the fixed grid; `--seconds` per case (default here: 20).
    #[arg(long, conflicts_with_all = ["realtime", "sim"])]
    links: bool,
    #[command(flatten)]
    rt: super::script::RtArgs,
}

pub fn run(a: BenchArgs) -> Result<(), CliError> {
    if a.realtime {
        return realtime(a.seconds.clamp(1.0, 3600.0), &a.rt.config());
    }
    if a.links {
        return super::bench_links::run(a.seconds.clamp(2.0, 600.0), a.json);
    }
    let (model, source): (FieldModel, String) = match &a.calibration {
        Some(c) => (load_mpem_yaml(c)?, c.display().to_string()),
        None => {
            let sys = find_system("octomag")?;
            let d = sys.field_description();
            (sys.field, d)
        }
    };
    if a.sim {
        let rows = bench::sim_speed(&model).map_err(failed)?;
        if a.json {
            let v: Vec<serde_json::Value> = rows
                .iter()
                .map(|(n, ns)| serde_json::json!({ "name": n, "ns_per_iter": ns }))
                .collect();
            println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            return Ok(());
        }
        println!("emns bench --sim — true field and controller model: {source}");
        for (n, ns) in &rows {
            println!(
                "{n:<42} {:>9.2} ms   ({:.0}× real time)",
                ns * 1e-6,
                1e9 / ns
            );
        }
        return Ok(());
    }
    let mut results: Vec<(String, f64)> = Vec::new();
    bench::micro_benchmarks(&model, &mut results).map_err(failed)?;
    let (recorder_drops, encodings) =
        bench::tick_benchmarks(&model, &mut results).map_err(failed)?;
    let overruns = bench::realtime_jitter(&mut results).map_err(failed)?;
    print_results(
        a.json,
        &source,
        &results,
        overruns,
        recorder_drops,
        &encodings,
    );
    Ok(())
}

/// Print the results (a table, or JSON with `json`).
fn print_results(
    json: bool,
    source: &str,
    results: &[(String, f64)],
    overruns: u64,
    recorder_drops: u64,
    encodings: &[(Encoding, EncodingCost)],
) {
    if json {
        let v: Vec<serde_json::Value> = results
            .iter()
            .map(|(n, ns)| serde_json::json!({ "name": n, "ns_per_iter": ns }))
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        println!("emns bench — field model: {source}");
        for (n, ns) in results {
            let extra = if n.starts_with("fm_grid") {
                format!("   ({:.2} M points/s)", 1e3 / ns)
            } else if n.starts_with("realtime_jitter") {
                format!("   ({:.1} % of the 5 ms period)", 100.0 * ns / 5e6)
            } else if n.starts_with("sim_") {
                format!("   ({:.0}× real time)", 1e9 / ns)
            } else {
                String::new()
            };
            println!("{n:<42} {ns:>12.1} ns{extra}");
        }
        println!("real-time overruns in 2 × 2 s (800 ticks): {overruns}");
        println!("recorder: {recorder_drops} samples dropped during the recording benchmark");
        println!("recording encodings (2×3D, 20 s of a simulated run, the writer thread's work):");
        for (e, c) in encodings {
            println!(
                "  {:<9} {:>8.1} µs/tick   {:>6.0} B/tick of messages   {:>6.0} B/tick on disk ({:.1} MB/h)",
                e.name(),
                c.ns_per_tick * 1e-3,
                c.message_bytes_per_tick,
                c.file_bytes_per_tick,
                c.file_bytes_per_tick * 200.0 * 3600.0 * 1e-6
            );
        }
    }
}

/// A benchmark that could not run (exit code 1).
fn failed(message: String) -> CliError {
    CliError { message, code: 1 }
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

/// `--realtime`: run the comparison and print a Markdown table and the verdicts.
fn realtime(seconds: f64, rt: &RtConfig) -> Result<(), CliError> {
    let mut text = String::from(
        "| loop | wake-ups | p50 lateness (µs) | p99 (µs) | max (µs) |\n|---|---|---|---|---|\n",
    );
    let mut verdicts = Vec::new();
    for loaded in [false, true] {
        let l = crate::study::bench_rt::leg(seconds, rt, loaded).map_err(failed)?;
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
        text.push_str(&row(
            &format!("emns runtime (recorder on) + Foxglove server, a client subscribed to every channel, {cond}"),
            &l.with_foxglove,
        ));
        text.push('\n');
        let (_, r99, _) = lateness_stats(&l.reference);
        let (_, e99, _) = lateness_stats(&l.runtime);
        let (_, v99, _) = lateness_stats(&l.with_view);
        let (_, f99, _) = lateness_stats(&l.with_foxglove);
        verdicts.push(format!(
            "{cond}: p99 ratio emns/reference {:.2} (goal ≤ 1.5), {} overruns, {} recorder drops; with the live view p99 {:.1} µs vs {:.1} µs without, {} overruns; granted: {}",
            // at a few µs both loops are within this VM's scheduling noise (one preemption
            // is 10 µs): a ratio of two such figures says nothing, so each is floored at 10 µs
            e99.max(10e-6) / r99.max(10e-6),
            l.overruns,
            l.dropped,
            1e6 * v99,
            1e6 * e99,
            l.view_overruns,
            l.granted
        ));
        verdicts.push(format!(
            "{cond}: with a Foxglove client p99 {:.1} µs vs {:.1} µs without, {} overruns; the server published {} messages (from before the client subscribed), the client received {}, the hand-off dropped {}",
            1e6 * f99,
            1e6 * e99,
            l.foxglove_overruns,
            l.foxglove_messages.1,
            l.foxglove_messages.0,
            l.foxglove_messages.2
        ));
    }
    println!("{text}");
    for v in verdicts {
        println!("{v}");
    }
    Ok(())
}
