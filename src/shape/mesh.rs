//! Closed triangle surfaces: integrals, checks, sampling, and a mesh-backed [`Shape`].

use super::{Aabb, Shape, SurfacePoint};
use crate::error::{Error, Result};
use crate::Vec3;
use rand::Rng;
use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::{TriMesh, TriMeshFlags};

/// An indexed triangle surface (vertices in m, triangles counter-clockwise seen from outside).
#[derive(Clone, Debug, Default)]
pub struct TriSurface {
    /// Vertex positions.
    pub vertices: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

impl TriSurface {
    /// The three corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// Area-weighted (unnormalised: twice the area) normal of triangle `t`.
    fn cross(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.corners(t);
        (b - a).cross(&(c - a))
    }

    /// Unit outward normal of triangle `t`.
    pub fn triangle_normal(&self, t: usize) -> Vec3 {
        self.cross(t).normalize()
    }

    /// Total surface area (m^2).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| 0.5 * self.cross(t).norm())
            .sum()
    }

    /// Enclosed volume by the divergence theorem, V = sum a.(b x c)/6 (positive when outward).
    pub fn volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Bounding box of the vertices.
    pub fn aabb(&self) -> Aabb {
        let mut b = Aabb::empty();
        self.vertices.iter().for_each(|v| b.grow(v));
        b
    }

    /// Directed edges (a, b, triangle) sorted by (a, b): the basis of the topology checks.
    fn directed_edges(&self) -> Vec<(u32, u32, usize)> {
        let mut e: Vec<(u32, u32, usize)> = self
            .triangles
            .iter()
            .enumerate()
            .flat_map(|(t, &[a, b, c])| [(a, b, t), (b, c, t), (c, a, t)])
            .collect();
        e.sort_unstable();
        e
    }

    /// Check that the surface is a closed, consistently oriented 2-manifold: every directed edge
    /// occurs once and its reverse once. Names the first offending edge.
    pub fn check_closed_manifold(&self) -> Result<()> {
        if self.triangles.is_empty() {
            return Err(Error::invalid("mesh has no triangles"));
        }
        let n = self.vertices.len() as u32;
        if let Some(t) = self.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
            return Err(Error::invalid(format!(
                "triangle {t:?} refers to a missing vertex"
            )));
        }
        let e = self.directed_edges();
        let at = |i: u32| {
            let v = self.vertices[i as usize] * 1e3;
            format!("({:.4}, {:.4}, {:.4}) mm", v.x, v.y, v.z)
        };
        for w in e.windows(2) {
            if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
                return Err(Error::invalid(format!(
                    "mesh is not a consistently oriented manifold: edge {} -> {} is used twice in \
                     the same direction (triangles {} and {})",
                    at(w[0].0),
                    at(w[0].1),
                    w[0].2,
                    w[1].2
                )));
            }
        }
        for &(a, b, t) in &e {
            if e.binary_search_by(|x| (x.0, x.1).cmp(&(b, a))).is_err() {
                return Err(Error::invalid(format!(
                    "mesh is not closed: edge {} -> {} of triangle {t} has no neighbour",
                    at(a),
                    at(b)
                )));
            }
        }
        Ok(())
    }

    /// Integral of the mean curvature, M = 1/2 sum_edges length x signed dihedral angle
    /// (discrete Steiner formula; Cohen-Steiner & Morvan 2003). Needs a closed manifold.
    pub fn mean_curvature_integral(&self) -> f64 {
        let e = self.directed_edges();
        let mut m = 0.0;
        for &(a, b, t1) in &e {
            if a > b {
                continue;
            }
            let Ok(k) = e.binary_search_by(|x| (x.0, x.1).cmp(&(b, a))) else {
                continue;
            };
            let t2 = e[k].2;
            let (n1, n2) = (self.triangle_normal(t1), self.triangle_normal(t2));
            let o2 = self.triangles[t2]
                .iter()
                .copied()
                .find(|&v| v != a && v != b)
                .unwrap_or(a);
            let pa = self.vertices[a as usize];
            let convex = (self.vertices[o2 as usize] - pa).dot(&n1) <= 0.0;
            let angle = n1.cross(&n2).norm().atan2(n1.dot(&n2));
            let len = (self.vertices[b as usize] - pa).norm();
            m += 0.5 * len * if convex { angle } else { -angle };
        }
        m
    }

    /// `n` area-uniform random points on the triangles.
    pub fn sample(&self, n: usize, rng: &mut impl Rng) -> Vec<Vec3> {
        let mut cdf = Vec::with_capacity(self.triangles.len());
        let mut acc = 0.0;
        for t in 0..self.triangles.len() {
            acc += self.cross(t).norm();
            cdf.push(acc);
        }
        (0..n)
            .map(|_| {
                let u: f64 = rng.gen::<f64>() * acc;
                let t = cdf.partition_point(|&c| c < u).min(cdf.len() - 1);
                let (r1, r2): (f64, f64) = (rng.gen(), rng.gen());
                let s = r1.sqrt();
                let [a, b, c] = self.corners(t);
                a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2)
            })
            .collect()
    }

    /// Reverse every triangle (flips the orientation).
    pub fn flip(&mut self) {
        self.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }

    /// Apply `f` to every vertex.
    pub fn map_vertices(&mut self, f: impl Fn(&Vec3) -> Vec3) {
        self.vertices.iter_mut().for_each(|v| *v = f(v));
    }
}

