//! The padded geometry of the population array (layout of the [`super`] docs).

use crate::lattice::{opposite, C, Q};

/// The padded geometry.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    pub(super) size: [usize; 3],
    /// Padded row length `nx + 2`.
    pub(super) px: usize,
    /// Elements from one slot-plane to the next: its `px · (ny + 2)` values and unused padding
    /// (see [`STRIDE_RESIDUE_BYTES`]).
    stride: usize,
}

impl Grid {
    /// The layout of a lattice of `size` cells of `element_bytes` (4 or 8) each, or `None`
    /// if a slot-plane's length overflows.
    pub(super) fn new(size: [usize; 3], element_bytes: usize) -> Option<Self> {
        let (px, py) = (size[0].checked_add(2)?, size[1].checked_add(2)?);
        Some(Self {
            size,
            px,
            stride: slot_plane_stride(px.checked_mul(py)?, element_bytes)?,
        })
    }

    /// Elements from one slot-plane to the next (its `px · py` values, then unused padding).
    pub(super) fn slot_plane(&self) -> usize {
        self.stride
    }

    /// Elements of the whole array, or `None` if it overflows.
    pub(super) fn len(&self) -> Option<usize> {
        self.stride
            .checked_mul(self.size[2].checked_add(2)?.checked_mul(Q)?)
    }

    /// Per direction `q`, where a cell finds its incoming population `q` between steps,
    /// relative to [`Self::at`]`(0, p)` of the cell: before an even step in its own slot `q`,
    /// before an odd step in slot `q̄` of its neighbour at `p - c_q` (index 0 and 1 by the
    /// parity of the step count, see [`super::Fluid::pulled`]).
    pub(super) fn pull_offsets(&self) -> [[isize; Q]; 2] {
        let (px, stride) = (self.px as isize, self.stride as isize);
        let offset = |slot: usize, d: [i32; 3]| {
            let d = d.map(|c| c as isize);
            (d[2] * Q as isize + slot as isize) * stride + d[1] * px + d[0]
        };
        [
            core::array::from_fn(|q| offset(q, [0; 3])),
            core::array::from_fn(|q| offset(opposite(q), C[q].map(|c| -c))),
        ]
    }

    /// Index of direction `q` at domain coordinates `p` (each in `-1 ..= n`).
    #[inline(always)]
    pub(super) fn at(&self, q: usize, p: [i64; 3]) -> usize {
        let [x, y, z] = p.map(|c| (c + 1) as usize);
        (z * Q + q) * self.stride + y * self.px + x
    }
}

/// Domain coordinates as signed integers.
#[inline(always)]
pub(super) fn signed(cell: [usize; 3]) -> [i64; 3] {
    cell.map(|c| c as i64)
}

/// `p + k c_q`.
#[inline(always)]
pub(super) fn shifted(p: [i64; 3], q: usize, k: i64) -> [i64; 3] {
    core::array::from_fn(|a| p[a] + k * i64::from(C[q][a]))
}

/// The page whose aliasing the padding avoids: the L1 cache's sets repeat every 4 KiB.
const ALIAS_PERIOD_BYTES: usize = 4096;

/// Where a padded slot-plane's start falls after the one before, modulo 4 KiB: 17 cache lines,
/// an odd number, so that the 19 slot-planes of a plane start in 19 different sets of the L1
/// cache and no two of the sweep's 19 load and 19 store streams are less than a line apart
/// modulo 4 KiB (which would make loads wait on unrelated stores). Unpadded, a 256³ `f32`
/// lattice has its slot-planes 16 bytes apart modulo 4 KiB and a 254³ one none at all.
const STRIDE_RESIDUE_BYTES: usize = 17 * 64;

/// Slot-planes smaller than this stay unpadded: the padding (under 4 KiB) would cost more
/// memory than the aliasing costs time.
const PAD_FROM_BYTES: usize = 16 << 10;

/// The elements from one slot-plane to the next, for `values` elements of `element_bytes`
/// (4 or 8) each: `values` and the padding up to [`STRIDE_RESIDUE_BYTES`]. `None` on overflow.
fn slot_plane_stride(values: usize, element_bytes: usize) -> Option<usize> {
    let bytes = values.checked_mul(element_bytes)?;
    if bytes < PAD_FROM_BYTES {
        return Some(values);
    }
    let pad = (STRIDE_RESIDUE_BYTES + ALIAS_PERIOD_BYTES - bytes % ALIAS_PERIOD_BYTES)
        % ALIAS_PERIOD_BYTES;
    values.checked_add(pad / element_bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_slot_planes_start_17_lines_apart_modulo_4_kib() {
        for (size, bytes) in [([256, 256, 4], 4), ([192, 192, 4], 8), ([254, 100, 4], 4)] {
            let grid = Grid::new(size, bytes).unwrap();
            let (values, stride) = (grid.px * (size[1] + 2), grid.slot_plane());
            assert!(stride >= values && (stride - values) * bytes < ALIAS_PERIOD_BYTES);
            assert_eq!(
                stride * bytes % ALIAS_PERIOD_BYTES,
                17 * 64,
                "{size:?} x {bytes}"
            );
            assert_eq!(grid.len(), Some(stride * 6 * Q));
        }
        let small = Grid::new([30, 30, 4], 8).unwrap();
        assert_eq!(small.slot_plane(), 32 * 32);
    }

    #[test]
    fn cell_indices_stay_inside_their_slot_plane() {
        let grid = Grid::new([254, 254, 3], 4).unwrap();
        let last = grid.at(4, [254, 254, 0]);
        assert_eq!(last, (Q + 4) * grid.slot_plane() + grid.px * 256 - 1);
        let offsets = grid.pull_offsets();
        assert_eq!(offsets[0][7], 7 * grid.slot_plane() as isize);
    }

    #[test]
    fn an_overflowing_layout_is_refused() {
        assert!(Grid::new([usize::MAX / 4, 3, 3], 4).is_none());
        assert!(Grid::new([1 << 20, 1 << 20, 1 << 40], 4)
            .unwrap()
            .len()
            .is_none());
    }
}
