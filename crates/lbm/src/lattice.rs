//! The D3Q19 velocity set (paper Eq. 11, corrected: the standard set).
//!
//! Order: rest, then the six faces `±x, ±y, ±z`, then the twelve edges. Every direction
//! `q ≥ 1` is followed or preceded by its opposite: `q` odd is the positive member of pair
//! `(q - 1) / 2`, `q + 1` its opposite. The collision kernel relies on this pairing.

/// Number of discrete velocities.
pub const Q: usize = 19;

/// Discrete velocities `c_i` in lattice units.
pub const C: [[i32; 3]; Q] = [
    [0, 0, 0],
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
    [1, 1, 0],
    [-1, -1, 0],
    [1, -1, 0],
    [-1, 1, 0],
    [1, 0, 1],
    [-1, 0, -1],
    [1, 0, -1],
    [-1, 0, 1],
    [0, 1, 1],
    [0, -1, -1],
    [0, 1, -1],
    [0, -1, 1],
];

/// Weight of the rest population.
pub const W_REST: f64 = 1.0 / 3.0;
/// Weight of a face population.
pub const W_FACE: f64 = 1.0 / 18.0;
/// Weight of an edge population.
pub const W_EDGE: f64 = 1.0 / 36.0;

/// Lattice weights `w_i`.
pub const W: [f64; Q] = [
    W_REST, W_FACE, W_FACE, W_FACE, W_FACE, W_FACE, W_FACE, W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE,
    W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE,
];

/// Squared lattice speed of sound, `c_s² = 1/3` in lattice units.
pub const CS2: f64 = 1.0 / 3.0;

/// The direction opposite to `q`.
#[inline(always)]
pub const fn opposite(q: usize) -> usize {
    if q == 0 {
        0
    } else if q % 2 == 1 {
        q + 1
    } else {
        q - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_and_isotropy_holds() {
        let sum: f64 = W.iter().sum();
        assert!((sum - 1.0).abs() < 1e-15);
        for a in 0..3 {
            for b in 0..3 {
                let m: f64 = (0..Q).map(|q| W[q] * f64::from(C[q][a] * C[q][b])).sum();
                let expect = if a == b { CS2 } else { 0.0 };
                assert!((m - expect).abs() < 1e-15, "second moment {a}{b} = {m}");
            }
            let first: f64 = (0..Q).map(|q| W[q] * f64::from(C[q][a])).sum();
            assert!(first.abs() < 1e-15);
        }
        // fourth moment: sum w c_x^4 = 3 cs^4 = 1/3, sum w c_x^2 c_y^2 = cs^4 = 1/9
        let xxxx: f64 = (0..Q).map(|q| W[q] * f64::from(C[q][0].pow(4))).sum();
        let xxyy: f64 = (0..Q)
            .map(|q| W[q] * f64::from(C[q][0].pow(2) * C[q][1].pow(2)))
            .sum();
        assert!((xxxx - 1.0 / 3.0).abs() < 1e-15);
        assert!((xxyy - 1.0 / 9.0).abs() < 1e-15);
    }

    #[test]
    fn opposites_are_paired_and_distinct() {
        for q in 0..Q {
            let o = opposite(q);
            assert_eq!(opposite(o), q);
            for a in 0..3 {
                assert_eq!(C[o][a], -C[q][a]);
            }
            assert_eq!(W[o], W[q]);
        }
        for q in 1..Q {
            for p in 0..q {
                assert_ne!(C[p], C[q]);
            }
        }
    }
}
