//! Real-time scheduling for the loops that drive coils (the runtime thread of a real-time
//! run, the rig emulator) and for the bare reference loop `emns bench` compares them with.
//!
//! What real-time control stacks do: the thread asks for `SCHED_FIFO` (priority 80 by
//! default), memory is locked (`mlockall`), the thread is optionally pinned to a CPU, and
//! each period ends with an absolute-deadline `clock_nanosleep(CLOCK_MONOTONIC,
//! TIMER_ABSTIME)` to a spin tail before the deadline, then a spin to the deadline. When
//! the OS refuses a request (no privilege), the loop runs on and [`RtReport`] says what was
//! refused, once. Only the calling thread is changed: the script thread, the recorder and
//! the view stay at normal priority.
//!
//! The CPUs' wake-up latency is held at 0 µs while the loop runs (a PM QoS request on
//! `/dev/cpu_dma_latency`, as `cyclictest` and the PREEMPT_RT guides do): an idle CPU then
//! polls instead of entering a sleep state it takes hundreds of µs to leave (on a VM, a halted
//! vCPU the hypervisor must reschedule: measured with `emns bench --realtime` on the 2-core CI
//! VM, an idle reference loop's p99 lateness 600–1 500 µs without the hold and 0.1 µs with it).
//! The request is the kernel's, process-wide, and lasts exactly as long as the returned
//! [`RtHold`] is alive (the kernel drops it when the file closes).

/// Real-time settings of one loop thread.
#[derive(Clone, Debug, PartialEq)]
pub struct RtConfig {
    /// `SCHED_FIFO` priority (1–99); `None`: stay at normal priority.
    pub fifo_priority: Option<i32>,
    /// Lock the process's memory (`mlockall`).
    pub lock_memory: bool,
    /// Pin the thread to this CPU.
    pub cpu: Option<usize>,
    /// Spin tail before each deadline (s): the sleep ends this early, the rest is spun.
    pub spin_s: f64,
    /// Hold the CPUs' wake-up latency at this many µs while the loop runs (PM QoS,
    /// `/dev/cpu_dma_latency`); `None`: leave the CPUs' idle states alone.
    pub cpu_wakeup_latency_us: Option<u32>,
    /// Lock the tick's phase to the motion capture's frames on hardware
    /// ([`super::phase`]); off: the fixed grid from the start.
    pub phase_lock: bool,
}

impl Default for RtConfig {
    fn default() -> Self {
        RtConfig {
            fifo_priority: Some(80),
            lock_memory: true,
            cpu: None,
            spin_s: 300e-6,
            cpu_wakeup_latency_us: Some(0),
            phase_lock: true,
        }
    }
}

impl RtConfig {
    /// No privileges asked for, sleep only (what a plain thread does).
    pub fn plain() -> RtConfig {
        RtConfig {
            fifo_priority: None,
            lock_memory: false,
            cpu: None,
            spin_s: 0.0,
            cpu_wakeup_latency_us: None,
            phase_lock: true,
        }
    }
}

/// What the OS granted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RtReport {
    /// Granted `SCHED_FIFO` priority.
    pub fifo_priority: Option<i32>,
    /// Memory locked (`current+future` or `current`).
    pub memory_locked: Option<&'static str>,
    /// Pinned CPU.
    pub cpu: Option<usize>,
    /// The CPUs' wake-up latency held (µs).
    pub cpu_wakeup_latency_us: Option<u32>,
    /// Requests the OS refused, with its reason.
    pub refused: Vec<String>,
}

impl RtReport {
    /// One line for the run log.
    pub fn summary(&self) -> String {
        let mut s = match self.fifo_priority {
            Some(p) => format!("SCHED_FIFO {p}"),
            None => "normal priority".to_string(),
        };
        if let Some(m) = self.memory_locked {
            s.push_str(&format!(", memory locked ({m})"));
        }
        if let Some(c) = self.cpu {
            s.push_str(&format!(", pinned to CPU {c}"));
        }
        if let Some(us) = self.cpu_wakeup_latency_us {
            s.push_str(&format!(", CPU wake-up latency held at {us} µs"));
        }
        if !self.refused.is_empty() {
            s.push_str(&format!(
                "; refused: {} — running on without",
                self.refused.join("; ")
            ));
        }
        s
    }
}