/// A solid bounded by a closed triangle mesh; distance queries via parry's BVH point projection
/// with angle-weighted pseudo-normals for the inside test (Baerentzen & Aanaes 2005).
pub struct MeshShape {
    surface: TriSurface,
    mesh: TriMesh,
    volume: f64,
    aabb: Aabb,
    label: String,
}

impl MeshShape {
    /// Wrap a closed manifold surface (checked; an inward-oriented one is flipped).
    pub fn new(mut surface: TriSurface, label: impl Into<String>) -> Result<Self> {
        surface.check_closed_manifold()?;
        let mut volume = surface.volume();
        let scale = surface.aabb().extents().norm();
        if volume.is_nan() || volume.abs() <= 1e-9 * scale.powi(3) {
            return Err(Error::invalid(
                "mesh encloses no volume (flat or degenerate)",
            ));
        }
        if volume < 0.0 {
            surface.flip();
            volume = -volume;
        }
        let verts: Vec<PVec> = surface
            .vertices
            .iter()
            .map(|v| PVec::new(v.x, v.y, v.z))
            .collect();
        let mesh = TriMesh::with_flags(verts, surface.triangles.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| Error::invalid(format!("mesh rejected: {e:?}")))?;
        Ok(MeshShape {
            aabb: surface.aabb(),
            surface,
            mesh,
            volume,
            label: label.into(),
        })
    }
}

impl Shape for MeshShape {
    fn describe(&self) -> String {
        self.label.clone()
    }

    fn closest_point(&self, p: &Vec3) -> SurfacePoint {
        let proj = self
            .mesh
            .project_local_point(PVec::new(p.x, p.y, p.z), false);
        SurfacePoint {
            point: Vec3::new(proj.point.x, proj.point.y, proj.point.z),
            inside: proj.is_inside,
        }
    }

    fn volume(&self) -> f64 {
        self.volume
    }

    fn bounding_box(&self) -> Aabb {
        self.aabb
    }

    fn tessellation(&self) -> &TriSurface {
        &self.surface
    }

    fn normal(&self, p: &Vec3) -> Vec3 {
        let (proj, _) = self
            .mesh
            .project_local_point_and_get_feature(PVec::new(p.x, p.y, p.z));
        let t = proj.subshape as usize;
        self.surface
            .triangle_normal(t.min(self.surface.triangles.len() - 1))
    }
}
