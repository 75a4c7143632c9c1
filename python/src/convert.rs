//! Between Python and the library: errors as `rendeq.Error` with the
//! command line's message, settings' names as the CLI spells them, JSON
//! reports as Python objects, and Python dicts as scene-file TOML.

use clap::ValueEnum;
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::Error;

/// A library error as `rendeq.Error`, with the chain of causes the CLI
/// prints after `error:` (file, line, entry, what is wrong).
pub fn to_py(e: anyhow::Error) -> PyErr {
    Error::new_err(format!("{e:#}"))
}

/// `?` for the library's results.
pub trait OrRaise<T> {
    fn or_raise(self) -> PyResult<T>;
}

impl<T> OrRaise<T> for anyhow::Result<T> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// A `rendeq.Error` with this message.
pub fn error(message: impl Into<String>) -> PyErr {
    Error::new_err(message.into())
}

/// One of a setting's values, by the name the command line gives it
/// (`"mis"`, `"phong"`, ...).
pub fn parse_enum<T: ValueEnum>(keyword: &str, s: &str) -> PyResult<T> {
    T::from_str(s, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value())
            .map(|p| format!("\"{}\"", p.get_name()))
            .collect();
        error(format!(
            "{keyword} must be one of {}, got \"{s}\"",
            names.join(", ")
        ))
    })
}

/// [`parse_enum`] of an optional keyword.
pub fn parse_opt<T: ValueEnum>(keyword: &str, s: Option<&str>) -> PyResult<Option<T>> {
    s.map(|s| parse_enum(keyword, s)).transpose()
}

/// A JSON report (what the CLI's `--json` writes) as dicts, lists, str,
/// int, float, bool and None.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py)?,
            (None, Some(u)) => u.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(o) => {
            let dict = PyDict::new(py);
            for (k, x) in o {
                dict.set_item(k, json_to_py(py, x)?)?;
            }
            dict.into_any()
        }
    })
}

/// A serialisable report as Python objects.
pub fn report_to_py<'py>(
    py: Python<'py>,
    r: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let v =
        serde_json::to_value(r).map_err(|e| error(format!("cannot convert the report: {e}")))?;
    json_to_py(py, &v)
}

/// A Python value of a scene dict as TOML: dicts are tables, lists and
/// tuples arrays, and `bool`, `int`, `float`, `str` and path-like objects
/// the scalars; `at` names the entry in messages (`shape[2].material`).
pub fn py_to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    // bool before int: Python's bool is an int
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj.extract().map_err(|_| {
            error(format!(
                "Scene.from_dict: {at} = {obj} does not fit in 64 bits"
            ))
        })?;
        return Ok(toml::Value::Integer(i));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::map::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                error(format!(
                    "Scene.from_dict: {at} has the key {k}, which is not a str"
                ))
            })?;
            let inner = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            // None leaves the entry out, as a missing key
            if !v.is_none() {
                table.insert(key, py_to_toml(&v, &inner)?);
            }
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, x)| py_to_toml(x, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if obj.hasattr("__fspath__")? {
        let path: String = obj.call_method0("__fspath__")?.extract()?;
        return Ok(toml::Value::String(path));
    }
    // numpy scalars and other numbers
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(error(format!(
        "Scene.from_dict: {at} is a {}, which a scene file cannot hold (use dict, list, str, int, float or bool)",
        obj.get_type().name()?
    )))
}
