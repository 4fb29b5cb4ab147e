//! `emns workspace`: feasibility-margin maps along a line or over a grid, as CSV
//! (`px,py,pz,fm_a`) or as a PNG like the paper's workspace figures.

use super::parse::{emit, floats, system_with};
use super::plot;
use super::CliError;
use crate::allocation::feasibility::{margin_map, MarginKind};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct WorkspaceArgs {
    /// MSRL MPEM calibration YAML.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Shipped system name (octomag, navion) or system TOML path.
    #[arg(long)]
    system: Option<String>,
    /// torque (FM_τ) or field (FM_b).
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: String,
    /// x0,y0,z0:x1,y1,z1:N — N points from p0 to p1 inclusive (m).
    #[arg(long, allow_hyphen_values = true)]
    line: Option<String>,
    /// xmin,xmax,ymin,ymax,zmin,zmax (m) with --step.
    #[arg(long, allow_hyphen_values = true)]
    grid: Option<String>,
    /// Grid step (m).
    #[arg(long)]
    step: Option<f64>,
    /// Dipole moment |m| (A·m²).
    #[arg(long, default_value_t = 1.8)]
    moment: f64,
    /// Pivot → magnet distance ℓ_m (m).
    #[arg(long, default_value_t = 0.033)]
    lever: f64,
    /// Torque bound τ̄ (N·m).
    #[arg(long, default_value_t = 0.01)]
    tau_max: f64,
    /// Field magnitude |b| for field alignment (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Current limit ī (A); default: the system's operating limits.
    #[arg(long)]
    i_max: Option<f64>,
    /// Fix a second agent at x,y,z (m) (two-agent margins).
    #[arg(long, allow_hyphen_values = true)]
    second_agent: Option<String>,
    /// csv or png.
    #[arg(long, default_value = "csv", value_parser = ["csv", "png"])]
    format: String,
    /// Output file (required for png).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn grid_axis(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|k| lo + step * k as f64).collect()
}

