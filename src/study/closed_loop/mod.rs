//! Closing the loop with measured data: calibrate the declared model to the data, find where
//! it misses, trace the residual to a missing effect, add it, re-calibrate and report the
//! error before and after (fitted and held out). See `docs/closed_loop.md`.
//!
//! The loop is a first-order (Gauss-Newton) response surface around the declared model `M0`:
//! every run of the data is simulated at `M0`, at `M0` with each base parameter stepped, and at
//! `M0` with each candidate effect at its reference value (common random numbers: one random
//! seed for all). Misfits and sensitivities are normalised by each observation's uncertainty
//! (the measurement's, combined with the lab's run-to-run scatter); each candidate is fitted by
//! weighted least squares with a Gaussian prior on the base parameters, scored by BIC (and AIC)
//! and leave-one-condition-out error. With `verify`, `none` and the best candidates are then
//! converged by Gauss-Newton on re-simulated responses (`converge`); the winner must beat
//! `none` by `bic_margin`, and the calibrated models before and after are simulated again:
//! the errors reported are those of the simulations.

pub mod cache;
pub mod converge;
pub mod data;
pub mod effects;
pub mod fit;
pub mod next_test;
pub mod report;
pub mod staged;
pub mod synth;

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{check_positive, Error, Result};
use crate::experiments::lab::{is_default_key, observable, LabConfig, LabModel};
pub use cache::DiskCache;
pub use data::{MeasuredData, Observation, RunKey};
pub use effects::{
    apply, effect, for_model, for_model_with, EffectRange, EffectSpec, EffectValue, ModelEffect,
    EFFECTS,
};
use fit::{aic, bic, rms, Problem};

/// A base parameter that the loop calibrates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseParameter {
    /// Name: `seed_seed.static_friction`, `seed_seed.rolling_friction`,
    /// `seed_steel.static_friction`, `seed_steel.rolling_friction` or `seed_seed.restitution`.
    pub name: String,
    /// Finite-difference step.
    pub step: f64,
    /// Prior SD around the declared value (keeps unidentified parameters near it).
    pub prior_sd: f64,
    /// Allowed range.
    pub range: (f64, f64),
}

/// Read or write a base parameter of a model.
fn base_slot<'a>(m: &'a mut LabModel, name: &str) -> Result<&'a mut f64> {
    Ok(match name {
        "seed_seed.static_friction" => &mut m.seed_seed.static_friction,
        "seed_seed.rolling_friction" => &mut m.seed_seed.rolling_friction,
        "seed_seed.restitution" => &mut m.seed_seed.restitution,
        "seed_steel.static_friction" => &mut m.seed_steel.static_friction,
        "seed_steel.rolling_friction" => &mut m.seed_steel.rolling_friction,
        _ => return Err(Error::invalid(format!("unknown base parameter `{name}`"))),
    })
}

/// The value of base parameter `name` in `m`.
pub fn base_get(m: &LabModel, name: &str) -> Result<f64> {
    let mut c = m.clone();
    Ok(*base_slot(&mut c, name)?)
}

/// `m` with base parameter `name` set to `v`.
pub fn base_set(m: &LabModel, name: &str, v: f64) -> Result<LabModel> {
    let mut c = m.clone();
    *base_slot(&mut c, name)? = v;
    Ok(c)
}

/// Settings of a diagnosis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiagnoseConfig {
    /// The lab (its `model` is the declared base model).
    pub lab: LabConfig,
    /// The base parameters calibrated.
    pub parameters: Vec<BaseParameter>,
    /// Candidate effects (names from the library; `none` is always included). Empty: every
    /// library effect that applies to the declared model, the others left out with a warning;
    /// a named effect that does not apply is an error.
    pub effects: Vec<String>,
    /// BIC units by which an effect must beat `none`.
    pub bic_margin: f64,
    /// Simulate the calibrated models before and after (else first-order predictions).
    pub verify: bool,
    /// RMS of normalised residuals above which the residual after the chosen candidate is
    /// reported as not explained by any candidate.
    pub unexplained_error: f64,
    /// Gauss-Newton iterations at most in the refinement of a candidate on re-simulated
    /// responses (1 to 50; each simulates the data's runs at k + 1 models).
    pub gauss_newton_iterations: usize,
    /// How each observable was measured when the data's `method` cell is empty (observable
    /// to method name, e.g. `angle_of_repose = "cone_fit"`; not listed: its default method).
    pub methods: BTreeMap<String, String>,
    /// The experiments the next test is chosen from (empty: every experiment of the lab).
    pub next_test_experiments: Vec<String>,
    /// The user's own range and reference of an effect for the declared model (effect name
    /// to [`EffectRange`]), in place of the library's carried ones.
    pub effect_ranges: BTreeMap<String, EffectRange>,
    /// Realisations averaged per model in the re-simulated errors before and after (1 to 64;
    /// not given: `lab.model_replicates`). The verdict "the error falls" compares two such
    /// errors, so on small noisy piles it needs more realisations than a fit's step.
    pub verify_replicates: Option<u32>,
    /// What the residuals are normalised by: the lab scatter of each observable (`lab`), or the
    /// larger of it and the data's own pooled replicate SD (`replicates`).
    pub scatter: ResidualScatter,
}

/// The scatter each observable's residuals are normalised by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResidualScatter {
    /// The library's lab scatter of the observable, combined with the row's uncertainty.
    #[default]
    Lab,
    /// The larger of the lab scatter and the data's pooled replicate SD of the observable
    /// (where it has at least [`MIN_REPLICATE_DOF`] degrees of freedom), combined with the
    /// row's uncertainty: for piles smaller or noisier than the library's reference piles.
    Replicates,
}

/// Degrees of freedom a pooled replicate SD needs before it is used or warned about.
pub const MIN_REPLICATE_DOF: usize = 2;

impl Default for DiagnoseConfig {
    fn default() -> Self {
        let p = |name: &str, step, prior_sd, range| BaseParameter {
            name: name.into(),
            step,
            prior_sd,
            range,
        };
        DiagnoseConfig {
            lab: LabConfig::cheap(),
            parameters: vec![
                p("seed_seed.static_friction", 0.1, 0.15, (0.1, 1.0)),
                p("seed_seed.rolling_friction", 0.15, 0.15, (0.02, 1.0)),
            ],
            effects: vec![],
            bic_margin: 2.0,
            verify: true,
            unexplained_error: 2.0,
            gauss_newton_iterations: converge::DEFAULT_ITERATIONS,
            methods: BTreeMap::new(),
            next_test_experiments: vec![],
            effect_ranges: BTreeMap::new(),
            verify_replicates: None,
            scatter: ResidualScatter::Lab,
        }
    }
}

impl crate::config::Config for DiagnoseConfig {
    const ROLE: &'static str = "diagnose config";
    fn validate(&self) -> Result<()> {
        DiagnoseConfig::validate(self)
    }
}

impl DiagnoseConfig {
    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check the lab, parameter names and effect names; errors name the field as this config
    /// writes it (`lab.drum.seeds`, `parameters[0].step`).
    pub fn validate(&self) -> Result<()> {
        self.lab.validate_at("lab")?;
        for (i, p) in self.parameters.iter().enumerate() {
            base_get(&self.lab.model, &p.name)
                .map_err(|e| Error::invalid(format!("parameters[{i}].name: {e}")))?;
            check_positive(&format!("parameters[{i}].step"), p.step)?;
            check_positive(&format!("parameters[{i}].prior_sd"), p.prior_sd)?;
            let finite = p.range.0.is_finite() && p.range.1.is_finite();
            if !(finite && p.range.0 < p.range.1) {
                return Err(Error::OutOfRange {
                    field: format!("parameters[{i}].range"),
                    value: format!("[{}, {}]", p.range.0, p.range.1),
                    range: "[low, high] with low < high, both finite".into(),
                });
            }
        }
        crate::error::check_non_negative("bic_margin", self.bic_margin)?;
        let iterations = self.gauss_newton_iterations as f64;
        crate::error::check_range("gauss_newton_iterations", iterations, 1.0, 50.0, true, true)?;
        if let Some(r) = self.verify_replicates {
            crate::error::check_range("verify_replicates", r as f64, 1.0, 64.0, true, true)?;
        }
        MeasuredData::default().with_methods(&self.methods)?;
        next_test::proposals(&self.lab, &self.next_test_experiments)?;
        self.candidate_effects().map(|_| ())
    }

