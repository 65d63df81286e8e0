//! Blind data: measured-style observations from a truth model with one effect switched on at
//! a random magnitude within its range, base parameters moved a little off the declared
//! values, another random seed than the loop's, and measurement noise. Nothing in the data
//! names the effect; the truth goes to a separate record.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::data::{MeasuredData, Observation, RunKey};
use super::effects::{apply, effect, for_model_with, EffectRange, EFFECTS};
use super::{base_get, base_set, Simulator};
use crate::error::Result;
use crate::experiments::lab::{is_default_key, observable, Conditions, LabModel};

/// The runs of an experiment plan.
pub fn plan(name: &str) -> Result<Vec<RunKey>> {
    let run = |e: &str, c: &[(&str, &str)]| RunKey {
        experiment: e.into(),
        conditions: c
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<Conditions>(),
    };
    let cheap = vec![
        run("inclined_sliding", &[("surface", "steel")]),
        run("inclined_sliding", &[("surface", "peanut")]),
        run("inclined_rolling", &[("surface", "steel")]),
        run("drop", &[("drop_height_m", "0.05")]),
        run("drop", &[("drop_height_m", "0.1")]),
        run("repose", &[("lift_speed_m_s", "0.2")]),
        // designed to separate the effects (see `clumpdem identify`): a roller of two seeds
        // end to end (its contacts far from the centre of mass: the lever arm), sliding on a
        // coupon of the apparatus steel (wall friction), the caliper sample (size spread), and
        // tilted drops on a plate of seeds (the rolling model's torque during the impact)
        run(
            "inclined_rolling",
            &[("surface", "steel"), ("bonded_seeds", "2")],
        ),
        run("inclined_sliding", &[("surface", "apparatus")]),
        run("sizing", &[]),
        run(
            "drop",
            &[
                ("drop_height_m", "0.05"),
                ("drop_tilt_deg", "65"),
                ("surface", "peanut"),
            ],
        ),
        run(
            "drop",
            &[
                ("drop_height_m", "0.05"),
                ("drop_tilt_deg", "75"),
                ("surface", "peanut"),
            ],
        ),
    ];
    match name {
        "cheap" => Ok(cheap),
        "standard" => Ok(cheap
            .into_iter()
            .chain([
                run("repose", &[("lift_speed_m_s", "0.1")]),
                run(
                    "repose",
                    &[("cylinder_diameter_m", "0.04"), ("lift_speed_m_s", "0.2")],
                ),
                run("drum", &[("rotation_speed_rad_s", "3")]),
            ])
            .collect()),
        _ => Err(crate::Error::invalid(format!(
            "unknown plan `{name}` (known: cheap, standard)"
        ))),
    }
}

/// What `synth` hides from `diagnose`: the effect, its parameter, the base parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Effect name.
    pub effect: String,
    /// Its parameter (empty for `none` and switches are 1).
    pub parameters: BTreeMap<String, f64>,
    /// Base parameters of the truth model.
    pub base_parameters: BTreeMap<String, f64>,
    /// Random seed of the truth simulations.
    pub random_seed: u64,
    /// Relative measurement noise (fraction of the lab scatter per observable).
    pub noise: f64,
}

/// Settings of a synthetic data set.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthConfig {
    /// The declared model (truth = this with offsets and one effect).
    pub model: LabModel,
    /// Base parameters moved off the declared value by up to +-offset (name, offset).
    pub offsets: Vec<(String, f64)>,
    /// Noise SD as a multiple of each observable's lab scatter (also written as uncertainty).
    pub noise: f64,
    /// Replicates per run (different random seeds of the truth).
    pub replicates: u32,
    /// The effect's magnitude (None: drawn at random within its range for the model).
    pub magnitude: Option<f64>,
    /// The user's own effect ranges (as in the diagnose config), in place of the carried ones.
    pub effect_ranges: BTreeMap<String, EffectRange>,
}

impl SynthConfig {
    /// The default: mu_s +-0.03 and mu_r +-0.05 off the declared model, noise 0.5 scatter.
    pub fn new(model: LabModel) -> Self {
        SynthConfig {
            model,
            offsets: vec![
                ("seed_seed.static_friction".into(), 0.03),
                ("seed_seed.rolling_friction".into(), 0.05),
            ],
            noise: 0.5,
            replicates: 1,
            magnitude: None,
            effect_ranges: BTreeMap::new(),
        }
    }
}

/// Draw a truth: `effect` (or a random library effect for `random`) at a random magnitude.
pub fn draw_truth(cfg: &SynthConfig, effect_name: &str, seed: u64) -> Result<(Truth, LabModel)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let name = match effect_name {
        "random" => EFFECTS[rng.gen_range(0..EFFECTS.len())].name,
        n => effect(n)?.name,
    };
    let spec = for_model_with(name, &cfg.model, cfg.effect_ranges.get(name))?;
    let mut m = cfg.model.clone();
    let mut base = BTreeMap::new();
    for (p, d) in &cfg.offsets {
        let v = base_get(&m, p)? + rng.gen_range(-*d..=*d);
        m = base_set(&m, p, v)?;
        base.insert(p.clone(), v);
    }
    let mut parameters = BTreeMap::new();
    let v = match (cfg.magnitude, spec.integer) {
        (Some(v), _) => v,
        (None, true) => rng.gen_range(spec.range.0 as i64..=spec.range.1 as i64) as f64,
        (None, false) if spec.range.0 < spec.range.1 => rng.gen_range(spec.range.0..=spec.range.1),
        (None, false) => spec.range.0,
    };
    if name != "none" {
        parameters.insert(spec.parameter.to_string(), v);
    }
    let m = apply(&m, name, v)?;
    let random_seed = 1000 + seed;
    Ok((
        Truth {
            effect: name.into(),
            parameters,
            base_parameters: base,
            random_seed,
            noise: cfg.noise,
        },
        LabModel { random_seed, ..m },
    ))
}

/// Simulate the truth on `runs` and write measured-style data with noise.
pub fn synth(
    cfg: &SynthConfig,
    sim: &Simulator,
    runs: &[RunKey],
    effect_name: &str,
    seed: u64,
) -> Result<(MeasuredData, Truth)> {
    let (truth, model) = draw_truth(cfg, effect_name, seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5eed);
    let mut rows = vec![];
    for rep in 0..cfg.replicates {
        let m = LabModel {
            random_seed: model.random_seed + 100 * rep as u64,
            ..model.clone()
        };
        let out = sim.predict_realisation(&m, runs);
        for (run, obs) in runs.iter().zip(out) {
            for (name, value) in obs {
                if name == "seeds_lost" || !is_default_key(&name) {
                    continue;
                }
                let spec = observable(&name)?;
                let u = cfg.noise * spec.model_scatter;
                rows.push(Observation {
                    experiment: run.experiment.clone(),
                    conditions: run.conditions.clone(),
                    replicate: rep + 1,
                    observable: name,
                    value: value + u * normal(&mut rng),
                    unit: spec.unit.into(),
                    uncertainty: Some(u),
                    method: None,
                });
            }
        }
    }
    Ok((
        MeasuredData {
            condition_names: vec![],
            rows,
        },
        truth,
    ))
}

/// A standard normal draw (Box-Muller, Box & Muller 1958).
pub fn normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
