//! `emns script FILE`, `emns test [PATH…]`, `emns check FILE`.

use super::CliError;
use crate::script::runner::{check_script, run_script, run_test_file, RunOptions, TestResult};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ScriptArgs {
    /// The experiment script (.rhai).
    file: PathBuf,
    #[command(flatten)]
    run: RunArgs,
}

/// How a script runs: setup, calibrations, clock, backend, recording, safety — the flags
/// `emns script` and `emns repl` share.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Setup (default: the script's `// setup: NAME` line, else octomag-1x3d).
    #[arg(long)]
    pub(super) setup: Option<String>,
    /// Controller calibration (MSRL YAML).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// True calibration of the simulated rig.
    #[arg(long)]
    true_calibration: Option<PathBuf>,
    /// Seed of the simulated rig.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parameter override name=value (repeatable).
    #[arg(long = "set")]
    sets: Vec<String>,
    /// Write every tick as CSV (the `emns simulate` columns).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Real-time clock: the runtime ticks on its own thread at the control rate.
    #[arg(long)]
    pub(super) realtime: bool,
    /// Record the run (MCAP with JSON messages; open in Foxglove, read with Python `mcap`,
    /// or `emns inspect|plot|export|replay`).
    #[arg(long, value_name = "OUT.mcap")]
    pub(super) record: Option<PathBuf>,
    #[command(flatten)]
    pub(super) split: super::record_args::SplitArgs,
    /// Do not echo the run log.
    #[arg(long)]
    pub(super) quiet: bool,
    /// Energise even when the preflight says the configuration cannot work (backends other
    /// than the simulated rig refuse without it; the simulated rig only warns); on a ROS rig,
    /// also start on a board that lacks the ECB services (listed at the end).
    #[arg(long)]
    force: bool,
    /// Model error of the simulated rig: `gain=σ,shift_mm=σ,seed=N` — per-coil gain error
    /// and rigid shift of each coil's sources (per axis), applied to the true calibration.
    #[arg(long, value_name = "gain=0.03,shift_mm=1,seed=N")]
    perturb_true: Option<String>,
    /// The simulated rig reports no measured coil currents: the commands stand in, as on a
    /// ROS board without a measured topic or GetActCurrents (`stats().currents_measured` is
    /// false) — rehearse a script's current checks for such a lab. Simulated rig only.
    #[arg(long)]
    unmeasured_currents: bool,
    #[arg(long, value_name = "SPEC", help = crate::hw::RIG_HELP)]
    rig: Option<String>,
    /// Who confirms releases on hardware: `terminal` (a prompt, Enter confirms) or `auto`
    /// (no prompt: the rig emulator, or a rig whose release is mechanical).
    #[arg(long, default_value = "terminal", value_parser = ["terminal", "auto"])]
    operator: String,
    /// Maximum duration of the run (s): a `wait` that would pass it is a script error.
    #[arg(long, default_value_t = crate::script::session::DEFAULT_MAX_DURATION_S)]
    max_duration: f64,
    /// The live status view in this terminal: agents, coils, loop and script panels; keys
    /// q abort (asks once), space pause schedules, r confirm a release, z zero, Tab agent,
    /// ? help. On the simulated rig the run is paced at --speed × real time.
    #[arg(long)]
    pub(super) tui: bool,
    /// With --tui or --foxglove on the simulated rig (lockstep): pace the run at F × real
    /// time.
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    pub(super) speed: f64,
    #[command(flatten)]
    rt: RtArgs,
}

