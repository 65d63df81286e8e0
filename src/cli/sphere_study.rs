//! `clumpdem sphere-study`: the paper's Table 9 on this engine.

use std::path::PathBuf;

use super::{at_least, out, outln, with_default, ConfigArgs};
use clumpdem::experiments::repose::ReposeConfig;
use clumpdem::study::sphere_study::sphere_study;

/// Arguments of `clumpdem sphere-study` (the repose config: defaults the paper's verification
/// case; no VTK frames).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Spheres per seed, comma separated (of the config's clump kind: the peanut, or the chain).
    #[arg(long, value_name = "N,N,...", value_delimiter = ',', allow_negative_numbers = true,
        value_parser = at_least::<usize>(1), default_value = "368,607,1176,2823,9772")]
    counts: Vec<usize>,
    /// Replicates per count.
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true,
        value_parser = at_least::<u32>(1))]
    replicates: u32,
    /// Runs at a time.
    #[arg(long, value_name = "N", default_value_t = 2, allow_negative_numbers = true,
        value_parser = at_least::<usize>(1))]
    threads: usize,
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = at_least::<usize>(1),
        help = with_default("Number of seeds (config: seeds)", ReposeConfig::default().seeds))]
    seeds: Option<usize>,
    /// Output folder (resumable: finished runs are kept).
    #[arg(long, value_name = "DIR", default_value = "out/sphere-study")]
    out: PathBuf,
}

/// Run `clumpdem sphere-study`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.cfg.resolve(&ReposeConfig::default(), |cfg| {
        if let Some(n) = a.seeds {
            cfg.seeds = n;
        }
        cfg.vtk_interval = 0.0;
        Ok(())
    })?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    let rows = sphere_study(&cfg, &a.counts, a.replicates, a.threads, &a.out)?;
    let md = a.out.join("sphere_study.md");
    out!(
        "{}",
        clumpdem::config::read_text("sphere-study table", &md)?
    );
    outln!(
        "wrote {} rows to {}/sphere_study.{{csv,md,svg}}",
        rows.len(),
        a.out.display()
    );
    Ok(())
}
