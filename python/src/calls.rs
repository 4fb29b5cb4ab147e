//! The calls that mirror `emns` commands: `allocate`, `lqr`, `simulate`, `run_script`. Each
//! parses its options with the command's own argument parser (the Python layer writes the
//! keywords as the command's flags), runs the command's library function, and hands back
//! what the command prints with `--json` — or, for runs, the ticks as one `(T, C)` array with
//! the `--csv` column names. One parser, one run assembly, one message for each mistake:
//! what the CLI says, Python raises.
//!
//! Long calls (`simulate`, `run_script`, `sweep`) run off the interpreter's lock on a worker
//! thread while the calling thread polls Python's signals and the progress callback
//! ([`crate::poll`]): a Ctrl-C (KeyboardInterrupt) ramps the run down as the CLI's Ctrl-C
//! does — coils at zero, the recording finalized — and is raised after.

use crate::errors::{cli_error, value_error, RunError};
use clap::Parser;
use emns::runtime::sample::TickSample;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Parse `argv` (flags only) with a command's clap parser; a mistake is a `ValueError` with
/// clap's message.
fn parse<P: Parser>(command: &str, argv: Vec<String>) -> PyResult<P> {
    let mut full = vec![format!("emns {command}")];
    full.extend(argv);
    P::try_parse_from(full).map_err(|e| value_error(e.render().to_string().trim().to_string()))
}

/// A JSON value as a Python object (via the `json` module: dicts, lists, floats).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| value_error(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[derive(Parser)]
struct LqrCmd {
    #[command(flatten)]
    args: emns::cli::lqr::LqrArgs,
}

/// `emns lqr --json`: the plane models, gains and eigenvalues (flags as for the command).
#[pyfunction]
pub fn _lqr<'py>(py: Python<'py>, argv: Vec<String>) -> PyResult<Bound<'py, PyAny>> {
    let cmd: LqrCmd = parse("lqr", argv)?;
    let v = py
        .detach(|| emns::cli::lqr::design_json(&cmd.args))
        .map_err(cli_error)?;
    json_to_py(py, &v)
}

/// `emns allocate --json` for a request (its JSON text; `origin` names it in errors and
/// resolves relative calibration paths).
#[pyfunction]
pub fn _allocate<'py>(
    py: Python<'py>,
    request_json: String,
    origin: std::path::PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let v = py
        .detach(|| emns::study::allocate::evaluate(&request_json, &origin).map(|o| o.to_json()))
        .map_err(crate::errors::input_error)?;
    json_to_py(py, &v)
}

/// The ticks as they come: one row of the `--csv` columns per tick.
struct Columns {
    names: Vec<String>,
    field_paradigm: bool,
    values: Vec<f64>,
    rows: usize,
}

impl Columns {
    fn new(names: Vec<String>, field_paradigm: bool) -> Columns {
        Columns {
            names,
            field_paradigm,
            values: Vec::new(),
            rows: 0,
        }
    }

    fn push(&mut self, s: &TickSample) {
        emns::record::csv::values(s, self.field_paradigm, &mut self.values);
        self.rows += 1;
    }

    /// `(names, array (T, C))`, the array moved to NumPy without a copy.
    fn into_py<'py>(self, py: Python<'py>) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
        let cols = self.names.len();
        let arr = Array2::from_shape_vec((self.rows, cols), self.values)
            .map_err(|e| value_error(format!("internal: tick columns: {e}")))?;
        Ok((self.names, arr.into_pyarray(py).into_any()))
    }
}

