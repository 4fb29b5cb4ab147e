//! `emns sweep heatmap DIR --x KEY --y KEY`: a study's results over two of its axes as a PNG
//! heatmap (plotters, the embedded font). Each cell is the share of the runs at that pair of
//! levels that stayed upright (`--value upright`, the default) or passed, or the mean of a
//! numeric column (`p98_current_a`, `peak_i2t`, `report.NAME`, …) over them (the other axes,
//! seeds included, are pooled).

use super::CliError;
use crate::figure::draw::{err, register_font};
use crate::study::sweep::{load_rows, RunRow};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct HeatmapArgs {
    /// A folder of `emns sweep run` (or merge).
    dir: PathBuf,
    /// The axis key along x.
    #[arg(long)]
    x: String,
    /// The axis key along y.
    #[arg(long)]
    y: String,
    /// `upright` or `passed` (share of runs), or a numeric column (mean).
    #[arg(long, default_value = "upright")]
    value: String,
    /// The PNG.
    #[arg(long)]
    out: PathBuf,
}

fn level(r: &RunRow, key: &str) -> Option<f64> {
    r.params
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, l)| l.num())
        .filter(|v| v.is_finite())
}

fn value(r: &RunRow, what: &str) -> Option<f64> {
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    let v = match what {
        "upright" => b(r.upright.unwrap_or(r.status == "passed")),
        "passed" => b(r.status == "passed"),
        "p98_current_a" => r.p98_current_a,
        "peak_current_a" => r.peak_current_a,
        "peak_i2t" => r.peak_i2t,
        "end_s" => r.end_s,
        "safety_events" => r.safety_events as f64,
        "trips" => r.trips as f64,
        other => {
            let name = other.strip_prefix("report.")?;
            let x = r.reports.get(name)?;
            x.as_f64().or_else(|| x.as_bool().map(b))?
        }
    };
    v.is_finite().then_some(v)
}

/// Sorted distinct values.
fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

pub fn run(a: HeatmapArgs) -> Result<(), CliError> {
    let rows = load_rows(&a.dir).map_err(CliError::input)?;
    let keys: Vec<String> = rows
        .first()
        .map(|r| r.params.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    for k in [&a.x, &a.y] {
        if !keys.contains(k) {
            return Err(CliError::input(format!(
                "--x/--y {k}: not a numeric axis of {} (axes: {})",
                a.dir.display(),
                keys.join(", ")
            )));
        }
    }
    let xs = distinct(rows.iter().filter_map(|r| level(r, &a.x)).collect());
    let ys = distinct(rows.iter().filter_map(|r| level(r, &a.y)).collect());
    let mut sum = vec![vec![(0.0f64, 0usize); ys.len()]; xs.len()];
    for r in &rows {
        let (Some(x), Some(y)) = (level(r, &a.x), level(r, &a.y)) else {
            continue;
        };
        let Some(v) = value(r, &a.value) else {
            continue;
        };
        let i = xs.partition_point(|p| *p < x);
        let j = ys.partition_point(|p| *p < y);
        sum[i][j].0 += v;
        sum[i][j].1 += 1;
    }
    if sum.iter().flatten().all(|c| c.1 == 0) {
        return Err(CliError::input(format!(
            "--value {}: no run of {} has it (upright, passed, p98_current_a, peak_current_a, peak_i2t, end_s, safety_events, trips or report.NAME)",
            a.value,
            a.dir.display()
        )));
    }
    let share = matches!(a.value.as_str(), "upright" | "passed");
    let cells: Vec<Vec<Option<f64>>> = sum
        .iter()
        .map(|col| {
            col.iter()
                .map(|(s, n)| (*n > 0).then(|| s / *n as f64))
                .collect()
        })
        .collect();
    let n_runs = rows.len();
    draw(&a.out, &a, &xs, &ys, &cells, share, n_runs)?;
    println!(
        "{}: {} × {} cells from {n_runs} runs",
        a.out.display(),
        xs.len(),
        ys.len()
    );
    Ok(())
}

fn draw(
    out: &Path,
    a: &HeatmapArgs,
    xs: &[f64],
    ys: &[f64],
    cells: &[Vec<Option<f64>>],
    share: bool,
    n_runs: usize,
) -> Result<(), CliError> {
    register_font();
    let (lo, hi) = if share {
        (0.0, 1.0)
    } else {
        let v: Vec<f64> = cells.iter().flatten().flatten().copied().collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, if hi > lo { hi } else { lo + 1.0 })
    };
    // red (0 % upright) → green (100 %)
    let colour = |v: f64| {
        let s = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
        let lerp = |a: f64, b: f64| (a + (b - a) * s) as u8;
        RGBColor(lerp(200.0, 40.0), lerp(40.0, 160.0), lerp(40.0, 70.0))
    };
    let root = BitMapBackend::new(out, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let what = if share {
        format!("share of runs {}", a.value)
    } else {
        format!("mean {}", a.value)
    };
    let title = format!("{what} ({} runs, other axes pooled)", n_runs);
    let (nx, ny) = (xs.len() as f64, ys.len() as f64);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..nx, 0.0..ny)
        .map_err(err(out))?;
    let fmt = |v: f64| {
        if v.fract() == 0.0 {
            format!("{v:.0}")
        } else {
            format!("{v}")
        }
    };
    let xl: Vec<String> = xs.iter().map(|v| fmt(*v)).collect();
    let yl: Vec<String> = ys.iter().map(|v| fmt(*v)).collect();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(xs.len() * 2 + 1)
        .y_labels(ys.len() * 2 + 1)
        .x_label_formatter(&|v| {
            let i = (*v - 0.5).round();
            if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < xl.len() {
                xl[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| {
            let i = (*v - 0.5).round();
            if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < yl.len() {
                yl[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc(a.x.as_str())
        .y_desc(a.y.as_str())
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err(out))?;
    for (i, col) in cells.iter().enumerate() {
        for (j, c) in col.iter().enumerate() {
            let (x0, y0) = (i as f64, j as f64);
            let fill = c.map_or(RGBColor(220, 220, 220), colour);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x0 + 1.0, y0 + 1.0)],
                    fill.filled(),
                )))
                .map_err(err(out))?;
            let label = match c {
                None => "—".to_string(),
                Some(v) if share => format!("{:.0} %", 100.0 * v),
                Some(v) => format!("{v:.3}"),
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (x0 + 0.36, y0 + 0.56),
                    ("sans-serif", 16).into_font().color(&WHITE),
                )))
                .map_err(err(out))?;
        }
    }
    root.present().map_err(err(out))?;
    Ok(())
}
