//! The virtual seed lab: the experiments a seed lab runs, each a config (serde, defaults,
//! `validate`) with a cheap size for tests and a full size for real use, each reporting its
//! observables under the fixed names of [`OBSERVABLES`].
//!
//! - `repose`: the hollow-cylinder angle of repose ([`crate::experiments::repose`]) at any
//!   cylinder diameter, lift speed, seed count and sphere count;
//! - `inclined_sliding`: a plate of bonded seeds on a plane tilted slowly until it slides;
//! - `inclined_rolling`: a single seed on a plane tilted slowly until it rolls;
//! - `drop`: a seed dropped flat onto a steel plate, rebound height over drop height;
//! - `drum`: a rotating drum, the dynamic angle of the bed (the flowing test);
//! - `sizing`: the caliper measurement of a sample of seeds, the spread of their length.
//!
//! Every experiment runs a [`LabModel`]: the seed, the materials, the interactions and the
//! contact options that the closed loop calibrates and extends with effects.

pub mod drop;
pub mod drum;
pub mod inclined;
pub mod model;
pub mod repose_lab;
pub mod sizing;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use model::{LabModel, SeedShape};

/// Conditions of one run: field name (SI units in the name) to value as written.
pub type Conditions = BTreeMap<String, String>;

/// One documented observable: name, unit, experiment, and the run-to-run scatter of the cheap
/// lab size (used as the model's share of a residual's uncertainty).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservableSpec {
    /// Fixed name.
    pub name: &'static str,
    /// Unit as written in the data.
    pub unit: &'static str,
    /// The experiment that reports it.
    pub experiment: &'static str,
    /// Typical scatter of one cheap run with another random seed, in `unit`.
    pub model_scatter: f64,
    /// What it is.
    pub doc: &'static str,
}

/// Every observable the lab reports (names fixed: measured files use them).
pub const OBSERVABLES: &[ObservableSpec] = &[
    ObservableSpec {
        name: "angle_of_repose",
        unit: "deg",
        experiment: "repose",
        model_scatter: 2.0,
        doc: "angle of repose of the pile, mean over views and flanks",
    },
    ObservableSpec {
        name: "pile_height",
        unit: "m",
        experiment: "repose",
        model_scatter: 2.0e-3,
        doc: "height of the pile above the plate",
    },
    ObservableSpec {
        name: "pile_base_radius",
        unit: "m",
        experiment: "repose",
        model_scatter: 4.0e-3,
        doc: "radius of the pile's base",
    },
    ObservableSpec {
        name: "seeds_lost",
        unit: "1",
        experiment: "repose",
        model_scatter: 2.0,
        doc: "seeds that left the plate",
    },
    ObservableSpec {
        name: "sliding_angle",
        unit: "deg",
        experiment: "inclined_sliding",
        model_scatter: 0.3,
        doc: "plane tilt at which a plate of bonded seeds starts to slide",
    },
    ObservableSpec {
        name: "rolling_angle",
        unit: "deg",
        experiment: "inclined_rolling",
        model_scatter: 0.3,
        doc: "plane tilt at which a single seed lying across the slope starts to roll",
    },
    ObservableSpec {
        name: "rebound_height_ratio",
        unit: "1",
        experiment: "drop",
        model_scatter: 0.01,
        doc: "rise of the centre of mass after the first impact over the drop height",
    },
    ObservableSpec {
        name: "drum_dynamic_angle",
        unit: "deg",
        experiment: "drum",
        model_scatter: 3.0,
        doc: "inclination of the flowing bed in a rotating drum, time-averaged",
    },
    ObservableSpec {
        name: "seed_length_cv",
        unit: "1",
        experiment: "sizing",
        model_scatter: 0.01,
        doc: "relative standard deviation of seed length over a caliper sample (~200 seeds)",
    },
];

