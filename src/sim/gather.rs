//! Gather: the block totals summed into each body (in key order) and into the walls, with the
//! second half kick of the velocity-Verlet step.

use crate::integrate;
use crate::world::World;
use crate::Vec3;

use super::kick_drift::BODIES_PER_TASK;

/// Sum the block totals into the bodies (each body in key order, bodies in parallel) and the
/// walls; with `kick` = Some(h), give each moving body its half kick over h at once (forces
/// and velocities are then read while in cache, in one parallel pass).
pub(super) fn gather(world: &mut World, kick: Option<f64>) {
    use rayon::prelude::*;
    let g = world.gravity;
    let b = &mut world.bodies;
    let (seed_set, wall_set) = (&world.contacts.seed_blocks, &world.contacts.wall_blocks);
    let (pairs, wall_pairs) = (&seed_set.slots, &wall_set.slots);
    let (incidence, wall_incidence) = (&seed_set.incidence, &wall_set.incidence);
    let (mass, rot, inertia, alive, asleep) = (&b.mass, &b.rot, &b.inertia, &b.alive, &b.asleep);
    let loads = (
        &mut b.force,
        &mut b.torque,
        &mut b.rolling,
        &mut b.rolling_budget,
    );
    (loads, (&mut b.vel, &mut b.ang_mom, &mut b.omega))
        .into_par_iter()
        .enumerate()
        .with_min_len(BODIES_PER_TASK)
        .for_each(|(i, ((f, t, r, budget), (vel, ang_mom, omega)))| {
            (*f, *t, *r, *budget) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0.0);
            for &e in incidence.of_body(i) {
                let tot = &pairs[(e >> 1) as usize].total;
                if e & 1 == 0 {
                    *f += tot.force;
                    *t += tot.torque_a;
                    *r += tot.rolling_a;
                    *budget += tot.budget_a;
                } else {
                    *f -= tot.force;
                    *t += tot.torque_b;
                    *r += tot.rolling_b;
                    *budget += tot.budget_b;
                }
            }
            for &e in wall_incidence.of_body(i) {
                let tot = &wall_pairs[(e >> 1) as usize].total;
                *f += tot.force;
                *t += tot.torque_a;
                *r += tot.rolling_a;
                *budget += tot.budget_a;
            }
            let Some(h) = kick else { return };
            if !alive[i] || asleep[i] {
                return;
            }
            integrate::kick_with_rolling(vel, ang_mom, (f, t, r, *budget), 1.0 / mass[i], &g, h);
            *omega = integrate::angular_velocity(&rot[i], &inertia[i], ang_mom);
        });
    let walls = &mut world.walls;
    walls.force.iter_mut().for_each(|f| *f = Vec3::zeros());
    walls.torque.iter_mut().for_each(|t| *t = Vec3::zeros());
    // each wall sums its blocks in key order (seed by seed), as a list sorted by key would
    let set = &world.contacts.wall_blocks;
    for i in 0..set.incidence.bodies() {
        for &e in set.incidence.of_body(i) {
            let blk = &set.slots[(e >> 1) as usize];
            let w = blk.key.0 as usize;
            walls.force[w] -= blk.total.force;
            walls.torque[w] += blk.total.torque_b;
        }
    }
}
