//! A study's results over two of its axes as a PNG heatmap (`emns sweep heatmap`): one cell
//! per pair of levels, coloured red → green over the value's range (0–100 % for a share),
//! labelled with its value; a grey "—" where no run had the value.

use super::draw::{err, register_font};
use super::FigureError;
use plotters::prelude::*;
use std::path::Path;

/// What the heatmap shows.
#[derive(Clone, Copy)]
pub struct StudyHeatmap<'a> {
    /// The axis key along x (its levels `xs`).
    pub x_key: &'a str,
    /// The axis key along y (its levels `ys`).
    pub y_key: &'a str,
    /// The value's name (`upright`, `p98_current_a`, `report.NAME`, …).
    pub value: &'a str,
    /// Levels along x, sorted.
    pub xs: &'a [f64],
    /// Levels along y, sorted.
    pub ys: &'a [f64],
    /// `cells[i][j]`: the value at `(xs[i], ys[j])`, `None` where no run had it.
    pub cells: &'a [Vec<Option<f64>>],
    /// The value is a share of runs (0–1, drawn as a percentage).
    pub share: bool,
    /// Runs in the study.
    pub n_runs: usize,
}

/// Draw `h` into `out`.
pub fn study_heatmap_png(out: &Path, h: &StudyHeatmap<'_>) -> Result<(), FigureError> {
    let StudyHeatmap {
        x_key,
        y_key,
        value,
        xs,
        ys,
        cells,
        share,
        n_runs,
    } = *h;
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
        format!("share of runs {value}")
    } else {
        format!("mean {value}")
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
        .x_desc(x_key)
        .y_desc(y_key)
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
