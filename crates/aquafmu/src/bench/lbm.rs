//! `aquafmu bench lbm` (being written).

/// Runs the benchmark.
pub fn run(_json: bool) -> anyhow::Result<()> {
    anyhow::bail!("bench lbm is not built yet")
}
