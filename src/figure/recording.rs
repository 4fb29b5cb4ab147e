//! Figures of a recording (`emns plot`, the reproduction report): panels of series read
//! from a recording by field path, drawn like a paper would print them — time axis in
//! seconds, quantities with units, a legend, the coil current limit drawn — with the
//! embedded font (no system font at run time).

use super::draw::{err, register_font};
use super::FigureError;
use crate::record::reader::{field, numbers, Log};
use crate::record::schema as sch;
use plotters::prelude::*;
use std::path::Path;

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One line.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (t, y) points.
    pub pts: Vec<(f64, f64)>,
    /// Drawn dashed.
    pub dashed: bool,
    /// Colour (palette index).
    pub colour: usize,
}

/// One panel of a figure.
pub struct Panel {
    /// Y axis label with unit.
    pub y_desc: String,
    /// Lines.
    pub series: Vec<Series>,
}

/// Min/max decimation to `columns` buckets over [t0, t1]: each bucket keeps its extreme
/// points in time order, so the drawn envelope is exact at the figure's resolution (and
/// the rasteriser is not asked to draw thousands of sub-pixel segments).
pub fn decimate(pts: &[(f64, f64)], t0: f64, t1: f64, columns: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 2 * columns {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(2 * columns + 2);
    let w = (t1 - t0) / columns as f64;
    let mut i = 0;
    while i < pts.len() {
        let b = ((pts[i].0 - t0) / w).floor();
        let (mut lo, mut hi) = (pts[i], pts[i]);
        let mut j = i + 1;
        while j < pts.len() && ((pts[j].0 - t0) / w).floor() == b {
            if pts[j].1 < lo.1 {
                lo = pts[j];
            }
            if pts[j].1 > hi.1 {
                hi = pts[j];
            }
            j += 1;
        }
        if lo.0 <= hi.0 {
            out.push(lo);
            if hi != lo {
                out.push(hi);
            }
        } else {
            out.push(hi);
            out.push(lo);
        }
        i = j;
    }
    out
}

/// Draw stacked panels sharing the time axis.
pub fn render(out: &Path, title: &str, panels: &[Panel]) -> Result<(), FigureError> {
    register_font();
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in panels.iter().flat_map(|p| &p.series) {
        for (t, _) in &s.pts {
            t0 = t0.min(*t);
            t1 = t1.max(*t);
        }
    }
    if !t0.is_finite() || t1 <= t0 {
        return Err(FigureError::input(format!(
            "{}: nothing to plot (no samples)",
            out.display()
        )));
    }
    let h = 90 + 300 * panels.len() as u32;
    let root = BitMapBackend::new(out, (1100, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err(out))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (i, (p, area)) in panels.iter().zip(areas.iter()).enumerate() {
        let ys: Vec<f64> = p
            .series
            .iter()
            .flat_map(|s| s.pts.iter().map(|(_, y)| *y))
            .filter(|y| y.is_finite())
            .collect();
        let lo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (-1.0, 1.0)
        };
        let pad = 0.06 * (hi - lo);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(if i + 1 == panels.len() { 46 } else { 30 })
            .y_label_area_size(78)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(err(out))?;
        // tick labels with as many decimals as the tick spacing needs, and no "-0.0"
        let decimals = (-((hi - lo) / 8.0).log10().floor()).clamp(0.0, 6.0) as usize;
        let fmt_y = move |v: &f64| {
            let v = if v.abs() < 1e-12 { 0.0 } else { *v };
            format!("{v:.decimals$}")
        };
        // 14 x labels: a short run (1.5 s) needs decimals, or its ticks read "0 0 0 1 1"
        let x_decimals = (-((t1 - t0) / 14.0).log10().floor()).clamp(0.0, 6.0) as usize;
        let fmt_x = move |v: &f64| {
            let v = if v.abs() < 1e-12 { 0.0 } else { *v };
            format!("{v:.x_decimals$}")
        };
        let mut mesh = chart.configure_mesh();
        mesh.y_label_formatter(&fmt_y)
            .x_label_formatter(&fmt_x)
            .y_desc(p.y_desc.as_str())
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .x_labels(14)
            .y_labels(8)
            .light_line_style(RGBColor(246, 246, 246))
            .bold_line_style(RGBColor(220, 220, 220));
        if i + 1 == panels.len() {
            mesh.x_desc("time (s)");
        }
        mesh.draw().map_err(err(out))?;
        for s in &p.series {
            let c = PALETTE[s.colour % PALETTE.len()];
            // dense traces are drawn 1 px wide: plotters draws wider lines as mitred
            // polygons, which spike at the zig-zag of a noisy 200 Hz signal
            let w = if s.pts.len() > 400 { 1 } else { 2 };
            let finite: Vec<(f64, f64)> = s
                .pts
                .iter()
                .cloned()
                .filter(|(_, y)| y.is_finite())
                .collect();
            let pts = decimate(&finite, t0, t1, 900);
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                    .map_err(err(out))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 10, y)], c.stroke_width(2))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(w)))
                    .map_err(err(out))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err(out))?;
    }
    root.present().map_err(err(out))?;
    Ok(())
}

