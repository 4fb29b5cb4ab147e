//! The paper's closed-loop results on the simulated rig with the real MSRL calibrations as
//! controller and true model (20 s, release after 0.5 s, judged after 5 s), integrator and
//! offset handling, determinism. DESIGN §9, issue 3 acceptance.

mod common;

use emns::allocation::feasibility::{MarginEvaluator, MarginKind};
use emns::allocation::SaturationPolicy;
use emns::config::setup::find_setup;
use emns::config::setup::Setup;
use emns::magnetics::yaml::load_mpem_yaml;
use emns::magnetics::FieldModel;
use emns::runtime::controller::{LoopConfig, RunParadigm};
use emns::runtime::engine::{Runtime, TickStatus};
use emns::runtime::safety::SafetyConfig;
use emns::runtime::sample::TickSample;
use emns::sim::rig::{PivotMove, SimOptions};

fn calibration(file: &str) -> Option<FieldModel> {
    Some(load_mpem_yaml(&common::bundled(file)).expect("loads"))
}

fn cfg(paradigm: RunParadigm, integrator_until_s: Option<f64>) -> LoopConfig {
    LoopConfig {
        paradigm,
        allocation: if paradigm == RunParadigm::Torque {
            "one_step".into()
        } else {
            "field_alignment".into()
        },
        saturation: SaturationPolicy::Report,
        integrator_until_s,
        gravity_offset_rad: Vec::new(),
        weights: Default::default(),
        velocity_cutoff_hz: None,
        delay: None,
    }
}

fn run(
    setup: &Setup,
    model: &FieldModel,
    cfg: &LoopConfig,
    opts: SimOptions,
    duration_s: f64,
) -> Vec<TickSample> {
    let mut rt = Runtime::new_sim(
        setup,
        model.clone(),
        model.clone(),
        cfg,
        opts,
        SafetyConfig::default(),
    )
    .expect("builds");
    let n = (duration_s / rt.period_s()).round() as usize;
    let mut rows = Vec::with_capacity(n);
    for _ in 0..n {
        let st = rt.tick();
        rows.push(*rt.sample());
        if st != TickStatus::Running {
            break;
        }
    }
    rows
}

struct Judged {
    max_pend_deg: Vec<f64>,
    max_act_deg: Vec<f64>,
    p98_a: f64,
    max_a: f64,
    sat_ticks: usize,
    complete: bool,
}

fn judge(rows: &[TickSample], from_s: f64, expected_ticks: usize) -> Judged {
    let win: Vec<&TickSample> = rows.iter().filter(|r| r.t_s >= from_s).collect();
    let na = rows[0].n_agents;
    let mx = |k: usize, i: usize| {
        win.iter()
            .map(|r| r.agents[k].true_rad[i].abs())
            .fold(0.0, f64::max)
            .to_degrees()
    };
    let mut peak: Vec<f64> = win.iter().map(|r| r.peak_measured_a()).collect();
    peak.sort_by(|a, b| a.total_cmp(b));
    Judged {
        max_pend_deg: (0..na).map(|k| mx(k, 2).max(mx(k, 3))).collect(),
        max_act_deg: (0..na).map(|k| mx(k, 0).max(mx(k, 1))).collect(),
        p98_a: peak[((peak.len() as f64) * 0.98) as usize],
        max_a: *peak.last().expect("rows"),
        sat_ticks: win
            .iter()
            .filter(|r| r.saturated[..r.n_coils].iter().any(|&s| s))
            .count(),
        complete: rows.len() == expected_ticks,
    }
}

#[test]
fn a_and_b_octomag_single_agent_torque_versus_field_alignment() {
    let Some(model) = calibration("OctoMag_Calibration.yaml") else {
        return;
    };
    let setup = find_setup("octomag-1x3d").expect("ships");
    let t = judge(
        &run(
            &setup,
            &model,
            &cfg(RunParadigm::Torque, None),
            SimOptions::default(),
            20.0,
        ),
        5.0,
        4000,
    );
    assert!(
        t.complete && t.max_pend_deg[0] < 2.0 && t.max_act_deg[0] < 10.0,
        "torque: upright ({:?})",
        t.max_pend_deg
    );
    assert!(
        t.p98_a <= 0.3,
        "torque: p98 of the largest coil current {} A > 0.3 A",
        t.p98_a
    );
    let f = judge(
        &run(
            &setup,
            &model,
            &cfg(RunParadigm::Field(0.025), None),
            SimOptions::default(),
            20.0,
        ),
        5.0,
        4000,
    );
    assert!(
        f.complete && f.max_pend_deg[0] < 2.0,
        "field alignment: upright ({:?})",
        f.max_pend_deg
    );
    let ratio = f.p98_a / t.p98_a;
    eprintln!(
        "1×3D OctoMag: torque p98 {:.4} A (max {:.4}), field 25 mT p98 {:.3} A → {ratio:.1}×",
        t.p98_a, t.max_a, f.p98_a
    );
    assert!(
        ratio >= 30.0,
        "field alignment needs only {ratio:.1}× the current"
    );
}

