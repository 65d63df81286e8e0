//! Materials, interaction pairs, equivalent contact properties and time-step rules.

use serde::{Deserialize, Serialize};

use crate::clump::model::ClumpModel;
use crate::clump::stiffness::{
    stiffest_pair_contact, stiffest_plate_contact, tangential_ratio, Probe,
};
use crate::contact::law;
use crate::error::{check_non_negative, check_positive, check_range, field, Result};

/// An elastic solid: density and elastic constants (the paper's intrinsic parameters).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name used to refer to the material in interactions (e.g. `peanut`, `steel`).
    pub name: String,
    /// Density (kg/m^3).
    pub density: f64,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Poisson's ratio, in (-1, 0.5]: 0.5 (incompressible) is admitted because the paper's
    /// Table 2 screens it as factor A's high level; nothing in the Hertz-Mindlin law is singular there.
    pub poisson_ratio: f64,
}

impl Material {
    /// A material from Young's modulus instead of the shear modulus (G = E / (2 (1 + nu))).
    pub fn from_youngs(name: &str, density: f64, youngs: f64, poisson_ratio: f64) -> Self {
        Material {
            name: name.into(),
            density,
            shear_modulus: youngs / (2.0 * (1.0 + poisson_ratio)),
            poisson_ratio,
        }
    }

    /// Young's modulus E = 2 G (1 + nu) (Pa).
    pub fn youngs(&self) -> f64 {
        2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)
    }

    /// The paper's peanut kernel: 1390 kg/m^3, G = 6 MPa, nu = 0.4 (Table 2 middle levels).
    pub fn peanut() -> Self {
        Material {
            name: "peanut".into(),
            density: 1390.0,
            shear_modulus: 6.0e6,
            poisson_ratio: 0.4,
        }
    }

    /// Structural steel as in EDEM's library: 7800 kg/m^3, G = 70 GPa, nu = 0.3.
    pub fn steel() -> Self {
        Material {
            name: "steel".into(),
            density: 7800.0,
            shear_modulus: 7.0e10,
            poisson_ratio: 0.3,
        }
    }

    /// Check every field; the error names the field (prefixed by `path`) and its range.
    pub fn validate(&self, path: &str) -> Result<()> {
        check_positive(&format!("{path}.density"), self.density)?;
        check_positive(&format!("{path}.shear_modulus"), self.shear_modulus)?;
        check_range(
            &format!("{path}.poisson_ratio"),
            self.poisson_ratio,
            -1.0,
            0.5,
            false,
            true,
        )
    }
}

/// Contact parameters of a pair of materials (the paper's Table 2: restitution, static and
/// rolling friction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interaction {
    /// First material's name.
    pub a: String,
    /// Second material's name.
    pub b: String,
    /// Coefficient of restitution, in (0, 1].
    pub restitution: f64,
    /// Static (Coulomb) friction coefficient, >= 0.
    pub static_friction: f64,
    /// Rolling friction coefficient, >= 0.
    pub rolling_friction: f64,
    /// Cohesion energy density k (J/m^3) of EDEM's linear cohesion: an attraction k A with the
    /// contact area A = pi delta R* (moisture bridges, simplified JKR). 0 in the base model.
    #[serde(default)]
    pub cohesion: f64,
}

impl Interaction {
    /// Peanut-peanut at the paper's calibrated optimum: e 0.6 (Table 2 C middle), mu_s 0.43, mu_r 0.50.
    pub fn peanut_peanut() -> Self {
        Interaction {
            a: "peanut".into(),
            b: "peanut".into(),
            restitution: 0.6,
            static_friction: 0.43,
            rolling_friction: 0.50,
            cohesion: 0.0,
        }
    }

    /// Peanut-steel at the paper's optimum: e 0.485 and mu_s 0.53 (Table 2 D, F middle), mu_r 0.12.
    pub fn peanut_steel() -> Self {
        Interaction {
            a: "peanut".into(),
            b: "steel".into(),
            restitution: 0.485,
            static_friction: 0.53,
            rolling_friction: 0.12,
            cohesion: 0.0,
        }
    }

    /// Check every field; the error names the field (prefixed by `path`) and its range.
    pub fn validate(&self, path: &str) -> Result<()> {
        check_range(
            &format!("{path}.restitution"),
            self.restitution,
            0.0,
            1.0,
            false,
            true,
        )?;
        check_non_negative(&format!("{path}.static_friction"), self.static_friction)?;
        check_non_negative(&format!("{path}.rolling_friction"), self.rolling_friction)?;
        check_non_negative(&format!("{path}.cohesion"), self.cohesion)
    }
}