    /// The candidate effects carried to the declared model, and a warning for each library
    /// effect left out because it does not apply (checked before any simulation).
    pub fn candidate_effects(&self) -> Result<(Vec<ModelEffect>, Vec<String>)> {
        let m = &self.lab.model;
        for (name, own) in &self.effect_ranges {
            effect(name).map_err(|e| Error::invalid(format!("effect_ranges: {e}")))?;
            for_model_with(name, m, Some(own))?;
        }
        let carried = |name: &str| for_model_with(name, m, self.effect_ranges.get(name));
        if !self.effects.is_empty() {
            let named = self.effects.iter().map(|e| carried(e));
            return Ok((named.collect::<Result<_>>()?, vec![]));
        }
        let (mut kept, mut warnings) = (vec![], vec![]);
        for spec in EFFECTS.iter().skip(1) {
            match carried(spec.name) {
                Ok(e) => kept.push(e),
                Err(e) => warnings.push(format!("{e}; left out")),
            }
        }
        Ok((kept, warnings))
    }
}

/// The version of the set of observables and methods a lab run reports (part of the cache
/// key: a cache written before a method was added is not read back).
pub const MEASUREMENT_SET: &str = "methods-1";

/// Runs the lab with a cache: one simulation per (model, run), reused within a process and,
/// with a [`DiskCache`], across processes.
pub struct Simulator {
    /// The lab.
    pub lab: LabConfig,
    lab_key: String,
    cache: Mutex<HashMap<String, BTreeMap<String, f64>>>,
    disk: Option<DiskCache>,
    /// Simulations run (misses of both caches).
    pub simulations: std::sync::atomic::AtomicUsize,
    /// Runs read back from the disk cache.
    pub disk_hits: std::sync::atomic::AtomicUsize,
    /// Runs that failed (label and error), reported as missing observables.
    pub failures: Mutex<Vec<String>>,
    /// Planning: a request with runs in neither cache simulates nothing and stops the caller
    /// with a [`staged::Pending`] panic payload ([`staged::next_simulations`] catches it).
    planning: bool,
    /// Shows each simulation as it starts and counts the finished ones (hidden by default).
    progress: indicatif::ProgressBar,
}

impl Simulator {
    /// A simulator of `lab` with an empty cache.
    pub fn new(lab: LabConfig) -> Self {
        let single = LabConfig {
            model_replicates: 1,
            ..lab.clone()
        };
        Simulator {
            lab_key: serde_json::to_string(&single).expect("lab serialises"),
            lab,
            cache: Mutex::new(HashMap::new()),
            disk: None,
            simulations: Default::default(),
            disk_hits: Default::default(),
            failures: Mutex::new(vec![]),
            planning: false,
            progress: indicatif::ProgressBar::hidden(),
        }
    }

    /// Clear the progress bar.
    pub fn finish_progress(&self) {
        self.progress.finish_and_clear();
    }

    /// This simulator showing its simulations on `bar` (its message the run in progress, its
    /// position the simulations finished).
    pub fn with_progress(self, bar: indicatif::ProgressBar) -> Self {
        Simulator {
            progress: bar,
            ..self
        }
    }

    /// The same simulator in planning mode (see [`staged`]): it only reads its caches.
    pub fn planning(self) -> Self {
        Simulator {
            planning: true,
            ..self
        }
    }

    /// The cache key of `run` under the model whose JSON is `mkey`.
    fn key(&self, mkey: &str, run: &RunKey) -> String {
        format!("{}|{mkey}|{}|{MEASUREMENT_SET}", self.lab_key, run.label())
    }

    /// The disk-cache file of `run` under `model` (none without a disk cache).
    pub fn cache_file(&self, model: &LabModel, run: &RunKey) -> Option<std::path::PathBuf> {
        let mkey = serde_json::to_string(model).expect("model serialises");
        self.disk.as_ref().map(|d| d.path(&self.key(&mkey, run)))
    }

    /// Whether `run` under the model whose JSON is `mkey` is in either cache.
    fn cached(&self, mkey: &str, run: &RunKey) -> bool {
        let key = self.key(mkey, run);
        self.cache.lock().unwrap().contains_key(&key)
            || self.disk.as_ref().is_some_and(|d| d.get(&key).is_some())
    }

    /// Simulate `run` under `model` into the caches (a cached run is read back); a failed
    /// simulation is an error naming the run.
    pub fn simulate_one(&self, model: &LabModel, run: &RunKey) -> Result<BTreeMap<String, f64>> {
        let before = self.failures.lock().unwrap().len();
        let v = self
            .predict_realisation(model, std::slice::from_ref(run))
            .remove(0);
        match self.failures.lock().unwrap().get(before) {
            Some(f) => Err(Error::invalid(f.clone())),
            None => Ok(v),
        }
    }

    /// The same simulator keeping every finished run in `dir` (one JSON file per run).
    pub fn with_disk_cache(self, dir: &std::path::Path) -> Result<Self> {
        Ok(Simulator {
            disk: Some(DiskCache::open(dir)?),
            ..self
        })
    }

    /// Observables of one run: from memory, from disk, or simulated (and stored in both).
    fn run_cached(&self, mkey: &str, model: &LabModel, run: &RunKey) -> BTreeMap<String, f64> {
        use std::sync::atomic::Ordering::SeqCst;
        let key = self.key(mkey, run);
        if let Some(v) = self.cache.lock().unwrap().get(&key) {
            return v.clone();
        }
        if let Some(v) = self.disk.as_ref().and_then(|d| d.get(&key)) {
            self.disk_hits.fetch_add(1, SeqCst);
            self.cache.lock().unwrap().insert(key, v.clone());
            return v;
        }
        self.simulations.fetch_add(1, SeqCst);
        self.progress
            .set_message(format!("simulating {}", run.label()));
        let done = self.lab.run(&run.experiment, &run.conditions, model);
        self.progress.inc(1);
        let v = match done {
            Ok(v) => v,
            Err(e) => {
                self.failures
                    .lock()
                    .unwrap()
                    .push(format!("{}: {e}", run.label()));
                return BTreeMap::new();
            }
        };
        if let Some(Err(e)) = self.disk.as_ref().map(|d| d.put(&key, &v)) {
            self.failures
                .lock()
                .unwrap()
                .push(format!("{}: not cached on disk: {e}", run.label()));
        }
        self.cache.lock().unwrap().insert(key, v.clone());
        v
    }

    /// Observables of every run under `model`: the mean over the lab's `model_replicates`
    /// realisations ([`realisations`]) of each observable that they give (a run whose every
    /// realisation failed gives none).
    pub fn predict(&self, model: &LabModel, runs: &[RunKey]) -> Vec<BTreeMap<String, f64>> {
        self.predict_mean(model, runs, self.lab.model_replicates)
    }

    /// Observables of every run under `model` itself, one realisation (a lab's own piles, as
    /// `synth` makes them).
    pub fn predict_realisation(
        &self,
        model: &LabModel,
        runs: &[RunKey],
    ) -> Vec<BTreeMap<String, f64>> {
        self.predict_mean(model, runs, 1)
    }

    /// The mean over `replicates` realisations of `model` on every run (runs and realisations
    /// in parallel).
    fn predict_mean(
        &self,
        model: &LabModel,
        runs: &[RunKey],
        replicates: u32,
    ) -> Vec<BTreeMap<String, f64>> {
        let models = realisations(model, replicates);
        let keys: Vec<String> = models
            .iter()
            .map(|m| serde_json::to_string(m).expect("model serialises"))
            .collect();
        let k = models.len();
        let pairs: Vec<(usize, usize)> = (0..runs.len())
            .flat_map(|r| (0..k).map(move |j| (r, j)))
            .collect();
        if self.planning && pairs.iter().any(|&(r, j)| !self.cached(&keys[j], &runs[r])) {
            let request = pairs
                .iter()
                .map(|&(r, j)| staged::PlannedSimulation {
                    model: models[j].clone(),
                    run: runs[r].clone(),
                })
                .collect();
            std::panic::panic_any(staged::Pending(request));
        }
        let out: Vec<BTreeMap<String, f64>> = pairs
            .par_iter()
            .map(|&(r, j)| self.run_cached(&keys[j], &models[j], &runs[r]))
            .collect();
        out.chunks(k).map(mean_observables).collect()
    }

    /// The prediction of every observation of `data` under `model` (NaN where missing).
    pub fn predict_rows(&self, model: &LabModel, data: &MeasuredData) -> Vec<f64> {
        self.predict_rows_averaged(model, data, self.lab.model_replicates)
    }

    /// [`Simulator::predict_rows`] averaged over `replicates` realisations of `model`.
    pub fn predict_rows_averaged(
        &self,
        model: &LabModel,
        data: &MeasuredData,
        replicates: u32,
    ) -> Vec<f64> {
        let runs = data.runs();
        let out = self.predict_mean(model, &runs, replicates);
        data.rows
            .iter()
            .map(|r| {
                let k = runs.binary_search(&r.run_key()).expect("run of the data");
                out[k].get(&r.prediction_key()).copied().unwrap_or(f64::NAN)
            })
            .collect()
    }
}

/// Step between the random seeds of a model's realisations (a large odd number, so that
/// realisations of nearby seeds do not share seeds).
const REALISATION_SEED_STEP: u64 = 0x9E37_79B9_7F4A_7C15;

