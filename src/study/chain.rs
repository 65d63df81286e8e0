//! The paper's calibration chain, generic over how design points are evaluated:
//! Plackett-Burman screening -> choice of significant factors -> steepest-ascent path -> the
//! path point nearest the target -> Box-Behnken design around it (levels from the path's
//! neighbours, Table 3) -> quadratic fit -> solve for the target -> verification run.
//!
//! The evaluation is a closure `FnMut(Stage, &[Point]) -> Result<Vec<Vec<f64>>>` returning the
//! replicate responses of each point; [`campaign_evaluator`] builds one that runs every stage as
//! a resumable [`campaign`](super::campaign) (one CSV per stage), so the repose simulation plugs
//! in as `Fn(&Point, replicate, seed) -> Result<Response>`.

use super::campaign::{self, mean_sd, CampaignConfig, Point, Response};
use super::doe::{
    self, optimise, Coding, DesignData, DesignKind, FactorCoding, ScreeningFit, SurfaceFit,
};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The stages of the chain, as passed to the evaluator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Plackett-Burman screening runs.
    Screening,
    /// Steepest-ascent path.
    SteepestAscent,
    /// Box-Behnken response-surface runs.
    BoxBehnken,
    /// Verification at the optimum.
    Verification,
}

impl Stage {
    /// Short name (file names, report).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Screening => "plackett_burman",
            Stage::SteepestAscent => "steepest_ascent",
            Stage::BoxBehnken => "box_behnken",
            Stage::Verification => "verification",
        }
    }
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
}

impl FactorSpec {
    /// Read factor specs from a Table 2 layout CSV: `factor,name,low,middle,high[,unit]`.
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Vec<FactorSpec>> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_csv_str(&text, &path.display().to_string())
    }

    /// Parse a Table 2 layout from text; `source` names it in messages.
    pub fn from_csv_str(text: &str, source: &str) -> Result<Vec<FactorSpec>> {
        let coding = Coding::from_csv_str(text, source)?;
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let h = rdr
            .headers()
            .map_err(|e| Error::invalid(format!("{source}: {e}")))?
            .clone();
        let nc = h.iter().position(|c| c == "name");
        let descs: Vec<String> = rdr
            .records()
            .map(|r| {
                r.ok()
                    .and_then(|r| nc.and_then(|c| r.get(c).map(String::from)))
                    .unwrap_or_default()
            })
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
            })
            .collect())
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

/// Settings of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainConfig {
    /// Screening factors and levels (Table 2).
    pub factors: Vec<FactorSpec>,
    /// Target response (the physical angle of repose, 24.57 deg).
    pub target: f64,
    /// Factor selection rule.
    pub selection: Selection,
    /// Points on the steepest-ascent path (paper: 5).
    pub path_points: usize,
    /// Round path values to this many decimals (paper: 2), or not at all.
    pub path_decimals: Option<i32>,
    /// Centre points of the Box-Behnken design (paper: 5).
    pub centre_points: usize,
    /// Grid lines per axis when sampling the target's solution set.
    pub resolution: usize,
    /// Name of the response (report, fits).
    pub response: String,
}

