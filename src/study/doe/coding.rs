//! Coded <-> actual factor values, piecewise linear between tabulated levels.
//!
//! Evenly spaced levels give the usual `x = (a - centre) / half_range`. Unevenly spaced ones, like
//! the paper's Table 3 (E: -1, 0, +1 = 0.39, 0.45, 0.50), are mapped linearly on each segment, so
//! every tabulated level codes exactly to its coded value; outside the table the end segments are
//! extended (needed for CCD axial points).

use crate::table::{Row, Table};
use crate::{Error, Result};
use std::path::Path;

/// Coding of one factor: `(coded, actual)` knots sorted by coded value.
#[derive(Debug, Clone, PartialEq)]
pub struct FactorCoding {
    /// Factor name.
    pub name: String,
    /// Knots `(coded, actual)`, coded strictly increasing, actual strictly monotone.
    pub knots: Vec<(f64, f64)>,
}

impl FactorCoding {
    /// Build from knots; at least two, coded values distinct, actual values strictly monotone.
    pub fn new(name: impl Into<String>, mut knots: Vec<(f64, f64)>) -> Result<Self> {
        let name = name.into();
        knots.sort_by(|a, b| a.0.total_cmp(&b.0));
        if knots.len() < 2 {
            return Err(Error::invalid(format!(
                "coding of \"{name}\": need at least two levels"
            )));
        }
        let incr = knots[1].1 > knots[0].1;
        for w in knots.windows(2) {
            let ok_c = w[1].0 > w[0].0;
            let ok_a = if incr {
                w[1].1 > w[0].1
            } else {
                w[1].1 < w[0].1
            };
            if !ok_c || !ok_a {
                return Err(Error::invalid(format!(
                    "coding of \"{name}\": levels {:?} and {:?} are not strictly monotone",
                    w[0], w[1]
                )));
            }
        }
        Ok(FactorCoding { name, knots })
    }

    /// The even coding `low -> -1`, `high -> +1`.
    pub fn linear(name: impl Into<String>, low: f64, high: f64) -> Result<Self> {
        Self::new(name, vec![(-1.0, low), (1.0, high)])
    }

    /// Actual value of coded `x` (piecewise linear, end segments extended).
    pub fn to_actual(&self, x: f64) -> f64 {
        interpolate(&self.knots, x, false)
    }

    /// Coded value of actual `a` (inverse of [`FactorCoding::to_actual`]).
    pub fn to_coded(&self, a: f64) -> f64 {
        interpolate(&self.knots, a, true)
    }

    /// Actual values at coded -1 and +1 (low, high), whatever the direction.
    pub fn box_actual(&self) -> (f64, f64) {
        let (a, b) = (self.to_actual(-1.0), self.to_actual(1.0));
        (a.min(b), a.max(b))
    }
}

/// Piecewise-linear interpolation on `(x, y)` knots sorted by `x`; `inverse` swaps the roles.
fn interpolate(knots: &[(f64, f64)], v: f64, inverse: bool) -> f64 {
    let pts: Vec<(f64, f64)> = if inverse {
        let mut p: Vec<_> = knots.iter().map(|&(c, a)| (a, c)).collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    } else {
        knots.to_vec()
    };
    let n = pts.len();
    let k = (1..n - 1).find(|&k| v < pts[k].0).unwrap_or(n - 1);
    let (x0, y0) = pts[k - 1];
    let (x1, y1) = pts[k];
    y0 + (v - x0) * (y1 - y0) / (x1 - x0)
}

/// Codings of several factors, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Coding {
    /// One coding per factor.
    pub factors: Vec<FactorCoding>,
}

impl Coding {
    /// Coding of the named factor.
    pub fn get(&self, name: &str) -> Option<&FactorCoding> {
        self.factors.iter().find(|f| f.name == name)
    }

    /// Factor names in order.
    pub fn names(&self) -> Vec<String> {
        self.factors.iter().map(|f| f.name.clone()).collect()
    }

    /// Coded point -> actual point (same factor order).
    pub fn to_actual(&self, x: &[f64]) -> Vec<f64> {
        self.factors
            .iter()
            .zip(x)
            .map(|(f, &v)| f.to_actual(v))
            .collect()
    }

