//! Point-dipole field, gradient and dipole–dipole force/torque against magpylib
//! (reference/dipole/), with the README's tolerances relative to the row's
//! largest component: field 1e-9, gradient 1e-6, force 1e-5, torque 1e-9.

mod common;

use emns::magnetics::dipole::{dipole_field_gradient, dipole_pair_force_torque};
use nalgebra::Vector3;

fn v(r: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(r[i], r[i + 1], r[i + 2])
}

fn rel(mine: &[f64], gold: &[f64]) -> f64 {
    let scale = gold.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    mine.iter()
        .zip(gold)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn field_and_gradient_match_magpylib() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    let (h, rows) = common::read_csv(&dir.join("dipole/dipole_field_golden.csv"));
    assert_eq!(h[9], "bx");
    let (mut wb, mut wg) = (0.0f64, 0.0f64);
    for r in &rows {
        let (b, g) = dipole_field_gradient(&v(r, 0), &v(r, 3), &v(r, 6));
        let eb = rel(b.as_slice(), &r[9..12]);
        let gm: Vec<f64> = (0..9).map(|k| g[(k / 3, k % 3)]).collect();
        let eg = rel(&gm, &r[12..21]);
        assert!(eb < 1e-9, "field {eb:e}");
        assert!(eg < 1e-6, "gradient {eg:e}");
        wb = wb.max(eb);
        wg = wg.max(eg);
    }
    eprintln!(
        "dipole field worst {wb:e}, gradient worst {wg:e} over {} rows",
        rows.len()
    );
}

#[test]
fn pair_force_and_torque_match_magpylib() {
    let Some(dir) = common::reference_dir() else {
        return;
    };
    let (_, rows) = common::read_csv(&dir.join("dipole/dipole_pair_ft_golden.csv"));
    let (mut wf, mut wt) = (0.0f64, 0.0f64);
    for r in &rows {
        let (f, t) = dipole_pair_force_torque(&v(r, 0), &v(r, 3), &v(r, 6), &v(r, 9));
        let ef = rel(f.as_slice(), &r[12..15]);
        let et = rel(t.as_slice(), &r[15..18]);
        assert!(ef < 1e-5, "force {ef:e}");
        assert!(et < 1e-9, "torque {et:e}");
        wf = wf.max(ef);
        wt = wt.max(et);
    }
    eprintln!(
        "dipole pair force worst {wf:e}, torque worst {wt:e} over {} rows",
        rows.len()
    );
}
