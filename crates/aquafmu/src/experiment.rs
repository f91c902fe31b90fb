//! The `experiment` subcommand (being written).

/// Options of `aquafmu experiment`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `aquafmu experiment`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("aquafmu experiment is not built yet")
}
