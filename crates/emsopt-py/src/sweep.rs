//! `emsopt.sweep()`: the points of a sweep file's `[axes]`, `points` or `[design]`, run in
//! memory through `emsopt_io::sweep`, with its checks and its numbers.

use crate::errors;
use crate::run::strategies_of;
use crate::scenario::PyScenario;
use crate::values;
use crate::watch::detached;
use emsopt_io::sweep::{self as sweeps, Sweep};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Runs a sweep of `base` (the bundled default when `None`) over `axes` (a dict of dotted
/// key to a list of values: the full factorial, the last key fastest) or `points` (a list
/// of dicts of dotted key to value) or `design` (a sweep file's `[design]` as a dict:
/// sampler, count, seed, ranges), on `threads` threads (default: one per core). Returns
/// the joined table as JSON text: a list of rows, one per point and strategy, as
/// `results.csv`. Every (key, value) is checked before any point runs.
#[pyfunction]
#[pyo3(signature = (base = None, axes = None, points = None, strategies = None, threads = None, progress = None, design = None))]
// The arguments are Python's keyword arguments, each optional.
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    base: Option<&PyScenario>,
    axes: Option<&Bound<'_, PyDict>>,
    points: Option<&Bound<'_, PyList>>,
    strategies: Option<Vec<String>>,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
    design: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let base = base.cloned().unwrap_or_else(PyScenario::bundled_default);
    let strategies = strategies.map(|n| strategies_of(&n)).transpose()?;
    let axes = axes.map(|a| values::to_table("axes", a)).transpose()?;
    let points = points
        .map(|list| {
            list.iter()
                .enumerate()
                .map(|(i, p)| {
                    let d = p.cast::<PyDict>().map_err(|_| {
                        pyo3::exceptions::PyTypeError::new_err(format!(
                            "points[{i}]: expected a dict of scenario key to value, e.g. {{\"battery.capacity_ah\": 40}}"
                        ))
                    })?;
                    values::to_table(&format!("points[{i}]"), d)
                })
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()?;
    let label = format!("sweep of {}", base.label);
    let sw = match design {
        Some(_) if axes.is_some() || points.is_some() => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{label}: design with axes or points: give one"
            )))
        }
        Some(d) => {
            let design: emsopt_io::design::Design =
                toml::Value::Table(values::to_table("design", d)?)
                    .try_into()
                    .map_err(|e: toml::de::Error| {
                        pyo3::exceptions::PyValueError::new_err(format!(
                            "{label}: design: {}",
                            e.message()
                        ))
                    })?;
            Sweep::sampled(
                &label,
                base.scenario,
                &base.base,
                strategies.as_deref(),
                &design,
            )
        }
        None => Sweep::new(
            &label,
            base.scenario,
            &base.base,
            strategies.as_deref(),
            axes.as_ref(),
            points.as_deref(),
        ),
    }
    .map_err(errors::io)?;
    let records =
        detached(py, progress, |w| sweeps::run_in_memory(&sw, threads, w))?.map_err(errors::io)?;
    let (head, rows) = sweeps::result_table(&sw.axes, &records);
    let rows: Vec<serde_json::Value> = rows
        .into_iter()
        .map(|r| serde_json::Value::Object(head.iter().cloned().zip(r).collect()))
        .collect();
    Ok(serde_json::Value::Array(rows).to_string())
}
