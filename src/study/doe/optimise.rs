//! Solving a fitted quadratic for a target response inside the design box.
//!
//! The solution set `{x in box : f(x) = target}` is a surface, not a point. It is sampled exactly:
//! along every grid line parallel to an axis the quadratic is a quadratic in one variable, whose
//! roots inside the box are points of the set. Its extent (min/max of each factor over the
//! samples) says how well the target pins the factors down; the point nearest a reference (the
//! design centre, or measured values) is then refined on the surface by projected steps.

use super::coding::Coding;
use super::model::Polynomial;
use crate::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// An axis-aligned box in coded units.
#[derive(Debug, Clone, PartialEq)]
pub struct CodedBox {
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
}

impl CodedBox {
    /// The design box `[-1, 1]^k`.
    pub fn unit(k: usize) -> Self {
        CodedBox {
            lo: vec![-1.0; k],
            hi: vec![1.0; k],
        }
    }

    /// Clamp `x` into the box.
    pub fn clamp(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = v.clamp(self.lo[i], self.hi[i]);
        }
    }

    /// The box centre.
    pub fn centre(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(a, b)| 0.5 * (a + b))
            .collect()
    }
}

/// Samples of a level set and their extent.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSet {
    /// Points with `f(x) = target` (to rounding), coded units.
    pub points: Vec<Vec<f64>>,
    /// Smallest value of each factor over the points (NaN when empty).
    pub min: Vec<f64>,
    /// Largest value of each factor over the points (NaN when empty).
    pub max: Vec<f64>,
}

/// Grid lines per axis so that a `k`-factor level set uses about `budget` lines per axis.
fn grid_resolution(k: usize, requested: usize, budget: usize) -> usize {
    if k <= 1 {
        return 1;
    }
    let cap = (budget as f64).powf(1.0 / (k - 1) as f64).floor() as usize;
    requested.min(cap).max(2)
}

/// Coordinates of grid node `idx` (mixed radix `res`) over the axes other than `skip`.
fn grid_point(bx: &CodedBox, skip: usize, mut idx: usize, res: usize) -> Vec<f64> {
    let k = bx.lo.len();
    let mut x = vec![0.0; k];
    for (a, xa) in x.iter_mut().enumerate() {
        if a == skip {
            continue;
        }
        let i = idx % res;
        idx /= res;
        *xa = bx.lo[a] + (bx.hi[a] - bx.lo[a]) * i as f64 / (res - 1) as f64;
    }
    x
}

/// Real roots of `a t^2 + b t + c = 0` (linear when `a` is negligible).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs()).max(1e-300);
    if a.abs() < 1e-12 * scale {
        return if b.abs() < 1e-14 * scale {
            vec![]
        } else {
            vec![-c / b]
        };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    // Numerically stable form (Numerical Recipes §5.6).
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut r = vec![q / a];
    if q != 0.0 {
        r.push(c / q);
    }
    r
}

/// Sample `{x in bx : model(x) = target}` on `resolution` grid lines per axis (fewer for many
/// factors, about 10^5 lines per axis at most). `model` must be at most quadratic in each factor.
pub fn level_set(model: &Polynomial, target: f64, bx: &CodedBox, resolution: usize) -> LevelSet {
    let k = bx.lo.len();
    let res = grid_resolution(k, resolution, 100_000);
    let lines = res.pow(k.saturating_sub(1) as u32);
    let mut points = vec![];
    for axis in 0..k {
        let (lo, hi) = (bx.lo[axis], bx.hi[axis]);
        for idx in 0..lines {
            let mut x = grid_point(bx, axis, idx, res);
            let mut at = |t: f64| {
                x[axis] = t;
                model.eval(&x) - target
            };
            // exact quadratic through three points t = lo, mid, hi
            let m = 0.5 * (lo + hi);
            let (f0, f1, f2) = (at(lo), at(m), at(hi));
            let h = 0.5 * (hi - lo);
            let a = (f0 - 2.0 * f1 + f2) / (2.0 * h * h);
            let b = (f2 - f0) / (2.0 * h);
            for s in quadratic_roots(a, b, f1) {
                if s.abs() <= h * (1.0 + 1e-12) {
                    let mut p = x.clone();
                    p[axis] = (m + s).clamp(lo, hi);
                    points.push(p);
                }
            }
        }
    }
    let fold = |init: f64, f: fn(f64, f64) -> f64| -> Vec<f64> {
        (0..k)
            .map(|a| {
                if points.is_empty() {
                    f64::NAN
                } else {
                    points.iter().map(|p| p[a]).fold(init, f)
                }
            })
            .collect()
    };
    LevelSet {
        min: fold(f64::INFINITY, f64::min),
        max: fold(f64::NEG_INFINITY, f64::max),
        points,
    }
}

