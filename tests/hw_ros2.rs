//! The ROS 2 backend against a real DDS peer: Eclipse Cyclone DDS (PyPI `cyclonedds`, the
//! middleware ROS 2 ships) in `tests/ros2/peer.py`, speaking ROS 2's names and CDR, plays the
//! Vicon bridge and the ECB node (its input topic and, when asked, its services as
//! rmw_cyclonedds maps them). Each test runs the peer and emns in a private network namespace
//! (`unshare -n`, loopback only, multicast on for DDS discovery), bounded in time; the
//! namespace's processes are killed by their group when a test ends.
#![cfg(feature = "ros2")]

mod common;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("emns-ros2-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp");
    d.join(name)
}

/// Cyclone DDS for Python and `unshare` (root, or user namespaces) are here; CI must have both.
fn have_dds() -> bool {
    let py = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .is_ok_and(|o| o.status.success());
    let ns = Command::new("unshare")
        .args(["-n", "true"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !(py && ns) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install cyclonedds (pip) and be able to `unshare -n` (see .ci/run)"
        );
        eprintln!("skipping: cyclonedds (pip install cyclonedds) or `unshare -n` is missing");
    }
    py && ns
}

/// One test's namespace: the peer, then emns after `delay_s`, both bounded.
struct Outcome {
    code: i32,
    out: String,
    report: serde_json::Value,
    recording: PathBuf,
}

fn run(name: &str, script: &str, peer_args: &str, emns_args: &str, bound_s: u64) -> Outcome {
    let s = tmp(&format!("{name}.rhai"));
    std::fs::write(&s, script).expect("script");
    let report = tmp(&format!("{name}.peer.json"));
    let rec = tmp(&format!("{name}.mcap"));
    let log = tmp(&format!("{name}.emns.log"));
    let peer_log = tmp(&format!("{name}.peer.log"));
    let sh = format!(
        "python3 {peer} --report {report} {peer_args} /vicon/a_actuator/a_actuator /vicon/a_pendulum/a_pendulum > {peer_log} 2>&1 &\n\
         PEER=$!\n\
         sleep 1.5\n\
         {emns} script {s} --rig ros2:domain=0 --operator auto --record {rec} {emns_args} > {log} 2>&1\n\
         CODE=$?\n\
         wait $PEER\n\
         exit $CODE\n",
        peer = root().join("tests/ros2/peer.py").display(),
        report = report.display(),
        peer_log = peer_log.display(),
        emns = env!("CARGO_BIN_EXE_emns"),
        s = s.display(),
        rec = rec.display(),
        log = log.display(),
    );
    let code = in_namespace(name, &sh, bound_s, || {
        std::fs::read_to_string(&log).unwrap_or_default()
    });
    let out = std::fs::read_to_string(&log).unwrap_or_default();
    assert_ne!(code, 97, "{name}: no loopback in the namespace");
    let report = std::fs::read_to_string(&report)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_else(|| {
            panic!(
                "{name}: the peer wrote no report: {}",
                std::fs::read_to_string(&peer_log).unwrap_or_default()
            )
        });
    Outcome {
        code,
        out,
        report,
        recording: rec,
    }
}

