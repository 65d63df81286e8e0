//! Particle factory: creates seeds inside a region at a rate up to a total, with random
//! orientation, never overlapping an existing seed or a wall, with an initial velocity.

use nalgebra::{UnitQuaternion, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::World;
use crate::contact::fine_search::spheres_overlap;
use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::Vec3;

/// Where new seeds appear (their centre of mass).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// An axis-aligned box.
    Box {
        /// Lower corner (m).
        min: [f64; 3],
        /// Upper corner (m).
        max: [f64; 3],
    },
    /// A vertical cylinder.
    Cylinder {
        /// Centre of the bottom face (m).
        base: [f64; 3],
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
}

/// A particle factory's settings (EDEM's dynamic factory).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactoryConfig {
    /// Where seeds are created.
    pub region: Region,
    /// Creation rate (seeds per second).
    pub rate: f64,
    /// Total number of seeds.
    pub total: usize,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Start time (s).
    #[serde(default)]
    pub start: f64,
    /// Placement attempts per seed per step before waiting for room.
    #[serde(default = "default_attempts")]
    pub attempts: usize,
}

fn default_attempts() -> usize {
    20
}

impl FactoryConfig {
    /// Check the fields; errors name the field under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        check_positive(&format!("{path}.rate"), self.rate)?;
        check_non_negative(&format!("{path}.start"), self.start)?;
        self.region.validate(&format!("{path}.region"))
    }
}

impl Region {
    /// Check the region; errors name the field under `path` (e.g. `factory_region.radius`).
    pub fn validate(&self, path: &str) -> Result<()> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Region::Box { min, max } => {
                if !finite(min) || !finite(max) || (0..3).any(|k| !(max[k] > min[k])) {
                    return Err(Error::invalid(format!(
                        "{path}: max must exceed min on every axis (finite), got min {min:?} \
                         max {max:?}"
                    )));
                }
            }
            Region::Cylinder {
                base,
                radius,
                height,
            } => {
                if !finite(base) {
                    return Err(Error::invalid(format!(
                        "{path}.base must be finite, got {base:?}"
                    )));
                }
                check_positive(&format!("{path}.radius"), *radius)?;
                check_positive(&format!("{path}.height"), *height)?;
            }
        }
        Ok(())
    }
}

/// A running factory.
#[derive(Clone, Debug)]
pub struct Factory {
    /// Settings.
    pub config: FactoryConfig,
    /// Seed type it creates.
    pub seed_type: usize,
    /// Seeds created so far.
    pub created: usize,
    rng: ChaCha8Rng,
    /// Seed types drawn from, uniformly at random per seed (empty: always `seed_type`).
    mix: Vec<usize>,
}

/// A uniformly random rotation (Shoemake's method via a normalised Gaussian 4-vector).
pub fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    loop {
        let v = Vector4::new(
            rng.gen::<f64>() - 0.5,
            rng.gen::<f64>() - 0.5,
            rng.gen::<f64>() - 0.5,
            rng.gen::<f64>() - 0.5,
        );
        let n = v.norm();
        if n > 1e-3 && n <= 0.5 {
            return UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                v[3], v[0], v[1], v[2],
            ));
        }
    }
}

impl Factory {
    /// A factory of `seed_type` seeds with RNG seed `seed`.
    pub fn new(config: FactoryConfig, seed_type: usize, seed: u64) -> Result<Self> {
        config.validate("factory")?;
        Ok(Factory {
            config,
            seed_type,
            created: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            mix: vec![],
        })
    }

    /// A factory that draws each seed's type uniformly from `types` (a size distribution as
    /// equally likely classes); one type behaves exactly like [`Factory::new`].
    pub fn with_types(config: FactoryConfig, types: &[usize], seed: u64) -> Result<Self> {
        let first = *types
            .first()
            .ok_or_else(|| Error::invalid("factory: at least one seed type"))?;
        let mut f = Factory::new(config, first, seed)?;
        if types.len() > 1 {
            f.mix = types.to_vec();
        }
        Ok(f)
    }

    /// The type of the next seed (draws from the RNG only for a mixture).
    fn next_type(&mut self) -> usize {
        if self.mix.is_empty() {
            self.seed_type
        } else {
            self.mix[self.rng.gen_range(0..self.mix.len())]
        }
    }

    /// Whether every seed has been created.
    pub fn done(&self) -> bool {
        self.created >= self.config.total
    }

    fn sample(&mut self) -> Vec3 {
        match &self.config.region {
            Region::Box { min, max } => Vec3::from_fn(|k, _| self.rng.gen_range(min[k]..max[k])),
            Region::Cylinder {
                base,
                radius,
                height,
            } => loop {
                let (x, y) = (self.rng.gen_range(-1.0..1.0), self.rng.gen_range(-1.0..1.0));
                if x * x + y * y <= 1.0 {
                    let z = self.rng.gen_range(0.0..*height);
                    return Vec3::new(base[0] + x * radius, base[1] + y * radius, base[2] + z);
                }
            },
        }
    }

    /// Create the seeds due by the world's current time; returns how many were created.
    pub fn update(&mut self, world: &mut World) -> Result<usize> {
        let t = world.time - self.config.start;
        if t < 0.0 || self.done() {
            return Ok(0);
        }
        let due = ((t * self.config.rate).floor() as usize + 1).min(self.config.total);
        let mut made = 0;
        while self.created < due {
            let mut placed = false;
            let st = self.next_type();
            for _ in 0..self.config.attempts {
                let p = self.sample();
                let q = random_rotation(&mut self.rng);
                if fits(world, st, &p, &q) {
                    world.add_seed(st, p, q, Vec3::from(self.config.velocity), Vec3::zeros())?;
                    self.created += 1;
                    made += 1;
                    placed = true;
                    break;
                }
            }
            if !placed {
                break; // no room now: try again next step
            }
        }
        Ok(made)
    }
}

/// Whether a seed of `seed_type` at (p, q) overlaps no existing seed and no wall.
pub fn fits(world: &World, seed_type: usize, p: &Vec3, q: &UnitQuaternion<f64>) -> bool {
    let t = &world.seed_types[seed_type];
    let probe = world.view_of(seed_type, *p, q.to_rotation_matrix().into_inner());
    // `spheres_overlap` passes over seeds whose bounding spheres are apart
    if world
        .alive_seeds()
        .any(|i| spheres_overlap(&probe, &world.view(i.index())))
    {
        return false;
    }
    for (w, wall) in world.walls.iter().enumerate() {
        let pose = &world.walls.poses()[w];
        for k in 0..t.sphere_count {
            let x = p + probe.rot * probe.centers[k];
            if wall.hit(pose, &x, probe.radii[k], 0.0).is_some() {
                return false;
            }
        }
    }
    true
}
