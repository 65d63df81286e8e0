//! `clumpdem calibrate`: the paper's calibration chain (PB -> steepest ascent to the target ->
//! BBD -> optimum with bootstrap intervals -> verification on fresh seeds) run on the repose
//! simulation, with a report, `calibration.json` and a runnable `optimum.toml`. `--quick` runs
//! small piles of coarse seeds (minutes); `--demo` a known analytic surface (tests the chain).

use anyhow::{Context, Result};
use clumpdem::experiments::repose::{load_clump, ClumpSource, ReposeConfig};
use clumpdem::study::calibrate::{
    config_field, config_of_point, point_config, repose_response, with_physical_bounds, RESPONSES,
};
use clumpdem::study::campaign::{CampaignConfig, Point, Response};
use clumpdem::study::chain::{self, ChainConfig, ChainResult, FactorSpec, Stage, Summary, Tally};
use clumpdem::study::report::{self, Reference};
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The paper's Table 2 (PB factors and levels).
const TABLE2: &str = include_str!("../../assets/paper/table2_pb_levels.csv");

/// Arguments of `clumpdem calibrate`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder: one campaign CSV per stage (resumable), report.md, figures,
    /// calibration.json and optimum.toml.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Screening factors and levels (paper Table 2 layout; default: the paper's Table 2).
    #[arg(long)]
    levels: Option<PathBuf>,
    /// Target angle of repose, deg (the paper's measured 24.57).
    #[arg(long, default_value_t = 24.57, allow_negative_numbers = true)]
    target: f64,
    /// Standard uncertainty of the measured angle, deg (0: none given; the paper gives none).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    target_sd: f64,
    /// Replicates per design point (the paper: 3).
    #[arg(long, default_value_t = 3)]
    replicates: u32,
    /// Verification replicates at the optimum, on seeds used nowhere in the design.
    #[arg(long, default_value_t = 6)]
    verification_replicates: u32,
    /// Also run the optimum on the shipped peanut with this many spheres (e.g. 1176), without
    /// re-tuning.
    #[arg(long)]
    check_spheres: Option<usize>,
    /// Replicates of that check.
    #[arg(long, default_value_t = 3)]
    check_replicates: u32,
    /// Bootstrap draws for the parameters' 95 % intervals.
    #[arg(long, default_value_t = 2000)]
    bootstrap_draws: usize,
    /// Calibrate exactly these factors (comma-separated letters, at least 3, e.g. E,G,H)
    /// instead of the screening's choice; the screening still runs and is reported.
    #[arg(long, value_delimiter = ',')]
    factors: Option<Vec<String>>,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Campaign seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use a known analytic response instead of the simulation (tests the chain and report).
    #[arg(long)]
    pub(crate) demo: bool,
    /// Small piles of coarse seeds (100 seeds of the 5-sphere chain, 50 mm cylinder): minutes.
    #[arg(long)]
    quick: bool,
    /// The repose config the campaign starts from (default: the paper's verification case;
    /// with --quick, the quick piles).
    #[command(flatten)]
    cfg: super::ConfigArgs,
    /// Number of seeds (overrides the config).
    #[arg(long)]
    seeds: Option<usize>,
    /// Use the coarse chain peanut with this many spheres (overrides the config's clump).
    #[arg(long)]
    chain: Option<usize>,
    /// Print calibration.json on stdout instead of the report's path.
    #[arg(long)]
    json: bool,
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

/// The repose config the config file and `--set` are merged over: the quick piles with
/// `--quick`, else the paper's verification case.
pub fn default_config(quick: bool) -> ReposeConfig {
    match quick {
        true => ReposeConfig::quick(100),
        false => ReposeConfig::default(),
    }
}

/// The repose config the campaign starts from.
fn base_config(a: &Args) -> Result<ReposeConfig> {
    a.cfg.resolve(&default_config(a.quick), |cfg| {
        if let Some(n) = a.seeds {
            cfg.seeds = n;
        }
        if let Some(n) = a.chain {
            cfg.clump = ClumpSource::Chain { spheres: n };
        }
        Ok(())
    })
}

/// `{mean_deg, sd_deg, n, ci95_deg}` of replicates.
fn summary_json(v: &[f64]) -> Value {
    let s = Summary::of(v);
    json!({"mean_deg": s.mean, "sd_deg": s.sd, "n": s.n, "ci95_deg": s.ci95, "piles_deg": v})
}

