//! Calibration report: Markdown tables laid out like the paper's (Tables 2-8, Eq 11), a Pareto
//! chart of the screening effects and response-surface contour plots (SVG, [`crate::plot`]).

use super::chain::{ChainConfig, ChainResult};
use super::doe::{Coding, ScreeningFit, SurfaceFit};
use crate::plot::{Chart, Grid, Mark, Style, PALETTE};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Published values to set beside ours (the paper's optimum and verification angle).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Whose values these are (e.g. "paper (EDEM)").
    pub label: String,
    /// Optimum, actual units, by factor.
    pub optimum: Vec<(String, f64)>,
    /// Verification response at that optimum.
    pub verification: f64,
}

/// Pareto chart of screening effects: |effect| sorted descending, coloured by sign, with the
/// effect that would reach p = 0.05 (when the design leaves error d.o.f.).
pub fn pareto_chart(fit: &ScreeningFit) -> Chart {
    let mut order: Vec<&String> = fit.factors.iter().collect();
    order.sort_by(|a, b| fit.effects[*b].abs().total_cmp(&fit.effects[*a].abs()));
    let values: Vec<f64> = order.iter().map(|f| fit.effects[*f].abs()).collect();
    let colors = order
        .iter()
        .map(|f| {
            if fit.effects[*f] >= 0.0 {
                PALETTE[1]
            } else {
                PALETTE[0]
            }
            .to_string()
        })
        .collect();
    let mut c = Chart::new(560, 360)
        .title(format!("Pareto chart of effects on {}", fit.response))
        .x_label("factor (orange: positive effect, blue: negative)")
        .y_label("|effect|")
        .with(Mark::Bars {
            categories: order.iter().map(|s| s.to_string()).collect(),
            values,
            colors,
            value_labels: Some(3),
        });
    if let Some(limit) = effect_limit(fit) {
        c.push(Mark::HLine {
            y: limit,
            style: Style::css("#c00")
                .dashed()
                .width(1.5)
                .label(format!("p = 0.05 (t, {} d.o.f.)", fit.error_df)),
        });
    }
    c
}

/// The |effect| at which the two-sided t test reaches p = 0.05 (same for all factors of an
/// orthogonal design: `t_crit * se(effect)`, with `se = effect / t`).
fn effect_limit(fit: &ScreeningFit) -> Option<f64> {
    let t = fit.t.as_ref()?;
    let tc = super::doe::fit::t_quantile_upper(0.025, fit.error_df);
    let se = fit
        .factors
        .iter()
        .find(|f| t[*f].abs() > 1e-12)
        .map(|f| fit.effects[f] / t[f])?;
    Some(tc * se.abs())
}

/// Contour plot of the fitted surface over factors `(a, b)` (actual units), the other factors
/// held at coded `fixed`; the target's contour drawn thick, design points and `mark` shown.
pub fn contour_chart(
    surface: &SurfaceFit,
    coding: &Coding,
    (a, b): (usize, usize),
    fixed: &[f64],
    target: Option<f64>,
    design: &[Vec<f64>],
    mark: Option<&[f64]>,
) -> Chart {
    let fa = &coding.factors[a];
    let fb = &coding.factors[b];
    let (xa, xb) = fa.box_actual();
    let (ya, yb) = fb.box_actual();
    let grid = Grid::from_fn((xa, xb), (ya, yb), 61, 61, |x, y| {
        let mut p = fixed.to_vec();
        p[a] = fa.to_coded(x);
        p[b] = fb.to_coded(y);
        surface.model.eval(&p)
    });
    let held: Vec<String> = (0..fixed.len())
        .filter(|&i| i != a && i != b)
        .map(|i| {
            format!(
                "{} = {:.3}",
                coding.factors[i].name,
                coding.factors[i].to_actual(fixed[i])
            )
        })
        .collect();
    let mut c = Chart::new(560, 460)
        .title(format!(
            "{} over {} and {} ({})",
            surface.response,
            fa.name,
            fb.name,
            held.join(", ")
        ))
        .x_label(fa.name.clone())
        .y_label(fb.name.clone())
        .with(Mark::filled_contour(grid.clone(), 8));
    if let Some(t) = target {
        c.push(Mark::Contour {
            grid,
            levels: vec![t],
            style: Style::css("#d62728")
                .width(3.0)
                .label(format!("target {t}")),
            labels: None,
        });
    }
    let pts: Vec<(f64, f64)> = design
        .iter()
        .map(|p| (fa.to_actual(p[a]), fb.to_actual(p[b])))
        .collect();
    c.push(Mark::scatter(
        pts,
        Style::css("white").label("design points"),
    ));
    if let Some(m) = mark {
        c.push(Mark::Scatter {
            points: vec![(fa.to_actual(m[a]), fb.to_actual(m[b]))],
            style: Style::css("#d62728").label("optimum"),
            radius: 6.0,
        });
    }
    c
}

