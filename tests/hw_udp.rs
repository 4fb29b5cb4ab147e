//! The hardware path end to end over real loopback sockets: `emns script --rig udp:…`
//! against `emns rig-emulator` in its own process, with the faults of issue 11 injected by
//! the emulator (per packet, seeded) or on a schedule (seconds from emns's first command),
//! and the processes killed with SIGKILL. Each test asserts the outcome (keeps balancing /
//! holds / ramps down / zero within N periods), that the event is in the recording, that
//! the recording is finalized, and the exit code. One more test drives emns from the Python
//! driver bridge written from docs/protocol.md alone.
//!
//! The tests run one at a time (a lock): both processes are real-time loops and the
//! machine has two cores. Every child has a time bound and is killed on drop.

mod common;
use emns::record::reader::Log;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::serial;

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("hw", name)
}

use common::free_udp_port as free_port;

/// A child process killed when dropped.
struct Proc {
    child: Child,
    out: PathBuf,
}

impl Proc {
    fn log(&self) -> String {
        std::fs::read_to_string(&self.out).unwrap_or_default()
    }
    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

fn spawn(args: &[&str], out: &Path) -> Proc {
    let f = std::fs::File::create(out).expect("log file");
    let e = f.try_clone().expect("clone");
    let child = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(f)
        .stderr(e)
        .spawn()
        .expect("spawn emns");
    Proc {
        child,
        out: out.to_path_buf(),
    }
}

/// An emulator for `setup` with `faults`, listening on a fresh port and sending frames to
/// another; returns it with (driver port, mocap port).
fn emulator(name: &str, setup: &str, faults: &str) -> (Proc, u16, u16) {
    let (dp, mp) = (free_port(), free_port());
    let p = spawn(
        &[
            "rig-emulator",
            "--setup",
            setup,
            "--driver-port",
            &dp.to_string(),
            "--mocap-to",
            &format!("127.0.0.1:{mp}"),
            "--faults",
            faults,
            "--duration",
            "90",
        ],
        &tmp(&format!("{name}.emulator.log")),
    );
    let t0 = Instant::now();
    while !p.log().contains("emulator:") {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "emulator did not start: {}",
            p.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    (p, dp, mp)
}

/// The result of an emns run.
struct Run {
    code: i32,
    out: String,
    recording: PathBuf,
}

impl Run {
    fn log(&self) -> Log {
        Log::read(&self.recording).expect("the recording is finalized and readable")
    }
    fn end(&self) -> std::collections::BTreeMap<String, String> {
        self.log()
            .meta("emns.end")
            .cloned()
            .expect("emns.end metadata: the recording was finalized")
    }
    fn safety_events(&self) -> Vec<String> {
        self.log()
            .json("/events")
            .expect("events")
            .iter()
            .filter(|e| e["kind"] == "safety")
            .map(|e| e["label"].as_str().unwrap_or("").to_string())
            .collect()
    }
}

fn emns_script(name: &str, src: &str, dp: u16, mp: u16, rig_extra: &str, bound_s: u64) -> Run {
    let script = tmp(&format!("{name}.rhai"));
    std::fs::write(&script, src).expect("script");
    let rec = tmp(&format!("{name}.mcap"));
    let rig = format!("udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp}{rig_extra}");
    let args = vec![
        "script",
        script.to_str().expect("utf8"),
        "--rig",
        &rig,
        "--operator",
        "auto",
        "--record",
        rec.to_str().expect("utf8"),
    ];
    let mut p = spawn(&args, &tmp(&format!("{name}.emns.log")));
    let t0 = Instant::now();
    let code = loop {
        if let Some(st) = p.child.try_wait().expect("wait") {
            break st.code().unwrap_or(-1);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(bound_s),
            "emns did not end within {bound_s} s: {}",
            p.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    Run {
        code,
        out: p.log(),
        recording: rec,
    }
}

/// One pendulum, released, balancing for `run_s`; the expectation is that it stays up.
fn one(run_s: f64) -> String {
    format!(
        "// setup: octomag-1x3d\n\
         let a = rig().agent(\"a\");\n\
         a.release();\n\
         wait({run_s});\n\
         let s = a.stats(2.0);\n\
         print(`phi_max ${{to_deg(s.phi_max)}} current_max ${{s.current_max_a}}`);\n\
         expect_lt(s.phi_max, deg(3.0), \"upright\");\n"
    )
}

/// The common checks of every run: coils at zero at the end, recording finalized with the
/// exit code, the UDP backend named.
fn finalized(r: &Run) {
    assert!(r.out.contains("coils at zero: yes"), "{}", r.out);
    let end = r.end();
    assert_eq!(
        end.get("exit_code").map(String::as_str),
        Some(r.code.to_string().as_str())
    );
    assert!(
        end.get("backend").is_some_and(|b| b.starts_with("udp")),
        "{end:?}"
    );
    let log = r.log();
    let cmds = log.json("/coils/command").expect("commands");
    let last = cmds.last().expect("a command");
    let currents = emns::record::reader::numbers(last, "currents_a").expect("currents");
    assert!(
        currents.iter().all(|&i| i == 0.0),
        "last command {currents:?}"
    );
}

/// The staleness budget of the keep-balancing tests: this CI machine is a VM that stalls a
/// process for up to ~20 ms now and then (measured: lateness maxima of 5–26 ms of a
/// SCHED_FIFO loop), which the default 20 ms budget would turn into a ramp-down whatever
/// the fault. 40 ms keeps the tests about the fault, not the VM.
const VM_STALE: &str = ",stale_ms=40";

/// Keeps balancing through the fault: exit 0, no stop other than the end of the script.
fn keeps_balancing(name: &str, faults: &str) -> Run {
    let _g = serial();
    let (emu, dp, mp) = emulator(name, "octomag-1x3d", faults);
    let r = emns_script(name, &one(5.0), dp, mp, VM_STALE, 60);
    drop(emu);
    assert_eq!(r.code, 0, "{}", r.out);
    assert!(
        r.out.contains("pass") && !r.out.contains("FAIL"),
        "{}",
        r.out
    );
    let stops: Vec<String> = r
        .safety_events()
        .into_iter()
        .filter(|e| e.contains("stopping"))
        .collect();
    assert_eq!(stops.len(), 1, "{stops:?}");
    assert!(stops[0].contains("completed"), "{stops:?}");
    finalized(&r);
    let phi = r
        .out
        .lines()
        .find(|l| l.contains("phi_max"))
        .unwrap_or("")
        .to_string();
    eprintln!("MEASURED {name}: {phi} · {}", r.end()["link"]);
    r
}

/// Stops because of the fault: exit 1, the stop's reason in the recording, the coils at
/// zero within `max_periods` of `fault_at_s` (run time of the fault ≈ schedule time).
fn stops(name: &str, setup_src: &str, faults: &str, reason: &str, max_periods: f64) -> Run {
    let _g = serial();
    let setup = emns::script::runner::setup_directive(setup_src).expect("setup line");
    let (emu, dp, mp) = emulator(name, &setup, faults);
    let r = emns_script(name, setup_src, dp, mp, "", 60);
    drop(emu);
    assert_eq!(r.code, 1, "{}", r.out);
    let ev = r.safety_events();
    let stop = ev
        .iter()
        .find(|e| e.contains("stopping"))
        .unwrap_or_else(|| panic!("no stop event: {ev:?}"));
    assert!(
        stop.contains(reason),
        "stop `{stop}` is not `{reason}`: {ev:?}"
    );
    let t_of = |e: &str| -> f64 {
        e.trim_start_matches("t = ")
            .split(' ')
            .next()
            .and_then(|v| v.parse().ok())
            .expect("t = … s")
    };
    let off = ev
        .iter()
        .find(|e| e.contains("coils at zero"))
        .expect("off event");
    let first = ev
        .iter()
        .find(|e| !e.contains("clamped"))
        .expect("first event");
    let periods = (t_of(off) - t_of(first)) / 0.005;
    eprintln!(
        "MEASURED {name}: first event → coils at zero {periods:.0} periods ({:.0} ms); stop: {stop}",
        (t_of(off) - t_of(first)) * 1e3
    );
    assert!(
        periods <= max_periods,
        "zero {periods:.0} periods after the first event: {ev:?}"
    );
    finalized(&r);
    r
}

#[test]
fn five_percent_packet_loss_keeps_balancing() {
    keeps_balancing("loss5", "loss=0.05");
}

#[test]
fn thirty_percent_packet_loss_ramps_down_on_staleness() {
    // four frames in a row lost (p = 0.3⁴ per tick) exceed the 20 ms budget within a second
    let r = stops("loss30", &one(8.0), "loss=0.3", "stale", 60.0);
    assert!(r.out.contains("measurement"), "{}", r.out);
}

#[test]
fn delay_and_jitter_up_to_three_periods_keep_balancing() {
    // 5 ms capture latency + 5–10 ms link delay: 10–15 ms capture → arrival (up to three
    // periods). At 20 ms the loop is at its stability edge (the latency × calibration study:
    // no run upright from 20 ms on), where |φ| within 3° held in only ~3 of 4 runs.
    let r = keeps_balancing("delay", "delay_ms=5,jitter_ms=5");
    let end = r.end();
    let p99: f64 = end["latency_p99_s"].parse().expect("latency");
    assert!(p99 > 0.012 && p99 < 0.03, "latency p99 {p99}");
}

#[test]
fn reordered_and_duplicated_frames_are_dropped_and_it_keeps_balancing() {
    let r = keeps_balancing("reorder", "reorder=0.2,dup=0.2");
    let link = r.end()["link"].clone();
    let old: u64 = link
        .split(" old or duplicate")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|s| s.trim().parse().ok())
        .expect("old count");
    assert!(old > 100, "{link}");
}

#[test]
fn corrupt_packets_are_rejected_and_it_keeps_balancing() {
    let r = keeps_balancing("corrupt", "corrupt=0.03,bad_version=0.03,truncate=0.03");
    let link = r.end()["link"].clone();
    let rejected: u64 = link
        .split(" rejected")
        .next()
        .and_then(|s| s.rsplit(", ").next())
        .and_then(|s| s.trim().parse().ok())
        .expect("rejected count");
    assert!(rejected > 50, "{link}");
}

#[test]
fn frozen_motion_capture_holds_then_ramps_down() {
    let r = stops("freeze", &one(6.0), "freeze=2+2", "stale", 60.0);
    assert!(r
        .safety_events()
        .iter()
        .any(|e| e.contains("holding the last command")));
}

#[test]
fn a_motion_capture_dropout_of_a_tenth_of_a_second_ramps_down() {
    stops("dropout01", &one(6.0), "dropout=2+0.1", "stale", 60.0);
}

#[test]
fn a_motion_capture_dropout_of_two_seconds_ramps_down() {
    stops("dropout2", &one(6.0), "dropout=2+2", "stale", 60.0);
}

#[test]
fn a_lost_rigid_body_drops_its_agent_and_the_other_keeps_balancing() {
    let _g = serial();
    // body 2 is the left agent's pendulum (default ids: agent k → 2k+1, 2k+2)
    let (emu, dp, mp) = emulator("body", "octomag-2x3d", "body_lost=2@3");
    let src = "// setup: octomag-2x3d\n\
        let l = rig().agent(\"left\");\n\
        let r = rig().agent(\"right\");\n\
        l.release();\n\
        r.release();\n\
        wait(6.0);\n\
        let s = r.stats(2.0);\n\
        expect_lt(s.phi_max, deg(3.0), \"right upright\");\n";
    let run = emns_script("body", src, dp, mp, VM_STALE, 60);
    drop(emu);
    let ev = run.safety_events();
    assert!(
        ev.iter().any(|e| e.contains("agent left not tracked")),
        "{ev:?}\n{}",
        run.out
    );
    assert!(
        !ev.iter().any(|e| e.contains("right not tracked")),
        "{ev:?}"
    );
    assert_eq!(run.code, 0, "{}", run.out);
    finalized(&run);
}

#[test]
fn a_driver_fault_ramps_down() {
    stops(
        "driverfault",
        &one(6.0),
        "driver_fault=2",
        "driver fault",
        60.0,
    );
}

#[test]
fn driver_over_temperature_ramps_down() {
    stops(
        "overtemp",
        &one(6.0),
        "overtemp=2",
        "over-temperature",
        60.0,
    );
}

#[test]
fn a_coil_the_driver_reads_hot_ramps_down_at_its_limit_before_the_boards_latch() {
    // from 1 s coil 0's reading climbs 20 °C/s (a failed cooling circuit): emns warns at
    // 70 °C, ramps down at the default 80 °C, before the board latches its own at 95 °C
    let r = stops("heating", &one(8.0), "heating=1", "coil 0 at 8", 200.0);
    let ev = r.safety_events();
    assert!(
        ev.iter()
            .any(|e| e.contains("coil 0 at 7") && e.contains("limit 80.0 °C")),
        "the warning 10 °C below the limit: {ev:?}"
    );
    let stop = ev.iter().find(|e| e.contains("stopping")).expect("stop");
    assert!(stop.contains("reached its limit of 80.0 °C"), "{stop}");
    let safety = r.log().json("/safety").expect("/safety");
    let hottest = safety
        .iter()
        .filter_map(|m| emns::record::reader::numbers(m, "coil_temp_c"))
        .filter_map(|t| t.first().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (80.0..95.0).contains(&hottest),
        "the recorded readings of coil 0 peak at {hottest} °C"
    );
    eprintln!("MEASURED heating: {stop}; hottest recorded {hottest:.1} °C");
}

#[test]
fn a_silent_driver_is_a_lost_link_and_emns_ramps_down() {
    // statuses stop at 2 s (commands still applied): lost after 100 ms, then the ramp
    let r = stops(
        "silent",
        &one(6.0),
        "driver_silent=2",
        "link lost: no status from the driver",
        80.0,
    );
    assert!(r.out.contains("link lost"), "{}", r.out);
}

#[test]
fn a_killed_emulator_stops_the_run_and_emns_ramps_down() {
    let _g = serial();
    let (mut emu, dp, mp) = emulator("emukill", "octomag-1x3d", "");
    let killer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(3));
        emu.kill();
        emu
    });
    let r = emns_script("emukill", &one(8.0), dp, mp, "", 60);
    drop(killer.join());
    assert_eq!(r.code, 1, "{}", r.out);
    // frames and statuses stop together: the frames' 20 ms budget runs out first
    let ev = r.safety_events();
    let stop = ev.iter().find(|e| e.contains("stopping")).expect("a stop");
    assert!(
        stop.contains("stale") || stop.contains("link lost"),
        "{ev:?}"
    );
    let t = |e: &String| -> f64 {
        e.trim_start_matches("t = ")
            .split(' ')
            .next()
            .and_then(|v| v.parse().ok())
            .expect("t")
    };
    let off = ev
        .iter()
        .find(|e| e.contains("coils at zero"))
        .expect("off");
    assert!(t(off) - t(stop) <= 0.26, "{ev:?}");
    assert!(t(stop) > 2.5 && t(stop) < 3.5, "{ev:?}");
    finalized(&r);
}

