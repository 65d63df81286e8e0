//! Calibration report: Markdown tables laid out like the paper's (Tables 2-8, Eq 11), a Pareto
//! chart of the screening effects and response-surface contour plots (SVG, [`crate::plot`]).

use super::chain::{ChainConfig, ChainResult, StageRuns};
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
    s += &path_section(r, cfg, figures);
    s += "## Box-Behnken levels (Table 3)\n\n";
    if let Some((c1, b1)) = &r.first_bbd {
        s += "The first design did not reach the target inside its box; it was re-centred once. The first design:\n\n";
        s += &levels_table(&r.selected, c1);
        s += "\nIts runs (mean ± sd of the replicates):\n\n";
        s += &runs_table(&r.selected, b1);
        s += "\nThe re-centred design, used from here on:\n\n";
    }
    s += &levels_table(&r.selected, &r.coding);
    s += "\n## Box-Behnken runs (Table 7)\n\n";
    s += &runs_table(&r.selected, &r.bbd);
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
    for fig in figures.iter().filter(|f| f.starts_with("verification")) {
        let _ = writeln!(s, "\n![verification piles]({fig})");
    }
    if !r.notes.is_empty() || !r.surface.warnings.is_empty() {
        s += "\n## Notes\n\n";
        for n in r.notes.iter().chain(&r.surface.warnings) {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

fn levels_table(selected: &[String], coding: &Coding) -> String {
    let mut h: Vec<&str> = vec!["level"];
    h.extend(selected.iter().map(|s| s.as_str()));
    let mut s = header(&h);
    for lv in [-1.0, 0.0, 1.0] {
        let mut c = vec![format!("{lv}")];
        c.extend(coding.factors.iter().map(|f| fmt(f.to_actual(lv), 4)));
        s += &row(&c);
    }
    s
}

fn runs_table(selected: &[String], runs: &StageRuns) -> String {
    let mut h: Vec<&str> = vec!["run"];
    h.extend(selected.iter().map(|s| s.as_str()));
    h.push("response (mean ± sd)");
    let mut s = header(&h);
    for (i, x) in runs.coded.iter().enumerate() {
        let mut c = vec![(i + 1).to_string()];
        c.extend(x.iter().map(|v| format!("{v}")));
        c.push(mean_pm(&runs.replicates[i]));
        s += &row(&c);
    }
    s
}

fn path_section(r: &ChainResult, cfg: &ChainConfig, figures: &[String]) -> String {
    let p = &r.path;
    let mut s = String::from("## Steepest ascent (Table 6)\n\n");
    let (b0, b) = &p.first_order;
    let model: Vec<String> = r
        .selected
        .iter()
        .zip(b)
        .map(|(n, bi)| format!("{} {:.3} {n}", if *bi < 0.0 { '-' } else { '+' }, bi.abs()))
        .collect();
    let _ = writeln!(
        s,
        "The path follows this engine's screening model in coded Table 2 units, `{} = {b0:.3} {}` \
         (coefficients = effects / 2), from the design centre toward {}. One step moves the lead \
         factor {} by **{:.3} coded units** (half the first-order model's distance to the target, \
         within [{}, {}]) and every other factor in proportion to its coefficient: step = ({}). \
         Points are evaluated {} at a time; the path stops when two successive points bracket \
         the target, and stays within each factor's physical bounds. The Box-Behnken design is \
         centred where the bracketing pair crosses the target; each factor's half-range is its \
         path step, at least {} of its Table 2 units.\n",
        cfg.response,
        model.join(" "),
        cfg.target,
        p.lead,
        p.step,
        cfg.path.min_step,
        cfg.path.max_step,
        r.selected
            .iter()
            .zip(&p.direction)
            .map(|(n, d)| format!("{n} {:+.3}", d * p.step))
            .collect::<Vec<_>>()
            .join(", "),
        cfg.path.batch,
        super::chain::MIN_BBD_HALF_RANGE,
    );
    let mut h: Vec<&str> = vec!["path index"];
    h.extend(r.selected.iter().map(|s| s.as_str()));
    h.extend(["response (mean ± sd)", "relative error %"]);
    s += &header(&h);
    let mut order: Vec<usize> = (0..p.index.len()).collect();
    order.sort_by_key(|&i| p.index[i]);
    for i in order {
        let bracketed = p.bracket.is_some_and(|(a, b)| a == i || b == i);
        let mut c = vec![format!(
            "{}{}",
            p.index[i],
            if bracketed { " (bracket)" } else { "" }
        )];
        c.extend(
            r.selected
                .iter()
                .map(|n| format!("{}", p.runs.points[i].get(n).unwrap_or(f64::NAN))),
        );
        c.push(mean_pm(&p.runs.replicates[i]));
        c.push(fmt(
            100.0 * (p.runs.means[i] - cfg.target).abs() / cfg.target,
            2,
        ));
        s += &row(&c);
    }
    let crossing: Vec<String> = r
        .selected
        .iter()
        .zip(&p.crossing)
        .map(|(n, v)| format!("{n} {v:.4}"))
        .collect();
    let _ = writeln!(
        s,
        "\nRelative error = |response - {t}| / {t} (one denominator throughout). {}; the design is centred at {}.\n",
        match p.bracket {
            Some(_) => "The bracketing pair's linear crossing of the target",
            None => "The target was not bracketed: the point nearest it",
        },
        crossing.join(", "),
        t = cfg.target,
    );
    if !p.left_screening_range.is_empty() {
        let _ = writeln!(
            s,
            "The path left Table 2's ranges: {} (within the physical bounds).\n",
            p.left_screening_range
                .iter()
                .map(|(n, v)| format!("{n} reached {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for fig in figures.iter().filter(|f| f.starts_with("path")) {
        let _ = writeln!(s, "![steepest-ascent path]({fig})\n");
    }
    s
}

/// The steepest-ascent path: mean response per path index with replicate sd bars, the target,
/// and the bracket.
pub fn path_chart(r: &ChainResult, cfg: &ChainConfig) -> Chart {
    let p = &r.path;
    let mut c = Chart::new(560, 380)
        .title("Steepest-ascent path toward the target")
        .x_label(format!(
            "path index (steps of {:.3} coded units of {})",
            p.step, p.lead
        ))
        .y_label(format!(
            "angle of repose (deg), mean ± sd of {} piles",
            cfg.replicates
        ));
    let mut pts: Vec<(f64, f64)> = vec![];
    for i in 0..p.index.len() {
        let x = f64::from(p.index[i]);
        let (m, sd, _) = super::campaign::mean_sd(&p.runs.replicates[i]);
        pts.push((x, m));
        c.push(Mark::line(
            vec![(x, m - sd), (x, m + sd)],
            Style::css("#333").width(1.2),
        ));
        for y in [m - sd, m + sd] {
            c.push(Mark::line(
                vec![(x - 0.08, y), (x + 0.08, y)],
                Style::css("#333").width(1.2),
            ));
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    c.push(Mark::line(pts.clone(), Style::color(0).label("path mean")));
    c.push(Mark::Scatter {
        points: pts,
        style: Style::color(0),
        radius: 4.0,
    });
    if let Some((a, b)) = p.bracket {
        let br: Vec<(f64, f64)> = [a, b]
            .iter()
            .map(|&i| (f64::from(p.index[i]), p.runs.means[i]))
            .collect();
        c.push(Mark::Scatter {
            points: br,
            style: Style::css("#d62728").label("bracket"),
            radius: 6.5,
        });
    }
    c.push(Mark::HLine {
        y: cfg.target,
        style: Style::css("#d62728")
            .dashed()
            .label(format!("target {}", cfg.target)),
    });
    c
}

/// Verification replicates: each pile, and the mean with its 95 % interval, beside the target
/// (and the clump check when run).
pub fn verification_chart(r: &ChainResult, cfg: &ChainConfig, clump_label: &str) -> Chart {
    let mut c = Chart::new(560, 380)
        .title("Verification at the calibrated optimum (fresh seeds)")
        .x_label("replicate pile (the mean with its 95 % interval after each set)")
        .y_label("angle of repose (deg)");
    let sets: Vec<(&[f64], String, usize)> = [
        (
            r.verification.as_slice(),
            "calibration clump".to_string(),
            0,
        ),
        (r.clump_check.as_slice(), clump_label.to_string(), 2),
    ]
    .into_iter()
    .filter(|(v, _, _)| !v.is_empty())
    .collect();
    let mut x0 = 0.0;
    for (v, label, color) in sets {
        let pts: Vec<(f64, f64)> = v
            .iter()
            .enumerate()
            .map(|(i, y)| (x0 + 1.0 + i as f64, *y))
            .collect();
        let sm = super::chain::Summary::of(v);
        let xm = x0 + 1.0 + v.len() as f64;
        c.push(Mark::Scatter {
            points: pts,
            style: Style::color(color).label(format!("{label}: piles")),
            radius: 4.0,
        });
        c.push(Mark::line(
            vec![(xm, sm.mean - sm.ci95), (xm, sm.mean + sm.ci95)],
            Style::color(color).width(2.0),
        ));
        c.push(Mark::Scatter {
            points: vec![(xm, sm.mean)],
            style: Style::color(color).label(format!("{label}: mean ± 95 % CI")),
            radius: 6.0,
        });
        x0 = xm + 1.0;
    }
    c = c.x_range(0.0, x0);
    c.push(Mark::HLine {
        y: cfg.target,
        style: Style::css("#d62728")
            .dashed()
            .label(format!("measured {}", cfg.target)),
    });
    c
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
        "The set where the fitted model equals {} is a surface in the design box: {} ({} samples). \
         The reported point is the one of that surface **nearest the design centre** (coded units): \
         the path bracketed the target there, the design predicts best there, and it is the least \
         change from the levels the path measured.\n",
        cfg.target,
        if sol.reachable { "reached" } else { "not reached" },
        sol.samples
    );
    s += &header(&[
        "factor",
        "solution set min",
        "solution set max",
        "chosen optimum",
        "95 % interval (bootstrap)",
    ]);
    for (i, n) in r.selected.iter().enumerate() {
        let ext = sol
            .extent_actual
            .as_ref()
            .and_then(|e| e.get(n))
            .copied()
            .unwrap_or([f64::NAN; 2]);
        let opt = r.coding.factors[i].to_actual(r.optimum_coded[i]);
        let ci = r.bootstrap.as_ref().map_or("-".into(), |b| {
            format!(
                "[{}, {}]",
                fmt(b.intervals[i].low, 4),
                fmt(b.intervals[i].high, 4)
            )
        });
        s += &row(&[n.clone(), fmt(ext[0], 4), fmt(ext[1], 4), fmt(opt, 4), ci]);
    }
    if let Some(b) = &r.bootstrap {
        let _ = writeln!(
            s,
            "\nIntervals: parametric bootstrap of the Box-Behnken fit, {} draws: the fitted means plus \
             normal residuals whose variance is drawn from its sampling distribution (residual sd \
             {:.3}, {} d.o.f.), refitted, solved by the same rule; 2.5 and 97.5 % quantiles. Target \
             uncertainty used: {} ({}). {} draws did not reach the target inside the box and are left out.\n",
            b.draws,
            b.residual_sd,
            b.residual_df,
            b.target_sd,
            if b.target_sd > 0.0 { "the measured angle's standard uncertainty" } else { "the paper reports the measured angle without its scatter, so none is added" },
            b.unreached
        );
    }
    s += &surface_table(r, cfg);
    let v = r.verification_summary;
    let err = 100.0 * (v.mean - cfg.target) / cfg.target;
    let covers = (v.mean - cfg.target).abs() <= v.ci95;
    let _ = writeln!(
        s,
        "\nVerification at the optimum on fresh seeds: **{:.2} ± {:.2} deg** (mean ± sd, {} piles), \
         95 % interval of the mean {:.2} .. {:.2}, relative error {err:+.2} % to {}; the interval {} the target.\n",
        v.mean, v.sd, v.n, v.mean - v.ci95, v.mean + v.ci95, cfg.target,
        if covers { "contains" } else { "does not contain" }
    );
    if !r.clump_check.is_empty() {
        let c = super::chain::Summary::of(&r.clump_check);
        let _ = writeln!(
            s,
            "The same parameters on {} without re-tuning: **{:.2} ± {:.2} deg** ({} piles, 95 % interval ±{:.2}), {:+.2} deg from the calibration clump.\n",
            cfg.clump_check_label, c.mean, c.sd, c.n, c.ci95, c.mean - v.mean
        );
    }
    if let Some(re) = reference {
        s += &header(&["", "this engine", &re.label]);
        for (name, val) in &re.optimum {
            let ours = r.optimum.get(name).map_or("-".into(), |x| fmt(x, 3));
            s += &row(&[name.clone(), ours, format!("{val}")]);
        }
        s += &row(&[
            "verification".into(),
            format!("{:.2} ± {:.2}", v.mean, v.sd),
            format!("{}", re.verification),
        ]);
    }
    s
}

/// Points of the solution surface: the lead factor that reaches the target for a 3 x 3 grid of
/// the other two (coded -1, 0, +1), from the fitted model.
fn surface_table(r: &ChainResult, cfg: &ChainConfig) -> String {
    let k = r.selected.len();
    if k != 3 {
        return String::new();
    }
    let lead = r
        .selected
        .iter()
        .position(|n| *n == r.path.lead)
        .unwrap_or(0);
    let others: Vec<usize> = (0..k).filter(|&i| i != lead).collect();
    let mut s = format!(
        "\nThe solution surface (model = {}): the {} that reaches the target for settings of {} and {} \
         (\"-\": not inside the box).\n\n",
        cfg.target, r.selected[lead], r.selected[others[0]], r.selected[others[1]]
    );
    s += &header(&[
        &r.selected[others[0]],
        &r.selected[others[1]],
        &r.selected[lead],
    ]);
    for u in [-1.0, 0.0, 1.0] {
        for w in [-1.0, 0.0, 1.0] {
            let mut x = vec![0.0; k];
            x[others[0]] = u;
            x[others[1]] = w;
            let roots = super::uncertainty::roots_along(&r.surface.model, cfg.target, lead, &x);
            let cell = roots
                .iter()
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .map_or("-".into(), |t| fmt(r.coding.factors[lead].to_actual(*t), 4));
            s += &row(&[
                fmt(r.coding.factors[others[0]].to_actual(u), 4),
                fmt(r.coding.factors[others[1]].to_actual(w), 4),
                cell,
            ]);
        }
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
        let label = |i: usize| {
            let n = &r.selected[i];
            let d = cfg
                .factors
                .iter()
                .find(|f| &f.name == n)
                .map_or("", |f| f.description.as_str());
            format!("{n}: {}", d.replace('_', " "))
        };
        let mut chart = contour_chart(
            &r.surface,
            &r.coding,
            (a, b),
            &r.optimum_coded,
            Some(cfg.target),
            &r.bbd.coded,
            Some(&r.optimum_coded),
        )
        .x_label(label(a))
        .y_label(label(b));
        chart.title = chart.title.replace("angle_deg", "angle of repose (deg)");
        write_atomic(&dir.join(&name), &chart.to_svg())?;
        figures.push(name);
    }
    let name = "path.svg".to_string();
    write_atomic(&dir.join(&name), &path_chart(r, cfg).to_svg())?;
    figures.push(name);
    let name = "verification.svg".to_string();
    write_atomic(
        &dir.join(&name),
        &verification_chart(r, cfg, &cfg.clump_check_label).to_svg(),
    )?;
    figures.push(name);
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
