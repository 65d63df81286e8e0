//! Prescribed motion of walls and machine parts: piecewise-constant translation velocity and
//! rotation rate about a fixed axis, as functions of time.

use nalgebra::{Unit, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, Error, Result};
use crate::Vec3;

/// A constant translation velocity over [start, end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Translation {
    /// Start time (s).
    pub start: f64,
    /// End time (s); use a large value for "forever".
    pub end: f64,
    /// Velocity (m/s).
    pub velocity: [f64; 3],
}

/// A constant rotation rate about the motion's axis over [start, end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spin {
    /// Start time (s).
    pub start: f64,
    /// End time (s).
    pub end: f64,
    /// Rate (rad/s), right-handed about `axis`.
    pub rate: f64,
}

/// The prescribed motion of a wall: translations, and spins about an axis through `axis_point`
/// (the axis point travels with the translation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Translation segments.
    #[serde(default)]
    pub translations: Vec<Translation>,
    /// Rotation segments.
    #[serde(default)]
    pub spins: Vec<Spin>,
    /// Rotation axis direction (normalised on use).
    #[serde(default = "default_axis")]
    pub axis: [f64; 3],
    /// A point on the rotation axis at time 0 (m).
    #[serde(default)]
    pub axis_point: [f64; 3],
}

impl Default for Motion {
    fn default() -> Self {
        Motion {
            translations: vec![],
            spins: vec![],
            axis: default_axis(),
            axis_point: [0.0; 3],
        }
    }
}

fn default_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// Time spent inside [start, end) up to time t.
fn elapsed(t: f64, start: f64, end: f64) -> f64 {
    (t.min(end) - start).max(0.0)
}

impl Motion {
    /// A static wall.
    pub fn fixed() -> Self {
        Motion::default()
    }

    /// Constant velocity `v` from `start` to `end`.
    pub fn translate(v: [f64; 3], start: f64, end: f64) -> Self {
        Motion {
            translations: vec![Translation {
                start,
                end,
                velocity: v,
            }],
            ..Motion::default()
        }
    }

    /// Rotation at `rpm` about `axis` through `axis_point`, from `start` on.
    pub fn rotate_rpm(axis: [f64; 3], axis_point: [f64; 3], rpm: f64, start: f64) -> Self {
        Motion {
            spins: vec![Spin {
                start,
                end: f64::MAX,
                rate: rpm * std::f64::consts::TAU / 60.0,
            }],
            axis,
            axis_point,
            ..Motion::default()
        }
    }

    /// No motion yet, with rotations (added by [`Motion::with_spin_rpm`]) about `axis` through `axis_point`.
    pub fn about_axis(axis: [f64; 3], axis_point: [f64; 3]) -> Self {
        Motion {
            axis,
            axis_point,
            ..Motion::default()
        }
    }

    /// Add a rotation at `rpm` about the motion's axis over [start, end); overlapping rates add.
    pub fn with_spin_rpm(mut self, rpm: f64, start: f64, end: f64) -> Self {
        self.spins.push(Spin {
            start,
            end,
            rate: rpm * std::f64::consts::TAU / 60.0,
        });
        self
    }

    /// Add a translation at velocity `v` over [start, end); overlapping velocities add.
    pub fn with_translation(mut self, v: [f64; 3], start: f64, end: f64) -> Self {
        self.translations.push(Translation {
            start,
            end,
            velocity: v,
        });
        self
    }

    /// Whether the wall never moves.
    pub fn is_fixed(&self) -> bool {
        self.translations.iter().all(|s| s.velocity == [0.0; 3])
            && self.spins.iter().all(|s| s.rate == 0.0)
    }

