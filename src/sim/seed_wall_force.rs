//! Seed-wall contact force: the spheres of one body against one wall at the wall's current
//! pose, through the contact law; the wall gets the reaction.

use crate::contact::fine_search::{BlockTotal, PairBlock, WallPair};
use crate::contact::law::{contact_force, ContactInput};
use crate::Vec3;

use super::blowup::Partner;
use super::contact_loop::{add, Ctx, Summary};

/// The sphere-wall pairs of one (wall, body) that may touch, summed; `torque_b` is the torque on
/// the wall about its current pivot.
pub(super) fn wall_block(c: &Ctx, blk: &mut PairBlock<WallPair>, s: &mut Summary) -> BlockTotal {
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
        s.touch(
            delta,
            out.normal_force,
            c.frac * r,
            key.1,
            Partner::Wall(key.0),
            r,
        );
    }
    t
}
