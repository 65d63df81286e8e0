//! Materials, interaction pairs and the equivalent contact properties of a pair; the
//! time-step rules are in [`time_step`].

pub mod time_step;

use serde::{Deserialize, Serialize};

use crate::contact::law;
pub use crate::contact::law::{AttractiveForce, PairCoefficients};
use crate::error::{check_non_negative, check_positive, check_range, Result};
pub use time_step::{
    choose_time_step, clump_contact_time, hertz_contact_time, rayleigh_time_step,
    seed_wall_time_step, TimeStepConfig, TimeStepRule, STABILITY_FRACTION,
};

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
