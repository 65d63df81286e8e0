//! Memory traffic: the bytes each stage of a step must at least move (a model counted from
//! the arrays and records it reads and writes), and the machine's bandwidth to set them
//! against (STREAM-like copy and triad over arrays far larger than the caches, and a triad
//! that stays in each core's L2). The engine bench and the hopper benchmark print both.

use std::mem::size_of;
use std::time::Instant;

use rayon::prelude::*;

use crate::contact::fine_search::{BlockTotal, Listed, PairBlock, SpherePair, WallPair};
use crate::world::World;

/// f64 elements of each STREAM array: 64 MiB, far beyond any cache of the machine.
const STREAM_LEN: usize = 8 << 20;

/// f64 elements of each in-cache triad array per thread: 3 x 128 KiB, inside a 1 MiB L2.
const CACHED_LEN: usize = 16 << 10;

/// Bytes of a `Vec3`, a quaternion, a 3x3 matrix.
const V: f64 = 24.0;
const Q: f64 = 32.0;
const M: f64 = 72.0;
/// Bytes of the contact loops' packed copy of one body (three cache lines).
const SNAP: f64 = 192.0;
/// Bytes of a cache line.
const LINE: f64 = 64.0;

/// Best copy and triad bandwidth (GB/s) over 5 runs on `threads` threads; STREAM's counting:
/// copy moves 16 bytes per element (read a, write c), triad 24 (read b and c, write a).
pub fn stream(threads: usize) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (mut a, b, mut c) = (
        vec![1.0f64; STREAM_LEN],
        vec![2.0f64; STREAM_LEN],
        vec![0.5f64; STREAM_LEN],
    );
    let part = STREAM_LEN / threads;
    let (mut copy, mut triad) = (0.0f64, 0.0f64);
    pool.install(|| {
        for _ in 0..5 {
            let t = Instant::now();
            c.par_chunks_mut(part)
                .zip(a.par_chunks(part))
                .for_each(|(c, a)| c.copy_from_slice(a));
            copy = copy.max(16.0 * STREAM_LEN as f64 / t.elapsed().as_secs_f64() / 1e9);
            let t = Instant::now();
            a.par_chunks_mut(part)
                .zip(b.par_chunks(part).zip(c.par_chunks(part)))
                .for_each(|(a, (b, c))| {
                    for k in 0..a.len() {
                        a[k] = b[k] + 3.0 * c[k];
                    }
                });
            triad = triad.max(24.0 * STREAM_LEN as f64 / t.elapsed().as_secs_f64() / 1e9);
        }
    });
    std::hint::black_box((&a, &c));
    (copy, triad)
}

/// Best triad bandwidth (GB/s, 24 bytes per element) over 5 runs of 1,000 sweeps of arrays that
/// stay in each core's L2 (`CACHED_LEN` per thread), on `threads` threads.
pub fn cached_triad(threads: usize) -> f64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let sweeps = 1000;
    let mut best = 0.0f64;
    pool.install(|| {
        for _ in 0..5 {
            let t = Instant::now();
            (0..threads).into_par_iter().for_each(|_| {
                let (mut a, b, c) = (
                    vec![1.0f64; CACHED_LEN],
                    vec![2.0f64; CACHED_LEN],
                    vec![0.5f64; CACHED_LEN],
                );
                for s in 0..sweeps {
                    let k = std::hint::black_box(s as f64 * 1e-9);
                    for i in 0..a.len() {
                        a[i] = b[i] + k * c[i];
                    }
                }
                std::hint::black_box(&a);
            });
            let bytes = 24.0 * (CACHED_LEN * threads * sweeps) as f64;
            best = best.max(bytes / t.elapsed().as_secs_f64() / 1e9);
        }
    });
    best
}

/// Bytes a contact loop moves over `blocks`: per block `fixed` (header and total) and its
/// packed bodies (`snaps[0]` when it tests pairs, `snaps[1]`, a cache line each, when passed
/// over), `per_tested` per tested pair and `per_touching` more per touching pair.
fn block_bytes<T: Listed>(
    blocks: &[PairBlock<T>],
    fixed: f64,
    snaps: [f64; 2],
    per_tested: f64,
    per_touching: f64,
) -> f64 {
    (blocks.iter())
        .map(|b| {
            let snap = if b.tested > 0 { snaps[0] } else { snaps[1] };
            fixed + snap + b.tested as f64 * per_tested + b.total.contacts as f64 * per_touching
        })
        .sum()
}

