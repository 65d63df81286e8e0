//! Design generators in coded units: Plackett-Burman, Box-Behnken, central composite, and
//! steepest-ascent paths.
//!
//! Sources: Plackett & Burman (1946) cyclic generators; Box & Behnken (1960) Table of designs
//! for 3-7 factors; Montgomery, *Design and Analysis of Experiments*, §11.2 (steepest ascent)
//! and §11.4 (central composite designs).

use crate::{Error, Result};

/// The kind of a design, as named on the command line (`pb`, `bbd`, `ccd`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignKind {
    /// Two-level Plackett-Burman screening design.
    PlackettBurman,
    /// Three-level Box-Behnken response-surface design.
    BoxBehnken,
    /// Central composite response-surface design.
    CentralComposite,
}

impl std::str::FromStr for DesignKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "pb" | "plackett_burman" => Ok(DesignKind::PlackettBurman),
            "bbd" | "box_behnken" => Ok(DesignKind::BoxBehnken),
            "ccd" | "central_composite" => Ok(DesignKind::CentralComposite),
            _ => Err(Error::OutOfRange {
                field: "design".into(),
                value: s.into(),
                range: "pb, bbd or ccd".into(),
            }),
        }
    }
}

/// A design: coded points, one row per run, in standard order.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// What kind of design this is.
    pub kind: DesignKind,
    /// Coded factor settings, one row per run.
    pub points: Vec<Vec<f64>>,
}

/// Plackett-Burman (1946) first rows; the design is the cyclic shifts plus a row of all `-`.
fn pb_generator(runs: usize) -> Option<&'static str> {
    Some(match runs {
        8 => "+++-+--",
        12 => "++-+++---+-",
        16 => "++++-+-++--+---",
        20 => "++--++++-+-+----++-",
        24 => "+++++-+-++--++--+-+----",
        _ => return None,
    })
}

/// Plackett-Burman design for `n_factors` (1..=23): the smallest of 8, 12, 16, 20, 24 runs that
/// holds them; the first `n_factors` columns of the full design (the rest are dummy columns).
pub fn plackett_burman(n_factors: usize) -> Result<Design> {
    let runs = [8, 12, 16, 20, 24]
        .into_iter()
        .find(|&r| r > n_factors)
        .filter(|_| n_factors >= 1)
        .ok_or_else(|| Error::OutOfRange {
            field: "factors".into(),
            value: n_factors.to_string(),
            range: "[1, 23] for Plackett-Burman".into(),
        })?;
    plackett_burman_runs(runs, n_factors)
}

/// Plackett-Burman design with a given run count (8, 12, 16, 20 or 24) and `n_factors < runs`.
pub fn plackett_burman_runs(runs: usize, n_factors: usize) -> Result<Design> {
    let gen = pb_generator(runs).ok_or_else(|| Error::OutOfRange {
        field: "runs".into(),
        value: runs.to_string(),
        range: "8, 12, 16, 20 or 24".into(),
    })?;
    if n_factors == 0 || n_factors >= runs {
        return Err(Error::OutOfRange {
            field: "factors".into(),
            value: n_factors.to_string(),
            range: format!("[1, {}] for a {runs}-run Plackett-Burman", runs - 1),
        });
    }
    let g: Vec<f64> = gen
        .chars()
        .map(|c| if c == '+' { 1.0 } else { -1.0 })
        .collect();
    let m = g.len();
    let mut points: Vec<Vec<f64>> = (0..m)
        .map(|r| (0..n_factors).map(|c| g[(c + m - r) % m]).collect())
        .collect();
    points.push(vec![-1.0; n_factors]);
    Ok(Design {
        kind: DesignKind::PlackettBurman,
        points,
    })
}

