//! Converged magnitudes: Gauss–Newton on re-simulated responses.
//!
//! The first-order fit of a candidate (base parameters and the effect's amplitude, or a
//! discrepancy) linearises every response around the declared model. Far from it the
//! linearisation is biased (a sphere count found short, a small cohesion too large). Here the
//! fit is iterated: at the current estimate θ the data's runs are simulated (common random
//! numbers: the lab's one random seed), the sensitivities are taken by finite differences
//! around θ, and the weighted least-squares step (with the base parameters' Gaussian prior
//! around the declared values, and their bounds) is applied, until the step changes the
//! predictions by less than half a standard deviation of the data (the replicate noise) or
//! `gauss_newton_iterations` of the config is reached. On small, noisy runs every parameter
//! change gives every run another realisation, so a single simulation's misfit and a step's
//! finite differences are mostly run-to-run scatter; the estimate returned is therefore taken
//! on the response surface of all the points simulated (a linear response per observation
//! fitted to every iterate and finite-difference point), within the range they cover, and
//! its chi2 is the surface's. The path of estimates visited is reported. The intervals come
//! from the covariance (JᵀJ + prior)⁻¹ with the surface's slopes as J, inflated by
//! χ²/(n − k) when that exceeds one.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::effects::{apply, ModelEffect};
use super::fit::{rms, Problem};
use super::{base_get, base_set, DiagnoseConfig, Discrepancy, MeasuredData, Simulator};
use crate::error::{Error, Result};
use crate::experiments::lab::LabModel;

/// Gauss–Newton iterations at most by default (`DiagnoseConfig::gauss_newton_iterations`).
pub const DEFAULT_ITERATIONS: usize = 4;

/// One estimate visited by the refinement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Visit {
    /// The base parameters there (absolute values).
    pub base: BTreeMap<String, f64>,
    /// The extra parameter there (the effect's parameter value or the discrepancy's value).
    pub extra: Option<f64>,
    /// Sum of squared normalised residuals of its simulated responses.
    pub chi2: f64,
}

/// Stop when the step moves the normalised predictions by less than this RMS.
pub const STEP_TOLERANCE: f64 = 0.5;

/// What a candidate adds to the base parameters.
#[derive(Clone, Debug)]
pub enum Extra {
    /// Nothing (`none`).
    Nothing,
    /// A physical effect with a continuous magnitude (its amplitude is fitted).
    Effect(ModelEffect),
    /// A set-up/measurement discrepancy (its offset or scale is fitted).
    Discrepancy(Discrepancy),
}

/// A converged fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Converged {
    /// Base parameters (absolute values).
    pub base: BTreeMap<String, f64>,
    /// The extra parameter: the effect's parameter value or the discrepancy's value.
    pub extra: Option<f64>,
    /// 95 % intervals of the base parameters and of the extra parameter (key `extra`).
    pub intervals: BTreeMap<String, (f64, f64)>,
    /// Sum of squared normalised residuals of the simulated responses at the estimate.
    pub chi2: f64,
    /// Normalised residuals of the usable rows at the estimate.
    pub residuals: Vec<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether a step was below `STEP_TOLERANCE` before the iterations ran out.
    pub converged: bool,
    /// Every estimate visited, in order.
    pub path: Vec<Visit>,
}

/// The fit's unknowns: deviations of the base parameters from the declared values, then the
/// extra (amplitude or discrepancy value), if any.
struct Estimate<'a> {
    cfg: &'a DiagnoseConfig,
    extra: &'a Extra,
    theta: Vec<f64>,
}

impl Estimate<'_> {
    /// The lab model at θ (a discrepancy leaves the model alone).
    fn model(&self, theta: &[f64]) -> Result<LabModel> {
        let m0 = &self.cfg.lab.model;
        let mut m = m0.clone();
        for (p, d) in self.cfg.parameters.iter().zip(theta) {
            m = base_set(&m, &p.name, base_get(m0, &p.name)? + d)?;
        }
        match self.extra {
            Extra::Effect(e) => apply(&m, e.name, e.value_at(theta[theta.len() - 1])),
            _ => Ok(m),
        }
    }

    /// Predictions of the rows at θ.
    fn predict(&self, sim: &Simulator, data: &MeasuredData, theta: &[f64]) -> Result<Vec<f64>> {
        let f = sim.predict_rows(&self.model(theta)?, data);
        Ok(match self.extra {
            Extra::Discrepancy(d) => {
                let d = Discrepancy {
                    value: theta[theta.len() - 1],
                    ..d.clone()
                };
                data.rows
                    .iter()
                    .zip(f)
                    .map(|(r, p)| d.apply(&r.observable, p))
                    .collect()
            }
            _ => f,
        })
    }

    /// Finite-difference step and bounds of unknown j at θ.
    fn step_and_bounds(&self, j: usize, theta: &[f64]) -> Result<(f64, (f64, f64))> {
        let m0 = &self.cfg.lab.model;
        if let Some(p) = self.cfg.parameters.get(j) {
            let v = base_get(m0, &p.name)?;
            return Ok((p.step, (p.range.0 - v, p.range.1 - v)));
        }
        Ok(match self.extra {
            Extra::Effect(e) => (0.25, e.amplitude_bounds()),
            Extra::Discrepancy(_) => (theta[j].abs().max(1e-3) * 0.1, (f64::MIN, f64::MAX)),
            Extra::Nothing => unreachable!("no extra unknown"),
        })
    }
}

