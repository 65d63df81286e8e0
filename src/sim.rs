//! One time step: half kick and drift (integrator), walls to their prescribed poses, factories,
//! neighbour-list upkeep, the contact law over the flat pair lists, the second half kick, and
//! the blow-up checks.

use crate::contact::law::{contact_force, reduced, ContactInput};
use crate::error::{Error, Result};
use crate::integrate;
use crate::world::factory::Factory;
use crate::world::World;
use crate::Vec3;

/// What one step saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Touching sphere pairs (seed-seed).
    pub contacts: usize,
    /// Touching sphere-wall pairs.
    pub wall_contacts: usize,
    /// Largest overlap (m).
    pub max_overlap: f64,
    /// Largest normal force of a single contact (N).
    pub max_normal_force: f64,
}

/// Advance the world by one step, running `factories` first. Fails with the step, the body
/// and the cause when the state turns non-finite or an overlap exceeds the allowed fraction.
pub fn step(world: &mut World, factories: &mut [Factory]) -> Result<StepStats> {
    let dt = world.dt;
    first_half(world);
    world.time += dt;
    world.steps += 1;
    for w in 0..world.walls.len() {
        world.wall_pose[w] = world.walls[w].motion.pose(world.time);
    }
    for f in factories.iter_mut() {
        f.update(world)?;
    }
    if world.needs_rebuild() {
        world.rebuild_lists();
    }
    let stats = compute_forces(world)?;
    second_half(world);
    check_finite(world)?;
    Ok(stats)
}

/// Half kick with the previous forces, then drift.
fn first_half(world: &mut World) {
    half_kick(world);
    let dt = world.dt;
    let b = &mut world.bodies;
    for i in 0..b.pos.len() {
        if !b.alive[i] {
            continue;
        }
        integrate::drift(
            &mut b.pos[i],
            &mut b.q[i],
            &b.vel[i],
            &b.ang_mom[i],
            &b.inertia[i],
            dt,
        );
        b.rot[i] = b.q[i].to_rotation_matrix().into_inner();
        b.omega[i] = integrate::angular_velocity(&b.rot[i], &b.inertia[i], &b.ang_mom[i]);
    }
}

/// Second half kick with the new forces.
fn second_half(world: &mut World) {
    half_kick(world);
}

/// Half a step of velocity and angular-momentum update from the accumulated forces.
fn half_kick(world: &mut World) {
    let h = 0.5 * world.dt;
    let g = world.gravity;
    let b = &mut world.bodies;
    for i in 0..b.pos.len() {
        if !b.alive[i] {
            continue;
        }
        integrate::kick_with_rolling(
            &mut b.vel[i],
            &mut b.ang_mom[i],
            &b.force[i],
            &b.torque[i],
            &b.rolling[i],
            b.rolling_budget[i],
            1.0 / b.mass[i],
            &g,
            h,
        );
        b.omega[i] = integrate::angular_velocity(&b.rot[i], &b.inertia[i], &b.ang_mom[i]);
    }
}

/// Zero the accumulators and apply every listed contact.
pub fn compute_forces(world: &mut World) -> Result<StepStats> {
    let b = &mut world.bodies;
    b.force.iter_mut().for_each(|f| *f = Vec3::zeros());
    b.torque.iter_mut().for_each(|t| *t = Vec3::zeros());
    b.rolling.iter_mut().for_each(|t| *t = Vec3::zeros());
    b.rolling_budget.iter_mut().for_each(|t| *t = 0.0);
    world.wall_force.iter_mut().for_each(|f| *f = Vec3::zeros());
    world
        .wall_torque
        .iter_mut()
        .for_each(|t| *t = Vec3::zeros());
    let mut stats = StepStats::default();
    let mut worst: Option<(usize, f64, f64)> = None;
    seed_contacts(world, &mut stats, &mut worst);
    wall_contacts(world, &mut stats, &mut worst);
    if let Some((body, delta, r)) = worst {
        return Err(Error::Blowup {
            step: world.steps,
            body,
            cause: format!(
                "overlap {:.3e} m exceeds {} of the sphere radius {:.3e} m (time step too large or velocity too high)",
                delta, world.options.max_overlap_fraction, r
            ),
        });
    }
    Ok(stats)
}

