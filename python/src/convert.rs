//! Python values to TOML values (configs given as dicts and dotted overrides), errors to
//! `ValueError`, and runs that release the GIL and stop on Ctrl-C.

use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::de::DeserializeOwned;
use toml::{Table, Value};

/// A clumpdem error as a Python `ValueError` with the same message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A Python value as TOML: bool, int, float, str, path, list or tuple, dict (str keys), and
/// NumPy scalars and arrays (through `tolist`). `key` names the value in errors.
pub fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<Value> {
    let bad = |why: &str| value_error(format!("`{key}`: {why}"));
    if v.is_none() {
        return Err(bad(
            "None has no TOML value; leave the key out for its default",
        ));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| bad("integer beyond 64 bits"))?;
        return Ok(Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut t = Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| bad("dict keys must be text"))?;
            let path = match key {
                "" => k.clone(),
                _ => format!("{key}.{k}"),
            };
            t.insert(k, to_toml(&x, &path)?);
        }
        return Ok(Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| to_toml(&x?, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    if v.hasattr("__fspath__")? {
        let p: std::path::PathBuf = v.extract()?;
        return Ok(Value::String(p.to_string_lossy().into_owned()));
    }
    if v.hasattr("tolist")? {
        return to_toml(&v.call_method0("tolist")?, key);
    }
    Err(bad(&format!(
        "a {} has no TOML value (use numbers, text, lists or dicts)",
        v.get_type().name()?
    )))
}

/// Dotted overrides (`{"cylinder.lift_speed": 0.05}`) as one nested TOML table.
pub fn overrides_table(overrides: &Bound<'_, PyDict>) -> PyResult<Value> {
    let mut root = Value::Table(Table::new());
    for (k, v) in overrides.iter() {
        let key: String = k.extract()?;
        let path: Vec<&str> = key.split('.').map(str::trim).collect();
        if path.iter().any(|p| p.is_empty()) {
            return Err(value_error(format!(
                "override `{key}`: empty key in the path"
            )));
        }
        let mut value = to_toml(&v, &key)?;
        for p in path.iter().rev() {
            value = Value::Table(Table::from_iter([(p.to_string(), value)]));
        }
        clumpdem::config::merge(&mut root, value);
    }
    Ok(root)
}

/// A `T` read from a Python dict; errors name `role` and the key.
pub fn from_dict<T: DeserializeOwned>(d: &Bound<'_, PyAny>, role: &str) -> PyResult<T> {
    let v = to_toml(d, "")?;
    if !v.is_table() {
        return Err(value_error(format!("{role}: expected a dict")));
    }
    clumpdem::config::from_value(v, role).map_err(value_error)
}

/// Run `work` on another thread with the GIL released; Ctrl-C (a pending signal) asks it to
/// stop through `clumpdem::stop` and raises `KeyboardInterrupt` once it has.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> clumpdem::Result<T> + Send,
) -> PyResult<T> {
    clumpdem::stop::withdraw();
    let (tx, mut rx) = channel();
    std::thread::scope(|s| {
        s.spawn(move || {
            let _ = tx.send(work());
        });
        loop {
            let (got, back) = py.allow_threads(move || {
                let got = rx.recv_timeout(Duration::from_millis(50));
                (got, rx)
            });
            rx = back;
            match got {
                Ok(r) => return r.map_err(value_error),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        clumpdem::stop::request();
                        py.allow_threads(move || {
                            let _ = rx.recv();
                        });
                        clumpdem::stop::withdraw();
                        return Err(e);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "the simulation thread ended without a result",
                    ))
                }
            }
        }
    })
}
