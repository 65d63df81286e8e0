//! The engine API: a [`Simulation`], the one front door that the experiments (impact, repose,
//! the lab, the seeder, the hopper), the benches, the examples and the Python package drive,
//! and that a seeder engineer drives from a mechanism model.
//!
//! Build a world inside an explicit domain box, add materials and their interactions, seed types
//! (clumps of spheres), machine parts (STL meshes, triangles, planes, tubes) with prescribed
//! motions, factories and sensors; then step or run for a duration and observe seeds, contacts,
//! forces on parts, sensor events and the seeds that left the domain. SI units throughout.
//!
//! ```
//! use clumpdem::api::{
//!     box_triangles, ClumpModel, Domain, FactoryConfig, Interaction, Material, MeshOptions,
//!     Motion, Region, SensorShape, Simulation, SimulationConfig, WallShape,
//! };
//! use clumpdem::Vec3;
//!
//! let mut sim = Simulation::new(SimulationConfig {
//!     domain: Domain::new([-0.1, -0.1, -0.01], [0.1, 0.1, 0.2]),
//!     time_step: 5e-5,
//!     skin: 1e-3,
//!     ..SimulationConfig::default()
//! })?;
//! sim.add_material(Material::peanut())?;
//! sim.add_material(Material::steel())?;
//! let pair = |b: &str, e, mu, mu_r| Interaction {
//!     a: "peanut".into(), b: b.into(), restitution: e, static_friction: mu, rolling_friction: mu_r,
//!     cohesion: 0.0,
//! };
//! sim.set_interaction(pair("peanut", 0.6, 0.43, 0.50))?;
//! sim.set_interaction(pair("steel", 0.485, 0.53, 0.12))?;
//! let ball = sim.add_seed_type("ball", ClumpModel::single_sphere(0.004, 1390.0), "peanut")?;
//! sim.add_wall(
//!     "floor",
//!     WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z(), half_extents: None },
//!     "steel",
//!     Motion::fixed(),
//! )?;
//! // a closed 20 mm block turning at 60 rpm about the vertical axis
//! let block = box_triangles(Vec3::new(0.03, -0.01, 0.001), Vec3::new(0.05, 0.01, 0.021));
//! let paddle = sim.add_part_triangles(
//!     "paddle",
//!     &block,
//!     &MeshOptions::default().closed(),
//!     "steel",
//!     Motion::rotate_rpm([0.0, 0.0, 1.0], [0.0; 3], 60.0, 0.0),
//! )?;
//! sim.add_factory(
//!     ball,
//!     FactoryConfig {
//!         region: Region::Box { min: [-0.02, -0.02, 0.06], max: [0.02, 0.02, 0.08] },
//!         rate: 1000.0,
//!         total: 10,
//!         velocity: [0.0; 3],
//!         start: 0.0,
//!         attempts: 20,
//!     },
//!     1,
//! )?;
//! let gate = sim.add_sensor(
//!     "gate",
//!     SensorShape::Plane { point: [0.0, 0.0, 0.04], normal: [0.0, 0.0, 1.0], radius: None },
//! )?;
//! sim.run_for(0.2)?;
//! let below = sim.seeds().filter(|s| s.position.z < 0.04).count();
//! assert_eq!(sim.sensor(gate).count(), below);
//! assert!(sim.contacts().any(|c| c.normal_force > 0.0));
//! let _f = sim.part_force(paddle); // N, what the seeds exert on the paddle
//! # Ok::<(), clumpdem::Error>(())
//! ```

use std::path::Path;

use nalgebra::UnitQuaternion;
use rapier3d_f64::parry::query::intersection_test;
use rapier3d_f64::parry::shape::TriMesh;
use serde::{Deserialize, Serialize};

use crate::contact::law::{hertz_normal_force, reduced};
use crate::error::{check_positive, Error, Result};
use crate::measure::sensor::{SeedSnapshot, Sensor};
use crate::output::VtkWriter;
use crate::world::factory::Factory;
use crate::world::stl::{read_stl_triangles, trimesh_from_triangles};
pub use crate::world::BodyId;
use crate::world::{WallId, WallPose, World};
use crate::Vec3;