#[test]
fn emns_killed_with_sigkill_leaves_the_coils_off_within_the_driver_timeout() {
    let _g = serial();
    let (emu, dp, mp) = emulator("sigkill", "octomag-1x3d", "");
    let script = tmp("sigkill.rhai");
    std::fs::write(&script, one(30.0)).expect("script");
    // the VM's stalls must not end the run before the kill (see VM_STALE)
    let rig = format!("udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp}{VM_STALE}");
    let mut p = spawn(
        &[
            "script",
            script.to_str().expect("utf8"),
            "--rig",
            &rig,
            "--operator",
            "auto",
        ],
        &tmp("sigkill.emns.log"),
    );
    std::thread::sleep(Duration::from_secs(3));
    p.kill(); // SIGKILL: no handler, no ramp, no last command
    let (line, gap_ms) = common::emulator_timeout(
        || emu.log(),
        || std::fs::read_to_string(tmp("sigkill.emns.log")).unwrap_or_default(),
    );
    assert!((50.0..=53.0).contains(&gap_ms), "{line}");
    // and the currents follow the zeroing down within a few driver time constants
    std::thread::sleep(Duration::from_millis(300));
    let log = emu.log();
    let below = log
        .lines()
        .skip_while(|l| !l.contains(&line))
        .find(|l| l.contains("below 1 %"))
        .unwrap_or_else(|| panic!("{log}"));
    let ms: f64 = below
        .split(") ")
        .nth(1)
        .and_then(|s| s.split(" ms").next())
        .and_then(|s| s.parse().ok())
        .expect("decay time");
    assert!(ms < 60.0, "{below}");
    eprintln!("SIGKILL: {line}\n{below}");
}

