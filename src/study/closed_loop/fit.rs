//! The statistics of the loop: weighted linear least squares in normalised units with a
//! Gaussian prior on the base parameters, information criteria (Schwarz 1978 BIC,
//! Akaike 1974 AIC) and leave-one-condition-out prediction errors.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// A linear problem in normalised units: rows are observations, `z` the normalised misfit of
/// the reference prediction ((y - f0)/sigma), `columns` the normalised sensitivities, `prior`
/// the prior SD of each coefficient (infinite: free), `group` the condition of each row.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Normalised misfit of the reference model.
    pub z: Vec<f64>,
    /// Normalised sensitivity columns (one per coefficient).
    pub columns: Vec<Vec<f64>>,
    /// Prior SD per coefficient in its own units (ridge 1/sd^2); `f64::INFINITY` for none.
    pub prior: Vec<f64>,
    /// Lower and upper bound per coefficient.
    pub bounds: Vec<(f64, f64)>,
    /// Condition index of each row (for leave-one-condition-out).
    pub group: Vec<usize>,
    /// Name of each coefficient (for the errors).
    pub names: Vec<String>,
}

/// A solved problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Coefficients.
    pub beta: Vec<f64>,
    /// Normalised residuals z - X beta.
    pub residuals: Vec<f64>,
    /// Sum of squared normalised residuals.
    pub chi2: f64,
    /// Leave-one-condition-out residuals of every row.
    pub held_out: Vec<f64>,
}

impl Problem {
    /// Fail unless every bound is ordered and not NaN, and the data and columns are finite;
    /// the error names the coefficient.
    pub fn check(&self) -> Result<()> {
        let name = |j: usize| self.names.get(j).cloned().unwrap_or(format!("#{j}"));
        for (j, &(lo, hi)) in self.bounds.iter().enumerate() {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::invalid(format!(
                    "coefficient `{}`: bounds [{lo}, {hi}] are inverted or NaN",
                    name(j)
                )));
            }
        }
        if let Some(j) =
            (0..self.columns.len()).find(|&j| self.columns[j].iter().any(|v| !v.is_finite()))
        {
            return Err(Error::invalid(format!(
                "coefficient `{}`: a sensitivity is not finite",
                name(j)
            )));
        }
        match self.z.iter().all(|v| v.is_finite()) {
            true => Ok(()),
            false => Err(Error::invalid(
                "a normalised misfit is not finite".to_string(),
            )),
        }
    }

    /// Solve on the rows where `keep` is true: ridge-regularised normal equations, then each
    /// coefficient clamped to its bounds and the others re-solved (one pass).
    pub fn solve_rows(&self, keep: &[bool]) -> Result<Vec<f64>> {
        self.check()?;
        let p = self.columns.len();
        let mut fixed: Vec<Option<f64>> = vec![None; p];
        let mut beta = self.normal_solve(keep, &fixed);
        for (j, b) in beta.iter().enumerate() {
            let (lo, hi) = self.bounds[j];
            if *b < lo || *b > hi || b.is_nan() {
                fixed[j] = Some(if *b > hi { hi } else { lo });
            }
        }
        if fixed.iter().any(Option::is_some) {
            beta = self.normal_solve(keep, &fixed);
        }
        Ok(beta)
    }

    /// Normal equations (X'X + diag(1/prior^2)) b = X'z over the kept rows, with some
    /// coefficients fixed.
    fn normal_solve(&self, keep: &[bool], fixed: &[Option<f64>]) -> Vec<f64> {
        let free: Vec<usize> = (0..self.columns.len())
            .filter(|&j| fixed[j].is_none())
            .collect();
        let mut beta: Vec<f64> = fixed.iter().map(|f| f.unwrap_or(0.0)).collect();
        if free.is_empty() {
            return beta;
        }
        let rows: Vec<usize> = (0..self.z.len()).filter(|&i| keep[i]).collect();
        let target: Vec<f64> = rows
            .iter()
            .map(|&i| {
                self.z[i]
                    - (0..beta.len())
                        .filter(|j| fixed[*j].is_some())
                        .map(|j| self.columns[j][i] * beta[j])
                        .sum::<f64>()
            })
            .collect();
        let x = DMatrix::from_fn(rows.len(), free.len(), |r, c| {
            self.columns[free[c]][rows[r]]
        });
        let mut a = x.transpose() * &x;
        for (c, &j) in free.iter().enumerate() {
            a[(c, c)] += 1.0 / (self.prior[j] * self.prior[j]) + 1e-12;
        }
        let b = x.transpose() * DVector::from_column_slice(&target);
        let sol = a
            .lu()
            .solve(&b)
            .unwrap_or_else(|| DVector::zeros(free.len()));
        for (c, &j) in free.iter().enumerate() {
            beta[j] = sol[c];
        }
        beta
    }

    /// Residuals z - X beta of every row.
    pub fn residuals(&self, beta: &[f64]) -> Vec<f64> {
        (0..self.z.len())
            .map(|i| {
                self.z[i]
                    - beta
                        .iter()
                        .zip(&self.columns)
                        .map(|(b, c)| b * c[i])
                        .sum::<f64>()
            })
            .collect()
    }

    /// Fit on all rows, and on all but each condition in turn for the held-out residuals.
    pub fn solve(&self) -> Result<Solution> {
        let n = self.z.len();
        let beta = self.solve_rows(&vec![true; n])?;
        let residuals = self.residuals(&beta);
        let mut held_out = vec![0.0; n];
        let groups = self.group.iter().copied().max().map_or(0, |g| g + 1);
        for g in 0..groups {
            let keep: Vec<bool> = self.group.iter().map(|&k| k != g).collect();
            let b = self.solve_rows(&keep)?;
            let r = self.residuals(&b);
            for i in (0..n).filter(|&i| !keep[i]) {
                held_out[i] = r[i];
            }
        }
        Ok(Solution {
            chi2: residuals.iter().map(|r| r * r).sum(),
            beta,
            residuals,
            held_out,
        })
    }
}

