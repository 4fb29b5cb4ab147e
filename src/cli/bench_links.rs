//! `emns bench --links`: capture → command latency over the hardware links, side by side in
//! one run on the same emulator settings — UDP (`emns rig-emulator`) and, when `roscore` is
//! installed, ROS 1 through a master of its own (`emns rig-emulator --ros`) — each with the
//! tick phase-locked to the frames and on the fixed grid (`--no-phase-lock`). Each case is
//! a child `emns script` balancing the 2×3D setup for `--seconds`; the figures are the
//! recording's (`latency_p50_s`, `latency_p99_s`). Every child runs in a process group of
//! its own and is stopped by its id, whatever happens.

use super::CliError;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A child process in its own group, stopped (SIGINT, then SIGKILL) when dropped.
struct Group(Child);

impl Group {
    fn spawn(cmd: &mut Command, log: &Path) -> Result<Group, CliError> {
        let f = std::fs::File::create(log).map_err(|e| CliError::input(format!("{e}")))?;
        let e = f.try_clone().map_err(|e| CliError::input(format!("{e}")))?;
        cmd.stdin(Stdio::null())
            .stdout(f)
            .stderr(e)
            .process_group(0)
            .spawn()
            .map(Group)
            .map_err(|e| CliError::input(format!("cannot start {cmd:?}: {e}")))
    }

