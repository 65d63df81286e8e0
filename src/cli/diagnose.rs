//! `clumpdem diagnose`: calibrate the declared model to measured data, trace the residual to a
//! missing effect, re-calibrate with it, report before/after.

use std::path::{Path, PathBuf};

use super::{outln, ConfigArgs};
use clumpdem::study::closed_loop::report::{next_test_sentence, write_report};
use clumpdem::study::closed_loop::{diagnose, DiagnoseConfig, Diagnosis, MeasuredData, Simulator};

/// Arguments of `clumpdem diagnose`.
#[derive(clap::Args)]
pub struct Args {
    /// Measured data (long CSV).
    #[arg(long, value_name = "FILE")]
    pub(crate) measured: PathBuf,
    /// The diagnose config (lab, parameters, effects, bic_margin, verify; default: the cheap
    /// lab, all effects).
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Report directory (report.md, residuals.svg, diagnosis.json; every finished simulation
    /// in `simulations/`, read back by a re-run).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// First-order predictions only for the before/after errors (no verifying simulations).
    #[arg(long)]
    no_verify: bool,
    /// No progress bar on stderr (it is shown only on a terminal).
    #[arg(long)]
    quiet: bool,
}

/// The default diagnose config (the cheap lab, all effects), for `diagnose`, `synth` and
/// `identify` without `--config`.
pub fn default_config() -> DiagnoseConfig {
    DiagnoseConfig::default()
}

/// The diagnose config of the config flags, over the default (cheap lab, all effects).
pub fn load_config(c: &ConfigArgs) -> anyhow::Result<DiagnoseConfig> {
    c.resolve(&default_config(), |_| Ok(()))
}

/// The diagnosis's resolved config (`None` when `--print-config` printed it).
pub(crate) fn config(a: &Args) -> anyhow::Result<Option<DiagnoseConfig>> {
    let cfg = a.cfg.resolve(&default_config(), |c| {
        if a.no_verify {
            c.verify = false;
        }
        Ok(())
    })?;
    Ok((!a.cfg.print(&cfg)?).then_some(cfg))
}

/// The simulator of a diagnosis into `out`: the lab, every finished simulation kept in
/// `out/simulations/`.
pub(crate) fn simulator(cfg: &DiagnoseConfig, out: &Path) -> anyhow::Result<Simulator> {
    Ok(Simulator::new(cfg.lab.clone()).with_disk_cache(&out.join("simulations"))?)
}

/// Run `clumpdem diagnose`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let Some(cfg) = config(&a)? else {
        return Ok(());
    };
    let data = MeasuredData::read(&a.measured)?;
    let sim = simulator(&cfg, &a.out)?.with_progress(super::progress::simulations_spinner(a.quiet));
    let d = diagnose(&cfg, &sim, &data)?;
    sim.finish_progress();
    report(&a, &d, &data)
}

/// Write the report of a diagnosis into `--out` and print its summary (or its JSON).
pub(crate) fn report(a: &Args, d: &Diagnosis, data: &MeasuredData) -> anyhow::Result<()> {
    for w in &d.warnings {
        eprintln!("warning: {w}");
    }
    write_report(&a.out, d, data)?;
    if let Some(t) = d.next_tests.first() {
        eprintln!("{}", next_test_sentence(d, t));
    }
    for r in &d.not_explained {
        eprintln!(
            "not explained by any candidate: row {} {} {} ({:+.2} sigma)",
            r.row, r.run, r.observable, r.residual_sigma
        );
    }
    if a.json {
        let mut v = serde_json::to_value(d)?;
        if let Some(o) = v.as_object_mut() {
            for k in ["residuals_before", "residuals_after"] {
                o.remove(k);
            }
        }
        outln!("{}", serde_json::to_string(&v)?);
    } else {
        outln!(
            "effect {} {:?} ({}): error {:.3} -> {:.3}, held out {:.3} -> {:.3}; report in {}",
            d.effect,
            d.effect_parameters,
            d.reason,
            d.error_before,
            d.error_after,
            d.held_out_error_before,
            d.held_out_error_after,
            a.out.display()
        );
    }
    Ok(())
}
