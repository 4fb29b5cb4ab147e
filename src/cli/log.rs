//! `emns inspect LOG`, `emns export LOG --csv OUT`, `emns replay LOG --allocation NAME`,
//! `emns recover BROKEN FIXED`: the recording's readers for people.

use super::export_channels::selected;
use super::window::WindowArgs;
use super::CliError;
use crate::record::reader::Log;
use crate::record::replay;
use crate::record::schema as sch;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// The recording (.mcap), or the parts of a split one (STEM_000.mcap …, or STEM.mcap
    /// for all of them).
    #[arg(required = true, num_args = 1..)]
    log: Vec<PathBuf>,
    #[command(flatten)]
    window: WindowArgs,
    /// Only these channels (comma-separated topics, or prefixes ending in `*`, e.g.
    /// `/agent/a/*`) in the channel list and the safety and event sections.
    #[arg(long, value_delimiter = ',')]
    channels: Vec<String>,
}

/// Every `--channels` pattern must match a recorded topic (a typo is an error, not an empty
/// output).
fn check_channels(log: &Log, patterns: &[String]) -> Result<(), CliError> {
    for p in patterns {
        if !log
            .channels
            .values()
            .any(|c| selected(std::slice::from_ref(p), &c.topic))
        {
            return Err(CliError::input(format!(
                "{}: --channels {p}: no such channel — the recording has: {}",
                log.path.display(),
                log.topic_list()
            )));
        }
    }
    Ok(())
}