/// What `emns simulate` does around its run, for Python: keep the ticks, publish the run
/// time, take the poller's Ctrl-C.
struct PyHooks {
    columns: Option<Columns>,
    keep: bool,
    /// Presses of Ctrl-C seen by the poller (1: ramp down, 2: zero at once).
    presses: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    /// The last tick's run time (s, as `f64` bits).
    t_bits: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl emns::cli::simulate::SimulateHooks for PyHooks {
    fn started(&mut self, agents: &[String], n_coils: usize, field_paradigm: bool) {
        if self.keep {
            let names = emns::record::csv::columns(agents, n_coils, field_paradigm);
            self.columns = Some(Columns::new(names, field_paradigm));
        }
    }

    fn tick(&mut self, s: &TickSample) {
        if let Some(c) = &mut self.columns {
            c.push(s);
        }
        self.t_bits
            .store(s.t_s.to_bits(), std::sync::atomic::Ordering::Relaxed);
    }

    fn interrupt(&mut self) -> Option<bool> {
        match self.presses.load(std::sync::atomic::Ordering::SeqCst) {
            0 => None,
            1 => Some(false),
            _ => Some(true),
        }
    }
}

#[derive(Parser)]
struct SimulateCmd {
    #[command(flatten)]
    args: emns::cli::simulate::SimulateArgs,
}

/// `emns simulate` (flags as for the command): a dict with the summary, the outcome, the
/// safety lines, the preflight, the recording's report and (with `keep_ticks`) the tick
/// columns and array. `progress(t_s)` gets the run time as it goes. A run that stopped
/// early raises `RunError` (coils at zero); a KeyboardInterrupt during the run ramps it
/// down (a second one zeroes the coils at once) and is raised.
#[pyfunction]
#[pyo3(signature = (argv, keep_ticks = true, progress = None))]
pub fn _simulate<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    keep_ticks: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use std::sync::atomic::Ordering;
    let cmd: SimulateCmd = parse("simulate", argv)?;
    let mut hooks = PyHooks {
        columns: None,
        keep: keep_ticks,
        presses: Default::default(),
        t_bits: Default::default(),
    };
    let (presses, t_bits) = (hooks.presses.clone(), hooks.t_bits.clone());
    let mut shown = 0u64;
    let done = crate::poll::run_polled(
        py,
        || emns::cli::simulate::execute(&cmd.args, &mut hooks),
        |_| {
            let bits = t_bits.load(Ordering::Relaxed);
            match &progress {
                Some(cb) if bits != shown => {
                    shown = bits;
                    cb.call1((f64::from_bits(bits),)).map(|_| ())
                }
                _ => Ok(()),
            }
        },
        |n| presses.store(n, Ordering::SeqCst),
    )?;
    let done = done.map_err(cli_error)?;
    let d = PyDict::new(py);
    d.set_item("summary", &done.summary)?;
    d.set_item("preflight", &done.preflight)?;
    d.set_item("safety", &done.safety)?;
    d.set_item(
        "recording",
        done.recording.as_ref().map(emns::cli::record_args::report),
    )?;
    d.set_item("upright", done.upright)?;
    d.set_item("stop", &done.stop)?;
    d.set_item("outcome", json_to_py(py, &done.outcome)?)?;
    if let Some(c) = hooks.columns.take() {
        let (names, arr) = c.into_py(py)?;
        d.set_item("columns", names)?;
        d.set_item("ticks", arr)?;
    }
    if let Some(msg) = &done.error {
        let e = RunError::new_err(msg.clone());
        e.value(py).setattr("result", &d)?;
        return Err(e);
    }
    Ok(d)
}

/// The ticks of a recording (or the parts of a split one) between two run times
/// (inclusive; None: its start/end), read chunk by chunk: `(columns, array (T, C))` with the
/// `emns export` columns.
#[pyfunction]
#[pyo3(signature = (paths, from_s = None, to_s = None))]
pub fn _recording_ticks<'py>(
    py: Python<'py>,
    paths: Vec<std::path::PathBuf>,
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
    let window = emns::cli::window::WindowArgs {
        from: from_s,
        to: to_s,
    };
    let cols = py
        .detach(|| -> Result<Columns, String> {
            let log = window.open(&paths).map_err(|e| e.message)?;
            let shape = emns::record::ticks::shape(&log).map_err(|e| e.to_string())?;
            let names =
                emns::record::csv::columns(&shape.names, shape.n_coils, shape.field_paradigm);
            let mut c = Columns::new(names, shape.field_paradigm);
            c.values.reserve(shape.ticks * c.names.len());
            emns::record::ticks::for_each_tick(&log, &shape, |s| {
                c.push(s);
                Ok(())
            })
            .map_err(|e| e.to_string())?;
            Ok(c)
        })
        .map_err(crate::errors::input_error)?;
    cols.into_py(py)
}