#[test]
fn c_octomag_2x2d_field_alignment_at_65_mt() {
    let Some(model) = calibration("OctoMag_Calibration.yaml") else {
        return;
    };
    let setup = find_setup("octomag-2x2d").expect("ships");
    let j = judge(
        &run(
            &setup,
            &model,
            &cfg(RunParadigm::Field(0.065), Some(20.0)),
            SimOptions::default(),
            20.0,
        ),
        5.0,
        4000,
    );
    assert!(
        j.complete && j.max_pend_deg.iter().all(|&d| d < 2.0),
        "both upright: {:?}",
        j.max_pend_deg
    );
    assert!(
        j.sat_ticks > 0 && j.max_a >= 15.99,
        "a coil saturates at 16 A"
    );
}

#[test]
fn d_octomag_2x3d_torque_sequential_release_and_opposite_polarities() {
    let Some(model) = calibration("OctoMag_Calibration.yaml") else {
        return;
    };
    let setup = find_setup("octomag-2x3d").expect("ships");
    // simultaneous release with integrators on
    let j = judge(
        &run(
            &setup,
            &model,
            &cfg(RunParadigm::Torque, Some(20.0)),
            SimOptions::default(),
            20.0,
        ),
        5.0,
        4000,
    );
    eprintln!(
        "2×3D simultaneous: max φ/θ {:?}°, p98 {:.3} A, max {:.3} A",
        j.max_pend_deg, j.p98_a, j.max_a
    );
    assert!(
        j.complete
            && j.max_pend_deg.iter().all(|&d| d < 2.0)
            && j.max_act_deg.iter().all(|&d| d < 10.0)
            && j.max_a <= 1.5,
        "2×3D: {:?}, {} A",
        j.max_pend_deg,
        j.max_a
    );
    // sequential: left released at 0.5 s (its integrator settles), right at 8 s
    let opts = SimOptions {
        release_at_s: vec![0.5, 8.0],
        ..SimOptions::default()
    };
    let rows = run(
        &setup,
        &model,
        &cfg(RunParadigm::Torque, Some(30.0)),
        opts,
        25.0,
    );
    let j = judge(&rows, 13.0, 5000);
    eprintln!(
        "2×3D sequential: max φ/θ {:?}°, max {:.3} A",
        j.max_pend_deg, j.max_a
    );
    assert!(j.complete && j.max_pend_deg.iter().all(|&d| d < 2.0) && j.max_a <= 1.5);
    let before = judge(
        &rows
            .iter()
            .filter(|r| r.t_s < 8.0)
            .cloned()
            .collect::<Vec<_>>(),
        5.0,
        0,
    );
    assert!(
        before.max_pend_deg[0] < 2.0,
        "left balances alone before right is released"
    );
    // opposite polarities (right south pole up)
    let mut opp = setup.clone();
    opp.agents[1].polarity = -1.0;
    let j = judge(
        &run(
            &opp,
            &model,
            &cfg(RunParadigm::Torque, Some(20.0)),
            SimOptions::default(),
            20.0,
        ),
        5.0,
        4000,
    );
    eprintln!(
        "2×3D opposite polarities: max φ/θ {:?}°, max {:.3} A",
        j.max_pend_deg, j.max_a
    );
    assert!(j.complete && j.max_pend_deg.iter().all(|&d| d < 2.0) && j.max_a <= 1.5);
}

