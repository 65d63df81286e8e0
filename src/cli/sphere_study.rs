//! `clumpdem sphere-study`: the paper's Table 9 on this engine.

use std::path::PathBuf;

use clumpdem::experiments::repose::ReposeConfig;
use clumpdem::study::sphere_study::sphere_study;

/// Arguments of `clumpdem sphere-study`.
#[derive(clap::Args)]
pub struct Args {
    /// TOML repose config (defaults: the paper's verification case).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Sphere counts.
    #[arg(long, value_delimiter = ',', default_value = "368,607,1176,2823,9772")]
    counts: Vec<usize>,
    /// Replicates per count.
    #[arg(long, default_value_t = 1)]
    replicates: u32,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Number of seeds (overrides the config).
    #[arg(long)]
    seeds: Option<usize>,
    /// Output folder (resumable: finished runs are kept).
    #[arg(long, default_value = "out/sphere-study")]
    out: PathBuf,
}

/// Run `clumpdem sphere-study`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let mut cfg = match &a.config {
        Some(p) => ReposeConfig::from_toml(&std::fs::read_to_string(p)?)?,
        None => ReposeConfig::default(),
    };
    if let Some(n) = a.seeds {
        cfg.seeds = n;
    }
    cfg.vtk_interval = 0.0;
    let rows = sphere_study(&cfg, &a.counts, a.replicates, a.threads, &a.out)?;
    print!(
        "{}",
        std::fs::read_to_string(a.out.join("sphere_study.md"))?
    );
    println!(
        "wrote {} rows to {}/sphere_study.{{csv,md,svg}}",
        rows.len(),
        a.out.display()
    );
    Ok(())
}
