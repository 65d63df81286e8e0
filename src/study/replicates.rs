//! Replicates of one repose configuration, differing only by seed, run several at a time and
//! summarised.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::schedule::runs_at_a_time;
use crate::clump::ClumpModel;
use crate::error::{Error, Result};
use crate::experiments::repose::{run_repose, Progress, ReposeConfig, ReposeResult};
use crate::measure::fit::mean_sd;

/// Replicates of one configuration (differing only by seed), summarised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReplicateSummary {
    /// Mean angle over views and replicates (deg).
    pub angle_deg: f64,
    /// Standard deviation of the replicate angles (deg); over views for a single run.
    pub angle_sd_deg: f64,
    /// Mean angle per view over replicates (deg).
    pub angles_by_view: Vec<f64>,
    /// Mean 3D-surface angle (deg).
    pub surface_angle_deg: f64,
    /// Seeds per run.
    pub seeds: usize,
    /// Seeds lost, summed over replicates.
    pub seeds_lost: usize,
    /// Steps, summed over replicates.
    pub steps: u64,
    /// Time step (s).
    pub time_step_s: f64,
    /// Simulated time, summed over replicates (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the whole set (s).
    pub wall_time_s: f64,
    /// Each replicate's result.
    pub replicates: Vec<ReposeResult>,
}

/// Run `replicates` runs with seeds `cfg.seed`, `cfg.seed + 1`, ..., `threads` at a time; each
/// writes into `out_dir/rep-K` when given.
pub fn run_replicates(
    cfg: &ReposeConfig,
    clump: &ClumpModel,
    replicates: usize,
    threads: usize,
    out_dir: Option<&Path>,
) -> Result<ReplicateSummary> {
    run_replicates_observed(cfg, clump, replicates, threads, out_dir, &|_, _| {})
}

/// [`run_replicates`], reporting each replicate's progress to `observe(k, progress)` (called
/// from the threads that run them).
pub fn run_replicates_observed(
    cfg: &ReposeConfig,
    clump: &ClumpModel,
    replicates: usize,
    threads: usize,
    out_dir: Option<&Path>,
    observe: &(dyn Fn(usize, &Progress) + Sync),
) -> Result<ReplicateSummary> {
    let start = Instant::now();
    let reps = runs_at_a_time(replicates, threads, |k| {
        let mut c = cfg.clone();
        c.seed = cfg.seed + k as u64;
        let dir = out_dir.map(|d| d.join(format!("rep-{k}")));
        run_repose(&c, clump, dir.as_deref(), &mut |p| observe(k, p)).map(|x| x.0)
    })?;
    let reps: Vec<ReposeResult> = reps.into_iter().collect::<Result<_>>()?;
    summarise(reps, start.elapsed().as_secs_f64())
}

/// Summarise replicate results.
pub fn summarise(reps: Vec<ReposeResult>, wall_time_s: f64) -> Result<ReplicateSummary> {
    let first = reps
        .first()
        .ok_or_else(|| Error::invalid("no replicates"))?;
    let angles: Vec<f64> = reps.iter().map(|r| r.angle_deg).collect();
    let (angle, sd) = mean_sd(&angles);
    let views = first.angles_by_view.len();
    let by_view = (0..views)
        .map(|k| mean_sd(&reps.iter().map(|r| r.angles_by_view[k]).collect::<Vec<_>>()).0)
        .collect();
    Ok(ReplicateSummary {
        angle_deg: angle,
        angle_sd_deg: if reps.len() > 1 {
            sd
        } else {
            first.angle_sd_deg
        },
        angles_by_view: by_view,
        surface_angle_deg: mean_sd(&reps.iter().map(|r| r.surface_angle_deg).collect::<Vec<_>>()).0,
        seeds: first.seeds,
        seeds_lost: reps.iter().map(|r| r.seeds_lost).sum(),
        steps: reps.iter().map(|r| r.steps).sum(),
        time_step_s: first.time_step_s,
        sim_time_s: reps.iter().map(|r| r.sim_time_s).sum(),
        wall_time_s,
        replicates: reps,
    })
}
