//! `aquafmu bench lbm`: MLUPS of the D3Q19 kernel against the machine's memory ceilings.
//!
//! In one run, on the same machine:
//! 1. the two memory ceilings of [`super::bandwidth`] for 1 and 2 threads: the STREAM triad
//!    (ordinary stores) and the non-temporal copy; each implies a single-sweep ceiling of
//!    `bytes_per_s / (38 × sizeof(real))` cell updates per second. The in-place kernel writes
//!    only lines it has just read, so it has no write-allocate traffic and the non-temporal
//!    copy is its true ceiling; the triad's is the one of a kernel with ordinary stores;
//! 2. the solver's fused stream-collide step on a periodic box of 64³, 128³, 192³ and 256³
//!    cells, `f32` and `f64`, 1 and 2 threads, BGK and BGK + Smagorinsky LES; a lattice that
//!    fits in the last-level cache is marked cache-resident (its figure is no memory figure);
//! 3. the bare copy: the kernel's own in-place (AA-pattern) access pattern, row slices, block
//!    copies and boundary-link pass, with no arithmetic ([`lbm::Fluid::free_streaming_step`]);
//! 4. the same kernel with temporal blocking ([`lbm::Fluid::advance`], [`lbm::BLOCK_DEPTH`]
//!    steps per pass over the lattice), against the same single-sweep ceiling.
//!
//! Each reports the share of its resident memory the OS put on 2 MiB pages (`AnonHugePages`
//! of `/proc/self/smaps`), since that moves every figure.
//!
//! Every figure is the median of 5 timed blocks of about 0.4 s after a warm-up (the machine
//! is shared; medians resist the neighbours). All 32 cases take a few minutes; `--cells`,
//! `--precision`, `--threads` and `--operator` (each a comma-separated list) time a subset,
//! e.g. `aquafmu bench lbm --cells 128 --precision f32 --threads 2 --operator bgk`; the triad
//! ceilings are then measured only for the selected thread counts.

use std::time::Instant;

use lbm::{huge_page_share, Boundary, Collision, Fluid, FluidConfig, Real, Units};
use serde::Serialize;

use super::bandwidth::{self, Ceilings, Stream};

const SIZES: [usize; 4] = [64, 128, 192, 256];
const THREADS: [usize; 2] = [1, 2];
const BLOCKS: usize = 5;
const BLOCK_SECONDS: f64 = 0.4;

/// Which cases `bench lbm` times: each list selects those values, an empty one all of them.
#[derive(clap::Args, Default)]
pub struct Selection {
    /// `bench lbm`: box edges in cells [default: 64,128,192,256].
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(4..))]
    cells: Vec<u32>,
    /// `bench lbm`: storage precisions [default: f32,f64].
    #[arg(long, value_enum, value_delimiter = ',')]
    precision: Vec<Precision>,
    /// `bench lbm`: rayon thread counts [default: 1,2].
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..))]
    threads: Vec<u32>,
    /// `bench lbm`: collision operators [default: bgk,les].
    #[arg(long, value_enum, value_delimiter = ',')]
    operator: Vec<Operator>,
}

/// The lattice's storage type.
#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
enum Precision {
    F32,
    F64,
}

/// The collision operators timed.
#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
enum Operator {
    /// BGK (single relaxation time).
    Bgk,
    /// BGK + Smagorinsky LES (C_s = 0.16).
    Les,
}

impl Operator {
    fn name(self) -> &'static str {
        match self {
            Self::Bgk => "bgk",
            Self::Les => "les",
        }
    }

    fn collision(self) -> Collision {
        match self {
            Self::Bgk => Collision::BGK,
            Self::Les => Collision::bgk_les(0.16),
        }
    }
}

impl Selection {
    /// No filter given: the full table.
    pub fn is_everything(&self) -> bool {
        self.cells.is_empty()
            && self.precision.is_empty()
            && self.threads.is_empty()
            && self.operator.is_empty()
    }

    /// The selected values of one filter, or every value when it is empty.
    fn or_all<T: Copy, U: Copy>(chosen: &[T], all: &[U], into: impl Fn(T) -> U) -> Vec<U> {
        if chosen.is_empty() {
            all.to_vec()
        } else {
            chosen.iter().map(|&c| into(c)).collect()
        }
    }

    fn cells(&self) -> Vec<usize> {
        Self::or_all(&self.cells, &SIZES, |c| c as usize)
    }

    fn threads(&self) -> Vec<usize> {
        Self::or_all(&self.threads, &THREADS, |t| t as usize)
    }