pub use crate::clump::{ClumpModel, ClumpSphere};
pub use crate::material::{Interaction, Material};
pub use crate::measure::sensor::{SensorEvent, SensorShape};
pub use crate::sim::{PhaseTimes, StepStats};
pub use crate::world::factory::{FactoryConfig, Region};
pub use crate::world::{ContactOptions, Motion, WallShape};

/// The axis-aligned box the simulation lives in (m): seeds that leave it are removed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner (m).
    pub min: [f64; 3],
    /// Upper corner (m).
    pub max: [f64; 3],
}

impl Domain {
    /// The box from `min` to `max`.
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Self {
        Domain { min, max }
    }

    /// A cube 2 km on a side centred at the origin: for a bench-top experiment that removes
    /// its own lost seeds (a seed never reaches its faces).
    pub fn laboratory() -> Self {
        Domain::new([-1e3; 3], [1e3; 3])
    }

    /// Check the corners; errors name the field under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        let finite = self.min.iter().chain(&self.max).all(|x| x.is_finite());
        if !finite || (0..3).any(|k| !(self.max[k] > self.min[k])) {
            return Err(Error::invalid(format!(
                "{path}: max must exceed min on every axis (finite), got min {:?} max {:?}",
                self.min, self.max
            )));
        }
        Ok(())
    }

    /// Whether the point lies inside (boundary included).
    pub fn contains(&self, x: &Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }

    /// Whether the box from `lo` to `hi` lies inside.
    pub fn contains_box(&self, lo: &[f64; 3], hi: &[f64; 3]) -> bool {
        self.contains(&Vec3::from(*lo)) && self.contains(&Vec3::from(*hi))
    }

    /// Length of the diagonal (m).
    pub fn diagonal(&self) -> f64 {
        (Vec3::from(self.max) - Vec3::from(self.min)).norm()
    }
}

/// Settings of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// The domain box; seeds leaving it are removed and reported.
    pub domain: Domain,
    /// Time step (s); see `material::choose_time_step` for the paper's rule (25 % of Rayleigh).
    pub time_step: f64,
    /// Verlet skin (m): about half the smallest sphere radius.
    pub skin: f64,
    /// Gravity (m/s^2).
    pub gravity: [f64; 3],
    /// Contact-law options.
    pub contact: ContactOptions,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            domain: Domain::new([-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]),
            time_step: 2e-5,
            skin: 1e-3,
            gravity: [0.0, 0.0, -9.81],
            contact: ContactOptions::default(),
        }
    }
}

impl SimulationConfig {
    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        self.domain.validate("domain")?;
        check_positive("time_step", self.time_step)?;
        check_positive("skin", self.skin)?;
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(Error::invalid("gravity must be finite"));
        }
        self.contact.validate("contact")
    }
}

/// A seed type of a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SeedTypeId(pub usize);

/// A machine part (or wall) of a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PartId(pub usize);

/// A sensor of a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SensorId(pub usize);

/// A factory of a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FactoryId(pub usize);

/// How triangles become a part: unit scale, offset, and whether the mesh must be closed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshOptions {
    /// Scale from file units to metres (0.001 for millimetres).
    pub scale: f64,
    /// Translation after scaling (m).
    pub offset: [f64; 3],
    /// Refuse the mesh unless every edge is shared by exactly two triangles (a solid's surface).
    pub closed: bool,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            scale: 1.0,
            offset: [0.0; 3],
            closed: false,
        }
    }
}

impl MeshOptions {
    /// File units are millimetres.
    pub fn millimetres() -> Self {
        MeshOptions {
            scale: 1e-3,
            ..MeshOptions::default()
        }
    }

    /// Require a closed surface.
    pub fn closed(mut self) -> Self {
        self.closed = true;
        self
    }
}

