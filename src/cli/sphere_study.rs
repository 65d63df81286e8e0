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
    pub(crate) out: PathBuf,
}

/// The study's resolved config (`None` when `--print-config` printed it).
pub(crate) fn config(a: &Args) -> anyhow::Result<Option<ReposeConfig>> {
    let cfg = a.cfg.resolve(&ReposeConfig::default(), |cfg| {
        if let Some(n) = a.seeds {
            cfg.seeds = n;
        }
        cfg.vtk_interval = 0.0;
        Ok(())
    })?;
    Ok((!a.cfg.print(&cfg)?).then_some(cfg))
}

/// Counts, replicates and runs at a time of the study.
pub(crate) fn design(a: &Args) -> (&[usize], u32, usize) {
    (&a.counts, a.replicates, a.threads)
}

/// Run `clumpdem sphere-study`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let Some(cfg) = config(&a)? else {
        return Ok(());
    };
    let rows = sphere_study(&cfg, &a.counts, a.replicates, a.threads, &a.out)?;
    print_table(&a.out, rows.len())
}

/// Print the study's table and where its files are.
pub(crate) fn print_table(out: &std::path::Path, rows: usize) -> anyhow::Result<()> {
    let md = out.join("sphere_study.md");
    out!(
        "{}",
        clumpdem::config::read_text("sphere-study table", &md)?
    );
    outln!(
        "wrote {rows} rows to {}/sphere_study.{{csv,md,svg}}",
        out.display()
    );
    Ok(())
}