/// Real-time settings of the runtime thread (with `--realtime` and on hardware).
#[derive(clap::Args, Debug, Clone)]
pub struct RtArgs {
    /// SCHED_FIFO priority of the runtime thread (0: normal scheduling).
    #[arg(long, default_value_t = 80, value_parser = clap::value_parser!(i32).range(0..=99))]
    rt_priority: i32,
    /// Do not lock memory (mlockall).
    #[arg(long)]
    no_mlock: bool,
    /// Pin the runtime thread to this CPU.
    #[arg(long)]
    rt_cpu: Option<usize>,
    /// Spin tail before each deadline (µs): the sleep ends this early and the rest is spun.
    #[arg(long, default_value_t = 300.0)]
    spin_us: f64,
    /// Leave the CPUs' idle states alone (by default the run holds their wake-up latency at
    /// 0 µs through /dev/cpu_dma_latency, as cyclictest does).
    #[arg(long)]
    no_cpu_latency_hold: bool,
    /// Keep the tick on its fixed grid from the start (by default, on hardware, the grid's
    /// phase follows the motion capture's frames: each tick starts 0.4 ms after nearly all its frames have arrived).
    #[arg(long)]
    no_phase_lock: bool,
}

impl RtArgs {
    /// The runtime's settings.
    pub fn config(&self) -> crate::runtime::realtime::RtConfig {
        crate::runtime::realtime::RtConfig {
            fifo_priority: (self.rt_priority > 0).then_some(self.rt_priority),
            lock_memory: !self.no_mlock,
            cpu: self.rt_cpu,
            spin_s: 1e-6 * self.spin_us.clamp(0.0, 5000.0),
            cpu_wakeup_latency_us: (!self.no_cpu_latency_hold).then_some(0),
            phase_lock: !self.no_phase_lock,
        }
    }
}

/// The backend factory for `--rig` (and the setup's `rig`).
/// `lock_memory`: a hardware rig's process memory is locked before the backend's heartbeat
/// starts (see [`crate::runtime::realtime::lock_memory_once`]).
pub fn backend_factory(
    cli: Option<String>,
    force: bool,
    lock_memory: bool,
) -> crate::script::runner::BackendFactory {
    crate::script::runner::BackendFactory(std::sync::Arc::new(move |setup| {
        let spec = crate::hw::RigSpec::choose(cli.as_deref(), setup)?;
        if lock_memory && spec != crate::hw::RigSpec::Sim {
            // a refusal is reported by the loop's own attempt
            let _ = crate::runtime::realtime::lock_memory_once();
        }
        spec.connect(setup, force)
    }))
}

fn parse_sets(sets: &[String]) -> Result<BTreeMap<String, String>, CliError> {
    let mut m = BTreeMap::new();
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| CliError::input(format!("--set {s:?}: write name=value")))?;
        m.insert(k.trim().to_string(), v.trim().to_string());
    }
    Ok(m)
}

/// `--csv`: every tick of the session as the tick CSV.
fn write_csv(
    path: &std::path::Path,
    g: &crate::script::session::Session,
    rows: &[crate::runtime::sample::TickSample],
) -> Result<(), CliError> {
    let field = matches!(
        g.loop_cfg.paradigm,
        crate::runtime::controller::RunParadigm::Field(_)
    );
    let names: Vec<String> = g.setup.agents.iter().map(|a| a.name.clone()).collect();
    let mut csv =
        crate::record::csv::CsvWriter::create(path, &names, g.setup.system.coils.len(), field)
            .map_err(CliError::input)?;
    for r in rows {
        csv.push(r).map_err(CliError::input)?;
    }
    csv.finish().map_err(CliError::input)?;
    Ok(())
}