/// A seed as observed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedState {
    /// Seed id (stable for the seed's life, never reused).
    pub id: BodyId,
    /// Its type.
    pub seed_type: SeedTypeId,
    /// Centre of mass (m).
    pub position: Vec3,
    /// Velocity of the centre of mass (m/s).
    pub velocity: Vec3,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vec3,
    /// Orientation, body to world.
    pub orientation: UnitQuaternion<f64>,
}

/// What a seed touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Partner {
    /// Another seed (its id).
    Seed(BodyId),
    /// A machine part or wall.
    Part(PartId),
}

/// A touching contact between a surface sphere of a seed and a partner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The seed.
    pub seed: BodyId,
    /// What it touches.
    pub partner: Partner,
    /// Contact point (m).
    pub point: Vec3,
    /// Unit normal from the partner to the seed.
    pub normal: Vec3,
    /// Overlap (m).
    pub overlap: f64,
    /// Elastic (Hertz) normal force on the seed, N: 4/3 E* sqrt(R*) overlap^1.5 (no damping part).
    pub normal_force: f64,
}

/// A seed removed because its centre left the domain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeftDomain {
    /// Seed id.
    pub seed: BodyId,
    /// Time of removal (end of the step) (s).
    pub time: f64,
    /// Centre of mass when removed (m).
    pub position: [f64; 3],
    /// Velocity when removed (m/s).
    pub velocity: [f64; 3],
}

/// A seed crushed between parts that move against each other and removed
/// (`ContactOptions::crush_speed`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrushedSeed {
    /// Seed id.
    pub seed: BodyId,
    /// Time of removal (end of the step) (s).
    pub time: f64,
    /// What it was pressed against: `seed N` or the part's name.
    pub pressed_by: String,
    /// Its overlap with that partner when it passed the limit (m).
    pub overlap: f64,
    /// Centre of mass when removed (m).
    pub position: [f64; 3],
    /// Speed of its centre when removed (m/s).
    pub speed: f64,
}

/// Triangles of the closed surface of an axis-aligned box, normals outwards.
pub fn box_triangles(min: Vec3, max: Vec3) -> Vec<[Vec3; 3]> {
    let c = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    // each face as (a, b, c, d) counter-clockwise seen from outside
    const FACES: [[usize; 4]; 6] = [
        [0, 2, 3, 1], // z min
        [4, 5, 7, 6], // z max
        [0, 1, 5, 4], // y min
        [2, 6, 7, 3], // y max
        [0, 4, 6, 2], // x min
        [1, 3, 7, 5], // x max
    ];
    FACES
        .iter()
        .flat_map(|f| [[c(f[0]), c(f[1]), c(f[2])], [c(f[0]), c(f[2]), c(f[3])]])
        .collect()
}

/// Number of edges not shared by exactly two triangles (0 for a closed surface).
pub fn open_edges(tris: &[[Vec3; 3]]) -> usize {
    let key = |v: &Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let mut uses: std::collections::BTreeMap<([u64; 3], [u64; 3]), usize> = Default::default();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (key(&t[k]), key(&t[(k + 1) % 3]));
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    uses.values().filter(|&&n| n != 2).count()
}

/// A DEM simulation of seeds and machine parts (see the module example).
pub struct Simulation {
    world: World,
    factories: Vec<Factory>,
    sensors: Vec<Sensor>,
    domain: Domain,
    left: Vec<LeftDomain>,
    crushed: Vec<CrushedSeed>,
}

impl Simulation {
    /// An empty simulation (validated settings).
    pub fn new(cfg: SimulationConfig) -> Result<Self> {
        cfg.validate()?;
        let mut world = World::new(cfg.time_step, cfg.skin, cfg.contact)?;
        world.gravity = Vec3::from(cfg.gravity);
        Ok(Simulation {
            world,
            factories: vec![],
            sensors: vec![],
            domain: cfg.domain,
            left: vec![],
            crushed: vec![],
        })
    }

    /// Add a material (names unique).
    pub fn add_material(&mut self, m: Material) -> Result<()> {
        self.world.add_material(m).map(|_| ())
    }

    /// Set the restitution and friction of a pair of materials.
    pub fn set_interaction(&mut self, it: Interaction) -> Result<()> {
        self.world.set_interaction(it)
    }

