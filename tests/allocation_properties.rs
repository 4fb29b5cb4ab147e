//! Allocation invariants (paper appendices C–D) on ≥ 300 random poses with the real OctoMag
//! calibration (the bundled calibrations/msrl/OctoMag_Calibration.yaml).

mod common;

use emns::allocation::linalg::Mat;
use emns::allocation::{AgentTask, Allocation, Allocator, SaturationPolicy, TorqueTask};
use emns::magnetics::yaml::load_mpem_yaml;
use emns::magnetics::FieldModel;
use emns::plant::kinematics::{dipole_axis, magnet_position};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

const POSES: usize = 400;

fn octomag() -> Option<FieldModel> {
    Some(load_mpem_yaml(&common::bundled("OctoMag_Calibration.yaml")).expect("loads"))
}

fn random_task(rng: &mut impl Rng, max_angle: f64) -> TorqueTask {
    let alpha = rng.gen_range(-max_angle..max_angle);
    let beta = rng.gen_range(-max_angle..max_angle);
    let lever = rng.gen_range(0.015..0.04);
    let pivot = Vector3::new(
        rng.gen_range(-0.008..0.008),
        rng.gen_range(-0.008..0.008),
        -lever + rng.gen_range(-0.003..0.003),
    );
    let sign = if rng.gen_bool(0.8) { 1.0 } else { -1.0 };
    TorqueTask {
        magnet_m: magnet_position(&pivot, lever, alpha, beta),
        alpha,
        beta,
        lever_m: lever,
        moment_am2: sign * rng.gen_range(0.5..2.0),
        torque_body_nm: [rng.gen_range(-0.01..0.01), rng.gen_range(-0.01..0.01)],
    }
}

fn run(
    alloc: &mut Allocator,
    model: &FieldModel,
    t: &TorqueTask,
    policy: SaturationPolicy,
    lim: f64,
) -> Allocation {
    let mut out = Allocation::default();
    alloc
        .allocate(
            model,
            &[AgentTask::Torque(*t)],
            &vec![lim; model.n_coils()],
            policy,
            &mut out,
        )
        .expect("allocates");
    out
}

#[test]
fn one_step_torque_only_never_exceeds_two_step_and_the_closed_form_holds() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let mut one = Allocator::by_name("torque_one_step").expect("strategy");
    let mut two = Allocator::by_name("two_step").expect("strategy");
    let n = model.n_coils();
    let mut worst_rel: f64 = 0.0;
    for _ in 0..POSES {
        let t = random_task(&mut rng, 0.5);
        let i1 = run(&mut one, &model, &t, SaturationPolicy::Report, 1e9);
        let i2 = run(&mut two, &model, &t, SaturationPolicy::Report, 1e9);
        assert!(
            i1.norm2_a <= i2.norm2_a * (1.0 + 1e-12),
            "one-step {} > two-step {}",
            i1.norm2_a,
            i2.norm2_a
        );
        // appendix D: ‖i1‖² = ‖i2‖² − ((A_b^† b)ᵀ(A_b^† m))² / ‖A_b^† m‖², b = M_b^† τ
        let p = [t.magnet_m[0], t.magnet_m[1], t.magnet_m[2]];
        let a = model.actuation_matrix(&p);
        let mut ab = Mat::zeros(3, n);
        for r in 0..3 {
            for c in 0..n {
                ab.set(r, c, a[(r, c)]);
            }
        }
        let mut abp = Mat::default();
        ab.pinv_into(1e-12, &mut abp);
        let m = t.moment_am2 * dipole_axis(t.alpha, t.beta);
        let tau = emns::plant::kinematics::rotation_t(t.alpha, t.beta)
            * Vector3::new(t.torque_body_nm[0], t.torque_body_nm[1], 0.0);
        let b = tau.cross(&m) / m.norm_squared();
        let mut ib = vec![0.0; n];
        let mut im = vec![0.0; n];
        abp.mul_vec(b.as_slice(), &mut ib);
        abp.mul_vec(m.as_slice(), &mut im);
        let dot: f64 = ib.iter().zip(&im).map(|(x, y)| x * y).sum();
        let mm: f64 = im.iter().map(|x| x * x).sum();
        let predicted = i2.norm2_a.powi(2) - dot * dot / mm;
        let rel = (i1.norm2_a.powi(2) - predicted).abs() / i2.norm2_a.powi(2);
        worst_rel = worst_rel.max(rel);
        assert!(rel < 1e-9, "closed form off by {rel:e}");
        // two-step field ⟂ m
        let bf = Vector3::from_column_slice(&i2.agents[0].field_t);
        assert!(
            bf.dot(&m).abs() <= 1e-9 * bf.norm() * m.norm(),
            "two-step field not ⟂ m"
        );
    }
    eprintln!("closed-form relation worst relative error {worst_rel:e}");
}