/// Box-Behnken blocks (factor index sets varied together at +-1) for `k` factors, from Box &
/// Behnken (1960): all pairs for 3-5 factors, the published triples for 6 and 7.
fn bbd_blocks(k: usize) -> Option<Vec<Vec<usize>>> {
    let pairs = |k: usize| {
        let mut v = vec![];
        for i in 0..k {
            for j in i + 1..k {
                v.push(vec![i, j]);
            }
        }
        v
    };
    let triples = |t: &[[usize; 3]]| t.iter().map(|b| b.to_vec()).collect();
    Some(match k {
        3..=5 => pairs(k),
        6 => triples(&[
            [0, 1, 3],
            [1, 2, 4],
            [2, 3, 5],
            [0, 3, 4],
            [1, 4, 5],
            [0, 2, 5],
        ]),
        7 => triples(&[
            [3, 4, 5],
            [0, 5, 6],
            [1, 4, 6],
            [0, 1, 3],
            [2, 3, 6],
            [0, 2, 4],
            [1, 2, 5],
        ]),
        _ => return None,
    })
}

/// All `2^m` sign combinations, first factor fastest (standard order).
fn two_level_factorial(m: usize) -> Vec<Vec<f64>> {
    (0..1usize << m)
        .map(|r| {
            (0..m)
                .map(|c| if r >> c & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        })
        .collect()
}

/// Box-Behnken design for 3-7 factors with `centre_points` centre runs at the end.
pub fn box_behnken(k: usize, centre_points: usize) -> Result<Design> {
    let blocks = bbd_blocks(k).ok_or_else(|| Error::OutOfRange {
        field: "factors".into(),
        value: k.to_string(),
        range: "[3, 7] for Box-Behnken".into(),
    })?;
    let mut points = vec![];
    for b in &blocks {
        for signs in two_level_factorial(b.len()) {
            let mut p = vec![0.0; k];
            for (&f, s) in b.iter().zip(signs) {
                p[f] = s;
            }
            points.push(p);
        }
    }
    points.extend((0..centre_points).map(|_| vec![0.0; k]));
    Ok(Design {
        kind: DesignKind::BoxBehnken,
        points,
    })
}

/// Axial distance of a central composite design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Alpha {
    /// `alpha = (2^k)^(1/4)`: rotatable (Montgomery Eq 11.21).
    Rotatable,
    /// `alpha = 1`: face-centred, three levels.
    FaceCentred,
    /// `alpha = sqrt(k)`: spherical.
    Spherical,
    /// A given value.
    Value(f64),
}

impl Alpha {
    /// The axial distance for `k` factors.
    pub fn value(self, k: usize) -> f64 {
        match self {
            Alpha::Rotatable => (2f64.powi(k as i32)).powf(0.25),
            Alpha::FaceCentred => 1.0,
            Alpha::Spherical => (k as f64).sqrt(),
            Alpha::Value(a) => a,
        }
    }
}

/// The largest axial distance a CCD on `k` factors may use here: max(rotatable, spherical).
pub fn max_alpha(k: usize) -> f64 {
    Alpha::Rotatable.value(k).max(Alpha::Spherical.value(k))
}

/// Central composite design: full `2^k` factorial, `2k` axial points at `+-alpha`, then centres.
pub fn central_composite(k: usize, alpha: Alpha, centre_points: usize) -> Result<Design> {
    if !(2..=8).contains(&k) {
        return Err(Error::OutOfRange {
            field: "factors".into(),
            value: k.to_string(),
            range: "[2, 8] for a central composite design".into(),
        });
    }
    let a = alpha.value(k);
    crate::error::check_range("alpha", a, 0.0, max_alpha(k), false, true)?;
    let mut points = two_level_factorial(k);
    for f in 0..k {
        for s in [-a, a] {
            let mut p = vec![0.0; k];
            p[f] = s;
            points.push(p);
        }
    }
    points.extend((0..centre_points).map(|_| vec![0.0; k]));
    Ok(Design {
        kind: DesignKind::CentralComposite,
        points,
    })
}

/// Steepest-ascent path (Montgomery §11.2): `origin + j * delta`, `j = 0..n_points`, where
/// `delta_i = step * b_i / max|b|` moves the factor with the largest coefficient `b` by `step`
/// (coded units) and the others in proportion. Negate `b` for steepest descent.
pub fn steepest_ascent(
    origin: &[f64],
    b: &[f64],
    step: f64,
    n_points: usize,
) -> Result<Vec<Vec<f64>>> {
    if origin.len() != b.len() {
        return Err(Error::invalid(format!(
            "steepest ascent: {} origin values for {} coefficients",
            origin.len(),
            b.len()
        )));
    }
    let bmax = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if bmax == 0.0 {
        return Err(Error::invalid("steepest ascent: all coefficients are zero"));
    }
    let delta: Vec<f64> = b.iter().map(|v| step * v / bmax).collect();
    Ok(path(origin, &delta, n_points))
}

