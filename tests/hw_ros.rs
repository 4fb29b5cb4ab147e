//! The ROS 1 backend against real ROS (Debian's `ros-core`, `python3-rospy`, installed by
//! `.ci/run`): a `roscore` per test on its own loopback port (stopped at the end), `rospy`
//! nodes from `tests/ros/` playing `vicon_bridge` and the ECB node, ROS's own `genmsg`
//! computing the message MD5 sums, and `emns rig-emulator --ros` closing the loop through the
//! master. Every process has a time bound and is killed on drop; the tests run one at a time.
#![cfg(feature = "ros")]

mod common;
use emns::record::reader::Log;
use std::net::TcpListener;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::serial;

fn tmp(name: &str) -> PathBuf {
    common::scratch_file("ros", name)
}

use common::root;

/// ROS is installed (CI installs it; elsewhere the tests skip and say so).
fn have_ros() -> bool {
    let ok = Path::new("/usr/bin/roscore").exists();
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install ros-core (see .ci/run)"
        );
        eprintln!("skipping: roscore is not installed (apt-get install ros-core python3-rospy)");
    }
    ok
}

/// A process group killed (SIGTERM, then SIGKILL) when dropped.
struct Group {
    child: Child,
    out: PathBuf,
}

impl Group {
    fn spawn(cmd: &mut Command, out: &Path) -> Group {
        let f = std::fs::File::create(out).expect("log");
        let e = f.try_clone().expect("log");
        let child = cmd
            .stdin(Stdio::null())
            .stdout(f)
            .stderr(e)
            .process_group(0)
            .spawn()
            .expect("spawn");
        Group {
            child,
            out: out.to_path_buf(),
        }
    }
    fn log(&self) -> String {
        std::fs::read_to_string(&self.out).unwrap_or_default()
    }
    fn signal(&self, sig: i32) {
        // SAFETY: kill on our own child's process group.
        unsafe { libc::kill(-(self.child.id() as i32), sig) };
    }
    fn stop(&mut self) {
        if self.child.try_wait().ok().flatten().is_some() {
            return;
        }
        self.signal(libc::SIGTERM);
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if self.child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.signal(libc::SIGKILL);
        let _ = self.child.wait();
    }
    fn wait_for(&mut self, bound: Duration) -> i32 {
        let t0 = Instant::now();
        loop {
            if let Some(st) = self.child.try_wait().expect("wait") {
                return st.code().unwrap_or(-1);
            }
            assert!(
                t0.elapsed() < bound,
                "did not end within {bound:?}: {}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        self.stop();
    }
}

fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("port")
}

/// `roscore` on its own port. roslaunch starts rosmaster and rosout in sessions of their
/// own, so stopping the launcher's group is not enough: `stop` asks roscore to shut down
/// (SIGINT, as Ctrl-C), then kills whatever of it is left by its unique ROS_HOME.
struct Core {
    group: Group,
    port: u16,
    home: PathBuf,
}

impl Core {
    /// Kill the master process itself (the fault).
    fn kill_master(&self) {
        let _ = Command::new("pkill")
            .args(["-KILL", "-f", &format!("rosmaster --core -p {}", self.port)])
            .status();
    }
}

impl Drop for Core {
    fn drop(&mut self) {
        self.group.signal(libc::SIGINT);
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(5) {
            if self.group.child.try_wait().ok().flatten().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        self.kill_master();
        let _ = Command::new("pkill")
            .args(["-KILL", "-f", &self.home.display().to_string()])
            .status();
        self.group.stop();
    }
}

/// A master on its own port, up and answering.
fn roscore(name: &str) -> (Core, String) {
    let port = free_tcp_port();
    let uri = format!("http://127.0.0.1:{port}");
    let home = tmp(&format!("{name}.roshome"));
    let g = Group::spawn(
        Command::new("roscore")
            .args(["-p", &port.to_string()])
            .env("ROS_IP", "127.0.0.1")
            .env("ROS_MASTER_URI", &uri)
            .env("ROS_HOME", &home),
        &tmp(&format!("{name}.roscore.log")),
    );
    let t0 = Instant::now();
    while !g.log().contains("started core service [/rosout]") {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "roscore: {}",
            g.log()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    (
        Core {
            group: g,
            port,
            home,
        },
        uri,
    )
}

fn ros_env(cmd: &mut Command, uri: &str, name: &str) {
    cmd.env("ROS_MASTER_URI", uri)
        .env("ROS_IP", "127.0.0.1")
        .env("ROS_HOME", tmp(&format!("{name}.roshome")));
}

fn python_node(script: &str, args: &[&str], uri: &str, name: &str) -> Group {
    let mut c = Command::new("/usr/bin/python3");
    c.arg(root().join("tests/ros").join(script)).args(args);
    ros_env(&mut c, uri, name);
    Group::spawn(&mut c, &tmp(&format!("{name}.log")))
}

fn emns(args: &[&str], uri: &str, name: &str) -> Group {
    let mut c = Command::new(env!("CARGO_BIN_EXE_emns"));
    c.args(args);
    ros_env(&mut c, uri, name);
    Group::spawn(&mut c, &tmp(&format!("{name}.log")))
}

fn emulator(setup: &str, faults: &str, uri: &str, name: &str) -> Group {
    let g = emns(
        &[
            "rig-emulator",
            "--ros",
            "--master",
            uri,
            "--setup",
            setup,
            "--faults",
            faults,
            "--duration",
            "90",
        ],
        uri,
        name,
    );
    let t0 = Instant::now();
    while !g.log().contains("emulator:") {
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "emulator: {}",
            g.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    g
}

fn script(name: &str, src: &str) -> PathBuf {
    let p = tmp(&format!("{name}.rhai"));
    std::fs::write(&p, src).expect("script");
    p
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("report")).expect("json")
}

fn one(run_s: f64) -> String {
    format!(
        "// setup: octomag-1x3d\n\
         let a = rig().agent(\"a\");\n\
         a.release();\n\
         wait({run_s});\n\
         let s = a.stats(2.0);\n\
         expect_lt(s.phi_max, deg(3.0), \"upright\");\n"
    )
}

/// The ECB block of a command by the OctoMag's channel map.
fn block(currents_a: &[f64]) -> Vec<i64> {
    let channels = [0usize, 1, 2, 3, 4, 5, 7, 8];
    let mut v = vec![0i64; 320];
    for (i, ch) in currents_a.iter().zip(channels) {
        v[ch] = (i * 1000.0).round() as i64;
    }
    v
}

#[test]
fn message_md5_sums_match_what_ros_computes_and_what_emns_declares() {
    use rosrust::Message;
    let _g = serial();
    if !have_ros() {
        return;
    }
    // genmsg on Debian's std_msgs/geometry_msgs and our shipped mag_msgs/ecb_msgs
    let out = Command::new("/usr/bin/python3")
        .arg(root().join("tests/ros/md5.py"))
        .arg("/usr/share")
        .arg(root().join("ros/msg"))
        .args([
            "--",
            "mag_msgs/CurrentsStamped",
            "ecb_msgs/CurrentsBlockStamped",
            "geometry_msgs/TransformStamped",
            "std_msgs/String",
        ])
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ros: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    use emns::hw::ros::msg;
    let ours = [
        (
            "mag_msgs/CurrentsStamped",
            msg::mag_msgs::CurrentsStamped::md5sum(),
        ),
        (
            "ecb_msgs/CurrentsBlockStamped",
            msg::ecb_msgs::CurrentsBlockStamped::md5sum(),
        ),
        (
            "geometry_msgs/TransformStamped",
            msg::geometry_msgs::TransformStamped::md5sum(),
        ),
        ("std_msgs/String", msg::std_msgs::String::md5sum()),
    ];
    for (t, m) in &ours {
        assert_eq!(ros[*t].as_str(), Some(m.as_str()), "{t}");
    }
    // the well-known sums, as a second source
    assert_eq!(ours[2].1, "b5764a33bfeb3588febc2682852579b0");
    assert_eq!(ours[3].1, "992ce8a1687cec8c8bd883ec73ca41d1");
    // and `rosmsg md5` (from the generated classes Debian ships) agrees for the standard types
    for (t, m) in &ours[2..] {
        let out = Command::new("rosmsg")
            .args(["md5", t])
            .output()
            .expect("rosmsg");
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).trim(),
            m.as_str(),
            "rosmsg md5 {t}"
        );
    }
    // our copies of ROS's definitions compute the same sums as ROS's own files
    let out = Command::new("/usr/bin/python3")
        .arg(root().join("tests/ros/md5.py"))
        .arg(root().join("ros/msg"))
        .args(["--", "geometry_msgs/TransformStamped", "std_msgs/String"])
        .output()
        .expect("python3");
    let own: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(
        own["geometry_msgs/TransformStamped"],
        ros["geometry_msgs/TransformStamped"]
    );
}

#[test]
fn rospy_vicon_and_ecb_nodes_interoperate_with_emns() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    let (_core, uri) = roscore("interop");
    let report = tmp("interop.ecb.json");
    let mut ecb = python_node(
        "ecb_node.py",
        &[
            "--duration",
            "9",
            "--report",
            report.to_str().expect("utf8"),
        ],
        &uri,
        "interop.ecb",
    );
    let _vicon = python_node(
        "vicon_node.py",
        &[
            "--rate",
            "200",
            "--tilt-deg",
            "1.0",
            "--duration",
            "12",
            "/vicon/a_actuator/a_actuator",
            "/vicon/a_pendulum/a_pendulum",
        ],
        &uri,
        "interop.vicon",
    );
    std::thread::sleep(Duration::from_millis(1500));
    let src = "// setup: octomag-1x3d\n\
        let a = rig().agent(\"a\");\n\
        a.release();\n\
        wait(3.0);\n\
        let m = a.angles();\n\
        print(`alpha ${to_deg(m.alpha)} phi ${to_deg(m.phi)}`);\n\
        expect(abs(to_deg(m.alpha) - 1.0) < 1e-9, \"vicon's actuator pose reads as α = 1°\");\n\
        expect(abs(to_deg(m.phi)) < 1e-9, \"vicon's pendulum pose reads as upright\");\n";
    let s = script("interop", src);
    let rec = tmp("interop.mcap");
    let rig = format!("ros1:master={uri}");
    // this rospy ECB node has the topics but none of the board's services: refused, with
    // the service's name and the fix, before anything is energised
    let mut refused = emns(
        &[
            "script",
            s.to_str().expect("utf8"),
            "--rig",
            &rig,
            "--operator",
            "auto",
        ],
        &uri,
        "interop.refused",
    );
    assert_eq!(
        refused.wait_for(Duration::from_secs(30)),
        2,
        "{}",
        refused.log()
    );
    let why = refused.log();
    assert!(
        why.contains("the ECB service /ECB/enable_currents is not offered")
            && why.contains("rosservice list")
            && why.contains("--force"),
        "{why}"
    );
    // --force: a board without them (said in the link report)
    let mut run = emns(
        &[
            "script",
            s.to_str().expect("utf8"),
            "--rig",
            &rig,
            "--operator",
            "auto",
            "--force",
            "--record",
            rec.to_str().expect("utf8"),
        ],
        &uri,
        "interop.emns",
    );
    // while emns runs: ROS's own tools see the node and the types
    std::thread::sleep(Duration::from_millis(1500));
    let mut info = Command::new("rostopic");
    info.args(["info", "/ECB/desired_currents_block"]);
    ros_env(&mut info, &uri, "interop.rostopic");
    let info = info.output().expect("rostopic");
    let info = String::from_utf8_lossy(&info.stdout).to_string();
    assert!(
        info.contains("Type: ecb_msgs/CurrentsBlockStamped"),
        "{info}"
    );
    assert!(info.contains("/emns"), "{info}");
    assert!(info.contains("/ECB"), "{info}");
    let code = run.wait_for(Duration::from_secs(30));
    assert_eq!(code, 0, "{}", run.log());
    assert!(run.log().contains("coils at zero: yes"), "{}", run.log());
    assert!(
        run.log()
            .contains("not offered (--force): /ECB/enable_currents"),
        "{}",
        run.log()
    );
    assert_eq!(ecb.wait_for(Duration::from_secs(20)), 0, "{}", ecb.log());
    let rep = json(&report);
    // declared types and sums
    let ecb_md5 = {
        use rosrust::Message;
        emns::hw::ros::msg::ecb_msgs::CurrentsBlockStamped::md5sum()
    };
    assert_eq!(
        rep["ecb_conn"]["type"], "ecb_msgs/CurrentsBlockStamped",
        "{}",
        rep["ecb_conn"]
    );
    assert_eq!(rep["ecb_conn"]["md5sum"].as_str(), Some(ecb_md5.as_str()));
    assert_eq!(rep["ecb_conn"]["callerid"], "/emns");
    assert_eq!(rep["currents_conn"]["type"], "mag_msgs/CurrentsStamped");
    // the currents arrived at the control rate, on the channel map, in mA
    let msgs = rep["ecb"].as_array().expect("ecb messages");
    let log = Log::read(&rec).expect("recording");
    // nothing measured the currents (no measured topic, no GetActCurrents): the recording
    // says so, and `inspect` gives the commanded peak and no actual one
    assert_eq!(
        log.meta("emns.end")
            .and_then(|m| m.get("currents_measured"))
            .map(String::as_str),
        Some("false")
    );
    let inspect = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["inspect", rec.to_str().expect("utf8")])
        .output()
        .expect("inspect");
    let inspect = String::from_utf8_lossy(&inspect.stdout).to_string();
    assert!(
        inspect.contains("coils, commanded: largest |i|")
            && inspect.contains("coils, actual (drivers' output): not measured"),
        "{inspect}"
    );
    let cmds: Vec<Vec<f64>> = log
        .json("/coils/command")
        .expect("commands")
        .iter()
        .filter_map(|c| emns::record::reader::numbers(c, "currents_a"))
        .collect();
    assert!(
        msgs.len() as f64 >= 0.9 * cmds.len() as f64,
        "{} of {}",
        msgs.len(),
        cmds.len()
    );
    let ts: Vec<f64> = msgs.iter().filter_map(|m| m["t"].as_f64()).collect();
    let rate = (ts.len() - 1) as f64 / (ts[ts.len() - 1] - ts[0]);
    assert!((rate - 200.0).abs() < 20.0, "ECB rate {rate} Hz");
    let recorded: std::collections::HashSet<Vec<i64>> = cmds.iter().map(|c| block(c)).collect();
    let mut nonzero = 0;
    for m in msgs {
        let ma: Vec<i64> = m["mA"]
            .as_array()
            .expect("mA")
            .iter()
            .map(|v| v.as_i64().expect("int"))
            .collect();
        assert_eq!(ma.len(), 320);
        assert_eq!(ma[6], 0, "channel 6 is unused on the OctoMag");
        assert!(ma[9..].iter().all(|&v| v == 0));
        assert_eq!(m["direct"], false);
        assert_eq!(m["frame_id"], "mns");
        if ma.iter().any(|&v| v != 0) {
            nonzero += 1;
        }
        // every block is one of the recorded commands, by the channel map and mA rounding
        // (the zero messages of the start and the end included)
        assert!(
            recorded.contains(&ma) || ma.iter().all(|&v| v == 0),
            "{ma:?}"
        );
    }
    assert!(nonzero > 100, "{nonzero}");
    // the way out: zero published, all 320 channels
    let last: Vec<i64> = msgs[msgs.len() - 1]["mA"]
        .as_array()
        .expect("mA")
        .iter()
        .map(|v| v.as_i64().expect("int"))
        .collect();
    assert!(last.iter().all(|&v| v == 0), "{last:?}");
    let cur = rep["currents"].as_array().expect("currents");
    assert!(cur.len() > 100);
    let last = cur[cur.len() - 1]["currents"].as_array().expect("currents");
    assert_eq!(last.len(), 8);
    assert!(last.iter().all(|v| v.as_f64() == Some(0.0)));
}

