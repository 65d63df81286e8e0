//! How sure the calibration is of its parameters: the rule that picks one point of the target's
//! solution surface, and a parametric bootstrap of the Box-Behnken fit that propagates the
//! replicate noise (and the measured target's own uncertainty) into that point.
//!
//! The bootstrap (Efron & Tibshirani 1993, §6.5, the parametric bootstrap of a regression): the
//! quadratic is fitted to the design means; each draw takes a residual variance from its
//! sampling distribution, `sigma*^2 = MS_res * df / chi2(df)` (so that the few residual degrees
//! of freedom of a Box-Behnken fit widen the intervals as a t quantile would), adds normal
//! residuals of that variance to the fitted values, refits, draws the target from
//! `N(target, target_sd^2)`, and applies the same picking rule. The 2.5 and 97.5 % quantiles of
//! the picked values are the 95 % intervals.

use super::doe::fit::least_squares;
use super::doe::model::{model_row, quadratic_terms, Polynomial};
use super::doe::optimise::{level_set, nearest_on_level_set, CodedBox};
use super::doe::Coding;
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The point of `{x in [-1, 1]^k : model(x) = target}` nearest the design centre (coded units),
/// or `None` when the model does not reach the target inside the box.
///
/// Why the centre: the path bracketed the target there, the design's prediction variance is
/// smallest there, and it is the least change from the levels the path measured.
pub fn pick_on_target(model: &Polynomial, target: f64, resolution: usize) -> Option<Vec<f64>> {
    let k = model.factors.len();
    let bx = CodedBox::unit(k);
    let set = level_set(model, target, &bx, resolution);
    nearest_on_level_set(model, target, &bx, &set, &vec![0.0; k])
}

/// The coded values `t` in `[-1, 1]` of factor `axis` with `model(x with x[axis] = t) = target`
/// (the model is at most quadratic in one factor, so three values determine it).
pub fn roots_along(model: &Polynomial, target: f64, axis: usize, x: &[f64]) -> Vec<f64> {
    let mut p = x.to_vec();
    let mut at = |t: f64| {
        p[axis] = t;
        model.eval(&p) - target
    };
    let (f0, f1, f2) = (at(-1.0), at(0.0), at(1.0));
    let (a, b, c) = (0.5 * (f0 - 2.0 * f1 + f2), 0.5 * (f2 - f0), f1);
    let roots = if a.abs() < 1e-12 * (b.abs() + c.abs() + 1e-300) {
        if b == 0.0 {
            vec![]
        } else {
            vec![-c / b]
        }
    } else {
        let d = b * b - 4.0 * a * c;
        if d < 0.0 {
            vec![]
        } else {
            vec![(-b - d.sqrt()) / (2.0 * a), (-b + d.sqrt()) / (2.0 * a)]
        }
    };
    roots
        .into_iter()
        .filter(|t| t.abs() <= 1.0 + 1e-12)
        .collect()
}

/// Fit the full quadratic in `k` coded factors to `(x, y)` by least squares.
pub fn fit_quadratic(factors: &[String], x: &[Vec<f64>], y: &[f64]) -> Result<Fitted> {
    let terms = quadratic_terms(factors.len());
    let rows: Vec<Vec<f64>> = x.iter().map(|p| model_row(&terms, p)).collect();
    let ls = least_squares(&rows, y)?;
    Ok(Fitted {
        model: Polynomial::from_coefficients(factors, &terms, &ls.beta),
        fitted: ls.fitted,
        residuals: ls.residuals,
        df_res: ls.df_res,
    })
}

/// A least-squares quadratic and what the bootstrap needs of it.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The fitted polynomial (coded units).
    pub model: Polynomial,
    /// Fitted values at the design points.
    pub fitted: Vec<f64>,
    /// Residuals `y - yhat`.
    pub residuals: Vec<f64>,
    /// Residual degrees of freedom `n - p`.
    pub df_res: usize,
}

/// Settings of the bootstrap.
#[derive(Debug, Clone, PartialEq)]
pub struct BootstrapConfig {
    /// Number of draws (>= 100; 1000 or more for 95 % intervals).
    pub draws: usize,
    /// Random seed of the resampling.
    pub seed: u64,
    /// Standard uncertainty of the measured target (0 when the data give none).
    pub target_sd: f64,
    /// Grid lines per axis when sampling the solution surface of a draw.
    pub resolution: usize,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        BootstrapConfig {
            draws: 2000,
            seed: 1,
            target_sd: 0.0,
            resolution: 41,
        }
    }
}

/// A 95 % interval of one calibrated parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInterval {
    /// Factor name (`E`).
    pub factor: String,
    /// The picked value from the fit to the data, actual units.
    pub estimate: f64,
    /// 2.5 % quantile of the bootstrap draws, actual units.
    pub low: f64,
    /// 97.5 % quantile of the bootstrap draws, actual units.
    pub high: f64,
    /// Standard deviation of the draws, actual units.
    pub sd: f64,
}

