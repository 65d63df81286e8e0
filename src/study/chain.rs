//! The paper's calibration chain on this engine, generic over how design points are evaluated:
//! Plackett-Burman screening -> choice of significant factors -> a steepest-ascent path that
//! follows this engine's own screening model toward the target until two successive points
//! bracket it -> a Box-Behnken design centred where the path crosses the target -> quadratic
//! fit -> the point of the target's solution surface nearest the design centre (re-centred once
//! if the target is outside the box) -> bootstrap intervals of the calibrated parameters ->
//! verification replicates on fresh seeds (and, optionally, on another clump).
//!
//! The evaluation is a closure `FnMut(&Request) -> Result<Vec<Vec<f64>>>` returning the
//! replicate responses of the requested runs; [`campaign_evaluator`] builds one that runs every
//! stage as a resumable [`campaign`](super::campaign) (one CSV per stage), so the repose
//! simulation plugs in as `Fn(Stage, &Point, replicate, seed) -> Result<Response>`.

use super::campaign::{self, mean_sd, CampaignConfig, Point, Response};
use super::doe::{
    self, optimise, Coding, DesignData, DesignKind, FactorCoding, ScreeningFit, SurfaceFit,
};
use super::uncertainty::{self, Bootstrap, BootstrapConfig};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The stages of the chain, as passed to the evaluator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Plackett-Burman screening runs.
    Screening,
    /// Steepest-ascent path.
    SteepestAscent,
    /// Box-Behnken response-surface runs.
    BoxBehnken,
    /// The Box-Behnken design re-centred once when the first did not reach the target.
    BoxBehnkenRecentred,
    /// Verification at the optimum (fresh seeds).
    Verification,
    /// The optimum on another clump, without re-tuning (fresh seeds).
    ClumpCheck,
}

impl Stage {
    /// Short name (file names, report).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Screening => "plackett_burman",
            Stage::SteepestAscent => "steepest_ascent",
            Stage::BoxBehnken => "box_behnken",
            Stage::BoxBehnkenRecentred => "box_behnken_recentred",
            Stage::Verification => "verification",
            Stage::ClumpCheck => "verification_other_clump",
        }
    }

    /// The stage of a short name ([`Stage::name`]).
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::all().into_iter().find(|s| s.name() == name)
    }

    /// Mixed into the campaign seed: 0 for the design stages, so that their replicates share
    /// seeds (common random numbers); others for the verification stages, whose seeds are
    /// used nowhere in the design.
    pub fn seed_salt(self) -> u64 {
        match self {
            Stage::Verification => 0x7665_7269_6679_0001,
            Stage::ClumpCheck => 0x7665_7269_6679_0002,
            _ => 0,
        }
    }

    /// Every stage, in chain order.
    pub fn all() -> [Stage; 6] {
        [
            Stage::Screening,
            Stage::SteepestAscent,
            Stage::BoxBehnken,
            Stage::BoxBehnkenRecentred,
            Stage::Verification,
            Stage::ClumpCheck,
        ]
    }
}

/// What the chain asks its evaluator for.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The stage.
    pub stage: Stage,
    /// Every planned point of the stage (a stage's file is checked against all of them).
    pub points: &'a [Point],
    /// The run ids wanted now, in the order of the answer.
    pub runs: &'a [u32],
    /// Replicates per run.
    pub replicates: u32,
}

/// A screening factor and its levels (paper Table 2).
#[derive(Debug, Clone, PartialEq)]
pub struct FactorSpec {
    /// Short name (`E`).
    pub name: String,
    /// Description (`static friction seed-seed`).
    pub description: String,
    /// Low level (coded -1).
    pub low: f64,
    /// Middle level (used for factors not carried past screening).
    pub middle: f64,
    /// High level (coded +1).
    pub high: f64,
    /// Physical bounds `[min, max]` the path and the designs stay within (infinite: none).
    pub bounds: [f64; 2],
}

impl FactorSpec {
    /// Read factor specs from a Table 2 layout CSV: `factor,name,low,middle,high[,unit]`.
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Vec<FactorSpec>> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::invalid(format!("factor table {}: {e}", path.display())))?;
        Self::from_csv_str(&text, &path.display().to_string())
    }

    /// Parse a Table 2 layout from text; `source` names it in messages.
    pub fn from_csv_str(text: &str, source: &str) -> Result<Vec<FactorSpec>> {
        let coding = Coding::from_csv_str(text, source)?;
        let t = crate::table::Table::parse(text, source)?;
        let nc = t.column("name");
        let descs: Vec<String> = (t.rows.iter())
            .map(|r| nc.map(|c| t.cell(r, c).to_string()).unwrap_or_default())
            .collect();
        Ok(coding
            .factors
            .iter()
            .zip(descs)
            .map(|(f, d)| FactorSpec {
                name: f.name.clone(),
                description: d,
                low: f.to_actual(-1.0),
                middle: f.to_actual(0.0),
                high: f.to_actual(1.0),
                bounds: [f64::NEG_INFINITY, f64::INFINITY],
            })
            .collect())
    }

    /// The screening coding (`low -> -1`, `high -> +1`).
    pub fn coding(&self) -> Result<FactorCoding> {
        FactorCoding::linear(self.name.clone(), self.low, self.high)
    }

    /// Half of the screening range (one coded unit), actual units.
    pub fn half_range(&self) -> f64 {
        0.5 * (self.high - self.low).abs()
    }

    /// Clamp an actual value into the physical bounds.
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.bounds[0], self.bounds[1])
    }

    /// Whether `v` lies inside the screening range (Table 2's low..high).
    pub fn in_screening_range(&self, v: f64) -> bool {
        let (a, b) = (self.low.min(self.high), self.low.max(self.high));
        v >= a - 1e-12 && v <= b + 1e-12
    }
}

/// How the significant factors are chosen after screening.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Keep factors whose contribution is at least this, %.
    pub min_contribution_pct: f64,
    /// Also keep factors with p below this (when the design leaves error d.o.f.).
    pub max_p: f64,
    /// Keep at most this many (largest contributions first).
    pub max_factors: usize,
}

impl Default for Selection {
    /// The paper keeps E, G, H: contributions 67.6, 9.0 and 2.8 %, the next being 1.7 %.
    fn default() -> Self {
        Selection {
            min_contribution_pct: 2.0,
            max_p: 0.05,
            max_factors: 3,
        }
    }
}

