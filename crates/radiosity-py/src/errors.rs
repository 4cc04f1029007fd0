//! Library errors as Python exceptions. The classes live in `radiosity/errors.py` (so that they
//! can derive from both `RadiosityError` and a built-in such as `ValueError`); their text is the
//! core error's `Display`, the message the CLI prints (file:line:col, message, hint).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::{Error, SceneError};

fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("radiosity.errors")?.getattr(name)
}

fn raise(py: Python<'_>, name: &str, text: String, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let exc = class(py, name)?.call1((text,))?;
        for (k, v) in attrs {
            exc.setattr(*k, v)?;
        }
        Ok(PyErr::from_value(exc))
    })();
    made.unwrap_or_else(|e| e)
}

/// The Python exception for a scene error, with its parts as attributes.
pub fn scene_error(py: Python<'_>, e: &SceneError) -> PyErr {
    let opt_str = |s: &Option<String>| s.as_ref().map(|s| s.into_pyobject(py).unwrap().into_any().unbind());
    let none = || py.None();
    let attrs: Vec<(&str, Py<PyAny>)> = vec![
        ("file", e.file.clone().into_pyobject(py).unwrap().into_any().unbind()),
        ("line", e.line.into_pyobject(py).unwrap().into_any().unbind()),
        ("column", e.column.into_pyobject(py).unwrap().into_any().unbind()),
        (
            "message",
            e.message.clone().into_pyobject(py).unwrap().into_any().unbind(),
        ),
        ("hint", opt_str(&e.hint).unwrap_or_else(none)),
        ("source_text", opt_str(&e.source_text).unwrap_or_else(none)),
        (
            "span",
            match &e.span {
                Some(s) => (s.start, s.end).into_pyobject(py).unwrap().into_any().unbind(),
                None => none(),
            },
        ),
    ];
    raise(py, "SceneError", e.to_string(), &attrs)
}

/// The Python exception for any library error.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let text = e.to_string();
    let s = |v: &str| v.into_pyobject(py).unwrap().into_any().unbind();
    match &e {
        Error::Scene(se) => scene_error(py, se),
        Error::Object { object, message, hint } => raise(
            py,
            "ObjectError",
            text,
            &[("object", s(object)), ("message", s(message)), ("hint", s(hint))],
        ),
        Error::Solver { message, hint } => {
            raise(py, "SolverError", text, &[("message", s(message)), ("hint", s(hint))])
        }
        Error::Io { path, message, source } => file_error(py, text, path, message, source.as_ref()),
        Error::Invalid { message, hint } => raise(
            py,
            "InvalidArgument",
            text,
            &[("message", s(message)), ("hint", s(hint))],
        ),
        Error::NonFinite {
            stage,
            place,
            value,
            hint,
            ..
        } => {
            let message = format!("{stage}: {place} is {value}, not a finite number");
            raise(py, "SolverError", text, &[("message", s(&message)), ("hint", s(hint))])
        }
        Error::Cancelled => raise(py, "Cancelled", text, &[]),
    }
}

/// A `FileError` built as an `OSError` is: `errno`, `strerror` (the system's message, without
/// Rust's " (os error N)") and `filename`, with the whole message as its text.
fn file_error(
    py: Python<'_>,
    text: String,
    path: &std::path::Path,
    message: &str,
    source: Option<&std::io::Error>,
) -> PyErr {
    let errno = source.and_then(std::io::Error::raw_os_error);
    let strerror = errno.map(|n| {
        let words = std::io::Error::from_raw_os_error(n).to_string();
        let suffix = format!(" (os error {n})");
        words.strip_suffix(&suffix).unwrap_or(&words).to_string()
    });
    let made = (|| -> PyResult<PyErr> {
        let exc = class(py, "FileError")?.call1((text, errno, strerror, path.display().to_string()))?;
        exc.setattr("message", message)?;
        Ok(PyErr::from_value(exc))
    })();
    made.unwrap_or_else(|e| e)
}

/// An `InvalidArgument` raised by the bindings themselves (a wrong keyword value).
pub fn invalid(py: Python<'_>, message: String, hint: &str) -> PyErr {
    to_py(
        py,
        Error::Invalid {
            message,
            hint: hint.into(),
        },
    )
}

/// Keyword arguments as (key, value) pairs, in the order given.
pub fn kwargs_pairs<'py>(kw: Option<&Bound<'py, PyDict>>) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let mut out = Vec::new();
    if let Some(kw) = kw {
        for (k, v) in kw.iter() {
            out.push((k.extract::<String>()?, v));
        }
    }
    Ok(out)
}