impl ChainConfig {
    /// The paper's settings for the given factors and target.
    pub fn paper(factors: Vec<FactorSpec>, target: f64) -> Self {
        ChainConfig {
            factors,
            target,
            selection: Selection::default(),
            path_points: 5,
            path_decimals: Some(2),
            centre_points: 5,
            resolution: 101,
            response: "angle_deg".into(),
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

/// Everything the chain found, stage by stage.
#[derive(Debug, Clone)]
pub struct ChainResult {
    /// Screening runs (coded = Table 2 coding of all factors).
    pub screening: StageRuns,
    /// Main effects of the screening.
    pub screening_fit: ScreeningFit,
    /// Factors carried on, in Table 2 order.
    pub selected: Vec<String>,
    /// Steepest-ascent runs (coded: unused).
    pub path: StageRuns,
    /// Relative error `|y - target| / target` of each path point, %.
    pub path_rel_error_pct: Vec<f64>,
    /// Index of the path point with the least relative error.
    pub best_path_index: usize,
    /// Path indices used as BBD levels -1, 0, +1.
    pub bbd_level_indices: [usize; 3],
    /// BBD coding of the selected factors (Table 3).
    pub coding: Coding,
    /// Box-Behnken runs.
    pub bbd: StageRuns,
    /// Quadratic fit with ANOVA (Table 8, Eq 11).
    pub surface: SurfaceFit,
    /// Solution of `model = target` in the BBD box.
    pub solution: optimise::TargetSolution,
    /// The chosen optimum (all factors, actual units).
    pub optimum: Point,
    /// The chosen optimum of the selected factors, coded.
    pub optimum_coded: Vec<f64>,
    /// Verification replicates at the optimum.
    pub verification: Vec<f64>,
    /// Mean, standard deviation and count of the verification replicates.
    pub verification_summary: (f64, f64, usize),
    /// Choices made along the way (why factors were kept, windows shifted...).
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

/// Evaluate the points of a stage and check the shape of the answer.
fn evaluate<E>(
    eval: &mut E,
    stage: Stage,
    points: Vec<Point>,
    coded: Vec<Vec<f64>>,
) -> Result<StageRuns>
where
    E: FnMut(Stage, &[Point]) -> Result<Vec<Vec<f64>>>,
{
    let replicates = eval(stage, &points)?;
    if replicates.len() != points.len() || replicates.iter().any(|r| r.is_empty()) {
        return Err(Error::invalid(format!(
            "{}: the evaluator returned {} results for {} points (each needs at least one value)",
            stage.name(),
            replicates.len(),
            points.len()
        )));
    }
    let means = replicates.iter().map(|r| mean_sd(r).0).collect();
    Ok(StageRuns {
        points,
        coded,
        replicates,
        means,
    })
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

/// Path indices for BBD levels -1, 0, +1 around `best`, shifted inward at the ends.
pub fn level_window(best: usize, n: usize) -> [usize; 3] {
    let c = best.clamp(1, n.saturating_sub(2).max(1));
    [c - 1, c, c + 1]
}

/// Round to `d` decimals, halves away from zero (after removing float noise: 0.39 + 3 x 0.055
/// is 0.55499999..., printed by the paper as 0.56).
pub fn round_to(v: f64, d: Option<i32>) -> f64 {
    d.map_or(v, |d| {
        let s = 10f64.powi(d);
        ((v * s * 1e6).round() / 1e6).round() / s
    })
}

/// Run the whole chain; `eval` returns the replicate responses of each point of each stage.
pub fn calibrate<E>(config: &ChainConfig, mut eval: E) -> Result<ChainResult>
where
    E: FnMut(Stage, &[Point]) -> Result<Vec<Vec<f64>>>,
{
    let specs = &config.factors;
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    let mut notes = vec![];

    // 1. Plackett-Burman screening on Table 2's coding
    let pb_coding = Coding {
        factors: specs
            .iter()
            .map(|s| FactorCoding::linear(s.name.clone(), s.low, s.high))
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
    let screening = evaluate(&mut eval, Stage::Screening, pts, pb.points.clone())?;
    let data = DesignData::new(
        names.clone(),
        config.response.as_str(),
        screening.coded.clone(),
        screening.means.clone(),
    )?;
    let screening_fit = match doe::fit_design(DesignKind::PlackettBurman, &data)? {
        doe::Fit::Screening(f) => f,
        doe::Fit::Surface(_) => unreachable!("PB fits are screening fits"),
    };

    // 2. significant factors
    let (selected, sel_notes) = select_factors(&screening_fit, &config.selection);
    notes.extend(sel_notes);
    let sel_specs: Vec<&FactorSpec> = selected
        .iter()
        .map(|n| {
            specs
                .iter()
                .find(|s| &s.name == n)
                .expect("selected from specs")
        })
        .collect();

    // 3. steepest ascent across each factor's range, towards higher response
    let effects: Vec<f64> = selected.iter().map(|n| screening_fit.effects[n]).collect();
    let low: Vec<f64> = sel_specs.iter().map(|s| s.low).collect();
    let high: Vec<f64> = sel_specs.iter().map(|s| s.high).collect();
    let path_actual = doe::range_path(&low, &high, &effects, config.path_points)?;
    let pts = path_actual
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let set: Vec<(String, f64)> = selected
                .iter()
                .cloned()
                .zip(x.iter().map(|v| round_to(*v, config.path_decimals)))
                .collect();
            point(specs, i as u32 + 1, &set)
        })
        .collect();
    let path = evaluate(&mut eval, Stage::SteepestAscent, pts, vec![])?;
    let path_rel_error_pct: Vec<f64> = path
        .means
        .iter()
        .map(|y| 100.0 * (y - config.target).abs() / config.target)
        .collect();
    let best_path_index = (0..path_rel_error_pct.len())
        .min_by(|&a, &b| path_rel_error_pct[a].total_cmp(&path_rel_error_pct[b]))
        .unwrap_or(0);
    let window = level_window(best_path_index, config.path_points);
    if window[1] != best_path_index {
        notes.push(format!(
            "best path point {} is at the end of the path: BBD centred on point {} instead",
            best_path_index + 1,
            window[1] + 1
        ));
    }

    // 4. Box-Behnken around the best path point; levels from its neighbours (Table 3)
    let coding = Coding {
        factors: selected
            .iter()
            .map(|n| {
                let mut v: Vec<f64> = window
                    .iter()
                    .map(|&i| path.points[i].get(n).unwrap_or(f64::NAN))
                    .collect();
                v.sort_by(f64::total_cmp);
                FactorCoding::new(n.clone(), vec![(-1.0, v[0]), (0.0, v[1]), (1.0, v[2])])
            })
            .collect::<Result<_>>()?,
    };
    let bbd_design = doe::box_behnken(selected.len(), config.centre_points)?;
    let pts = bbd_design
        .points
        .iter()
        .enumerate()
        .map(|(i, x)| {
            point(
                specs,
                i as u32 + 1,
                &selected
                    .iter()
                    .cloned()
                    .zip(coding.to_actual(x))
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let bbd = evaluate(&mut eval, Stage::BoxBehnken, pts, bbd_design.points.clone())?;
    let data = DesignData::new(
        selected.clone(),
        config.response.as_str(),
        bbd.coded.clone(),
        bbd.means.clone(),
    )?;
    let surface = match doe::fit_design(DesignKind::BoxBehnken, &data)? {
        doe::Fit::Surface(f) => f,
        doe::Fit::Screening(_) => unreachable!("BBD fits are surface fits"),
    };

    // 5. solve the quadratic for the target, nearest the design centre
    let bx = optimise::CodedBox::unit(selected.len());
    let solution = optimise::solve_target(
        &surface.model,
        config.target,
        &bx,
        &bx.centre(),
        Some(&coding),
        config.resolution,
    )?;
    let chosen = match (&solution.nearest, &solution.closest) {
        (Some(n), _) => n,
        (None, Some(c)) => {
            notes.push(format!(
                "target {} not reached in the BBD box (model range {:.3}..{:.3}): using the closest point",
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

    // 6. verification
    let ver = evaluate(
        &mut eval,
        Stage::Verification,
        vec![optimum.clone()],
        vec![optimum_coded.clone()],
    )?;
    let verification = ver.replicates[0].clone();
    Ok(ChainResult {
        verification_summary: mean_sd(&verification),
        verification,
        screening,
        screening_fit,
        selected,
        path,
        path_rel_error_pct,
        best_path_index,
        bbd_level_indices: window,
        coding,
        bbd,
        surface,
        solution,
        optimum,
        optimum_coded,
        notes,
    })
}

/// An evaluator that runs each stage as a resumable campaign in `dir/<stage>.csv` (each stage's
/// runs numbered from 1) and returns the replicates of response `config.responses[0]`.
pub fn campaign_evaluator<'a, S>(
    dir: &'a Path,
    config: &'a CampaignConfig,
    simulate: S,
) -> impl FnMut(Stage, &[Point]) -> Result<Vec<Vec<f64>>> + 'a
where
    S: Fn(Stage, &Point, u32, u64) -> Result<Response> + Sync + 'a,
{
    move |stage: Stage, points: &[Point]| {
        let csv: PathBuf = dir.join(format!("{}.csv", stage.name()));
        let out = campaign::run_campaign(points, config, &csv, |p, r, s| simulate(stage, p, r, s))?;
        if !out.complete {
            return Err(Error::invalid(format!(
                "{}: campaign stopped before the end",
                stage.name()
            )));
        }
        let j = 0;
        let mut by_run: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for r in &out.records {
            by_run.entry(r.run).or_default().push(r.responses[j]);
        }
        Ok(points
            .iter()
            .map(|p| by_run.remove(&p.run).unwrap_or_default())
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn table2() -> Vec<FactorSpec> {
        FactorSpec::from_csv(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/paper/table2_pb_levels.csv"
        ))
        .unwrap()
    }

    /// A known response: strong in E, then H, then G; curved in E and H; small in A..D, F.
    fn truth(p: &Point) -> f64 {
        let c =
            |n: &str, lo: f64, hi: f64| (p.get(n).unwrap() - 0.5 * (lo + hi)) / (0.5 * (hi - lo));
        let (e, g, h) = (c("E", 0.39, 0.61), c("G", 0.42, 0.60), c("H", 0.11, 0.32));
        let small = 0.1 * c("A", 0.3, 0.5) - 0.05 * c("C", 0.45, 0.75) + 0.08 * c("F", 0.43, 0.63);
        26.0 + 2.5 * e + 0.6 * g + 1.0 * h + 0.4 * e * g + 0.8 * e * e - 0.9 * h * h + small
    }

    #[test]
    fn chain_finds_the_known_optimum() {
        let dir = std::env::temp_dir().join(format!("clumpdem-chain-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let cc = CampaignConfig {
            replicates: 3,
            seed: 11,
            threads: 2,
            responses: vec!["angle_deg".into()],
            progress: false,
            ..Default::default()
        };
        let sim = |_: Stage, p: &Point, _: u32, seed: u64| -> Result<Response> {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let noise: f64 = rng.gen_range(-0.05..0.05);
            Ok(Response::from([(
                "angle_deg".to_string(),
                truth(p) + noise,
            )]))
        };
        let cfg = ChainConfig::paper(table2(), 24.57);
        let r = calibrate(&cfg, campaign_evaluator(&dir, &cc, sim)).unwrap();
        assert_eq!(
            r.selected,
            ["E", "G", "H"],
            "{:?}",
            r.screening_fit.contribution_pct
        );
        assert_eq!(r.screening.points.len(), 12);
        assert_eq!(r.path.points.len(), 5);
        assert_eq!(r.bbd.points.len(), 17);
        assert!(r.surface.warnings.is_empty(), "{:?}", r.surface.warnings);
        assert!(r.surface.r_squared > 0.99);
        // the optimum hits the target on the true response, within the noise
        let t = truth(&r.optimum);
        assert!((t - 24.57).abs() < 0.1, "truth at optimum {t}");
        let (m, _, n) = r.verification_summary;
        assert_eq!(n, 3);
        assert!((m - 24.57).abs() < 0.15, "verification {m}");
        // the optimum lies inside the BBD box
        assert!(r.optimum_coded.iter().all(|v| v.abs() <= 1.0 + 1e-12));
        // every stage was saved as a campaign; a second call resumes everything, runs nothing
        for s in [
            "plackett_burman",
            "steepest_ascent",
            "box_behnken",
            "verification",
        ] {
            assert!(dir.join(format!("{s}.csv")).exists(), "{s}");
        }
        let reference = crate::study::report::Reference {
            label: "paper".into(),
            optimum: vec![("E".into(), 0.43), ("G".into(), 0.50), ("H".into(), 0.12)],
            verification: 25.18,
        };
        let md = crate::study::report::write_report(
            &r,
            &cfg,
            Some(&reference),
            "Synthetic response.",
            &dir.join("report"),
        )
        .unwrap();
        let text = std::fs::read_to_string(&md).unwrap();
        for part in [
            "(Table 4)",
            "(Table 5)",
            "(Table 6)",
            "(Table 3)",
            "(Table 7)",
            "(Table 8)",
            "Eq 11",
            "pareto.svg",
            "contour_E_G.svg",
            "| verification |",
        ] {
            assert!(text.contains(part), "{part} missing from the report");
        }
        for f in [
            "pareto.svg",
            "contour_E_G.svg",
            "contour_E_H.svg",
            "contour_G_H.svg",
        ] {
            assert!(dir.join("report").join(f).exists(), "{f}");
        }
        let again = calibrate(
            &cfg,
            campaign_evaluator(&dir, &cc, |_, _, _, _| panic!("rerun")),
        )
        .unwrap();
        assert_eq!(again.optimum, r.optimum);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn windows_and_selection_rules() {
        assert_eq!(level_window(0, 5), [0, 1, 2]);
        assert_eq!(level_window(2, 5), [1, 2, 3]);
        assert_eq!(level_window(4, 5), [2, 3, 4]);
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
