//! `emns._emns`: the native half of the Python package `emns` (ARCHITECTURE §2: an adapter
//! above the library, beside `cli`). It holds no domain logic of its own: the field model,
//! the allocation calculator, the LQR design, the simulated run and the recording reader
//! are the library's, reached through the same functions the `emns` commands call, so
//! Python and the command line give the same numbers and the same error messages. The
//! Python sources beside this crate (`emns/`) turn keywords into the commands' flags and
//! the results into NumPy arrays and pandas DataFrames.

mod calls;
mod errors;
mod field;
mod poll;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _emns(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ScriptError", py.get_type::<errors::ScriptError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add_class::<field::FieldModel>()?;
    m.add_function(wrap_pyfunction!(calls::_allocate, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_lqr, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_recording_ticks, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_recording_info, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_recording_channel, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_paths_report, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_workspace, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_run_script, m)?)?;
    m.add_function(wrap_pyfunction!(calls::_sweep, m)?)?;
    Ok(())
}
