//! The particles' memory order: along a space-filling curve, so that particles near in space
//! are near in memory.
//!
//! Every operator walks each particle's neighbours. On the initial lattice, neighbours are a
//! few rows or columns apart in memory; as the flow mixes the particles, a neighbourhood comes
//! to gather particles from all over the arrays, and every pair reads memory the caches no
//! longer hold. The order restored here is Morton's (Z order) over cubic cells of a given
//! width: cells are ordered by the interleaved bits of their integer coordinates, and the
//! particles of a cell by their ids. It depends on the positions and ids alone, so every rank
//! and every resumed run finds the same one.

use crate::model::particles::VecD;

/// Bits of each cell coordinate in a key: 21 in 3D fill 63 bits of a `u64`.
const BITS: u32 = 21;

/// The largest share of adjacent owned particles out of curve order (the later one's key
/// below the earlier one's) that [`drifted`] still accepts. Each particle that crosses a
/// cell's face makes at most two such descents, and a reorder costs about one neighbour
/// search: so the order is restored when about one particle in sixteen has moved out of
/// place, well before a neighbourhood spreads over the arrays.
pub const DRIFT: f64 = 1.0 / 8.0;

/// The Morton key of the cell of width `cell` that holds `x`: the bits of its integer
/// coordinates interleaved, the first axis lowest. Coordinates are taken from a fixed origin
/// 2^20 cells below zero, so that every rank keys the same point alike.
///
/// ```
/// use mps::model::order::curve_key;
/// use nalgebra::Vector2;
/// let k = |x: f64, y: f64| curve_key(&Vector2::new(x, y), 1.0);
/// // The four cells of a 2 × 2 block come in Z order: (0,0), (1,0), (0,1), (1,1) ...
/// assert!(k(0.5, 0.5) < k(1.5, 0.5) && k(1.5, 0.5) < k(0.5, 1.5) && k(0.5, 1.5) < k(1.5, 1.5));
/// // ... and the whole block before the next one along x.
/// assert!(k(1.5, 1.5) < k(2.5, 0.5));
/// // Points of one cell share its key.
/// assert_eq!(k(0.1, 0.9), k(0.9, 0.1));
/// ```
pub fn curve_key<const D: usize>(x: &VecD<D>, cell: f64) -> u64 {
    let offset = f64::from(1u32 << (BITS - 1));
    let max = f64::from((1u32 << BITS) - 1);
    let mut c = [0u64; D];
    for d in 0..D {
        // Clamped (and NaN to 0): a key only orders memory, so a stray point costs nothing.
        c[d] = (x[d] / cell + offset).floor().clamp(0.0, max) as u64;
    }
    (0..D).map(|d| spread::<D>(c[d]) << d).fold(0, |k, s| k | s)
}