/// What the bootstrap found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bootstrap {
    /// One interval per factor, in design order.
    pub intervals: Vec<ParameterInterval>,
    /// Draws made.
    pub draws: usize,
    /// Draws whose refitted model did not reach the target inside the box (left out).
    pub unreached: usize,
    /// Residual standard deviation of the fit, `sqrt(MS_res)`.
    pub residual_sd: f64,
    /// Residual degrees of freedom.
    pub residual_df: usize,
    /// The target's standard uncertainty used.
    pub target_sd: f64,
}

/// The `q` quantile (0..1) of sorted values, linear between order statistics (Hyndman & Fan
/// type 7).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// Bootstrap the picked point of the quadratic fitted to design `x` (coded) and means `y`
/// toward `target`; intervals in actual units through `coding`.
pub fn bootstrap_pick(
    x: &[Vec<f64>],
    y: &[f64],
    coding: &Coding,
    target: f64,
    config: &BootstrapConfig,
) -> Result<Bootstrap> {
    if config.draws < 100 {
        return Err(Error::OutOfRange {
            field: "bootstrap.draws".into(),
            value: config.draws.to_string(),
            range: ">= 100".into(),
        });
    }
    if !(config.target_sd >= 0.0 && config.target_sd.is_finite()) {
        return Err(Error::OutOfRange {
            field: "target_sd".into(),
            value: config.target_sd.to_string(),
            range: "[0, inf)".into(),
        });
    }
    let names = coding.names();
    let base = fit_quadratic(&names, x, y)?;
    let picked = pick_on_target(&base.model, target, config.resolution).ok_or_else(|| {
        Error::invalid(format!(
            "bootstrap: the fitted model does not reach the target {target} inside the design box"
        ))
    })?;
    let estimate = coding.to_actual(&picked);
    if base.df_res == 0 {
        return Err(Error::invalid(
            "bootstrap: no residual degrees of freedom to resample",
        ));
    }
    let df = base.df_res;
    let ms_res = base.residuals.iter().map(|e| e * e).sum::<f64>() / df as f64;
    let normal = rand_distr_normal;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let k = names.len();
    let mut values: Vec<Vec<f64>> = vec![vec![]; k];
    let mut unreached = 0;
    for _ in 0..config.draws {
        let chi2: f64 = (0..df).map(|_| normal(&mut rng).powi(2)).sum();
        let sigma = (ms_res * df as f64 / chi2).sqrt();
        let ys: Vec<f64> = base
            .fitted
            .iter()
            .map(|f| f + sigma * normal(&mut rng))
            .collect();
        let t = target + config.target_sd * normal(&mut rng);
        let m = fit_quadratic(&names, x, &ys)?.model;
        match pick_on_target(&m, t, config.resolution) {
            Some(p) => {
                for (a, v) in coding.to_actual(&p).into_iter().enumerate() {
                    values[a].push(v);
                }
            }
            None => unreached += 1,
        }
    }
    let intervals = values
        .iter_mut()
        .enumerate()
        .map(|(a, v)| {
            v.sort_by(f64::total_cmp);
            let (_, sd) = crate::measure::fit::mean_sd(v);
            ParameterInterval {
                factor: names[a].clone(),
                estimate: estimate[a],
                low: quantile(v, 0.025),
                high: quantile(v, 0.975),
                sd,
            }
        })
        .collect();
    Ok(Bootstrap {
        intervals,
        draws: config.draws,
        unreached,
        residual_sd: ms_res.sqrt(),
        residual_df: df,
        target_sd: config.target_sd,
    })
}

/// A standard normal deviate (Box-Muller), so that no distribution crate is needed.
pub fn rand_distr_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_follow_type_7() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.25), 2.0);
        assert!((quantile(&v, 0.975) - 4.9).abs() < 1e-12);
    }

    #[test]
    fn the_pick_is_the_foot_of_the_perpendicular_on_a_plane() {
        // y = 20 + 2 x0 + 1 x1 - 0.5 x2: nearest point to 0 with y = 21 is (t - b0) b / |b|^2
        let names: Vec<String> = ["E", "G", "H"].map(String::from).to_vec();
        let m = Polynomial::from_named(
            &names,
            &[
                ("intercept".into(), 20.0),
                ("E".into(), 2.0),
                ("G".into(), 1.0),
                ("H".into(), -0.5),
            ],
        )
        .unwrap();
        let p = pick_on_target(&m, 21.0, 41).unwrap();
        let b = [2.0, 1.0, -0.5];
        let bb: f64 = b.iter().map(|v| v * v).sum();
        for a in 0..3 {
            assert!((p[a] - b[a] / bb).abs() < 1e-6, "{p:?}");
        }
        assert!(pick_on_target(&m, 40.0, 41).is_none());
    }
}