/// A recording's header: its file(s), channels (topic, schema, encoding, messages),
/// metadata records, time span, whether it was closed properly and any damage.
#[pyfunction]
pub fn _recording_info<'py>(
    py: Python<'py>,
    paths: Vec<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let log = py
        .detach(|| emns::cli::window::WindowArgs::default().open(&paths))
        .map_err(cli_error)?;
    let channels: Vec<serde_json::Value> = log
        .channels
        .iter()
        .map(|(id, c)| {
            serde_json::json!({
                "topic": c.topic,
                "schema": c.schema_name,
                "message_encoding": c.message_encoding,
                "messages": log.message_counts.get(id).copied().unwrap_or(0),
            })
        })
        .collect();
    let metadata: serde_json::Map<String, serde_json::Value> = log
        .metadata
        .iter()
        .map(|(name, m)| (name.clone(), serde_json::json!(m)))
        .collect();
    let (t0, t1) = log.time_span_s();
    let v = serde_json::json!({
        "name": log.name(),
        "channels": channels,
        "metadata": metadata,
        "attachments": log.attachments.iter().map(|(n, media, _)| serde_json::json!({"name": n, "media_type": media})).collect::<Vec<_>>(),
        "messages": log.message_total,
        "time_span_s": [t0, t1],
        "complete": log.complete,
        "damage": log.damage,
        "agents": log.agent_names(),
    });
    json_to_py(py, &v)
}

/// The decoded messages of one channel of a recording (a list of dicts, with `log_time_s`).
#[pyfunction]
#[pyo3(signature = (paths, topic, from_s = None, to_s = None))]
pub fn _recording_channel<'py>(
    py: Python<'py>,
    paths: Vec<std::path::PathBuf>,
    topic: String,
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let window = emns::cli::window::WindowArgs {
        from: from_s,
        to: to_s,
    };
    let v = py
        .detach(|| -> Result<serde_json::Value, String> {
            let log = window.open(&paths).map_err(|e| e.message)?;
            log.require(&topic).map_err(|e| e.to_string())?;
            Ok(serde_json::Value::Array(
                log.json(&topic).map_err(|e| e.to_string())?,
            ))
        })
        .map_err(crate::errors::input_error)?;
    json_to_py(py, &v)
}

/// What `emns paths` prints: version, commit, where files are found and in which order.
#[pyfunction]
pub fn _paths_report() -> String {
    emns::config::paths::report()
}

#[derive(Parser)]
struct WorkspaceCmd {
    #[command(flatten)]
    args: emns::cli::workspace::WorkspaceArgs,
}

/// Points computed between two looks at Ctrl-C and the progress callback.
const MARGIN_CHUNK: usize = 20_000;

/// `emns workspace` (flags as for the command; `--line` or `--grid`): the map's points
/// (M, 3) and margins (M,) in A. With `points` (M, 3), the margins at those points under
/// the map's model, limits and kind instead. `progress(done, total)` is called between
/// chunks; a KeyboardInterrupt stops the map (nothing is returned).
#[pyfunction]
#[pyo3(signature = (argv, points = None, progress = None))]
pub fn _workspace<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    points: Option<numpy::PyReadonlyArray2<'py, f64>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let cmd: WorkspaceCmd = parse("workspace", argv)?;
    let def = emns::cli::workspace::map_from_args(&cmd.args).map_err(cli_error)?;
    let pts: Vec<[f64; 3]> = match &points {
        Some(p) => {
            let a = p.as_array();
            if a.ncols() != 3 {
                return Err(value_error(format!(
                    "points: shape {:?} — expected (M, 3) positions in m",
                    a.shape()
                )));
            }
            a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect()
        }
        None => py.detach(|| def.shape.points(0..def.shape.len())),
    };
    let total = pts.len();
    let mut fm = Vec::with_capacity(total);
    for chunk in pts.chunks(MARGIN_CHUNK) {
        let part = py.detach(|| def.margins(chunk, &|_| {}));
        fm.extend(part);
        py.check_signals()?;
        if let Some(cb) = &progress {
            cb.call1((fm.len(), total))?;
        }
    }
    let flat: Vec<f64> = pts.iter().flatten().copied().collect();
    let p = Array2::from_shape_vec((total, 3), flat).map_err(|e| value_error(e.to_string()))?;
    Ok((
        p.into_pyarray(py).into_any(),
        numpy::ndarray::Array1::from_vec(fm)
            .into_pyarray(py)
            .into_any(),
    ))
}

