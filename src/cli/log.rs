//! `emns inspect LOG`, `emns export LOG --csv OUT`, `emns replay LOG --allocation NAME`,
//! `emns recover BROKEN FIXED`: the recording's readers for people.

use super::CliError;
use crate::record::reader::{field, numbers, Log};
use crate::record::replay;
use crate::record::schema as sch;
use crate::runtime::controller::{RunParadigm, TickRecord};
use std::fmt::Write as _;
use std::path::PathBuf;

fn read(path: &std::path::Path) -> Result<Log, CliError> {
    Log::read(path).map_err(|e| CliError::input(e.to_string()))
}

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// The recording (.mcap).
    log: PathBuf,
}

fn short(v: &str) -> String {
    if v.contains('\n') || v.len() > 400 {
        format!(
            "({} lines, {} bytes, fnv1a64 {})",
            v.lines().count(),
            v.len(),
            crate::record::meta::fnv1a64(v.as_bytes())
        )
    } else {
        v.to_string()
    }
}

fn deg(v: f64) -> f64 {
    v.to_degrees()
}

/// Per-agent summary lines.
fn agent_summary(log: &Log, out: &mut String) -> Result<(), CliError> {
    let e = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    // statistics while balancing: released and under control (not during the stop ramp)
    let alloc = log.json(sch::ALLOCATION).map_err(e)?;
    let controlling: Vec<bool> = alloc
        .iter()
        .map(|m| m.get("controlling").and_then(|v| v.as_bool()) == Some(true))
        .collect();
    for n in log.agent_names() {
        let st = log.json(&sch::agent_state(&n)).map_err(e)?;
        let (mut phi, mut theta, mut sa, mut sb, mut cnt) = (0.0f64, 0.0f64, 0.0, 0.0, 0usize);
        for (i, m) in st.iter().enumerate() {
            if m.get("released").and_then(|v| v.as_bool()) != Some(true)
                || m.get("active").and_then(|v| v.as_bool()) != Some(true)
                || !controlling.get(i).copied().unwrap_or(false)
            {
                continue;
            }
            let g = |p: &str| field(m, p).unwrap_or(f64::NAN);
            phi = phi.max(g("measured_rad.phi").abs());
            theta = theta.max(g("measured_rad.theta").abs());
            sa += g("measured_rad.alpha").powi(2);
            sb += g("measured_rad.beta").powi(2);
            cnt += 1;
        }
        let c = cnt.max(1) as f64;
        let _ = writeln!(
            out,
            "  agent {n}: {cnt} balancing samples · max |φ| {:.3}°, max |θ| {:.3}° · RMS α {:.3}°, RMS β {:.3}°",
            deg(phi),
            deg(theta),
            deg((sa / c).sqrt()),
            deg((sb / c).sqrt())
        );
    }
    let cmd = log.json(sch::COILS_COMMAND).map_err(e)?;
    let mut maxes: Vec<f64> = cmd
        .iter()
        .filter_map(|m| numbers(m, "currents_a"))
        .map(|a| a.iter().map(|x| x.abs()).fold(0.0, f64::max))
        .collect();
    maxes.sort_by(|a, b| a.total_cmp(b));
    if let Some(mx) = maxes.last() {
        let p98 = maxes[((maxes.len() as f64 * 0.98) as usize).min(maxes.len() - 1)];
        let _ = writeln!(
            out,
            "  coils: largest |i| {mx:.3} A, p98 of the largest coil current {p98:.3} A"
        );
    }
    let ctl = alloc
        .iter()
        .filter(|m| m.get("controlling").and_then(|v| v.as_bool()) == Some(true))
        .count();
    let sat = alloc
        .iter()
        .filter(|m| m.get("any_saturated").and_then(|v| v.as_bool()) == Some(true))
        .count();
    let strategies: std::collections::BTreeSet<String> = alloc
        .iter()
        .filter_map(|m| {
            m.get("strategy")
                .and_then(|s| s.as_str())
                .map(str::to_string)
        })
        .collect();
    let _ = writeln!(
        out,
        "  allocation: {} · {ctl} controlling ticks, {sat} with a saturated coil",
        strategies.into_iter().collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

pub fn inspect(a: InspectArgs) -> Result<(), CliError> {
    let log = read(&a.log)?;
    let mut out = String::new();
    let (t0, t1) = log.time_span_s();
    let _ = writeln!(out, "{}", a.log.display());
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
        log.messages.len(),
        t1 - t0
    );
    let counts = log.counts();
    let _ = writeln!(out, "channels:");
    for (id, c) in &log.channels {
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
            let _ = writeln!(out, "    {k} = {}", short(v));
        }
    }
    if !log.attachments.is_empty() {
        let _ = writeln!(out, "attachments:");
        for (n, media, d) in &log.attachments {
            let _ = writeln!(out, "  {n} ({media}, {} bytes)", d.len());
        }
    }
    let _ = writeln!(out, "safety events:");
    let mut any = false;
    if let Ok(s) = log.json(sch::SAFETY) {
        for m in s {
            if let Some(ev) = m.get("event").and_then(|v| v.as_str()) {
                if !ev.is_empty() {
                    let _ = writeln!(out, "  {ev}");
                    any = true;
                }
            }
        }
    }
    if !any {
        let _ = writeln!(out, "  none");
    }
    if let Ok(ev) = log.json(sch::EVENTS) {
        let marks: Vec<String> = ev
            .iter()
            .filter(|m| m.get("kind").and_then(|k| k.as_str()) != Some("safety"))
            .map(|m| {
                format!(
                    "  t = {:.3} s {}: {}",
                    field(m, "t_s").unwrap_or(f64::NAN),
                    m.get("kind").and_then(|k| k.as_str()).unwrap_or(""),
                    m.get("label").and_then(|k| k.as_str()).unwrap_or("")
                )
            })
            .collect();
        let _ = writeln!(out, "events: {}", marks.len());
        for l in marks {
            let _ = writeln!(out, "{l}");
        }
    }
    let _ = writeln!(out, "summary:");
    agent_summary(&log, &mut out)?;
    print!("{out}");
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The recording (.mcap).
    log: PathBuf,
    /// Output CSV (the columns of `emns simulate --csv`).
    #[arg(long)]
    csv: PathBuf,
}

