//! The broad search and the contact lists: keeping the lists valid from step to step.
//!
//! Two levels, each with its own tolerance:
//! - **Body pairs (Rapier's broad phase).** Each seed's AABB is loosened by `skin / 2 + margin`;
//!   a seed is re-synchronised with Rapier only when it may have moved more than `margin` since
//!   its last sync. Two seeds that are not a candidate pair are then more than a skin apart.
//! - **Sphere pairs (one block per candidate pair).** A block lists the sphere pairs closer than
//!   the skin and records the pair's relative pose and a lower bound of the gap of every sphere
//!   pair it left out (the tree search returns it). The block is rebuilt only when the two bodies
//!   may have moved *relative to each other* by more than that bound, so seeds that fall, slide
//!   or rest together keep their lists, and a far candidate pair is rarely searched again.
//!   Wall blocks are rebuilt when the seed or the wall may have moved half a skin.
//!
//! A cheap test first: each seed's accumulated path (a bound of how far any of its spheres has
//! moved); the exact relative-pose bound is evaluated only when the two paths exceed the budget.

use std::collections::HashMap;
use std::mem::take;

use nalgebra::{Translation3, UnitQuaternion};
use rapier3d_f64::geometry::{BroadPhasePairEvent, ColliderHandle};

use super::{pose, Bodies, Owner, RapierParts, SeedType, WallPose, World};
use crate::contact::block_set::BlockSet;
use crate::contact::fine_search::{
    gap_down, sphere_gap, sphere_pairs_within, BuiltPose, History, Listed, PairBlock, SpherePair,
    WallPair,
};
use crate::world::walls::WallShape;
use crate::Vec3;

/// The contact lists of a world: the sphere pairs within the skin, one block per candidate
/// pair of seeds and one per candidate (wall, seed), with the blocks each body takes part in;
/// the validity record of every candidate; and the upkeep counters.
#[derive(Clone, Debug, Default)]
pub struct ContactLists {
    /// Sphere pairs of touching-or-near seeds, one block per seed pair.
    pub seed_blocks: BlockSet<SpherePair>,
    /// Sphere-wall pairs, one block per (wall, seed).
    pub wall_blocks: BlockSet<WallPair>,
    /// Validity records of the seed-pair blocks, one per candidate pair.
    pub(crate) seed_watch: Records,
    /// Validity records of the wall blocks, one per candidate pair.
    pub(crate) wall_watch: Records,
    /// Steps whose list update changed a block.
    pub rebuilds: u64,
    /// Blocks (seed pairs or wall-seed pairs) searched so far.
    pub blocks_built: u64,
    /// Rebuild the lists every step (for testing that the Verlet list misses nothing).
    pub rebuild_every_step: bool,
    /// False until the first build, and after a wall was added.
    pub(crate) valid: bool,
}

impl ContactLists {
    /// Listed sphere pairs (seed-seed and seed-wall) the contact loop tests each step.
    pub fn listed_pairs(&self) -> usize {
        let seeds = self.seed_blocks.iter().map(|b| b.pairs.len());
        seeds.sum::<usize>()
            + self
                .wall_blocks
                .iter()
                .map(|b| b.pairs.len())
                .sum::<usize>()
    }

    /// Force a full rebuild at the next update (the walls changed).
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
    }
}

/// A candidate pair: (seed a, seed b) with a < b, or (wall, seed).
type Key = (u32, u32);

/// The validity record of one candidate pair's block, as built.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Watch {
    /// (seed a, seed b) with a < b, or (wall, seed).
    pub key: Key,
    /// b's pose in a's frame at the build (seed pairs).
    at: BuiltPose,
    /// How far the pair may move (relative, m) before the block must be rebuilt.
    budget: f64,
    /// The cheap test's limit: the block is valid while the path of a plus that of b (seed
    /// pairs), or of the seed (wall pairs), stays below it. At the build, the path then plus the
    /// budget; after an exact check, the path then plus the budget left.
    limit: f64,
}