#[test]
fn the_two_agent_circles_experiment_passes_on_the_emulator_as_on_the_simulated_rig() {
    let _g = serial();
    let (emu, dp, mp) = emulator("circles", "octomag-2x3d", "");
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/octomag_2x3d_circles.rhai"),
    )
    .expect("experiment");
    let r = emns_script("circles", &src, dp, mp, VM_STALE, 90);
    std::thread::sleep(Duration::from_millis(100));
    let emu_log = emu.log();
    drop(emu);
    assert_eq!(r.code, 0, "{}", r.out);
    // the driver heard from emns every period, from the first command to the session's end
    assert!(!emu_log.contains("command timeout"), "{emu_log}");
    assert!(emu_log.contains("emns ended its session"), "{emu_log}");
    assert!(r.out.contains("driver faults seen: none"), "{}", r.out);
    assert!(
        r.out.contains("expectations: 4 passed, 0 failed"),
        "{}",
        r.out
    );
    finalized(&r);
    // the loop kept its period: the jitter recorded at the end of the run
    let end = r.end();
    assert!(
        end.contains_key("jitter_p99_s") && end.contains_key("latency_p50_s"),
        "{end:?}"
    );
}

/// Learning control in real time over the link: the learner's matrices are built and the
/// updates computed on the script thread while the loop ticks; a new feed-forward takes
/// effect at a period's start.
#[test]
fn learning_control_learns_over_the_link_while_the_loop_keeps_its_period() {
    let _g = serial();
    let (emu, dp, mp) = emulator("ilc", "octomag-1x3d", "");
    let src = "// setup: octomag-1x3d\n\
        import \"emns/ilc\" as ilc;\n\
        import \"emns/trajectories\" as traj;\n\
        let a = rig().agent(\"a\");\n\
        a.release();\n\
        wait(2.0);\n\
        a.integrator.enable();\n\
        wait(1.0);\n\
        let res = ilc::learn([a], traj::circle(#{ amplitude: deg(1.0), freq_hz: 1.0 }), #{ period_s: 1.0, trials: 3 });\n\
        let r = res.rms_alpha.a;\n\
        let b = res.best.a;\n\
        print(`ilc rms alpha ${to_deg(r[0])} -> ${to_deg(r[b])} (trial ${b})`);\n\
        expect(r[b] * 3.0 <= r[0] && res.rms_beta.a[b] * 3.0 <= res.rms_beta.a[0], \"α and β errors 3× smaller\");\n\
        expect_lt(a.stats(1.0).phi_max, deg(3.0), \"upright\");\n";
    let r = emns_script("ilc", src, dp, mp, VM_STALE, 60);
    drop(emu);
    assert_eq!(r.code, 0, "{}", r.out);
    assert!(
        r.out.contains("expectations: 2 passed, 0 failed"),
        "{}",
        r.out
    );
    finalized(&r);
    // the learning curve is in the recording (what `emns plot --preset ilc` draws)
    let trials = r
        .log()
        .json("/script/log")
        .expect("the run log")
        .iter()
        .filter(|e| {
            e["message"]
                .as_str()
                .unwrap_or("")
                .starts_with("ilc trial:")
        })
        .count();
    assert!(trials >= 3, "{trials} trial lines:\n{}", r.out);
    let line = r
        .out
        .lines()
        .find(|l| l.contains("ilc rms alpha"))
        .unwrap_or("");
    eprintln!("MEASURED ilc over UDP: {line}");
}

