//! Neighbour search on a uniform cell grid, rebuilt every step.
//!
//! Space is cut into cubic cells half as wide as the search radius; particles are counting-sorted
//! into cells, so each particle's neighbours lie in the `5^D` cells around its own. The build is
//! O(N) and parallel (rayon); one search at the largest radius in use serves every operator,
//! which then keeps the neighbours inside its own radius.
//!
//! The order of every neighbour list is fixed by the cell scan (cells in lexicographic order,
//! particles within a cell by index), whatever the number of threads, so every sum over
//! neighbours, and so the whole run, is the same bit for bit with 1 thread or many.

use crate::particles::VecD;
use rayon::prelude::*;

/// Why a search could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NeighbourError {
    /// A coordinate is NaN or infinite.
    #[error("particle {index} has a non-finite position")]
    NonFinite {
        /// The particle's index.
        index: usize,
    },
    /// The particles are spread over so many cells that the grid would not fit.
    #[error(
        "the particles span {cells} cells of {radius} m: a particle has flown far from the rest"
    )]
    TooSpread {
        /// Cells the bounding box would need.
        cells: f64,
        /// The cell width.
        radius: f64,
    },
}

/// For every query particle, the indices of the particles closer than `radius`.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    offsets: Vec<u32>,
    indices: Vec<u32>,
    radius: f64,
}

/// Particles per parallel work item: big enough to amortise the task, small enough to balance.
const CHUNK: usize = 512;

impl NeighbourList {
    /// Finds, for each of the first `n_query` particles, every other particle (of all
    /// `positions`, halo included) at a distance below `radius`.
    ///
    /// ```
    /// use mps::neighbours::NeighbourList;
    /// use nalgebra::Vector2;
    /// let p = vec![Vector2::new(0.0, 0.0), Vector2::new(0.5, 0.0), Vector2::new(2.0, 0.0)];
    /// let list = NeighbourList::build(&p, 3, 1.0).unwrap();
    /// assert_eq!(list.of(0), &[1]);
    /// assert_eq!(list.of(1), &[0]);
    /// assert!(list.of(2).is_empty());
    /// ```
    pub fn build<const D: usize>(
        positions: &[VecD<D>],
        n_query: usize,
        radius: f64,
    ) -> Result<Self, NeighbourError> {
        Self::build_for(positions, n_query, radius, |_| radius)
    }

    /// As [`NeighbourList::build`], with a radius of its own for each query particle, at most
    /// `radius` (0 gives an empty list): fluid particles need the viscous radius, wall
    /// particles only the pressure radius, dummy particles nothing.
    pub fn build_for<const D: usize>(
        positions: &[VecD<D>],
        n_query: usize,
        radius: f64,
        radius_of: impl Fn(usize) -> f64 + Sync,
    ) -> Result<Self, NeighbourError> {
        assert!(radius > 0.0 && n_query <= positions.len());
        if let Some(index) = positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(NeighbourError::NonFinite { index });
        }
        // Cells half the radius wide, scanned two deep: in 2D 25 cells of a quarter of the area
        // hold fewer candidates than 9 cells as wide as the radius (about 0.6 times as many).
        let grid = CellGrid::new(positions, 0.5 * radius)?;
        let offsets = grid.neighbour_cell_offsets();

        // Each chunk of query particles gathers its lists on its own; the chunks are then joined
        // in order. One pass over the pairs, and no per-particle allocation.
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n_query)
            .into_par_iter()
            .step_by(CHUNK)
            .map(|start| {
                let end = (start + CHUNK).min(n_query);
                let mut counts = Vec::with_capacity(end - start);
                let mut found = Vec::new();
                for i in start..end {
                    let before = found.len();
                    let ri = radius_of(i).min(radius);
                    if ri <= 0.0 {
                        counts.push(0);
                        continue;
                    }
                    let r2 = ri * ri;
                    let pi = positions[i];
                    let ci = grid.cell_coords(&pi);
                    for off in &offsets {
                        let Some(c) = grid.shifted(&ci, off) else {
                            continue;
                        };
                        for &j in grid.particles_in(c) {
                            if j as usize != i && (positions[j as usize] - pi).norm_squared() < r2 {
                                found.push(j);
                            }
                        }
                    }
                    counts.push((found.len() - before) as u32);
                }
                (counts, found)
            })
            .collect();

        Ok(Self::join(chunks, n_query, radius))
    }

    /// The sub-list of the neighbours closer than `radius` (≤ this list's radius), keeping
    /// their order: the short list the pressure operators walk, cut from the long one.
    pub fn within<const D: usize>(&self, positions: &[VecD<D>], radius: f64) -> NeighbourList {
        assert!(radius <= self.radius);
        let r2 = radius * radius;
        let n = self.len();
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n)
            .into_par_iter()
            .step_by(CHUNK)
            .map(|start| {
                let end = (start + CHUNK).min(n);
                let mut counts = Vec::with_capacity(end - start);
                let mut found = Vec::new();
                for i in start..end {
                    let before = found.len();
                    let pi = positions[i];
                    found.extend(
                        self.of(i)
                            .iter()
                            .filter(|&&j| (positions[j as usize] - pi).norm_squared() < r2),
                    );
                    counts.push((found.len() - before) as u32);
                }
                (counts, found)
            })
            .collect();
        Self::join(chunks, n, radius)
    }

    fn join(chunks: Vec<(Vec<u32>, Vec<u32>)>, n_query: usize, radius: f64) -> NeighbourList {
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut list = NeighbourList {
            offsets: Vec::with_capacity(n_query + 1),
            indices: Vec::with_capacity(total),
            radius,
        };
        list.offsets.push(0);
        let mut acc = 0u32;
        for (counts, found) in chunks {
            for c in counts {
                acc += c;
                list.offsets.push(acc);
            }
            list.indices.extend_from_slice(&found);
        }
        list
    }

    /// The neighbours of query particle `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of query particles.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there are no query particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The search radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Total number of neighbour entries (for memory estimates).
    pub fn total(&self) -> usize {
        self.indices.len()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * (self.offsets.capacity() + self.indices.capacity())
    }
}

