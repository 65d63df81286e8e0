//! One time step: half kick and drift (integrator), walls to their prescribed poses, factories,
//! neighbour-list upkeep, the contact law over the flat pair lists, the second half kick, and
//! the blow-up checks.

use crate::contact::law::{contact_force, reduced, ContactInput, ContactOutput, RollingOptions};
use crate::contact::neighbours::{
    sphere_gap, BlockTotal, BuiltPose, Listed, PairBlock, SpherePair, WallPair,
};
use crate::error::{Error, Result};
use crate::integrate;
use crate::material::PairCoefficients;
use crate::world::factory::Factory;
use crate::world::walls::WallState;
use crate::world::World;
use crate::world::{Bodies, SeedType, Wall};
use crate::Vec3;
use nalgebra::Matrix3;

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

/// Make the calling thread worker 0 of rayon's global pool (call first thing in `main`): a run
/// on it then starts its parallel loops in place, instead of handing each one to a pool thread
/// and sleeping until it is done, several times a step. Does nothing when the pool exists.
pub fn run_parallel_loops_here() {
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
}

/// One rayon pool of all the cores, for runs started from threads outside rayon's global pool:
/// a run inside `install` starts its parallel loops on a pool thread, while one started from
/// a plain thread hands each loop to the global pool and sleeps until it is done, several times
/// a step (3x the wall time of a 368-sphere repose run, and a hang on one thread).
pub fn shared_pool() -> Result<rayon::ThreadPool> {
    // rayon's default size: `RAYON_NUM_THREADS`, else every core
    rayon::ThreadPoolBuilder::new()
        .build()
        .map_err(|e| Error::invalid(format!("thread pool: {e}")))
}

/// `run(k)` for k in 0..count, `at_a_time` of them at once, each inside one shared pool (see
/// [`shared_pool`]), so that runs still going when the others are done get the idle cores.
/// The results come back in the order of k.
pub fn runs_at_a_time<T: Send>(
    count: usize,
    at_a_time: usize,
    run: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let pull = || {
        let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        (k < count).then_some(k)
    };
    let mut done = pull_runs(at_a_time.clamp(1, count.max(1)), pull, |k| (k, run(k)))?;
    done.sort_by_key(|r| r.0);
    Ok(done.into_iter().map(|r| r.1).collect())
}

/// `run(job)` for every job `next()` hands out until it says `None`, `workers` workers pulling
/// at once, each run inside one shared pool (see [`shared_pool`]). `next` is called on the
/// worker's own thread, outside the pool, so it may wait (for work another process holds)
/// without taking a core from the runs. The results come back in completion order.
pub fn pull_runs<J: Send, T: Send>(
    workers: usize,
    next: impl Fn() -> Option<J> + Sync,
    run: impl Fn(J) -> T + Sync,
) -> Result<Vec<T>> {
    let pool = shared_pool()?;
    let done = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| {
                while let Some(job) = next() {
                    let r = pool.install(|| run(job));
                    done.lock().unwrap_or_else(|e| e.into_inner()).push(r);
                }
            });
        }
    });
    Ok(done.into_inner().unwrap_or_else(|e| e.into_inner()))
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
    // the contact forces, and the second half kick with them
    let stats = forces(world, Some(0.5 * dt))?;
    world.update_sleep();
    check_finite(world)?;
    Ok(stats)
}