#[derive(Parser)]
struct ScriptCmd {
    #[command(flatten)]
    args: emns::cli::script::ScriptArgs,
}

/// `file:line` of a rendered script error (`  --> FILE:LINE:COL`).
fn error_location(text: &str) -> (Option<String>, Option<u64>) {
    let Some(rest) = text
        .lines()
        .rev()
        .find_map(|l| l.trim().strip_prefix("--> "))
    else {
        return (None, None);
    };
    let mut parts = rest.rsplitn(3, ':');
    let (_col, line, file) = (parts.next(), parts.next(), parts.next());
    match (file, line.and_then(|l| l.parse().ok())) {
        (Some(f), Some(l)) => (Some(f.to_string()), Some(l)),
        _ => (Some(rest.to_string()), None),
    }
}

/// `emns script FILE` on the simulated rig (flags as for the command, the run log not
/// echoed): a dict with the expectations, reports, parameters, the preflights, the run log,
/// the safety lines, the recording's report, the exit code and (with `keep_ticks`) the
/// tick columns and array. Failed expectations are a result (exit code 1); a script error
/// raises `ScriptError` (attributes `file`, `line`, `result`), a safety stop `RunError`;
/// Ctrl-C aborts the script as the command's does (coils ramped to zero, the recording
/// finalized) and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (argv, keep_ticks = true, progress = None))]
pub fn _run_script<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    keep_ticks: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let cmd: ScriptCmd = parse("script", argv)?;
    let (abort, hard) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicBool::new(false)),
    );
    let mut opts = emns::cli::script::options(&cmd.args, Some((abort.clone(), hard.clone())))
        .map_err(cli_error)?;
    opts.echo = false;
    opts.keep_rows = keep_ticks;
    // the live view's board, read here for the progress callback (run time of the last tick)
    let board = Arc::new(emns::runtime::telemetry::Telemetry::new());
    if progress.is_some() {
        opts.telemetry = Some(board.clone());
    }
    let file = opts
        .script_path
        .clone()
        .ok_or_else(|| value_error("internal: no script path"))?;
    let mut seen = 0u64;
    let out = crate::poll::run_polled(
        py,
        || emns::script::runner::run_script(&file, &opts),
        |_| match (&progress, board.latest_after(seen)) {
            (Some(cb), Some(t)) => {
                seen = t.seq;
                cb.call1((t.sample.t_s,)).map(|_| ())
            }
            _ => Ok(()),
        },
        // the command line's Ctrl-C: the first press aborts the script and ramps down, the
        // second zeroes the coils at once
        |presses| {
            abort.store(true, Ordering::SeqCst);
            if presses > 1 {
                hard.store(true, Ordering::SeqCst);
            }
        },
    );
    let out = match out {
        Ok(out) => out,
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => {
            return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "the script was aborted (Ctrl-C): the coils were ramped to zero",
            ))
        }
        Err(e) => return Err(e),
    };
    let out = out.map_err(crate::errors::input_error)?;
    let d = PyDict::new(py);
    let ledger = out.session.ledger();
    let taken = out
        .session
        .local(|g| -> PyResult<()> {
            let ex: Vec<serde_json::Value> = ledger
                .expects
                .iter()
                .map(|e| serde_json::json!({"passed": e.passed, "at": e.at, "message": e.message}))
                .collect();
            d.set_item(
                "expectations",
                json_to_py(py, &serde_json::Value::Array(ex))?,
            )?;
            d.set_item(
                "reports",
                json_to_py(py, &serde_json::json!(ledger.reports))?,
            )?;
            d.set_item(
                "parameters",
                json_to_py(py, &serde_json::json!(ledger.params))?,
            )?;
            let pre: Vec<Vec<String>> = g.preflights.iter().map(|p| p.lines()).collect();
            d.set_item("preflights", pre)?;
            d.set_item("log", ledger.log.clone())?;
            d.set_item(
                "safety",
                emns::runtime::safety::describe_run(&g.rt.safety().events, |k| {
                    g.setup.agent_name(k)
                }),
            )?;
            d.set_item("end_s", g.rt.time_s())?;
            d.set_item(
                "coils_at_zero",
                g.rt.last_command().iter().all(|&i| i == 0.0),
            )?;
            if let Some(rows) = &g.rows {
                let names: Vec<String> = g.setup.agents.iter().map(|a| a.name.clone()).collect();
                let field = matches!(
                    g.loop_cfg.paradigm,
                    emns::runtime::controller::RunParadigm::Field(_)
                );
                let n_coils = rows
                    .first()
                    .map_or(g.setup.system.coils.len(), |r| r.n_coils);
                let mut c = Columns::new(emns::record::csv::columns(&names, n_coils, field), field);
                for r in rows {
                    c.push(r);
                }
                let (names, arr) = c.into_py(py)?;
                d.set_item("columns", names)?;
                d.set_item("ticks", arr)?;
            }
            Ok(())
        })
        .map_err(value_error)?;
    taken?;
    d.set_item("exit_code", out.exit_code)?;
    d.set_item(
        "recording",
        match &out.recording {
            Some(Ok(r)) => Some(emns::cli::record_args::report(r)),
            Some(Err(e)) => Some(format!("recording FAILED: {e}")),
            None => None,
        },
    )?;
    d.set_item("error", &out.error)?;
    if let Some(text) = &out.error {
        let e = if out.exit_code == 2 {
            let (file, line) = error_location(text);
            let e = crate::errors::ScriptError::new_err(text.clone());
            e.value(py).setattr("file", file)?;
            e.value(py).setattr("line", line)?;
            e
        } else {
            RunError::new_err(text.clone())
        };
        e.value(py).setattr("result", &d)?;
        return Err(e);
    }
    Ok(d)
}

