//! The electromagnet control board's own safety interface, from emns's side: the ECB
//! node's services (`ecb_msgs/srv`, the lab's files as they are, `ros/msg/ecb_msgs/srv/`).
//!
//! At connect: every service the setup names must answer (refused with the service's name
//! unless `--force`, for a board without them); `SetHeartbeatTimeout` to the run's driver
//! timeout, read back with `GetHeartbeatTimeout` (a different value refuses the start);
//! `SetMaxCurrent` when the setup's `[ros] max_current_a` says so, read back; the board's
//! `GetMaxCurrent` otherwise only read. [`EcbLink::arm`] (after the preflight, before the
//! first nonzero block) calls `EnableCurrents(true)`; [`EcbLink::disarm`] (every way out,
//! after the zero blocks) `EnableCurrents(false)`.
//!
//! During the run a poller thread — never the tick — calls `GetActCurrents` as fast as
//! the node answers (at most at the control rate; the rate reached is reported): the
//! measured currents, when the setup names no measured topic; `GetCoilTemp` /
//! `GetDriveTemp` at 5 Hz (the backend hands each reading to the safety monitor, which
//! checks it against the coils' and drives' limits, and to the recording) and `GetECBStatus`
//! at 10 Hz. A nonzero status is a driver fault (the tick's `read` returns it: the runtime
//! ramps down and records why).
//!
//! Conventions (the public repository states none; check them on the lab's machine, see the
//! README): `ret_code` 0 is success; the heartbeat timeout is in ms; `GetActCurrents`' eight
//! values are mA in the system's coil order; temperatures are °C.

use super::graph::{EcbAnswer, EcbCalls, EcbRequest, Graph};
use super::slot::CurrentsSlot;
use crate::config::setup::Setup;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the poller hands the tick (lock-free) and the link report.
#[derive(Default)]
pub struct EcbReadings {
    /// Measured currents `[n, i_0 … i_15]` (A) from `GetActCurrents`.
    pub currents: CurrentsSlot,
    /// The newest `GetECBStatus` (0: no fault).
    pub status: AtomicU32,
    /// `GetActCurrents` answers received.
    pub act_answers: AtomicU64,
    /// Service calls that failed during the run.
    pub failures: AtomicU64,
    /// Hottest coil and drive seen (°C, f32 bits).
    pub coil_temp_max_c: AtomicU32,
    /// Hottest drive seen (°C, f32 bits).
    pub drive_temp_max_c: AtomicU32,
    /// The newest coil and drive temperatures (the tick takes them with `try_lock`: it
    /// never waits for the poller).
    pub temperatures: std::sync::Mutex<crate::runtime::backend::Temperatures>,
}

/// The ECB services of one run.
pub struct EcbLink {
    names: crate::config::setup::EcbServiceNames,
    /// Services the board does not offer (started with `--force`).
    pub missing: Vec<String>,
    /// The link's own calls (enable/disable); the poller has its own.
    calls: Box<dyn EcbCalls>,
    armed: bool,
    /// The board confirmed `EnableCurrents(false)`.
    disabled: bool,
    /// What the poller reads.
    pub readings: Arc<EcbReadings>,
    /// The heartbeat timeout the board confirmed (ms).
    pub heartbeat_timeout_ms: u32,
    /// The board's current limit (mA), as it reports it.
    pub max_current_ma: Option<u32>,
    stop: Arc<AtomicBool>,
    poller: Option<std::thread::JoinHandle<()>>,
    started: Instant,
}

fn ok(a: EcbAnswer, name: &str) -> Result<EcbAnswer, String> {
    if a.ret_code == 0 {
        Ok(a)
    } else {
        Err(format!(
            "the ECB service {name} answered ret_code {}",
            a.ret_code
        ))
    }
}

