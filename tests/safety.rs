//! Every safety layer and every path out of a run ends with the coils at zero
//! (DESIGN §6): stale measurements, angle trip, thermal trip, NaN measurement, stop
//! requests (ramp-down; a second request zeroes at once), limits only tightened.

use emns::allocation::SaturationPolicy;
use emns::config::setup::find_setup;
use emns::config::setup::Setup;
use emns::magnetics::system::System;
use emns::runtime::controller::{LoopConfig, RunParadigm};
use emns::runtime::engine::{Runtime, TickStatus};
use emns::runtime::safety::{SafetyConfig, SafetyEvent, StopReason};
use emns::sim::rig::{Push, SimOptions};

fn cfg() -> LoopConfig {
    LoopConfig {
        paradigm: RunParadigm::Torque,
        allocation: "one_step".into(),
        saturation: SaturationPolicy::Report,
        integrator_until_s: None,
        gravity_offset_rad: vec![],
        weights: Default::default(),
        velocity_cutoff_hz: None,
        delay: None,
    }
}

fn runtime(setup: &Setup, opts: SimOptions) -> Runtime {
    Runtime::new_sim(
        setup,
        setup.system.field.clone(),
        setup.system.field.clone(),
        &cfg(),
        opts,
        SafetyConfig::default(),
    )
    .expect("builds")
}

fn run_until_off(rt: &mut Runtime, max_s: f64) -> f64 {
    let n = (max_s / rt.period_s()) as usize;
    for _ in 0..n {
        if rt.tick() == TickStatus::Off {
            return rt.time_s();
        }
    }
    panic!("the run did not reach Off within {max_s} s");
}

fn assert_zero(rt: &Runtime) {
    assert!(
        rt.last_command().iter().all(|&i| i == 0.0),
        "last command {:?}",
        rt.last_command()
    );
}

#[test]
fn stale_measurements_hold_one_period_then_ramp_down() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    let mut rt = runtime(&setup, SimOptions::default());
    rt.backend().sim().expect("sim").inject_stale(2.0, 10.0);
    let off = run_until_off(&mut rt, 5.0);
    assert_zero(&rt);
    let ev = &rt.safety().events;
    let stale_t = ev
        .iter()
        .find_map(|e| {
            if let SafetyEvent::Stale { t_s, .. } = e {
                Some(*t_s)
            } else {
                None
            }
        })
        .expect("stale event");
    let stop_t = ev
        .iter()
        .find_map(|e| {
            if let SafetyEvent::Stop {
                t_s,
                reason: StopReason::Stale,
            } = e
            {
                Some(*t_s)
            } else {
                None
            }
        })
        .expect("stop for staleness");
    let dt = rt.period_s();
    assert!(
        stale_t > 2.0 && stale_t <= 2.0 + 3.5 * dt,
        "detected within the 2-period budget: {stale_t}"
    );
    assert!(
        (stop_t - stale_t - dt).abs() < 1e-9,
        "held exactly one period"
    );
    assert!((off - stop_t - 0.25).abs() < 2.0 * dt, "ramp of 0.25 s");
}

#[test]
fn angle_trip_turns_one_agent_off_and_the_other_continues() {
    let setup = find_setup("octomag-2x3d").expect("ships");
    let mut c = cfg();
    c.integrator_until_s = Some(100.0);
    // knock the left pendulum over with a large push
    let opts = SimOptions {
        pushes: vec![Push {
            agent: 0,
            t_s: 1.5,
            torque_body_nm: [0.0, 0.05],
            duration_s: 0.2,
        }],
        dipole_interaction: false,
        ..SimOptions::default()
    };
    let mut rt = Runtime::new_sim(
        &setup,
        setup.system.field.clone(),
        setup.system.field.clone(),
        &c,
        opts,
        SafetyConfig::default(),
    )
    .expect("builds");
    for _ in 0..(6.0 / rt.period_s()) as usize {
        rt.tick();
    }
    let trip = rt.safety().events.iter().find_map(|e| {
        if let SafetyEvent::AngleTrip { agent, .. } = e {
            Some(*agent)
        } else {
            None
        }
    });
    assert_eq!(
        trip,
        Some(0),
        "the left agent tripped: {:?}",
        rt.safety().events
    );
    assert_eq!(rt.safety().tripped(), &[true, false]);
    let right = rt.sim_rig().expect("sim").true_angles(1);
    assert!(
        right[2].abs() < 2f64.to_radians() && right[3].abs() < 2f64.to_radians(),
        "the right one still balances: {right:?}"
    );
    rt.shutdown(StopReason::Completed);
    assert_zero(&rt);
}