#[derive(Parser)]
struct SweepCmd {
    #[command(flatten)]
    args: emns::cli::sweep::SweepArgs,
}

/// The Python side of a sweep's control: counters read by the polling thread, a flag set
/// by its Ctrl-C.
#[derive(Default)]
struct PySweepControl {
    stop: std::sync::atomic::AtomicBool,
    todo: std::sync::atomic::AtomicUsize,
    done: std::sync::atomic::AtomicUsize,
}

impl emns::cli::sweep::SweepControl for PySweepControl {
    fn start(&self, todo: usize) {
        self.todo.store(todo, std::sync::atomic::Ordering::SeqCst);
    }
    fn run_done(&self) {
        self.done.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }
    fn stopped(&self) -> bool {
        self.stop.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// `emns sweep run PLAN --out DIR [--jobs N]` (what the command prints goes to stdout).
/// `progress(done, todo)` is called as runs finish; Ctrl-C starts no new run, lets the
/// running ones finish (they are kept: the same call resumes) and raises
/// KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (argv, progress = None))]
pub fn _sweep(
    py: Python<'_>,
    argv: Vec<String>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<()> {
    use std::sync::atomic::Ordering;
    let cmd: SweepCmd = parse("sweep", argv)?;
    let control = PySweepControl::default();
    let mut shown = usize::MAX;
    let out = crate::poll::run_polled(
        py,
        || emns::cli::sweep::run_with(cmd.args, Some(&control)),
        |_| {
            let done = control.done.load(Ordering::SeqCst);
            match &progress {
                Some(cb) if done != shown => {
                    shown = done;
                    cb.call1((done, control.todo.load(Ordering::SeqCst)))
                        .map(|_| ())
                }
                _ => Ok(()),
            }
        },
        |_| control.stop.store(true, Ordering::SeqCst),
    );
    match out {
        Ok(r) => r.map_err(cli_error),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => {
            let done = control.done.load(Ordering::SeqCst);
            Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(format!(
                "the sweep was stopped (Ctrl-C) after {done} of {} runs; they are kept — the same call resumes",
                control.todo.load(Ordering::SeqCst)
            )))
        }
        Err(e) => Err(e),
    }
}
