//! `emns rig-emulator`: the simulated rig behind the UDP protocol, as its own process.

use super::CliError;
use crate::config::setup::find_setup;
use crate::hw::emulator::{run, EmulatorConfig};
use crate::hw::faults::FaultSpec;
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct EmulatorArgs {
    /// Setup name (calibrations/setups/NAME.toml) or path.
    #[arg(long, default_value = "octomag-1x3d")]
    setup: String,
    /// The rig's true calibration (MSRL YAML); default: the system's field model.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Seed of noise, hand placement and fault draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Faults to inject, e.g. `loss=0.05,delay_ms=10,dropout=5+0.1` (see docs/protocol.md).
    #[arg(long, default_value = "")]
    faults: String,
    /// UDP port of the driver side (commands in, statuses out).
    #[arg(long, default_value_t = 9870)]
    driver_port: u16,
    /// Address the driver side listens on.
    #[arg(long, default_value = "127.0.0.1")]
    bind: String,
    /// Where motion-capture frames are sent.
    #[arg(long, default_value = "127.0.0.1:9871")]
    mocap_to: String,
    /// Physics rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    physics_hz: f64,
    /// Motion-capture rate (Hz); default: the system's control rate.
    #[arg(long)]
    mocap_hz: Option<f64>,
    /// Motion-capture latency (ms).
    #[arg(long, default_value_t = 5.0)]
    mocap_latency_ms: f64,
    /// Angle noise σ (rad).
    #[arg(long, default_value_t = 1e-4)]
    noise_rad: f64,
    /// The driver's own command timeout (ms).
    #[arg(long, default_value_t = 50)]
    driver_timeout_ms: u16,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Serve the lab's ROS 1 topics instead of the UDP protocol (Vicon poses out, currents
    /// in, per the setup's `[ros]` table), through the master at `--master`.
    #[arg(long)]
    ros: bool,
    /// The ROS master for `--ros` (default: $ROS_MASTER_URI).
    #[arg(long, value_name = "http://HOST:11311")]
    master: Option<String>,
    /// Serve the same topics and the ECB services on ROS 2 (a DDS domain, `--domain`).
    #[arg(long, conflicts_with = "ros")]
    ros2: bool,
    /// The DDS domain for `--ros2` (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "N")]
    domain: Option<u16>,
    /// Serve the rig's true state in 3D to Foxglove (WebSocket on PORT, loopback, or
    /// ADDR:PORT): the scene channels (/scene/transforms, /scene/entities) at 30 Hz, coils
    /// coloured by the drivers' actual currents.
    #[arg(long, value_name = "[ADDR:]PORT")]
    foxglove: Option<String>,
    #[command(flatten)]
    rt: super::script::RtArgs,
}

fn addr(s: &str, what: &str) -> Result<SocketAddr, CliError> {
    s.to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| CliError::input(format!("{what} {s}: not HOST:PORT")))
}