pub fn run(a: WorkspaceArgs) -> Result<(), CliError> {
    // limits: --i-max, else the system's
    let (model, limits, desc) = match (a.i_max, &a.calibration, &a.system) {
        (Some(i), Some(c), None) => {
            let m = crate::magnetics::yaml::load_mpem_yaml(c)?;
            let n = m.n_coils();
            (m, vec![i; n], format!("calibration {}", c.display()))
        }
        _ => {
            let s = system_with(&a.calibration, &a.system)?;
            let n = s.coils.len();
            let lim = a
                .i_max
                .map(|i| vec![i; n])
                .unwrap_or_else(|| s.max_currents_a());
            let d = s.field_description();
            (s.field, lim, d)
        }
    };
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(CliError::input("--i-max: must be a positive current in A"));
    }
    for (flag, v) in [
        ("--moment", a.moment),
        ("--tau-max", a.tau_max),
        ("--field-t", a.field_t),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::input(format!(
                "{flag} {v}: must be a positive finite number"
            )));
        }
    }
    if !(a.lever.is_finite() && a.lever >= 0.0) {
        return Err(CliError::input(format!(
            "--lever {}: must be a non-negative length in m",
            a.lever
        )));
    }
    let kind = match a.paradigm.as_str() {
        "torque" => MarginKind::Torque {
            moment_am2: a.moment,
            lever_m: a.lever,
            tau_max_nm: a.tau_max,
        },
        _ => MarginKind::Field { field_t: a.field_t },
    };
    let second = match &a.second_agent {
        Some(s) => {
            let v = floats(s, 3, "--second-agent")?;
            Some([v[0], v[1], v[2]])
        }
        None => None,
    };
    let (points, shape): (Vec<[f64; 3]>, Shape) = match (&a.line, &a.grid) {
        (Some(l), None) => {
            let parts: Vec<&str> = l.split(':').collect();
            if parts.len() != 3 {
                return Err(CliError::input(format!("--line {l:?}: expected x0,y0,z0:x1,y1,z1:N")));
            }
            let p0 = floats(parts[0], 3, "--line start")?;
            let p1 = floats(parts[1], 3, "--line end")?;
            let n: usize = parts[2].trim().parse().ok().filter(|&n| n >= 2).ok_or_else(|| CliError::input(format!("--line: N = {:?} must be an integer ≥ 2", parts[2])))?;
            let pts = (0..n)
                .map(|k| {
                    let s = k as f64 / (n - 1) as f64;
                    [p0[0] + s * (p1[0] - p0[0]), p0[1] + s * (p1[1] - p0[1]), p0[2] + s * (p1[2] - p0[2])]
                })
                .collect();
            (pts, Shape::Line)
        }
        (None, Some(g)) => {
            let v = floats(g, 6, "--grid")?;
            let step = a.step.filter(|s| s.is_finite() && *s > 0.0).ok_or_else(|| CliError::input("--grid needs --step S (m, > 0)"))?;
            for k in 0..3 {
                if v[2 * k] > v[2 * k + 1] {
                    return Err(CliError::input(format!("--grid: axis {k} min {} > max {}", v[2 * k], v[2 * k + 1])));
                }
            }
            let (xs, ys, zs) = (grid_axis(v[0], v[1], step), grid_axis(v[2], v[3], step), grid_axis(v[4], v[5], step));
            let total = xs.len() * ys.len() * zs.len();
            if total > 200_000_000 {
                return Err(CliError::input(format!("--grid: {total} points is too many — use a larger --step")));
            }
            let mut pts = Vec::with_capacity(total);
            for &z in &zs {
                for &y in &ys {
                    for &x in &xs {
                        pts.push([x, y, z]);
                    }
                }
            }
            (pts, Shape::Grid(xs, ys, zs))
        }
        _ => return Err(CliError::input("emns workspace needs exactly one of --line x0,y0,z0:x1,y1,z1:N and --grid xmin,xmax,ymin,ymax,zmin,zmax --step S")),
    };
    let pb = ProgressBar::new(points.len() as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} FM {pos}/{len} points [{elapsed_precise}] {per_sec}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let fm = margin_map(&model, kind, &limits, second, &points, &|d| pb.inc(d));
    pb.finish_and_clear();
    match a.format.as_str() {
        "png" => {
            let out = a
                .out
                .as_ref()
                .ok_or_else(|| CliError::input("--format png needs --out FILE.png"))?;
            let title = format!(
                "{} · {} · ī = {:.0} A{}",
                match kind {
                    MarginKind::Torque { tau_max_nm, .. } =>
                        format!("FM_τ torque, τ_max = {:.0} mN·m", 1e3 * tau_max_nm),
                    MarginKind::Field { field_t } =>
                        format!("FM_b field alignment, |b| = {:.0} mT", 1e3 * field_t),
                },
                desc.rsplit('/').next().unwrap_or(&desc),
                limits.iter().cloned().fold(0.0, f64::max),
                if second.is_some() {
                    " · agent 2 fixed"
                } else {
                    ""
                }
            );
            match shape {
                Shape::Line => plot::line_png(out, &points, &fm, &title),
                Shape::Grid(xs, ys, zs) => plot::heatmap_png(
                    out,
                    &xs,
                    &ys,
                    &zs,
                    &fm,
                    second,
                    &coil_centroids(&model),
                    &title,
                ),
            }
        }
        _ => {
            let mut s = String::with_capacity(points.len() * 48);
            s.push_str("px,py,pz,fm_a\n");
            for (p, v) in points.iter().zip(&fm) {
                let _ = writeln!(s, "{},{},{},{}", p[0], p[1], p[2], v);
            }
            emit(&a.out, &s)
        }
    }
}

/// Each coil's position for plotting: the |b₁|-weighted centroid of its sources within
/// 1 m of the origin (calibrations fit far-away sources for background fields).
fn coil_centroids(model: &crate::magnetics::FieldModel) -> Vec<[f64; 3]> {
    model
        .coils
        .iter()
        .map(|c| {
            let mut acc = [0.0; 3];
            let mut w = 0.0;
            for s in &c.sources {
                let r = (s.position_m.iter().map(|v| v * v).sum::<f64>()).sqrt();
                let wk = s.coefficients.first().map(|v| v.abs()).unwrap_or(0.0);
                if r < 1.0 && wk > 0.0 {
                    for k in 0..3 {
                        acc[k] += wk * s.position_m[k];
                    }
                    w += wk;
                }
            }
            if w > 0.0 {
                [acc[0] / w, acc[1] / w, acc[2] / w]
            } else {
                [f64::NAN; 3]
            }
        })
        .collect()
}

enum Shape {
    Line,
    Grid(Vec<f64>, Vec<f64>, Vec<f64>),
}
