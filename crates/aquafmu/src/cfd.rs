//! The `cfd` subcommand (being written).

/// Options of `aquafmu cfd`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `aquafmu cfd`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("aquafmu cfd is not built yet")
}
