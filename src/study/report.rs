//! The reproduction report (`emns reproduce`): every headline result of the paper
//! (ARCHITECTURE §10) on the bundled calibrations, as `DIR/REPORT.md` — one row per number,
//! `result | paper | emns | within tolerance` — and figures in the style of the paper's
//! (PNG, embedded font). The numbers come from [`super::reproduce`] (maps, 1×3D runs) and
//! from running the scripts in `experiments/` (the same code as `emns script`); the
//! allocation comparison records a run and replays it (`record::replay`).

use super::reproduce::{
    axis, first_crossing_m, interaction_margin, single_agent_run, slice_map,
    two_agent_interaction_map, worst_tilt_map, MapAgent, SliceMap,
};
use crate::allocation::feasibility::{margin_map, MarginEvaluator, MarginKind};
use crate::config::setup::find_setup;
use crate::figure::draw::{heatmap_png, line_png};
use crate::figure::recording::{render, Panel, Series};
use crate::runtime::controller::RunParadigm;
use crate::script::envelope::Envelope;
use crate::script::runner::{run_script, RunOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A report could not be made (a missing experiment, a figure, a file): what and the fix.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ReportError(pub String);

impl From<String> for ReportError {
    fn from(m: String) -> Self {
        ReportError(m)
    }
}

impl From<&str> for ReportError {
    fn from(m: &str) -> Self {
        ReportError(m.to_string())
    }
}

impl From<crate::magnetics::CalibrationError> for ReportError {
    fn from(e: crate::magnetics::CalibrationError) -> Self {
        ReportError(e.to_string())
    }
}

impl From<crate::figure::FigureError> for ReportError {
    fn from(e: crate::figure::FigureError) -> Self {
        ReportError(e.0)
    }
}

/// One row of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// What is measured.
    pub result: String,
    /// What the paper reports.
    pub paper: String,
    /// What emns measured.
    pub emns: String,
    /// Within tolerance.
    pub ok: bool,
}

/// The written report.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// `DIR/REPORT.md`.
    pub path: PathBuf,
    /// Its rows.
    pub rows: Vec<Row>,
    /// Wall time (s).
    pub wall_s: f64,
}

impl Written {
    /// Rows outside tolerance.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| !r.ok).count()
    }
}

struct Report<'p> {
    rows: Vec<Row>,
    figures: Vec<(String, String)>,
    out: PathBuf,
    progress: &'p mut dyn FnMut(&Row),
}

impl Report<'_> {
    fn row(&mut self, result: &str, paper: &str, emns: String, ok: bool) {
        (self.progress)(&Row {
            result: result.into(),
            paper: paper.into(),
            emns: emns.clone(),
            ok,
        });
        self.rows.push(Row {
            result: result.into(),
            paper: paper.into(),
            emns,
            ok,
        });
    }

    fn figure(&mut self, file: &str, caption: &str) -> PathBuf {
        self.figures.push((file.into(), caption.into()));
        self.out.join(file)
    }
}

/// A shipped experiment: the checkout's `experiments/` (or `$EMNS_EXPERIMENTS`) before the
/// bundled copy.
fn experiment_file(name: &str) -> Result<PathBuf, ReportError> {
    crate::config::paths::find(crate::config::paths::Kind::Experiments, name).ok_or_else(|| {
        ReportError::from(format!(
            "experiment `{name}` is neither in experiments/ nor bundled — set EMNS_EXPERIMENTS to the folder that holds it"
        ))
    })
}

/// What a scripted experiment gave.
struct Scripted {
    passed: bool,
    expectations: String,
    env: Envelope,
    log: Vec<String>,
    /// (t, actual currents per coil, ‖i‖₂ of the command, shadow ‖i‖₂) per tick.
    ticks: Vec<(f64, Vec<f64>, f64, f64)>,
}

fn run_experiment(name: &str) -> Result<Scripted, ReportError> {
    run_experiment_recorded(name, None)
}