#[test]
fn e_navion_far_field_run_agrees_with_the_feasibility_margin() {
    let Some(model) = calibration("Navion_2-1_Calibration_25-05-2022.yaml") else {
        return;
    };
    let setup = find_setup("navion-1x3d").expect("ships");
    let d0 = judge(
        &run(
            &setup,
            &model,
            &cfg(RunParadigm::Torque, None),
            SimOptions::default(),
            10.0,
        ),
        5.0,
        1250,
    );
    assert!(
        d0.complete && d0.max_pend_deg[0] < 2.0,
        "upright at the default position"
    );
    // move the pivot away from the coils (−y) at 3 cm/s, currents clipped at the 25 A limit
    let start = setup.agents[0].pivot_m;
    let target = [start[0], -1.5, start[2]];
    let opts = SimOptions {
        moves: vec![PivotMove {
            agent: 0,
            target_m: target,
            speed_m_s: 0.03,
            start_s: 2.5,
        }],
        ..SimOptions::default()
    };
    let mut c = cfg(RunParadigm::Torque, None);
    c.saturation = SaturationPolicy::Clip;
    let mut lp = Runtime::new_sim(
        &setup,
        model.clone(),
        model.clone(),
        &c,
        opts,
        SafetyConfig::default(),
    )
    .expect("builds");
    let lever = setup.agents[0].agent.magnet_lever_m;
    let mut first_25: Option<(f64, bool)> = None;
    let mut fall: Option<f64> = None;
    let mut torques: Vec<f64> = Vec::new();
    for _ in 0..(60.0 * 125.0) as usize {
        let status = lp.tick();
        let y = lp.sim_rig().expect("sim").pivot(0)[1];
        if status != TickStatus::Running {
            // the safety monitor tripped the agent (|angle| > 25°): balance is lost
            fall = fall.or(Some(y));
            break;
        }
        let r = lp.sample();
        let up = r.agents[0].true_rad[2].abs() < 2f64.to_radians()
            && r.agents[0].true_rad[3].abs() < 2f64.to_radians();
        let unconstrained = lp.controller().allocation().unconstrained_a[..3]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if first_25.is_none() && unconstrained >= 25.0 {
            first_25 = Some((y, up));
        }
        if first_25.is_none() {
            torques.push(r.agents[0].output[0].abs().max(r.agents[0].output[1].abs()));
        }
        if fall.is_none() && r.agents[0].true_rad[2].abs() > 0.2 {
            fall = Some(y);
            break;
        }
    }
    let (y25, up25) = first_25.expect("‖i‖∞ reaches 25 A on the way");
    assert!(
        up25,
        "upright when ‖i‖∞ first reaches 25 A (pivot y = {y25:.3} m)"
    );
    let y_fall = fall.expect("balance is lost before 1.5 m");
    // FM along the same line (magnet positions), τ̄ = the run's own p98 torque before saturation
    torques.sort_by(|a, b| a.total_cmp(b));
    let tau98 = torques[(torques.len() as f64 * 0.98) as usize];
    let mut ev = MarginEvaluator::new(
        &model,
        MarginKind::Torque {
            moment_am2: 4.82,
            lever_m: lever,
            tau_max_nm: tau98,
        },
        &[25.0; 3],
        None,
    );
    let mut y_fm = None;
    let mut y = start[1];
    while y > -1.6 {
        if ev.margin(&model, &[start[0], y, start[2] + lever]) < 0.0 {
            y_fm = Some(y);
            break;
        }
        y -= 0.002;
    }
    let y_fm = y_fm.expect("FM crosses zero on the line");
    let dist = |y: f64| 0.25 - y;
    eprintln!(
        "Navion far field: τ98 = {:.2} mN·m; FM_τ = 0 at {:.3} m from the coils; ‖i‖∞ = 25 A at {:.3} m (upright); balance lost at {:.3} m",
        1e3 * tau98,
        dist(y_fm),
        dist(y25),
        dist(y_fall)
    );
    // the 25 A point is where the FM (for the torques actually needed) says the limit is reached
    assert!(
        (dist(y25) - dist(y_fm)).abs() < 0.15,
        "25 A reached at {:.3} m, FM zero at {:.3} m",
        dist(y25),
        dist(y_fm)
    );
    // and balance is never lost while the margin is still positive
    assert!(
        dist(y_fall) >= dist(y_fm),
        "lost at {:.3} m before the FM zero at {:.3} m",
        dist(y_fall),
        dist(y_fm)
    );
}

