//! Python values ↔ TOML values, for scenes built in Python: numbers, booleans, strings and
//! paths, sequences (lists, tuples, numpy arrays) and dicts map to their TOML counterparts, so a
//! keyword argument means exactly what the same key means in a scene file.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::Value;

/// Converts `v` (given for `key`, named in errors) to a TOML value.
pub fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(Value::Integer(i)),
            Err(_) => Err(PyTypeError::new_err(format!(
                "`{key}`: the integer {v} does not fit in 64 bits"
            ))),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("`{key}`: dict keys must be strings")))?;
            if item.is_none() {
                continue;
            }
            let sub = format!("{key}.{k}");
            t.insert(k, to_toml(&sub, &item)?);
        }
        return Ok(Value::Table(t));
    }
    let py = v.py();
    // os.PathLike (pathlib.Path) → its string
    if let Ok(fspath) = py.import("os").and_then(|os| os.getattr("fspath")) {
        if v.hasattr("__fspath__")? {
            return Ok(Value::String(fspath.call1((v,))?.extract()?));
        }
    }
    // numpy arrays and scalars: through tolist() / item()
    if v.hasattr("tolist")? && v.hasattr("dtype")? {
        let plain = v.call_method0("tolist")?;
        return to_toml(key, &plain);
    }
    if v.is_instance_of::<PyList>()
        || v.is_instance_of::<PyTuple>()
        || v.hasattr("__len__")? && v.hasattr("__getitem__")?
    {
        let mut items = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            items.push(to_toml(&format!("{key}[{i}]"), &item?)?);
        }
        return Ok(Value::Array(items));
    }
    if v.hasattr("__index__")? {
        return to_toml(key, &v.call_method0("__index__")?);
    }
    if v.hasattr("__float__")? {
        return Ok(Value::Float(v.call_method0("__float__")?.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "`{key}`: cannot use a value of type {} in a scene (give numbers, booleans, strings, lists or dicts)",
        v.get_type().name()?
    )))
}

/// Converts a TOML value to plain Python objects (dicts, lists, numbers, strings).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for item in a {
                l.append(to_py(py, item)?)?;
            }
            l.into_any()
        }
        Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

/// A TOML table as a Python dict.
pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}