/// The spec of an observable by name.
pub fn observable(name: &str) -> Result<&'static ObservableSpec> {
    OBSERVABLES.iter().find(|o| o.name == name).ok_or_else(|| {
        let known: Vec<&str> = OBSERVABLES.iter().map(|o| o.name).collect();
        Error::invalid(format!(
            "unknown observable `{name}` (known: {})",
            known.join(", ")
        ))
    })
}

/// One way a lab measures an observable: the data declare it (`method` column), the model
/// computes the same quantity the same way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodSpec {
    /// The observable.
    pub observable: &'static str,
    /// Method name as written in the data.
    pub name: &'static str,
    /// The method when the data name none.
    pub default: bool,
    /// What it is.
    pub doc: &'static str,
}

/// Every documented measurement method (an observable not listed has one, unnamed, method).
pub const METHODS: &[MethodSpec] = &[
    MethodSpec {
        observable: "angle_of_repose",
        name: "silhouette_fit",
        default: true,
        doc: "a line fitted to each flank of the top boundary of an orthographic silhouette, \
              mean over the `measure.azimuths` views (8, spread over 180 deg) and both flanks",
    },
    MethodSpec {
        observable: "angle_of_repose",
        name: "frontal_photo",
        default: false,
        doc: "the same fit on one frontal silhouette (the first view only, both flanks)",
    },
    MethodSpec {
        observable: "angle_of_repose",
        name: "cone_fit",
        default: false,
        doc: "a line h(rho) fitted to the height map of the pile's free surface against the \
              distance from the axis, mean over the azimuthal sectors",
    },
    MethodSpec {
        observable: "pile_base_radius",
        name: "silhouette_foot",
        default: true,
        doc: "where the flank lines of the silhouettes meet the plate: mean axis-to-toe distance",
    },
    MethodSpec {
        observable: "pile_base_radius",
        name: "r95_centres",
        default: false,
        doc: "the horizontal radius about the pile axis that holds 95 % of the seed centres",
    },
];

/// The key under which a lab run reports `observable` measured by `method` (the observable's
/// name for its default method, `observable@method` for another); unknown methods are errors
/// that list the allowed names.
pub fn method_key(observable: &str, method: Option<&str>) -> Result<String> {
    let allowed: Vec<&MethodSpec> = METHODS
        .iter()
        .filter(|m| m.observable == observable)
        .collect();
    match method {
        None => Ok(observable.to_string()),
        Some(name) => match allowed.iter().find(|m| m.name == name) {
            Some(m) if m.default => Ok(observable.to_string()),
            Some(m) => Ok(format!("{observable}@{}", m.name)),
            None => {
                let names: Vec<&str> = allowed.iter().map(|m| m.name).collect();
                Err(Error::invalid(format!(
                    "unknown method `{name}` for `{observable}` (allowed: {})",
                    match names.is_empty() {
                        true => "none: it has one method; leave the cell empty".to_string(),
                        false => names.join(", "),
                    }
                )))
            }
        },
    }
}

/// Whether a lab run's key is an observable by its default method (not `observable@method`).
pub fn is_default_key(key: &str) -> bool {
    !key.contains('@')
}

/// The experiment names, in report order.
pub const EXPERIMENTS: &[&str] = &[
    "repose",
    "inclined_sliding",
    "inclined_rolling",
    "drop",
    "drum",
    "sizing",
];

/// The configs of every experiment of the lab.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabConfig {
    /// The model the experiments run (the declared base model).
    pub model: LabModel,
    /// Hollow-cylinder repose.
    pub repose: repose_lab::ReposeLabConfig,
    /// Bonded-seed plate sliding.
    pub inclined_sliding: inclined::InclinedConfig,
    /// Single seed rolling.
    pub inclined_rolling: inclined::InclinedConfig,
    /// Drop test.
    pub drop: drop::DropConfig,
    /// Rotating drum.
    pub drum: drum::DrumConfig,
    /// Caliper sizing of a seed sample.
    pub sizing: sizing::SizingConfig,
    /// Realisations (random seeds) the closed loop averages per prediction of the model: the
    /// first is the model's own seed, so 1 is a single pile per run (1 to 64).
    #[serde(skip_serializing_if = "is_one")]
    pub model_replicates: u32,
}