/// The machine-readable result (`calibration.json`).
fn result_json(
    r: &ChainResult,
    factors: &[FactorSpec],
    tally: Tally,
    threads: usize,
    check_label: &str,
) -> Result<Value> {
    let field = |letter: &str| -> Result<&'static str> {
        let f = factors
            .iter()
            .find(|f| f.name == letter)
            .context("factor")?;
        Ok(config_field(&f.description)?)
    };
    let mut optimum = Map::new();
    for (letter, v) in &r.optimum.factors {
        optimum.insert(field(letter)?.to_string(), json!(v));
    }
    let mut intervals = Map::new();
    if let Some(b) = &r.bootstrap {
        for i in &b.intervals {
            intervals.insert(field(&i.factor)?.to_string(), json!([i.low, i.high]));
        }
    }
    Ok(json!({
        "optimum": optimum,
        "calibrated": r.selected.iter().map(|l| field(l)).collect::<Result<Vec<_>>>()?,
        "intervals": intervals,
        "bootstrap": r.bootstrap,
        "verification": summary_json(&r.verification),
        "clump_check": if r.clump_check.is_empty() { Value::Null } else {
            let mut v = summary_json(&r.clump_check);
            v["clump"] = json!(check_label);
            v
        },
        "runs": r.runs,
        "run_time_s": tally.run_time_s,
        "wall_time_s": tally.run_time_s / threads as f64,
        "runs_at_a_time": threads,
        "notes": r.notes,
        "version": env!("CARGO_PKG_VERSION"),
    }))
}

/// Write `optimum.toml`: the base config at the optimum, with a seed used nowhere in the chain.
fn write_optimum(
    path: &Path,
    base: &ReposeConfig,
    factors: &[FactorSpec],
    optimum: &Point,
    seed: u64,
) -> Result<()> {
    let mut cfg = config_of_point(base, factors, optimum)?;
    cfg.seed = seed;
    let body = toml::to_string(&cfg).context("optimum.toml")?;
    let text = format!(
        "# The calibrated optimum of `clumpdem calibrate` (calibration.json beside this file),\n\
         # a complete repose config: `clumpdem repose --config optimum.toml`.\n{body}"
    );
    std::fs::write(path, text).with_context(|| format!("write {}", path.display()))?;
    Ok(())
}

/// A calibration resolved from its arguments: the chain, the campaign settings and the repose
/// configs its runs start from.
pub(crate) struct Setup {
    /// The chain's settings.
    pub(crate) chain: ChainConfig,
    /// The campaign settings of every stage.
    pub(crate) campaign: CampaignConfig,
    /// The repose config the design points are set on.
    pub(crate) base: ReposeConfig,
    /// The repose config of the check on another clump (`--check-spheres`).
    check_base: Option<ReposeConfig>,
}

/// Resolve a calibration's arguments; `None` when `--print-config` printed the config.
pub(crate) fn setup(a: &Args) -> Result<Option<Setup>> {
    let factors = match &a.levels {
        Some(p) => FactorSpec::from_csv(p)?,
        None => FactorSpec::from_csv_str(TABLE2, "paper Table 2")?,
    };
    let factors = with_physical_bounds(factors)?;
    let mut cfg = ChainConfig::paper(factors, a.target);
    clumpdem::error::check_range("target_sd", a.target_sd, 0.0, f64::INFINITY, true, false)?;
    cfg.target_sd = a.target_sd;
    cfg.factors_to_calibrate = a.factors.clone();
    cfg.replicates = a.replicates;
    cfg.verification_replicates = a.verification_replicates;
    cfg.bootstrap.draws = a.bootstrap_draws;
    cfg.bootstrap.seed = a.seed;
    let base = base_config(a)?;
    if a.cfg.print(&base)? {
        return Ok(None);
    }
    let check_base = a.check_spheres.filter(|_| !a.demo).map(|n| {
        let mut c = base.clone();
        c.clump = ClumpSource::Peanut { spheres: n };
        c
    });
    if let Some(n) = a.check_spheres {
        cfg.clump_check_replicates = a.check_replicates;
        cfg.clump_check_label = format!("peanut-{n}");
    }
    let cc = CampaignConfig {
        replicates: a.replicates,
        seed: a.seed,
        threads: a.threads,
        responses: if a.demo {
            vec!["angle_deg".into()]
        } else {
            RESPONSES.iter().map(|s| s.to_string()).collect()
        },
        progress: !a.quiet,
        ..Default::default()
    };
    Ok(Some(Setup {
        chain: cfg,
        campaign: cc,
        base,
        check_base,
    }))
}

