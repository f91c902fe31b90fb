//! The machine's memory ceilings for `bench lbm`, measured in the same run as the kernel.
//!
//! Two streams over 512 MiB `f64` arrays (far beyond any cache), on [`HugePageBuffer`]s like
//! the lattice's, counted the STREAM way (the bytes the kernel names; write-allocate traffic
//! is not counted):
//! - the triad `a = b + s·c` (24 bytes per element) with ordinary stores, so each written
//!   line is also read first: the ceiling of a kernel that writes with ordinary stores to
//!   memory it did not just read;
//! - a copy (16 bytes per element) done by `memcpy`, which glibc performs with non-temporal
//!   stores at this size (above its `__x86_shared_non_temporal_threshold`, a fraction of the
//!   last-level cache): no write-allocate, so this is the single-sweep ceiling of the in-place
//!   (AA-pattern) kernel, which writes every line it has just read.
//!
//! A lattice of `cells` updates moves 38 populations (19 read, 19 written) per cell, so a
//! bandwidth `B` caps a single-sweep kernel at `B / (38 · sizeof(real))` cell updates per second.

use lbm::{huge_page_share, HugePageBuffer};
use rayon::prelude::*;
use std::time::Instant;

/// Elements per array: 512 MiB of `f64`.
const ELEMENTS: usize = 1 << 26;
/// Timed repetitions per stream (median reported).
const REPETITIONS: usize = 10;

/// One stream's bandwidth with one thread count.
pub struct Stream {
    pub threads: usize,
    pub bytes_per_s: f64,
    /// The least huge-page share of the stream's arrays (`None`: not measurable).
    pub huge_page_share: Option<f64>,
}

/// Triad and non-temporal copy with the current rayon pool.
pub struct Ceilings {
    pub triad: Stream,
    pub nt_copy: Stream,
}

/// Measures both streams with the current rayon pool's thread count.
pub fn measure() -> Ceilings {
    let threads = rayon::current_num_threads();
    let chunk = ELEMENTS.div_ceil(threads);
    let mut a = HugePageBuffer::<f64>::zeroed(ELEMENTS);
    let mut b = HugePageBuffer::<f64>::zeroed(ELEMENTS);
    let mut c = HugePageBuffer::<f64>::zeroed(ELEMENTS);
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
    let triad = repeat(24, || {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks(chunk))
            .zip(c.par_chunks(chunk))
            .for_each(|((a, b), c)| {
                for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                    *a = b + scalar * c;
                }
            });
    });
    let nt_copy = repeat(16, || {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks(chunk))
            .for_each(|(a, b)| a.copy_from_slice(b));
    });
    std::hint::black_box(&a);
    let least_share = |arrays: &[&HugePageBuffer<f64>]| {
        arrays
            .iter()
            .map(|array| huge_page_share(array))
            .collect::<Option<Vec<f64>>>()
            .map(|s| s.into_iter().fold(1.0, f64::min))
    };
    Ceilings {
        triad: Stream {
            threads,
            bytes_per_s: triad,
            huge_page_share: least_share(&[&a, &b, &c]),
        },
        nt_copy: Stream {
            threads,
            bytes_per_s: nt_copy,
            huge_page_share: least_share(&[&a, &b]),
        },
    }
}

/// Median bandwidth of `pass` over [`REPETITIONS`] timed passes after one warm-up, counting
/// `bytes_per_element` per array element.
fn repeat(bytes_per_element: usize, mut pass: impl FnMut()) -> f64 {
    pass();
    let mut rates: Vec<f64> = (0..REPETITIONS)
        .map(|_| {
            let t = Instant::now();
            pass();
            (bytes_per_element * ELEMENTS) as f64 / t.elapsed().as_secs_f64()
        })
        .collect();
    super::median(&mut rates)
}

/// One cache of CPU 0 as `sysfs` lists it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Cache {
    pub level: u32,
    /// `Data`, `Instruction` or `Unified`.
    pub kind: String,
    pub bytes: u64,
    /// How many logical CPUs share it.
    pub shared_by_cpus: usize,
    /// For tables: `L1d 48 KiB`, `L3 480 MiB (2 CPUs)`.
    pub label: String,
}