#[test]
fn one_step_reproduces_the_torque_and_body_frame_tasks_are_always_feasible() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let mut full = Allocator::by_name("one_step").expect("strategy");
    let mut torque_only = Allocator::by_name("torque_one_step").expect("strategy");
    for _ in 0..POSES {
        // appendix C: any orientation, not only near upright
        let t = random_task(&mut rng, 1.5);
        let o = run(&mut full, &model, &t, SaturationPolicy::Report, 1e9);
        assert!(
            o.residual_relative < 1e-9,
            "one_step residual {:e}",
            o.residual_relative
        );
        assert!(!o.rank_deficient());
        let o = run(&mut torque_only, &model, &t, SaturationPolicy::Report, 1e9);
        assert!(
            o.residual_relative < 1e-9,
            "torque_one_step residual {:e}",
            o.residual_relative
        );
        // the achieved torque has no component along m (it cannot)
        let m = dipole_axis(t.alpha, t.beta);
        let tau = Vector3::from_column_slice(&o.agents[0].torque_nm);
        assert!(tau.dot(&m).abs() < 1e-12 * tau.norm().max(1e-30));
    }
}

#[test]
fn one_step_two_agents_reproduces_both_torques() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut alloc = Allocator::by_name("one_step").expect("strategy");
    for _ in 0..POSES {
        let mut a = random_task(&mut rng, 0.3);
        let mut b = random_task(&mut rng, 0.3);
        a.magnet_m[0] -= 0.0325;
        b.magnet_m[0] += 0.0325;
        let mut out = Allocation::default();
        alloc
            .allocate(
                &model,
                &[AgentTask::Torque(a), AgentTask::Torque(b)],
                &[1e9; 8],
                SaturationPolicy::Report,
                &mut out,
            )
            .expect("allocates");
        assert!(out.residual_relative < 1e-9, "{:e}", out.residual_relative);
    }
}

#[test]
fn multi_step_variants_never_beat_one_step() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut one = Allocator::by_name("one_step").expect("strategy");
    let mut others: Vec<Allocator> = ["multi_step", "multi_step_a_jm", "multi_step_ma_j"]
        .iter()
        .map(|n| Allocator::by_name(n).expect("strategy"))
        .collect();
    for _ in 0..POSES {
        let t = random_task(&mut rng, 0.3);
        let o1 = run(&mut one, &model, &t, SaturationPolicy::Report, 1e9);
        for alloc in others.iter_mut() {
            let o = run(alloc, &model, &t, SaturationPolicy::Report, 1e9);
            assert!(
                o.residual_relative < 1e-6,
                "{} does not achieve the torque: {:e}",
                alloc.strategy().name(),
                o.residual_relative
            );
            assert!(
                o1.norm2_a <= o.norm2_a * (1.0 + 1e-9),
                "{}: {} < one-step {}",
                alloc.strategy().name(),
                o.norm2_a,
                o1.norm2_a
            );
        }
    }
}

