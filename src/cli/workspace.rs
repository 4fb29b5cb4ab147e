//! `emns workspace`: feasibility-margin maps along a line or over a grid, as CSV
//! (`px,py,pz,fm_a`) or as a PNG like the paper's workspace figures. This module parses the
//! map's flags into a [`Map`] and prints; the map, its sharded folder and its merge are
//! [`crate::study::workspace_map`]'s.
//!
//! Maps too large for one machine shard: `--shard i/N --out DIR` (or a Slurm array task's
//! `SLURM_ARRAY_TASK_*`) computes one block of the points into `DIR/parts/`; `merge DIR`
//! writes the CSV — byte for byte the unsharded one — or the PNG; `slurm … --out DIR` writes
//! the job array and its afterok merge job ([`super::slurm_job`]).

use super::parse::{emit, floats, system_with};
use super::CliError;
use crate::allocation::feasibility::MarginKind;
use crate::study::plan::Shard;
use crate::study::workspace_map::{self as wmap, grid_axis, Map, Shape, CSV_HEADER, MAX_POINTS};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// `emns workspace [MAP FLAGS]`, or `emns workspace merge|slurm …`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct WorkspaceCmd {
    #[command(subcommand)]
    command: Option<WorkspaceSub>,
    #[command(flatten)]
    map: Box<WorkspaceArgs>,
}

#[derive(clap::Subcommand, Debug)]
enum WorkspaceSub {
    /// Merge the parts of a sharded map (a folder written with --shard) into one CSV or PNG.
    Merge(MergeArgs),
    /// Write a Slurm job array computing a map in shards, and a merge job that runs after it.
    Slurm(Box<SlurmArgs>),
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// The folder the shards wrote (`--out DIR` with `--shard`).
    dir: PathBuf,
    /// csv or png.
    #[arg(long, default_value = "csv", value_parser = ["csv", "png"])]
    format: String,
    /// Output file (default: DIR/map.csv or DIR/map.png).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    #[command(flatten)]
    map: WorkspaceArgs,
    #[command(flatten)]
    job: super::slurm_job::JobArgs,
}

#[derive(clap::Args, Debug)]
pub struct WorkspaceArgs {
    /// MSRL MPEM calibration YAML.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Shipped system name (octomag, navion) or system TOML path.
    #[arg(long)]
    system: Option<String>,
    /// torque (FM_τ) or field (FM_b); required (checked by emns: clap cannot require a
    /// flag only when no subcommand is given).
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: Option<String>,
    /// x0,y0,z0:x1,y1,z1:N — N points from p0 to p1 inclusive (m).
    #[arg(long, allow_hyphen_values = true)]
    line: Option<String>,
    /// xmin,xmax,ymin,ymax,zmin,zmax (m) with --step.
    #[arg(long, allow_hyphen_values = true)]
    grid: Option<String>,
    /// Grid step (m).
    #[arg(long)]
    step: Option<f64>,
    /// Dipole moment |m| (A·m²).
    #[arg(long, default_value_t = 1.8)]
    moment: f64,
    /// Pivot → magnet distance ℓ_m (m).
    #[arg(long, default_value_t = 0.033)]
    lever: f64,
    /// Torque bound τ̄ (N·m).
    #[arg(long, default_value_t = 0.01)]
    tau_max: f64,
    /// Field magnitude |b| for field alignment (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Current limit ī (A); default: the system's operating limits.
    #[arg(long)]
    i_max: Option<f64>,
    /// Fix a second agent at x,y,z (m) (two-agent margins).
    #[arg(long, allow_hyphen_values = true)]
    second_agent: Option<String>,
    /// csv or png.
    #[arg(long, default_value = "csv", value_parser = ["csv", "png"])]
    format: String,
    /// Output file (required for png); with --shard, and for `slurm`, the map's folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only shard i of N (contiguous blocks of points) into the folder --out; default from
    /// SLURM_ARRAY_TASK_ID/MIN/COUNT when under a Slurm job array.
    #[arg(long, value_name = "i/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Resolve and check a map's flags.
fn prepare(a: &WorkspaceArgs) -> Result<Map, CliError> {
    // limits: --i-max, else the system's
    let (model, limits, desc) = match (a.i_max, &a.calibration, &a.system) {
        (Some(i), Some(c), None) => {
            let m = crate::magnetics::yaml::load_mpem_yaml(c)?;
            let n = m.n_coils();
            (m, vec![i; n], format!("calibration {}", c.display()))
        }
        _ => {
            let s = system_with(&a.calibration, &a.system)?;
            let n = s.coils.len();
            let lim = a
                .i_max
                .map(|i| vec![i; n])
                .unwrap_or_else(|| s.max_currents_a());
            let d = s.field_description();
            (s.field, lim, d)
        }
    };
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(CliError::input("--i-max: must be a positive current in A"));
    }
    for (flag, v) in [
        ("--moment", a.moment),
        ("--tau-max", a.tau_max),
        ("--field-t", a.field_t),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::input(format!(
                "{flag} {v}: must be a positive finite number"
            )));
        }
    }
    if !(a.lever.is_finite() && a.lever >= 0.0) {
        return Err(CliError::input(format!(
            "--lever {}: must be a non-negative length in m",
            a.lever
        )));
    }
    let paradigm = a.paradigm.as_deref().ok_or_else(|| {
        CliError::input("emns workspace needs --paradigm torque (FM_τ) or --paradigm field (FM_b)")
    })?;
    let kind = match paradigm {
        "torque" => MarginKind::Torque {
            moment_am2: a.moment,
            lever_m: a.lever,
            tau_max_nm: a.tau_max,
        },
        _ => MarginKind::Field { field_t: a.field_t },
    };
    let second = match &a.second_agent {
        Some(s) => {
            let v = floats(s, 3, "--second-agent")?;
            Some([v[0], v[1], v[2]])
        }
        None => None,
    };
    let shape = match (&a.line, &a.grid) {
        (Some(l), None) => {
            let parts: Vec<&str> = l.split(':').collect();
            if parts.len() != 3 {
                return Err(CliError::input(format!("--line {l:?}: expected x0,y0,z0:x1,y1,z1:N")));
            }
            let p0 = floats(parts[0], 3, "--line start")?;
            let p1 = floats(parts[1], 3, "--line end")?;
            let n: usize = parts[2].trim().parse().ok().filter(|&n| n >= 2).ok_or_else(|| CliError::input(format!("--line: N = {:?} must be an integer ≥ 2", parts[2])))?;
            if n > MAX_POINTS {
                return Err(CliError::input(format!("--line: {n} points is too many (at most {MAX_POINTS})")));
            }
            Shape::Line { p0: [p0[0], p0[1], p0[2]], p1: [p1[0], p1[1], p1[2]], n }
        }
        (None, Some(g)) => {
            let v = floats(g, 6, "--grid")?;
            let step = a.step.filter(|s| s.is_finite() && *s > 0.0).ok_or_else(|| CliError::input("--grid needs --step S (m, > 0)"))?;
            for k in 0..3 {
                if v[2 * k] > v[2 * k + 1] {
                    return Err(CliError::input(format!("--grid: axis {k} min {} > max {}", v[2 * k], v[2 * k + 1])));
                }
            }
            // checked before the axes are built: a tiny step would otherwise allocate them
            let count = |k: usize| ((v[2 * k + 1] - v[2 * k]) / step + 1e-9).floor() + 1.0;
            let total = count(0) * count(1) * count(2);
            if total > MAX_POINTS as f64 {
                return Err(CliError::input(format!("--grid: {total:.0} points is too many (at most {MAX_POINTS}) — use a larger --step")));
            }
            Shape::Grid(grid_axis(v[0], v[1], step), grid_axis(v[2], v[3], step), grid_axis(v[4], v[5], step))
        }
        _ => return Err(CliError::input("emns workspace needs exactly one of --line x0,y0,z0:x1,y1,z1:N and --grid xmin,xmax,ymin,ymax,zmin,zmax --step S")),
    };
    Ok(Map {
        model,
        limits,
        desc,
        kind,
        second,
        shape,
    })
}