#[test]
fn the_two_agent_circles_experiment_passes_through_a_ros_master_on_the_emulator() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // the shipped 2×3D setup as it is: the measured currents come from the board's
    // GetActCurrents service (no extra option, no measured topic)
    let setup = "octomag-2x3d".to_string();
    let src = std::fs::read_to_string(root().join("experiments/octomag_2x3d_circles.rhai"))
        .expect("experiment");
    // a run the machine stalled (its own timing report says so: common::stalled) measures
    // the VM, not emns — it is reported and run again, at most three times; every other
    // outcome is judged as it is
    let mut stalls = Vec::new();
    for attempt in 1..=3 {
        let (_core, uri) = roscore(&format!("circles{attempt}"));
        let _emu = emulator(&setup, "", &uri, &format!("circles{attempt}.emulator"));
        let s = script(&format!("circles{attempt}"), &src);
        let rec = tmp(&format!("circles{attempt}.mcap"));
        // 40 ms staleness: this CI VM stalls processes for up to ~20 ms (see tests/hw_udp.rs)
        let rig = format!("ros1:master={uri},stale_ms=40");
        let mut run = emns(
            &[
                "script",
                s.to_str().expect("utf8"),
                "--rig",
                &rig,
                "--operator",
                "auto",
                "--record",
                rec.to_str().expect("utf8"),
                "--setup",
                &setup,
            ],
            &uri,
            &format!("circles{attempt}.emns"),
        );
        let code = run.wait_for(Duration::from_secs(90));
        let out = run.log();
        if code != 0 {
            if let Some(line) = common::stalled(&out) {
                eprintln!("attempt {attempt}: the machine stalled the run ({line}):\n{out}");
                stalls.push(line);
                continue;
            }
        }
        // the figures a reader of the CI log wants beside a pass (currents, timing)
        for l in out.lines() {
            if l.contains("largest current")
                || l.starts_with("real time:")
                || l.starts_with("latency")
            {
                eprintln!("attempt {attempt}: {l}");
            }
        }
        assert_eq!(code, 0, "{out}");
        assert!(out.contains("expectations: 4 passed, 0 failed"), "{out}");
        assert!(out.contains("coils at zero: yes"), "{out}");
        // the board's services: the heartbeat timeout set and confirmed, currents enabled
        // for the run and disabled after it, the actual currents read from the board
        assert!(
            out.contains("ECB services: heartbeat timeout 50 ms, currents enabled for the run"),
            "{out}"
        );
        assert!(!out.contains("the commands stand in"), "{out}");
        let emu_log = _emu.log();
        assert!(!emu_log.contains("command timeout"), "{emu_log}");
        assert!(
            emu_log.contains("the board's currents disabled"),
            "{emu_log}"
        );
        let end = Log::read(&rec)
            .expect("rec")
            .meta("emns.end")
            .cloned()
            .expect("end");
        assert!(end["backend"].starts_with("ros1"), "{end:?}");
        assert!(end.contains_key("latency_p99_s"), "{end:?}");
        // GetActCurrents measured them: /coils/measured holds the board's currents
        assert_eq!(end["currents_measured"], "true", "{end:?}");
        return;
    }
    panic!("the machine stalled all three runs:\n{}", stalls.join("\n"));
}

