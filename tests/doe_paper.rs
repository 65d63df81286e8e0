//! The paper's own tables through the DOE library and CLI (docs/doe.md explains each figure).
//!
//! "Reproduced to the printed digit" means: the computed value rounds to the printed value at
//! the printed number of decimals (|computed - printed| <= half a unit in the last printed place).

use clumpdem::study::doe::{
    self, optimise, Coding, Columns, DesignData, DesignKind, Fit, Polynomial, ScreeningFit,
    SurfaceFit,
};
use std::collections::BTreeMap;
use std::process::Command;

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/paper");

fn asset(name: &str) -> String {
    format!("{PAPER}/{name}")
}

fn load(name: &str) -> DesignData {
    DesignData::from_csv(asset(name), &Columns::default()).unwrap()
}

/// Rows of a CSV as maps column -> cell text (printed values keep their digits).
fn printed(name: &str) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(asset(name)).unwrap();
    let h = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .zip(rec.iter())
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        })
        .collect()
}

/// Does `value` round to the printed text `p` at its number of decimals?
fn rounds_to(value: f64, p: &str) -> bool {
    let decimals = p.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let printed: f64 = p.parse().unwrap();
    (value - printed).abs() <= 0.5 * 10f64.powi(-decimals) + 1e-9
}

fn assert_rounds_to(what: &str, value: f64, p: &str) {
    assert!(rounds_to(value, p), "{what}: computed {value}, printed {p}");
}

// ---- independent computations from the tables (no library code) ----

/// The factor columns and the response of a design CSV, read here with the csv crate.
fn table(name: &str, factors: &[&str]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let rows = printed(name);
    let x = rows
        .iter()
        .map(|r| factors.iter().map(|f| r[*f].parse().unwrap()).collect())
        .collect();
    let y = rows
        .iter()
        .map(|r| r["angle_deg"].parse().unwrap())
        .collect();
    (x, y)
}

/// The full quadratic in (E, G, H), in Eq 11's order: 1, E, G, H, EG, EH, GH, E^2, G^2, H^2.
fn quadratic_row(x: &[f64]) -> Vec<f64> {
    let (e, g, h) = (x[0], x[1], x[2]);
    vec![1.0, e, g, h, e * g, e * h, g * h, e * e, g * g, h * h]
}

/// Ordinary least squares by the normal equations: (coefficients, (X'X)^-1).
fn ols(rows: &[Vec<f64>], y: &[f64]) -> (Vec<f64>, nalgebra::DMatrix<f64>) {
    let x = nalgebra::DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    let inv = (x.transpose() * &x).try_inverse().unwrap();
    let b = &inv * x.transpose() * nalgebra::DVector::from_column_slice(y);
    (b.iter().copied().collect(), inv)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(u, v)| u * v).sum()
}

/// Fit statistics of the quadratic on the corrected Table 7, computed from their definitions.
struct Quadratic {
    beta: Vec<f64>,
    r2: f64,
    adj_r2: f64,
    /// PRESS from 17 leave-one-out refits (the definition, not the hat-matrix shortcut).
    pred_r2: f64,
    /// Design-Expert: (max - min prediction at the design points) / sqrt(mean prediction
    /// variance), the variance MSE h_ii from the hat-matrix diagonal.
    adeq_precision: f64,
}

fn quadratic_on_table7() -> Quadratic {
    let (x, y) = table("table7_bbd_runs_corrected.csv", &["E", "G", "H"]);
    let rows: Vec<Vec<f64>> = x.iter().map(|p| quadratic_row(p)).collect();
    let (n, p) = (rows.len(), rows[0].len());
    let (beta, inv) = ols(&rows, &y);
    let fitted: Vec<f64> = rows.iter().map(|r| dot(r, &beta)).collect();
    let ybar = y.iter().sum::<f64>() / n as f64;
    let sst: f64 = y.iter().map(|v| (v - ybar).powi(2)).sum();
    let sse: f64 = y.iter().zip(&fitted).map(|(a, b)| (a - b).powi(2)).sum();
    let r2 = 1.0 - sse / sst;
    let press: f64 = (0..n)
        .map(|i| {
            let keep = |v: &[Vec<f64>]| -> Vec<Vec<f64>> {
                (0..n).filter(|&j| j != i).map(|j| v[j].clone()).collect()
            };
            let yk: Vec<f64> = (0..n).filter(|&j| j != i).map(|j| y[j]).collect();
            let (b, _) = ols(&keep(&rows), &yk);
            (y[i] - dot(&rows[i], &b)).powi(2)
        })
        .sum();
    let mse = sse / (n - p) as f64;
    let xtx_inv = |r: &[f64]| {
        let v = nalgebra::DVector::from_column_slice(r);
        (v.transpose() * &inv * &v)[(0, 0)]
    };
    let mean_var = rows.iter().map(|r| mse * xtx_inv(r)).sum::<f64>() / n as f64;
    let (lo, hi) = fitted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    Quadratic {
        beta,
        r2,
        adj_r2: 1.0 - (1.0 - r2) * (n - 1) as f64 / (n - p) as f64,
        pred_r2: 1.0 - press / sst,
        adeq_precision: (hi - lo) / mean_var.sqrt(),
    }
}