impl EcbLink {
    /// Find the services, set and verify the heartbeat timeout (and the current limit),
    /// start the poller. `poll_currents`: the measured currents come from `GetActCurrents`.
    pub fn connect(
        graph: &mut dyn Graph,
        setup: &Setup,
        timeout_ms: u32,
        force: bool,
        poll_currents: bool,
    ) -> Result<EcbLink, String> {
        let kind = graph.kind();
        let names = setup.ros.services.clone();
        let mut calls = graph.ecb_calls()?;
        let wanted: Vec<&str> = crate::config::setup::ECB_SERVICES
            .iter()
            .map(|(k, _)| names.name(k))
            .collect();
        // what the graph offers (asked again for up to 2 s while some are missing: DDS
        // discovery takes its time)
        let t_end = Instant::now() + Duration::from_secs(2);
        let mut known = calls.offered(&wanted);
        while known.len() < wanted.len() && Instant::now() < t_end {
            std::thread::sleep(Duration::from_millis(100));
            known = calls.offered(&wanted);
        }
        let listing = if kind == "ros2" {
            "`ros2 service list`"
        } else {
            "`rosservice list`"
        };
        let mut missing = Vec::new();
        for (key, _) in crate::config::setup::ECB_SERVICES {
            let name = names.name(key);
            if !known.iter().any(|k| k == name) {
                if !force {
                    return Err(format!(
                        "{kind} rig: the ECB service {name} is not offered — check {listing} on the lab's machine and name it in the setup's [ros.services] table ({key} = \"…\"), or pass --force for a board without it"
                    ));
                }
                missing.push(name.to_string());
            }
        }
        let has = |key: &str| !missing.iter().any(|m| m == names.name(key));
        let refuse = |e: String| {
            format!("{kind} rig: {e} — refusing to start (pass --force to run without it)")
        };
        let mut ask = |req: EcbRequest| -> Result<EcbAnswer, String> {
            let name = names.name(req.key());
            calls
                .call(name, req)
                .and_then(|a| ok(a, name))
                .map_err(refuse)
        };
        let mut heartbeat_timeout_ms = 0;
        if has("set_heartbeat_timeout") && has("get_heartbeat_timeout") {
            ask(EcbRequest::SetHeartbeatTimeout(timeout_ms))?;
            let r = ask(EcbRequest::GetHeartbeatTimeout)?;
            if r.value != timeout_ms {
                return Err(format!(
                    "{kind} rig: the ECB reports a heartbeat timeout of {} after {} set {timeout_ms} — refusing to start",
                    r.value,
                    names.name("set_heartbeat_timeout")
                ));
            }
            heartbeat_timeout_ms = r.value;
        }
        let mut max_current_ma = None;
        if let (Some(a), true) = (setup.ros.max_current_a, has("set_max_current")) {
            ask(EcbRequest::SetMaxCurrent((a * 1e3).round() as u32))?;
        }
        if has("get_max_current") {
            let r = ask(EcbRequest::GetMaxCurrent)?;
            if let Some(a) = setup.ros.max_current_a {
                let want = (a * 1e3).round() as u32;
                if r.value != want {
                    return Err(format!(
                        "{kind} rig: the ECB reports a current limit of {} mA after setting {want} mA — refusing to start",
                        r.value
                    ));
                }
            }
            max_current_ma = Some(r.value);
        }
        let readings = Arc::new(EcbReadings::default());
        let stop = Arc::new(AtomicBool::new(false));
        let poller = start_poller(
            graph.ecb_calls()?,
            &names,
            &missing,
            readings.clone(),
            stop.clone(),
            setup,
            poll_currents,
        )?;
        Ok(EcbLink {
            names,
            missing,
            calls,
            armed: false,
            disabled: false,
            readings,
            heartbeat_timeout_ms,
            max_current_ma,
            stop,
            poller: Some(poller),
            started: Instant::now(),
        })
    }

    fn set_enable(&mut self, on: bool) -> Result<(), String> {
        let name = self.names.name("enable_currents").to_string();
        if self.missing.contains(&name) {
            return Ok(());
        }
        self.calls
            .call(&name, EcbRequest::EnableCurrents(on))
            .and_then(|a| ok(a, &name))
            .map(|_| ())
    }

    /// `EnableCurrents(true)`, once (the preflight passed; nothing nonzero was sent yet).
    pub fn arm(&mut self) -> Result<(), String> {
        if !self.armed {
            self.set_enable(true)?;
            self.armed = true;
        }
        Ok(())
    }

    /// `EnableCurrents(false)` and stop the poller (every way out, after the zero blocks).
    pub fn disarm(&mut self) -> Result<(), String> {
        self.stop.store(true, Ordering::Release);
        if let Some(p) = self.poller.take() {
            let _ = p.join();
        }
        // disabled also when it never armed: a board left enabled by someone else; once
        // the board confirmed it, not again (the drop after an explicit disarm)
        if self.disabled {
            return Ok(());
        }
        self.set_enable(false)?;
        self.disabled = true;
        Ok(())
    }

    /// The newest status, when it is a fault.
    pub fn fault(&self) -> Option<(u32, &str)> {
        let s = self.readings.status.load(Ordering::Relaxed);
        (s != 0).then(|| (s, self.names.name("get_ecb_status")))
    }

