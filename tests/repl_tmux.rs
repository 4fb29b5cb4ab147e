//! `emns repl` in a real terminal (tmux on a private socket, killed at the end): a release,
//! a setpoint step, completion and history, `:help`, a typo answered with "did you mean",
//! Ctrl-C inside a long `wait`
//! (the command ends, the run goes on), `:save` and then `emns script` of the saved file
//! reproducing the session's final state, and Ctrl-D ending the session with the coils at
//! zero and the recording finalized (each accepted command in `/script/log`). Bounded in
//! time; no network.

mod common;

use common::tmux::{start_in_tmux, wait_exit, Tmux};
use std::process::Command;

/// One console at a time: the real-time test judges balancing on a 2-core machine, and a
/// view drawing at 25 Hz beside it is load enough to spoil that.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// Start `emns repl ARGS --record DIR/REC` in a fresh tmux (its stores under `DIR/state`);
/// the recording's path, the exit-code file and the terminal.
fn start_repl(
    dir: &std::path::Path,
    rec: &str,
    args: &str,
    (cols, rows): (u16, u16),
) -> (std::path::PathBuf, std::path::PathBuf, Tmux) {
    let rec = dir.join(rec);
    let exit_file = dir.join("exit");
    let tag = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let t = Tmux::new(&tag);
    start_in_tmux(
        &t,
        &format!(
            "--state-dir {} repl {args} --record {}",
            dir.join("state").display(),
            rec.display()
        ),
        &exit_file,
        cols,
        rows,
    );
    (rec, exit_file, t)
}

/// Type `line` and press Enter (tmux would take a trailing `;` for its own separator: the
/// console needs none).
fn enter(t: &Tmux, line: &str) {
    t.run(&["send-keys", "-t", "emns", "-l", line]);
    t.run(&["send-keys", "-t", "emns", "Enter"]);
}

/// The number of prompts on the screen, if its last line is a bare prompt (the console is
/// waiting for input, nothing typed yet).
fn waiting_prompts(screen: &str) -> Option<usize> {
    let is_prompt = |l: &str| l.starts_with("emns ") && l.contains(" s>");
    let last = screen.lines().rev().find(|l| !l.trim().is_empty())?;
    let bare = is_prompt(last) && last.trim_end().ends_with(" s>");
    bare.then(|| screen.lines().filter(|l| is_prompt(l)).count())
}

/// Type `line`, press Enter and wait until the console prompts again (a user waits for the
/// prompt; a line typed while the editor is starting can be lost under load).
fn enter_and_wait(t: &Tmux, line: &str) {
    let before = t
        .screen()
        .lines()
        .filter(|l| l.starts_with("emns ") && l.contains(" s>"))
        .count();
    enter(t, line);
    t.wait_for(20.0, &format!("the prompt after `{line}`"), |s| {
        waiting_prompts(s).is_some_and(|n| n > before)
    });
}

fn prompt_at(screen: &str, t_s: &str) -> bool {
    screen
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| l.trim_end() == format!("emns {t_s} s>"))
}

