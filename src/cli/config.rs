//! `clumpdem config`: print a command's complete default config as TOML, to edit and pass
//! back with `--config`.

use super::out;
use clumpdem::config::to_toml;
use clumpdem::experiments::impact::ImpactConfig;
use clumpdem::experiments::seeder::SeederConfig;

/// Which config to print.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Which {
    /// `clumpdem repose` (also `sphere-study`): the paper's verification case.
    Repose,
    /// `clumpdem calibrate`: the repose config the campaign starts from.
    Calibrate,
    /// `clumpdem diagnose` (also `synth`, `identify`): the cheap lab, all effects.
    Diagnose,
    /// The seeder mechanism (`clumpdem::experiments::seeder`).
    Seeder,
    /// `clumpdem impact`: Chung & Ooi's test 2.
    Impact,
}

/// Arguments of `clumpdem config`.
#[derive(clap::Args)]
pub struct Args {
    /// The command whose config to print.
    #[arg(value_enum)]
    which: Which,
    /// With `calibrate`: the base of `calibrate --quick` (small piles of coarse seeds).
    #[arg(long)]
    quick: bool,
}

/// Run `clumpdem config`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (what, body) = match a.which {
        Which::Repose => ("repose", to_toml(&super::repose::default_config())?),
        Which::Calibrate => (
            "calibrate",
            to_toml(&super::calibrate::default_config(a.quick))?,
        ),
        Which::Diagnose => ("diagnose", to_toml(&super::synth::default_config())?),
        Which::Seeder => ("seeder", to_toml(&SeederConfig::default())?),
        Which::Impact => ("impact", to_toml(&ImpactConfig::default())?),
    };
    out!(
        "# The default config of `clumpdem {what}`: every field. Keep the fields you change\n\
         # (a partial file merges over these defaults) and pass the file with --config.\n{body}"
    );
    Ok(())
}