/// Eq 11 with the coefficients as printed in Table 8, evaluated here.
fn eq11_printed(x: &[f64]) -> f64 {
    let rows = printed("table8_eq11_reported.csv");
    let c: Vec<f64> = rows
        .iter()
        .filter(|r| !r["coefficient_eq11"].is_empty())
        .map(|r| r["coefficient_eq11"].parse().unwrap())
        .collect();
    dot(&c, &quadratic_row(x))
}

/// Plackett-Burman statistics of Table 4 from the definitions: effect = mean at +1 minus mean
/// at -1, SS = N effect^2 / 4 (orthogonal +-1 columns), error = the 3 unassigned columns
/// (total SS minus the factors'), and the two-sided p of t = effect / (2 sqrt(MSE / N)) with
/// 3 d.o.f. from the closed form of Student's t for 3 d.o.f.:
/// P(|T| > t) = 1 - (2/pi) (atan(t/sqrt 3) + (t/sqrt 3) / (1 + t^2/3)).
struct Screening {
    effects: Vec<f64>,
    total_ss: f64,
    contribution_pct: Vec<f64>,
    p: Vec<f64>,
}

fn screening_of_table4(name: &str) -> Screening {
    let factors = ["A", "B", "C", "D", "E", "F", "G", "H"];
    let (x, y) = table(name, &factors);
    let n = y.len() as f64;
    let ybar = y.iter().sum::<f64>() / n;
    let total_ss: f64 = y.iter().map(|v| (v - ybar).powi(2)).sum();
    let effects: Vec<f64> = (0..factors.len())
        .map(|j| {
            let at = |s: f64| {
                let v: Vec<f64> = (0..y.len())
                    .filter(|&i| x[i][j] == s)
                    .map(|i| y[i])
                    .collect();
                v.iter().sum::<f64>() / v.len() as f64
            };
            at(1.0) - at(-1.0)
        })
        .collect();
    let ss: Vec<f64> = effects.iter().map(|e| n * e * e / 4.0).collect();
    let mse = (total_ss - ss.iter().sum::<f64>()) / 3.0;
    let p = effects
        .iter()
        .map(|e| {
            let u = (e / (2.0 * (mse / n).sqrt())).abs() / 3f64.sqrt();
            1.0 - 2.0 / std::f64::consts::PI * (u.atan() + u / (1.0 + u * u))
        })
        .collect();
    Screening {
        contribution_pct: ss.iter().map(|s| 100.0 * s / total_ss).collect(),
        effects,
        total_ss,
        p,
    }
}

fn screening(name: &str) -> ScreeningFit {
    match doe::fit_design(DesignKind::PlackettBurman, &load(name)).unwrap() {
        Fit::Screening(f) => f,
        Fit::Surface(_) => unreachable!(),
    }
}

fn surface(name: &str) -> SurfaceFit {
    match doe::fit_design(DesignKind::BoxBehnken, &load(name)).unwrap() {
        Fit::Surface(f) => f,
        Fit::Screening(_) => unreachable!(),
    }
}