/// The `replicates` realisations of `model` the loop averages: the model itself, then the
/// same model with its random seed moved by multiples of [`REALISATION_SEED_STEP`].
pub fn realisations(model: &LabModel, replicates: u32) -> Vec<LabModel> {
    (0..replicates.max(1) as u64)
        .map(|j| LabModel {
            random_seed: model
                .random_seed
                .wrapping_add(j.wrapping_mul(REALISATION_SEED_STEP)),
            ..model.clone()
        })
        .collect()
}

/// The mean of each observable over the realisations that give it.
fn mean_observables(runs: &[BTreeMap<String, f64>]) -> BTreeMap<String, f64> {
    let mut sum: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for (name, v) in runs.iter().flatten() {
        let e = sum.entry(name.clone()).or_insert((0.0, 0));
        *e = (e.0 + v, e.1 + 1);
    }
    sum.into_iter()
        .map(|(k, (s, n))| (k, s / n as f64))
        .collect()
}

/// One candidate's score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Effect name (`none` for the base model).
    pub effect: String,
    /// The criterion used to choose (BIC).
    pub criterion: f64,
    /// BIC.
    pub bic: f64,
    /// AIC.
    pub aic: f64,
    /// Sum of squared normalised residuals of the fit.
    pub chi2: f64,
    /// Parameters fitted (base parameters and the effect's).
    pub parameters_fitted: usize,
    /// Share of the base model's chi^2 that the effect explains.
    pub explained: f64,
    /// RMS of normalised residuals, fitted (first-order).
    pub error: f64,
    /// RMS of leave-one-condition-out residuals (first-order).
    pub held_out_error: f64,
    /// Effect parameter fitted (empty for `none` and switches).
    pub effect_parameters: BTreeMap<String, f64>,
    /// Base parameters fitted.
    pub base_parameters: BTreeMap<String, f64>,
    /// What it stands for.
    pub description: String,
    /// For a set-up/measurement discrepancy: the observable, the kind and the fitted value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discrepancy: Option<Discrepancy>,
    /// The Gauss–Newton refinement on re-simulated responses, when it ran (then `chi2`, `bic`,
    /// `error` and the parameters are the converged ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence: Option<Convergence>,
}

/// How a candidate's fit converged on re-simulated responses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// Whether a step moved the predictions by less than half a standard deviation before
    /// the iterations ran out.
    pub converged: bool,
    /// 95 % intervals of the base parameters and of the effect's (or discrepancy's)
    /// parameter, from the Gauss–Newton covariance.
    pub intervals: BTreeMap<String, (f64, f64)>,
    /// Every estimate visited, in order (the first-order one first): its extra parameter
    /// and the chi^2 of its simulated responses.
    #[serde(default)]
    pub path: Vec<converge::Visit>,
}

/// How a set-up or measurement discrepancy changes one observable: data = model + offset, or
/// data = model (1 + scale).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscrepancyKind {
    /// A plain offset in the observable's unit.
    Offset,
    /// A relative scale.
    Scale,
}

/// A set-up or measurement discrepancy between model and data in one observable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Discrepancy {
    /// The observable.
    pub observable: String,
    /// Offset or scale.
    pub kind: DiscrepancyKind,
    /// The offset (in the observable's unit) or the relative scale.
    pub value: f64,
}

impl Discrepancy {
    /// `offset` or `scale`.
    fn kind_name(&self) -> &'static str {
        match self.kind {
            DiscrepancyKind::Offset => "offset",
            DiscrepancyKind::Scale => "scale",
        }
    }

    /// Candidate name, e.g. `offset:angle_of_repose`.
    pub fn name(&self) -> String {
        format!("{}:{}", self.kind_name(), self.observable)
    }

    /// Parameter name with its unit, e.g. `offset_deg`, `scale`.
    pub fn parameter(&self) -> Result<String> {
        let unit = observable(&self.observable)?.unit;
        Ok(match (self.kind, unit) {
            (DiscrepancyKind::Offset, u) if u != "1" => format!("offset_{u}"),
            _ => self.kind_name().to_string(),
        })
    }

    /// The prediction `p` of `obs` with the discrepancy.
    pub fn apply(&self, obs: &str, p: f64) -> f64 {
        match (obs == self.observable, self.kind) {
            (false, _) => p,
            (true, DiscrepancyKind::Offset) => p + self.value,
            (true, DiscrepancyKind::Scale) => p * (1.0 + self.value),
        }
    }

    /// In words: `set-up/measurement discrepancy in angle_of_repose: +3.2 deg`.
    pub fn describe(&self) -> Result<String> {
        let unit = observable(&self.observable)?.unit;
        let what = match self.kind {
            DiscrepancyKind::Offset => format!("{:+.4} {unit}", self.value),
            DiscrepancyKind::Scale => format!("x {:.4}", 1.0 + self.value),
        };
        Ok(format!(
            "set-up/measurement discrepancy in {}: {what}",
            self.observable
        ))
    }
}

/// The discrepancy candidates of the usable rows (with the declared model's predictions `f0`
/// and normalising SDs `sigma`) and each one's normalised column: an offset for every
/// observable seen at least twice (an offset fitted to one observation explains it by
/// construction), and a scale where its predictions are positive and not all equal.
pub fn discrepancies(
    rows: &[&Observation],
    f0: &[f64],
    sigma: &[f64],
) -> Vec<(Discrepancy, Vec<f64>)> {
    let mut names: Vec<&str> = rows.iter().map(|r| r.observable.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    let mut out = vec![];
    for name in names {
        let of: Vec<usize> = (0..rows.len())
            .filter(|&i| rows[i].observable == name)
            .collect();
        if of.len() < 2 {
            continue;
        }
        let column = |value: &dyn Fn(usize) -> f64| -> Vec<f64> {
            (0..rows.len())
                .map(|i| match rows[i].observable == name {
                    true => value(i) / sigma[i],
                    false => 0.0,
                })
                .collect()
        };
        let d = |kind| Discrepancy {
            observable: name.to_string(),
            kind,
            value: 0.0,
        };
        out.push((d(DiscrepancyKind::Offset), column(&|_| 1.0)));
        let (lo, hi) = of.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &i| {
            (lo.min(f0[i]), hi.max(f0[i]))
        });
        if lo > 0.0 && hi > lo * 1.01 {
            out.push((d(DiscrepancyKind::Scale), column(&|i| f0[i])));
        }
    }
    out
}

/// A candidate that the data cannot tell from the chosen one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Alternative {
    /// Effect name.
    pub effect: String,
    /// Its BIC.
    pub bic: f64,
    /// Share of the base model's chi^2 it explains.
    pub explained: f64,
}

/// An observation that no candidate explains: its normalised residual stays beyond
/// `unexplained_error` after every candidate's first-order fit, and no candidate changes it
/// by more than half.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NotExplained {
    /// Row of the data (1 = first observation).
    pub row: usize,
    /// Run label (experiment and conditions).
    pub run: String,
    /// Observable.
    pub observable: String,
    /// How it was measured (empty: the default method).
    pub method: String,
    /// Its normalised residual under the calibrated base model (sigma).
    pub residual_sigma: f64,
}

/// The outcome of a diagnosis: what `diagnose --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// Effect chosen, or `none`.
    pub effect: String,
    /// Its parameters.
    pub effect_parameters: BTreeMap<String, f64>,
    /// What it stands for (a physical effect, or a set-up/measurement discrepancy).
    pub description: String,
    /// Why: the BIC gain against `none`, a rejection, an unexplained residual.
    pub reason: String,
    /// The best candidate by BIC when its error did not fall (so not reported).
    pub rejected: Option<String>,
    /// The error after stays above `unexplained_error`: not explained by any candidate.
    pub unexplained: bool,
    /// Candidates within the BIC margin of the chosen one: the data cannot tell them apart.
    pub indistinguishable: Vec<Alternative>,
    /// When some are indistinguishable: the tests that would best separate them per unit of
    /// lab effort, best first (at most [`next_test::NEXT_TESTS`]).
    pub next_tests: Vec<next_test::NextTest>,
    /// Observations whose residual no candidate moves (left out of the candidates' scores).
    pub not_explained: Vec<NotExplained>,
    /// RMS of normalised residuals of the calibrated base model.
    pub error_before: f64,
    /// RMS of normalised residuals of the re-calibrated model with the effect.
    pub error_after: f64,
    /// Leave-one-condition-out RMS of the base model.
    pub held_out_error_before: f64,
    /// Leave-one-condition-out RMS with the effect.
    pub held_out_error_after: f64,
    /// Every candidate, `none` first.
    pub candidates: Vec<Candidate>,
    /// Calibrated base parameters without the effect.
    pub base_parameters_before: BTreeMap<String, f64>,
    /// Re-calibrated base parameters with the effect.
    pub base_parameters_after: BTreeMap<String, f64>,
    /// Whether the before/after errors come from simulations (else first-order predictions).
    pub verified: bool,
    /// Observations used.
    pub observations: usize,
    /// Simulations run by this process (runs found in the disk cache are not simulated).
    pub simulations: usize,
    /// Runs read back from the disk cache.
    pub cache_hits: usize,
    /// Normalised residuals per observation, before.
    pub residuals_before: Vec<f64>,
    /// Normalised residuals per observation, after.
    pub residuals_after: Vec<f64>,
    /// Runs that failed to simulate.
    pub failures: Vec<String>,
    /// Library effects left out because they do not apply to the declared model.
    pub warnings: Vec<String>,
}