/// What the law does when the damped normal force of a separating contact turns attractive.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractiveForce {
    /// Clamp the total normal force at zero (no pull). The damping is mapped so that the
    /// restitution obtained equals the restitution entered.
    #[default]
    Clamp,
    /// Allow the pull (as LIGGGHTS and EDEM do); the damping uses Eq 5 as printed.
    Allow,
}

/// Equivalent properties of a material pair, ready for the contact law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCoefficients {
    /// Equivalent Young's modulus E* (Pa): 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2.
    pub youngs_eff: f64,
    /// Equivalent shear modulus G* (Pa): 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2.
    pub shear_eff: f64,
    /// Damping ratio beta' = -ln e / sqrt(ln^2 e + pi^2) (>= 0), possibly mapped (see `AttractiveForce`).
    pub damping: f64,
    /// Coulomb friction coefficient.
    pub static_friction: f64,
    /// Rolling friction coefficient.
    pub rolling_friction: f64,
    /// Cohesion energy density (J/m^3).
    pub cohesion: f64,
    /// Whether the total normal force is clamped at zero.
    pub clamp_attractive: bool,
}

/// Equivalent Young's modulus E* = 1 / ((1 - v1^2)/E1 + (1 - v2^2)/E2) of two materials (Eq 4).
pub fn youngs_eff(m1: &Material, m2: &Material) -> f64 {
    let (n1, n2) = (m1.poisson_ratio, m2.poisson_ratio);
    1.0 / ((1.0 - n1 * n1) / m1.youngs() + (1.0 - n2 * n2) / m2.youngs())
}

impl PairCoefficients {
    /// The coefficients of materials `m1`, `m2` with interaction `it` under the `attractive` rule.
    pub fn new(
        m1: &Material,
        m2: &Material,
        it: &Interaction,
        attractive: AttractiveForce,
    ) -> Self {
        let (e1, e2) = (m1.youngs(), m2.youngs());
        let (n1, n2) = (m1.poisson_ratio, m2.poisson_ratio);
        let youngs_eff = youngs_eff(m1, m2);
        let shear_eff =
            1.0 / (2.0 * (2.0 - n1) * (1.0 + n1) / e1 + 2.0 * (2.0 - n2) * (1.0 + n2) / e2);
        let clamp = attractive == AttractiveForce::Clamp;
        let damping = if clamp {
            law::damping_for_restitution_clamped(it.restitution)
        } else {
            law::damping_ratio(it.restitution)
        };
        PairCoefficients {
            youngs_eff,
            shear_eff,
            damping,
            static_friction: it.static_friction,
            rolling_friction: it.rolling_friction,
            cohesion: it.cohesion,
            clamp_attractive: clamp,
        }
    }
}

/// Rayleigh time step of a sphere: T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s).
pub fn rayleigh_time_step(radius: f64, m: &Material) -> f64 {
    std::f64::consts::PI * radius * (m.density / m.shear_modulus).sqrt()
        / (0.1631 * m.poisson_ratio + 0.8766)
}

/// Hertz contact duration t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5) (s) of an elastic impact at speed v.
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, youngs_eff: f64, speed: f64) -> f64 {
    2.868 * (m_eff * m_eff / (r_eff * youngs_eff * youngs_eff * speed)).powf(0.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn youngs_and_shear_round_trip() {
        let m = Material::from_youngs("x", 1000.0, 1.0e9, 0.25);
        assert!((m.youngs() - 1.0e9).abs() < 1e-3);
        assert!((m.shear_modulus - 4.0e8).abs() < 1e-3);
    }

    #[test]
    fn rayleigh_step_of_peanut_sphere() {
        // pi * 1e-3 * sqrt(1390/6e6) / (0.1631*0.4 + 0.8766) = 5.07697e-5 s
        let t = rayleigh_time_step(1.0e-3, &Material::peanut());
        assert!((t - 5.07697e-5).abs() < 1e-9, "{t}");
    }

    #[test]
    fn bad_poisson_names_field() {
        let mut m = Material::peanut();
        m.poisson_ratio = 0.55;
        let e = m.validate("materials[0]").unwrap_err().to_string();
        assert!(
            e.contains("materials[0].poisson_ratio") && e.contains("(-1, 0.5]"),
            "{e}"
        );
    }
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
    let seed_seed = self::youngs_eff(m, m);
    let probe = |youngs_eff| Probe {
        youngs_eff,
        kt_ratio: kt,
        speed,
    };
    let plate = stiffest_plate_contact(clump, &probe(youngs_eff)).contact_time;
    plate.min(stiffest_pair_contact(clump, &probe(seed_seed)).contact_time)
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
