//! `clumpdem doe`: generate designs, fit their data, solve a fitted surface for a target.

use anyhow::{bail, Context, Result};
use clumpdem::study::doe::{
    self, optimise, Alpha, Coding, Columns, DesignData, DesignKind, Fit, Polynomial,
};
use clumpdem::study::report;
use clumpdem::table::Table;
use std::path::PathBuf;

use super::{at_least, out, outln};

/// The parser of `--design`: its values listed in `--help` (with the long names as aliases).
fn design_kind() -> impl clap::builder::TypedValueParser<Value = DesignKind> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new([
        PossibleValue::new("pb")
            .alias("plackett_burman")
            .help("Plackett-Burman screening"),
        PossibleValue::new("bbd")
            .alias("box_behnken")
            .help("Box-Behnken response surface"),
        PossibleValue::new("ccd")
            .alias("central_composite")
            .help("central composite response surface"),
    ])
    .try_map(|s| s.parse::<DesignKind>())
}

/// Subcommands of `clumpdem doe`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Fit a design's data (PB main effects, or BBD/CCD quadratic with ANOVA).
    Fit(FitArgs),
    /// Solve a quadratic (fitted from data, or given) for a target response inside the design box.
    #[command(alias = "optimize")]
    Optimise(OptimiseArgs),
    /// Print a design as CSV (coded levels, or actual with --levels).
    Design(DesignArgs),
}

/// Which columns of the data file to use.
#[derive(clap::Args)]
pub struct DataArgs {
    /// Data file (CSV, one row per run, header row; an optional `run` column labels the runs).
    #[arg(long)]
    data: PathBuf,
    /// Response column (default: the last column that is not `run`).
    #[arg(long)]
    response: Option<String>,
    /// Factor columns, comma separated (default: all but the response and `run`).
    #[arg(long, value_delimiter = ',')]
    factors: Option<Vec<String>>,
}

impl DataArgs {
    fn load(&self) -> Result<DesignData> {
        let cols = Columns {
            response: self.response.clone(),
            factors: self.factors.clone(),
        };
        Ok(DesignData::from_csv(&self.data, &cols)?)
    }
}

/// Arguments of `clumpdem doe fit`.
#[derive(clap::Args)]
pub struct FitArgs {
    /// Design the data claim to be.
    #[arg(long, value_parser = design_kind())]
    design: DesignKind,
    #[command(flatten)]
    data: DataArgs,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
    /// Write figures into this folder: a Pareto chart (PB) or contour plots (BBD/CCD).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Levels table, for contour-plot axes in actual units.
    #[arg(long)]
    levels: Option<PathBuf>,
}

