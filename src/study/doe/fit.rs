//! Least-squares fits of designed experiments: Plackett-Burman main effects and quadratic
//! response surfaces, with analysis of variance.
//!
//! Formulas (Montgomery, *Design and Analysis of Experiments*, 8th ed., and Design-Expert's
//! documentation, whose output the paper prints):
//! - coefficients `b = (X'X)^-1 X'y` (Montgomery Eq 10.13);
//! - term sums of squares are partial (Type III): `SS_j = b_j^2 / [(X'X)^-1]_jj`;
//! - model SS `sum (yhat - ybar)^2`, residual SS `sum (y - yhat)^2`, F = MS / MS_residual, p from
//!   the F distribution;
//! - pure error from runs at identical settings, lack of fit = residual - pure error (Eq 10.44);
//! - `R^2 = SS_model / SS_total`, `adj R^2 = 1 - MS_res / (SS_total / (n-1))`,
//!   `pred R^2 = 1 - PRESS / SS_total` with `PRESS = sum (e_i / (1 - h_ii))^2` (Eq 10.47);
//! - `CV % = 100 sqrt(MS_res) / ybar`;
//! - adequate precision `(max yhat - min yhat) / sqrt(p MS_res / n)` (Design-Expert: the range of
//!   predictions at the design points over the average standard error of prediction);
//! - Plackett-Burman effect `= 2 b` (the mean at +1 minus the mean at -1 for a +-1 balanced
//!   column), contribution % = `100 SS_j / SS_total` (the paper's Table 5 convention).

use super::data::DesignData;
use super::model::{linear_terms, model_row, Polynomial, Term};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};
use std::collections::BTreeMap;

/// One line of an ANOVA table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaRow {
    /// Sum of squares.
    pub ss: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square `ss / df` (absent for zero d.o.f.).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ms: Option<f64>,
    /// F value against its error mean square.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f: Option<f64>,
    /// Upper-tail probability of `f`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p: Option<f64>,
}

impl AnovaRow {
    /// A row with its mean square, and F and p against `error = (ms, df)` when both exist.
    fn new(ss: f64, df: usize, error: Option<(f64, usize)>) -> Self {
        let ms = (df > 0).then(|| ss / df as f64);
        let (f, p) = match (ms, error) {
            (Some(ms), Some((mse, dfe))) if dfe > 0 && mse > 0.0 => {
                let f = ms / mse;
                (Some(f), Some(f_sf(f, df, dfe)))
            }
            _ => (None, None),
        };
        AnovaRow { ss, df, ms, f, p }
    }
}

/// Upper tail `P(F > f)` of the F distribution with `(d1, d2)` d.o.f.
pub fn f_sf(f: f64, d1: usize, d2: usize) -> f64 {
    FisherSnedecor::new(d1 as f64, d2 as f64)
        .map(|d| d.sf(f))
        .unwrap_or(f64::NAN)
}

/// Two-sided `P(|T| > |t|)` of Student's t with `df` d.o.f.
pub fn t_two_sided(t: f64, df: usize) -> f64 {
    StudentsT::new(0.0, 1.0, df as f64)
        .map(|d| 2.0 * d.sf(t.abs()))
        .unwrap_or(f64::NAN)
}

/// Upper `q` quantile of Student's t (e.g. `q = 0.025` for a two-sided 5 % limit).
pub fn t_quantile_upper(q: f64, df: usize) -> f64 {
    StudentsT::new(0.0, 1.0, df as f64)
        .map(|d| d.inverse_cdf(1.0 - q))
        .unwrap_or(f64::NAN)
}

/// Ordinary least squares of `y` on the rows of a model matrix.
#[derive(Debug, Clone)]
pub struct LeastSquares {
    /// Coefficients, intercept first.
    pub beta: Vec<f64>,
    /// `(X'X)^-1`.
    pub xtx_inv: DMatrix<f64>,
    /// Fitted values.
    pub fitted: Vec<f64>,
    /// Residuals `y - yhat`.
    pub residuals: Vec<f64>,
    /// Leverages `h_ii` (diagonal of the hat matrix).
    pub leverage: Vec<f64>,
    /// Residual sum of squares.
    pub ss_res: f64,
    /// Residual degrees of freedom `n - p`.
    pub df_res: usize,
}