/// emns on the emulator through the master with an ECB recorder listening; returns
/// (exit code, emns output, ECB report).
fn faulted(
    name: &str,
    faults: &str,
    src: &str,
    during: impl FnOnce(&Core),
) -> (i32, String, serde_json::Value) {
    let (core, uri) = roscore(name);
    let _emu = emulator("octomag-1x3d", faults, &uri, &format!("{name}.emulator"));
    let report = tmp(&format!("{name}.ecb.json"));
    let mut ecb = python_node(
        "ecb_node.py",
        &[
            "--duration",
            "14",
            "--report",
            report.to_str().expect("utf8"),
        ],
        &uri,
        &format!("{name}.ecb"),
    );
    std::thread::sleep(Duration::from_millis(1500));
    let s = script(name, src);
    let rig = format!("ros1:master={uri}");
    let mut run = emns(
        &[
            "script",
            s.to_str().expect("utf8"),
            "--rig",
            &rig,
            "--operator",
            "auto",
        ],
        &uri,
        &format!("{name}.emns"),
    );
    during(&core);
    let code = run.wait_for(Duration::from_secs(40));
    assert_eq!(ecb.wait_for(Duration::from_secs(30)), 0, "{}", ecb.log());
    (code, run.log(), json(&report))
}

fn last_block_is_zero(rep: &serde_json::Value) -> bool {
    rep["ecb"]
        .as_array()
        .and_then(|v| v.last())
        .and_then(|m| m["mA"].as_array())
        .is_some_and(|ma| ma.iter().all(|v| v.as_i64() == Some(0)))
}