/// The normalising SD of each observation: its uncertainty combined with the lab's scatter
/// (or, with [`ResidualScatter::Replicates`], with the larger of the lab's scatter and the
/// data's pooled replicate SD).
pub fn sigmas(data: &MeasuredData, scatter: ResidualScatter) -> Result<Vec<f64>> {
    let pooled = match scatter {
        ResidualScatter::Replicates => replicate_scatter(data),
        ResidualScatter::Lab => BTreeMap::new(),
    };
    data.rows
        .iter()
        .map(|r| {
            let s = observable(&r.observable)?.model_scatter;
            let s = match pooled.get(&r.observable) {
                Some(&(sd, dof)) if dof >= MIN_REPLICATE_DOF => s.max(sd),
                _ => s,
            };
            let u = r.uncertainty.unwrap_or(0.0);
            Ok((u * u + s * s).sqrt())
        })
        .collect()
}

/// Ratio of the data's replicate scatter to the lab scatter above which a diagnosis warns
/// that the residuals are normalised by too small a scatter.
pub const REPLICATE_SCATTER_WARNING: f64 = 1.5;

/// A warning per observable whose replicates in the data scatter (pooled SD, at least 2
/// degrees of freedom) by more than [`REPLICATE_SCATTER_WARNING`] times the lab scatter and
/// the measurement uncertainty combined that the residuals are normalised by.
pub fn replicate_warnings(data: &MeasuredData) -> Result<Vec<String>> {
    let mut out = vec![];
    for (name, (sd, dof)) in replicate_scatter(data) {
        let spec = observable(&name)?;
        let u = data
            .rows
            .iter()
            .filter(|r| r.observable == name)
            .filter_map(|r| r.uncertainty)
            .fold(0.0, f64::max);
        let assumed = (spec.model_scatter.powi(2) + u * u).sqrt();
        if dof >= MIN_REPLICATE_DOF && sd > REPLICATE_SCATTER_WARNING * assumed {
            out.push(format!(
                "the data's replicates of `{name}` scatter by {sd:.4} {unit} (pooled SD, {dof} \
                 degrees of freedom), {:.1} times the {assumed:.4} {unit} the residuals are \
                 normalised by (lab scatter and uncertainty): shifts of that size between \
                 candidates are replicate noise, not evidence (`scatter = \"replicates\"` \
                 normalises by it)",
                sd / assumed,
                unit = spec.unit
            ));
        }
    }
    Ok(out)
}

/// Per observable measured more than once in some run (same experiment, conditions and
/// method): the SD between the data's replicates pooled over the runs (each run's squared
/// deviations from its own mean over the degrees of freedom), and those degrees of freedom.
pub fn replicate_scatter(data: &MeasuredData) -> BTreeMap<String, (f64, usize)> {
    let mut groups: BTreeMap<(String, String, String), Vec<f64>> = BTreeMap::new();
    for r in data.rows.iter().filter(|r| r.value.is_finite()) {
        let method = r.method.clone().unwrap_or_default();
        groups
            .entry((r.observable.clone(), r.run_key().label(), method))
            .or_default()
            .push(r.value);
    }
    let mut pooled: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for ((name, _, _), v) in groups.into_iter().filter(|(_, v)| v.len() > 1) {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let e = pooled.entry(name).or_insert((0.0, 0));
        e.0 += v.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
        e.1 += v.len() - 1;
    }
    pooled
        .into_iter()
        .map(|(k, (ss, dof))| (k, ((ss / dof as f64).sqrt(), dof)))
        .collect()
}

/// The simulations a diagnosis shares across data sets of the same runs: the declared model,
/// its base-parameter steps, and each effect at its reference value.
pub struct Sensitivities {
    /// Prediction of every row at the declared model.
    pub f0: Vec<f64>,
    /// Per base parameter: d prediction / d parameter.
    pub jacobian: Vec<Vec<f64>>,
    /// Per effect: prediction at the reference value minus f0.
    pub effect_shift: Vec<Vec<f64>>,
}

/// The models a diagnosis simulates whatever the data: the declared model, one per base
/// parameter step, one per effect at its reference value.
pub fn shared_models(cfg: &DiagnoseConfig) -> Result<Vec<LabModel>> {
    let m0 = &cfg.lab.model;
    let mut out = vec![m0.clone()];
    for p in &cfg.parameters {
        out.push(base_set(m0, &p.name, base_get(m0, &p.name)? + p.step)?);
    }
    for e in cfg.candidate_effects()?.0 {
        out.push(apply(m0, e.name, e.reference)?);
    }
    Ok(out)
}

/// Simulate the shared models on `runs` into the cache of `sim` (all in parallel).
pub fn warm(cfg: &DiagnoseConfig, sim: &Simulator, runs: &[RunKey]) -> Result<()> {
    let models = shared_models(cfg)?;
    let jobs: Vec<(usize, usize)> = (0..models.len())
        .flat_map(|m| (0..runs.len()).map(move |r| (m, r)))
        .collect();
    jobs.par_iter().for_each(|&(m, r)| {
        sim.predict(&models[m], std::slice::from_ref(&runs[r]));
    });
    Ok(())
}

/// Simulate the shared runs for `data` (cached in `sim`).
pub fn sensitivities(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    data: &MeasuredData,
) -> Result<Sensitivities> {
    warm(cfg, sim, &data.runs())?;
    let models = shared_models(cfg)?;
    let f0 = sim.predict_rows(&models[0], data);
    let np = cfg.parameters.len();
    let mut jacobian = vec![];
    for (p, m) in cfg.parameters.iter().zip(&models[1..=np]) {
        let f = sim.predict_rows(m, data);
        jacobian.push(f.iter().zip(&f0).map(|(a, b)| (a - b) / p.step).collect());
    }
    let mut effect_shift = vec![];
    for m in &models[np + 1..] {
        let f = sim.predict_rows(m, data);
        effect_shift.push(f.iter().zip(&f0).map(|(a, b)| a - b).collect());
    }
    Ok(Sensitivities {
        f0,
        jacobian,
        effect_shift,
    })
}

/// How strongly each base-parameter step and each effect at its reference value moves every
/// observable of a plan, in units of that observable's lab scatter: which data can see what.
#[derive(Clone, Debug, Serialize)]
pub struct Identifiability {
    /// Per observation: run label, observable, prediction of the declared model, lab scatter.
    pub rows: Vec<(String, String, f64, f64)>,
    /// Column names: each base parameter (`+step`) then each effect.
    pub columns: Vec<String>,
    /// `shifts[c][r]`: prediction change of column c on row r over its scatter.
    pub shifts: Vec<Vec<f64>>,
}

/// The identifiability table of `runs` (simulates the shared models, cached in `sim`).
pub fn identifiability(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    runs: &[RunKey],
) -> Result<Identifiability> {
    let out = sim.predict(&cfg.lab.model, runs);
    let mut rows = vec![];
    for (run, obs) in runs.iter().zip(out) {
        for (name, value) in obs.into_iter().filter(|(k, _)| is_default_key(k)) {
            let spec = observable(&name)?;
            rows.push(Observation {
                experiment: run.experiment.clone(),
                conditions: run.conditions.clone(),
                replicate: 1,
                observable: name,
                value,
                unit: spec.unit.into(),
                uncertainty: None,
                method: None,
            });
        }
    }
    let data = MeasuredData {
        condition_names: vec![],
        rows,
    };
    let sens = sensitivities(cfg, sim, &data)?;
    let scatter = sigmas(&data, cfg.scatter)?;
    let over = |col: &[f64], scale: f64| -> Vec<f64> {
        col.iter()
            .zip(&scatter)
            .map(|(d, s)| d * scale / s)
            .collect()
    };
    let mut columns = vec![];
    let mut shifts = vec![];
    for (p, col) in cfg.parameters.iter().zip(&sens.jacobian) {
        columns.push(format!("{} {:+}", p.name, p.step));
        shifts.push(over(col, p.step));
    }
    for (e, col) in cfg.candidate_effects()?.0.iter().zip(&sens.effect_shift) {
        columns.push(e.name.to_string());
        shifts.push(over(col, 1.0));
    }
    Ok(Identifiability {
        rows: data
            .rows
            .iter()
            .zip(&sens.f0)
            .zip(&scatter)
            .map(|((r, f), s)| (r.run_key().label(), r.observable.clone(), *f, *s))
            .collect(),
        columns,
        shifts,
    })
}