    fn precisions(&self) -> Vec<Precision> {
        Self::or_all(&self.precision, &[Precision::F32, Precision::F64], |p| p)
    }

    fn operators(&self) -> Vec<Operator> {
        Self::or_all(&self.operator, &[Operator::Bgk, Operator::Les], |o| o)
    }
}

#[derive(Serialize)]
struct Case {
    cells: usize,
    precision: &'static str,
    threads: usize,
    operator: &'static str,
    mlups: f64,
    /// The triad's single-sweep ceiling (ordinary stores).
    roofline_mlups: f64,
    /// The non-temporal copy's single-sweep ceiling: the in-place kernel's true one.
    nt_copy_ceiling_mlups: f64,
    bare_copy_mlups: f64,
    /// The same steps taken [`lbm::BLOCK_DEPTH`] at a time ([`Fluid::advance`]: temporal
    /// blocking where the lattice allows it).
    blocked_mlups: f64,
    fraction_of_roofline: f64,
    fraction_of_nt_copy_ceiling: f64,
    blocked_fraction_of_nt_copy_ceiling: f64,
    fraction_of_copy: f64,
    /// Bytes of the populations (19 per cell).
    lattice_bytes: u64,
    /// The lattice fits in the last-level cache: no memory-bound figure.
    cache_resident: bool,
    /// Share of the lattice's resident memory on 2 MiB pages (`None`: not measurable).
    lattice_huge_page_share: Option<f64>,
}

#[derive(Serialize)]
struct Report {
    stream_triad_gbs: f64,
    stream_triad_gbs_by_threads: Vec<(usize, f64)>,
    /// Share of the triad arrays' resident memory on 2 MiB pages, per thread count.
    stream_triad_huge_page_share_by_threads: Vec<(usize, Option<f64>)>,
    nt_copy_gbs: f64,
    nt_copy_gbs_by_threads: Vec<(usize, f64)>,
    nt_copy_huge_page_share_by_threads: Vec<(usize, Option<f64>)>,
    /// The largest unified cache of CPU 0 (`None`: sysfs does not say).
    last_level_cache_bytes: Option<u64>,
    /// Every cache of CPU 0 (sysfs).
    caches: Vec<bandwidth::Cache>,
    cases: Vec<Case>,
    /// 1-minute load average at the end (the machine is shared: compare ratios, not figures).
    load_average: Option<f64>,
}

/// Runs the benchmark on the selected cases.
pub fn run(json: bool, selection: &Selection) -> anyhow::Result<()> {
    let threads_list = selection.threads();
    let operators = selection.operators();
    let mut ceilings = Vec::new();
    for &threads in &threads_list {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        ceilings.push(pool.install(bandwidth::measure));
    }
    let caches = bandwidth::caches();
    let machine = Machine {
        ceilings,
        last_level_cache_bytes: bandwidth::last_level_cache_bytes(&caches),
    };
    let mut cases = Vec::new();
    for cells in selection.cells() {
        for precision in selection.precisions() {
            let measure = match precision {
                Precision::F32 => measure::<f32>,
                Precision::F64 => measure::<f64>,
            };
            measure(cells, &threads_list, &operators, &machine, &mut cases)?;
        }
    }
    // the headline figures: 2 threads (both cores) unless the selection left them out
    let headline_threads = if threads_list.contains(&2) {
        2
    } else {
        threads_list.iter().copied().max().unwrap_or(1)
    };
    let by_threads = |stream: fn(&Ceilings) -> &Stream| {
        let streams = machine.ceilings.iter().map(stream);
        let rates = streams.clone().map(|s| (s.threads, s.bytes_per_s / 1e9));
        let shares = streams.map(|s| (s.threads, s.huge_page_share));
        (rates.collect::<Vec<_>>(), shares.collect::<Vec<_>>())
    };
    let (triad_gbs, triad_shares) = by_threads(|c| &c.triad);
    let (nt_copy_gbs, nt_copy_shares) = by_threads(|c| &c.nt_copy);
    let report = Report {
        stream_triad_gbs: machine.triad(headline_threads) / 1e9,
        stream_triad_gbs_by_threads: triad_gbs,
        stream_triad_huge_page_share_by_threads: triad_shares,
        nt_copy_gbs: machine.nt_copy(headline_threads) / 1e9,
        nt_copy_gbs_by_threads: nt_copy_gbs,
        nt_copy_huge_page_share_by_threads: nt_copy_shares,
        last_level_cache_bytes: machine.last_level_cache_bytes,
        caches,
        cases,
        load_average: super::load_average(),
    };
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&report, &machine);
    }
    Ok(())
}