/// Solve least squares `X b = y`; errors when there are fewer runs than parameters or the
/// parameters are not estimable (rank-deficient `X`).
pub fn least_squares(rows: &[Vec<f64>], y: &[f64]) -> Result<LeastSquares> {
    let n = rows.len();
    let p = rows.first().map_or(0, Vec::len);
    if n < p {
        return Err(Error::invalid(format!(
            "{n} runs cannot estimate {p} model parameters (need at least {p} runs)"
        )));
    }
    let x = DMatrix::from_fn(n, p, |i, j| rows[i][j]);
    let yv = DVector::from_column_slice(y);
    let sv = x.clone().svd(false, false).singular_values;
    let smax = sv.max();
    let rank = sv.iter().filter(|&&s| s > smax * 1e-10).count();
    if rank < p {
        return Err(Error::invalid(format!(
            "the model's {p} parameters are not estimable from these runs (rank {rank}): \
             the design does not vary the factors independently enough"
        )));
    }
    let xtx_inv = (x.transpose() * &x)
        .try_inverse()
        .ok_or_else(|| Error::invalid("X'X is singular"))?;
    let beta = &xtx_inv * x.transpose() * &yv;
    let fitted = &x * &beta;
    let residuals: Vec<f64> = (0..n).map(|i| y[i] - fitted[i]).collect();
    let leverage = (0..n)
        .map(|i| {
            let r = x.row(i);
            (r * &xtx_inv * r.transpose())[(0, 0)]
        })
        .collect();
    Ok(LeastSquares {
        beta: beta.iter().copied().collect(),
        xtx_inv,
        fitted: fitted.iter().copied().collect(),
        ss_res: residuals.iter().map(|e| e * e).sum(),
        residuals,
        leverage,
        df_res: n - p,
    })
}

/// Corrected total sum of squares `sum (y - ybar)^2`.
pub fn total_ss(y: &[f64]) -> f64 {
    let m = mean(y);
    y.iter().map(|v| (v - m).powi(2)).sum()
}

/// Arithmetic mean.
pub fn mean(y: &[f64]) -> f64 {
    y.iter().sum::<f64>() / y.len() as f64
}

/// Pure-error sum of squares and d.o.f. from groups of runs at identical settings.
pub fn pure_error(x: &[Vec<f64>], y: &[f64]) -> (f64, usize) {
    let mut groups: BTreeMap<Vec<i64>, Vec<f64>> = BTreeMap::new();
    for (row, &v) in x.iter().zip(y) {
        let key = row.iter().map(|a| (a * 1e9).round() as i64).collect();
        groups.entry(key).or_default().push(v);
    }
    groups
        .values()
        .filter(|g| g.len() > 1)
        .fold((0.0, 0), |(ss, df), g| (ss + total_ss(g), df + g.len() - 1))
}

/// Plackett-Burman screening results (main-effects model), keyed by factor.
#[derive(Debug, Clone, Serialize)]
pub struct ScreeningFit {
    /// Response column.
    pub response: String,
    /// Factors, in data order.
    pub factors: Vec<String>,
    /// Number of runs.
    pub runs: usize,
    /// Mean response.
    pub mean: f64,
    /// Main effects `2 b_j` (mean at +1 minus mean at -1).
    pub effects: BTreeMap<String, f64>,
    /// Partial sums of squares (1 d.o.f. each, so also the mean squares).
    pub sum_of_squares: BTreeMap<String, f64>,
    /// `100 SS_j / SS_total`.
    pub contribution_pct: BTreeMap<String, f64>,
    /// 1 = largest |effect|.
    pub rank: BTreeMap<String, usize>,
    /// Corrected total sum of squares.
    pub total_ss: f64,
    /// Error d.o.f. left by the design (`n - 1 - k`; dummy columns of a PB design).
    pub error_df: usize,
    /// Residual (error) line, when `error_df > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual: Option<AnovaRow>,
    /// t value of each effect, when `error_df > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t: Option<BTreeMap<String, f64>>,
    /// F value `SS_j / MS_error`, when `error_df > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f: Option<BTreeMap<String, f64>>,
    /// Two-sided p of each effect, when `error_df > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p: Option<BTreeMap<String, f64>>,
    /// Design warnings.
    pub warnings: Vec<String>,
}

