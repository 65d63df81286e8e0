//! The seed model that every lab experiment runs: clump, size distribution, materials,
//! interactions, apparatus wall friction, contact options, random seed.

use serde::{Deserialize, Serialize};

use crate::api::{Domain, Simulation, SimulationConfig};
use crate::clump::{ClumpModel, ClumpSphere};
use crate::error::{check_range, Error, Result};
use crate::experiments::repose::ReposeConfig;
use crate::material::{choose_time_step, Interaction, Material, PairCoefficients, TimeStepConfig};
use crate::world::ContactOptions;

/// Which clump stands for a seed: every clump source the repose test accepts (the chain, the
/// shipped or generated peanut, a clump file).
pub use crate::experiments::repose::ClumpSource as SeedShape;

/// The model of a seed and its contacts, as every lab experiment uses it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabModel {
    /// The clump.
    pub seed: SeedShape,
    /// Relative standard deviation of seed size (0: one size, the base model).
    pub size_sd: f64,
    /// Number of equally likely size classes drawn when `size_sd` > 0.
    pub size_classes: usize,
    /// Seed material.
    pub seed_material: Material,
    /// Steel (plates, cylinders, drum).
    pub steel: Material,
    /// Seed-seed interaction.
    pub seed_seed: Interaction,
    /// Seed-steel interaction as the inclined-plane test measures it.
    pub seed_steel: Interaction,
    /// Seed-steel static friction of the repose cylinder and plate and the drum shell, when it
    /// differs from the inclined-plane value (None: the same; the base model).
    pub apparatus_static_friction: Option<f64>,
    /// Contact-law options (rolling model, lever arm, direction).
    pub contact: ContactOptions,
    /// Time-step rule.
    pub time_step: TimeStepConfig,
    /// Random seed of every stochastic part (factories, orientations).
    pub random_seed: u64,
}

impl Default for LabModel {
    fn default() -> Self {
        LabModel::cheap()
    }
}

impl LabModel {
    /// The paper's calibrated optimum on a coarse 5-sphere chain seed.
    pub fn cheap() -> Self {
        let r = ReposeConfig::default();
        LabModel {
            seed: SeedShape::Chain { spheres: 5 },
            size_sd: 0.0,
            size_classes: 5,
            seed_material: r.seed_material,
            steel: r.steel,
            seed_seed: r.seed_seed,
            seed_steel: r.seed_steel,
            apparatus_static_friction: None,
            contact: r.contact,
            time_step: r.time_step,
            random_seed: 1,
        }
    }

    /// The paper's calibrated optimum on the 1176-sphere peanut.
    pub fn full() -> Self {
        LabModel {
            seed: SeedShape::Peanut { spheres: 1176 },
            ..LabModel::cheap()
        }
    }

