//! `emsopt.set_cpu()` and `emsopt.cpu()`: which build of the hot loops runs, as the command
//! line's `EMSOPT_CPU` ([`emsopt_core::cpu`]). Both builds give the same bits.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Runs `build` of the hot loops from now on, in every thread: `"baseline"` (the SSE2 build
/// only) or `"auto"` (the best this processor runs, the default).
#[pyfunction]
pub fn set_cpu(build: &str) -> PyResult<()> {
    emsopt_core::cpu::Choice::parse(build)
        .map(emsopt_core::cpu::Choice::apply)
        .map_err(|e| PyValueError::new_err(format!("cpu build {e}")))
}

/// The build of the hot loops that runs now: `"avx2"` or `"baseline"`.
#[pyfunction]
pub fn cpu() -> &'static str {
    if emsopt_core::cpu::avx2() {
        "avx2"
    } else {
        "baseline"
    }
}