/// Half kick with the previous forces, then drift (x += v dt, and the free rigid rotation over
/// dt), in one pass over runs of `integrate::LANES` bodies (runs in parallel: each body is
/// independent). The angular velocity is formed once, after the drift.
fn first_half(world: &mut World) {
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
const BODIES_PER_TASK: usize = 64;

/// Apply every listed contact: blocks are evaluated in parallel (each summing its own pairs in
/// order), then each body gathers its blocks in block order, so the result does not depend on
/// the number of threads.
pub fn compute_forces(world: &mut World) -> Result<StepStats> {
    forces(world, None)
}

/// `compute_forces`, and with `kick` = Some(h) each body's half kick over h with its new forces
/// in the same pass as their gathering.
fn forces(world: &mut World, kick: Option<f64>) -> Result<StepStats> {
    let walls_now: Vec<WallState> = world
        .walls
        .iter()
        .zip(&world.wall_pose)
        .map(|(w, pose)| WallState::of(w, pose, world.time))
        .collect();
    let mut snaps = std::mem::take(&mut world.snaps);
    snapshot(&world.bodies, &world.seed_types, &mut snaps);
    let ctx = Ctx {
        snaps: &snaps,
        centers: &world.sphere_centers,
        radii: &world.sphere_radii,
        coeffs: &world.coeffs,
        walls: &world.walls,
        walls_now: &walls_now,
        wall_paths: &world.wall_path,
        rolling: world.options.rolling,
        dt: world.dt,
        frac: world.options.max_overlap_fraction,
    };
    let seeds = each_block(&mut world.pairs, |blk, s| seed_block(&ctx, blk, s));
    let walls = each_block(&mut world.wall_pairs, |blk, s| wall_block(&ctx, blk, s));
    world.snaps = snaps;
    gather(world, kick);
    let stats = StepStats {
        contacts: seeds.contacts,
        wall_contacts: walls.contacts,
        max_overlap: seeds.max_overlap.max(walls.max_overlap),
        max_normal_force: seeds.max_normal_force.max(walls.max_normal_force),
    };
    if let Some((body, delta, r)) = seeds.worst.or(walls.worst) {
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

/// A seed block's gaps are re-measured at the current pose once its near prefix held more than
/// this many pairs that did not touch: the prefix then shrinks to the pairs that touch, and one
/// measure of every pair of the block is repaid by the reads it saves in the steps after.
/// Measured on the LIGGGHTS scene: 0, 1, 2, 4 and 8 within the run-to-run noise, and about
/// 1.09x faster than re-measuring after a quarter skin of relative motion (one core).
const REBASE_WASTE: u32 = 2;

/// Blocks one parallel task evaluates in order.
const BLOCKS_PER_TASK: usize = 16;

/// How many blocks ahead the contact loop asks the cache for a block's records.
const PREFETCH_AHEAD: usize = 2;

/// What a run of blocks adds to a step's statistics, and its first contact deeper than allowed.
/// Reduced in block order, so the same on any number of threads.
#[derive(Clone, Copy, Debug, Default)]
struct Summary {
    contacts: usize,
    max_overlap: f64,
    max_normal_force: f64,
    worst: Option<(u32, f64, f64)>,
}

impl Summary {
    /// Count one touching pair of overlap `delta` and normal force `f_n`; `limit` is the deepest
    /// overlap allowed it, and `body` the body named if it goes deeper (the first one counts).
    #[inline]
    fn touch(&mut self, delta: f64, f_n: f64, limit: f64, body: u32, radius: f64) {
        self.max_overlap = self.max_overlap.max(delta);
        self.max_normal_force = self.max_normal_force.max(f_n);
        if delta > limit && self.worst.is_none() {
            self.worst = Some((body, delta, radius));
        }
    }

    /// This run followed by `later`.
    fn then(mut self, later: Summary) -> Summary {
        self.contacts += later.contacts;
        self.max_overlap = self.max_overlap.max(later.max_overlap);
        self.max_normal_force = self.max_normal_force.max(later.max_normal_force);
        self.worst = self.worst.or(later.worst);
        self
    }
}

/// Evaluate every block in parallel (`total = eval(block, summary)`), summarising them as they
/// go. A total is written only when it changed: most blocks out of reach stay at zero, and a
/// write would dirty their lines.
fn each_block<T: Listed + Send>(
    blocks: &mut [PairBlock<T>],
    eval: impl Fn(&mut PairBlock<T>, &mut Summary) -> BlockTotal + Sync,
) -> Summary
where
    T::Since: Send,
{
    use rayon::prelude::*;
    blocks
        .par_chunks_mut(BLOCKS_PER_TASK)
        .map(|chunk| {
            let mut s = Summary::default();
            each_prefetched(chunk, |blk| {
                let t = eval(blk, &mut s);
                s.contacts += t.contacts as usize;
                if blk.total != t {
                    blk.total = t;
                }
            });
            s
        })
        .reduce(Summary::default, Summary::then)
}

/// Run `f` on every block of `chunk` in order, asking the cache for the records of the block
/// `PREFETCH_AHEAD` further on first: each block's pairs (with their history) are a separate
/// heap allocation, and waiting for them was the loop's largest stall.
fn each_prefetched<T: Listed>(chunk: &mut [PairBlock<T>], mut f: impl FnMut(&mut PairBlock<T>)) {
    for k in 0..chunk.len() {
        if let Some(next) = chunk.get(k + PREFETCH_AHEAD) {
            prefetch(next.pairs.as_ptr());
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

/// What the contact loops read of one body, packed in three cache lines and copied once a step
/// (the blocks visit their second bodies in no order). Measured alone on the LIGGGHTS scene it
/// changed nothing; it is kept because a block then reads two records, not nine arrays.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub struct BodySnap {
    /// Rotation body -> world.
    rot: Matrix3<f64>,
    /// Centre of mass (m).
    pos: Vec3,
    /// Velocity (m/s).
    vel: Vec3,
    /// Angular velocity (rad/s).
    omega: Vec3,
    /// Mass (kg).
    mass: f64,
    /// Smallest principal inertia (kg m^2).
    min_inertia: f64,
    /// Bounding radius of the clump (m).
    rho: f64,
    /// Accumulated path (m).
    path: f64,
    /// Skipped at rest (`SleepOptions`).
    asleep: bool,
}

/// The contact loops' view of every body (dead ones included, never listed).
fn snapshot(b: &Bodies, types: &[SeedType], out: &mut Vec<BodySnap>) {
    use rayon::prelude::*;
    out.clear();
    out.par_extend((0..b.pos.len()).into_par_iter().with_min_len(64).map(|i| {
        let t = &types[b.seed_type[i] as usize];
        BodySnap {
            rot: b.rot[i],
            pos: b.pos[i],
            vel: b.vel[i],
            omega: b.omega[i],
            mass: b.mass[i],
            min_inertia: t.min_inertia,
            rho: t.bounding_radius,
            path: b.path[i],
            asleep: b.asleep[i],
        }
    }));
}

/// Read-only state the contact loops need.
struct Ctx<'a> {
    snaps: &'a [BodySnap],
    centers: &'a [Vec3],
    radii: &'a [f64],
    coeffs: &'a [PairCoefficients],
    walls: &'a [Wall],
    walls_now: &'a [WallState],
    /// Each wall's accumulated path (m).
    wall_paths: &'a [f64],
    rolling: RollingOptions,
    dt: f64,
    frac: f64,
}

/// Add one contact's output to a block total.
fn add(t: &mut BlockTotal, out: &ContactOutput) {
    t.force += out.force;
    t.torque_a += out.torque_a;
    t.torque_b += out.torque_b;
    t.rolling_a += out.rolling_a;
    t.rolling_b += out.rolling_b;
    t.budget_a += out.rolling_limit_a;
    t.budget_b += out.rolling_limit_b;
    t.contacts += 1;
}

/// The sphere pairs of one body pair (a < b), summed. Only the near pairs (`PairBlock::near`)
/// are tested, each in a's frame (one rotation of b's sphere centre); only touching pairs go on
/// to the contact law.
fn seed_block(c: &Ctx, blk: &mut PairBlock<SpherePair>, s: &mut Summary) -> BlockTotal {
    let key = blk.key;
    let (a, b) = (&c.snaps[key.0 as usize], &c.snaps[key.1 as usize]);
    if a.asleep && b.asleep {
        return blk.total; // at rest together: the last force holds (`SleepOptions`)
    }
    let mut t = BlockTotal::default();
    let paths = a.path + b.path;
    if blk.clear_of(paths) {
        return t; // out of reach, found without the relative pose or the pairs
    }
    let now = BuiltPose::of(&a.rot, &a.pos, &b.rot, &b.pos);
    let (rel, shift) = (now.rot, now.shift);
    let coeffs = &c.coeffs[blk.coeff as usize];
    let m_eff = reduced(a.mass, b.mass);
    // only the pairs whose build gap the relative motion since the build may have closed
    let moved = blk.since.moved(&now, b.rho);
    for p in blk.to_test(moved) {
        let (ra, rb) = (c.radii[p.sa as usize], c.radii[p.sb as usize]);
        let (ca, cb) = (c.centers[p.sa as usize], c.centers[p.sb as usize]);
        let d_local = ca - (rel * cb + shift);
        let dist2 = d_local.norm_squared();
        let rsum = ra + rb;
        if dist2 >= rsum * rsum {
            p.history.clear();
            continue;
        }
        let dist = dist2.sqrt();
        let n = a.rot * (d_local * (1.0 / dist));
        let delta = rsum - dist;
        let xa = a.pos + a.rot * ca;
        let cp = xa - n * (ra - 0.5 * delta);
        let (arm_a, arm_b) = (cp - a.pos, cp - b.pos);
        let v_rel = (a.vel + a.omega.cross(&arm_a)) - (b.vel + b.omega.cross(&arm_b));
        let input = ContactInput {
            n,
            delta,
            r_eff: reduced(ra, rb),
            m_eff,
            v_rel,
            w_a: a.omega,
            w_b: b.omega,
            arm_a,
            arm_b,
            inertia_a: a.min_inertia,
            inertia_b: b.min_inertia,
            mass_a: a.mass,
            mass_b: b.mass,
            dt: c.dt,
        };
        let h = &mut p.history;
        let out = contact_force(coeffs, &c.rolling, &input, &mut h.shear, &mut h.roll);
        add(&mut t, &out);
        let r_min = ra.min(rb);
        s.touch(delta, out.normal_force, c.frac * r_min, key.0, r_min);
    }
    if blk.tested > t.contacts + REBASE_WASTE {
        rebase(blk, c, now, paths);
    }
    t
}

/// Re-measure a seed block's gaps at the bodies' current relative pose `now` and re-sort it,
/// their paths summing to `paths`, history moving with the pairs, so that its near prefix is
/// short again.
fn rebase(blk: &mut PairBlock<SpherePair>, c: &Ctx, now: BuiltPose, paths: f64) {
    for p in blk.pairs.iter_mut() {
        p.gap = sphere_gap(c.centers, c.radii, p.sa as usize, p.sb as usize, &now);
    }
    blk.resort(now, paths);
}

/// The sphere-wall pairs of one (wall, body) that may touch, summed; `torque_b` is the torque on
/// the wall about its current pivot.
fn wall_block(c: &Ctx, blk: &mut PairBlock<WallPair>, s: &mut Summary) -> BlockTotal {
    let b = &c.snaps[blk.key.1 as usize];
    let wall = &c.walls[blk.key.0 as usize];
    let now = &c.walls_now[blk.key.0 as usize];
    if b.asleep && now.is_still() {
        return blk.total; // a seed at rest on a still wall: the last force holds
    }
    let mut t = BlockTotal::default();
    let coeffs = &c.coeffs[blk.coeff as usize];
    // only the spheres that the seed's and the wall's paths since the build may have brought
    // to it
    let moved = b.path + c.wall_paths[blk.key.0 as usize] - blk.paths;
    let key = blk.key;
    for p in blk.to_test(moved) {
        let r = c.radii[p.sphere as usize];
        let x = b.pos + b.rot * c.centers[p.sphere as usize];
        let hit = match wall.hit_at(now, &x, r, 0.0) {
            Some(h) if h.gap < 0.0 => h,
            _ => {
                p.history.clear();
                continue;
            }
        };
        let delta = -hit.gap;
        let n = hit.normal;
        let cp = x - n * (r - 0.5 * delta);
        let arm_a = cp - b.pos;
        let v_rel = b.vel + b.omega.cross(&arm_a) - now.velocity_at(&cp);
        let input = ContactInput {
            n,
            delta,
            r_eff: r,
            m_eff: b.mass,
            v_rel,
            w_a: b.omega,
            w_b: now.angular_velocity,
            arm_a,
            arm_b: Vec3::zeros(),
            inertia_a: b.min_inertia,
            inertia_b: f64::INFINITY,
            mass_a: b.mass,
            mass_b: f64::INFINITY,
            dt: c.dt,
        };
        let h = &mut p.history;
        let mut out = contact_force(coeffs, &c.rolling, &input, &mut h.shear, &mut h.roll);
        // the wall's share: reaction force at the contact point, and the opposite of the
        // torque the law applies about a's centre beyond the force's lever
        out.torque_b = -((cp - now.pose.pivot_now()).cross(&out.force) + out.torque_a
            - arm_a.cross(&out.force));
        add(&mut t, &out);
        s.touch(delta, out.normal_force, c.frac * r, key.1, r);
    }
    t
}

/// Sum the block totals into the bodies (each body in block order, bodies in parallel) and the
/// walls; with `kick` = Some(h), give each moving body its half kick over h at once (forces
/// and velocities are then read while in cache, in one parallel pass).
fn gather(world: &mut World, kick: Option<f64>) {
    use rayon::prelude::*;
    let g = world.gravity;
    let b = &mut world.bodies;
    let (pairs, wall_pairs) = (&world.pairs, &world.wall_pairs);
    let (incidence, wall_incidence) = (&world.incidence, &world.wall_incidence);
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
    world.wall_force.iter_mut().for_each(|f| *f = Vec3::zeros());
    world
        .wall_torque
        .iter_mut()
        .for_each(|t| *t = Vec3::zeros());
    for blk in &world.wall_pairs {
        let w = blk.key.0 as usize;
        world.wall_force[w] -= blk.total.force;
        world.wall_torque[w] += blk.total.torque_b;
    }
}

/// Stop with the step, the body and the cause when a body's state is not finite.
fn check_finite(world: &World) -> Result<()> {
    let b = &world.bodies;
    // x * 0 is 0 for a finite x and NaN otherwise: one sum tells whether every body is finite
    let zero = |v: &Vec3| (v * 0.0).sum();
    let flags = world
        .alive_seeds()
        .map(|i| zero(&b.pos[i]) + zero(&b.vel[i]) + zero(&b.ang_mom[i]));
    if flags.sum::<f64>() == 0.0 {
        return Ok(());
    }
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