/// How the steepest-ascent path is laid out and when it stops.
#[derive(Debug, Clone, PartialEq)]
pub struct PathRule {
    /// Points at most in one direction (the start included).
    pub max_points: usize,
    /// Smallest step of the lead factor, coded (Table 2) units.
    pub min_step: f64,
    /// Largest step of the lead factor, coded (Table 2) units.
    pub max_step: f64,
    /// Points evaluated at a time (a pair fills two workers' replicates evenly).
    pub batch: usize,
    /// The path stops as stalled when this many successive points come no closer to the target
    /// than the best point before them, by one standard error of a point's mean (the lead
    /// factor's effect has saturated).
    pub stall_points: usize,
    /// Round path values to this many decimals, or not at all.
    pub decimals: Option<i32>,
}

impl Default for PathRule {
    /// At most 8 points each way; steps of 0.5..1 coded units of the lead factor (a smaller
    /// step moves a repose pile less than its replicate scatter); pairs; 3 decimals.
    fn default() -> Self {
        PathRule {
            max_points: 8,
            min_step: 0.5,
            max_step: 1.0,
            batch: 2,
            stall_points: 4,
            decimals: Some(3),
        }
    }
}

/// Smallest Box-Behnken half-range of a factor, in its Table 2 coded units.
pub const MIN_BBD_HALF_RANGE: f64 = 0.5;

/// Settings of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainConfig {
    /// Screening factors and levels (Table 2), with their physical bounds.
    pub factors: Vec<FactorSpec>,
    /// Target response (the physical angle of repose, 24.57 deg).
    pub target: f64,
    /// Standard uncertainty of the target (0 when the measurement gives none).
    pub target_sd: f64,
    /// Factor selection rule.
    pub selection: Selection,
    /// Calibrate exactly these factors instead of the screening's choice (the screening still
    /// runs and is reported); at least 3 for the Box-Behnken design.
    pub factors_to_calibrate: Option<Vec<String>>,
    /// The steepest-ascent path.
    pub path: PathRule,
    /// Centre points of the Box-Behnken design (paper: 5).
    pub centre_points: usize,
    /// Grid lines per axis when sampling the target's solution set.
    pub resolution: usize,
    /// Name of the response (report, fits).
    pub response: String,
    /// Replicates per design point (paper: 3).
    pub replicates: u32,
    /// Verification replicates at the optimum.
    pub verification_replicates: u32,
    /// Replicates of the optimum on another clump (0: not run).
    pub clump_check_replicates: u32,
    /// The bootstrap of the calibrated parameters.
    pub bootstrap: BootstrapConfig,
    /// What the clump check runs on (report text).
    pub clump_check_label: String,
}

impl ChainConfig {
    /// The paper's settings for the given factors and target (3 replicates, 5 BBD centre
    /// points), with 6 verification replicates and no clump check.
    pub fn paper(factors: Vec<FactorSpec>, target: f64) -> Self {
        ChainConfig {
            factors,
            target,
            target_sd: 0.0,
            selection: Selection::default(),
            factors_to_calibrate: None,
            path: PathRule::default(),
            centre_points: 5,
            resolution: 101,
            response: "angle_deg".into(),
            replicates: 3,
            verification_replicates: 6,
            clump_check_replicates: 0,
            bootstrap: BootstrapConfig::default(),
            clump_check_label: String::new(),
        }
    }
}

/// Responses of the points of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageRuns {
    /// Design points, actual units (all screening factors).
    pub points: Vec<Point>,
    /// Coded settings of the factors the stage varies.
    pub coded: Vec<Vec<f64>>,
    /// Replicate responses per point.
    pub replicates: Vec<Vec<f64>>,
    /// Mean response per point.
    pub means: Vec<f64>,
}

impl StageRuns {
    fn push(&mut self, p: Point, coded: Vec<f64>, reps: Vec<f64>) {
        self.means.push(mean_sd(&reps).0);
        self.points.push(p);
        self.coded.push(coded);
        self.replicates.push(reps);
    }

    fn empty() -> Self {
        StageRuns {
            points: vec![],
            coded: vec![],
            replicates: vec![],
            means: vec![],
        }
    }
}

/// The steepest-ascent path as run.
#[derive(Debug, Clone)]
pub struct PathResult {
    /// The points in walking order (coded: Table 2 units of the selected factors).
    pub runs: StageRuns,
    /// Path index of each point (0 the design centre; negative: walked backward).
    pub index: Vec<i32>,
    /// Direction of one step, coded units per factor (the lead factor's entry is +-1).
    pub direction: Vec<f64>,
    /// Step of the lead factor, coded units.
    pub step: f64,
    /// The lead factor (largest first-order coefficient).
    pub lead: String,
    /// First-order model of the screening: intercept and coefficient per selected factor.
    pub first_order: (f64, Vec<f64>),
    /// Positions in `runs` of the two successive points that bracket the target.
    pub bracket: Option<(usize, usize)>,
    /// Where the path crosses the target (linear between the bracket), actual units.
    pub crossing: Vec<f64>,
    /// Selected factors that left Table 2's range on the path, with their extreme values.
    pub left_screening_range: Vec<(String, f64)>,
}

/// Mean, sample sd, count and 95 % half-width (t interval) of replicates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Count.
    pub n: usize,
    /// Half-width of the 95 % confidence interval of the mean, `t(0.975, n-1) sd / sqrt(n)`.
    pub ci95: f64,
}

impl Summary {
    /// Summarise replicates.
    pub fn of(v: &[f64]) -> Summary {
        let (mean, sd, n) = mean_sd(v);
        let ci95 = if n > 1 {
            doe::fit::t_quantile_upper(0.025, n - 1) * sd / (n as f64).sqrt()
        } else {
            f64::NAN
        };
        Summary { mean, sd, n, ci95 }
    }
}

