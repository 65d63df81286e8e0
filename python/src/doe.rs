//! `doe.fit`: fit a designed experiment's table (main effects for Plackett-Burman, the full
//! quadratic with ANOVA for Box-Behnken and central composite), as `clumpdem doe fit --json`.

use clumpdem::study::doe::{fit_design, Columns, DesignData, DesignKind};
use pyo3::prelude::*;

use crate::convert::value_error;

/// Fit the CSV `text` (named `source` in errors) as a design `design` (`pb`, `bbd`, `ccd`);
/// returns the JSON of `clumpdem doe fit --json`.
#[pyfunction]
#[pyo3(signature = (text, source, design, response=None, factors=None))]
pub fn fit_json(
    text: &str,
    source: &str,
    design: &str,
    response: Option<String>,
    factors: Option<Vec<String>>,
) -> PyResult<String> {
    let kind: DesignKind = design.parse().map_err(value_error)?;
    let columns = Columns { response, factors };
    let data = DesignData::from_csv_str(text, source, &columns).map_err(value_error)?;
    let fit = fit_design(kind, &data).map_err(value_error)?;
    let mut v = serde_json::to_value(&fit).map_err(value_error)?;
    v["design"] = serde_json::json!(design_name(kind));
    serde_json::to_string(&v).map_err(value_error)
}

/// The short name of a design, as `--design` takes it.
fn design_name(k: DesignKind) -> &'static str {
    match k {
        DesignKind::PlackettBurman => "pb",
        DesignKind::BoxBehnken => "bbd",
        DesignKind::CentralComposite => "ccd",
    }
}