impl Identifiability {
    /// The table in Markdown: one row per observation, one column per parameter or effect.
    pub fn to_markdown(&self) -> String {
        let mut t = format!(
            "| run | observable | declared | scatter | {} |\n|---|---|---|---|{}\n",
            self.columns.join(" | "),
            "---|".repeat(self.columns.len())
        );
        for (r, (run, obs, f0, s)) in self.rows.iter().enumerate() {
            let cells: Vec<String> = self
                .shifts
                .iter()
                .map(|c| format!("{:+.1}", c[r]))
                .collect();
            t += &format!(
                "| {run} | {obs} | {f0:.4} | {s} | {} |\n",
                cells.join(" | ")
            );
        }
        t
    }
}

/// Diagnose `data`: calibrate, score each candidate effect, pick, re-calibrate, report.
pub fn diagnose(cfg: &DiagnoseConfig, sim: &Simulator, data: &MeasuredData) -> Result<Diagnosis> {
    cfg.validate()?;
    let data = &data.with_methods(&cfg.methods)?;
    enough_observations(data.rows.len(), cfg.parameters.len())?;
    let sens = sensitivities(cfg, sim, data)?;
    let sigma = sigmas(data, cfg.scatter)?;
    let n_all = data.rows.len();
    let usable: Vec<usize> = (0..n_all)
        .filter(|&i| {
            sens.f0[i].is_finite()
                && sens.jacobian.iter().all(|c| c[i].is_finite())
                && sens.effect_shift.iter().all(|c| c[i].is_finite())
        })
        .collect();
    enough_observations(usable.len(), cfg.parameters.len())?;
    let (library, mut warnings) = cfg.candidate_effects()?;
    if cfg.scatter == ResidualScatter::Lab {
        warnings.extend(replicate_warnings(data)?);
    }
    let (first, first_fits) = score_candidates(cfg, &sens, &sigma, data, &usable, &library)?;
    let stuck = stuck_rows(&first_fits, cfg.unexplained_error);
    let not_explained: Vec<NotExplained> = stuck
        .iter()
        .map(|&j| not_explained_row(data, usable[j], first_fits[0].residuals[j]))
        .collect();
    let keep_all = stuck.is_empty() || usable.len() - stuck.len() < cfg.parameters.len() + 2;
    let (usable, (mut candidates, fits)) = match keep_all {
        true => (usable, (first, first_fits)),
        false => {
            let kept: Vec<usize> = (0..usable.len())
                .filter(|j| !stuck.contains(j))
                .map(|j| usable[j])
                .collect();
            let scored = score_candidates(cfg, &sens, &sigma, data, &kept, &library)?;
            (kept, scored)
        }
    };
    if keep_all && !stuck.is_empty() {
        warnings.push(format!(
            "{} observations are not explained by any candidate and are kept in the scores \
             (too few would be left without them)",
            stuck.len()
        ));
    }
    set_explained(&mut candidates);
    if cfg.verify {
        let refined = refine(
            cfg,
            sim,
            data,
            &sigma,
            &usable,
            &library,
            &mut candidates,
            &fits,
        );
        warnings.extend(refined);
    }
    let chosen = choose(&candidates, cfg.bic_margin);
    let m0 = &cfg.lab.model;
    let verify_replicates = cfg.verify_replicates.unwrap_or(cfg.lab.model_replicates);
    let linear = |s: &fit::Solution| -> Vec<f64> {
        let mut r = vec![f64::NAN; n_all];
        for (j, &i) in usable.iter().enumerate() {
            r[i] = s.residuals[j];
        }
        r
    };
    let residuals_of = |k: usize| -> Result<Vec<f64>> {
        match cfg.verify {
            true => candidate_residuals(sim, m0, &candidates[k], data, &sigma, verify_replicates),
            false => Ok(linear(&fits[k])),
        }
    };
    let res_before = residuals_of(0)?;
    let res_chosen = match chosen {
        0 => res_before.clone(),
        k => residuals_of(k)?,
    };
    let (error_before, error_chosen) = (finite_rms(&res_before), finite_rms(&res_chosen));
    let v = verdict(&candidates, chosen, error_before, error_chosen, cfg);
    let best = v.best;
    let res_after = match best == chosen {
        true => res_chosen,
        false => res_before.clone(),
    };
    let error_after = finite_rms(&res_after);
    let failures = failures_used(sim, data, &[&sens.f0, &res_before, &res_after], &sens);
    let alternatives = indistinguishable(&candidates, best, cfg.bic_margin);
    let next_tests = match alternatives.is_empty() {
        true => vec![],
        false => {
            let rest = next_test::remaining(&candidates, &candidates[best].effect, &alternatives);
            match next_test::next_tests(cfg, sim, &rest) {
                Ok(mut t) => {
                    t.truncate(next_test::NEXT_TESTS);
                    t
                }
                Err(e) => {
                    warnings.push(format!("no next test: {e}"));
                    vec![]
                }
            }
        }
    };
    Ok(Diagnosis {
        effect: candidates[best].effect.clone(),
        effect_parameters: candidates[best].effect_parameters.clone(),
        description: candidates[best].description.clone(),
        reason: v.reason,
        rejected: v.rejected,
        unexplained: v.unexplained,
        indistinguishable: alternatives,
        next_tests,
        not_explained,
        error_before,
        error_after,
        held_out_error_before: candidates[0].held_out_error,
        held_out_error_after: candidates[best].held_out_error,
        base_parameters_before: candidates[0].base_parameters.clone(),
        base_parameters_after: candidates[best].base_parameters.clone(),
        candidates,
        verified: cfg.verify,
        observations: usable.len(),
        simulations: sim.simulations.load(std::sync::atomic::Ordering::SeqCst),
        cache_hits: sim.disk_hits.load(std::sync::atomic::Ordering::SeqCst),
        residuals_before: res_before,
        residuals_after: res_after,
        failures,
        warnings,
    })
}

/// Score `none`, every library effect and every discrepancy on the rows `usable` of `data`
/// (first-order, from the shared simulations `sens`); candidates and their fits, `none` first.
fn score_candidates(
    cfg: &DiagnoseConfig,
    sens: &Sensitivities,
    sigma: &[f64],
    data: &MeasuredData,
    usable: &[usize],
    library: &[ModelEffect],
) -> Result<(Vec<Candidate>, Vec<fit::Solution>)> {
    let runs = data.runs();
    let group: Vec<usize> = usable
        .iter()
        .map(|&i| runs.binary_search(&data.rows[i].run_key()).unwrap())
        .collect();
    let z: Vec<f64> = usable
        .iter()
        .map(|&i| (data.rows[i].value - sens.f0[i]) / sigma[i])
        .collect();
    let norm = |col: &[f64]| -> Vec<f64> { usable.iter().map(|&i| col[i] / sigma[i]).collect() };
    let base_cols: Vec<Vec<f64>> = sens.jacobian.iter().map(|c| norm(c)).collect();
    let m0 = &cfg.lab.model;
    let none = for_model("none", m0)?;
    let mut candidates = vec![];
    let mut fits = vec![];
    let n = usable.len();
    for (k, spec) in std::iter::once(&none).chain(library).enumerate() {
        let shift = (k > 0).then(|| norm(&sens.effect_shift[k - 1]));
        let problem = effect_problem(cfg, spec, &z, &base_cols, shift, &group)?;
        let (mut c, s) = score(
            cfg,
            spec.name,
            &problem,
            usize::from(k > 0 && spec.switch),
            n,
        )?;
        if k > 0 {
            let a = s.beta.get(cfg.parameters.len()).copied().unwrap_or(1.0);
            c.effect_parameters
                .insert(spec.parameter.to_string(), spec.value_at(a));
        }
        c.description = spec.doc.clone();
        candidates.push(c);
        fits.push(s);
    }
    let rows: Vec<&Observation> = usable.iter().map(|&i| &data.rows[i]).collect();
    let f0: Vec<f64> = usable.iter().map(|&i| sens.f0[i]).collect();
    let sig: Vec<f64> = usable.iter().map(|&i| sigma[i]).collect();
    let base = effect_problem(cfg, &none, &z, &base_cols, None, &group)?;
    for (d, column) in discrepancies(&rows, &f0, &sig) {
        let (c, s) = score_discrepancy(cfg, &base, d, column)?;
        candidates.push(c);
        fits.push(s);
    }
    Ok((candidates, fits))
}

/// Positions (in the fitted rows) whose normalised residual stays beyond `threshold` after
/// every candidate's fit and moves by no more than half under any of them.
fn stuck_rows(fits: &[fit::Solution], threshold: f64) -> Vec<usize> {
    let r0 = &fits[0].residuals;
    (0..r0.len())
        .filter(|&j| {
            fits.iter().all(|f| {
                let r = f.residuals[j];
                r.abs() > threshold && (r - r0[j]).abs() <= 0.5 * r0[j].abs()
            })
        })
        .collect()
}

