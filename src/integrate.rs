//! Explicit rigid-body integration: velocity Verlet for translation, and for rotation the
//! symplectic splitting of Dullweber, Leimkuhler & McLachlan (1997) with full principal inertia.
//!
//! Angular momentum is kept in the world frame (`L`), so a torque-free body conserves it to
//! round-off; the free rotation is split into exact rotations about the body axes
//! (x: h/2, y: h/2, z: h, y: h/2, x: h/2), which carries the gyroscopic term exactly and
//! keeps the kinetic energy error bounded (no drift).

use nalgebra::{Matrix3, Unit, UnitQuaternion};

use crate::Vec3;

/// Half kick: v += (F/m + g) h, L += T h (world frame).
pub fn kick(
    vel: &mut Vec3,
    ang_mom: &mut Vec3,
    force: &Vec3,
    torque: &Vec3,
    inv_mass: f64,
    gravity: &Vec3,
    h: f64,
) {
    *vel += (force * inv_mass + gravity) * h;
    *ang_mom += torque * h;
}

/// Half kick with constant-directional rolling resistance regularised per body: if the angular
/// momentum after the other torques is no more than the rolling budget (the sum of
/// mu_r R_r |F_n| over the body's contacts) can remove in this half step, the spin is stopped
/// (L = 0: the torque never reverses a rotation, and holds a body at rest like static
/// friction); otherwise the Eq 10 torques act in full. Without the hold, Eq 10 has no torque at
/// w = 0 and a body at rest on two contacts creeps at w ~ T dt / I.
#[allow(clippy::too_many_arguments)]
pub fn kick_with_rolling(
    vel: &mut Vec3,
    ang_mom: &mut Vec3,
    force: &Vec3,
    torque: &Vec3,
    rolling: &Vec3,
    budget: f64,
    inv_mass: f64,
    gravity: &Vec3,
    h: f64,
) {
    *vel += (force * inv_mass + gravity) * h;
    let l1 = *ang_mom + torque * h;
    if budget > 0.0 && l1.norm() <= budget * h {
        *ang_mom = Vec3::zeros();
    } else {
        *ang_mom = l1 + rolling * h;
    }
}

/// Drift: x += v dt, and the free rigid rotation over dt from world angular momentum `ang_mom`.
pub fn drift(
    pos: &mut Vec3,
    q: &mut UnitQuaternion<f64>,
    vel: &Vec3,
    ang_mom: &Vec3,
    inertia: &Vec3,
    dt: f64,
) {
    *pos += vel * dt;
    free_rotation(q, ang_mom, inertia, dt);
}

/// Exact rotation about body axis `k` by the angle h pi_k / I_k (one DLM sub-flow); updates the
/// body-frame momentum `pi` and the orientation `q`.
fn axis_flow(q: &mut UnitQuaternion<f64>, pi: &mut Vec3, inertia: &Vec3, k: usize, h: f64) {
    let angle = h * pi[k] / inertia[k];
    if angle == 0.0 {
        return;
    }
    let mut axis = Vec3::zeros();
    axis[k] = 1.0;
    let r = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), angle);
    // body momentum rotates the other way: pi <- R(-angle) pi
    *pi = r.inverse_transform_vector(pi);
    *q *= r;
}

/// The DLM splitting of the free rigid body over `dt` (world momentum unchanged).
pub fn free_rotation(q: &mut UnitQuaternion<f64>, ang_mom: &Vec3, inertia: &Vec3, dt: f64) {
    let mut pi = q.inverse_transform_vector(ang_mom);
    axis_flow(q, &mut pi, inertia, 0, 0.5 * dt);
    axis_flow(q, &mut pi, inertia, 1, 0.5 * dt);
    axis_flow(q, &mut pi, inertia, 2, dt);
    axis_flow(q, &mut pi, inertia, 1, 0.5 * dt);
    axis_flow(q, &mut pi, inertia, 0, 0.5 * dt);
    q.renormalize_fast();
}

/// World angular velocity w = R I^-1 R^T L.
pub fn angular_velocity(rot: &Matrix3<f64>, inertia: &Vec3, ang_mom: &Vec3) -> Vec3 {
    let pi = rot.transpose() * ang_mom;
    rot * Vec3::new(pi.x / inertia.x, pi.y / inertia.y, pi.z / inertia.z)
}

/// Moment of inertia about the world direction `dir` (unit): d^T R I R^T d.
pub fn inertia_about(rot: &Matrix3<f64>, inertia: &Vec3, dir: &Vec3) -> f64 {
    let d = rot.transpose() * dir;
    inertia.x * d.x * d.x + inertia.y * d.y * d.y + inertia.z * d.z * d.z
}

/// Rotational kinetic energy 1/2 L . w.
pub fn rotational_energy(rot: &Matrix3<f64>, inertia: &Vec3, ang_mom: &Vec3) -> f64 {
    0.5 * ang_mom.dot(&angular_velocity(rot, inertia, ang_mom))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_asymmetric_body_conserves_momentum_and_energy() {
        let inertia = Vec3::new(1.0, 2.0, 3.5);
        let mut q = UnitQuaternion::identity();
        let l = Vec3::new(0.3, 2.0, 0.1); // near the unstable middle axis: tumbling
        let e0 = rotational_energy(&q.to_rotation_matrix().into_inner(), &inertia, &l);
        for _ in 0..100_000 {
            free_rotation(&mut q, &l, &inertia, 1e-3);
        }
        let e1 = rotational_energy(&q.to_rotation_matrix().into_inner(), &inertia, &l);
        assert!(
            ((e1 - e0) / e0).abs() < 1e-6,
            "energy drift {}",
            (e1 - e0) / e0
        );
    }
}
