//! `repose`: the hollow-cylinder angle-of-repose test, as `clumpdem repose --json` runs it.

use std::path::PathBuf;

use clumpdem::config::{load, merge, read_text, to_toml, Config};
use clumpdem::experiments::repose::{load_clump, ReposeConfig};
use clumpdem::study::replicates::run_replicates;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use toml::{Table, Value};

use crate::convert::{interruptible, overrides_table, to_toml as py_to_toml, value_error};

/// The effective repose config: the defaults, then `config` (a TOML path or a dict), then the
/// dotted `overrides`, checked; errors name the input and the field.
fn resolve(
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<ReposeConfig> {
    let role = ReposeConfig::ROLE;
    let mut merged = Value::Table(Table::new());
    let mut source = role.to_string();
    match config {
        None => {}
        Some(c) if c.is_instance_of::<PyDict>() => {
            merge(&mut merged, py_to_toml(c, "")?);
            source = format!("{role} (dict)");
        }
        Some(c) => {
            let path: PathBuf = c
                .extract()
                .map_err(|_| value_error("config: expected a TOML file path or a dict"))?;
            let text = read_text(role, &path).map_err(value_error)?;
            source = format!("{role} {}", path.display());
            let table: Table = text
                .parse()
                .map_err(|e| value_error(format!("{source}: {e}")))?;
            merge(&mut merged, Value::Table(table));
        }
    }
    if let Some(o) = overrides.filter(|o| !o.is_empty()) {
        merge(&mut merged, overrides_table(o)?);
        source.push_str(" with overrides");
    }
    let text = to_toml(&merged).map_err(value_error)?;
    let cfg: ReposeConfig =
        load(&ReposeConfig::default(), Some(&text), &[], &source).map_err(value_error)?;
    cfg.validate().map_err(value_error)?;
    Ok(cfg)
}

/// A count of at least 1, or an error naming `name`.
fn at_least_one(name: &str, n: usize) -> PyResult<usize> {
    match n {
        0 => Err(value_error(format!(
            "invalid `{name}` = 0: allowed [1, inf)"
        ))),
        _ => Ok(n),
    }
}

/// Run the repose test; returns the JSON `clumpdem repose --json` prints.
#[pyfunction]
#[pyo3(signature = (config=None, overrides=None, replicates=1, threads=2, out=None))]
pub fn repose_json(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
    replicates: usize,
    threads: usize,
    out: Option<PathBuf>,
) -> PyResult<String> {
    let cfg = resolve(config, overrides)?;
    let replicates = at_least_one("replicates", replicates)?;
    let threads = at_least_one("threads", threads)?;
    let clump = load_clump(&cfg).map_err(value_error)?;
    let summary = interruptible(py, || {
        run_replicates(&cfg, &clump, replicates, threads, out.as_deref())
    })?;
    serde_json::to_string(&summary).map_err(value_error)
}

/// The effective repose config as TOML (what `clumpdem repose --print-config` prints).
#[pyfunction]
#[pyo3(signature = (config=None, overrides=None))]
pub fn repose_config(
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    to_toml(&resolve(config, overrides)?).map_err(value_error)
}