    /// Add a seed type from a clump model in its principal frame, made of `material`.
    pub fn add_seed_type(
        &mut self,
        name: &str,
        clump: ClumpModel,
        material: &str,
    ) -> Result<SeedTypeId> {
        if self.world.seed_types.iter().any(|t| t.name == name) {
            return Err(Error::invalid(format!("seed type `{name}` defined twice")));
        }
        self.world
            .add_seed_type(name, clump, material)
            .map(SeedTypeId)
    }

    /// Add a seed type from a clump model file (`clump::read_model`); a plain x, y, z, r file
    /// gets the material's density.
    pub fn add_seed_type_from_file(
        &mut self,
        name: &str,
        path: impl AsRef<Path>,
        material: &str,
    ) -> Result<SeedTypeId> {
        let density = self
            .world
            .materials
            .iter()
            .find(|m| m.name == material)
            .map(|m| m.density);
        let clump = crate::clump::read_model(path.as_ref(), density)?;
        self.add_seed_type(name, clump, material)
    }

    /// Add a machine part from an STL file (ASCII or binary) with a prescribed motion.
    pub fn add_part_stl(
        &mut self,
        name: &str,
        path: impl AsRef<Path>,
        mesh: &MeshOptions,
        material: &str,
        motion: Motion,
    ) -> Result<PartId> {
        let p = path.as_ref().to_string_lossy();
        let tris =
            read_stl_triangles(&p).map_err(|e| Error::invalid(format!("part `{name}`: {e}")))?;
        self.add_part_triangles(name, &tris, mesh, material, motion)
    }

    /// Add a machine part from triangles (in `mesh` units) with a prescribed motion.
    pub fn add_part_triangles(
        &mut self,
        name: &str,
        tris: &[[Vec3; 3]],
        mesh: &MeshOptions,
        material: &str,
        motion: Motion,
    ) -> Result<PartId> {
        check_positive(&format!("parts.{name}.scale"), mesh.scale)?;
        let off = Vec3::from(mesh.offset);
        let tris: Vec<[Vec3; 3]> = tris
            .iter()
            .map(|t| t.map(|v| v * mesh.scale + off))
            .collect();
        if tris.is_empty() {
            return Err(Error::invalid(format!(
                "part `{name}`: mesh has no triangles"
            )));
        }
        if mesh.closed {
            let open = open_edges(&tris);
            if open > 0 {
                return Err(Error::invalid(format!(
                    "part `{name}`: mesh is not closed ({open} edges not shared by exactly two triangles)"
                )));
            }
        }
        let m = trimesh_from_triangles(&tris)
            .map_err(|e| Error::invalid(format!("part `{name}`: {e}")))?;
        self.add_wall(name, WallShape::Mesh(Box::new(m)), material, motion)
    }

    /// Add a wall or part of any shape (plane, plate, tube, mesh) with a prescribed motion.
    /// Refused when it intersects another part at the current time and the two move
    /// differently (parts with the same motion move as one).
    pub fn add_wall(
        &mut self,
        name: &str,
        shape: WallShape,
        material: &str,
        motion: Motion,
    ) -> Result<PartId> {
        if self.part_id(name).is_some() {
            return Err(Error::invalid(format!("part `{name}` defined twice")));
        }
        motion.validate(&format!("parts.{name}.motion"))?;
        let t = self.world.time;
        let pose = motion.pose(t);
        let moving = !motion.is_fixed();
        for (j, other) in self.world.walls.iter().enumerate() {
            if !(moving || !other.motion.is_fixed()) || other.motion == motion {
                continue;
            }
            let far = self.domain.diagonal();
            if intersects(
                &shape,
                &pose,
                &other.shape,
                &self.world.walls.poses()[j],
                far,
            )? {
                return Err(Error::invalid(format!(
                    "part `{name}` intersects `{}` at t = {t} s: place it clear of the other part",
                    other.name
                )));
            }
        }
        self.world
            .add_wall(name, shape, material, motion)
            .map(|id| PartId(id.index()))
    }