    /// Check the fields; errors name them under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        check_range(
            &format!("{path}.size_sd"),
            self.size_sd,
            0.0,
            0.5,
            true,
            true,
        )?;
        if self.size_classes == 0 || self.size_classes > 50 {
            return Err(Error::OutOfRange {
                field: format!("{path}.size_classes"),
                value: self.size_classes.to_string(),
                range: "[1, 50]".into(),
            });
        }
        self.seed_material
            .validate(&format!("{path}.seed_material"))?;
        self.steel.validate(&format!("{path}.steel"))?;
        self.seed_seed.validate(&format!("{path}.seed_seed"))?;
        self.seed_steel.validate(&format!("{path}.seed_steel"))?;
        if let SeedShape::Chain { spheres } = self.seed {
            if spheres < 2 {
                return Err(Error::OutOfRange {
                    field: format!("{path}.seed.spheres"),
                    value: spheres.to_string(),
                    range: ">= 2 (a chain)".into(),
                });
            }
        }
        self.contact.validate(&format!("{path}.contact"))?;
        self.time_step.validate(&format!("{path}.time_step"))?;
        if let Some(mu) = self.apparatus_static_friction {
            check_range(
                &format!("{path}.apparatus_static_friction"),
                mu,
                0.0,
                2.0,
                true,
                true,
            )?;
        }
        Ok(())
    }

    /// The seed's clump (a clump file gets the seed material's density).
    pub fn seed_clump(&self) -> Result<ClumpModel> {
        self.seed.load(self.seed_material.density)
    }

    /// The seed-steel interaction of the apparatus (repose cylinder and plate, drum).
    pub fn apparatus_interaction(&self) -> Interaction {
        let mut it = self.seed_steel.clone();
        if let Some(mu) = self.apparatus_static_friction {
            it.static_friction = mu;
        }
        it
    }

    /// The clumps the bulk tests draw from: one, or `size_classes` scaled copies at the normal
    /// quantiles (k + 1/2)/K of a relative size SD `size_sd` (mean size kept).
    pub fn clumps(&self) -> Result<Vec<ClumpModel>> {
        let base = self.seed_clump()?;
        if self.size_sd == 0.0 || self.size_classes == 1 {
            return Ok(vec![base]);
        }
        let k = self.size_classes;
        Ok((0..k)
            .map(|i| {
                let z = normal_quantile((i as f64 + 0.5) / k as f64);
                scaled_clump(&base, (1.0 + self.size_sd * z).max(0.3))
            })
            .collect())
    }

    /// A simulation with the seed material and steel, their interactions (seed-steel as the
    /// apparatus has it when `apparatus`), the time step of `clump` and a skin of half its
    /// smallest sphere.
    pub fn world(&self, clump: &ClumpModel, apparatus: bool) -> Result<Simulation> {
        let e_eff = PairCoefficients::new(
            &self.seed_material,
            &self.steel,
            &self.seed_steel,
            self.contact.attractive,
        )
        .youngs_eff;
        let (dt, _) = choose_time_step(&self.time_step, clump, &self.seed_material, e_eff)?;
        let mut w = Simulation::new(SimulationConfig {
            domain: Domain::laboratory(),
            time_step: dt,
            skin: 0.5 * clump.min_radius(),
            contact: self.contact,
            ..SimulationConfig::default()
        })?;
        w.add_material(self.seed_material.clone())?;
        w.add_material(self.steel.clone())?;
        w.set_interaction(self.seed_seed.clone())?;
        w.set_interaction(match apparatus {
            true => self.apparatus_interaction(),
            false => self.seed_steel.clone(),
        })?;
        Ok(w)
    }
}

/// A clump scaled by `s`: positions and radii times s, mass s^3, inertia s^5.
pub fn scaled_clump(c: &ClumpModel, s: f64) -> ClumpModel {
    ClumpModel {
        name: format!("{}-x{s:.3}", c.name),
        spheres: c
            .spheres
            .iter()
            .map(|p| ClumpSphere {
                center: p.center.map(|x| x * s),
                radius: p.radius * s,
                surface: p.surface,
            })
            .collect(),
        mass: c.mass * s.powi(3),
        principal_inertia: c.principal_inertia.map(|i| i * s.powi(5)),
    }
}

/// The standard normal quantile (statrs' inverse normal CDF).
pub fn normal_quantile(p: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::new(0.0, 1.0).expect("unit normal").inverse_cdf(p)
}

/// A clump made of `seed` copies glued rigidly in a row along body axis `axis` (0 = x, the
/// long axis: end to end, a roller; 1 = y: side by side, the bonded-seed plate of the
/// inclined-plane test), `spacing` apart. Mass properties by the parallel-axis rule.
pub fn bonded_row(seed: &ClumpModel, copies: usize, spacing: f64, axis: usize) -> ClumpModel {
    let offsets: Vec<f64> = (0..copies)
        .map(|k| (k as f64 - 0.5 * (copies as f64 - 1.0)) * spacing)
        .collect();
    let spheres = offsets
        .iter()
        .flat_map(|&d| {
            seed.spheres.iter().map(move |s| {
                let mut center = s.center;
                center[axis] += d;
                ClumpSphere {
                    center,
                    radius: s.radius,
                    surface: s.surface,
                }
            })
        })
        .collect();
    let m = seed.mass;
    let sum_d2: f64 = offsets.iter().map(|d| d * d).sum();
    let n = copies as f64;
    let mut principal_inertia = seed.principal_inertia.map(|i| i * n);
    for (k, i) in principal_inertia.iter_mut().enumerate() {
        if k != axis {
            *i += m * sum_d2;
        }
    }
    ClumpModel {
        name: format!("{}-row{copies}", seed.name),
        spheres,
        mass: m * n,
        principal_inertia,
    }
}