fn errno_text() -> String {
    std::io::Error::last_os_error().to_string()
}

/// What a loop holds while it runs: the PM QoS request on the CPUs' wake-up latency (the
/// kernel drops it when this is dropped, i.e. when the file closes).
#[derive(Debug, Default)]
pub struct RtHold {
    _cpu_latency: Option<std::fs::File>,
}

/// Ask the kernel to keep every CPU's wake-up latency at or below `us` µs for as long as the
/// returned file stays open.
fn hold_cpu_wakeup_latency(us: u32) -> std::io::Result<std::fs::File> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")?;
    // the binary form: one native-endian s32 (an ASCII value would be taken too)
    f.write_all(&(us.min(i32::MAX as u32) as i32).to_ne_bytes())?;
    Ok(f)
}

static MEMORY_LOCKED: std::sync::OnceLock<Result<&'static str, String>> =
    std::sync::OnceLock::new();

/// Lock the process's memory (`mlockall`), once per process: "current+future" or "current",
/// or why not. A hardware run calls it before its backend starts the driver heartbeat —
/// `mlockall` faults every mapping in and stalls the process's threads meanwhile (≈ 50 ms
/// with a DDS stack in the process: a gap a 50-ms board timeout trips on).
pub fn lock_memory_once() -> Result<&'static str, String> {
    MEMORY_LOCKED
        .get_or_init(|| {
            // MCL_FUTURE only where locking cannot make later allocations fail: as root or
            // with an unlimited RLIMIT_MEMLOCK
            let mut lim = libc::rlimit {
                rlim_cur: 0,
                rlim_max: 0,
            };
            // SAFETY: getrlimit writes into the struct we own.
            let unlimited = unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut lim) } == 0
                && lim.rlim_cur == libc::RLIM_INFINITY;
            // SAFETY: geteuid has no preconditions.
            let root = unsafe { libc::geteuid() } == 0;
            let (flags, what) = if root || unlimited {
                (libc::MCL_CURRENT | libc::MCL_FUTURE, "current+future")
            } else {
                (libc::MCL_CURRENT, "current")
            };
            // SAFETY: mlockall takes flags only.
            if unsafe { libc::mlockall(flags) } == 0 {
                Ok(what)
            } else {
                Err(format!("mlockall: {}", errno_text()))
            }
        })
        .clone()
}

/// Apply `cfg` to the calling thread (and, for `mlockall`, the process); keep the returned
/// hold alive for as long as the loop runs.
pub fn enter(cfg: &RtConfig) -> (RtReport, RtHold) {
    let mut r = RtReport::default();
    let mut hold = RtHold::default();
    if let Some(us) = cfg.cpu_wakeup_latency_us {
        match hold_cpu_wakeup_latency(us) {
            Ok(f) => {
                hold._cpu_latency = Some(f);
                r.cpu_wakeup_latency_us = Some(us);
            }
            Err(e) => r.refused.push(format!(
                "CPU wake-up latency {us} µs (/dev/cpu_dma_latency): {e}"
            )),
        }
    }
    if cfg.lock_memory {
        match lock_memory_once() {
            Ok(what) => r.memory_locked = Some(what),
            Err(e) => r.refused.push(e),
        }
    }
    if let Some(cpu) = cfg.cpu {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET writes within it.
        let ok = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
        };
        if ok {
            r.cpu = Some(cpu);
        } else {
            r.refused
                .push(format!("pin to CPU {cpu}: {}", errno_text()));
        }
    }
    if let Some(p) = cfg.fifo_priority {
        let param = libc::sched_param {
            sched_priority: p.clamp(1, 99),
        };
        // SAFETY: pthread_self is the calling thread; param is a valid sched_param.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            r.fifo_priority = Some(param.sched_priority);
        } else {
            r.refused.push(format!(
                "SCHED_FIFO {}: {}",
                param.sched_priority,
                std::io::Error::from_raw_os_error(rc)
            ));
        }
    }
    (r, hold)
}

