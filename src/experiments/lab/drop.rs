//! The drop test: a seed lying flat is dropped onto a steel plate; the rise of its centre of
//! mass after the first impact over the drop height is the rebound height ratio (about e^2
//! for a sphere of restitution e). Tilted (`drop_tilt_deg`), the seed lands on one end and
//! the impact turns it: the rebound then also depends on the torques of the contact, the
//! rolling resistance among them.

use std::collections::BTreeMap;

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use super::inclined::{model_with_spheres, plane_surface};
use super::{check_conditions, condition_f64, Conditions, LabModel};
use crate::error::{check_positive, check_range, Result};
use crate::world::{Motion, WallShape};
use crate::Vec3;

/// The drop test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DropConfig {
    /// Drop height of the lowest point above the plate (m).
    pub drop_height_m: f64,
    /// Tilt of the seed's long axis from the horizontal at release (deg).
    pub drop_tilt_deg: f64,
    /// Plate: `steel`, `apparatus` (the repose plate's steel) or the seed material's name.
    pub surface: String,
    /// Time cap (s).
    pub time_cap: f64,
}

impl Default for DropConfig {
    fn default() -> Self {
        DropConfig {
            drop_height_m: 0.05,
            drop_tilt_deg: 0.0,
            surface: "steel".into(),
            time_cap: 1.0,
        }
    }
}

impl DropConfig {
    /// Check the fields; errors name them (under `drop`, as a lab config writes them).
    pub fn validate(&self) -> Result<()> {
        self.validate_at("drop")
    }

    /// [`DropConfig::validate`] with the fields named under `path`.
    pub fn validate_at(&self, path: &str) -> Result<()> {
        check_positive(&format!("{path}.drop_height_m"), self.drop_height_m)?;
        check_range(
            &format!("{path}.drop_tilt_deg"),
            self.drop_tilt_deg,
            0.0,
            90.0,
            true,
            true,
        )?;
        check_positive(&format!("{path}.time_cap"), self.time_cap)
    }

    /// Run at conditions `drop_height_m`, `drop_tilt_deg`, `surface`, `spheres`: observable
    /// `rebound_height_ratio` (rise of the centre of mass above its height at first touch).
    pub fn run(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        check_conditions(
            "drop",
            c,
            &["drop_height_m", "drop_tilt_deg", "surface", "spheres"],
        )?;
        let mut cfg = self.clone();
        if let Some(h) = condition_f64(c, "drop_height_m")? {
            cfg.drop_height_m = h;
        }
        if let Some(t) = condition_f64(c, "drop_tilt_deg")? {
            cfg.drop_tilt_deg = t;
        }
        if let Some(s) = c.get("surface") {
            cfg.surface = s.trim().to_string();
        }
        cfg.validate()?;
        let model = model_with_spheres(model, c)?;
        let seed = model.seed_clump()?;
        let (plate, apparatus) = plane_surface(&cfg.surface, &model)?;
        let mut w = model.world(&seed, apparatus)?;
        w.add_wall(
            "plate",
            WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
                half_extents: None,
            },
            &plate,
            Motion::fixed(),
        )?;
        let st = w.add_seed_type("seed", seed.clone(), &model.seed_material.name)?;
        let q = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), cfg.drop_tilt_deg.to_radians());
        let rest = -seed
            .surface_spheres()
            .map(|s| (q * Vec3::from(s.center)).z - s.radius)
            .fold(f64::INFINITY, f64::min);
        let i = w
            .add_seed(
                st,
                Vec3::new(0.0, 0.0, rest + cfg.drop_height_m),
                q,
                Vec3::zeros(),
            )?
            .index();
        let mut rising = false;
        let mut top = rest;
        while w.time() < cfg.time_cap {
            w.step()?;
            let b = &w.world().bodies;
            let (z, vz) = (b.pos[i].z, b.vel[i].z);
            if vz > 0.0 && z < rest + 0.5 * cfg.drop_height_m {
                rising = true;
            }
            if rising {
                top = top.max(z);
                if vz < 0.0 {
                    break;
                }
            }
        }
        let ratio = ((top - rest) / cfg.drop_height_m).max(0.0);
        Ok(BTreeMap::from([(
            "rebound_height_ratio".to_string(),
            ratio,
        )]))
    }
}