/// Table 4 as printed: least-squares effects (mean at +1 minus mean at -1) against the
/// hand-worked values, exact; the total sum of squares, the effects and each factor's t-test p
/// (3 error d.o.f.) against the computation here from the table (1e-9); Table 5's ranks.
#[test]
fn table4_least_squares_effects_and_ranks() {
    let f = screening("table4_pb_runs.csv");
    let expect = [
        ("A", 0.3),
        ("B", -0.09),
        ("C", 0.06),
        ("D", 1.18 / 3.0),
        ("E", 7.75 / 3.0),
        ("F", 1.12 / 3.0),
        ("G", 0.55),
        ("H", 2.89 / 3.0),
    ];
    for (k, v) in expect {
        assert!((f.effects[k] - v).abs() < 1e-9, "{k}: {}", f.effects[k]);
        // SS = N effect^2 / 4 for a balanced two-level column
        assert!((f.sum_of_squares[k] - 3.0 * v * v).abs() < 1e-9);
    }
    let own = screening_of_table4("table4_pb_runs.csv");
    assert!((f.total_ss - own.total_ss).abs() < 1e-9 * own.total_ss);
    assert_eq!(f.error_df, 3, "12 runs - 1 - 8 factors = 3 dummy columns");
    // the ranks of Table 5 are reproduced exactly
    for row in printed("table5_pb_significance_reported.csv") {
        assert_eq!(
            f.rank[&row["factor"]].to_string(),
            row["rank"],
            "{}",
            row["factor"]
        );
    }
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    // t and p with 3 error d.o.f. against the closed form (1e-9: both are exact formulas, the
    // library's through statrs): only E is significant at 5 %
    let p = f.p.as_ref().unwrap();
    for (k, (name, _)) in expect.iter().enumerate() {
        assert!((own.effects[k] - f.effects[*name]).abs() < 1e-9, "{name}");
        assert!(
            (p[*name] - own.p[k]).abs() < 1e-9,
            "{name}: {} vs {}",
            p[*name],
            own.p[k]
        );
    }
    assert!(p["E"] < 0.05 && own.p[4] < 0.05);
    assert!(p.iter().filter(|(_, &v)| v < 0.05).count() == 1);
}

/// Table 5's effects, mean squares and contributions are NOT those of Table 4 as printed:
/// each printed effect differs from the least-squares one by 0.013-0.02.
#[test]
fn table5_differs_from_table4_as_printed() {
    let f = screening("table4_pb_runs.csv");
    let rows = printed("table5_pb_significance_reported.csv");
    let mut mismatched = 0;
    for row in &rows {
        let k = &row["factor"];
        let d = (f.effects[k] - row["effect"].parse::<f64>().unwrap()).abs();
        assert!(d < 0.021, "{k}: off by {d}");
        if !rounds_to(f.effects[k], &row["effect"]) {
            mismatched += 1;
        }
    }
    assert_eq!(
        mismatched, 8,
        "no printed effect is reproduced from the printed Table 4"
    );
    // E's contribution 100 SS_E / SS_total, computed here from Table 4 (1e-9)
    let own = screening_of_table4("table4_pb_runs.csv");
    assert!((f.contribution_pct["E"] - own.contribution_pct[4]).abs() < 1e-9);
}

/// With run 6 at 26.93 deg instead of the printed 26.83 (a one-digit misprint), Table 4
/// reproduces every printed figure of Table 5: effect, mean square, contribution %, rank.
#[test]
fn table5_reproduced_with_run6_at_26_93() {
    let f = screening("table4_pb_runs_run6_26.93.csv");
    for row in printed("table5_pb_significance_reported.csv") {
        let k = &row["factor"];
        assert_rounds_to(&format!("{k} effect"), f.effects[k], &row["effect"]);
        assert_rounds_to(&format!("{k} MS"), f.sum_of_squares[k], &row["mean_square"]);
        assert_rounds_to(
            &format!("{k} %"),
            f.contribution_pct[k],
            &row["influence_ratio_pct"],
        );
        assert_eq!(f.rank[k].to_string(), row["rank"]);
    }
    // the file differs from the printed Table 4 in that one cell only
    let (a, b) = (
        load("table4_pb_runs.csv"),
        load("table4_pb_runs_run6_26.93.csv"),
    );
    assert_eq!(a.x, b.x);
    let diff: Vec<usize> = (0..12).filter(|&i| a.y[i] != b.y[i]).collect();
    assert_eq!(diff, [5]);
    assert_eq!((a.y[5], b.y[5]), (26.83, 26.93));
}

fn term_key(printed: &str) -> String {
    match printed {
        "EG" => "E*G".into(),
        "EH" => "E*H".into(),
        "GH" => "G*H".into(),
        t if t.ends_with('2') => format!("{}^2", &t[..1]),
        t => t.into(),
    }
}

/// Round half to even at `d` decimals, on the decimal value (float noise removed first).
fn round_half_even(x: f64, d: i32) -> f64 {
    let s = (x * 10f64.powi(d) * 1e6).round() / 1e6;
    let r = if (s - s.trunc()).abs() == 0.5 {
        if s.trunc() as i64 % 2 == 0 {
            s.trunc()
        } else {
            s.trunc() + s.signum()
        }
    } else {
        s.round()
    };
    r / 10f64.powi(d)
}