/// Arguments of `clumpdem doe optimise`.
#[derive(clap::Args)]
pub struct OptimiseArgs {
    /// Data file of a BBD/CCD to fit a full quadratic to (coded levels).
    #[arg(long, conflicts_with = "model")]
    data: Option<PathBuf>,
    /// Response column of --data.
    #[arg(long)]
    response: Option<String>,
    /// Factor columns of --data, or the factor names of --model, comma separated.
    #[arg(long, value_delimiter = ',')]
    factors: Option<Vec<String>>,
    /// A given model instead: CSV with a `term` column (`intercept`, `E`, `EG` or `E*G`, `E2` or
    /// `E^2`) and the coefficients in the first column whose name starts with `coef`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Target response (e.g. the physical angle of repose, 24.57 deg).
    #[arg(long, allow_negative_numbers = true)]
    target: f64,
    /// Levels table (paper Table 2 or 3 layout): points given and reported in actual units.
    #[arg(long)]
    levels: Option<PathBuf>,
    /// Reference point `E=0.45,G=0.47,...` (default: design centre) for the nearest solution.
    #[arg(long)]
    near: Option<String>,
    /// Points to evaluate on the model, `E=0.43,G=0.50,H=0.12` (repeatable).
    #[arg(long)]
    evaluate: Vec<String>,
    /// Grid lines per axis when sampling the solution set.
    #[arg(long, default_value_t = 101, allow_negative_numbers = true, value_parser = at_least::<usize>(2))]
    resolution: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `clumpdem doe design`.
#[derive(clap::Args)]
pub struct DesignArgs {
    /// The design.
    #[arg(long, value_parser = design_kind())]
    design: DesignKind,
    /// Factor names, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    factors: Vec<String>,
    /// Centre points (BBD, CCD).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = at_least::<usize>(0))]
    centre_points: usize,
    /// CCD axial distance, coded units (default: rotatable).
    #[arg(long, allow_negative_numbers = true)]
    alpha: Option<f64>,
    /// Levels table: print actual values instead of coded.
    #[arg(long)]
    levels: Option<PathBuf>,
}

/// Run `clumpdem doe`.
pub fn run(c: Command) -> Result<()> {
    match c {
        Command::Fit(a) => fit(a),
        Command::Optimise(a) => optimise_cmd(a),
        Command::Design(a) => design(a),
    }
}

fn fit(a: FitArgs) -> Result<()> {
    let data = a.data.load()?;
    let fit = doe::fit_design(a.design, &data)?;
    if let Some(dir) = &a.plot {
        let levels = a.levels.as_ref().map(Coding::from_csv).transpose()?;
        plot_fit(&fit, &data, levels.as_ref(), dir)?;
    }
    if a.json {
        let mut v = serde_json::to_value(&fit)?;
        v["design"] = serde_json::json!(design_name(a.design));
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        out!("{}", fit_text(&fit));
    }
    Ok(())
}

/// Pareto chart of a screening fit, or contour plots of a surface (other factors at 0).
fn plot_fit(
    fit: &Fit,
    data: &DesignData,
    levels: Option<&Coding>,
    dir: &std::path::Path,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    match fit {
        Fit::Screening(f) => report::pareto_chart(f).save(dir.join("pareto.svg"))?,
        Fit::Surface(f) => {
            let coding = match levels {
                Some(c) => c.select(&f.factors)?,
                None => Coding {
                    factors: f
                        .factors
                        .iter()
                        .map(|n| clumpdem::study::doe::FactorCoding::linear(n.clone(), -1.0, 1.0))
                        .collect::<clumpdem::Result<_>>()?,
                },
            };
            let centre = vec![0.0; f.factors.len()];
            for (i, j) in report::pairs(f.factors.len()) {
                let c = report::contour_chart(f, &coding, (i, j), &centre, None, &data.x, None);
                c.save(dir.join(format!("contour_{}_{}.svg", f.factors[i], f.factors[j])))?;
            }
        }
    }
    Ok(())
}

fn design_name(k: DesignKind) -> &'static str {
    match k {
        DesignKind::PlackettBurman => "pb",
        DesignKind::BoxBehnken => "bbd",
        DesignKind::CentralComposite => "ccd",
    }
}

/// Plain-text tables of a fit.
fn fit_text(fit: &Fit) -> String {
    let mut s = String::new();
    match fit {
        Fit::Screening(f) => {
            s += "factor      effect    sum_sq   contrib%  rank         t         p\n";
            for name in &f.factors {
                let opt = |m: &Option<std::collections::BTreeMap<String, f64>>| {
                    m.as_ref()
                        .map_or("-".to_string(), |m| format!("{:.4}", m[name]))
                };
                s += &format!(
                    "{name:<8} {:>9.4} {:>9.4} {:>9.3} {:>5} {:>9} {:>9}\n",
                    f.effects[name],
                    f.sum_of_squares[name],
                    f.contribution_pct[name],
                    f.rank[name],
                    opt(&f.t),
                    opt(&f.p)
                );
            }
            s += &format!("total SS {:.4}, error d.o.f. {}\n", f.total_ss, f.error_df);
            push_warnings(&mut s, &f.warnings);
        }
        Fit::Surface(f) => {
            s += &format!("{:<12} {:>10}\n", "term", "coef");
            s += &format!(
                "{:<12} {:>10.4}\n",
                "intercept", f.coefficients["intercept"]
            );
            for t in &f.terms {
                s += &format!("{t:<12} {:>10.4}\n", f.coefficients[t]);
            }
            s += "\nsource           ss   df        ms         F        p\n";
            let mut rows: Vec<String> = vec!["model".into()];
            rows.extend(f.terms.iter().cloned());
            rows.extend(["residual", "lack_of_fit", "pure_error", "cor_total"].map(String::from));
            for r in rows.iter().filter(|r| f.anova.contains_key(*r)) {
                let a = &f.anova[r];
                let o = |v: Option<f64>, d: usize| v.map_or("".into(), |v| format!("{v:.d$}"));
                s += &format!(
                    "{r:<12} {:>9.4} {:>4} {:>9} {:>9} {:>8}\n",
                    a.ss,
                    a.df,
                    o(a.ms, 4),
                    o(a.f, 2),
                    o(a.p, 4)
                );
            }
            let o = |v: Option<f64>| v.map_or("undefined".into(), |v| format!("{v:.4}"));
            s += &format!(
                "\nR^2 {:.4}  adj R^2 {:.4}  pred R^2 {}  CV {:.2} %  adeq precision {:.3}\n",
                f.r_squared,
                f.adj_r_squared,
                o(f.pred_r_squared),
                f.cv_pct,
                f.adeq_precision
            );
            push_warnings(&mut s, &f.warnings);
        }
    }
    s
}

