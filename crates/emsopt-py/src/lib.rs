//! `emsopt._native`: the Rust half of the Python package `emsopt` (PyO3, abi3). A thin
//! binding: every model, strategy, check and file format is the workspace crates'; this
//! crate converts values, maps errors to Python exceptions and runs long work with the GIL
//! released. The Python half (`python/emsopt/__init__.py`) adds NumPy arrays, pandas
//! frames and progress bars.
//!
//! - [`errors`]: the exception classes and how each crate error maps to one;
//! - [`values`]: Python values to TOML values (scenario keys, sweep axes) and back;
//! - [`watch`]: long work on a worker thread, the GIL released, Ctrl-C and progress;
//! - [`scenario`]: the class `Scenario`;
//! - [`run`]: `run()` and its `Run`: summary, time series, outputs;
//! - [`sweep`]: the function `sweep()`;
//! - [`controller`]: `Controller`, RT1/RT2 step by step, as the C ABI;
//! - [`data`]: `energy()` and `bundled()`;
//! - [`cpu`]: `set_cpu()` and `cpu()`, which build of the hot loops runs.

use pyo3::prelude::*;

pub mod controller;
pub mod cpu;
pub mod data;
pub mod errors;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod values;
pub mod watch;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<controller::PyController>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::read_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(data::energy, m)?)?;
    m.add_function(wrap_pyfunction!(data::bundled, m)?)?;
    m.add_function(wrap_pyfunction!(data::strategy_names, m)?)?;
    m.add_function(wrap_pyfunction!(cpu::set_cpu, m)?)?;
    m.add_function(wrap_pyfunction!(cpu::cpu, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::_restore_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(controller::_restore_controller, m)?)?;
    errors::register(py, m)
}
