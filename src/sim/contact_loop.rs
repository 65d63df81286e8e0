//! The parallel loop over the pair blocks (seed-seed and seed-wall): tasks of blocks in
//! order, prefetching, the packed body state the loops read, and the step's statistics.

use crate::contact::fine_search::{BlockTotal, Listed, PairBlock};
use crate::contact::law::{ContactOutput, PairCoefficients, RollingOptions};
use crate::world::walls::WallState;
use crate::world::{Bodies, SeedType, Wall};
use crate::Vec3;
use nalgebra::Matrix3;

use super::blowup::{Partner, Worst};

/// Blocks one parallel task evaluates in order.
const BLOCKS_PER_TASK: usize = 16;

/// How many blocks ahead the contact loop asks the cache for a block's records.
const PREFETCH_AHEAD: usize = 2;

/// What a run of blocks adds to a step's statistics, and its first contact deeper than allowed.
/// Reduced in slot order, so the same on any number of threads.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Summary {
    pub(super) contacts: usize,
    pub(super) max_overlap: f64,
    pub(super) max_normal_force: f64,
    pub(super) worst: Option<Worst>,
}

impl Summary {
    /// Count one touching pair of overlap `delta` and normal force `f_n`; `limit` is the deepest
    /// overlap allowed it, and `body` (touching `partner`) the body named if it goes deeper (the
    /// first one counts).
    #[inline]
    pub(super) fn touch(
        &mut self,
        delta: f64,
        f_n: f64,
        limit: f64,
        body: u32,
        partner: Partner,
        radius: f64,
    ) {
        self.max_overlap = self.max_overlap.max(delta);
        self.max_normal_force = self.max_normal_force.max(f_n);
        if delta > limit && self.worst.is_none() {
            self.worst = Some(Worst {
                body,
                partner,
                delta,
                radius,
            });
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
/// go; vacant slots (no pairs) are passed over. A total is written only when it changed: most
/// blocks out of reach stay at zero, and a write would dirty their lines.
pub(super) fn each_block<T: Listed + Send>(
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
                if blk.is_vacant() {
                    return;
                }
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
pub(super) struct BodySnap {
    /// Rotation body -> world.
    pub(super) rot: Matrix3<f64>,
    /// Centre of mass (m).
    pub(super) pos: Vec3,
    /// Velocity (m/s).
    pub(super) vel: Vec3,
    /// Angular velocity (rad/s).
    pub(super) omega: Vec3,
    /// Mass (kg).
    pub(super) mass: f64,
    /// Smallest principal inertia (kg m^2).
    pub(super) min_inertia: f64,
    /// Bounding radius of the clump (m).
    pub(super) rho: f64,
    /// Accumulated path (m).
    pub(super) path: f64,
    /// Skipped at rest (`SleepOptions`).
    pub(super) asleep: bool,
}

thread_local! {
    /// The step's packed copy of the body state, one per thread (taken for the step, so a step
    /// of another world on the same thread gets its own), kept to reuse its allocation.
    pub(super) static SNAPS: std::cell::Cell<Vec<BodySnap>> = const { std::cell::Cell::new(Vec::new()) };
}

/// The contact loops' view of every body (dead ones included, never listed).
pub(super) fn snapshot(b: &Bodies, types: &[SeedType], out: &mut Vec<BodySnap>) {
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
pub(super) struct Ctx<'a> {
    pub(super) snaps: &'a [BodySnap],
    pub(super) centers: &'a [Vec3],
    pub(super) radii: &'a [f64],
    pub(super) coeffs: &'a [PairCoefficients],
    pub(super) walls: &'a [Wall],
    pub(super) walls_now: &'a [WallState],
    /// Each wall's accumulated path (m).
    pub(super) wall_paths: &'a [f64],
    pub(super) rolling: RollingOptions,
    pub(super) dt: f64,
    pub(super) frac: f64,
}

/// Add one contact's output to a block total.
pub(super) fn add(t: &mut BlockTotal, out: &ContactOutput) {
    t.force += out.force;
    t.torque_a += out.torque_a;
    t.torque_b += out.torque_b;
    t.rolling_a += out.rolling_a;
    t.rolling_b += out.rolling_b;
    t.budget_a += out.rolling_limit_a;
    t.budget_b += out.rolling_limit_b;
    t.contacts += 1;
}