/// The real-time loop's latency and timing lines of the summary (when measured).
fn print_timing(g: &mut crate::script::session::Session, a: &RunArgs) {
    if let Some((p50, p99)) = g.timing.latency_summary() {
        println!(
            "latency capture → command: p50 {:.2} ms, p99 {:.2} ms{}",
            1e3 * p50,
            1e3 * p99,
            match g.timing.phase_lock {
                Some((true, shift)) => format!(
                    " (tick phase-locked to the frames, grid moved {:+.2} ms)",
                    1e3 * shift
                ),
                Some((false, _)) => " (tick phase lock not settled)".into(),
                None => String::new(),
            }
        );
    }
    if let Some((p50, p99)) = g.timing.frame_age_summary() {
        println!(
            "  of which capture → arrival: p50 {:.2} ms, p99 {:.2} ms",
            1e3 * p50,
            1e3 * p99
        );
    }
    if !g.timing.jitter_s.is_empty() {
        let (mean, p99, max) = g.timing.summary();
        let sim = g.rt.backend().simulated();
        let period = if a.tui && !a.realtime && sim {
            g.rt.period_s() / a.speed // paced by the view
        } else {
            g.rt.period_s()
        };
        println!(
            "real time: {} ticks, period mean {:.3} ms (nominal {:.3} ms), \
             jitter p99 {:.1} µs ({:.1} % of the period), max {:.1} µs, overruns {}",
            g.timing.ticks,
            1e3 * mean,
            1e3 * period,
            1e6 * p99,
            100.0 * p99 / period,
            1e6 * max,
            g.timing.overruns
        );
    }
}

/// The run options `emns script`'s flags ask for (the interrupt flags the caller watches;
/// Python's `emns.run_script` builds its options here too).
pub fn options(
    a: &ScriptArgs,
    interrupt: Option<(
        std::sync::Arc<std::sync::atomic::AtomicBool>,
        std::sync::Arc<std::sync::atomic::AtomicBool>,
    )>,
) -> Result<RunOptions, CliError> {
    run_options(&a.run, Some(&a.file), interrupt)
}

/// The run options the shared run flags ask for, for the script `file` (`None`: a console).
pub fn run_options(
    a: &RunArgs,
    file: Option<&std::path::Path>,
    interrupt: Option<(
        std::sync::Arc<std::sync::atomic::AtomicBool>,
        std::sync::Arc<std::sync::atomic::AtomicBool>,
    )>,
) -> Result<RunOptions, CliError> {
    if let (true, Some(r)) = (a.unmeasured_currents, a.rig.as_deref()) {
        if r != "sim" {
            return Err(CliError::input(format!(
                "--unmeasured-currents: the simulated rig's option, not --rig {r}'s (a board measures its currents or not by itself) — leave it out"
            )));
        }
    }
    if !(a.max_duration.is_finite() && a.max_duration > 0.0) {
        return Err(CliError::input(format!(
            "--max-duration {}: a positive number of seconds",
            a.max_duration
        )));
    }
    Ok(RunOptions {
        filter: None,
        force: a.force,
        unmeasured_currents: a.unmeasured_currents,
        true_perturbation: a
            .perturb_true
            .as_deref()
            .map(crate::magnetics::perturb::Perturbation::parse)
            .transpose()
            .map_err(|e| CliError::input(format!("--perturb-true: {e}")))?,
        setup: a.setup.clone(),
        calibration: a.calibration.clone(),
        true_calibration: a.true_calibration.clone(),
        seed: a.seed,
        sets: parse_sets(&a.sets)?,
        keep_rows: a.csv.is_some(),
        echo: !a.quiet && !a.tui,
        realtime: a.realtime,
        interrupt,
        cancel: None,
        record: a.record.clone(),
        record_split: a.split.split(a.record.is_some())?,
        record_encoding: a.split.encoding(a.record.is_some())?,
        scene_hz: a.split.scene_hz()?,
        foxglove: None,
        script_path: file.map(std::path::Path::to_path_buf),
        backend: Some(backend_factory(a.rig.clone(), a.force, !a.rt.no_mlock)),
        auto_release: a.operator == "auto",
        rt: Some(a.rt.config()),
        max_duration_s: Some(a.max_duration),
        trace_peaks: false,
        telemetry: None,
        pace_speed: None,
    })
}

