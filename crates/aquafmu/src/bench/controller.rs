//! `aquafmu bench controller` (being written).

/// Runs the benchmark.
pub fn run(_json: bool) -> anyhow::Result<()> {
    anyhow::bail!("bench controller is not built yet")
}
