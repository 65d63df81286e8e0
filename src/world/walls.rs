//! Walls and machine parts: a plane or finite plate, the inside of a hollow cylinder (with its
//! bottom rim), and triangle meshes (Rapier/parry `TriMesh`), each static or in prescribed motion.

use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::TriMesh;
use serde::{Deserialize, Serialize};

use super::motion::{Motion, WallPose};
use crate::error::{check_positive, Error, Result};
use crate::Vec3;

/// Geometry of a wall in its time-0 frame.
#[derive(Clone, Debug)]
pub enum WallShape {
    /// An infinite plane (`half_extents` None) or a rectangular plate centred on `point`.
    Plane {
        /// A point of the plane (the plate centre).
        point: Vec3,
        /// Unit normal (the side seeds are on).
        normal: Vec3,
        /// Half sizes along the plate's in-plane axes (u, v), if finite.
        half_extents: Option<[f64; 2]>,
    },
    /// The inside of a hollow cylinder (zero-thickness tube) with its bottom rim edge.
    CylinderInner {
        /// Centre of the bottom rim.
        base: Vec3,
        /// Unit axis (up).
        axis: Vec3,
        /// Inner radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
    /// A triangle mesh (one contact per sphere per mesh: the closest point).
    Mesh(Box<TriMesh>),
}

/// Serializable description of a wall, as configs write it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSpec {
    /// A plate (or infinite plane when `half_extents` is absent).
    Plane {
        /// Plate centre (m).
        point: [f64; 3],
        /// Normal.
        normal: [f64; 3],
        /// Half sizes (m).
        half_extents: Option<[f64; 2]>,
    },
    /// Hollow cylinder inner wall.
    Cylinder {
        /// Centre of the bottom rim (m).
        base: [f64; 3],
        /// Axis.
        axis: [f64; 3],
        /// Inner radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
    /// A triangle mesh from an STL file, scaled (e.g. 0.001 for millimetres).
    Stl {
        /// Path to the STL file.
        path: String,
        /// Scale from file units to metres.
        scale: f64,
        /// Translation after scaling (m).
        offset: [f64; 3],
    },
}

/// A wall: shape, material index and motion.
#[derive(Clone, Debug)]
pub struct Wall {
    /// Name (for output).
    pub name: String,
    /// Geometry at time 0.
    pub shape: WallShape,
    /// Material index in the world's material table.
    pub material: usize,
    /// Prescribed motion.
    pub motion: Motion,
}

/// A wall's pose and motion in one step, evaluated once per step rather than per contact.
#[derive(Clone, Copy, Debug)]
pub struct WallState {
    /// Whether the wall never moves (its pose is the identity).
    pub fixed: bool,
    /// The pose.
    pub pose: WallPose,
    /// Translation velocity (m/s).
    pub velocity: Vec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: Vec3,
}

impl WallState {
    /// The state of `wall` at `pose`, time `t`.
    pub fn of(wall: &Wall, pose: &WallPose, t: f64) -> Self {
        WallState {
            fixed: wall.motion.is_fixed(),
            pose: *pose,
            velocity: wall.motion.velocity(t),
            angular_velocity: wall.motion.angular_velocity(t),
        }
    }

    /// Whether the wall is not moving in this step.
    pub fn is_still(&self) -> bool {
        self.velocity == Vec3::zeros() && self.angular_velocity == Vec3::zeros()
    }

    /// Velocity of the wall's material point at world position `p`.
    pub fn velocity_at(&self, p: &Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(&(p - self.pose.pivot_now()))
    }
}

/// The nearest wall point to a sphere.
#[derive(Clone, Copy, Debug)]
pub struct WallHit {
    /// Unit normal from the wall to the sphere centre (world).
    pub normal: Vec3,
    /// Surface gap (m): distance centre-to-wall minus radius; negative is overlap.
    pub gap: f64,
    /// Contact point on the wall (world).
    pub point: Vec3,
}

/// An orthonormal basis (u, v) of the plane normal to `n`.
pub fn plane_basis(n: &Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let u = n.cross(&a).normalize();
    (u, n.cross(&u))
}

fn unit(v: [f64; 3], field: &str) -> Result<Vec3> {
    let v = Vec3::from(v);
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(Error::invalid(format!(
            "`{field}` must be a non-zero finite vector"
        )));
    }
    Ok(v / n)
}