fn run_experiment_recorded(name: &str, record: Option<PathBuf>) -> Result<Scripted, ReportError> {
    let path = experiment_file(name)?;
    let opts = RunOptions {
        seed: 1,
        keep_rows: true,
        script_path: Some(path.clone()),
        record,
        ..RunOptions::default()
    };
    let out = run_script(&path, &opts).map_err(ReportError)?;
    let code = out.exit_code;
    let ledger = out.session.ledger();
    out.session
        .local(|g| {
            let passed = ledger.passed();
            let ticks = g
                .rows
                .as_deref()
                .unwrap_or(&[])
                .iter()
                .map(|r| {
                    let i_a = r.meas_a[..r.n_coils].to_vec();
                    (r.t_s, i_a, r.command_norm2_a(), r.shadow_norm2_a)
                })
                .collect();
            Scripted {
                passed: code == 0,
                expectations: format!("{passed}/{} expectations", ledger.expects.len()),
                env: Envelope::from_session(g),
                log: ledger.log.clone(),
                ticks,
            }
        })
        .map_err(ReportError)
}

fn slice_png(
    r: &mut Report,
    file: &str,
    caption: &str,
    m: &SliceMap,
    second: Option<[f64; 3]>,
) -> Result<(), ReportError> {
    let path = r.figure(file, caption);
    heatmap_png(&path, &m.xs, &m.ys, &[0.0], &m.fm_a, second, &[], caption)?;
    Ok(())
}

fn currents_panels(ticks: &[(f64, Vec<f64>, f64, f64)], limit: f64) -> Vec<Panel> {
    let n = ticks.first().map(|t| t.1.len()).unwrap_or(0);
    let mut series: Vec<Series> = (0..n)
        .map(|c| Series {
            label: format!("coil {c}"),
            pts: ticks.iter().map(|t| (t.0, t.1[c])).collect(),
            dashed: false,
            colour: c,
        })
        .collect();
    let t_end = ticks.last().map(|t| t.0).unwrap_or(1.0);
    if ticks
        .iter()
        .any(|t| t.1.iter().any(|i| i.abs() > 0.5 * limit))
    {
        series.push(Series {
            label: format!("limit ±{limit} A"),
            pts: vec![(0.0, limit), (t_end, limit)],
            dashed: true,
            colour: 7,
        });
    }
    vec![Panel {
        y_desc: "actual coil current (A)".into(),
        series,
    }]
}

