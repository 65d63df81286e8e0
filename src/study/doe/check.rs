//! Design checks: do the data form the design they claim to be? Each finding is a warning that
//! names the runs (duplicated points, points that are not in the design, missing points,
//! unbalanced levels, non-orthogonal screening columns).

use super::data::DesignData;
use super::design::{box_behnken, central_composite, Alpha, DesignKind};
use std::collections::BTreeMap;

/// Tolerance for comparing coded levels.
const TOL: f64 = 1e-6;

/// Warnings for `data` read as a design of `kind` (empty when it is one).
pub fn check_design(kind: DesignKind, data: &DesignData) -> Vec<String> {
    let k = data.factors.len();
    match kind {
        DesignKind::PlackettBurman => check_screening(data),
        DesignKind::BoxBehnken => match box_behnken(k, 0) {
            Ok(d) => {
                let mut w = compare_points(data, &d.points, "Box-Behnken");
                w.extend(check_balance(data));
                w
            }
            Err(e) => vec![e.to_string()],
        },
        DesignKind::CentralComposite => {
            let alpha = infer_alpha(data);
            match central_composite(k, Alpha::Value(alpha), 0) {
                Ok(d) => {
                    let mut w = compare_points(data, &d.points, "central composite");
                    w.extend(check_balance(data));
                    w
                }
                Err(e) => vec![e.to_string()],
            }
        }
    }
}

/// The axial distance used in CCD data: the largest |x| over runs with one non-zero factor.
fn infer_alpha(data: &DesignData) -> f64 {
    data.x
        .iter()
        .filter(|r| r.iter().filter(|v| v.abs() > TOL).count() == 1)
        .flat_map(|r| r.iter().map(|v| v.abs()))
        .fold(1.0, f64::max)
}

/// `(E=1, G=-1, H=0)`.
pub fn format_point(factors: &[String], x: &[f64]) -> String {
    let parts: Vec<String> = factors
        .iter()
        .zip(x)
        .map(|(f, v)| format!("{f}={}", fmt_level(*v)))
        .collect();
    format!("({})", parts.join(", "))
}

