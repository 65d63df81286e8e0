//! The bodies of a world: flat per-body state (structure of arrays, index = body id) that the
//! integrator and the contact loops work on, and the one constructor that adds a body to every
//! array at once (so every array has one entry per body ever added; removed bodies stay, not
//! alive).

use nalgebra::{Matrix3, UnitQuaternion};
use rapier3d_f64::dynamics::RigidBodyHandle;
use rapier3d_f64::geometry::ColliderHandle;

use serde::{Deserialize, Serialize};

use crate::contact::fine_search::BuiltPose;
use crate::Vec3;

/// A seed body of a world: its index in the flat body arrays, in the order added (an id is
/// never reused: a removed body keeps its entry, not alive).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct BodyId(pub u32);

impl BodyId {
    /// The index of the body in the per-body arrays.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for BodyId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Flat per-body state (structure of arrays); index = `BodyId::index`.
#[derive(Clone, Debug, Default)]
pub struct Bodies {
    /// Seed type of each body.
    pub seed_type: Vec<u32>,
    /// Centre of mass (m).
    pub pos: Vec<Vec3>,
    /// Orientation (body -> world).
    pub q: Vec<UnitQuaternion<f64>>,
    /// Rotation matrix of `q`.
    pub rot: Vec<Matrix3<f64>>,
    /// Velocity (m/s).
    pub vel: Vec<Vec3>,
    /// Angular momentum, world frame (kg m^2/s).
    pub ang_mom: Vec<Vec3>,
    /// Angular velocity, world frame (rad/s).
    pub omega: Vec<Vec3>,
    /// Force accumulator (N).
    pub force: Vec<Vec3>,
    /// Torque accumulator (N m), without the constant-directional rolling torques.
    pub torque: Vec<Vec3>,
    /// Constant-directional rolling torque accumulator (N m).
    pub rolling: Vec<Vec3>,
    /// Rolling holding budget: sum of mu_r R_r |F_n| over the body's contacts (N m).
    pub rolling_budget: Vec<f64>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Principal inertia (kg m^2).
    pub inertia: Vec<Vec3>,
    /// False once a body has been removed (left the domain).
    pub alive: Vec<bool>,
    /// Position at the last broad-phase (Rapier) sync.
    pub ref_pos: Vec<Vec3>,
    /// Orientation at the last broad-phase sync.
    pub ref_q: Vec<UnitQuaternion<f64>>,
    /// Accumulated path (m): a bound of how far any sphere of the body has moved since it was added.
    pub path: Vec<f64>,
    /// Position when the path was last advanced.
    pub last_pos: Vec<Vec3>,
    /// Orientation when the path was last advanced.
    pub last_q: Vec<UnitQuaternion<f64>>,
    /// The Rapier rigid body.
    pub handle: Vec<RigidBodyHandle>,
    /// The Rapier compound collider.
    pub collider: Vec<ColliderHandle>,
    /// Skipped while at rest (see `SleepOptions`).
    pub asleep: Vec<bool>,
    /// Consecutive steps the body has been calm (see `SleepOptions`).
    pub calm_steps: Vec<u32>,
}

impl Bodies {
    /// Whether body `id` exists and is still in the world.
    pub fn is_alive(&self, id: BodyId) -> bool {
        self.alive.get(id.index()).copied().unwrap_or(false)
    }

    /// Pose of body b in body a's frame: x_a = rot x_b + shift.
    #[inline]
    pub fn relative_pose(&self, a: usize, b: usize) -> BuiltPose {
        BuiltPose::of(&self.rot[a], &self.pos[a], &self.rot[b], &self.pos[b])
    }
}

/// A body as added: its seed type, initial kinematic state, mass properties and Rapier handles.
pub(crate) struct NewBody {
    /// Seed type.
    pub seed_type: u32,
    /// Centre of mass (m).
    pub pos: Vec3,
    /// Orientation (body -> world).
    pub q: UnitQuaternion<f64>,
    /// Velocity (m/s).
    pub vel: Vec3,
    /// Angular velocity, world frame (rad/s).
    pub omega: Vec3,
    /// Mass (kg).
    pub mass: f64,
    /// Principal inertia (kg m^2).
    pub inertia: Vec3,
    /// The Rapier rigid body.
    pub handle: RigidBodyHandle,
    /// The Rapier compound collider.
    pub collider: ColliderHandle,
}

impl Bodies {
    /// Add a body (unloaded, awake, its path zero, synchronised at its initial pose); returns
    /// its id. The one place bodies are added: every array grows by one entry.
    pub(crate) fn push(&mut self, n: NewBody) -> BodyId {
        let rot = n.q.to_rotation_matrix().into_inner();
        let ang_mom = rot * n.inertia.component_mul(&(rot.transpose() * n.omega));
        self.seed_type.push(n.seed_type);
        self.pos.push(n.pos);
        self.q.push(n.q);
        self.rot.push(rot);
        self.vel.push(n.vel);
        self.ang_mom.push(ang_mom);
        self.omega.push(n.omega);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.rolling.push(Vec3::zeros());
        self.rolling_budget.push(0.0);
        self.mass.push(n.mass);
        self.inertia.push(n.inertia);
        self.alive.push(true);
        self.ref_pos.push(n.pos);
        self.ref_q.push(n.q);
        self.path.push(0.0);
        self.last_pos.push(n.pos);
        self.last_q.push(n.q);
        self.handle.push(n.handle);
        self.collider.push(n.collider);
        self.asleep.push(false);
        self.calm_steps.push(0);
        BodyId(self.pos.len() as u32 - 1)
    }
}
