//! `cargo xtask peer [--render]`: our D3Q19 kernel against lbmpy's generated one, back to back.
//!
//! Issue 7 asks for ≥ 1.4× the MLUPS of lbmpy's D3Q19 SRT kernel
//! (`../shared/peers/lbmpy_bench.py`, kept outside the repository and referenced, not copied),
//! measured on the same machine in the same run. Benchmarks on a shared 2-core machine are only
//! comparable inside one run, so this command does everything in one go:
//!
//! 1. creates `.venv-peer` with the pinned lbmpy and pystencils when it is missing, and builds
//!    `target/release/aquafmu`;
//! 2. checks that the peer computes correctly: its shear-wave decay test (`--check`) on 64³ for
//!    each precision and code variant, at ω = 1 (exact for BGK) and at the benchmarked ω = 1.8;
//! 3. times, in this order, the peer (pass A: f32 and f64, 1 and 2 threads, each of its code
//!    variants), `aquafmu bench lbm --json`, and the peer again (pass B: 2 threads, the
//!    acceptance case), so that drift of the machine between the two shows;
//! 4. writes the raw record to `results/cfd/peer_lbmpy/<UTC time>.json` and regenerates
//!    `results/cfd/peer_lbmpy.md` from every record there (latest in full, older ones as history;
//!    `--render` does only this).
//!
//! The reference is the script's default kernel, as its usage line runs it (no
//! `--vectorize`/`--nt`: pystencils' plain C with OpenMP, the 40-46 % of the roofline the
//! issue quotes); the target ratio is ours ÷ that kernel, in its better pass. The script's
//! explicit-SIMD variants are faster: every variant is recorded, and ours ÷ the best variant
//! in its better pass is shown beside the target ratio. Every figure is a median of timed
//! blocks.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::run::{cargo, checked, output};
use crate::test_all::python_venv;
use crate::workspace_root;

/// What `.venv-peer` gets from PyPI: the versions the peer's docstring names, plus the exact
/// versions of everything else that installed with them when this was written.
const PEER_PACKAGES: [&str; 5] = [
    "lbmpy==2.0",
    "pystencils==2.0",
    "py-cpuinfo==9.0.0",
    "numpy==2.4.6",
    "sympy==1.14.0",
];
/// What the peer script imports (a venv that can import these is ready).
const PEER_MODULES: &str = "lbmpy, pystencils, cpuinfo, numpy";
/// The box edge of the comparison (the acceptance size).
const CELLS: usize = 128;
/// Time steps per timed block and timed blocks per peer run: blocks of 1-3 s at 128³.
const PEER_STEPS: usize = 50;
const PEER_REPS: usize = 5;
/// Box edge and relaxation rates of the correctness check.
const CHECK_CELLS: usize = 64;
const CHECK_OMEGAS: [f64; 2] = [1.0, 1.8];
/// The peer's code variants: its name for them and the flags that select them.
const VARIANTS: [(&str, &[&str]); 3] = [
    (PLAIN, &[]),
    ("vectorize", &["--vectorize"]),
    ("vectorize+nt", &["--vectorize", "--nt"]),
];
/// The script's default variant (no flags): the reference kernel.
const PLAIN: &str = "plain";
const PRECISIONS: [&str; 2] = ["f32", "f64"];
/// The target for ours ÷ the peer's default kernel.
const TARGET_RATIO: f64 = 1.4;

/// One timed peer run (the script's `kernel` line).
#[derive(Serialize, Deserialize)]
struct PeerRun {
    pass: String,
    precision: String,
    threads: usize,
    variant: String,
    median_mlups: f64,
    min_mlups: f64,
    max_mlups: f64,
    /// Process CPU time over wall time: the thread count on an idle machine.
    cpu_per_wall: f64,
}

/// One `--check` run of the peer.
#[derive(Serialize, Deserialize)]
struct PeerCheck {
    precision: String,
    variant: String,
    omega: f64,
    /// Relative error of the viscosity measured from the shear wave's decay.
    nu_rel_err: f64,
}

/// Our BGK figure at [`CELLS`] from `aquafmu bench lbm --json`.
#[derive(Serialize, Deserialize)]
struct OurCase {
    precision: String,
    threads: usize,
    mlups: f64,
    roofline_mlups: f64,
    bare_copy_mlups: f64,
    /// Share of our lattice's resident memory on 2 MiB pages (absent in older records).
    #[serde(default)]
    lattice_huge_page_share: Option<f64>,
}

