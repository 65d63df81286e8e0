//! The triaxial ellipsoid x²/a² + y²/b² + z²/c² = 1, with an exact closest-point query.

use super::{Aabb, ProfileBody, Shape, SurfacePoint, TriSurface};
use crate::error::{check_positive, Result};
use crate::Vec3;

/// An ellipsoid centred at the origin with semi-axes `a`, `b`, `c` along x, y, z (m).
#[derive(Clone, Debug)]
pub struct Ellipsoid {
    /// Semi-axes along x, y, z (m).
    pub semi_axes: [f64; 3],
    mesh: TriSurface,
}

impl Ellipsoid {
    /// An ellipsoid with full axis lengths `l`, `b`, `w` (m) along x, y, z.
    pub fn from_dims(l: f64, b: f64, w: f64) -> Result<Self> {
        check_positive("length", l)?;
        check_positive("width", b)?;
        check_positive("thickness", w)?;
        let body = ProfileBody::ellipsoid(l, b, w);
        Ok(Ellipsoid {
            semi_axes: [l / 2.0, b / 2.0, w / 2.0],
            mesh: body.tessellate(160, 96),
        })
    }

    /// Principal moments of inertia of the solid ellipsoid of mass `m`: I_x = m(b²+c²)/5 etc.
    pub fn inertia(&self, m: f64) -> [f64; 3] {
        let [a, b, c] = self.semi_axes;
        [
            m * (b * b + c * c) / 5.0,
            m * (a * a + c * c) / 5.0,
            m * (a * a + b * b) / 5.0,
        ]
    }
}

impl Shape for Ellipsoid {
    fn describe(&self) -> String {
        let [a, b, c] = self.semi_axes;
        format!("ellipsoid {:.4}x{:.4}x{:.4} mm", 2e3 * a, 2e3 * b, 2e3 * c)
    }

    fn closest_point(&self, p: &Vec3) -> SurfacePoint {
        // Sort the axes decreasingly and fold the point into the first octant (Eberly 2013).
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| self.semi_axes[j].total_cmp(&self.semi_axes[i]));
        let e = order.map(|k| self.semi_axes[k]);
        let y = order.map(|k| p[k].abs());
        let x = closest_first_octant(e, y);
        let mut q = Vec3::zeros();
        for (slot, &k) in order.iter().enumerate() {
            q[k] = x[slot].copysign(p[k]);
        }
        let g: f64 = (0..3).map(|k| (p[k] / self.semi_axes[k]).powi(2)).sum();
        SurfacePoint {
            point: q,
            inside: g < 1.0,
        }
    }

    fn volume(&self) -> f64 {
        let [a, b, c] = self.semi_axes;
        4.0 / 3.0 * std::f64::consts::PI * a * b * c
    }

    fn bounding_box(&self) -> Aabb {
        let h = Vec3::from(self.semi_axes);
        Aabb { min: -h, max: h }
    }

    fn tessellation(&self) -> &TriSurface {
        &self.mesh
    }

    fn normal(&self, p: &Vec3) -> Vec3 {
        let q = self.closest_point(p).point;
        let [a, b, c] = self.semi_axes;
        Vec3::new(q.x / (a * a), q.y / (b * b), q.z / (c * c)).normalize()
    }
}

/// Closest point on the ellipsoid with semi-axes e0 >= e1 >= e2 to y in the first octant.
///
/// D. Eberly, "Distance from a point to an ellipse, an ellipsoid, or a hyperellipsoid",
/// Geometric Tools (2013), algorithm `DistancePointEllipsoid`.
fn closest_first_octant(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    let [e0, e1, e2] = e;
    let [y0, y1, y2] = y;
    if y2 > 0.0 {
        if y1 > 0.0 {
            if y0 > 0.0 {
                let z = [y0 / e0, y1 / e1, y2 / e2];
                let g = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] - 1.0;
                if g == 0.0 {
                    return y;
                }
                let r = [(e0 / e2).powi(2), (e1 / e2).powi(2), 1.0];
                let s = root3(r, z, g);
                [
                    r[0] * y0 / (s + r[0]),
                    r[1] * y1 / (s + r[1]),
                    y2 / (s + 1.0),
                ]
            } else {
                let [x1, x2] = closest_ellipse([e1, e2], [y1, y2]);
                [0.0, x1, x2]
            }
        } else if y0 > 0.0 {
            let [x0, x2] = closest_ellipse([e0, e2], [y0, y2]);
            [x0, 0.0, x2]
        } else {
            [0.0, 0.0, e2]
        }
    } else {
        let d0 = e0 * e0 - e2 * e2;
        let d1 = e1 * e1 - e2 * e2;
        let n0 = e0 * y0;
        let n1 = e1 * y1;
        if n0 < d0 && n1 < d1 {
            let (q0, q1) = (n0 / d0, n1 / d1);
            let discr = 1.0 - q0 * q0 - q1 * q1;
            if discr > 0.0 {
                return [e0 * q0, e1 * q1, e2 * discr.sqrt()];
            }
        }
        let [x0, x1] = closest_ellipse([e0, e1], [y0, y1]);
        [x0, x1, 0.0]
    }
}