/// The corrected Table 7 gives Eq 11 and every figure of Table 8 to the printed digit, R^2
/// and CV as printed in the text; adjusted and predicted R^2 and adequate precision, which
/// the paper does not print, against their definitions computed here (1e-9).
#[test]
fn table7_corrected_reproduces_eq11_and_table8() {
    let f = surface("table7_bbd_runs_corrected.csv");
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    for row in printed("table8_eq11_reported.csv") {
        let t = row["term"].as_str();
        let key = match t {
            "intercept" => "intercept".to_string(),
            "model" | "residual" | "lack_of_fit" | "pure_error" => t.to_string(),
            _ => term_key(t),
        };
        let c = &row["coefficient_eq11"];
        if !c.is_empty() {
            let b = f.coefficients[&key];
            if key == "E*G" {
                // 1.505 exactly: a tie at two decimals, printed 1.50 (half to even)
                assert!((b - 1.505).abs() < 1e-9, "{b}");
                assert_eq!(round_half_even(b, 2), 1.50);
            } else {
                assert_rounds_to(&format!("coefficient {key}"), b, c);
            }
        }
        if key == "intercept" {
            continue;
        }
        let a = &f.anova[&key];
        assert_eq!(a.df.to_string(), row["df"], "{key} df");
        assert_rounds_to(&format!("{key} MS"), a.ms.unwrap(), &row["mean_square"]);
        if !row["F"].is_empty() {
            assert_rounds_to(&format!("{key} F"), a.f.unwrap(), &row["F"]);
        }
        match row["p"].as_str() {
            "" => assert!(a.p.is_none()),
            "0.0000" => assert!(a.p.unwrap() < 1e-4, "{key}: printed <0.0001"),
            p => assert_rounds_to(&format!("{key} p"), a.p.unwrap(), p),
        }
    }
    assert_eq!(f.anova["cor_total"].df, 16);
    assert_rounds_to("R^2", f.r_squared, "0.9686");
    assert_rounds_to("CV %", f.cv_pct, "2.92");
    // not printed in the paper: against their definitions computed here from the table
    // (leave-one-out refits for PRESS, the hat diagonal for the prediction variance); 1e-9,
    // the rounding of two different routes through the same linear algebra
    let own = quadratic_on_table7();
    assert!((f.r_squared - own.r2).abs() < 1e-9);
    assert!(
        (f.adj_r_squared - own.adj_r2).abs() < 1e-9,
        "{}",
        own.adj_r2
    );
    assert!(
        (f.pred_r_squared.unwrap() - own.pred_r2).abs() < 1e-9,
        "{}",
        own.pred_r2
    );
    assert!((f.adeq_precision - own.adeq_precision).abs() < 1e-9 * own.adeq_precision);
}

/// Table 7 as printed is not a Box-Behnken design: runs 12 and 16 are one point, one is missing.
#[test]
fn table7_as_printed_draws_design_warnings() {
    let f = surface("table7_bbd_runs_as_printed.csv");
    let w = f.warnings.join("\n");
    assert!(
        w.contains("duplicated point: runs 12 and 16 are the same point (E=1, G=-1, H=0)"),
        "{w}"
    );
    assert!(
        w.contains("missing point: no run at (E=1, G=1, H=0)"),
        "{w}"
    );
    assert!(
        w.contains("unbalanced levels: factor G has 5 runs at -1 and 3 at +1"),
        "{w}"
    );
    // and it does not give Table 8: E's mean square is 3.27, not 14.07
    assert!(!rounds_to(f.anova["E"].ms.unwrap(), "14.07"));
}

fn eq11() -> Polynomial {
    let f: Vec<String> = ["E", "G", "H"].iter().map(|s| s.to_string()).collect();
    let rows = printed("table8_eq11_reported.csv");
    let pairs: Vec<(String, f64)> = rows
        .iter()
        .filter(|r| !r["coefficient_eq11"].is_empty())
        .map(|r| (r["term"].clone(), r["coefficient_eq11"].parse().unwrap()))
        .collect();
    Polynomial::from_named(&f, &pairs).unwrap()
}

fn table3() -> Coding {
    Coding::from_csv(asset("table3_bbd_levels.csv")).unwrap()
}

