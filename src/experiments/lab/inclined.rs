//! The inclined-plane tests of the paper (CNY-1 style): a body rests on a plane whose tilt
//! grows slowly; the tilt at which it moves down the slope is read. A plate of bonded seeds
//! gives the sliding angle (tan = static friction, Coulomb); a single seed lying across the
//! slope gives the rolling angle (tan ~ rolling friction for Eq 10's torque mu_r R F_n).
//!
//! The plane stays fixed and gravity is turned instead (equivalent for a rigid plane):
//! g = 9.81 (sin theta, 0, -cos theta), theta = start + rate (t - settle).

use std::collections::BTreeMap;

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use super::model::bonded_row;
use super::{check_conditions, condition_f64, Conditions, LabModel};
use crate::api::Simulation;
use crate::clump::ClumpModel;
use crate::error::{check_positive, check_range, Error, Result};
use crate::world::{Motion, WallShape};
use crate::Vec3;

/// An inclined-plane test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InclinedConfig {
    /// Seeds glued into one body: side by side into the sliding plate; end to end along the
    /// long axis into a roller for the rolling test (1: a single seed).
    pub bonded_seeds: usize,
    /// Plane material: `steel` (the inclined plane's), `apparatus` (a coupon of the repose
    /// plate and cylinder steel) or the seed material's name (a plate of seeds).
    pub surface: String,
    /// Tilt rate (deg/s).
    pub tilt_rate_deg_s: f64,
    /// Tilt at which the slow tilt starts (deg).
    pub start_angle_deg: f64,
    /// Tilt at which the test gives up and reports this value (deg).
    pub max_angle_deg: f64,
    /// Rest on the level plane before tilting (s).
    pub settle_time: f64,
    /// Displacement down the slope that counts as moving (m).
    pub threshold: f64,
}

impl Default for InclinedConfig {
    fn default() -> Self {
        InclinedConfig::sliding()
    }
}

impl InclinedConfig {
    /// The sliding test: three bonded seeds on a steel plane, from 10 deg at 20 deg/s.
    pub fn sliding() -> Self {
        InclinedConfig {
            bonded_seeds: 3,
            surface: "steel".into(),
            tilt_rate_deg_s: 20.0,
            start_angle_deg: 10.0,
            max_angle_deg: 60.0,
            settle_time: 0.05,
            threshold: 1.0e-3,
        }
    }

    /// The rolling test: one seed across the slope of a steel plane, from 0 deg at 20 deg/s.
    pub fn rolling() -> Self {
        InclinedConfig {
            bonded_seeds: 1,
            start_angle_deg: 0.0,
            ..InclinedConfig::sliding()
        }
    }

