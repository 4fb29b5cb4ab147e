//! Recording (issue 5): MCAP written by `emns script|simulate --record`, read back by
//! `emns inspect|plot|export|replay|recover`. Checks: every channel and one
//! `/coils/command` per tick; lockstep determinism of message contents; the offline
//! replay reproduces the recorded one-step currents to 1e-12 and two-step needs at least
//! as much current at every tick; export equals `--csv`; a SIGKILLed real-time run loses
//! at most ~1.5 s after `emns recover`; errors of bad input; every exit path finalizes
//! the recording.

mod common;
use common::emns;
use emns::record::reader::Log;
use emns::record::replay;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("rec", name)
}

fn script(name: &str, src: &str) -> PathBuf {
    let f = tmp(name);
    std::fs::write(&f, src).expect("write");
    f
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

const TWO: &str = "// setup: octomag-2x3d\n\
    let l = rig().agent(\"left\");\n\
    let r = rig().agent(\"right\");\n\
    l.release();\n\
    r.release();\n\
    l.integrator.enable();\n\
    r.integrator.enable();\n\
    mark(\"balancing\");\n\
    wait(2.0);\n\
    print(\"pushing right\");\n\
    rig().sim().push(r, 0.05, 0.0, 0.3);\n\
    wait(1.5);\n";

#[test]
fn a_recorded_run_has_every_channel_one_command_per_tick_and_its_metadata() {
    let f = script("two.rhai", TWO);
    let out = tmp("two.mcap");
    let (code, o, e) = emns(&["script", s(&f), "--record", s(&out), "--quiet"]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(o.contains("0 samples dropped"), "{o}");
    let log = Log::read(&out).expect("reads");
    assert!(log.complete && log.damage.is_none(), "{:?}", log.damage);
    let counts = log.counts();
    let n = |topic: &str| counts[&log.topic_id(topic).expect(topic)];
    let ticks = n("/loop");
    // 3.5 s of ticks at 200 Hz plus the 0.25 s stop ramp
    assert!((700..=760).contains(&ticks), "{ticks} ticks");
    for t in [
        "/agent/left/state",
        "/agent/left/setpoint",
        "/agent/left/control",
        "/agent/right/state",
        "/agent/right/setpoint",
        "/agent/right/control",
        "/coils/command",
        "/coils/measured",
        "/allocation",
    ] {
        assert_eq!(n(t), ticks, "{t}: one message per tick");
    }
    assert!(n("/safety") > ticks / 25, "periodic safety state");
    let ev = log.json("/events").expect("events");
    let kinds: Vec<&str> = ev.iter().filter_map(|m| m["kind"].as_str()).collect();
    for k in ["mark", "release", "safety"] {
        assert!(kinds.contains(&k), "{k} in {kinds:?}");
    }
    // the pushed agent trips; the event is on /safety and /events
    let safety = log.json("/safety").expect("safety");
    assert!(
        safety.iter().any(|m| m["event"]
            .as_str()
            .unwrap_or("")
            .contains("agent right tripped")),
        "angle trip recorded"
    );
    let logs = log.json("/script/log").expect("log");
    let p = logs
        .iter()
        .find(|m| m["message"] == "pushing right")
        .expect("print recorded");
    assert_eq!(p["line"], 10);
    assert!(p["file"].as_str().unwrap_or("").ends_with("two.rhai"));
    assert_eq!(
        log.channels[&log.topic_id("/script/log").expect("log")].schema_name,
        "foxglove.Log"
    );
    let src = &log.meta("emns.script").expect("script meta")["source"];
    assert_eq!(src, TWO);
    let run = log.meta("emns.run").expect("run meta");
    for k in [
        "emns_version",
        "git_revision",
        "host",
        "seed",
        "cli_args",
        "start_time_unix_ns",
    ] {
        assert!(run.contains_key(k), "emns.run has {k}");
    }
    let end = log.meta("emns.end").expect("end meta");
    assert_eq!(end["ticks_recorded"], ticks.to_string());
    assert_eq!(end["samples_dropped"], "0");
    assert!(log.meta("emns.setup").expect("setup")["setup_toml"].contains("left"));
    // inspect reads it
    let (code, o, e) = emns(&["inspect", s(&out)]);
    assert_eq!(code, 0, "{e}");
    assert!(
        o.contains("/coils/command") && o.contains("agent right tripped"),
        "{o}"
    );
}

#[test]
fn lockstep_recordings_are_deterministic_for_a_seed() {
    let f = script("det.rhai", TWO);
    let contents = |name: &str, seed: &str| {
        let out = tmp(name);
        let (code, o, e) = emns(&[
            "script",
            s(&f),
            "--record",
            s(&out),
            "--seed",
            seed,
            "--quiet",
        ]);
        assert_eq!(code, 0, "{o}{e}");
        let log = Log::read(&out).expect("reads");
        log.messages()
            .expect("messages")
            .map(|m| {
                (
                    log.channels[&m.channel].topic.clone(),
                    m.log_time_ns,
                    m.data.clone(),
                )
            })
            .collect::<Vec<_>>()
    };
    let a = contents("det_a.mcap", "7");
    assert_eq!(a, contents("det_b.mcap", "7"), "same seed, same messages");
    assert_ne!(a, contents("det_c.mcap", "8"), "another seed differs");
}

fn replay_case(
    name: &str,
    script_path: &Path,
    strategy_ge: Option<&str>,
    calibration: Option<&Path>,
) {
    let out = tmp(&format!("{name}.mcap"));
    let mut args = vec!["script", s(script_path), "--record", s(&out), "--quiet"];
    if let Some(c) = calibration {
        args.extend(["--calibration", s(c)]);
    }
    let (code, o, e) = emns(&args);
    assert_eq!(code, 0, "{o}{e}");
    let log = Log::read(&out).expect("reads");
    // the model comes from the recording itself (attachment or system file)
    let model = replay::controller_model(&log, None).expect("recorded calibration");
    let ticks = replay::recorded_ticks(&log).expect("ticks");
    assert!(ticks.len() > 500, "{} controlling ticks", ticks.len());
    let recorded = ticks[0].strategy.clone();
    let same = replay::replay(&ticks, &model, &recorded).expect("replay");
    let dev = replay::max_deviation_a(&ticks, &same);
    assert!(
        dev <= 1e-12,
        "{name}: offline {recorded} differs by {dev:e} A"
    );
    let Some(other_name) = strategy_ge else {
        return;
    };
    let other = replay::replay(&ticks, &model, other_name).expect("replay other");
    for (i, (a, b)) in other.norm2_a.iter().zip(&same.norm2_a).enumerate() {
        assert!(
            *a >= *b * (1.0 - 1e-9),
            "{name}: tick {i}: {other_name} ‖i‖₂ {a} < {recorded} {b}"
        );
    }
    assert!(other.rms_norm2_a() > same.rms_norm2_a());
    // the CLI says the same
    let (code, o, e) = emns(&["replay", s(&out), "--allocation", other_name]);
    assert_eq!(code, 0, "{e}");
    assert!(
        o.contains(&format!(
            "≥ recorded at {} of {} ticks",
            ticks.len(),
            ticks.len()
        )),
        "{o}"
    );
}

#[test]
fn offline_replay_reproduces_the_recorded_currents_with_tripped_agents() {
    // two agents, one of which trips half-way (tripped agents leave the allocation)
    let cal = Some(common::bundled("OctoMag_Calibration.yaml"));
    replay_case(
        "replay2",
        &script("replay2.rhai", TWO),
        None,
        cal.as_deref(),
    );
}

#[test]
fn offline_two_step_needs_at_least_the_one_step_current_at_every_tick() {
    // the paper's allocation comparison (appendix D): torque-only one-step on the run,
    // two-step recomputed offline from the recording
    let cal = Some(common::bundled("OctoMag_Calibration.yaml"));
    let exp = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/allocation_comparison.rhai");
    replay_case("replay1", &exp, Some("two_step"), cal.as_deref());
}

#[test]
fn recording_export_matches_the_csv_of_the_same_run() {
    let f = script("exp.rhai", TWO);
    let (out, csv, exp) = (tmp("exp.mcap"), tmp("exp.csv"), tmp("exp_export.csv"));
    let (code, o, e) = emns(&[
        "script",
        s(&f),
        "--record",
        s(&out),
        "--csv",
        s(&csv),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{o}{e}");
    let (code, o, e) = emns(&["export", s(&out), "--csv", s(&exp)]);
    assert_eq!(code, 0, "{o}{e}");
    let a = std::fs::read_to_string(&csv).expect("csv");
    let b = std::fs::read_to_string(&exp).expect("export");
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    assert_eq!(la[0], lb[0], "same columns");
    // --csv holds the script's ticks; the recording adds the stop ramp after them
    assert!(lb.len() > la.len());
    assert_eq!(&lb[..la.len()], &la[..], "identical rows");
}

#[test]
fn field_paradigm_runs_replay_too() {
    let src = "let a = rig().agent(\"a\");\n\
        rig().control(#{ paradigm: \"field\", field_t: 0.025 });\n\
        a.release();\n\
        wait(3.0);\n";
    let f = script("field.rhai", src);
    let out = tmp("field.mcap");
    let (code, o, e) = emns(&["script", s(&f), "--record", s(&out), "--quiet"]);
    assert_eq!(code, 0, "{o}{e}");
    let log = Log::read(&out).expect("reads");
    let model = replay::controller_model(&log, None).expect("model");
    let ticks = replay::recorded_ticks(&log).expect("ticks");
    let same = replay::replay(&ticks, &model, "field_alignment").expect("replay");
    assert!(replay::max_deviation_a(&ticks, &same) <= 1e-12);
    let (code, _, e) = emns(&["replay", s(&out), "--allocation", "one_step"]);
    assert_eq!(code, 2, "a torque strategy on a field run is refused");
    assert!(e.contains("does not fit the recorded paradigm"), "{e}");
}

#[test]
fn plot_presets_render_pngs() {
    let f = script("plot.rhai", TWO);
    let out = tmp("plot.mcap");
    let (code, o, e) = emns(&["script", s(&f), "--record", s(&out), "--quiet"]);
    assert_eq!(code, 0, "{o}{e}");
    for p in ["currents", "angles", "paper", "allocation"] {
        let png = tmp(&format!("plot_{p}.png"));
        let (code, o, e) = emns(&["plot", s(&out), "--preset", p, "--out", s(&png)]);
        assert_eq!(code, 0, "{p}: {o}{e}");
        let bytes = std::fs::read(&png).expect("png");
        assert!(
            bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000,
            "{p}: {} bytes",
            bytes.len()
        );
    }
    let png = tmp("plot_custom.png");
    let (code, _, e) = emns(&[
        "plot",
        s(&out),
        "--channel",
        "/agent/left/state",
        "--field",
        "measured_rad.phi",
        "--field",
        "true_rad.phi",
        "--out",
        s(&png),
    ]);
    assert_eq!(code, 0, "{e}");
}

#[test]
fn bad_recordings_get_clear_errors() {
    // not an MCAP file
    let junk = tmp("junk.mcap");
    std::fs::write(&junk, "this is not a recording\n").expect("write");
    let (code, _, e) = emns(&["inspect", s(&junk)]);
    assert_eq!(code, 2);
    assert!(
        e.contains("junk.mcap") && e.contains("not an MCAP file"),
        "{e}"
    );
    // an MCAP without emns channels
    let other = tmp("other.mcap");
    {
        let f = std::fs::File::create(&other).expect("create");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(f)).expect("writer");
        let sid = w.add_schema("x", "jsonschema", b"{}").expect("schema");
        let cid = w
            .add_channel(sid, "/camera", "json", &Default::default())
            .expect("channel");
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: cid,
                sequence: 1,
                log_time: 0,
                publish_time: 0,
            },
            b"{}",
        )
        .expect("msg");
        w.finish().expect("finish");
    }
    for cmd in ["inspect", "export", "replay", "plot"] {
        let args: Vec<&str> = match cmd {
            "export" => vec![cmd, s(&other), "--csv", "/dev/null"],
            "replay" => vec![cmd, s(&other), "--allocation", "two_step"],
            "plot" => vec![cmd, s(&other), "--preset", "currents", "--out", "/dev/null"],
            _ => vec![cmd, s(&other)],
        };
        let (code, _, e) = emns(&args);
        assert_eq!(code, 2, "{cmd}");
        assert!(
            e.contains("without emns channels") && e.contains("/camera"),
            "{cmd}: {e}"
        );
    }
    // a missing channel or field names what there is
    let f = script(
        "bad.rhai",
        "let a = rig().agent(\"a\");\na.release();\nwait(0.5);\n",
    );
    let out = tmp("bad.mcap");
    let (code, o, e) = emns(&["script", s(&f), "--record", s(&out), "--quiet"]);
    assert_eq!(code, 0, "{o}{e}");
    let png = tmp("bad.png");
    let (code, _, e) = emns(&[
        "plot",
        s(&out),
        "--channel",
        "/agent/b/state",
        "--field",
        "x",
        "--out",
        s(&png),
    ]);
    assert_eq!(code, 2);
    assert!(
        e.contains("no channel `/agent/b/state`") && e.contains("/agent/a/state"),
        "{e}"
    );
    let (code, _, e) = emns(&[
        "plot",
        s(&out),
        "--channel",
        "/agent/a/state",
        "--field",
        "measured_rad.psi",
        "--out",
        s(&png),
    ]);
    assert_eq!(code, 2);
    assert!(
        e.contains("no numeric field `measured_rad.psi`") && e.contains("measured_rad"),
        "{e}"
    );
    let (code, _, e) = emns(&["replay", s(&out), "--allocation", "fastest"]);
    assert_eq!(code, 2);
    assert!(
        e.contains("unknown strategy") && e.contains("two_step"),
        "{e}"
    );
    // an output folder that does not exist
    let (code, _, e) = emns(&[
        "script",
        s(&f),
        "--record",
        "/nonexistent/dir/run.mcap",
        "--quiet",
    ]);
    assert_eq!(code, 2);
    assert!(
        e.contains("/nonexistent/dir") && e.contains("does not exist"),
        "{e}"
    );
}

#[test]
fn a_script_error_mid_run_still_finalizes_the_recording() {
    let f = script(
        "err.rhai",
        "let a = rig().agent(\"a\");\na.release();\nwait(1.0);\nlet x = a.no_such_call();\n",
    );
    let out = tmp("err.mcap");
    let (code, _, e) = emns(&["script", s(&f), "--record", s(&out), "--quiet"]);
    assert_eq!(code, 2, "{e}");
    let log = Log::read(&out).expect("reads");
    assert!(log.complete, "finalized");
    let end = log.meta("emns.end").expect("end");
    assert_eq!(end["exit_code"], "2");
    assert!(end["error"].contains("err.rhai"), "{end:?}");
    // the last command is zero
    let cmd = log.json("/coils/command").expect("cmd");
    let last = cmd.last().expect("some");
    assert!(last["currents_a"]
        .as_array()
        .expect("arr")
        .iter()
        .all(|v| v == 0.0));
}

#[test]
fn a_killed_realtime_run_is_recovered_up_to_the_last_second() {
    use std::io::BufRead;
    let f = script(
        "crash.rhai",
        "let a = rig().agent(\"a\");\na.release();\nfor i in 0..40 { wait(0.25); print(`t ${rig().time()}`); }\n",
    );
    let out = tmp("crash.mcap");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["script", s(&f), "--realtime", "--record", s(&out)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout)
            .lines()
            .map_while(Result::ok)
        {
            let _ = tx.send(line);
        }
    });
    // run until the script has reported 3 s of run time, then SIGKILL
    let mut last_t = 0.0f64;
    let start = std::time::Instant::now();
    while last_t < 3.0 && start.elapsed().as_secs() < 20 {
        if let Ok(l) = rx.recv_timeout(std::time::Duration::from_millis(100)) {
            if let Some(v) = l
                .rsplit("print ")
                .next()
                .and_then(|r| r.split(": t ").nth(1))
            {
                last_t = v.trim().parse().unwrap_or(last_t);
            }
        }
    }
    assert!(last_t >= 3.0, "the run reported {last_t} s");
    let _ = std::process::Command::new("kill")
        .args(["-KILL", &child.id().to_string()])
        .status();
    let _ = child.wait();
    let broken = Log::read_any(&out).expect("readable prefix");
    assert!(!broken.complete, "a killed run has no footer");
    let fixed = tmp("crash_fixed.mcap");
    let (code, o, e) = emns(&["recover", s(&out), s(&fixed)]);
    assert_eq!(code, 0, "{o}{e}");
    let log = Log::read(&fixed).expect("recovered file reads");
    assert!(log.complete);
    let cmd = log.json("/coils/command").expect("cmd");
    let t_last = cmd
        .last()
        .and_then(|m| m["t_s"].as_f64())
        .expect("some ticks");
    assert!(
        t_last >= last_t - 1.5,
        "recovered up to {t_last} s of a run killed after {last_t} s"
    );
    assert!(log.meta("emns.script").is_some(), "metadata survives");
    assert_eq!(
        cmd.len(),
        (t_last / 0.005).round() as usize + 1,
        "no tick missing"
    );
}