/// Everything the chain found, stage by stage.
#[derive(Debug, Clone)]
pub struct ChainResult {
    /// Screening runs (coded = Table 2 coding of all factors).
    pub screening: StageRuns,
    /// Main effects of the screening.
    pub screening_fit: ScreeningFit,
    /// Factors carried on, in Table 2 order.
    pub selected: Vec<String>,
    /// The steepest-ascent path.
    pub path: PathResult,
    /// BBD coding of the selected factors (the final design's).
    pub coding: Coding,
    /// Box-Behnken runs (the final design's).
    pub bbd: StageRuns,
    /// The first design's coding and runs when the design was re-centred.
    pub first_bbd: Option<(Coding, StageRuns)>,
    /// Quadratic fit with ANOVA (Table 8, Eq 11).
    pub surface: SurfaceFit,
    /// Solution of `model = target` in the BBD box.
    pub solution: optimise::TargetSolution,
    /// The chosen optimum (all factors, actual units).
    pub optimum: Point,
    /// The chosen optimum of the selected factors, coded.
    pub optimum_coded: Vec<f64>,
    /// Bootstrap intervals of the calibrated parameters (absent when the target is not reached).
    pub bootstrap: Option<Bootstrap>,
    /// Verification replicates at the optimum.
    pub verification: Vec<f64>,
    /// Their summary.
    pub verification_summary: Summary,
    /// Replicates of the optimum on another clump (empty when not run).
    pub clump_check: Vec<f64>,
    /// Simulations run or resumed over the whole chain.
    pub runs: usize,
    /// Choices made along the way (why factors were kept, bounds met, designs re-centred...).
    pub notes: Vec<String>,
}

/// Build a point (run id `run`) with all factors at their middle, then `set` applied.
fn point(specs: &[FactorSpec], run: u32, set: &[(String, f64)]) -> Point {
    let factors = specs
        .iter()
        .map(|s| {
            let v = set
                .iter()
                .find(|(n, _)| *n == s.name)
                .map_or(s.middle, |p| p.1);
            (s.name.clone(), v)
        })
        .collect();
    Point::new(run, factors)
}

/// Ask the evaluator for `runs` of `points` and check the shape of the answer.
fn ask<E>(
    eval: &mut E,
    stage: Stage,
    points: &[Point],
    runs: &[u32],
    replicates: u32,
) -> Result<Vec<Vec<f64>>>
where
    E: FnMut(&Request) -> Result<Vec<Vec<f64>>>,
{
    let out = eval(&Request {
        stage,
        points,
        runs,
        replicates,
    })?;
    if out.len() != runs.len() || out.iter().any(|r| r.is_empty()) {
        return Err(Error::invalid(format!(
            "{}: the evaluator returned {} results for {} runs (each needs at least one value)",
            stage.name(),
            out.len(),
            runs.len()
        )));
    }
    Ok(out)
}

/// Evaluate every point of a stage.
fn evaluate<E>(
    eval: &mut E,
    stage: Stage,
    points: Vec<Point>,
    coded: Vec<Vec<f64>>,
    replicates: u32,
) -> Result<StageRuns>
where
    E: FnMut(&Request) -> Result<Vec<Vec<f64>>>,
{
    let runs: Vec<u32> = points.iter().map(|p| p.run).collect();
    let reps = ask(eval, stage, &points, &runs, replicates)?;
    let mut s = StageRuns::empty();
    for ((p, c), r) in points.into_iter().zip(coded).zip(reps) {
        s.push(p, c, r);
    }
    Ok(s)
}

/// Choose the factors to carry on: by contribution (and p), at most `max_factors`, at least 3
/// (the smallest Box-Behnken design); returns the names in Table 2 order and notes.
pub fn select_factors(fit: &ScreeningFit, rule: &Selection) -> (Vec<String>, Vec<String>) {
    let mut by_contrib: Vec<&String> = fit.factors.iter().collect();
    by_contrib.sort_by(|a, b| fit.contribution_pct[*b].total_cmp(&fit.contribution_pct[*a]));
    let p = |f: &str| fit.p.as_ref().map_or(1.0, |p| p[f]);
    let mut keep: Vec<&String> = by_contrib
        .iter()
        .copied()
        .filter(|f| fit.contribution_pct[*f] >= rule.min_contribution_pct || p(f) < rule.max_p)
        .take(rule.max_factors.max(3))
        .collect();
    let mut notes = vec![format!(
        "kept {} (contribution >= {} % or p < {})",
        keep.iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        rule.min_contribution_pct,
        rule.max_p
    )];
    for f in &by_contrib {
        if keep.len() >= 3 {
            break;
        }
        if !keep.contains(f) {
            keep.push(f);
            notes.push(format!(
                "added {f} (next largest contribution): a Box-Behnken design needs 3 factors"
            ));
        }
    }
    let names = fit
        .factors
        .iter()
        .filter(|f| keep.contains(f))
        .cloned()
        .collect();
    (names, notes)
}

/// Round to `d` decimals, halves away from zero (after removing float noise: 0.39 + 3 x 0.055
/// is 0.55499999..., printed by the paper as 0.56).
pub fn round_to(v: f64, d: Option<i32>) -> f64 {
    d.map_or(v, |d| {
        let s = 10f64.powi(d);
        ((v * s * 1e6).round() / 1e6).round() / s
    })
}

/// The steepest-ascent direction toward `target` from the screening's first-order model
/// `y = b0 + sum b_i x_i` (coded Table 2 units; `b_i` = effect / 2): the step of factor `i` is
/// `sign * b_i / |b_lead|` (Montgomery, Design and Analysis of Experiments, §11.2), with `sign`
/// toward the target from the design mean; and the step of the lead factor: half the first-order
/// model's distance to the target, within `[min_step, max_step]`.
pub fn path_direction(
    b0: f64,
    b: &[f64],
    target: f64,
    rule: &PathRule,
) -> Result<(Vec<f64>, f64, usize)> {
    let lead = (0..b.len())
        .max_by(|&i, &j| b[i].abs().total_cmp(&b[j].abs()))
        .ok_or_else(|| Error::invalid("steepest ascent: no factors"))?;
    let bl = b[lead].abs();
    if !(bl > 0.0) {
        return Err(Error::invalid(
            "steepest ascent: the screening found no effect to follow",
        ));
    }
    let sign = if target >= b0 { 1.0 } else { -1.0 };
    let direction: Vec<f64> = b.iter().map(|bi| sign * bi / bl).collect();
    // response change per coded unit of the lead factor along the direction
    let rate: f64 = b
        .iter()
        .zip(&direction)
        .map(|(bi, di)| bi * di)
        .sum::<f64>()
        .abs();
    let distance = (target - b0).abs() / rate;
    let step = (0.5 * distance).clamp(rule.min_step, rule.max_step);
    Ok((direction, step, lead))
}