/// One numeric field of a channel over time, streamed and decimated
/// ([`Decimator`](crate::record::decimate::Decimator)).
pub fn series_of(
    log: &Log,
    topic: &str,
    path: &str,
    scale: f64,
    label: String,
    colour: usize,
) -> Result<Series, FigureError> {
    let mut v = series_many(log, topic, &[(path.to_string(), label, colour)], scale)?;
    v.pop()
        .ok_or_else(|| FigureError::input(format!("{}: no series", log.path.display())))
}

/// Several numeric fields (path, label, colour) of one channel over time, in one streamed
/// pass, each decimated.
pub fn series_many(
    log: &Log,
    topic: &str,
    fields: &[(String, String, usize)],
    scale: f64,
) -> Result<Vec<Series>, FigureError> {
    let mut ds = vec![crate::record::decimate::Decimator::default(); fields.len()];
    let mut missing: Option<String> = None;
    let r = log.scan(&[topic.to_string()], |_, m| {
        let t = field(&m, "t_s")
            .or_else(|| Some(field(&m, "timestamp.sec")? + 1e-9 * field(&m, "timestamp.nsec")?))
            .unwrap_or(f64::NAN);
        for ((path, _, _), d) in fields.iter().zip(ds.iter_mut()) {
            let Some(y) = field(&m, path) else {
                let keys = m
                    .as_object()
                    .map(|o| o.keys().cloned().collect::<Vec<_>>().join(", "))
                    .unwrap_or_default();
                missing = Some(format!(
                    "{}: channel {topic} has no numeric field `{path}` — its fields: {keys} (nest with dots, index arrays with numbers: currents_a.0)",
                    log.path.display()
                ));
                return Err(log.content_error("stop"));
            };
            d.push(t, y * scale);
        }
        Ok(())
    });
    if let Some(m) = missing {
        return Err(FigureError::input(m));
    }
    r.map_err(|e| FigureError::input(e.to_string()))?;
    Ok(fields
        .iter()
        .zip(ds)
        .map(|((_, label, colour), d)| Series {
            label: label.clone(),
            pts: d.points(),
            dashed: false,
            colour: *colour,
        })
        .collect())
}

pub fn limits(log: &Log, t: (f64, f64)) -> Vec<Series> {
    let lim: Vec<f64> = log
        .meta("emns.run")
        .and_then(|m| m.get("max_current_a"))
        .and_then(|s| serde_json::from_str(s).ok())
        .unwrap_or_default();
    let Some(l) = lim.iter().cloned().reduce(f64::max) else {
        return Vec::new();
    };
    let same = lim.iter().all(|v| (v - l).abs() < 1e-12);
    let label = if same {
        format!("±{l} A coil limit")
    } else {
        format!("±{l} A largest coil limit")
    };
    vec![
        Series {
            label,
            pts: vec![(t.0, l), (t.1, l)],
            dashed: true,
            colour: 3,
        },
        Series {
            label: String::new(),
            pts: vec![(t.0, -l), (t.1, -l)],
            dashed: true,
            colour: 3,
        },
    ]
}

/// Every coil's commanded current (`/coils/command`) over time, with the limit when it is
/// in range.
pub fn currents_panel(log: &Log) -> Result<Panel, FigureError> {
    let n = log
        .meta("emns.run")
        .and_then(|m| m.get("coils"))
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(0);
    let fields: Vec<(String, String, usize)> = (0..n)
        .map(|c| {
            (
                format!("currents_a.{c}"),
                format!("coil {c}"),
                if c >= 3 { c + 1 } else { c },
            )
        })
        .collect();
    let mut series = series_many(log, sch::COILS_COMMAND, &fields, 1.0)?;
    let span = log.time_span_s();
    let max_abs = series
        .iter()
        .flat_map(|s| s.pts.iter().map(|(_, y)| y.abs()))
        .fold(0.0, f64::max);
    // draw the limit when the currents come within a factor 4 of it (else it flattens
    // every curve to a line)
    let lim = limits(log, span);
    if lim.first().is_some_and(|l| max_abs > 0.25 * l.pts[0].1) {
        series.extend(lim);
    } else if let Some(l) = lim.first() {
        series.push(Series {
            label: format!("(coil limit ±{} A, off scale)", l.pts[0].1),
            pts: Vec::new(),
            dashed: true,
            colour: 3,
        });
    }
    Ok(Panel {
        y_desc: "commanded coil current (A)".into(),
        series,
    })
}