/// Fit main effects to two-level screening data (Plackett-Burman, fractional factorial).
pub fn plackett_burman_fit(data: &DesignData) -> Result<ScreeningFit> {
    let k = data.factors.len();
    let terms = linear_terms(k);
    let rows: Vec<Vec<f64>> = data.x.iter().map(|x| model_row(&terms, x)).collect();
    let ls = least_squares(&rows, &data.y)?;
    let sst = total_ss(&data.y);
    let ss: Vec<f64> = (0..k).map(|j| partial_ss(&ls, j + 1)).collect();
    let mse = (ls.df_res > 0).then(|| ls.ss_res / ls.df_res as f64);
    let keyed = |v: &dyn Fn(usize) -> f64| -> BTreeMap<String, f64> {
        (0..k).map(|j| (data.factors[j].clone(), v(j))).collect()
    };
    let t_of =
        |j: usize| ls.beta[j + 1] / (mse.unwrap_or(f64::NAN) * ls.xtx_inv[(j + 1, j + 1)]).sqrt();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| ls.beta[b + 1].abs().total_cmp(&ls.beta[a + 1].abs()));
    Ok(ScreeningFit {
        response: data.response.clone(),
        factors: data.factors.clone(),
        runs: data.n_runs(),
        mean: mean(&data.y),
        effects: keyed(&|j| 2.0 * ls.beta[j + 1]),
        sum_of_squares: keyed(&|j| ss[j]),
        contribution_pct: keyed(&|j| 100.0 * ss[j] / sst),
        rank: order
            .iter()
            .enumerate()
            .map(|(r, &j)| (data.factors[j].clone(), r + 1))
            .collect(),
        total_ss: sst,
        error_df: ls.df_res,
        residual: mse.map(|_| AnovaRow::new(ls.ss_res, ls.df_res, None)),
        t: mse.map(|_| keyed(&t_of)),
        f: mse.map(|m| keyed(&|j| ss[j] / m)),
        p: mse.map(|_| keyed(&|j| t_two_sided(t_of(j), ls.df_res))),
        warnings: vec![],
    })
}

/// Partial (Type III) SS of coefficient `j`: `b_j^2 / [(X'X)^-1]_jj`.
fn partial_ss(ls: &LeastSquares, j: usize) -> f64 {
    ls.beta[j].powi(2) / ls.xtx_inv[(j, j)]
}

/// A response-surface fit with its ANOVA and summary statistics.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceFit {
    /// Response column.
    pub response: String,
    /// Factors, in data order.
    pub factors: Vec<String>,
    /// Term names in model order (without the intercept).
    pub terms: Vec<String>,
    /// Number of runs.
    pub runs: usize,
    /// Coefficients in coded units, keyed by term, with `intercept`.
    pub coefficients: BTreeMap<String, f64>,
    /// Standard errors of the coefficients (absent without residual d.o.f.).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub std_errors: BTreeMap<String, f64>,
    /// ANOVA keyed by term and by `model`, `residual`, `lack_of_fit`, `pure_error`, `cor_total`.
    pub anova: BTreeMap<String, AnovaRow>,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// Adjusted R^2.
    pub adj_r_squared: f64,
    /// Predicted R^2 from PRESS (absent when a run has leverage 1).
    pub pred_r_squared: Option<f64>,
    /// PRESS, the prediction error sum of squares (absent when a run has leverage 1).
    pub press: Option<f64>,
    /// Mean response.
    pub mean: f64,
    /// Residual standard deviation `sqrt(MS_res)`.
    pub std_dev: f64,
    /// Coefficient of variation, %.
    pub cv_pct: f64,
    /// Adequate precision (signal to noise; > 4 is adequate).
    pub adeq_precision: f64,
    /// Design warnings.
    pub warnings: Vec<String>,
    /// The fitted polynomial, for prediction and optimisation.
    #[serde(skip)]
    pub model: Polynomial,
}