/// What the machine measured before the cases: its ceilings and cache.
struct Machine {
    ceilings: Vec<Ceilings>,
    last_level_cache_bytes: Option<u64>,
}

impl Machine {
    fn stream(&self, threads: usize, stream: fn(&Ceilings) -> &Stream) -> f64 {
        self.ceilings
            .iter()
            .map(stream)
            .find(|s| s.threads == threads)
            .map_or(f64::NAN, |s| s.bytes_per_s)
    }

    fn triad(&self, threads: usize) -> f64 {
        self.stream(threads, |c| &c.triad)
    }

    fn nt_copy(&self, threads: usize) -> f64 {
        self.stream(threads, |c| &c.nt_copy)
    }
}

fn print_table(report: &Report, machine: &Machine) {
    if let Some(load) = report.load_average {
        println!("load average {load:.2}");
    }
    match machine.last_level_cache_bytes {
        Some(bytes) => println!("last-level cache {} MiB", bytes >> 20),
        None => println!("last-level cache: unknown"),
    }
    let caches: Vec<String> = report.caches.iter().map(|c| c.label.clone()).collect();
    println!("caches (CPU 0): {}", caches.join(", "));
    for c in &machine.ceilings {
        for (name, s) in [
            ("STREAM triad", &c.triad),
            ("non-temporal copy", &c.nt_copy),
        ] {
            println!(
                "{name}, {} thread(s): {:.2} GB/s (median), arrays on 2 MiB pages: {}",
                s.threads,
                s.bytes_per_s / 1e9,
                percent(s.huge_page_share)
            );
        }
    }
    println!(
        "{:>6} {:>4} {:>3} {:>8} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7} {:>7} {:>9} {:>7} {:>6}",
        "cells",
        "prec",
        "thr",
        "operator",
        "MLUPS",
        "triad",
        "NT copy",
        "bare copy",
        "%triad",
        "%NT",
        "%copy",
        "blocked",
        "%NT",
        "2MiB"
    );
    for c in &report.cases {
        println!(
            "{:>6} {:>4} {:>3} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>6.1}% {:>6.1}% {:>6.1}% {:>9.1} {:>6.1}% {:>6}",
            format!("{}³{}", c.cells, if c.cache_resident { "*" } else { "" }),
            c.precision,
            c.threads,
            c.operator,
            c.mlups,
            c.roofline_mlups,
            c.nt_copy_ceiling_mlups,
            c.bare_copy_mlups,
            100.0 * c.fraction_of_roofline,
            100.0 * c.fraction_of_nt_copy_ceiling,
            100.0 * c.fraction_of_copy,
            c.blocked_mlups,
            100.0 * c.blocked_fraction_of_nt_copy_ceiling,
            percent(c.lattice_huge_page_share)
        );
    }
    println!(
        "triad, NT copy: the single-sweep ceilings (MLUPS) the two streams imply; \
         blocked: {} steps per pass over the lattice (temporal blocking); \
         *: the lattice fits in the last-level cache (not a memory-bound figure); \
         2MiB: share of the lattice's resident memory on 2 MiB pages",
        lbm::BLOCK_DEPTH
    );
}

/// `share` as a whole percentage, `n/a` when unknown.
fn percent(share: Option<f64>) -> String {
    share.map_or_else(|| "n/a".into(), |s| format!("{:.0}%", 100.0 * s))
}

/// A periodic box with a shear wave, τ = 1/1.8 (the peer benchmark's ω = 1.8).
fn periodic_box<R: Real>(cells: usize, collision: Collision) -> anyhow::Result<Fluid<R>> {
    let (u_lat, tau) = (0.05, 1.0 / 1.8);
    let units = Units::lattice(tau, u_lat)?;
    let mut fluid = Fluid::<R>::new(FluidConfig {
        size: [cells; 3],
        units,
        collision,
        faces: [Boundary::Periodic; 6],
        body_force: [0.0; 3],
        mach_limit: 0.5,
    })?;
    let k = 2.0 * std::f64::consts::PI / cells as f64;
    fluid.initialise(|[_, y, _]| [(k * (y as f64 + 0.5)).sin(), 0.0, 0.0]);
    Ok(fluid)
}