/// Particles counting-sorted into cubic cells.
struct CellGrid<const D: usize> {
    origin: VecD<D>,
    width: f64,
    dims: [usize; D],
    /// `cell_start[c]..cell_start[c+1]` indexes `sorted` for cell `c`.
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
}

impl<const D: usize> CellGrid<D> {
    fn new(positions: &[VecD<D>], width: f64) -> Result<Self, NeighbourError> {
        let mut lo = VecD::<D>::repeat(f64::INFINITY);
        let mut hi = VecD::<D>::repeat(f64::NEG_INFINITY);
        for p in positions {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if positions.is_empty() {
            lo = VecD::<D>::zeros();
            hi = lo;
        }
        let mut dims = [1usize; D];
        let mut cells = 1.0f64;
        for d in 0..D {
            let n = ((hi[d] - lo[d]) / width).floor() + 1.0;
            cells *= n;
            dims[d] = n as usize;
        }
        // A grid far larger than the particle count means a stray particle; refuse rather than
        // allocate gigabytes of empty cells.
        if cells > 64.0 * positions.len() as f64 + 1e6 {
            return Err(NeighbourError::TooSpread {
                cells,
                radius: width,
            });
        }
        let n_cells = cells as usize;
        let mut grid = CellGrid {
            origin: lo,
            width,
            dims,
            cell_start: vec![0; n_cells + 1],
            sorted: vec![0; positions.len()],
        };
        let cell_of: Vec<u32> = positions
            .par_iter()
            .map(|p| grid.linear(&grid.cell_coords(p)) as u32)
            .collect();
        for &c in &cell_of {
            grid.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            grid.cell_start[c + 1] += grid.cell_start[c];
        }
        let mut fill = grid.cell_start.clone();
        for (i, &c) in cell_of.iter().enumerate() {
            grid.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Ok(grid)
    }

    #[inline]
    fn cell_coords(&self, p: &VecD<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for d in 0..D {
            let k = ((p[d] - self.origin[d]) / self.width).floor();
            c[d] = (k.max(0.0) as usize).min(self.dims[d] - 1);
        }
        c
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        c.iter()
            .zip(&self.dims)
            .fold(0, |idx, (&c, &n)| idx * n + c)
    }

    /// The `5^D` offsets in {-2, …, 2}^D, in lexicographic order.
    fn neighbour_cell_offsets(&self) -> Vec<[i64; D]> {
        let mut out = Vec::with_capacity(5usize.pow(D as u32));
        for k in 0..5usize.pow(D as u32) {
            let mut off = [0i64; D];
            let mut rest = k;
            for d in (0..D).rev() {
                off[d] = (rest % 5) as i64 - 2;
                rest /= 5;
            }
            out.push(off);
        }
        out
    }

    #[inline]
    fn shifted(&self, c: &[usize; D], off: &[i64; D]) -> Option<usize> {
        let mut s = [0usize; D];
        for d in 0..D {
            let k = c[d] as i64 + off[d];
            if k < 0 || k >= self.dims[d] as i64 {
                return None;
            }
            s[d] = k as usize;
        }
        Some(self.linear(&s))
    }

    #[inline]
    fn particles_in(&self, cell: usize) -> &[u32] {
        &self.sorted[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn a_stray_particle_is_refused_not_allocated() {
        let mut p: Vec<Vector2<f64>> = (0..10).map(|i| Vector2::new(i as f64, 0.0)).collect();
        p.push(Vector2::new(1e12, 1e12));
        let err = NeighbourList::build(&p, p.len(), 1.0).unwrap_err();
        assert!(matches!(err, NeighbourError::TooSpread { .. }));
        p.push(Vector2::new(f64::NAN, 0.0));
        assert_eq!(
            NeighbourList::build(&p, 1, 1.0).unwrap_err(),
            NeighbourError::NonFinite { index: 11 }
        );
    }
}
