//! The measured-data format: a long CSV, one row per observation.
//!
//! Columns: `experiment`, one column per condition named after its config field with the SI
//! unit in the name (`cylinder_diameter_m`, `lift_speed_m_s`, `seeds`, `spheres`, `surface`,
//! `drop_height_m`, `rotation_speed_rad_s`, `tilt_rate_deg_s`, ...), `replicate`, `observable`,
//! `value`, `unit`, and optionally `uncertainty` (one standard deviation, in `unit`) and
//! `method` (how the observable was measured: [`crate::experiments::lab::METHODS`]; empty: the
//! diagnose config's `[methods]`, else the observable's default). An empty condition cell
//! means "as the config has it". Observable names and units are fixed
//! ([`crate::experiments::lab::OBSERVABLES`]). Lines starting with `#` are comments.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::experiments::lab::{method_key, observable, Conditions};
use crate::table::Table;

/// The fixed columns (every other column is a condition).
pub const FIXED_COLUMNS: &[&str] = &[
    "experiment",
    "replicate",
    "observable",
    "value",
    "unit",
    "uncertainty",
    "method",
];

/// One observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Experiment name (`repose`, `inclined_sliding`, ...).
    pub experiment: String,
    /// Conditions given on this row (missing ones take the config's values).
    pub conditions: Conditions,
    /// Replicate number.
    pub replicate: u32,
    /// Observable name.
    pub observable: String,
    /// Value in `unit`.
    pub value: f64,
    /// Unit as written.
    pub unit: String,
    /// One standard deviation of the measurement (in `unit`), if known.
    pub uncertainty: Option<f64>,
    /// How it was measured (None: the observable's default method).
    pub method: Option<String>,
}

impl Observation {
    /// The run this observation comes from: experiment and conditions.
    pub fn run_key(&self) -> RunKey {
        RunKey {
            experiment: self.experiment.clone(),
            conditions: self.conditions.clone(),
        }
    }

    /// The key of the lab run's output that this observation is compared with: the
    /// observable by its method ([`method_key`]; a method checked when read).
    pub fn prediction_key(&self) -> String {
        method_key(&self.observable, self.method.as_deref())
            .unwrap_or_else(|_| self.observable.clone())
    }
}

/// One simulated run: an experiment at its conditions.
#[derive(
    Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct RunKey {
    /// Experiment name.
    pub experiment: String,
    /// Conditions.
    pub conditions: Conditions,
}

impl RunKey {
    /// A short label, e.g. `repose[lift_speed_m_s=0.05]`.
    pub fn label(&self) -> String {
        let c: Vec<String> = self
            .conditions
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        match c.is_empty() {
            true => self.experiment.clone(),
            false => format!("{}[{}]", self.experiment, c.join(",")),
        }
    }
}

/// A measured data set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeasuredData {
    /// Condition columns in file order.
    pub condition_names: Vec<String>,
    /// The observations in file order.
    pub rows: Vec<Observation>,
}

impl MeasuredData {
    /// The distinct runs, sorted.
    pub fn runs(&self) -> Vec<RunKey> {
        let mut k: Vec<RunKey> = self.rows.iter().map(Observation::run_key).collect();
        k.sort();
        k.dedup();
        k
    }