/// Run id of path index `k` (0, 1, 2... forward: runs 1, 2, 3...; -1, -2... backward: 101, 102...).
fn path_run(k: i32) -> u32 {
    if k >= 0 {
        k as u32 + 1
    } else {
        100 + k.unsigned_abs()
    }
}

/// Walk the path toward the target until two successive points bracket it.
fn steepest_ascent<E>(
    eval: &mut E,
    config: &ChainConfig,
    sel: &[&FactorSpec],
    fit: &ScreeningFit,
    notes: &mut Vec<String>,
) -> Result<PathResult>
where
    E: FnMut(&Request) -> Result<Vec<Vec<f64>>>,
{
    let rule = &config.path;
    let b: Vec<f64> = sel.iter().map(|s| 0.5 * fit.effects[&s.name]).collect();
    let b0 = fit.mean;
    let (direction, step, lead) = path_direction(b0, &b, config.target, rule)?;
    let m = rule.max_points.max(2) as i32;
    let at = |k: i32| -> (Vec<(String, f64)>, Vec<f64>) {
        let set: Vec<(String, f64)> = sel
            .iter()
            .zip(&direction)
            .map(|(s, d)| {
                let coded = f64::from(k) * step * d;
                let v = s.clamp(round_to(s.middle + coded * s.half_range(), rule.decimals));
                (s.name.clone(), v)
            })
            .collect();
        let coded = sel
            .iter()
            .zip(&set)
            .map(|(s, (_, v))| (v - s.middle) / s.half_range())
            .collect();
        (set, coded)
    };
    let planned: Vec<Point> = (-(m - 1)..m)
        .map(|k| point(&config.factors, path_run(k), &at(k).0))
        .collect();
    let mut runs = StageRuns::empty();
    let mut index = vec![];
    let run_batch = |eval: &mut E, ks: &[i32], runs: &mut StageRuns, index: &mut Vec<i32>| {
        let ids: Vec<u32> = ks.iter().map(|&k| path_run(k)).collect();
        let reps = ask(
            eval,
            Stage::SteepestAscent,
            &planned,
            &ids,
            config.replicates,
        )?;
        for (&k, r) in ks.iter().zip(reps) {
            let (set, coded) = at(k);
            runs.push(point(&config.factors, path_run(k), &set), coded, r);
            index.push(k);
        }
        Ok::<(), Error>(())
    };
    let t = config.target;
    let batch = rule.batch.max(1) as i32;
    // forward from the centre, one batch
    let first: Vec<i32> = (0..batch.min(m)).collect();
    run_batch(eval, &first, &mut runs, &mut index)?;
    let sign = if t >= b0 { 1.0 } else { -1.0 };
    let forward = (t - runs.means[0]) * sign > 0.0;
    if !forward {
        notes.push(format!(
            "the centre gave {:.2}, beyond the target on the side the screening mean ({b0:.2}) did not predict: the path walks backward",
            runs.means[0]
        ));
    }
    // walking order: forward 0, 1, 2...; backward 0, -1, -2...
    let order = |runs: &StageRuns, index: &[i32]| -> Vec<usize> {
        let mut o: Vec<usize> = (0..index.len())
            .filter(|&i| {
                if forward {
                    index[i] >= 0
                } else {
                    index[i] <= 0
                }
            })
            .collect();
        o.sort_by_key(|&i| index[i].abs());
        let _ = runs;
        o
    };
    let find_bracket = |runs: &StageRuns, o: &[usize]| {
        o.windows(2)
            .find(|w| (runs.means[w[0]] - t) * (runs.means[w[1]] - t) <= 0.0)
            .map(|w| (w[0], w[1]))
    };
    let mut bracket = find_bracket(&runs, &order(&runs, &index));
    let mut next = if forward { batch } else { -1 };
    while bracket.is_none() && next.abs() < m {
        let ks: Vec<i32> = (0..batch)
            .map(|i| if forward { next + i } else { next - i })
            .filter(|k| k.abs() < m)
            .collect();
        // stop when every factor is held at a bound (the new points repeat the last)
        let last = order(&runs, &index).last().copied();
        if let Some(l) = last {
            if at(ks[0]).0 == at(index[l]).0 {
                notes.push(format!(
                    "the path stopped at index {}: every factor is held at a physical bound",
                    index[l]
                ));
                break;
            }
        }
        run_batch(eval, &ks, &mut runs, &mut index)?;
        next = if forward { next + batch } else { next - batch };
        bracket = find_bracket(&runs, &order(&runs, &index));
        let o = order(&runs, &index);
        let miss = |i: usize| (runs.means[o[i]] - t).abs();
        let n = rule.stall_points.max(2);
        if bracket.is_none() && o.len() > n {
            // progress is a point closer than the best before it by a standard error of a mean
            let var = runs
                .replicates
                .iter()
                .map(|r| mean_sd(r).1.powi(2) / r.len() as f64)
                .sum::<f64>()
                / runs.replicates.len() as f64;
            let margin = var.sqrt();
            let best_before = (0..o.len() - n).map(miss).fold(f64::INFINITY, f64::min);
            if (o.len() - n..o.len()).all(|i| miss(i) >= best_before - margin) {
                notes.push(format!(
                    "the path stalled: {n} successive points came no closer to the target than an earlier one by {margin:.3} (a standard error of a mean): the lead factor's effect has saturated; a path led by other factors may reach it (--factors)"
                ));
                break;
            }
        }
    }
    let crossing: Vec<f64> = match bracket {
        Some((a, c)) => {
            let (ya, yc) = (runs.means[a], runs.means[c]);
            let f = if (yc - ya).abs() > 0.0 {
                (t - ya) / (yc - ya)
            } else {
                0.5
            };
            sel.iter()
                .map(|s| {
                    let (va, vc) = (runs.points[a].get(&s.name), runs.points[c].get(&s.name));
                    let (va, vc) = (va.unwrap_or(s.middle), vc.unwrap_or(s.middle));
                    va + f * (vc - va)
                })
                .collect()
        }
        None => {
            let best = (0..runs.means.len())
                .min_by(|&i, &j| {
                    (runs.means[i] - t)
                        .abs()
                        .total_cmp(&(runs.means[j] - t).abs())
                })
                .unwrap_or(0);
            notes.push(format!(
                "the path did not bracket the target within {} points: the design is centred on its point nearest the target (index {})",
                rule.max_points, index[best]
            ));
            sel.iter()
                .map(|s| runs.points[best].get(&s.name).unwrap_or(s.middle))
                .collect()
        }
    };
    let mut left = vec![];
    for s in sel {
        let vals = runs.points.iter().filter_map(|p| p.get(&s.name));
        let outside: Vec<f64> = vals.filter(|v| !s.in_screening_range(*v)).collect();
        if let Some(v) = outside
            .iter()
            .copied()
            .max_by(|a, b| (a - s.middle).abs().total_cmp(&(b - s.middle).abs()))
        {
            left.push((s.name.clone(), v));
        }
    }
    if !left.is_empty() {
        notes.push(format!(
            "the path left Table 2's ranges (within the physical bounds): {}",
            left.iter()
                .map(|(n, v)| format!("{n} reached {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(PathResult {
        runs,
        index,
        direction,
        step,
        lead: sel[lead].name.clone(),
        first_order: (b0, b),
        bracket,
        crossing,
        left_screening_range: left,
    })
}

/// The Box-Behnken coding centred on `centre` (actual units) with half-ranges `half`, shifted
/// (and if need be shrunk) to stay within each factor's physical bounds; levels rounded to
/// `decimals`.
pub fn centred_coding(
    sel: &[&FactorSpec],
    centre: &[f64],
    half: &[f64],
    decimals: Option<i32>,
) -> Result<Coding> {
    let factors = sel
        .iter()
        .zip(centre.iter().zip(half))
        .map(|(s, (&c, &h))| {
            let [lo, hi] = s.bounds;
            let h = h.min(0.5 * (hi - lo));
            let c = c.clamp(lo + h, hi - h);
            let (a, b) = (round_to(c - h, decimals), round_to(c + h, decimals));
            FactorCoding::linear(s.name.clone(), a, b)
        })
        .collect::<Result<_>>()?;
    Ok(Coding { factors })
}

/// Fit a stage's coded design and mean responses as a design of `kind`.
fn fit_stage(
    kind: DesignKind,
    factors: &[String],
    config: &ChainConfig,
    runs: &StageRuns,
) -> Result<doe::Fit> {
    let data = DesignData::new(
        factors.to_vec(),
        config.response.as_str(),
        runs.coded.clone(),
        runs.means.clone(),
    )?;
    doe::fit_design(kind, &data)
}

/// Run one Box-Behnken design on `coding` and fit the quadratic.
fn box_behnken<E>(
    eval: &mut E,
    config: &ChainConfig,
    stage: Stage,
    selected: &[String],
    coding: &Coding,
) -> Result<(StageRuns, SurfaceFit)>
where
    E: FnMut(&Request) -> Result<Vec<Vec<f64>>>,
{
    let design = doe::box_behnken(selected.len(), config.centre_points)?;
    let pts = design
        .points
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let set: Vec<(String, f64)> =
                selected.iter().cloned().zip(coding.to_actual(x)).collect();
            point(&config.factors, i as u32 + 1, &set)
        })
        .collect();
    let runs = evaluate(eval, stage, pts, design.points.clone(), config.replicates)?;
    let surface = match fit_stage(DesignKind::BoxBehnken, selected, config, &runs)? {
        doe::Fit::Surface(f) => f,
        doe::Fit::Screening(_) => unreachable!("BBD fits are surface fits"),
    };
    Ok((runs, surface))
}

/// Solve the fitted quadratic for the target in the unit box, nearest the centre.
fn solve(
    surface: &SurfaceFit,
    coding: &Coding,
    config: &ChainConfig,
) -> Result<optimise::TargetSolution> {
    let bx = optimise::CodedBox::unit(coding.factors.len());
    optimise::solve_target(
        &surface.model,
        config.target,
        &bx,
        &bx.centre(),
        Some(coding),
        config.resolution,
    )
}

/// Run the whole chain; `eval` returns the replicate responses of the requested runs.
pub fn calibrate<E>(config: &ChainConfig, mut eval: E) -> Result<ChainResult>
where
    E: FnMut(&Request) -> Result<Vec<Vec<f64>>>,
{
    let specs = &config.factors;
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    let mut notes = vec![];

    // 1. Plackett-Burman screening on Table 2's coding
    let pb_coding = Coding {
        factors: specs
            .iter()
            .map(FactorSpec::coding)
            .collect::<Result<_>>()?,
    };
    let pb = doe::plackett_burman(specs.len())?;
    let pts = pb
        .points
        .iter()
        .enumerate()
        .map(|(i, x)| {
            Point::new(
                i as u32 + 1,
                names.iter().cloned().zip(pb_coding.to_actual(x)).collect(),
            )
        })
        .collect();
    let screening = evaluate(
        &mut eval,
        Stage::Screening,
        pts,
        pb.points.clone(),
        config.replicates,
    )?;
    let screening_fit = match fit_stage(DesignKind::PlackettBurman, &names, config, &screening)? {
        doe::Fit::Screening(f) => f,
        doe::Fit::Surface(_) => unreachable!("PB fits are screening fits"),
    };

    // 2. significant factors
    let (mut selected, sel_notes) = select_factors(&screening_fit, &config.selection);
    notes.extend(sel_notes);
    if let Some(forced) = &config.factors_to_calibrate {
        if forced.len() < 3 || forced.iter().any(|f| !names.contains(f)) {
            return Err(Error::OutOfRange {
                field: "factors to calibrate".into(),
                value: forced.join(","),
                range: format!("3 or more of {}", names.join(", ")),
            });
        }
        notes.push(format!(
            "calibrating {} as asked (the screening's own choice: {})",
            forced.join(", "),
            selected.join(", ")
        ));
        selected = names
            .iter()
            .filter(|n| forced.contains(n))
            .cloned()
            .collect();
    }
    let sel: Vec<&FactorSpec> = selected
        .iter()
        .map(|n| {
            specs
                .iter()
                .find(|s| &s.name == n)
                .expect("selected from specs")
        })
        .collect();

    // 3. steepest ascent toward the target until it is bracketed
    let path = steepest_ascent(&mut eval, config, &sel, &screening_fit, &mut notes)?;

    // 4. Box-Behnken centred on the crossing; half-range: each factor's path step, at least
    //    half a Table 2 unit (the paper's Table 3 spans about that)
    let half: Vec<f64> = sel
        .iter()
        .zip(&path.direction)
        .map(|(s, d)| (path.step * d.abs()).max(MIN_BBD_HALF_RANGE) * s.half_range())
        .collect();
    let mut coding = centred_coding(&sel, &path.crossing, &half, config.path.decimals)?;
    let (mut bbd, mut surface) =
        box_behnken(&mut eval, config, Stage::BoxBehnken, &selected, &coding)?;
    let mut solution = solve(&surface, &coding, config)?;
    let mut first_bbd = None;
    if !solution.reachable {
        let closest = solution
            .closest
            .as_ref()
            .expect("unreachable has a closest point");
        let xc: Vec<f64> = selected.iter().map(|n| closest.coded[n]).collect();
        let centre = coding.to_actual(&xc);
        notes.push(format!(
            "the first design's model ({:.2}..{:.2}) did not reach the target inside its box: re-centred once on its closest point",
            solution.model_range[0], solution.model_range[1]
        ));
        let c2 = centred_coding(&sel, &centre, &half, config.path.decimals)?;
        let (b2, s2) = box_behnken(
            &mut eval,
            config,
            Stage::BoxBehnkenRecentred,
            &selected,
            &c2,
        )?;
        first_bbd = Some((
            std::mem::replace(&mut coding, c2),
            std::mem::replace(&mut bbd, b2),
        ));
        surface = s2;
        solution = solve(&surface, &coding, config)?;
    }

    // 5. the point of the solution surface nearest the design centre
    let chosen = match (&solution.nearest, &solution.closest) {
        (Some(n), _) => n,
        (None, Some(c)) => {
            notes.push(format!(
                "target {} not reached in the design box (model range {:.3}..{:.3}): using the closest point",
                config.target, solution.model_range[0], solution.model_range[1]
            ));
            c
        }
        (None, None) => return Err(Error::invalid("optimisation found no point")),
    };
    let optimum_coded: Vec<f64> = selected.iter().map(|n| chosen.coded[n]).collect();
    let set: Vec<(String, f64)> = selected
        .iter()
        .cloned()
        .zip(coding.to_actual(&optimum_coded))
        .collect();
    let optimum = point(specs, 1, &set);

    // 6. uncertainty of the calibrated parameters
    let bootstrap = if solution.reachable {
        let mut bc = config.bootstrap.clone();
        bc.target_sd = config.target_sd;
        Some(uncertainty::bootstrap_pick(
            &bbd.coded,
            &bbd.means,
            &coding,
            config.target,
            &bc,
        )?)
    } else {
        None
    };

    // 7. verification on fresh seeds, and on another clump
    let ver = ask(
        &mut eval,
        Stage::Verification,
        std::slice::from_ref(&optimum),
        &[optimum.run],
        config.verification_replicates,
    )?;
    let verification = ver[0].clone();
    let clump_check = if config.clump_check_replicates > 0 {
        ask(
            &mut eval,
            Stage::ClumpCheck,
            std::slice::from_ref(&optimum),
            &[optimum.run],
            config.clump_check_replicates,
        )?
        .remove(0)
    } else {
        vec![]
    };
    let count = |s: &StageRuns| s.replicates.iter().map(Vec::len).sum::<usize>();
    let runs = count(&screening)
        + count(&path.runs)
        + count(&bbd)
        + first_bbd.as_ref().map_or(0, |(_, b)| count(b))
        + verification.len()
        + clump_check.len();
    Ok(ChainResult {
        verification_summary: Summary::of(&verification),
        verification,
        clump_check,
        screening,
        screening_fit,
        selected,
        path,
        coding,
        bbd,
        first_bbd,
        surface,
        solution,
        optimum,
        optimum_coded,
        bootstrap,
        runs,
        notes,
    })
}

/// Runs and their summed wall time, as counted by [`campaign_evaluator`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Runs finished (run now or resumed from a stage's file).
    pub runs: usize,
    /// Sum of the runs' wall times, s (as recorded in the stage files).
    pub run_time_s: f64,
}

