//! One time step: half kick and drift (integrator), walls to their prescribed poses, factories,
//! neighbour-list upkeep, the contact law over the flat pair lists, the second half kick, and
//! the blow-up checks.

use crate::contact::law::{contact_force, reduced, ContactInput, ContactOutput, RollingOptions};
use crate::contact::neighbours::{
    BlockTotal, History, HistoryCursor, PairBlock, SpherePair, WallPair,
};
use crate::error::{Error, Result};
use crate::integrate;
use crate::material::PairCoefficients;
use crate::world::factory::Factory;
use crate::world::walls::WallState;
use crate::world::World;
use crate::world::{Bodies, SeedType, Wall};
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
    world.update_lists();
    let stats = compute_forces(world)?;
    second_half(world);
    world.update_sleep();
    check_finite(world)?;
    Ok(stats)
}

/// Half kick with the previous forces, then drift.
fn first_half(world: &mut World) {
    half_kick(world);
    let dt = world.dt;
    let b = &mut world.bodies;
    for i in 0..b.pos.len() {
        if !b.alive[i] || b.asleep[i] {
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
        if !b.alive[i] || b.asleep[i] {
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

/// Apply every listed contact: blocks are evaluated in parallel (each summing its own pairs in
/// order), then each body gathers its blocks in block order, so the result does not depend on
/// the number of threads.
pub fn compute_forces(world: &mut World) -> Result<StepStats> {
    use rayon::prelude::*;
    let walls_now: Vec<WallState> = world
        .walls
        .iter()
        .zip(&world.wall_pose)
        .map(|(w, pose)| WallState::of(w, pose, world.time))
        .collect();
    let ctx = Ctx {
        bodies: &world.bodies,
        centers: &world.sphere_centers,
        radii: &world.sphere_radii,
        types: &world.seed_types,
        coeffs: &world.coeffs,
        walls: &world.walls,
        walls_now: &walls_now,
        rolling: world.options.rolling,
        dt: world.dt,
        frac: world.options.max_overlap_fraction,
    };
    world
        .pairs
        .par_chunks_mut(BLOCKS_PER_TASK)
        .for_each(|chunk| each_prefetched(chunk, |blk| blk.total = seed_block(&ctx, blk)));
    world
        .wall_pairs
        .par_chunks_mut(BLOCKS_PER_TASK)
        .for_each(|chunk| each_prefetched(chunk, |blk| blk.total = wall_block(&ctx, blk)));
    let stats = gather(world);
    let seed_worst = world.pairs.iter().find_map(|b| b.total.worst);
    let worst = seed_worst.or_else(|| world.wall_pairs.iter().find_map(|b| b.total.worst));
    if let Some((body, delta, r)) = worst {
        return Err(Error::Blowup {
            step: world.steps,
            body: body as usize,
            cause: format!(
                "overlap {:.3e} m exceeds {} of the sphere radius {:.3e} m (time step too large or velocity too high)",
                delta, world.options.max_overlap_fraction, r
            ),
        });
    }
    Ok(stats)
}

/// Blocks one parallel task evaluates in order.
const BLOCKS_PER_TASK: usize = 16;

/// How many blocks ahead the contact loop asks the cache for a block's records.
const PREFETCH_AHEAD: usize = 2;

/// Run `f` on every block of `chunk` in order, asking the cache for the records of the block
/// `PREFETCH_AHEAD` further on first: each block's pairs and history are separate heap
/// allocations, and waiting for them was the loop's largest stall.
fn each_prefetched<T>(chunk: &mut [PairBlock<T>], mut f: impl FnMut(&mut PairBlock<T>)) {
    for k in 0..chunk.len() {
        if let Some(next) = chunk.get(k + PREFETCH_AHEAD) {
            prefetch(next.pairs.as_ptr());
            prefetch(next.history.as_ptr());
        }
        f(&mut chunk[k]);
    }
}

/// A hint to bring the cache line at `p` into the cache (no effect off x86-64).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint; it never faults, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Read-only state the contact loops need.
struct Ctx<'a> {
    bodies: &'a Bodies,
    centers: &'a [Vec3],
    radii: &'a [f64],
    types: &'a [SeedType],
    coeffs: &'a [PairCoefficients],
    walls: &'a [Wall],
    walls_now: &'a [WallState],
    rolling: RollingOptions,
    dt: f64,
    frac: f64,
}

/// Add one contact's output to a block total.
fn add(t: &mut BlockTotal, out: &ContactOutput, delta: f64) {
    t.force += out.force;
    t.torque_a += out.torque_a;
    t.torque_b += out.torque_b;
    t.rolling_a += out.rolling_a;
    t.rolling_b += out.rolling_b;
    t.budget_a += out.rolling_limit_a;
    t.budget_b += out.rolling_limit_b;
    t.contacts += 1;
    t.max_overlap = t.max_overlap.max(delta);
    t.max_normal_force = t.max_normal_force.max(out.normal_force);
}

/// The sphere pairs of one body pair (a < b), summed. Each listed pair is tested in a's frame
/// (one rotation of b's sphere centre); only touching pairs go on to the contact law.
fn seed_block(c: &Ctx, blk: &mut PairBlock<SpherePair>) -> BlockTotal {
    let b = c.bodies;
    let (a, bb) = (blk.key.0 as usize, blk.key.1 as usize);
    if b.asleep[a] && b.asleep[bb] {
        return blk.total; // at rest together: the last force holds (`SleepOptions`)
    }
    let mut t = BlockTotal::default();
    let (rel, shift) = b.relative_pose(a, bb);
    let coeffs = &c.coeffs[blk.coeff as usize];
    let m_eff = reduced(b.mass[a], b.mass[bb]);
    let (inertia_a, inertia_b) = (
        c.types[b.seed_type[a] as usize].min_inertia,
        c.types[b.seed_type[bb] as usize].min_inertia,
    );
    let mut hist = HistoryCursor::new(&blk.history, &mut blk.next_history);
    for (k, p) in blk.pairs.iter().enumerate() {
        let (ra, rb) = (c.radii[p.sa as usize], c.radii[p.sb as usize]);
        let (ca, cb) = (c.centers[p.sa as usize], c.centers[p.sb as usize]);
        let d_local = ca - (rel * cb + shift);
        let dist2 = d_local.norm_squared();
        let rsum = ra + rb;
        if dist2 >= rsum * rsum {
            continue;
        }
        let dist = dist2.sqrt();
        let n = b.rot[a] * (d_local / dist);
        let delta = rsum - dist;
        let xa = b.pos[a] + b.rot[a] * ca;
        let cp = xa - n * (ra - 0.5 * delta);
        let (arm_a, arm_b) = (cp - b.pos[a], cp - b.pos[bb]);
        let v_rel = (b.vel[a] + b.omega[a].cross(&arm_a)) - (b.vel[bb] + b.omega[bb].cross(&arm_b));
        let input = ContactInput {
            n,
            delta,
            r_eff: reduced(ra, rb),
            m_eff,
            v_rel,
            w_a: b.omega[a],
            w_b: b.omega[bb],
            arm_a,
            arm_b,
            inertia_a,
            inertia_b,
            mass_a: b.mass[a],
            mass_b: b.mass[bb],
            dt: c.dt,
        };
        let mut h = hist.take(k as u32);
        let out = contact_force(coeffs, &c.rolling, &input, &mut h.shear, &mut h.roll);
        hist.keep(k as u32, h);
        add(&mut t, &out, delta);
        if delta > c.frac * ra.min(rb) && t.worst.is_none() {
            t.worst = Some((blk.key.0, delta, ra.min(rb)));
        }
    }
    std::mem::swap(&mut blk.history, &mut blk.next_history);
    t
}

/// The sphere-wall pairs of one (wall, body), summed; `torque_b` is the torque on the wall
/// about its current pivot.
fn wall_block(c: &Ctx, blk: &mut PairBlock<WallPair>) -> BlockTotal {
    let b = c.bodies;
    let (w, i) = (blk.key.0 as usize, blk.key.1 as usize);
    let wall = &c.walls[w];
    let now = &c.walls_now[w];
    if b.asleep[i] && now.is_still() {
        return blk.total; // a seed at rest on a still wall: the last force holds
    }
    let mut t = BlockTotal::default();
    let coeffs = &c.coeffs[blk.coeff as usize];
    let inertia_a = c.types[b.seed_type[i] as usize].min_inertia;
    let mut hist = HistoryCursor::new(&blk.history, &mut blk.next_history);
    for (k, p) in blk.pairs.iter().enumerate() {
        let r = c.radii[p.sphere as usize];
        let x = b.pos[i] + b.rot[i] * c.centers[p.sphere as usize];
        let hit = match wall.hit_at(now, &x, r, 0.0) {
            Some(h) if h.gap < 0.0 => h,
            _ => continue,
        };
        let delta = -hit.gap;
        let n = hit.normal;
        let cp = x - n * (r - 0.5 * delta);
        let arm_a = cp - b.pos[i];
        let v_rel = b.vel[i] + b.omega[i].cross(&arm_a) - now.velocity_at(&cp);
        let input = ContactInput {
            n,
            delta,
            r_eff: r,
            m_eff: b.mass[i],
            v_rel,
            w_a: b.omega[i],
            w_b: now.angular_velocity,
            arm_a,
            arm_b: Vec3::zeros(),
            inertia_a,
            inertia_b: f64::INFINITY,
            mass_a: b.mass[i],
            mass_b: f64::INFINITY,
            dt: c.dt,
        };
        let mut h: History = hist.take(k as u32);
        let mut out = contact_force(coeffs, &c.rolling, &input, &mut h.shear, &mut h.roll);
        hist.keep(k as u32, h);
        // the wall's share: reaction force at the contact point, and the opposite of the
        // torque the law applies about a's centre beyond the force's lever
        out.torque_b = -((cp - now.pose.pivot_now()).cross(&out.force) + out.torque_a
            - arm_a.cross(&out.force));
        add(&mut t, &out, delta);
        if delta > c.frac * r && t.worst.is_none() {
            t.worst = Some((blk.key.1, delta, r));
        }
    }
    std::mem::swap(&mut blk.history, &mut blk.next_history);
    t
}

/// Sum the block totals into the bodies (each body in block order) and the walls.
fn gather(world: &mut World) -> StepStats {
    let b = &mut world.bodies;
    let mut stats = StepStats::default();
    for i in 0..b.pos.len() {
        let (mut f, mut t, mut r, mut budget) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0.0);
        for &e in world.incidence.of_body(i) {
            let tot = &world.pairs[(e >> 1) as usize].total;
            if e & 1 == 0 {
                f += tot.force;
                t += tot.torque_a;
                r += tot.rolling_a;
                budget += tot.budget_a;
            } else {
                f -= tot.force;
                t += tot.torque_b;
                r += tot.rolling_b;
                budget += tot.budget_b;
            }
        }
        for &e in world.wall_incidence.of_body(i) {
            let tot = &world.wall_pairs[(e >> 1) as usize].total;
            f += tot.force;
            t += tot.torque_a;
            r += tot.rolling_a;
            budget += tot.budget_a;
        }
        b.force[i] = f;
        b.torque[i] = t;
        b.rolling[i] = r;
        b.rolling_budget[i] = budget;
    }
    world.wall_force.iter_mut().for_each(|f| *f = Vec3::zeros());
    world
        .wall_torque
        .iter_mut()
        .for_each(|t| *t = Vec3::zeros());
    for blk in &world.wall_pairs {
        let w = blk.key.0 as usize;
        world.wall_force[w] -= blk.total.force;
        world.wall_torque[w] += blk.total.torque_b;
        stats.wall_contacts += blk.total.contacts as usize;
        stats.max_overlap = stats.max_overlap.max(blk.total.max_overlap);
        stats.max_normal_force = stats.max_normal_force.max(blk.total.max_normal_force);
    }
    for blk in &world.pairs {
        stats.contacts += blk.total.contacts as usize;
        stats.max_overlap = stats.max_overlap.max(blk.total.max_overlap);
        stats.max_normal_force = stats.max_normal_force.max(blk.total.max_normal_force);
    }
    stats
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