/// Bytes each stage must at least read and write in one step of `w` as it is now, in the
/// order of `PhaseTimes::phases`. The counting: every array element and record a stage reads
/// or writes, once, at its size (`V`, `Q`, `M` above); a record read at random costs at least
/// a cache line. Rebuilt blocks' searches, the broad phase and the factories are not counted
/// (they compute more than they move).
pub fn bytes_per_step(w: &World) -> [f64; 8] {
    let bodies = w.bodies.pos.len() as f64;
    let live = w.seed_count() as f64;
    let walls = w.walls.len() as f64;
    // kick and drift, per moving body: read force, torque, rolling, inertia, pos, vel, ang_mom
    // (7 V), budget and mass, the two flags, q; write pos, vel, ang_mom, omega (4 V), q, rot
    let kick = live * (7.0 * V + 18.0 + Q + 4.0 * V + Q + M);
    // list upkeep: each body's paths pass (read pos, q, last and reference poses, flag, type,
    // path; write path, last pose, resync flag); each candidate record of the stale check
    // (16 bytes) with the two bodies' paths; each wall record (16 bytes) with one path
    let paths = bodies * (3.0 * V + 3.0 * Q + 13.0 + 8.0 + V + Q + 1.0);
    let stale = w.candidate_pairs() as f64 * 32.0 + walls * live * 24.0;
    // snapshot: read rot, pos, vel, omega, mass, path, flag, type; write one packed copy
    let snapshot = bodies * (M + 3.0 * V + 21.0 + SNAP);
    let blk = size_of::<PairBlock<SpherePair>>() as f64;
    let pair = size_of::<SpherePair>() as f64;
    let total = size_of::<BlockTotal>() as f64;
    // seed blocks: the header, two packed bodies (a cache line each for a block passed over),
    // each tested pair (read, and written when touching) with two centres and radii, the total
    let seeds = block_bytes(
        &w.contacts.seed_blocks.slots,
        blk + total,
        [2.0 * SNAP, 2.0 * LINE],
        pair + 2.0 * (V + 8.0),
        pair,
    );
    let wblk = size_of::<PairBlock<WallPair>>() as f64;
    let wpair = size_of::<WallPair>() as f64;
    // wall blocks: as seed blocks, with one packed body and one sphere per tested pair
    let wall_forces = block_bytes(
        &w.contacts.wall_blocks.slots,
        wblk + total,
        [SNAP, LINE],
        wpair + V + 8.0,
        wpair,
    );
    // gather: the incidence (starts and entries) and one block total per entry; per body write
    // force, torque, rolling, budget, read and write vel and ang_mom, read rot, inertia, mass,
    // flags, write omega
    let entries =
        (w.contacts.seed_blocks.incidence.len() + w.contacts.wall_blocks.incidence.len()) as f64;
    let gather = entries * (4.0 + total)
        + bodies * (8.0 + 3.0 * V + 8.0 + 4.0 * V + M + V + 10.0 + V)
        + w.contacts.wall_blocks.len() as f64 * total;
    // checks: the finiteness sum reads pos, vel, ang_mom and the alive flag
    let checks = live * (3.0 * V + 1.0);
    [
        kick,
        0.0,
        paths + stale,
        snapshot,
        seeds,
        wall_forces,
        gather,
        checks,
    ]
}

/// The bytes each stage must at least move per touching pair and step, `touching` pairs a step
/// (`bytes_per_step` over them), in the order of `PhaseTimes::ns_per_touching_pair`: the
/// stages, then the whole step.
pub fn bytes_per_touching_pair(w: &World, touching: f64) -> Vec<f64> {
    let bytes = bytes_per_step(w);
    let per_pair = |b: f64| b / touching.max(1.0);
    let step = per_pair(bytes.iter().sum());
    bytes.iter().map(|&b| per_pair(b)).chain([step]).collect()
}
