//! `clumpdem identify`: which observable of a plan sees which effect and base parameter; with
//! `--measured`, which test to run next to separate the candidates the data leave.

use std::path::{Path, PathBuf};

use super::{out, outln, ConfigArgs};
use clumpdem::study::closed_loop::next_test::{next_tests, remaining, to_markdown, NEXT_TESTS};
use clumpdem::study::closed_loop::synth::plan;
use clumpdem::study::closed_loop::{
    diagnose, identifiability, DiagnoseConfig, MeasuredData, Simulator,
};

/// Arguments of `clumpdem identify`.
#[derive(clap::Args)]
pub struct Args {
    /// Experiment plan (without `--measured`).
    #[arg(long, default_value = "cheap", value_parser = super::synth::PLANS)]
    plan: String,
    /// Measured data (long CSV): diagnose them, then rank the lab's tests by how well they
    /// would separate the candidates left.
    #[arg(long, value_name = "FILE")]
    measured: Option<PathBuf>,
    /// With `--measured`: the folder whose `simulations/` caches every run (as `diagnose
    /// --out`; default: `<data file without extension>.loop` next to the data).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// The diagnose config (as `diagnose`; default: the cheap lab, all effects).
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Print JSON instead of a Markdown table.
    #[arg(long)]
    json: bool,
}

/// Run `clumpdem identify`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = super::diagnose::load_config(&a.cfg)?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    for w in cfg.candidate_effects()?.1 {
        eprintln!("warning: {w}");
    }
    match &a.measured {
        Some(path) => next(&a, &cfg, path)?,
        None => {
            let sim = Simulator::new(cfg.lab.clone())
                .with_progress(super::progress::simulations_spinner(false));
            let t = identifiability(&cfg, &sim, &plan(&a.plan)?)?;
            match a.json {
                true => outln!("{}", serde_json::to_string(&t)?),
                false => out!("{}", t.to_markdown()),
            }
            report_failures(&sim);
        }
    }
    Ok(())
}

/// The cache folder of `identify --measured`: `--out`, else `<data>.loop` next to the data.
pub fn cache_folder(out: Option<&Path>, data: &Path) -> PathBuf {
    match out {
        Some(d) => d.to_path_buf(),
        None => data.with_extension("loop"),
    }
}

/// Diagnose the data, then print the best next tests for the candidates left.
fn next(a: &Args, cfg: &DiagnoseConfig, path: &Path) -> anyhow::Result<()> {
    let data = MeasuredData::read(path)?;
    let dir = cache_folder(a.out.as_deref(), path);
    let sim = Simulator::new(cfg.lab.clone())
        .with_disk_cache(&dir.join("simulations"))?
        .with_progress(super::progress::simulations_spinner(false));
    let d = diagnose(cfg, &sim, &data)?;
    let rest = remaining(&d.candidates, &d.effect, &d.indistinguishable);
    let mut tests = match (d.next_tests.is_empty(), rest.len()) {
        (false, _) => d.next_tests.clone(),
        (true, 0) => vec![],
        (true, _) => next_tests(cfg, &sim, &rest)?,
    };
    tests.truncate(NEXT_TESTS);
    let names: Vec<&str> = rest.iter().map(|c| c.effect.as_str()).collect();
    if a.json {
        let v = serde_json::json!({
            "effect": d.effect,
            "candidates": names,
            "next_tests": tests,
        });
        outln!("{}", serde_json::to_string(&v)?);
    } else {
        match names.is_empty() {
            true => outln!("the data name `{}` alone: no test to separate", d.effect),
            false => outln!(
                "candidates left: {}; next tests (separation in lab scatters per unit effort):\n",
                names.join(", ")
            ),
        }
        if !tests.is_empty() {
            out!("{}", to_markdown(&tests));
        }
    }
    report_failures(&sim);
    Ok(())
}

/// Print the runs that failed to simulate.
fn report_failures(sim: &Simulator) {
    for f in sim.failures.lock().unwrap().iter() {
        eprintln!("failed: {f}");
    }
}
