//! The live status view in a real terminal: tmux (its own server on a private socket, killed
//! at the end) runs the real binary with `--tui`; `capture-pane` reads the screen, `send-keys`
//! presses the keys. Bounded in time; no network.

mod common;

use common::tmux::{start_in_tmux, wait_exit, Tmux};

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

fn tmp(tag: &str) -> PathBuf {
    common::fresh_dir("tui", tag)
}

#[test]
fn q_in_the_live_view_of_the_two_agent_circles_ramps_down_and_restores_the_terminal() {
    let dir = tmp("circles");
    let rec = dir.join("circles.mcap");
    let exit_file = dir.join("exit");
    let t = Tmux::new("circles");
    start_in_tmux(
        &t,
        &format!(
            "script experiments/octomag_2x3d_circles.rhai --tui --speed 4 --record {}",
            rec.display()
        ),
        &exit_file,
        100,
        30,
    );
    // both agents released and balancing, eight coil bars, the safety state
    let s = t.wait_for(60.0, "both agents active", |s| {
        s.matches(" active ").count() >= 2 && s.contains("coil7")
    });
    assert!(s.contains(" left ") && s.contains(" right "), "{s}");
    for c in 0..8 {
        assert!(
            s.contains(&format!("coil{c} ")),
            "coil{c} bar missing:\n{s}"
        );
    }
    assert!(s.contains("safety normal"), "{s}");
    assert!(
        s.contains("octomag-2x3d") && s.contains("simulated rig"),
        "{s}"
    );
    assert!(s.contains("lockstep, paced ×4"), "{s}");
    // the line the script is at: the experiment's or the stdlib module's it is inside
    let head = s.lines().next().unwrap_or("");
    assert!(
        head.contains("octomag_2x3d_circles.rhai:") || head.contains("release:"),
        "{head}"
    );
    assert!(s.contains("margin +"), "the live margin is shown:\n{s}");
    assert!(s.contains("period") && s.contains("jitter p99"), "{s}");
    let alt = t.run(&["display-message", "-p", "-t", "emns", "#{alternate_on}"]);
    assert_eq!(alt.trim(), "1", "the view runs on the alternate screen");
    // q asks once, y confirms: the controlled abort (the Ctrl-C path)
    t.run(&["send-keys", "-t", "emns", "q"]);
    t.wait_for(10.0, "the confirm dialog", |s| s.contains("Abort the run?"));
    t.run(&["send-keys", "-t", "emns", "y"]);
    let code = wait_exit(&exit_file, 60.0);
    assert_eq!(code, 1, "an aborted run exits with 1");
    let s = t.wait_for(10.0, "the summary", |s| s.contains("coils at zero:"));
    assert!(s.contains("coils at zero: yes"), "{s}");
    assert!(s.contains("aborted (Ctrl-C)"), "{s}");
    // the terminal is back in its normal mode: main screen, cursor shown
    let modes = t.run(&[
        "display-message",
        "-p",
        "-t",
        "emns",
        "#{alternate_on} #{cursor_flag}",
    ]);
    assert_eq!(modes.trim(), "0 1", "alternate screen off, cursor on");
    // the recording is finalized and says how the run ended
    let (c, out, err) = common::emns(&["inspect", rec.to_str().expect("utf-8")]);
    assert_eq!(c, 0, "{out}{err}");
    assert!(out.contains("interrupt") || out.contains("Ctrl-C"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn z_in_the_live_view_zeroes_the_coils_at_once() {
    let dir = tmp("zero");
    let exit_file = dir.join("exit");
    let t = Tmux::new("zero");
    start_in_tmux(
        &t,
        "script experiments/octomag_2x3d_circles.rhai --tui --speed 2",
        &exit_file,
        80,
        24,
    );
    t.wait_for(60.0, "the first agent active", |s| s.contains(" active "));
    t.run(&["send-keys", "-t", "emns", "z"]);
    let code = wait_exit(&exit_file, 30.0);
    assert_eq!(code, 1);
    let s = t.wait_for(10.0, "the summary", |s| s.contains("coils at zero:"));
    assert!(s.contains("coils at zero: yes"), "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tui_without_a_terminal_is_a_clear_error_before_anything_runs() {
    let (code, out, err) =
        common::emns(&["script", "experiments/octomag_2x3d_circles.rhai", "--tui"]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("--tui needs a terminal"), "{err}");
    assert!(!out.contains("coils at zero"), "nothing ran: {out}");
}

#[test]
fn emns_view_plays_a_recording_in_the_same_panels_and_q_leaves_it() {
    let dir = tmp("view");
    let rec = dir.join("run.mcap");
    let rec_s = rec.to_str().expect("utf-8");
    let (c, out, err) = common::emns(&[
        "script",
        "experiments/octomag_2x3d_circles.rhai",
        "--record",
        rec_s,
        "--quiet",
    ]);
    assert_eq!(c, 0, "{out}{err}");
    // the view at one time, as text: the same panels as live
    let (c, out, err) = common::emns(&["view", rec_s, "--at", "20", "--print", "100x30"]);
    assert_eq!(c, 0, "{err}");
    assert!(out.contains("safety normal"), "{out}");
    assert!(
        out.contains("t = 19.9") || out.contains("t = 20.0"),
        "{out}"
    );
    assert!(out.contains(" left ") && out.contains(" right "), "{out}");
    assert_eq!(out.matches(" active ").count(), 2, "{out}");
    for k in 0..8 {
        assert!(out.contains(&format!("coil{k} ")), "coil{k}:\n{out}");
    }
    assert!(
        out.contains("margin +"),
        "the margin from the recorded calibration:\n{out}"
    );
    assert!(out.contains("marks tracking @"), "{out}");
    assert!(
        out.contains("octomag-2x3d · playback · recording (lockstep)"),
        "{out}"
    );
    assert!(out.contains("space play/pause"), "{out}");
    // a PNG of the same view
    let png = dir.join("view.png");
    let (c, _, err) = common::emns(&[
        "view",
        rec_s,
        "--at",
        "20",
        "--png",
        png.to_str().expect("utf-8"),
    ]);
    assert_eq!(c, 0, "{err}");
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[1..4], b"PNG");
    // interactive in a terminal: plays, space pauses, q leaves with the terminal restored
    let t = Tmux::new("view");
    let exit_file = dir.join("exit");
    start_in_tmux(
        &t,
        &format!("view {rec_s} --at 5 --speed 2"),
        &exit_file,
        100,
        30,
    );
    let s = t.wait_for(20.0, "the playback view", |s| s.contains("▶ ×2"));
    assert!(s.contains(" left ") && s.contains("coil7"), "{s}");
    t.run(&["send-keys", "-t", "emns", " "]);
    t.wait_for(10.0, "paused", |s| s.contains("paused ×2"));
    t.run(&["send-keys", "-t", "emns", "q"]);
    assert_eq!(wait_exit(&exit_file, 20.0), 0);
    let modes = t.run(&[
        "display-message",
        "-p",
        "-t",
        "emns",
        "#{alternate_on} #{cursor_flag}",
    ]);
    assert_eq!(modes.trim(), "0 1");
    let (c, _, err) = common::emns(&["view", rec_s]);
    assert_eq!(c, 2);
    assert!(err.contains("emns view needs a terminal"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn after_its_terminal_is_lost_the_run_ends_with_a_finalized_recording_and_the_process_exits() {
    let dir = tmp("lost");
    let rec = dir.join("lost.mcap");
    let exit_file = dir.join("exit");
    let t = Tmux::new("lost");
    start_in_tmux(
        &t,
        &format!(
            "script experiments/octomag_2x3d_circles.rhai --tui --speed 2 --record {}",
            rec.display()
        ),
        &exit_file,
        80,
        24,
    );
    t.wait_for(60.0, "the first agent active", |s| s.contains(" active "));
    // the terminal goes away (as when an SSH session drops): the pty is closed
    t.run(&["kill-server"]);
    let rec_s = rec.to_str().expect("utf-8").to_string();
    let alive = || {
        Command::new("pgrep")
            .args(["-f", &rec_s])
            .output()
            .map(|o| !o.stdout.is_empty())
            .unwrap_or(false)
    };
    let t0 = Instant::now();
    while alive() {
        // the run has ~25 s of schedule left (12 s of wall time at ×2): it must not finish
        // them blind
        assert!(
            t0.elapsed().as_secs_f64() < 8.0,
            "emns still runs 8 s after its terminal went away"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // the lost terminal (SIGHUP, and the view's failing writes) is a controlled stop like
    // Ctrl-C: the coils ramped down and the recording is finalized
    let (c, out, err) = common::emns(&["inspect", &rec_s]);
    assert_eq!(c, 0, "{out}{err}");
    assert!(out.contains("complete"), "{out}");
    let log = emns::record::reader::Log::read(&rec).expect("reads");
    let end = log.meta("emns.end").expect("end metadata");
    assert!(
        end.get("stop_reason")
            .is_some_and(|r| r.contains("interrupted")),
        "{end:?}"
    );
    let cmd = log.json("/coils/command").expect("commands");
    let last = cmd.last().expect("ticks");
    assert!(last["currents_a"]
        .as_array()
        .expect("currents")
        .iter()
        .all(|v| v == 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The emulator (a child of this test on loopback, killed on drop).
struct Emulator(std::process::Child);

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

use common::free_udp_port as free_port;

#[test]
fn on_the_udp_rig_the_release_prompt_is_in_the_view_and_r_confirms_it() {
    let dir = tmp("release");
    let rec = dir.join("release.mcap");
    let exit_file = dir.join("exit");
    let (dp, mp) = (free_port(), free_port());
    let log = std::fs::File::create(dir.join("emulator.log")).expect("log");
    let mut child = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "rig-emulator",
            "--setup",
            "octomag-1x3d",
            "--driver-port",
            &dp.to_string(),
            "--mocap-to",
            &format!("127.0.0.1:{mp}"),
            "--duration",
            "60",
        ])
        .stdin(std::process::Stdio::null())
        .stdout(log.try_clone().expect("log"))
        .stderr(log)
        .spawn()
        .expect("spawn the emulator");
    let t0 = Instant::now();
    while !std::fs::read_to_string(dir.join("emulator.log"))
        .unwrap_or_default()
        .contains("emulator:")
    {
        assert!(
            child.try_wait().expect("wait").is_none() && t0.elapsed().as_secs_f64() < 10.0,
            "the emulator did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let _emulator = Emulator(child);
    let script = dir.join("release.rhai");
    std::fs::write(
        &script,
        "// setup: octomag-1x3d\n\
         let a = rig().agent(\"a\");\n\
         a.release();\n\
         mark(\"released\");\n\
         wait(3.0);\n\
         expect_lt(a.stats(1.0).phi_max, deg(2.0), \"upright after the release\");\n",
    )
    .expect("script");
    let t = Tmux::new("release");
    start_in_tmux(
        &t,
        &format!(
            "script {} --rig udp:driver=127.0.0.1:{dp},mocap=127.0.0.1:{mp} --tui --record {}",
            script.display(),
            rec.display()
        ),
        &exit_file,
        100,
        30,
    );
    // the operator prompt is in the view (not on stderr, which the view owns); the agent
    // is not controlled until it is confirmed
    let screen = t.wait_for(20.0, "the release prompt and the backend", |s| {
        s.contains("release the pendulum of `a` now, then press r") && s.contains("udp")
    });
    assert!(
        screen.contains("real time") && screen.contains("octomag-1x3d"),
        "the clock and setup in the header:\n{screen}"
    );
    std::thread::sleep(Duration::from_millis(500));
    let screen = t.screen();
    assert!(
        screen.contains("press r") && !screen.contains(" active "),
        "waiting for the operator, nothing released:\n{screen}"
    );
    t.run(&["send-keys", "-t", "emns", "r"]);
    t.wait_for(10.0, "the agent active after r", |s| {
        s.contains(" active ") && !s.contains("press r")
    });
    // the script goes on (wait 3 s, its expectation) and ends normally
    let code = wait_exit(&exit_file, 30.0);
    let screen = t.screen();
    assert_eq!(code, 0, "the run passes after the release:\n{screen}");
    let log = emns::record::reader::Log::read(&rec).expect("finalized recording");
    let events = log.json("/events").expect("events");
    let release = events
        .iter()
        .find(|e| e["kind"] == "release")
        .expect("a release event");
    let released = events
        .iter()
        .find(|e| e["kind"] == "mark" && e["label"] == "released")
        .expect("the mark after the release");
    assert!(release["t_s"].as_f64() <= released["t_s"].as_f64());
    let cmd = log.json("/coils/command").expect("commands");
    let last = cmd.last().expect("ticks");
    assert!(last["currents_a"]
        .as_array()
        .expect("currents")
        .iter()
        .all(|v| v == 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}