/// What every step's cheap test reads of a record (16 bytes: the records are streamed every
/// step, and the exact test's pose is needed only when the cheap one fails).
#[derive(Clone, Copy, Debug)]
struct Hot {
    key: Key,
    limit: f64,
}

/// What only the exact test reads of a record.
#[derive(Clone, Copy, Debug)]
struct Pose {
    at: BuiltPose,
    budget: f64,
}

/// The validity records of one kind of block, one per candidate key, in no order (each key's
/// place is in `slot`), stored in two parallel lists by use (`Hot`, `Pose`). A candidate that
/// comes or goes is a push or a swap-remove, not a rewrite of the list.
#[derive(Clone, Debug, Default)]
pub(crate) struct Records {
    hot: Vec<Hot>,
    cold: Vec<Pose>,
    slot: HashMap<Key, u32>,
}

/// Candidate keys that appeared and disappeared since the last update.
#[derive(Clone, Debug, Default)]
struct KeyChange {
    added: Vec<Key>,
    lost: Vec<Key>,
}

impl Records {
    /// Whether `key` has a record.
    fn contains(&self, key: Key) -> bool {
        self.slot.contains_key(&key)
    }

    /// Overwrite the record of `w.key`, which exists.
    fn set(&mut self, w: Watch) {
        let k = self.slot[&w.key] as usize;
        self.hot[k] = Hot {
            key: w.key,
            limit: w.limit,
        };
        self.cold[k] = Pose {
            at: w.at,
            budget: w.budget,
        };
    }

    /// What changes when the candidates become `keys` (sorted).
    fn change_to(&self, keys: &[Key]) -> KeyChange {
        KeyChange {
            added: keys
                .iter()
                .copied()
                .filter(|k| !self.contains(*k))
                .collect(),
            lost: (self.hot.iter().map(|h| h.key))
                .filter(|k| keys.binary_search(k).is_err())
                .collect(),
        }
    }

    /// Drop the records of the lost keys; add one to be built for each added key.
    fn apply(&mut self, change: &KeyChange) {
        for key in &change.lost {
            if let Some(k) = self.slot.remove(key) {
                let k = k as usize;
                self.hot.swap_remove(k);
                self.cold.swap_remove(k);
                if let Some(moved) = self.hot.get(k) {
                    self.slot.insert(moved.key, k as u32);
                }
            }
        }
        for &key in &change.added {
            let w = Watch::placeholder(key);
            self.slot.insert(key, self.hot.len() as u32);
            self.hot.push(Hot {
                key,
                limit: w.limit,
            });
            self.cold.push(Pose {
                at: w.at,
                budget: w.budget,
            });
        }
    }
}

impl Watch {
    /// A record to be overwritten by a build.
    fn placeholder(key: Key) -> Self {
        Watch {
            key,
            at: BuiltPose::default(),
            budget: 0.0,
            limit: 0.0,
        }
    }
}

impl World {
    /// Keep the contact lists valid (see the module text). Returns whether any block changed.
    pub fn update_lists(&mut self) -> bool {
        if !self.contacts.valid || self.contacts.rebuild_every_step {
            self.rebuild_lists();
            return true;
        }
        self.refresh(false)
    }

    /// Rebuild every list from scratch.
    pub fn rebuild_lists(&mut self) {
        self.refresh(true);
        self.contacts.valid = true;
    }

    /// Largest distance any point of wall `w` may have moved since pose `from` (m).
    fn wall_displacement(&self, w: usize, from: &super::WallPose) -> f64 {
        let wall = &self.walls[w];
        if wall.motion.is_fixed() {
            return 0.0;
        }
        let now = &self.walls.pose[w];
        let extent = wall.shape.extent_about(&from.pivot);
        reach(
            &(from.displacement - now.displacement),
            &from.rotation,
            &now.rotation,
            extent,
        )
    }