/// Root mean square.
pub fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Bayesian information criterion chi^2 + k ln n (Schwarz 1978; Gaussian errors of known SD).
pub fn bic(chi2: f64, k: usize, n: usize) -> f64 {
    chi2 + k as f64 * (n.max(1) as f64).ln()
}

/// Akaike information criterion chi^2 + 2 k (Akaike 1974; Gaussian errors of known SD).
pub fn aic(chi2: f64, k: usize) -> f64 {
    chi2 + 2.0 * k as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_linear_coefficient_and_holds_out() {
        let x: Vec<f64> = (0..6).map(|i| i as f64).collect();
        let p = Problem {
            z: x.iter().map(|v| 2.0 * v).collect(),
            columns: vec![x.clone()],
            prior: vec![f64::INFINITY],
            bounds: vec![(-10.0, 10.0)],
            group: (0..6).collect(),
            names: vec!["slope".into()],
        };
        let s = p.solve().unwrap();
        assert!((s.beta[0] - 2.0).abs() < 1e-9 && s.chi2 < 1e-12);
        assert!(rms(&s.held_out) < 1e-9);
        let clamped = Problem {
            bounds: vec![(0.0, 1.0)],
            ..p.clone()
        }
        .solve()
        .unwrap();
        assert_eq!(clamped.beta[0], 1.0);
    }

    #[test]
    fn inverted_or_nan_bounds_are_an_error_that_names_the_coefficient() {
        let p = Problem {
            z: vec![1.0, 2.0, 3.0],
            columns: vec![vec![1.0, 1.0, 1.0]],
            prior: vec![f64::INFINITY],
            bounds: vec![(0.0, -0.5)],
            group: vec![0, 1, 2],
            names: vec!["sphere_count".into()],
        };
        let e = p.solve().unwrap_err().to_string();
        assert!(e.contains("sphere_count") && e.contains("[0, -0.5]"), "{e}");
        let nan = Problem {
            bounds: vec![(0.0, f64::NAN)],
            ..p
        };
        assert!(nan.solve().unwrap_err().to_string().contains("NaN"));
    }
}