#[test]
fn a_second_run_on_the_same_driver_is_a_new_session_and_no_timeout_trips_between() {
    let _g = serial();
    let (emu, dp, mp) = emulator("sessions", "octomag-1x3d", "");
    let first = emns_script("sessions1", &one(1.0), dp, mp, VM_STALE, 60);
    // the operator puts the pendulum back (the emulator's hand takes it at the end)
    std::thread::sleep(Duration::from_secs(2));
    let second = emns_script("sessions2", &one(1.0), dp, mp, VM_STALE, 60);
    std::thread::sleep(Duration::from_millis(100));
    let log = emu.log();
    drop(emu);
    for r in [&first, &second] {
        assert_eq!(r.code, 0, "{}", r.out);
        assert!(r.out.contains("driver faults seen: none"), "{}", r.out);
        finalized(r);
    }
    // each run's numbers start at 1: the second is applied as a new session after the end
    assert_eq!(log.matches("emns ended its session").count(), 2, "{log}");
    assert!(log.contains("a new session"), "{log}");
    assert!(!log.contains("command timeout"), "{log}");
}

#[test]
fn a_missing_driver_is_refused_before_anything_is_energised() {
    let _g = serial();
    let (dp, mp) = (free_port(), free_port());
    let r = emns_script("nodriver", &one(1.0), dp, mp, ",connect_s=0.5", 20);
    assert_eq!(r.code, 2, "{}", r.out);
    assert!(r.out.contains("no status from the driver"), "{}", r.out);
    assert!(r.out.contains("rig-emulator"), "{}", r.out);
}