/// Closest point on the ellipse with semi-axes e0 >= e1 to y in the first quadrant (Eberly 2013).
fn closest_ellipse(e: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    let [e0, e1] = e;
    let [y0, y1] = y;
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z = [y0 / e0, y1 / e1];
            let g = z[0] * z[0] + z[1] * z[1] - 1.0;
            if g == 0.0 {
                return y;
            }
            let r0 = (e0 / e1).powi(2);
            let s = root2(r0, z, g);
            [r0 * y0 / (s + r0), y1 / (s + 1.0)]
        } else {
            [0.0, e1]
        }
    } else {
        let n0 = e0 * y0;
        let d0 = e0 * e0 - e1 * e1;
        if n0 < d0 {
            let q0 = n0 / d0;
            [e0 * q0, e1 * (1.0 - q0 * q0).sqrt()]
        } else {
            [e0, 0.0]
        }
    }
}

/// Root s of sum_i (r_i z_i / (s + r_i))² = 1 by bisection (Eberly's `GetRoot`, 3 terms).
fn root3(r: [f64; 3], z: [f64; 3], g: f64) -> f64 {
    let n = [r[0] * z[0], r[1] * z[1], z[2]];
    let hi = if g < 0.0 {
        0.0
    } else {
        (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0
    };
    bisect(z[2] - 1.0, hi, |s| {
        (0..3).map(|k| (n[k] / (s + r[k])).powi(2)).sum::<f64>() - 1.0
    })
}

/// Root s of (r0 z0/(s+r0))² + (z1/(s+1))² = 1 by bisection (Eberly's `GetRoot`, 2 terms).
fn root2(r0: f64, z: [f64; 2], g: f64) -> f64 {
    let n0 = r0 * z[0];
    let hi = if g < 0.0 {
        0.0
    } else {
        (n0 * n0 + z[1] * z[1]).sqrt() - 1.0
    };
    bisect(z[1] - 1.0, hi, |s| {
        (n0 / (s + r0)).powi(2) + (z[1] / (s + 1.0)).powi(2) - 1.0
    })
}

/// Bisection of a decreasing function on [lo, hi] to full f64 precision.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let mut s = 0.5 * (lo + hi);
    for _ in 0..200 {
        s = 0.5 * (lo + hi);
        if s == lo || s == hi {
            break;
        }
        let g = f(s);
        if g > 0.0 {
            lo = s;
        } else if g < 0.0 {
            hi = s;
        } else {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_is_on_surface_and_normal_through_query() {
        let e = Ellipsoid::from_dims(0.017, 0.008, 0.007).unwrap();
        for p in [
            Vec3::new(0.001, 0.0005, -0.0002),
            Vec3::new(-0.02, 0.01, 0.003),
            Vec3::new(0.0, 0.0, 0.0001),
            Vec3::new(0.003, 0.0, 0.0),
        ] {
            let q = e.closest_point(&p).point;
            let [a, b, c] = e.semi_axes;
            let g = (q.x / a).powi(2) + (q.y / b).powi(2) + (q.z / c).powi(2);
            assert!((g - 1.0).abs() < 1e-9, "{g}");
            let n = e.normal(&q);
            let v = p - q;
            assert!(v.cross(&n).norm() < 1e-9 * (1.0 + v.norm() * 1e4), "{p:?}");
        }
        assert!(e.signed_distance(&Vec3::zeros()) < -0.0034);
        assert!((e.signed_distance(&Vec3::new(0.0, 0.0, 0.0045)) - 0.001).abs() < 1e-12);
    }
}
