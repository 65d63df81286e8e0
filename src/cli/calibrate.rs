//! `clumpdem calibrate`: the paper's calibration chain (PB -> steepest ascent -> BBD ->
//! optimum -> verification) with a report. Until the repose simulation is wired in, only the
//! `--demo` response (a known analytic surface) is available.

use anyhow::{bail, Result};
use clumpdem::study::campaign::{CampaignConfig, Point, Response};
use clumpdem::study::chain::{self, ChainConfig, FactorSpec, Stage};
use clumpdem::study::report::{self, Reference};
use std::path::PathBuf;

/// The paper's Table 2 (PB factors and levels).
const TABLE2: &str = include_str!("../../assets/paper/table2_pb_levels.csv");

/// Arguments of `clumpdem calibrate`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder: one campaign CSV per stage (resumable), report.md and figures.
    #[arg(long)]
    out: PathBuf,
    /// Screening factors and levels (paper Table 2 layout; default: the paper's Table 2).
    #[arg(long)]
    levels: Option<PathBuf>,
    /// Target angle of repose, deg.
    #[arg(long, default_value_t = 24.57)]
    target: f64,
    /// Replicates per design point.
    #[arg(long, default_value_t = 3)]
    replicates: u32,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Campaign seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use a known analytic response instead of the simulation (tests the chain and report).
    #[arg(long)]
    demo: bool,
    /// Hide the progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The demo response: a quadratic in the coded E, G, H of Table 2, small terms in A, C, F, and
/// +-0.05 deg of seeded noise.
fn demo_response(p: &Point, seed: u64) -> f64 {
    let c = |n: &str, lo: f64, hi: f64| {
        (p.get(n).unwrap_or(0.5 * (lo + hi)) - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
    };
    let (e, g, h) = (c("E", 0.39, 0.61), c("G", 0.42, 0.60), c("H", 0.11, 0.32));
    let small = 0.1 * c("A", 0.3, 0.5) - 0.05 * c("C", 0.45, 0.75) + 0.08 * c("F", 0.43, 0.63);
    let noise = (seed % 1000) as f64 / 10_000.0 - 0.05;
    26.0 + 2.5 * e + 0.6 * g + 1.0 * h + 0.4 * e * g + 0.8 * e * e - 0.9 * h * h + small + noise
}

/// Run `clumpdem calibrate`.
pub fn run(a: Args) -> Result<()> {
    if !a.demo {
        bail!(
            "the repose simulation is not wired into `calibrate` yet; use --demo for the analytic \
             stand-in (plug the engine in through study::chain::campaign_evaluator)"
        );
    }
    let factors = match &a.levels {
        Some(p) => FactorSpec::from_csv(p)?,
        None => FactorSpec::from_csv_str(TABLE2, "paper Table 2")?,
    };
    let cfg = ChainConfig::paper(factors, a.target);
    let cc = CampaignConfig {
        replicates: a.replicates,
        seed: a.seed,
        threads: a.threads,
        responses: vec!["angle_deg".into()],
        progress: !a.quiet,
        ..Default::default()
    };
    let sim = |_: Stage, p: &Point, _: u32, seed: u64| -> clumpdem::Result<Response> {
        Ok(Response::from([(
            "angle_deg".to_string(),
            demo_response(p, seed),
        )]))
    };
    let result = chain::calibrate(&cfg, chain::campaign_evaluator(&a.out, &cc, sim))?;
    let reference = Reference {
        label: "paper (EDEM)".into(),
        optimum: vec![("E".into(), 0.43), ("G".into(), 0.50), ("H".into(), 0.12)],
        verification: 25.18,
    };
    let intro =
        "Responses: the `--demo` analytic stand-in (a known quadratic + noise), not a simulation.";
    let path = report::write_report(&result, &cfg, Some(&reference), intro, &a.out)?;
    println!("{}", path.display());
    Ok(())
}
