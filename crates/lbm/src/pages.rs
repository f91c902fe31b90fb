//! Large arrays on 2 MiB transparent huge pages.
//!
//! A 128³ D3Q19 lattice spans hundreds of MiB; on 4 KiB pages the kernel's 19 streams
//! miss the TLB every few cache lines and the page walks eat memory bandwidth. On this
//! machine (THP in `madvise` mode) 2 MiB pages raised the 2-thread STREAM triad from 25 to
//! 30 GB/s and the f32 kernel by half. [`HugePageBuffer`] gets them without `unsafe`: an
//! anonymous mapping (zero-filled by the kernel) advised `MADV_HUGEPAGE` before its first
//! touch, over-allocated by 2 MiB and viewed from the first 2 MiB boundary on, so that every
//! huge-page frame lies wholly inside the mapping.

use core::fmt;
use core::ops::{Deref, DerefMut, Range};

use bytemuck::Pod;
use memmap2::{MmapMut, MmapOptions};

/// The size (and alignment) of an x86-64 / aarch64 transparent huge page.
pub const HUGE_PAGE_BYTES: usize = 2 << 20;

/// A zero-initialised, fixed-length array of `T` on 2 MiB pages where the OS grants them.
///
/// Buffers of at least [`HUGE_PAGE_BYTES`] live on their own 2 MiB-aligned anonymous
/// mapping advised `MADV_HUGEPAGE`; smaller ones are a plain `Vec` (a huge page would be
/// mostly empty). Where the advice is refused (THP off, another OS), the mapping simply keeps
/// ordinary pages: the buffer works the same, only slower; [`huge_page_share`] tells.
/// Derefs to `[T]`. `Debug` shows the length and the backing, not the contents.
pub struct HugePageBuffer<T: Pod> {
    storage: Storage<T>,
    len: usize,
}

enum Storage<T> {
    Heap(Vec<T>),
    /// The mapping and the byte offset of its first 2 MiB boundary.
    Mapped {
        map: MmapMut,
        offset: usize,
    },
}

impl<T: Pod> HugePageBuffer<T> {
    /// `len` zeros (all-zero bytes, which [`Pod`] makes a valid `T`).
    ///
    /// # Panics
    /// When `len · size_of::<T>()` overflows, like `Vec` ("capacity overflow"). Out of
    /// address space, it falls back to a `Vec`, which aborts on out-of-memory as usual.
    pub fn zeroed(len: usize) -> Self {
        let bytes = len
            .checked_mul(core::mem::size_of::<T>())
            .expect("capacity overflow");
        let storage = if bytes < HUGE_PAGE_BYTES {
            Storage::Heap(vec![T::zeroed(); len])
        } else {
            map_aligned(bytes).map_or_else(
                || Storage::Heap(vec![T::zeroed(); len]),
                |(map, offset)| Storage::Mapped { map, offset },
            )
        };
        Self { storage, len }
    }

    /// A copy of `values` in a new buffer.
    pub fn from_slice(values: &[T]) -> Self {
        let mut buffer = Self::zeroed(values.len());
        buffer.copy_from_slice(values);
        buffer
    }

    /// Whether the buffer is on its own 2 MiB-aligned mapping advised for huge pages (as
    /// opposed to the heap); whether the OS granted them is [`huge_page_share`]'s answer.
    pub fn is_mapped(&self) -> bool {
        matches!(self.storage, Storage::Mapped { .. })
    }
}

/// An anonymous mapping of at least `bytes` from a 2 MiB boundary on, advised
/// `MADV_HUGEPAGE`, and that boundary's offset; `None` if the OS refuses the mapping.
fn map_aligned(bytes: usize) -> Option<(MmapMut, usize)> {
    // whole huge pages after the boundary, so that the tail is a huge page too
    let mapped = bytes.div_ceil(HUGE_PAGE_BYTES).checked_add(1)? * HUGE_PAGE_BYTES;
    let map = MmapOptions::new().len(mapped).map_anon().ok()?;
    // advice before the first touch: the page faults then allocate 2 MiB frames; a refusal
    // (kernel without THP) leaves ordinary pages, which work the same
    #[cfg(target_os = "linux")]
    let _ = map.advise(memmap2::Advice::HugePage);
    let misalignment = map.as_ptr() as usize % HUGE_PAGE_BYTES;
    let offset = (HUGE_PAGE_BYTES - misalignment) % HUGE_PAGE_BYTES;
    Some((map, offset))
}

impl<T: Pod> Deref for HugePageBuffer<T> {
    type Target = [T];

    #[inline]
    fn deref(&self) -> &[T] {
        match &self.storage {
            Storage::Heap(values) => values,
            Storage::Mapped { map, offset } => {
                let bytes = self.len * core::mem::size_of::<T>();
                bytemuck::cast_slice(&map[*offset..*offset + bytes])
            }
        }
    }
}

