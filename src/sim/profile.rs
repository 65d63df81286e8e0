//! The time of each stage of a step (`step_profiled`): the same stages as `step`, timed with
//! `std::time::Instant` between them. `step` runs them with a timer that does nothing.

use std::time::Instant;

/// Seconds spent in each stage of the steps profiled so far, and what those steps saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// First half kick and drift (s).
    pub kick_drift: f64,
    /// Walls moved to their poses, and the factories (s).
    pub walls_factories: f64,
    /// Pair-list upkeep: paths, broad phase, stale check, block rebuilds (s).
    pub lists: f64,
    /// The wall states and the packed copy of the bodies the contact loops read (s).
    pub snapshot: f64,
    /// The seed-seed contact loop (s).
    pub seed_forces: f64,
    /// The seed-wall contact loop (s).
    pub wall_forces: f64,
    /// The block totals gathered into bodies and walls, with the second half kick (s).
    pub gather: f64,
    /// The crush rule, sleep update and finiteness check (s).
    pub checks: f64,
    /// Steps profiled.
    pub steps: u64,
    /// Touching sphere pairs (seed-seed plus seed-wall) summed over those steps.
    pub touching: u64,
}

impl PhaseTimes {
    /// The stages' names and times, in step order.
    pub fn phases(&self) -> [(&'static str, f64); 8] {
        [
            ("kick+drift", self.kick_drift),
            ("walls+factories", self.walls_factories),
            ("list upkeep", self.lists),
            ("snapshot", self.snapshot),
            ("seed-seed forces", self.seed_forces),
            ("seed-wall forces", self.wall_forces),
            ("gather+kick", self.gather),
            ("sleep+checks", self.checks),
        ]
    }

    /// Sum of the stages' times (s).
    pub fn total(&self) -> f64 {
        self.phases().iter().map(|(_, t)| t).sum()
    }

    /// Each stage's time per touching pair and step (ns), in step order, then the whole
    /// step's (`"step"`).
    pub fn ns_per_touching_pair(&self) -> Vec<(&'static str, f64)> {
        let pairs = self.touching.max(1) as f64;
        let mut v: Vec<_> = self
            .phases()
            .iter()
            .map(|&(n, s)| (n, s * 1e9 / pairs))
            .collect();
        v.push(("step", self.total() * 1e9 / pairs));
        v
    }
}

/// A stage of the step, as the timer sees it.
#[derive(Clone, Copy, Debug)]
pub(super) enum Stage {
    KickDrift,
    WallsFactories,
    Lists,
    Snapshot,
    SeedForces,
    WallForces,
    Gather,
    Checks,
}

/// What the step's stage sequence tells at the end of each stage.
pub(super) trait Timer {
    /// The stage `s` just ended.
    fn lap(&mut self, s: Stage);
    /// The step saw `touching` touching pairs.
    fn count(&mut self, touching: usize);
}

/// The timer of the plain step: nothing at all.
pub(super) struct NoTimer;

impl Timer for NoTimer {
    #[inline(always)]
    fn lap(&mut self, _: Stage) {}
    #[inline(always)]
    fn count(&mut self, _: usize) {}
}

/// The profiling timer: each lap adds the time since the previous one to its stage.
pub(super) struct Laps<'a> {
    times: &'a mut PhaseTimes,
    last: Instant,
}

impl<'a> Laps<'a> {
    /// Start timing into `times` now.
    pub(super) fn start(times: &'a mut PhaseTimes) -> Self {
        Laps {
            times,
            last: Instant::now(),
        }
    }
}

impl Timer for Laps<'_> {
    fn lap(&mut self, s: Stage) {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f64();
        self.last = now;
        let t = &mut *self.times;
        *match s {
            Stage::KickDrift => &mut t.kick_drift,
            Stage::WallsFactories => &mut t.walls_factories,
            Stage::Lists => &mut t.lists,
            Stage::Snapshot => &mut t.snapshot,
            Stage::SeedForces => &mut t.seed_forces,
            Stage::WallForces => &mut t.wall_forces,
            Stage::Gather => &mut t.gather,
            Stage::Checks => &mut t.checks,
        } += dt;
        if matches!(s, Stage::Checks) {
            t.steps += 1;
        }
    }

    fn count(&mut self, touching: usize) {
        self.times.touching += touching as u64;
    }
}
