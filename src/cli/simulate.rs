//! `emns simulate`: the closed loop on the simulated rig without scripting; CSV of every
//! tick (contract columns) and a summary. This module turns the flags into the run's plan
//! ([`plan`]) and outputs and prints; the run is [`crate::study::simulate`]'s.

use super::parse::floats;
use super::CliError;
use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::SaturationPolicy;
use crate::config::setup::find_setup;
use crate::config::setup::Setup;
use crate::runtime::controller::{LoopConfig, RunParadigm};
use crate::runtime::plan::RunPlan;
use crate::runtime::sample::TickSample;
use crate::sim::rig::{PivotMove, Push, SimOptions};
use crate::study::simrun::SimRun;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Setup name (calibrations/setups/NAME.toml) or path.
    #[arg(long)]
    setup: String,
    /// Controller's calibration (MSRL YAML); default: the system's field model.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// The rig's true calibration; default: the controller's.
    #[arg(long)]
    true_calibration: Option<PathBuf>,
    /// torque or field.
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: String,
    /// Field magnitude for field alignment (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Allocation strategy (default: one_step for torque, field_alignment for field).
    #[arg(long)]
    allocation: Option<String>,
    /// Saturation policy.
    #[arg(long, default_value = "report")]
    saturation: String,
    /// Simulated duration (s).
    #[arg(long)]
    duration: f64,
    /// Seed of all randomness.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Release time of every agent (s), or a comma list per agent.
    #[arg(long, default_value = "0.5")]
    release_at: String,
    /// Integrator on from release until this time (s), then held (default: on from
    /// release for the whole run — the paper's LQR with integral action).
    #[arg(long, conflicts_with = "no_integrator")]
    integrator_until: Option<f64>,
    /// Run plain LQR: integrators off for the whole run.
    #[arg(long)]
    no_integrator: bool,
    /// Motion-capture frame tilt a,b (degrees, about y and x).
    #[arg(long, allow_hyphen_values = true)]
    tilt_deg: Option<String>,
    /// Gravity-offset correction a,b (degrees) applied to every agent.
    #[arg(long, allow_hyphen_values = true)]
    offset_deg: Option<String>,
    /// Angle noise σ (rad).
    #[arg(long, default_value_t = 1e-4)]
    noise_rad: f64,
    /// Motion-capture latency (s).
    #[arg(long, default_value_t = 0.005)]
    latency_s: f64,
    /// Torque push agent:t:τx,τy:dur (N·m, body frame); repeatable.
    #[arg(long, allow_hyphen_values = true)]
    push: Vec<String>,
    /// Move a pivot agent:x,y,z:speed (m, m/s), starting at release + 2 s; repeatable.
    #[arg(long, allow_hyphen_values = true)]
    move_pivot: Vec<String>,
    /// Judge the summary from this time on (s); default release + 4.5 s.
    #[arg(long)]
    judge_from: Option<f64>,
    /// Extra command delay of the drivers, in control periods.
    #[arg(long, default_value_t = 0)]
    driver_delay_periods: usize,
    /// Leave out the dipole–dipole interaction between the agents' magnets.
    #[arg(long)]
    no_interaction: bool,
    /// Write every tick as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Record the run (MCAP; see `emns inspect`).
    #[arg(long, value_name = "OUT.mcap")]
    record: Option<PathBuf>,
    #[command(flatten)]
    split: super::record_args::SplitArgs,
    /// The live status view in this terminal, the run paced at --speed × real time (keys as
    /// for `emns script --tui`: q abort, z zero, Tab agent, ? help).
    #[arg(long)]
    tui: bool,
    /// With --tui or --foxglove: pace the run at F × real time.
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    speed: f64,
}