/// The comparison for one precision and thread count.
#[derive(Serialize)]
struct Comparison {
    precision: String,
    threads: usize,
    /// The script's default kernel ([`PLAIN`]), its better pass: the reference.
    plain_mlups: f64,
    plain_pass: String,
    /// The peer's fastest variant in its better pass.
    best_mlups: f64,
    best_variant: String,
    best_pass: String,
    ours_mlups: f64,
    roofline_mlups: f64,
    /// Ours ÷ the default kernel: the target ratio ([`TARGET_RATIO`]).
    ratio_to_plain: f64,
    /// Ours ÷ the fastest variant.
    ratio_to_best: f64,
}

/// The 1-minute load average at a point of the run.
#[derive(Serialize, Deserialize)]
struct LoadMark {
    at: String,
    /// Seconds since the run started (absent in the first record).
    #[serde(default)]
    elapsed_s: Option<f64>,
    load_1min: f64,
}

/// Everything one `cargo xtask peer` measured.
#[derive(Serialize, Deserialize)]
struct Record {
    date_utc: String,
    commit: String,
    /// Uncommitted changes under `crates/lbm` when the binary was built.
    lbm_dirty: bool,
    cpu: String,
    /// Logical cores of the machine (above this, the load average means time-slicing).
    cores: usize,
    cells: usize,
    peer_steps: usize,
    peer_reps: usize,
    stream_triad_gbs_by_threads: Vec<(usize, f64)>,
    /// Share of the triad arrays' resident memory on 2 MiB pages (absent in older records).
    #[serde(default)]
    stream_triad_huge_page_share_by_threads: Vec<(usize, Option<f64>)>,
    load: Vec<LoadMark>,
    /// Derived from `peer` and `ours` (recomputed when records are read, so that every
    /// record, old ones too, is compared the same way).
    #[serde(skip_deserializing)]
    comparison: Vec<Comparison>,
    peer: Vec<PeerRun>,
    ours: Vec<OurCase>,
    checks: Vec<PeerCheck>,
}

