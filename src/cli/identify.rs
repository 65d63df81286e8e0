//! `clumpdem identify`: which observable of a plan sees which effect and base parameter.

use super::{out, outln, ConfigArgs};
use clumpdem::study::closed_loop::synth::plan;
use clumpdem::study::closed_loop::{identifiability, Simulator};

/// Arguments of `clumpdem identify`.
#[derive(clap::Args)]
pub struct Args {
    /// Experiment plan.
    #[arg(long, default_value = "cheap", value_parser = super::synth::PLANS)]
    plan: String,
    /// The diagnose config (as `diagnose`; default: the cheap lab, all effects).
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Print JSON instead of a Markdown table.
    #[arg(long)]
    json: bool,
}

/// Run `clumpdem identify`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = super::diagnose::load_config(&a.cfg)?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    for w in cfg.candidate_effects()?.1 {
        eprintln!("warning: {w}");
    }
    let sim = Simulator::new(cfg.lab.clone());
    let t = identifiability(&cfg, &sim, &plan(&a.plan)?)?;
    match a.json {
        true => outln!("{}", serde_json::to_string(&t)?),
        false => out!("{}", t.to_markdown()),
    }
    for f in sim.failures.lock().unwrap().iter() {
        eprintln!("failed: {f}");
    }
    Ok(())
}
