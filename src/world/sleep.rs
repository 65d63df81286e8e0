//! Skipping seeds at rest (`SleepOptions`).
//!
//! A seed that has been calm (centre and bounding sphere slower than `speed`) for `calm_time`
//! falls asleep: its velocity is set to zero and it is no longer integrated. The contacts of two
//! sleeping seeds, or of a sleeping seed and a still wall, keep their last force (no relative
//! motion: the Hertz-Mindlin springs would not change, the dampers give nothing). A sleeping
//! seed wakes when a touching seed moves faster than `speed`, or a moving wall touches it. A
//! woken seed counts as calm, so one touch does not wake a whole resting pile in a cascade;
//! it wakes its neighbours only once it moves.

use super::walls::WallState;
use super::World;
use crate::Vec3;

impl World {
    /// Update the calm counters, wake the sleepers a moving seed or wall touches, and put the
    /// seeds calm for long enough to sleep. Runs after the step's second half kick; sequential,
    /// so the result does not depend on the thread count.
    pub(crate) fn update_sleep(&mut self) {
        let s = self.options.sleep;
        if !(s.speed > 0.0) {
            return;
        }
        let needed = ((s.calm_time / self.dt).ceil() as u32).max(1);
        self.count_calm_steps(s.speed);
        self.wake_touched();
        let b = &mut self.bodies;
        for i in 0..b.pos.len() {
            if b.alive[i] && !b.asleep[i] && b.calm_steps[i] >= needed {
                b.asleep[i] = true;
                b.vel[i] = Vec3::zeros();
                b.ang_mom[i] = Vec3::zeros();
                b.omega[i] = Vec3::zeros();
            }
        }
    }

    /// Add one to the calm counter of every awake seed slower than `speed`, zero it otherwise.
    fn count_calm_steps(&mut self, speed: f64) {
        let b = &mut self.bodies;
        for i in 0..b.pos.len() {
            if !b.alive[i] || b.asleep[i] {
                continue;
            }
            let rho = self.seed_types[b.seed_type[i] as usize].bounding_radius;
            let calm = b.vel[i].norm() + b.omega[i].norm() * rho < speed;
            b.calm_steps[i] = if calm { b.calm_steps[i] + 1 } else { 0 };
        }
    }

    /// Wake every sleeping seed that touches a seed which moved this step (calm counter 0) or
    /// a moving wall.
    fn wake_touched(&mut self) {
        let b = &mut self.bodies;
        // a woken seed counts as calm (counter 1), so the order of the blocks does not matter
        fn wake(b: &mut super::Bodies, i: usize) {
            if b.asleep[i] {
                b.asleep[i] = false;
                b.calm_steps[i] = 1;
            }
        }
        let moved = |b: &super::Bodies, i: usize| !b.asleep[i] && b.calm_steps[i] == 0;
        for blk in self
            .contacts
            .seed_blocks
            .iter()
            .filter(|k| k.total.contacts > 0)
        {
            let (a, c) = (blk.key.0 as usize, blk.key.1 as usize);
            if moved(b, c) {
                wake(b, a);
            } else if moved(b, a) {
                wake(b, c);
            }
        }
        let still: Vec<bool> = (0..self.walls.len())
            .map(|w| WallState::of(&self.walls[w], &self.walls.pose[w], self.time).is_still())
            .collect();
        for blk in self
            .contacts
            .wall_blocks
            .iter()
            .filter(|k| k.total.contacts > 0)
        {
            if !still[blk.key.0 as usize] {
                wake(b, blk.key.1 as usize);
            }
        }
    }

    /// Seeds asleep now.
    pub fn sleeping_seeds(&self) -> usize {
        let b = &self.bodies;
        (0..b.pos.len())
            .filter(|&i| b.alive[i] && b.asleep[i])
            .count()
    }
}