/// Runs the comparison and writes the record and the table; with `--render`, only
/// regenerates the table from the records already there.
pub fn run(args: &[String]) -> Result<()> {
    let root = workspace_root();
    let records_dir = root.join("results/cfd/peer_lbmpy");
    let table = root.join("results/cfd/peer_lbmpy.md");
    match args {
        [] => {}
        [flag] if flag == "--render" => {
            std::fs::write(&table, render(&read_records(&records_dir)?))?;
            println!("wrote {}", table.display());
            return Ok(());
        }
        _ => bail!("usage: cargo xtask peer [--render]"),
    }
    let script = root.join("../shared/peers/lbmpy_bench.py");
    if !script.is_file() {
        bail!("the peer script {} is missing", script.display());
    }
    let python = python_venv(&root, ".venv-peer", PEER_MODULES, &PEER_PACKAGES)?;
    checked(cargo().args(["build", "--release", "-p", "aquafmu"]))?;
    let binary = crate::target_dir().join("release").join("aquafmu");
    let peer = Peer { python, script };

    let date_utc = output(Command::new("date").args(["-u", "+%Y-%m-%dT%H:%M:%SZ"]))?
        .trim()
        .to_string();
    let commit = output(
        Command::new("git")
            .args(["-C"])
            .arg(&root)
            .args(["describe", "--always", "--dirty"]),
    )?
    .trim()
    .to_string();
    let lbm_dirty = !output(Command::new("git").args(["-C"]).arg(&root).args([
        "status",
        "--porcelain",
        "--",
        "crates/lbm",
    ]))?
    .trim()
    .is_empty();

    let started = Instant::now();
    let mark = |at: &str| load_mark(at, started.elapsed().as_secs_f64());
    let mut load = vec![mark("start")?];
    let mut checks = Vec::new();
    for precision in PRECISIONS {
        for (variant, flags) in VARIANTS {
            for omega in CHECK_OMEGAS {
                checks.push(peer.check(precision, variant, flags, omega)?);
            }
        }
    }
    load.push(mark("after checks")?);
    let mut peer_runs = Vec::new();
    for threads in [2, 1] {
        peer.pass("A", threads, &mut peer_runs)?;
    }
    load.push(mark("after peer pass A")?);
    eprintln!("aquafmu bench lbm --json");
    let bench: serde_json::Value = serde_json::from_str(&output(
        Command::new(&binary).args(["bench", "lbm", "--json"]),
    )?)
    .context("parsing `aquafmu bench lbm --json`")?;
    load.push(mark("after ours")?);
    peer.pass("B", 2, &mut peer_runs)?;
    load.push(mark("after peer pass B")?);

    let ours = our_cases(&bench, CELLS)?;
    let stream_triad_gbs_by_threads = serde_json::from_value(
        bench
            .get("stream_triad_gbs_by_threads")
            .cloned()
            .context("bench JSON without stream_triad_gbs_by_threads")?,
    )?;
    let stream_triad_huge_page_share_by_threads = bench
        .get("stream_triad_huge_page_share_by_threads")
        .cloned()
        .map_or(Ok(Vec::new()), serde_json::from_value)?;
    let record = Record {
        comparison: compare(&peer_runs, &ours)?,
        date_utc,
        commit,
        lbm_dirty,
        cpu: cpu_model(),
        cores: std::thread::available_parallelism().map_or(1, usize::from),
        cells: CELLS,
        peer_steps: PEER_STEPS,
        peer_reps: PEER_REPS,
        stream_triad_gbs_by_threads,
        stream_triad_huge_page_share_by_threads,
        load,
        peer: peer_runs,
        ours,
        checks,
    };

    std::fs::create_dir_all(&records_dir)?;
    let file = records_dir.join(format!("{}.json", record.date_utc.replace(':', "")));
    std::fs::write(&file, serde_json::to_string_pretty(&record)? + "\n")?;
    let records = read_records(&records_dir)?;
    std::fs::write(&table, render(&records))?;
    for c in &record.comparison {
        println!(
            "{CELLS}³ {} {} thread(s): ours {:.1} MLUPS; lbmpy default kernel {:.1} (pass {}): \
             ratio {:.2} (target {TARGET_RATIO}); lbmpy best {:.1} ({}, pass {}): ratio {:.2}",
            c.precision,
            c.threads,
            c.ours_mlups,
            c.plain_mlups,
            c.plain_pass,
            c.ratio_to_plain,
            c.best_mlups,
            c.best_variant,
            c.best_pass,
            c.ratio_to_best
        );
    }
    println!("wrote {} and {}", file.display(), table.display());
    Ok(())
}

/// The peer script and the interpreter that runs it.
struct Peer {
    python: PathBuf,
    script: PathBuf,
}

impl Peer {
    /// Runs the script with `OMP_NUM_THREADS = threads` and returns its stdout.
    fn invoke(&self, threads: usize, args: &[String]) -> Result<String> {
        eprintln!(
            "OMP_NUM_THREADS={threads} lbmpy_bench.py {}",
            args.join(" ")
        );
        output(
            Command::new(&self.python)
                .arg(&self.script)
                .args(args)
                .env("OMP_NUM_THREADS", threads.to_string()),
        )
    }

    fn check(
        &self,
        precision: &str,
        variant: &str,
        flags: &[&str],
        omega: f64,
    ) -> Result<PeerCheck> {
        let mut args = common_args(CHECK_CELLS, precision, 10, 1, flags);
        args.extend(["--omega".into(), omega.to_string(), "--check".into()]);
        let stdout = self.invoke(2, &args)?;
        Ok(PeerCheck {
            precision: precision.into(),
            variant: variant.into(),
            omega,
            nu_rel_err: parse_check(&stdout)?,
        })
    }

    /// Every precision and variant at `threads`, timed.
    fn pass(&self, pass: &str, threads: usize, out: &mut Vec<PeerRun>) -> Result<()> {
        for precision in PRECISIONS {
            for (variant, flags) in VARIANTS {
                let args = common_args(CELLS, precision, PEER_STEPS, PEER_REPS, flags);
                let timing = parse_timing(&self.invoke(threads, &args)?)?;
                out.push(PeerRun {
                    pass: pass.into(),
                    precision: precision.into(),
                    threads,
                    variant: variant.into(),
                    median_mlups: timing.median,
                    min_mlups: timing.min,
                    max_mlups: timing.max,
                    cpu_per_wall: timing.cpu_per_wall,
                });
            }
        }
        Ok(())
    }
}

