//! `aquafmu bench lbm`: MLUPS of the D3Q19 kernel against the memory-bandwidth roofline.
//!
//! In one run, on the same machine:
//! 1. a STREAM-style triad `a = b + s·c` over three 512 MiB `f64` arrays, 1 and 2 threads,
//!    counted the STREAM way (24 bytes per element, write-allocate not counted); the arrays
//!    are [`HugePageBuffer`]s like the lattice's, so the roofline counts the bandwidth the
//!    lattice can get (with 4 KiB pages the triad is about a sixth lower here);
//! 2. the roofline `triad_bytes_per_s / (38 × sizeof(real))` (19 populations read and
//!    written per cell update, write-allocate not counted), for the same thread count;
//! 3. the solver's fused stream-collide step on a periodic box of 64³, 128³ and 192³ cells,
//!    `f32` and `f64`, 1 and 2 threads, BGK and BGK + Smagorinsky LES;
//! 4. the bare copy: the kernel's own in-place (AA-pattern) access pattern, row slices, block
//!    copies and boundary-link pass, with no arithmetic ([`lbm::Fluid::free_streaming_step`]).
//!
//! Both report the share of their resident memory the OS put on 2 MiB pages (`AnonHugePages`
//! of `/proc/self/smaps`), since that moves every figure.
//!
//! Every figure is the median of 5 timed blocks of about 0.4 s after a warm-up (the machine
//! is shared; medians resist the neighbours). All 24 cases take about 90 s; `--cells`,
//! `--precision`, `--threads` and `--operator` (each a comma-separated list) time a subset,
//! e.g. `aquafmu bench lbm --cells 128 --precision f32 --threads 2 --operator bgk`; the triad
//! is then measured only for the selected thread counts.

use std::time::Instant;

use lbm::{huge_page_share, Boundary, Collision, Fluid, FluidConfig, HugePageBuffer, Real, Units};
use rayon::prelude::*;
use serde::Serialize;

const SIZES: [usize; 3] = [64, 128, 192];
const THREADS: [usize; 2] = [1, 2];
const BLOCKS: usize = 5;
const BLOCK_SECONDS: f64 = 0.4;

/// Which cases `bench lbm` times: each list selects those values, an empty one all of them.
#[derive(clap::Args, Default)]
pub struct Selection {
    /// `bench lbm`: box edges in cells [default: 64,128,192].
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
    roofline_mlups: f64,
    bare_copy_mlups: f64,
    fraction_of_roofline: f64,
    fraction_of_copy: f64,
    /// Share of the lattice's resident memory on 2 MiB pages (`None`: not measurable).
    lattice_huge_page_share: Option<f64>,
}

/// One triad measurement.
struct Triad {
    threads: usize,
    bytes_per_s: f64,
    huge_page_share: Option<f64>,
}

#[derive(Serialize)]
struct Report {
    stream_triad_gbs: f64,
    stream_triad_gbs_by_threads: Vec<(usize, f64)>,
    /// Share of the triad arrays' resident memory on 2 MiB pages, per thread count.
    stream_triad_huge_page_share_by_threads: Vec<(usize, Option<f64>)>,
    cases: Vec<Case>,
    /// 1-minute load average at the end (the machine is shared: compare ratios, not figures).
    load_average: Option<f64>,
}

