//! Command-line interface: clap arguments → validated inputs → library calls → output.
//! The only place that formats errors for people; every error is one line naming the file
//! or flag, the problem and the fix. Exit code 2 for usage and input errors.

mod allocate;
mod bench;
mod bench_links;
mod doc;
mod emulator;
mod export_channels;
mod field;
mod figure;
mod interrupt;
mod log;
pub mod lqr;
mod parse;
pub mod record_args;
mod repl;
mod reproduce;
pub mod script;
pub mod simulate;
mod slurm_job;
pub mod sweep;
mod sweep_plot;
mod tui_run;
mod view;
pub mod window;
pub mod workspace;

use clap::{Parser, Subcommand};

/// `emns --version` in full: the build's commit and dirty flag (captured by build.rs).
const LONG_VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    "\ncommit ",
    env!("EMNS_BUILD_COMMIT"),
    env!("EMNS_BUILD_DIRTY"),
    "\nsearch folders and stores: emns paths"
);

/// An error for the user: message and exit code.
#[derive(Debug)]
pub struct CliError {
    /// One line: what, where, and the fix.
    pub message: String,
    /// Process exit code (2: usage or input error, 1: runtime failure).
    pub code: i32,
}

impl CliError {
    /// A usage or input error (exit code 2).
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 2,
        }
    }
}

impl From<crate::magnetics::CalibrationError> for CliError {
    fn from(e: crate::magnetics::CalibrationError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<crate::figure::FigureError> for CliError {
    fn from(e: crate::figure::FigureError) -> Self {
        CliError::input(e.0)
    }
}

impl From<crate::allocation::AllocationError> for CliError {
    fn from(e: crate::allocation::AllocationError) -> Self {
        CliError::input(e.to_string())
    }
}

#[derive(Parser, Debug)]
#[command(
    name = "emns",
    version,
    long_version = LONG_VERSION,
    about = "Script and run experiments for electromagnetic navigation systems (OctoMag, Navion)"
)]
struct Cli {
    /// Calibrations folder (systems/, agents/, setups/, msrl/) searched before the checkout's
    /// and the bundled ones (also `EMNS_CALIBRATIONS`; `emns paths` prints the order).
    #[arg(
        long,
        global = true,
        value_name = "DIR",
        help_heading = "Where files are found"
    )]
    calibrations: Option<std::path::PathBuf>,
    /// Experiment-library folder searched for `emns/<name>` imports before the checkout's
    /// `stdlib/` and the bundled one (also `EMNS_STDLIB`).
    #[arg(
        long,
        global = true,
        value_name = "DIR",
        help_heading = "Where files are found"
    )]
    stdlib: Option<std::path::PathBuf>,
    /// Folder of the stores (warm starts, gravity offsets); default `EMNS_STATE_DIR`, else the
    /// user's data folder (`~/.local/share/emns/state` on Linux).
    #[arg(
        long,
        global = true,
        value_name = "DIR",
        help_heading = "Where files are found"
    )]
    state_dir: Option<std::path::PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Field and gradient of a calibration: the actuation matrix A(p) at points, or b and g at given currents.
    Field(field::FieldArgs),
    /// Currents for torque or field tasks at given poses, per allocation strategy.
    Allocate(allocate::AllocateArgs),
    /// Feasibility-margin maps (paper's workspace figures) along a line or over a grid.
    Workspace(workspace::WorkspaceCmd),
    /// Run an experiment script on the simulated rig (lockstep) or on hardware (`--rig udp:…`).
    Script(script::ScriptArgs),
    /// Run the scripted tests (every `fn test_*()` in tests/scripts/*.rhai).
    Test(script::TestArgs),
    /// Compile and validate a script without running it.
    Check(script::CheckArgs),
    /// An interactive console on a live rig: the script language line by line (history, completion, :help, :save).
    Repl(repl::ReplArgs),
    /// The script API reference (docs/script-api.md) and editor definitions (.d.rhai), generated from the engine.
    Doc(doc::DocArgs),
    /// Linear plane models and LQR(I) gains of an agent.
    Lqr(lqr::LqrArgs),
    /// Closed loop on the simulated rig (no script): CSV of every tick and a summary.
    Simulate(simulate::SimulateArgs),
    /// Micro-benchmarks of the numerical core.
    Bench(bench::BenchArgs),
    /// Summarise a recording: channels, counts, metadata, safety events, per-agent statistics.
    Inspect(log::InspectArgs),
    /// Render a recording as a PNG figure (presets or chosen channel fields).
    Plot(figure::PlotArgs),
    /// Write a recording's ticks as CSV (the `emns simulate --csv` columns).
    Export(log::ExportArgs),
    /// Recompute a recording's allocation offline with other strategies and compare norms.
    Replay(log::ReplayArgs),
    /// Copy every readable message of a truncated recording into a well-formed file.
    Recover(log::RecoverArgs),
    /// Play a recording back in the live status view (space play/pause, ←/→ seek, +/- speed); `--print`/`--png` snapshot one time.
    View(view::ViewArgs),
    /// The simulated rig behind the UDP protocol, in real time (rehearse a lab session; every hardware test runs on it).
    RigEmulator(emulator::EmulatorArgs),
    /// Reproduce the paper's headline results: REPORT.md (paper | emns | within tolerance) and figures.
    Reproduce(reproduce::ReproduceArgs),
    /// Studies of many runs (PLAN.toml): on all cores, in shards, as Slurm job arrays; a Parquet/CSV table.
    Sweep(sweep::SweepArgs),
    /// Where this emns finds calibrations, the stdlib, experiments and the stores (flag > environment > checkout > bundled), and its build provenance.
    Paths,
}

/// Run the command line; returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match dispatch(cli) {
        Ok(()) => 0,
        Err(e) => {
            let m = e.message.strip_prefix("error: ").unwrap_or(&e.message);
            eprintln!("error: {m}");
            e.code
        }
    }
}

/// Run one command line in this process (`args[0]` is the program name) and return its
/// error instead of printing it: the fuzz targets drive the commands through this, exactly
/// as a user's arguments would.
pub fn run_args<I, T>(args: I) -> Result<(), CliError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::try_parse_from(args).map_err(|e| CliError::input(e.to_string()))?;
    dispatch(cli)
}

fn dispatch(cli: Cli) -> Result<(), CliError> {
    crate::config::paths::set_flags(cli.calibrations, cli.stdlib, cli.state_dir);
    match cli.command {
        Command::Field(a) => field::run(a),
        Command::Allocate(a) => allocate::run(a),
        Command::Workspace(a) => workspace::run(a),
        Command::Script(a) => script::run(a),
        Command::Test(a) => script::run_tests(a),
        Command::Check(a) => script::run_check(a),
        Command::Doc(a) => doc::run(a),
        Command::Repl(a) => repl::run(a),
        Command::Lqr(a) => lqr::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Inspect(a) => log::inspect(a),
        Command::Plot(a) => figure::run(a),
        Command::Export(a) => log::export(a),
        Command::Replay(a) => log::replay_cmd(a),
        Command::Recover(a) => log::recover(a),
        Command::View(a) => view::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::RigEmulator(a) => emulator::run_cmd(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Paths => {
            print!("{}", crate::config::paths::report());
            Ok(())
        }
    }
}