/// The point of the level set nearest `reference` (Euclidean, coded units), refined on the
/// surface from the nearest sample; `None` when the set is empty.
pub fn nearest_on_level_set(
    model: &Polynomial,
    target: f64,
    bx: &CodedBox,
    set: &LevelSet,
    reference: &[f64],
) -> Option<Vec<f64>> {
    let d2 = |p: &[f64]| {
        p.iter()
            .zip(reference)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    let start = set
        .points
        .iter()
        .min_by(|a, b| d2(a).total_cmp(&d2(b)))?
        .clone();
    let refined = refine(model, target, bx, start.clone(), reference);
    let ok = (model.eval(&refined) - target).abs() < 1e-9 && d2(&refined) <= d2(&start) + 1e-12;
    Some(if ok { refined } else { start })
}

/// Alternate Newton projection onto `f = target` and tangential steps toward `reference`;
/// a coordinate held at a face of the box that the reference lies beyond stays there.
fn refine(
    model: &Polynomial,
    target: f64,
    bx: &CodedBox,
    mut x: Vec<f64>,
    reference: &[f64],
) -> Vec<f64> {
    let k = x.len();
    for iter in 0..600 {
        let free: Vec<bool> = (0..k)
            .map(|a| {
                let held_lo = x[a] <= bx.lo[a] && reference[a] <= x[a];
                let held_hi = x[a] >= bx.hi[a] && reference[a] >= x[a];
                !(held_lo || held_hi)
            })
            .collect();
        let g: Vec<f64> = (0..k)
            .map(|a| if free[a] { model.gradient(&x)[a] } else { 0.0 })
            .collect();
        let gg: f64 = g.iter().map(|v| v * v).sum();
        if gg < 1e-300 {
            break;
        }
        let r = model.eval(&x) - target;
        let mut d: Vec<f64> = (0..k)
            .map(|a| if free[a] { reference[a] - x[a] } else { 0.0 })
            .collect();
        let dg: f64 = d.iter().zip(&g).map(|(a, b)| a * b).sum();
        // the last iterations only project, so the result lies on the surface
        let toward = if iter < 550 { 0.5 } else { 0.0 };
        for a in 0..k {
            d[a] -= dg * g[a] / gg;
            x[a] += toward * d[a] - r * g[a] / gg;
        }
        bx.clamp(&mut x);
    }
    x
}

/// Smallest and largest model value over a grid of the box (`resolution` points per axis, fewer
/// for many factors), with the points where they occur.
pub fn model_range(
    model: &Polynomial,
    bx: &CodedBox,
    resolution: usize,
) -> ((f64, Vec<f64>), (f64, Vec<f64>)) {
    let k = bx.lo.len();
    let res = grid_resolution(k + 1, resolution, 1_000_000);
    let full = CodedBox {
        lo: [bx.lo.clone(), vec![0.0]].concat(),
        hi: [bx.hi.clone(), vec![0.0]].concat(),
    };
    let mut lo = (f64::INFINITY, vec![]);
    let mut hi = (f64::NEG_INFINITY, vec![]);
    for idx in 0..res.pow(k as u32) {
        let mut x = grid_point(&full, k, idx, res);
        x.truncate(k);
        let v = model.eval(&x);
        if v < lo.0 {
            lo = (v, x.clone());
        }
        if v > hi.0 {
            hi = (v, x);
        }
    }
    (lo, hi)
}

/// A point in coded (and, given a coding, actual) units with the model's prediction there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointReport {
    /// Coded values by factor.
    pub coded: BTreeMap<String, f64>,
    /// Actual values by factor (when a coding is known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actual: Option<BTreeMap<String, f64>>,
    /// Model prediction.
    pub predicted: f64,
    /// Euclidean distance from the reference point, coded units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_coded: Option<f64>,
}

