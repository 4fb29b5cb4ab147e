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

use super::msg::ecb_msgs as srv;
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
    enable: Option<rosrust::Client<srv::EnableCurrents>>,
    armed: bool,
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

fn call<T: rosrust::ServicePair>(
    c: &rosrust::Client<T>,
    req: &T::Request,
    name: &str,
) -> Result<T::Response, String> {
    match c.req(req) {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(format!("the ECB service {name} failed: {e}")),
        Err(e) => Err(format!("the ECB service {name} cannot be called: {e}")),
    }
}

fn ok(code: u8, name: &str) -> Result<(), String> {
    if code == 0 {
        Ok(())
    } else {
        Err(format!("the ECB service {name} answered ret_code {code}"))
    }
}

impl EcbLink {
    /// Find the services, set and verify the heartbeat timeout (and the current limit),
    /// start the poller. `poll_currents`: the measured currents come from `GetActCurrents`.
    pub fn connect(
        setup: &Setup,
        timeout_ms: u32,
        force: bool,
        poll_currents: bool,
    ) -> Result<EcbLink, String> {
        let names = setup.ros.services.clone();
        let mut missing = Vec::new();
        // what the master knows (asked again for up to 1 s while some are missing)
        let offered = || -> Vec<String> {
            rosrust::state()
                .map(|s| s.services.into_iter().map(|t| t.name).collect())
                .unwrap_or_default()
        };
        let wanted: Vec<&str> = crate::config::setup::ECB_SERVICES
            .iter()
            .map(|(k, _)| names.name(k))
            .collect();
        let t_end = Instant::now() + Duration::from_secs(1);
        let mut known = offered();
        while wanted.iter().any(|w| !known.iter().any(|k| k == w)) && Instant::now() < t_end {
            std::thread::sleep(Duration::from_millis(100));
            known = offered();
        }
        for (key, _) in crate::config::setup::ECB_SERVICES {
            let name = names.name(key);
            if !known.iter().any(|k| k == name) {
                if !force {
                    return Err(format!(
                        "ros1 rig: the ECB service {name} is not offered — check `rosservice list` on the lab's machine and name it in the setup's [ros.services] table ({key} = \"…\"), or pass --force for a board without it"
                    ));
                }
                missing.push(name.to_string());
            }
        }
        let has = |key: &str| !missing.iter().any(|m| m == names.name(key));
        let refuse = |e: String| {
            format!("ros1 rig: {e} — refusing to start (pass --force to run without it)")
        };
        let mut heartbeat_timeout_ms = 0;
        if has("set_heartbeat_timeout") && has("get_heartbeat_timeout") {
            let (set, get) = (
                names.name("set_heartbeat_timeout"),
                names.name("get_heartbeat_timeout"),
            );
            let cs = rosrust::client::<srv::SetHeartbeatTimeout>(set).map_err(|e| e.to_string())?;
            let r = call(
                &cs,
                &srv::SetHeartbeatTimeoutReq {
                    timeout: timeout_ms,
                },
                set,
            )
            .map_err(refuse)?;
            ok(r.ret_code, set).map_err(refuse)?;
            let cg = rosrust::client::<srv::GetHeartbeatTimeout>(get).map_err(|e| e.to_string())?;
            let r = call(&cg, &srv::GetHeartbeatTimeoutReq {}, get).map_err(refuse)?;
            ok(r.ret_code, get).map_err(refuse)?;
            if r.timeout != timeout_ms {
                return Err(format!(
                    "ros1 rig: the ECB reports a heartbeat timeout of {} after {set} set {timeout_ms} — refusing to start",
                    r.timeout
                ));
            }
            heartbeat_timeout_ms = r.timeout;
        }
        let mut max_current_ma = None;
        if let (Some(a), true) = (setup.ros.max_current_a, has("set_max_current")) {
            let set = names.name("set_max_current");
            let want = (a * 1e3).round() as u32;
            let c = rosrust::client::<srv::SetMaxCurrent>(set).map_err(|e| e.to_string())?;
            let r = call(
                &c,
                &srv::SetMaxCurrentReq {
                    max_current_mA: want,
                },
                set,
            )
            .map_err(refuse)?;
            ok(r.ret_code, set).map_err(refuse)?;
        }
        if has("get_max_current") {
            let get = names.name("get_max_current");
            let c = rosrust::client::<srv::GetMaxCurrent>(get).map_err(|e| e.to_string())?;
            let r = call(&c, &srv::GetMaxCurrentReq {}, get).map_err(refuse)?;
            ok(r.ret_code, get).map_err(refuse)?;
            if let Some(a) = setup.ros.max_current_a {
                let want = (a * 1e3).round() as u32;
                if r.max_current_mA != want {
                    return Err(format!(
                        "ros1 rig: the ECB reports a current limit of {} mA after setting {want} mA — refusing to start",
                        r.max_current_mA
                    ));
                }
            }
            max_current_ma = Some(r.max_current_mA);
        }
        let enable = if has("enable_currents") {
            Some(
                rosrust::client::<srv::EnableCurrents>(names.name("enable_currents"))
                    .map_err(|e| e.to_string())?,
            )
        } else {
            None
        };
        let readings = Arc::new(EcbReadings::default());
        let stop = Arc::new(AtomicBool::new(false));
        let poller = start_poller(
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
            enable,
            armed: false,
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
        match &self.enable {
            Some(c) => {
                let r = call(c, &srv::EnableCurrentsReq { enable: on }, &name)?;
                ok(r.ret_code, &name)
            }
            None => Ok(()),
        }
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
        // disabled also when it never armed: a board left enabled by someone else
        self.set_enable(false)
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
    let act = have("get_act_currents")
        .filter(|_| poll_currents)
        .map(|n| rosrust::client::<srv::GetActCurrents>(&n).map(|c| (c, n)))
        .transpose()
        .map_err(|e| e.to_string())?;
    let coil = have("get_coil_temp")
        .map(|n| rosrust::client::<srv::GetCoilTemp>(&n).map(|c| (c, n)))
        .transpose()
        .map_err(|e| e.to_string())?;
    let drive = have("get_drive_temp")
        .map(|n| rosrust::client::<srv::GetDriveTemp>(&n).map(|c| (c, n)))
        .transpose()
        .map_err(|e| e.to_string())?;
    let status = have("get_ecb_status")
        .map(|n| rosrust::client::<srv::GetECBStatus>(&n).map(|c| (c, n)))
        .transpose()
        .map_err(|e| e.to_string())?;
    let n_coils = setup.system.coils.len().min(8);
    let period = Duration::from_secs_f64(1.0 / setup.system.control_rate_hz);
    let max_of = |a: &AtomicU32, v: &[u32]| {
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
            let fail = || {
                out.failures.fetch_add(1, Ordering::Relaxed);
            };
            while !stop.load(Ordering::Acquire) {
                let t0 = Instant::now();
                if let Some((c, n)) = &act {
                    match call(c, &srv::GetActCurrentsReq {}, n) {
                        Ok(r) if r.ret_code == 0 => {
                            let mut v = [0.0; 17];
                            v[0] = n_coils as f64;
                            for (k, ma) in r.currents_mA.iter().take(n_coils).enumerate() {
                                v[1 + k] = f64::from(*ma) * 1e-3;
                            }
                            out.currents.write(&v);
                            out.act_answers.fetch_add(1, Ordering::Relaxed);
                        }
                        _ => fail(),
                    }
                }
                if t0 >= next_status {
                    next_status = t0 + Duration::from_millis(100);
                    if let Some((c, n)) = &status {
                        match call(c, &srv::GetECBStatusReq {}, n) {
                            Ok(r) if r.ret_code == 0 => {
                                out.status.store(r.ecb_status, Ordering::Relaxed)
                            }
                            _ => fail(),
                        }
                    }
                }
                if t0 >= next_temp && (coil.is_some() || drive.is_some()) {
                    next_temp = t0 + Duration::from_millis(200);
                    let mut coil_c = vec![f64::NAN; n_coils];
                    let mut drive_c = vec![f64::NAN; n_coils];
                    if let Some((c, n)) = &coil {
                        match call(c, &srv::GetCoilTempReq {}, n) {
                            Ok(r) if r.ret_code == 0 => {
                                max_of(&out.coil_temp_max_c, &r.coil_temps[..n_coils]);
                                for (o, v) in coil_c.iter_mut().zip(&r.coil_temps) {
                                    *o = f64::from(*v);
                                }
                            }
                            _ => fail(),
                        }
                    }
                    if let Some((c, n)) = &drive {
                        match call(c, &srv::GetDriveTempReq {}, n) {
                            Ok(r) if r.ret_code == 0 => {
                                max_of(&out.drive_temp_max_c, &r.drive_temps[..n_coils]);
                                for (o, v) in drive_c.iter_mut().zip(&r.drive_temps) {
                                    *o = f64::from(*v);
                                }
                            }
                            _ => fail(),
                        }
                    }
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
        .map_err(|e| format!("ros1 rig: cannot start the ECB poller: {e}"))
}
