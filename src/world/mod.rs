//! The world: a handful of typed sets, each in its own file — [`SeedTypes`], [`Bodies`]
//! ([`BodyId`]), [`Walls`] ([`WallId`]), [`MaterialTable`] ([`MaterialId`]), [`ContactLists`] —
//! and Rapier's sets (one rigid body with one compound collider of balls per seed, colliders
//! for machine meshes, the broad phase). Experiments reach it through `api::Simulation`.

mod bodies;
mod contact_lists;
pub mod factory;
pub mod material_table;
pub mod motion;
pub mod seed_types;
mod sleep;
pub mod stl;
pub mod wall_set;
pub mod walls;

use std::collections::BTreeSet;

use nalgebra::{Matrix3, Translation3, UnitQuaternion};
use rapier3d_f64::dynamics::{IntegrationParameters, RigidBodyBuilder, RigidBodySet};
use rapier3d_f64::geometry::{
    BroadPhaseBvh, BroadPhasePairEvent, ColliderBuilder, ColliderHandle, ColliderSet, SharedShape,
};
use rapier3d_f64::parry::mass_properties::MassProperties;
use rapier3d_f64::parry::math::{Pose, Vector as PVec};
use serde::{Deserialize, Serialize};

use crate::clump::ClumpModel;
use crate::contact::fine_search::BodyView;
use crate::contact::law::RollingOptions;
use crate::error::{check_positive, check_range, field, Error, Result};
use crate::material::{AttractiveForce, Interaction, Material, PairCoefficients};
use crate::Vec3;
use bodies::NewBody;
pub use bodies::{Bodies, BodyId};
pub use contact_lists::ContactLists;
pub use material_table::{MaterialId, MaterialTable};
pub use motion::{Motion, WallPose};
pub use seed_types::{SeedType, SeedTypes};
pub use wall_set::{WallId, Walls};
pub use walls::{Wall, WallShape, WallSpec};

/// Contact-law options of a world (recorded with every run).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactOptions {
    /// What the law does with an attractive damped normal force.
    #[serde(default)]
    pub attractive: AttractiveForce,
    /// Rolling resistance.
    #[serde(default)]
    pub rolling: RollingOptions,
    /// A run stops when an overlap exceeds this fraction of the smaller sphere radius (a blow-up
    /// detector, not an accuracy rule: soft seeds at 2 m/s legitimately reach ~0.3 of a 0.5 mm
    /// clump sphere; at 1.0 a sphere centre has reached the other surface; fine clumps, whose
    /// spheres are smaller than a seed's impact overlap, need more: up to 5).
    #[serde(default = "default_max_overlap")]
    pub max_overlap_fraction: f64,
    /// A seed squeezed beyond `max_overlap_fraction` while its centre moves slower than this
    /// (m/s) is crushed: removed and reported with the step (`StepStats::crushed`), not a
    /// blow-up. Meant for machines whose parts move against each other under a prescribed
    /// motion (a seed caught in a jam would break there); 0 (the default): every such
    /// overlap stops the run.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub crush_speed: f64,
    /// Skipping seeds at rest (off unless `sleep.speed` > 0).
    #[serde(default)]
    pub sleep: SleepOptions,
}

/// When a seed at rest is skipped ("asleep"): not integrated, and its contacts with other
/// sleeping seeds and with still walls keep their last force. It wakes when a seed moving faster
/// than `speed`, or a moving wall, touches it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleepOptions {
    /// A seed is calm while its centre and every point of its bounding sphere move slower than
    /// this (m/s); 0 turns sleeping off.
    pub speed: f64,
    /// How long a seed must stay calm before it falls asleep (s).
    pub calm_time: f64,
}

/// True for 0 (fields left out of a written config when off).
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn default_max_overlap() -> f64 {
    1.0
}