/// The record of data row `i` that no candidate explains, with its residual.
fn not_explained_row(data: &MeasuredData, i: usize, residual_sigma: f64) -> NotExplained {
    let r = &data.rows[i];
    NotExplained {
        row: i + 1,
        run: r.run_key().label(),
        observable: r.observable.clone(),
        method: r.method.clone().unwrap_or_default(),
        residual_sigma,
    }
}

/// Candidates refined by Gauss–Newton besides `none`: the best by first-order BIC that beat it.
pub const REFINED_CANDIDATES: usize = 3;

/// Each candidate's share of `none`'s chi^2 that it explains: 1 - chi2 / chi2_none.
fn set_explained(candidates: &mut [Candidate]) {
    let chi2_none = candidates[0].chi2;
    for c in candidates.iter_mut() {
        c.explained = if chi2_none > 0.0 {
            1.0 - c.chi2 / chi2_none
        } else {
            0.0
        };
    }
}

/// The simulation failures behind the numbers a diagnosis reports: those of the runs whose
/// rows are missing from the declared model's predictions, its sensitivities or the residuals
/// before and after. (A run that fails only in a trial step of the Gauss-Newton refinement
/// makes that refinement fall back to its first-order fit, with a warning.)
fn failures_used(
    sim: &Simulator,
    data: &MeasuredData,
    rows: &[&Vec<f64>],
    sens: &Sensitivities,
) -> Vec<String> {
    let columns = rows
        .iter()
        .copied()
        .chain(&sens.jacobian)
        .chain(&sens.effect_shift);
    let mut labels: Vec<String> = vec![];
    for col in columns {
        for (i, v) in col.iter().enumerate() {
            if !v.is_finite() {
                labels.push(data.rows[i].run_key().label());
            }
        }
    }
    labels.sort();
    labels.dedup();
    let all = sim.failures.lock().unwrap();
    let mut out: Vec<String> = all
        .iter()
        .filter(|m| labels.iter().any(|l| m.starts_with(&format!("{l}: "))))
        .cloned()
        .collect();
    out.dedup();
    out
}

/// Refine `none` and the `REFINED_CANDIDATES` best candidates that beat it by the margin
/// (continuous magnitudes and discrepancies; switches and whole-number effects keep their
/// first-order fit) on re-simulated responses; rescore them and the explained shares. Returns
/// a warning per refinement that failed (its first-order fit is kept).
#[allow(clippy::too_many_arguments)]
fn refine(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    data: &MeasuredData,
    sigma: &[f64],
    usable: &[usize],
    library: &[ModelEffect],
    candidates: &mut [Candidate],
    fits: &[fit::Solution],
) -> Vec<String> {
    let mut order: Vec<usize> = (1..candidates.len())
        .filter(|&k| candidates[k].bic < candidates[0].bic - cfg.bic_margin)
        .collect();
    order.sort_by(|&a, &b| candidates[a].bic.total_cmp(&candidates[b].bic));
    order.truncate(REFINED_CANDIDATES);
    order.insert(0, 0);
    let none_first = candidates[0].chi2;
    let mut refined = vec![false; candidates.len()];
    let mut warnings = vec![];
    for k in order {
        let extra = match (&candidates[k].discrepancy, k) {
            (Some(d), _) => converge::Extra::Discrepancy(d.clone()),
            (None, 0) => converge::Extra::Nothing,
            (None, k) if library[k - 1].switch || library[k - 1].integer => continue,
            (None, k) => converge::Extra::Effect(library[k - 1].clone()),
        };
        let start = fits[k].beta.clone();
        match converge::converge(cfg, sim, data, sigma, usable, &extra, start) {
            Ok(c) => {
                rescore(&mut candidates[k], &extra, c, usable.len());
                refined[k] = true;
            }
            Err(e) => warnings.push(format!(
                "`{}`: the Gauss-Newton refinement failed ({e}); its first-order fit is kept",
                candidates[k].effect
            )),
        }
    }
    if refined[0] {
        let shift = candidates[0].chi2 - none_first;
        for k in (1..candidates.len()).filter(|&k| !refined[k]) {
            rebase(&mut candidates[k], shift, usable.len());
        }
    }
    set_explained(candidates);
    warnings
}

/// Move the chi^2 of a candidate that kept its first-order fit by `shift`, the change of
/// `none`'s chi^2 on re-simulation: it keeps its first-order gain over `none` (its first-order
/// chi^2 and `none`'s come from the same simulations; compared raw with a re-simulated `none`,
/// the re-simulation's own scatter would count as its gain or loss).
fn rebase(c: &mut Candidate, shift: f64, n: usize) {
    c.chi2 = (c.chi2 + shift).max(0.0);
    c.bic = bic(c.chi2, c.parameters_fitted, n);
    c.criterion = c.bic;
    c.aic = aic(c.chi2, c.parameters_fitted);
}

/// Put a converged fit into its candidate.
fn rescore(c: &mut Candidate, extra: &converge::Extra, conv: converge::Converged, n: usize) {
    c.chi2 = conv.chi2;
    c.bic = bic(conv.chi2, c.parameters_fitted, n);
    c.criterion = c.bic;
    c.aic = aic(conv.chi2, c.parameters_fitted);
    c.error = rms(&conv.residuals);
    c.base_parameters = conv.base;
    match (extra, conv.extra) {
        (converge::Extra::Effect(e), Some(v)) => {
            c.effect_parameters = BTreeMap::from([(e.parameter.to_string(), v)]);
        }
        (converge::Extra::Discrepancy(d), Some(v)) => {
            let d = Discrepancy {
                value: v,
                ..d.clone()
            };
            if let (Ok(name), Ok(text)) = (d.parameter(), d.describe()) {
                c.effect_parameters = BTreeMap::from([(name, v)]);
                c.description = text;
            }
            c.discrepancy = Some(d);
        }
        _ => {}
    }
    c.convergence = Some(Convergence {
        iterations: conv.iterations,
        converged: conv.converged,
        intervals: conv.intervals,
        path: conv.path,
    });
}

/// Solve a candidate's problem and score it (BIC, AIC, errors, base parameters); `extra`
/// counts parameters not in the problem's columns (a switch).
fn score(
    cfg: &DiagnoseConfig,
    name: &str,
    problem: &Problem,
    extra: usize,
    n: usize,
) -> Result<(Candidate, fit::Solution)> {
    let s = problem.solve()?;
    let k = problem.columns.len() + extra;
    let mut base_parameters = BTreeMap::new();
    for (j, p) in cfg.parameters.iter().enumerate() {
        base_parameters.insert(
            p.name.clone(),
            base_get(&cfg.lab.model, &p.name)? + s.beta[j],
        );
    }
    let b = bic(s.chi2, k, n);
    let c = Candidate {
        effect: name.to_string(),
        criterion: b,
        bic: b,
        aic: aic(s.chi2, k),
        chi2: s.chi2,
        parameters_fitted: k,
        explained: 0.0,
        error: rms(&s.residuals),
        held_out_error: rms(&s.held_out),
        effect_parameters: BTreeMap::new(),
        base_parameters,
        description: String::new(),
        discrepancy: None,
        convergence: None,
    };
    Ok((c, s))
}

/// Score discrepancy `d` with its normalised `column` added to the base model's problem.
fn score_discrepancy(
    cfg: &DiagnoseConfig,
    base: &Problem,
    d: Discrepancy,
    column: Vec<f64>,
) -> Result<(Candidate, fit::Solution)> {
    let mut problem = base.clone();
    problem.columns.push(column);
    problem.prior.push(f64::INFINITY);
    problem.bounds.push((f64::NEG_INFINITY, f64::INFINITY));
    problem.names.push(d.name());
    let (mut c, s) = score(cfg, &d.name(), &problem, 0, base.z.len())?;
    let d = Discrepancy {
        value: s.beta[cfg.parameters.len()],
        ..d
    };
    c.effect_parameters.insert(d.parameter()?, d.value);
    c.description = d.describe()?;
    c.discrepancy = Some(d);
    Ok((c, s))
}