fn agent_index(setup: &Setup, name: &str) -> Result<usize, CliError> {
    setup
        .agents
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| {
            CliError::input(format!(
                "unknown agent `{name}` — setup {} has: {}",
                setup.name,
                setup
                    .agents
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

/// The run `emns simulate` asks for, built and checked before anything runs: the setup,
/// the controller's and the rig's models, the loop configuration, the rig's options, the
/// duration and the judging window (`study::simrun::SimRun`, the plan sweeps and
/// `emns reproduce` run too).
pub fn plan(a: &SimulateArgs) -> Result<SimRun, CliError> {
    let setup = find_setup(&a.setup)?;
    let mut plan = RunPlan::load(
        setup,
        a.calibration.as_deref(),
        a.true_calibration.as_deref(),
        None,
    )
    .map_err(CliError::input)?;
    let setup = &plan.setup;
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 3600.0) {
        return Err(CliError::input(format!(
            "--duration {}: give 0 < S ≤ 3600 seconds",
            a.duration
        )));
    }
    let paradigm = match a.paradigm.as_str() {
        "torque" => RunParadigm::Torque,
        _ => {
            if !(a.field_t.is_finite() && a.field_t > 0.0) {
                return Err(CliError::input(
                    "--field-t: a positive field magnitude in T",
                ));
            }
            RunParadigm::Field(a.field_t)
        }
    };
    let saturation = SaturationPolicy::from_name(&a.saturation).ok_or_else(|| {
        CliError::input(format!(
            "--saturation {}: use one of {}",
            a.saturation,
            POLICY_NAMES.join(", ")
        ))
    })?;
    let n_agents = setup.agents.len();
    let rel = super::parse::float_list(&a.release_at, "--release-at")?;
    let release: Vec<f64> = match rel.len() {
        1 => vec![rel[0]; n_agents],
        n if n == n_agents => rel,
        n => {
            return Err(CliError::input(format!(
                "--release-at: {n} values for {n_agents} agents"
            )))
        }
    };
    let deg2 = |s: &Option<String>, flag: &str| -> Result<[f64; 2], CliError> {
        Ok(match s {
            Some(t) => {
                let v = floats(t, 2, flag)?;
                [v[0].to_radians(), v[1].to_radians()]
            }
            None => [0.0, 0.0],
        })
    };
    let tilt = deg2(&a.tilt_deg, "--tilt-deg")?;
    let offset = deg2(&a.offset_deg, "--offset-deg")?;
    let mut pushes = Vec::new();
    for p in &a.push {
        let parts: Vec<&str> = p.split(':').collect();
        if parts.len() != 4 {
            return Err(CliError::input(format!(
                "--push {p:?}: expected agent:t:τx,τy:dur"
            )));
        }
        let t = floats(parts[1], 1, "--push t")?[0];
        let tau = floats(parts[2], 2, "--push τx,τy")?;
        let dur = floats(parts[3], 1, "--push dur")?[0];
        pushes.push(Push {
            agent: agent_index(setup, parts[0])?,
            t_s: t,
            torque_body_nm: [tau[0], tau[1]],
            duration_s: dur,
        });
    }
    let mut moves = Vec::new();
    for m in &a.move_pivot {
        let parts: Vec<&str> = m.split(':').collect();
        if parts.len() != 3 {
            return Err(CliError::input(format!(
                "--move-pivot {m:?}: expected agent:x,y,z:speed"
            )));
        }
        let k = agent_index(setup, parts[0])?;
        let target = floats(parts[1], 3, "--move-pivot x,y,z")?;
        let speed = floats(parts[2], 1, "--move-pivot speed")?[0];
        if speed <= 0.0 {
            return Err(CliError::input(
                "--move-pivot: speed must be positive (m/s)",
            ));
        }
        moves.push(PivotMove {
            agent: k,
            target_m: [target[0], target[1], target[2]],
            speed_m_s: speed,
            start_s: release[k] + 2.0,
        });
    }
    plan.sim = SimOptions {
        seed: a.seed,
        mocap_latency_s: a.latency_s,
        noise_rad: a.noise_rad,
        tilt_rad: tilt,
        release_at_s: release.clone(),
        pushes,
        moves,
        dipole_interaction: !a.no_interaction,
        driver_delay_periods: a.driver_delay_periods,
        ..SimOptions::default()
    };
    // the paradigm's defaults (strategy, weights, raw velocities), then the flags
    let mut cfg = LoopConfig::new(paradigm, n_agents);
    if let Some(strategy) = &a.allocation {
        cfg.allocation = strategy.clone();
    }
    cfg.saturation = saturation;
    cfg.integrator_until_s = if a.no_integrator {
        None
    } else {
        Some(a.integrator_until.unwrap_or(f64::INFINITY))
    };
    cfg.gravity_offset_rad = vec![offset; n_agents];
    let judge_from_s = a
        .judge_from
        .unwrap_or(release.iter().cloned().fold(0.0, f64::max) + 4.5);
    plan.cfg = cfg;
    Ok(SimRun {
        plan,
        duration_s: a.duration,
        judge_from_s,
    })
}

pub use crate::study::simulate::{SimulateHooks, Simulated};

/// The command's hooks: the preflight printed before the run.
struct PrintHooks;

impl SimulateHooks for PrintHooks {
    fn preflight(&mut self, lines: &[String], verdict: Option<&str>) {
        for l in lines {
            println!("{l}");
        }
        if let Some(v) = verdict {
            println!("warning: {v}");
        }
    }
}

/// A caller's hooks with the interrupt flags of the process's Ctrl-C handler and of the live
/// view (q, Ctrl-C, SIGTERM, SIGHUP: ramp down; z or a second Ctrl-C: zero at once).
struct WithFlags<'h> {
    inner: &'h mut dyn SimulateHooks,
    flags: (Arc<AtomicBool>, Arc<AtomicBool>),
}

impl SimulateHooks for WithFlags<'_> {
    fn preflight(&mut self, lines: &[String], verdict: Option<&str>) {
        self.inner.preflight(lines, verdict);
    }
    fn started(&mut self, agents: &[String], n_coils: usize, field_paradigm: bool) {
        self.inner.started(agents, n_coils, field_paradigm);
    }
    fn tick(&mut self, sample: &TickSample) {
        self.inner.tick(sample);
    }
    fn interrupt(&mut self) -> Option<bool> {
        let asked = self.inner.interrupt();
        if asked == Some(true) || self.flags.1.load(Ordering::SeqCst) {
            Some(true)
        } else if asked.is_some() || self.flags.0.load(Ordering::SeqCst) {
            Some(false)
        } else {
            None
        }
    }
}

/// `emns simulate`: the run, then its recording's report, the summary and the safety
/// events; exit 1 when it stopped early.
pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let flags = super::interrupt::install_ctrl_c();
    let done = execute_with(&a, &mut PrintHooks, flags)?;
    // (a live-only run, --foxglove without --record, wrote no file)
    if let Some(r) = done.recording.as_ref().filter(|r| !r.parts.is_empty()) {
        println!("{}", super::record_args::report(r));
    }
    print!("{}", done.summary);
    for line in &done.safety {
        println!("safety: {line}");
    }
    match done.error {
        None => Ok(()),
        Some(message) => Err(CliError { message, code: 1 }),
    }
}