    /// Add this step's motion to every seed's path (a bound of any of its spheres' displacement;
    /// seeds in parallel) and to every wall's, and tell which seeds the broad phase must see
    /// again: every live one when `full`, those in `fresh`, and those that may have moved more
    /// than the margin since their last sync. One pass over the seeds.
    fn advance_paths(&mut self, full: bool, fresh: &[bool]) -> Vec<bool> {
        for w in 0..self.walls.len() {
            self.walls.path[w] += self.wall_displacement(w, &self.walls.last[w]);
            self.walls.last[w] = self.walls.pose[w];
        }
        use rayon::prelude::*;
        let b = &mut self.bodies;
        let (pos, q, alive, seed_type) = (&b.pos, &b.q, &b.alive, &b.seed_type);
        let (ref_pos, ref_q) = (&b.ref_pos, &b.ref_q);
        let (types, margin) = (self.seed_types.as_slice(), self.margin);
        let mut resync = vec![false; pos.len()];
        (&mut b.path, &mut b.last_pos, &mut b.last_q, &mut resync)
            .into_par_iter()
            .enumerate()
            .with_min_len(64)
            .for_each(|(i, (path, last_pos, last_q, resync))| {
                if !alive[i] {
                    return;
                }
                let rho = types[seed_type[i] as usize].bounding_radius;
                *path += reach(&(pos[i] - *last_pos), last_q, &q[i], rho);
                *last_pos = pos[i];
                *last_q = q[i];
                let since_sync = reach(&(pos[i] - ref_pos[i]), &ref_q[i], &q[i], rho);
                *resync = full || fresh[i] || since_sync > margin;
            });
        resync
    }

    fn refresh(&mut self, full: bool) -> bool {
        let n = self.bodies.pos.len();
        let mut fresh = std::mem::take(&mut self.rapier.fresh);
        fresh.resize(n, false);
        let resync = self.advance_paths(full, &fresh);
        let mesh_moved = (0..self.walls.len()).any(|w| {
            matches!(self.walls[w].shape, WallShape::Mesh(_))
                && self.wall_displacement(w, &self.walls.sync[w]) > self.margin
        });
        let added = fresh.iter().any(|f| *f);
        let removed = self.rapier.sync_needed;
        let synced = full || removed || mesh_moved || resync.iter().any(|r| *r);
        if synced {
            self.mark_synced(&resync);
        }
        // the broad phase (serial, on this thread) and the seed blocks' stale check (on the
        // pool) at once
        let (rapier, watch) = (&mut self.rapier, &mut self.contacts.seed_watch);
        let (bodies, types, wall_pose) =
            (&self.bodies, self.seed_types.as_slice(), &self.walls.pose);
        let mut check = || stale_seed_keys(watch, bodies, types, full);
        let (events, stale) = match synced {
            true => rayon::join(
                || update_broad_phase(rapier, bodies, wall_pose, &resync),
                check,
            ),
            false => (false, check()),
        };
        // the candidates change with the broad phase's pair events, and wholesale when seeds
        // are added or removed (every seed is a candidate of every plane and cylinder wall)
        let (seed_change, wall_change) = if full || added || removed {
            let (seeds, walls) = self.candidate_keys();
            (
                self.contacts.seed_watch.change_to(&seeds),
                self.contacts.wall_watch.change_to(&walls),
            )
        } else if events {
            self.event_changes()
        } else {
            Default::default()
        };
        let built_before = self.contacts.blocks_built;
        let half = 0.5 * self.skin;
        let wall_moved: Vec<bool> = (0..self.walls.len())
            .map(|w| full || self.wall_displacement(w, &self.walls.reference[w]) > half)
            .collect();
        // every body, added ones too, needs its (possibly empty) incidence
        self.contacts.seed_blocks.ensure_bodies(n);
        self.contacts.wall_blocks.ensure_bodies(n);
        self.refresh_seed_blocks(stale, &seed_change);
        self.refresh_wall_blocks(&wall_change, &wall_moved);
        for (w, m) in wall_moved.iter().enumerate() {
            if *m {
                self.walls.reference[w] = self.walls.pose[w];
            }
        }
        fresh.fill(false);
        self.rapier.fresh = fresh;
        if self.contacts.blocks_built > built_before {
            self.contacts.rebuilds += 1;
        }
        self.contacts.blocks_built > built_before
    }