/// The paper's optimum (0.43, 0.50, 0.12) codes to (-1/3, 0.75, -5/6) through Table 3 and
/// Eq 11 predicts 25.79 deg there, not the 24.57 deg target: the library's Eq 11 and fitted
/// model against the printed coefficients and a least-squares fit computed here (1e-9).
#[test]
fn paper_optimum_on_eq11() {
    let x = table3().to_coded(&[0.43, 0.50, 0.12]);
    for (a, b) in x.iter().zip([-1.0 / 3.0, 0.75, -5.0 / 6.0]) {
        assert!((a - b).abs() < 1e-12, "{x:?}");
    }
    let on_eq11 = eq11().eval(&x);
    assert!((on_eq11 - eq11_printed(&x)).abs() < 1e-9, "{on_eq11}");
    assert!(rounds_to(on_eq11, "25.79") && on_eq11 > 24.57 + 1.0);
    let fitted = surface("table7_bbd_runs_corrected.csv").model.eval(&x);
    let own = dot(&quadratic_row(&x), &quadratic_on_table7().beta);
    assert!((fitted - own).abs() < 1e-9, "{fitted} vs {own}");
}

/// Range (min, max) of a quadratic `g(u, v)` over the square [-1, 1]^2: the corners, the
/// stationary point of each edge and the interior stationary point (the coefficients read off
/// by differences, exact for a quadratic).
fn range_on_square(g: &dyn Fn(f64, f64) -> f64) -> (f64, f64) {
    let mut c = vec![];
    for (u, v) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        c.push(g(u, v));
    }
    let stationary = |f: &dyn Fn(f64) -> f64| {
        let a = 0.5 * (f(1.0) - 2.0 * f(0.0) + f(-1.0));
        let b = 0.5 * (f(1.0) - f(-1.0));
        (a != 0.0)
            .then(|| -b / (2.0 * a))
            .filter(|t| t.abs() <= 1.0)
    };
    for s in [-1.0, 1.0] {
        if let Some(t) = stationary(&|t| g(s, t)) {
            c.push(g(s, t));
        }
        if let Some(t) = stationary(&|t| g(t, s)) {
            c.push(g(t, s));
        }
    }
    let (g0, gu, gv) = (
        g(0.0, 0.0),
        0.5 * (g(1.0, 0.0) - g(-1.0, 0.0)),
        0.5 * (g(0.0, 1.0) - g(0.0, -1.0)),
    );
    let huu = g(1.0, 0.0) - 2.0 * g0 + g(-1.0, 0.0);
    let hvv = g(0.0, 1.0) - 2.0 * g0 + g(0.0, -1.0);
    let huv = 0.25 * (g(1.0, 1.0) - g(1.0, -1.0) - g(-1.0, 1.0) + g(-1.0, -1.0));
    let det = huu * hvv - huv * huv;
    if det != 0.0 {
        let (u, v) = ((-gu * hvv + gv * huv) / det, (-gv * huu + gu * huv) / det);
        if u.abs() <= 1.0 && v.abs() <= 1.0 {
            c.push(g(u, v));
        }
    }
    c.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// Exact extent of factor `axis` over `{x in [-1, 1]^3 : f(x) = target}`: a value s belongs
/// to it when the range of f over the other two factors' square holds the target; its ends
/// are found on a 2001-point scan and refined by bisection to 1e-12.
fn exact_extent(f: &dyn Fn(&[f64]) -> f64, target: f64, axis: usize) -> [f64; 2] {
    let feasible = |s: f64| {
        let g = |u: f64, v: f64| {
            let mut x = [0.0; 3];
            let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
            x[axis] = s;
            x[others[0]] = u;
            x[others[1]] = v;
            f(&x)
        };
        let (lo, hi) = range_on_square(&g);
        lo <= target && target <= hi
    };
    let grid: Vec<f64> = (0..=2000).map(|i| -1.0 + i as f64 / 1000.0).collect();
    let inside: Vec<usize> = (0..grid.len()).filter(|&i| feasible(grid[i])).collect();
    let edge = |mut ok: f64, mut not: f64| {
        while (ok - not).abs() > 1e-12 {
            let m = 0.5 * (ok + not);
            if feasible(m) {
                ok = m;
            } else {
                not = m;
            }
        }
        ok
    };
    let (first, last) = (inside[0], *inside.last().unwrap());
    let lo = if first == 0 {
        -1.0
    } else {
        edge(grid[first], grid[first - 1])
    };
    let hi = if last == grid.len() - 1 {
        1.0
    } else {
        edge(grid[last], grid[last + 1])
    };
    [lo, hi]
}