#[test]
fn thermal_trip_with_a_short_time_constant() {
    let mut setup = find_setup("octomag-1x3d").expect("ships");
    // 0.2 s time constant and a tiny continuous current: the first push exceeds the budget
    let text = std::fs::read_to_string(&setup.system.path)
        .expect("system file")
        .replace(
            "thermal_time_constant_s = 600.0",
            "thermal_time_constant_s = 0.2",
        )
        .replace("continuous_current_a = 8.0", "continuous_current_a = 0.05");
    setup.system = System::parse(&text, &setup.system.path).expect("parses");
    let opts = SimOptions {
        pushes: vec![Push {
            agent: 0,
            t_s: 1.0,
            torque_body_nm: [0.004, 0.004],
            duration_s: 0.5,
        }],
        ..SimOptions::default()
    };
    let mut rt = runtime(&setup, opts);
    run_until_off(&mut rt, 5.0);
    assert_zero(&rt);
    let ev = &rt.safety().events;
    assert!(
        ev.iter()
            .any(|e| matches!(e, SafetyEvent::ThermalWarning { .. })),
        "warning at 80 %: {ev:?}"
    );
    assert!(
        matches!(rt.safety().stop_reason(), Some(StopReason::Thermal(_))),
        "{:?}",
        rt.safety().stop_reason()
    );
}

#[test]
fn nan_measurement_brings_the_safe_state() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    let mut rt = runtime(&setup, SimOptions::default());
    rt.backend().sim().expect("sim").inject_nan(1.0);
    run_until_off(&mut rt, 3.0);
    assert_zero(&rt);
    assert!(
        matches!(rt.safety().stop_reason(), Some(StopReason::NonFinite(_))),
        "{:?}",
        rt.safety().stop_reason()
    );
}

#[test]
fn stop_ramps_down_and_a_second_stop_zeroes_at_once() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    let opts = SimOptions {
        pushes: vec![Push {
            agent: 0,
            t_s: 0.9,
            torque_body_nm: [0.002, 0.0],
            duration_s: 0.2,
        }],
        ..SimOptions::default()
    };
    let mut rt = runtime(&setup, opts);
    for _ in 0..(1.0 / rt.period_s()) as usize {
        rt.tick();
    }
    let before: f64 = rt
        .last_command()
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    assert!(before > 0.0);
    rt.request_stop(StopReason::Interrupt);
    rt.tick();
    let ramping: f64 = rt
        .last_command()
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    assert!(
        ramping > 0.0 && ramping <= before,
        "ramping: {ramping} of {before}"
    );
    rt.request_stop(StopReason::Interrupt);
    rt.tick();
    assert_zero(&rt);
    assert!(rt
        .safety()
        .events
        .iter()
        .any(|e| matches!(e, SafetyEvent::ImmediateZero { .. })));
    assert_eq!(rt.tick(), TickStatus::Off);
}

#[test]
fn completed_runs_and_script_errors_end_at_zero_too() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    for reason in [
        StopReason::Completed,
        StopReason::ScriptError("boom at x.rhai:3".into()),
        StopReason::Panic("oops".into()),
        StopReason::Watchdog,
    ] {
        let mut rt = runtime(&setup, SimOptions::default());
        for _ in 0..200 {
            rt.tick();
        }
        rt.shutdown(reason.clone());
        assert_zero(&rt);
        assert_eq!(rt.safety().stop_reason(), Some(&reason));
    }
}

