//! The walls of a world and where they are: each wall's shape, material and motion, its pose now
//! and at the last list rebuild and broad-phase sync, its accumulated path, and the load the seeds
//! put on it. The one place that knows where a moving wall is: harnesses and measurement read
//! poses and displacements from here rather than from the motion law.
//!
//! Invariants: every per-wall array has one entry per wall, in the order of `push`; `pose[w]` is
//! the wall's motion evaluated at the world's time (set by `move_to` at every step).

use std::ops::Index;

use super::motion::{Motion, WallPose};
use super::walls::Wall;
use crate::error::Result;
use crate::Vec3;

/// A wall of a world: its index in the world's [`Walls`], in the order added.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct WallId(pub u32);

impl WallId {
    /// The index of the wall in the per-wall arrays.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The walls of a world and their state (one entry per wall in every array).
#[derive(Clone, Debug, Default)]
pub struct Walls {
    /// Shape, material and motion of each wall.
    specs: Vec<Wall>,
    /// Current poses.
    pub(crate) pose: Vec<WallPose>,
    /// Poses at the last rebuild of the wall blocks.
    pub(crate) reference: Vec<WallPose>,
    /// Poses at the last broad-phase sync.
    pub(crate) sync: Vec<WallPose>,
    /// Each wall's accumulated path: a bound of how far any of its points near the seeds has
    /// moved since the start (zero for a wall that never moves).
    pub(crate) path: Vec<f64>,
    /// Poses when the paths were last advanced.
    pub(crate) last: Vec<WallPose>,
    /// Force the seeds exert on each wall in the last step (N).
    pub(crate) force: Vec<Vec3>,
    /// Torque the seeds exert on each wall about its current pivot in the last step (N m).
    pub(crate) torque: Vec<Vec3>,
}

impl Walls {
    /// Add a wall at its pose at `time`, unloaded; returns its id.
    pub(crate) fn push(&mut self, wall: Wall, time: f64) -> WallId {
        let p = wall.motion.pose(time);
        let id = WallId(self.specs.len() as u32);
        self.specs.push(wall);
        self.pose.push(p);
        self.reference.push(p);
        self.sync.push(p);
        self.path.push(0.0);
        self.last.push(p);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        id
    }

    /// Number of walls.
    pub fn len(&self) -> usize {
        self.specs.len()
    }

    /// Whether there is no wall.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The walls in the order added.
    pub fn iter(&self) -> std::slice::Iter<'_, Wall> {
        self.specs.iter()
    }

    /// The walls as a slice (index = `WallId::index`).
    pub fn as_slice(&self) -> &[Wall] {
        &self.specs
    }

    /// Current pose of a wall.
    pub fn pose(&self, id: WallId) -> &WallPose {
        &self.pose[id.index()]
    }

    /// Current poses of every wall (index = `WallId::index`).
    pub fn poses(&self) -> &[WallPose] {
        &self.pose
    }

    /// How far a wall has translated since time 0 (m), at the current time.
    pub fn displacement(&self, id: WallId) -> Vec3 {
        self.pose[id.index()].displacement
    }

    /// Force the seeds exerted on a wall in the last step (N).
    pub fn force(&self, id: WallId) -> Vec3 {
        self.force[id.index()]
    }

    /// Torque the seeds exerted on a wall in the last step, about its current pivot (N m).
    pub fn torque(&self, id: WallId) -> Vec3 {
        self.torque[id.index()]
    }

    /// Replace a wall's prescribed motion (e.g. start lifting a cylinder); it takes effect at
    /// the next step. Refused, naming `walls.NAME.motion`, when the motion is not valid.
    pub fn set_motion(&mut self, id: WallId, motion: Motion) -> Result<()> {
        let wall = &mut self.specs[id.index()];
        motion.validate(&format!("walls.{}.motion", wall.name))?;
        wall.motion = motion;
        Ok(())
    }

    /// Every wall to its pose at time `t`.
    pub(crate) fn move_to(&mut self, t: f64) {
        for (pose, wall) in self.pose.iter_mut().zip(&self.specs) {
            *pose = wall.motion.pose(t);
        }
    }
}

impl Index<usize> for Walls {
    type Output = Wall;

    fn index(&self, w: usize) -> &Wall {
        &self.specs[w]
    }
}

impl Index<WallId> for Walls {
    type Output = Wall;

    fn index(&self, id: WallId) -> &Wall {
        &self.specs[id.index()]
    }
}

impl<'a> IntoIterator for &'a Walls {
    type Item = &'a Wall;
    type IntoIter = std::slice::Iter<'a, Wall>;

    fn into_iter(self) -> Self::IntoIter {
        self.specs.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WallShape;

    fn plate(motion: Motion) -> Wall {
        Wall {
            name: "plate".into(),
            shape: WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
                half_extents: None,
            },
            material: 0,
            motion,
        }
    }

    /// A lifted wall's displacement is its velocity times the time since the lift started
    /// (0.2 m/s for 0.25 s: 0.05 m), and stops at the end of the lift (0.08 m after 0.4 s).
    #[test]
    fn displacement_follows_the_motion() {
        let mut walls = Walls::default();
        let id = walls.push(plate(Motion::fixed()), 0.0);
        walls
            .set_motion(id, Motion::translate([0.0, 0.0, 0.2], 1.0, 1.4))
            .unwrap();
        walls.move_to(1.25);
        assert!((walls.displacement(id).z - 0.05).abs() < 1e-15);
        walls.move_to(2.0);
        assert!((walls.displacement(id).z - 0.08).abs() < 1e-15);
        assert_eq!(walls.len(), 1);
        assert_eq!(walls.path.len(), 1);
    }

    /// A motion that ends before it starts is refused, naming the wall.
    #[test]
    fn bad_motion_names_the_wall() {
        let mut walls = Walls::default();
        let id = walls.push(plate(Motion::fixed()), 0.0);
        let e = walls
            .set_motion(id, Motion::translate([0.0, 0.0, 0.2], 1.0, 0.5))
            .unwrap_err()
            .to_string();
        assert!(e.contains("walls.plate.motion"), "{e}");
    }
}
