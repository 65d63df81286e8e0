//! The library of candidate effects that the base model lacks. Each has a fixed name (used by
//! `synth` and `diagnose`), one parameter, a range and a reference value written for the
//! cheap 5-sphere model, and a rule ([`Relative`]) that carries them to any declared model
//! ([`for_model`]): the effect's range and reference follow the model's own value of the
//! parameter, are clipped to the parameter's physical limits, and an effect whose range is
//! empty for this model (or that the model already has) is not applicable. [`apply`]
//! switches an effect on in a [`LabModel`], so it reaches every experiment's config.

use serde::{Deserialize, Serialize};

use crate::contact::law::{LeverArm, RollingModel};
use crate::error::{Error, Result};
use crate::experiments::lab::LabModel;

/// How an effect's range and reference follow the declared model's own value of the parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Relative {
    /// Shifted by the model's value minus the cheap model's value.
    Offset,
    /// Multiplied by the model's value over the cheap model's value.
    Scale,
}

/// One candidate effect of the library.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EffectSpec {
    /// Fixed name.
    pub name: &'static str,
    /// Its parameter's name (with unit), empty for `none`.
    pub parameter: &'static str,
    /// Range for the cheap 5-sphere model (inclusive); `synth` draws from the model's range.
    pub range: (f64, f64),
    /// Reference value for the cheap model, at which the loop simulates the sensitivities.
    pub reference: f64,
    /// How range and reference follow the declared model.
    pub relative: Relative,
    /// Physical limits of the parameter (the model's range is clipped to them).
    pub limits: (f64, f64),
    /// A switch (the parameter is 1, on) rather than a magnitude.
    pub switch: bool,
    /// Whole numbers only.
    pub integer: bool,
    /// What it stands for (`{base}` is the declared model's value).
    pub doc: &'static str,
}

/// The library (`none` first).
pub const EFFECTS: &[EffectSpec] = &[
    EffectSpec {
        name: "none",
        parameter: "",
        range: (0.0, 0.0),
        reference: 0.0,
        relative: Relative::Offset,
        limits: (0.0, 0.0),
        switch: true,
        integer: false,
        doc: "the declared base model",
    },
    EffectSpec {
        name: "cohesion",
        parameter: "cohesion_j_m3",
        range: (5.0e3, 2.5e4),
        reference: 1.0e4,
        relative: Relative::Offset,
        limits: (0.0, 1.0e6),
        switch: false,
        integer: false,
        doc: "moisture bridges: EDEM linear cohesion k pi delta R* on seed-seed and seed-steel contacts",
    },
    EffectSpec {
        name: "size_distribution",
        parameter: "size_sd",
        range: (0.08, 0.2),
        reference: 0.15,
        relative: Relative::Offset,
        limits: (0.0, 0.5),
        switch: false,
        integer: false,
        doc: "seeds of several sizes (relative SD of size; 5 equally likely classes) instead of one",
    },
    EffectSpec {
        name: "rolling_lever_arm",
        parameter: "centre_of_mass",
        range: (1.0, 1.0),
        reference: 1.0,
        relative: Relative::Offset,
        limits: (0.0, 1.0),
        switch: true,
        integer: false,
        doc: "rolling torque lever = distance contact to centre of mass (EDEM) instead of sphere radius",
    },
    EffectSpec {
        name: "rolling_model",
        parameter: "elastic_plastic",
        range: (1.0, 1.0),
        reference: 1.0,
        relative: Relative::Offset,
        limits: (0.0, 1.0),
        switch: true,
        integer: false,
        doc: "elastic-plastic spring-dashpot rolling (Ai et al. 2011) instead of constant torque",
    },
    EffectSpec {
        name: "sphere_count",
        parameter: "spheres",
        range: (8.0, 12.0),
        reference: 9.0,
        relative: Relative::Scale,
        limits: (2.0, 1.0e5),
        switch: false,
        integer: true,
        doc: "a smoother clump surface: more spheres per seed than the model's {base}",
    },
    EffectSpec {
        name: "wall_friction",
        parameter: "apparatus_static_friction",
        range: (0.7, 0.95),
        reference: 0.85,
        relative: Relative::Offset,
        limits: (0.0, 2.0),
        switch: false,
        integer: false,
        doc: "seed-steel static friction of the repose cylinder and plate and the drum shell above the inclined-plane {base}",
    },
    EffectSpec {
        name: "restitution",
        parameter: "restitution_seed_steel",
        range: (0.6, 0.8),
        reference: 0.7,
        relative: Relative::Offset,
        limits: (0.01, 1.0),
        switch: false,
        integer: false,
        doc: "seed-steel restitution above the declared {base}",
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

/// The base model's value of an effect's parameter (the effect off); an error when the model
/// has no such value (the sphere count of a clump file).
pub fn base_value(name: &str, model: &LabModel) -> Result<f64> {
    Ok(match effect(name)?.name {
        "cohesion" => model.seed_seed.cohesion,
        "size_distribution" => model.size_sd,
        "sphere_count" => model.seed.spheres().ok_or_else(|| {
            Error::invalid("the seed is a clump file: its sphere count is fixed".to_string())
        })? as f64,
        "wall_friction" => model
            .apparatus_static_friction
            .unwrap_or(model.seed_steel.static_friction),
        "restitution" => model.seed_steel.restitution,
        _ => 0.0,
    })
}

/// An effect of the library carried to one declared model: its range and reference follow
/// the model's own value of the parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelEffect {
    /// Fixed name.
    pub name: &'static str,
    /// Its parameter's name (empty for `none`).
    pub parameter: &'static str,
    /// The declared model's value of the parameter (the effect off).
    pub base: f64,
    /// Range for this model (inclusive, within the physical limits).
    pub range: (f64, f64),
    /// Reference value for this model.
    pub reference: f64,
    /// A switch rather than a magnitude.
    pub switch: bool,
    /// Whole numbers only.
    pub integer: bool,
    /// What it stands for, with this model's value.
    pub doc: String,
}

impl ModelEffect {
    /// Bounds of the fitted amplitude a (parameter = base + a (reference - base)): from off
    /// (0) to the top of the range.
    pub fn amplitude_bounds(&self) -> (f64, f64) {
        (
            0.0,
            (self.range.1 - self.base) / (self.reference - self.base),
        )
    }

    /// The parameter value at amplitude `a` (whole for integer parameters).
    pub fn value_at(&self, a: f64) -> f64 {
        let v = match self.switch {
            true => self.reference,
            false => self.base + a * (self.reference - self.base),
        };
        match self.integer {
            true => v.round(),
            false => v,
        }
    }
}

/// Carry library value `v` (written for the cheap model, whose value is `cheap`) to a model
/// whose value is `base`.
fn carry(spec: &EffectSpec, v: f64, cheap: f64, base: f64) -> f64 {
    match spec.relative {
        Relative::Offset => base + (v - cheap),
        Relative::Scale => v * base / cheap,
    }
}

/// A user's own range and reference of an effect for the declared model (absolute values of
/// the effect's parameter), in place of the library's carried ones: `[effect_ranges.cohesion]
/// range = [2e4, 3e5]`, `reference = 5e4`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectRange {
    /// Inclusive range of the parameter (the fitted magnitude stays within its top).
    pub range: (f64, f64),
    /// The value at which the loop simulates the effect's sensitivities.
    pub reference: f64,
}

