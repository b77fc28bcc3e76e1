//! Python values to TOML values and back: scenario keys (`with_values`), sweep axes and
//! points, vehicles given as dicts.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `v` as a TOML value; `key` names it in the error. `bool`, `int`, `float` (and NumPy's
/// scalars), `str`, lists and tuples of them, and dicts with string keys.
pub fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyTypeError::new_err(format!("{key} = {v}: the integer does not fit in 64 bits"))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_table(key, d)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| to_toml(&format!("{key}[{i}]"), &x?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // NumPy scalars and arrays: an integer type has `__index__`, a float type `__float__`,
    // an array `tolist`.
    if v.hasattr("tolist")? && v.hasattr("ndim")? && v.getattr("ndim")?.extract::<usize>()? > 0 {
        return to_toml(key, &v.call_method0("tolist")?);
    }
    if v.hasattr("__index__")? {
        if let Ok(i) = v.call_method0("__index__")?.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    if v.hasattr("__float__")? {
        return Ok(toml::Value::Float(v.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} cannot be a scenario value; give a bool, int, float, str, list or dict",
        v.get_type().name()?
    )))
}

/// A dict with string keys as a TOML table.
pub fn to_table(key: &str, d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{key}: the keys of a table must be strings, not {k}"
            ))
        })?;
        let name = if key.is_empty() {
            k.clone()
        } else {
            format!("{key}.{k}")
        };
        t.insert(k, to_toml(&name, &v)?);
    }
    Ok(t)
}

/// `(dotted key, value)` pairs of a dict, in its order.
pub fn to_pairs(d: &Bound<'_, PyDict>) -> PyResult<Vec<(String, toml::Value)>> {
    d.iter()
        .map(|(k, v)| {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("keys must be dotted scenario keys (str), not {k}"))
            })?;
            let v = to_toml(&k, &v)?;
            Ok((k, v))
        })
        .collect()
}

/// A TOML value as a Python value.
pub fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}