#[test]
fn the_python_bridge_written_from_the_protocol_document_drives_emns() {
    let _g = serial();
    let mp = free_port();
    let port_file = tmp("py.port");
    let report = tmp("py.json");
    let _ = std::fs::remove_file(&port_file);
    let mut py = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/udp_driver.py"))
        .args(["--port", "0", "--port-file"])
        .arg(&port_file)
        .args(["--mocap-to", &format!("127.0.0.1:{mp}")])
        .args(["--coils", "8", "--bodies", "1,2", "--tilt-deg", "1.0"])
        // a driver stricter than emns's default: its 20-ms timeout must never trip on a
        // healthy run (the heartbeat runs from the first packet to the last)
        .args(["--timeout-ms", "20"])
        .args(["--duration", "8", "--report"])
        .arg(&report)
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    let t0 = Instant::now();
    let dp: u16 = loop {
        if let Some(p) = std::fs::read_to_string(&port_file)
            .ok()
            .and_then(|s| s.trim().parse().ok())
        {
            break p;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "python bridge did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    // a fixed pose 1° off upright: the controller asks for currents; no physics answers
    let src = "// setup: octomag-1x3d\n\
        let a = rig().agent(\"a\");\n\
        a.release();\n\
        wait(2.0);\n\
        let m = a.angles();\n\
        print(`alpha ${to_deg(m.alpha)}`);\n\
        expect(abs(to_deg(m.alpha) - 1.0) < 1e-6, \"the bridge's pose reads as α = 1°\");\n";
    let r = emns_script("py", src, dp, mp, "", 30);
    let st = py.wait().expect("python ends");
    let mut err = String::new();
    if let Some(mut e) = py.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    assert!(st.success(), "python bridge failed: {err}");
    assert_eq!(r.code, 0, "{}", r.out);
    finalized(&r);
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
    assert_eq!(rep["rejected"], 0, "{rep}");
    assert!(rep["commands"].as_u64().unwrap_or(0) > 300, "{rep}");
    assert!(
        rep["max_abs_current_a"].as_f64().unwrap_or(0.0) > 0.01,
        "{rep}"
    );
    assert_eq!(rep["releases"], serde_json::json!([0]), "{rep}");
    assert_eq!(rep["last_enable"], false, "{rep}");
    assert_eq!(rep["timeout_ms_seen"], 50, "{rep}");
    assert_eq!(rep["timeouts"], serde_json::json!([]), "{rep}");
    assert_eq!(rep["sessions"], 1, "{rep}");
    assert_eq!(rep["ended"], true, "the session ends with END: {rep}");
    let gap = rep["max_gap_ms"].as_f64().unwrap_or(f64::INFINITY);
    assert!(gap < 15.0, "a command every period from the first: {rep}");
    assert!(
        rep["last_currents"]
            .as_array()
            .is_some_and(|v| v.iter().all(|i| i.as_f64() == Some(0.0))),
        "{rep}"
    );
    // emns read the bridge's statuses: the measured currents in the recording are the
    // applied set-points the bridge echoed
    let log = r.log();
    let meas = log.json("/coils/measured").expect("measured");
    assert!(meas
        .iter()
        .any(|m| emns::record::reader::numbers(m, "currents_a")
            .is_some_and(|v| v.iter().any(|i| i.abs() > 0.01))));
}

#[test]
fn on_hardware_an_infeasible_configuration_is_refused_before_it_is_applied() {
    let _g = serial();
    // the paper's 2×2D field alignment at 65 mT needs a coil beyond 16 A: the preflight
    // that only warns on the simulated rig refuses on the UDP backend (without --force)
    let (emu, dp, mp) = emulator("refuse", "octomag-2x2d", "");
    let src = "// setup: octomag-2x2d\n\
        let rig = rig();\n\
        let l = rig.agent(\"left\");\n\
        rig.control(#{ paradigm: \"field\", field_t: 0.065, allocation: \"field_alignment\" });\n\
        l.release();\n\
        wait(1.0);\n";
    let r = emns_script("refuse", src, dp, mp, "", 30);
    drop(emu);
    assert_eq!(r.code, 2, "{}", r.out);
    assert!(r.out.contains("refusing to energise"), "{}", r.out);
    assert!(r.out.contains("--force"), "{}", r.out);
    finalized(&r);
    // the torque controller of the start ran (the operator holds the pendulums), the
    // field configuration was never applied: no coil came near its 16.7 A
    let log = r.log();
    let cmds = log.json("/coils/command").expect("commands");
    let peak = cmds
        .iter()
        .filter_map(|c| emns::record::reader::numbers(c, "currents_a"))
        .flatten()
        .fold(0.0f64, |m, i| m.max(i.abs()));
    assert!(peak < 4.0, "peak command {peak} A");
}

#[test]
fn the_setups_rig_table_selects_the_udp_backend_without_a_flag() {
    let _g = serial();
    let (dp, mp) = (free_port(), free_port());
    let setup = tmp("rigsetup.toml");
    std::fs::write(
        &setup,
        format!(
            "name = \"lab-octomag\"\nsystem = \"octomag\"\n\
             rig = \"udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp},connect_s=0.5\"\n\
             [[agents]]\nname = \"a\"\nagent = \"octomag_pendulum\"\npivot_m = [0.0, 0.0, -0.033]\n\
             mocap_bodies = [7, 8]\n"
        ),
    )
    .expect("setup");
    let script = tmp("rigsetup.rhai");
    std::fs::write(
        &script,
        "let a = rig().agent(\"a\");\na.release();\nwait(1.0);\n",
    )
    .expect("script");
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["script", script.to_str().expect("utf8"), "--setup"])
        .arg(&setup)
        .stdin(Stdio::null())
        .output()
        .expect("emns");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.status.code(), Some(2), "{text}");
    // nothing listens there: the setup's rig was used, and the error names the fix
    assert!(text.contains(&format!("127.0.0.1:{dp}")), "{text}");
    assert!(text.contains("no status from the driver"), "{text}");
    assert!(text.contains("`a` (bodies 7 and 8)"), "{text}");
    // --rig sim overrides the setup
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "script",
            script.to_str().expect("utf8"),
            "--rig",
            "sim",
            "--setup",
        ])
        .arg(&setup)
        .stdin(Stdio::null())
        .output()
        .expect("emns");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn without_privileges_the_real_time_loop_runs_on_and_says_what_was_refused() {
    // as an unprivileged user (setpriv to nobody; this test needs root to drop to it)
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    let setpriv = Path::new("/usr/bin/setpriv").exists();
    if !(root && setpriv) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI runs as root with util-linux's setpriv"
        );
        eprintln!("skipping: needs root and setpriv to drop privileges");
        return;
    }
    let dir = std::env::temp_dir().join(format!("emns-hw-nopriv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let script = dir.join("rt.rhai");
    std::fs::write(
        &script,
        "let a = rig().agent(\"a\");\na.release();\nwait(1.0);\n",
    )
    .expect("script");
    for p in [&dir, &script] {
        let mode = if p.is_dir() { 0o755 } else { 0o644 };
        std::fs::set_permissions(p, std::os::unix::fs::PermissionsExt::from_mode(mode))
            .expect("chmod");
    }
    let out = Command::new("setpriv")
        .args(["--reuid", "65534", "--regid", "65534", "--clear-groups"])
        .arg(env!("CARGO_BIN_EXE_emns"))
        .args(["script", script.to_str().expect("utf8"), "--realtime"])
        .current_dir(&dir)
        .stdin(Stdio::null())
        .output()
        .expect("setpriv");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = text
        .lines()
        .find(|l| l.contains("real-time loop:"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains("refused") && line.contains("SCHED_FIFO 80"),
        "{line}"
    );
    assert!(line.contains("running on without"), "{line}");
    assert_eq!(
        text.matches("real-time loop:").count(),
        1,
        "said once: {text}"
    );
    assert!(text.contains("coils at zero: yes"), "{text}");
}

/// The emulator process stopped (SIGSTOP) for 15 ms twice a second, as this VM's
/// hypervisor does now and then: its physics catches up in a burst and the frames of the
/// burst reach emns together, stamped with their capture times. emns keeps balancing and
/// its velocity estimate stays what a balancing pendulum does. (Measured: 0.17 rad/s at
/// most; the fixed-period estimator of before read 0.13 rad/s here — a balanced pendulum
/// moves too little for the bunching to matter; `control::lqri`'s unit tests show the
/// estimator itself.)
#[test]
fn frames_arriving_in_bursts_after_the_sender_stalls_keep_it_balancing() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let _g = serial();
    let (emu, dp, mp) = emulator("bursts", "octomag-1x3d", "");
    let pid = emu.child.id() as i32;
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let staller = std::thread::spawn(move || {
        let mut stalls = 0u32;
        while !stop2.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(485));
            // SAFETY: signals to our own child process
            unsafe { libc::kill(pid, libc::SIGSTOP) };
            std::thread::sleep(Duration::from_millis(15));
            unsafe { libc::kill(pid, libc::SIGCONT) };
            stalls += 1;
        }
        stalls
    });
    let r = emns_script("bursts", &one(6.0), dp, mp, VM_STALE, 60);
    stop.store(true, Ordering::Relaxed);
    let stalls = staller.join().expect("staller");
    drop(emu);
    assert!(stalls >= 10, "{stalls} stalls");
    assert_eq!(r.code, 0, "{}", r.out);
    assert!(
        r.out.contains("pass") && !r.out.contains("FAIL"),
        "{}",
        r.out
    );
    finalized(&r);
    let states = r.log().json("/agent/a/state").expect("states");
    let rate_max = states
        .iter()
        .filter(|s| s["t_s"].as_f64().unwrap_or(0.0) > 2.0)
        .filter_map(|s| s["rate_rad_s"]["phi"].as_f64())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!(
        "MEASURED bursts: {stalls} stalls of 15 ms, max |dphi/dt| estimate {rate_max:.3} rad/s"
    );
    assert!(rate_max < 0.5, "velocity estimate {rate_max} rad/s");
}

