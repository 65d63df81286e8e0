//! Polynomial models in coded factors: terms, their names, and the model matrix.

use crate::{Error, Result};

/// One non-constant term of a polynomial model (factor indices into the data's factors).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Term {
    /// Main effect `x_i`.
    Linear(usize),
    /// Two-factor interaction `x_i x_j` (`i < j`).
    Interaction(usize, usize),
    /// Pure quadratic `x_i^2`.
    Square(usize),
}

impl Term {
    /// Value of the term at coded point `x`.
    pub fn eval(self, x: &[f64]) -> f64 {
        match self {
            Term::Linear(i) => x[i],
            Term::Interaction(i, j) => x[i] * x[j],
            Term::Square(i) => x[i] * x[i],
        }
    }

    /// Name after the factor names: `E`, `E*G`, `E^2`.
    pub fn name(self, factors: &[String]) -> String {
        match self {
            Term::Linear(i) => factors[i].clone(),
            Term::Interaction(i, j) => format!("{}*{}", factors[i], factors[j]),
            Term::Square(i) => format!("{}^2", factors[i]),
        }
    }

    /// Parse a term name (`E`, `E*G`, `E^2`) against the factor names.
    pub fn parse(s: &str, factors: &[String]) -> Result<Term> {
        let idx = |n: &str| {
            factors
                .iter()
                .position(|f| f == n.trim())
                .ok_or_else(|| Error::invalid(format!("term \"{s}\": no factor \"{n}\"")))
        };
        if let Some((a, b)) = s.split_once('*') {
            let (i, j) = (idx(a)?, idx(b)?);
            return if i == j {
                Ok(Term::Square(i))
            } else {
                Ok(Term::Interaction(i.min(j), i.max(j)))
            };
        }
        if let Some(a) = s.strip_suffix("^2") {
            return Ok(Term::Square(idx(a)?));
        }
        Ok(Term::Linear(idx(s)?))
    }

    /// Like [`Term::parse`], also accepting the paper's spellings `EG` (product of two factor
    /// names written together) and `E2` (square), when they are not factor names themselves.
    pub fn parse_lenient(s: &str, factors: &[String]) -> Result<Term> {
        if let Ok(t) = Term::parse(s, factors) {
            return Ok(t);
        }
        let s = s.trim();
        if let Some(a) = s.strip_suffix('2').or_else(|| s.strip_suffix('²')) {
            if let Ok(Term::Linear(i)) = Term::parse(a.trim(), factors) {
                return Ok(Term::Square(i));
            }
        }
        let splits: Vec<Term> = (1..s.len())
            .filter(|&c| s.is_char_boundary(c))
            .filter_map(|c| Term::parse(&format!("{}*{}", &s[..c], &s[c..]), factors).ok())
            .collect();
        match splits.as_slice() {
            [t] => Ok(*t),
            _ => Term::parse(s, factors),
        }
    }
}

/// Main effects only: `x_1 .. x_k`.
pub fn linear_terms(k: usize) -> Vec<Term> {
    (0..k).map(Term::Linear).collect()
}

/// Full quadratic in Design-Expert's order: linear, interactions (`i < j`), squares.
pub fn quadratic_terms(k: usize) -> Vec<Term> {
    let mut t = linear_terms(k);
    for i in 0..k {
        for j in i + 1..k {
            t.push(Term::Interaction(i, j));
        }
    }
    t.extend((0..k).map(Term::Square));
    t
}

/// A fitted or given polynomial: intercept plus coefficients of `terms`, in coded units.
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    /// Factor names.
    pub factors: Vec<String>,
    /// Constant term.
    pub intercept: f64,
    /// Terms and their coefficients.
    pub terms: Vec<(Term, f64)>,
}

impl Polynomial {
    /// Predicted response at coded point `x`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.intercept + self.terms.iter().map(|(t, b)| b * t.eval(x)).sum::<f64>()
    }

    /// Gradient at `x` (coded units).
    pub fn gradient(&self, x: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; x.len()];
        for &(t, b) in &self.terms {
            match t {
                Term::Linear(i) => g[i] += b,
                Term::Interaction(i, j) => {
                    g[i] += b * x[j];
                    g[j] += b * x[i];
                }
                Term::Square(i) => g[i] += 2.0 * b * x[i],
            }
        }
        g
    }

    /// Build from `(term name, coefficient)` pairs; `intercept` names the constant.
    pub fn from_named(factors: &[String], coefs: &[(String, f64)]) -> Result<Self> {
        let mut p = Polynomial {
            factors: factors.to_vec(),
            intercept: 0.0,
            terms: vec![],
        };
        for (name, b) in coefs {
            if name.eq_ignore_ascii_case("intercept") {
                p.intercept = *b;
            } else {
                p.terms.push((Term::parse_lenient(name, factors)?, *b));
            }
        }
        Ok(p)
    }

    /// From least-squares coefficients `beta` (intercept first, then one per term).
    pub fn from_coefficients(factors: &[String], terms: &[Term], beta: &[f64]) -> Self {
        Polynomial {
            factors: factors.to_vec(),
            intercept: beta[0],
            terms: terms
                .iter()
                .copied()
                .zip(beta[1..].iter().copied())
                .collect(),
        }
    }

    /// Coefficient of a term (0 when absent).
    pub fn coefficient(&self, term: Term) -> f64 {
        self.terms
            .iter()
            .find(|(t, _)| *t == term)
            .map_or(0.0, |(_, b)| *b)
    }
}

/// Model-matrix row `[1, t_1(x), .., t_p(x)]`.
pub fn model_row(terms: &[Term], x: &[f64]) -> Vec<f64> {
    std::iter::once(1.0)
        .chain(terms.iter().map(|t| t.eval(x)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_parse_round_trip() {
        let f: Vec<String> = ["E", "G", "H"].iter().map(|s| s.to_string()).collect();
        let q = quadratic_terms(3);
        let names: Vec<String> = q.iter().map(|t| t.name(&f)).collect();
        assert_eq!(
            names,
            ["E", "G", "H", "E*G", "E*H", "G*H", "E^2", "G^2", "H^2"]
        );
        for t in q {
            assert_eq!(Term::parse(&t.name(&f), &f).unwrap(), t);
        }
        assert!(Term::parse("E*Q", &f).is_err());
        assert_eq!(
            Term::parse_lenient("EG", &f).unwrap(),
            Term::Interaction(0, 1)
        );
        assert_eq!(Term::parse_lenient("H2", &f).unwrap(), Term::Square(2));
        assert!(Term::parse_lenient("EQ", &f).is_err());
    }

    #[test]
    fn gradient_matches_finite_difference() {
        let f: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
        let p = Polynomial {
            factors: f,
            intercept: 1.0,
            terms: quadratic_terms(2)
                .into_iter()
                .zip([1.0, -2.0, 0.5, 3.0, -1.0])
                .collect(),
        };
        let x = [0.3, -0.7];
        let g = p.gradient(&x);
        for i in 0..2 {
            let mut xp = x;
            xp[i] += 1e-6;
            assert!(((p.eval(&xp) - p.eval(&x)) / 1e-6 - g[i]).abs() < 1e-4);
        }
    }
}