pub fn inspect(a: InspectArgs) -> Result<(), CliError> {
    let log = a.window.open(&a.log)?;
    check_channels(&log, &a.channels)?;
    let mut out = String::new();
    let (t0, t1) = log.time_span_s();
    let _ = writeln!(out, "{}", log.name());
    if log.window_ns.is_some() {
        let _ = writeln!(out, "  {}", a.window.describe());
    }
    let _ = writeln!(
        out,
        "  {} · {} messages · log time {t0:.3}–{t1:.3} s ({:.3} s)",
        if log.complete {
            "complete".to_string()
        } else {
            format!(
                "INCOMPLETE: {} (run `emns recover`)",
                log.damage.clone().unwrap_or_default()
            )
        },
        log.message_total,
        t1 - t0
    );
    // JSON is the default and goes unsaid (the output of older recordings is unchanged); the
    // scene channels are Foxglove's protobuf in either encoding and do not count
    let scene = &crate::record::channels::SCENE_CHANNELS;
    let encodings: std::collections::BTreeSet<&str> = log
        .channels
        .values()
        .filter(|c| !scene.iter().any(|s| s.topic == c.topic))
        .map(|c| c.message_encoding.as_str())
        .filter(|e| *e != "json")
        .collect();
    if !encodings.is_empty() {
        let list: Vec<&str> = encodings.into_iter().collect();
        let _ = writeln!(out, "  encoding: {}", list.join(", "));
    }
    let counts = log.counts();
    let _ = writeln!(out, "channels:");
    for (id, c) in log
        .channels
        .iter()
        .filter(|(_, c)| selected(&a.channels, &c.topic))
    {
        let _ = writeln!(
            out,
            "  {:<28} {:<20} {:>8} messages",
            c.topic,
            c.schema_name,
            counts.get(id).copied().unwrap_or(0)
        );
    }
    let _ = writeln!(out, "metadata:");
    for (name, m) in &log.metadata {
        let _ = writeln!(out, "  {name}:");
        for (k, v) in m {
            let _ = writeln!(out, "    {k} = {}", crate::record::inspect::short(v));
        }
    }
    if !log.attachments.is_empty() {
        let _ = writeln!(out, "attachments:");
        for (n, media, d) in &log.attachments {
            let _ = writeln!(out, "  {n} ({media}, {} bytes)", d.len());
        }
    }
    let pass = crate::record::inspect::inspect_pass(&log).map_err(CliError::input)?;
    let wanted = |t: &str| selected(&a.channels, t);
    let _ = writeln!(out, "safety events:");
    let mut any = false;
    if let (Some(events), true) = (&pass.safety, wanted(sch::SAFETY)) {
        for l in events {
            let _ = writeln!(out, "{l}");
            any = true;
        }
    }
    if !any {
        let _ = writeln!(out, "  none");
    }
    if let (Some(marks), true) = (&pass.marks, wanted(sch::EVENTS)) {
        let _ = writeln!(out, "events: {}", marks.len());
        for l in marks {
            let _ = writeln!(out, "{l}");
        }
    }
    let _ = writeln!(out, "summary:");
    out.push_str(&pass.summary);
    print!("{out}");
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The recording (.mcap), or the parts of a split one (STEM_000.mcap …, or STEM.mcap
    /// for all of them).
    #[arg(required = true, num_args = 1..)]
    log: Vec<PathBuf>,
    /// Output CSV (the columns of `emns simulate --csv`; with --channels, every field of
    /// those channels).
    #[arg(long)]
    csv: PathBuf,
    #[command(flatten)]
    window: WindowArgs,
    /// Export these channels instead (comma-separated topics or prefixes ending in `*`):
    /// one row per tick, a column per field (`topic:field.path`).
    #[arg(long, value_delimiter = ',')]
    channels: Vec<String>,
}

pub fn export(a: ExportArgs) -> Result<(), CliError> {
    let log = a.window.open(&a.log)?;
    if !a.channels.is_empty() {
        check_channels(&log, &a.channels)?;
        return super::export_channels::export(&log, &a.channels, &a.csv);
    }
    let rerr = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    let shape = crate::record::ticks::shape(&log).map_err(rerr)?;
    let mut csv = crate::record::csv::CsvWriter::create(
        &a.csv,
        &shape.names,
        shape.n_coils,
        shape.field_paradigm,
    )
    .map_err(CliError::input)?;
    let mut failed = None;
    crate::record::ticks::for_each_tick(&log, &shape, |r| {
        if failed.is_none() {
            failed = csv.push(r).err();
        }
        Ok(())
    })
    .map_err(rerr)?;
    if let Some(e) = failed {
        return Err(CliError::input(e));
    }
    let n_rows = csv.finish().map_err(CliError::input)?;
    println!(
        "{}: {} ticks, {} agents, {} coils",
        a.csv.display(),
        n_rows,
        shape.names.len(),
        shape.n_coils
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The recording (.mcap), or the parts of a split one (STEM_000.mcap …, or STEM.mcap
    /// for all of them).
    #[arg(required = true, num_args = 1..)]
    log: Vec<PathBuf>,
    /// Strategies to recompute (comma-separated or repeated), e.g. two_step.
    #[arg(long, value_delimiter = ',', required = true)]
    allocation: Vec<String>,
    /// Controller calibration (default: the one the recording carries).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Per tick: t and ‖i‖₂ of the recorded and each replayed strategy, then each replayed
    /// strategy's coil currents.
    #[arg(long)]
    csv: Option<PathBuf>,
    #[command(flatten)]
    window: WindowArgs,
}

/// `emns replay`: the statistics, and the CSV written row by row.
pub fn replay_cmd(a: ReplayArgs) -> Result<(), CliError> {
    let log = a.window.open(&a.log)?;
    let mut csv: Option<std::io::BufWriter<std::fs::File>> = None;
    let mut line = String::new();
    let run = replay::stream_replay(&log, a.calibration.as_deref(), &a.allocation, |r| {
        let Some(p) = &a.csv else {
            return Ok(());
        };
        let io = |e: std::io::Error| format!("{}: cannot write: {e}", p.display());
        if csv.is_none() {
            let f = std::fs::File::create(p).map_err(io)?;
            let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
            let mut h = format!("t,{}.norm2", r.tick.strategy);
            for s in &a.allocation {
                let _ = write!(h, ",{s}.norm2");
            }
            for s in &a.allocation {
                for c in 0..r.tick.currents_a.len() {
                    let _ = write!(h, ",{s}.i{c}");
                }
            }
            h.push('\n');
            w.write_all(h.as_bytes()).map_err(io)?;
            csv = Some(w);
        }
        line.clear();
        let _ = write!(line, "{},{}", r.tick.t_s, r.base_norm2_a);
        for n in r.norm2_a {
            let _ = write!(line, ",{n}");
        }
        for c in r.currents_a {
            for v in c {
                let _ = write!(line, ",{v}");
            }
        }
        line.push('\n');
        match csv.as_mut() {
            Some(w) => w.write_all(line.as_bytes()).map_err(io),
            None => Ok(()),
        }
    });
    let run = match run {
        Ok(r) => r,
        Err(e) => {
            // no half-written table is left behind
            if let Some(p) = &a.csv {
                drop(csv.take());
                let _ = std::fs::remove_file(p);
            }
            return Err(CliError::input(e));
        }
    };
    if let (Some(mut w), Some(p)) = (csv.take(), &a.csv) {
        w.flush()
            .map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))?;
    }
    let (bname, bs) = &run.base;
    println!(
        "{}: {} controlling ticks; recorded strategy {bname} recomputed: max |Δi| = {:.3e} A",
        log.name(),
        bs.ticks,
        bs.max_deviation_a
    );
    println!(
        "  {:<22} RMS ‖i‖₂ {:.4} A · max |i| {:.4} A",
        format!("{bname} (recorded)"),
        bs.rms_norm2_a(),
        bs.max_abs_a
    );
    for (name, st) in &run.reps {
        println!(
            "  {:<22} RMS ‖i‖₂ {:.4} A · max |i| {:.4} A · ‖i‖₂ ≥ recorded at {} of {} ticks · ratio of RMS {:.2} · largest relative task error {:.1e}",
            name,
            st.rms_norm2_a(),
            st.max_abs_a,
            st.ge_recorded,
            bs.ticks,
            st.rms_norm2_a() / bs.rms_norm2_a(),
            st.residual_relative_max
        );
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct RecoverArgs {
    /// A truncated or damaged recording.
    broken: PathBuf,
    /// The repaired copy to write.
    fixed: PathBuf,
}

pub fn recover(a: RecoverArgs) -> Result<(), CliError> {
    let (n, damage) = crate::record::recover::recover(&a.broken, &a.fixed)
        .map_err(|e| CliError::input(e.to_string()))?;
    println!(
        "{}: {n} messages copied to {} ({})",
        a.broken.display(),
        a.fixed.display(),
        match damage {
            Some(d) => format!("the original stops early: {d}"),
            None => "the original was complete".into(),
        }
    );
    Ok(())
}