fn push_warnings(s: &mut String, w: &[String]) {
    for w in w {
        *s += &format!("warning: {w}\n");
    }
}

/// Parse `E=0.43,G=0.5` into values in the order of `factors`.
fn parse_point(s: &str, factors: &[String]) -> Result<Vec<f64>> {
    let mut v = vec![f64::NAN; factors.len()];
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (k, x) = part
            .split_once('=')
            .with_context(|| format!("\"{part}\" in \"{s}\": expected NAME=VALUE"))?;
        let i = factors
            .iter()
            .position(|f| f == k.trim())
            .with_context(|| {
                format!(
                    "\"{s}\": no factor \"{}\" (factors: {})",
                    k.trim(),
                    factors.join(", ")
                )
            })?;
        v[i] = x
            .trim()
            .parse()
            .with_context(|| format!("\"{s}\": \"{}\" is not a number", x.trim()))?;
    }
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        bail!("\"{s}\": no value for factor \"{}\"", factors[i]);
    }
    Ok(v)
}

/// Read a coefficient table (`term`, `coef...` columns) as a polynomial.
fn load_model(path: &PathBuf, factors: Option<&[String]>) -> Result<Polynomial> {
    let t = Table::read(path, "model file")?;
    let tc = t.require("term")?;
    let cc = (t.header.iter().position(|h| h.starts_with("coef")))
        .context("model file: no column whose name starts with `coef`")?;
    let mut pairs = vec![];
    for r in &t.rows {
        if t.cell(r, cc).is_empty() {
            continue;
        }
        pairs.push((t.cell(r, tc).to_string(), t.number(r, cc)?));
    }
    let names: Vec<String> = match factors {
        Some(f) => f.to_vec(),
        None => infer_factors(&pairs.iter().map(|p| p.0.clone()).collect::<Vec<_>>()),
    };
    Ok(Polynomial::from_named(&names, &pairs)?)
}

/// Factor names of a term list: the names that are not a product/square of other names.
fn infer_factors(terms: &[String]) -> Vec<String> {
    let plain: Vec<&String> = terms
        .iter()
        .filter(|t| !t.eq_ignore_ascii_case("intercept") && !t.contains(['*', '^']))
        .collect();
    let composite = |t: &str| {
        plain.iter().any(|a| {
            t.strip_prefix(a.as_str())
                .is_some_and(|rest| rest == "2" || plain.iter().any(|b| b.as_str() == rest))
        })
    };
    plain
        .iter()
        .filter(|t| !composite(t))
        .map(|t| t.to_string())
        .collect()
}