/// Path with a given step per factor: `start + j * step`, `j = 0..n_points` (any units).
pub fn path(start: &[f64], step: &[f64], n_points: usize) -> Vec<Vec<f64>> {
    (0..n_points)
        .map(|j| {
            start
                .iter()
                .zip(step)
                .map(|(s, d)| s + j as f64 * d)
                .collect()
        })
        .collect()
}

/// The paper's steepest-ascent layout (Table 6): each factor moves across its whole range in
/// `n_points` equal steps, from the end that gives the lower response to the end that gives the
/// higher one (by the sign of its effect), so the response increases along the path.
pub fn range_path(
    low: &[f64],
    high: &[f64],
    effects: &[f64],
    n_points: usize,
) -> Result<Vec<Vec<f64>>> {
    if low.len() != high.len() || low.len() != effects.len() || n_points < 2 {
        return Err(Error::invalid(
            "range path: low, high and effects must have the same length, and n_points >= 2",
        ));
    }
    let (start, step): (Vec<f64>, Vec<f64>) = low
        .iter()
        .zip(high)
        .zip(effects)
        .map(|((&l, &h), &e)| {
            let (a, b) = if e >= 0.0 { (l, h) } else { (h, l) };
            (a, (b - a) / (n_points - 1) as f64)
        })
        .unzip();
    Ok(path(&start, &step, n_points))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: &[Vec<f64>], i: usize, j: usize) -> f64 {
        a.iter().map(|r| r[i] * r[j]).sum()
    }

    #[test]
    fn plackett_burman_columns_are_balanced_and_orthogonal() {
        for runs in [8, 12, 16, 20, 24] {
            let d = plackett_burman_runs(runs, runs - 1).unwrap();
            assert_eq!(d.points.len(), runs);
            for i in 0..runs - 1 {
                let s: f64 = d.points.iter().map(|r| r[i]).sum();
                assert_eq!(s, 0.0, "{runs} runs, column {i} unbalanced");
                for j in 0..i {
                    assert_eq!(dot(&d.points, i, j), 0.0, "{runs} runs: columns {i},{j}");
                }
            }
        }
        assert_eq!(plackett_burman(8).unwrap().points.len(), 12);
        assert!(plackett_burman(24).is_err());
    }

    #[test]
    fn box_behnken_sizes_and_balance() {
        for (k, n) in [(3, 12), (4, 24), (5, 40), (6, 48), (7, 56)] {
            let d = box_behnken(k, 5).unwrap();
            assert_eq!(d.points.len(), n + 5, "k={k}");
            for f in 0..k {
                let plus = d.points.iter().filter(|r| r[f] == 1.0).count();
                let minus = d.points.iter().filter(|r| r[f] == -1.0).count();
                assert_eq!(plus, minus, "k={k} factor {f}");
                assert!(plus > 0);
                for g in 0..f {
                    assert_eq!(dot(&d.points, f, g), 0.0, "k={k}");
                }
            }
        }
        assert!(box_behnken(2, 1).is_err() && box_behnken(8, 1).is_err());
    }

    #[test]
    fn central_composite_layout() {
        let d = central_composite(3, Alpha::Rotatable, 6).unwrap();
        assert_eq!(d.points.len(), 8 + 6 + 6);
        assert!((d.points[8][0] + 1.681793).abs() < 1e-6);
        assert!(central_composite(3, Alpha::Value(3.0), 1).is_err());
    }

    #[test]
    fn steepest_ascent_moves_in_proportion() {
        let p = steepest_ascent(&[0.0, 0.0], &[2.0, -1.0], 0.5, 3).unwrap();
        assert_eq!(p[2], vec![1.0, -0.5]);
        let r = range_path(&[0.39, 0.11], &[0.61, 0.32], &[2.6, -0.9], 5).unwrap();
        assert!((r[0][0] - 0.39).abs() < 1e-12 && (r[4][0] - 0.61).abs() < 1e-12);
        assert!((r[0][1] - 0.32).abs() < 1e-12 && (r[4][1] - 0.11).abs() < 1e-12);
    }
}
