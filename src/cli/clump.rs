//! `clumpdem clump`.

/// Arguments of `clumpdem clump`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `clumpdem clump`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`clumpdem clump` is not implemented yet")
}