/// Whether `n` is 1 (a single realisation, the default, left out of the written config).
fn is_one(n: &u32) -> bool {
    *n == 1
}

impl Default for LabConfig {
    fn default() -> Self {
        LabConfig::cheap()
    }
}

impl crate::config::Config for LabConfig {
    const ROLE: &'static str = "lab config";
    fn validate(&self) -> Result<()> {
        LabConfig::validate(self)
    }
}

impl LabConfig {
    /// Cheap sizes: coarse 5-sphere chain seeds, tens of seeds per bulk test (seconds per run).
    pub fn cheap() -> Self {
        LabConfig {
            model: LabModel::cheap(),
            repose: repose_lab::ReposeLabConfig::cheap(),
            inclined_sliding: inclined::InclinedConfig::sliding(),
            inclined_rolling: inclined::InclinedConfig::rolling(),
            drop: drop::DropConfig::default(),
            drum: drum::DrumConfig::cheap(),
            sizing: sizing::SizingConfig::default(),
            model_replicates: 1,
        }
    }

    /// Full sizes: the paper's 1176-sphere peanut, 450 seeds in the 80 mm cylinder.
    pub fn full() -> Self {
        LabConfig {
            model: LabModel::full(),
            repose: repose_lab::ReposeLabConfig::full(),
            drum: drum::DrumConfig::full(),
            ..LabConfig::cheap()
        }
    }

    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check every experiment; errors name the field as this config writes it.
    pub fn validate(&self) -> Result<()> {
        self.validate_at("")
    }

    /// [`LabConfig::validate`] with the fields named under `path` (`lab` in a diagnose
    /// config: `lab.drum.seeds`).
    pub fn validate_at(&self, path: &str) -> Result<()> {
        let f = |name: &str| crate::error::field(path, name);
        self.model.validate(&f("model"))?;
        self.repose.validate_at(&f("repose"))?;
        self.inclined_sliding.validate(&f("inclined_sliding"))?;
        self.inclined_rolling.validate(&f("inclined_rolling"))?;
        self.drop.validate_at(&f("drop"))?;
        self.drum.validate_at(&f("drum"))?;
        let replicates = self.model_replicates as f64;
        crate::error::check_range(&f("model_replicates"), replicates, 1.0, 64.0, true, true)
    }

    /// Run `experiment` at `conditions` with `model`; observables by name (unknown experiment
    /// or condition names are errors that list the known ones).
    pub fn run(
        &self,
        experiment: &str,
        conditions: &Conditions,
        model: &LabModel,
    ) -> Result<BTreeMap<String, f64>> {
        match experiment {
            "repose" => self.repose.run(conditions, model),
            "inclined_sliding" => self.inclined_sliding.run_sliding(conditions, model),
            "inclined_rolling" => self.inclined_rolling.run_rolling(conditions, model),
            "drop" => self.drop.run(conditions, model),
            "drum" => self.drum.run(conditions, model),
            "sizing" => self.sizing.run(conditions, model),
            _ => Err(Error::invalid(format!(
                "unknown experiment `{experiment}` (known: {})",
                EXPERIMENTS.join(", ")
            ))),
        }
    }
}

/// Read condition `name` as a number, if given; the error names the condition.
pub fn condition_f64(c: &Conditions, name: &str) -> Result<Option<f64>> {
    c.get(name)
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| Error::invalid(format!("condition `{name}`: `{v}` is not a number")))
        })
        .transpose()
}

/// Fail unless every condition is one of `known` (names the first stranger).
pub fn check_conditions(experiment: &str, c: &Conditions, known: &[&str]) -> Result<()> {
    match c.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(Error::invalid(format!(
            "experiment `{experiment}` has no condition `{k}` (known: {})",
            known.join(", ")
        ))),
        None => Ok(()),
    }
}