#[test]
fn emns_simulate_records_too() {
    let out = tmp("sim.mcap");
    let (code, o, e) = emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "2",
        "--record",
        s(&out),
    ]);
    assert_eq!(code, 0, "{o}{e}");
    assert!(
        o.contains("recording:") && o.contains("0 samples dropped"),
        "{o}"
    );
    let log = Log::read(&out).expect("reads");
    let counts = log.counts();
    let ticks = counts[&log.topic_id("/loop").expect("loop")];
    assert_eq!(counts[&log.topic_id("/coils/command").expect("cmd")], ticks);
    // 2 s at 200 Hz, then the stop ramp
    assert!((400..=460).contains(&ticks), "{ticks}");
    assert_eq!(log.meta("emns.run").expect("run")["command"], "simulate");
    assert!(log.meta("emns.script").is_none());
}

#[test]
fn ctrl_c_ramps_down_and_finalizes_the_recording() {
    signal_ramps_down_and_finalizes_the_recording("INT");
}

/// `kill` (SIGTERM) is a controlled stop like Ctrl-C, not a death with the coils on.
#[test]
fn sigterm_ramps_down_and_finalizes_the_recording() {
    signal_ramps_down_and_finalizes_the_recording("TERM");
}

/// A lost terminal or SSH session (SIGHUP) is a controlled stop like Ctrl-C.
#[test]
fn sighup_ramps_down_and_finalizes_the_recording() {
    signal_ramps_down_and_finalizes_the_recording("HUP");
}

fn signal_ramps_down_and_finalizes_the_recording(sig: &str) {
    let f = script(
        &format!("sig_{sig}.rhai"),
        "let a = rig().agent(\"a\");\na.release();\nwait(30.0);\n",
    );
    let out = tmp(&format!("sig_{sig}.mcap"));
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "script",
            s(&f),
            "--realtime",
            "--record",
            s(&out),
            "--quiet",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let _ = std::process::Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status();
    let o = child.wait_with_output().expect("wait");
    assert_eq!(o.status.code(), Some(1), "SIG{sig} is a stop: {o:?}");
    let log = Log::read(&out).expect("reads");
    assert!(log.complete, "finalized after SIG{sig}");
    let end = log.meta("emns.end").expect("end");
    assert!(end["stop_reason"].contains("interrupted"), "{end:?}");
    let cmd = log.json("/coils/command").expect("cmd");
    let last = cmd.last().expect("ticks");
    assert!(last["currents_a"]
        .as_array()
        .expect("arr")
        .iter()
        .all(|v| v == 0.0));
    let safety = log.json("/safety").expect("safety");
    assert!(safety
        .iter()
        .any(|m| m["event"].as_str().unwrap_or("").contains("coils at zero")));
}
