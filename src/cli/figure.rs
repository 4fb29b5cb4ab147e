//! `emns plot LOG --preset …|--channel … --field …`: a recording's figure as a PNG (the
//! panels and their rendering are the library's, `figure::recording`).

use super::CliError;
use crate::figure::recording::{
    angle_panels, currents_panel, norms_panel, render, run_title, series_of, Panel, Series,
};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// The recording (.mcap), or the parts of a split one (STEM_000.mcap …, or STEM.mcap
    /// for all of them).
    #[arg(required = true, num_args = 1..)]
    log: Vec<PathBuf>,
    /// A ready figure: currents (every coil), angles, paper (angles + current norms with
    /// the limit), allocation (recorded
    /// vs replayed ‖i‖₂, the paper's allocation comparison), scene (the 3D scene at --to, or
    /// the end, as Foxglove's 3D panel is sent it), ilc (the RMS tracking error per
    /// learning-control trial, per agent and plane).
    #[arg(long)]
    preset: Option<String>,
    /// A channel to plot (repeatable; pairs with --field).
    #[arg(long)]
    channel: Vec<String>,
    /// A numeric field of the channel's messages, dotted for nesting (e.g.
    /// measured_rad.phi, currents_a.3); repeatable.
    #[arg(long)]
    field: Vec<String>,
    /// Strategy to compare with for `--preset allocation`.
    #[arg(long, default_value = "two_step")]
    allocation: String,
    /// Controller calibration for `--preset allocation` (default: the recorded one).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    window: super::window::WindowArgs,
}

pub fn run(a: PlotArgs) -> Result<(), CliError> {
    let log = a.window.open(&a.log)?;
    if a.preset.as_deref() == Some("scene") {
        // the 3D scene at the window's end (--to), as the scene channels describe it
        let t = crate::figure::scene::render(&log, &a.out, &run_title(&log, "Scene"))
            .map_err(|e| CliError::input(e.to_string()))?;
        println!("{}: the scene at t = {t:.2} s", a.out.display());
        return Ok(());
    }
    if a.preset.as_deref() == Some("ilc") {
        // the learning curve: RMS tracking error per trial (the run log's trial lines)
        let n = crate::figure::trials::render(&log, &a.out, &run_title(&log, "Learning control"))
            .map_err(|e| CliError::input(e.to_string()))?;
        println!("{}: {n} trials", a.out.display());
        return Ok(());
    }
    let (title, panels) = match (a.preset.as_deref(), a.channel.is_empty()) {
        (Some(_), false) => {
            return Err(CliError::input(
                "give either --preset or --channel/--field, not both",
            ))
        }
        (Some("currents"), true) => (
            run_title(&log, "Coil currents"),
            vec![currents_panel(&log)?],
        ),
        (Some("angles"), true) => (
            run_title(&log, "Angles"),
            vec![
                angle_panels(&log, &[("phi", "φ"), ("theta", "θ")], "pendulum angle (°)")?,
                angle_panels(&log, &[("alpha", "α"), ("beta", "β")], "actuator angle (°)")?,
            ],
        ),
        (Some("paper"), true) => (
            run_title(&log, "Balancing"),
            vec![
                angle_panels(&log, &[("phi", "φ"), ("theta", "θ")], "pendulum angle (°)")?,
                angle_panels(&log, &[("alpha", "α"), ("beta", "β")], "actuator angle (°)")?,
                norms_panel(&log)?,
            ],
        ),
        (Some("allocation"), true) => {
            use crate::record::decimate::Decimator;
            let (mut base_pts, mut rep_pts) = (Decimator::default(), Decimator::default());
            let run = crate::record::replay::stream_replay(
                &log,
                a.calibration.as_deref(),
                std::slice::from_ref(&a.allocation),
                |r| {
                    base_pts.push(r.tick.t_s, r.base_norm2_a);
                    rep_pts.push(r.tick.t_s, r.norm2_a[0]);
                    Ok(())
                },
            )
            .map_err(CliError::input)?;
            let mut series = vec![Series {
                label: format!(
                    "{} (recorded), RMS {:.3} A",
                    run.base.0,
                    run.base.1.rms_norm2_a()
                ),
                pts: base_pts.points(),
                dashed: false,
                colour: 0,
            }];
            for (name, st) in &run.reps {
                series.push(Series {
                    label: format!("{name} (replayed), RMS {:.3} A", st.rms_norm2_a()),
                    pts: std::mem::take(&mut rep_pts).points(),
                    dashed: false,
                    colour: 1,
                });
            }
            (
                run_title(&log, "Allocation comparison"),
                vec![Panel {
                    y_desc: "‖i‖₂ (A)".into(),
                    series,
                }],
            )
        }
        (Some(p), true) => {
            return Err(CliError::input(format!(
                "--preset {p}: use currents, angles, paper, allocation, scene or ilc"
            )))
        }
        (None, true) => return Err(CliError::input(
            "give --preset currents|angles|paper|allocation|scene|ilc, or --channel C --field F",
        )),
        (None, false) => {
            if a.field.is_empty() {
                return Err(CliError::input(
                    "--channel needs at least one --field (e.g. --field measured_rad.phi)",
                ));
            }
            let pairs: Vec<(String, String)> = if a.channel.len() == 1 {
                a.field
                    .iter()
                    .map(|f| (a.channel[0].clone(), f.clone()))
                    .collect()
            } else if a.channel.len() == a.field.len() {
                a.channel
                    .iter()
                    .cloned()
                    .zip(a.field.iter().cloned())
                    .collect()
            } else {
                return Err(CliError::input(format!(
                    "{} channels and {} fields: give one channel with any number of fields, or one field per channel",
                    a.channel.len(),
                    a.field.len()
                )));
            };
            let mut series = Vec::new();
            for (i, (c, f)) in pairs.iter().enumerate() {
                series.push(series_of(&log, c, f, 1.0, format!("{c} {f}"), i)?);
            }
            (
                run_title(&log, "Recording"),
                vec![Panel {
                    y_desc: "value (SI units)".into(),
                    series,
                }],
            )
        }
    };
    // the figure needs a time axis: samples at two different times at least
    let (t0, t1) = panels
        .iter()
        .flat_map(|p| &p.series)
        .flat_map(|s| &s.pts)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (t, _)| {
            (lo.min(*t), hi.max(*t))
        });
    if !t0.is_finite() || t1 <= t0 {
        return Err(CliError::input(format!(
            "{}: the plotted channels hold no samples at two different times (check `emns inspect {}`)",
            log.name(),
            log.name()
        )));
    }
    render(&a.out, &title, &panels)?;
    println!("{}", a.out.display());
    Ok(())
}
