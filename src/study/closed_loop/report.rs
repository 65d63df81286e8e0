//! The diagnosis report: Markdown with the candidates, the residuals by run before and after,
//! and an SVG residual plot (`crate::plot`).

use std::fmt::Write as _;
use std::path::Path;

use super::data::MeasuredData;
use super::Diagnosis;
use crate::error::{Error, Result};
use crate::plot::{Chart, Mark, Style};

/// The residual plot: normalised residual of every observation, before and after.
pub fn residual_chart(d: &Diagnosis) -> Chart {
    let pts = |r: &[f64]| -> Vec<(f64, f64)> {
        r.iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, v)| (i as f64 + 1.0, *v))
            .collect()
    };
    let n = d.residuals_before.len() as f64;
    Chart::new(720, 360)
        .title(format!(
            "normalised residuals: before (RMS {:.2}) and after `{}` (RMS {:.2})",
            d.error_before, d.effect, d.error_after
        ))
        .x_label("observation")
        .y_label("(data - model) / sigma")
        .with(Mark::line(
            vec![(0.0, 0.0), (n + 1.0, 0.0)],
            Style::css("#999").width(1.0),
        ))
        .with(Mark::scatter(
            pts(&d.residuals_before),
            Style::color(2).label("before"),
        ))
        .with(Mark::scatter(
            pts(&d.residuals_after),
            Style::color(0).label("after"),
        ))
}

/// The Markdown report.
pub fn markdown(d: &Diagnosis, data: &MeasuredData) -> String {
    let mut s = String::from("# Closed-loop diagnosis\n\n");
    let _ = writeln!(
        s,
        "Effect chosen: **{}** {:?}. RMS of normalised residuals: fitted {:.3} -> {:.3}, held out \
         (leave one condition out) {:.3} -> {:.3}. {} observations, {} simulations, {} runs read \
         from the cache; errors {}.\n",
        d.effect,
        d.effect_parameters,
        d.error_before,
        d.error_after,
        d.held_out_error_before,
        d.held_out_error_after,
        d.observations,
        d.simulations,
        d.cache_hits,
        if d.verified {
            "from re-simulated calibrated models"
        } else {
            "first-order predictions"
        }
    );
    s += &verdict_lines(d);
    s += "## Candidates\n\n| effect | BIC | AIC | chi2 | k | explained | fitted RMS | held-out RMS | effect parameter |\n|---|---|---|---|---|---|---|---|---|\n";
    for c in &d.candidates {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} | {:.2} | {} | {:.0} % | {:.3} | {:.3} | {:?} |",
            c.effect,
            c.bic,
            c.aic,
            c.chi2,
            c.parameters_fitted,
            100.0 * c.explained,
            c.error,
            c.held_out_error,
            c.effect_parameters
        );
    }
    let _ = writeln!(
        s,
        "\nBase parameters before: {:?}\n\nBase parameters after: {:?}\n",
        d.base_parameters_before, d.base_parameters_after
    );
    s += "## Residuals by observation\n\n| # | run | observable | value | before | after |\n|---|---|---|---|---|---|\n";
    for (i, r) in data.rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.4} | {:+.2} | {:+.2} |",
            i + 1,
            r.run_key().label(),
            r.observable,
            r.value,
            d.residuals_before[i],
            d.residuals_after[i]
        );
    }
    s += "\n![residuals](residuals.svg)\n";
    if !d.failures.is_empty() {
        s += "\n## Runs that failed\n\n";
        for f in &d.failures {
            let _ = writeln!(s, "- {f}");
        }
    }
    s
}

/// The verdict in words: why, whether the residual is explained, which candidates the data
/// cannot tell apart, which library effects were left out.
fn verdict_lines(d: &Diagnosis) -> String {
    let mut s = format!(
        "`{}`: {}.\n\nWhy: {}.\n\n",
        d.effect, d.description, d.reason
    );
    if d.unexplained {
        s += "**The residual is not explained by any candidate.**\n\n";
    }
    if !d.indistinguishable.is_empty() {
        let others: Vec<String> = d
            .indistinguishable
            .iter()
            .map(|a| format!("`{}` (explains {:.0} %)", a.effect, 100.0 * a.explained))
            .collect();
        let _ = writeln!(
            s,
            "The data cannot tell `{}` from {} (within the BIC margin).\n",
            d.effect,
            others.join(", ")
        );
    }
    if let Some(t) = d.next_tests.first() {
        let _ = writeln!(s, "{}\n", next_test_sentence(d, t));
        s += "## Next tests\n\n";
        s += &super::next_test::to_markdown(&d.next_tests);
        s += "\n";
    }
    if !d.not_explained.is_empty() {
        s += "## Not explained by any candidate\n\nLeft out of the candidates' scores:\n\n\
              | row | run | observable | method | residual (sigma) |\n|---|---|---|---|---|\n";
        for r in &d.not_explained {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:+.2} |",
                r.row,
                r.run,
                r.observable,
                if r.method.is_empty() {
                    "default"
                } else {
                    &r.method
                },
                r.residual_sigma
            );
        }
        s += "\n";
    }
    for w in &d.warnings {
        let _ = writeln!(s, "Warning: {w}.\n");
    }
    s
}

/// "cannot tell X from Y with these data; next test: ..." for the first next test.
pub fn next_test_sentence(d: &Diagnosis, t: &super::next_test::NextTest) -> String {
    let others: Vec<String> = d
        .indistinguishable
        .iter()
        .map(|a| format!("`{}`", a.effect))
        .collect();
    format!(
        "cannot tell `{}` from {} with these data; next test: {} (separates them by {:.1} \
         sigma at effort {}, {:.2} sigma per unit effort)",
        d.effect,
        others.join(", "),
        t.label(),
        t.separation_sigma,
        t.effort,
        t.separation_per_effort
    )
}

/// Write `report.md`, `residuals.svg` and `diagnosis.json` into `dir`.
pub fn write_report(dir: &Path, d: &Diagnosis, data: &MeasuredData) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    residual_chart(d).save(dir.join("residuals.svg"))?;
    let json = serde_json::to_string_pretty(d).map_err(|e| Error::invalid(e.to_string()))?;
    crate::output::write_atomic(&dir.join("diagnosis.json"), json.as_bytes())?;
    crate::output::write_atomic(&dir.join("report.md"), markdown(d, data).as_bytes())
}
