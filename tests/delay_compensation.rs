//! Delay compensation (issue 26) on the simulated rig, through the study machinery the shipped
//! studies use (`experiments/sweeps/latency_calibration_2x3d*.toml`): the 2×3D torque balance
//! with the true calibration's per-coil gains off by σ = 20 % stands at 40 ms of total loop
//! delay with the compensation and falls with the paper's controller; with the delay estimate
//! off by ±25 % it stands at 30 ms; at 0–5 ms the compensated controller is the paper's,
//! number for number.

mod common;

use emns::study::plan::Plan;
use emns::study::sweep::{run_one, RunRow};
use std::path::Path;

/// Every run of the plan `body` (a `[run]` table and axes; the 2×3D torque balance of the
/// shipped study is prepended).
fn study(name: &str, axes: &str) -> Vec<RunRow> {
    let dir = common::fresh_dir("delay", name);
    let path = dir.join("plan.toml");
    let text = format!(
        "[study]\nname = \"{name}\"\nseed = 1\n\n[run]\nkind = \"simulate\"\nsetup = \"octomag-2x3d\"\n\
         paradigm = \"torque\"\nduration_s = 12.0\nrelease_s = 0.5\njudge_from_s = 6.0\n\n{axes}"
    );
    std::fs::write(&path, text).expect("plan");
    let plan = Plan::load(Path::new(&path)).expect("the plan parses");
    let rows = (0..plan.n_runs())
        .map(|i| run_one(&plan, i, None))
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    rows
}

/// The level of `key` in a row.
fn level(r: &RunRow, key: &str) -> f64 {
    r.params
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, l)| l.num())
        .unwrap_or_else(|| panic!("{key} in {:?}", r.params))
}

fn describe(r: &RunRow) -> String {
    format!(
        "{:?}: {} (upright {:?}, p98 {:.3} A, end {:.2} s) {}",
        r.params, r.status, r.upright, r.p98_current_a, r.end_s, r.message
    )
}

#[test]
fn the_compensated_controller_stands_at_40_ms_where_the_papers_falls() {
    let rows = study(
        "forty",
        "[[axis]]\nkey = \"control.predictor\"\nvalues = [0, 1]\n\n\
         [[axis]]\nkey = \"control.interaction\"\nvalues = [0, 1]\n\n\
         [[axis]]\nkey = \"rig.delay_ms\"\nvalues = [40]\n\n\
         [[axis]]\nkey = \"calibration.gain_error\"\nvalues = [0.2]\n\n\
         [[axis]]\nkey = \"seed\"\nvalues = [1, 2]\n",
    );
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let (predict, cancel) = (
            level(r, "control.predictor") != 0.0,
            level(r, "control.interaction") != 0.0,
        );
        let upright = r.upright == Some(true);
        match (predict, cancel) {
            // the default: prediction and the agents' dipole torques cancelled
            (true, true) => assert!(upright, "{}", describe(r)),
            // the paper's controller, and the prediction alone: the unmodelled
            // magnet–magnet coupling over a 40 ms horizon brings both agents down
            (false, _) | (true, false) => assert!(!upright, "{}", describe(r)),
        }
    }
}

#[test]
fn a_delay_estimate_off_by_a_quarter_still_stands_at_30_ms() {
    let rows = study(
        "estimate",
        "[[axis]]\nkey = \"control.delay_error\"\nvalues = [-0.25, 0.25]\n\n\
         [[axis]]\nkey = \"rig.delay_ms\"\nvalues = [30]\n\n\
         [[axis]]\nkey = \"calibration.gain_error\"\nvalues = [0.0, 0.2]\n\n\
         [[axis]]\nkey = \"seed\"\nvalues = [1, 2]\n",
    );
    assert_eq!(rows.len(), 8);
    for r in &rows {
        assert_eq!(r.upright, Some(true), "{}", describe(r));
    }
}

#[test]
fn at_small_delays_the_compensated_controller_is_the_papers_number_for_number() {
    let rows = study(
        "small",
        "[[axis]]\nkey = \"control.predictor\"\nvalues = [0, 1]\n\n\
         [[axis]]\nkey = \"control.interaction\"\nvalues = [0, 1]\n\n\
         [[axis]]\nkey = \"rig.delay_ms\"\nvalues = [0, 5]\n\n\
         [[axis]]\nkey = \"seed\"\nvalues = [1]\n",
    );
    assert_eq!(rows.len(), 8);
    let paper: Vec<&RunRow> = rows
        .iter()
        .filter(|r| level(r, "control.predictor") == 0.0 && level(r, "control.interaction") == 0.0)
        .collect();
    for r in &rows {
        let twin = paper
            .iter()
            .find(|p| level(p, "rig.delay_ms") == level(r, "rig.delay_ms"))
            .expect("the paper's run at the same delay");
        assert_eq!(r.upright, Some(true), "{}", describe(r));
        assert_eq!(r.p98_current_a, twin.p98_current_a, "{}", describe(r));
        assert_eq!(r.rms_actuator_deg, twin.rms_actuator_deg, "{}", describe(r));
        assert_eq!(r.rms_pendulum_deg, twin.rms_pendulum_deg, "{}", describe(r));
        assert!(r.rms_actuator_deg.is_finite() && r.rms_actuator_deg > 0.0);
    }
}
