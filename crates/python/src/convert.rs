//! Conversions between Python objects and the library crates' types: dicts to TOML (scenario,
//! meta and `[diagnosis]` tables), JSON and TOML values to Python, columns to numpy arrays,
//! and where a scenario or meta comes from (a path, TOML text or a dict).

use crate::errors::{self, Class};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;
use wheeldiag_session::diagnosis::Event;

/// Where a scenario or a meta comes from.
pub enum Source {
    /// A file.
    Path(PathBuf),
    /// TOML text.
    Text(String),
    /// A dict, as a TOML table.
    Table(toml::Table),
}

/// What `obj` is: a dict, TOML text (a string with a newline or `=`), or a path (a string
/// or an `os.PathLike`). `what` names the argument in errors.
pub fn source(obj: &Bound<'_, PyAny>, what: &str, class: Class) -> PyResult<Source> {
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Source::Table(dict_to_table(d, what, class)?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?.into_owned();
        return Ok(if s.contains('\n') || s.contains('=') {
            Source::Text(s)
        } else {
            Source::Path(PathBuf::from(s))
        });
    }
    match obj.extract::<PathBuf>() {
        Ok(p) => Ok(Source::Path(p)),
        Err(_) => Err(errors::input(
            class,
            format!(
                "{what}: expected a path, a TOML string or a dict, got {}",
                type_name(obj)
            ),
        )),
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A dict as a TOML table (keys as strings); `path` names it in errors.
pub fn dict_to_table(d: &Bound<'_, PyDict>, path: &str, class: Class) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key = k.str()?.to_cow()?.into_owned();
        let sub = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        if v.is_none() {
            continue;
        }
        t.insert(key, to_toml(&v, &sub, class)?);
    }
    Ok(t)
}

/// A Python value as a TOML value: dict, list or tuple (or anything with `tolist`, as numpy
/// arrays), bool, int, float (and numpy scalars), str.
pub fn to_toml(v: &Bound<'_, PyAny>, path: &str, class: Class) -> PyResult<toml::Value> {
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(dict_to_table(d, path, class)?));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            errors::input(class, format!("`{path}`: integer out of range"))
        })?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| to_toml(&x?, &format!("{path}[{i}]"), class))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // numpy scalars and arrays: their Python equivalents.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_toml(&plain, path, class);
        }
    }
    Err(errors::input(
        class,
        format!("`{path}`: a {} cannot be written in TOML", type_name(v)),
    ))
}

/// A TOML value as a Python value.
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => PyFloat::new(py, *x).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

/// A TOML table as a dict.
pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, toml_to_py(py, v)?)?;
    }
    Ok(d)
}

/// A serialisable value (a `diagnosis.json`, a `metrics.json`) as Python objects, through
/// its JSON text and Python's `json.loads`: the fields keep their order (the file's), and the
/// numbers their exact values (serde_json writes the shortest text that reads back exactly).
pub fn serde_to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| errors::input(Class::Recording, format!("cannot convert to JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// An event as the dict of `diagnosis.json` (`candidates` only for `unknown`; `dem`, the DTC
/// status extension, when known; `plausibility`, the checks that raised it, if any).
pub fn event_dict<'py>(py: Python<'py>, e: &Event) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("fault", &e.fault)?;
    d.set_item("tolerable", e.tolerable)?;
    d.set_item("detected_at", e.detected_at)?;
    d.set_item("cleared_at", e.cleared_at)?;
    d.set_item("residuals", &e.residuals)?;
    if let Some(c) = &e.candidates {
        d.set_item("candidates", c)?;
    }
    if let Some(dem) = &e.dem {
        d.set_item("dem", serde_to_py(py, dem)?)?;
    }
    if let Some(p) = &e.plausibility {
        d.set_item("plausibility", p)?;
    }
    Ok(d)
}

/// Named columns as a dict of numpy arrays.
pub fn columns_dict<'py>(
    py: Python<'py>,
    columns: Vec<(&'static str, Vec<f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in columns {
        d.set_item(name, PyArray1::from_vec(py, values))?;
    }
    Ok(d)
}
