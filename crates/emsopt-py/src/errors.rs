//! The exceptions, all under `emsopt.EmsoptError`, and the mapping from each crate's error.
//! The message is the CLI's, word for word: the file, the line or key, the value, the fix.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    emsopt,
    EmsoptError,
    PyException,
    "Base of every error emsopt raises."
);
create_exception!(emsopt, ScenarioError, EmsoptError, "A scenario, sweep or vehicle is malformed: TOML syntax, an unknown key, a wrong type, an unknown bundled name or strategy.");
create_exception!(emsopt, ModelError, EmsoptError, "The model rejected a value (a negative capacity, a table that is not monotonic); the message names the key.");
create_exception!(
    emsopt,
    DataError,
    EmsoptError,
    "A data file (CSV) is malformed; the message names the file and line."
);
create_exception!(
    emsopt,
    FileError,
    EmsoptError,
    "A file could not be read or written."
);
create_exception!(
    emsopt,
    ReportError,
    EmsoptError,
    "A figure or the report could not be drawn."
);
create_exception!(
    emsopt,
    StrategyError,
    EmsoptError,
    "One or more strategies of a run failed; `.result` holds the others' results."
);
create_exception!(
    emsopt,
    MeasurementError,
    EmsoptError,
    "A controller measurement is missing, unknown or out of range."
);
create_exception!(
    emsopt,
    InfeasibleError,
    EmsoptError,
    "No control satisfies the limits at this step."
);
create_exception!(
    emsopt,
    InternalError,
    EmsoptError,
    "A bug in emsopt (a panic caught at the boundary): please report it."
);

/// Adds the exception classes to the module.
pub fn register(py: Python<'_>, m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("EmsoptError", py.get_type::<EmsoptError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("DataError", py.get_type::<DataError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("ReportError", py.get_type::<ReportError>())?;
    m.add("StrategyError", py.get_type::<StrategyError>())?;
    m.add("MeasurementError", py.get_type::<MeasurementError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}

/// The exception of an `emsopt-io` error.
pub fn io(e: emsopt_io::Error) -> PyErr {
    use emsopt_io::Error as E;
    let message = e.to_string();
    match e {
        E::Io { .. } => FileError::new_err(message),
        E::Csv { .. } => DataError::new_err(message),
        E::Scenario { .. } | E::UnknownBundled { .. } => ScenarioError::new_err(message),
        E::Model { .. } => ModelError::new_err(message),
        E::Cancelled => pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
    }
}

/// The exception of an `emsopt-report` error.
pub fn report(e: emsopt_report::Error) -> PyErr {
    match e {
        emsopt_report::Error::Io(e) => io(e),
        e => ReportError::new_err(e.to_string()),
    }
}

/// A [`ScenarioError`] naming `what`.
pub fn scenario(label: &str, problem: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(format!("{label}: {problem}"))
}

/// An error made where the GIL is released, turned into an exception once it is held.
pub enum Failure {
    Io(emsopt_io::Error),
    Report(emsopt_report::Error),
}

impl Failure {
    /// The exception.
    pub fn into_py(self) -> PyErr {
        match self {
            Failure::Io(e) => io(e),
            Failure::Report(e) => report(e),
        }
    }
}