/// ‖i‖∞ and ‖i‖₂ of the command over time, with the limit when it is in range.
pub fn norms_panel(log: &Log) -> Result<Panel, FigureError> {
    let (mut inf, mut two) = (
        crate::record::decimate::Decimator::default(),
        crate::record::decimate::Decimator::default(),
    );
    log.scan(&[sch::COILS_COMMAND.to_string()], |_, m| {
        let t = field(&m, "t_s").unwrap_or(f64::NAN);
        let v = numbers(&m, "currents_a").unwrap_or_default();
        inf.push(t, v.iter().fold(0.0, |a: f64, b| a.max(b.abs())));
        two.push(t, v.iter().map(|x| x * x).sum::<f64>().sqrt());
        Ok(())
    })
    .map_err(|e| FigureError::input(e.to_string()))?;
    let (inf, two) = (inf.points(), two.points());
    let max = two.iter().fold(0.0, |a: f64, (_, b)| a.max(*b));
    let mut series = vec![
        Series {
            label: "largest coil |i|∞".into(),
            pts: inf,
            dashed: false,
            colour: 0,
        },
        Series {
            label: "‖i‖₂".into(),
            pts: two,
            dashed: false,
            colour: 1,
        },
    ];
    let lim = limits(log, log.time_span_s());
    match lim.first() {
        Some(l) if max > 0.25 * l.pts[0].1 => series.push(Series {
            label: l.label.clone(),
            pts: l.pts.clone(),
            dashed: true,
            colour: 3,
        }),
        Some(l) => series.push(Series {
            label: format!("(coil limit {} A, off scale)", l.pts[0].1),
            pts: Vec::new(),
            dashed: true,
            colour: 3,
        }),
        None => {}
    }
    Ok(Panel {
        y_desc: "commanded current (A)".into(),
        series,
    })
}

/// Run time at which the run's stop began (the ramp-down), if it stopped.
pub fn stop_time(log: &Log) -> Option<f64> {
    let mut at = None;
    let _ = log.scan(&[sch::SAFETY.to_string()], |_, m| {
        if at.is_none() {
            let ev = m.get("event").and_then(|e| e.as_str()).unwrap_or("");
            if ev.contains("stopping (") || ev.contains("second stop request") {
                at = field(&m, "t_s");
            }
        }
        Ok(())
    });
    at
}

/// Angles while the loop controls: after the stop the coils ramp to zero and the pendulums
/// fall, which would set the scale of the whole figure.
pub fn angle_panels(log: &Log, which: &[(&str, &str)], y_desc: &str) -> Result<Panel, FigureError> {
    let until = stop_time(log).unwrap_or(f64::INFINITY);
    let mut series = Vec::new();
    let names = log.agent_names();
    for (k, n) in names.iter().enumerate() {
        for (j, (key, sym)) in which.iter().enumerate() {
            let mut s = series_of(
                log,
                &sch::agent_state(n),
                &format!("measured_rad.{key}"),
                180.0 / std::f64::consts::PI,
                if names.len() > 1 {
                    format!("{n} {sym}")
                } else {
                    sym.to_string()
                },
                k * which.len() + j,
            )?;
            s.dashed = k % 2 == 1;
            s.pts.retain(|(t, _)| *t <= until);
            series.push(s);
        }
    }
    Ok(Panel {
        y_desc: y_desc.into(),
        series,
    })
}

pub fn run_title(log: &Log, what: &str) -> String {
    let script = log
        .meta("emns.script")
        .and_then(|m| m.get("path"))
        .and_then(|p| {
            Path::new(p)
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
        });
    let setup = log
        .meta("emns.run")
        .and_then(|m| m.get("setup"))
        .cloned()
        .unwrap_or_default();
    let until = stop_time(log)
        .map(|t| format!(" (stop at {t:.2} s)"))
        .unwrap_or_default();
    match script {
        Some(s) => format!("{what} — {s} on {setup}{until}"),
        None => format!("{what} — {setup}{until}"),
    }
}