/// Effect `name` carried to `model`; an error naming the effect and its bounds when it is not
/// applicable: its range is empty or inverted for this model, its reference does not move the
/// parameter, or the model already has it.
pub fn for_model(name: &str, model: &LabModel) -> Result<ModelEffect> {
    for_model_with(name, model, None)
}

/// [`for_model`] with the user's own range and reference (`own`) in place of the carried
/// library ones; an error when `own` lies outside the parameter's physical limits, leaves
/// empty amplitude bounds, or is given for a switch.
pub fn for_model_with(
    name: &str,
    model: &LabModel,
    own: Option<&EffectRange>,
) -> Result<ModelEffect> {
    let spec = effect(name)?;
    let not = |why: String| {
        Error::invalid(format!(
            "effect `{name}` does not apply to this model: {why}"
        ))
    };
    let base = base_value(name, model).map_err(|e| not(e.to_string()))?;
    let cheap = base_value(name, &LabModel::cheap())?;
    let (lo, hi) = spec.limits;
    let (mut range, mut reference) = match own {
        Some(own) => check_own(spec, own)?,
        None => (
            (
                carry(spec, spec.range.0, cheap, base).max(lo),
                carry(spec, spec.range.1, cheap, base).min(hi),
            ),
            carry(spec, spec.reference, cheap, base),
        ),
    };
    if spec.integer {
        range = (range.0.ceil(), range.1.floor());
        reference = reference.round();
    }
    let m = ModelEffect {
        name: spec.name,
        parameter: spec.parameter,
        base,
        range,
        reference,
        switch: spec.switch,
        integer: spec.integer,
        doc: spec.doc.replace("{base}", &format!("{base}")),
    };
    if spec.name == "none" {
        return Ok(m);
    }
    if spec.switch {
        return match apply(model, name, reference)? == *model {
            true => Err(not("the model already has it".into())),
            false => Ok(m),
        };
    }
    let (a_lo, a_hi) = m.amplitude_bounds();
    let ordered = range.0 <= range.1 && range.0 <= reference && reference <= range.1;
    if !(ordered && a_hi.is_finite() && a_lo < a_hi && reference != base) {
        return Err(not(format!(
            "for the model's {} = {base}, its range [{}, {}] and reference {reference} leave \
             amplitude bounds [{a_lo}, {a_hi}] (physical limits [{lo}, {hi}])",
            spec.parameter, range.0, range.1
        )));
    }
    Ok(m)
}

