//! `emns sweep`: studies of many deterministic runs (a plan, [`crate::study::plan`]).
//!
//! - `run PLAN --out DIR [--jobs N] [--shard i/N]`: the plan's runs (or a shard's) on all
//!   cores; each finished run is a file in `DIR/runs/`, so a sweep resumes where it stopped
//!   (runs already there are skipped) and Ctrl-C stops it with everything done kept. Under
//!   a Slurm job array the shard comes from `SLURM_ARRAY_TASK_*`. A whole (unsharded) sweep
//!   ends with `DIR/results.parquet` and `DIR/results.csv`.
//! - `merge DIR… --out OUT`: the runs of several folders (shards of one plan) as one table.
//! - `slurm PLAN --out DIR`: a job-array `sbatch` script, a merge job that depends on it
//!   (`afterok`), and `submit.sh` that submits both.
//! - `show PLAN` (axes, levels, runs) and `heatmap DIR` ([`super::sweep_plot`]).
//!
//! A folder belongs to one plan: `DIR/sweep.json` holds the plan's fingerprint and a
//! folder of another plan is refused rather than mixed.

use super::CliError;
use crate::study::plan::{Plan, Shard};
use crate::study::sweep::{self, RunRow};
use crate::study::table;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: SweepCommand,
}

#[derive(clap::Subcommand, Debug)]
enum SweepCommand {
    /// Run a plan's runs (all, or one shard) into a folder; resumable.
    Run(RunArgs),
    /// Merge the runs of shard folders into one table (results.parquet, results.csv).
    Merge(MergeArgs),
    /// Write a Slurm job array for a plan (and a merge job that runs after it).
    Slurm(SlurmArgs),
    /// Show a plan: its axes, levels and number of runs, and the keys an axis may vary.
    Show(ShowArgs),
    /// A PNG heatmap of a study over two axes (share upright, or the mean of a column).
    Heatmap(super::sweep_plot::HeatmapArgs),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// The plan (PLAN.toml; see `emns sweep show` and the README).
    plan: PathBuf,
    /// The results folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Parallel runs (default: every core).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Only the runs of shard i of N (run k belongs to shard k mod N); default from
    /// SLURM_ARRAY_TASK_ID/MIN/COUNT when under a Slurm job array.
    #[arg(long, value_name = "i/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// Folders written by `emns sweep run` for the same plan.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where the merged table goes (may be one of the folders).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    /// The plan.
    plan: PathBuf,
    /// The results folder (on a file system every node sees).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    job: super::slurm_job::JobArgs,
}

#[derive(clap::Args, Debug)]
struct ShowArgs {
    /// The plan.
    plan: PathBuf,
}

pub fn run(a: SweepArgs) -> Result<(), CliError> {
    run_with(a, None)
}

/// How a running sweep reports and is stopped: by default the command's progress bar and
/// Ctrl-C handler ([`CommandControl`]); the Python package gives its own (no process-wide
/// signal handler there).
pub trait SweepControl: Sync {
    /// The runs left to do, before the first starts.
    fn start(&self, _todo: usize) {}
    /// One run finished (called from any worker thread).
    fn run_done(&self) {}
    /// True once no new run may start (those running finish and are kept).
    fn stopped(&self) -> bool;
    /// The bar is done (before the summary is printed).
    fn finish(&self) {}
}

/// The command's control: an indicatif bar (hidden with `--quiet`) and a Ctrl-C handler —
/// the first press starts no new runs, a second leaves at once (every finished run is
/// already a whole file).
struct CommandControl {
    stop: Arc<AtomicBool>,
    bar: indicatif::ProgressBar,
}

impl CommandControl {
    fn install(quiet: bool) -> CommandControl {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if s.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
        let bar = if quiet {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new(0)
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs · {per_sec} · {elapsed} · ETA {eta} {msg}",
        ) {
            bar.set_style(style);
        }
        CommandControl { stop, bar }
    }
}