/// CLOCK_MONOTONIC now (ns).
pub fn mono_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleep until `deadline_ns` (CLOCK_MONOTONIC): an absolute-deadline sleep to `spin_ns`
/// before it, then spin. Returns the wake-up lateness (ns, ≥ 0).
pub fn sleep_until_ns(deadline_ns: u64, spin_ns: u64) -> u64 {
    let wake_at = deadline_ns.saturating_sub(spin_ns);
    if mono_ns() < wake_at {
        let ts = libc::timespec {
            tv_sec: (wake_at / 1_000_000_000) as libc::time_t,
            tv_nsec: (wake_at % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: an absolute sleep on CLOCK_MONOTONIC with a valid timespec; EINTR just
        // ends the sleep early and the spin below finishes the wait.
        unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
    }
    loop {
        let now = mono_ns();
        if now >= deadline_ns {
            return now - deadline_ns;
        }
        std::hint::spin_loop();
    }
}

/// Absolute deadlines `start + k·period`.
#[derive(Clone, Debug)]
pub struct Pacer {
    start_ns: u64,
    period_ns: u64,
    k: u64,
    spin_ns: u64,
}

impl Pacer {
    /// Deadlines every `period_s` from now, with a spin tail of `spin_s`.
    pub fn new(period_s: f64, spin_s: f64) -> Pacer {
        Pacer {
            start_ns: mono_ns(),
            period_ns: (period_s * 1e9).round().max(1.0) as u64,
            k: 0,
            spin_ns: (spin_s.max(0.0) * 1e9) as u64,
        }
    }

    /// The next deadline (ns).
    pub fn next_deadline_ns(&self) -> u64 {
        self.start_ns + (self.k + 1) * self.period_ns
    }

    /// Wait for the next deadline; returns its lateness (s). A loop that fell more than a
    /// period behind skips the deadlines it missed (the caller counts the overrun).
    pub fn wait(&mut self) -> f64 {
        let d = self.next_deadline_ns();
        let late = sleep_until_ns(d, self.spin_ns);
        self.k += 1;
        late as f64 * 1e-9
    }

    /// Move every later deadline by `delta_ns` (the phase lock; positive: later).
    pub fn shift(&mut self, delta_ns: i64) {
        self.start_ns = self.start_ns.saturating_add_signed(delta_ns);
    }

    /// Where the grid's deadlines are: `grid_ns() + k·period`.
    pub fn grid_ns(&self) -> u64 {
        self.start_ns
    }

    /// The current deadline is already past by more than a period (after the work of a tick).
    pub fn overran(&self) -> bool {
        mono_ns() > self.next_deadline_ns()
    }
}

/// Lateness statistics of a loop (s): p50, p99, max.
pub fn lateness_stats(samples_s: &[f64]) -> (f64, f64, f64) {
    if samples_s.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut v = samples_s.to_vec();
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    (q(0.5), q(0.99), v[v.len() - 1])
}

/// The bare reference loop: `cfg` applied to this thread, `n` periods of `period_s`, nothing
/// done in between; returns the lateness of every wake-up (s) and what the OS granted.
pub fn reference_loop(cfg: &RtConfig, period_s: f64, n: usize) -> (Vec<f64>, RtReport) {
    let (report, _hold) = enter(cfg);
    let mut p = Pacer::new(period_s, cfg.spin_s);
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(p.wait());
    }
    (v, report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_absolute_and_never_early() {
        let mut p = Pacer::new(0.002, 200e-6);
        let t0 = mono_ns();
        for _ in 0..20 {
            let late = p.wait();
            assert!(late >= 0.0);
        }
        // 20 periods of 2 ms: never before 40 ms (the deadlines are absolute)
        assert!(mono_ns() - t0 >= 40_000_000 - 2_000);
        let (p50, p99, max) = lateness_stats(&[3.0, 1.0, 2.0]);
        assert_eq!((p50, p99, max), (2.0, 3.0, 3.0));
    }

    #[test]
    fn refusals_are_reported_not_fatal() {
        // a plain config asks for nothing and gets nothing refused
        let (r, _hold) = enter(&RtConfig::plain());
        assert!(r.refused.is_empty() && r.fifo_priority.is_none());
        assert!(r.summary().starts_with("normal priority"));
    }
}