impl ContactOptions {
    /// Check the fields; errors name them under `path` (e.g. `contact.sleep.speed`).
    pub fn validate(&self, path: &str) -> Result<()> {
        check_range(
            &field(path, "max_overlap_fraction"),
            self.max_overlap_fraction,
            0.0,
            5.0,
            false,
            true,
        )?;
        check_range(
            &field(path, "crush_speed"),
            self.crush_speed,
            0.0,
            10.0,
            true,
            true,
        )?;
        check_range(
            &field(path, "rolling.viscous_ratio"),
            self.rolling.viscous_ratio,
            0.0,
            10.0,
            true,
            true,
        )?;
        check_range(
            &field(path, "sleep.speed"),
            self.sleep.speed,
            0.0,
            0.1,
            true,
            true,
        )?;
        if self.sleep.speed > 0.0 {
            check_range(
                &field(path, "sleep.calm_time"),
                self.sleep.calm_time,
                0.0,
                1.0,
                false,
                true,
            )?;
        }
        Ok(())
    }
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            attractive: AttractiveForce::Clamp,
            rolling: RollingOptions::default(),
            max_overlap_fraction: default_max_overlap(),
            crush_speed: 0.0,
            sleep: SleepOptions::default(),
        }
    }
}

/// Default broad-phase margin, in skins.
pub const DEFAULT_MARGIN_SKINS: f64 = 2.0;

/// Who owns a Rapier collider.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Owner {
    Seed(u32),
    Wall(u32),
}

/// Rapier's part: sets, broad phase and the candidate collider pairs it reports.
struct RapierParts {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    params: IntegrationParameters,
    events: Vec<BroadPhasePairEvent>,
    candidates: BTreeSet<(u32, u32)>,
    owners: Vec<Option<Owner>>,
    removed: Vec<ColliderHandle>,
    wall_colliders: Vec<Option<ColliderHandle>>,
    /// Bodies added since the last update (synced and searched at the next one).
    fresh: Vec<bool>,
    /// A seed was removed: the broad phase must be updated.
    sync_needed: bool,
}

/// The simulated world.
pub struct World {
    /// Gravity (m/s^2).
    pub gravity: Vec3,
    /// Time step (s).
    pub dt: f64,
    /// Verlet skin (m): sphere pairs closer than this are listed (see `lists` for when a list is rebuilt).
    pub skin: f64,
    /// Broad-phase margin (m): a seed is re-synchronised with Rapier when it may have moved this far.
    margin: f64,
    /// Force-law options.
    pub options: ContactOptions,
    /// Materials, their interactions and pair coefficients.
    pub materials: MaterialTable,
    /// Seed types and their surface spheres.
    pub seed_types: SeedTypes,
    /// Body state.
    pub bodies: Bodies,
    /// Walls: shapes, motions, poses, paths and loads.
    pub walls: Walls,
    /// The contact lists: sphere-pair blocks, who takes part in which, validity records.
    pub contacts: ContactLists,
    rapier: RapierParts,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
}

fn pose(pos: &Vec3, q: &UnitQuaternion<f64>) -> Pose {
    nalgebra::Isometry3::from_parts(Translation3::from(*pos), *q).into()
}

