//! Commanded and actual coil currents are different numbers and emns says which it shows
//! (issue 26, part 3): the simulated rig rehearsing a board that measures no currents
//! (`--unmeasured-currents`) makes every shipped current expectation take its commanded
//! branch and pass; `stats()` then gives the commands for both; a clamp the actual currents
//! hide is in the preflight envelope; the recording says whether the currents were measured.

mod common;
use common::emns;

/// The shipped experiments with a current expectation, and the words of its commanded branch.
const CHECKED: &[(&str, &str)] = &[
    ("octomag_2x3d_circles.rhai", "commanded |i| ≤ 2.0 A"),
    ("octomag_2x3d_async_circles.rhai", "commanded |i| ≤ 2.0 A"),
    (
        "octomag_2x3d_opposite_polarities.rhai",
        "commanded |i| ≤ 2.0 A",
    ),
    (
        "octomag_single_torque.rhai",
        "largest commanded coil current",
    ),
    ("octomag_single_field.rhai", "the commanded current"),
];

#[test]
fn every_shipped_current_expectation_checks_the_commands_where_none_are_measured_and_passes() {
    for (file, words) in CHECKED {
        let path = format!("experiments/{file}");
        // measured (the default): the actual branch
        let (code, out, err) = emns(&["script", &path]);
        assert_eq!(code, 0, "{file}: {out}{err}");
        assert!(
            !out.contains(words),
            "{file} took its commanded branch:\n{out}"
        );
        // not measured: the commanded branch, passing
        let (code, out, err) = emns(&["script", &path, "--unmeasured-currents"]);
        assert_eq!(code, 0, "{file} --unmeasured-currents: {out}{err}");
        let line = out
            .lines()
            .find(|l| l.contains(words))
            .unwrap_or_else(|| panic!("{file}: no `{words}` expectation:\n{out}"));
        assert!(line.contains("pass "), "{file}: {line}");
        assert!(
            !out.contains("actual |i|") && !out.contains("largest actual"),
            "{file}: an actual-current expectation on a backend without measured currents:\n{out}"
        );
    }
}

#[test]
fn without_measured_currents_stats_give_the_commands_and_the_recording_says_so() {
    let dir = common::fresh_dir("honest-currents", "unmeasured");
    let script = dir.join("s.rhai");
    std::fs::write(
        &script,
        "// setup: octomag-2x3d\n\
         let rig = rig();\n\
         let l = rig.agent(\"left\");\n\
         l.release();\n\
         wait(3.0);\n\
         let s = l.stats(2.0);\n\
         print(`measured ${s.currents_measured} actual ${s.current_max_a} commanded ${s.command_max_a}`);\n\
         expect(!s.currents_measured, \"the rig says it measures none\");\n\
         expect(s.current_max_a == s.command_max_a, \"the commands stand in for the actual currents\");\n\
         expect(s.current_p98_a == s.command_p98_a, \"p98 likewise\");\n",
    )
    .expect("script");
    let rec = dir.join("u.mcap");
    let (code, out, err) = emns(&[
        "script",
        script.to_str().expect("utf8"),
        "--unmeasured-currents",
        "--record",
        rec.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("expectations: 3 passed, 0 failed"), "{out}");
    let (code, ins, err) = emns(&["inspect", rec.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    assert!(ins.contains("currents_measured = false"), "{ins}");
    assert!(
        ins.contains("backend = simulated rig (no measured currents: the commands stand in)"),
        "{ins}"
    );
    assert!(
        ins.contains("coils, commanded: largest |i|")
            && ins.contains("coils, actual (drivers' output): not measured"),
        "{ins}"
    );
    // the same script on the measuring rig: the drivers lag, their peak is below the command's
    let (code, out, err) = emns(&["script", script.to_str().expect("utf8")]);
    assert_eq!(code, 1, "{out}{err}");
    let line = out
        .lines()
        .find(|l| l.contains("measured true"))
        .expect("print");
    let num = |key: &str| -> f64 {
        line.split(key)
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {line}"))
    };
    assert!(num("actual ") < num("commanded "), "{line}");
}

#[test]
fn the_option_belongs_to_the_simulated_rig() {
    let (code, _, err) = emns(&[
        "script",
        "experiments/octomag_single_torque.rhai",
        "--unmeasured-currents",
        "--rig",
        "udp:127.0.0.1:9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--unmeasured-currents: the simulated rig's option"),
        "{err}"
    );
}

#[test]
fn the_envelope_shows_a_clamp_the_actual_currents_hide() {
    // the offset phases: one tick commands 16.4 A on coil 1 (clamped at 16 A) where the
    // drivers reach 8.9 A — the coil is at the limit by its command
    let (code, out, err) = emns(&[
        "check",
        "experiments/offset_compensation_phases.rhai",
        "--preflight",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let coil1 = out
        .lines()
        .find(|l| l.trim_start().starts_with("1 "))
        .unwrap_or_else(|| panic!("no coil 1 row:\n{out}"));
    let v: Vec<f64> = coil1
        .split_whitespace()
        .take(6)
        .filter_map(|x| x.parse().ok())
        .collect();
    // coil, commanded max, p98, actual max, p98, limit
    assert_eq!(v.len(), 6, "{coil1}");
    assert_eq!(v[1], 16.0, "{coil1}");
    assert!(v[3] < 0.6 * v[5], "{coil1}");
    assert!(coil1.ends_with("← at the limit"), "{coil1}");
    assert!(
        out.contains("largest: commanded 16.000 A, actual 8.900 A"),
        "{out}"
    );
}