impl Setup {
    /// The repose config a stage's design points are set on.
    fn stage_base(&self, stage: Stage) -> &ReposeConfig {
        match (stage, &self.check_base) {
            (Stage::ClumpCheck, Some(b)) => b,
            _ => &self.base,
        }
    }

    /// The complete config of the run of `p` in `stage` with `seed` (`None` with `--demo`).
    pub(crate) fn run_config(
        &self,
        demo: bool,
        stage: Stage,
        p: &Point,
        seed: u64,
    ) -> Result<Option<ReposeConfig>> {
        match demo {
            true => Ok(None),
            false => Ok(Some(point_config(
                self.stage_base(stage),
                &self.chain.factors,
                p,
                seed,
            )?)),
        }
    }
}

/// The demo's responses of a run.
pub(crate) fn demo_responses(p: &Point, seed: u64) -> Response {
    Response::from([("angle_deg".to_string(), demo_response(p, seed))])
}

/// Run `clumpdem calibrate`.
pub fn run(a: Args) -> Result<()> {
    let Some(s) = setup(&a)? else {
        return Ok(());
    };
    let clump = load_clump(&s.base)?;
    let check_clump = s.check_base.as_ref().map(load_clump).transpose()?;
    let sim = |stage: Stage, p: &Point, _: u32, seed: u64| -> clumpdem::Result<Response> {
        if a.demo {
            return Ok(demo_responses(p, seed));
        }
        let clump = match (stage, &check_clump) {
            (Stage::ClumpCheck, Some(c)) => c,
            _ => &clump,
        };
        repose_response(s.stage_base(stage), clump, &s.chain.factors, p, seed)
    };
    let tally = Mutex::new(Tally::default());
    let result = chain::calibrate(
        &s.chain,
        chain::campaign_evaluator(&a.out, &s.campaign, &tally, sim),
    )?;
    let tally = tally.into_inner().unwrap_or_else(|e| e.into_inner());
    finish(&a, &s, &result, tally)
}

/// Write the report, `calibration.json` and `optimum.toml` of a finished chain into `--out`,
/// and print the report's path (or the JSON with `--json`).
pub(crate) fn finish(a: &Args, s: &Setup, result: &ChainResult, tally: Tally) -> Result<()> {
    let (cfg, base) = (&s.chain, &s.base);
    let reference = Reference {
        label: "paper (EDEM)".into(),
        optimum: vec![("E".into(), 0.43), ("G".into(), 0.50), ("H".into(), 0.12)],
        verification: 25.18,
    };
    let intro = if a.demo {
        "Responses: the `--demo` analytic stand-in (a known quadratic + noise), not a simulation."
            .to_string()
    } else {
        let clump = load_clump(base)?;
        format!(
            "Responses: the hollow-cylinder repose simulation on clumpdem: {} seeds of {:?} ({} spheres), cylinder {} mm, lift {} m/s, time step rule {:?} at {}; factors not carried past screening at Table 2's middle levels. {} simulations, {:.0} s of run time on {} runs at a time ({:.1} min of wall time).",
            base.seeds, base.clump, clump.spheres.len(), base.cylinder.inner_diameter * 1e3, base.cylinder.lift_speed, base.time_step.rule, base.time_step.fraction,
            result.runs, tally.run_time_s, a.threads, tally.run_time_s / a.threads as f64 / 60.0
        )
    };
    let path = report::write_report(result, cfg, Some(&reference), &intro, &a.out)?;
    let out = result_json(
        result,
        &cfg.factors,
        tally,
        a.threads,
        &cfg.clump_check_label,
    )?;
    let json_path = a.out.join("calibration.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&out)? + "\n")
        .with_context(|| format!("write {}", json_path.display()))?;
    if !a.demo {
        // a seed used nowhere in the chain, below 2^63 (TOML integers are signed 64-bit)
        let fresh = clumpdem::study::campaign::run_seed(a.seed ^ 0x6f70_7469_6d75_6d00, 1, 0) >> 1;
        write_optimum(
            &a.out.join("optimum.toml"),
            base,
            &cfg.factors,
            &result.optimum,
            fresh,
        )?;
    }
    if a.json {
        super::outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        super::outln!("{}", path.display());
    }
    Ok(())
}
