//! `clumpdem repose`: the hollow-cylinder angle-of-repose test.

use std::path::PathBuf;

use super::{at_least, outln, seed_value, with_default, ConfigArgs};
use clumpdem::experiments::repose::{load_clump, ClumpSource, ReposeConfig};
use clumpdem::study::replicates::run_replicates_observed;

/// The config the file, `--set` and the flags apply to: the paper's verification case.
pub fn default_config() -> ReposeConfig {
    ReposeConfig::default()
}

/// The default config, for the flags' help.
fn d() -> ReposeConfig {
    default_config()
}

/// The default seed model, in words.
fn default_clump() -> String {
    match d().clump {
        ClumpSource::Peanut { spheres } => spheres.to_string(),
        other => format!("{other:?}"),
    }
}

/// Arguments of `clumpdem repose` (defaults: the paper's verification case; `clumpdem config
/// repose` prints them all).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    cfg: ConfigArgs,
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = at_least::<usize>(1),
        help = with_default("Number of seeds (config: seeds)", d().seeds))]
    seeds: Option<usize>,
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = at_least::<usize>(1),
        help = with_default("Spheres per seed of the shipped peanut model: 368, 607, 1176, 2823, 9772 or another count, generated (config: clump)", default_clump()))]
    spheres: Option<usize>,
    #[arg(long, value_name = "MU", allow_negative_numbers = true,
        help = with_default("Seed-seed static friction, >= 0 (config: seed_seed.static_friction)", d().seed_seed.static_friction))]
    static_friction: Option<f64>,
    #[arg(long, value_name = "MU", allow_negative_numbers = true,
        help = with_default("Seed-seed rolling friction, >= 0 (config: seed_seed.rolling_friction)", d().seed_seed.rolling_friction))]
    rolling_friction: Option<f64>,
    #[arg(long, value_name = "MU", allow_negative_numbers = true,
        help = with_default("Seed-steel rolling friction, >= 0 (config: seed_steel.rolling_friction)", d().seed_steel.rolling_friction))]
    seed_steel_rolling_friction: Option<f64>,
    /// A clump model file (x, y, z, r per sphere in metres) instead of a peanut model
    /// (config: clump).
    #[arg(long, value_name = "FILE")]
    clump: Option<PathBuf>,
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = seed_value,
        help = with_default("Random seed of the first replicate; replicate k runs seed + k (config: seed)", d().seed))]
    seed: Option<u64>,
    /// Replicates (differ only by seed).
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true,
        value_parser = at_least::<usize>(1))]
    replicates: usize,
    /// Runs at a time.
    #[arg(long, value_name = "N", default_value_t = 2, allow_negative_numbers = true,
        value_parser = at_least::<usize>(1))]
    threads: usize,
    /// Output folder: per replicate `rep-K/` with VTK, the CSV time series, pile.png,
    /// result.json (with the config, version, commit, seed and threads) and config.toml.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// No progress bars on stderr (they are shown only on a terminal).
    #[arg(long)]
    quiet: bool,
}

/// The config with the file, the `--set` assignments and the flags applied, checked.
pub fn config_of(a: &Args) -> anyhow::Result<ReposeConfig> {
    a.cfg.resolve(&default_config(), |cfg| {
        if let Some(n) = a.seeds {
            cfg.seeds = n;
        }
        if let Some(n) = a.spheres {
            cfg.clump = ClumpSource::Peanut { spheres: n };
        }
        if let Some(p) = &a.clump {
            cfg.clump = ClumpSource::File { path: p.clone() };
        }
        if let Some(m) = a.static_friction {
            cfg.seed_seed.static_friction = m;
        }
        if let Some(m) = a.rolling_friction {
            cfg.seed_seed.rolling_friction = m;
        }
        if let Some(m) = a.seed_steel_rolling_friction {
            cfg.seed_steel.rolling_friction = m;
        }
        if let Some(s) = a.seed {
            cfg.seed = s;
        }
        Ok(())
    })
}

/// Run `clumpdem repose`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = config_of(&a)?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    let clump = load_clump(&cfg)?;
    let bars = super::progress::ReposeBars::new(a.replicates, cfg.seeds, a.quiet);
    let observe = |k: usize, p: &clumpdem::experiments::repose::Progress| {
        if let Some(b) = &bars {
            b.observe(k, p);
        }
    };
    let s = run_replicates_observed(
        &cfg,
        &clump,
        a.replicates,
        a.threads,
        a.out.as_deref(),
        &observe,
    );
    if let Some(b) = &bars {
        b.finish();
    }
    let s = s?;
    if a.json {
        outln!("{}", serde_json::to_string(&s)?);
    } else {
        outln!("angle of repose {:.2} +- {:.2} deg ({} replicates, {} seeds, {} lost); 3D surface {:.2} deg; wall {:.1} s",
            s.angle_deg, s.angle_sd_deg, a.replicates, s.seeds, s.seeds_lost, s.surface_angle_deg, s.wall_time_s);
    }
    Ok(())
}
