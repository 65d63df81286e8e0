//! Explicit rigid-body integration: velocity Verlet for translation, and for rotation the
//! symplectic splitting of Dullweber, Leimkuhler & McLachlan (1997) with full principal inertia.
//!
//! Angular momentum is kept in the world frame (`L`), so a torque-free body conserves it to
//! round-off; the free rotation is split into exact rotations about the body axes
//! (x: h/2, y: h/2, z: h, y: h/2, x: h/2), which carries the gyroscopic term exactly and
//! keeps the kinetic energy error bounded (no drift).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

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
/// `load` is the body's (force, torque, rolling torque, rolling budget).
pub fn kick_with_rolling(
    vel: &mut Vec3,
    ang_mom: &mut Vec3,
    (force, torque, rolling, budget): (&Vec3, &Vec3, &Vec3, f64),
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

/// Exact rotation about body axis `k` by the angle h pi_k / I_k (one DLM sub-flow), given
/// `inv_inertia` = 1 / I; updates the body-frame momentum `pi` and the orientation `q`, written
/// out for a turn about a body axis.
fn axis_flow(q: &mut UnitQuaternion<f64>, pi: &mut Vec3, inv_inertia: &Vec3, k: usize, h: f64) {
    let angle = h * pi[k] * inv_inertia[k];
    if angle == 0.0 {
        return;
    }
    let (s, c) = half_sin_cos(angle);
    // the other two axes, with e_i x e_j = e_k
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    // body momentum rotates the other way: pi <- R_k(-angle) pi
    let (cos, sin) = (c * c - s * s, 2.0 * s * c);
    let (pi_i, pi_j) = (pi[i], pi[j]);
    pi[i] = cos * pi_i + sin * pi_j;
    pi[j] = cos * pi_j - sin * pi_i;
    // q <- q (cos(angle/2), sin(angle/2) e_k); coordinates (x, y, z, w)
    let v = q.as_ref().coords;
    let mut r = v;
    r[3] = c * v[3] - s * v[k];
    r[k] = c * v[k] + s * v[3];
    r[i] = c * v[i] + s * v[j];
    r[j] = c * v[j] - s * v[i];
    *q = UnitQuaternion::new_unchecked(Quaternion::from(r));
}

/// sin and cos of half `angle`: for the small turns of one step, by their Taylor series to
/// round-off (the first omitted terms, x^7/5040 and x^8/40320, are below 1e-22 of the result
/// for |x| < 1e-3), otherwise by the library. The coefficients are multiplied, not divided:
/// five divisions in a chain per sub-flow were most of the drift's time.
fn half_sin_cos(angle: f64) -> (f64, f64) {
    let x = 0.5 * angle;
    if x.abs() >= 1e-3 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let sin = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0)));
    let cos = 1.0 - x2 * 0.5 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0)));
    (sin, cos)
}

/// The DLM splitting of the free rigid body over `dt` (world momentum unchanged).
pub fn free_rotation(q: &mut UnitQuaternion<f64>, ang_mom: &Vec3, inertia: &Vec3, dt: f64) {
    let mut lane = [*q];
    free_rotations(&mut lane, &[*ang_mom], &[*inertia], dt);
    *q = lane[0];
}

/// `free_rotation` of `N` bodies at once, sub-flow by sub-flow: the five sub-flows of one body
/// are a chain of dependent operations, and interleaving the bodies' chains lets the processor
/// overlap them. Each body gets exactly the operations of `free_rotation`.
pub fn free_rotations<const N: usize>(
    q: &mut [UnitQuaternion<f64>; N],
    ang_mom: &[Vec3; N],
    inertia: &[Vec3; N],
    dt: f64,
) {
    let mut pi: [Vec3; N] = std::array::from_fn(|j| q[j].inverse_transform_vector(&ang_mom[j]));
    let inv: [Vec3; N] = std::array::from_fn(|j| inertia[j].map(|i| 1.0 / i));
    for (k, h) in [
        (0, 0.5 * dt),
        (1, 0.5 * dt),
        (2, dt),
        (1, 0.5 * dt),
        (0, 0.5 * dt),
    ] {
        for j in 0..N {
            axis_flow(&mut q[j], &mut pi[j], &inv[j], k, h);
        }
    }
    for qj in q.iter_mut() {
        qj.renormalize_fast();
    }
}

