//! Host calls with values that cannot work are script errors at the call (issue 15): the
//! message names the call and the fix, points at the caller's file:line, the run ends with
//! exit 2 and the coils at zero — instead of being accepted and caught later (a NaN setpoint
//! stopping the run as "non-finite value in the allocation", a 5 T field asking for 835 A,
//! an integrator warm start beyond its anti-windup bound, a negative stats window returning
//! silently, `wait(1e308)` running forever in lockstep).

use std::process::Command;

fn run(name: &str, call: &str, extra: &[&str]) -> (i32, String) {
    let d = std::env::temp_dir().join(format!("emns-hostapi-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let f = d.join(format!("{name}.rhai"));
    std::fs::write(
        &f,
        format!("let a = rig().agent(\"a\");\na.release();\nwait(0.5);\n{call}\nwait(0.5);\n"),
    )
    .expect("script");
    let o = Command::new(env!("CARGO_BIN_EXE_emns"))
        .arg("script")
        .arg(&f)
        .args(extra)
        .output()
        .expect("emns");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code().unwrap_or(-1), text)
}

fn refused(name: &str, call: &str, extra: &[&str], says: &[&str]) {
    let (code, text) = run(name, call, extra);
    assert_eq!(code, 2, "{name}: {text}");
    assert!(
        text.contains(&format!("{name}.rhai:4")),
        "{name}: the caller's line: {text}"
    );
    for s in says {
        assert!(text.contains(s), "{name}: `{s}` in {text}");
    }
    assert!(text.contains("coils at zero: yes"), "{name}: {text}");
    // refused at the call: the run never reached the allocation with it
    assert!(
        !text.contains("non-finite value in the allocation"),
        "{name}: {text}"
    );
}

#[test]
fn a_nan_setpoint_is_an_error_at_the_call() {
    refused(
        "nan_setpoint",
        "let nan = 0.0 / 0.0; a.setpoint(nan, 0.0);",
        &[],
        &["setpoint(alpha", "NaN is not a finite number"],
    );
}

#[test]
fn a_field_the_coils_cannot_produce_is_an_error_at_the_call() {
    refused(
        "five_tesla",
        "rig().control(#{ paradigm: \"field\", field_t: 5.0 });",
        &[],
        &[
            "field_t 5 T is more than the coils can produce",
            "mT with every coil at its limit",
        ],
    );
    // a field the coils can produce is accepted
    let (code, text) = run(
        "paper_field",
        "rig().control(#{ paradigm: \"field\", field_t: 0.025 });",
        &[],
    );
    assert_eq!(code, 0, "{text}");
}

#[test]
fn an_integrator_warm_start_beyond_the_anti_windup_bound_is_an_error_at_the_call() {
    refused(
        "windup",
        "a.integrator.set_value(#{ alpha: 1e9, beta: 0.0 });",
        &[],
        &["beyond the anti-windup bound"],
    );
}

#[test]
fn a_negative_stats_window_is_an_error_at_the_call() {
    refused(
        "stats_window",
        "a.stats(-5.0);",
        &[],
        &["stats(-5)", "positive number of seconds"],
    );
}

#[test]
fn no_wait_runs_past_the_maximum_duration() {
    refused(
        "wait_forever",
        "wait(1e308);",
        &[],
        &["maximum duration of 86400 s", "--max-duration"],
    );
    refused(
        "wait_past_max",
        "wait(5.0);",
        &["--max-duration", "3"],
        &["wait(5)", "maximum duration of 3 s"],
    );
    refused(
        "wait_until_forever",
        "wait_until(|| false, 1e9);",
        &[],
        &["wait_until", "maximum duration"],
    );
}
