//! The Python exceptions of emns: what the command line prints as `error: …` becomes a
//! Python exception with the same message — `FileNotFoundError` for a file that is not
//! there, `ValueError` for bad input, `emns.ScriptError` (with `file` and `line`) for a
//! script that fails, `emns.RunError` for a run that stopped early (coils at zero).

use emns::magnetics::CalibrationError;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(
    _emns,
    ScriptError,
    PyException,
    "A script failed: its message names the file and line (attributes `file`, `line`)."
);
pyo3::create_exception!(
    _emns,
    RunError,
    PyException,
    "A run stopped before its planned end (a safety stop, a lost link); the coils were brought to zero."
);

/// A `ValueError` with `msg`.
pub fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A command-line input error (its message) as the Python exception it reads as: a file
/// that cannot be found → `FileNotFoundError`, anything else → `ValueError`.
pub fn input_error(msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    if msg.contains("No such file or directory")
        || msg.contains("not found") && msg.contains("file")
    {
        PyFileNotFoundError::new_err(msg)
    } else {
        PyValueError::new_err(msg)
    }
}

/// A calibration/system error.
pub fn calibration_error(e: CalibrationError) -> PyErr {
    match &e {
        CalibrationError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A command-line error: exit code 2 (input) → [`input_error`], 1 (the run failed) →
/// `RunError`.
pub fn cli_error(e: emns::cli::CliError) -> PyErr {
    if e.code == 2 {
        input_error(e.message)
    } else {
        RunError::new_err(e.message)
    }
}