pub fn run_cmd(a: EmulatorArgs) -> Result<(), CliError> {
    let setup = find_setup(&a.setup).map_err(|e| CliError::input(e.to_string()))?;
    // the rig's truth: --calibration, else the setup system's field
    let true_model =
        crate::runtime::plan::RunPlan::load(setup.clone(), None, a.calibration.as_deref(), None)
            .map_err(CliError::input)?
            .true_model;
    if !(a.physics_hz.is_finite() && (100.0..=20_000.0).contains(&a.physics_hz)) {
        return Err(CliError::input("--physics-hz: between 100 and 20000"));
    }
    let faults = FaultSpec::parse(&a.faults).map_err(CliError::input)?;
    let cfg = EmulatorConfig {
        mocap_hz: a.mocap_hz.unwrap_or(setup.system.control_rate_hz),
        driver_bind: addr(
            &format!("{}:{}", a.bind, a.driver_port),
            "--bind/--driver-port",
        )?,
        mocap_to: addr(&a.mocap_to, "--mocap-to")?,
        physics_hz: a.physics_hz,
        mocap_latency_s: 1e-3 * a.mocap_latency_ms.max(0.0),
        noise_rad: a.noise_rad.max(0.0),
        driver_timeout_ms: a.driver_timeout_ms.max(1),
        duration_s: a.duration,
        // a tenth of a physics step of spinning is enough for the emulator's timing
        rt: {
            let mut rt = a.rt.config();
            rt.spin_s = rt.spin_s.min(0.1 / a.physics_hz);
            rt
        },
        seed: a.seed,
        faults,
        true_model: true_model.clone(),
        setup: setup.clone(),
        scene: None,
    };
    // --foxglove: the server and the scene's thread start before the emulator's loop
    let mut cfg = cfg;
    let viewer = match &a.foxglove {
        Some(at) => {
            let server =
                crate::record::live::LiveServer::start(at, &format!("rig-emulator {}", setup.name))
                    .map_err(|e| CliError::input(e.to_string()))?;
            eprintln!(
                "foxglove: serving {} (the rig's true state in 3D)",
                server.url()
            );
            let (tx, rx) = std::sync::mpsc::sync_channel(64);
            cfg.scene = Some(tx);
            let geo =
                crate::record::scene::SceneGeometry::of_setup(&setup, Arc::new(true_model), false);
            let s2 = server.clone();
            let t = std::thread::Builder::new()
                .name("emns-emulator-scene".into())
                .spawn(move || {
                    crate::record::live::serve_scene(&s2, geo, crate::hw::emulator::SCENE_HZ, &rx)
                })
                .map_err(|e| CliError::input(e.to_string()))?;
            Some((server, t))
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let _ = ctrlc::set_handler(move || s2.store(true, Ordering::SeqCst));
    let mut out = std::io::stdout();
    let mut log = |line: &str| {
        let _ = writeln!(out, "{line}");
        let _ = out.flush();
    };
    let result = if a.ros {
        run_ros(&cfg, a.master.as_deref(), &stop, &mut log)
    } else if a.ros2 {
        run_ros2(&cfg, a.domain, &stop, &mut log)
    } else {
        run(&cfg, &stop, &mut log)
            .map(|_| ())
            .map_err(CliError::input)
    };
    drop(cfg);
    if let Some((server, t)) = viewer {
        let frames = t.join().ok().and_then(Result::ok).unwrap_or(0);
        let st = server.stop();
        println!(
            "foxglove: {} — {frames} scene frames, {} messages published, {} dropped",
            server.url(),
            st.published,
            st.dropped
        );
    }
    result
}

#[cfg(feature = "ros")]
fn run_ros(
    cfg: &EmulatorConfig,
    master: Option<&str>,
    stop: &AtomicBool,
    log: &mut dyn FnMut(&str),
) -> Result<(), CliError> {
    let master = match master {
        Some(m) => m.to_string(),
        None => std::env::var("ROS_MASTER_URI").map_err(|_| {
            CliError::input("--ros: pass --master http://HOST:11311 (ROS_MASTER_URI is not set)")
        })?,
    };
    let setup = &cfg.setup;
    let mut io = crate::hw::ros::RosEmulatorIo::connect(setup, |q, b| {
        crate::hw::ros::ros1::Ros1EmulatorSide::join(&master, setup, q, b)
    })
    .map_err(CliError::input)?;
    crate::hw::emulator::run_with(cfg, &mut io, stop, log).map_err(CliError::input)?;
    // let the last messages go out before the node ends
    std::thread::sleep(std::time::Duration::from_millis(100));
    Ok(())
}

#[cfg(not(feature = "ros"))]
fn run_ros(
    _cfg: &EmulatorConfig,
    _master: Option<&str>,
    _stop: &AtomicBool,
    _log: &mut dyn FnMut(&str),
) -> Result<(), CliError> {
    Err(CliError::input(
        "--ros: this emns was built without the `ros` feature — rebuild with default features",
    ))
}

#[cfg(feature = "ros2")]
fn run_ros2(
    cfg: &EmulatorConfig,
    domain: Option<u16>,
    stop: &AtomicBool,
    log: &mut dyn FnMut(&str),
) -> Result<(), CliError> {
    let domain = match domain {
        Some(d) => d,
        None => std::env::var("ROS_DOMAIN_ID")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0),
    };
    let setup = &cfg.setup;
    let mut io = crate::hw::ros::RosEmulatorIo::connect(setup, |q, b| {
        crate::hw::ros::ros2::Ros2EmulatorSide::join(domain, setup, q, b)
    })
    .map_err(CliError::input)?;
    crate::hw::emulator::run_with(cfg, &mut io, stop, log).map_err(CliError::input)?;
    // let the last messages go out before the node ends
    std::thread::sleep(std::time::Duration::from_millis(100));
    Ok(())
}

#[cfg(not(feature = "ros2"))]
fn run_ros2(
    _cfg: &EmulatorConfig,
    _domain: Option<u16>,
    _stop: &AtomicBool,
    _log: &mut dyn FnMut(&str),
) -> Result<(), CliError> {
    Err(CliError::input(
        "--ros2: this emns was built without the `ros2` feature — rebuild with default features",
    ))
}