/// The least-squares problem of one candidate: the base parameters (prior around the declared
/// values, bounded to their ranges) and, for a magnitude effect, its amplitude (bounded from
/// off to the top of its range for this model); a switch enters as a fixed offset `shift`.
fn effect_problem(
    cfg: &DiagnoseConfig,
    spec: &ModelEffect,
    z: &[f64],
    base_cols: &[Vec<f64>],
    shift: Option<Vec<f64>>,
    group: &[usize],
) -> Result<Problem> {
    let m0 = &cfg.lab.model;
    let mut problem = Problem {
        z: z.to_vec(),
        columns: base_cols.to_vec(),
        prior: cfg.parameters.iter().map(|p| p.prior_sd).collect(),
        bounds: cfg
            .parameters
            .iter()
            .map(|p| -> Result<(f64, f64)> {
                Ok((
                    p.range.0 - base_get(m0, &p.name)?,
                    p.range.1 - base_get(m0, &p.name)?,
                ))
            })
            .collect::<Result<_>>()?,
        group: group.to_vec(),
        names: cfg.parameters.iter().map(|p| p.name.clone()).collect(),
    };
    match (shift, spec.switch) {
        (None, _) => {}
        (Some(shift), true) => problem.z.iter_mut().zip(&shift).for_each(|(a, s)| *a -= s),
        (Some(shift), false) => {
            problem.columns.push(shift);
            problem.prior.push(f64::INFINITY);
            problem.bounds.push(spec.amplitude_bounds());
            problem.names.push(format!("{} amplitude", spec.name));
        }
    }
    Ok(problem)
}

/// RMS of the finite entries.
fn finite_rms(v: &[f64]) -> f64 {
    rms(&v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect::<Vec<_>>())
}

/// The declared model with a candidate's base parameters and physical effect.
pub fn model_of(m0: &LabModel, c: &Candidate) -> Result<LabModel> {
    let mut m = m0.clone();
    for (name, v) in &c.base_parameters {
        m = base_set(&m, name, *v)?;
    }
    match c.discrepancy {
        Some(_) => Ok(m),
        None => {
            let v = c.effect_parameters.values().next().copied().unwrap_or(0.0);
            apply(&m, &c.effect, v)
        }
    }
}

/// Simulated normalised residuals of a candidate: its model, then its discrepancy if any.
fn candidate_residuals(
    sim: &Simulator,
    m0: &LabModel,
    c: &Candidate,
    data: &MeasuredData,
    sigma: &[f64],
    replicates: u32,
) -> Result<Vec<f64>> {
    let f = sim.predict_rows_averaged(&model_of(m0, c)?, data, replicates);
    Ok(data
        .rows
        .iter()
        .zip(&f)
        .zip(sigma)
        .map(|((r, p), s)| {
            let p = c
                .discrepancy
                .as_ref()
                .map_or(*p, |d| d.apply(&r.observable, *p));
            (r.value - p) / s
        })
        .collect())
}

/// What a diagnosis reports about the candidate chosen by BIC.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The candidate reported (`none`, index 0, when the chosen one's error does not fall).
    pub best: usize,
    /// Why.
    pub reason: String,
    /// The chosen candidate when it is not reported.
    pub rejected: Option<String>,
    /// The error after stays above `cfg.unexplained_error`.
    pub unexplained: bool,
}

/// The verdict on candidate `chosen` whose error goes from `before` to `after` (re-simulated
/// with `cfg.verify`): reported only if the error falls; the residual left is unexplained
/// when the reported error stays above `cfg.unexplained_error`.
pub fn verdict(
    c: &[Candidate],
    chosen: usize,
    before: f64,
    after: f64,
    cfg: &DiagnoseConfig,
) -> Verdict {
    let mut reason = choice_reason(c, chosen, cfg.bic_margin);
    let falls = chosen == 0 || after < before;
    if !falls {
        let how = if cfg.verify {
            "re-simulated"
        } else {
            "first-order"
        };
        reason += &format!(
            "; but its {how} error does not fall ({before:.3} -> {after:.3}): not reported"
        );
    }
    let reported = if falls { after } else { before };
    let unexplained = reported > cfg.unexplained_error;
    if unexplained {
        reason += &format!(
            "; the error stays at {reported:.2} (> {}): not explained by any candidate",
            cfg.unexplained_error
        );
    }
    Verdict {
        best: if falls { chosen } else { 0 },
        reason,
        rejected: (!falls).then(|| c[chosen].effect.clone()),
        unexplained,
    }
}

/// Why candidate `chosen` was chosen (by BIC against `none`).
fn choice_reason(c: &[Candidate], chosen: usize, margin: f64) -> String {
    let best = (0..c.len())
        .min_by(|&a, &b| c[a].bic.total_cmp(&c[b].bic))
        .unwrap_or(0);
    let gain = c[0].bic - c[best].bic;
    match chosen {
        0 if best == 0 => "no candidate lowers the BIC of `none`".into(),
        0 => format!(
            "the best candidate `{}` lowers the BIC by {gain:.2}, within the margin {margin}",
            c[best].effect
        ),
        _ => format!(
            "`{}` lowers the BIC of `none` by {gain:.2} (margin {margin})",
            c[chosen].effect
        ),
    }
}

/// The candidates within `margin` BIC units of candidate `best` (which the data cannot tell
/// from it), lowest BIC first.
pub fn indistinguishable(c: &[Candidate], best: usize, margin: f64) -> Vec<Alternative> {
    let mut out: Vec<Alternative> = (0..c.len())
        .filter(|&k| k != best && c[k].bic <= c[best].bic + margin)
        .map(|k| Alternative {
            effect: c[k].effect.clone(),
            bic: c[k].bic,
            explained: c[k].explained,
        })
        .collect();
    out.sort_by(|a, b| a.bic.total_cmp(&b.bic));
    out
}

/// Fail unless `n` observations can fit `parameters` base parameters and one effect with a
/// degree of freedom left (checked before any simulation, and again on the usable ones).
pub fn enough_observations(n: usize, parameters: usize) -> Result<()> {
    match n >= parameters + 2 {
        true => Ok(()),
        false => Err(Error::invalid(format!(
            "{n} usable observations for {parameters} base parameters and an effect: need at \
             least {} (or calibrate fewer parameters: `parameters` in the config)",
            parameters + 2
        ))),
    }
}

/// Index of the chosen candidate: the lowest BIC if it beats `none` (index 0) by `margin`;
/// else `none`. (The held-out error is reported beside it, not used to choose: with a handful
/// of conditions, leaving one out often removes the only run that sees an effect.)
pub fn choose(c: &[Candidate], margin: f64) -> usize {
    let best = (0..c.len())
        .min_by(|&a, &b| c[a].bic.total_cmp(&c[b].bic))
        .unwrap_or(0);
    if c[best].bic < c[0].bic - margin {
        best
    } else {
        0
    }
}

