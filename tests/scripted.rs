//! `cargo test` runs the scripted tests (`emns test`) and every experiment in experiments/
//! with the shipped defaults (release-profile binary not required: the test profile
//! is optimised). Each experiment must complete with all its expectations holding.

mod common;

use common::emns;

#[test]
fn emns_test_runs_all_scripted_tests() {
    let state = std::env::temp_dir().join(format!("emns-scripted-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_emns"))
        .arg("test")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("EMNS_STATE_DIR", &state)
        .output()
        .expect("runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap_or("");
    assert!(
        out.status.success(),
        "emns test failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let passed: usize = last
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .expect("N passed");
    assert!(last.contains(" 0 failed, "), "{last}");
    assert!(passed >= 20, "at least 20 scripted tests, found {passed}");
}

#[test]
fn every_experiment_runs_and_its_expectations_hold() {
    // no flags: the shipped defaults (the bundled MSRL calibrations) must make every
    // experiment pass, on a fresh clone (no reference data needed)
    let mut n = 0;
    let mut entries: Vec<_> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/experiments"))
            .expect("experiments/")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
            .collect();
    entries.sort();
    for p in entries {
        let t = std::time::Instant::now();
        let (code, out, err) = emns(&["script", p.to_str().expect("utf8"), "--quiet"]);
        assert_eq!(code, 0, "{}: exit {code}\n{out}\n{err}", p.display());
        assert!(
            out.contains("0 failed") && out.contains("coils at zero: yes"),
            "{}: {out}",
            p.display()
        );
        eprintln!("{}: ok in {:.2} s", p.display(), t.elapsed().as_secs_f64());
        n += 1;
    }
    assert!(n >= 9, "one script per paper experiment ({n})");
}

#[test]
fn script_errors_name_the_line_and_end_with_the_coils_at_zero() {
    let d = std::env::temp_dir().join(format!("emns-script-err-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let cases = [
        ("runtime.rhai", "let a = rig().agent(\"a\");\na.release();\nwait(1.0);\nlet x = 1 / 0;\n", 2, "bad.rhai:4", "Division by zero"),
        ("loop.rhai", "let a = rig().agent(\"a\");\na.release();\nwait(0.5);\nlet n = 0;\nloop { n += 1; }\n", 2, "operations", "endless loop"),
        ("misspelled.rhai", "let a = rig().agent(\"a\");\na.relase();\n", 2, ":2", "unknown function `relase` (relase (Agent)) — did you mean `release`?"),
        ("undefined.rhai", "wait(1.0);\nprint(speed);\n", 2, ":2", "declare it with `let speed"),
        ("import.rhai", "import \"../secrets\" as s;\n", 2, "refused", "absolute paths or `..`"),
        ("abs_import.rhai", "import \"/etc/passwd\" as s;\n", 2, "refused", "absolute"),
        ("agent.rhai", "let a = rig().agent(\"b\");\n", 2, ":1", "unknown agent `b`"),
        ("paradigm.rhai", "rig().control(#{ paradigm: \"magnetic\" });\n", 2, ":1", "use \"torque\" or \"field\""),
        ("type.rhai", "wait(\"two\");\n", 2, ":1", "must be a number"),
        ("track.rhai", "rig().agent(\"a\").track(1.5);\n", 2, ":1", "expected a trajectory"),
        ("limits.rhai", "rig().limits(#{ max_current_a: 100 });\n", 2, ":1", "looser than the system's"),
        ("arity.rhai", "wait(1.0, 2.0);\n", 2, ":1", "wrong argument types for `wait`"),
        ("expect.rhai", "expect(false, \"this fails\");\n", 1, "this fails", "expectation"),
        ("trip.rhai", "let a = rig().agent(\"a\");\na.release();\nwait(0.5);\nrig().sim().push(a, 0.2, 0.0, 0.5);\nwait(5.0);\n", 1, "tripped", "stopped"),
    ];
    for (name, src, want_code, needle1, needle2) in cases {
        let f = d.join(name);
        std::fs::write(&f, src).expect("write");
        let (code, out, err) = emns(&["script", f.to_str().expect("utf8"), "--quiet"]);
        let all = format!("{out}\n{err}");
        assert_eq!(code, want_code, "{name}: {all}");
        let needle1 = needle1.replace("bad.rhai", name);
        assert!(
            all.contains(&needle1) && all.contains(needle2),
            "{name}: expected {needle1:?} and {needle2:?} in\n{all}"
        );
        assert!(out.contains("coils at zero: yes"), "{name}: {out}");
    }
}

#[test]
fn emns_check_validates_without_running() {
    let (code, out, err) = emns(&["check", "experiments/octomag_2x3d_circles.rhai"]);
    assert_eq!(code, 0, "{out}{err}");
    let d = std::env::temp_dir().join(format!("emns-check-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let f = d.join("syntax.rhai");
    std::fs::write(&f, "let x = ;\n").expect("write");
    let (code, _, err) = emns(&["check", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    assert!(err.contains("syntax.rhai:1"), "{err}");
    let f = d.join("api.rhai");
    std::fs::write(&f, "// setup: octomag-2x3d\nlet l = rig().agent(\"lefty\");\nrig().control(#{ paradigm: \"torqe\" });\nl.relase();\nwiat(1.0);\nrig().control(#{ allocation: \"onestep\" });\nprint(undefined_thing);\n").expect("write");
    let (code, _, err) = emns(&["check", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    // strict variables first (compile error), so fix it and check the API-level findings
    assert!(
        err.contains("api.rhai:7") && err.contains("undefined_thing"),
        "{err}"
    );
    std::fs::write(&f, "// setup: octomag-2x3d\nlet l = rig().agent(\"lefty\");\nrig().control(#{ paradigm: \"torqe\" });\nl.relase();\nwiat(1.0);\nrig().control(#{ allocation: \"onestep\" });\n").expect("write");
    let (code, _, err) = emns(&["check", f.to_str().expect("utf8")]);
    assert_eq!(code, 2);
    for want in [
        "api.rhai:2: unknown agent \"lefty\" — did you mean \"left\"",
        "api.rhai:3: unknown paradigm \"torqe\" — did you mean \"torque\"",
        "api.rhai:4: unknown function `relase` — did you mean `release`",
        "api.rhai:5: unknown function `wiat` — did you mean `wait`",
        "api.rhai:6: unknown allocation \"onestep\" — did you mean \"one_step\"",
    ] {
        assert!(err.contains(want), "missing {want:?} in\n{err}");
    }
    // every shipped experiment passes the check
    for e in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/experiments"))
        .expect("dir")
        .flatten()
    {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "rhai") {
            let (code, out, err) = emns(&["check", p.to_str().expect("utf8")]);
            assert_eq!(code, 0, "{}: {out}{err}", p.display());
        }
    }
}

#[test]
fn same_script_same_seed_same_bytes() {
    let d = std::env::temp_dir();
    let run = |seed: &str, tag: &str| {
        let csv = d.join(format!("emns-det-{}-{tag}.csv", std::process::id()));
        let (code, out, err) = emns(&[
            "script",
            "experiments/octomag_2x3d_opposite_polarities.rhai",
            "--quiet",
            "--seed",
            seed,
            "--csv",
            csv.to_str().expect("utf8"),
        ]);
        assert_eq!(code, 0, "{out}{err}");
        std::fs::read(&csv).expect("csv")
    };
    assert_eq!(run("3", "a"), run("3", "b"));
    assert_ne!(run("3", "a"), run("4", "c"));
}

fn script_file(name: &str, src: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("emns-rt-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    let f = d.join(name);
    std::fs::write(&f, src).expect("write");
    f
}

#[test]
fn realtime_runs_report_period_jitter_and_overruns() {
    let f = script_file("rt.rhai", "let a = rig().agent(\"a\");\na.release();\nwait(1.0);\nexpect_lt(a.stats(0.5).phi_max, deg(2.0), \"upright\");\n");
    let t = std::time::Instant::now();
    let (code, out, err) = emns(&["script", f.to_str().expect("utf8"), "--realtime", "--quiet"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        t.elapsed().as_secs_f64() >= 1.0,
        "real time takes real time"
    );
    assert!(
        out.contains("real time:") && out.contains("jitter p99") && out.contains("overruns"),
        "{out}"
    );
    assert!(out.contains("coils at zero: yes"));
}

fn interrupt(signals: usize) -> String {
    let f = script_file(
        &format!("long{signals}.rhai"),
        "let a = rig().agent(\"a\");\na.release();\nwait(30.0);\n",
    );
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["script", f.to_str().expect("utf8"), "--realtime", "--quiet"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    for _ in 0..signals {
        let _ = std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        std::thread::sleep(std::time::Duration::from_millis(40));
    }
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(1), "Ctrl-C is a stop, exit 1");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn ctrl_c_ramps_down_and_a_second_ctrl_c_zeroes_at_once() {
    let one = interrupt(1);
    assert!(
        one.contains("interrupted (Ctrl-C)")
            && one.contains("coils at zero: yes")
            && !one.contains("second stop request"),
        "{one}"
    );
    let two = interrupt(2);
    assert!(
        two.contains("second stop request") && two.contains("coils at zero: yes"),
        "{two}"
    );
}

#[test]
fn the_host_api_works_over_the_realtime_command_channel() {
    // every kind of host call (setters, getters, a controller redesign, a schedule, a
    // closure condition) runs as a job between ticks on the runtime thread; a fault the
    // runtime detects reaches the script as an error with the reason
    let f = script_file(
        "rt_api.rhai",
        "import \"emns/trajectories\" as traj;\n\
         let a = rig().agent(\"a\");\n\
         a.release();\n\
         a.integrator.enable();\n\
         expect(wait_until(|| rig().time() > 0.4, 2.0), \"wait_until sees runtime time\");\n\
         rig().control(#{ paradigm: \"torque\", allocation: \"two_step\" });\n\
         a.track(traj::circle(#{ amplitude: deg(0.5), freq_hz: 1.0 }));\n\
         mark(\"tracking\");\n\
         wait(0.6);\n\
         print(`t = ${rig().time()}`);\n\
         expect(a.integrator.is_enabled(), \"integrator on\");\n\
         expect_lt(a.stats(0.5).phi_max, deg(2.0), \"upright while tracking\");\n\
         rig().sim().push(a, 0.2, 0.0, 0.2);\n\
         wait(3.0);\n",
    );
    let (code, out, err) = emns(&["script", f.to_str().expect("utf8"), "--realtime"]);
    assert_eq!(code, 1, "the angle trip is a safety stop: {out}{err}");
    assert!(
        out.contains("rt_api.rhai:10: t = 1."),
        "print with file:line: {out}"
    );
    assert!(out.contains("expectations: 3 passed, 0 failed"), "{out}");
    assert!(
        err.contains("rt_api.rhai:14") && err.contains("angle"),
        "{err}"
    );
    assert!(out.contains("coils at zero: yes"), "{out}");
}

#[test]
fn print_and_debug_log_the_callers_file_and_line() {
    let f = script_file(
        "printing.rhai",
        "let a = rig().agent(\"a\");\nprint(\"text\");\nprint(42);\nprint(a);\ndebug(1.5);\n",
    );
    let (code, out, err) = emns(&["script", f.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{out}{err}");
    for needle in [
        "printing.rhai:2: text",
        "printing.rhai:3: 42",
        "printing.rhai:4: agent `a`",
        "printing.rhai:5: 1.5",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in {out}");
    }
}

#[test]
fn emns_test_filters_writes_junit_and_reports_skips_apart() {
    let dir = std::env::temp_dir().join(format!("emns-junit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let junit = dir.join("junit.xml");
    let run = |args: &[&str], env: &[(&str, &str)]| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_emns"));
        c.arg("test")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        c.env("EMNS_STATE_DIR", dir.join("state"));
        for (k, v) in env {
            c.env(k, v);
        }
        let out = c.output().expect("runs");
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let (code, out) = run(
        &[
            "--filter",
            "trajectories::",
            "--junit",
            junit.to_str().expect("utf8"),
            "--jobs",
            "2",
        ],
        &[],
    );
    assert_eq!(code, 0, "{out}");
    assert!(
        out.lines()
            .all(|l| !l.starts_with("ok ") || l.contains("trajectories::")),
        "{out}"
    );
    let xml = std::fs::read_to_string(&junit).expect("junit written");
    assert!(
        xml.starts_with("<?xml")
            && xml.contains("<testsuite name=\"tests/scripts/trajectories.rhai\""),
        "{xml}"
    );
    assert!(
        xml.contains("<testcase ") && !xml.contains("release_2x3d"),
        "{xml}"
    );
    // without reference data the reference test is skipped, said so, and not counted as passed
    let (code, out) = run(
        &["--filter", "reference::"],
        &[("EMNS_REFERENCE", "/nonexistent")],
    );
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("skip   reference::") && out.ends_with("0 passed, 0 failed, 1 skipped\n"),
        "{out}"
    );
}
