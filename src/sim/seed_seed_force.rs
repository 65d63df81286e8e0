//! Seed-seed contact force: the sphere pairs of one pair of bodies, tested in the first body's
//! frame, through the contact law (fine search and force of the seed-seed pair kind).

use crate::contact::fine_search::{sphere_gap, BlockTotal, BuiltPose, PairBlock, SpherePair};
use crate::contact::law::{contact_force, reduced, ContactInput};

use super::blowup::Partner;
use super::contact_loop::{add, Ctx, Summary};

/// A seed block's gaps are re-measured at the current pose once its near prefix held more than
/// this many pairs that did not touch: the prefix then shrinks to the pairs that touch, and one
/// measure of every pair of the block is repaid by the reads it saves in the steps after.
/// Measured on the LIGGGHTS scene: 0, 1, 2, 4 and 8 within the run-to-run noise, and about
/// 1.09x faster than re-measuring after a quarter skin of relative motion (one core).
const REBASE_WASTE: u32 = 2;

/// The sphere pairs of one body pair (a < b), summed. Only the near pairs (`PairBlock::near`)
/// are tested, each in a's frame (one rotation of b's sphere centre); only touching pairs go on
/// to the contact law.
pub(super) fn seed_block(c: &Ctx, blk: &mut PairBlock<SpherePair>, s: &mut Summary) -> BlockTotal {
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
        s.touch(
            delta,
            out.normal_force,
            c.frac * r_min,
            key.0,
            Partner::Seed(key.1),
            r_min,
        );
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