/// Iterate the fit of `extra` with the base parameters from the first-order estimate `start`
/// (deviations of the base parameters, then the extra unknown) on the `usable` rows of `data`.
pub fn converge(
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    data: &MeasuredData,
    sigma: &[f64],
    usable: &[usize],
    extra: &Extra,
    start: Vec<f64>,
) -> Result<Converged> {
    let mut est = Estimate {
        cfg,
        extra,
        theta: start,
    };
    let k = est.theta.len();
    let normalised = |f: &[f64]| -> Vec<f64> { usable.iter().map(|&i| f[i] / sigma[i]).collect() };
    let z_of = |f: &[f64]| -> Vec<f64> {
        usable
            .iter()
            .map(|&i| (data.rows[i].value - f[i]) / sigma[i])
            .collect()
    };
    let mut converged = false;
    let mut iterations = 0;
    // every estimate visited, with its simulated normalised misfit and, when taken there, the
    // sensitivities: (theta, z, columns)
    let mut visited: Vec<(Vec<f64>, Vec<f64>, Vec<Vec<f64>>)> = vec![];
    // every simulated point, the finite-difference ones included: (theta, normalised
    // predictions of the usable rows)
    let mut samples: Vec<(Vec<f64>, Vec<f64>)> = vec![];
    while iterations < cfg.gauss_newton_iterations {
        let f = est.predict(sim, data, &est.theta)?;
        let y = normalised(&f);
        samples.push((est.theta.clone(), y.clone()));
        let mut columns = vec![];
        let mut bounds = vec![];
        for j in 0..k {
            let (h, (lo, hi)) = est.step_and_bounds(j, &est.theta)?;
            let mut t = est.theta.clone();
            let h = if t[j] + h > hi { -h } else { h };
            t[j] += h;
            let g = normalised(&est.predict(sim, data, &t)?);
            columns.push(g.iter().zip(&y).map(|(a, b)| (a - b) / h).collect());
            samples.push((t, g));
            bounds.push((lo, hi));
        }
        let z = z_of(&f);
        if z.iter()
            .chain(columns.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Err(Error::invalid(
                "a simulated response of the Gauss-Newton step is not finite".to_string(),
            ));
        }
        let delta = prior_weighted_step(cfg, &est.theta, &z, &columns, &bounds)?;
        let moved: Vec<f64> = (0..z.len())
            .map(|i| (0..k).map(|j| delta[j] * columns[j][i]).sum())
            .collect();
        iterations += 1;
        visited.push((est.theta.clone(), z, columns));
        if rms(&moved) < STEP_TOLERANCE {
            converged = true;
            break;
        }
        for (t, d) in est.theta.iter_mut().zip(&delta) {
            *t += d;
        }
    }
    if !converged {
        let f = est.predict(sim, data, &est.theta)?;
        samples.push((est.theta.clone(), normalised(&f)));
        visited.push((est.theta.clone(), z_of(&f), vec![]));
    }
    let chi2_of = |z: &[f64]| -> f64 { z.iter().map(|r| r * r).sum() };
    let path = visited
        .iter()
        .map(|(theta, z, _)| {
            Ok(Visit {
                base: absolute_base(cfg, theta)?,
                extra: extra_value(extra, theta),
                chi2: chi2_of(z),
            })
        })
        .collect::<Result<_>>()?;
    let measured: Vec<f64> = usable
        .iter()
        .map(|&i| data.rows[i].value / sigma[i])
        .collect();
    let (theta, z, columns) = match surface_estimate(&est, &samples, &measured)? {
        Some(fit) => fit,
        None => {
            // too few points for the surface: the visited estimate whose simulation fits best
            let best = (0..visited.len())
                .min_by(|&a, &b| chi2_of(&visited[a].1).total_cmp(&chi2_of(&visited[b].1)))
                .expect("at least one estimate is simulated");
            converged &= best == visited.len() - 1;
            visited.swap_remove(best)
        }
    };
    est.theta = theta;
    let chi2 = chi2_of(&z);
    let intervals = intervals(cfg, &est, &columns, chi2, z.len())?;
    let base = absolute_base(cfg, &est.theta)?;
    let extra_value = extra_value(extra, &est.theta);
    Ok(Converged {
        base,
        extra: extra_value,
        intervals,
        chi2,
        residuals: z,
        iterations,
        converged,
        path,
    })
}