/// The fitted equation in coded units, like the paper's Eq 11.
pub fn equation(surface: &SurfaceFit) -> String {
    let mut s = format!(
        "{} = {:.2}",
        surface.response, surface.coefficients["intercept"]
    );
    for t in &surface.terms {
        let b = surface.coefficients[t];
        let sign = if b < 0.0 { '-' } else { '+' };
        let _ = write!(s, " {sign} {:.2} {}", b.abs(), t.replace('*', ""));
    }
    s
}

fn fmt(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "-".into()
    }
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 1e-4 => "<0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => String::new(),
    }
}

fn row(cells: &[String]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

fn header(cells: &[&str]) -> String {
    row(&cells.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        + &row(&vec!["---".to_string(); cells.len()])
}

/// Mean +- sd of replicates.
fn mean_pm(r: &[f64]) -> String {
    let (m, sd, n) = super::campaign::mean_sd(r);
    if n > 1 {
        format!("{m:.2} ± {sd:.2}")
    } else {
        format!("{m:.2}")
    }
}

/// The Markdown report (figures referenced by file name); `intro`, printed under the title,
/// says what produced the responses (engine, clump, pile size...).
pub fn markdown(
    r: &ChainResult,
    cfg: &ChainConfig,
    reference: Option<&Reference>,
    figures: &[String],
    intro: &str,
) -> String {
    let mut s = String::new();
    let names: Vec<&str> = cfg.factors.iter().map(|f| f.name.as_str()).collect();
    let _ = writeln!(
        s,
        "# Calibration report\n\n{intro}\n\nTarget response: **{}**.\n",
        cfg.target
    );
    s += "## Screening factors (Table 2)\n\n";
    s += &header(&[
        "factor",
        "description",
        "low (-1)",
        "middle (0)",
        "high (+1)",
    ]);
    for f in &cfg.factors {
        s += &row(&[
            f.name.clone(),
            f.description.clone(),
            format!("{}", f.low),
            format!("{}", f.middle),
            format!("{}", f.high),
        ]);
    }
    s += "\n## Plackett-Burman runs (Table 4)\n\n";
    let mut h: Vec<&str> = vec!["run"];
    h.extend(&names);
    h.push("response (mean ± sd)");
    s += &header(&h);
    for (i, x) in r.screening.coded.iter().enumerate() {
        let mut c = vec![(i + 1).to_string()];
        c.extend(x.iter().map(|v| format!("{v}")));
        c.push(mean_pm(&r.screening.replicates[i]));
        s += &row(&c);
    }
    let f = &r.screening_fit;
    s += "\n## Significance of the screening factors (Table 5)\n\n";
    s += &header(&[
        "factor",
        "effect",
        "mean square",
        "contribution %",
        "rank",
        "p",
    ]);
    for n in &f.factors {
        let p = f.p.as_ref().map(|p| p[n]);
        s += &row(&[
            n.clone(),
            fmt(f.effects[n], 3),
            fmt(f.sum_of_squares[n], 3),
            fmt(f.contribution_pct[n], 2),
            f.rank[n].to_string(),
            fmt_p(p),
        ]);
    }
    let _ = writeln!(
        s,
        "\nError d.o.f.: {}. Selected: **{}**.\n",
        f.error_df,
        r.selected.join(", ")
    );
    for fig in figures.iter().filter(|f| f.starts_with("pareto")) {
        let _ = writeln!(s, "![Pareto chart]({fig})\n");
    }
    s += "## Steepest ascent (Table 6)\n\n";
    let mut h: Vec<&str> = vec!["run"];
    h.extend(r.selected.iter().map(|s| s.as_str()));
    h.extend(["response (mean ± sd)", "relative error %"]);
    s += &header(&h);
    for (i, p) in r.path.points.iter().enumerate() {
        let mut c = vec![format!(
            "{}{}",
            i + 1,
            if i == r.best_path_index {
                " (best)"
            } else {
                ""
            }
        )];
        c.extend(
            r.selected
                .iter()
                .map(|n| format!("{}", p.get(n).unwrap_or(f64::NAN))),
        );
        c.push(mean_pm(&r.path.replicates[i]));
        c.push(fmt(r.path_rel_error_pct[i], 2));
        s += &row(&c);
    }
    let _ = writeln!(
        s,
        "\nRelative error = |response - {}| / {} (one denominator throughout).\n",
        cfg.target, cfg.target
    );
    s += "## Box-Behnken levels (Table 3)\n\n";
    let mut h: Vec<&str> = vec!["level"];
    h.extend(r.selected.iter().map(|s| s.as_str()));
    s += &header(&h);
    for lv in [-1.0, 0.0, 1.0] {
        let mut c = vec![format!("{lv}")];
        c.extend(
            r.coding
                .factors
                .iter()
                .map(|f| format!("{}", f.to_actual(lv))),
        );
        s += &row(&c);
    }
    s += "\n## Box-Behnken runs (Table 7)\n\n";
    h.push("response (mean ± sd)");
    h[0] = "run";
    s += &header(&h);
    for (i, x) in r.bbd.coded.iter().enumerate() {
        let mut c = vec![(i + 1).to_string()];
        c.extend(x.iter().map(|v| format!("{v}")));
        c.push(mean_pm(&r.bbd.replicates[i]));
        s += &row(&c);
    }
    s += &anova_table(&r.surface);
    let _ = writeln!(
        s,
        "\nModel (coded units, Eq 11):\n\n    {}\n",
        equation(&r.surface)
    );
    for fig in figures.iter().filter(|f| f.starts_with("contour")) {
        let _ = writeln!(s, "![response surface]({fig})\n");
    }
    s += &optimum_section(r, cfg, reference);
    if !r.notes.is_empty() || !r.surface.warnings.is_empty() {
        s += "\n## Notes\n\n";
        for n in r.notes.iter().chain(&r.surface.warnings) {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

fn anova_table(f: &SurfaceFit) -> String {
    let mut s = String::from("\n## Analysis of variance (Table 8)\n\n");
    s += &header(&[
        "source",
        "sum of squares",
        "d.o.f.",
        "mean square",
        "F",
        "p",
    ]);
    let mut rows = vec!["model".to_string()];
    rows.extend(f.terms.iter().cloned());
    rows.extend(["residual", "lack_of_fit", "pure_error", "cor_total"].map(String::from));
    for k in rows.iter().filter(|k| f.anova.contains_key(*k)) {
        let a = &f.anova[k];
        s += &row(&[
            k.clone(),
            fmt(a.ss, 3),
            a.df.to_string(),
            a.ms.map_or(String::new(), |m| fmt(m, 3)),
            a.f.map_or(String::new(), |v| fmt(v, 2)),
            fmt_p(a.p),
        ]);
    }
    let _ = writeln!(
        s,
        "\nR² = {:.4}, adjusted R² = {:.4}, predicted R² = {}, CV = {:.2} %, adequate precision = {:.2}.",
        f.r_squared,
        f.adj_r_squared,
        f.pred_r_squared.map_or("undefined".into(), |v| format!("{v:.4}")),
        f.cv_pct,
        f.adeq_precision
    );
    s
}

fn optimum_section(r: &ChainResult, cfg: &ChainConfig, reference: Option<&Reference>) -> String {
    let mut s = String::from("## Optimisation and verification\n\n");
    let sol = &r.solution;
    let _ = writeln!(
        s,
        "Solution set of model = {} in the design box: {} ({} samples).\n",
        cfg.target,
        if sol.reachable {
            "reached"
        } else {
            "not reached"
        },
        sol.samples
    );
    s += &header(&[
        "factor",
        "solution set min",
        "solution set max",
        "chosen optimum",
    ]);
    for (i, n) in r.selected.iter().enumerate() {
        let ext = sol
            .extent_actual
            .as_ref()
            .and_then(|e| e.get(n))
            .copied()
            .unwrap_or([f64::NAN; 2]);
        let opt = r.coding.factors[i].to_actual(r.optimum_coded[i]);
        s += &row(&[n.clone(), fmt(ext[0], 4), fmt(ext[1], 4), fmt(opt, 4)]);
    }
    let (m, sd, n) = r.verification_summary;
    let err = 100.0 * (m - cfg.target).abs() / cfg.target;
    let _ = writeln!(s, "\nVerification at the optimum: **{m:.2} ± {sd:.2}** ({n} replicates), relative error {err:.2} % to {}.\n", cfg.target);
    if let Some(re) = reference {
        s += &header(&["", "ours", &re.label]);
        for (name, v) in &re.optimum {
            let ours = r.optimum.get(name).map_or("-".into(), |x| fmt(x, 3));
            s += &row(&[name.clone(), ours, format!("{v}")]);
        }
        s += &row(&[
            "verification".into(),
            format!("{m:.2} ± {sd:.2}"),
            format!("{}", re.verification),
        ]);
    }
    s
}

/// Write `text` to `path` through a temporary file, so a failure leaves nothing half-written.
fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Write `report.md`, `pareto.svg` and one `contour_A_B.svg` per pair of selected factors into
/// `dir`; returns the report's path. `intro` says what produced the responses.
pub fn write_report(
    r: &ChainResult,
    cfg: &ChainConfig,
    reference: Option<&Reference>,
    intro: &str,
    dir: &Path,
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut figures = vec![];
    let pareto = "pareto.svg".to_string();
    write_atomic(&dir.join(&pareto), &pareto_chart(&r.screening_fit).to_svg())?;
    figures.push(pareto);
    for (a, b) in pairs(r.selected.len()) {
        let name = format!("contour_{}_{}.svg", r.selected[a], r.selected[b]);
        let chart = contour_chart(
            &r.surface,
            &r.coding,
            (a, b),
            &r.optimum_coded,
            Some(cfg.target),
            &r.bbd.coded,
            Some(&r.optimum_coded),
        );
        write_atomic(&dir.join(&name), &chart.to_svg())?;
        figures.push(name);
    }
    let path = dir.join("report.md");
    write_atomic(&path, &markdown(r, cfg, reference, &figures, intro))?;
    Ok(path)
}

/// All index pairs `(a, b)`, `a < b`.
pub fn pairs(k: usize) -> Vec<(usize, usize)> {
    (0..k)
        .flat_map(|a| (a + 1..k).map(move |b| (a, b)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::doe::{self, Columns, DesignData, DesignKind, Fit};

    fn asset(n: &str) -> String {
        format!("{}/assets/paper/{n}", env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn paper_figures_render() {
        let d = DesignData::from_csv(asset("table4_pb_runs.csv"), &Columns::default()).unwrap();
        let Fit::Screening(pb) = doe::fit_design(DesignKind::PlackettBurman, &d).unwrap() else {
            panic!()
        };
        let svg = pareto_chart(&pb).to_svg();
        // bars sorted E, H, G, ...; the t limit drawn (3 error d.o.f.)
        let e = svg.find(">E</text>").unwrap();
        let h = svg.find(">H</text>").unwrap();
        assert!(e < h && svg.contains("p = 0.05"));
        let lim = effect_limit(&pb).unwrap();
        assert!((lim - 3.182446 * 2.583333 / 3.437988).abs() < 1e-3, "{lim}");
        let d = DesignData::from_csv(asset("table7_bbd_runs_corrected.csv"), &Columns::default())
            .unwrap();
        let Fit::Surface(s) = doe::fit_design(DesignKind::BoxBehnken, &d).unwrap() else {
            panic!()
        };
        let coding = Coding::from_csv(asset("table3_bbd_levels.csv")).unwrap();
        let c = contour_chart(
            &s,
            &coding,
            (0, 2),
            &[0.0, 0.0, 0.0],
            Some(24.57),
            &d.x,
            Some(&[0.04, -0.19, -0.89]),
        );
        let svg = c.to_svg();
        assert!(svg.contains("target 24.57") && svg.contains("G = 0.470"));
        assert_eq!(
            equation(&s),
            "angle_deg = 29.10 - 1.33 E + 0.65 G + 1.48 H + 1.51 EG - 1.07 EH - 0.70 GH + 3.14 E^2 - 1.06 G^2 - 3.63 H^2"
        );
    }
}