#[test]
fn limits_can_only_be_tightened_and_are_enforced() {
    let setup = find_setup("octomag-1x3d").expect("ships");
    let mut rt = runtime(
        &setup,
        SimOptions {
            pushes: vec![Push {
                agent: 0,
                t_s: 1.0,
                torque_body_nm: [0.01, 0.0],
                duration_s: 0.1,
            }],
            ..SimOptions::default()
        },
    );
    use emns::runtime::command::Command;
    let err = rt
        .apply(Command::TightenLimits {
            limits_a: vec![20.0; 8],
        })
        .expect_err("looser than 16 A")
        .to_string();
    assert!(err.contains("looser") && err.contains("16"), "{err}");
    rt.apply(Command::TightenLimits {
        limits_a: vec![0.05; 8],
    })
    .expect("tighter");
    let mut peak: f64 = 0.0;
    for _ in 0..(1.5 / rt.period_s()) as usize {
        rt.tick();
        peak = peak.max(
            rt.last_command()
                .iter()
                .map(|v| v.abs())
                .fold(0.0, f64::max),
        );
    }
    assert!(peak <= 0.05 + 1e-15, "peak {peak}");
    assert!(
        rt.safety()
            .events
            .iter()
            .any(|e| matches!(e, SafetyEvent::Clamped { .. })),
        "clamping is reported"
    );
}

/// The 2×3D balancing for `seconds` under `true_model`; returns the runtime.
fn two_agents_balancing(true_model: emns::magnetics::FieldModel, seconds: f64) -> Runtime {
    let setup = find_setup("octomag-2x3d").expect("ships");
    let mut rt = Runtime::new_sim(
        &setup,
        setup.system.field.clone(),
        true_model,
        &cfg(),
        SimOptions::default(),
        SafetyConfig::default(),
    )
    .expect("builds");
    for _ in 0..(seconds / rt.period_s()) as usize {
        if rt.tick() == TickStatus::Off {
            break;
        }
    }
    rt
}

#[test]
fn normal_operation_stays_far_below_the_singular_source_bounds() {
    use emns::sim::singular::{COIL_FIELD_BOUND_T, COIL_GRADIENT_BOUND_T_M};
    let setup = find_setup("octomag-2x3d").expect("ships");
    let mut rt = two_agents_balancing(setup.system.field.clone(), 6.0);
    assert!(rt.safety().stop_reason().is_none(), "{:?}", rt.last_error());
    let (b, g) = rt.sim_rig().expect("sim").peak_coil_field();
    eprintln!(
        "MEASURED the largest single-coil field at a magnet, 2×3D balancing: {b:.4} T, {g:.3} T/m"
    );
    assert!(b > 0.0 && b < 0.05 * COIL_FIELD_BOUND_T, "{b} T");
    assert!(g > 0.0 && g < 0.05 * COIL_GRADIENT_BOUND_T_M, "{g} T/m");
}

#[test]
fn a_true_model_with_a_weak_source_at_the_magnet_is_a_simulation_fault_that_ramps_down() {
    // the true model: the calibration's own singular source (Coil_2 Src_1, b₁ = −1.6e-11)
    // moved to 0.2 mm beside the left magnet's upright position
    let setup = find_setup("octomag-2x3d").expect("ships");
    let left = &setup.agents[0];
    let magnet = emns::plant::kinematics::magnet_position(
        &left.pivot_m,
        left.agent.magnet_lever_m,
        0.0,
        0.0,
    );
    let mut truth = setup.system.field.clone();
    let coil = truth
        .coils
        .iter_mut()
        .find(|c| c.name == "Coil_2")
        .expect("Coil_2");
    let src = coil
        .sources
        .iter_mut()
        .find(|s| s.coefficients[0].abs() < 1e-9)
        .expect("the weak source");
    src.position_m = [magnet.x + 0.0002, magnet.y, magnet.z];
    let mut rt = two_agents_balancing(truth, 3.0);
    let why = rt.safety().stop_reason().cloned();
    let text = why.as_ref().map(|r| r.to_string()).unwrap_or_default();
    let peak = rt.sim_rig().expect("sim").peak_coil_field();
    assert!(
        matches!(why, Some(StopReason::Backend(_))) && text.contains("simulation fault"),
        "{why:?} (largest coil field {peak:?})"
    );
    for needle in [
        "agent `left`",
        "Coil_2 Src_1",
        "mm from the magnet",
        "singular",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
    // ramped down to zero, and nothing non-finite on the way
    run_until_off(&mut rt, 2.0);
    assert_zero(&rt);
    eprintln!("MEASURED the fault: {text}");
}
