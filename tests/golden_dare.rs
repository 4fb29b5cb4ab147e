//! DARE and LQR gains against SciPy's solve_discrete_are (reference/dare/cases.json):
//! P and K to 1e-8 relative, and the closed-loop spectral radius.

mod common;

use emns::control::dare::{lqr_gain, solve_dare, spectral_radius};
use nalgebra::DMatrix;
use serde_json::Value;

fn mat(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("num"))
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

#[test]
fn scipy_cases_are_reproduced() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("dare/cases.json")).expect("read"))
            .expect("json");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(cases.len() >= 10);
    let mut worst: f64 = 0.0;
    for c in cases {
        let name = c["name"].as_str().expect("name");
        let (a, b, q, r) = (mat(&c["A"]), mat(&c["B"]), mat(&c["Q"]), mat(&c["R"]));
        let p = solve_dare(&a, &b, &q, &r).unwrap_or_else(|e| panic!("{name}: {e}"));
        let k = lqr_gain(&a, &b, &r, &p).expect("gain");
        let (pg, kg) = (mat(&c["P"]), mat(&c["K"]));
        let ep = (&p - &pg).norm() / pg.norm();
        let ek = (&k - &kg).norm() / kg.norm();
        worst = worst.max(ep).max(ek);
        assert!(ep < 1e-8, "{name}: P relative error {ep:e}");
        assert!(ek < 1e-8, "{name}: K relative error {ek:e}");
        let rho = spectral_radius(&(&a - &b * &k));
        let rho_g = c["closed_loop_spectral_radius"].as_f64().expect("rho");
        assert!(
            (rho - rho_g).abs() < 1e-8,
            "{name}: spectral radius {rho} vs {rho_g}"
        );
    }
    eprintln!("{} DARE cases, worst relative error {worst:e}", cases.len());
}