    /// Check that no moving part passes through another part at `samples + 1` evenly spaced
    /// times from now to `until` (s); the error names both parts and the time.
    pub fn check_motion(&self, until: f64, samples: usize) -> Result<()> {
        let walls = &self.world.walls;
        let far = self.domain.diagonal();
        for k in 0..=samples.max(1) {
            let t = self.world.time + (until - self.world.time) * k as f64 / samples.max(1) as f64;
            for a in 0..walls.len() {
                for b in a + 1..walls.len() {
                    if walls[a].motion == walls[b].motion {
                        continue;
                    }
                    let (pa, pb) = (walls[a].motion.pose(t), walls[b].motion.pose(t));
                    if intersects(&walls[a].shape, &pa, &walls[b].shape, &pb, far)? {
                        let (m, o) = if walls[a].motion.is_fixed() {
                            (b, a)
                        } else {
                            (a, b)
                        };
                        return Err(Error::invalid(format!(
                            "part `{}` moves through `{}` at t = {t:.4} s",
                            walls[m].name, walls[o].name
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// The part named `name`.
    pub fn part_id(&self, name: &str) -> Option<PartId> {
        self.world
            .walls
            .iter()
            .position(|w| w.name == name)
            .map(PartId)
    }

    /// Add a factory creating seeds of `seed_type` inside its region (which must lie in the
    /// domain), with random positions and orientations from `rng_seed`.
    pub fn add_factory(
        &mut self,
        seed_type: SeedTypeId,
        cfg: FactoryConfig,
        rng_seed: u64,
    ) -> Result<FactoryId> {
        self.add_factory_mixed(&[seed_type], cfg, rng_seed)
    }

    /// Add a factory creating seeds drawn uniformly from several `seed_types` (a size
    /// distribution; one type is `add_factory`).
    pub fn add_factory_mixed(
        &mut self,
        seed_types: &[SeedTypeId],
        cfg: FactoryConfig,
        rng_seed: u64,
    ) -> Result<FactoryId> {
        let k = self.factories.len();
        cfg.validate(&format!("factories[{k}]"))?;
        let types: Vec<usize> = seed_types.iter().map(|t| t.0).collect();
        if let Some(t) = types.iter().find(|&&t| t >= self.world.seed_types.len()) {
            return Err(Error::invalid(format!("factories[{k}]: no seed type {t}")));
        }
        let (lo, hi) = match &cfg.region {
            Region::Box { min, max } => (*min, *max),
            Region::Cylinder {
                base,
                radius,
                height,
            } => (
                [base[0] - radius, base[1] - radius, base[2]],
                [base[0] + radius, base[1] + radius, base[2] + height],
            ),
        };
        if !self.domain.contains_box(&lo, &hi) {
            return Err(self.outside(&format!("factories[{k}].region"), lo, hi));
        }
        self.factories
            .push(Factory::with_types(cfg, &types, rng_seed)?);
        Ok(FactoryId(k))
    }

    /// Add a sensor (it must lie in the domain).
    pub fn add_sensor(&mut self, name: &str, shape: SensorShape) -> Result<SensorId> {
        if self.sensors.iter().any(|s| s.name == name) {
            return Err(Error::invalid(format!("sensor `{name}` defined twice")));
        }
        let s = Sensor::new(name, shape)?;
        let (lo, hi) = s.shape.bounds();
        if !self.domain.contains_box(&lo, &hi) {
            return Err(self.outside(&format!("sensors.{name}"), lo, hi));
        }
        self.sensors.push(s);
        Ok(SensorId(self.sensors.len() - 1))
    }

    fn outside(&self, what: &str, lo: [f64; 3], hi: [f64; 3]) -> Error {
        Error::invalid(format!(
            "{what} (from {lo:?} to {hi:?} m) lies outside the domain (from {:?} to {:?} m)",
            self.domain.min, self.domain.max
        ))
    }

    /// Add one seed at `position` (inside the domain); returns its id.
    pub fn add_seed(
        &mut self,
        seed_type: SeedTypeId,
        position: Vec3,
        orientation: UnitQuaternion<f64>,
        velocity: Vec3,
    ) -> Result<BodyId> {
        if !self.domain.contains(&position) {
            let p = position.into();
            return Err(self.outside("seed position", p, p));
        }
        self.world
            .add_seed(seed_type.0, position, orientation, velocity, Vec3::zeros())
    }

    /// Whether a factory has created all its seeds.
    pub fn factory_done(&self, id: FactoryId) -> bool {
        self.factories[id.0].done()
    }

    /// Remove a seed (e.g. one that fell off an apparatus); its id is not reused.
    pub fn remove_seed(&mut self, id: BodyId) {
        self.world.remove_seed(id);
    }

    /// Give a part a new prescribed motion from now on (e.g. the lift of a cylinder).
    pub fn set_part_motion(&mut self, part: PartId, motion: Motion) -> Result<()> {
        self.world.walls.set_motion(WallId(part.0 as u32), motion)
    }

    /// How far a part's reference point has moved from its initial place (m).
    pub fn part_displacement(&self, part: PartId) -> Vec3 {
        self.world.walls.displacement(WallId(part.0 as u32))
    }

    /// Set gravity (m/s^2), e.g. to tilt an apparatus by tilting gravity.
    pub fn set_gravity(&mut self, g: Vec3) {
        self.world.gravity = g;
    }

    /// Rebuild the contact lists at every step (a check that the Verlet lists miss nothing).
    pub fn set_rebuild_every_step(&mut self, on: bool) {
        self.world.contacts.rebuild_every_step = on;
    }

    /// The world's typed sets, read only: seed types, bodies, walls, contact lists, materials
    /// (what measurement and output read).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.world.steps
    }

    /// Verlet skin (m).
    pub fn skin(&self) -> f64 {
        self.world.skin
    }

    /// Advance one time step: factories, contacts, motion, then sensors, then removal of the
    /// seeds whose centre left the domain.
    pub fn step(&mut self) -> Result<StepStats> {
        let stats = crate::sim::step(&mut self.world, &mut self.factories)?;
        self.observe_step(stats)
    }

    /// [`Simulation::step`] with the time of each stage added to `times` (the bench's stage
    /// profile; the same result bit for bit).
    pub fn step_profiled(&mut self, times: &mut PhaseTimes) -> Result<StepStats> {
        let stats = crate::sim::step_profiled(&mut self.world, &mut self.factories, times)?;
        self.observe_step(stats)
    }

    /// After a step: record a crushed seed, update the sensors, remove the seeds that left the
    /// domain.
    fn observe_step(&mut self, stats: StepStats) -> Result<StepStats> {
        if let Some(c) = &stats.crushed {
            self.record_crushed(c);
        }
        let w = &self.world;
        let snap = SeedSnapshot {
            time: w.time,
            dt: w.dt,
            pos: &w.bodies.pos,
            vel: &w.bodies.vel,
            alive: &w.bodies.alive,
        };
        for s in &mut self.sensors {
            s.update(&snap);
        }
        for i in 0..self.world.bodies.pos.len() {
            let b = &self.world.bodies;
            if b.alive[i] && !self.domain.contains(&b.pos[i]) {
                self.left.push(LeftDomain {
                    seed: BodyId(i as u32),
                    time: self.world.time,
                    position: b.pos[i].into(),
                    velocity: b.vel[i].into(),
                });
                self.world.remove_seed(BodyId(i as u32));
            }
        }
        Ok(stats)
    }

    /// The contact forces of the current state, without advancing time (the contact kernel
    /// alone, as benchmarks time it).
    pub fn compute_forces(&mut self) -> Result<StepStats> {
        crate::sim::compute_forces(&mut self.world)
    }

    /// Run for `duration` seconds (rounded to whole steps); returns the steps taken.
    pub fn run_for(&mut self, duration: f64) -> Result<u64> {
        self.run_for_observed(duration, f64::INFINITY, |_| Ok(()))
    }

    /// Run for `duration` seconds, calling `observe` every `interval` seconds (and at the end).
    pub fn run_for_observed(
        &mut self,
        duration: f64,
        interval: f64,
        mut observe: impl FnMut(&Simulation) -> Result<()>,
    ) -> Result<u64> {
        crate::error::check_non_negative("duration", duration)?;
        check_positive("interval", interval.min(f64::MAX))?;
        let n = (duration / self.world.dt).round() as u64;
        let every = ((interval / self.world.dt).round() as u64).max(1);
        for k in 1..=n {
            self.step()?;
            if k % every == 0 || k == n {
                observe(self)?;
            }
        }
        Ok(n)
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.world.time
    }

    /// Time step (s).
    pub fn time_step(&self) -> f64 {
        self.world.dt
    }

    /// The domain box.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// Number of seeds in the domain.
    pub fn seed_count(&self) -> usize {
        self.world.seed_count()
    }

    /// Seeds created so far (in the domain or not).
    pub fn seeds_created(&self) -> usize {
        self.world.bodies.pos.len()
    }

    /// The seeds in the domain.
    pub fn seeds(&self) -> impl Iterator<Item = SeedState> + '_ {
        self.world.alive_seeds().map(move |i| self.state(i))
    }

    /// One seed, if still in the domain.
    pub fn seed(&self, id: BodyId) -> Option<SeedState> {
        self.world.bodies.is_alive(id).then(|| self.state(id))
    }

    fn state(&self, id: BodyId) -> SeedState {
        let (b, i) = (&self.world.bodies, id.index());
        SeedState {
            id,
            seed_type: SeedTypeId(b.seed_type[i] as usize),
            position: b.pos[i],
            velocity: b.vel[i],
            angular_velocity: b.omega[i],
            orientation: b.q[i],
        }
    }

    /// Surface spheres of seed `id` in world coordinates: (centre, radius) (m).
    pub fn seed_spheres(&self, id: BodyId) -> impl Iterator<Item = (Vec3, f64)> + '_ {
        self.world.seed_spheres(id)
    }

    /// Total kinetic energy of the seeds (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.world.kinetic_energy()
    }

    /// The touching contacts of the last step, one per touching pair of spheres.
    pub fn contacts(&self) -> impl Iterator<Item = Contact> + '_ {
        let w = &self.world;
        let b = &w.bodies;
        let (seed_blocks, wall_blocks) = (
            w.contacts.seed_blocks.in_key_order(),
            w.contacts.wall_blocks.in_key_order(),
        );
        let seeds = seed_blocks.into_iter().flat_map(move |blk| {
            let (a, c) = (blk.key.0 as usize, blk.key.1 as usize);
            let youngs = w.materials.coeffs[blk.coeff as usize].youngs_eff;
            blk.pairs.iter().filter_map(move |p| {
                let (ra, rb) = (
                    w.seed_types.sphere_radii[p.sa as usize],
                    w.seed_types.sphere_radii[p.sb as usize],
                );
                let xa = b.pos[a] + b.rot[a] * w.seed_types.sphere_centers[p.sa as usize];
                let xb = b.pos[c] + b.rot[c] * w.seed_types.sphere_centers[p.sb as usize];
                let d = xa - xb;
                let dist = d.norm();
                let overlap = ra + rb - dist;
                (overlap > 0.0 && dist > 0.0).then(|| {
                    let n = d / dist;
                    Contact {
                        seed: BodyId(a as u32),
                        partner: Partner::Seed(BodyId(c as u32)),
                        point: xa - n * (ra - 0.5 * overlap),
                        normal: n,
                        overlap,
                        normal_force: hertz_normal_force(youngs, reduced(ra, rb), overlap),
                    }
                })
            })
        });
        let walls = wall_blocks.into_iter().flat_map(move |blk| {
            let (wi, i) = (blk.key.0 as usize, blk.key.1 as usize);
            let youngs = w.materials.coeffs[blk.coeff as usize].youngs_eff;
            blk.pairs.iter().filter_map(move |p| {
                let r = w.seed_types.sphere_radii[p.sphere as usize];
                let x = b.pos[i] + b.rot[i] * w.seed_types.sphere_centers[p.sphere as usize];
                let hit = w.walls[wi].hit(&w.walls.poses()[wi], &x, r, 0.0)?;
                (hit.gap < 0.0).then(|| Contact {
                    seed: BodyId(i as u32),
                    partner: Partner::Part(PartId(wi)),
                    point: hit.point,
                    normal: hit.normal,
                    overlap: -hit.gap,
                    normal_force: hertz_normal_force(youngs, r, -hit.gap),
                })
            })
        });
        seeds.chain(walls)
    }

    /// Force the seeds exerted on a part in the last step (N).
    pub fn part_force(&self, part: PartId) -> Vec3 {
        self.world.walls.force(WallId(part.0 as u32))
    }

    /// Torque the seeds exerted on a part in the last step, about its axis point (N m).
    pub fn part_torque(&self, part: PartId) -> Vec3 {
        self.world.walls.torque(WallId(part.0 as u32))
    }

    /// A sensor.
    pub fn sensor(&self, id: SensorId) -> &Sensor {
        &self.sensors[id.0]
    }

    /// Every sensor, in the order added.
    pub fn sensors(&self) -> &[Sensor] {
        &self.sensors
    }

    /// The seeds crushed between moving parts and removed, in order of removal.
    pub fn crushed(&self) -> &[CrushedSeed] {
        &self.crushed
    }

    fn record_crushed(&mut self, c: &crate::sim::Crushed) {
        let pressed_by = match c.partner {
            crate::sim::ContactPartner::Seed(j) => format!("seed {j}"),
            crate::sim::ContactPartner::Wall(k) => {
                self.world.walls.as_slice()[k as usize].name.clone()
            }
        };
        self.crushed.push(CrushedSeed {
            seed: c.body,
            time: self.world.time,
            pressed_by,
            overlap: c.overlap,
            position: c.position.into(),
            speed: c.speed,
        });
    }

    /// The seeds removed because they left the domain, in order of removal.
    pub fn left_domain(&self) -> &[LeftDomain] {
        &self.left
    }

    /// Seeds a factory has created so far.
    pub fn factory_created(&self, id: FactoryId) -> usize {
        self.factories[id.0].created
    }

    /// Write a VTK frame (seed spheres and parts at their current poses) for ParaView.
    pub fn write_vtk(&self, writer: &mut VtkWriter) -> Result<()> {
        writer.write(&self.world, true)
    }
}

/// Whether two wall shapes at their poses intersect (surfaces touching or crossing); an
/// infinite plane is taken as a square of half size `far`.
fn intersects(
    a: &WallShape,
    pa: &WallPose,
    b: &WallShape,
    pb: &WallPose,
    far: f64,
) -> Result<bool> {
    let (ma, mb) = (as_trimesh(a, far)?, as_trimesh(b, far)?);
    let hit = intersection_test(&iso(pa), mesh_of(a, &ma), &iso(pb), mesh_of(b, &mb))
        .map_err(|_| Error::invalid("mesh intersection test unsupported"))?;
    Ok(hit.intersecting)
}

/// A shape's own mesh, or the mesh built for it.
fn mesh_of<'a>(shape: &'a WallShape, built: &'a Option<TriMesh>) -> &'a TriMesh {
    match shape {
        WallShape::Mesh(m) => m,
        _ => built.as_ref().expect("built for non-mesh shapes"),
    }
}

/// Triangulate planes and tubes (meshes are used as they are).
fn as_trimesh(shape: &WallShape, far: f64) -> Result<Option<TriMesh>> {
    match shape {
        WallShape::Mesh(_) => Ok(None),
        s => trimesh_from_triangles(&crate::output::shape_triangles(s, far)).map(Some),
    }
}

/// The rigid transform of a wall pose: x = R x0 + (pivot_now - R pivot).
fn iso(p: &WallPose) -> rapier3d_f64::parry::math::Pose {
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::from(p.pivot_now() - p.rotation * p.pivot),
        p.rotation,
    )
    .into()
}