/// An evaluator that runs each stage as a resumable campaign in `dir/<stage>.csv` (each stage's
/// runs numbered from 1) and returns the replicates of response `config.responses[0]`; the
/// campaign seed of a stage is `config.seed` mixed with [`Stage::seed_salt`]. Every run's wall
/// time is added to `tally`.
pub fn campaign_evaluator<'a, S>(
    dir: &'a Path,
    config: &'a CampaignConfig,
    tally: &'a Mutex<Tally>,
    simulate: S,
) -> impl FnMut(&Request) -> Result<Vec<Vec<f64>>> + 'a
where
    S: Fn(Stage, &Point, u32, u64) -> Result<Response> + Sync + 'a,
{
    move |req: &Request| {
        let csv = stage_csv(dir, req.stage);
        let cc = stage_config(config, req);
        let out = campaign::run_campaign_part(req.points, req.runs, &cc, &csv, |p, r, s| {
            simulate(req.stage, p, r, s)
        })?;
        if !out.complete {
            return Err(Error::invalid(format!(
                "{}: campaign stopped before the end",
                req.stage.name()
            )));
        }
        Ok(answer(req, &out.records, tally))
    }
}

/// The campaign config of a stage: `config` with the request's replicates and the stage's seed
/// ([`Stage::seed_salt`] mixed into the campaign seed).
pub fn stage_config(config: &CampaignConfig, req: &Request) -> CampaignConfig {
    CampaignConfig {
        replicates: req.replicates,
        seed: config.seed ^ req.stage.seed_salt(),
        ..config.clone()
    }
}