/// The user's range and reference of `spec`, checked against its physical limits.
fn check_own(spec: &EffectSpec, own: &EffectRange) -> Result<((f64, f64), f64)> {
    let field = format!("effect_ranges.{}", spec.name);
    if spec.switch || spec.name == "none" {
        return Err(Error::invalid(format!(
            "{field}: `{}` is a switch, it has no range",
            spec.name
        )));
    }
    let (lo, hi) = spec.limits;
    let inside = |v: f64| v.is_finite() && (lo..=hi).contains(&v);
    let (a, b) = own.range;
    if !(inside(a) && inside(b) && a < b) {
        return Err(Error::OutOfRange {
            field: format!("{field}.range"),
            value: format!("[{a}, {b}]"),
            range: format!(
                "[low, high] with {lo} <= low < high <= {hi} ({})",
                spec.parameter
            ),
        });
    }
    if !(a..=b).contains(&own.reference) {
        return Err(Error::OutOfRange {
            field: format!("{field}.reference"),
            value: own.reference.to_string(),
            range: format!("[{a}, {b}] (its range)"),
        });
    }
    Ok((own.range, own.reference))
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
        "sphere_count" => m.seed = m.seed.with_spheres(value.round().max(2.0) as usize)?,
        "wall_friction" => m.apparatus_static_friction = Some(value),
        "restitution" => m.seed_steel.restitution = value,
        _ => unreachable!("every library effect is applied"),
    }
    m.validate("model")?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::lab::SeedShape;

    fn chain(spheres: usize) -> LabModel {
        LabModel {
            seed: SeedShape::Chain { spheres },
            ..LabModel::cheap()
        }
    }

    #[test]
    fn the_cheap_model_gets_the_library_as_written() {
        for spec in EFFECTS.iter().skip(1).filter(|s| !s.switch) {
            let e = for_model(spec.name, &LabModel::cheap()).unwrap();
            assert!((e.range.0 - spec.range.0).abs() < 1e-12, "{}", spec.name);
            assert!((e.range.1 - spec.range.1).abs() < 1e-12, "{}", spec.name);
            assert!(
                (e.reference - spec.reference).abs() < 1e-12,
                "{}",
                spec.name
            );
        }
    }

    #[test]
    fn sphere_count_follows_the_declared_sphere_count() {
        let e = for_model("sphere_count", &chain(11)).unwrap();
        assert_eq!((e.range, e.reference), ((18.0, 26.0), 20.0));
        assert!(e.doc.contains("model's 11"), "{}", e.doc);
        let (lo, hi) = e.amplitude_bounds();
        assert!(lo == 0.0 && (hi - 15.0 / 9.0).abs() < 1e-12, "{lo} {hi}");
    }

    #[test]
    fn an_effect_with_an_empty_range_for_the_model_does_not_apply() {
        let mut m = LabModel::cheap();
        m.seed_steel.restitution = 0.9;
        let err = for_model("restitution", &m).unwrap_err().to_string();
        assert!(
            err.contains("`restitution`") && err.contains("range [1.01"),
            "{err}"
        );
        m.contact.rolling.lever = LeverArm::CentreOfMass;
        let err = for_model("rolling_lever_arm", &m).unwrap_err().to_string();
        assert!(err.contains("already has it"), "{err}");
    }

    #[test]
    fn a_users_own_range_replaces_the_carried_one() {
        let own = EffectRange {
            range: (1.0e4, 3.0e5),
            reference: 5.0e4,
        };
        let e = for_model_with("cohesion", &LabModel::cheap(), Some(&own)).unwrap();
        assert_eq!((e.range, e.reference), ((1.0e4, 3.0e5), 5.0e4));
        // amplitude a: cohesion = 0 + a 5e4, so the top 3e5 is a = 6 (library: 2.5)
        let (lo, hi) = e.amplitude_bounds();
        assert!(lo == 0.0 && (hi - 6.0).abs() < 1e-12, "{lo} {hi}");
    }

    #[test]
    fn a_bad_own_range_names_its_field() {
        let m = LabModel::cheap();
        let err = |name: &str, range: (f64, f64), reference: f64| {
            let own = EffectRange { range, reference };
            for_model_with(name, &m, Some(&own))
                .unwrap_err()
                .to_string()
        };
        let e = err("cohesion", (1.0e4, 2.0e6), 5.0e4);
        assert!(
            e.contains("effect_ranges.cohesion.range") && e.contains("1000000"),
            "{e}"
        );
        let e = err("cohesion", (3.0e5, 1.0e4), 5.0e4);
        assert!(e.contains("effect_ranges.cohesion.range"), "{e}");
        let e = err("cohesion", (1.0e4, 3.0e5), 5.0e5);
        assert!(e.contains("effect_ranges.cohesion.reference"), "{e}");
        let e = err("rolling_model", (0.0, 1.0), 1.0);
        assert!(
            e.contains("effect_ranges.rolling_model") && e.contains("switch"),
            "{e}"
        );
    }
}
