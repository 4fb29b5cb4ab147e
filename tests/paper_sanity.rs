//! The paper's headline allocation and workspace results with the real MSRL calibrations.

mod common;

use emns::allocation::feasibility::{MarginEvaluator, MarginKind};
use emns::allocation::{AgentTask, Allocation, Allocator, FieldTask, SaturationPolicy, TorqueTask};
use emns::magnetics::yaml::load_mpem_yaml;
use nalgebra::Vector3;

/// Ten N45 rings Ø8/Ø3×4 mm: |m| ≈ 1.8 A·m² (paper; reference/dipole README: 1.815).
const OCTOMAG_MOMENT: f64 = 1.8;

#[test]
fn octomag_field_alignment_needs_30x_the_current_of_one_step_torque() {
    let model = load_mpem_yaml(&common::bundled("OctoMag_Calibration.yaml")).expect("loads");
    let lim = [16.0; 8];
    let mut out = Allocation::default();
    let mut field = Allocator::by_name("field_alignment").expect("strategy");
    field
        .allocate(
            &model,
            &[AgentTask::Field(FieldTask {
                magnet_m: Vector3::zeros(),
                field_t: 0.025,
                u_alpha: 0.0,
                u_beta: 0.0,
            })],
            &lim,
            SaturationPolicy::Report,
            &mut out,
        )
        .expect("allocates");
    let i_field = out.norm_inf_a;
    let mut torque = Allocator::by_name("one_step").expect("strategy");
    torque
        .allocate(
            &model,
            &[AgentTask::Torque(TorqueTask {
                magnet_m: Vector3::zeros(),
                alpha: 0.0,
                beta: 0.0,
                lever_m: 0.0325,
                moment_am2: OCTOMAG_MOMENT,
                torque_body_nm: [1e-3, 1e-3],
            })],
            &lim,
            SaturationPolicy::Report,
            &mut out,
        )
        .expect("allocates");
    let i_torque = out.norm_inf_a;
    eprintln!("field alignment 25 mT: {i_field:.3} A; one-step τ=(1,1) mN·m: {i_torque:.4} A; ratio {:.1}", i_field / i_torque);
    assert!(i_field / i_torque >= 30.0, "ratio {}", i_field / i_torque);
}

#[test]
fn octomag_two_agents_at_65_mt_push_one_coil_past_16_a() {
    let model = load_mpem_yaml(&common::bundled("OctoMag_Calibration.yaml")).expect("loads");
    let mut out = Allocation::default();
    let mut field = Allocator::by_name("field_alignment").expect("strategy");
    let task = |x: f64| {
        AgentTask::Field(FieldTask {
            magnet_m: Vector3::new(x, 0.0, 0.0),
            field_t: 0.065,
            u_alpha: 0.0,
            u_beta: 0.0,
        })
    };
    field
        .allocate(
            &model,
            &[task(-0.0325), task(0.0325)],
            &[16.0; 8],
            SaturationPolicy::Report,
            &mut out,
        )
        .expect("allocates");
    let over: Vec<usize> = (0..8).filter(|&c| out.saturated[c]).collect();
    eprintln!(
        "2×2D at 65 mT: currents {:?}, over 16 A: {over:?}",
        out.currents()
    );
    assert!(!over.is_empty(), "one coil past 16 A, as the paper reports");
    assert!(
        out.residual_relative < 1e-9,
        "the unconstrained field is exact"
    );
}

#[test]
fn navion_torque_margin_positive_to_half_a_metre_field_alignment_infeasible() {
    let model =
        load_mpem_yaml(&common::bundled("Navion_2-1_Calibration_25-05-2022.yaml")).expect("loads");
    let lim = [25.0; 3];
    let mut torque = MarginEvaluator::new(
        &model,
        MarginKind::Torque {
            moment_am2: 4.82,
            lever_m: 0.0205,
            tau_max_nm: 0.01,
        },
        &lim,
        None,
    );
    let mut field = MarginEvaluator::new(&model, MarginKind::Field { field_t: 0.025 }, &lim, None);
    // the golden far-field line: x = −0.011, z = 0, y from 0.022 down to −0.25 (0.50 m
    // beyond the plane y = 0.25 of the nearest source)
    let mut last_positive = None;
    for k in 0..=60 {
        let y = 0.022 - (0.022 + 0.25) * k as f64 / 60.0;
        let p = [-0.011, y, 0.0];
        let fm_t = torque.margin(&model, &p);
        let fm_b = field.margin(&model, &p);
        assert!(
            fm_b < 0.0,
            "field alignment at 25 mT must be infeasible at y = {y}: FM_b = {fm_b}"
        );
        if fm_t > 0.0 {
            last_positive = Some(0.25 - y);
        }
        if k % 10 == 0 {
            eprintln!(
                "y = {y:+.3} m (distance {:.3} m): FM_τ = {fm_t:.2} A, FM_b = {fm_b:.1} A",
                0.25 - y
            );
        }
    }
    let d = last_positive.expect("some positive torque margin");
    assert!(d >= 0.45, "torque paradigm feasible only to {d} m");
}