/// The file of a stage's campaign in `dir`.
pub fn stage_csv(dir: &Path, stage: Stage) -> PathBuf {
    dir.join(format!("{}.csv", stage.name()))
}

/// The evaluator's answer to `req` from finished records: the replicates of the first response
/// per requested run; every record used is added to `tally`.
fn answer(req: &Request, records: &[campaign::Record], tally: &Mutex<Tally>) -> Vec<Vec<f64>> {
    let mut by_run: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
    let mut t = tally.lock().unwrap_or_else(|e| e.into_inner());
    for r in records
        .iter()
        .filter(|r| req.runs.contains(&r.run) && r.replicate < req.replicates)
    {
        by_run.entry(r.run).or_default().push(r.responses[0]);
        t.runs += 1;
        t.run_time_s += r.wall_time_s;
    }
    req.runs
        .iter()
        .map(|id| by_run.remove(id).unwrap_or_default())
        .collect()
}

/// A run the chain asked for that is not in its stage's file yet.
#[derive(Debug, Clone, PartialEq)]
pub struct PendingRun {
    /// The stage.
    pub stage: Stage,
    /// The design point.
    pub point: Point,
    /// Replicate index, from 0.
    pub replicate: u32,
    /// The seed the local campaign would give it ([`campaign::run_seed`] of the stage's seed).
    pub seed: u64,
}