/// The ticks of a recording as `TickRecord`s (the CSV rows) and the paradigm.
pub fn tick_records(
    log: &Log,
) -> Result<(Vec<String>, usize, RunParadigm, Vec<TickRecord>), CliError> {
    let e = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
    let cmd = log.json(sch::COILS_COMMAND).map_err(e)?;
    let meas = log.json(sch::COILS_MEASURED).map_err(e)?;
    let alloc = log.json(sch::ALLOCATION).map_err(e)?;
    let streams = log.agent_streams().map_err(e)?;
    let len = streams.aligned_len(&[cmd.len(), meas.len(), alloc.len()]);
    let crate::record::reader::AgentStreams {
        names,
        states,
        controls,
    } = streams;
    let n_coils = cmd
        .first()
        .and_then(|m| numbers(m, "currents_a"))
        .map_or(0, |v| v.len());
    // every row has n_coils entries whatever a (damaged) message holds: missing ones are NaN
    let arr = |v: &serde_json::Value, k: &str| {
        let mut x = numbers(v, k).unwrap_or_default();
        x.resize(n_coils, f64::NAN);
        x
    };
    let field_paradigm = controls
        .first()
        .and_then(|c| c.get(len.saturating_sub(1)))
        .and_then(|m| m.get("paradigm"))
        .and_then(|p| p.as_str())
        == Some("field");
    let paradigm = if field_paradigm {
        RunParadigm::Field(0.0)
    } else {
        RunParadigm::Torque
    };
    let ang = |m: &serde_json::Value, k: &str| -> [f64; 4] {
        ["alpha", "beta", "phi", "theta"].map(|a| field(m, &format!("{k}.{a}")).unwrap_or(f64::NAN))
    };
    let mut rows = Vec::with_capacity(len);
    for i in 0..len {
        let mut sat: Vec<bool> = alloc[i]
            .get("saturated")
            .and_then(|a| a.as_array())
            .map(|a| a.iter().map(|b| b.as_bool().unwrap_or(false)).collect())
            .unwrap_or_else(|| vec![false; n_coils]);
        sat.resize(n_coils, false);
        rows.push(TickRecord {
            t_s: field(&cmd[i], "t_s").unwrap_or(f64::NAN),
            true_rad: states.iter().map(|s| ang(&s[i], "true_rad")).collect(),
            meas_rad: states.iter().map(|s| ang(&s[i], "measured_rad")).collect(),
            output: controls
                .iter()
                .map(|c| {
                    [
                        field(&c[i], "u_alpha").unwrap_or(f64::NAN),
                        field(&c[i], "u_beta").unwrap_or(f64::NAN),
                    ]
                })
                .collect(),
            i_cmd_a: arr(&cmd[i], "currents_a"),
            i_a: arr(&meas[i], "currents_a"),
            sat,
            norm2_a: field(&alloc[i], "norm2_a").unwrap_or(f64::NAN),
            shadow_norm2_a: field(&alloc[i], "shadow_norm2_a").unwrap_or(f64::NAN),
        });
    }
    Ok((names, n_coils, paradigm, rows))
}