/// A workspace map as its flags define it, for the library's other faces (Python's
/// `emns.workspace_map` and `emns.feasibility_margin`): the same checks, points and
/// margins as `emns workspace`.
pub fn map_from_args(a: &WorkspaceArgs) -> Result<Map, CliError> {
    prepare(a)
}

/// The margins at `points`, with a progress bar unless `quiet`.
fn margins(map: &Map, points: &[[f64; 3]], quiet: bool) -> Vec<f64> {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(points.len() as u64)
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} FM {pos}/{len} points [{elapsed_precise}] {per_sec}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let fm = map.margins(points, &|d| pb.inc(d));
    pb.finish_and_clear();
    fm
}

pub fn run(a: WorkspaceCmd) -> Result<(), CliError> {
    match a.command {
        None => map_cmd(*a.map),
        Some(WorkspaceSub::Merge(m)) => merge_cmd(m),
        Some(WorkspaceSub::Slurm(s)) => slurm_cmd(*s),
    }
}

fn map_cmd(a: WorkspaceArgs) -> Result<(), CliError> {
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s).map_err(CliError::input)?),
        None => Shard::from_slurm(|k| std::env::var(k).ok()).map_err(CliError::input)?,
    };
    let map = prepare(&a)?;
    if let Some(shard) = shard {
        return shard_cmd(&a, &map, shard);
    }
    let points = map.shape.points(0..map.shape.len());
    let fm = margins(&map, &points, a.quiet);
    match a.format.as_str() {
        "png" => {
            let out = a
                .out
                .as_ref()
                .ok_or_else(|| CliError::input("--format png needs --out FILE.png"))?;
            map.render_png(out, &points, &fm).map_err(CliError::input)
        }
        _ => emit(
            &a.out,
            &format!("{CSV_HEADER}{}", wmap::csv_rows(&points, &fm)),
        ),
    }
}

