//! `clumpdem doe`.

/// Subcommands of `clumpdem doe`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Fit a design's data.
    Fit {},
}

/// Run `clumpdem doe`.
pub fn run(_c: Command) -> anyhow::Result<()> {
    anyhow::bail!("`clumpdem doe` is not implemented yet")
}
