//! The first half of the velocity-Verlet step: each moving body's half kick with the last
//! step's forces, then its drift (position and free rigid rotation over the step).

use crate::integrate;
use crate::world::World;

/// Half kick with the previous forces, then drift (x += v dt, and the free rigid rotation over
/// dt), in one pass over runs of `integrate::LANES` bodies (runs in parallel: each body is
/// independent). The angular velocity is formed once, after the drift.
pub(super) fn first_half(world: &mut World) {
    use integrate::LANES;
    use rayon::prelude::*;
    let (dt, g) = (world.dt, world.gravity);
    let b = &mut world.bodies;
    let (force, torque, rolling, budget) = (&b.force, &b.torque, &b.rolling, &b.rolling_budget);
    let (mass, inertia, alive, asleep) = (&b.mass, &b.inertia, &b.alive, &b.asleep);
    let placed = (b.pos.par_chunks_mut(LANES), b.q.par_chunks_mut(LANES));
    let moving = (b.vel.par_chunks_mut(LANES), b.ang_mom.par_chunks_mut(LANES));
    let derived = (b.rot.par_chunks_mut(LANES), b.omega.par_chunks_mut(LANES));
    (placed, moving, derived)
        .into_par_iter()
        .enumerate()
        .with_min_len(BODIES_PER_TASK / LANES)
        .for_each(|(run, ((pos, q), (vel, ang_mom), (rot, omega)))| {
            let first = run * LANES;
            let active = |j: usize| alive[first + j] && !asleep[first + j];
            for j in (0..pos.len()).filter(|j| active(*j)) {
                let i = first + j;
                let (v, l) = (&mut vel[j], &mut ang_mom[j]);
                let load = (&force[i], &torque[i], &rolling[i], budget[i]);
                integrate::kick_with_rolling(v, l, load, 1.0 / mass[i], &g, 0.5 * dt);
                pos[j] += vel[j] * dt;
            }
            let inertia = &inertia[first..first + pos.len()];
            integrate::free_rotation_lanes(q, ang_mom, inertia, dt, active);
            for j in (0..pos.len()).filter(|j| active(*j)) {
                rot[j] = q[j].to_rotation_matrix().into_inner();
                omega[j] = integrate::angular_velocity(&rot[j], &inertia[j], &ang_mom[j]);
            }
        });
}

/// Bodies one parallel task of the integrator updates.
pub(super) const BODIES_PER_TASK: usize = 64;
