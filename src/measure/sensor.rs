//! Sensors: count seeds whose centre of mass crosses a plane (or a disc of it) or enters a box,
//! with the time stamp of each event. Every seed is counted at most once per sensor.
//!
//! A sensor is updated after every step with the seeds' positions before and after it; the
//! crossing time is interpolated linearly inside the step. Work per update is O(seeds) and
//! allocation-free once the per-seed tables have grown to the number of seeds.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, Error, Result};
use crate::Vec3;

/// Where a sensor looks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SensorShape {
    /// A plane through `point`; a seed counts when its centre passes from the side `normal`
    /// points to onto the other side (within `radius` of `point` when given: a disc).
    Plane {
        /// A point of the plane, the disc centre (m).
        point: [f64; 3],
        /// Normal, pointing to the side seeds come from (normalised on use).
        normal: [f64; 3],
        /// Disc radius (m); `None` for the whole plane.
        radius: Option<f64>,
    },
    /// An axis-aligned box; a seed counts when its centre is first seen inside.
    Box {
        /// Lower corner (m).
        min: [f64; 3],
        /// Upper corner (m).
        max: [f64; 3],
    },
}

impl SensorShape {
    /// Check the geometry; errors name the field under `path`.
    pub fn validate(&self, path: &str) -> Result<()> {
        match self {
            SensorShape::Plane {
                point,
                normal,
                radius,
            } => {
                let n = Vec3::from(*normal).norm();
                if !(n.is_finite() && n > 0.0) || point.iter().any(|x| !x.is_finite()) {
                    return Err(Error::invalid(format!(
                        "{path}: point must be finite and normal a non-zero finite vector"
                    )));
                }
                if let Some(r) = radius {
                    check_positive(&format!("{path}.radius"), *r)?;
                }
            }
            SensorShape::Box { min, max } => {
                if (0..3).any(|k| !(max[k] > min[k]) || !min[k].is_finite() || !max[k].is_finite())
                {
                    return Err(Error::invalid(format!(
                        "{path}: max must exceed min on every axis"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Corners of the axis-aligned box that bounds what the sensor can see (a plane's point
    /// only when it has no radius).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match self {
            SensorShape::Plane {
                point,
                radius: None,
                ..
            } => (*point, *point),
            SensorShape::Plane {
                point,
                normal,
                radius: Some(r),
            } => {
                let n = Vec3::from(*normal).normalize();
                // half extent of a disc along axis k: r * sqrt(1 - n_k^2)
                let h = |k: usize| r * (1.0 - n[k] * n[k]).max(0.0).sqrt();
                (
                    [point[0] - h(0), point[1] - h(1), point[2] - h(2)],
                    [point[0] + h(0), point[1] + h(1), point[2] + h(2)],
                )
            }
            SensorShape::Box { min, max } => (*min, *max),
        }
    }
}

/// One seed seen by a sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorEvent {
    /// Seed id.
    pub seed: usize,
    /// Time of the crossing, interpolated inside the step (s); for a box, the end of the step
    /// in which the seed was first seen inside.
    pub time: f64,
    /// Centre of mass at the event (m).
    pub position: [f64; 3],
    /// Velocity at the end of the step (m/s).
    pub velocity: [f64; 3],
}

/// A sensor with its events.
#[derive(Clone, Debug)]
pub struct Sensor {
    /// Name.
    pub name: String,
    /// Geometry.
    pub shape: SensorShape,
    events: Vec<SensorEvent>,
    /// Per seed: last signed distance (plane) or inside flag (box, 1 or -1); NaN before first sight.
    last: Vec<f64>,
    /// Per seed: already counted.
    counted: Vec<bool>,
}

/// The seeds' state a sensor update reads (slices indexed by seed id).
#[derive(Clone, Copy, Debug)]
pub struct SeedSnapshot<'a> {
    /// Time at the end of the step (s).
    pub time: f64,
    /// Step length (s).
    pub dt: f64,
    /// Centres of mass at the end of the step (m).
    pub pos: &'a [Vec3],
    /// Velocities at the end of the step (m/s).
    pub vel: &'a [Vec3],
    /// Whether each seed is still in the world.
    pub alive: &'a [bool],
}

impl Sensor {
    /// A sensor named `name` looking at `shape` (validated).
    pub fn new(name: &str, shape: SensorShape) -> Result<Self> {
        shape.validate(&format!("sensors.{name}"))?;
        Ok(Sensor {
            name: name.into(),
            shape,
            events: vec![],
            last: vec![],
            counted: vec![],
        })
    }

    /// The events so far, in time order of detection.
    pub fn events(&self) -> &[SensorEvent] {
        &self.events
    }

    /// Number of seeds counted.
    pub fn count(&self) -> usize {
        self.events.len()
    }

    /// Look at the seeds after a step.
    pub fn update(&mut self, s: &SeedSnapshot) {
        let n = s.pos.len();
        if self.last.len() < n {
            self.last.resize(n, f64::NAN);
            self.counted.resize(n, false);
        }
        for i in 0..n {
            if !s.alive[i] || self.counted[i] {
                continue;
            }
            let now = self.measure(&s.pos[i]);
            let before = self.last[i];
            self.last[i] = now;
            if let Some(frac) = self.crossed(before, now) {
                let back = (1.0 - frac) * s.dt;
                let at = s.pos[i] - s.vel[i] * back;
                if self.within(&at) {
                    self.counted[i] = true;
                    self.events.push(SensorEvent {
                        seed: i,
                        time: s.time - back,
                        position: at.into(),
                        velocity: s.vel[i].into(),
                    });
                }
            }
        }
    }

    /// The quantity tracked per seed: signed distance to the plane, or +1 inside / -1 outside the box.
    fn measure(&self, x: &Vec3) -> f64 {
        match &self.shape {
            SensorShape::Plane { point, normal, .. } => {
                (x - Vec3::from(*point)).dot(&Vec3::from(*normal).normalize())
            }
            SensorShape::Box { min, max } => {
                if (0..3).all(|k| x[k] >= min[k] && x[k] <= max[k]) {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }

    /// Fraction of the step at which the event happened, if it did.
    fn crossed(&self, before: f64, now: f64) -> Option<f64> {
        match self.shape {
            SensorShape::Plane { .. } => {
                (before > 0.0 && now <= 0.0).then(|| before / (before - now))
            }
            SensorShape::Box { .. } => (now > 0.0 && !(before > 0.0)).then_some(1.0),
        }
    }

    /// Whether the event point lies inside the disc (always true for planes and boxes).
    fn within(&self, at: &Vec3) -> bool {
        match &self.shape {
            SensorShape::Plane {
                point,
                normal,
                radius: Some(r),
            } => {
                let n = Vec3::from(*normal).normalize();
                let d = at - Vec3::from(*point);
                (d - n * d.dot(&n)).norm() <= *r
            }
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap<'a>(t: f64, pos: &'a [Vec3], vel: &'a [Vec3], alive: &'a [bool]) -> SeedSnapshot<'a> {
        SeedSnapshot {
            time: t,
            dt: 0.1,
            pos,
            vel,
            alive,
        }
    }

    #[test]
    fn plane_counts_once_with_interpolated_time() {
        let mut s = Sensor::new(
            "outlet",
            SensorShape::Plane {
                point: [0.0; 3],
                normal: [0.0, 0.0, 1.0],
                radius: Some(0.01),
            },
        )
        .unwrap();
        let v = [Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, -1.0)];
        let alive = [true, true];
        // seed 0 on the axis, seed 1 outside the disc
        s.update(&snap(
            0.0,
            &[Vec3::new(0.0, 0.0, 0.05), Vec3::new(0.05, 0.0, 0.05)],
            &v,
            &alive,
        ));
        s.update(&snap(
            0.1,
            &[Vec3::new(0.0, 0.0, -0.05), Vec3::new(0.05, 0.0, -0.05)],
            &v,
            &alive,
        ));
        // seed 0 bounces back up and crosses again: not counted twice
        s.update(&snap(
            0.2,
            &[Vec3::new(0.0, 0.0, 0.05), Vec3::zeros()],
            &v,
            &alive,
        ));
        s.update(&snap(
            0.3,
            &[Vec3::new(0.0, 0.0, -0.05), Vec3::zeros()],
            &v,
            &alive,
        ));
        assert_eq!(s.count(), 1);
        let e = s.events()[0];
        assert_eq!(e.seed, 0);
        assert!((e.time - 0.05).abs() < 1e-12, "{}", e.time);
        assert!(e.position[2].abs() < 1e-12);
    }

    #[test]
    fn box_counts_entries_and_ignores_removed() {
        let mut s = Sensor::new(
            "bin",
            SensorShape::Box {
                min: [0.0; 3],
                max: [1.0; 3],
            },
        )
        .unwrap();
        let v = [Vec3::zeros(); 2];
        s.update(&snap(
            0.0,
            &[Vec3::repeat(2.0), Vec3::repeat(2.0)],
            &v,
            &[true, true],
        ));
        s.update(&snap(
            0.1,
            &[Vec3::repeat(0.5), Vec3::repeat(0.5)],
            &v,
            &[true, false],
        ));
        s.update(&snap(
            0.2,
            &[Vec3::repeat(2.0), Vec3::repeat(2.0)],
            &v,
            &[true, false],
        ));
        s.update(&snap(
            0.3,
            &[Vec3::repeat(0.5), Vec3::repeat(2.0)],
            &v,
            &[true, false],
        ));
        assert_eq!(s.count(), 1);
        assert_eq!(s.events()[0].seed, 0);
        assert!((s.events()[0].time - 0.1).abs() < 1e-12);
    }

    #[test]
    fn bad_sensor_names_field() {
        let e = Sensor::new(
            "tube",
            SensorShape::Plane {
                point: [0.0; 3],
                normal: [0.0; 3],
                radius: None,
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("sensors.tube"), "{e}");
    }
}
