//! Shared helpers of the integration tests: the reference data (`reference/`, copied into
//! the repository with its provenance note), scratch folders, one-at-a-time locks, loopback
//! ports, running the binary, CSV reading.
#![allow(dead_code)]

pub mod tmux;

use std::path::PathBuf;

/// The reference data folder: `$EMNS_REFERENCE` when set, else the repository's
/// `reference/`. The data ship with the repository, so a missing folder is a failure (the
/// `Option` is kept so a test reads `let Some(dir) = … else { return }` either way).
pub fn reference_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("EMNS_REFERENCE") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference"),
    };
    assert!(
        dir.join("mpem").is_dir(),
        "reference data {} is missing (it ships in the repository's reference/; EMNS_REFERENCE overrides)",
        dir.display()
    );
    Some(dir)
}

/// The repository's root (the tests' working directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `name` inside this test process's scratch folder `$TMPDIR/emns-PREFIX-PID/` (created).
pub fn scratch_file(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("emns-{prefix}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch folder");
    d.join(name)
}

/// A fresh, empty folder `$TMPDIR/emns-PREFIX-TAG-PID/` (an older one of the same name is
/// removed first).
pub fn fresh_dir(prefix: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("emns-{prefix}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// One test at a time within a test binary (tests that share a daemon, ports or the CPU's
/// real-time budget); a panicked holder does not poison it for the others.
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A UDP port on loopback that was free a moment ago.
pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// A calibration shipped in `calibrations/msrl/` (no reference data needed).
pub fn bundled(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("calibrations/msrl")
        .join(file)
}

/// Read a CSV with a header into (header, rows of f64).
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Run the `emns` binary from the repository root: (exit code, stdout, stderr).
pub fn emns(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Record `seconds` of the 1×3D torque balance on the simulated rig to `out`: (exit code,
/// stdout, stderr) of `emns simulate`.
pub fn record_1x3d(out: &std::path::Path, seconds: &str) -> (i32, String, String) {
    let at = out.to_string_lossy().into_owned();
    emns(&[
        "simulate",
        "--setup",
        "octomag-1x3d",
        "--paradigm",
        "torque",
        "--duration",
        seconds,
        "--record",
        &at,
    ])
}

/// Wait (at most 5 s) for the rig emulator's first command-timeout line that zeroed live
/// currents (`log` re-reads its output); returns the line and its gap in ms ("outputs zeroed
/// 51.0 ms after the last valid command"). On failure both logs are shown (`emns_log`: the
/// killed run's, which says why there were no live currents to zero).
pub fn emulator_timeout(log: impl Fn() -> String, emns_log: impl Fn() -> String) -> (String, f64) {
    let t0 = std::time::Instant::now();
    let line = loop {
        if let Some(l) = log()
            .lines()
            .find(|l| l.contains("command timeout") && !l.contains("|i|max 0.000 A"))
        {
            break l.to_string();
        }
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(5),
            "no command timeout with live currents\n--- emulator:\n{}\n--- emns:\n{}",
            log(),
            emns_log()
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    let gap_ms = line
        .split("zeroed ")
        .nth(1)
        .and_then(|s| s.split(" ms").next())
        .and_then(|s| s.parse().ok())
        .expect("the gap in ms");
    (line, gap_ms)
}

/// Whether a real-time run's own timing report (`real time: … jitter p99 X µs (Y % of the
/// period), … overruns N`) says the machine stalled it: a p99 wake-up lateness above half the
/// period, more than 10 overruns, or one wake-up more than two periods late. Such a run measures the VM, not emns (seen on the
/// 2-core CI VMs: p99 4.4 ms of a 5 ms period, 82 overruns, in 2026-12); `Some(line)` then.
pub fn stalled(out: &str) -> Option<String> {
    let line = out.lines().find(|l| l.starts_with("real time:"))?;
    let pct = line
        .split(" % of the period")
        .next()?
        .rsplit('(')
        .next()?
        .trim()
        .parse::<f64>()
        .ok()?;
    let overruns = line
        .rsplit("overruns ")
        .next()?
        .trim()
        .trim_end_matches(|c: char| !c.is_ascii_digit())
        .parse::<u64>()
        .ok()?;
    let max_us = line
        .split("max ")
        .nth(1)?
        .split(" µs")
        .next()?
        .trim()
        .parse::<f64>()
        .ok()?;
    let period_ms = line
        .split("(nominal ")
        .nth(1)?
        .split(" ms")
        .next()?
        .trim()
        .parse::<f64>()
        .ok()?;
    // a wake-up more than two periods late: the machine froze the SCHED_FIFO thread for two
    // ticks (seen on a CI VM: max 11.7 ms of a 5 ms period, 6 overruns, p99 28 %)
    (pct > 50.0 || overruns > 10 || max_us > 2e3 * period_ms).then(|| line.to_string())
}

#[cfg(test)]
mod stall_tests {
    #[test]
    fn a_stalled_run_is_told_from_a_slow_one() {
        let bad = "real time: 7553 ticks, period mean 5.000 ms (nominal 5.000 ms), jitter p99 4442.3 µs (88.8 % of the period), max 10281.7 µs, overruns 82";
        let ok = "real time: 260 ticks, period mean 5.000 ms (nominal 5.000 ms), jitter p99 342.9 µs (6.9 % of the period), max 422.6 µs, overruns 0";
        let frozen = "real time: 6907 ticks, period mean 5.000 ms (nominal 5.000 ms), jitter p99 1416.6 µs (28.3 % of the period), max 11690.6 µs, overruns 6";
        assert!(super::stalled(bad).is_some());
        assert!(super::stalled(frozen).is_some());
        assert!(super::stalled(ok).is_none());
        assert!(super::stalled("no timing line").is_none());
    }
}