#[test]
fn a_console_session_releases_steps_helps_cancels_saves_and_ends_at_zero() {
    let _serial = one_at_a_time();
    let dir = common::fresh_dir("repl", "session");
    let (rec, exit_file, t) = start_repl(&dir, "repl.mcap", "--setup octomag-2x3d", (120, 50));
    let saved = dir.join("saved.rhai");
    t.wait_for(20.0, "the prompt", |s| prompt_at(s, "0.00"));
    enter(&t, "let l = rig().agent(\"left\")");
    enter(&t, "l.release()");
    enter(&t, "wait(1.0)");
    t.wait_for(20.0, "1 s later", |s| prompt_at(s, "1.00"));
    enter(&t, "l.setpoint(deg(1.0), 0.0); wait(2.0)");
    t.wait_for(20.0, "the step", |s| prompt_at(s, "3.00"));
    // Tab completes a method, Up recalls the history; Ctrl-U clears the line
    t.run(&["send-keys", "-t", "emns", "-l", "l.relea"]);
    t.run(&["send-keys", "-t", "emns", "Tab"]);
    t.wait_for(10.0, "the completion", |s| {
        s.contains("emns 3.00 s> l.release")
    });
    t.run(&["send-keys", "-t", "emns", "C-u"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    t.run(&["send-keys", "-t", "emns", "Up"]);
    t.wait_for(10.0, "the history", |s| {
        s.contains("emns 3.00 s> l.setpoint(deg(1.0), 0.0); wait(2.0)")
    });
    t.run(&["send-keys", "-t", "emns", "C-u"]);
    // the reference at the prompt
    enter(&t, ":help agent.setpoint");
    t.wait_for(10.0, ":help", |s| s.contains("more than 20° from upright"));
    // a typo
    enter(&t, "l.relase()");
    t.wait_for(10.0, "did you mean", |s| {
        s.contains("did you mean `release`?")
    });
    // Ctrl-C inside a long wait ends the command, not the run
    enter(&t, "wait(80000.0)");
    std::thread::sleep(std::time::Duration::from_millis(2000));
    t.run(&["send-keys", "-t", "emns", "C-c"]);
    let s = t.wait_for(20.0, "the cancel", |s| {
        s.contains("cancelled (Ctrl-C) — the run goes on")
    });
    assert!(!s.contains("coils at zero"), "the run went on:\n{s}");
    enter(
        &t,
        "wait(0.5); print(`final ${l.angles().alpha} ${rig().time()}`)",
    );
    let s = t.wait_for(20.0, "the final state", |s| {
        s.lines()
            .any(|l| l.contains("print repl:") && l.contains("final "))
    });
    let final_repl = s
        .lines()
        .find_map(|l| l.split("print repl:").nth(1))
        .and_then(|l| l.split(": ").nth(1))
        .map(|l| l.trim().to_string())
        .expect("the printed final state");
    enter(&t, &format!(":save {}", saved.display()));
    t.wait_for(10.0, ":save", |s| {
        s.contains("saved the session's commands")
    });
    // Ctrl-D: the controlled stop
    t.run(&["send-keys", "-t", "emns", "C-d"]);
    let code = wait_exit(&exit_file, 30.0);
    let s = t.screen();
    assert_eq!(code, 0, "{s}");
    assert!(s.contains("coils at zero: yes"), "{s}");
    assert!(s.contains("recording:"), "{s}");
    // the recording: finalized, each accepted command and its result in /script/log
    let log = emns::record::reader::Log::read(&rec).expect("a finalized recording");
    let lines: Vec<String> = log
        .json("/script/log")
        .expect("/script/log")
        .iter()
        .filter_map(|m| m["message"].as_str().map(str::to_string))
        .collect();
    for want in ["> l.release()", "> wait(80000.0)", "cancelled (Ctrl-C)"] {
        assert!(lines.iter().any(|l| l == want), "{want} not in {lines:?}");
    }
    assert!(log.meta("emns.end").is_some(), "the end metadata");
    // the saved script: setup line, the commands, the cancelled wait as the time it ran
    let text = std::fs::read_to_string(&saved).expect("saved script");
    assert!(text.starts_with("// setup: octomag-2x3d\n"), "{text}");
    assert!(text.contains("// cancelled: wait(80000.0)"), "{text}");
    assert!(text.contains("// failed: l.relase()"), "{text}");
    assert!(
        !text
            .lines()
            .any(|l| l.contains("relase") && !l.starts_with("//")),
        "a failed command is not replayed:\n{text}"
    );
    // … reproduces the session's final state
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .arg("--state-dir")
        .arg(dir.join("state2"))
        .args(["script", saved.to_str().expect("utf8")])
        .output()
        .expect("emns script");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{stdout}");
    let final_script = stdout
        .lines()
        .find_map(|l| l.split("saved.rhai:").nth(1))
        .filter(|l| l.contains("final "))
        .and_then(|l| l.split(": ").nth(1))
        .map(|l| l.trim().to_string())
        .unwrap_or_else(|| panic!("no final line:\n{stdout}"));
    assert_eq!(final_script, final_repl, "{text}");
}

#[test]
fn on_a_real_time_rig_the_agents_balance_between_commands_and_sigterm_ends_at_zero() {
    let _serial = one_at_a_time();
    let dir = common::fresh_dir("repl", "realtime");
    let (rec, exit_file, t) = start_repl(
        &dir,
        "rt.mcap",
        "--setup octomag-1x3d --realtime",
        (120, 50),
    );
    let saved = dir.join("rt.rhai");
    t.wait_for(20.0, "the prompt", |s| {
        s.contains("real time") && s.contains(" s>")
    });
    enter_and_wait(&t, "let a = rig().agent(\"a\")");
    enter_and_wait(&t, "a.release()");
    // no wait: the runtime ticks on its own while the prompt waits
    std::thread::sleep(std::time::Duration::from_millis(1500));
    enter(
        &t,
        "print(`upright ${a.stats(1.0).phi_max < deg(2.0)} at ${rig().time() > 1.0}`)",
    );
    t.wait_for(20.0, "balancing between commands", |s| {
        s.contains("upright true at true")
    });
    // Ctrl-C inside a wait: the command ends, the agent keeps balancing
    enter(&t, "wait(600.0)");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    t.run(&["send-keys", "-t", "emns", "C-c"]);
    t.wait_for(20.0, "the cancel", |s| {
        s.contains("cancelled (Ctrl-C) — the run goes on")
    });
    enter(&t, &format!(":save {}", saved.display()));
    t.wait_for(10.0, ":save", |s| {
        s.contains("saved the session's commands")
    });
    // SIGTERM at the prompt: the controlled stop, the terminal given back
    let pid = Command::new("pgrep")
        .args(["-f", "repl --setup octomag-1x3d --realtime"])
        .output()
        .expect("pgrep");
    let pids = String::from_utf8_lossy(&pid.stdout).into_owned();
    let emns_pid = pids
        .lines()
        .filter_map(|l| l.trim().parse::<u32>().ok())
        .find(|p| {
            std::fs::read_to_string(format!("/proc/{p}/comm")).is_ok_and(|c| c.trim() == "emns")
        })
        .expect("the emns process");
    Command::new("kill")
        .args(["-TERM", &emns_pid.to_string()])
        .status()
        .expect("kill");
    let code = wait_exit(&exit_file, 30.0);
    let s = t.screen();
    assert_eq!(code, 1, "a signal ends the session with 1:\n{s}");
    assert!(s.contains("ended by a signal"), "{s}");
    assert!(s.contains("coils at zero: yes"), "{s}");
    assert!(s.contains("real time:"), "the loop's timing summary:\n{s}");
    let log = emns::record::reader::Log::read(&rec).expect("a finalized recording");
    assert!(log.meta("emns.end").is_some());
    // the saved script stands for the time between commands with waits
    let text = std::fs::read_to_string(&saved).expect("saved");
    assert!(text.starts_with("// setup: octomag-1x3d\n"), "{text}");
    let waits = text.lines().filter(|l| l.starts_with("wait(")).count();
    assert!(
        waits >= 2,
        "the gaps and the cancelled wait as waits:\n{text}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .arg("--state-dir")
        .arg(dir.join("state2"))
        .args(["script", saved.to_str().expect("utf8"), "--quiet"])
        .output()
        .expect("emns script");
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

/// The last non-empty line of the console pane (the bottom of the screen).
fn input_line(screen: &str) -> String {
    screen
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or_default()
        .trim_end()
        .to_string()
}

#[test]
fn with_tui_the_view_and_the_prompt_share_the_terminal() {
    let _serial = one_at_a_time();
    let dir = common::fresh_dir("repl", "tui");
    let (rec, exit_file, t) = start_repl(&dir, "tui.mcap", "--setup octomag-2x3d --tui", (120, 50));
    // the view above, the console pane below with its prompt
    t.wait_for(20.0, "the view and the prompt", |s| {
        s.contains("safety normal")
            && s.contains("coils: cmd A · m actual A (")
            && s.contains(" console · ")
            && input_line(s).starts_with("emns ")
            && input_line(s).ends_with(" s>")
    });
    // completion of an agent's name, then a release and a 2° step the view shows
    t.run(&["send-keys", "-t", "emns", "-l", "let r = rig().agent(\"ri"]);
    t.run(&["send-keys", "-t", "emns", "Tab"]);
    t.wait_for(10.0, "the completion", |s| {
        input_line(s).ends_with("let r = rig().agent(\"right")
    });
    t.run(&["send-keys", "-t", "emns", "-l", "\")"]);
    t.run(&["send-keys", "-t", "emns", "Enter"]);
    enter(&t, "r.release()");
    enter(&t, "r.integrator.enable()");
    enter(&t, "r.setpoint(deg(2.0), 0.0)");
    t.wait_for(20.0, "the step in the view", |s| s.contains("→ +2.00°"));
    // the reference and a typo
    enter(&t, ":help setpont");
    t.wait_for(10.0, "did you mean", |s| {
        s.contains("did you mean `setpoint`?")
    });
    // Ctrl-C inside a long wait cancels the command; the run goes on
    enter(&t, "wait(80000.0)");
    t.wait_for(10.0, "the running command", |s| {
        input_line(s).contains("(running — Ctrl-C cancels)")
    });
    std::thread::sleep(std::time::Duration::from_millis(800));
    t.run(&["send-keys", "-t", "emns", "C-c"]);
    let s = t.wait_for(20.0, "the cancel", |s| {
        s.contains("cancelled (Ctrl-C) — the run goes on") && input_line(s).ends_with(" s>")
    });
    assert!(s.contains("safety normal"), "the run went on:\n{s}");
    // Esc gives the keys to the view: space pauses the schedules; Esc gives them back
    t.run(&["send-keys", "-t", "emns", "Escape"]);
    t.wait_for(10.0, "the view's keys", |s| {
        s.contains("the VIEW has the keys")
    });
    t.run(&["send-keys", "-t", "emns", "Space"]);
    t.wait_for(10.0, "paused", |s| s.contains("PAUSED"));
    t.run(&["send-keys", "-t", "emns", "Space"]);
    t.wait_for(10.0, "resumed", |s| !s.contains("PAUSED"));
    t.run(&["send-keys", "-t", "emns", "Escape"]);
    t.wait_for(10.0, "the prompt's keys", |s| {
        s.contains("Esc: keys to the view")
    });
    // (the integrator takes out the offset a bare LQR leaves at a tilt: 2° in about 6 s)
    enter(
        &t,
        "wait(6.0); print(`right at ${r.angles().alpha > deg(1.5)}`)",
    );
    // the print shows in the console pane (below the view's rule), not only in the view's log
    t.wait_for(30.0, "the step reached", |s| {
        s.split(" console · ")
            .nth(1)
            .is_some_and(|pane| pane.contains("right at true"))
    });
    // Ctrl-D: the controlled stop, the terminal given back, the summary
    t.run(&["send-keys", "-t", "emns", "C-d"]);
    let code = wait_exit(&exit_file, 30.0);
    let s = t.screen();
    assert_eq!(code, 0, "{s}");
    assert!(s.contains("coils at zero: yes"), "{s}");
    assert!(!s.contains(" console · "), "the view has left:\n{s}");
    let log = emns::record::reader::Log::read(&rec).expect("a finalized recording");
    assert!(log.meta("emns.end").is_some(), "the end metadata");
    let lines: Vec<String> = log
        .json("/script/log")
        .expect("/script/log")
        .iter()
        .filter_map(|m| m["message"].as_str().map(str::to_string))
        .collect();
    for want in ["> r.release()", "> wait(80000.0)", "cancelled (Ctrl-C)"] {
        assert!(lines.iter().any(|l| l == want), "{want} not in {lines:?}");
    }
    // the pane's history is the line editor's history file
    let hist = std::fs::read_to_string(dir.join("state").join("repl_history.txt"))
        .expect("the history file");
    assert!(hist.contains("r.setpoint(deg(2.0), 0.0)"), "{hist}");
}

#[test]
fn with_tui_an_abort_from_the_view_ends_the_session_at_zero() {
    let _serial = one_at_a_time();
    let dir = common::fresh_dir("repl", "tui-abort");
    let (rec, exit_file, t) =
        start_repl(&dir, "abort.mcap", "--setup octomag-1x3d --tui", (100, 40));
    t.wait_for(20.0, "the prompt", |s| input_line(s).ends_with(" s>"));
    enter(&t, "rig().agent(\"a\").release()");
    enter(&t, "wait(80000.0)");
    t.wait_for(10.0, "the running command", |s| {
        input_line(s).contains("(running — Ctrl-C cancels)")
    });
    // the view's abort: q asks, y confirms; the console's session ends with the run
    t.run(&["send-keys", "-t", "emns", "Escape"]);
    t.wait_for(10.0, "the view's keys", |s| {
        s.contains("the VIEW has the keys")
    });
    t.run(&["send-keys", "-t", "emns", "q"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    t.run(&["send-keys", "-t", "emns", "y"]);
    let code = wait_exit(&exit_file, 30.0);
    let s = t.screen();
    assert_eq!(code, 1, "an abort ends with 1:\n{s}");
    assert!(s.contains("coils at zero: yes"), "{s}");
    let log = emns::record::reader::Log::read(&rec).expect("a finalized recording");
    assert!(log.meta("emns.end").is_some(), "the end metadata");
}

/// The rig emulator of `setup` on fresh loopback ports, killed on drop; (driver, mocap) ports.
struct Emulator(std::process::Child, u16, u16);

impl Emulator {
    fn start(setup: &str, log: &std::path::Path) -> Emulator {
        let (dp, mp) = (common::free_udp_port(), common::free_udp_port());
        let f = std::fs::File::create(log).expect("emulator log");
        let child = Command::new(env!("CARGO_BIN_EXE_emns"))
            .args(["rig-emulator", "--setup", setup, "--driver-port"])
            .arg(dp.to_string())
            .arg("--mocap-to")
            .arg(format!("127.0.0.1:{mp}"))
            .args(["--duration", "90"])
            .stdin(std::process::Stdio::null())
            .stdout(f.try_clone().expect("clone"))
            .stderr(f)
            .spawn()
            .expect("spawn the emulator");
        let t0 = std::time::Instant::now();
        while !std::fs::read_to_string(log).is_ok_and(|l| l.contains("emulator:")) {
            assert!(
                t0.elapsed().as_secs_f64() < 10.0,
                "the emulator did not start"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        Emulator(child, dp, mp)
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn with_tui_on_hardware_a_release_waits_for_the_operator_and_enter_confirms_it() {
    let _serial = one_at_a_time();
    let dir = common::fresh_dir("repl", "tui-hw");
    let emu = Emulator::start("octomag-1x3d", &dir.join("emulator.log"));
    let (rec, exit_file, t) = start_repl(
        &dir,
        "hw.mcap",
        &format!(
            "--setup octomag-1x3d --rig udp:driver=127.0.0.1:{},mocap=127.0.0.1:{} --tui",
            emu.1, emu.2
        ),
        (110, 42),
    );
    t.wait_for(20.0, "the prompt on hardware", |s| {
        s.contains("(hardware, real time)") && input_line(s).ends_with(" s>")
    });
    enter(&t, "rig().agent(\"a\").release()");
    // the release waits for the operator: the view's footer and the pane say so
    let s = t.wait_for(10.0, "the operator prompt", |s| {
        s.contains("release the pendulum of `a` now, then press Enter (or Esc, r)")
            && input_line(s).contains("release the pendulum of `a` now, then press Enter")
    });
    assert!(
        !s.contains("a released"),
        "released before the operator:\n{s}"
    );
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert!(
        !t.screen().contains("a released"),
        "released without the operator"
    );
    t.run(&["send-keys", "-t", "emns", "Enter"]);
    t.wait_for(10.0, "the release", |s| {
        s.contains("a released") && input_line(s).ends_with(" s>")
    });
    enter(&t, "wait(1.0)");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    t.run(&["send-keys", "-t", "emns", "C-d"]);
    let code = wait_exit(&exit_file, 30.0);
    let s = t.screen();
    assert_eq!(code, 0, "{s}");
    assert!(s.contains("coils at zero: yes"), "{s}");
    assert!(s.contains("udp link:"), "{s}");
    let log = emns::record::reader::Log::read(&rec).expect("a finalized recording");
    assert!(log.meta("emns.end").is_some(), "the end metadata");
    drop(emu);
}