/// The 2×3D balance over the UDP emulator with 25 ms of link delay on its frames (30 ms from
/// capture to command with the motion capture's own 5 ms): the delay-compensated controller
/// (the default, its horizon from the frames' capture stamps) keeps both pendulums up for 12 s;
/// the paper's controller (`delay_compensation: false`) brings them down.
#[test]
fn at_30_ms_over_the_link_the_compensated_controller_stands_and_the_papers_falls() {
    let _g = serial();
    let script = |compensated: bool| {
        format!(
            "// setup: octomag-2x3d\n\
             import \"emns/release\" as release;\n\
             rig().control(#{{ delay_compensation: {compensated} }});\n\
             let l = rig().agent(\"left\");\n\
             let r = rig().agent(\"right\");\n\
             release::sequential([l, r], #{{ integrator_s: 2.0 }});\n\
             wait(12.0);\n\
             let sl = l.stats(10.0);\n\
             let sr = r.stats(10.0);\n\
             expect_lt(sl.phi_max, deg(2.0), \"left upright\");\n\
             expect_lt(sr.phi_max, deg(2.0), \"right upright\");\n"
        )
    };
    for compensated in [true, false] {
        let name = format!("delay30_{compensated}");
        let (_emu, dp, mp) = emulator(&name, "octomag-2x3d", "delay_ms=25");
        let r = emns_script(
            &name,
            &script(compensated),
            dp,
            mp,
            ",max_latency_ms=60",
            90,
        );
        finalized(&r);
        if compensated {
            assert_eq!(r.code, 0, "{}", r.out);
            // the horizon was the frames' measured age: capture → command about 30 ms
            let p50 = r
                .out
                .split("latency capture → command: p50 ")
                .nth(1)
                .and_then(|s| s.split(" ms").next())
                .and_then(|s| s.trim().parse::<f64>().ok())
                .unwrap_or_else(|| panic!("{}", r.out));
            assert!((28.0..33.0).contains(&p50), "p50 {p50} ms: {}", r.out);
        } else {
            assert_ne!(r.code, 0, "the paper's controller at 30 ms: {}", r.out);
            assert!(r.out.contains("tripped"), "{}", r.out);
        }
    }
}