fn optimise_cmd(a: OptimiseArgs) -> Result<()> {
    let mut warnings = vec![];
    let (model, source) = match (&a.data, &a.model) {
        (Some(d), _) => {
            let cols = Columns {
                response: a.response.clone(),
                factors: a.factors.clone(),
            };
            let data = DesignData::from_csv(d, &cols)?;
            data.check_coded(doe::coded_limit(
                DesignKind::CentralComposite,
                data.factors.len(),
            ))?;
            let f = doe::response_surface_fit(&data, &doe::quadratic_terms(data.factors.len()))?;
            warnings.extend(f.warnings.iter().cloned());
            (f.model, d.display().to_string())
        }
        (None, Some(m)) => (
            load_model(m, a.factors.as_deref())?,
            m.display().to_string(),
        ),
        (None, None) => bail!("give --data (to fit) or --model (coefficients)"),
    };
    let names = model.factors.clone();
    let coding = a
        .levels
        .as_ref()
        .map(|l| Coding::from_csv(l).and_then(|c| c.select(&names)))
        .transpose()?;
    let to_coded = |v: Vec<f64>| match &coding {
        Some(c) => c.to_coded(&v),
        None => v,
    };
    let bx = optimise::CodedBox::unit(names.len());
    let reference = match &a.near {
        Some(s) => to_coded(parse_point(s, &names)?),
        None => bx.centre(),
    };
    let sol = optimise::solve_target(
        &model,
        a.target,
        &bx,
        &reference,
        coding.as_ref(),
        a.resolution,
    )?;
    let evals = a
        .evaluate
        .iter()
        .map(|s| {
            Ok(optimise::point_report(
                &model,
                &to_coded(parse_point(s, &names)?),
                coding.as_ref(),
                None,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    if !sol.reachable {
        warnings.push(format!(
            "target {} is outside the model's range [{:.4}, {:.4}] in the design box",
            a.target, sol.model_range[0], sol.model_range[1]
        ));
    }
    let coefficients: std::collections::BTreeMap<String, f64> =
        std::iter::once(("intercept".to_string(), model.intercept))
            .chain(model.terms.iter().map(|(t, b)| (t.name(&names), *b)))
            .collect();
    let out = serde_json::json!({
        "model": { "source": source, "factors": names, "coefficients": coefficients },
        "solution": sol,
        "evaluations": evals,
        "warnings": warnings,
    });
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        out!("{}", optimise_text(&sol, &evals, &warnings));
    }
    Ok(())
}

fn optimise_text(
    sol: &optimise::TargetSolution,
    evals: &[optimise::PointReport],
    warnings: &[String],
) -> String {
    let mut s =
        format!(
        "target {}: {} ({} samples of the solution set); model range in the box [{:.4}, {:.4}]\n",
        sol.target,
        if sol.reachable { "reachable" } else { "NOT reachable" },
        sol.samples,
        sol.model_range[0],
        sol.model_range[1]
    );
    for (f, [lo, hi]) in &sol.extent_coded {
        s += &format!("  {f}: coded [{lo:.4}, {hi:.4}]");
        if let Some(act) = sol.extent_actual.as_ref().and_then(|m| m.get(f)) {
            s += &format!("  actual [{:.4}, {:.4}]", act[0], act[1]);
        }
        s += "\n";
    }
    let mut point = |label: &str, p: &optimise::PointReport| {
        s += &format!("{label}: predicted {:.4}", p.predicted);
        for (f, v) in &p.coded {
            s += &format!("  {f}={v:.4}");
            if let Some(a) = p.actual.as_ref() {
                s += &format!(" ({:.4})", a[f]);
            }
        }
        s += "\n";
    };
    if let Some(n) = &sol.nearest {
        point("nearest solution", n);
    }
    if let Some(c) = &sol.closest {
        point("closest reachable", c);
    }
    for e in evals {
        point("evaluated", e);
    }
    push_warnings(&mut s, warnings);
    s
}

fn design(a: DesignArgs) -> Result<()> {
    let k = a.factors.len();
    let d = match a.design {
        DesignKind::PlackettBurman => doe::plackett_burman(k)?,
        DesignKind::BoxBehnken => doe::box_behnken(k, a.centre_points)?,
        DesignKind::CentralComposite => {
            let alpha = a.alpha.map_or(Alpha::Rotatable, Alpha::Value);
            doe::central_composite(k, alpha, a.centre_points)?
        }
    };
    let coding = a
        .levels
        .as_ref()
        .map(|l| Coding::from_csv(l).and_then(|c| c.select(&a.factors)))
        .transpose()?;
    outln!("run,{}", a.factors.join(","));
    for (i, p) in d.points.iter().enumerate() {
        let v = coding.as_ref().map_or(p.clone(), |c| c.to_actual(p));
        let cells: Vec<String> = v
            .iter()
            .map(|x| format!("{}", (x * 1e10).round() / 1e10))
            .collect();
        outln!("{},{}", i + 1, cells.join(","));
    }
    Ok(())
}
