//! The hollow-cylinder repose test in the lab: [`ReposeConfig`] with the lab model applied and
//! the conditions `cylinder_diameter_m`, `lift_speed_m_s`, `seeds`, `spheres`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::inclined::model_with_spheres;
use super::{check_conditions, condition_f64, Conditions, LabModel};
use crate::error::Result;
use crate::experiments::repose::{run_repose_mixed, ReposeConfig};
use crate::world::factory::Region;

/// The repose test of the lab. The model's materials, interactions (seed-steel as the
/// apparatus has it), contact options, time step and random seed replace those of `base`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReposeLabConfig {
    /// The experiment (cylinder, plate, factory, rest criteria, measurement).
    pub base: ReposeConfig,
}

impl Default for ReposeLabConfig {
    fn default() -> Self {
        ReposeLabConfig::cheap()
    }
}

impl ReposeLabConfig {
    /// 80 seeds into a 50 mm cylinder lifted at 0.2 m/s, no VTK (a few seconds per pile).
    pub fn cheap() -> Self {
        let mut cfg = ReposeConfig::quick(80);
        cfg.clump = ReposeConfig::default().clump;
        cfg.measure.min_fit_points = 6;
        ReposeLabConfig { base: cfg }
    }

    /// The paper's test: 450 seeds, 80 mm cylinder, 0.1 m/s.
    pub fn full() -> Self {
        ReposeLabConfig {
            base: ReposeConfig {
                vtk_interval: 0.0,
                ..ReposeConfig::default()
            },
        }
    }

    /// Check the experiment; errors name the fields under `repose.base`, as a lab config
    /// writes them.
    pub fn validate(&self) -> Result<()> {
        self.validate_at("repose")
    }

    /// [`ReposeLabConfig::validate`] with the fields named under `path` (`path.base.seeds`).
    pub fn validate_at(&self, path: &str) -> Result<()> {
        self.base.validate_at(&format!("{path}.base"))
    }

    /// The repose config at conditions `c` with `model` applied.
    pub fn config(&self, c: &Conditions, model: &LabModel) -> Result<ReposeConfig> {
        check_conditions(
            "repose",
            c,
            &["cylinder_diameter_m", "lift_speed_m_s", "seeds", "spheres"],
        )?;
        let mut cfg = self.base.clone();
        if let Some(d) = condition_f64(c, "cylinder_diameter_m")? {
            // the factory's radius keeps its share of the cylinder
            if let Region::Cylinder { radius, .. } = &mut cfg.factory_region {
                *radius *= d / cfg.cylinder.inner_diameter;
            }
            cfg.cylinder.inner_diameter = d;
        }
        if let Some(v) = condition_f64(c, "lift_speed_m_s")? {
            cfg.cylinder.lift_speed = v;
        }
        if let Some(n) = condition_f64(c, "seeds")? {
            cfg.seeds = n.round() as usize;
        }
        cfg.seed_material = model.seed_material.clone();
        cfg.steel = model.steel.clone();
        cfg.seed_seed = model.seed_seed.clone();
        cfg.seed_steel = model.apparatus_interaction();
        cfg.contact = model.contact;
        cfg.time_step = model.time_step.clone();
        cfg.seed = model.random_seed;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Run: `angle_of_repose` (deg), `pile_height` (m), `pile_base_radius` (m), `seeds_lost`,
    /// and the same pile measured by the other methods of [`super::METHODS`]
    /// (`angle_of_repose@frontal_photo`, `angle_of_repose@cone_fit`,
    /// `pile_base_radius@r95_centres`).
    pub fn run(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        let cfg = self.config(c, model)?;
        let clumps = model_with_spheres(model, c)?.clumps()?;
        let (r, m) = run_repose_mixed(&cfg, &clumps, None, &mut |_| {})?;
        let frontal = m.views.first().map_or(f64::NAN, |v| v.angle_deg);
        Ok(BTreeMap::from([
            ("angle_of_repose".to_string(), r.angle_deg),
            ("angle_of_repose@frontal_photo".to_string(), frontal),
            ("angle_of_repose@cone_fit".to_string(), r.surface_angle_deg),
            ("pile_height".to_string(), r.pile_height_m),
            ("pile_base_radius".to_string(), r.pile_base_radius_m),
            (
                "pile_base_radius@r95_centres".to_string(),
                r.pile_r95_centres_m,
            ),
            ("seeds_lost".to_string(), r.seeds_lost as f64),
        ]))
    }
}
