//! Elongated seed bodies with a profile along the length and superelliptic cross-sections;
//! the peanut kernel is one of them, the ellipsoid another.
//!
//! Surface, for t in [-1, 1] along x and phi around it:
//!   x = a t,  y = b rho(t) sc(cos phi),  z = c rho(t) sc(sin phi),  sc(s) = sign(s)|s|^(2/n),
//!   rho(t) = f(t) / max f,  f(t) = (1 - |t|^m)^(1/m) (1 + e t).
//! m = 2, e = 0, n = 2 is the ellipsoid. m > 2 blunts both ends (fuller body), e > 0 makes the
//! +x end blunt and the -x end tapered (egg shape), n > 2 flattens the flanks (rounded-box
//! cross-section). The bounding box is exactly L x B x W = 2a x 2b x 2c.

use super::{MeshShape, TriSurface};
use crate::error::{check_positive, check_range, Result};
use crate::Vec3;
use std::f64::consts::PI;

/// A body with profile exponent `m`, egg asymmetry `e` and cross-section exponent `n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileBody {
    /// Full length L along x (m).
    pub length: f64,
    /// Full width B along y (m).
    pub width: f64,
    /// Full thickness W along z (m).
    pub thickness: f64,
    /// End exponent m of the length profile (2 = elliptic ends, larger = blunter).
    pub end_exponent: f64,
    /// Egg asymmetry e in [0, 0.5): blunt end at +x, tapered end at -x.
    pub asymmetry: f64,
    /// Cross-section superellipse exponent n (2 = ellipse, larger = flatter flanks).
    pub flank_exponent: f64,
}

/// The peanut kernel's shape parameters (alias of [`ProfileBody`] with peanut defaults).
pub type PeanutParams = ProfileBody;

impl ProfileBody {
    /// The ellipsoid with full axes L x B x W.
    pub fn ellipsoid(l: f64, b: f64, w: f64) -> Self {
        ProfileBody {
            length: l,
            width: b,
            thickness: w,
            end_exponent: 2.0,
            asymmetry: 0.0,
            flank_exponent: 2.0,
        }
    }

    /// The peanut kernel of bounding box L x B x W: m = 2.4 (fuller than an ellipsoid, as a
    /// kernel is), e = 0.15 (rounded heel, tapered germ end), n = 2.3 (slightly flat flanks).
    pub fn peanut(l: f64, b: f64, w: f64) -> Self {
        ProfileBody {
            end_exponent: 2.4,
            asymmetry: 0.15,
            flank_exponent: 2.3,
            ..Self::ellipsoid(l, b, w)
        }
    }