    /// Check the fields; errors name them under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        if self.bonded_seeds == 0 || self.bonded_seeds > 20 {
            return Err(Error::OutOfRange {
                field: format!("{path}.bonded_seeds"),
                value: self.bonded_seeds.to_string(),
                range: "[1, 20]".into(),
            });
        }
        check_positive(&format!("{path}.tilt_rate_deg_s"), self.tilt_rate_deg_s)?;
        check_range(
            &format!("{path}.max_angle_deg"),
            self.max_angle_deg,
            0.0,
            89.0,
            false,
            true,
        )?;
        check_range(
            &format!("{path}.start_angle_deg"),
            self.start_angle_deg,
            0.0,
            self.max_angle_deg,
            true,
            false,
        )?;
        check_positive(&format!("{path}.settle_time"), self.settle_time)?;
        check_positive(&format!("{path}.threshold"), self.threshold)
    }

    /// This config with the conditions `surface`, `tilt_rate_deg_s` and `bonded_seeds` applied.
    fn at(&self, experiment: &str, c: &Conditions) -> Result<InclinedConfig> {
        check_conditions(
            experiment,
            c,
            &["surface", "tilt_rate_deg_s", "bonded_seeds", "spheres"],
        )?;
        let mut cfg = self.clone();
        if let Some(s) = c.get("surface") {
            cfg.surface = s.trim().to_string();
        }
        if let Some(r) = condition_f64(c, "tilt_rate_deg_s")? {
            cfg.tilt_rate_deg_s = r;
        }
        if let Some(n) = condition_f64(c, "bonded_seeds")? {
            cfg.bonded_seeds = n.round().max(0.0) as usize;
        }
        cfg.validate(experiment)?;
        Ok(cfg)
    }

    /// The sliding test: observable `sliding_angle` (deg).
    pub fn run_sliding(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        let cfg = self.at("inclined_sliding", c)?;
        let seed = model_with_spheres(model, c)?.seed_clump()?;
        let plate = bonded_row(&seed, cfg.bonded_seeds, 2.0 * seed.half_extents()[1], 1);
        let a = cfg.tilt_angle(model, &plate, UnitQuaternion::identity())?;
        Ok(BTreeMap::from([("sliding_angle".to_string(), a)]))
    }

    /// The rolling test: observable `rolling_angle` (deg). With `bonded_seeds` > 1 the seeds
    /// are glued end to end into a roller, whose contacts lie far from its centre of mass.
    pub fn run_rolling(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        let cfg = self.at("inclined_rolling", c)?;
        let seed = model_with_spheres(model, c)?.seed_clump()?;
        let roller = bonded_row(&seed, cfg.bonded_seeds, 2.0 * seed.half_extents()[0], 0);
        let across = UnitQuaternion::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
        let a = cfg.tilt_angle(model, &roller, across)?;
        Ok(BTreeMap::from([("rolling_angle".to_string(), a)]))
    }

    /// Tilt until `body` (placed at orientation `q` on the plane) has moved `threshold` down
    /// the slope; the tilt then (deg), or `max_angle_deg` if it never moves.
    fn tilt_angle(
        &self,
        model: &LabModel,
        body: &ClumpModel,
        q: UnitQuaternion<f64>,
    ) -> Result<f64> {
        let (surface, apparatus) = plane_surface(&self.surface, model)?;
        let mut w = model.world(body, apparatus)?;
        w.add_wall(
            "plane",
            WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
                half_extents: None,
            },
            &surface,
            Motion::fixed(),
        )?;
        let st = w.add_seed_type("body", body.clone(), &model.seed_material.name)?;
        let lowest = body
            .surface_spheres()
            .map(|s| (q * Vec3::from(s.center)).z - s.radius)
            .fold(f64::INFINITY, f64::min);
        let i = w
            .add_seed(st, Vec3::new(0.0, 0.0, -lowest + 1e-6), q, Vec3::zeros())?
            .index();
        run_for(&mut w, self.settle_time)?;
        let x0 = w.world().bodies.pos[i].x;
        let rate = self.tilt_rate_deg_s.to_radians();
        let (start, max) = (
            self.start_angle_deg.to_radians(),
            self.max_angle_deg.to_radians(),
        );
        let t0 = w.time();
        loop {
            let theta = start + rate * (w.time() - t0);
            if theta >= max {
                return Ok(self.max_angle_deg);
            }
            w.set_gravity(9.81 * Vec3::new(theta.sin(), 0.0, -theta.cos()));
            w.step()?;
            if w.world().bodies.pos[i].x - x0 > self.threshold {
                return Ok(theta.to_degrees());
            }
        }
    }
}

/// The model with the condition `spheres` applied, if given.
pub fn model_with_spheres(model: &LabModel, c: &Conditions) -> Result<LabModel> {
    let mut m = model.clone();
    if let Some(n) = condition_f64(c, "spheres")? {
        m.seed = m.seed.with_spheres(n.round() as usize)?;
    }
    Ok(m)
}

/// The plane `surface` that stands for a coupon of the repose apparatus steel (seed-steel
/// friction as [`LabModel::apparatus_interaction`] has it).
pub const APPARATUS: &str = "apparatus";

/// The material of a plane `surface` and whether the apparatus' seed-steel interaction
/// applies: steel, the apparatus coupon (steel with [`LabModel::apparatus_interaction`]) or
/// the seed material.
pub fn plane_surface(surface: &str, model: &LabModel) -> Result<(String, bool)> {
    match surface {
        APPARATUS => Ok((model.steel.name.clone(), true)),
        s if s == model.steel.name || s == model.seed_material.name => Ok((s.to_string(), false)),
        s => Err(Error::invalid(format!(
            "surface `{s}`: use `{}`, `{APPARATUS}` or `{}`",
            model.steel.name, model.seed_material.name
        ))),
    }
}

/// Step the simulation until `duration` seconds more have passed (whole steps, the last one
/// reaching or passing the end).
pub fn run_for(w: &mut Simulation, duration: f64) -> Result<()> {
    let end = w.time() + duration;
    while w.time() < end {
        w.step()?;
    }
    Ok(())
}
