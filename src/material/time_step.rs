//! Time-step rules: the Rayleigh step of the smallest sphere (the paper: 25 % of it), the
//! clump's own contact time on the springs of its touching spheres (`clump::stiffness`), or a
//! fixed step; and the stability estimate a step is checked against.

use serde::{Deserialize, Serialize};

use super::Material;
use crate::clump::model::ClumpModel;
use crate::clump::stiffness::{
    stiffest_pair_contact, stiffest_plate_contact, tangential_ratio, Probe,
};
use crate::error::{check_positive, check_range, field, Result};

/// Rayleigh time step of a sphere: T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s).
pub fn rayleigh_time_step(radius: f64, m: &Material) -> f64 {
    std::f64::consts::PI * radius * (m.density / m.shear_modulus).sqrt()
        / (0.1631 * m.poisson_ratio + 0.8766)
}

/// Hertz contact duration t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5) (s) of an elastic impact at speed v.
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, youngs_eff: f64, speed: f64) -> f64 {
    2.868 * (m_eff * m_eff / (r_eff * youngs_eff * youngs_eff * speed)).powf(0.2)
}

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeStepRule {
    /// `fraction` of the Rayleigh time step of the smallest sphere (the paper: 25 %).
    Rayleigh,
    /// `fraction` of the clump's own contact time at `impact_speed`: the body (translation and
    /// rotation) on the springs of the surface spheres that touch a plate or another seed at once
    /// (`clump::stiffness`, the stiffest of many directions). A sphere inside a clump never
    /// vibrates on its own, the body does; a fine clump's many touching spheres stiffen it.
    ClumpHertz,
    /// `fixed` seconds.
    Fixed,
}

/// Time-step settings of an experiment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeStepConfig {
    /// The rule.
    pub rule: TimeStepRule,
    /// Fraction of the rule's reference time.
    pub fraction: f64,
    /// Impact speed for the Hertz durations (m/s).
    pub impact_speed: f64,
    /// Step for the `fixed` rule (s).
    #[serde(default)]
    pub fixed: f64,
    /// Accept a step above the stability estimate.
    #[serde(default)]
    pub force: bool,
}

impl Default for TimeStepConfig {
    fn default() -> Self {
        TimeStepConfig {
            rule: TimeStepRule::Rayleigh,
            fraction: 0.25,
            impact_speed: 2.0,
            fixed: 0.0,
            force: false,
        }
    }
}

impl TimeStepConfig {
    /// Check the fields the rule uses; errors name them under `path` (e.g. `time_step`).
    pub fn validate(&self, path: &str) -> Result<()> {
        check_positive(&field(path, "impact_speed"), self.impact_speed)?;
        match self.rule {
            TimeStepRule::Fixed => check_positive(&field(path, "fixed"), self.fixed),
            _ => check_range(
                &field(path, "fraction"),
                self.fraction,
                0.0,
                1.0,
                false,
                true,
            ),
        }
    }
}

/// Fraction of the clump's contact time (`clump::stiffness`) above which a step is refused
/// (unless forced). Undamped Verlet is stable below 2/omega_max = 0.50 of that time; measured on
/// the 450-seed pile, steps of 0.19-0.28 of it ran at 368-2823 spheres and 0.37
/// blew up at 9772, so the limit is 0.3.
pub const STABILITY_FRACTION: f64 = 0.3;

/// The clump's contact time (s): the shorter of its stiffest plate contact (partner modulus
/// `youngs_eff`) and its stiffest contact with another seed of material `m` (both bodies free),
/// at `speed`; see `clump::stiffness`.
pub fn clump_contact_time(clump: &ClumpModel, m: &Material, youngs_eff: f64, speed: f64) -> f64 {
    let kt = tangential_ratio(m.poisson_ratio);
    let seed_seed = super::youngs_eff(m, m);
    let probe = |youngs_eff| Probe {
        youngs_eff,
        kt_ratio: kt,
        speed,
    };
    let plate = stiffest_plate_contact(clump, &probe(youngs_eff)).contact_time;
    plate.min(stiffest_pair_contact(clump, &probe(seed_seed)).contact_time)
}

/// [`choose_time_step`] for `clump` of material `seed` meeting walls of material `wall` through
/// the interaction `seed_wall`: the equivalent modulus is that pair's (Eq 4).
pub fn seed_wall_time_step(
    cfg: &TimeStepConfig,
    clump: &ClumpModel,
    seed: &Material,
    wall: &Material,
    seed_wall: &super::Interaction,
    attractive: super::AttractiveForce,
) -> Result<(f64, f64)> {
    let youngs_eff = super::PairCoefficients::new(seed, wall, seed_wall, attractive).youngs_eff;
    choose_time_step(cfg, clump, seed, youngs_eff)
}

/// The time step of `cfg` and the stability estimate, for `clump` of material `m` meeting a
/// wall with equivalent modulus `youngs_eff`. Both use the clump's contact time
/// (`clump_contact_time`), which counts the spheres that touch at once.
pub fn choose_time_step(
    cfg: &TimeStepConfig,
    clump: &ClumpModel,
    m: &Material,
    youngs_eff: f64,
) -> Result<(f64, f64)> {
    cfg.validate("time_step")?;
    let t_c = clump_contact_time(clump, m, youngs_eff, cfg.impact_speed);
    let stable = STABILITY_FRACTION * t_c;
    let dt = match cfg.rule {
        TimeStepRule::Rayleigh => cfg.fraction * rayleigh_time_step(clump.min_radius(), m),
        TimeStepRule::ClumpHertz => cfg.fraction * t_c,
        TimeStepRule::Fixed => cfg.fixed,
    };
    if dt > stable && !cfg.force {
        return Err(crate::Error::OutOfRange {
            field: "time_step".into(),
            value: format!("{dt:e} s"),
            range: format!("<= {stable:e} s (stability estimate: {STABILITY_FRACTION} of the clump's contact time on its touching spheres; set time_step.force = true to accept)"),
        });
    }
    Ok((dt, stable))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_step_of_peanut_sphere() {
        // pi * 1e-3 * sqrt(1390/6e6) / (0.1631*0.4 + 0.8766) = 5.07697e-5 s
        let t = rayleigh_time_step(1.0e-3, &Material::peanut());
        assert!((t - 5.07697e-5).abs() < 1e-9, "{t}");
    }
}