/// Run `sh` in a private network namespace (loopback up, multicast on), at most `bound_s`;
/// past it every process of the namespace is killed by its group and the test fails with
/// `log()`. Returns the shell's exit code (97: no loopback).
fn in_namespace(name: &str, sh: &str, bound_s: u64, log: impl Fn() -> String) -> i32 {
    use std::os::unix::process::CommandExt;
    let sh = format!("ip link set lo up && ip link set lo multicast on || exit 97\n{sh}");
    let mut child = Command::new("unshare")
        .args(["-n", "sh", "-c", &sh])
        .process_group(0)
        .spawn()
        .expect("unshare");
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().expect("wait") {
            return st.code().unwrap_or(-1);
        }
        if t0.elapsed() > Duration::from_secs(bound_s) {
            kill_group(child.id());
            let _ = child.wait();
            panic!("{name}: not done within {bound_s} s: {}", log());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn kill_group(pid: u32) {
    let _ = Command::new("kill")
        .args(["-KILL", "--", &format!("-{pid}")])
        .status();
}

fn last_block_is_zero(rep: &serde_json::Value) -> bool {
    rep["last_block_mA"]
        .as_array()
        .is_some_and(|a| !a.is_empty() && a.iter().all(|v| v.as_i64() == Some(0)))
}

const READS_THE_POSES: &str = "// setup: octomag-1x3d\n\
    let a = rig().agent(\"a\");\n\
    a.release();\n\
    wait(3.0);\n\
    let m = a.angles();\n\
    print(`alpha ${to_deg(m.alpha)} phi ${to_deg(m.phi)}`);\n\
    expect(abs(to_deg(m.alpha) - 1.0) < 1e-9, \"the peer's actuator pose reads as α = 1°\");\n\
    expect(abs(to_deg(m.phi)) < 1e-9, \"the peer's pendulum pose reads as upright\");\n";

#[test]
fn a_cyclone_dds_peer_plays_vicon_and_the_ecb_node_and_emns_runs_through_it() {
    if !have_dds() {
        return;
    }
    let o = run(
        "interop",
        READS_THE_POSES,
        "--duration 11 --services",
        "",
        60,
    );
    assert_eq!(o.code, 0, "{}", o.out);
    assert!(o.out.contains("coils at zero: yes"), "{}", o.out);
    let rep = &o.report;
    // discovery: emns's node as ROS 2 tools see it (ros_discovery_info)
    assert!(
        rep["nodes"]
            .as_array()
            .is_some_and(|n| n.iter().any(|x| x[0] == "/" && x[1] == "emns")),
        "{rep}"
    );
    // the ECB's services: heartbeat set to the run's timeout, enabled, disabled at the end
    let board = &rep["board"];
    assert_eq!(board["heartbeat_ms"], 50, "{board}");
    let enables: Vec<bool> = board["enables"]
        .as_array()
        .expect("enables")
        .iter()
        .filter_map(|v| v.as_bool())
        .collect();
    assert_eq!(enables.first(), Some(&true), "{board}");
    assert_eq!(enables.last(), Some(&false), "{board}");
    assert!(
        board["calls"]["get_act_currents"].as_u64() > Some(100),
        "{board}"
    );
    assert!(
        board["calls"]["get_coil_temp"].as_u64() > Some(3),
        "{board}"
    );
    assert!(o.out.contains("hottest coil 31.0 °C"), "{}", o.out);
    // every block at the control rate, the last one zero, on the channel map
    let log = emns::record::reader::Log::read(&o.recording).expect("recording");
    let ticks = log.json("/coils/command").expect("commands").len();
    let blocks = rep["blocks"].as_u64().expect("blocks") as usize;
    assert!(
        blocks as f64 >= 0.95 * ticks as f64,
        "{blocks} blocks, {ticks} ticks"
    );
    assert!(last_block_is_zero(rep), "{rep}");
    assert!(rep["peak_mA"].as_i64() > Some(0), "{rep}");
    assert_eq!(rep["releases"][0], "a", "{rep}");
    // the heartbeat from the first block to the last: no gap a 50-ms board timeout trips on
    // (mlockall once stalled the whole process for 54 ms at the loop's start: now the memory
    // is locked before the backend starts)
    let gap = rep["max_gap_s"].as_f64().expect("gaps");
    assert!(
        gap < 0.05,
        "a {:.1} ms gap between blocks: {rep}",
        gap * 1e3
    );
    eprintln!(
        "MEASURED ros2 interop: {blocks} blocks for {ticks} ticks, largest gap {:.1} ms; {}",
        rep["max_gap_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
        o.out
            .lines()
            .filter(|l| l.starts_with("ros2 link") || l.starts_with("latency"))
            .collect::<Vec<_>>()
            .join(" · ")
    );
}

#[test]
fn a_peer_without_the_boards_services_is_refused_with_the_name_and_force_runs() {
    if !have_dds() {
        return;
    }
    let o = run("refused", READS_THE_POSES, "--duration 6", "", 60);
    assert_eq!(o.code, 2, "{}", o.out);
    assert!(
        o.out
            .contains("the ECB service /ECB/enable_currents is not offered")
            && o.out.contains("ros2 service list")
            && o.out.contains("--force"),
        "{}",
        o.out
    );
    // nothing but zero blocks went out
    assert_eq!(o.report["peak_mA"], 0, "{}", o.report);
    let o = run("forced", READS_THE_POSES, "--duration 10", "--force", 60);
    assert_eq!(o.code, 0, "{}", o.out);
    assert!(
        o.out
            .contains("not offered (--force): /ECB/enable_currents"),
        "{}",
        o.out
    );
    assert!(last_block_is_zero(&o.report), "{}", o.report);
}

#[test]
fn when_the_peers_poses_stop_emns_ramps_down_and_the_last_block_is_zero() {
    if !have_dds() {
        return;
    }
    let src = "// setup: octomag-1x3d\n\
        let a = rig().agent(\"a\");\n\
        a.release();\n\
        wait(10.0);\n";
    let o = run(
        "stale",
        src,
        "--duration 12 --services --poses-until 4",
        "",
        60,
    );
    assert_eq!(o.code, 1, "{}", o.out);
    assert!(o.out.contains("stale measurements"), "{}", o.out);
    assert!(o.out.contains("coils at zero: yes"), "{}", o.out);
    assert!(last_block_is_zero(&o.report), "{}", o.report);
    let enables = o.report["board"]["enables"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    assert_eq!(
        enables.last().and_then(|v| v.as_bool()),
        Some(false),
        "{}",
        o.report
    );
}

/// The shell of a test against `emns rig-emulator --ros2 --setup SETUP`: the emulator in the
/// background, then `body` (which sets CODE), then the emulator stopped. Returns it with the
/// emulator's and emns's logs.
fn with_emulator(
    name: &str,
    setup: &str,
    body: impl Fn(&str) -> String,
) -> (String, PathBuf, PathBuf) {
    let emu_log = tmp(&format!("{name}.emulator.log"));
    let log = tmp(&format!("{name}.emns.log"));
    let sh = format!(
        "{emns} rig-emulator --ros2 --setup {setup} --duration 90 > {emu_log} 2>&1 &\n\
         EMU=$!\n\
         sleep 1\n\
         {body}\n\
         kill $EMU; wait $EMU\n\
         exit $CODE\n",
        emns = env!("CARGO_BIN_EXE_emns"),
        emu_log = emu_log.display(),
        body = body(&log.display().to_string()),
    );
    (sh, emu_log, log)
}

#[test]
fn the_two_agent_circles_experiment_passes_through_rig_emulator_ros2() {
    if !have_dds() {
        return;
    }
    let (sh, emu_log, log) = with_emulator("circles", "octomag-2x3d", |log| {
        format!(
            "{emns} script {exp} --rig ros2:domain=0,stale_ms=40 --operator auto > {log} 2>&1\nCODE=$?",
            emns = env!("CARGO_BIN_EXE_emns"),
            exp = root().join("experiments/octomag_2x3d_circles.rhai").display(),
        )
    });
    let code = in_namespace("circles", &sh, 150, || {
        std::fs::read_to_string(&log).unwrap_or_default()
    });
    let out = std::fs::read_to_string(&log).unwrap_or_default();
    let emu = std::fs::read_to_string(&emu_log).unwrap_or_default();
    if let Some(stall) = common::stalled(&out) {
        eprintln!("the machine stalled the run (not a ROS 2 result): {stall}");
    }
    assert_eq!(code, 0, "{out}\n--- emulator:\n{emu}");
    assert!(out.contains("expectations: 4 passed, 0 failed"), "{out}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(out.contains("heartbeat timeout 50 ms"), "{out}");
    assert!(emu.contains(" 0 timeouts"), "{emu}");
    assert!(!emu.contains("command timeout"), "{emu}");
    eprintln!(
        "MEASURED ros2 circles: {}",
        out.lines()
            .filter(|l| l.contains("largest current")
                || l.starts_with("latency")
                || l.contains("of which"))
            .collect::<Vec<_>>()
            .join(" · ")
    );
}

#[test]
fn emns_killed_over_ros2_the_emulators_driver_timeout_zeroes_the_coils() {
    if !have_dds() {
        return;
    }
    let src = "// setup: octomag-1x3d\n\
        let a = rig().agent(\"a\");\n\
        a.release();\n\
        wait(30.0);\n";
    let s = tmp("sigkill.rhai");
    std::fs::write(&s, src).expect("script");
    let (sh, emu_log, log) = with_emulator("sigkill", "octomag-1x3d", |log| {
        format!(
            "{emns} script {s} --rig ros2:domain=0,stale_ms=40 --operator auto > {log} 2>&1 &\nRUN=$!\nsleep 5\nkill -0 $RUN && kill -KILL $RUN\nCODE=$?\nsleep 1",
            emns = env!("CARGO_BIN_EXE_emns"),
            s = s.display(),
        )
    });
    let code = in_namespace("sigkill", &sh, 60, || {
        std::fs::read_to_string(&log).unwrap_or_default()
    });
    let out = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(code, 0, "emns was not running at the kill: {out}");
    let (line, gap_ms) = common::emulator_timeout(
        || std::fs::read_to_string(&emu_log).unwrap_or_default(),
        || out.clone(),
    );
    assert!((50.0..=53.0).contains(&gap_ms), "{line}");
    eprintln!("MEASURED ros2 sigkill: {line}");
}
