//! Seed shapes: ellipsoid, peanut kernel, closed triangle mesh (STL).
//!
//! Every shape answers closest-point queries (hence signed distance and normals), knows its
//! volume and bounding box, and carries a fine closed tessellation used for surface area,
//! the integral of mean curvature and area-uniform surface sampling.

mod ellipsoid;
mod mesh;
mod peanut;
mod stl;

pub use ellipsoid::Ellipsoid;
pub use mesh::{MeshShape, TriSurface};
pub use peanut::{PeanutParams, ProfileBody};
pub(crate) use stl::parse_stl;
pub use stl::{read_stl, write_binary_stl};

use crate::Vec3;
use rand::SeedableRng;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf), ready to grow.
    pub fn empty() -> Self {
        Aabb {
            min: Vec3::repeat(f64::INFINITY),
            max: Vec3::repeat(f64::NEG_INFINITY),
        }
    }
    /// Grow the box to contain `p`.
    pub fn grow(&mut self, p: &Vec3) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }
    /// Edge lengths of the box.
    pub fn extents(&self) -> Vec3 {
        self.max - self.min
    }
    /// Centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

/// The answer to a closest-point query.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    /// The closest point of the surface.
    pub point: Vec3,
    /// True when the query point lies inside the shape.
    pub inside: bool,
}

/// A closed solid seed shape. Lengths are in metres, in the shape's own frame.
pub trait Shape: Sync {
    /// A one-line description (kind and parameters) for file headers and reports.
    fn describe(&self) -> String;
    /// The closest surface point to `p`, and whether `p` is inside.
    fn closest_point(&self, p: &Vec3) -> SurfacePoint;
    /// Volume of the solid (m^3).
    fn volume(&self) -> f64;
    /// Bounding box of the solid.
    fn bounding_box(&self) -> Aabb;
    /// A fine closed tessellation of the surface (area, curvature integral, sampling).
    fn tessellation(&self) -> &TriSurface;
    /// Outward unit normal at the surface point nearest to `p`.
    fn normal(&self, p: &Vec3) -> Vec3;

    /// Signed distance to the surface: negative inside.
    fn signed_distance(&self, p: &Vec3) -> f64 {
        let sp = self.closest_point(p);
        let d = (p - sp.point).norm();
        if sp.inside {
            -d
        } else {
            d
        }
    }
    /// Surface area (m^2), from the tessellation.
    fn surface_area(&self) -> f64 {
        self.tessellation().area()
    }
    /// Integral of the mean curvature over the surface (m), from the tessellation.
    fn mean_curvature_integral(&self) -> f64 {
        self.tessellation().mean_curvature_integral()
    }
    /// `n` area-uniform random points on the surface, reproducible from `seed`.
    fn sample_surface(&self, n: usize, seed: u64) -> Vec<Vec3> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        self.tessellation()
            .sample(n, &mut rng)
            .into_iter()
            .map(|p| self.closest_point(&p).point)
            .collect()
    }
}

/// Point at depth `depth` below the surface, on the inward normal through the closest
/// surface point of `p` (one projection step onto the inward offset surface).
pub fn offset_point(shape: &dyn Shape, p: &Vec3, depth: f64) -> Vec3 {
    let sp = shape.closest_point(p);
    let v = p - sp.point;
    let d = v.norm();
    let inward = if d > 1e-12 * shape.bounding_box().extents().norm() {
        if sp.inside {
            v / d
        } else {
            -v / d
        }
    } else {
        -shape.normal(&sp.point)
    };
    sp.point + inward * depth
}
