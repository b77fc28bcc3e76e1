//! `emsopt.Scenario`: a scenario with where it came from (its label in messages and the
//! folder its data paths are relative to). Immutable: `with_values` returns a new one.

use crate::errors;
use crate::values;
use emsopt_io::scenario::Scenario;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// The label the CLI gives the bundled default.
pub const DEFAULT_LABEL: &str = "bundled default scenario";

/// A scenario: every section of the TOML format, each key defaulted as in `emsopt scenario
/// show`.
#[pyclass(module = "emsopt._native", name = "Scenario", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub scenario: Scenario,
    /// Names it in errors and outputs: the file as given, or the CLI's label of the default.
    pub label: String,
    /// Folder its relative data paths are read from.
    pub base: PathBuf,
}

/// The inverse of `Scenario.__reduce__`: the scenario of `toml`, labelled and based as it
/// was. Its data files are read when it runs, not here (a pickle may travel to a worker
/// before its files do). Not public API (pickle calls it).
#[pyfunction]
pub fn _restore_scenario(toml: &str, label: String, base: PathBuf) -> PyResult<PyScenario> {
    Ok(PyScenario {
        scenario: Scenario::parse(&label, toml).map_err(errors::io)?,
        label,
        base,
    })
}

impl PyScenario {
    /// A scenario from the sections of a dict or JSON object, through the TOML parser (its
    /// checks and messages), then checked as a run would.
    fn from_table(t: toml::Table, label: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let text = toml::to_string(&t).map_err(|e| errors::scenario(label, e))?;
        let made = PyScenario {
            scenario: Scenario::parse(label, &text).map_err(errors::io)?,
            label: label.into(),
            base: base_dir.unwrap_or_else(|| PathBuf::from(".")),
        };
        made.check()?;
        Ok(made)
    }

    /// The bundled default scenario, labelled as the CLI labels it.
    pub fn bundled_default() -> Self {
        PyScenario {
            scenario: Scenario::default(),
            label: DEFAULT_LABEL.into(),
            base: PathBuf::from("."),
        }
    }

    /// Checks the scenario as a run would, before any strategy: data files read, every
    /// value checked by the model.
    pub fn check(&self) -> PyResult<()> {
        self.scenario
            .build(&self.label, &self.base)
            .map(|_| ())
            .map_err(errors::io)
    }
}

#[pymethods]
impl PyScenario {
    /// The bundled default scenario (the paper's setting on public data).
    #[staticmethod]
    fn default() -> Self {
        Self::bundled_default()
    }

    /// A scenario from a TOML file (a path, or a str ending in `.toml` with no line break)
    /// or from TOML text; keys left out take the default scenario's values. Relative data
    /// paths are read from the file's folder, or from `base_dir` (default: the current
    /// folder) for text. The scenario is checked as a run would check it.
    #[staticmethod]
    #[pyo3(signature = (source, base_dir = None))]
    fn from_toml(source: &Bound<'_, PyAny>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let path: Option<PathBuf> = if let Ok(s) = source.extract::<String>() {
            (s.trim_end().ends_with(".toml") && !s.contains('\n'))
                .then(|| PathBuf::from(s.trim_end()))
        } else {
            Some(source.extract::<PathBuf>()?)
        };
        let made = match path {
            Some(p) => {
                let scenario = Scenario::read(&p).map_err(errors::io)?;
                let base = base_dir
                    .unwrap_or_else(|| p.parent().map(Path::to_path_buf).unwrap_or_default());
                PyScenario {
                    scenario,
                    label: p.display().to_string(),
                    base,
                }
            }
            None => {
                let text: String = source.extract()?;
                let label = "scenario text";
                PyScenario {
                    scenario: Scenario::parse(label, &text).map_err(errors::io)?,
                    label: label.into(),
                    base: base_dir.unwrap_or_else(|| PathBuf::from(".")),
                }
            }
        };
        made.check()?;
        Ok(made)
    }

    /// The scenario as TOML, every key written out (what `emsopt scenario show` prints for
    /// a scenario without a vehicle file).
    fn to_toml(&self) -> String {
        self.scenario.to_toml()
    }

    /// The scenario as a dict of its sections (every key, as `to_toml` writes them).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t =
            toml::Table::try_from(&self.scenario).map_err(|e| errors::scenario(&self.label, e))?;
        values::from_toml(py, &toml::Value::Table(t))
    }

    /// A scenario from a dict of sections (as `to_dict` gives, or any part of it: keys left
    /// out take the default scenario's values), checked as `from_toml` checks text.
    #[staticmethod]
    #[pyo3(signature = (sections, base_dir = None))]
    fn from_dict(sections: &Bound<'_, PyDict>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let t = values::to_table("", sections)?;
        Self::from_table(t, "scenario dict", base_dir)
    }

    /// The scenario as JSON (the sections of `to_dict`).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.scenario).map_err(|e| errors::scenario(&self.label, e))
    }

    /// A scenario from JSON text of its sections, checked as `from_toml` checks text.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_json(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let label = "scenario JSON";
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| errors::scenario(label, e))?;
        let t = toml::Table::try_from(v).map_err(|e| {
            errors::scenario(
                label,
                format!("{e} (JSON null has no TOML value: leave the key out)"),
            )
        })?;
        Self::from_table(t, label, base_dir)
    }

    /// Pickles as its TOML, label and folder: the unpickled scenario is equal to this one.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let restore = py.import("emsopt._native")?.getattr("_restore_scenario")?;
        (
            restore,
            (
                self.scenario.to_toml(),
                self.label.clone(),
                self.base.clone(),
            ),
        )
            .into_pyobject(py)
            .map(Bound::into_any)
    }

    /// A new scenario with the dotted keys set, e.g. `{"battery.capacity_ah": 90}`: the keys
    /// of `emsopt scenario show` and of sweeps. Checked as a run would check it.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let pairs = values::to_pairs(values)?;
        let scenario = self
            .scenario
            .with_values(&self.label, &pairs)
            .map_err(errors::io)?;
        let made = PyScenario {
            scenario,
            label: self.label.clone(),
            base: self.base.clone(),
        };
        made.check()?;
        Ok(made)
    }

    /// The value of a dotted key, e.g. `"battery.capacity_ah"`, or a whole section.
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let t =
            toml::Table::try_from(&self.scenario).map_err(|e| errors::scenario(&self.label, e))?;
        let mut cur = &toml::Value::Table(t);
        for (i, part) in key.split('.').enumerate() {
            cur = match cur {
                toml::Value::Table(t) => t.get(part).ok_or_else(|| {
                    let known: Vec<&str> = t.keys().map(String::as_str).collect();
                    let at = key.split('.').take(i).collect::<Vec<_>>().join(".");
                    pyo3::exceptions::PyKeyError::new_err(format!(
                        "{key}: no `{part}` in {}; there are: {}",
                        if at.is_empty() {
                            "the scenario".into()
                        } else {
                            format!("`{at}`")
                        },
                        known.join(", ")
                    ))
                })?,
                _ => {
                    return Err(pyo3::exceptions::PyKeyError::new_err(format!(
                        "{key}: `{}` is a value, not a section",
                        key.split('.').take(i).collect::<Vec<_>>().join(".")
                    )))
                }
            };
        }
        values::from_toml(py, cur)
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.scenario.name.clone()
    }

    /// Where it came from: the file, or what the CLI calls the default.
    #[getter]
    fn label(&self) -> String {
        self.label.clone()
    }

    /// The folder its relative data paths are read from.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.base.clone()
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?} from {})", self.scenario.name, self.label)
    }
}
