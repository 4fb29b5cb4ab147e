//! The live Foxglove server (`--foxglove`) against a real client: `tests/foxglove/client.py`
//! (the `websockets` package, subprotocol `foxglove.sdk.v1`; `.ci/run` installs it with
//! `jsonschema` and Foxglove's published `foxglove-schemas-protobuf`) connects to a running
//! `emns script … --foxglove`, receives the server info and the advertisement of every
//! channel, subscribes to all, and validates every message against its schema. Also: the
//! advertised channels are the recording's (same topics, schema names, encodings), a client
//! that stops reading or vanishes never stalls the run, `emns simulate --foxglove` serves a
//! live-only run (no file). Loopback only, every process bounded in time and stopped.

mod common;

use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The client's Python packages are installed (CI installs them; elsewhere the tests skip
/// and say so).
fn have_client() -> bool {
    let ok = Command::new("python3")
        .args([
            "-c",
            "import websockets, jsonschema, foxglove_schemas_protobuf, google.protobuf",
        ])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install websockets, jsonschema and foxglove-schemas-protobuf (see .ci/run)"
        );
        eprintln!(
            "skipping: python3 -m pip install websockets jsonschema foxglove-schemas-protobuf"
        );
    }
    ok
}

/// A running `emns` with its server's URL; killed when dropped.
struct Served {
    child: Child,
    url: String,
    err: mpsc::Receiver<String>,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Served {
    /// Start `emns ARGS` and wait (≤ 30 s) for its `foxglove: serving ws://…` line.
    fn start(args: &[&str]) -> Served {
        let mut child = Command::new(env!("CARGO_BIN_EXE_emns"))
            .args(args)
            .current_dir(common::root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("emns starts");
        let stderr = child.stderr.take().expect("stderr");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut seen = String::new();
        let url = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = rx
                .recv_timeout(left)
                .unwrap_or_else(|_| panic!("no `foxglove: serving` line; stderr so far:\n{seen}"));
            seen.push_str(&line);
            seen.push('\n');
            if let Some(rest) = line.strip_prefix("foxglove: serving ") {
                break rest.split_whitespace().next().expect("url").to_string();
            }
        };
        Served {
            child,
            url,
            err: rx,
        }
    }

    /// Wait (≤ `secs`) for the exit: (code, stdout, stderr after the serving line).
    fn finish(mut self, secs: u64) -> (i32, String, String) {
        let deadline = Instant::now() + Duration::from_secs(secs);
        let code = loop {
            if let Some(s) = self.child.try_wait().expect("wait") {
                break s.code().unwrap_or(-1);
            }
            assert!(
                Instant::now() < deadline,
                "emns did not end within {secs} s"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut out = String::new();
        if let Some(mut o) = self.child.stdout.take() {
            let _ = o.read_to_string(&mut out);
        }
        let err: Vec<String> = self.err.try_iter().collect();
        (code, out, err.join("\n"))
    }
}

/// Run the client for `secs` against `url`: its JSON summary.
fn client(url: &str, secs: f64, extra: &[&str]) -> Value {
    let script = common::root().join("tests/foxglove/client.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(url)
        .arg(secs.to_string())
        .args(extra)
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| {
        panic!(
            "client output is not JSON ({e}):\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(
        out.status.success(),
        "client failed: {v}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    v
}

/// `secs` of the 2×3D torque balance on the simulated rig, recorded to `rec`.
fn record_2x3d(rec: &Path, secs: &str) {
    let (code, out, err) = common::emns(&[
        "simulate",
        "--setup",
        "octomag-2x3d",
        "--paradigm",
        "torque",
        "--duration",
        secs,
        "--record",
        rec.to_str().expect("path"),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
}

/// The JSON summary a Python client printed last.
fn last_json(o: &std::process::Output) -> Value {
    let stdout = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(stdout.lines().last().unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}: {stdout}\n{}", String::from_utf8_lossy(&o.stderr)))
}

/// A script of the 2×3D setup: release both, then hold `secs`.
fn script(dir: &Path, secs: f64) -> PathBuf {
    let p = dir.join("hold.rhai");
    std::fs::write(
        &p,
        format!(
            "// setup: octomag-2x3d\nimport \"emns/release\" as release;\n\
             let l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\n\
             release::sequential([l, r], #{{ integrator_s: 2.0 }});\n\
             mark(\"held\");\nwait({secs:.1});\n\
             expect_lt(l.stats(1.0).phi_max, deg(3.0), \"left upright\");\n"
        ),
    )
    .expect("write script");
    p
}

/// The channels of a recording: topic → (message encoding, schema name, schema encoding).
fn recording_channels(path: &Path) -> std::collections::BTreeMap<String, (String, String, String)> {
    let bytes = std::fs::read(path).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("schema");
            (
                c.topic.clone(),
                (
                    c.message_encoding.clone(),
                    s.name.clone(),
                    s.encoding.clone(),
                ),
            )
        })
        .collect()
}

/// Messages per second of `topic` in the client's summary.
fn rate(v: &Value, topic: &str) -> f64 {
    let n = v["counts"][topic].as_f64().unwrap_or(0.0);
    let span =
        v["last_t"][topic].as_f64().unwrap_or(0.0) - v["first_t"][topic].as_f64().unwrap_or(0.0);
    if span > 0.0 {
        (n - 1.0) / span
    } else {
        0.0
    }
}

#[test]
fn a_client_gets_every_recorded_channel_and_the_scene_at_their_rates_all_valid() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let dir = common::fresh_dir("foxglove", "live");
    let src = script(&dir, 8.0);
    let rec = dir.join("run.mcap");
    let run = Served::start(&[
        "script",
        src.to_str().expect("path"),
        "--record",
        rec.to_str().expect("path"),
        "--foxglove",
        "127.0.0.1:0",
        "--quiet",
    ]);
    assert!(run.url.starts_with("ws://127.0.0.1:"), "{}", run.url);
    let v = client(&run.url, 5.0, &[]);
    let (code, out, err) = run.finish(120);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    // the server said who it is
    let info = &v["server_info"];
    assert_eq!(info["name"], "emns hold.rhai", "{info}");
    assert!(info["capabilities"]
        .as_array()
        .expect("capabilities")
        .iter()
        .any(|c| c == "time"));
    // read-only without --foxglove-control: parameters, no services
    let caps = info["capabilities"].as_array().expect("capabilities");
    assert!(!caps.iter().any(|c| c == "services"), "{info}");
    assert!(caps.iter().any(|c| c == "parameters"), "{info}");
    // every channel of the recording, advertised with the same schema and encoding
    let recorded = recording_channels(&rec);
    let advertised = v["channels"].as_object().expect("channels");
    for (topic, (enc, name, schema_enc)) in &recorded {
        let a = &advertised
            .get(topic)
            .unwrap_or_else(|| panic!("{topic} not advertised: {v}"));
        assert_eq!(a["encoding"], enc.as_str(), "{topic}");
        assert_eq!(a["schemaName"], name.as_str(), "{topic}");
        assert_eq!(a["schemaEncoding"], schema_enc.as_str(), "{topic}");
    }
    assert_eq!(advertised.len(), recorded.len(), "{advertised:?}");
    assert!(recorded.contains_key("/scene/transforms") && recorded.contains_key("/scene/entities"));
    // rates: per tick 200 Hz, the scene 30 Hz and its dynamic entities 5 Hz, safety 10 Hz
    for t in [
        "/agent/left/state",
        "/agent/right/control",
        "/coils/command",
        "/allocation",
        "/loop",
    ] {
        let r = rate(&v, t);
        assert!((180.0..220.0).contains(&r), "{t}: {r} Hz");
    }
    let r = rate(&v, "/scene/transforms");
    assert!((27.0..33.0).contains(&r), "transforms {r} Hz");
    let r = rate(&v, "/scene/entities");
    assert!((4.0..7.5).contains(&r), "entities {r} Hz");
    let r = rate(&v, "/safety");
    assert!((8.0..12.0).contains(&r), "safety {r} Hz");
    assert!(
        v["times"].as_u64().unwrap_or(0) > 100,
        "the server's clock: {}",
        v["times"]
    );
    assert_eq!(v["invalid"], serde_json::json!([]));
    // the run's summary counts what it published; nothing dropped by a server keeping up
    let line = out
        .lines()
        .find(|l| l.starts_with("foxglove: ws://"))
        .unwrap_or_else(|| panic!("no foxglove summary: {out}"));
    assert!(line.contains(" 0 dropped"), "{line}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_client_that_stops_reading_or_vanishes_never_stalls_the_run() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let dir = common::fresh_dir("foxglove", "slow");
    let src = script(&dir, 6.0);
    let t0 = Instant::now();
    let run = Served::start(&[
        "script",
        src.to_str().expect("path"),
        "--foxglove",
        "0",
        "--quiet",
    ]);
    // one client subscribes to everything and then barely reads; a second is killed
    let slow = {
        let url = run.url.clone();
        std::thread::spawn(move || client(&url, 6.0, &["--slow"]))
    };
    let mut gone = Command::new("python3")
        .arg(common::root().join("tests/foxglove/client.py"))
        .arg(&run.url)
        .arg("30")
        .stdout(Stdio::null())
        .spawn()
        .expect("client");
    std::thread::sleep(Duration::from_millis(1500));
    let _ = gone.kill();
    let _ = gone.wait();
    let (code, out, err) = run.finish(120);
    let took = t0.elapsed().as_secs_f64();
    let v = slow.join().expect("slow client");
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    // the run is paced at real time: release (a few s) + 6 s hold + ramp, never stalled
    let ran = v["counts"]["/loop"].as_u64().unwrap_or(0);
    assert!(took < 40.0, "the run took {took} s");
    assert!(ran > 0, "the slow client got something: {v}");
    // the jitter the run reports stays that of a paced simulation
    assert!(
        !out.contains("overruns: ") || out.contains("overruns: 0"),
        "{out}"
    );
    assert!(out.contains("foxglove: ws://"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_serves_a_live_only_run_and_writes_no_file() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let dir = common::fresh_dir("foxglove", "sim");
    let run = Served::start(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "4",
        "--foxglove",
        "127.0.0.1:0",
    ]);
    let v = client(&run.url, 2.5, &[]);
    let (code, out, err) = run.finish(60);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(!out.contains("recording:"), "{out}");
    let n = v["counts"]["/scene/transforms"].as_u64().unwrap_or(0);
    assert!(n > 30, "{v}");
    assert!(v["channels"]["/agent/a/state"].is_object(), "{v}");
    assert_eq!(v["invalid"], serde_json::json!([]));
    assert!(std::fs::read_dir(&dir).expect("dir").next().is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every message path of the shipped layout (`docs/foxglove/emns.json`) names a channel of a
/// 2×3D recording and fields its JSON Schema has; the 3D panel's topics are the scene's.
#[test]
fn the_shipped_layout_names_only_channels_and_fields_a_recording_has() {
    let dir = common::fresh_dir("foxglove", "layout");
    let rec = dir.join("run.mcap");
    record_2x3d(&rec, "1");
    let bytes = std::fs::read(&rec).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let schemas: std::collections::BTreeMap<String, Option<Value>> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("schema");
            let json = (s.encoding == "jsonschema")
                .then(|| serde_json::from_slice::<Value>(&s.data).expect("JSON Schema"));
            (c.topic.clone(), json)
        })
        .collect();
    let layout: Value = serde_json::from_str(
        &std::fs::read_to_string(common::root().join("docs/foxglove/emns.json"))
            .expect("the shipped layout"),
    )
    .expect("the layout is JSON");
    let mut paths = Vec::new();
    fn collect(v: &Value, key: &str, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => m.iter().for_each(|(k, v)| collect(v, k, out)),
            Value::Array(a) => a.iter().for_each(|v| collect(v, key, out)),
            Value::String(s) if ["value", "topicPath", "topicToRender"].contains(&key) => {
                out.push(s.clone())
            }
            _ => {}
        }
    }
    collect(&layout["configById"], "", &mut paths);
    assert!(paths.len() > 15, "{paths:?}");
    for p in &paths {
        let (topic, fields) = p.split_once('.').unwrap_or((p, ""));
        let schema = schemas
            .get(topic)
            .unwrap_or_else(|| panic!("{p}: no channel {topic} in {:?}", schemas.keys()));
        let mut at = schema.as_ref().expect("a JSON channel");
        for f in fields.split('.').filter(|f| !f.is_empty()) {
            let name = f.split('[').next().unwrap_or(f);
            let props = at.get("properties").or_else(|| {
                // an array of objects or numbers: the items' properties
                at.get("items").and_then(|i| i.get("properties"))
            });
            at = props
                .and_then(|p| p.get(name))
                .unwrap_or_else(|| panic!("{p}: {topic} has no field {name}"));
        }
    }
    // the scene as a still (`emns plot --preset scene`): the README's figure
    let png = dir.join("scene.png");
    let (code, out, err) = common::emns(&[
        "plot",
        rec.to_str().expect("path"),
        "--preset",
        "scene",
        "--out",
        png.to_str().expect("path"),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("the scene at t = "), "{out}");
    assert!(std::fs::metadata(&png).expect("png").len() > 10_000);
    // a recording without the scene says so, and how it came to be
    let bare = dir.join("bare.mcap");
    let (code, out, err) = common::emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        "0.5",
        "--record",
        bare.to_str().expect("path"),
        "--record-scene-hz",
        "0",
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let (code, _, err) = common::emns(&[
        "plot",
        bare.to_str().expect("path"),
        "--preset",
        "scene",
        "--out",
        png.to_str().expect("path"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no scene channels") && err.contains("--record-scene-hz 0"),
        "{err}"
    );
    let topics = layout["configById"]["3D!emns-scene"]["topics"]
        .as_object()
        .expect("3D topics");
    for t in topics.keys() {
        assert!(schemas.contains_key(t), "3D panel topic {t}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `emns view LOG --foxglove`: a recording played to a client with the app's playback
/// controls — paused at the start, play at 4×, seek, pause.
#[test]
fn view_plays_a_recording_back_with_play_seek_and_pause() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let dir = common::fresh_dir("foxglove", "view");
    let rec = dir.join("run.mcap");
    record_2x3d(&rec, "20");
    let view = Served::start(&[
        "view",
        rec.to_str().expect("path"),
        "--foxglove",
        "127.0.0.1:0",
    ]);
    let script = common::root().join("tests/foxglove/playback_client.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(&view.url)
        .arg("12.0")
        .output()
        .expect("python3 runs");
    let v = last_json(&o);
    drop(view);
    let caps = v["capabilities"].as_array().expect("capabilities");
    assert!(caps.iter().any(|c| c == "playbackControl"), "{v}");
    assert!(v["data_end"].is_object(), "the recording's time range: {v}");
    // paused at the start: nothing
    assert_eq!(v["paused_messages"], 0, "{v}");
    // playing at 4×: from the start, the log time advancing at about 4× the wall clock
    let first = v["play_first_s"].as_f64().expect("played");
    let last = v["play_last_s"].as_f64().expect("played");
    let wall = v["play_wall_s"].as_f64().expect("played");
    assert!(first < 0.1, "{v}");
    let rate = (last - first) / wall;
    assert!((3.0..5.0).contains(&rate), "{rate}× real time: {v}");
    let played = v["topics_played"].as_array().expect("topics");
    for t in ["/scene/transforms", "/agent/left/state", "/coils/command"] {
        assert!(played.iter().any(|p| p == t), "{t} not played: {v}");
    }
    // the seek: answered with did_seek, and nothing older than the seek time after it
    let seek = v["states"]
        .as_array()
        .expect("states")
        .iter()
        .find(|s| s["request_id"] == "seek")
        .unwrap_or_else(|| panic!("no answer to the seek: {v}"))
        .clone();
    assert_eq!(seek["did_seek"], true, "{seek}");
    let first = v["after_seek_first_s"]
        .as_f64()
        .expect("messages after the seek");
    assert!((12.0..12.3).contains(&first), "{v}");
    assert_eq!(v["older_after_seek"], 0, "{v}");
    // paused: the messages stop
    assert_eq!(v["after_pause_messages"], 0, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--foxglove-control` on hardware (the UDP rig emulator): the run's parameters read-only,
/// the release prompts confirmed by `/emns/release_confirm`, pause and resume, an abort
/// refused without `{"confirm": true}` and carried out with it — coils at zero, the
/// recording finalized. Without the flag the server offers no services.
#[test]
fn foxglove_control_confirms_releases_pauses_and_aborts_on_hardware_read_only_without() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let dir = common::fresh_dir("foxglove", "control");
    let mut attempt = control_on_hardware(&dir);
    // a machine that stalled the run (the real-time line says so) gets one more attempt
    if attempt.v.get("closed_early").is_some() {
        if let Some(stall) = common::stalled(&attempt.out) {
            eprintln!("the machine stalled the run ({stall}); once more");
            attempt = control_on_hardware(&dir);
        }
    }
    let ControlAttempt {
        v,
        code,
        out,
        err,
        emulator_log,
        rec,
    } = attempt;
    let ctx =
        format!("client: {v}\nemns stdout:\n{out}\nemns stderr:\n{err}\nemulator:\n{emulator_log}");
    assert!(
        v.get("closed_early").is_none(),
        "the run ended under the client\n{ctx}"
    );
    let caps = v["capabilities"].as_array().expect("capabilities");
    assert!(caps.iter().any(|c| c == "services"), "{ctx}");
    assert!(caps.iter().any(|c| c == "parameters"), "{ctx}");
    // the parameter as the script read it; a set is refused (the value comes back unchanged)
    assert_eq!(v["params"]["hold_s"], 40.0, "{ctx}");
    assert_eq!(v["set_reply"]["hold_s"], 40.0, "{ctx}");
    // both releases confirmed from Foxglove, in the script's order
    assert_eq!(
        v["confirmed"],
        serde_json::json!(["left", "right"]),
        "{ctx}"
    );
    assert_eq!(v["pause"]["paused"], true, "{ctx}");
    assert_eq!(v["resume"]["paused"], false, "{ctx}");
    // the abort asks once
    assert_eq!(v["abort_unconfirmed"][0], "error", "{ctx}");
    assert!(
        v["abort_unconfirmed"][1]
            .as_str()
            .unwrap_or("")
            .contains("{\"confirm\": true}"),
        "{ctx}"
    );
    assert_eq!(v["abort"][0], "ok", "{ctx}");
    // the run ended early through the controlled stop: coils at zero, recording finalized
    assert_ne!(code, 0, "an aborted run is not a success: {ctx}");
    assert!(out.contains("coils at zero: yes"), "{ctx}");
    let log = emns::record::reader::Log::read(&rec).expect("finalized recording");
    let end = log.meta("emns.end").expect("emns.end");
    let t_end = log.time_span_s().1;
    assert!(
        t_end < 40.0,
        "aborted before the 40 s hold ended: {t_end} s ({end:?})"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// One run of the control test: the client's summary, emns's exit and output, the
/// emulator's log and the recording's path.
struct ControlAttempt {
    v: Value,
    code: i32,
    out: String,
    err: String,
    emulator_log: String,
    rec: PathBuf,
}

/// The UDP rig emulator, a held 2×3D script served with `--foxglove-control`, and the
/// control client against it.
fn control_on_hardware(dir: &Path) -> ControlAttempt {
    let (dp, mp) = (common::free_udp_port(), common::free_udp_port());
    let emulator_path = dir.join("emulator.log");
    let emulator_file = std::fs::File::create(&emulator_path).expect("emulator log");
    let mut emu = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "rig-emulator",
            "--setup",
            "octomag-2x3d",
            "--driver-port",
            &dp.to_string(),
            "--mocap-to",
            &format!("127.0.0.1:{mp}"),
            "--duration",
            "90",
        ])
        .stdout(emulator_file)
        .stderr(Stdio::null())
        .spawn()
        .expect("emulator");
    let emulator_log = || std::fs::read_to_string(&emulator_path).unwrap_or_default();
    let t0 = Instant::now();
    while !emulator_log().contains("emulator:") && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let src = dir.join("hold.rhai");
    std::fs::write(
        &src,
        "// setup: octomag-2x3d\nimport \"emns/release\" as release;\n\
         let hold = param(\"hold_s\", 40.0);\n\
         let l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\n\
         release::sequential([l, r], #{ integrator_s: 2.0 });\nwait(hold);\n",
    )
    .expect("script");
    let rec = dir.join("run.mcap");
    let rig = format!("udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp}");
    let run = Served::start(&[
        "script",
        src.to_str().expect("path"),
        "--rig",
        &rig,
        "--record",
        rec.to_str().expect("path"),
        "--foxglove",
        "127.0.0.1:0",
        "--foxglove-control",
        "--quiet",
    ]);
    let o = Command::new("python3")
        .arg(common::root().join("tests/foxglove/control_client.py"))
        .arg(&run.url)
        .arg("2")
        .output()
        .expect("python3 runs");
    let v = last_json(&o);
    let (code, out, err) = run.finish(60);
    let _ = emu.kill();
    let _ = emu.wait();
    ControlAttempt {
        v,
        code,
        out,
        err,
        emulator_log: emulator_log(),
        rec,
    }
}

/// `emns rig-emulator --foxglove`: the rig's true state in 3D, the scene channels at 30 Hz,
/// valid under Foxglove's published schemas.
#[test]
fn the_rig_emulator_serves_its_true_state_in_3d() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let (dp, mp) = (common::free_udp_port(), common::free_udp_port());
    let emu = Served::start(&[
        "rig-emulator",
        "--setup",
        "octomag-2x3d",
        "--driver-port",
        &dp.to_string(),
        "--mocap-to",
        &format!("127.0.0.1:{mp}"),
        "--duration",
        "6",
        "--foxglove",
        "127.0.0.1:0",
    ]);
    let v = client(&emu.url, 3.0, &[]);
    let (code, out, err) = emu.finish(30);
    assert_eq!(code, 0, "{out}\n{err}");
    let channels = v["channels"].as_object().expect("channels");
    assert_eq!(channels.len(), 2, "{v}");
    let r = rate(&v, "/scene/transforms");
    assert!((27.0..33.0).contains(&r), "transforms {r} Hz: {v}");
    assert!(
        v["counts"]["/scene/entities"].as_u64().unwrap_or(0) >= 10,
        "{v}"
    );
    assert_eq!(v["invalid"], serde_json::json!([]));
    assert!(out.contains("scene frames"), "{out}");
}

/// `emns repl --foxglove`: the console's run is served like a script's (commands from a pipe).
#[test]
fn the_console_serves_its_run_too() {
    if !have_client() {
        return;
    }
    let _g = common::serial();
    let mut child = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "repl",
            "--setup",
            "octomag-1x3d",
            "--foxglove",
            "127.0.0.1:0",
        ])
        .current_dir(common::root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("emns repl starts");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let url = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("a `foxglove: serving` line");
        if let Some(rest) = line.strip_prefix("foxglove: serving ") {
            break rest.split_whitespace().next().expect("url").to_string();
        }
    };
    let mut stdin = child.stdin.take().expect("stdin");
    let feed = std::thread::spawn(move || {
        use std::io::Write;
        let _ = stdin.write_all(b"let a = rig().agent(\"a\");\na.release();\nwait(4.0);\n");
        let _ = stdin.flush();
        std::thread::sleep(Duration::from_secs(6));
        drop(stdin);
    });
    let v = client(&url, 2.5, &[]);
    let _ = feed.join();
    let deadline = Instant::now() + Duration::from_secs(60);
    let code = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s.code().unwrap_or(-1);
        }
        assert!(Instant::now() < deadline, "emns repl did not end");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut out = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = o.read_to_string(&mut out);
    }
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(out.contains("foxglove: ws://"), "{out}");
    assert_eq!(v["server_info"]["name"], "emns repl", "{v}");
    assert!(
        v["counts"]["/agent/a/state"].as_u64().unwrap_or(0) > 200,
        "{v}"
    );
    assert_eq!(v["invalid"], serde_json::json!([]));
}