/// The 24.57 deg solution set of the fitted model in the design box, against an exact
/// computation here on the quadratic fitted here: each factor's extent (2e-3 coded: the
/// library samples the set on 101 grid lines per axis, 0.02 apart), and the nearest point to
/// the centre satisfies the Lagrange condition (x parallel to grad f, 1e-6) and is no farther
/// than any sampled solution.
#[test]
fn target_solution_set_on_fitted_model() {
    let model = surface("table7_bbd_runs_corrected.csv").model;
    let bx = optimise::CodedBox::unit(3);
    let coding = table3();
    let sol = optimise::solve_target(&model, 24.57, &bx, &bx.centre(), Some(&coding), 101).unwrap();
    assert!(sol.reachable && sol.samples > 1000);
    let set = optimise::level_set(&model, 24.57, &bx, 101);
    for p in &set.points {
        assert!((model.eval(p) - 24.57).abs() < 1e-9);
        assert!(p.iter().all(|v| v.abs() <= 1.0));
    }
    let beta = quadratic_on_table7().beta;
    let own = |x: &[f64]| dot(&quadratic_row(x), &beta);
    for (a, name) in ["E", "G", "H"].iter().enumerate() {
        let exact = exact_extent(&own, 24.57, a);
        let got = sol.extent_coded[*name];
        for k in 0..2 {
            assert!(
                (got[k] - exact[k]).abs() < 2e-3,
                "{name}: {got:?} vs {exact:?}"
            );
        }
    }
    // H is pinned to its low end; E and G range widely
    let h = exact_extent(&own, 24.57, 2);
    assert!(h[0] == -1.0 && h[1] < -0.5, "{h:?}");
    let n = sol.nearest.as_ref().unwrap();
    assert!((n.predicted - 24.57).abs() < 1e-9);
    let x: Vec<f64> = ["E", "G", "H"].iter().map(|k| n.coded[*k]).collect();
    assert!((own(&x) - 24.57).abs() < 1e-9);
    assert!(x.iter().all(|v| v.abs() < 1.0), "{x:?}: inside the box");
    let grad: Vec<f64> = (0..3)
        .map(|a| {
            let (mut p, mut m) = (x.clone(), x.clone());
            p[a] += 1e-3;
            m[a] -= 1e-3;
            (own(&p) - own(&m)) / 2e-3
        })
        .collect();
    let cross = [
        x[1] * grad[2] - x[2] * grad[1],
        x[2] * grad[0] - x[0] * grad[2],
        x[0] * grad[1] - x[1] * grad[0],
    ];
    let norm = |v: &[f64]| dot(v, v).sqrt();
    assert!(
        norm(&cross) < 1e-6 * norm(&x) * norm(&grad),
        "{x:?} {grad:?}"
    );
    let d = n.distance_coded.unwrap();
    assert!((d - norm(&x)).abs() < 1e-12);
    let dmin = set
        .points
        .iter()
        .map(|p| p.iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(f64::INFINITY, f64::min);
    assert!(
        d <= dmin + 1e-12 && d > dmin - 0.01,
        "refined {d} vs sampled {dmin}"
    );
    // actual values through Table 3's uneven levels, interpolated here on each half
    let table3_actual = |x: f64, lo: f64, mid: f64, hi: f64| {
        if x < 0.0 {
            mid + x * (mid - lo)
        } else {
            mid + x * (hi - mid)
        }
    };
    let act = n.actual.as_ref().unwrap();
    assert!((act["E"] - table3_actual(x[0], 0.39, 0.45, 0.50)).abs() < 1e-12);
    assert!((act["G"] - table3_actual(x[1], 0.42, 0.47, 0.51)).abs() < 1e-12);
    assert!((act["H"] - table3_actual(x[2], 0.11, 0.17, 0.22)).abs() < 1e-12);
}

// ---- command line ----

fn clumpdem(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_clumpdem"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = clumpdem(args);
    assert!(ok, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn cli_fit_bbd_json() {
    let data = asset("table7_bbd_runs_corrected.csv");
    let v = json(&["doe", "fit", "--design", "bbd", "--data", &data, "--json"]);
    // coefficients against the fit computed here (1e-9), lack of fit p as printed in Table 8
    let own = quadratic_on_table7();
    assert!((v["coefficients"]["intercept"].as_f64().unwrap() - own.beta[0]).abs() < 1e-9);
    assert!((v["coefficients"]["H^2"].as_f64().unwrap() - own.beta[9]).abs() < 1e-9);
    assert_rounds_to(
        "lack of fit p",
        v["anova"]["lack_of_fit"]["p"].as_f64().unwrap(),
        "0.4545",
    );
    assert_eq!(v["anova"]["pure_error"]["df"], 4);
    for k in [
        "r_squared",
        "adj_r_squared",
        "pred_r_squared",
        "cv_pct",
        "adeq_precision",
    ] {
        assert!(v[k].is_f64(), "{k}");
    }
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0);
    let printed = asset("table7_bbd_runs_as_printed.csv");
    let v = json(&[
        "doe", "fit", "--design", "bbd", "--data", &printed, "--json",
    ]);
    let w = v["warnings"].to_string();
    assert!(
        w.contains("runs 12 and 16") && w.contains("missing point"),
        "{w}"
    );
}

#[test]
fn cli_fit_pb_json_with_factor_subset() {
    let data = asset("table4_pb_runs.csv");
    let v = json(&[
        "doe",
        "fit",
        "--design",
        "pb",
        "--data",
        &data,
        "--response",
        "angle_deg",
        "--json",
    ]);
    let own = screening_of_table4("table4_pb_runs.csv");
    assert!((v["effects"]["E"].as_f64().unwrap() - own.effects[4]).abs() < 1e-9);
    assert_eq!(v["rank"]["H"], 2);
    assert_eq!(v["error_df"], 3);
    assert!(v["p"]["E"].is_f64() && v["contribution_pct"]["G"].is_f64());
    let v = json(&[
        "doe",
        "fit",
        "--design",
        "pb",
        "--data",
        &data,
        "--factors",
        "E,G,H",
        "--json",
    ]);
    assert_eq!(v["error_df"], 8);
    assert!(v["effects"].get("A").is_none());
}

#[test]
fn cli_optimise_json() {
    let data = asset("table7_bbd_runs_corrected.csv");
    let levels = asset("table3_bbd_levels.csv");
    let v = json(&[
        "doe",
        "optimise",
        "--data",
        &data,
        "--target",
        "24.57",
        "--levels",
        &levels,
        "--evaluate",
        "E=0.43,G=0.50,H=0.12",
        "--json",
    ]);
    let s = &v["solution"];
    assert_eq!(s["reachable"], true);
    assert!((s["nearest"]["predicted"].as_f64().unwrap() - 24.57).abs() < 1e-9);
    assert!((s["extent_actual"]["H"][0].as_f64().unwrap() - 0.11).abs() < 1e-9);
    let e = &v["evaluations"][0];
    let x = [-1.0 / 3.0, 0.75, -5.0 / 6.0];
    let own = dot(&quadratic_row(&x), &quadratic_on_table7().beta);
    assert!((e["predicted"].as_f64().unwrap() - own).abs() < 1e-9);
    assert!((e["coded"]["G"].as_f64().unwrap() - 0.75).abs() < 1e-12);
    let eq11 = asset("table8_eq11_reported.csv");
    let v = json(&[
        "doe",
        "optimise",
        "--model",
        &eq11,
        "--target",
        "24.57",
        "--levels",
        &levels,
        "--evaluate",
        "E=0.43,G=0.50,H=0.12",
        "--json",
    ]);
    assert!((v["evaluations"][0]["predicted"].as_f64().unwrap() - eq11_printed(&x)).abs() < 1e-9);
    let v = json(&[
        "doe", "optimise", "--model", &eq11, "--target", "40", "--json",
    ]);
    assert_eq!(v["solution"]["reachable"], false);
    assert!(v["warnings"]
        .to_string()
        .contains("outside the model's range"));
}

/// Bad data: the error names the line (run) and column, and nothing is printed on stdout.
#[test]
fn cli_bad_input_is_named() {
    let dir = std::env::temp_dir().join(format!("clumpdem-doe-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(asset("table7_bbd_runs_corrected.csv")).unwrap();
    let cases: Vec<(&str, String, Vec<&str>, Vec<&str>)> = vec![
        (
            "missing",
            good.replace("5,0,-1,1,25.36", "5,0,,1,25.36"),
            vec![],
            vec!["line 6 (run 5)", "column \"G\"", "missing"],
        ),
        (
            "nonnum",
            good.replace("9,0,1,-1,24.85", "9,0,1,-1,abc"),
            vec![],
            vec![
                "line 10 (run 9)",
                "column \"angle_deg\"",
                "\"abc\" is not a number",
            ],
        ),
        (
            "noresp",
            good.clone(),
            vec!["--response", "angle"],
            vec!["no column \"angle\""],
        ),
        (
            "few",
            good.lines().take(8).collect::<Vec<_>>().join("\n"),
            vec![],
            vec!["7 runs cannot fit 10 model terms"],
        ),
        (
            "range",
            good.replace("13,0,1,1,26.27", "13,0,1.5,1,26.27"),
            vec![],
            vec!["line 14 (run 13)", "column \"G\"", "1.5", "[-1, 1]"],
        ),
    ];
    for (name, text, extra, expect) in cases {
        let p = dir.join(format!("{name}.csv"));
        std::fs::write(&p, text).unwrap();
        let ps = p.display().to_string();
        let mut args = vec!["doe", "fit", "--design", "bbd", "--data", &ps, "--json"];
        args.extend(extra);
        let (ok, out, err) = clumpdem(&args);
        assert!(!ok && out.is_empty(), "{name}: {out}");
        for e in expect {
            assert!(err.contains(e), "{name}: expected {e:?} in {err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Table 6's path from Table 2: each of E, G, H across its range in 5 steps, rounded to 0.01.
/// E and G are reproduced; H's second point is printed 0.17 where 0.11 + 0.0525 = 0.1625 -> 0.16.
#[test]
fn table6_path_from_table2_ranges() {
    use clumpdem::study::chain::round_to;
    let path = doe::range_path(
        &[0.39, 0.42, 0.11],
        &[0.61, 0.60, 0.32],
        &[2.6, 0.53, 0.95],
        5,
    )
    .unwrap();
    let rows = printed("table6_steepest_ascent.csv");
    let mut differ = vec![];
    for (i, row) in rows.iter().enumerate() {
        for (j, f) in ["E", "G", "H"].iter().enumerate() {
            let v = round_to(path[i][j], Some(2));
            if !rounds_to(v, &row[*f]) {
                differ.push(format!("{f}{}: {v} vs {}", i + 1, row[*f]));
            }
        }
    }
    assert_eq!(differ, ["H2: 0.16 vs 0.17"]);
    // relative errors: runs 1-2 divide by the physical 24.57, runs 3-5 by the simulated angle
    let rel = |r: &BTreeMap<String, String>, by_sim: bool| {
        let a: f64 = r["angle_deg"].parse().unwrap();
        100.0 * (a - 24.57).abs() / if by_sim { a } else { 24.57 }
    };
    let check = |by_sim: bool| -> Vec<bool> {
        rows.iter()
            .map(|r| rounds_to(rel(r, by_sim), &r["relative_error_pct_reported"]))
            .collect()
    };
    assert_eq!(check(false), [true, true, false, false, false]);
    assert_eq!(check(true), [false, false, true, true, true]);
}

/// `calibrate --demo` runs the whole chain on a known surface and writes the report.
#[test]
fn cli_calibrate_demo_writes_report() {
    let dir = std::env::temp_dir().join(format!("clumpdem-cal-demo-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let d = dir.display().to_string();
    let (ok, out, err) = clumpdem(&["calibrate", "--demo", "--quiet", "--out", &d]);
    assert!(ok, "{err}");
    assert!(out.trim().ends_with("report.md"));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("Selected: **E, G, H**") && md.contains("Verification at the optimum"));
    // a simulation campaign refuses to resume into the demo's files
    let (ok, _, err) = clumpdem(&["calibrate", "--quick", "--out", &d]);
    assert!(!ok && err.contains("another campaign"), "{err}");
    // --json prints calibration.json: the optimum and 95 % intervals by config field, the
    // verification summary, the runs
    let (ok, out, err) = clumpdem(&["calibrate", "--demo", "--quiet", "--json", "--out", &d]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(j, saved);
    for f in [
        "seed_seed.static_friction",
        "seed_seed.rolling_friction",
        "seed_steel.rolling_friction",
    ] {
        let v = j["optimum"][f].as_f64().unwrap();
        let iv = &j["intervals"][f];
        assert!(
            iv[0].as_f64().unwrap() <= v && v <= iv[1].as_f64().unwrap(),
            "{f}: {iv}"
        );
    }
    assert_eq!(j["verification"]["n"], 6);
    assert!(j["verification"]["ci95_deg"].as_f64().unwrap() > 0.0);
    assert_eq!(j["runs"], 36 + 12 + 51 + 6);
    std::fs::remove_dir_all(&dir).ok();
}
