//! Project automation (run through the `cargo xtask` alias):
//!
//! - `cargo xtask fmu`: build the FMU cdylibs in release mode and package
//!   `target/fmu/<modelIdentifier>.fmu`; refresh `modelDescription/<modelIdentifier>.xml`.
//! - `cargo xtask header`: regenerate `include/aquafmu_fmi2.h` with cbindgen.
//! - `cargo xtask test`: everything — packaging, `cargo test --release --workspace`, the
//!   fmpy tests in `.venv`, and the C harness under valgrind — closing with one
//!   `N passed, M failed` line.
//! - `cargo xtask test-c`: packaging and the C harness only.
//! - `cargo xtask peer --script lbmpy_bench.py [--stream-c stream_lbm.c] [--cells N] | --render`: our LBM kernel against lbmpy's, back to back
//!   (`results/cfd/peer_lbmpy.md`).
//! - `cargo xtask sizes`: no source file over 800 lines, no function over 120 (outside tests).
//! - `cargo xtask links`: every relative link of the tracked Markdown pages names a tracked
//!   file or folder (also a unit test, so `cargo test` checks it).
//! - `cargo xtask fuzz N [--seed S] | --replay K`: N random FMI call sequences per FMU through
//!   the C ABI, each call checked against the standard.

mod docs;
mod fmu;
mod fuzz;
mod header;
mod icon;
mod links;
mod peer;
mod portable;
mod release;
mod run;
mod sizes;
mod test_all;
mod windows;

use std::path::PathBuf;

use anyhow::{bail, Result};

/// The workspace root (the parent of this crate).
fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives inside the workspace")
        .to_path_buf()
}

/// Cargo's target directory (`CARGO_TARGET_DIR` or `<root>/target`).
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

fn main() -> Result<()> {
    let command = std::env::args().nth(1).unwrap_or_default();
    match command.as_str() {
        "fmu" => {
            let packaged = fmu::build_all(fmu::Committed::Update)?;
            fmu::sync_variables_header(&packaged, fmu::Committed::Update)?;
            Ok(())
        }
        "header" => header::write(),
        "test" => test_all::run(),
        "test-c" => test_all::run_c(),
        "peer" => peer::run(&std::env::args().skip(2).collect::<Vec<_>>()),
        "sizes" => sizes::run(),
        "links" => links::run(),
        "fuzz" => fuzz::run(&std::env::args().skip(2).collect::<Vec<_>>()),
        "fuzz-worker" => fuzz::worker(&std::env::args().skip(2).collect::<Vec<_>>()),
        _ => bail!("usage: cargo xtask fmu | header | test | test-c | peer --script FILE | peer --render | sizes | links | fuzz N [--seed S]"),
    }
}
