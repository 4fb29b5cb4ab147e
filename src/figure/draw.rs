//! PNG drawing primitives (plotters, bitmap backend, embedded DejaVu Sans so no system
//! font is needed at run time): the workspace maps' heatmap and line plots, the font and
//! the rendering error every figure shares.

use super::FigureError;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

pub fn register_font() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

pub fn err<E: std::fmt::Display>(out: &Path) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError::input(format!("{}: cannot render the PNG: {e}", out.display()))
}

/// Colour of a feasible margin in [0, max]: light yellow → dark red (like the paper's maps).
fn colour(v: f64, max: f64) -> RGBColor {
    let s = (v / max).clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * s) as u8;
    RGBColor(lerp(255.0, 130.0), lerp(240.0, 0.0), lerp(170.0, 30.0))
}

/// Heatmap of the slice of a grid: the middle plane of the thinnest axis.
pub fn heatmap_png(
    out: &Path,
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    fm: &[f64],
    second: Option<[f64; 3]>,
    coils: &[[f64; 3]],
    title: &str,
) -> Result<(), FigureError> {
    register_font();
    let dims = [xs.len(), ys.len(), zs.len()];
    // slice axis: the one with the fewest points
    let slice_axis = (0..3).min_by_key(|&k| dims[k]).unwrap_or(2);
    let (u_axis, v_axis) = match slice_axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let axes = [xs, ys, zs];
    let mid = dims[slice_axis] / 2;
    let names = ["x", "y", "z"];
    let index = |i: [usize; 3]| i[0] + dims[0] * (i[1] + dims[1] * i[2]);
    let (us, vs) = (axes[u_axis], axes[v_axis]);
    let du = if us.len() > 1 { us[1] - us[0] } else { 1e-3 };
    let dv = if vs.len() > 1 { vs[1] - vs[0] } else { 1e-3 };
    let max = fm
        .iter()
        .cloned()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-9);
    let root = BitMapBackend::new(out, (900, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let (main, bar) = root.split_horizontally(780);
    let cm = |v: f64| v * 100.0;
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(
            cm(us[0] - du / 2.0)..cm(us[us.len() - 1] + du / 2.0),
            cm(vs[0] - dv / 2.0)..cm(vs[vs.len() - 1] + dv / 2.0),
        )
        .map_err(err(out))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} (cm)", names[u_axis]))
        .y_desc(format!("{} (cm)", names[v_axis]))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err(out))?;
    let mut cells = Vec::with_capacity(us.len() * vs.len());
    for (iu, &u) in us.iter().enumerate() {
        for (iv, &v) in vs.iter().enumerate() {
            let mut i = [0usize; 3];
            i[slice_axis] = mid;
            i[u_axis] = iu;
            i[v_axis] = iv;
            let m = fm[index(i)];
            let c = if m.is_finite() && m >= 0.0 {
                colour(m, max)
            } else {
                RGBColor(190, 190, 190)
            };
            cells.push(Rectangle::new(
                [
                    (cm(u - du / 2.0), cm(v - dv / 2.0)),
                    (cm(u + du / 2.0), cm(v + dv / 2.0)),
                ],
                c.filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(err(out))?;
    // coils: their source centroids, where they fall inside the plotted range
    let (ulo, uhi) = (us[0] - du / 2.0, us[us.len() - 1] + du / 2.0);
    let (vlo, vhi) = (vs[0] - dv / 2.0, vs[vs.len() - 1] + dv / 2.0);
    let inside: Vec<(usize, (f64, f64))> = coils
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            c[u_axis] >= ulo && c[u_axis] <= uhi && c[v_axis] >= vlo && c[v_axis] <= vhi
        })
        .map(|(k, c)| (k, (cm(c[u_axis]), cm(c[v_axis]))))
        .collect();
    if !inside.is_empty() {
        chart
            .draw_series(inside.iter().map(|(k, p)| {
                EmptyElement::at(*p)
                    + TriangleMarker::new((0, 0), 8, BLACK.filled())
                    + Text::new(format!("coil {k}"), (8, -4), ("sans-serif", 13))
            }))
            .map_err(err(out))?;
    }
    if let Some(p) = second {
        chart
            .draw_series(std::iter::once(Circle::new(
                (cm(p[u_axis]), cm(p[v_axis])),
                7,
                BLUE.filled(),
            )))
            .map_err(err(out))?
            .label("agent 2 (fixed)")
            .legend(|(x, y)| Circle::new((x, y), 5, BLUE.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err(out))?;
    }
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..max)
        .map_err(err(out))?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("FM (A)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err(out))?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = max * k as f64 / steps as f64;
        let b = max * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour((a + b) / 2.0, max).filled())
    }))
    .map_err(err(out))?;
    root.draw(&Text::new(
        format!(
            "grey: infeasible · slice {} = {:.1} cm",
            names[slice_axis],
            cm(axes[slice_axis][mid])
        ),
        (20, 735),
        ("sans-serif", 14),
    ))
    .map_err(err(out))?;
    root.present().map_err(err(out))?;
    Ok(())
}

/// FM along a line against the distance from its start.
pub fn line_png(
    out: &Path,
    points: &[[f64; 3]],
    fm: &[f64],
    title: &str,
) -> Result<(), FigureError> {
    register_font();
    let p0 = points[0];
    let dist: Vec<f64> = points
        .iter()
        .map(|p| {
            ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt()
                * 100.0
        })
        .collect();
    let finite: Vec<f64> = fm.iter().cloned().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().cloned().fold(0.0, f64::min);
    let hi = finite.iter().cloned().fold(0.0, f64::max);
    let pad = 0.05 * (hi - lo).max(1.0);
    let root = BitMapBackend::new(out, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..dist[dist.len() - 1].max(1e-6), (lo - pad)..(hi + pad))
        .map_err(err(out))?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "distance along the line from ({:.1}, {:.1}, {:.1}) cm",
            100.0 * p0[0],
            100.0 * p0[1],
            100.0 * p0[2]
        ))
        .y_desc("feasibility margin FM (A)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err(out))?;
    chart
        .draw_series(LineSeries::new(
            dist.iter()
                .zip(fm)
                .filter(|(_, v)| v.is_finite())
                .map(|(d, v)| (*d, *v)),
            RED.stroke_width(2),
        ))
        .map_err(err(out))?
        .label("FM")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            vec![(0.0, 0.0), (dist[dist.len() - 1], 0.0)],
            BLACK.stroke_width(1),
        ))
        .map_err(err(out))?
        .label("FM = 0 (current limit reached)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err(out))?;
    root.present().map_err(err(out))?;
    Ok(())
}