pub fn run(args: ScriptArgs) -> Result<(), CliError> {
    let a = &args.run;
    let file = &args.file;
    super::tui_run::check_args(a.tui, a.speed)?;
    let interrupt = super::interrupt::install_ctrl_c();
    let view = if a.tui {
        let clock = if a.realtime {
            "real time".to_string()
        } else {
            format!("lockstep, paced ×{}", a.speed)
        };
        Some(super::tui_run::start(
            file,
            clock,
            a.record.as_deref(),
            &interrupt,
            None,
        )?)
    } else {
        None
    };
    let flags = (interrupt.0.clone(), interrupt.1.clone());
    let mut opts = options(&args, Some(interrupt))?;
    if let Some(v) = &view {
        opts.telemetry = Some(v.board.clone());
        opts.pace_speed = Some(a.speed);
    }
    // --foxglove-control: the services act on the view's board (or one of their own) and
    // the Ctrl-C flags, as the view's keys do
    let control = a.split.foxglove_control.then(|| {
        let board = opts
            .telemetry
            .clone()
            .unwrap_or_else(|| std::sync::Arc::new(crate::runtime::telemetry::Telemetry::new()));
        opts.telemetry = Some(board.clone());
        crate::record::live_control::RunControls {
            telemetry: board,
            abort: flags.0,
            hard: flags.1,
        }
    });
    // --foxglove: the server starts before the run opens; a simulated run is paced at real
    // time (×--speed) so the clients see it as it happens
    let name = file.file_name().map_or_else(
        || "script".to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    opts.foxglove = a.split.start_foxglove(&name, control)?;
    if opts.foxglove.is_some() && opts.pace_speed.is_none() {
        opts.pace_speed = Some(a.speed);
    }
    let out = run_script(file, &opts);
    super::record_args::stop_foxglove(opts.foxglove.take());
    // the view leaves first: the summary goes to the normal screen
    let view_error = view.map(|v| v.finish()).and_then(Result::err);
    let out = out.map_err(CliError::input)?;
    if let Some(e) = view_error {
        eprintln!("warning: {e}");
    }
    summarize(out, &file.display().to_string(), a)
}

/// Print a finished run's summary (what scrolled by under a view, expectations, safety,
/// parameters, link, timing, recording, coils at zero) and turn its outcome into the exit.
pub fn summarize(
    out: crate::script::runner::RunOutcome,
    name: &str,
    a: &RunArgs,
) -> Result<(), CliError> {
    if a.tui {
        // what scrolled by in the view: the end of the run log
        let ledger = out.session.ledger();
        let skip = ledger.log.len().saturating_sub(12);
        for l in &ledger.log[skip..] {
            println!("{l}");
        }
    }
    let ledger = out.session.ledger();
    let failed = out
        .session
        .local(|g| -> Result<usize, CliError> {
            if let (Some(path), Some(rows)) = (&a.csv, &g.rows) {
                write_csv(path, g, rows)?;
            }
            let passed = ledger.passed();
            let failed = ledger.expects.len() - passed;
            println!(
                "--- {} · t = {:.2} s · expectations: {passed} passed, {failed} failed",
                name,
                g.rt.time_s()
            );
            for e in ledger.failures() {
                println!("FAILED {}: {}", e.at, e.message);
            }
            for line in crate::runtime::safety::describe_run(&g.rt.safety().events, |k| {
                g.setup.agent_name(k)
            }) {
                println!("safety: {line}");
            }
            if !ledger.params.is_empty() {
                println!(
                    "parameters: {}",
                    ledger
                        .params
                        .iter()
                        .map(|(k, v)| format!("{k}={v}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            if let Some(r) = g.rt.backend().link_report() {
                println!("{r}");
            }
            print_timing(g, a);
            match &out.recording {
                // live only (--foxglove without --record): no file
                Some(Ok(r)) if r.parts.is_empty() => {}
                Some(Ok(r)) => println!("{}", super::record_args::report(r)),
                Some(Err(e)) => println!("recording FAILED: {e}"),
                None => {}
            }
            let last_zero = g.rt.last_command().iter().all(|&i| i == 0.0);
            println!("coils at zero: {}", if last_zero { "yes" } else { "NO" });
            Ok(failed)
        })
        .map_err(CliError::input)??;
    match (out.exit_code, out.error) {
        (0, _) => Ok(()),
        (code, Some(msg)) => Err(CliError { message: msg, code }),
        (code, None) => Err(CliError {
            message: format!("{failed} expectation(s) failed", failed = failed),
            code,
        }),
    }
}

#[derive(clap::Args, Debug)]
pub struct TestArgs {
    /// Test files or folders (default: tests/scripts/).
    paths: Vec<PathBuf>,
    /// Run only the tests whose `file::fn` name contains PATTERN.
    #[arg(long, value_name = "PATTERN")]
    filter: Option<String>,
    /// Also write the results as JUnit XML (what CI systems display).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Run this many test files at once (default: 1; 0 = one per core).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

/// Collect `*.rhai` files.
pub fn test_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let roots = if paths.is_empty() {
        vec![PathBuf::from("tests/scripts")]
    } else {
        paths.to_vec()
    };
    let mut files = Vec::new();
    for r in roots {
        if r.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(&r)
                .map_err(|e| CliError::input(format!("{}: {e}", r.display())))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
                .collect();
            v.sort();
            files.extend(v);
        } else if r.is_file() {
            files.push(r);
        } else {
            return Err(CliError::input(format!(
                "{}: no such test file or folder",
                r.display()
            )));
        }
    }
    Ok(files)
}

pub fn run_tests(a: TestArgs) -> Result<(), CliError> {
    let files = test_files(&a.paths)?;
    // scripted tests write their warm starts and gravity offsets to a scratch folder, never
    // into the user's stores (unless --state-dir or EMNS_STATE_DIR names one)
    if std::env::var_os("EMNS_STATE_DIR").is_none() {
        std::env::set_var(
            "EMNS_STATE_DIR",
            std::env::temp_dir().join(format!("emns-test-state-{}", std::process::id())),
        );
    }
    // fixture stores (tests/scripts/state/ beside the test files) are copied into the
    // scratch folder, so no test file depends on another file having run first
    {
        let state = crate::config::paths::state_dir().dir;
        let mut dirs: Vec<PathBuf> = files
            .iter()
            .filter_map(|f| f.parent().map(|p| p.join("state")))
            .filter(|d| d.is_dir())
            .collect();
        dirs.dedup();
        for d in dirs {
            let _ = std::fs::create_dir_all(&state);
            for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "toml") {
                    if let Some(name) = p.file_name() {
                        std::fs::copy(&p, state.join(name)).map_err(|err| {
                            CliError::input(format!(
                                "{}: cannot copy the fixture store: {err}",
                                p.display()
                            ))
                        })?;
                    }
                }
            }
        }
    }
    let opts = RunOptions {
        seed: 1,
        filter: a.filter.clone(),
        ..RunOptions::default()
    };
    let jobs = if a.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        a.jobs
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::input(format!("--jobs {jobs}: {e}")))?;
    // every file in a fresh rig per test; files in parallel, reported in order
    let results: Vec<(PathBuf, Result<Vec<TestResult>, String>)> = pool.install(|| {
        use rayon::prelude::*;
        files
            .par_iter()
            .map(|f| (f.clone(), run_test_file(f, &opts)))
            .collect()
    });
    let (mut pass, mut fail, mut skip) = (0, 0, Vec::new());
    for (f, r) in &results {
        match r {
            Ok(tests) => {
                for r in tests {
                    if let Some(why) = &r.skipped {
                        skip.push(format!("{} ({why})", r.name));
                        println!("skip   {} — {why}", r.name);
                    } else if r.passed {
                        pass += 1;
                        println!("ok     {} ({:.2} s)", r.name, r.wall_s);
                    } else {
                        fail += 1;
                        println!("FAILED {} ({:.2} s)\n{}", r.name, r.wall_s, r.detail);
                    }
                }
            }
            Err(e) => {
                fail += 1;
                println!("FAILED {}\n{e}", f.display());
            }
        }
    }
    if let Some(path) = &a.junit {
        std::fs::write(path, crate::script::junit::junit_xml(&results)).map_err(|e| {
            CliError::input(format!(
                "{}: cannot write the JUnit file: {e}",
                path.display()
            ))
        })?;
    }
    if !skip.is_empty() {
        println!("skipped (not counted as passed): {}", skip.join("; "));
    }
    println!("{pass} passed, {fail} failed, {} skipped", skip.len());
    if fail > 0 {
        return Err(CliError {
            message: format!("{fail} scripted test(s) failed"),
            code: 1,
        });
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The script.
    file: PathBuf,
    /// Also run the whole script in lockstep on the simulated rig of its setup and print
    /// the predicted envelope (per coil max/p98 of the commanded and the actual current,
    /// peak I²t, saturation, safety events and trips); exit 1 when a limit would be reached.
    #[arg(long)]
    preflight: bool,
    /// Setup (default: the script's `// setup: NAME` line).
    #[arg(long)]
    setup: Option<String>,
    /// The calibration the run would use (default: the setup's system).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// `--set name=value` parameters, as for `emns script`.
    #[arg(long = "set")]
    sets: Vec<String>,
    /// Seed of the simulated rig.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `json`: the diagnostics as one JSON array on stdout (file, line, column, severity,
    /// message, suggestion) for editors and CI annotations; exit 2 when there is an error.
    #[arg(long, value_enum, default_value = "text", conflicts_with = "preflight")]
    format: CheckFormat,
}

/// How `emns check` prints its findings.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum CheckFormat {
    /// `file:line: message — fix`, and `FILE: ok`.
    Text,
    /// A JSON array of diagnostics.
    Json,
}