    /// Check the segments; errors name the field under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        for (i, s) in self.translations.iter().enumerate() {
            check_non_negative(&format!("{path}.translations[{i}].start"), s.start)?;
            if !(s.end > s.start) {
                return Err(Error::invalid(format!(
                    "{path}.translations[{i}]: end must exceed start"
                )));
            }
            if !s.velocity.iter().all(|v| v.is_finite()) {
                return Err(Error::invalid(format!(
                    "{path}.translations[{i}].velocity must be finite, got {:?}",
                    s.velocity
                )));
            }
        }
        if !self
            .axis
            .iter()
            .chain(&self.axis_point)
            .all(|v| v.is_finite())
        {
            return Err(Error::invalid(format!(
                "{path}: axis and axis_point must be finite"
            )));
        }
        for (i, s) in self.spins.iter().enumerate() {
            check_non_negative(&format!("{path}.spins[{i}].start"), s.start)?;
            if !(s.end > s.start) || !s.rate.is_finite() {
                return Err(Error::invalid(format!(
                    "{path}.spins[{i}]: end must exceed start, rate finite"
                )));
            }
        }
        if !self.spins.is_empty() && Vec3::from(self.axis).norm() == 0.0 {
            return Err(Error::invalid(format!("{path}.axis must be non-zero")));
        }
        Ok(())
    }

    fn unit_axis(&self) -> Unit<Vec3> {
        Unit::new_normalize(Vec3::from(self.axis))
    }

    /// Displacement of the wall since time 0 (m).
    pub fn displacement(&self, t: f64) -> Vec3 {
        self.translations
            .iter()
            .map(|s| Vec3::from(s.velocity) * elapsed(t, s.start, s.end))
            .sum()
    }

    /// Rotation angle about the axis since time 0 (rad).
    pub fn angle(&self, t: f64) -> f64 {
        self.spins
            .iter()
            .map(|s| s.rate * elapsed(t, s.start, s.end))
            .sum()
    }

    /// Translation velocity at time t (m/s).
    pub fn velocity(&self, t: f64) -> Vec3 {
        self.translations
            .iter()
            .filter(|s| t >= s.start && t < s.end)
            .map(|s| Vec3::from(s.velocity))
            .sum()
    }

    /// Angular velocity vector at time t (rad/s).
    pub fn angular_velocity(&self, t: f64) -> Vec3 {
        if self.spins.is_empty() {
            return Vec3::zeros();
        }
        let rate: f64 = self
            .spins
            .iter()
            .filter(|s| t >= s.start && t < s.end)
            .map(|s| s.rate)
            .sum();
        self.unit_axis().into_inner() * rate
    }

    /// The pose at time t: maps a point of the wall at time 0 to where it is at t.
    pub fn pose(&self, t: f64) -> WallPose {
        let rotation = if self.spins.is_empty() {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_axis_angle(&self.unit_axis(), self.angle(t))
        };
        WallPose {
            rotation,
            pivot: Vec3::from(self.axis_point),
            displacement: self.displacement(t),
        }
    }
}

/// A wall's pose: x(t) = R (x0 - pivot) + pivot + displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPose {
    /// Rotation about the pivot.
    pub rotation: UnitQuaternion<f64>,
    /// The axis point at time 0.
    pub pivot: Vec3,
    /// Displacement since time 0.
    pub displacement: Vec3,
}

impl WallPose {
    /// Map a point from the wall's time-0 frame to the world.
    pub fn to_world(&self, x0: &Vec3) -> Vec3 {
        self.rotation * (x0 - self.pivot) + self.pivot + self.displacement
    }
    /// Map a world point to the wall's time-0 frame.
    pub fn to_initial(&self, x: &Vec3) -> Vec3 {
        self.rotation
            .inverse_transform_vector(&(x - self.pivot - self.displacement))
            + self.pivot
    }
    /// Rotate a direction from the time-0 frame to the world.
    pub fn rotate(&self, v: &Vec3) -> Vec3 {
        self.rotation * v
    }
    /// Where the pivot is now.
    pub fn pivot_now(&self) -> Vec3 {
        self.pivot + self.displacement
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lift_moves_then_stops() {
        let m = Motion::translate([0.0, 0.0, 0.1], 1.0, 2.0);
        assert_eq!(m.displacement(0.5).z, 0.0);
        assert!((m.displacement(1.5).z - 0.05).abs() < 1e-15);
        assert!((m.displacement(3.0).z - 0.1).abs() < 1e-15);
        assert_eq!(m.velocity(1.5).z, 0.1);
        assert_eq!(m.velocity(2.5).z, 0.0);
    }

    #[test]
    fn rotation_pose_round_trips() {
        let m = Motion::rotate_rpm([1.0, 0.0, 0.0], [0.0, 0.1, 0.0], 30.0, 0.0);
        let p = m.pose(0.5); // quarter... pi/2 * 0.5 s * 2 = pi/2
        let x0 = Vec3::new(0.0, 0.2, 0.0);
        let x = p.to_world(&x0);
        assert!((x - Vec3::new(0.0, 0.1, 0.1)).norm() < 1e-12, "{x}");
        assert!((p.to_initial(&x) - x0).norm() < 1e-12);
    }
}
