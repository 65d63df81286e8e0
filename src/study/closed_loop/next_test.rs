//! The next test: which experiment of the lab, at which conditions, would best separate the
//! candidates that the data cannot tell apart, per unit of lab effort.
//!
//! Each remaining candidate is simulated (its fitted amplitude, its refitted base parameters,
//! its discrepancy applied to its observable) at every proposal of a small fixed grid of
//! conditions derived from the lab config ([`proposals`]), one replicate each with common
//! random numbers (the declared model's random seed). For every pair of candidates and every
//! observable of a proposal the predicted difference is divided by the observable's lab
//! scatter ([`crate::experiments::lab::ObservableSpec::model_scatter`]); a pair's separation is
//! the root-sum-square over the proposal's observables, the proposal's separation the minimum
//! over pairs (so it separates all of them), ranked by separation over the lab effort of the
//! experiment ([`EFFORT`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::data::RunKey;
use super::{model_of, Candidate, DiagnoseConfig, Simulator};
use crate::error::{Error, Result};
use crate::experiments::lab::{is_default_key, observable, Conditions, LabConfig, EXPERIMENTS};

/// Lab effort of one run of each experiment, relative to one repose pile (fill the cylinder,
/// lift, photograph, clear the plate).
pub const EFFORT: &[(&str, f64)] = &[
    ("repose", 1.0),
    ("drum", 1.5),
    ("drop", 0.2),
    ("inclined_sliding", 0.3),
    ("inclined_rolling", 0.3),
    ("sizing", 0.5),
];

/// How many next tests a diagnosis reports.
pub const NEXT_TESTS: usize = 3;

/// The lab effort of one run of `experiment`.
pub fn effort(experiment: &str) -> Result<f64> {
    EFFORT
        .iter()
        .find(|(e, _)| *e == experiment)
        .map(|(_, w)| *w)
        .ok_or_else(|| {
            Error::invalid(format!(
                "unknown experiment `{experiment}` (known: {})",
                EXPERIMENTS.join(", ")
            ))
        })
}

/// The predicted difference between two candidates in one proposed test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairShift {
    /// First candidate.
    pub a: String,
    /// Second candidate.
    pub b: String,
    /// Per observable: (prediction of `a` - prediction of `b`) / lab scatter.
    pub shifts: BTreeMap<String, f64>,
    /// Root-sum-square of `shifts`.
    pub separation_sigma: f64,
}

/// One proposed test and how well it separates the remaining candidates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NextTest {
    /// Experiment.
    pub experiment: String,
    /// Its conditions (as the measured-data CSV writes them).
    pub conditions: Conditions,
    /// The smallest separation over the pairs of candidates (in lab scatters).
    pub separation_sigma: f64,
    /// Lab effort of the run ([`EFFORT`]).
    pub effort: f64,
    /// `separation_sigma / effort`: the ranking.
    pub separation_per_effort: f64,
    /// Every pair of candidates with its shifts.
    pub pairs: Vec<PairShift>,
}

impl NextTest {
    /// A short label, e.g. `repose[lift_speed_m_s=0.1]`.
    pub fn label(&self) -> String {
        RunKey {
            experiment: self.experiment.clone(),
            conditions: self.conditions.clone(),
        }
        .label()
    }
}

/// A number as a condition cell (up to 6 significant digits, no trailing zeros).
fn cell(v: f64) -> String {
    let s = format!("{:.6}", v);
    match s.trim_end_matches('0').trim_end_matches('.') {
        "" | "-" => "0".to_string(),
        t => t.to_string(),
    }
}

/// One proposed run: `experiment` at `conditions`.
fn run(experiment: &str, conditions: &[(&str, String)]) -> RunKey {
    RunKey {
        experiment: experiment.into(),
        conditions: conditions
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    }
}