    /// The candidate keys in seed and wall ids, sorted: seed pairs from the broad phase; every
    /// (plane or cylinder wall, seed); (mesh, seed) pairs from the broad phase.
    fn candidate_keys(&self) -> (Vec<Key>, Vec<Key>) {
        let (mut seeds, mut walls) = (Vec::new(), Vec::new());
        for &pair in &self.rapier.candidates {
            match self.key_of(pair) {
                Some((key, true)) => seeds.push(key),
                Some((key, false)) => walls.push(key),
                None => {}
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            if !matches!(wall.shape, WallShape::Mesh(_)) {
                let alive = self.bodies.alive.iter().enumerate().filter(|(_, a)| **a);
                walls.extend(alive.map(|(i, _)| (w as u32, i as u32)));
            }
        }
        seeds.sort_unstable();
        seeds.dedup();
        walls.sort_unstable();
        walls.dedup();
        (seeds, walls)
    }

    /// The candidate key of a collider pair, and whether it is a seed pair (else a (mesh, seed)
    /// pair); None for a pair of walls.
    fn key_of(&self, (c1, c2): (u32, u32)) -> Option<(Key, bool)> {
        let owner = |c: u32| self.rapier.owners[c as usize];
        match (owner(c1), owner(c2)) {
            (Some(Owner::Seed(a)), Some(Owner::Seed(b))) => Some(((a.min(b), a.max(b)), true)),
            (Some(Owner::Wall(w)), Some(Owner::Seed(s)))
            | (Some(Owner::Seed(s)), Some(Owner::Wall(w))) => Some(((w, s), false)),
            _ => None,
        }
    }

    /// The candidate keys (seed pairs, wall pairs) that the broad phase's last pair events added
    /// and removed.
    fn event_changes(&self) -> (KeyChange, KeyChange) {
        let r = &self.rapier;
        let mut pairs: Vec<(u32, u32)> = r.events.iter().map(collider_pair).collect();
        pairs.sort_unstable();
        pairs.dedup();
        let (mut seeds, mut walls) = (KeyChange::default(), KeyChange::default());
        for pair in pairs {
            let Some((key, is_seed_pair)) = self.key_of(pair) else {
                continue;
            };
            let (change, records) = match is_seed_pair {
                true => (&mut seeds, &self.contacts.seed_watch),
                false => (&mut walls, &self.contacts.wall_watch),
            };
            match (r.candidates.contains(&pair), records.contains(key)) {
                (true, false) => change.added.push(key),
                (false, true) => change.lost.push(key),
                _ => {}
            }
        }
        (seeds, walls)
    }

    /// Rebuild the `stale` seed blocks (`stale_seed_keys`); when the candidates changed, also
    /// build those of new candidates and drop those of lost ones.
    fn refresh_seed_blocks(&mut self, stale: Vec<Key>, change: &KeyChange) {
        let mut watch = take(&mut self.contacts.seed_watch);
        let mut blocks = take(&mut self.contacts.seed_blocks);
        let n = refresh_blocks(&mut watch, &mut blocks, stale, change, 1, |k, old| {
            self.build_seed_block(k, old)
        });
        (self.contacts.seed_watch, self.contacts.seed_blocks) = (watch, blocks);
        self.contacts.blocks_built += n as u64;
    }

    /// Rebuild wall blocks of seeds or walls that moved half a skin; when the candidates
    /// changed, follow them.
    fn refresh_wall_blocks(&mut self, change: &KeyChange, wall_moved: &[bool]) {
        let stale = stale_wall_keys(&self.contacts.wall_watch, &self.bodies.path, wall_moved);
        let (mut watch, mut blocks) = (
            take(&mut self.contacts.wall_watch),
            take(&mut self.contacts.wall_blocks),
        );
        let n = refresh_blocks(&mut watch, &mut blocks, stale, change, 16, |k, old| {
            self.build_wall_block(k, old)
        });
        (self.contacts.wall_watch, self.contacts.wall_blocks) = (watch, blocks);
        self.contacts.blocks_built += n as u64;
    }

    /// The block of seeds a < b (None when no sphere pair is within the skin) and its record.
    fn build_seed_block(
        &self,
        (a, b): (u32, u32),
        old: Option<&PairBlock<SpherePair>>,
    ) -> (Watch, Option<PairBlock<SpherePair>>) {
        let (ia, ib) = (a as usize, b as usize);
        thread_local! {
            /// The pair search's output, reused by every build on this thread.
            static FOUND: std::cell::RefCell<Vec<(u32, u32)>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        FOUND.with_borrow_mut(|found| {
            found.clear();
            let gap = sphere_pairs_within(&self.view(ia), &self.view(ib), self.skin, found);
            self.seed_block_of((a, b), gap, found, old)
        })
    }

    /// The block of seeds a < b whose sphere pairs within the skin are `local` (local indices),
    /// the gap of every other pair being at least `gap`, and its record.
    fn seed_block_of(
        &self,
        (a, b): (u32, u32),
        gap: f64,
        local: &[(u32, u32)],
        old: Option<&PairBlock<SpherePair>>,
    ) -> (Watch, Option<PairBlock<SpherePair>>) {
        let bd = &self.bodies;
        let (ia, ib) = (a as usize, b as usize);
        let at = bd.relative_pose(ia, ib);
        let watch = Watch {
            key: (a, b),
            at,
            budget: gap,
            limit: bd.path[ia] + bd.path[ib] + gap,
        };
        if local.is_empty() {
            return (watch, None);
        }
        let ta = &self.seed_types[bd.seed_type[ia] as usize];
        let tb = &self.seed_types[bd.seed_type[ib] as usize];
        let coeff = self.materials.pair_index(ta.material, tb.material);
        let (fa, fb) = (ta.first_sphere as u32, tb.first_sphere as u32);
        let (c, r) = (
            &self.seed_types.sphere_centers,
            &self.seed_types.sphere_radii,
        );
        let pairs: Vec<SpherePair> = local
            .iter()
            .map(|&(i, j)| {
                let (sa, sb) = (fa + i, fb + j);
                SpherePair {
                    sa,
                    sb,
                    gap: sphere_gap(c, r, sa as usize, sb as usize, &at),
                    history: History::default(),
                }
            })
            .collect();
        let paths = bd.path[ia] + bd.path[ib];
        (
            watch,
            Some(PairBlock::new((a, b), coeff, pairs, at, paths, old)),
        )
    }

    /// The block of wall `w` and seed `i` and its record.
    fn build_wall_block(
        &self,
        (w, i): (u32, u32),
        old: Option<&PairBlock<WallPair>>,
    ) -> (Watch, Option<PairBlock<WallPair>>) {
        let (coeff, pairs, budget) = self.wall_pairs_of(w as usize, i as usize);
        let path0 = self.bodies.path[i as usize];
        let paths = path0 + self.walls.path[w as usize];
        let watch = Watch {
            key: (w, i),
            at: BuiltPose::default(),
            budget,
            limit: path0 + budget,
        };
        let block =
            (!pairs.is_empty()).then(|| PairBlock::new((w, i), coeff, pairs, (), paths, old));
        (watch, block)
    }

    /// The material-pair index and the sphere-wall pairs of seed `i` and wall `w` within the skin,
    /// and how far the seed may move before they must be searched again: half a skin, or, for a
    /// seed whose bounding sphere is clear of a plane or cylinder by a further b (up to 64 skins),
    /// b plus half a skin.
    fn wall_pairs_of(&self, w: usize, i: usize) -> (u32, Vec<WallPair>, f64) {
        let wall = &self.walls[w];
        let pose = &self.walls.pose[w];
        let t = &self.seed_types[self.bodies.seed_type[i] as usize];
        let reach = self.skin;
        let (pos, rot) = (self.bodies.pos[i], self.bodies.rot[i]);
        // a conservative test of a bounding sphere (world centre x, radius r): for a plate the
        // infinite plane, since its edge test on a centre is not conclusive
        let near = |x: &Vec3, r: f64| match &wall.shape {
            WallShape::Mesh(_) => true,
            WallShape::Plane { point, normal, .. } => {
                (pose.to_initial(x) - point).dot(normal).abs() < r + reach
            }
            WallShape::CylinderInner { .. } => wall.hit(pose, x, r, reach).is_some(),
        };
        let coeff = self.materials.pair_index(t.material, wall.material);
        let half = 0.5 * self.skin;
        if !near(&pos, t.bounding_radius) {
            // `near` grows with the radius for planes and cylinders (a distance test)
            let clear = (0..=6)
                .map(|k| self.skin * (1u32 << k) as f64)
                .take_while(|b| !near(&pos, t.bounding_radius + b))
                .last();
            return (coeff, Vec::new(), clear.map_or(half, |b| b + half));
        }
        let first = t.first_sphere;
        let mut pairs = Vec::new();
        t.tree.for_each_near(
            |c, r| near(&(pos + rot * c), r),
            |k| {
                let s = first + k as usize;
                let x = pos + rot * self.seed_types.sphere_centers[s];
                if let Some(hit) = wall.hit(pose, &x, self.seed_types.sphere_radii[s], reach) {
                    pairs.push(WallPair {
                        sphere: s as u32,
                        gap: gap_down(hit.gap),
                        history: History::default(),
                    });
                }
            },
        );
        (coeff, pairs, half)
    }

    /// Record that the `dirty` seeds (and the walls) are synced with the broad phase at their
    /// current poses (`update_broad_phase` then moves them there).
    fn mark_synced(&mut self, dirty: &[bool]) {
        // each seed's AABB loosened by skin/2 + margin (see the module text)
        self.rapier.params.normalized_prediction_distance = 1.0 + 2.0 * self.margin / self.skin;
        for i in 0..dirty.len() {
            if dirty[i] {
                self.bodies.ref_pos[i] = self.bodies.pos[i];
                self.bodies.ref_q[i] = self.bodies.q[i];
            }
        }
        self.walls.sync.clone_from(&self.walls.pose);
        self.rapier.sync_needed = false;
    }
}

/// Move the `dirty` seeds' Rapier bodies and colliders (and the meshes) to their current poses
/// and update the broad phase. Returns whether the broad phase reported pair changes.
fn update_broad_phase(
    r: &mut RapierParts,
    bodies: &Bodies,
    wall_pose: &[WallPose],
    dirty: &[bool],
) -> bool {
    let mut moved: Vec<ColliderHandle> = Vec::with_capacity(bodies.pos.len() + 4);
    for i in 0..bodies.pos.len() {
        if !bodies.alive[i] || !dirty[i] {
            continue;
        }
        let p = pose(&bodies.pos[i], &bodies.q[i]);
        if let Some(rb) = r.bodies.get_mut(bodies.handle[i]) {
            rb.set_position(p, false);
        }
        if let Some(c) = r.colliders.get_mut(bodies.collider[i]) {
            c.set_position(p);
        }
        moved.push(bodies.collider[i]);
    }
    for (w, h) in r.wall_colliders.iter().enumerate() {
        if let Some(h) = h {
            let wp = &wall_pose[w];
            let iso = nalgebra::Isometry3::from_parts(
                Translation3::from(wp.pivot_now() - wp.rotation * wp.pivot),
                wp.rotation,
            );
            if let Some(c) = r.colliders.get_mut(*h) {
                c.set_position(iso.into());
            }
            moved.push(*h);
        }
    }
    let _ = r.colliders.take_modified();
    r.events.clear();
    let had_removed = !r.removed.is_empty();
    r.broad_phase.update(
        &r.params,
        &r.colliders,
        &r.bodies,
        &moved,
        &r.removed,
        &mut r.events,
    );
    r.removed.clear();
    for e in &r.events {
        match e {
            BroadPhasePairEvent::AddPair(_) => r.candidates.insert(collider_pair(e)),
            BroadPhasePairEvent::DeletePair(_) => r.candidates.remove(&collider_pair(e)),
        };
    }
    if had_removed {
        // drop pairs whose collider is gone (removed seeds)
        let owners = &r.owners;
        let alive = &bodies.alive;
        let ok = |c: u32| match owners.get(c as usize).copied().flatten() {
            Some(Owner::Seed(s)) => alive[s as usize],
            Some(Owner::Wall(_)) => true,
            None => false,
        };
        r.candidates.retain(|&(a, b)| ok(a) && ok(b));
    }
    !r.events.is_empty() || had_removed
}

/// Records one parallel task of the staleness check tests: the stale keys of each task are
/// collected into a list of their own, so tasks are kept few.
const RECORDS_PER_TASK: usize = 1024;

/// The collider pair (lower index first) of a broad-phase pair event.
fn collider_pair(e: &BroadPhasePairEvent) -> (u32, u32) {
    let (BroadPhasePairEvent::AddPair(p) | BroadPhasePairEvent::DeletePair(p)) = e;
    let (a, b) = (
        p.collider1.into_raw_parts().0,
        p.collider2.into_raw_parts().0,
    );
    (a.min(b), a.max(b))
}

/// How far a point at unit distance from a body's centre moves at most when the body turns
/// from `q0` to `q1`: the chord 2 sin(theta/2) of the turn theta, i.e. twice the vector part of
/// q0^-1 q1 (no more than theta, and exact for the point farthest from the axis).
pub(crate) fn turn_chord(q0: &UnitQuaternion<f64>, q1: &UnitQuaternion<f64>) -> f64 {
    2.0 * (q0.inverse() * q1).imag().norm()
}

/// The largest distance any point within `radius` of a centre may have moved when the centre
/// shifted by `shift` and the body turned from `q0` to `q1` (m).
fn reach(shift: &Vec3, q0: &UnitQuaternion<f64>, q1: &UnitQuaternion<f64>, radius: f64) -> f64 {
    shift.norm() + turn_chord(q0, q1) * radius
}

/// The keys of the seed blocks of `watch` that may now miss a sphere pair within the skin (all
/// of them when `full`), `RECORDS_PER_TASK` records a task.
fn stale_seed_keys(
    watch: &mut Records,
    bodies: &Bodies,
    types: &[SeedType],
    full: bool,
) -> Vec<Key> {
    use rayon::prelude::*;
    (watch.hot.par_chunks_mut(RECORDS_PER_TASK))
        .zip(watch.cold.par_chunks(RECORDS_PER_TASK))
        .flat_map_iter(|(hot, cold)| stale_seed_blocks(bodies, types, hot, cold, full))
        .collect()
}

/// The keys of the wall blocks of `watch` whose wall moved half a skin (`wall_moved`) or whose
/// seed's path passed the record's limit, `RECORDS_PER_TASK` records a task (every seed is a
/// candidate of every plane and cylinder wall, so the records are a few per seed).
fn stale_wall_keys(watch: &Records, path: &[f64], wall_moved: &[bool]) -> Vec<Key> {
    use rayon::prelude::*;
    (watch.hot.par_chunks(RECORDS_PER_TASK))
        .flat_map_iter(|hot| {
            (hot.iter())
                .filter(|h| wall_moved[h.key.0 as usize] || path[h.key.1 as usize] > h.limit)
                .map(|h| h.key)
        })
        .collect()
}

/// The keys of the seed blocks among `hot` (with their poses `cold`) that may now miss a sphere
/// pair within the skin (all of them when `full`). A plain loop: the cheap test reads 16 bytes
/// of a record and two paths, and most records pass it.
fn stale_seed_blocks(
    bodies: &Bodies,
    types: &[SeedType],
    hot: &mut [Hot],
    cold: &[Pose],
    full: bool,
) -> Vec<Key> {
    let path = &bodies.path;
    let mut stale = Vec::new();
    for (h, w) in hot.iter_mut().zip(cold) {
        let paths = path[h.key.0 as usize] + path[h.key.1 as usize];
        if full || (paths > h.limit && seed_block_stale(bodies, types, h, w, paths)) {
            stale.push(h.key);
        }
    }
    stale
}

/// Whether the block of seed pair `w`, whose seeds' paths have grown past the cheap test's
/// limit to `path`, may now miss a sphere pair within the skin; when the exact test passes, the
/// cheap test's baseline moves to now.
#[inline(never)]
fn seed_block_stale(bodies: &Bodies, types: &[SeedType], h: &mut Hot, w: &Pose, path: f64) -> bool {
    let (a, b) = (h.key.0 as usize, h.key.1 as usize);
    let rho = types[bodies.seed_type[b] as usize].bounding_radius;
    let moved = w.at.moved(&bodies.relative_pose(a, b), rho);
    if moved > w.budget {
        return true;
    }
    h.limit = path + (w.budget - moved);
    false
}

/// Bring one kind of blocks up to date: the blocks of the `stale` keys are rebuilt, lost keys
/// dropped and added ones built (`change`). `build(key, old block)` searches one pair (pairs in
/// parallel); the results are then put in place one by one. Returns how many blocks were
/// built.
fn refresh_blocks<T, F>(
    watch: &mut Records,
    blocks: &mut BlockSet<T>,
    stale: Vec<Key>,
    change: &KeyChange,
    min_len: usize,
    build: F,
) -> usize
where
    T: Listed + Send + Sync,
    T::Since: Send + Sync,
    F: Fn((u32, u32), Option<&PairBlock<T>>) -> (Watch, Option<PairBlock<T>>) + Sync,
{
    use rayon::prelude::*;
    let mut jobs = stale;
    if !change.lost.is_empty() || !change.added.is_empty() {
        watch.apply(change);
        jobs.retain(|k| watch.contains(*k));
        jobs.extend_from_slice(&change.added);
        for &key in &change.lost {
            blocks.remove(key);
        }
    }
    if jobs.is_empty() {
        return 0;
    }
    let set = &*blocks;
    let built: Vec<(Watch, Option<PairBlock<T>>, bool)> = (jobs.par_iter().with_min_len(min_len))
        .map(|&k| {
            let old = set.get(k);
            let (w, new) = build(k, old);
            (w, new, old.is_some())
        })
        .collect();
    for (w, new, had) in built {
        watch.set(w);
        match (new, had) {
            (Some(b), true) => blocks.replace(b),
            (Some(b), false) => blocks.insert(b),
            (None, true) => {
                blocks.remove(w.key);
            }
            (None, false) => {}
        }
    }
    blocks.reorder_if_disordered();
    jobs.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_chord_is_the_largest_displacement_of_a_unit_point() {
        let axis = nalgebra::Unit::new_normalize(Vec3::new(0.3, -1.0, 0.5));
        let q0 = UnitQuaternion::from_euler_angles(0.4, -0.2, 1.1);
        for theta in [1e-6, 0.01, 0.5, 2.0, 3.1] {
            let q1 = q0 * UnitQuaternion::from_axis_angle(&axis, theta);
            let chord = turn_chord(&q0, &q1);
            // the point of unit distance perpendicular to the axis, in the body frame
            let p = axis.cross(&Vec3::x()).normalize();
            let moved = (q1 * p - q0 * p).norm();
            assert!(
                (chord - moved).abs() < 1e-12,
                "theta {theta}: {chord} vs {moved}"
            );
            assert!(chord <= theta + 1e-15 && (chord - 2.0 * (theta / 2.0).sin()).abs() < 1e-12);
            // the same turn written with the other sign of the quaternion
            let neg = UnitQuaternion::new_unchecked(-q1.into_inner());
            assert!((turn_chord(&q0, &neg) - chord).abs() < 1e-12);
        }
    }
}
