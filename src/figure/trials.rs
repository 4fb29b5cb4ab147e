//! Learning control's trials in a recording and as a figure (`emns plot LOG --preset ilc`):
//! every trial `agent.trial()` returns is a run-log event of the form
//! [`crate::control::ilc::trial_line`] writes and [`parse_trial_line`] reads (one definition
//! for both sides, below both); the figure is the RMS
//! tracking error of α and β per trial, per agent, on a log scale — the learning curve.

use super::draw::{err, register_font};
use super::FigureError;
use crate::control::ilc::{parse_trial_line, TrialPoint, PREFIX};
use crate::record::reader::Log;
use plotters::prelude::*;
use std::path::Path;

/// Every trial recorded in `log`, in order (a trial read twice counts once).
pub fn trials(log: &Log) -> Result<Vec<TrialPoint>, FigureError> {
    let events = crate::record::events::events_of(log)
        .map_err(|e| FigureError::input(format!("{}: {e}", log.path.display())))?;
    let mut out: Vec<TrialPoint> = Vec::new();
    for p in events.iter().filter_map(|e| parse_trial_line(&e.text)) {
        let again = out
            .iter()
            .rev()
            .find(|q| q.agent == p.agent)
            .is_some_and(|q| q.version == p.version);
        if !again {
            out.push(p);
        }
    }
    Ok(out)
}

/// The learning curve of `log` as a PNG at `out`; returns how many trials it shows.
pub fn render(log: &Log, out: &Path, title: &str) -> Result<usize, FigureError> {
    let pts = trials(log)?;
    if pts.is_empty() {
        return Err(FigureError::input(format!(
            "{}: the recording has no learning-control trials (`{PREFIX}` log lines: run an experiment that imports emns/ilc)",
            log.path.display()
        )));
    }
    register_font();
    let mut agents: Vec<String> = Vec::new();
    for p in &pts {
        if !agents.contains(&p.agent) {
            agents.push(p.agent.clone());
        }
    }
    let deg = |r: f64| r.to_degrees();
    let ys: Vec<f64> = pts
        .iter()
        .flat_map(|p| p.rms_rad.map(deg))
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    // the goal line: 5× below the smallest first-trial error
    let firsts: Vec<f64> = agents
        .iter()
        .filter_map(|a| pts.iter().find(|p| &p.agent == a))
        .flat_map(|p| p.rms_rad.map(deg))
        .collect();
    let goal = firsts.iter().cloned().fold(f64::INFINITY, f64::min) / 5.0;
    let lo = ys.iter().cloned().fold(goal, f64::min) / 1.5;
    let hi = ys.iter().cloned().fold(0.0, f64::max) * 1.5;
    // per agent, its trials in order: 0 = the first (no feed-forward learned yet)
    let index = |p: &TrialPoint| -> Vec<(f64, [f64; 2])> {
        pts.iter()
            .filter(|q| q.agent == p.agent)
            .enumerate()
            .map(|(i, q)| (i as f64, q.rms_rad))
            .collect()
    };
    let last = pts
        .iter()
        .map(|p| index(p).len())
        .max()
        .unwrap_or(1)
        .saturating_sub(1) as f64;
    let root = BitMapBackend::new(out, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.3..(last + 0.3), (lo..hi).log_scale())
        .map_err(err(out))?;
    chart
        .configure_mesh()
        .x_desc("trial (its feed-forward learned from the trials before; 0: none)")
        .y_desc("RMS tracking error (°)")
        .x_labels(last as usize + 1)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_labels(12)
        .y_label_formatter(&|y| format!("{y:.3}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err(out))?;
    for (i, a) in agents.iter().enumerate() {
        for (plane, name, dashed) in [(0, "α", false), (1, "β", true)] {
            let colour = Palette99::pick(i).to_rgba();
            let first = pts
                .iter()
                .find(|p| &p.agent == a)
                .map(index)
                .unwrap_or_default();
            let series: Vec<(f64, f64)> = first.iter().map(|(i, r)| (*i, deg(r[plane]))).collect();
            let style = colour.stroke_width(if dashed { 1 } else { 2 });
            chart
                .draw_series(LineSeries::new(series.clone(), style))
                .map_err(err(out))?
                .label(format!("{a}: {name}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart
                .draw_series(
                    series
                        .iter()
                        .map(|(x, y)| Circle::new((*x, *y), 3, colour.filled())),
                )
                .map_err(err(out))?;
        }
    }
    if goal.is_finite() && goal > 0.0 {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(-0.3, goal), (last + 0.3, goal)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(err(out))?
            .label("5× below the first trial")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err(out))?;
    root.present().map_err(err(out))?;
    Ok(pts.len())
}
