//! One time step: half kick and drift (integrator), walls to their prescribed poses, factories,
//! neighbour-list upkeep, the contact law over the flat pair lists, the second half kick, and
//! the blow-up checks.

//!
//! Stages, one file each: `kick_drift` (first half kick and drift), the pair-list upkeep
//! (`World::update_lists`: broad search in `contact::tree`, lists in `world::contact_lists`),
//! `contact_loop` (the parallel loop over pair blocks) with `seed_seed_force` and
//! `seed_wall_force`, `gather` (the totals into the bodies, second half kick) and
//! `blowup` (the checks that stop a run). `traffic` models the bytes each stage moves.

mod blowup;
mod contact_loop;
mod gather;
mod kick_drift;
mod profile;
mod seed_seed_force;
mod seed_wall_force;
pub mod traffic;

use crate::error::Result;
use crate::world::factory::Factory;
use crate::world::walls::WallState;
use crate::world::World;

use blowup::{check_finite, crush, too_deep};
use contact_loop::{each_block, snapshot, Ctx, SNAPS};
use gather::gather;
use kick_drift::first_half;
use profile::{Laps, NoTimer, Stage, Timer};
use seed_seed_force::seed_block;
use seed_wall_force::wall_block;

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
    /// The seed crushed in this step (`ContactOptions::crush_speed`), removed from the world.
    pub crushed: Option<Crushed>,
}

pub use blowup::{ContactPartner, Crushed};
pub use profile::PhaseTimes;

/// Advance the world by one step, running `factories` first. Fails with the step, the body
/// and the cause when the state turns non-finite or an overlap exceeds the allowed fraction.
pub fn step(world: &mut World, factories: &mut [Factory]) -> Result<StepStats> {
    stages(world, factories, &mut NoTimer)
}

/// `step`, adding the time of each of its stages to `times` (the same result as `step`).
pub fn step_profiled(
    world: &mut World,
    factories: &mut [Factory],
    times: &mut PhaseTimes,
) -> Result<StepStats> {
    stages(world, factories, &mut Laps::start(times))
}

/// The stages of one step, each ended by a lap of `timer`.
#[inline(always)]
fn stages(
    world: &mut World,
    factories: &mut [Factory],
    timer: &mut impl Timer,
) -> Result<StepStats> {
    let dt = world.dt;
    first_half(world);
    timer.lap(Stage::KickDrift);
    world.time += dt;
    world.steps += 1;
    world.walls.move_to(world.time);
    for f in factories.iter_mut() {
        f.update(world)?;
    }
    timer.lap(Stage::WallsFactories);
    world.update_lists();
    timer.lap(Stage::Lists);
    // the contact forces, and the second half kick with them
    let stats = forces(world, Some(0.5 * dt), timer)?;
    world.update_sleep();
    check_finite(world)?;
    timer.count(stats.contacts + stats.wall_contacts);
    timer.lap(Stage::Checks);
    Ok(stats)
}

/// Apply every listed contact: blocks are evaluated in parallel (each summing its own pairs in
/// order), then each body gathers its blocks in key order, so the result does not depend on
/// the number of threads.
pub fn compute_forces(world: &mut World) -> Result<StepStats> {
    forces(world, None, &mut NoTimer)
}

/// `compute_forces`, and with `kick` = Some(h) each body's half kick over h with its new forces
/// in the same pass as their gathering; `timer` laps its stages.
#[inline(always)]
fn forces(world: &mut World, kick: Option<f64>, timer: &mut impl Timer) -> Result<StepStats> {
    let walls_now: Vec<WallState> = world
        .walls
        .iter()
        .zip(world.walls.poses())
        .map(|(w, pose)| WallState::of(w, pose, world.time))
        .collect();
    let mut snaps = SNAPS.take();
    snapshot(&world.bodies, world.seed_types.as_slice(), &mut snaps);
    let ctx = Ctx {
        snaps: &snaps,
        centers: &world.seed_types.sphere_centers,
        radii: &world.seed_types.sphere_radii,
        coeffs: &world.materials.coeffs,
        walls: world.walls.as_slice(),
        walls_now: &walls_now,
        wall_paths: &world.walls.path,
        rolling: world.options.rolling,
        dt: world.dt,
        frac: world.options.max_overlap_fraction,
    };
    timer.lap(Stage::Snapshot);
    let seeds = each_block(&mut world.contacts.seed_blocks.slots, |blk, s| {
        seed_block(&ctx, blk, s)
    });
    timer.lap(Stage::SeedForces);
    let walls = each_block(&mut world.contacts.wall_blocks.slots, |blk, s| {
        wall_block(&ctx, blk, s)
    });
    timer.lap(Stage::WallForces);
    SNAPS.set(snaps);
    gather(world, kick);
    timer.lap(Stage::Gather);
    let stats = StepStats {
        contacts: seeds.contacts,
        wall_contacts: walls.contacts,
        max_overlap: seeds.max_overlap.max(walls.max_overlap),
        max_normal_force: seeds.max_normal_force.max(walls.max_normal_force),
        crushed: None,
    };
    match seeds.worst.or(walls.worst) {
        None => Ok(stats),
        Some(worst) => match crush(world, &worst) {
            Some(c) => Ok(StepStats {
                crushed: Some(c),
                ..stats
            }),
            None => Err(too_deep(world, &worst)),
        },
    }
}