/// Runs the benchmark on the selected cases.
pub fn run(json: bool, selection: &Selection) -> anyhow::Result<()> {
    let threads_list = selection.threads();
    let operators = selection.operators();
    let mut triad = Vec::new();
    for &threads in &threads_list {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        triad.push(pool.install(triad_bytes_per_second));
    }
    let triad_of = |t: usize| {
        triad
            .iter()
            .find(|r| r.threads == t)
            .map_or(f64::NAN, |r| r.bytes_per_s)
    };
    let mut cases = Vec::new();
    for cells in selection.cells() {
        for precision in selection.precisions() {
            let measure = match precision {
                Precision::F32 => measure::<f32>,
                Precision::F64 => measure::<f64>,
            };
            measure(cells, &threads_list, &operators, &triad_of, &mut cases)?;
        }
    }
    // the headline triad: 2 threads (both cores) unless the selection left them out
    let headline_threads = if threads_list.contains(&2) {
        2
    } else {
        threads_list.iter().copied().max().unwrap_or(1)
    };
    let report = Report {
        stream_triad_gbs: triad_of(headline_threads) / 1e9,
        stream_triad_gbs_by_threads: triad
            .iter()
            .map(|r| (r.threads, r.bytes_per_s / 1e9))
            .collect(),
        stream_triad_huge_page_share_by_threads: triad
            .iter()
            .map(|r| (r.threads, r.huge_page_share))
            .collect(),
        cases,
        load_average: super::load_average(),
    };
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        if let Some(load) = report.load_average {
            println!("load average {load:.2}");
        }
        for r in &triad {
            println!(
                "STREAM triad, {} thread(s): {:.2} GB/s (median), arrays on 2 MiB pages: {}",
                r.threads,
                r.bytes_per_s / 1e9,
                percent(r.huge_page_share)
            );
        }
        println!(
            "{:>5} {:>4} {:>3} {:>8} {:>9} {:>9} {:>9} {:>7} {:>7} {:>6}",
            "cells",
            "prec",
            "thr",
            "operator",
            "MLUPS",
            "roofline",
            "bare copy",
            "%roof",
            "%copy",
            "2MiB"
        );
        for c in &report.cases {
            println!(
                "{:>5} {:>4} {:>3} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>6.1}% {:>6.1}% {:>6}",
                format!("{}³", c.cells),
                c.precision,
                c.threads,
                c.operator,
                c.mlups,
                c.roofline_mlups,
                c.bare_copy_mlups,
                100.0 * c.fraction_of_roofline,
                100.0 * c.fraction_of_copy,
                percent(c.lattice_huge_page_share)
            );
        }
        println!("2MiB: share of the lattice's resident memory on 2 MiB pages");
    }
    Ok(())
}

/// `share` as a whole percentage, `n/a` when unknown.
fn percent(share: Option<f64>) -> String {
    share.map_or_else(|| "n/a".into(), |s| format!("{:.0}%", 100.0 * s))
}

/// STREAM triad bandwidth in bytes/s with the current rayon pool (median of 10 repetitions),
/// on huge-page buffers like the lattice's.
fn triad_bytes_per_second() -> Triad {
    const N: usize = 1 << 26; // 512 MiB per array, far beyond any cache
    let threads = rayon::current_num_threads();
    let chunk = N.div_ceil(threads);
    let mut a = HugePageBuffer::<f64>::zeroed(N);
    let mut b = HugePageBuffer::<f64>::zeroed(N);
    let mut c = HugePageBuffer::<f64>::zeroed(N);
    // first touch by the thread that will use the pages
    a.par_chunks_mut(chunk)
        .zip(b.par_chunks_mut(chunk))
        .zip(c.par_chunks_mut(chunk))
        .for_each(|((a, b), c)| {
            a.fill(0.0);
            b.fill(1.0);
            c.fill(2.0);
        });
    let scalar = 3.0;
    let mut rates = Vec::new();
    for _ in 0..10 {
        let t = Instant::now();
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks(chunk))
            .zip(c.par_chunks(chunk))
            .for_each(|((a, b), c)| {
                for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                    *a = b + scalar * c;
                }
            });
        rates.push((3 * 8 * N) as f64 / t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&a);
    let shares = [&a, &b, &c].map(|array| huge_page_share(array));
    Triad {
        threads,
        bytes_per_s: median(&mut rates),
        // the least of the three (each is whole mappings; neighbours may be merged in)
        huge_page_share: shares
            .into_iter()
            .collect::<Option<Vec<f64>>>()
            .map(|s| s.into_iter().fold(1.0, f64::min)),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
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

/// Median MLUPS of `step` over [`BLOCKS`] blocks of about [`BLOCK_SECONDS`].
fn time_steps(cells: usize, mut step: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<f64> {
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
        rates.push((cells.pow(3) * steps) as f64 / t.elapsed().as_secs_f64() / 1e6);
    }
    Ok(median(&mut rates))
}

/// Times the bare copy and the selected operators of one box size and precision.
fn measure<R: Real>(
    cells: usize,
    threads_list: &[usize],
    operators: &[Operator],
    triad: &dyn Fn(usize) -> f64,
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
                time_steps(cells, || {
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
            let mlups = pool.install(|| time_steps(cells, || Ok(fluid.step()?)))?;
            let lattice_huge_page_share = huge_page_share(fluid.populations());
            let roofline = triad(*threads) / (38.0 * core::mem::size_of::<R>() as f64) / 1e6;
            out.push(Case {
                cells,
                precision: R::NAME,
                threads: *threads,
                operator: operator.name(),
                mlups,
                roofline_mlups: roofline,
                bare_copy_mlups: copy[t],
                fraction_of_roofline: mlups / roofline,
                fraction_of_copy: mlups / copy[t],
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
        assert_eq!(all.cells(), [64, 128, 192]);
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
