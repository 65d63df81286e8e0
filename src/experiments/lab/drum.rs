//! The rotating drum (the flowing test): seeds fill a horizontal steel drum, which then turns
//! at a constant speed; the dynamic angle of the bed is the inclination of the major principal
//! axis of the seed centres in the cross-section (parallel to the free surface of a bed below
//! half filling), averaged over the steady part.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::inclined::model_with_spheres;
use super::{check_conditions, condition_f64, Conditions, LabModel};
use crate::api::Simulation;
use crate::error::{check_positive, Error, Result};
use crate::world::factory::{FactoryConfig, Region};
use crate::world::{Motion, WallShape, World};
use crate::Vec3;

/// The rotating drum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DrumConfig {
    /// Inner radius (m).
    pub radius_m: f64,
    /// Length between the end caps (m).
    pub length_m: f64,
    /// Seeds.
    pub seeds: usize,
    /// Rotation speed (rad/s).
    pub rotation_speed_rad_s: f64,
    /// Filling and settling before the drum turns (s).
    pub fill_time: f64,
    /// Turning before the bed is sampled (s).
    pub spin_up_time: f64,
    /// Sampling window (s).
    pub measure_time: f64,
    /// Sampling interval (s).
    pub sample_interval: f64,
}

impl Default for DrumConfig {
    fn default() -> Self {
        DrumConfig::cheap()
    }
}

impl DrumConfig {
    /// 40 seeds in an 80 mm drum 30 mm long at 3 rad/s (a few seconds of wall time).
    pub fn cheap() -> Self {
        DrumConfig {
            radius_m: 0.04,
            length_m: 0.03,
            seeds: 40,
            rotation_speed_rad_s: 3.0,
            fill_time: 0.5,
            spin_up_time: 0.5,
            measure_time: 0.6,
            sample_interval: 0.02,
        }
    }

    /// 300 seeds in a 150 mm drum 60 mm long, sampled over 3 s.
    pub fn full() -> Self {
        DrumConfig {
            radius_m: 0.075,
            length_m: 0.06,
            seeds: 300,
            fill_time: 1.0,
            spin_up_time: 1.0,
            measure_time: 3.0,
            ..DrumConfig::cheap()
        }
    }

    /// Check the fields; errors name them (under `drum`, as a lab config writes them).
    pub fn validate(&self) -> Result<()> {
        self.validate_at("drum")
    }

    /// [`DrumConfig::validate`] with the fields named under `path`.
    pub fn validate_at(&self, path: &str) -> Result<()> {
        check_positive(&format!("{path}.radius_m"), self.radius_m)?;
        check_positive(&format!("{path}.length_m"), self.length_m)?;
        if self.seeds < 3 {
            return Err(Error::OutOfRange {
                field: format!("{path}.seeds"),
                value: self.seeds.to_string(),
                range: ">= 3".into(),
            });
        }
        check_positive(
            &format!("{path}.rotation_speed_rad_s"),
            self.rotation_speed_rad_s,
        )?;
        check_positive(&format!("{path}.fill_time"), self.fill_time)?;
        check_positive(&format!("{path}.spin_up_time"), self.spin_up_time)?;
        check_positive(&format!("{path}.measure_time"), self.measure_time)?;
        check_positive(&format!("{path}.sample_interval"), self.sample_interval)
    }

    /// Run at conditions `rotation_speed_rad_s`, `seeds`, `spheres`: `drum_dynamic_angle`.
    pub fn run(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        check_conditions("drum", c, &["rotation_speed_rad_s", "seeds", "spheres"])?;
        let mut cfg = self.clone();
        if let Some(v) = condition_f64(c, "rotation_speed_rad_s")? {
            cfg.rotation_speed_rad_s = v;
        }
        if let Some(n) = condition_f64(c, "seeds")? {
            cfg.seeds = n.round() as usize;
        }
        cfg.validate()?;
        let model = model_with_spheres(model, c)?;
        let clumps = model.clumps()?;
        let lightest = clumps
            .iter()
            .min_by(|a, b| a.mass.total_cmp(&b.mass))
            .expect("at least one clump");
        let mut w = model.world(lightest, true)?;
        cfg.add_walls(&mut w, &model.steel.name)?;
        let types = clumps
            .iter()
            .enumerate()
            .map(|(k, cl)| {
                w.add_seed_type(&format!("seed-{k}"), cl.clone(), &model.seed_material.name)
            })
            .collect::<Result<Vec<_>>>()?;
        let (r, hl) = (cfg.radius_m, 0.5 * cfg.length_m);
        let margin = clumps
            .iter()
            .map(|c| c.bounding_radius())
            .fold(0.0, f64::max);
        let (ry, rx) = ((hl - margin).max(0.1 * hl), 0.7 * (r - margin).max(0.2 * r));
        let fc = FactoryConfig {
            region: Region::Box {
                min: [-rx, -ry, -rx],
                max: [rx, ry, rx],
            },
            rate: 2000.0,
            total: cfg.seeds,
            velocity: [0.0; 3],
            start: 0.0,
            attempts: 20,
        };
        w.add_factory_mixed(&types, fc, model.random_seed)?;
        let sample_from = cfg.fill_time + cfg.spin_up_time;
        let end = sample_from + cfg.measure_time;
        let every = ((cfg.sample_interval / w.time_step()).round() as u64).max(1);
        let mut angles = vec![];
        while w.time() < end {
            w.step()?;
            if w.time() >= sample_from && w.steps() % every == 0 {
                angles.push(bed_angle_deg(w.world()));
            }
        }
        let mean = angles.iter().sum::<f64>() / angles.len().max(1) as f64;
        Ok(BTreeMap::from([("drum_dynamic_angle".to_string(), mean)]))
    }

    /// The shell and the two end caps, all turning about y from `fill_time` on.
    fn add_walls(&self, w: &mut Simulation, steel: &str) -> Result<()> {
        let rpm = self.rotation_speed_rad_s * 60.0 / std::f64::consts::TAU;
        let turn = || Motion::rotate_rpm([0.0, 1.0, 0.0], [0.0; 3], rpm, self.fill_time);
        let hl = 0.5 * self.length_m;
        w.add_wall(
            "shell",
            WallShape::CylinderInner {
                base: Vec3::new(0.0, -hl, 0.0),
                axis: Vec3::y(),
                radius: self.radius_m,
                height: self.length_m,
            },
            steel,
            turn(),
        )?;
        for (name, s) in [("cap-", -1.0), ("cap+", 1.0)] {
            w.add_wall(
                name,
                WallShape::Plane {
                    point: Vec3::new(0.0, s * hl, 0.0),
                    normal: Vec3::new(0.0, -s, 0.0),
                    half_extents: Some([self.radius_m, self.radius_m]),
                },
                steel,
                turn(),
            )?;
        }
        Ok(())
    }
}

/// Inclination (deg, 0..90) of the major principal axis of the seed centres in the x-z plane.
pub fn bed_angle_deg(w: &World) -> f64 {
    let pts: Vec<(f64, f64)> = w
        .alive_seeds()
        .map(|i| w.bodies.pos[i.index()])
        .map(|p| (p.x, p.z))
        .collect();
    let n = pts.len().max(1) as f64;
    let (mx, mz) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut cxx, mut czz, mut cxz) = (0.0, 0.0, 0.0);
    for (x, z) in &pts {
        cxx += (x - mx) * (x - mx);
        czz += (z - mz) * (z - mz);
        cxz += (x - mx) * (z - mz);
    }
    (0.5 * (2.0 * cxz).atan2(cxx - czz)).to_degrees().abs()
}