impl SweepControl for CommandControl {
    fn start(&self, todo: usize) {
        self.bar.set_length(todo as u64);
    }
    fn run_done(&self) {
        self.bar.inc(1);
    }
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// `emns sweep …` with a given control for `run` (`None`: the command's own).
pub fn run_with(a: SweepArgs, control: Option<&dyn SweepControl>) -> Result<(), CliError> {
    match a.command {
        SweepCommand::Run(a) => match control {
            Some(c) => run_cmd(a, c),
            None => {
                let c = CommandControl::install(a.quiet);
                run_cmd(a, &c)
            }
        },
        SweepCommand::Merge(a) => merge_cmd(a),
        SweepCommand::Slurm(a) => slurm_cmd(a),
        SweepCommand::Show(a) => show_cmd(a),
        SweepCommand::Heatmap(a) => super::sweep_plot::run(a),
    }
}

/// Claim `dir` for `plan` (or check it is its own).
fn claim(dir: &Path, plan: &Plan) -> Result<(), CliError> {
    std::fs::create_dir_all(dir.join("runs")).map_err(|e| {
        CliError::input(format!(
            "{}: cannot create: {e} — check --out",
            dir.display()
        ))
    })?;
    let fp = plan.fingerprint().map_err(CliError::input)?;
    let meta = dir.join("sweep.json");
    if let Ok(text) = std::fs::read_to_string(&meta) {
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        let theirs = v["plan_fingerprint"].as_str().unwrap_or("");
        if theirs != fp {
            return Err(CliError::input(format!(
                "{}: holds the runs of another plan ({} , fingerprint {theirs}); this plan's is {fp} — give a new --out, or delete the folder",
                dir.display(),
                v["plan"].as_str().unwrap_or("?"),
            )));
        }
        return Ok(());
    }
    let v = serde_json::json!({
        "plan": plan.path.display().to_string(),
        "plan_fingerprint": fp,
        "study": plan.study.name,
        "runs": plan.n_runs(),
        "emns": env!("CARGO_PKG_VERSION"),
    });
    let tmp = dir.join(format!("sweep.json.tmp{}", std::process::id()));
    std::fs::write(&tmp, v.to_string())
        .and_then(|_| std::fs::rename(&tmp, &meta))
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", meta.display())))?;
    let copy = dir.join("plan.toml");
    if !copy.exists() {
        let _ = std::fs::copy(&plan.path, &copy);
    }
    Ok(())
}

fn counts(rows: &[RunRow]) -> String {
    let n = |s: &str| rows.iter().filter(|r| r.status == s).count();
    format!(
        "{} passed, {} failed, {} stopped, {} errors",
        n("passed"),
        n("failed"),
        n("stopped"),
        n("error")
    )
}

fn run_cmd(a: RunArgs, control: &dyn SweepControl) -> Result<(), CliError> {
    let plan = Plan::load(&a.plan).map_err(CliError::input)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(CliError::input)?,
        None => Shard::from_slurm(|k| std::env::var(k).ok())
            .map_err(CliError::input)?
            .unwrap_or(Shard::ALL),
    };
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    if jobs == 0 || jobs > 1024 {
        return Err(CliError::input(format!(
            "--jobs {jobs}: between 1 and 1024"
        )));
    }
    if plan.run.record && plan.run.kind != "script" {
        return Err(CliError::input(format!(
            "{}: [run] record = true keeps script recordings; kind = \"simulate\" runs are not recorded",
            plan.path.display()
        )));
    }
    claim(&a.out, &plan)?;
    let rec_dir = plan.run.record.then(|| a.out.join("recordings"));
    if let Some(d) = &rec_dir {
        std::fs::create_dir_all(d)
            .map_err(|e| CliError::input(format!("{}: cannot create: {e}", d.display())))?;
    }
    let n = plan.n_runs();
    let mine: Vec<usize> = (0..n).filter(|i| shard.owns(*i)).collect();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| !sweep::run_file(&a.out, *i).is_file())
        .collect();
    let label = if shard == Shard::ALL {
        String::new()
    } else {
        format!(" (shard {}/{})", shard.index, shard.count)
    };
    eprintln!(
        "sweep {}: {} runs{label}, {} done already, {} to run on {jobs} cores → {}",
        if plan.study.name.is_empty() {
            "plan"
        } else {
            &plan.study.name
        },
        mine.len(),
        mine.len() - todo.len(),
        todo.len(),
        a.out.display()
    );
    control.start(todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::input(format!("--jobs {jobs}: {e}")))?;
    let failures: Vec<String> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .filter_map(|&i| {
                if control.stopped() {
                    return None;
                }
                let row = sweep::run_one(&plan, i, rec_dir.as_deref());
                control.run_done();
                sweep::save(&a.out, &row).err()
            })
            .collect()
    });
    control.finish();
    if let Some(e) = failures.first() {
        return Err(CliError {
            message: format!("{e} ({} run files could not be written)", failures.len()),
            code: 1,
        });
    }
    let rows: Vec<RunRow> = sweep::load_rows(&a.out)
        .map_err(CliError::input)?
        .into_iter()
        .filter(|r| shard.owns(r.run))
        .collect();
    let done = rows.len();
    if control.stopped() {
        return Err(CliError {
            message: format!(
                "stopped: {done} of {} runs done and kept in {}; run the same command again to resume",
                mine.len(),
                a.out.display()
            ),
            code: 1,
        });
    }
    println!("{done} runs{label}: {}", counts(&rows));
    if shard == Shard::ALL {
        table::write_results(&a.out, &rows).map_err(CliError::input)?;
        println!(
            "table: {} and {}",
            a.out.join("results.parquet").display(),
            a.out.join("results.csv").display()
        );
    } else {
        println!(
            "shard done; merge the shards with: emns sweep merge {} --out {}",
            a.out.display(),
            a.out.display()
        );
    }
    Ok(())
}