/// The estimate on the response surface of every simulated point: per row a linear response
/// y(θ) = a + b·(θ − θ̄) fitted by least squares to all `samples` (so that the run-to-run
/// scatter of single simulations averages out), then the prior-weighted, bounded
/// least-squares θ on it, kept within the range of θ the samples cover. Returns θ, the
/// normalised residuals of `measured` there and the surface's slope columns; `None` with
/// fewer samples than k + 2 or a singular design.
fn surface_estimate(
    est: &Estimate,
    samples: &[(Vec<f64>, Vec<f64>)],
    measured: &[f64],
) -> Result<Option<(Vec<f64>, Vec<f64>, Vec<Vec<f64>>)>> {
    let k = est.theta.len();
    let m = samples.len();
    if m < k + 2 {
        return Ok(None);
    }
    let bar: Vec<f64> = (0..k)
        .map(|j| samples.iter().map(|(t, _)| t[j]).sum::<f64>() / m as f64)
        .collect();
    let x = DMatrix::from_fn(m, k + 1, |p, c| match c {
        0 => 1.0,
        c => samples[p].0[c - 1] - bar[c - 1],
    });
    let Some(inv) = (x.transpose() * &x).try_inverse() else {
        return Ok(None);
    };
    let n = measured.len();
    let y = DMatrix::from_fn(m, n, |p, i| samples[p].1[i]);
    let coef = inv * x.transpose() * y; // (k + 1) x n
    let a: Vec<f64> = (0..n).map(|i| coef[(0, i)]).collect();
    let columns: Vec<Vec<f64>> = (0..k)
        .map(|j| (0..n).map(|i| coef[(j + 1, i)]).collect())
        .collect();
    let mut bounds = vec![];
    for j in 0..k {
        let (_, (lo, hi)) = est.step_and_bounds(j, &bar)?;
        let seen = samples.iter().map(|(t, _)| t[j]);
        let (s_lo, s_hi) = seen.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        bounds.push((lo.max(s_lo), hi.min(s_hi)));
    }
    let residual = |delta: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| measured[i] - a[i] - (0..k).map(|j| delta[j] * columns[j][i]).sum::<f64>())
            .collect()
    };
    let misfit: Vec<f64> = (0..n).map(|i| measured[i] - a[i]).collect();
    let delta = prior_weighted_step(est.cfg, &bar, &misfit, &columns, &bounds)?;
    let theta = bar.iter().zip(&delta).map(|(b, d)| b + d).collect();
    Ok(Some((theta, residual(&delta), columns)))
}

/// The bounded least-squares step δ from θ0 on the normalised misfit `z` with sensitivity
/// `columns`, θ0 + δ within `bounds`, and the base parameters' Gaussian prior centred on
/// the declared values (θ = 0): solved for δ minus that centre.
fn prior_weighted_step(
    cfg: &DiagnoseConfig,
    theta0: &[f64],
    z: &[f64],
    columns: &[Vec<f64>],
    bounds: &[(f64, f64)],
) -> Result<Vec<f64>> {
    let k = theta0.len();
    let (mut centre, mut prior, mut shifted_bounds) = (vec![], vec![], vec![]);
    for j in 0..k {
        let (c, sd) = match cfg.parameters.get(j) {
            Some(p) => (-theta0[j], p.prior_sd),
            None => (0.0, f64::INFINITY),
        };
        let (lo, hi) = bounds[j];
        centre.push(c);
        prior.push(sd);
        shifted_bounds.push((lo - theta0[j] - c, hi - theta0[j] - c));
    }
    let shifted: Vec<f64> = (0..z.len())
        .map(|i| z[i] - (0..k).map(|j| centre[j] * columns[j][i]).sum::<f64>())
        .collect();
    let problem = Problem {
        z: shifted,
        columns: columns.to_vec(),
        prior,
        bounds: shifted_bounds,
        group: vec![0; z.len()],
        names: (0..k).map(|j| format!("unknown {j}")).collect(),
    };
    let beta = problem.solve_rows(&vec![true; z.len()])?;
    Ok(beta.iter().zip(&centre).map(|(b, c)| b + c).collect())
}