fn pvec(v: &Vec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

impl World {
    /// An empty world with gravity -9.81 z, time step `dt` and skin `skin`.
    pub fn new(dt: f64, skin: f64, options: ContactOptions) -> Result<Self> {
        check_positive("time_step", dt)?;
        check_positive("skin", skin)?;
        options.validate("")?;
        let mut params = IntegrationParameters::default();
        // Broad-phase change-detection margin is 0.04 * length_unit: keep it a fraction of the skin.
        // The prediction distance is set from the margin at every sync (`lists`).
        params.length_unit = skin;
        Ok(World {
            gravity: Vec3::new(0.0, 0.0, -9.81),
            dt,
            skin,
            margin: DEFAULT_MARGIN_SKINS * skin,
            options,
            materials: MaterialTable::new(options.attractive),
            seed_types: SeedTypes::default(),
            bodies: Bodies::default(),
            walls: Walls::default(),
            rapier: RapierParts {
                bodies: RigidBodySet::new(),
                colliders: ColliderSet::new(),
                broad_phase: BroadPhaseBvh::new(),
                params,
                events: vec![],
                candidates: BTreeSet::new(),
                owners: vec![],
                removed: vec![],
                wall_colliders: vec![],
                fresh: vec![],
                sync_needed: false,
            },
            contacts: ContactLists::default(),
            time: 0.0,
            steps: 0,
        })
    }

    /// Add a material; returns its id. Names must be unique.
    pub fn add_material(&mut self, m: Material) -> Result<MaterialId> {
        self.materials.add(m)
    }

    /// A material by name.
    pub fn material_index(&self, name: &str) -> Option<MaterialId> {
        self.materials.find(name)
    }

    /// Set the interaction of two materials (both orders).
    pub fn set_interaction(&mut self, it: Interaction) -> Result<()> {
        self.materials.set_interaction(it)
    }

    /// Coefficients of a material pair.
    pub fn coefficients(&self, a: usize, b: usize) -> &PairCoefficients {
        self.materials.coefficients(a, b)
    }

    /// Add a seed type from a clump model and a material name; returns its index.
    pub fn add_seed_type(
        &mut self,
        name: &str,
        clump: ClumpModel,
        material: &str,
    ) -> Result<usize> {
        let mi = self.material_index(material).ok_or_else(|| {
            Error::invalid(format!("seed type `{name}`: unknown material `{material}`"))
        })?;
        self.seed_types.add(name, clump, mi.index())
    }

    /// Add a wall; meshes also get a Rapier collider for the broad phase. Returns its id.
    pub fn add_wall(
        &mut self,
        name: &str,
        shape: WallShape,
        material: &str,
        motion: Motion,
    ) -> Result<WallId> {
        let mi = self.material_index(material).ok_or_else(|| {
            Error::invalid(format!("wall `{name}`: unknown material `{material}`"))
        })?;
        let mi = mi.index();
        motion.validate(&format!("walls.{name}.motion"))?;
        let w = self.walls.len() as u32;
        let handle = if let WallShape::Mesh(m) = &shape {
            let h = self
                .rapier
                .colliders
                .insert(ColliderBuilder::new(SharedShape::new((**m).clone())).density(0.0));
            self.set_owner(h, Owner::Wall(w));
            Some(h)
        } else {
            None
        };
        self.rapier.wall_colliders.push(handle);
        let wall = Wall {
            name: name.into(),
            shape,
            material: mi,
            motion,
        };
        let id = self.walls.push(wall, self.time);
        self.contacts.invalidate();
        Ok(id)
    }

    fn set_owner(&mut self, h: ColliderHandle, o: Owner) {
        let i = h.into_raw_parts().0 as usize;
        if self.rapier.owners.len() <= i {
            self.rapier.owners.resize(i + 1, None);
        }
        self.rapier.owners[i] = Some(o);
    }

    /// Add a seed at `pos` with orientation `q`, velocity `vel` and angular velocity `omega`.
    pub fn add_seed(
        &mut self,
        seed_type: usize,
        pos: Vec3,
        q: UnitQuaternion<f64>,
        vel: Vec3,
        omega: Vec3,
    ) -> Result<BodyId> {
        let t = self
            .seed_types
            .get(seed_type)
            .ok_or_else(|| Error::invalid(format!("no seed type {seed_type}")))?;
        for w in &self.walls {
            self.materials.check_interaction(t.material, w.material)?;
        }
        self.materials.check_interaction(t.material, t.material)?;
        let inertia = Vec3::from(t.clump.principal_inertia);
        let mass = t.clump.mass;
        let rb = RigidBodyBuilder::dynamic()
            .pose(pose(&pos, &q))
            .additional_mass_properties(MassProperties::new(PVec::ZERO, mass, pvec(&inertia)))
            .build();
        let shape = t.shape.clone();
        let handle = self.rapier.bodies.insert(rb);
        let collider = self.rapier.colliders.insert_with_parent(
            ColliderBuilder::new(shape).density(0.0),
            handle,
            &mut self.rapier.bodies,
        );
        let n = self.bodies.pos.len();
        self.set_owner(collider, Owner::Seed(n as u32));
        let id = self.bodies.push(NewBody {
            seed_type: seed_type as u32,
            pos,
            q,
            vel,
            omega,
            mass,
            inertia,
            handle,
            collider,
        });
        self.rapier.fresh.resize(n + 1, false);
        self.rapier.fresh[n] = true;
        Ok(id)
    }

    /// Remove a seed (it left the domain, fell off, or was crushed); its id stays reserved.
    pub fn remove_seed(&mut self, id: BodyId) {
        if !self.bodies.is_alive(id) {
            return;
        }
        let i = id.index();
        self.bodies.alive[i] = false;
        let b = &mut self.rapier;
        b.removed.push(self.bodies.collider[i]);
        b.bodies.remove(
            self.bodies.handle[i],
            &mut Default::default(),
            &mut b.colliders,
            &mut Default::default(),
            &mut Default::default(),
            &mut Default::default(),
            true,
        );
        b.sync_needed = true;
    }

    /// Number of seeds still in the world.
    pub fn seed_count(&self) -> usize {
        self.bodies.alive.iter().filter(|a| **a).count()
    }

    /// Ids of the seeds still in the world, in the order added.
    pub fn alive_seeds(&self) -> impl Iterator<Item = BodyId> + '_ {
        (0..self.bodies.alive.len() as u32)
            .map(BodyId)
            .filter(|&i| self.bodies.alive[i.index()])
    }

    /// Surface spheres of seed `id` in world coordinates: (centre, radius).
    pub fn seed_spheres(&self, id: BodyId) -> impl Iterator<Item = (Vec3, f64)> + '_ {
        let (b, i) = (&self.bodies, id.index());
        self.seed_types
            .spheres_at(b.seed_type[i] as usize, b.pos[i], b.rot[i])
    }

    /// Translational plus rotational kinetic energy of all seeds (J).
    pub fn kinetic_energy(&self) -> f64 {
        let b = &self.bodies;
        self.alive_seeds()
            .map(|id| id.index())
            .map(|i| {
                0.5 * b.mass[i] * b.vel[i].norm_squared() + 0.5 * b.ang_mom[i].dot(&b.omega[i])
            })
            .sum()
    }

    /// Smallest Rayleigh time step over the seed types' surface spheres (s).
    pub fn rayleigh_time_step(&self) -> f64 {
        self.seed_types
            .iter()
            .map(|t| {
                crate::material::rayleigh_time_step(
                    t.clump.min_radius(),
                    &self.materials[t.material],
                )
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A view of a seed of type `seed_type` at pose (`pos`, `rot`) for the pair search.
    pub fn view_of(&self, seed_type: usize, pos: Vec3, rot: Matrix3<f64>) -> BodyView<'_> {
        let t = &self.seed_types[seed_type];
        let r = t.first_sphere..t.first_sphere + t.sphere_count;
        BodyView {
            pos,
            rot,
            centers: &self.seed_types.sphere_centers[r.clone()],
            radii: &self.seed_types.sphere_radii[r],
            tree: &t.tree,
            bounding_radius: t.bounding_radius,
        }
    }

    /// A view of body `i` for the pair search.
    pub fn view(&self, i: usize) -> BodyView<'_> {
        self.view_of(
            self.bodies.seed_type[i] as usize,
            self.bodies.pos[i],
            self.bodies.rot[i],
        )
    }

    /// Listed sphere pairs (seed-seed and seed-wall) the contact loop tests each step.
    pub fn listed_pairs(&self) -> usize {
        self.contacts.listed_pairs()
    }

    /// Number of candidate collider pairs the broad phase currently reports.
    pub fn candidate_pairs(&self) -> usize {
        self.rapier.candidates.len()
    }

    /// The Rapier rigid-body set (poses synchronised at every neighbour-list rebuild).
    pub fn rapier_bodies(&self) -> &RigidBodySet {
        &self.rapier.bodies
    }
}
