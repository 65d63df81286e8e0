//! `clumpdem identify`: which observable of a plan sees which effect and base parameter.

use std::path::PathBuf;

use clumpdem::study::closed_loop::synth::plan;
use clumpdem::study::closed_loop::{identifiability, Simulator};

/// Arguments of `clumpdem identify`.
#[derive(clap::Args)]
pub struct Args {
    /// Experiment plan: `cheap` or `standard`.
    #[arg(long, default_value = "cheap")]
    plan: String,
    /// Diagnose config (TOML, as `diagnose --config`); default the cheap lab, all effects.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print JSON instead of a Markdown table.
    #[arg(long)]
    json: bool,
}

/// Run `clumpdem identify`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = super::diagnose::load_config(a.config.as_deref())?;
    for w in cfg.candidate_effects()?.1 {
        eprintln!("warning: {w}");
    }
    let sim = Simulator::new(cfg.lab.clone());
    let t = identifiability(&cfg, &sim, &plan(&a.plan)?)?;
    match a.json {
        true => println!("{}", serde_json::to_string(&t)?),
        false => print!("{}", t.to_markdown()),
    }
    for f in sim.failures.lock().unwrap().iter() {
        eprintln!("failed: {f}");
    }
    Ok(())
}