    /// Read a file (errors name the file, line and column).
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| Error::file("measured data", p, e))?;
        Self::parse(&text, &p.display().to_string())
    }

    /// Parse CSV text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self> {
        let t = Table::parse(text, source)?;
        let (ie, ir, io, iv, iu) = (
            t.require("experiment")?,
            t.require("replicate")?,
            t.require("observable")?,
            t.require("value")?,
            t.require("unit")?,
        );
        let iunc = t.column("uncertainty");
        let imethod = t.column("method");
        let conds: Vec<(usize, String)> = t
            .header
            .iter()
            .enumerate()
            .filter(|(_, h)| !FIXED_COLUMNS.contains(&h.as_str()))
            .map(|(i, h)| (i, h.clone()))
            .collect();
        let mut rows = vec![];
        for rec in &t.rows {
            let cell = |i: usize| t.cell(rec, i).to_string();
            let name = cell(io);
            let spec =
                observable(&name).map_err(|e| Error::invalid(format!("{}: {e}", t.at(rec, io))))?;
            let experiment = cell(ie);
            if experiment != spec.experiment {
                return Err(Error::invalid(format!(
                    "{}: observable `{name}` belongs to experiment `{}`, not `{experiment}`",
                    t.at(rec, ie),
                    spec.experiment
                )));
            }
            let unit = cell(iu);
            if unit != spec.unit {
                return Err(Error::invalid(format!(
                    "{}: `{name}` is in `{}`, not `{unit}`",
                    t.at(rec, iu),
                    spec.unit
                )));
            }
            let replicate = cell(ir).parse::<u32>().map_err(|_| {
                Error::invalid(format!(
                    "{}: \"{}\" is not a replicate number",
                    t.at(rec, ir),
                    cell(ir)
                ))
            })?;
            let value = t.number(rec, iv)?;
            let uncertainty = match iunc.filter(|&i| !t.cell(rec, i).is_empty()) {
                Some(i) => Some(t.number(rec, i)?).filter(|u| *u > 0.0),
                None => None,
            };
            let method = imethod.map(cell).filter(|s| !s.is_empty());
            if let Some(m) = &method {
                method_key(&name, Some(m))
                    .map_err(|e| Error::invalid(format!("{}: {e}", t.at(rec, imethod.unwrap()))))?;
            }
            let conditions: BTreeMap<String, String> = conds
                .iter()
                .map(|(i, h)| (h.clone(), cell(*i)))
                .filter(|(_, v)| !v.is_empty())
                .collect();
            rows.push(Observation {
                experiment,
                conditions,
                replicate,
                observable: name,
                value,
                unit,
                uncertainty,
                method,
            });
        }
        if rows.is_empty() {
            return Err(Error::invalid(format!("{source}: no observations")));
        }
        Ok(MeasuredData {
            condition_names: conds.into_iter().map(|c| c.1).collect(),
            rows,
        })
    }

    /// The data with every row that names no method given the method `defaults` has for its
    /// observable (observable name to method name); an unknown method is an error naming
    /// `methods.<observable>` and the allowed names.
    pub fn with_methods(&self, defaults: &BTreeMap<String, String>) -> Result<Self> {
        for (obs, m) in defaults {
            observable(obs).map_err(|e| Error::invalid(format!("methods: {e}")))?;
            method_key(obs, Some(m)).map_err(|e| Error::invalid(format!("methods.{obs}: {e}")))?;
        }
        let mut out = self.clone();
        for r in out.rows.iter_mut().filter(|r| r.method.is_none()) {
            r.method = defaults.get(&r.observable).cloned();
        }
        Ok(out)
    }

    /// Write as CSV (condition columns: every condition any row uses, sorted).
    pub fn to_csv(&self) -> String {
        let mut names: Vec<String> = self
            .rows
            .iter()
            .flat_map(|r| r.conditions.keys().cloned())
            .collect();
        names.sort();
        names.dedup();
        let mut out = String::from("experiment");
        for n in &names {
            out += &format!(",{n}");
        }
        out += ",replicate,observable,value,unit,uncertainty,method\n";
        for r in &self.rows {
            out += &r.experiment;
            for n in &names {
                out += &format!(",{}", r.conditions.get(n).map_or("", String::as_str));
            }
            let u = r.uncertainty.map_or(String::new(), |u| format!("{u:.6e}"));
            out += &format!(
                ",{},{},{:.6e},{},{u},{}\n",
                r.replicate,
                r.observable,
                r.value,
                r.unit,
                r.method.as_deref().unwrap_or("")
            );
        }
        out
    }
}