/// `free_rotation` of the bodies of `q` for which `active(j)` holds, `LANES` at a time when
/// there are as many (`free_rotations`), else one by one.
pub fn free_rotation_lanes(
    q: &mut [UnitQuaternion<f64>],
    ang_mom: &[Vec3],
    inertia: &[Vec3],
    dt: f64,
    active: impl Fn(usize) -> bool,
) {
    let lanes = (
        <&mut [_; LANES]>::try_from(&mut *q),
        <&[_; LANES]>::try_from(ang_mom),
        <&[_; LANES]>::try_from(inertia),
    );
    if let (Ok(q), Ok(l), Ok(i)) = lanes {
        let mut turned = *q;
        free_rotations(&mut turned, l, i, dt);
        for j in (0..LANES).filter(|j| active(*j)) {
            q[j] = turned[j];
        }
        return;
    }
    for j in (0..q.len()).filter(|j| active(*j)) {
        free_rotation(&mut q[j], &ang_mom[j], &inertia[j], dt);
    }
}

/// Bodies whose free rotations `free_rotation_lanes` interleaves.
pub const LANES: usize = 4;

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
    fn half_sin_cos_matches_the_library_to_round_off() {
        for angle in [0.0, 1e-9, -3e-5, 1.2e-3, -1.999e-3, 2.001e-3, 0.7, -2.5] {
            let (s, c) = half_sin_cos(angle);
            let (s0, c0) = (0.5 * angle).sin_cos();
            assert!(
                (s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs(),
                "sin {angle}"
            );
            assert!((c - c0).abs() <= 2.0 * f64::EPSILON, "cos {angle}");
        }
    }

    #[test]
    fn axis_flow_is_the_turn_about_the_body_axis() {
        let inertia = Vec3::new(1.0, 2.0, 3.5);
        for k in 0..3 {
            let mut q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.2);
            let mut pi = Vec3::new(0.4, -1.3, 0.8);
            let (q0, pi0) = (q, pi);
            axis_flow(&mut q, &mut pi, &inertia.map(|i| 1.0 / i), k, 0.37);
            let angle = 0.37 * pi0[k] / inertia[k];
            let r = UnitQuaternion::from_axis_angle(&Vec3::ith_axis(k), angle);
            assert!(
                (q.into_inner() - (q0 * r).into_inner()).norm() < 1e-14,
                "axis {k}"
            );
            assert!(
                (pi - r.inverse_transform_vector(&pi0)).norm() < 1e-14,
                "axis {k}"
            );
        }
    }

    #[test]
    fn interleaved_rotations_are_bitwise_the_single_ones_and_skip_inactive_bodies() {
        let q: Vec<_> = (0..5)
            .map(|k| UnitQuaternion::from_euler_angles(0.3 * k as f64, -0.7, 1.2 + 0.1 * k as f64))
            .collect();
        let l: Vec<_> = (0..5)
            .map(|k| Vec3::new(0.4 - 0.1 * k as f64, -1.3, 0.8 * k as f64))
            .collect();
        let inertia: Vec<_> = (0..5)
            .map(|k| Vec3::new(1.0, 2.0 + 0.5 * k as f64, 3.5))
            .collect();
        let one_by_one = |j: usize| {
            let mut qj = q[j];
            free_rotation(&mut qj, &l[j], &inertia[j], 1e-3);
            qj
        };
        // a full run of LANES, body 2 inactive; then a short run (one by one)
        let mut run = q[..LANES].to_vec();
        free_rotation_lanes(&mut run, &l[..LANES], &inertia[..LANES], 1e-3, |j| j != 2);
        for j in 0..LANES {
            let want = if j == 2 { q[j] } else { one_by_one(j) };
            assert_eq!(run[j], want, "lane {j}");
        }
        let mut tail = q[LANES..].to_vec();
        free_rotation_lanes(&mut tail, &l[LANES..], &inertia[LANES..], 1e-3, |_| true);
        assert_eq!(tail[0], one_by_one(LANES));
        assert_ne!(tail[0], q[LANES], "the body turned");
    }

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
