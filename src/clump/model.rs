//! The clump model: overlapping spheres in the body frame plus the body's mass properties.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One sphere of a clump, in the body frame (origin at the centre of mass, axes principal).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClumpSphere {
    /// Centre in the body frame (m).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
    /// True when the sphere can touch the outside; interior spheres are kept but not used in contact.
    pub surface: bool,
}

/// A rigid clump of spheres with its mass properties, in its principal body frame.
///
/// Convention: the centre of mass is at the origin and the body axes are principal, so the
/// inertia tensor is `diag(principal_inertia)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClumpModel {
    /// A short name (e.g. `peanut-1176`).
    pub name: String,
    /// The spheres (surface and interior).
    pub spheres: Vec<ClumpSphere>,
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments of inertia about the centre of mass (kg m^2), along body x, y, z.
    pub principal_inertia: [f64; 3],
}

impl ClumpModel {
    /// A single sphere of radius `r` and density `rho` (the simplest clump).
    pub fn single_sphere(radius: f64, density: f64) -> Self {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let i = 0.4 * mass * radius * radius;
        ClumpModel {
            name: "sphere".into(),
            spheres: vec![ClumpSphere {
                center: [0.0; 3],
                radius,
                surface: true,
            }],
            mass,
            principal_inertia: [i, i, i],
        }
    }

    /// A coarse peanut: `n` >= 2 spheres on the long axis of the paper's 17.16 x 8.09 x 7.41 mm
    /// kernel, with the mass and inertia of the solid ellipsoid at 1390 kg/m^3 (cheap, for
    /// mechanism studies and end-to-end tests).
    pub fn chain_peanut(n: usize) -> Self {
        Self::chain(17.16e-3, 8.09e-3, 7.41e-3, n, 1390.0)
    }

    /// The spheres that take part in contact detection.
    pub fn surface_spheres(&self) -> impl Iterator<Item = &ClumpSphere> {
        self.spheres.iter().filter(|s| s.surface)
    }

    /// Radius of the smallest surface sphere (m); drives the Rayleigh time step.
    pub fn min_radius(&self) -> f64 {
        self.surface_spheres()
            .map(|s| s.radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance from the centre of mass to the farthest sphere surface (m): the bounding radius.
    pub fn bounding_radius(&self) -> f64 {
        self.spheres
            .iter()
            .map(|s| Vector3::from(s.center).norm() + s.radius)
            .fold(0.0, f64::max)
    }

    /// Half extents of the body-frame axis-aligned box enclosing all spheres (m).
    pub fn half_extents(&self) -> [f64; 3] {
        let mut h = [0.0f64; 3];
        for s in &self.spheres {
            for k in 0..3 {
                h[k] = h[k].max(s.center[k].abs() + s.radius);
            }
        }
        h
    }
}

impl ClumpModel {
    /// A coarse clump: `n` spheres (n >= 2) on the long axis of an ellipsoid of axis lengths
    /// `l x b x w` (m), radii following the mean cross-section, with the mass and inertia of the
    /// solid ellipsoid at `density`. Cheap; for tests, benchmarks and peer comparisons.
    pub fn chain(l: f64, b: f64, w: f64, n: usize, density: f64) -> Self {
        let (a, b, c) = (0.5 * l, 0.5 * b, 0.5 * w);
        let r0 = 0.5 * (b + c);
        let span = a - 0.8 * r0;
        let spheres = (0..n.max(2))
            .map(|k| {
                let x = -span + 2.0 * span * k as f64 / (n.max(2) - 1) as f64;
                let r = r0 * (1.0 - (x / a).powi(2)).sqrt().max(0.45);
                ClumpSphere {
                    center: [x, 0.0, 0.0],
                    radius: r,
                    surface: true,
                }
            })
            .collect();
        let m = density * 4.0 / 3.0 * std::f64::consts::PI * a * b * c;
        ClumpModel {
            name: format!("chain-{n}"),
            spheres,
            mass: m,
            principal_inertia: [
                m / 5.0 * (b * b + c * c),
                m / 5.0 * (a * a + c * c),
                m / 5.0 * (a * a + b * b),
            ],
        }
    }
}