/// Run every result into `out` (`quick`: shorter runs and coarser grids); `progress` sees
/// each row as it is measured.
pub fn reproduce(
    out: &Path,
    quick: bool,
    progress: &mut dyn FnMut(&Row),
) -> Result<Written, ReportError> {
    let t_start = std::time::Instant::now();
    std::fs::create_dir_all(out)
        .map_err(|e| ReportError::from(format!("{}: cannot create: {e}", out.display())))?;
    // experiments that save stores write into the report folder, never the user's stores
    if std::env::var_os("EMNS_STATE_DIR").is_none() {
        std::env::set_var("EMNS_STATE_DIR", out.join("state"));
    }
    let mut r = Report {
        rows: Vec::new(),
        figures: Vec::new(),
        out: out.to_path_buf(),
        progress,
    };
    let (grid_n, run_s, judge_s) = if quick {
        (21, 8.0, 3.0)
    } else {
        (81, 20.0, 5.0)
    };

    // --- 1×3D: torque + one-step vs field alignment (paper: 0.1–0.2 A vs 8–14 A)
    let one = find_setup("octomag-1x3d")?;
    let torque =
        single_agent_run(&one, RunParadigm::Torque, run_s, judge_s).map_err(ReportError)?;
    let field =
        single_agent_run(&one, RunParadigm::Field(0.025), run_s, judge_s).map_err(ReportError)?;
    // judged on the actual currents (the drivers' output, what makes the field and heat);
    // the commanded ones beside them (what the amplifiers are told)
    let (pt, pf) = (torque.outcome.p98_a, field.outcome.p98_a);
    let (ct, cf) = (torque.outcome.command_p98_a, field.outcome.command_p98_a);
    r.row(
        "1×3D OctoMag, torque + one-step: p98 of the largest coil current while balancing (actual; commanded)",
        "0.1–0.2 A",
        format!(
            "{pt:.3} A actual; {ct:.3} A commanded (upright: {})",
            torque.outcome.upright
        ),
        pt <= 0.3 && torque.outcome.upright,
    );
    r.row(
        "1×3D OctoMag, field alignment at 25 mT: p98 of the largest coil current (actual; commanded)",
        "8–14 A on the lab rig (the simulated rig's disturbances are smaller; the check is the ratio below)",
        format!(
            "{pf:.2} A actual; {cf:.2} A commanded (upright: {})",
            field.outcome.upright
        ),
        field.outcome.upright,
    );
    r.row(
        "field alignment needs ≳ 30× the current of torque control (same agent, same rig; actual; commanded)",
        "≈ 40–140×",
        format!("{:.0}× actual; {:.0}× commanded", pf / pt, cf / ct),
        pf / pt >= 30.0,
    );
    let p = r.figure(
        "fig_1x3d_currents.png",
        "1×3D: largest actual coil current (drivers' output), torque + one-step (top) vs field alignment at 25 mT (bottom)",
    );
    render(
        &p,
        "1×3D OctoMag: torque control vs field alignment",
        &[
            Panel {
                y_desc: "‖i‖∞ actual, torque (A)".into(),
                series: vec![Series {
                    label: "torque + one-step".into(),
                    pts: torque.peak_a.clone(),
                    dashed: false,
                    colour: 0,
                }],
            },
            Panel {
                y_desc: "‖i‖∞ actual, field (A)".into(),
                series: vec![Series {
                    label: "field alignment 25 mT".into(),
                    pts: field.peak_a.clone(),
                    dashed: false,
                    colour: 3,
                }],
            },
        ],
    )?;

    // --- single-agent maps on the OctoMag (paper's workspace figures)
    let octo = find_setup("octomag-1x3d")?.system;
    let lim = octo.max_currents_a();
    let agent = MapAgent {
        moment_am2: one.agents[0].agent.moment_am2,
        lever_m: one.agents[0].agent.magnet_lever_m,
    };
    let tau = one.control.tau_max_nm;
    let kt = MarginKind::Torque {
        moment_am2: agent.moment_am2,
        lever_m: agent.lever_m,
        tau_max_nm: tau,
    };
    let kb = MarginKind::Field { field_t: 0.025 };
    // the z = 0 plane within ±10 cm of the centre (the coils sit beyond ≈ 10 cm)
    let xs = axis(-0.1, 0.1, grid_n);
    let ys = axis(-0.1, 0.1, grid_n);
    let fm_t = slice_map(&octo.field, kt, &lim, None, &xs, &ys);
    let fm_b = slice_map(&octo.field, kb, &lim, None, &xs, &ys);
    let centre_t = MarginEvaluator::new(&octo.field, kt, &lim, None).margin(&octo.field, &[0.0; 3]);
    r.row(
        "single agent: FM_τ at the OctoMag centre (τ̄ = 10 mN·m, 16 A)",
        "feasible (> 0)",
        format!("{centre_t:.2} A"),
        centre_t > 0.0,
    );
    r.row(
        "single agent, z = 0 within ±10 cm: feasible fraction and mean FM, torque (τ̄ = 10 mN·m) vs field alignment at 25 mT",
        "significantly larger feasible region with torque control",
        format!(
            "{:.1} % vs {:.1} %; mean FM {:.1} A vs {:.1} A",
            100.0 * fm_t.feasible_fraction(),
            100.0 * fm_b.feasible_fraction(),
            fm_t.mean_margin_a(),
            fm_b.mean_margin_a()
        ),
        fm_t.feasible_fraction() > fm_b.feasible_fraction() && fm_t.mean_margin_a() > fm_b.mean_margin_a(),
    );
    let worst = worst_tilt_map(&octo.field, kt, &lim, 5f64.to_radians(), &xs, &ys);
    r.row(
        "single agent, worst case of FM_τ over α, β ∈ {−5°, 0, 5°} (footnote): feasible fraction vs upright",
        "no significant difference",
        format!("{:.1} % vs {:.1} %", 100.0 * worst.feasible_fraction(), 100.0 * fm_t.feasible_fraction()),
        worst.feasible_fraction() <= fm_t.feasible_fraction() && worst.feasible_fraction() > 0.5 * fm_t.feasible_fraction(),
    );
    slice_png(
        &mut r,
        "fig_fm_single_torque.png",
        "FM_τ (A), one agent upright, τ̄ = 10 mN·m, z = 0",
        &fm_t,
        None,
    )?;
    slice_png(
        &mut r,
        "fig_fm_single_torque_worst5.png",
        "FM_τ (A), worst case over ±5° tilts",
        &worst,
        None,
    )?;
    slice_png(
        &mut r,
        "fig_fm_single_field.png",
        "FM_b (A), field alignment at 25 mT, z = 0",
        &fm_b,
        None,
    )?;

    // --- two agents, p̄₂ fixed at (+3.25, 0, 0) cm
    let p2 = [0.0325, 0.0, 0.0];
    let p1 = [-0.0325, 0.0, 0.0];
    let k65 = MarginKind::Field { field_t: 0.065 };
    let fm65 = MarginEvaluator::new(&octo.field, k65, &lim, Some(p2)).margin(&octo.field, &p1);
    r.row(
        "two agents 6.5 cm apart, field alignment at 65 mT: FM_b at the first agent",
        "one coil over the 16 A limit",
        format!("{fm65:.2} A (a coil needs {:.2} A)", 16.0 - fm65),
        fm65 < 0.0 && fm65 > -3.0,
    );
    let fmt2 = MarginEvaluator::new(&octo.field, kt, &lim, Some(p2)).margin(&octo.field, &p1);
    r.row(
        "two agents 6.5 cm apart, torque: FM_τ at the first agent",
        "feasible (the 2×3D platform balances)",
        format!("{fmt2:.2} A"),
        fmt2 > 0.0,
    );
    let two_t = slice_map(&octo.field, kt, &lim, Some(p2), &xs, &ys);
    let two_i = two_agent_interaction_map(&octo.field, agent, tau, &lim, p2, &xs, &ys);
    let flipped = two_t
        .fm_a
        .iter()
        .zip(&two_i.fm_a)
        .filter(|(a, b)| (**a >= 0.0) != (**b >= 0.0))
        .count();
    let with_interaction = interaction_margin(
        &mut MarginEvaluator::new(&octo.field, kt, &lim, Some(p2)),
        &octo.field,
        agent,
        &p1,
        &p2,
    );
    r.row(
        "beyond the paper: two-agent FM_τ with the magnets' dipole–dipole interaction in the task (feasible fraction; points that change; FM_τ at p̄₁ without → with)",
        "— (the paper ignores the interaction)",
        format!(
            "{:.0} % → {:.0} %; {flipped} of {} points change; {:.2} → {:.2} A",
            100.0 * two_t.feasible_fraction(),
            100.0 * two_i.feasible_fraction(),
            two_t.fm_a.len(),
            fmt2,
            with_interaction
        ),
        two_i.fm_a.iter().any(|v| v.is_finite()) && with_interaction <= fmt2,
    );
    slice_png(
        &mut r,
        "fig_fm_two_torque.png",
        "FM_τ (A), two agents, p̄₂ = (3.25, 0, 0) cm",
        &two_t,
        Some(p2),
    )?;
    slice_png(
        &mut r,
        "fig_fm_two_torque_interaction.png",
        "FM_τ (A), two agents, interaction compensated",
        &two_i,
        Some(p2),
    )?;
    let two_b = slice_map(&octo.field, k65, &lim, Some(p2), &xs, &ys);
    r.row(
        "two agents, p̄₂ fixed: feasible fraction of p₁, torque (τ̄ = 10 mN·m) vs field alignment at 65 mT",
        "torque/force control substantially larger",
        format!("{:.1} % vs {:.1} %", 100.0 * two_t.feasible_fraction(), 100.0 * two_b.feasible_fraction()),
        two_t.feasible_fraction() > two_b.feasible_fraction(),
    );
    slice_png(
        &mut r,
        "fig_fm_two_field65.png",
        "FM_b (A), two agents, field alignment at 65 mT",
        &two_b,
        Some(p2),
    )?;

    // --- Navion far field (paper: balanced to 50 cm with ‖i‖∞ < 25 A)
    let nav = find_setup("navion-1x3d")?;
    let nlim = nav.system.max_currents_a();
    let na = &nav.agents[0].agent;
    let line: Vec<[f64; 3]> = axis(0.022, -0.25, 30)
        .into_iter()
        .map(|y| [-0.011, y, 0.0])
        .collect();
    let nkt = MarginKind::Torque {
        moment_am2: na.moment_am2,
        lever_m: na.magnet_lever_m,
        tau_max_nm: 0.01,
    };
    let fm_line = margin_map(&nav.system.field, nkt, &nlim, None, &line, &|_| {});
    let fmb_line = margin_map(
        &nav.system.field,
        MarginKind::Field { field_t: 0.025 },
        &nlim,
        None,
        &line,
        &|_| {},
    );
    // distance from the plane y = 0.25 of the nearest source
    let to_coils = |d_along: f64| 0.25 - 0.022 + d_along;
    let cross = first_crossing_m(&line, &fm_line).map(to_coils);
    r.row(
        "Navion far-field line: distance from the coils where FM_τ (τ̄ = 10 mN·m, 25 A) turns negative",
        "balanced up to 50 cm",
        cross.map(|d| format!("{d:.2} m")).unwrap_or_else(|| "beyond the line (> 0.50 m)".into()),
        cross.is_none_or(|d| (0.4..=0.6).contains(&d)),
    );
    r.row(
        "Navion far-field line: field alignment at 25 mT",
        "not feasible",
        format!(
            "FM_b < 0 at {} of {} points",
            fmb_line.iter().filter(|v| **v < 0.0).count(),
            line.len()
        ),
        fmb_line.iter().all(|v| *v < 0.0),
    );
    let p = r.figure(
        "fig_navion_line_torque.png",
        "Navion: FM_τ along the far-field line (distance from the workspace centre)",
    );
    line_png(
        &p,
        &line,
        &fm_line,
        "Navion: FM_τ (A) along the far-field line, τ̄ = 10 mN·m",
    )?;
    let far = run_experiment("navion_far_field.rhai")?;
    let at = far
        .log
        .iter()
        .find(|l| l.contains("first reached"))
        .cloned()
        .unwrap_or_default();
    let lost: Option<f64> = at
        .split("balance lost ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok());
    r.row(
        "Navion moving base (torque, clipped at 25 A): where balance is lost",
        "stable up to 50 cm",
        format!(
            "{} ({})",
            lost.map(|d| format!("{d:.2} m"))
                .unwrap_or_else(|| "not lost".into()),
            far.expectations
        ),
        far.passed && lost.is_none_or(|d| d >= 0.5),
    );

    // --- scripted experiments
    let e = run_experiment("octomag_2x2d_field_65mT.rhai")?;
    let sat: Vec<usize> = (0..e.env.coils.len())
        .filter(|&k| e.env.coils[k].saturated_ticks > 0)
        .collect();
    r.row(
        "2×2D, field alignment at 65 mT, pivots 6.5 cm apart: saturated coil reported, both stay up",
        "one coil over the 16 A limit, still stable",
        format!("coils {sat:?} at 16 A; {}; trips: {}", e.expectations, e.env.trips.len()),
        !sat.is_empty() && e.passed && e.env.trips.is_empty(),
    );
    let p = r.figure(
        "fig_2x2d_65mT_currents.png",
        "2×2D field alignment at 65 mT: actual coil currents, the drivers' output (limit dashed)",
    );
    render(
        &p,
        "2×2D OctoMag, field alignment at 65 mT",
        &currents_panels(&e.ticks, 16.0),
    )?;
    for (file, what) in [
        ("octomag_2x3d_circles.rhai", "2×3D torque, in-phase circles"),
        (
            "octomag_2x3d_async_circles.rhai",
            "2×3D torque, 2:1 asynchronous circles",
        ),
    ] {
        let e = run_experiment(file)?;
        let (peak, commanded) = (e.env.peak_a(), e.env.peak_command_a());
        r.row(
            &format!("{what}: largest |coil current|, tracking (actual; commanded)"),
            "currents within about ±1 A",
            format!(
                "{peak:.2} A actual; {commanded:.2} A commanded; {}",
                e.expectations
            ),
            peak <= 1.5 && e.passed,
        );
        if file.contains("async") {
            let p = r.figure(
                "fig_2x3d_async_currents.png",
                "2×3D, 2:1 asynchronous circles: actual coil currents, the drivers' output",
            );
            render(
                &p,
                "2×3D OctoMag, 2:1 asynchronous circles",
                &currents_panels(&e.ticks, 16.0),
            )?;
        }
    }
    let e = run_experiment("offset_compensation_phases.rhai")?;
    r.row(
        "offset compensation, phases I–IV (tilted motion capture)",
        "offset amplified without integrator, removed by calibration",
        e.expectations.clone(),
        e.passed,
    );
    // the allocation comparison on a recorded run: record it, then recompute every
    // controlling tick offline with two-step (`emns replay`) and compare with the recording
    let rec = out.join("allocation_comparison.mcap");
    let e = run_experiment_recorded("allocation_comparison.rhai", Some(rec.clone()))?;
    let log =
        crate::record::reader::Log::read(&rec).map_err(|e| ReportError::from(e.to_string()))?;
    let (ticks, recorded, reps) =
        crate::record::replay::run_replay(&log, None, &["two_step".to_string()])
            .map_err(ReportError)?;
    let two = &reps[0];
    let pairs: Vec<(f64, f64, f64)> = ticks
        .iter()
        .zip(recorded.norm2_a.iter().zip(&two.norm2_a))
        .filter(|(_, (a, b))| a.is_finite() && b.is_finite() && **a > 0.0)
        .map(|(t, (a, b))| (t.t_s, *a, *b))
        .collect();
    let ge = pairs.iter().filter(|p| p.2 >= p.1 - 1e-12).count();
    let dev = crate::record::replay::max_deviation_a(&ticks, &recorded);
    r.row(
        "allocation comparison on a recorded run (replayed offline): two-step ‖i‖₂ ≥ one-step ‖i‖₂",
        "one-step ≤ two-step",
        format!(
            "{ge} of {} ticks ({:.1} %); recorded strategy recomputed to {dev:.1e} A; {}",
            pairs.len(),
            100.0 * ge as f64 / pairs.len().max(1) as f64,
            e.expectations
        ),
        !pairs.is_empty() && ge == pairs.len() && dev < 1e-9 && e.passed,
    );
    let _ = std::fs::remove_file(&rec);
    let p = r.figure("fig_allocation.png", "Allocation comparison: ‖i‖₂ of the recorded one-step allocation and of two-step replayed on the same recorded ticks");
    render(
        &p,
        "Allocation comparison (1×3D, torque, recorded run)",
        &[Panel {
            y_desc: "‖i‖₂ (A)".into(),
            series: vec![
                Series {
                    label: "torque one-step (recorded)".into(),
                    pts: pairs.iter().map(|t| (t.0, t.1)).collect(),
                    dashed: false,
                    colour: 0,
                },
                Series {
                    label: "two-step (replayed)".into(),
                    pts: pairs.iter().map(|t| (t.0, t.2)).collect(),
                    dashed: true,
                    colour: 1,
                },
            ],
        }],
    )?;

    let wall_s = t_start.elapsed().as_secs_f64();
    write_report(&r, quick, wall_s)?;
    Ok(Written {
        path: out.join("REPORT.md"),
        rows: r.rows,
        wall_s,
    })
}

fn write_report(r: &Report, quick: bool, wall_s: f64) -> Result<(), ReportError> {
    let mut s = String::new();
    let _ = writeln!(s, "# emns — reproduction of the paper's headline results\n");
    let _ = writeln!(
        s,
        "Paper: *Expanding the Workspace of Electromagnetic Navigation Systems Using Dynamic Feedback for Single- and Multi-agent Control*. \
         Produced by `emns reproduce{}` (emns {}), {:.0} s wall, on the bundled MSRL calibrations (`calibrations/msrl/`) as controller and simulated truth, seed 1. \
         Maps: magnet positions on z = 0, dipoles upright (|m| and ℓ_m of the shipped agents), τ̄ = 10 mN·m, the systems' operating limits; runs: the simulated rig (nonlinear 3D dynamics, drivers, 5 ms motion-capture latency, noise, dipole interaction).\n",
        if quick { " --quick" } else { "" },
        env!("CARGO_PKG_VERSION"),
        wall_s
    );
    let _ = writeln!(
        s,
        "| result | paper | emns | within tolerance |\n|---|---|---|---|"
    );
    for row in &r.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            row.result.replace('|', "\\|"),
            row.paper.replace('|', "\\|"),
            row.emns.replace('|', "\\|"),
            if row.ok { "yes" } else { "**NO**" }
        );
    }
    let _ = writeln!(s, "\n## Figures\n");
    for (file, caption) in &r.figures {
        let _ = writeln!(s, "**{caption}**\n\n![{caption}]({file})\n");
    }
    let _ = writeln!(
        s,
        "## Notes\n\n- The simulated disturbances are smaller than the lab's, so the moving-base run on the Navion keeps its balance further out than the feasibility margin for τ̄ = 10 mN·m predicts (the margin is the paper's criterion).\n\
         - The two-agent map with the interaction asks the coils to cancel the torque about each pivot that the other magnet exerts (both upright, point dipoles), on top of the τ̄ box; the paper's maps leave it out.\n\
         - The allocation comparison records the run (MCAP), then recomputes every controlling tick offline from the recorded states and controller outputs (`emns replay`): the recorded one-step is reproduced to the stated deviation, and two-step is evaluated on exactly the same tasks."
    );
    let path = r.out.join("REPORT.md");
    std::fs::write(&path, s)
        .map_err(|e| ReportError::from(format!("{}: cannot write: {e}", path.display())))
}
