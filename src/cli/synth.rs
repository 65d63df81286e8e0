//! `clumpdem synth`: blind measured-style data from a truth model with one hidden effect.

use std::path::PathBuf;

use super::{at_least, ConfigArgs};
use clumpdem::error::Error;
use clumpdem::study::closed_loop::synth::{plan, synth, SynthConfig};
use clumpdem::study::closed_loop::{Simulator, EFFECTS};

/// The experiment plans `--plan` takes: `cheap` (single-body tests and one small pile) and
/// `standard`.
pub const PLANS: [&str; 2] = ["cheap", "standard"];

/// The names `--effect` takes: every effect of the library, and `random`.
fn effect_names() -> Vec<&'static str> {
    EFFECTS.iter().map(|e| e.name).chain(["random"]).collect()
}

/// Arguments of `clumpdem synth`.
#[derive(clap::Args)]
pub struct Args {
    /// The hidden effect: one of the library, or `random`.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(effect_names()))]
    effect: String,
    /// Random seed (effect choice, magnitude, base-parameter offsets, noise, truth runs).
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true,
        value_parser = at_least::<u64>(0))]
    seed: u64,
    /// Output CSV (measured format).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Where to write the truth (JSON with `effect` and its parameters).
    #[arg(long, value_name = "FILE")]
    truth: Option<PathBuf>,
    /// Experiment plan: `cheap` (single-body tests and one small pile) or `standard`.
    #[arg(long, default_value = "cheap", value_parser = PLANS)]
    plan: String,
    /// The diagnose config, for its lab (as `diagnose`; default: the cheap lab).
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Replicates per run.
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true,
        value_parser = at_least::<u32>(1))]
    replicates: u32,
}

/// Run `clumpdem synth`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = super::diagnose::load_config(&a.cfg)?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    let sim =
        Simulator::new(cfg.lab.clone()).with_progress(super::progress::simulations_spinner(false));
    let mut sc = SynthConfig::new(cfg.lab.model.clone());
    sc.replicates = a.replicates;
    sc.effect_ranges = cfg.effect_ranges.clone();
    let (data, truth) = synth(&sc, &sim, &plan(&a.plan)?, &a.effect, a.seed)?;
    std::fs::write(&a.out, data.to_csv()).map_err(|e| Error::file("data file", &a.out, e))?;
    if let Some(t) = a.truth {
        std::fs::write(&t, serde_json::to_string_pretty(&truth)?)
            .map_err(|e| Error::file("truth file", &t, e))?;
    }
    eprintln!(
        "wrote {} observations to {}",
        data.rows.len(),
        a.out.display()
    );
    Ok(())
}