    /// Check every parameter, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        check_positive("length", self.length)?;
        check_positive("width", self.width)?;
        check_positive("thickness", self.thickness)?;
        check_range("end_exponent", self.end_exponent, 1.5, 8.0, true, true)?;
        check_range("asymmetry", self.asymmetry, 0.0, 0.5, true, false)?;
        check_range("flank_exponent", self.flank_exponent, 1.5, 8.0, true, true)
    }

    /// Unnormalised length profile f(t).
    fn f(&self, t: f64) -> f64 {
        let m = self.end_exponent;
        (1.0 - t.abs().powf(m)).max(0.0).powf(1.0 / m) * (1.0 + self.asymmetry * t)
    }

    /// max of f over [-1, 1] (dense scan, then golden-section refinement).
    fn f_max(&self) -> f64 {
        let k = 4000;
        let i = (0..=k)
            .max_by(|&i, &j| {
                let ti = -1.0 + 2.0 * i as f64 / k as f64;
                let tj = -1.0 + 2.0 * j as f64 / k as f64;
                self.f(ti).total_cmp(&self.f(tj))
            })
            .unwrap_or(k / 2);
        let (mut lo, mut hi) = (
            -1.0 + 2.0 * (i.max(1) - 1) as f64 / k as f64,
            -1.0 + 2.0 * (i + 1).min(k) as f64 / k as f64,
        );
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..80 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if self.f(x1) < self.f(x2) {
                lo = x1;
            } else {
                hi = x2;
            }
        }
        self.f(0.5 * (lo + hi))
    }

    /// Closed tessellation: `nu` rings along the length (denser at the ends, t = -cos u) and
    /// `nv` vertices around; poles at the tips.
    pub fn tessellate(&self, nu: usize, nv: usize) -> TriSurface {
        let (a, b, c) = (self.length / 2.0, self.width / 2.0, self.thickness / 2.0);
        let fmax = self.f_max();
        let sc = |s: f64| s.signum() * s.abs().powf(2.0 / self.flank_exponent);
        let mut vertices = vec![Vec3::new(-a, 0.0, 0.0)];
        for i in 1..nu {
            let t = -(PI * i as f64 / nu as f64).cos();
            let rho = self.f(t) / fmax;
            for j in 0..nv {
                let phi = 2.0 * PI * j as f64 / nv as f64;
                vertices.push(Vec3::new(
                    a * t,
                    b * rho * sc(phi.cos()),
                    c * rho * sc(phi.sin()),
                ));
            }
        }
        vertices.push(Vec3::new(a, 0.0, 0.0));
        let ring = |i: usize, j: usize| (1 + (i - 1) * nv + j % nv) as u32;
        let top = (vertices.len() - 1) as u32;
        let mut triangles = Vec::new();
        for j in 0..nv {
            triangles.push([0, ring(1, j + 1), ring(1, j)]);
            triangles.push([top, ring(nu - 1, j), ring(nu - 1, j + 1)]);
        }
        for i in 1..nu - 1 {
            for j in 0..nv {
                let (p, q, r, s) = (
                    ring(i, j),
                    ring(i, j + 1),
                    ring(i + 1, j),
                    ring(i + 1, j + 1),
                );
                triangles.push([p, q, s]);
                triangles.push([p, s, r]);
            }
        }
        let mut surface = TriSurface {
            vertices,
            triangles,
        };
        if surface.volume() < 0.0 {
            surface.flip();
        }
        surface
    }

    /// Human-readable parameters.
    pub fn describe(&self) -> String {
        format!(
            "profile body {:.4}x{:.4}x{:.4} mm, end exponent m={}, asymmetry e={}, flank exponent n={}",
            self.length * 1e3,
            self.width * 1e3,
            self.thickness * 1e3,
            self.end_exponent,
            self.asymmetry,
            self.flank_exponent
        )
    }

    /// The solid as a [`MeshShape`] on a fine tessellation (200 x 128: chord sag below 1 um
    /// on a 17 mm seed).
    pub fn to_shape(&self) -> Result<MeshShape> {
        self.validate()?;
        MeshShape::new(self.tessellate(200, 128), self.describe())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;

    #[test]
    fn ellipsoid_tessellation_is_closed_with_right_integrals() {
        let s = ProfileBody::ellipsoid(2.0, 2.0, 2.0).tessellate(120, 96);
        s.check_closed_manifold().unwrap();
        assert!((s.volume() / (4.0 / 3.0 * PI) - 1.0).abs() < 2e-3);
        assert!((s.area() / (4.0 * PI) - 1.0).abs() < 2e-3);
        assert!((s.mean_curvature_integral() / (4.0 * PI) - 1.0).abs() < 2e-3);
    }

    #[test]
    fn peanut_fills_its_bounding_box() {
        let p = ProfileBody::peanut(0.01716, 0.00809, 0.00741)
            .to_shape()
            .unwrap();
        let e = p.bounding_box().extents() * 1e3;
        assert!(
            (e.x - 17.16).abs() < 1e-9 && (e.y - 8.09).abs() < 2e-3 && (e.z - 7.41).abs() < 2e-3
        );
        assert!(p.signed_distance(&Vec3::zeros()) < -0.003);
        assert!(p.signed_distance(&Vec3::new(0.0, 0.0, 0.005)) > 0.0);
    }
}