#[test]
fn when_the_vicon_publisher_stops_emns_ramps_down_and_publishes_zero() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // from 2 s after emns's first command the emulator publishes no more poses
    let (code, out, rep) = faulted("vicon", "dropout=2+100", &one(8.0), |_| {});
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("stopping (stale measurements"), "{out}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(
        last_block_is_zero(&rep),
        "{}",
        rep["ecb"].as_array().map_or(0, |v| v.len())
    );
}

#[test]
fn a_fault_the_board_reports_through_get_ecb_status_ramps_down_to_zero() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // the emulated board latches a driver fault 2 s after emns's first command; emns reads
    // it from GetECBStatus (off the tick) and ramps down
    let (code, out, rep) = faulted("ecbstatus", "driver_fault=2", &one(8.0), |_| {});
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("the ECB reports status 0x1 (/ECB/get_ecb_status)"),
        "{out}"
    );
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(last_block_is_zero(&rep));
}

#[test]
fn a_coil_the_board_reads_hot_through_get_coil_temp_ramps_down_at_its_limit() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // coil 0's reading climbs 20 °C/s from 1 s; emns polls GetCoilTemp at 5 Hz
    let (code, out, rep) = faulted("heating", "heating=1", &one(8.0), |_| {});
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("limit 80.0 °C") && out.contains("reached its limit of 80.0 °C"),
        "{out}"
    );
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(last_block_is_zero(&rep));
}

