//! A(p) against the golden values of the reference C++ MPEM implementation
//! (`reference/mpem/*_golden*.csv`), with the README's tolerance: |mine − golden| ≤
//! tol × the largest |component| of that coil's b (or g5) at that point; tol = 1e-10 for
//! OctoMag, 1e-12 otherwise. Offset columns are checked the same way.

mod common;

use emns::magnetics::yaml::load_mpem_yaml;

fn check(yaml: &str, csv: &str, tol: f64) -> f64 {
    let Some(dir) = common::reference_dir() else {
        return 0.0;
    };
    let model = load_mpem_yaml(&dir.join("mpem").join(yaml)).expect("calibration loads");
    let (header, rows) = common::read_csv(&dir.join("mpem").join(csv));
    let n = model.n_coils();
    let has_offset = header.iter().any(|h| h == "off_bx");
    assert_eq!(
        header.len(),
        3 + 8 * n + if has_offset { 8 } else { 0 },
        "{csv}: column count"
    );
    assert_eq!(
        has_offset,
        !model.offset.is_empty(),
        "{csv}: offset presence"
    );
    let mut worst: f64 = 0.0;
    for (ri, row) in rows.iter().enumerate() {
        let p = [row[0], row[1], row[2]];
        let a = model.actuation_matrix(&p);
        let mut groups: Vec<([f64; 8], [f64; 8])> = Vec::new();
        for j in 0..n {
            let mut mine = [0.0; 8];
            let mut gold = [0.0; 8];
            for k in 0..8 {
                mine[k] = a[(k, j)];
                gold[k] = row[3 + 8 * j + k];
            }
            groups.push((mine, gold));
        }
        if has_offset {
            let off = model.offset_field_gradient(&p);
            let mut gold = [0.0; 8];
            gold.copy_from_slice(&row[3 + 8 * n..3 + 8 * n + 8]);
            groups.push((off, gold));
        }
        for (gi, (mine, gold)) in groups.iter().enumerate() {
            let scale_b = gold[..3].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale_g = gold[3..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for k in 0..8 {
                let scale = if k < 3 { scale_b } else { scale_g };
                let err = (mine[k] - gold[k]).abs() / scale.max(1e-300);
                worst = worst.max(err);
                assert!(
                    err <= tol,
                    "{csv} row {} group {gi} entry {k}: mine {} golden {} (normalised error {err:e} > {tol:e})",
                    ri + 1,
                    mine[k],
                    gold[k]
                );
            }
        }
    }
    eprintln!(
        "{csv}: {} rows, worst normalised error {worst:e}",
        rows.len()
    );
    worst
}

#[test]
fn octomag_main() {
    check("OctoMag_Calibration.yaml", "octomag_mpem_golden.csv", 1e-10);
}

#[test]
fn octomag_holdout() {
    check(
        "OctoMag_Calibration.yaml",
        "octomag_mpem_golden_holdout.csv",
        1e-10,
    );
}

#[test]
fn octomag_wide() {
    check(
        "OctoMag_Calibration.yaml",
        "octomag_mpem_golden_wide.csv",
        1e-10,
    );
    check(
        "OctoMag_Calibration.yaml",
        "octomag_mpem_golden_wide_holdout.csv",
        1e-10,
    );
}

#[test]
fn navion() {
    check(
        "Navion_2-1_Calibration_25-05-2022.yaml",
        "navion_2-1_mpem_golden.csv",
        1e-12,
    );
    check(
        "Navion_2-1_Calibration_25-05-2022.yaml",
        "navion_2-1_mpem_golden_holdout.csv",
        1e-12,
    );
}

#[test]
fn cmag_with_offset() {
    check(
        "C_Mag_Calibration_06-25-2015.yaml",
        "cmag_2015_offset_mpem_golden.csv",
        1e-12,
    );
}

#[test]
fn synthetic_higher_order() {
    check(
        "Synthetic_HigherOrder_Test.yaml",
        "synthetic_higher_order_mpem_golden.csv",
        1e-12,
    );
}

#[test]
fn initial_guess_file_is_rejected_with_a_message_saying_so() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    let err = load_mpem_yaml(&dir.join("mpem/OctoMag_IC.yaml"))
        .expect_err("IC file is not a calibration");
    let msg = err.to_string();
    assert!(msg.contains("OctoMag_IC.yaml"), "{msg}");
    assert!(msg.contains("initial-guess"), "{msg}");
    assert!(msg.contains("Workspace_Dimensions"), "{msg}");
}