fn merge_cmd(a: MergeArgs) -> Result<(), CliError> {
    let mut fingerprint: Option<(String, PathBuf)> = None;
    let mut expected = 0usize;
    let mut rows: std::collections::BTreeMap<usize, RunRow> = Default::default();
    for d in &a.dirs {
        let meta = d.join("sweep.json");
        let text = std::fs::read_to_string(&meta).map_err(|e| {
            CliError::input(format!(
                "{}: cannot read: {e} — is {} a folder of emns sweep run?",
                meta.display(),
                d.display()
            ))
        })?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| CliError::input(format!("{}: {e}", meta.display())))?;
        let fp = v["plan_fingerprint"].as_str().unwrap_or("").to_string();
        match &fingerprint {
            None => fingerprint = Some((fp, d.clone())),
            Some((f, first)) if *f != fp => {
                return Err(CliError::input(format!(
                    "{} and {} hold runs of different plans (fingerprints {f} and {fp}): merge shards of one plan",
                    first.display(),
                    d.display()
                )))
            }
            _ => {}
        }
        expected = v["runs"].as_u64().unwrap_or(0) as usize;
        for r in sweep::load_rows(d).map_err(CliError::input)? {
            if let Some(prev) = rows.get(&r.run) {
                // the same run done twice (a shard rerun elsewhere) must agree
                let same = prev.to_json()["status"] == r.to_json()["status"]
                    && table::table(std::slice::from_ref(prev))
                        == table::table(std::slice::from_ref(&r));
                if !same {
                    return Err(CliError::input(format!(
                        "run {} differs between the folders ({} vs {}): runs are deterministic, so one of them is damaged or from another emns version",
                        r.run, prev.status, r.status
                    )));
                }
                continue;
            }
            rows.insert(r.run, r);
        }
    }
    let rows: Vec<RunRow> = rows.into_values().collect();
    let missing = expected.saturating_sub(rows.len());
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::input(format!("{}: cannot create: {e}", a.out.display())))?;
    table::write_results(&a.out, &rows).map_err(CliError::input)?;
    println!(
        "merged {} runs of {expected} from {} folders: {}",
        rows.len(),
        a.dirs.len(),
        counts(&rows)
    );
    println!(
        "table: {} and {}",
        a.out.join("results.parquet").display(),
        a.out.join("results.csv").display()
    );
    if missing > 0 {
        return Err(CliError {
            message: format!(
                "{missing} runs are missing (a shard did not finish?): rerun its `emns sweep run` (it resumes) and merge again"
            ),
            code: 1,
        });
    }
    Ok(())
}

/// A shell word, single-quoted when it needs to be.
fn slurm_cmd(a: SlurmArgs) -> Result<(), CliError> {
    use super::slurm_job::{absolute, sh, write_scripts, JobSpec};
    let plan = Plan::load(&a.plan).map_err(CliError::input)?;
    let tasks = a.job.tasks_for(plan.n_runs())?;
    claim(&a.out, &plan)?;
    let out = sh(&absolute(&a.out).display().to_string());
    let emns = a.job.emns_word()?;
    let spec = JobSpec {
        name: if plan.study.name.is_empty() {
            "emns-sweep".to_string()
        } else {
            format!("emns-{}", plan.study.name)
        },
        what: format!("{} runs of {}", plan.n_runs(), plan.path.display()),
        array_file: "sweep.sbatch",
        task_cmd: format!(
            "{emns} sweep run {} --out {out} --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet",
            sh(&absolute(&plan.path).display().to_string()),
        ),
        merge_cmd: format!("{emns} sweep merge {out} --out {out}"),
    };
    write_scripts(&a.out, &a.job, &spec, tasks)?;
    let out = absolute(&a.out);
    println!(
        "{} runs in {tasks} array tasks: {}/sweep.sbatch, merge job {}/merge.sbatch",
        plan.n_runs(),
        out.display(),
        out.display()
    );
    println!("submit both with: {}/submit.sh", out.display());
    Ok(())
}

fn show_cmd(a: ShowArgs) -> Result<(), CliError> {
    let plan = Plan::load(&a.plan).map_err(CliError::input)?;
    println!(
        "{}: {} ({}), {} runs",
        plan.path.display(),
        if plan.study.name.is_empty() {
            "plan"
        } else {
            &plan.study.name
        },
        plan.run.kind,
        plan.n_runs()
    );
    for (k, ax) in plan.axes.iter().enumerate() {
        let lv = plan.levels(k);
        let shown: Vec<String> = lv.iter().take(8).map(|l| l.text()).collect();
        println!(
            "  {:<28} {:>5} levels: {}{}",
            ax.key,
            lv.len(),
            shown.join(", "),
            if lv.len() > 8 { ", …" } else { "" }
        );
    }
    println!("keys an axis may vary:");
    for (k, what) in crate::study::plan::KEYS {
        println!("  {k:<24} {what}");
    }
    println!(
        "  {:<24} a script parameter (kind = \"script\")",
        "param.NAME"
    );
    println!(
        "  {:<24} an agent of the setup: {}",
        "setup.AGENT.FIELD",
        crate::study::plan::AGENT_FIELDS.join(", ")
    );
    Ok(())
}