#[test]
fn a_killed_master_does_not_cut_the_running_links_and_the_run_ends_at_zero() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // ROS 1 connections are peer to peer: without the master, poses and currents keep flowing.
    // A run the machine stalled (its own timing report says so: a 13-ms wake-up at the start
    // went stale once on a loaded 2-core machine) measures the VM, not the master's loss: it
    // is reported and run once more
    let attempt = || {
        faulted("master", "", &one(6.0), |core| {
            std::thread::sleep(Duration::from_secs(3));
            core.kill_master();
        })
    };
    let (mut code, mut out, mut rep) = attempt();
    if code != 0 {
        if let Some(stall) = common::stalled(&out) {
            eprintln!("the machine stalled the first run ({stall}); running it again");
            (code, out, rep) = attempt();
        }
    }
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("the ROS master stopped answering"), "{out}");
    assert!(out.contains("coils at zero: yes"), "{out}");
    assert!(last_block_is_zero(&rep));
}

#[test]
fn emns_killed_over_ros_the_emulators_driver_timeout_zeroes_the_coils() {
    let _g = serial();
    if !have_ros() {
        return;
    }
    // the kill must meet live currents: a run whose pendulum fell before it (a CI machine's
    // stall under two real-time processes on two cores, seen once in 2026-12) ended at zero
    // on its own and tests nothing here — such an attempt is reported and run again (at
    // most three attempts; each asserts nothing it did not observe)
    let mut ended_early = Vec::new();
    for attempt in 1..=3 {
        let (_core, uri) = roscore(&format!("sigkill{attempt}"));
        let emu = emulator(
            "octomag-1x3d",
            "",
            &uri,
            &format!("sigkill{attempt}.emulator"),
        );
        let s = script(&format!("sigkill{attempt}"), &one(30.0));
        // 40 ms staleness as in the circles test: a VM stall must not end the run before
        // the kill
        let rig = format!("ros1:master={uri},stale_ms=40");
        let mut run = emns(
            &[
                "script",
                s.to_str().expect("utf8"),
                "--rig",
                &rig,
                "--operator",
                "auto",
            ],
            &uri,
            &format!("sigkill{attempt}.emns"),
        );
        std::thread::sleep(Duration::from_secs(4));
        if run.child.try_wait().ok().flatten().is_some() {
            eprintln!(
                "attempt {attempt}: the run ended before the kill:\n{}",
                run.log()
            );
            ended_early.push(run.log());
            continue;
        }
        run.signal(libc::SIGKILL);
        let (line, gap_ms) = common::emulator_timeout(|| emu.log(), || run.log());
        assert!((50.0..=53.0).contains(&gap_ms), "{line}");
        eprintln!("MEASURED ros sigkill (attempt {attempt}): {line}");
        return;
    }
    panic!(
        "three runs ended before the kill (the pendulum did not stay up over ROS):\n{}",
        ended_early.join("\n---\n")
    );
}

#[test]
fn without_a_master_emns_refuses_before_anything_is_energised_and_says_why() {
    let _g = serial();
    let port = free_tcp_port();
    let s = script("nomaster", &one(1.0));
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["script", s.to_str().expect("utf8"), "--rig"])
        .arg(format!("ros1:master=http://127.0.0.1:{port}"))
        .stdin(Stdio::null())
        .output()
        .expect("emns");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains(&format!("http://127.0.0.1:{port}")), "{text}");
    assert!(text.contains("is roscore running there?"), "{text}");
}