/// The flags that define a map (not where or how it is written), paths made absolute: what
/// `workspace.json` records and what the Slurm tasks are given.
fn definition_args(a: &WorkspaceArgs) -> Vec<String> {
    let mut v = vec![
        "--paradigm".to_string(),
        a.paradigm.clone().unwrap_or_default(),
    ];
    let mut push = |flag: &str, value: String| {
        v.push(flag.to_string());
        v.push(value);
    };
    if let Some(c) = &a.calibration {
        push("--calibration", absolute(c).display().to_string());
    }
    if let Some(s) = &a.system {
        let p = Path::new(s);
        let s = if p.is_file() {
            absolute(p).display().to_string()
        } else {
            s.clone()
        };
        push("--system", s);
    }
    if let Some(l) = &a.line {
        push("--line", l.clone());
    }
    if let Some(g) = &a.grid {
        push("--grid", g.clone());
    }
    if let Some(st) = a.step {
        push("--step", st.to_string());
    }
    push("--moment", a.moment.to_string());
    push("--lever", a.lever.to_string());
    push("--tau-max", a.tau_max.to_string());
    push("--field-t", a.field_t.to_string());
    if let Some(i) = a.i_max {
        push("--i-max", i.to_string());
    }
    if let Some(s) = &a.second_agent {
        push("--second-agent", s.clone());
    }
    v
}

fn absolute(p: &Path) -> PathBuf {
    super::slurm_job::absolute(p)
}

fn shard_cmd(a: &WorkspaceArgs, map: &Map, shard: Shard) -> Result<(), CliError> {
    let dir = a.out.as_ref().ok_or_else(|| {
        CliError::input("--shard (or a Slurm array task) needs --out DIR, the map's folder")
    })?;
    wmap::claim(dir, &definition_args(a), map).map_err(CliError::input)?;
    let n = map.shape.len();
    let label = format!("shard {}/{}", shard.index, shard.count);
    let t0 = std::time::Instant::now();
    match wmap::run_shard(dir, map, shard, |points| margins(map, points, a.quiet))
        .map_err(CliError::input)?
    {
        wmap::ShardDone::Kept { part, lo, hi } => println!(
            "{label}: points {lo}..{hi} of {n} are already in {}",
            part.display()
        ),
        wmap::ShardDone::Computed { part, lo, hi } => println!(
            "{label}: points {lo}..{hi} of {n} in {:.1} s → {}",
            t0.elapsed().as_secs_f64(),
            part.display()
        ),
    }
    Ok(())
}

fn merge_cmd(m: MergeArgs) -> Result<(), CliError> {
    #[derive(clap::Parser)]
    struct Reparse {
        #[command(flatten)]
        map: WorkspaceArgs,
    }
    use clap::Parser as _;
    let (args, def) = wmap::read_definition(&m.dir).map_err(CliError::input)?;
    let meta = m.dir.join(wmap::DEFINITION);
    let a = Reparse::try_parse_from(std::iter::once("emns-workspace".to_string()).chain(args))
        .map_err(|e| CliError::input(format!("{}: args: {e}", meta.display())))?
        .map;
    let map = prepare(&a)?;
    let (rows, count) = wmap::merge_parts(&m.dir, &map, &def).map_err(CliError::input)?;
    let n = map.shape.len();
    let default_out = m.dir.join(format!("map.{}", m.format));
    let out = m.out.unwrap_or(default_out);
    match m.format.as_str() {
        "png" => {
            let points = map.shape.points(0..n);
            map.render_png(&out, &points, &wmap::margins_of_rows(&rows))
                .map_err(CliError::input)?;
        }
        _ => emit(&Some(out.clone()), &format!("{CSV_HEADER}{rows}"))?,
    }
    println!("merged {n} points from {count} parts → {}", out.display());
    Ok(())
}

fn slurm_cmd(s: SlurmArgs) -> Result<(), CliError> {
    use super::slurm_job::{sh, write_scripts, JobSpec};
    let a = &s.map;
    let dir = a
        .out
        .as_ref()
        .ok_or_else(|| CliError::input("emns workspace slurm needs --out DIR, the map's folder"))?;
    if a.shard.is_some() {
        return Err(CliError::input(
            "emns workspace slurm: --shard is given to each array task by Slurm — leave it out",
        ));
    }
    let map = prepare(a)?;
    let n = map.shape.len();
    let tasks = s.job.tasks_for(n)?;
    wmap::claim(dir, &definition_args(a), &map).map_err(CliError::input)?;
    let emns = s.job.emns_word()?;
    let out = sh(&absolute(dir).display().to_string());
    let args: Vec<String> = definition_args(a).iter().map(|x| sh(x)).collect();
    let spec = JobSpec {
        name: "emns-workspace".into(),
        what: format!("a map of {n} points"),
        array_file: "workspace.sbatch",
        task_cmd: format!("{emns} workspace {} --out {out} --quiet", args.join(" ")),
        merge_cmd: format!("{emns} workspace merge {out} --format {}", a.format),
    };
    write_scripts(dir, &s.job, &spec, tasks)?;
    let d = absolute(dir);
    println!(
        "{n} points in {tasks} array tasks: {}/workspace.sbatch, merge job {}/merge.sbatch (→ map.{})",
        d.display(),
        d.display(),
        a.format
    );
    println!("submit both with: {}/submit.sh", d.display());
    Ok(())
}
