//! Bad input: one fixture per case in tests/fixtures/bad/, each error naming the file, the
//! line or key, and what to do. Calculator errors exit with code 2.

mod common;

use common::emns;
use emns::magnetics::system::System;
use emns::magnetics::yaml::load_mpem_yaml;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn yaml_error(name: &str) -> String {
    let e = load_mpem_yaml(&fixture(&format!("bad/{name}"))).expect_err("must be rejected");
    let msg = e.to_string();
    assert!(msg.contains(name), "message names the file: {msg}");
    assert!(msg.contains(" — "), "message says what to do: {msg}");
    msg
}

#[test]
fn the_good_fixture_loads() {
    let m = load_mpem_yaml(&fixture("good_two_coil.yaml")).expect("loads");
    assert_eq!(m.n_coils(), 2);
}

#[test]
fn missing_key() {
    let m = yaml_error("missing_key.yaml");
    assert!(
        m.contains("Coil_1.Src_0.Source_Position") && m.contains("missing required key"),
        "{m}"
    );
    assert!(m.contains("missing_key.yaml:23"), "line of the source: {m}");
}

#[test]
fn wrong_vector_length() {
    let m = yaml_error("wrong_length.yaml");
    assert!(
        m.contains("Coil_1.Src_0.Source_Position") && m.contains("expected 3 numbers, found 2"),
        "{m}"
    );
    assert!(m.contains("wrong_length.yaml:27"), "{m}");
}

#[test]
fn zero_direction() {
    let m = yaml_error("zero_direction.yaml");
    assert!(
        m.contains("Source_Direction") && m.contains("zero direction"),
        "{m}"
    );
    assert!(m.contains(":26"), "{m}");
}

#[test]
fn nan_and_inf() {
    let m = yaml_error("nan_value.yaml");
    assert!(
        m.contains("Coil_1.Src_0.B_Coeff[0]") && m.contains("not finite"),
        "{m}"
    );
    let m = yaml_error("inf_value.yaml");
    assert!(
        m.contains("Source_Position[0]") && m.contains("not finite"),
        "{m}"
    );
}

#[test]
fn coil_listed_but_absent() {
    let m = yaml_error("missing_coil.yaml");
    assert!(
        m.contains("Coil_2") && m.contains("no `Coil_2:` section"),
        "{m}"
    );
    assert!(
        m.contains("missing_coil.yaml:10"),
        "line of the Coil_List entry: {m}"
    );
}

#[test]
fn non_numeric_value() {
    let m = yaml_error("non_numeric.yaml");
    assert!(
        m.contains("Source_Position[1]") && m.contains("\"zero\""),
        "{m}"
    );
    assert!(m.contains(":18"), "{m}");
}

#[test]
fn both_coefficient_families() {
    let m = yaml_error("both_coeffs.yaml");
    assert!(m.contains("both A_Coeff and B_Coeff"), "{m}");
}

#[test]
fn coil_count_mismatch_between_system_and_yaml() {
    let e = System::load(&fixture("bad/coil_count_mismatch.toml")).expect_err("must be rejected");
    let m = e.to_string();
    assert!(
        m.contains("coil_count_mismatch.toml") && m.contains("3 coils") && m.contains("has 2"),
        "{m}"
    );
    assert!(m.contains("key `coils`") && m.contains("Coil_List"), "{m}");
}

#[test]
fn unknown_strategy_is_a_usage_error() {
    let f = fixture("bad/unknown_strategy.json");
    let (code, _, err) = emns(&["allocate", "--request", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown_strategy.json")
            && err.contains("three_step")
            && err.contains("one_step, torque_one_step"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

#[test]
fn singular_requests_are_explained() {
    for name in ["singular_request.json", "zero_moment.json"] {
        let f = fixture(&format!("bad/{name}"));
        let (code, _, err) = emns(&["allocate", "--request", f.to_str().expect("utf8")]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(name) && err.contains("singular request") && err.contains("rank"),
            "{err}"
        );
    }
}

#[test]
fn wrong_vector_in_a_request() {
    let f = fixture("bad/wrong_vector_request.json");
    let (code, _, err) = emns(&["allocate", "--request", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    assert!(
        err.contains("agents[0].magnet") && err.contains("expected [x, y, z]"),
        "{err}"
    );
}

#[test]
fn calculator_flag_errors_exit_2() {
    let (code, _, err) = emns(&["field", "--system", "octomag", "--at", "0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--at") && err.contains("expected 3"), "{err}");
    let (code, _, err) = emns(&["field", "--system", "nosuch", "--at", "0,0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("nosuch") && err.contains("octomag"), "{err}");
    let (code, _, err) = emns(&[
        "workspace",
        "--system",
        "octomag",
        "--paradigm",
        "torque",
        "--grid",
        "0,1,0,1,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--step"), "{err}");
    let bad = fixture("bad/missing_key.yaml");
    let (code, _, err) = emns(&[
        "field",
        "--calibration",
        bad.to_str().expect("utf8"),
        "--at",
        "0,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("missing_key.yaml:23"), "{err}");
}

#[test]
fn unknown_setup_and_agent() {
    let (code, _, err) = emns(&[
        "simulate",
        "--setup",
        "nosuch",
        "--paradigm",
        "torque",
        "--duration",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("nosuch") && err.contains("octomag-1x3d"),
        "{err}"
    );
    let f = fixture("bad/unknown_agent_setup.toml");
    let (code, _, err) = emns(&[
        "simulate",
        "--setup",
        f.to_str().expect("utf8"),
        "--paradigm",
        "torque",
        "--duration",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown_agent_setup.toml")
            && err.contains("agents[0].agent")
            && err.contains("nosuch_pendulum"),
        "{err}"
    );
}

#[test]
fn negative_mass_agent() {
    let f = fixture("bad/negative_mass_agent.toml");
    let (code, _, err) = emns(&[
        "lqr",
        "--agent",
        f.to_str().expect("utf8"),
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("negative_mass_agent.toml")
            && err.contains("joint_mass_kg")
            && err.contains("not physical"),
        "{err}"
    );
}

#[test]
fn paradigm_and_strategy_mismatch() {
    let (code, _, err) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--allocation",
        "field_alignment",
        "--duration",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("field_alignment")
            && err.contains("torque paradigm")
            && err.contains("one_step"),
        "{err}"
    );
    let (code, _, err) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "field",
        "--allocation",
        "one_step",
        "--duration",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("field paradigm"), "{err}");
}

#[test]
fn unstable_design_is_refused() {
    let (code, _, err) = emns(&[
        "lqr",
        "--agent",
        "octomag_pendulum",
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
        "--r",
        "1e-30",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unstable") && err.contains("R = 1e4"), "{err}");
    let (code, _, err) = emns(&[
        "lqr",
        "--agent",
        "octomag_pendulum",
        "--paradigm",
        "torque",
        "--rate-hz",
        "200",
        "--r",
        "-1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("R > 0"), "{err}");
}