impl<T: Pod> DerefMut for HugePageBuffer<T> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.storage {
            Storage::Heap(values) => values,
            Storage::Mapped { map, offset } => {
                let bytes = self.len * core::mem::size_of::<T>();
                bytemuck::cast_slice_mut(&mut map[*offset..*offset + bytes])
            }
        }
    }
}

impl<T: Pod> Clone for HugePageBuffer<T> {
    fn clone(&self) -> Self {
        Self::from_slice(self)
    }
}

impl<T: Pod> fmt::Debug for HugePageBuffer<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("HugePageBuffer")
            .field("len", &self.len)
            .field("mapped", &self.is_mapped())
            .finish()
    }
}

/// A fixed-length array that moves by whole elements over a larger [`HugePageBuffer`]
/// without copying: the travelling lattice window's shift (`Fluid::shift`) moves every
/// population by the same offset, which here moves only where the array starts. Derefs to
/// the array.
pub(crate) struct SlidingBuffer<T: Pod> {
    buffer: HugePageBuffer<T>,
    /// Where the array starts in `buffer`, in `0 ..= 2 · slack`.
    start: usize,
    len: usize,
    slack: usize,
}

impl<T: Pod> SlidingBuffer<T> {
    /// `len` zeros that can slide by up to `slack` elements either way before a copy.
    pub(crate) fn zeroed(len: usize, slack: usize) -> Self {
        let total = slack
            .checked_mul(2)
            .and_then(|s| s.checked_add(len))
            .expect("capacity overflow");
        Self {
            buffer: HugePageBuffer::zeroed(total),
            start: slack,
            len,
            slack,
        }
    }

    /// Moves the contents by `by` elements towards the start: element `i` takes the value
    /// element `i + by` had, for every `i` where both lie in the array; the `|by|` elements
    /// at the far end take unspecified values. Usually that moves only the start; when the
    /// start would leave the slack, the array is first copied back to the middle (once per
    /// `slack` elements of travel), and a move beyond the slack is a copy.
    pub(crate) fn slide(&mut self, by: isize) {
        let distance = by.unsigned_abs();
        if distance > self.slack {
            let n = distance.min(self.len);
            if by > 0 {
                self.copy_within(n.., 0);
            } else {
                let kept = self.len - n;
                self.copy_within(..kept, n);
            }
            return;
        }
        let target = self.start as isize + by;
        if target < 0 || target as usize > 2 * self.slack {
            let (start, len) = (self.start, self.len);
            self.buffer.copy_within(start..start + len, self.slack);
            self.start = self.slack;
        }
        self.start = self.start.wrapping_add_signed(by);
    }
}

impl<T: Pod> Deref for SlidingBuffer<T> {
    type Target = [T];

    #[inline]
    fn deref(&self) -> &[T] {
        &self.buffer[self.start..self.start + self.len]
    }
}

impl<T: Pod> DerefMut for SlidingBuffer<T> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.buffer[self.start..self.start + self.len]
    }
}

impl<T: Pod> Clone for SlidingBuffer<T> {
    fn clone(&self) -> Self {
        Self {
            buffer: self.buffer.clone(),
            ..*self
        }
    }
}

/// The share of `data`'s resident memory on transparent huge pages: `AnonHugePages / Rss`
/// summed over the mappings of `/proc/self/smaps` that overlap `data` (whole mappings, so
/// a neighbour merged into the same mapping counts too). `None` without smaps (not Linux) or
/// when nothing of `data` is resident yet.
pub fn huge_page_share<T>(data: &[T]) -> Option<f64> {
    let start = data.as_ptr() as usize;
    let range = start..start + core::mem::size_of_val(data);
    let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
    let (huge_kib, rss_kib) = overlapping_huge_and_rss_kib(&smaps, &range);
    (rss_kib > 0).then(|| huge_kib as f64 / rss_kib as f64)
}