/// Describe coded point `x`: values, actual values through `coding`, prediction.
pub fn point_report(
    model: &Polynomial,
    x: &[f64],
    coding: Option<&Coding>,
    reference: Option<&[f64]>,
) -> PointReport {
    let keyed = |v: &[f64]| {
        model
            .factors
            .iter()
            .cloned()
            .zip(v.iter().copied())
            .collect()
    };
    PointReport {
        coded: keyed(x),
        actual: coding.map(|c| keyed(&c.to_actual(x))),
        predicted: model.eval(x),
        distance_coded: reference.map(|r| {
            x.iter()
                .zip(r)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        }),
    }
}

/// The solution of `model(x) = target` inside a box.
#[derive(Debug, Clone, Serialize)]
pub struct TargetSolution {
    /// The target response.
    pub target: f64,
    /// Whether the target is reached inside the box.
    pub reachable: bool,
    /// Smallest and largest model value over the box (grid sampled).
    pub model_range: [f64; 2],
    /// Number of sampled points of the solution set.
    pub samples: usize,
    /// Extent `[min, max]` of each factor over the solution set, coded units.
    pub extent_coded: BTreeMap<String, [f64; 2]>,
    /// The same extent in actual units (when a coding is known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extent_actual: Option<BTreeMap<String, [f64; 2]>>,
    /// The reference point the nearest solution is measured from.
    pub reference: PointReport,
    /// The solution nearest the reference (absent when unreachable).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearest: Option<PointReport>,
    /// When unreachable: the box point whose prediction is closest to the target.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closest: Option<PointReport>,
}

/// Solve `model(x) = target` in `bx`: sample the solution set (`resolution` grid lines per axis),
/// report its extent and the solution nearest `reference` (coded units).
pub fn solve_target(
    model: &Polynomial,
    target: f64,
    bx: &CodedBox,
    reference: &[f64],
    coding: Option<&Coding>,
    resolution: usize,
) -> Result<TargetSolution> {
    let k = model.factors.len();
    check_reference(reference, k)?;
    if bx.lo.len() != k || bx.hi.len() != k {
        return Err(Error::invalid(format!(
            "box has {} dimensions for {k} factors",
            bx.lo.len()
        )));
    }
    let set = level_set(model, target, bx, resolution);
    let ((lo, xlo), (hi, xhi)) = model_range(model, bx, resolution.min(61));
    let names = &model.factors;
    let extent_coded: BTreeMap<String, [f64; 2]> = (0..k)
        .map(|a| (names[a].clone(), [set.min[a], set.max[a]]))
        .collect();
    let extent_actual = coding.filter(|_| !set.points.is_empty()).map(|c| {
        (0..k)
            .map(|a| {
                let f = &c.factors[a];
                let (u, v) = (f.to_actual(set.min[a]), f.to_actual(set.max[a]));
                (names[a].clone(), [u.min(v), u.max(v)])
            })
            .collect()
    });
    let nearest = nearest_on_level_set(model, target, bx, &set, reference);
    let closest = nearest.is_none().then(|| {
        if (lo - target).abs() < (hi - target).abs() {
            xlo
        } else {
            xhi
        }
    });
    Ok(TargetSolution {
        target,
        reachable: nearest.is_some(),
        model_range: [lo.min(hi), hi.max(lo)],
        samples: set.points.len(),
        extent_coded,
        extent_actual,
        reference: point_report(model, reference, coding, None),
        nearest: nearest.map(|x| point_report(model, &x, coding, Some(reference))),
        closest: closest.map(|x| point_report(model, &x, coding, Some(reference))),
    })
}

