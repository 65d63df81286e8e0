//! Calibration on the engine: the paper's Table 2 parameters set on a repose config, and the
//! repose simulation of a design point as a campaign response.

use crate::clump::ClumpModel;
use crate::error::{Error, Result};
use crate::experiments::repose::{run_repose, ReposeConfig};
use crate::study::campaign::{Point, Response};
use crate::study::chain::FactorSpec;

/// Set a Table 2 parameter, named as in its `name` column, on a repose config (shear modulus in
/// MPa as Table 2 gives it).
pub fn set_parameter(cfg: &mut ReposeConfig, name: &str, value: f64) -> Result<()> {
    match name {
        "poisson_ratio_seed" => cfg.seed_material.poisson_ratio = value,
        "shear_modulus_seed" => cfg.seed_material.shear_modulus = value * 1e6,
        "restitution_seed_seed" => cfg.seed_seed.restitution = value,
        "restitution_seed_steel" => cfg.seed_steel.restitution = value,
        "static_friction_seed_seed" => cfg.seed_seed.static_friction = value,
        "static_friction_seed_steel" => cfg.seed_steel.static_friction = value,
        "rolling_friction_seed_seed" => cfg.seed_seed.rolling_friction = value,
        "rolling_friction_seed_steel" => cfg.seed_steel.rolling_friction = value,
        _ => return Err(Error::invalid(format!("unknown calibration parameter `{name}` (Table 2 names: poisson_ratio_seed, shear_modulus_seed, restitution_seed_seed, restitution_seed_steel, static_friction_seed_seed, static_friction_seed_steel, rolling_friction_seed_seed, rolling_friction_seed_steel)"))),
    }
    Ok(())
}

/// The repose config field a Table 2 parameter sets (dotted path, as in the TOML file).
pub fn config_field(name: &str) -> Result<&'static str> {
    Ok(match name {
        "poisson_ratio_seed" => "seed_material.poisson_ratio",
        "shear_modulus_seed" => "seed_material.shear_modulus",
        "restitution_seed_seed" => "seed_seed.restitution",
        "restitution_seed_steel" => "seed_steel.restitution",
        "static_friction_seed_seed" => "seed_seed.static_friction",
        "static_friction_seed_steel" => "seed_steel.static_friction",
        "rolling_friction_seed_seed" => "seed_seed.rolling_friction",
        "rolling_friction_seed_steel" => "seed_steel.rolling_friction",
        _ => {
            return Err(Error::invalid(format!(
                "unknown calibration parameter `{name}`"
            )))
        }
    })
}

/// The value a Table 2 parameter takes in the config (shear modulus in MPa, as Table 2).
pub fn get_parameter(cfg: &ReposeConfig, name: &str) -> Result<f64> {
    Ok(match name {
        "poisson_ratio_seed" => cfg.seed_material.poisson_ratio,
        "shear_modulus_seed" => cfg.seed_material.shear_modulus / 1e6,
        "restitution_seed_seed" => cfg.seed_seed.restitution,
        "restitution_seed_steel" => cfg.seed_steel.restitution,
        "static_friction_seed_seed" => cfg.seed_seed.static_friction,
        "static_friction_seed_steel" => cfg.seed_steel.static_friction,
        "rolling_friction_seed_seed" => cfg.seed_seed.rolling_friction,
        "rolling_friction_seed_steel" => cfg.seed_steel.rolling_friction,
        _ => {
            return Err(Error::invalid(format!(
                "unknown calibration parameter `{name}`"
            )))
        }
    })
}

/// Physical bounds of a Table 2 parameter that a calibration path may go to beyond Table 2's
/// ranges: friction >= 0.05, restitution in (0, 1), Poisson's ratio below 0.5, moduli > 0.
pub fn physical_bounds(name: &str) -> Result<[f64; 2]> {
    config_field(name)?;
    Ok(
        if name.starts_with("static_friction") || name.starts_with("rolling_friction") {
            [0.05, f64::INFINITY]
        } else if name.starts_with("restitution") {
            [0.01, 0.99]
        } else if name.starts_with("poisson") {
            [0.0, 0.49]
        } else {
            [0.01, f64::INFINITY]
        },
    )
}

/// Table 2's factors with the physical bounds of their parameters.
pub fn with_physical_bounds(mut factors: Vec<FactorSpec>) -> Result<Vec<FactorSpec>> {
    for f in &mut factors {
        f.bounds = physical_bounds(&f.description)?;
    }
    Ok(factors)
}

/// The config of design point `p`: every factor of the point set through its Table 2 name; the
/// factors it leaves out keep the base config's values (Table 2 middle levels by default).
pub fn config_of_point(
    base: &ReposeConfig,
    factors: &[FactorSpec],
    p: &Point,
) -> Result<ReposeConfig> {
    let mut cfg = base.clone();
    for (letter, value) in &p.factors {
        let spec = factors.iter().find(|f| &f.name == letter).ok_or_else(|| {
            Error::invalid(format!(
                "design factor `{letter}` is not in the factor table"
            ))
        })?;
        set_parameter(&mut cfg, &spec.description, *value)?;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// The responses of a calibration run, in the stage CSV's order.
pub const RESPONSES: [&str; 2] = ["angle_deg", "pile_height_m"];

/// The complete config of design point `p` run with `seed` (no VTK frames).
pub fn point_config(
    base: &ReposeConfig,
    factors: &[FactorSpec],
    p: &Point,
    seed: u64,
) -> Result<ReposeConfig> {
    let mut cfg = config_of_point(base, factors, p)?;
    cfg.seed = seed;
    cfg.vtk_interval = 0.0;
    Ok(cfg)
}

/// Simulate design point `p` with `seed`: the response `angle_deg` (and the pile height).
pub fn repose_response(
    base: &ReposeConfig,
    clump: &ClumpModel,
    factors: &[FactorSpec],
    p: &Point,
    seed: u64,
) -> Result<Response> {
    let cfg = point_config(base, factors, p, seed)?;
    let (r, _) = run_repose(&cfg, clump, None, &mut |_| {})?;
    crate::study::plan::repose_responses(&r, &RESPONSES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_map_to_config_fields() {
        let mut c = ReposeConfig::default();
        set_parameter(&mut c, "shear_modulus_seed", 7.0).unwrap();
        set_parameter(&mut c, "rolling_friction_seed_steel", 0.2).unwrap();
        assert_eq!(c.seed_material.shear_modulus, 7.0e6);
        assert_eq!(c.seed_steel.rolling_friction, 0.2);
        assert!(set_parameter(&mut c, "moisture", 1.0)
            .unwrap_err()
            .to_string()
            .contains("moisture"));
    }
}