/// Seed-seed sphere pairs.
fn seed_contacts(world: &mut World, stats: &mut StepStats, worst: &mut Option<(usize, f64, f64)>) {
    let dt = world.dt;
    let frac = world.options.max_overlap_fraction;
    let rolling = world.options.rolling;
    let b = &mut world.bodies;
    let (centers, radii) = (&world.sphere_centers, &world.sphere_radii);
    let (types, coeffs) = (&world.seed_types, &world.coeffs);
    for p in world.pairs.iter_mut() {
        let (a, bb) = (p.a as usize, p.b as usize);
        let (ra, rb) = (radii[p.sa as usize], radii[p.sb as usize]);
        let xa = b.pos[a] + b.rot[a] * centers[p.sa as usize];
        let xb = b.pos[bb] + b.rot[bb] * centers[p.sb as usize];
        let d = xa - xb;
        let dist2 = d.norm_squared();
        let rsum = ra + rb;
        if dist2 >= rsum * rsum {
            p.shear = Vec3::zeros();
            p.roll = Vec3::zeros();
            continue;
        }
        let dist = dist2.sqrt();
        let n = d / dist;
        let delta = rsum - dist;
        let c = xa - n * (ra - 0.5 * delta);
        let (arm_a, arm_b) = (c - b.pos[a], c - b.pos[bb]);
        let v_rel = (b.vel[a] + b.omega[a].cross(&arm_a)) - (b.vel[bb] + b.omega[bb].cross(&arm_b));
        let input = ContactInput {
            n,
            delta,
            r_eff: reduced(ra, rb),
            m_eff: reduced(b.mass[a], b.mass[bb]),
            v_rel,
            w_a: b.omega[a],
            w_b: b.omega[bb],
            arm_a,
            arm_b,
            inertia_a: types[b.seed_type[a] as usize].min_inertia,
            inertia_b: types[b.seed_type[bb] as usize].min_inertia,
            mass_a: b.mass[a],
            mass_b: b.mass[bb],
            dt,
        };
        let out = contact_force(
            &coeffs[p.coeff as usize],
            &rolling,
            &input,
            &mut p.shear,
            &mut p.roll,
        );
        b.force[a] += out.force;
        b.force[bb] -= out.force;
        b.torque[a] += out.torque_a;
        b.torque[bb] += out.torque_b;
        b.rolling[a] += out.rolling_a;
        b.rolling[bb] += out.rolling_b;
        b.rolling_budget[a] += out.rolling_limit_a;
        b.rolling_budget[bb] += out.rolling_limit_b;
        stats.contacts += 1;
        stats.max_overlap = stats.max_overlap.max(delta);
        stats.max_normal_force = stats.max_normal_force.max(out.normal_force);
        if delta > frac * ra.min(rb) && worst.is_none() {
            *worst = Some((a, delta, ra.min(rb)));
        }
    }
}

/// Sphere-wall pairs (the wall is body b: infinite mass and radius, its own velocity).
fn wall_contacts(world: &mut World, stats: &mut StepStats, worst: &mut Option<(usize, f64, f64)>) {
    let dt = world.dt;
    let t = world.time;
    let frac = world.options.max_overlap_fraction;
    let rolling = world.options.rolling;
    let b = &mut world.bodies;
    let (centers, radii) = (&world.sphere_centers, &world.sphere_radii);
    let (types, coeffs) = (&world.seed_types, &world.coeffs);
    for p in world.wall_pairs.iter_mut() {
        let i = p.body as usize;
        let r = radii[p.sphere as usize];
        let x = b.pos[i] + b.rot[i] * centers[p.sphere as usize];
        let wall = &world.walls[p.wall as usize];
        let pose = &world.wall_pose[p.wall as usize];
        let hit = match wall.hit(pose, &x, r, 0.0) {
            Some(h) if h.gap < 0.0 => h,
            _ => {
                p.shear = Vec3::zeros();
                p.roll = Vec3::zeros();
                continue;
            }
        };
        let delta = -hit.gap;
        let n = hit.normal;
        let c = x - n * (r - 0.5 * delta);
        let arm_a = c - b.pos[i];
        let v_rel = b.vel[i] + b.omega[i].cross(&arm_a) - wall.velocity_at(pose, &c, t);
        let input = ContactInput {
            n,
            delta,
            r_eff: r,
            m_eff: b.mass[i],
            v_rel,
            w_a: b.omega[i],
            w_b: wall.motion.angular_velocity(t),
            arm_a,
            arm_b: Vec3::zeros(),
            inertia_a: types[b.seed_type[i] as usize].min_inertia,
            inertia_b: f64::INFINITY,
            mass_a: b.mass[i],
            mass_b: f64::INFINITY,
            dt,
        };
        let out = contact_force(
            &coeffs[p.coeff as usize],
            &rolling,
            &input,
            &mut p.shear,
            &mut p.roll,
        );
        b.force[i] += out.force;
        b.torque[i] += out.torque_a;
        world.wall_force[p.wall as usize] -= out.force;
        world.wall_torque[p.wall as usize] -=
            (c - pose.pivot_now()).cross(&out.force) + out.torque_a - arm_a.cross(&out.force);
        b.rolling[i] += out.rolling_a;
        b.rolling_budget[i] += out.rolling_limit_a;
        stats.wall_contacts += 1;
        stats.max_overlap = stats.max_overlap.max(delta);
        stats.max_normal_force = stats.max_normal_force.max(out.normal_force);
        if delta > frac * r && worst.is_none() {
            *worst = Some((i, delta, r));
        }
    }
}

/// Stop with the step, the body and the cause when a body's state is not finite.
fn check_finite(world: &World) -> Result<()> {
    let b = &world.bodies;
    for i in world.alive_seeds() {
        let ok = b.pos[i]
            .iter()
            .chain(b.vel[i].iter())
            .chain(b.ang_mom[i].iter())
            .all(|x| x.is_finite());
        if !ok {
            return Err(Error::Blowup {
                step: world.steps,
                body: i,
                cause: "position, velocity or angular momentum is not finite".into(),
            });
        }
    }
    Ok(())
}
