//! `clumpdem diagnose`: calibrate the declared model to measured data, trace the residual to a
//! missing effect, re-calibrate with it, report before/after.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clumpdem::study::closed_loop::report::write_report;
use clumpdem::study::closed_loop::{diagnose, DiagnoseConfig, MeasuredData, Simulator};

/// Arguments of `clumpdem diagnose`.
#[derive(clap::Args)]
pub struct Args {
    /// Measured data (long CSV).
    #[arg(long)]
    measured: PathBuf,
    /// Diagnose config (TOML: lab, parameters, effects, bic_margin, verify).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Report directory (report.md, residuals.svg, diagnosis.json; every finished simulation
    /// in `simulations/`, read back by a re-run).
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// First-order predictions only for the before/after errors (no verifying simulations).
    #[arg(long)]
    no_verify: bool,
}

/// The config of `path`, or the default (cheap lab, all effects).
pub fn load_config(path: Option<&Path>) -> anyhow::Result<DiagnoseConfig> {
    Ok(match path {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| p.display().to_string())?;
            DiagnoseConfig::from_toml(&text)?
        }
        None => super::synth::default_config(),
    })
}

/// Run `clumpdem diagnose`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let mut cfg = load_config(a.config.as_deref())?;
    if a.no_verify {
        cfg.verify = false;
    }
    let data = MeasuredData::read(&a.measured)?;
    let sim = Simulator::new(cfg.lab.clone()).with_disk_cache(&a.out.join("simulations"))?;
    let d = diagnose(&cfg, &sim, &data)?;
    for w in &d.warnings {
        eprintln!("warning: {w}");
    }
    write_report(&a.out, &d, &data)?;
    if a.json {
        let mut v = serde_json::to_value(&d)?;
        if let Some(o) = v.as_object_mut() {
            for k in ["residuals_before", "residuals_after"] {
                o.remove(k);
            }
        }
        println!("{}", serde_json::to_string(&v)?);
    } else {
        println!(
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
