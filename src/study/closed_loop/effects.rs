//! The library of candidate effects that the base model lacks. Each has a fixed name (used by
//! `synth` and `diagnose`), one parameter with its physical range, a reference value at which
//! the loop simulates its sensitivities, and is off in the base model. [`apply`] switches an
//! effect on in a [`LabModel`], so it reaches every experiment's config.

use serde::{Deserialize, Serialize};

use crate::contact::law::{LeverArm, RollingModel};
use crate::error::{Error, Result};
use crate::experiments::lab::LabModel;

/// One candidate effect.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EffectSpec {
    /// Fixed name.
    pub name: &'static str,
    /// Its parameter's name (with unit), empty for `none`.
    pub parameter: &'static str,
    /// Physical range that `synth` draws from (inclusive).
    pub range: (f64, f64),
    /// Value at which the loop simulates the effect's sensitivities.
    pub reference: f64,
    /// A switch (the parameter is 1, on) rather than a magnitude.
    pub switch: bool,
    /// Whole numbers only.
    pub integer: bool,
    /// What it stands for.
    pub doc: &'static str,
}

/// The library (`none` first).
pub const EFFECTS: &[EffectSpec] = &[
    EffectSpec {
        name: "none",
        parameter: "",
        range: (0.0, 0.0),
        reference: 0.0,
        switch: true,
        integer: false,
        doc: "the declared base model",
    },
    EffectSpec {
        name: "cohesion",
        parameter: "cohesion_j_m3",
        range: (5.0e3, 2.5e4),
        reference: 1.0e4,
        switch: false,
        integer: false,
        doc: "moisture bridges: EDEM linear cohesion k pi delta R* on seed-seed and seed-steel contacts",
    },
    EffectSpec {
        name: "size_distribution",
        parameter: "size_sd",
        range: (0.08, 0.2),
        reference: 0.15,
        switch: false,
        integer: false,
        doc: "seeds of several sizes (relative SD of size; 5 equally likely classes) instead of one",
    },
    EffectSpec {
        name: "rolling_lever_arm",
        parameter: "centre_of_mass",
        range: (1.0, 1.0),
        reference: 1.0,
        switch: true,
        integer: false,
        doc: "rolling torque lever = distance contact to centre of mass (EDEM) instead of sphere radius",
    },
    EffectSpec {
        name: "rolling_model",
        parameter: "elastic_plastic",
        range: (1.0, 1.0),
        reference: 1.0,
        switch: true,
        integer: false,
        doc: "elastic-plastic spring-dashpot rolling (Ai et al. 2011) instead of constant torque",
    },
    EffectSpec {
        name: "sphere_count",
        parameter: "spheres",
        range: (8.0, 12.0),
        reference: 9.0,
        switch: false,
        integer: true,
        doc: "a smoother clump surface: more spheres per seed than the model's 5",
    },
    EffectSpec {
        name: "wall_friction",
        parameter: "apparatus_static_friction",
        range: (0.7, 0.95),
        reference: 0.85,
        switch: false,
        integer: false,
        doc: "seed-steel static friction of the repose cylinder and plate and the drum shell differing from the inclined-plane value",
    },
    EffectSpec {
        name: "restitution",
        parameter: "restitution_seed_steel",
        range: (0.6, 0.8),
        reference: 0.7,
        switch: false,
        integer: false,
        doc: "seed-steel restitution differing from the declared value",
    },
];

/// The spec of an effect by name; the error lists the known names.
pub fn effect(name: &str) -> Result<&'static EffectSpec> {
    EFFECTS.iter().find(|e| e.name == name).ok_or_else(|| {
        let known: Vec<&str> = EFFECTS.iter().map(|e| e.name).collect();
        Error::invalid(format!(
            "unknown effect `{name}` (known: {})",
            known.join(", ")
        ))
    })
}

/// The base model's value of an effect's parameter (the effect off).
pub fn base_value(name: &str, model: &LabModel) -> Result<f64> {
    Ok(match effect(name)?.name {
        "cohesion" => model.seed_seed.cohesion,
        "size_distribution" => model.size_sd,
        "sphere_count" => model.seed.spheres() as f64,
        "wall_friction" => model
            .apparatus_static_friction
            .unwrap_or(model.seed_steel.static_friction),
        "restitution" => model.seed_steel.restitution,
        _ => 0.0,
    })
}

/// An effect with its parameter value, as `synth` writes it into the truth file and
/// `diagnose` reports it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectValue {
    /// Effect name.
    pub effect: String,
    /// Parameter name to value (empty for `none`).
    pub parameters: std::collections::BTreeMap<String, f64>,
}

/// `model` with effect `name` switched on at parameter `value` (ignored by switches and `none`).
pub fn apply(model: &LabModel, name: &str, value: f64) -> Result<LabModel> {
    let mut m = model.clone();
    match effect(name)?.name {
        "none" => {}
        "cohesion" => {
            m.seed_seed.cohesion = value;
            m.seed_steel.cohesion = value;
        }
        "size_distribution" => m.size_sd = value,
        "rolling_lever_arm" => m.contact.rolling.lever = LeverArm::CentreOfMass,
        "rolling_model" => m.contact.rolling.model = RollingModel::ElasticPlastic,
        "sphere_count" => m.seed = m.seed.with_spheres(value.round().max(2.0) as usize),
        "wall_friction" => m.apparatus_static_friction = Some(value),
        "restitution" => m.seed_steel.restitution = value,
        _ => unreachable!("every library effect is applied"),
    }
    m.validate("model")?;
    Ok(m)
}
