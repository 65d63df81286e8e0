//! `clumpdem calibrate`: the paper's calibration chain (PB -> steepest ascent -> BBD ->
//! optimum -> verification) run on the repose simulation, with a report. `--quick` runs small
//! piles of coarse seeds (minutes); `--demo` a known analytic surface (tests the chain).

use anyhow::Result;
use clumpdem::experiments::repose::{load_clump, ClumpSource, ReposeConfig};
use clumpdem::study::calibrate::repose_response;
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
    /// Small piles of coarse seeds (100 seeds of the 5-sphere chain, 50 mm cylinder): minutes.
    #[arg(long)]
    quick: bool,
    /// Repose config (TOML; default: the paper's verification case).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Number of seeds (overrides the config).
    #[arg(long)]
    seeds: Option<usize>,
    /// Use the coarse chain peanut with this many spheres (overrides the config's clump).
    #[arg(long)]
    chain: Option<usize>,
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

/// The repose config the campaign starts from.
fn base_config(a: &Args) -> Result<ReposeConfig> {
    let mut cfg = match (&a.config, a.quick) {
        (Some(p), _) => ReposeConfig::from_toml(&std::fs::read_to_string(p)?)?,
        (None, true) => ReposeConfig::quick(100),
        (None, false) => ReposeConfig::default(),
    };
    if let Some(n) = a.seeds {
        cfg.seeds = n;
    }
    if let Some(n) = a.chain {
        cfg.clump = ClumpSource::Chain { spheres: n };
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Run `clumpdem calibrate`.
pub fn run(a: Args) -> Result<()> {
    let factors = match &a.levels {
        Some(p) => FactorSpec::from_csv(p)?,
        None => FactorSpec::from_csv_str(TABLE2, "paper Table 2")?,
    };
    let cfg = ChainConfig::paper(factors, a.target);
    let cc = CampaignConfig {
        replicates: a.replicates,
        seed: a.seed,
        threads: a.threads,
        responses: if a.demo {
            vec!["angle_deg".into()]
        } else {
            vec!["angle_deg".into(), "pile_height_m".into()]
        },
        progress: !a.quiet,
        ..Default::default()
    };
    let base = base_config(&a)?;
    let clump = load_clump(&base)?;
    let sim = |_: Stage, p: &Point, _: u32, seed: u64| -> clumpdem::Result<Response> {
        if a.demo {
            Ok(Response::from([(
                "angle_deg".to_string(),
                demo_response(p, seed),
            )]))
        } else {
            repose_response(&base, &clump, &cfg.factors, p, seed)
        }
    };
    let result = chain::calibrate(&cfg, chain::campaign_evaluator(&a.out, &cc, sim))?;
    let reference = Reference {
        label: "paper (EDEM)".into(),
        optimum: vec![("E".into(), 0.43), ("G".into(), 0.50), ("H".into(), 0.12)],
        verification: 25.18,
    };
    let intro = if a.demo {
        "Responses: the `--demo` analytic stand-in (a known quadratic + noise), not a simulation."
            .to_string()
    } else {
        format!(
            "Responses: the hollow-cylinder repose simulation on clumpdem: {} seeds of {:?} ({} spheres), cylinder {} mm, lift {} m/s, time step rule {:?} at {}; other parameters at Table 2's middle levels.",
            base.seeds, base.clump, clump.spheres.len(), base.cylinder.inner_diameter * 1e3, base.cylinder.lift_speed, base.time_step.rule, base.time_step.fraction
        )
    };
    let intro = intro.as_str();
    let path = report::write_report(&result, &cfg, Some(&reference), intro, &a.out)?;
    println!("{}", path.display());
    Ok(())
}