/// Normalised residuals (data - simulation)/sigma of `model` (NaN where not simulated).
pub fn simulated_residuals(
    sim: &Simulator,
    model: &LabModel,
    data: &MeasuredData,
    sigma: &[f64],
) -> Vec<f64> {
    let f = sim.predict_rows(model, data);
    data.rows
        .iter()
        .zip(&f)
        .zip(sigma)
        .map(|((r, p), s)| (r.value - p) / s)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::lab::SeedShape;

    /// An 11-sphere chain with seed-steel restitution 0.9.
    fn user_config() -> DiagnoseConfig {
        let mut cfg = DiagnoseConfig::default();
        cfg.lab.model.seed = SeedShape::Chain { spheres: 11 };
        cfg.lab.model.seed_steel.restitution = 0.9;
        cfg
    }

    fn candidate(effect: &str, bic: f64, explained: f64) -> Candidate {
        Candidate {
            effect: effect.into(),
            criterion: bic,
            bic,
            aic: bic,
            chi2: bic,
            parameters_fitted: 1,
            explained,
            error: 0.0,
            held_out_error: 0.0,
            effect_parameters: BTreeMap::new(),
            base_parameters: BTreeMap::new(),
            description: String::new(),
            discrepancy: None,
            convergence: None,
        }
    }

    #[test]
    fn an_effect_whose_error_rises_is_not_reported_and_a_large_residual_is_unexplained() {
        let c = [
            candidate("none", 30.0, 0.0),
            candidate("cohesion", 20.0, 0.4),
        ];
        let cfg = DiagnoseConfig::default();
        assert_eq!(choose(&c, cfg.bic_margin), 1);
        let rose = verdict(&c, 1, 0.96, 1.25, &cfg);
        assert_eq!((rose.best, rose.rejected.as_deref()), (0, Some("cohesion")));
        assert!(rose.reason.contains("does not fall (0.960 -> 1.250)") && !rose.unexplained);
        let fell = verdict(&c, 1, 3.4, 1.1, &cfg);
        assert_eq!(
            (fell.best, fell.rejected, fell.unexplained),
            (1, None, false)
        );
        let stays = verdict(&c, 1, 3.6, 3.4, &cfg);
        assert!(stays.unexplained && stays.reason.contains("not explained by any candidate"));
        assert_eq!(stays.best, 1);
    }

    #[test]
    fn candidates_within_the_margin_are_indistinguishable() {
        let c = [
            candidate("none", 30.0, 0.0),
            candidate("cohesion", 20.0, 0.4),
            candidate("restitution", 21.5, 0.35),
            candidate("wall_friction", 25.0, 0.2),
        ];
        let alt = indistinguishable(&c, choose(&c, 2.0), 2.0);
        assert_eq!(alt.len(), 1);
        assert_eq!(
            (alt[0].effect.as_str(), alt[0].explained),
            ("restitution", 0.35)
        );
        // nothing beats none by the margin: the ones within it of none are listed
        let weak = [
            candidate("none", 30.0, 0.0),
            candidate("cohesion", 29.0, 0.1),
        ];
        assert_eq!(choose(&weak, 2.0), 0);
        assert_eq!(indistinguishable(&weak, 0, 2.0)[0].effect, "cohesion");
    }

    #[test]
    fn discrepancies_offset_observables_seen_twice_and_scale_varying_ones() {
        let row = |obs: &str| Observation {
            experiment: "drop".into(),
            conditions: Default::default(),
            replicate: 1,
            observable: obs.into(),
            value: 0.0,
            unit: "1".into(),
            uncertainty: None,
            method: None,
        };
        let rows = [
            row("rebound_height_ratio"),
            row("rolling_angle"),
            row("rebound_height_ratio"),
        ];
        let refs: Vec<&Observation> = rows.iter().collect();
        let d = discrepancies(&refs, &[0.2, 9.0, 0.4], &[0.01, 0.3, 0.02]);
        let names: Vec<String> = d.iter().map(|(d, _)| d.name()).collect();
        assert_eq!(
            names,
            ["offset:rebound_height_ratio", "scale:rebound_height_ratio"]
        );
        let close = |a: &[f64], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        assert!(close(&d[0].1, [100.0, 0.0, 50.0]), "{:?}", d[0].1);
        assert!(close(&d[1].1, [20.0, 0.0, 20.0]), "{:?}", d[1].1);
        let same = discrepancies(&refs, &[0.2, 9.0, 0.2], &[0.01, 0.3, 0.02]);
        assert_eq!(same.len(), 1, "equal predictions: an offset only");
    }

    #[test]
    fn a_residual_that_no_candidate_moves_is_not_explained() {
        let fit = |r: Vec<f64>| fit::Solution {
            beta: vec![],
            chi2: r.iter().map(|x| x * x).sum(),
            residuals: r.clone(),
            held_out: r,
        };
        // row 0 stays at ~3 sigma, row 1 is explained by the second candidate, row 2 is small
        let fits = [
            fit(vec![3.0, 3.0, 0.5]),
            fit(vec![2.9, 0.4, 0.5]),
            fit(vec![3.2, 2.8, 0.1]),
        ];
        assert_eq!(stuck_rows(&fits, 2.0), vec![0]);
        // moved by more than half by a candidate (still beyond 2): not reported
        let moved = [fit(vec![5.0]), fit(vec![2.4])];
        assert_eq!(stuck_rows(&moved, 2.0), Vec::<usize>::new());
    }

    #[test]
    fn a_candidate_left_unrefined_keeps_its_first_order_gain_over_none() {
        let mut c = candidate("wall_friction", 0.0, 0.0);
        c.chi2 = 40.0;
        c.parameters_fitted = 3;
        rebase(&mut c, 25.0, 20);
        assert!((c.chi2 - 65.0).abs() < 1e-12);
        assert!((c.bic - (65.0 + 3.0 * 20f64.ln())).abs() < 1e-9 && c.criterion == c.bic);
        rebase(&mut c, -100.0, 20);
        assert_eq!(c.chi2, 0.0);
    }

    #[test]
    fn replicates_that_scatter_beyond_the_lab_scatter_draw_a_warning_or_normalise() {
        let row = |lift: &str, replicate: u32, value: f64| Observation {
            experiment: "repose".into(),
            conditions: [("lift_speed_m_s".to_string(), lift.to_string())].into(),
            replicate,
            observable: "angle_of_repose".into(),
            value,
            unit: "deg".into(),
            uncertainty: None,
            method: None,
        };
        let data = |spread: f64| MeasuredData {
            condition_names: vec![],
            rows: vec![
                row("0.1", 1, 25.0 - spread),
                row("0.1", 2, 25.0 + spread),
                row("0.2", 1, 22.0 - spread),
                row("0.2", 2, 22.0 + spread),
            ],
        };
        let (sd, dof) = replicate_scatter(&data(4.0))["angle_of_repose"];
        assert!((sd - 32f64.sqrt()).abs() < 1e-9 && dof == 2, "{sd} {dof}");
        let w = replicate_warnings(&data(4.0)).unwrap();
        assert!(w.len() == 1 && w[0].contains("`angle_of_repose`"), "{w:?}");
        assert!(replicate_warnings(&data(1.0)).unwrap().is_empty());
        // normalised by the replicates where they scatter more than the lab, else the lab
        let lab = observable("angle_of_repose").unwrap().model_scatter;
        let wide = sigmas(&data(4.0), ResidualScatter::Replicates).unwrap();
        assert!(
            wide.iter().all(|s| (s - 32f64.sqrt()).abs() < 1e-9),
            "{wide:?}"
        );
        let narrow = sigmas(&data(0.1), ResidualScatter::Replicates).unwrap();
        assert!(narrow.iter().all(|s| *s == lab), "{narrow:?}");
        let carried = sigmas(&data(4.0), ResidualScatter::Lab).unwrap();
        assert!(carried.iter().all(|s| *s == lab), "{carried:?}");
    }

    #[test]
    fn library_effects_that_do_not_apply_are_left_out_with_a_warning() {
        let (kept, warnings) = user_config().candidate_effects().unwrap();
        let names: Vec<&str> = kept.iter().map(|e| e.name).collect();
        assert!(!names.contains(&"restitution") && names.contains(&"sphere_count"));
        assert_eq!(names.len(), EFFECTS.len() - 2);
        assert!(warnings.len() == 1 && warnings[0].contains("`restitution`"));
    }

    #[test]
    fn a_named_effect_that_does_not_apply_is_an_error_before_any_simulation() {
        let cfg = DiagnoseConfig {
            effects: vec!["restitution".into()],
            ..user_config()
        };
        let sim = Simulator::new(cfg.lab.clone());
        let data = MeasuredData {
            condition_names: vec![],
            rows: vec![],
        };
        let e = diagnose(&cfg, &sim, &data).unwrap_err().to_string();
        assert!(
            e.contains("`restitution`") && e.contains("amplitude bounds"),
            "{e}"
        );
        assert_eq!(sim.simulations.load(std::sync::atomic::Ordering::SeqCst), 0);
    }

    #[test]
    fn a_prediction_is_the_mean_over_the_realisations_that_give_each_observable() {
        let m = LabModel::cheap();
        let r = realisations(&m, 3);
        assert_eq!(r[0], m);
        assert!(r[1].random_seed != m.random_seed && r[2].random_seed != r[1].random_seed);
        let run = |pairs: &[(&str, f64)]| -> BTreeMap<String, f64> {
            pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
        };
        let mean = mean_observables(&[
            run(&[("angle_of_repose", 30.0), ("pile_height", 0.03)]),
            run(&[]),
            run(&[("angle_of_repose", 33.0)]),
        ]);
        assert_eq!(mean["angle_of_repose"], 31.5);
        assert_eq!(mean["pile_height"], 0.03);
        let mut lab = LabConfig::cheap();
        lab.model_replicates = 0;
        let e = lab.validate_at("lab").unwrap_err().to_string();
        assert!(
            e.contains("lab.model_replicates") && e.contains("[1, 64]"),
            "{e}"
        );
        let cfg = DiagnoseConfig::from_toml("verify_replicates = 65\n").map(|_| ());
        let e = cfg.unwrap_err().to_string();
        assert!(
            e.contains("verify_replicates") && e.contains("[1, 64]"),
            "{e}"
        );
        let cfg = DiagnoseConfig::from_toml("verify_replicates = 8\nscatter = \"replicates\"\n");
        let cfg = cfg.unwrap();
        assert_eq!(
            (cfg.verify_replicates, cfg.scatter),
            (Some(8), ResidualScatter::Replicates)
        );
    }

    #[test]
    fn a_users_own_effect_range_reaches_the_candidates_and_a_bad_one_is_an_error() {
        let mut cfg: DiagnoseConfig =
            toml::from_str("[effect_ranges.cohesion]\nrange = [1.0e4, 3.0e5]\nreference = 5.0e4\n")
                .unwrap();
        let (kept, _) = cfg.candidate_effects().unwrap();
        let c = kept.iter().find(|e| e.name == "cohesion").unwrap();
        assert_eq!((c.range, c.reference), ((1.0e4, 3.0e5), 5.0e4));
        cfg.effect_ranges.insert(
            "moisture".into(),
            EffectRange {
                range: (0.0, 1.0),
                reference: 0.5,
            },
        );
        let e = cfg.candidate_effects().unwrap_err().to_string();
        assert!(e.contains("effect_ranges") && e.contains("moisture"), "{e}");
    }
}