fn fmt_level(v: f64) -> String {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

/// "runs 12 and 16", "runs 1, 2 and 3", "run 4".
pub fn list_runs(runs: &[&str]) -> String {
    match runs {
        [] => String::new(),
        [a] => format!("run {a}"),
        [rest @ .., last] => format!("runs {} and {last}", rest.join(", ")),
    }
}

fn key(x: &[f64]) -> Vec<i64> {
    x.iter().map(|v| (v / TOL).round() as i64).collect()
}

/// Group the runs by point (rounded key), keeping the first-seen order of points.
fn group_runs(data: &DesignData) -> Vec<(Vec<f64>, Vec<usize>)> {
    let mut index: BTreeMap<Vec<i64>, usize> = BTreeMap::new();
    let mut groups: Vec<(Vec<f64>, Vec<usize>)> = vec![];
    for (i, x) in data.x.iter().enumerate() {
        let g = *index.entry(key(x)).or_insert_with(|| {
            groups.push((x.clone(), vec![]));
            groups.len() - 1
        });
        groups[g].1.push(i);
    }
    groups
}

/// Compare the non-centre runs with the `expected` non-centre points of a design.
fn compare_points(data: &DesignData, expected: &[Vec<f64>], design: &str) -> Vec<String> {
    let mut w = vec![];
    let groups = group_runs(data);
    let expected_keys: BTreeMap<Vec<i64>, &Vec<f64>> =
        expected.iter().map(|p| (key(p), p)).collect();
    let is_centre = |x: &[f64]| x.iter().all(|v| v.abs() < TOL);
    let runs_of =
        |idx: &[usize]| -> Vec<&str> { idx.iter().map(|&i| data.runs[i].as_str()).collect() };
    let mut centres = 0;
    for (x, idx) in &groups {
        let p = format_point(&data.factors, x);
        if is_centre(x) {
            centres += idx.len();
        } else if !expected_keys.contains_key(&key(x)) {
            w.push(format!(
                "{} at {p}: not a point of the {design} design",
                list_runs(&runs_of(idx))
            ));
        } else if idx.len() > 1 {
            w.push(format!(
                "duplicated point: {} are the same point {p}; a {design} design has it once",
                list_runs(&runs_of(idx))
            ));
        }
    }
    let present: Vec<Vec<i64>> = groups.iter().map(|(x, _)| key(x)).collect();
    for (k, p) in &expected_keys {
        if !present.contains(k) {
            w.push(format!(
                "missing point: no run at {} of the {design} design",
                format_point(&data.factors, p)
            ));
        }
    }
    if centres == 0 {
        w.push(format!(
            "no centre points: the {design} design has no pure error"
        ));
    }
    w
}

/// Each factor should have as many runs at `-a` as at `+a`, for every level `a`.
fn check_balance(data: &DesignData) -> Vec<String> {
    let mut w = vec![];
    for (j, f) in data.factors.iter().enumerate() {
        let mut counts: BTreeMap<i64, usize> = BTreeMap::new();
        for r in &data.x {
            *counts.entry((r[j] / TOL).round() as i64).or_default() += 1;
        }
        for (&lv, &c) in counts.range(1..) {
            let neg = counts.get(&-lv).copied().unwrap_or(0);
            if neg != c {
                let l = fmt_level(lv as f64 * TOL);
                w.push(format!(
                    "unbalanced levels: factor {f} has {neg} runs at -{l} and {c} at +{l}"
                ));
            }
        }
        for (&lv, &c) in counts.range(..0) {
            if !counts.contains_key(&-lv) {
                let l = fmt_level(-lv as f64 * TOL);
                w.push(format!(
                    "unbalanced levels: factor {f} has {c} runs at -{l} and 0 at +{l}"
                ));
            }
        }
    }
    w
}

/// Two-level screening checks: levels +-1, balanced and orthogonal columns, and no repeated
/// runs (when `2^k >= n`, so that the runs can all differ).
fn check_screening(data: &DesignData) -> Vec<String> {
    let mut w = vec![];
    for (j, f) in data.factors.iter().enumerate() {
        let odd: Vec<&str> = (0..data.n_runs())
            .filter(|&i| (data.x[i][j].abs() - 1.0).abs() > TOL)
            .map(|i| data.runs[i].as_str())
            .collect();
        if !odd.is_empty() {
            w.push(format!(
                "factor {f}: {} not at a two-level setting (-1 or +1)",
                list_runs(&odd)
            ));
        }
    }
    w.extend(check_balance(data));
    let k = data.factors.len();
    for a in 0..k {
        for b in a + 1..k {
            let d: f64 = data.x.iter().map(|r| r[a] * r[b]).sum();
            if d.abs() > TOL {
                w.push(format!(
                    "factors {} and {} are not orthogonal (sum of products {d}): their effects are confounded in part",
                    data.factors[a], data.factors[b]
                ));
            }
        }
    }
    // with 2^k < n runs some points must repeat; otherwise a repeat is suspicious
    let distinct_possible = k >= 63 || (1usize << k) >= data.n_runs();
    for (x, idx) in group_runs(data).into_iter().filter(|_| distinct_possible) {
        if idx.len() > 1 {
            let runs: Vec<&str> = idx.iter().map(|&i| data.runs[i].as_str()).collect();
            w.push(format!(
                "duplicated point: {} are the same point {}",
                list_runs(&runs),
                format_point(&data.factors, &x)
            ));
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(points: Vec<Vec<f64>>) -> DesignData {
        let n = points.len();
        let f = vec!["E".to_string(), "G".into(), "H".into()];
        DesignData::new(f, "y", points, vec![1.0; n]).unwrap()
    }

    #[test]
    fn a_true_box_behnken_draws_no_warning() {
        let d = box_behnken(3, 5).unwrap();
        assert!(check_design(DesignKind::BoxBehnken, &data(d.points)).is_empty());
        let c = central_composite(3, Alpha::Rotatable, 4).unwrap();
        assert!(check_design(DesignKind::CentralComposite, &data(c.points)).is_empty());
    }

    #[test]
    fn duplicate_and_missing_points_are_named() {
        let mut p = box_behnken(3, 2).unwrap().points;
        p[3] = p[1].clone(); // (1, 1, 0) replaced by (1, -1, 0)
        let w = check_design(DesignKind::BoxBehnken, &data(p));
        let all = w.join("\n");
        assert!(
            all.contains("runs 2 and 4 are the same point (E=1, G=-1, H=0)"),
            "{all}"
        );
        assert!(
            all.contains("missing point: no run at (E=1, G=1, H=0)"),
            "{all}"
        );
        assert!(
            all.contains("factor G has 5 runs at -1 and 3 at +1"),
            "{all}"
        );
    }

    #[test]
    fn screening_checks_name_factors_and_runs() {
        let d = crate::study::doe::design::plackett_burman_runs(12, 8).unwrap();
        let f: Vec<String> = "ABCDEFGH".chars().map(String::from).collect();
        let ok = DesignData::new(f.clone(), "y", d.points.clone(), vec![1.0; 12]).unwrap();
        assert!(check_design(DesignKind::PlackettBurman, &ok).is_empty());
        let mut p = d.points.clone();
        p[0][1] = -p[0][1];
        p[5][2] = 0.5;
        p[7] = p[6].clone();
        let bad = DesignData::new(f, "y", p, vec![1.0; 12]).unwrap();
        let w = check_design(DesignKind::PlackettBurman, &bad).join("\n");
        assert!(
            w.contains("factor C: run 6 not at a two-level setting"),
            "{w}"
        );
        assert!(w.contains("factor B has"), "{w}");
        assert!(w.contains("factors A and B are not orthogonal"), "{w}");
        assert!(w.contains("duplicated point: runs 7 and 8"), "{w}");
    }

    #[test]
    fn run_lists_read_naturally() {
        assert_eq!(list_runs(&["3"]), "run 3");
        assert_eq!(list_runs(&["1", "2", "5"]), "runs 1, 2 and 5");
    }
}