/// `(AnonHugePages, Rss)` in KiB summed over the mappings in `smaps` that overlap `range`.
fn overlapping_huge_and_rss_kib(smaps: &str, range: &Range<usize>) -> (u64, u64) {
    let (mut huge, mut rss) = (0, 0);
    let mut inside = false;
    for line in smaps.lines() {
        let mut fields = line.split_whitespace();
        let Some(first) = fields.next() else {
            continue;
        };
        if let Some((from, to)) = first.split_once('-').and_then(|(a, b)| {
            Some((
                usize::from_str_radix(a, 16).ok()?,
                usize::from_str_radix(b, 16).ok()?,
            ))
        }) {
            // a mapping's header line: `start-end perms offset dev inode [path]`
            inside = from < range.end && range.start < to;
            continue;
        }
        let mut kib = || {
            fields
                .next()
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0)
        };
        match first {
            "AnonHugePages:" if inside => huge += kib(),
            "Rss:" if inside => rss += kib(),
            _ => {}
        }
    }
    (huge, rss)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LARGE: usize = 3 * HUGE_PAGE_BYTES / 8 + 5; // 6 MiB of f64 and a bit

    #[test]
    fn large_buffers_are_zeroed_aligned_and_on_huge_pages() {
        let mut buffer = HugePageBuffer::<f64>::zeroed(LARGE);
        assert_eq!(buffer.len(), LARGE);
        assert!(buffer.is_mapped());
        assert_eq!(buffer.as_ptr() as usize % HUGE_PAGE_BYTES, 0);
        assert!(buffer.iter().all(|&v| v == 0.0));
        for (i, v) in buffer.iter_mut().enumerate() {
            *v = i as f64;
        }
        assert_eq!(buffer[LARGE - 1], (LARGE - 1) as f64);
        // unless THP is off for the system (`never`) or for this process (prctl), the advised,
        // touched mapping must be on huge pages (at least its 3 whole 2 MiB frames of 6 MiB)
        let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled");
        let process = std::fs::read_to_string("/proc/self/status");
        let process_allows = process.is_ok_and(|status| !status.contains("THP_enabled:\t0"));
        if process_allows && thp.is_ok_and(|mode| !mode.contains("[never]")) {
            let share = huge_page_share(&buffer).expect("resident");
            assert!(share > 0.9, "huge-page share {share}");
        }
    }

    #[test]
    fn small_buffers_are_zeroed_vectors() {
        let buffer = HugePageBuffer::<f32>::zeroed(1000);
        assert!(!buffer.is_mapped());
        assert_eq!(buffer.len(), 1000);
        assert!(buffer.iter().all(|&v| v == 0.0));
        assert!(HugePageBuffer::<u8>::zeroed(0).is_empty());
        assert_eq!(
            format!("{buffer:?}"),
            "HugePageBuffer { len: 1000, mapped: false }"
        );
    }

    #[test]
    fn clones_are_equal_and_independent() {
        for len in [LARGE, 17] {
            let mut original = HugePageBuffer::<f32>::zeroed(len);
            for (i, v) in original.iter_mut().enumerate() {
                *v = (i % 1009) as f32 * 0.5;
            }
            let mut copy = original.clone();
            assert_eq!(copy.is_mapped(), original.is_mapped());
            assert_eq!(&copy[..], &original[..]);
            copy[len - 1] = -1.0;
            assert_eq!(original[len - 1], ((len - 1) % 1009) as f32 * 0.5);
        }
    }

    #[test]
    fn a_sliding_buffer_moves_its_contents_like_a_copy() {
        // slides within the slack, past it (a copy back to the middle first) and beyond it
        let moves = [3, -5, 7, 7, -2, -9, -9, -9, 15, -40, 6, 0];
        let (len, slack) = (30, 8);
        let mut sliding = SlidingBuffer::<u32>::zeroed(len, slack);
        for (i, v) in sliding.iter_mut().enumerate() {
            *v = i as u32 + 1;
        }
        let mut reference: Vec<u32> = sliding.to_vec();
        for (k, by) in moves.into_iter().enumerate() {
            let before = reference.clone();
            sliding.slide(by);
            assert_eq!(sliding.len(), len);
            for i in 0..len as isize {
                if (0..len as isize).contains(&(i + by)) {
                    reference[i as usize] = before[(i + by) as usize];
                    assert_eq!(
                        sliding[i as usize], reference[i as usize],
                        "move {k} by {by}"
                    );
                } else {
                    // the far end is unspecified: give both the same fresh values
                    let fresh = 1000 * (k as u32 + 1) + i as u32;
                    reference[i as usize] = fresh;
                    sliding[i as usize] = fresh;
                }
            }
        }
        assert_eq!(&sliding.clone()[..], &reference[..]);
    }

    #[test]
    fn sums_the_mappings_that_overlap() {
        let smaps = "\
            7f0000000000-7f0000400000 rw-p 00000000 00:00 0\n\
            Rss:                4096 kB\n\
            AnonHugePages:      2048 kB\n\
            7f0000400000-7f0000600000 rw-p 00000000 00:00 0 [heap]\n\
            Rss:                  12 kB\n\
            AnonHugePages:         0 kB\n\
            7f0000600000-7f0000800000 rw-p 00000000 00:00 0\n\
            Rss:                2048 kB\n\
            AnonHugePages:      2048 kB\n";
        let inside = 0x7f00_0010_0000..0x7f00_0050_0000;
        assert_eq!(overlapping_huge_and_rss_kib(smaps, &inside), (2048, 4108));
        let last = 0x7f00_0060_0000..0x7f00_0060_1000;
        assert_eq!(overlapping_huge_and_rss_kib(smaps, &last), (2048, 2048));
    }
}