pub fn export(a: ExportArgs) -> Result<(), CliError> {
    let log = read(&a.log)?;
    let (names, n_coils, paradigm, rows) = tick_records(&log)?;
    let text = super::simulate::csv_text_named(&names, n_coils, paradigm, &rows);
    std::fs::write(&a.csv, text)
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", a.csv.display())))?;
    println!(
        "{}: {} ticks, {} agents, {n_coils} coils",
        a.csv.display(),
        rows.len(),
        names.len()
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The recording (.mcap).
    log: PathBuf,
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
}

/// The recorded ticks, the recorded strategy recomputed, and each requested strategy.
pub fn run_replay(
    log: &Log,
    calibration: Option<&std::path::Path>,
    strategies: &[String],
) -> Result<
    (
        Vec<replay::RecordedTick>,
        replay::StrategyReplay,
        Vec<replay::StrategyReplay>,
    ),
    CliError,
> {
    // every error names the recording (a replay that cannot run says which file)
    let at = |e: String| {
        let file = log.path.display().to_string();
        if e.contains(&file) {
            CliError::input(e)
        } else {
            CliError::input(format!("{file}: {e}"))
        }
    };
    for s in strategies {
        replay::check_strategy(s).map_err(CliError::input)?;
    }
    let model = replay::controller_model(log, calibration).map_err(at)?;
    let ticks = replay::recorded_ticks(log).map_err(|e| at(e.to_string()))?;
    if ticks.is_empty() {
        return Err(CliError::input(format!(
            "{}: no controlling ticks to replay",
            log.path.display()
        )));
    }
    let recorded = ticks[0].strategy.clone();
    let base = replay::replay(&ticks, &model, &recorded).map_err(at)?;
    let mut out = Vec::new();
    for s in strategies {
        out.push(replay::replay(&ticks, &model, s).map_err(at)?);
    }
    Ok((ticks, base, out))
}

pub fn replay_cmd(a: ReplayArgs) -> Result<(), CliError> {
    let log = read(&a.log)?;
    let (ticks, base, reps) = run_replay(&log, a.calibration.as_deref(), &a.allocation)?;
    let dev = replay::max_deviation_a(&ticks, &base);
    println!(
        "{}: {} controlling ticks; recorded strategy {} recomputed: max |Δi| = {dev:.3e} A",
        a.log.display(),
        ticks.len(),
        base.strategy
    );
    println!(
        "  {:<22} RMS ‖i‖₂ {:.4} A · max |i| {:.4} A",
        format!("{} (recorded)", base.strategy),
        base.rms_norm2_a(),
        base.max_abs_a()
    );
    for r in &reps {
        let ge = r
            .norm2_a
            .iter()
            .zip(&base.norm2_a)
            .filter(|(x, b)| x.is_finite() && b.is_finite())
            .filter(|(x, b)| **x >= **b * (1.0 - 1e-9))
            .count();
        println!(
            "  {:<22} RMS ‖i‖₂ {:.4} A · max |i| {:.4} A · ‖i‖₂ ≥ recorded at {ge} of {} ticks · ratio of RMS {:.2} · largest relative task error {:.1e}",
            r.strategy,
            r.rms_norm2_a(),
            r.max_abs_a(),
            ticks.len(),
            r.rms_norm2_a() / base.rms_norm2_a(),
            r.residual_relative_max
        );
    }
    if let Some(p) = &a.csv {
        let mut s = format!("t,{}.norm2", base.strategy);
        for r in &reps {
            let _ = write!(s, ",{}.norm2", r.strategy);
        }
        let n = ticks.first().map(|t| t.currents_a.len()).unwrap_or(0);
        for r in &reps {
            for c in 0..n {
                let _ = write!(s, ",{}.i{c}", r.strategy);
            }
        }
        s.push('\n');
        for (i, t) in ticks.iter().enumerate() {
            let _ = write!(s, "{},{}", t.t_s, base.norm2_a[i]);
            for r in &reps {
                let _ = write!(s, ",{}", r.norm2_a[i]);
            }
            for r in &reps {
                for v in &r.currents_a[i] {
                    let _ = write!(s, ",{v}");
                }
            }
            s.push('\n');
        }
        std::fs::write(p, s)
            .map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))?;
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
    let (n, damage) = crate::record::reader::recover(&a.broken, &a.fixed)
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