    fn wait(&mut self, bound: Duration) -> Option<i32> {
        let t0 = Instant::now();
        while t0.elapsed() < bound {
            if let Ok(Some(s)) = self.0.try_wait() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        let pgid = self.0.id() as i32;
        // SAFETY: signals to the group this process created.
        unsafe { libc::kill(-pgid, libc::SIGINT) };
        if self.wait(Duration::from_secs(5)).is_none() {
            // SAFETY: as above.
            unsafe { libc::kill(-pgid, libc::SIGKILL) };
            let _ = self.0.wait();
        }
    }
}

fn free_port(tcp: bool) -> u16 {
    let p = if tcp {
        std::net::TcpListener::bind("127.0.0.1:0").and_then(|s| s.local_addr())
    } else {
        std::net::UdpSocket::bind("127.0.0.1:0").and_then(|s| s.local_addr())
    };
    p.map(|a| a.port()).unwrap_or(0)
}

fn wait_for(log: &Path, what: &str, bound: Duration) -> Result<(), CliError> {
    let t0 = Instant::now();
    while t0.elapsed() < bound {
        if std::fs::read_to_string(log).is_ok_and(|s| s.contains(what)) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Err(CliError::input(format!(
        "bench --links: `{what}` did not appear in {} within {} s",
        log.display(),
        bound.as_secs()
    )))
}

/// One case's figures: (p50, p99) in ms, whether the phase lock settled, and why the run
/// did not pass (then the figures are those it reached).
struct Figures {
    p50_ms: f64,
    p99_ms: f64,
    /// The same frames' capture → arrival p50 (ms).
    age_p50_ms: f64,
    locked: Option<bool>,
    failed: Option<String>,
}

/// Run `emns script` against an emulator on `rig`; the recording's latency figures.
fn case(
    exe: &Path,
    dir: &Path,
    name: &str,
    rig: &str,
    lock: bool,
    seconds: f64,
    env: &[(&str, &str)],
) -> Result<Figures, CliError> {
    let script = dir.join(format!("{name}.rhai"));
    std::fs::write(
        &script,
        format!(
            "// setup: octomag-2x3d\nlet l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\n\
             l.release();\nr.release();\nwait({seconds});\n"
        ),
    )
    .map_err(|e| CliError::input(format!("{e}")))?;
    let rec = dir.join(format!("{name}.mcap"));
    let mut cmd = Command::new(exe);
    cmd.arg("script")
        .arg(&script)
        .args(["--rig", rig, "--operator", "auto", "--record"])
        .arg(&rec);
    if !lock {
        cmd.arg("--no-phase-lock");
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let log = dir.join(format!("{name}.emns.log"));
    let mut g = Group::spawn(&mut cmd, &log)?;
    let code = g.wait(Duration::from_secs_f64(seconds + 60.0));
    let out = std::fs::read_to_string(&log).unwrap_or_default();
    let failed = (code != Some(0)).then(|| {
        let why = out
            .lines()
            .find(|l| l.starts_with("error:"))
            .unwrap_or("no error line");
        format!("exit {code:?}: {why}")
    });
    let log = crate::record::reader::Log::read(&rec).map_err(|e| CliError::input(e.to_string()))?;
    let end = log.meta("emns.end").cloned().unwrap_or_default();
    let num = |k: &str| {
        end.get(k)
            .and_then(|v| v.parse::<f64>().ok())
            .map_or(f64::NAN, |v| 1e3 * v)
    };
    Ok(Figures {
        p50_ms: num("latency_p50_s"),
        p99_ms: num("latency_p99_s"),
        age_p50_ms: num("frame_age_p50_s"),
        locked: end.get("phase_locked").map(|v| v == "true"),
        failed,
    })
}

/// `emns bench --links`.
pub fn run(seconds: f64, json: bool) -> Result<(), CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError::input(format!("{e}")))?;
    let dir = std::env::temp_dir().join(format!("emns-bench-links-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CliError::input(format!("{e}")))?;
    let latency_ms = 5.0;
    let mut rows: Vec<(String, Figures)> = Vec::new();
    // UDP
    for lock in [true, false] {
        let (dp, mp) = (free_port(false), free_port(false));
        let elog = dir.join(format!("udp-{lock}.emulator.log"));
        let _emu = Group::spawn(
            Command::new(&exe).args([
                "rig-emulator",
                "--setup",
                "octomag-2x3d",
                "--driver-port",
                &dp.to_string(),
                "--mocap-to",
                &format!("127.0.0.1:{mp}"),
                "--mocap-latency-ms",
                &latency_ms.to_string(),
            ]),
            &elog,
        )?;
        wait_for(&elog, "emulator:", Duration::from_secs(10))?;
        let rig = format!("udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp},stale_ms=40");
        let f = case(&exe, &dir, &format!("udp-{lock}"), &rig, lock, seconds, &[])?;
        rows.push((
            format!("udp, {}", if lock { "phase-locked" } else { "fixed grid" }),
            f,
        ));
    }
    // ROS 1, when installed
    let have_roscore = Command::new("sh")
        .args(["-c", "command -v roscore"])
        .output()
        .is_ok_and(|o| o.status.success());
    if have_roscore {
        let port = free_port(true);
        let uri = format!("http://127.0.0.1:{port}");
        let home = dir.join("roshome");
        let clog = dir.join("roscore.log");
        let core = Group::spawn(
            Command::new("roscore")
                .args(["-p", &port.to_string()])
                .env("ROS_IP", "127.0.0.1")
                .env("ROS_MASTER_URI", &uri)
                .env("ROS_HOME", &home),
            &clog,
        )?;
        wait_for(
            &clog,
            "started core service [/rosout]",
            Duration::from_secs(30),
        )?;
        let env = [("ROS_IP", "127.0.0.1"), ("ROS_MASTER_URI", uri.as_str())];
        for lock in [true, false] {
            let elog = dir.join(format!("ros-{lock}.emulator.log"));
            let mut cmd = Command::new(&exe);
            cmd.args([
                "rig-emulator",
                "--ros",
                "--master",
                &uri,
                "--setup",
                "octomag-2x3d",
            ])
            .args(["--mocap-latency-ms", &latency_ms.to_string()]);
            for (k, v) in env {
                cmd.env(k, v);
            }
            let _emu = Group::spawn(&mut cmd, &elog)?;
            wait_for(&elog, "emulator:", Duration::from_secs(20))?;
            let rig = format!("ros1:master={uri},stale_ms=40");
            let f = case(
                &exe,
                &dir,
                &format!("ros-{lock}"),
                &rig,
                lock,
                seconds,
                &env,
            )?;
            rows.push((
                format!("ros1, {}", if lock { "phase-locked" } else { "fixed grid" }),
                f,
            ));
        }
        drop(core);
        // roslaunch starts the master in a session of its own: stop it by its port
        let _ = Command::new("pkill")
            .args(["-KILL", "-f", &format!("rosmaster --core -p {port}")])
            .status();
    }
    if json {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|(n, f)| {
                serde_json::json!({"case": n, "p50_ms": f.p50_ms, "p99_ms": f.p99_ms,
                    "phase_locked": f.locked, "capture_latency_ms": latency_ms,
                    "capture_to_arrival_p50_ms": f.age_p50_ms,
                    "failed": f.failed})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        println!(
            "emns bench --links — 2×3D balancing {seconds} s per case on `emns rig-emulator` (--mocap-latency-ms {latency_ms}; its frames show the physics state, which runs up to one 1-ms step ahead of the wall clock, so they arrive 4–5 ms after their capture stamp)"
        );
        for (n, f) in &rows {
            println!(
                "{n:<24} capture → command p50 {:>5.2} ms, p99 {:>5.2} ms · capture → arrival p50 {:>5.2} ms · emns adds {:>5.2} ms{}",
                f.p50_ms,
                f.p99_ms,
                f.age_p50_ms,
                f.p50_ms - f.age_p50_ms,
                match (&f.failed, f.locked) {
                    (Some(why), _) => format!("  FAILED ({why})"),
                    (None, Some(false)) => "  lock not settled".into(),
                    _ => String::new(),
                }
            );
        }
        if !have_roscore {
            println!("(roscore not installed: the ROS 1 cases were skipped)");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
