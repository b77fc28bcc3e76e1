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
///
/// With `out`, the sweep runs into that folder as `emsopt sweep --out` does: each point's
/// record appended as it finishes, the finished points of an earlier run of the same sweep
/// skipped (a sweep grown over the same base keeps its finished points), a folder of
/// another base refused unless `fresh`; `shard` ("K/N", "auto", "auto/N") runs one shard.
/// The folder then holds `results.jsonl`, `results.csv`, `sweep_summary.json` and the
/// figures, and the rows returned are its `results.csv`'s.
#[pyfunction]
#[pyo3(signature = (base = None, axes = None, points = None, strategies = None, threads = None, progress = None, design = None, out = None, shard = None, fresh = false))]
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
    out: Option<std::path::PathBuf>,
    shard: Option<String>,
    fresh: bool,
) -> PyResult<String> {
    if out.is_none() && (shard.is_some() || fresh) {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "shard and fresh apply to a sweep into a folder: give out=DIR",
        ));
    }
    let shard = shard
        .map(|s| sweeps::parse_shard(&s).map_err(pyo3::exceptions::PyValueError::new_err))
        .transpose()?;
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
    let records = match out {
        None => detached(py, progress, |w| sweeps::run_in_memory(&sw, threads, w))?
            .map_err(errors::io)?,
        Some(dir) => detached(py, progress, |w| {
            into_folder(&sw, &dir, shard, fresh, threads, w)
        })??,
    };
    Ok(rows_json(&sw.axes, &records))
}

/// The rows of [`sweeps::result_table`] as a JSON list of objects.
fn rows_json(axes: &[String], records: &[sweeps::PointRecord]) -> String {
    let (head, rows) = sweeps::result_table(axes, records);
    let rows: Vec<serde_json::Value> = rows
        .into_iter()
        .map(|r| serde_json::Value::Object(head.iter().cloned().zip(r).collect()))
        .collect();
    serde_json::Value::Array(rows).to_string()
}

/// The rows of a sweep folder's records (`results.jsonl`, exact), as `sweep` returns them:
/// a folder `emsopt sweep --out`, `emsopt sweep merge --out` or `sweep(out=...)` wrote, or
/// one still running (the points finished so far). The swept keys are the records' keys in
/// the order first met.
#[pyfunction]
pub fn read_sweep(dir: std::path::PathBuf) -> PyResult<String> {
    let path = dir.join(sweeps::RESULTS_JSONL);
    if !path.is_file() {
        return Err(errors::io(emsopt_io::Error::Io {
            path: path.display().to_string(),
            action: "no sweep results here: give the folder `emsopt sweep --out DIR` or `emsopt.sweep(out=DIR)` wrote",
            cause: std::io::ErrorKind::NotFound.into(),
        }));
    }
    let records = sweeps::load_records(&path, false).map_err(errors::io)?;
    let mut axes: Vec<String> = Vec::new();
    for r in &records {
        for k in r.params.keys() {
            if !axes.contains(k) {
                axes.push(k.clone());
            }
        }
    }
    Ok(rows_json(&axes, &records))
}

/// The sweep run into `dir` (created if missing), as `emsopt sweep --out DIR` runs it; the
/// folder's records of the points run.
fn into_folder(
    sw: &Sweep,
    dir: &std::path::Path,
    shard: Option<(usize, usize)>,
    fresh: bool,
    threads: Option<usize>,
    watch: &dyn emsopt_core::progress::Progress,
) -> PyResult<Vec<sweeps::PointRecord>> {
    let points = sweeps::points_of(sw, shard);
    let done = sweeps::on_threads(&sw.label, threads, || {
        sweeps::run_into(sw, &points, dir, fresh, watch, &mut |_| {})
    })
    .map_err(errors::io)?;
    emsopt_report::write_sweep_figures(dir, &done.collated.digest).map_err(errors::report)?;
    let records = sweeps::finished_records(&points, dir).map_err(errors::io);
    drop(done);
    records
}