impl Cache {
    fn new(level: u32, kind: String, bytes: u64, shared_by_cpus: usize) -> Self {
        let letter = match kind.as_str() {
            "Data" => "d",
            "Instruction" => "i",
            _ => "",
        };
        let size = if bytes >= 1 << 20 {
            format!("{} MiB", bytes >> 20)
        } else {
            format!("{} KiB", bytes >> 10)
        };
        let shared = if shared_by_cpus > 1 {
            format!(" ({shared_by_cpus} CPUs)")
        } else {
            String::new()
        };
        Self {
            label: format!("L{level}{letter} {size}{shared}"),
            level,
            kind,
            bytes,
            shared_by_cpus,
        }
    }
}

/// The caches of CPU 0, by level (empty where `sysfs` does not list them).
pub fn caches() -> Vec<Cache> {
    let Ok(dir) = std::fs::read_dir("/sys/devices/system/cpu/cpu0/cache") else {
        return Vec::new();
    };
    let mut caches: Vec<Cache> = dir
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            let read = |name: &str| std::fs::read_to_string(path.join(name)).ok();
            Some(Cache::new(
                read("level")?.trim().parse().ok()?,
                read("type")?.trim().to_string(),
                parse_cache_size(&read("size")?)?,
                read("shared_cpu_list").map_or(1, |list| cpu_count(&list)),
            ))
        })
        .collect();
    caches.sort_by(|a, b| (a.level, &a.kind).cmp(&(b.level, &b.kind)));
    caches
}

/// The last-level cache's size in bytes: the largest unified cache of `caches`.
pub fn last_level_cache_bytes(caches: &[Cache]) -> Option<u64> {
    caches
        .iter()
        .filter(|c| c.kind == "Unified")
        .map(|c| c.bytes)
        .max()
}

/// How many CPUs a `sysfs` list such as `0-1,4` names.
fn cpu_count(list: &str) -> usize {
    list.trim()
        .split(',')
        .filter(|part| !part.is_empty())
        .map(|part| match part.split_once('-') {
            Some((a, b)) => match (a.parse::<usize>(), b.parse::<usize>()) {
                (Ok(a), Ok(b)) if b >= a => b - a + 1,
                _ => 1,
            },
            None => 1,
        })
        .sum()
}

/// A `sysfs` cache size such as `32768K` or `1M`, in bytes.
fn parse_cache_size(text: &str) -> Option<u64> {
    let text = text.trim();
    let (digits, scale) = match text.as_bytes().last()? {
        b'K' => (&text[..text.len() - 1], 1 << 10),
        b'M' => (&text[..text.len() - 1], 1 << 20),
        b'G' => (&text[..text.len() - 1], 1 << 30),
        _ => (text, 1),
    };
    digits.parse::<u64>().ok().map(|n| n * scale)
}

#[cfg(test)]
mod tests {
    use super::{cpu_count, parse_cache_size, Cache};

    #[test]
    fn reads_sysfs_cache_sizes() {
        assert_eq!(parse_cache_size("32768K\n"), Some(32 << 20));
        assert_eq!(parse_cache_size("1M"), Some(1 << 20));
        assert_eq!(parse_cache_size("512"), Some(512));
        assert_eq!(parse_cache_size("K"), None);
        assert_eq!(parse_cache_size("big"), None);
    }

    #[test]
    fn counts_sysfs_cpu_lists() {
        assert_eq!(cpu_count("0\n"), 1);
        assert_eq!(cpu_count("0-1"), 2);
        assert_eq!(cpu_count("0-3,8,10-11"), 7);
    }

    #[test]
    fn labels_caches_for_tables() {
        assert_eq!(
            Cache::new(1, "Data".into(), 48 << 10, 1).label,
            "L1d 48 KiB"
        );
        assert_eq!(
            Cache::new(3, "Unified".into(), 480 << 20, 2).label,
            "L3 480 MiB (2 CPUs)"
        );
    }
}