pub fn run_check(a: CheckArgs) -> Result<(), CliError> {
    if a.format == CheckFormat::Json {
        let report = crate::script::runner::check_report(&a.file);
        let json = serde_json::to_string_pretty(&report.findings)
            .map_err(|e| CliError::input(format!("diagnostics as JSON: {e}")))?;
        println!("{json}");
        let errors = report
            .findings
            .iter()
            .filter(|f| f.severity == crate::script::check::Severity::Error)
            .count();
        if errors > 0 {
            return Err(CliError {
                message: format!("{}: {errors} error(s)", a.file.display()),
                code: 2,
            });
        }
        return Ok(());
    }
    check_script(&a.file).map_err(CliError::input)?;
    println!("{}: ok", a.file.display());
    if !a.preflight {
        return Ok(());
    }
    let opts = RunOptions {
        setup: a.setup.clone(),
        calibration: a.calibration.clone(),
        seed: a.seed,
        sets: parse_sets(&a.sets)?,
        keep_rows: true,
        interrupt: Some(super::interrupt::install_ctrl_c()),
        script_path: Some(a.file.clone()),
        ..RunOptions::default()
    };
    let out = run_script(&a.file, &opts).map_err(CliError::input)?;
    let (env, head) = out
        .session
        .local(|g| {
            (
                crate::script::envelope::Envelope::from_session(g),
                format!(
                    "{} on {} ({}), simulated rig in lockstep, seed {}",
                    a.file.display(),
                    g.setup.name,
                    g.setup.system.field_description(),
                    a.seed
                ),
            )
        })
        .map_err(CliError::input)?;
    println!("{head}");
    print!("{}", env.report());
    if out.exit_code == 2 {
        return Err(CliError {
            message: out.error.unwrap_or_else(|| "script error".into()),
            code: 2,
        });
    }
    if env.limit_reached() || out.exit_code != 0 {
        return Err(CliError {
            message: match out.error {
                Some(e) => e,
                None if out.exit_code != 0 => "an expectation of the script failed".into(),
                None => "a limit would be reached".into(),
            },
            code: 1,
        });
    }
    Ok(())
}