/// The fixed grid of proposed tests, from the lab config's defaults: repose at the default
/// lift speed v and diameter d, at v x0.5 and x2, at d x0.6 and x1.6; drop at tilt 0, 30 and
/// 60 deg on steel and on a plate of seeds, and at twice the drop height flat on steel;
/// sliding on steel, on the apparatus steel and on seeds, and at half the tilt rate on steel;
/// rolling on steel, apparatus steel and seeds; drum at its speed x0.5, x1 and x2; sizing.
/// `experiments` restricts the grid (empty: every experiment).
pub fn proposals(lab: &LabConfig, experiments: &[String]) -> Result<Vec<RunKey>> {
    for e in experiments {
        effort(e).map_err(|e| Error::invalid(format!("next_test_experiments: {e}")))?;
    }
    let (v, d) = (
        lab.repose.base.cylinder.lift_speed,
        lab.repose.base.cylinder.inner_diameter,
    );
    let seeds = lab.model.seed_material.name.clone();
    let (h, tilt_rate) = (lab.drop.drop_height_m, lab.inclined_sliding.tilt_rate_deg_s);
    let repose = |v: f64, d: f64| {
        run(
            "repose",
            &[
                ("cylinder_diameter_m", cell(d)),
                ("lift_speed_m_s", cell(v)),
            ],
        )
    };
    let mut out = vec![
        repose(v, d),
        repose(0.5 * v, d),
        repose(2.0 * v, d),
        repose(v, 0.6 * d),
        repose(v, 1.6 * d),
    ];
    for surface in ["steel".to_string(), seeds.clone()] {
        for tilt in [0.0, 30.0, 60.0] {
            out.push(run(
                "drop",
                &[
                    ("drop_height_m", cell(h)),
                    ("drop_tilt_deg", cell(tilt)),
                    ("surface", surface.clone()),
                ],
            ));
        }
    }
    out.push(run(
        "drop",
        &[
            ("drop_height_m", cell(2.0 * h)),
            ("drop_tilt_deg", "0".into()),
            ("surface", "steel".into()),
        ],
    ));
    for test in ["inclined_sliding", "inclined_rolling"] {
        for surface in ["steel".to_string(), "apparatus".into(), seeds.clone()] {
            out.push(run(test, &[("surface", surface)]));
        }
    }
    out.push(run(
        "inclined_sliding",
        &[
            ("surface", "steel".into()),
            ("tilt_rate_deg_s", cell(0.5 * tilt_rate)),
        ],
    ));
    for f in [0.5, 1.0, 2.0] {
        let w = f * lab.drum.rotation_speed_rad_s;
        out.push(run("drum", &[("rotation_speed_rad_s", cell(w))]));
    }
    out.push(run("sizing", &[]));
    out.retain(|r| experiments.is_empty() || experiments.contains(&r.experiment));
    Ok(out)
}

/// The predictions of candidate `c` on `runs`: its model simulated, its discrepancy applied
/// (default-method observables, `seeds_lost` left out: it is a count, not a measurement).
pub fn predictions(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    c: &Candidate,
    runs: &[RunKey],
) -> Result<Vec<BTreeMap<String, f64>>> {
    let out = sim.predict(&model_of(&cfg.lab.model, c)?, runs);
    Ok(out
        .into_iter()
        .map(|obs| {
            obs.into_iter()
                .filter(|(k, v)| is_default_key(k) && k != "seeds_lost" && v.is_finite())
                .map(|(k, v)| {
                    let v = c.discrepancy.as_ref().map_or(v, |d| d.apply(&k, v));
                    (k, v)
                })
                .collect()
        })
        .collect())
}

/// The shifts between two candidates' predictions of one run, over each observable's scatter.
fn pair_shift(
    a: &Candidate,
    b: &Candidate,
    fa: &BTreeMap<String, f64>,
    fb: &BTreeMap<String, f64>,
) -> Result<PairShift> {
    let mut shifts = BTreeMap::new();
    for (k, va) in fa {
        if let Some(vb) = fb.get(k) {
            shifts.insert(k.clone(), (va - vb) / observable(k)?.model_scatter);
        }
    }
    let separation_sigma = shifts.values().map(|s| s * s).sum::<f64>().sqrt();
    Ok(PairShift {
        a: a.effect.clone(),
        b: b.effect.clone(),
        shifts,
        separation_sigma,
    })
}