/// Check a reference point has one value per factor.
pub fn check_reference(reference: &[f64], k: usize) -> Result<()> {
    if reference.len() != k {
        return Err(Error::invalid(format!(
            "reference point has {} values for {k} factors",
            reference.len()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::doe::model::{quadratic_terms, Term};

    fn sphere() -> Polynomial {
        // f = x^2 + y^2 + z^2: level set f = 0.25 is the sphere of radius 0.5
        Polynomial {
            factors: vec!["x".into(), "y".into(), "z".into()],
            intercept: 0.0,
            terms: quadratic_terms(3)
                .into_iter()
                .map(|t| {
                    (
                        t,
                        if matches!(t, Term::Square(_)) {
                            1.0
                        } else {
                            0.0
                        },
                    )
                })
                .collect(),
        }
    }

    #[test]
    fn sphere_level_set_extent_and_nearest() {
        let m = sphere();
        let bx = CodedBox::unit(3);
        let s = level_set(&m, 0.25, &bx, 41);
        for p in &s.points {
            assert!((m.eval(p) - 0.25).abs() < 1e-9);
        }
        for a in 0..3 {
            assert!((s.min[a] + 0.5).abs() < 1e-9 && (s.max[a] - 0.5).abs() < 1e-9);
        }
        let n = nearest_on_level_set(&m, 0.25, &bx, &s, &[0.9, 0.0, 0.0]).unwrap();
        assert!((n[0] - 0.5).abs() < 1e-6 && n[1].abs() < 1e-6, "{n:?}");
    }

    #[test]
    fn nearest_point_on_a_face_of_the_box() {
        // x + y + 2z = 3.5: the nearest point to the origin, (7/12)(1, 1, 2), lies outside the
        // box; inside it the nearest is on the face z = 1: (0.75, 0.75, 1).
        let m = Polynomial {
            factors: vec!["x".into(), "y".into(), "z".into()],
            intercept: 0.0,
            terms: vec![
                (Term::Linear(0), 1.0),
                (Term::Linear(1), 1.0),
                (Term::Linear(2), 2.0),
            ],
        };
        let bx = CodedBox::unit(3);
        let s = level_set(&m, 3.5, &bx, 41);
        let n = nearest_on_level_set(&m, 3.5, &bx, &s, &[0.0; 3]).unwrap();
        for (a, b) in n.iter().zip([0.75, 0.75, 1.0]) {
            assert!((a - b).abs() < 1e-6, "{n:?}");
        }
    }

    #[test]
    fn unreachable_target_gives_empty_set() {
        let m = sphere();
        let s = level_set(&m, 5.0, &CodedBox::unit(3), 21);
        assert!(s.points.is_empty() && s.min[0].is_nan());
        let ((lo, _), (hi, _)) = model_range(&m, &CodedBox::unit(3), 21);
        assert!(lo.abs() < 1e-12 && (hi - 3.0).abs() < 1e-12);
    }

    #[test]
    fn roots_are_stable() {
        let r = quadratic_roots(1.0, -3.0, 2.0);
        assert!(
            r.iter().any(|v| (v - 1.0).abs() < 1e-12) && r.iter().any(|v| (v - 2.0).abs() < 1e-12)
        );
        assert_eq!(quadratic_roots(0.0, 2.0, -1.0), vec![0.5]);
        assert!(quadratic_roots(1.0, 0.0, 1.0).is_empty());
    }
}
