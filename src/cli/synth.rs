//! `clumpdem synth`: blind measured-style data from a truth model with one hidden effect.

use std::path::PathBuf;

use anyhow::Context;
use clumpdem::study::closed_loop::synth::{plan, synth, SynthConfig};
use clumpdem::study::closed_loop::{DiagnoseConfig, Simulator};

/// Arguments of `clumpdem synth`.
#[derive(clap::Args)]
pub struct Args {
    /// The hidden effect: a library name (`none`, `cohesion`, ...) or `random`.
    #[arg(long)]
    effect: String,
    /// Random seed (effect choice, magnitude, base-parameter offsets, noise, truth runs).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output CSV (measured format).
    #[arg(long)]
    out: PathBuf,
    /// Where to write the truth (JSON with `effect` and its parameters).
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Experiment plan: `cheap` (single-body tests + one small pile) or `standard`.
    #[arg(long, default_value = "cheap")]
    plan: String,
    /// Lab config (TOML, as `diagnose --config`); default the cheap lab.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Replicates per run.
    #[arg(long, default_value_t = 1)]
    replicates: u32,
}

/// Run `clumpdem synth`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = super::diagnose::load_config(a.config.as_deref())?;
    let sim = Simulator::new(cfg.lab.clone());
    let mut sc = SynthConfig::new(cfg.lab.model.clone());
    sc.replicates = a.replicates.max(1);
    let (data, truth) = synth(&sc, &sim, &plan(&a.plan)?, &a.effect, a.seed)?;
    std::fs::write(&a.out, data.to_csv()).with_context(|| a.out.display().to_string())?;
    if let Some(t) = a.truth {
        std::fs::write(&t, serde_json::to_string_pretty(&truth)?)
            .with_context(|| t.display().to_string())?;
    }
    eprintln!(
        "wrote {} observations to {}",
        data.rows.len(),
        a.out.display()
    );
    Ok(())
}

/// The default diagnose config, for `synth` without `--config`.
pub fn default_config() -> DiagnoseConfig {
    DiagnoseConfig::default()
}