/// Median MLUPS of `step`, which takes `steps_per_call` steps, over [`BLOCKS`] blocks of about
/// [`BLOCK_SECONDS`].
fn time_steps(
    cells: usize,
    steps_per_call: usize,
    mut step: impl FnMut() -> anyhow::Result<()>,
) -> anyhow::Result<f64> {
    step()?;
    let t = Instant::now();
    step()?;
    let one = t.elapsed().as_secs_f64();
    let steps = ((BLOCK_SECONDS / one).ceil() as usize).max(2);
    let mut rates = Vec::new();
    for _ in 0..BLOCKS {
        let t = Instant::now();
        for _ in 0..steps {
            step()?;
        }
        rates
            .push((cells.pow(3) * steps * steps_per_call) as f64 / t.elapsed().as_secs_f64() / 1e6);
    }
    Ok(super::median(&mut rates))
}

/// Times the bare copy and the selected operators of one box size and precision.
fn measure<R: Real>(
    cells: usize,
    threads_list: &[usize],
    operators: &[Operator],
    machine: &Machine,
    out: &mut Vec<Case>,
) -> anyhow::Result<()> {
    let mut copy = Vec::new();
    {
        let mut fluid = periodic_box::<R>(cells, Collision::BGK)?;
        for &threads in threads_list {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            let rate = pool.install(|| {
                time_steps(cells, 1, || {
                    fluid.free_streaming_step();
                    Ok(())
                })
            })?;
            copy.push(rate);
        }
    }
    for &operator in operators {
        let mut fluid = periodic_box::<R>(cells, operator.collision())?;
        for (t, threads) in threads_list.iter().enumerate() {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(*threads)
                .build()?;
            let mlups = pool.install(|| time_steps(cells, 1, || Ok(fluid.step()?)))?;
            let depth = lbm::BLOCK_DEPTH;
            let blocked_mlups =
                pool.install(|| time_steps(cells, depth, || Ok(fluid.advance(depth as u64)?)))?;
            let lattice_huge_page_share = huge_page_share(fluid.populations());
            let bytes_per_update = 38.0 * core::mem::size_of::<R>() as f64;
            let roofline = machine.triad(*threads) / bytes_per_update / 1e6;
            let nt_copy_ceiling = machine.nt_copy(*threads) / bytes_per_update / 1e6;
            let lattice_bytes = (19 * cells.pow(3) * core::mem::size_of::<R>()) as u64;
            out.push(Case {
                cells,
                precision: R::NAME,
                threads: *threads,
                operator: operator.name(),
                mlups,
                roofline_mlups: roofline,
                nt_copy_ceiling_mlups: nt_copy_ceiling,
                bare_copy_mlups: copy[t],
                blocked_mlups,
                fraction_of_roofline: mlups / roofline,
                fraction_of_nt_copy_ceiling: mlups / nt_copy_ceiling,
                blocked_fraction_of_nt_copy_ceiling: blocked_mlups / nt_copy_ceiling,
                fraction_of_copy: mlups / copy[t],
                lattice_bytes,
                cache_resident: machine
                    .last_level_cache_bytes
                    .is_some_and(|llc| lattice_bytes <= llc),
                lattice_huge_page_share,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        selection: Selection,
    }

    fn parse(args: &[&str]) -> Result<Selection, clap::Error> {
        Cli::try_parse_from(std::iter::once("bench").chain(args.iter().copied()))
            .map(|cli| cli.selection)
    }

    #[test]
    fn no_filter_is_the_full_table() {
        let all = parse(&[]).unwrap();
        assert!(all.is_everything());
        assert_eq!(all.cells(), [64, 128, 192, 256]);
        assert_eq!(all.threads(), [1, 2]);
        assert_eq!(all.precisions(), [Precision::F32, Precision::F64]);
        assert_eq!(all.operators(), [Operator::Bgk, Operator::Les]);
    }

    #[test]
    fn filters_select_one_case_or_lists() {
        let one = parse(&[
            "--cells",
            "128",
            "--precision",
            "f32",
            "--threads",
            "2",
            "--operator",
            "bgk",
        ])
        .unwrap();
        assert!(!one.is_everything());
        assert_eq!(one.cells(), [128]);
        assert_eq!(one.threads(), [2]);
        assert_eq!(one.precisions(), [Precision::F32]);
        assert_eq!(one.operators(), [Operator::Bgk]);
        let lists = parse(&["--cells", "64,96", "--operator", "les"]).unwrap();
        assert_eq!(lists.cells(), [64, 96]);
        assert_eq!(lists.threads(), [1, 2]);
        assert_eq!(lists.operators(), [Operator::Les]);
        assert!(parse(&["--threads", "0"]).is_err());
        assert!(parse(&["--precision", "f16"]).is_err());
    }
}