/// Fit the polynomial `terms` (plus intercept) by least squares, with ANOVA.
pub fn response_surface_fit(data: &DesignData, terms: &[Term]) -> Result<SurfaceFit> {
    let n = data.n_runs();
    let p = terms.len() + 1;
    if n < p {
        return Err(Error::invalid(format!(
            "{}: {n} runs cannot fit {p} model terms (intercept + {}); need at least {p} runs",
            data.source,
            terms.len()
        )));
    }
    let rows: Vec<Vec<f64>> = data.x.iter().map(|x| model_row(terms, x)).collect();
    let ls = least_squares(&rows, &data.y)?;
    let names: Vec<String> = terms.iter().map(|t| t.name(&data.factors)).collect();
    let sst = total_ss(&data.y);
    let ybar = mean(&data.y);
    let ss_model: f64 = ls.fitted.iter().map(|f| (f - ybar).powi(2)).sum();
    let mse = ls.ss_res / ls.df_res as f64;
    let err = (ls.df_res > 0).then_some((mse, ls.df_res));
    let mut anova = BTreeMap::new();
    anova.insert("model".to_string(), AnovaRow::new(ss_model, p - 1, err));
    for (j, name) in names.iter().enumerate() {
        anova.insert(name.clone(), AnovaRow::new(partial_ss(&ls, j + 1), 1, err));
    }
    anova.insert("residual".into(), AnovaRow::new(ls.ss_res, ls.df_res, None));
    let (ss_pe, df_pe) = pure_error(&data.x, &data.y);
    if df_pe > 0 && df_pe < ls.df_res {
        let pe = (ss_pe / df_pe as f64, df_pe);
        let lof = AnovaRow::new(ls.ss_res - ss_pe, ls.df_res - df_pe, Some(pe));
        anova.insert("lack_of_fit".into(), lof);
        anova.insert("pure_error".into(), AnovaRow::new(ss_pe, df_pe, None));
    }
    anova.insert("cor_total".into(), AnovaRow::new(sst, n - 1, None));
    let mut warnings = vec![];
    let lone: Vec<&str> = (0..n)
        .filter(|&i| 1.0 - ls.leverage[i] < 1e-9)
        .map(|i| data.runs[i].as_str())
        .collect();
    let press: Option<f64> = if lone.is_empty() {
        Some(
            ls.residuals
                .iter()
                .zip(&ls.leverage)
                .map(|(e, h)| (e / (1.0 - h)).powi(2))
                .sum(),
        )
    } else {
        warnings.push(format!(
            "PRESS and predicted R^2 undefined: {} fitted exactly (leverage 1), the model cannot predict it without it",
            super::check::list_runs(&lone)
        ));
        None
    };
    let (fmin, fmax) = ls
        .fitted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mut coefficients: BTreeMap<String, f64> = names
        .iter()
        .cloned()
        .zip(ls.beta[1..].iter().copied())
        .collect();
    coefficients.insert("intercept".into(), ls.beta[0]);
    let std_errors = if ls.df_res > 0 {
        std::iter::once("intercept".to_string())
            .chain(names.iter().cloned())
            .enumerate()
            .map(|(j, nm)| (nm, (mse * ls.xtx_inv[(j, j)]).sqrt()))
            .collect()
    } else {
        BTreeMap::new()
    };
    Ok(SurfaceFit {
        response: data.response.clone(),
        factors: data.factors.clone(),
        terms: names,
        runs: n,
        coefficients,
        std_errors,
        anova,
        r_squared: ss_model / sst,
        adj_r_squared: 1.0 - mse / (sst / (n - 1) as f64),
        pred_r_squared: press.map(|p| 1.0 - p / sst),
        press,
        mean: ybar,
        std_dev: mse.sqrt(),
        cv_pct: 100.0 * mse.sqrt() / ybar,
        adeq_precision: (fmax - fmin) / (p as f64 * mse / n as f64).sqrt(),
        warnings,
        model: Polynomial::from_coefficients(&data.factors, terms, &ls.beta),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::doe::model::quadratic_terms;

    #[test]
    fn exact_quadratic_is_recovered() {
        let d = crate::study::doe::design::box_behnken(3, 3).unwrap();
        let truth = |x: &[f64]| 10.0 + x[0] - 2.0 * x[1] * x[2] + 0.5 * x[2] * x[2];
        let mut y: Vec<f64> = d.points.iter().map(|x| truth(x)).collect();
        // pure error only at the centre
        y[12] += 0.1;
        y[13] -= 0.1;
        let f: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let data = DesignData::new(f, "y", d.points.clone(), y).unwrap();
        let fit = response_surface_fit(&data, &quadratic_terms(3)).unwrap();
        assert!((fit.coefficients["a"] - 1.0).abs() < 1e-9);
        assert!((fit.coefficients["b*c"] + 2.0).abs() < 1e-9);
        let pe = &fit.anova["pure_error"];
        assert!((pe.ss - 0.02).abs() < 1e-12 && pe.df == 2);
        assert!(fit.anova["lack_of_fit"].ss.abs() < 1e-9);
    }

    #[test]
    fn too_few_runs_is_an_error() {
        let f: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let x = vec![vec![0.0, 0.0, 0.0]; 5];
        let data = DesignData::new(f, "y", x, vec![1.0; 5]).unwrap();
        let e = response_surface_fit(&data, &quadratic_terms(3))
            .unwrap_err()
            .to_string();
        assert!(e.contains("5 runs cannot fit 10"), "{e}");
    }

    #[test]
    fn distributions_match_tables() {
        // F(1, 7) upper 5 % point is 5.59; t(3) two-sided 5 % point is 3.182.
        assert!((f_sf(5.591, 1, 7) - 0.05).abs() < 2e-4);
        assert!((t_two_sided(3.182, 3) - 0.05).abs() < 2e-4);
        assert!((t_quantile_upper(0.025, 3) - 3.182).abs() < 1e-3);
    }
}
