//! The `run` subcommand (being written).

/// Options of `aquafmu run`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `aquafmu run`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("aquafmu run is not built yet")
}