fn common_args(
    cells: usize,
    precision: &str,
    steps: usize,
    reps: usize,
    flags: &[&str],
) -> Vec<String> {
    let dtype = if precision == "f32" {
        "float32"
    } else {
        "float64"
    };
    let mut args: Vec<String> = [
        "--n",
        &cells.to_string(),
        "--dtype",
        dtype,
        "--steps",
        &steps.to_string(),
        "--reps",
        &reps.to_string(),
    ]
    .map(String::from)
    .into();
    args.extend(flags.iter().map(|f| f.to_string()));
    args
}

/// The figures of the script's `kernel` line.
#[derive(Debug, PartialEq)]
struct Timing {
    median: f64,
    min: f64,
    max: f64,
    cpu_per_wall: f64,
}

/// The number after the token `key` on `line`.
fn number_after(line: &str, key: &str) -> Option<f64> {
    let mut tokens = line.split_whitespace();
    tokens.find(|t| *t == key)?;
    tokens.next()?.trim_end_matches(')').parse().ok()
}

fn parse_timing(stdout: &str) -> Result<Timing> {
    let line = stdout
        .lines()
        .find(|l| l.split_whitespace().any(|t| t == "kernel"))
        .context("peer output without a `kernel` line")?;
    let field =
        |key| number_after(line, key).with_context(|| format!("no `{key}` figure in: {line}"));
    Ok(Timing {
        median: field("median")?,
        min: field("(min")?,
        max: field("max")?,
        cpu_per_wall: field("cpu/wall")?,
    })
}

fn parse_check(stdout: &str) -> Result<f64> {
    stdout
        .lines()
        .find_map(|l| number_after(l, "rel.err"))
        .context("peer output without a check line")
}

/// Our BGK cases at `cells` from the bench JSON.
fn our_cases(bench: &serde_json::Value, cells: usize) -> Result<Vec<OurCase>> {
    let cases = bench
        .get("cases")
        .and_then(|c| c.as_array())
        .context("bench JSON without cases")?;
    let number = |case: &serde_json::Value, key: &str| {
        case.get(key)
            .and_then(serde_json::Value::as_f64)
            .with_context(|| format!("bench case without `{key}`"))
    };
    let mut ours = Vec::new();
    for case in cases {
        if case.get("operator").and_then(|o| o.as_str()) != Some("bgk")
            || number(case, "cells")? != cells as f64
        {
            continue;
        }
        ours.push(OurCase {
            precision: case
                .get("precision")
                .and_then(|p| p.as_str())
                .context("bench case without `precision`")?
                .into(),
            threads: number(case, "threads")? as usize,
            mlups: number(case, "mlups")?,
            roofline_mlups: number(case, "roofline_mlups")?,
            bare_copy_mlups: number(case, "bare_copy_mlups")?,
            lattice_huge_page_share: case
                .get("lattice_huge_page_share")
                .and_then(serde_json::Value::as_f64),
        });
    }
    Ok(ours)
}

/// Ours against the peer's default kernel and its fastest variant (each in its better
/// pass), per precision and thread count.
fn compare(peer: &[PeerRun], ours: &[OurCase]) -> Result<Vec<Comparison>> {
    let mut out = Vec::new();
    for case in ours {
        let fastest = |variant: Option<&str>| {
            peer.iter()
                .filter(|p| p.precision == case.precision && p.threads == case.threads)
                .filter(|p| variant.is_none_or(|v| p.variant == v))
                .max_by(|a, b| a.median_mlups.total_cmp(&b.median_mlups))
                .with_context(|| {
                    format!(
                        "no peer run ({}) for {} {} threads",
                        variant.unwrap_or("any variant"),
                        case.precision,
                        case.threads
                    )
                })
        };
        let (plain, best) = (fastest(Some(PLAIN))?, fastest(None)?);
        out.push(Comparison {
            precision: case.precision.clone(),
            threads: case.threads,
            plain_mlups: plain.median_mlups,
            plain_pass: plain.pass.clone(),
            best_mlups: best.median_mlups,
            best_variant: best.variant.clone(),
            best_pass: best.pass.clone(),
            ours_mlups: case.mlups,
            roofline_mlups: case.roofline_mlups,
            ratio_to_plain: case.mlups / plain.median_mlups,
            ratio_to_best: case.mlups / best.median_mlups,
        });
    }
    out.sort_by(|a, b| {
        a.precision
            .cmp(&b.precision)
            .then(b.threads.cmp(&a.threads))
    });
    Ok(out)
}