/// The base parameters at θ as absolute values.
fn absolute_base(cfg: &DiagnoseConfig, theta: &[f64]) -> Result<BTreeMap<String, f64>> {
    let mut base = BTreeMap::new();
    for (p, d) in cfg.parameters.iter().zip(theta) {
        base.insert(p.name.clone(), base_get(&cfg.lab.model, &p.name)? + d);
    }
    Ok(base)
}

/// The extra parameter at θ (none for `none`).
fn extra_value(extra: &Extra, theta: &[f64]) -> Option<f64> {
    let last = theta.last().copied();
    match extra {
        Extra::Effect(e) => last.map(|a| e.value_at(a)),
        Extra::Discrepancy(_) => last,
        Extra::Nothing => None,
    }
}

/// 95 % intervals from the Gauss–Newton covariance (empty when no sensitivities were taken
/// at the estimate: the last step of an iteration that did not converge).
fn intervals(
    cfg: &DiagnoseConfig,
    est: &Estimate,
    columns: &[Vec<f64>],
    chi2: f64,
    n: usize,
) -> Result<BTreeMap<String, (f64, f64)>> {
    let k = est.theta.len();
    let mut out = BTreeMap::new();
    if columns.len() != k || k == 0 {
        return Ok(out);
    }
    let mut a: DMatrix<f64> = DMatrix::from_fn(k, k, |r, c| {
        columns[r].iter().zip(&columns[c]).map(|(x, y)| x * y).sum()
    });
    for (j, p) in cfg.parameters.iter().enumerate() {
        a[(j, j)] += 1.0 / (p.prior_sd * p.prior_sd);
    }
    let Some(cov) = a.try_inverse() else {
        return Ok(out);
    };
    let inflate = match n > k {
        true => (chi2 / (n - k) as f64).max(1.0),
        false => 1.0,
    };
    let half = |j: usize| 1.96 * (cov[(j, j)] * inflate).max(0.0).sqrt();
    for (j, p) in cfg.parameters.iter().enumerate() {
        let v = base_get(&cfg.lab.model, &p.name)? + est.theta[j];
        out.insert(p.name.clone(), (v - half(j), v + half(j)));
    }
    let j = k - 1;
    match est.extra {
        Extra::Effect(e) => {
            let (lo, hi) = (
                e.value_at(est.theta[j] - half(j)),
                e.value_at(est.theta[j] + half(j)),
            );
            out.insert("extra".into(), (lo.min(hi), lo.max(hi)));
        }
        Extra::Discrepancy(_) => {
            out.insert(
                "extra".into(),
                (est.theta[j] - half(j), est.theta[j] + half(j)),
            );
        }
        Extra::Nothing => {}
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Noisy single simulations of a linear response: the surface over all of them finds
    /// the θ that the noise-free response puts on the data, which no single point shows.
    #[test]
    fn the_response_surface_averages_out_the_scatter_of_single_simulations() {
        use rand::{Rng, SeedableRng};
        let mut cfg = DiagnoseConfig::default();
        for p in &mut cfg.parameters {
            p.prior_sd = 10.0; // the surface, not the prior, is under test
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let est = Estimate {
            cfg: &cfg,
            extra: &Extra::Nothing,
            theta: vec![0.0, 0.0],
        };
        // rows: y = a + b . theta, slopes in scatters per unit of mu
        let (a, b) = (
            [1.0, -2.0, 0.5, 3.0],
            [[20.0, 5.0], [-4.0, 15.0], [10.0, 10.0], [0.0, 8.0]],
        );
        let response = |t: &[f64]| -> Vec<f64> {
            (0..4)
                .map(|i| a[i] + b[i][0] * t[0] + b[i][1] * t[1])
                .collect()
        };
        let truth = [0.04, -0.03];
        let measured = response(&truth);
        let mut samples = vec![];
        for p in 0..30 {
            let t = vec![
                -0.1 + 0.2 * (p % 5) as f64 / 4.0,
                -0.1 + 0.2 * (p / 5) as f64 / 5.0,
            ];
            // scatter of +-1 normalised unit on every row
            let y = response(&t)
                .iter()
                .map(|v| v + rng.gen_range(-1.0..1.0))
                .collect();
            samples.push((t, y));
        }
        let (theta, residuals, columns) = surface_estimate(&est, &samples, &measured)
            .unwrap()
            .unwrap();
        assert!(
            (theta[0] - truth[0]).abs() < 0.01 && (theta[1] - truth[1]).abs() < 0.01,
            "{theta:?}"
        );
        assert!((columns[0][0] - 20.0).abs() < 3.0, "{columns:?}"); // 2 SE of the slope
        assert!(residuals.iter().all(|r| r.abs() < 0.5), "{residuals:?}");
        assert!(surface_estimate(&est, &samples[..3], &measured)
            .unwrap()
            .is_none());
    }
}
