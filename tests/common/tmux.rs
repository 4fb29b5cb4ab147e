//! A tmux server of the tests' own (a private socket, killed on drop) running the real
//! binary in a real terminal: `capture-pane` reads the screen, `send-keys` presses keys.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// A tmux server of our own (private socket), killed on drop.
pub struct Tmux {
    socket: String,
}

impl Tmux {
    pub fn new(tag: &str) -> Tmux {
        let ok = Command::new("tmux").arg("-V").output().is_ok();
        assert!(
            ok,
            "tmux is not installed: .ci/run installs it (apt-get install tmux)"
        );
        Tmux {
            socket: format!("emns-test-{tag}-{}", std::process::id()),
        }
    }

    pub fn run(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// The visible screen.
    pub fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", "emns"])
    }

    /// Wait until the screen satisfies `ok` (at most `secs`); returns the last screen.
    pub fn wait_for(&self, secs: f64, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            if t0.elapsed().as_secs_f64() > secs {
                panic!("timed out after {secs} s waiting for {what}; the screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .arg("kill-server")
            .output();
    }
}

/// Start `emns ARGS` in the repository's folder in a `cols`×`rows` terminal; the shell
/// stays after the run (the screen can be read) and writes `EXIT=code` to `exit_file`.
pub fn start_in_tmux(t: &Tmux, args: &str, exit_file: &Path, cols: u16, rows: u16) {
    let bin = env!("CARGO_BIN_EXE_emns");
    // the shell stays after the run so the screen (summary, modes) can be read
    let cmd = format!(
        "cd {} && {bin} {args}; echo EXIT=$? > {}; sleep 120",
        env!("CARGO_MANIFEST_DIR"),
        exit_file.display()
    );
    t.run(&[
        "new-session",
        "-d",
        "-s",
        "emns",
        "-x",
        &cols.to_string(),
        "-y",
        &rows.to_string(),
        &cmd,
    ]);
}

/// The exit code `start_in_tmux` wrote, waiting at most `secs`.
pub fn wait_exit(exit_file: &Path, secs: f64) -> i32 {
    let t0 = Instant::now();
    loop {
        if let Ok(s) = std::fs::read_to_string(exit_file) {
            if let Some(code) = s.trim().strip_prefix("EXIT=") {
                return code.parse().expect("exit code");
            }
        }
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "the run did not end within {secs} s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}