#[test]
fn integrator_removes_the_tilt_offset_and_the_gravity_correction_zeroes_the_pendulum() {
    let Some(model) = calibration("OctoMag_Calibration.yaml") else {
        return;
    };
    let setup = find_setup("octomag-1x3d").expect("ships");
    let tilt = [0.8f64.to_radians(), 0.0];
    let mean = |rows: &[TickSample], i: usize, meas: bool, from: f64| {
        let w: Vec<f64> = rows
            .iter()
            .filter(|r| r.t_s >= from)
            .map(|r| {
                if meas {
                    r.agents[0].meas_rad[i]
                } else {
                    r.agents[0].true_rad[i]
                }
            })
            .collect();
        (w.iter().sum::<f64>() / w.len() as f64).to_degrees()
    };
    let opts = || SimOptions {
        tilt_rad: tilt,
        ..SimOptions::default()
    };
    // no integrator: a steady actuator offset
    let rows = run(
        &setup,
        &model,
        &cfg(RunParadigm::Torque, None),
        opts(),
        20.0,
    );
    let a_off = mean(&rows, 0, true, 10.0);
    // the pendulum balances at true φ = 0, so its mean measured angle estimates the tilt
    let est = mean(&rows, 2, true, 10.0);
    eprintln!("tilt 0.8°: without integrator measured α = {a_off:.3}°; pendulum mean measured φ = {est:.3}°");
    assert!((est - 0.8).abs() < 0.05, "tilt estimate {est}°");
    // integrator on: the measured actuator angle goes to its set-point
    let rows = run(
        &setup,
        &model,
        &cfg(RunParadigm::Torque, Some(30.0)),
        opts(),
        30.0,
    );
    let a_int = mean(&rows, 0, true, 20.0);
    eprintln!("with integrator: measured α = {a_int:.4}°");
    assert!(
        a_off.abs() > 0.2 && a_int.abs() < 0.05,
        "integrator: {a_off}° → {a_int}°"
    );
    // gravity-offset correction with the estimate: the corrected pendulum angle averages 0 and
    // the actuator is truly upright
    let mut c = cfg(RunParadigm::Torque, Some(30.0));
    c.gravity_offset_rad = vec![[est.to_radians(), 0.0]];
    let rows = run(&setup, &model, &c, opts(), 30.0);
    let corrected = mean(&rows, 2, true, 20.0) - est;
    let true_alpha = mean(&rows, 0, false, 20.0);
    eprintln!("with correction: mean corrected φ = {corrected:.4}°, true α = {true_alpha:.4}°");
    assert!(
        corrected.abs() < 0.05,
        "corrected pendulum angle {corrected}°"
    );
    assert!(
        true_alpha.abs() < 0.05,
        "actuator truly upright: {true_alpha}°"
    );
}

#[test]
fn same_seed_same_bytes() {
    let out = |seed: &str| {
        let (code, _, err) = common::emns(&[
            "simulate",
            "--setup",
            "octomag-2x3d",
            "--paradigm",
            "torque",
            "--duration",
            "3",
            "--seed",
            seed,
            "--integrator-until",
            "3",
            "--csv",
            &format!("{}/det_{seed}.csv", env!("CARGO_TARGET_TMPDIR")),
        ]);
        assert_eq!(code, 0, "{err}");
        std::fs::read(format!("{}/det_{seed}.csv", env!("CARGO_TARGET_TMPDIR"))).expect("csv")
    };
    let a = out("7");
    let b = out("7");
    let c = out("8");
    assert_eq!(a, b, "same seed, same bytes");
    assert_ne!(a, c, "the seed drives the noise");
}

/// `emns simulate --setup NAME --paradigm torque --duration 60` plus `extra`.
fn simulate_torque_60s(setup: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "simulate",
        "--setup",
        setup,
        "--paradigm",
        "torque",
        "--duration",
        "60",
    ];
    args.extend_from_slice(extra);
    common::emns(&args)
}

#[test]
fn every_shipped_setup_stands_for_60_s_with_the_defaults() {
    // `emns simulate --setup NAME --paradigm torque --duration 60` with no other flag
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("calibrations/setups");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("setups").flatten() {
        let p = e.path();
        let name = p.file_stem().expect("stem").to_string_lossy().into_owned();
        let (code, out, err) = simulate_torque_60s(&name, &[]);
        assert_eq!(code, 0, "{name}: {out}{err}");
        assert!(
            out.contains("upright: yes") && out.contains("preflight"),
            "{name}: {out}"
        );
        n += 1;
    }
    assert!(n >= 5, "{n} setups");
}

#[test]
fn the_default_weights_hold_the_2x3d_pair_without_integrators_through_pushes() {
    // the weight study's criterion: 60 s, no integrators, a 2 mN·m × 0.1 s push on each agent
    let (code, out, err) = simulate_torque_60s(
        "octomag-2x3d",
        &[
            "--no-integrator",
            "--push",
            "left:12:0.002,0:0.1",
            "--push",
            "right:15:0,0.002:0.1",
            "--judge-from",
            "0.5",
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("upright: yes"), "{out}");
}