/// Rank the proposals of [`proposals`] by how well they separate `remaining` (at least two
/// candidates) per unit of effort, best first (a proposal that failed to simulate for some
/// candidate is left out). Candidates that are one model (the same lab model and
/// discrepancy, e.g. two effects both fitted at off) count once, as the first of them: no
/// test separates them.
pub fn next_tests(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    remaining: &[&Candidate],
) -> Result<Vec<NextTest>> {
    let mut distinct: Vec<&Candidate> = vec![];
    let mut models = vec![];
    for c in remaining {
        let m = (model_of(&cfg.lab.model, c)?, c.discrepancy.clone());
        if !models.contains(&m) {
            models.push(m);
            distinct.push(c);
        }
    }
    if distinct.len() < 2 {
        let names: Vec<&str> = remaining.iter().map(|c| c.effect.as_str()).collect();
        return Err(Error::invalid(format!(
            "the next test separates at least two distinct models ({} given: {})",
            distinct.len(),
            names.join(", ")
        )));
    }
    let remaining = &distinct[..];
    let runs = proposals(&cfg.lab, &cfg.next_test_experiments)?;
    let f = remaining
        .iter()
        .map(|c| predictions(cfg, sim, c, &runs))
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![];
    for (r, run) in runs.iter().enumerate() {
        let mut pairs = vec![];
        for a in 0..remaining.len() {
            for b in a + 1..remaining.len() {
                pairs.push(pair_shift(remaining[a], remaining[b], &f[a][r], &f[b][r])?);
            }
        }
        if pairs.iter().any(|p| p.shifts.is_empty()) {
            continue;
        }
        let separation_sigma = pairs
            .iter()
            .map(|p| p.separation_sigma)
            .fold(f64::INFINITY, f64::min);
        let effort = effort(&run.experiment)?;
        out.push(NextTest {
            experiment: run.experiment.clone(),
            conditions: run.conditions.clone(),
            separation_sigma,
            effort,
            separation_per_effort: separation_sigma / effort,
            pairs,
        });
    }
    out.sort_by(|a, b| b.separation_per_effort.total_cmp(&a.separation_per_effort));
    Ok(out)
}

/// The candidates a next test must separate: the reported one and those the data cannot tell
/// from it (by name, from `candidates`); with none indistinguishable, the reported one and
/// `none` (the test that best confirms it); empty when that leaves fewer than two.
pub fn remaining<'a>(
    candidates: &'a [Candidate],
    best: &str,
    indistinguishable: &[super::Alternative],
) -> Vec<&'a Candidate> {
    let mut names: Vec<&str> = std::iter::once(best)
        .chain(indistinguishable.iter().map(|a| a.effect.as_str()))
        .collect();
    if names.len() == 1 && best != "none" {
        names.push("none");
    }
    let out: Vec<&Candidate> = names
        .iter()
        .filter_map(|n| candidates.iter().find(|c| c.effect == *n))
        .collect();
    match out.len() {
        0 | 1 => vec![],
        _ => out,
    }
}

/// The next tests in Markdown: one row per test, the shifts of every pair.
pub fn to_markdown(tests: &[NextTest]) -> String {
    let mut s = String::from(
        "| # | experiment | conditions | separation (sigma) | effort | per effort | shifts (sigma) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (i, t) in tests.iter().enumerate() {
        let conditions: Vec<String> = t
            .conditions
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let shifts: Vec<String> = t
            .pairs
            .iter()
            .map(|p| {
                let per: Vec<String> = p
                    .shifts
                    .iter()
                    .map(|(k, v)| format!("{k} {v:+.1}"))
                    .collect();
                format!("{} vs {}: {}", p.a, p.b, per.join(", "))
            })
            .collect();
        s += &format!(
            "| {} | {} | {} | {:.2} | {} | {:.2} | {} |\n",
            i + 1,
            t.experiment,
            conditions.join(", "),
            t.separation_sigma,
            t.effort,
            t.separation_per_effort,
            shifts.join("; ")
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_follows_the_lab_defaults_and_every_experiment_has_an_effort() {
        let lab = LabConfig::cheap();
        let all = proposals(&lab, &[]).unwrap();
        assert_eq!(all.len(), 5 + 7 + 7 + 3 + 1);
        for e in EXPERIMENTS {
            assert!(effort(e).unwrap() > 0.0, "{e}");
        }
        let v = lab.repose.base.cylinder.lift_speed;
        let slow = &all[1].conditions["lift_speed_m_s"];
        assert!(
            (slow.parse::<f64>().unwrap() - 0.5 * v).abs() < 1e-9,
            "{slow}"
        );
        assert_eq!(
            [cell(0.0), cell(30.0), cell(0.1), cell(0.08)],
            ["0", "30", "0.1", "0.08"]
        );
        let repose = proposals(&lab, &["repose".into()]).unwrap();
        assert_eq!(repose.len(), 5);
        let e = proposals(&lab, &["sieve".into()]).unwrap_err().to_string();
        assert!(
            e.contains("next_test_experiments") && e.contains("drum"),
            "{e}"
        );
    }
}
