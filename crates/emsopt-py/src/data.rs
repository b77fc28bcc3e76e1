//! `emsopt.energy()`, `emsopt.bundled()` and the strategy names.

use crate::errors;
use crate::values;
use emsopt_core::strategy::Strategy;
use emsopt_core::vehicle::{wheel_energy, Vehicle};
use emsopt_io::bundled::{self as data, Bundled};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// Every strategy's name, in the paper's order.
pub fn names() -> Vec<&'static str> {
    Strategy::ALL.iter().map(|s| s.name()).collect()
}

/// The strategies' names.
#[pyfunction]
pub fn strategy_names() -> Vec<&'static str> {
    names()
}

/// `emsopt energy --json`: duration, distance and wheel energies of `cycle` (a bundled name
/// or a CSV path) for `vehicle` (a vehicle TOML path, a dict of `[vehicle]` keys, or the
/// ADVISOR small car when `None`), as JSON text.
#[pyfunction]
#[pyo3(signature = (cycle, vehicle = None))]
pub fn energy(cycle: PathBuf, vehicle: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let (v, note) = match vehicle {
        None => (Vehicle::default(), None),
        Some(d) if d.is_instance_of::<PyDict>() => {
            let t = values::to_table("vehicle", d.cast::<PyDict>()?)?;
            (
                emsopt_io::scenario::vehicle_from_table("vehicle", t).map_err(errors::io)?,
                None,
            )
        }
        Some(p) => {
            let p: PathBuf = p.extract()?;
            emsopt_io::scenario::read_vehicle_file(&p).map_err(errors::io)?
        }
    };
    let source = cycle.to_string_lossy();
    let (c, _) =
        emsopt_io::scenario::read_cycle(&source, Path::new(""), "cycle").map_err(errors::io)?;
    let e = wheel_energy(&v, &c);
    let notes: Vec<String> = note.into_iter().collect();
    Ok(emsopt_io::output::energy_json(&c, &e, &notes).to_string())
}

fn listed<'py>(py: Python<'py>, list: &[Bundled]) -> PyResult<Vec<Bound<'py, PyDict>>> {
    list.iter()
        .map(|b| {
            let d = PyDict::new(py);
            d.set_item("name", b.name)?;
            d.set_item("file", format!("data/{}", b.file))?;
            d.set_item("provenance", b.provenance)?;
            Ok(d)
        })
        .collect()
}

/// The bundled data, as `emsopt list` shows it: `{"cycles": [...], "engines": [...],
/// "batteries": [...]}`, each item a dict of name, file and provenance.
#[pyfunction]
pub fn bundled(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("cycles", listed(py, data::CYCLES)?)?;
    let engines: Vec<Bundled> = data::ENGINES.iter().map(|(e, _)| *e).collect();
    d.set_item("engines", listed(py, &engines)?)?;
    d.set_item("batteries", listed(py, data::BATTERIES)?)?;
    Ok(d)
}
