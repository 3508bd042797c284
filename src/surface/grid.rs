//! A sparse block grid of scalar values: only blocks of 16³ points near particles exist.
//!
//! Point `(i, j, k)` (integers, possibly negative) sits at `origin + spacing · (i, j, k)`. Points
//! are grouped in cubic blocks of [`BLOCK`]³ points; block `(bx, by, bz)` holds the points
//! `(16 bx .. 16 bx + 15, …)`. Blocks that are not stored read as the `background` value, so
//! memory follows the number of stored blocks (the particles), not the extent of the domain.

use rayon::prelude::*;
use std::collections::HashMap;

/// log2 of the block edge in points.
pub const BLOCK_SHIFT: u32 = 4;
/// Block edge in points.
pub const BLOCK: usize = 1 << BLOCK_SHIFT;
/// Points per block.
pub const BLOCK_POINTS: usize = BLOCK * BLOCK * BLOCK;

/// Index of local point `(x, y, z)`, each in `0..BLOCK`, inside a block (x fastest).
#[inline]
pub const fn local_index(x: usize, y: usize, z: usize) -> usize {
    (z * BLOCK + y) * BLOCK + x
}

/// Block coordinate of a point coordinate (floor division by [`BLOCK`]).
#[inline]
pub fn block_of(i: i64) -> i64 {
    i >> BLOCK_SHIFT
}

/// A scalar field sampled on a sparse set of grid blocks.
#[derive(Clone, Debug)]
pub struct SparseGrid {
    origin: [f64; 3],
    spacing: f64,
    background: f32,
    coords: Vec<[i32; 3]>,
    values: Vec<Vec<f32>>,
    index: HashMap<[i32; 3], u32>,
}

impl SparseGrid {
    /// Builds a grid from blocks `(block coordinate, BLOCK_POINTS values)`; blocks are sorted
    /// by coordinate (z, then y, then x) so that everything derived from the grid is deterministic.
    ///
    /// # Panics
    /// If a block does not have [`BLOCK_POINTS`] values or a coordinate repeats (internal misuse).
    pub fn from_blocks(
        origin: [f64; 3],
        spacing: f64,
        background: f32,
        mut blocks: Vec<([i32; 3], Vec<f32>)>,
    ) -> Self {
        blocks.par_sort_unstable_by_key(|(c, _)| [c[2], c[1], c[0]]);
        let mut coords = Vec::with_capacity(blocks.len());
        let mut values = Vec::with_capacity(blocks.len());
        let mut index = HashMap::with_capacity(blocks.len());
        for (i, (c, v)) in blocks.into_iter().enumerate() {
            assert_eq!(v.len(), BLOCK_POINTS, "block {c:?} has a wrong size");
            assert!(index.insert(c, i as u32).is_none(), "block {c:?} repeats");
            coords.push(c);
            values.push(v);
        }
        SparseGrid {
            origin,
            spacing,
            background,
            coords,
            values,
            index,
        }
    }

    /// Samples `f(world position)` at the points `(0..dims[0], 0..dims[1], 0..dims[2])`; every
    /// other point reads `background`. Used for analytic fields.
    ///
    /// ```
    /// use mps::surface::SparseGrid;
    /// let g = SparseGrid::from_fn([0.0; 3], 0.5, [3, 3, 3], -1.0, |p| p[0] + p[1] + p[2]);
    /// assert_eq!(g.value([2, 2, 1]), 2.5);
    /// assert_eq!(g.value([3, 0, 0]), -1.0); // outside dims: background
    /// ```
    pub fn from_fn(
        origin: [f64; 3],
        spacing: f64,
        dims: [usize; 3],
        background: f64,
        f: impl Fn([f64; 3]) -> f64 + Sync,
    ) -> Self {
        let nb = dims.map(|d| d.div_ceil(BLOCK));
        let coords: Vec<[i32; 3]> = (0..nb[2])
            .flat_map(|z| (0..nb[1]).flat_map(move |y| (0..nb[0]).map(move |x| [x, y, z])))
            .map(|c| c.map(|v| v as i32))
            .collect();
        let blocks = coords
            .into_par_iter()
            .map(|c| {
                let mut v = vec![background as f32; BLOCK_POINTS];
                for z in 0..BLOCK {
                    for y in 0..BLOCK {
                        for x in 0..BLOCK {
                            let p = [
                                c[0] as usize * BLOCK + x,
                                c[1] as usize * BLOCK + y,
                                c[2] as usize * BLOCK + z,
                            ];
                            if p[0] < dims[0] && p[1] < dims[1] && p[2] < dims[2] {
                                let w = [0, 1, 2].map(|a| origin[a] + spacing * p[a] as f64);
                                v[local_index(x, y, z)] = f(w) as f32;
                            }
                        }
                    }
                }
                (c, v)
            })
            .collect();
        Self::from_blocks(origin, spacing, background as f32, blocks)
    }

    /// A grid from dense values (x fastest, then y, then z) at the points `0..dims`; every other
    /// point reads `background`.
    ///
    /// # Panics
    /// If `values.len() != dims[0] * dims[1] * dims[2]`.
    pub fn from_dense(
        origin: [f64; 3],
        spacing: f64,
        dims: [usize; 3],
        values: &[f64],
        background: f64,
    ) -> Self {
        assert_eq!(
            values.len(),
            dims[0] * dims[1] * dims[2],
            "dense values do not match dims"
        );
        let at = |w: [f64; 3]| {
            let p = [0, 1, 2].map(|a| ((w[a] - origin[a]) / spacing).round() as usize);
            values[(p[2] * dims[1] + p[1]) * dims[0] + p[0]]
        };
        Self::from_fn(origin, spacing, dims, background, at)
    }

    /// World position of point (0, 0, 0).
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Distance between neighbouring points.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Value of every point outside the stored blocks.
    pub fn background(&self) -> f32 {
        self.background
    }

    /// Number of stored blocks.
    pub fn block_count(&self) -> usize {
        self.coords.len()
    }

    /// Coordinates of the stored blocks, sorted (z, y, x).
    pub fn block_coords(&self) -> &[[i32; 3]] {
        &self.coords
    }

    /// Values of stored block `coord` ([`BLOCK_POINTS`] values, see [`local_index`]).
    pub fn block(&self, coord: [i32; 3]) -> Option<&[f32]> {
        self.index
            .get(&coord)
            .map(|&i| self.values[i as usize].as_slice())
    }

    /// Value at point `p`.
    pub fn value(&self, p: [i64; 3]) -> f32 {
        let b = p.map(|v| block_of(v) as i32);
        match self.block(b) {
            Some(v) => {
                let l = p.map(|v| (v & (BLOCK as i64 - 1)) as usize);
                v[local_index(l[0], l[1], l[2])]
            }
            None => self.background,
        }
    }

    /// World position of point `p`.
    pub fn position(&self, p: [i64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.origin[a] + self.spacing * p[a] as f64)
    }

    /// Bytes held by the values.
    pub fn memory_bytes(&self) -> usize {
        self.coords.len() * (BLOCK_POINTS * 4 + 32)
    }
}