/// The `BITS` low bits of `x` moved to every `D`-th bit (bit b to bit D b), by the usual
/// shifts and masks: the key is checked at every step that the solver starts afresh, so it
/// must cost little more than reading the position.
#[inline]
fn spread<const D: usize>(x: u64) -> u64 {
    let x = x & ((1 << BITS) - 1);
    match D {
        1 => x,
        2 => {
            let x = (x | (x << 16)) & 0x0000_ffff_0000_ffff;
            let x = (x | (x << 8)) & 0x00ff_00ff_00ff_00ff;
            let x = (x | (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
            let x = (x | (x << 2)) & 0x3333_3333_3333_3333;
            (x | (x << 1)) & 0x5555_5555_5555_5555
        }
        _ => {
            let x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
            let x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
            let x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
            let x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
            (x | (x << 2)) & 0x1249_2492_4924_9249
        }
    }
}

/// Whether more than [`DRIFT`] of the adjacent pairs of `positions` are out of curve order.
///
/// ```
/// use mps::model::order::drifted;
/// use nalgebra::Vector2;
/// let row: Vec<_> = (0..16).map(|i| Vector2::new(i as f64, 0.0)).collect();
/// assert!(!drifted(&row, 1.0));
/// let reversed: Vec<_> = row.iter().rev().copied().collect();
/// assert!(drifted(&reversed, 1.0));
/// ```
pub fn drifted<const D: usize>(positions: &[VecD<D>], cell: f64) -> bool {
    let mut descents = 0usize;
    let mut last = 0u64;
    for (i, x) in positions.iter().enumerate() {
        let key = curve_key(x, cell);
        if i > 0 && key < last {
            descents += 1;
        }
        last = key;
    }
    descents as f64 > DRIFT * positions.len().saturating_sub(1) as f64
}

/// The order of the curve: the indices of `positions` sorted by their cells' keys, then by
/// `ids` within a cell.
///
/// ```
/// use mps::model::order::curve_order;
/// use nalgebra::Vector2;
/// let x = [Vector2::new(1.5, 0.5), Vector2::new(0.5, 0.5), Vector2::new(0.6, 0.4)];
/// assert_eq!(curve_order(&x, &[7, 9, 8], 1.0), vec![2, 1, 0]);
/// ```
pub fn curve_order<const D: usize>(positions: &[VecD<D>], ids: &[u32], cell: f64) -> Vec<usize> {
    let mut keyed: Vec<(u64, u32, usize)> = positions
        .iter()
        .zip(ids)
        .enumerate()
        .map(|(i, (x, &id))| (curve_key(x, cell), id, i))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

/// `v` in the order `order` (`order[k]` is the index whose entry comes k-th).
pub fn permuted<T: Copy>(v: &[T], order: &[usize]) -> Vec<T> {
    order.iter().map(|&i| v[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// The key bit by bit: bit b of coordinate d at bit D b + d.
    fn interleaved<const D: usize>(c: [u64; D]) -> u64 {
        let mut key = 0u64;
        for b in (0..BITS).rev() {
            for d in (0..D).rev() {
                key = (key << 1) | ((c[d] >> b) & 1);
            }
        }
        key
    }

    #[test]
    fn the_masks_interleave_the_bits_as_the_bit_by_bit_loop_does() {
        let mut x = 3u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 20) & ((1 << BITS) - 1)
        };
        for _ in 0..1000 {
            let (a, b, c) = (next(), next(), next());
            assert_eq!(spread::<2>(a) | spread::<2>(b) << 1, interleaved([a, b]));
            assert_eq!(
                spread::<3>(a) | spread::<3>(b) << 1 | spread::<3>(c) << 2,
                interleaved([a, b, c])
            );
        }
        let top = (1 << BITS) - 1;
        assert_eq!(
            spread::<3>(top) | spread::<3>(top) << 1 | spread::<3>(top) << 2,
            (1 << 63) - 1
        );
    }

    #[test]
    fn keys_follow_the_z_order_in_3d_and_clamp_far_points() {
        let k = |x: f64, y: f64, z: f64| curve_key(&Vector3::new(x, y, z), 0.5);
        // Within a 2 × 2 × 2 block: x varies fastest, then y, then z.
        let block: Vec<u64> = (0..8)
            .map(|b| {
                let c = |bit: usize| if b >> bit & 1 == 1 { 0.75 } else { 0.25 };
                k(c(0), c(1), c(2))
            })
            .collect();
        assert!(block.windows(2).all(|w| w[0] < w[1]), "{block:?}");
        // Negative coordinates come before positive ones; far and non-finite ones clamp.
        assert!(k(-0.25, 0.25, 0.25) < k(0.25, 0.25, 0.25));
        assert_eq!(k(1e30, 1e30, 1e30), k(1e31, 1e31, 1e31));
        assert_eq!(k(f64::NAN, 0.0, 0.0), k(-1e30, 0.0, 0.0));
    }

    #[test]
    fn a_sorted_order_has_not_drifted_and_a_reversed_one_has() {
        let lattice: Vec<Vector3<f64>> = (0..512)
            .map(|i| Vector3::new((i % 8) as f64, (i / 8 % 8) as f64, (i / 64) as f64))
            .collect();
        let ids: Vec<u32> = (0..512).collect();
        let sorted = permuted(&lattice, &curve_order(&lattice, &ids, 1.0));
        assert!(!drifted(&sorted, 1.0));
        // A row-major lattice descends once a row, at 1/8 of its steps here: just accepted.
        assert!(!drifted(&lattice, 1.0));
        let reversed: Vec<Vector3<f64>> = lattice.iter().rev().copied().collect();
        assert!(drifted(&reversed, 1.0));
    }
}