fn load_mark(at: &str, elapsed_s: f64) -> Result<LoadMark> {
    let loadavg = std::fs::read_to_string("/proc/loadavg").context("reading /proc/loadavg")?;
    let load_1min = loadavg
        .split_whitespace()
        .next()
        .and_then(|l| l.parse().ok())
        .context("unexpected /proc/loadavg")?;
    Ok(LoadMark {
        at: at.into(),
        elapsed_s: Some(elapsed_s),
        load_1min,
    })
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|l| l.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Every record in `dir`, oldest first (the file names are UTC times).
fn read_records(dir: &Path) -> Result<Vec<Record>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            let mut record: Record = serde_json::from_str(&std::fs::read_to_string(f)?)
                .with_context(|| format!("reading {}", f.display()))?;
            record.comparison = compare(&record.peer, &record.ours)?;
            Ok(record)
        })
        .collect()
}

/// The markdown page: how to run, the latest record in full, one history line per record.
fn render(records: &[Record]) -> String {
    let mut md = String::new();
    let Some(latest) = records.last() else {
        return md;
    };
    let _ = write!(
        md,
        "# lbmpy peer comparison (issue 7)\n\n\
         Generated by `cargo xtask peer` (`xtask/src/peer.rs`); raw records in `peer_lbmpy/`.\n\
         Peer: lbmpy 2.0 / pystencils 2.0 D3Q19 SRT, fused pull stream-collide, SoA (`fzyx`),\n\
         ω = 1.8, g++ -Ofast -march=native -fopenmp (`../shared/peers/lbmpy_bench.py`, in `.venv-peer`).\n\
         Ours: `aquafmu bench lbm --json`, BGK, τ = 1/1.8, periodic box. Same machine, one run,\n\
         order: peer checks, peer pass A (2 then 1 threads), ours, peer pass B (2 threads).\n\n\
         The issue's reference is the script's **default kernel** as its usage line runs it\n\
         (variant `plain`: no `--vectorize`/`--nt`, pystencils' plain C with OpenMP; the issue's\n\
         \"40-46 % of the roofline\"): the target ratio ≥ {TARGET_RATIO} is ours ÷ that kernel.\n\
         The script's explicit-SIMD variants (`--vectorize`, `--vectorize --nt`) are faster;\n\
         every variant is listed below, and ours ÷ the fastest one is shown too. A peer figure\n\
         is a variant's better pass (in the peer's favour), the median of {} blocks of {} steps;\n\
         ours the median of 5 blocks of ~0.4 s.\n\
         Roofline = STREAM triad ÷ (38 × bytes per real), triad measured by our bench in the same run.\n\n",
        latest.peer_reps, latest.peer_steps
    );
    let _ = writeln!(
        md,
        "## Latest: {} (commit `{}`{})\n",
        latest.date_utc,
        latest.commit,
        if latest.lbm_dirty {
            ", crates/lbm had uncommitted changes"
        } else {
            ""
        }
    );
    let triad: Vec<String> = latest
        .stream_triad_gbs_by_threads
        .iter()
        .map(|(t, b)| {
            let huge = latest
                .stream_triad_huge_page_share_by_threads
                .iter()
                .find(|(n, _)| n == t)
                .and_then(|(_, share)| *share)
                .map_or_else(String::new, |s| {
                    format!(", arrays {:.0} % on 2 MiB pages", 100.0 * s)
                });
            format!(
                "{b:.1} GB/s ({t} thread{}{huge})",
                if *t == 1 { "" } else { "s" }
            )
        })
        .collect();
    let load: Vec<String> = latest
        .load
        .iter()
        .map(|l| match l.elapsed_s {
            Some(t) => format!("{:.2} {} ({t:.0} s)", l.load_1min, l.at),
            None => format!("{:.2} {}", l.load_1min, l.at),
        })
        .collect();
    let _ = writeln!(
        md,
        "CPU: {}. STREAM triad: {}. Load average (1 min, {} cores): {}.\n",
        latest.cpu,
        triad.join(", "),
        latest.cores,
        load.join(", ")
    );
    let cores = latest.cores as f64;
    let busiest = latest.load.iter().map(|l| l.load_1min).fold(0.0, f64::max);
    let sliced = latest
        .peer
        .iter()
        .filter(|p| p.cpu_per_wall < 0.9 * p.threads as f64)
        .count();
    let runs = latest.peer.len();
    if busiest > cores || 4 * sliced > runs {
        let _ = writeln!(
            md,
            "**Loaded machine**: load average up to {busiest:.1} on {cores} cores, {sliced} of \
             {runs} peer runs time-sliced (cpu/wall < 0.9 × threads). Every figure here is lowered \
             by the neighbours, the triad too (so percentages of the roofline can exceed 100 %); \
             only the ratio is meaningful, and only roughly.\n"
        );
    } else {
        let _ = writeln!(
            md,
            "Quiet machine: load average at most {busiest:.1} on {cores} cores, {sliced} of {runs} \
             peer runs time-sliced (cpu/wall < 0.9 × threads). A kernel can exceed the \
             triad-counted roofline with non-temporal stores (no write-allocate), and a \
             lattice that fits in the last-level cache (`lscpu`; 480 MiB L3 on this machine \
             in session 3, a 128³ lattice does) is not bound by the triad's DRAM bandwidth \
             at all.\n"
        );
    }
    let of_roofline =
        |mlups: f64, c: &Comparison| format!("{:.0} %", 100.0 * mlups / c.roofline_mlups);
    table(
        &mut md,
        &[
            &format!("{}³", latest.cells),
            "threads",
            "ours MLUPS",
            "ours % roofline",
            "lbmpy default MLUPS (pass)",
            "lbmpy default % roofline",
            &format!("**ours ÷ lbmpy default** (target ≥ {TARGET_RATIO})"),
            "lbmpy best MLUPS (variant, pass)",
            "lbmpy best % roofline",
            "ours ÷ lbmpy best",
        ],
        latest.comparison.iter().map(|c| {
            vec![
                c.precision.clone(),
                c.threads.to_string(),
                format!("{:.1}", c.ours_mlups),
                of_roofline(c.ours_mlups, c),
                format!("{:.1} ({})", c.plain_mlups, c.plain_pass),
                of_roofline(c.plain_mlups, c),
                format!(
                    "**{:.2}** {}",
                    c.ratio_to_plain,
                    if c.ratio_to_plain >= TARGET_RATIO {
                        "met"
                    } else {
                        "not met"
                    }
                ),
                format!("{:.1} ({}, {})", c.best_mlups, c.best_variant, c.best_pass),
                of_roofline(c.best_mlups, c),
                format!("{:.2}", c.ratio_to_best),
            ]
        }),
    );
    let _ = writeln!(
        md,
        "\nEvery peer run (MLUPS: median, min-max of the blocks; cpu/wall ≈ threads when not \
         time-sliced):\n"
    );
    table(
        &mut md,
        &[
            "pass",
            "precision",
            "threads",
            "variant",
            "median",
            "min-max",
            "cpu/wall",
        ],
        latest.peer.iter().map(|p| {
            vec![
                p.pass.clone(),
                p.precision.clone(),
                p.threads.to_string(),
                p.variant.clone(),
                format!("{:.1}", p.median_mlups),
                format!("{:.1}-{:.1}", p.min_mlups, p.max_mlups),
                format!("{:.2}", p.cpu_per_wall),
            ]
        }),
    );
    let _ = writeln!(md, "\nOurs at {}³, BGK:\n", latest.cells);
    table(
        &mut md,
        &[
            "precision",
            "threads",
            "MLUPS",
            "bare copy MLUPS",
            "roofline MLUPS",
            "lattice on 2 MiB pages",
        ],
        latest.ours.iter().map(|o| {
            vec![
                o.precision.clone(),
                o.threads.to_string(),
                format!("{:.1}", o.mlups),
                format!("{:.1}", o.bare_copy_mlups),
                format!("{:.1}", o.roofline_mlups),
                o.lattice_huge_page_share
                    .map_or_else(|| "not recorded".into(), |s| format!("{:.0} %", 100.0 * s)),
            ]
        }),
    );
    let _ = writeln!(
        md,
        "\nPeer correctness (`--check`, {CHECK_CELLS}³, 2 threads): relative error of the \
         viscosity from the shear wave's decay over 200 steps. ω = 1 is exact for BGK; at \
         ω = 1.8 the equilibrium-only start adds a ~2.5 % start-up bias (the script's docstring).\n"
    );
    table(
        &mut md,
        &["precision", "variant", "ω", "rel. error of ν"],
        latest.checks.iter().map(|c| {
            vec![
                c.precision.clone(),
                c.variant.clone(),
                c.omega.to_string(),
                format!("{:.2e}", c.nu_rel_err),
            ]
        }),
    );
    let _ = writeln!(md, "\n## History (ours ÷ lbmpy at {}³)\n", latest.cells);
    table(
        &mut md,
        &[
            "date (UTC)",
            "commit",
            "case",
            "ours",
            "lbmpy default",
            "ours ÷ default",
            "lbmpy best (variant)",
            "ours ÷ best",
        ],
        records.iter().flat_map(|r| {
            r.comparison.iter().map(|c| {
                vec![
                    r.date_utc.clone(),
                    format!("`{}`", r.commit),
                    format!("{} {}T", c.precision, c.threads),
                    format!("{:.1}", c.ours_mlups),
                    format!("{:.1}", c.plain_mlups),
                    format!("{:.2}", c.ratio_to_plain),
                    format!("{:.1} ({})", c.best_mlups, c.best_variant),
                    format!("{:.2}", c.ratio_to_best),
                ]
            })
        }),
    );
    md
}