/// Run the simulation the flags ask for ([`crate::study::simulate`]), `hooks` told of the
/// preflight and of every tick and asked about interrupts; no signal handler is installed
/// (an embedding interpreter keeps its own). Every path out ends with the coils at zero
/// and the recording finalized.
pub fn execute(a: &SimulateArgs, hooks: &mut dyn SimulateHooks) -> Result<Simulated, CliError> {
    execute_with(a, hooks, Default::default())
}

fn execute_with(
    a: &SimulateArgs,
    hooks: &mut dyn SimulateHooks,
    flags: (Arc<AtomicBool>, Arc<AtomicBool>),
) -> Result<Simulated, CliError> {
    use crate::study::simulate::{Outputs, Paced, RecordTo};
    super::tui_run::check_args(a.tui, a.speed)?;
    let split = a.split.split(a.record.is_some())?;
    let encoding = a.split.encoding(a.record.is_some())?;
    let plan = plan(a)?;
    let scene_hz = a
        .split
        .scene_hz()?
        .unwrap_or(crate::record::scene::DEFAULT_SCENE_HZ);
    // --foxglove: the server starts before the run; the run is paced at --speed × real time
    if a.split.foxglove_control {
        return Err(CliError::input(
            "--foxglove-control is for `emns script` (a simulate run has no operator actions to offer)",
        ));
    }
    let live = a
        .split
        .start_foxglove(&format!("simulate {}", plan.plan.setup.name), None)?;
    let out = Outputs {
        csv: a.csv.as_deref(),
        record: (a.record.is_some() || live.is_some()).then(|| RecordTo {
            path: a.record.as_deref(),
            split,
            encoding,
            calibration: a.calibration.as_deref(),
            true_calibration: a.true_calibration.as_deref(),
            seed: a.seed,
            scene_hz,
            live: live.clone(),
        }),
    };
    let mut hooks = WithFlags {
        inner: hooks,
        flags: flags.clone(),
    };
    let ready =
        crate::study::simulate::prepare(&plan, &out, &mut hooks).map_err(CliError::input)?;
    // --tui: the view beside the run, the ticks paced at --speed × real time; q and z
    // take the Ctrl-C paths (flags checked between ticks)
    if !a.tui {
        let paced = live.as_ref().map(|_| Paced {
            board: Arc::new(crate::runtime::telemetry::Telemetry::new()),
            speed: a.speed,
        });
        let done = ready.run(paced);
        super::record_args::stop_foxglove(live);
        return done.map_err(CliError::input);
    }
    let view = super::tui_run::start(
        std::path::Path::new("simulate"),
        format!("lockstep, paced ×{}", a.speed),
        a.record.as_deref(),
        &flags,
        None,
    )?;
    let done = ready.run(Some(Paced {
        board: view.board.clone(),
        speed: a.speed,
    }));
    super::record_args::stop_foxglove(live);
    if let Err(e) = view.finish() {
        eprintln!("warning: {e}");
    }
    done.map_err(CliError::input)
}