#[test]
fn box_policy_respects_limits_equals_unconstrained_inside_and_satisfies_kkt() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let mut alloc = Allocator::by_name("one_step").expect("strategy");
    let mut n_active = 0;
    let mut n_infeasible = 0;
    for k in 0..POSES {
        let mut t = random_task(&mut rng, 0.3);
        let lim = 2.0;
        // scale the torque so that the unconstrained solution is below, just above and far
        // above the limit: the box is then inactive, active-but-feasible, or infeasible
        let base = run(&mut alloc, &model, &t, SaturationPolicy::Report, lim);
        let gain = [0.8, 1.1, 1.3, 1.6, 2.5, 6.0][k % 6] * lim / base.norm_inf_a;
        t.torque_body_nm = [t.torque_body_nm[0] * gain, t.torque_body_nm[1] * gain];
        let free = run(&mut alloc, &model, &t, SaturationPolicy::Report, lim);
        let o = run(&mut alloc, &model, &t, SaturationPolicy::Box, lim);
        for c in 0..8 {
            assert!(
                o.currents_a[c].abs() <= lim * (1.0 + 1e-12),
                "coil {c}: {}",
                o.currents_a[c]
            );
        }
        if free.norm_inf_a <= lim {
            for c in 0..8 {
                assert_eq!(o.currents_a[c], free.currents_a[c]);
            }
            assert!(!o.any_saturated());
            continue;
        }
        assert!(o.any_saturated(), "saturation is reported");
        if o.infeasible {
            n_infeasible += 1;
            // certificate of infeasibility: d = t − K i* separates t from the attainable
            // zonotope K·box, i.e. dᵀt > max_{|i|≤ī} dᵀK i = Σ_k ī |(Kᵀd)_k| ≈ dᵀK i*.
            let kmat = alloc.task_matrix().clone();
            let tt = alloc.task_target().to_vec();
            let mut ki = vec![0.0; kmat.rows()];
            kmat.mul_vec(&o.currents_a, &mut ki);
            let d: Vec<f64> = tt.iter().zip(&ki).map(|(a, b)| a - b).collect();
            let mut ktd = vec![0.0; 8];
            kmat.mul_t_vec(&d, &mut ktd);
            let support: f64 = ktd.iter().map(|v| lim * v.abs()).sum();
            let dt: f64 = d.iter().zip(&tt).map(|(a, b)| a * b).sum();
            let dki: f64 = d.iter().zip(&ki).map(|(a, b)| a * b).sum();
            assert!(
                dt > support,
                "fallback claimed infeasible but dᵀt {dt:e} ≤ support {support:e}"
            );
            assert!(
                (support - dki).abs() <= 1e-6 * support.abs(),
                "fallback is not the least-squares point"
            );
            continue;
        }
        n_active += 1;
        // feasible: the task is met exactly and the norm can only grow vs unconstrained
        assert!(
            o.residual_relative < 1e-8,
            "box residual {:e}",
            o.residual_relative
        );
        assert!(o.norm2_a >= free.norm2_a * (1.0 - 1e-12));
        // KKT: i_F = −K_Fᵀ ν on free coils; multipliers of the bounds have the right sign
        let kmat = alloc.task_matrix().clone();
        let free_cols: Vec<usize> = (0..8).filter(|&c| !o.saturated[c]).collect();
        let mut kf = Mat::zeros(kmat.rows(), free_cols.len());
        for r in 0..kmat.rows() {
            for (j, &c) in free_cols.iter().enumerate() {
                kf.set(r, j, kmat.get(r, c));
            }
        }
        let mut kfp = Mat::default();
        kf.pinv_into(1e-12, &mut kfp);
        let i_f: Vec<f64> = free_cols.iter().map(|&c| o.currents_a[c]).collect();
        let mut nu = vec![0.0; kmat.rows()];
        kfp.mul_t_vec(&i_f, &mut nu);
        nu.iter_mut().for_each(|v| *v = -*v);
        // stationarity on the free coils
        for (j, &c) in free_cols.iter().enumerate() {
            let ktn: f64 = (0..kmat.rows()).map(|r| kmat.get(r, c) * nu[r]).sum();
            assert!(
                (i_f[j] + ktn).abs() < 1e-8 * lim,
                "stationarity on coil {c}"
            );
        }
        for c in 0..8 {
            if !o.saturated[c] {
                continue;
            }
            let ktn: f64 = (0..kmat.rows()).map(|r| kmat.get(r, c) * nu[r]).sum();
            let mu = if o.currents_a[c] > 0.0 {
                -(o.currents_a[c] + ktn)
            } else {
                o.currents_a[c] + ktn
            };
            assert!(
                mu >= -1e-8 * lim,
                "bound multiplier of coil {c} has the wrong sign: {mu}"
            );
        }
    }
    eprintln!("box: {n_active} feasible active-set cases, {n_infeasible} infeasible fallbacks");
    assert!(
        n_active > 20 && n_infeasible > 5,
        "the test exercises both branches ({n_active}, {n_infeasible})"
    );
}

#[test]
fn clip_and_scale_are_reported_and_bounded() {
    let Some(model) = octomag() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut alloc = Allocator::by_name("one_step").expect("strategy");
    let mut t = random_task(&mut rng, 0.2);
    t.torque_body_nm = [0.5, -0.4];
    let free = run(&mut alloc, &model, &t, SaturationPolicy::Report, 1.0);
    assert!(free.any_saturated() && free.norm_inf_a > 1.0);
    let clip = run(&mut alloc, &model, &t, SaturationPolicy::Clip, 1.0);
    let scale = run(&mut alloc, &model, &t, SaturationPolicy::Scale, 1.0);
    assert!(clip.norm_inf_a <= 1.0 && scale.norm_inf_a <= 1.0 + 1e-12);
    assert_eq!(clip.saturation_flags(), free.saturation_flags());
    let s = scale.currents_a[0] / free.currents_a[0];
    for c in 0..8 {
        assert!(
            (scale.currents_a[c] - s * free.currents_a[c]).abs() < 1e-12,
            "scale keeps the direction"
        );
    }
}
