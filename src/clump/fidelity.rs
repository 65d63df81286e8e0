//! How good a clump is: which spheres can touch the outside, and how far the clump surface
//! lies from the true surface.

use super::grid::SphereGrid;
use super::ClumpSphere;
use crate::shape::Shape;
use crate::Vec3;
use rayon::prelude::*;

/// Points per sphere for the exposure test.
const EXPOSURE_POINTS: usize = 256;

/// `n` nearly uniform unit vectors (Fibonacci sphere; Gonzalez 2010, Math. Geosci. 42:49).
pub fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let rho = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            Vec3::new(rho * phi.cos(), rho * phi.sin(), z)
        })
        .collect()
}

/// Centres and radii as separate arrays (for the grid).
fn split(spheres: &[ClumpSphere]) -> (Vec<Vec3>, Vec<f64>) {
    (
        spheres.iter().map(|s| Vec3::from(s.center)).collect(),
        spheres.iter().map(|s| s.radius).collect(),
    )
}

/// Typical (median) radius, the grid cell scale.
fn median_radius(r: &[f64]) -> f64 {
    let mut v = r.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(1.0)
}

/// Flag the spheres part of whose surface lies on the boundary of the union (256 Fibonacci
/// points per sphere, a point counting as covered when strictly inside another sphere).
pub fn surface_flags(spheres: &[ClumpSphere]) -> Vec<bool> {
    let (c, r) = split(spheres);
    let grid = SphereGrid::new(&c, &r, 2.0 * median_radius(&r));
    let dirs = fibonacci_sphere(EXPOSURE_POINTS);
    (0..spheres.len())
        .into_par_iter()
        .map(|i| {
            dirs.iter()
                .any(|d| !grid.covered(&(c[i] + d * r[i]), i, 1e-9))
        })
        .collect()
}

/// Distance statistics of the clump surface from the true surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deviation {
    /// Largest distance (m) between the two surfaces: max over true-surface samples of the gap
    /// to the union, and over spheres of how far they stick out.
    pub max: f64,
    /// Mean gap (m) from the true surface to the union (area-weighted).
    pub mean: f64,
    /// Largest protrusion of a sphere beyond the true surface (m).
    pub protrusion: f64,
    /// Number of surface samples.
    pub samples: usize,
}

/// Deviation of the union of `spheres` from `shape`'s surface, from `samples` area-uniform
/// points (seed `seed`): gap(p) = max(0, min_i |p - c_i| - r_i).
pub fn surface_deviation(
    shape: &dyn Shape,
    spheres: &[ClumpSphere],
    samples: usize,
    seed: u64,
) -> Deviation {
    let (c, r) = split(spheres);
    let cell = 2.0 * median_radius(&r);
    let grid = SphereGrid::new(&c, &r, cell);
    let pts = shape.sample_surface(samples, seed);
    let gaps: Vec<f64> = pts
        .par_iter()
        .map(|p| grid.union_distance(p).max(0.0))
        .collect();
    let protrusion = (0..spheres.len())
        .into_par_iter()
        .map(|i| shape.signed_distance(&c[i]) + r[i])
        .reduce(|| 0.0, f64::max)
        .max(0.0);
    let max_gap = gaps.iter().copied().fold(0.0, f64::max);
    Deviation {
        max: max_gap.max(protrusion),
        mean: gaps.iter().sum::<f64>() / gaps.len().max(1) as f64,
        protrusion,
        samples,
    }
}
