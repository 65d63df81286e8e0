//! `clumpdem repose`: the hollow-cylinder angle-of-repose test.

use std::path::PathBuf;

use clumpdem::experiments::repose::{load_clump, run_replicates, ClumpSource, ReposeConfig};

/// Arguments of `clumpdem repose` (overrides beat the config file).
#[derive(clap::Args)]
pub struct Args {
    /// TOML config (defaults: the paper's verification case).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Number of seeds.
    #[arg(long)]
    seeds: Option<usize>,
    /// Spheres per seed (shipped peanut model).
    #[arg(long)]
    spheres: Option<usize>,
    /// Seed-seed static friction.
    #[arg(long)]
    static_friction: Option<f64>,
    /// Seed-seed rolling friction.
    #[arg(long)]
    rolling_friction: Option<f64>,
    /// A clump model file (x, y, z, r per sphere in metres) instead of a peanut model.
    #[arg(long)]
    clump: Option<PathBuf>,
    /// Random seed of the first replicate.
    #[arg(long)]
    seed: Option<u64>,
    /// Replicates (differ only by seed).
    #[arg(long, default_value_t = 1)]
    replicates: usize,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Output folder (VTK, CSV time series, picture, result.json per replicate).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// The config with the file and the flags applied.
pub fn config_of(a: &Args) -> anyhow::Result<ReposeConfig> {
    let mut cfg = match &a.config {
        Some(p) => ReposeConfig::from_toml(
            &std::fs::read_to_string(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
        )?,
        None => ReposeConfig::default(),
    };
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
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Run `clumpdem repose`.
pub fn run(a: Args) -> anyhow::Result<()> {
    if a.replicates == 0 {
        anyhow::bail!("invalid `--replicates` = 0: allowed [1, inf)");
    }
    let cfg = config_of(&a)?;
    let clump = load_clump(&cfg)?;
    let s = run_replicates(&cfg, &clump, a.replicates, a.threads, a.out.as_deref())?;
    if a.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!("angle of repose {:.2} +- {:.2} deg ({} replicates, {} seeds, {} lost); 3D surface {:.2} deg; wall {:.1} s",
            s.angle_deg, s.angle_sd_deg, a.replicates, s.seeds, s.seeds_lost, s.surface_angle_deg, s.wall_time_s);
    }
    Ok(())
}