impl WallShape {
    /// Build the geometry of a spec; errors name the field under `path`.
    pub fn from_spec(spec: &WallSpec, path: &str) -> Result<Self> {
        Ok(match spec {
            WallSpec::Plane {
                point,
                normal,
                half_extents,
            } => {
                if let Some(h) = half_extents {
                    check_positive(&format!("{path}.half_extents[0]"), h[0])?;
                    check_positive(&format!("{path}.half_extents[1]"), h[1])?;
                }
                WallShape::Plane {
                    point: Vec3::from(*point),
                    normal: unit(*normal, &format!("{path}.normal"))?,
                    half_extents: *half_extents,
                }
            }
            WallSpec::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                check_positive(&format!("{path}.radius"), *radius)?;
                check_positive(&format!("{path}.height"), *height)?;
                WallShape::CylinderInner {
                    base: Vec3::from(*base),
                    axis: unit(*axis, &format!("{path}.axis"))?,
                    radius: *radius,
                    height: *height,
                }
            }
            WallSpec::Stl {
                path: file,
                scale,
                offset,
            } => {
                check_positive(&format!("{path}.scale"), *scale)?;
                let mesh = crate::world::stl::read_trimesh(file, *scale, Vec3::from(*offset))?;
                WallShape::Mesh(Box::new(mesh))
            }
        })
    }

    /// Nearest wall point to a sphere (centre `x0`, radius `r`), both in the time-0 frame, when
    /// the gap is below `reach`.
    pub fn hit_initial(&self, x0: &Vec3, r: f64, reach: f64) -> Option<WallHit> {
        match self {
            WallShape::Plane {
                point,
                normal,
                half_extents,
            } => {
                let h = (x0 - point).dot(normal);
                let gap = h - r;
                if gap >= reach || h < -r {
                    return None;
                }
                if let Some(he) = half_extents {
                    let (u, v) = plane_basis(normal);
                    let d = x0 - point;
                    if d.dot(&u).abs() > he[0] || d.dot(&v).abs() > he[1] {
                        return None;
                    }
                }
                Some(WallHit {
                    normal: *normal,
                    gap,
                    point: x0 - normal * h,
                })
            }
            WallShape::CylinderInner {
                base,
                axis,
                radius,
                height,
            } => {
                let d = x0 - base;
                let s = d.dot(axis);
                let radial = d - axis * s;
                let rho = radial.norm();
                if rho < 1e-15 || s > *height + r {
                    return None;
                }
                let out = radial / rho;
                if s >= 0.0 {
                    // inner surface: the wall pushes inwards
                    let gap = radius - rho - r;
                    (gap < reach).then(|| WallHit {
                        normal: -out,
                        gap,
                        point: base + axis * s + out * *radius,
                    })
                } else {
                    // below the tube: contact with the bottom rim circle
                    let rim = base + out * *radius;
                    let dv = x0 - rim;
                    let dist = dv.norm();
                    let gap = dist - r;
                    (gap < reach && dist > 1e-15).then(|| WallHit {
                        normal: dv / dist,
                        gap,
                        point: rim,
                    })
                }
            }
            WallShape::Mesh(mesh) => {
                let p = PVec::new(x0.x, x0.y, x0.z);
                let proj = mesh.project_local_point(p, false);
                let q = Vec3::new(proj.point.x, proj.point.y, proj.point.z);
                let dv = x0 - q;
                let dist = dv.norm();
                let gap = dist - r;
                (gap < reach && dist > 1e-15).then(|| WallHit {
                    normal: dv / dist,
                    gap,
                    point: q,
                })
            }
        }
    }

    /// Largest distance of the wall's geometry from `pivot` (m), bounding how far its points
    /// move under a rotation.
    pub fn extent_about(&self, pivot: &Vec3) -> f64 {
        match self {
            WallShape::Plane {
                point,
                half_extents,
                ..
            } => {
                (point - pivot).norm()
                    + half_extents.map_or(1e3, |h| (h[0] * h[0] + h[1] * h[1]).sqrt())
            }
            WallShape::CylinderInner {
                base,
                radius,
                height,
                ..
            } => (base - pivot).norm() + radius + height,
            WallShape::Mesh(m) => {
                let a = m.local_aabb();
                let lo = Vec3::new(a.mins.x, a.mins.y, a.mins.z);
                let hi = Vec3::new(a.maxs.x, a.maxs.y, a.maxs.z);
                (0.5 * (lo + hi) - pivot).norm() + 0.5 * (hi - lo).norm()
            }
        }
    }
}

impl Wall {
    /// Nearest point of the wall at `pose` to a world sphere, when the gap is below `reach`.
    pub fn hit(&self, pose: &WallPose, x: &Vec3, r: f64, reach: f64) -> Option<WallHit> {
        self.hit_at(&WallState::of(self, pose, 0.0), x, r, reach)
    }

    /// `hit` with the wall's state for this step already evaluated (the contact loop's form).
    pub fn hit_at(&self, state: &WallState, x: &Vec3, r: f64, reach: f64) -> Option<WallHit> {
        if state.fixed {
            return self.shape.hit_initial(x, r, reach);
        }
        let pose = &state.pose;
        let x0 = pose.to_initial(x);
        self.shape.hit_initial(&x0, r, reach).map(|h| WallHit {
            normal: pose.rotate(&h.normal),
            gap: h.gap,
            point: pose.to_world(&h.point),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_inner_gap_and_rim() {
        let c = WallShape::CylinderInner {
            base: Vec3::zeros(),
            axis: Vec3::z(),
            radius: 0.04,
            height: 0.15,
        };
        let h = c
            .hit_initial(&Vec3::new(0.035, 0.0, 0.05), 0.004, 0.01)
            .unwrap();
        assert!((h.gap - 0.001).abs() < 1e-15 && (h.normal + Vec3::x()).norm() < 1e-15);
        // below the bottom rim: distance to the rim circle
        let h = c
            .hit_initial(&Vec3::new(0.04, 0.0, -0.003), 0.004, 0.01)
            .unwrap();
        assert!((h.gap + 0.001).abs() < 1e-15 && (h.normal + Vec3::z()).norm() < 1e-12);
    }

    #[test]
    fn plate_has_edges() {
        let p = WallShape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::z(),
            half_extents: Some([0.1, 0.1]),
        };
        assert!(p
            .hit_initial(&Vec3::new(0.05, 0.0, 0.001), 0.002, 0.001)
            .is_some());
        assert!(p
            .hit_initial(&Vec3::new(0.15, 0.0, 0.001), 0.002, 0.001)
            .is_none());
    }
}