    /// One line for the link report.
    pub fn report(&self) -> String {
        let r = &self.readings;
        let secs = self.started.elapsed().as_secs_f64().max(1e-3);
        let t = |a: &AtomicU32| f32::from_bits(a.load(Ordering::Relaxed));
        let mut s = format!(
            "ECB services: heartbeat timeout {} ms, {}, GetActCurrents at {:.0} Hz, hottest coil {:.1} °C, drive {:.1} °C, {} failed calls",
            self.heartbeat_timeout_ms,
            if self.armed {
                "currents enabled for the run (disabled on the way out)"
            } else {
                "currents never enabled"
            },
            r.act_answers.load(Ordering::Relaxed) as f64 / secs,
            t(&r.coil_temp_max_c),
            t(&r.drive_temp_max_c),
            r.failures.load(Ordering::Relaxed)
        );
        if let Some(m) = self.max_current_ma {
            s.push_str(&format!(", board limit {:.3} A", f64::from(m) * 1e-3));
        }
        if !self.missing.is_empty() {
            s.push_str(&format!(
                "; not offered (--force): {}",
                self.missing.join(", ")
            ));
        }
        s
    }
}

impl Drop for EcbLink {
    fn drop(&mut self) {
        let _ = self.disarm();
    }
}

/// The poller: `GetActCurrents` at up to the control rate, temperatures at 5 Hz, the
/// status at 10 Hz; each call off the tick's thread.
fn start_poller(
    mut calls: Box<dyn EcbCalls>,
    names: &crate::config::setup::EcbServiceNames,
    missing: &[String],
    out: Arc<EcbReadings>,
    stop: Arc<AtomicBool>,
    setup: &Setup,
    poll_currents: bool,
) -> Result<std::thread::JoinHandle<()>, String> {
    let have = |key: &str| {
        let n = names.name(key);
        (!missing.iter().any(|m| m == n)).then(|| n.to_string())
    };
    let act = have("get_act_currents").filter(|_| poll_currents);
    let coil = have("get_coil_temp");
    let drive = have("get_drive_temp");
    let status = have("get_ecb_status");
    let n_coils = setup.system.coils.len().min(8);
    let period = Duration::from_secs_f64(1.0 / setup.system.control_rate_hz);
    let max_of = |a: &AtomicU32, v: &[i64]| {
        let m = v.iter().copied().max().unwrap_or(0) as f32;
        if m > f32::from_bits(a.load(Ordering::Relaxed)) {
            a.store(m.to_bits(), Ordering::Relaxed);
        }
    };
    std::thread::Builder::new()
        .name("emns-ecb-poll".into())
        .spawn(move || {
            let mut next_temp = Instant::now();
            let mut next_status = Instant::now();
            let mut ask = |name: &str, req: EcbRequest| -> Option<EcbAnswer> {
                match calls.call(name, req) {
                    Ok(r) if r.ret_code == 0 => Some(r),
                    _ => {
                        out.failures.fetch_add(1, Ordering::Relaxed);
                        None
                    }
                }
            };
            while !stop.load(Ordering::Acquire) {
                let t0 = Instant::now();
                if let Some(n) = &act {
                    if let Some(r) = ask(n, EcbRequest::GetActCurrents) {
                        let mut v = [0.0; 17];
                        v[0] = n_coils as f64;
                        for (k, ma) in r.values.iter().take(n_coils).enumerate() {
                            v[1 + k] = *ma as f64 * 1e-3;
                        }
                        out.currents.write(&v);
                        out.act_answers.fetch_add(1, Ordering::Relaxed);
                    }
                }
                if t0 >= next_status {
                    next_status = t0 + Duration::from_millis(100);
                    if let Some(r) = status
                        .as_deref()
                        .and_then(|n| ask(n, EcbRequest::GetEcbStatus))
                    {
                        out.status.store(r.value, Ordering::Relaxed);
                    }
                }
                if t0 >= next_temp && (coil.is_some() || drive.is_some()) {
                    next_temp = t0 + Duration::from_millis(200);
                    let mut read = |name: &Option<String>, req, max: &AtomicU32| {
                        let mut temps = vec![f64::NAN; n_coils];
                        if let Some(r) = name.as_deref().and_then(|n| ask(n, req)) {
                            max_of(max, &r.values[..n_coils]);
                            for (o, v) in temps.iter_mut().zip(&r.values) {
                                *o = *v as f64;
                            }
                        }
                        temps
                    };
                    let coil_c = read(&coil, EcbRequest::GetCoilTemp, &out.coil_temp_max_c);
                    let drive_c = read(&drive, EcbRequest::GetDriveTemp, &out.drive_temp_max_c);
                    if let Ok(mut t) = out.temperatures.lock() {
                        t.readings += 1;
                        t.coil_c = coil_c;
                        t.drive_c = drive_c;
                    }
                }
                let spent = t0.elapsed();
                if act.is_none() {
                    std::thread::sleep(Duration::from_millis(20));
                } else if spent < period {
                    std::thread::sleep(period - spent);
                }
            }
        })
        .map_err(|e| format!("cannot start the ECB poller: {e}"))
}