    /// Actual point -> coded point.
    pub fn to_coded(&self, a: &[f64]) -> Vec<f64> {
        self.factors
            .iter()
            .zip(a)
            .map(|(f, &v)| f.to_coded(v))
            .collect()
    }

    /// Codings restricted to (and reordered as) `names`; error naming a missing factor.
    pub fn select(&self, names: &[String]) -> Result<Coding> {
        let factors = names
            .iter()
            .map(|n| {
                self.get(n)
                    .cloned()
                    .ok_or_else(|| Error::invalid(format!("levels table has no factor \"{n}\"")))
            })
            .collect::<Result<_>>()?;
        Ok(Coding { factors })
    }

    /// Read a levels table. Two layouts are accepted:
    /// - one row per coded level: `level,E,G,H` (paper Table 3);
    /// - one row per factor: `factor,...,low,middle,high` (paper Table 2; `middle` optional).
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Coding> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|e| Error::file("levels table", path, e))?;
        Self::from_csv_str(&text, &path.display().to_string())
    }

    /// Parse a levels table from text; see [`Coding::from_csv`].
    pub fn from_csv_str(text: &str, source: &str) -> Result<Coding> {
        let t = Table::parse(text, source)?;
        let header = &t.header;
        let rows = &t.rows;
        let num = |r: &Row, c: usize| t.number(r, c);
        let col = |n: &str| t.column(n);
        if let Some(lc) = col("level") {
            let mut factors = vec![];
            for (c, name) in header.iter().enumerate().filter(|(c, _)| *c != lc) {
                let knots = rows
                    .iter()
                    .map(|r| Ok((num(r, lc)?, num(r, c)?)))
                    .collect::<Result<Vec<_>>>()?;
                factors.push(FactorCoding::new(name.clone(), knots)?);
            }
            return Ok(Coding { factors });
        }
        let (fc, lo, hi) = match (col("factor"), col("low"), col("high")) {
            (Some(f), Some(l), Some(h)) => (f, l, h),
            _ => {
                return Err(Error::invalid(format!(
                    "{source}: a levels table needs a `level` column, or `factor`, `low`, `high`"
                )))
            }
        };
        let mid = col("middle");
        let mut factors = vec![];
        for r in rows {
            let mut knots = vec![(-1.0, num(r, lo)?), (1.0, num(r, hi)?)];
            if let Some(m) = mid {
                knots.push((0.0, num(r, m)?));
            }
            factors.push(FactorCoding::new(t.cell(r, fc), knots)?);
        }
        Ok(Coding { factors })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uneven_levels_code_exactly_and_invert() {
        let e = FactorCoding::new("E", vec![(-1.0, 0.39), (0.0, 0.45), (1.0, 0.50)]).unwrap();
        assert!((e.to_actual(-1.0) - 0.39).abs() < 1e-12);
        assert!((e.to_actual(1.0) - 0.50).abs() < 1e-12);
        assert!((e.to_coded(0.43) - (-1.0 / 3.0)).abs() < 1e-12);
        assert!((e.to_coded(0.48) - 0.6).abs() < 1e-12);
        for x in [-1.7, -0.4, 0.0, 0.3, 1.5] {
            assert!((e.to_coded(e.to_actual(x)) - x).abs() < 1e-12);
        }
    }

    #[test]
    fn decreasing_coding_is_allowed() {
        let f = FactorCoding::linear("F", 2.0, 1.0).unwrap();
        assert!((f.to_coded(1.25) - 0.5).abs() < 1e-12);
        assert_eq!(f.box_actual(), (1.0, 2.0));
        assert!(FactorCoding::new("X", vec![(-1.0, 1.0), (0.0, 2.0), (1.0, 1.5)]).is_err());
    }

    #[test]
    fn both_table_layouts_parse() {
        let t3 = Coding::from_csv_str("level,E,G\n-1,0.39,0.42\n0,0.45,0.47\n1,0.50,0.51\n", "t3")
            .unwrap();
        assert_eq!(t3.names(), ["E", "G"]);
        assert!((t3.get("G").unwrap().to_coded(0.50) - 0.75).abs() < 1e-12);
        let t2 =
            Coding::from_csv_str("factor,name,low,middle,high\nA,p,0.3,0.4,0.5\n", "t2").unwrap();
        assert!((t2.get("A").unwrap().to_actual(0.5) - 0.45).abs() < 1e-12);
    }
}
