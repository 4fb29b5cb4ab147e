//! Analytical identities of the field model (Maxwell: symmetric, traceless gradient; the
//! analytic gradient equals finite differences of the field; superposition in current),
//! on the real calibrations, the synthetic higher-order file and the nominal systems.

mod common;

use emns::config::discovery::find_system;
use emns::magnetics::yaml::load_mpem_yaml;
use emns::magnetics::FieldModel;
use rand::{Rng, SeedableRng};

fn models() -> Vec<(String, FieldModel)> {
    let mut v = vec![
        (
            "nominal octomag".to_string(),
            find_system("octomag-nominal").expect("ships").field,
        ),
        (
            "nominal navion".to_string(),
            find_system("navion-nominal").expect("ships").field,
        ),
    ];
    for f in [
        "OctoMag_Calibration.yaml",
        "Navion_2-1_Calibration_25-05-2022.yaml",
        "C_Mag_Calibration_06-25-2015.yaml",
    ] {
        v.push((
            f.to_string(),
            load_mpem_yaml(&common::bundled(f)).expect("loads"),
        ));
    }
    if let Some(dir) = common::reference_dir() {
        let f = "Synthetic_HigherOrder_Test.yaml";
        v.push((
            f.to_string(),
            load_mpem_yaml(&dir.join("mpem").join(f)).expect("loads"),
        ));
    }
    v
}

#[test]
fn gradient_is_symmetric_traceless_and_the_derivative_of_the_field() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for (name, m) in models() {
        for _ in 0..40 {
            let p = [
                rng.gen_range(-0.03..0.03),
                rng.gen_range(-0.03..0.03),
                rng.gen_range(-0.03..0.03),
            ];
            for j in 0..m.n_coils() {
                let (_, g) = m.coil_field_and_gradient(j, &p);
                let scale = g.abs().max();
                assert!(
                    (g - g.transpose()).abs().max() <= 1e-9 * scale,
                    "{name} coil {j}: not symmetric"
                );
                assert!(
                    g.trace().abs() <= 1e-9 * scale,
                    "{name} coil {j}: trace {}",
                    g.trace()
                );
                let h = 1e-6;
                for k in 0..3 {
                    let (mut pp, mut pm) = (p, p);
                    pp[k] += h;
                    pm[k] -= h;
                    let (bp, _) = m.coil_field_and_gradient(j, &pp);
                    let (bm, _) = m.coil_field_and_gradient(j, &pm);
                    let fd = (bp - bm) / (2.0 * h);
                    for i in 0..3 {
                        assert!(
                            (fd[i] - g[(i, k)]).abs() <= 1e-5 * scale,
                            "{name} coil {j}: ∂b{i}/∂x{k} fd {} vs {}",
                            fd[i],
                            g[(i, k)]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn superposition_in_current() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    for (name, m) in models() {
        let n = m.n_coils();
        let p = [0.004, -0.007, 0.002];
        let i1: Vec<f64> = (0..n).map(|_| rng.gen_range(-5.0..5.0)).collect();
        let i2: Vec<f64> = (0..n).map(|_| rng.gen_range(-5.0..5.0)).collect();
        let i12: Vec<f64> = i1.iter().zip(&i2).map(|(a, b)| a + b).collect();
        let (b0, g0) = m.field_at(&p, &vec![0.0; n]);
        let (b1, g1) = m.field_at(&p, &i1);
        let (b2, g2) = m.field_at(&p, &i2);
        let (b12, g12) = m.field_at(&p, &i12);
        assert!(
            (b12 - (b1 + b2 - b0)).norm() <= 1e-12 * b12.norm().max(1e-12),
            "{name}"
        );
        assert!(
            (g12 - (g1 + g2 - g0)).norm() <= 1e-12 * g12.norm().max(1e-12),
            "{name}"
        );
        // and A(p) i equals the field (offset excluded)
        let a = m.actuation_matrix(&p);
        for r in 0..3 {
            let ai: f64 = (0..n).map(|c| a[(r, c)] * i1[c]).sum();
            assert!(
                (ai - (b1[r] - b0[r])).abs() <= 1e-12 * b1.norm().max(1e-12),
                "{name}"
            );
        }
    }
}