/// The message of the error a [`replay_evaluator`] stops the chain with.
pub const PENDING: &str = "the chain waits for runs that are not finished";

/// An evaluator that only reads: each stage's finished runs from `dir/<stage>.csv` as
/// [`campaign_evaluator`] writes them; at the first request with runs not in the file it puts
/// them in `pending` and stops the chain with the error [`PENDING`]. Replaying the chain on
/// the files a local campaign (or a merge of runs made elsewhere) wrote thus gives the local
/// result, or the next runs to make.
pub fn replay_evaluator<'a>(
    dir: &'a Path,
    config: &'a CampaignConfig,
    tally: &'a Mutex<Tally>,
    pending: &'a Mutex<Vec<PendingRun>>,
) -> impl FnMut(&Request) -> Result<Vec<Vec<f64>>> + 'a {
    move |req: &Request| {
        let cc = stage_config(config, req);
        let records = campaign::read_finished(req.points, &cc, &stage_csv(dir, req.stage))?;
        let done: std::collections::BTreeSet<(u32, u32)> =
            records.iter().map(|r| (r.run, r.replicate)).collect();
        let missing: Vec<PendingRun> = req
            .runs
            .iter()
            .filter_map(|id| req.points.iter().find(|p| p.run == *id))
            .flat_map(|p| (0..req.replicates).map(move |k| (p, k)))
            .filter(|(p, k)| !done.contains(&(p.run, *k)))
            .map(|(p, k)| PendingRun {
                stage: req.stage,
                point: p.clone(),
                replicate: k,
                seed: campaign::run_seed(cc.seed, p.run, k),
            })
            .collect();
        if !missing.is_empty() {
            *pending.lock().unwrap_or_else(|e| e.into_inner()) = missing;
            return Err(Error::invalid(PENDING));
        }
        Ok(answer(req, &records, tally))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn table2() -> Vec<FactorSpec> {
        let f = FactorSpec::from_csv(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/paper/table2_pb_levels.csv"
        ))
        .unwrap();
        crate::study::calibrate::with_physical_bounds(f).unwrap()
    }

    /// Coded Table 2 value of factor `n` at `p`.
    fn coded(p: &Point, n: &str) -> f64 {
        let s = table2().into_iter().find(|s| s.name == n).unwrap();
        (p.get(n).unwrap() - s.middle) / s.half_range()
    }

    /// A known response whose target 24.57 lies outside Table 2's box (its largest value there
    /// is 22.6): 20 at the centre, strong in E, then H, then G, mildly curved; small in A, C, F.
    fn truth(p: &Point) -> f64 {
        let (e, g, h) = (coded(p, "E"), coded(p, "G"), coded(p, "H"));
        let small = 0.05 * coded(p, "A") - 0.04 * coded(p, "C") + 0.06 * coded(p, "F");
        20.0 + 1.6 * e + 0.4 * g + 0.7 * h + 0.15 * e * g - 0.1 * e * e - 0.15 * h * h + small
    }

    /// Replicate noise: uniform +-0.1 deg from the run's seed.
    fn noisy(p: &Point, seed: u64) -> Result<Response> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise: f64 = rng.gen_range(-0.1..0.1);
        Ok(Response::from([(
            "angle_deg".to_string(),
            truth(p) + noise,
        )]))
    }

    fn campaign() -> CampaignConfig {
        CampaignConfig {
            replicates: 3,
            seed: 11,
            threads: 2,
            responses: vec!["angle_deg".into()],
            progress: false,
            ..Default::default()
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("clumpdem-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        dir
    }

    fn run(
        dir: &Path,
        sim: impl Fn(Stage, &Point, u32, u64) -> Result<Response> + Sync,
    ) -> Result<ChainResult> {
        let cfg = ChainConfig::paper(table2(), 24.57);
        let tally = Mutex::new(Tally::default());
        calibrate(&cfg, campaign_evaluator(dir, &campaign(), &tally, sim))
    }

    /// Rows of a stage file.
    fn rows(dir: &Path, stage: Stage) -> Vec<String> {
        std::fs::read_to_string(dir.join(format!("{}.csv", stage.name())))
            .map(|t| t.lines().skip(1).map(String::from).collect())
            .unwrap_or_default()
    }

    #[test]
    fn a_target_outside_the_screening_box_is_bracketed_and_reached() {
        let dir = temp("chain-outside");
        let r = run(&dir, |_, p, _, s| noisy(p, s)).unwrap();
        assert_eq!(
            r.selected,
            ["E", "G", "H"],
            "{:?}",
            r.screening_fit.contribution_pct
        );
        // the path left Table 2's range in E and bracketed the target
        let (a, b) = r.path.bracket.expect("bracketed");
        let (ya, yb) = (r.path.runs.means[a], r.path.runs.means[b]);
        assert!((ya - 24.57) * (yb - 24.57) <= 0.0, "{ya} {yb}");
        assert!(r
            .path
            .left_screening_range
            .iter()
            .any(|(n, v)| n == "E" && *v > 0.61));
        assert_eq!(
            r.path.step, 1.0,
            "half the first-order distance 2.4, capped at 1"
        );
        // the design reaches the target without re-centring; the optimum hits it on the truth
        assert!(r.first_bbd.is_none(), "{:?}", r.notes);
        assert!(r.solution.reachable);
        let t = truth(&r.optimum);
        assert!((t - 24.57).abs() < 0.15, "truth at the optimum {t}");
        // 6 verification piles on seeds used nowhere in the design
        assert_eq!(r.verification_summary.n, 6);
        assert!((r.verification_summary.mean - 24.57).abs() < 0.2);
        let design_seeds: Vec<String> =
            [Stage::Screening, Stage::SteepestAscent, Stage::BoxBehnken]
                .iter()
                .flat_map(|s| rows(&dir, *s))
                .map(|l| l.split(',').nth(2).unwrap().to_string())
                .collect();
        for l in rows(&dir, Stage::Verification) {
            assert!(!design_seeds.contains(&l.split(',').nth(2).unwrap().to_string()));
        }
        // each calibrated parameter's 95 % interval holds its estimate
        let b = r.bootstrap.as_ref().unwrap();
        for i in &b.intervals {
            assert!(i.low <= i.estimate && i.estimate <= i.high, "{i:?}");
        }
        let cfg = ChainConfig::paper(table2(), 24.57);
        let md =
            crate::study::report::write_report(&r, &cfg, None, "Synthetic.", &dir.join("report"))
                .unwrap();
        let text = std::fs::read_to_string(&md).unwrap();
        for part in [
            "(Table 4)",
            "(Table 5)",
            "(Table 6)",
            "(bracket)",
            "(Table 7)",
            "(Table 8)",
            "Eq 11",
            "95 % interval (bootstrap)",
            "nearest the design centre",
            "path.svg",
            "verification.svg",
        ] {
            assert!(text.contains(part), "{part} missing from the report");
        }
        for f in [
            "pareto.svg",
            "path.svg",
            "verification.svg",
            "contour_E_G.svg",
            "contour_E_H.svg",
            "contour_G_H.svg",
        ] {
            assert!(dir.join("report").join(f).exists(), "{f}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_chain_killed_at_each_stage_resumes_without_repeating_or_losing_a_run() {
        let reference_dir = temp("chain-reference");
        let reference = run(&reference_dir, |_, p, _, s| noisy(p, s)).unwrap();
        // screening 36, path 12, design 51, verification 6: kill inside each stage
        for kill_after in [20, 40, 70, 101] {
            let dir = temp(&format!("chain-kill-{kill_after}"));
            let calls = AtomicUsize::new(0);
            let dying = |_: Stage, p: &Point, _: u32, s: u64| {
                if calls.fetch_add(1, Ordering::SeqCst) >= kill_after {
                    return Err(Error::invalid("killed"));
                }
                noisy(p, s)
            };
            assert!(run(&dir, dying).is_err());
            let saved: usize = Stage::all().iter().map(|s| rows(&dir, *s).len()).sum();
            assert!(saved >= kill_after, "{saved} runs saved of {kill_after}");
            let again = AtomicUsize::new(0);
            let r = run(&dir, |_, p, _, s| {
                again.fetch_add(1, Ordering::SeqCst);
                noisy(p, s)
            })
            .unwrap();
            // nothing run twice, nothing lost, the same answer as the uninterrupted chain
            assert_eq!(saved + again.load(Ordering::SeqCst), reference.runs);
            for s in Stage::all() {
                let mut lines: Vec<(String, String)> = rows(&dir, s)
                    .iter()
                    .map(|l| {
                        let c: Vec<&str> = l.split(',').collect();
                        (c[0].to_string(), c[1].to_string())
                    })
                    .collect();
                let n = lines.len();
                lines.sort();
                lines.dedup();
                assert_eq!(lines.len(), n, "{} has a run twice", s.name());
                assert_eq!(n, rows(&reference_dir, s).len(), "{}", s.name());
            }
            assert_eq!(r.optimum, reference.optimum);
            assert_eq!(r.verification, reference.verification);
            std::fs::remove_dir_all(&dir).ok();
        }
        std::fs::remove_dir_all(&reference_dir).ok();
    }

    #[test]
    fn a_saturating_response_stalls_the_path_and_the_design_is_recentred_once() {
        let dir = temp("chain-stall");
        // the response saturates at 22.5 deg: the target cannot be reached
        let sat = |_: Stage, p: &Point, _: u32, seed: u64| -> Result<Response> {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let (e, g, h) = (coded(p, "E"), coded(p, "G"), coded(p, "H"));
            let y = 21.0 + 1.5 * (2.0 * e + 0.3 * g + 0.2 * h).tanh() + rng.gen_range(-0.1..0.1);
            Ok(Response::from([("angle_deg".to_string(), y)]))
        };
        let r = run(&dir, sat).unwrap();
        assert!(r.path.bracket.is_none());
        assert!(
            r.notes.iter().any(|n| n.contains("stalled")),
            "{:?}",
            r.notes
        );
        assert!(r.path.runs.points.len() <= PathRule::default().max_points);
        assert!(r.first_bbd.is_some(), "re-centred once: {:?}", r.notes);
        assert!(!r.solution.reachable && r.bootstrap.is_none());
        assert!(
            r.notes.iter().any(|n| n.contains("not reached")),
            "{:?}",
            r.notes
        );
        assert_eq!(rows(&dir, Stage::BoxBehnkenRecentred).len(), 51);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_path_direction_follows_the_first_order_model() {
        let rule = PathRule::default();
        // target above the mean: up the gradient; E leads; step = half the distance, clamped
        let (d, step, lead) = path_direction(20.0, &[1.6, 0.4, 0.7], 24.57, &rule).unwrap();
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert_eq!(lead, 0);
        assert!(close(&d, &[1.0, 0.25, 0.4375]), "{d:?}");
        assert_eq!(step, 1.0);
        // below: down the gradient
        let (d, step, _) = path_direction(26.0, &[1.6, -0.4, 0.7], 25.0, &rule).unwrap();
        assert!(close(&d, &[-1.0, 0.25, -0.4375]), "{d:?}");
        let rate: f64 = 1.6 + 0.4 * 0.25 + 0.7 * 0.4375;
        assert_eq!(step, (0.5 / rate).max(rule.min_step));
        assert!(path_direction(20.0, &[0.0, 0.0, 0.0], 24.0, &rule).is_err());
    }

    #[test]
    fn selection_rules() {
        let d = DesignData::from_csv(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/paper/table4_pb_runs.csv"
            ),
            &Default::default(),
        )
        .unwrap();
        let f = doe::plackett_burman_fit(&d).unwrap();
        let (s, _) = select_factors(&f, &Selection::default());
        assert_eq!(s, ["E", "G", "H"]);
        let strict = Selection {
            min_contribution_pct: 50.0,
            ..Default::default()
        };
        let (s, notes) = select_factors(&f, &strict);
        assert_eq!(s, ["E", "G", "H"], "padded to three: {notes:?}");
        assert!(notes.iter().any(|n| n.contains("needs 3 factors")));
    }
}