/// Appends a markdown table: the header, its rule, one line per row.
fn table(md: &mut String, header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) {
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", " --- |".repeat(header.len()));
    for row in rows {
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_peer_kernel_and_check_lines() {
        let stdout = "lbmpy D3Q19 SRT n=32^3 float64 threads=2 vec=False kernel       median   \
            121.5 MLUPS (min  121.0 max  124.0) = 36.93 GB/s named @304 B/cell  build 5s  \
            cpu/wall 1.91\n\
            lbmpy D3Q19 SRT n=32^3 float64 threads=2 vec=False check: shear-wave nu measured \
            1.899081e-02 theory 1.851852e-02 rel.err 2.55e-02\n";
        assert_eq!(
            parse_timing(stdout).unwrap(),
            Timing {
                median: 121.5,
                min: 121.0,
                max: 124.0,
                cpu_per_wall: 1.91
            }
        );
        assert_eq!(parse_check(stdout).unwrap(), 2.55e-2);
    }

    #[test]
    fn picks_our_bgk_cases_at_the_comparison_size() {
        let case = |cells, precision, threads, operator, mlups| {
            serde_json::json!({"cells": cells, "precision": precision, "threads": threads,
                "operator": operator, "mlups": mlups, "roofline_mlups": 167.1,
                "bare_copy_mlups": 62.4})
        };
        let bench = serde_json::json!({"stream_triad_gbs": 25.4, "cases": [
            case(64, "f32", 2, "bgk", 40.0),
            case(128, "f32", 2, "bgk", 38.6),
            case(128, "f32", 2, "les", 30.0),
            case(128, "f64", 1, "bgk", 14.2),
        ]});
        let ours = our_cases(&bench, 128).unwrap();
        let figures: Vec<_> = ours
            .iter()
            .map(|o| (o.precision.as_str(), o.threads, o.mlups))
            .collect();
        assert_eq!(figures, [("f32", 2, 38.6), ("f64", 1, 14.2)]);
    }

    #[test]
    fn compares_with_the_peers_best_run() {
        let run = |pass: &str, variant: &str, median_mlups| PeerRun {
            pass: pass.into(),
            precision: "f32".into(),
            threads: 2,
            variant: variant.into(),
            median_mlups,
            min_mlups: median_mlups,
            max_mlups: median_mlups,
            cpu_per_wall: 2.0,
        };
        let peer = [
            run("A", "plain", 50.0),
            run("B", "plain", 40.0),
            run("A", "vectorize", 70.0),
            run("B", "vectorize", 80.0),
        ];
        let ours = [OurCase {
            precision: "f32".into(),
            threads: 2,
            mlups: 120.0,
            roofline_mlups: 160.0,
            bare_copy_mlups: 100.0,
            lattice_huge_page_share: Some(1.0),
        }];
        let c = &compare(&peer, &ours).unwrap()[0];
        assert_eq!(
            (c.best_pass.as_str(), c.best_variant.as_str()),
            ("B", "vectorize")
        );
        assert_eq!(c.ratio_to_best, 1.5);
        assert_eq!((c.plain_pass.as_str(), c.plain_mlups), ("A", 50.0));
        assert_eq!(c.ratio_to_plain, 2.4);
    }
}
