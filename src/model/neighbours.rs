//! Neighbour search on a uniform cell grid, rebuilt every step.
//!
//! Space is cut into cubic cells half as wide as the search radius; particles are counting-sorted
//! into cells, so each particle's neighbours lie in the `5^D` cells around its own. The build is
//! O(N) and parallel (rayon); one search at the largest radius in use serves every operator:
//! it stores the lists at each particle's radius, and each operator then keeps the neighbours
//! inside its own. An operator that reads a longer list once (the viscous term) is handed each
//! particle's in the same walk over the cells ([`NeighbourList::fill`]), and it is never
//! stored: in 3D it would be the largest structure of a step.
//!
//! The order of every neighbour list is fixed by the cell scan (cells in lexicographic order,
//! particles within a cell by index), whatever the number of threads, so every sum over
//! neighbours, and so the whole run, is the same bit for bit with 1 thread or many.
//!
//! Speed: the particles' positions are copied in cell order, so that the cells along the last
//! axis, consecutive in that order, are scanned as one contiguous run (5 runs in 2D, 25 in 3D);
//! the lists are stored in chunks of consecutive query particles, each chunk filled by one task
//! and kept from step to step ([`NeighbourList::fill`]), so a step allocates nothing once
//! the lists have grown to their size.

use crate::model::particles::VecD;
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

/// The most cells a search grid over `particles` particles may have: a grid far larger than
/// the particle count means a stray particle (or a tank far larger than what it holds), and it
/// is refused rather than gigabytes of empty cells allocated.
pub fn max_grid_cells(particles: usize) -> f64 {
    64.0 * particles as f64 + 1e6
}

/// For every query particle, the indices of the particles closer than `radius`.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    /// The lists of query particles `c CHUNK .. (c + 1) CHUNK` in chunk `c`.
    chunks: Vec<Chunk>,
    len: usize,
    radius: f64,
}

/// The lists of up to [`CHUNK`] consecutive query particles.
#[derive(Debug, Clone, Default)]
struct Chunk {
    /// `offsets[k]..offsets[k + 1]` indexes `indices` for the chunk's k-th particle.
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

impl Chunk {
    fn clear(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        self.indices.clear();
    }

    /// Makes room for about as many entries as the last fill held (the particles move little
    /// from one step to the next), with an eighth more: growing by doubling while filling
    /// would leave up to half the storage unused, which in 3D is a good part of the memory.
    fn reserve_like(&mut self, last: usize) {
        // With room for the candidates of one run of cells written past the end.
        self.indices.reserve_exact(last + last / 8 + 1024);
    }

    /// Gives back storage far beyond what this fill needed (after the first fill, which grew
    /// by doubling).
    fn trim(&mut self) {
        let n = self.indices.len();
        if self.indices.capacity() > n + n / 4 + 2048 {
            self.indices.shrink_to(n + n / 8 + 1024);
        }
    }

    /// Closes the list of the particle being filled.
    #[inline]
    fn close(&mut self) {
        self.offsets.push(self.indices.len() as u32);
    }
}

/// Query particles per chunk (a power of two, so finding a particle's chunk is a shift): big
/// enough to amortise the task, small enough to balance.
const CHUNK: usize = 128;

impl NeighbourList {
    /// Finds, for each of the first `n_query` particles, every other particle (of all
    /// `positions`, halo included) at a distance below `radius`.
    ///
    /// ```
    /// use mps::model::neighbours::NeighbourList;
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
        let mut list = NeighbourList::default();
        list.rebuild(positions, n_query, radius, radius_of)?;
        Ok(list)
    }

    /// Rebuilds this list as [`NeighbourList::build_for`] would, reusing its storage (on an
    /// error it is left empty): a [`Grid`] and one [`NeighbourList::fill`] from it.
    ///
    /// ```
    /// use mps::model::neighbours::NeighbourList;
    /// use nalgebra::Vector2;
    /// let p = vec![Vector2::new(0.0, 0.0), Vector2::new(0.5, 0.0), Vector2::new(0.9, 0.0)];
    /// let mut list = NeighbourList::default();
    /// list.rebuild(&p, 3, 1.0, |i| if i == 0 { 0.6 } else { 1.0 }).unwrap();
    /// assert_eq!(list.of(0), &[1]);
    /// assert_eq!(list.of(2), &[0, 1]);
    /// ```
    pub fn rebuild<const D: usize>(
        &mut self,
        positions: &[VecD<D>],
        n_query: usize,
        radius: f64,
        radius_of: impl Fn(usize) -> f64 + Sync,
    ) -> Result<(), NeighbourError> {
        let grid = Grid::new(positions, radius).inspect_err(|_| self.reset(0, radius))?;
        let mut none = vec![(); n_query];
        self.fill(
            &grid,
            positions,
            n_query,
            radius_of,
            |_| 0.0,
            |_, _| (),
            &mut none,
        );
        Ok(())
    }

    /// Fills this list, reusing its storage, from `grid` (built from `positions`): for each of
    /// the first `n_query` particles `i`, the particles closer than `radius_of(i)`, as
    /// [`NeighbourList::build_for`] gives them. In the same walk over the cells, a particle
    /// with `visit_radius(i) > 0` gets `out[i] = visit(i, near)`, `near` the particles closer
    /// than that radius in the same order (the list a build at that radius would give it),
    /// never stored: for an operator that reads a long list once (the viscous term).
    /// Radii are capped at the grid's.
    ///
    /// ```
    /// use mps::model::neighbours::{Grid, NeighbourList};
    /// use nalgebra::Vector2;
    /// let p = vec![Vector2::new(0.0, 0.0), Vector2::new(0.5, 0.0), Vector2::new(0.9, 0.0)];
    /// let grid = Grid::new(&p, 1.0).unwrap();
    /// let (mut short, mut count) = (NeighbourList::default(), vec![0; 3]);
    /// short.fill(&grid, &p, 3, |_| 0.6, |_| 1.0, |_, near| near.len(), &mut count);
    /// assert_eq!(short.of(0), &[1]);
    /// assert_eq!(count, [2, 2, 2]);
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn fill<const D: usize, T: Send>(
        &mut self,
        grid: &Grid<D>,
        positions: &[VecD<D>],
        n_query: usize,
        radius_of: impl Fn(usize) -> f64 + Sync,
        visit_radius: impl Fn(usize) -> f64 + Sync,
        visit: impl Fn(usize, &[u32]) -> T + Sync,
        out: &mut [T],
    ) {
        assert!(n_query <= positions.len() && out.len() == n_query);
        let (g, radius) = (&grid.cells, grid.radius);
        self.reset(n_query.div_ceil(CHUNK), radius);
        self.len = n_query;
        // Each chunk of query particles fills its own list: one pass over the candidate pairs.
        self.chunks
            .par_iter_mut()
            .zip(out.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each_init(Vec::new, |near, (c, (list, out))| {
                let expect = list.indices.len();
                list.clear();
                list.reserve_like(expect);
                let first = c * CHUNK;
                // Entries written so far. The list is kept longer than that, with room for the
                // candidates of a run past the end, and cut to it at the end: sizing it run by
                // run was a call to memset per run, a fifth of the search.
                let mut a = 0;
                for (k, out) in out.iter_mut().enumerate() {
                    let i = first + k;
                    let pi = positions[i];
                    let ri = radius_of(i).clamp(0.0, radius);
                    let rv = visit_radius(i).clamp(0.0, radius);
                    let (r2, v2, mut b) = (ri * ri, rv * rv, 0);
                    // Without branches: whether a candidate is in is a coin toss the processor
                    // cannot predict, so every candidate is written at the lists' ends and each
                    // end moves on only for those in.
                    if ri.max(rv) > 0.0 {
                        g.for_each_run(&pi, ri.max(rv), |run| {
                            room(&mut list.indices, a + run.len());
                            room(near, b + run.len());
                            let (la, nb) = (&mut list.indices[..], &mut near[..]);
                            for (&j, pj) in g.sorted[run.clone()].iter().zip(&g.position[run]) {
                                let d2 = (pj - pi).norm_squared();
                                let other = j as usize != i;
                                la[a] = j;
                                a += ((d2 < r2) & other) as usize;
                                nb[b] = j;
                                b += ((d2 < v2) & other) as usize;
                            }
                        });
                    }
                    if rv > 0.0 {
                        *out = visit(i, &near[..b]);
                    }
                    list.offsets.push(a as u32);
                }
                list.indices.truncate(a);
                list.trim();
            });
    }

    /// Empties the list and sizes it for `n_chunks` chunks, keeping their storage.
    fn reset(&mut self, n_chunks: usize, radius: f64) {
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, Chunk::default);
        }
        self.chunks.truncate(n_chunks);
        self.len = 0;
        self.radius = radius;
    }

    /// The sub-list of the neighbours closer than `radius` (≤ this list's radius), keeping
    /// their order: a short list cut from the long one.
    pub fn within<const D: usize>(&self, positions: &[VecD<D>], radius: f64) -> NeighbourList {
        assert!(radius <= self.radius);
        let r2 = radius * radius;
        let n = self.len();
        let chunks = self
            .chunks
            .par_iter()
            .enumerate()
            .map(|(c, _)| {
                let mut out = Chunk::default();
                out.clear();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let pi = positions[i];
                    out.indices.extend(
                        self.of(i)
                            .iter()
                            .filter(|&&j| (positions[j as usize] - pi).norm_squared() < r2),
                    );
                    out.close();
                }
                out
            })
            .collect();
        NeighbourList {
            chunks,
            len: n,
            radius,
        }
    }

    /// The neighbours of query particle `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        let c = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        &c.indices[c.offsets[k] as usize..c.offsets[k + 1] as usize]
    }

    /// Number of query particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no query particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The search radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Total number of neighbour entries (for memory estimates).
    pub fn total(&self) -> usize {
        self.chunks.iter().map(|c| c.indices.len()).sum()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| 4 * (c.offsets.capacity() + c.indices.capacity()))
            .sum()
    }
}

/// One value per entry of a [`NeighbourList`] (a pair weight, say), stored in the list's
/// chunks so that it is filled in parallel and kept from step to step.
#[derive(Debug, Clone, Default)]
pub struct PairValues<T> {
    chunks: Vec<Vec<T>>,
}

impl<T> PairValues<T> {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| c.capacity() * std::mem::size_of::<T>())
            .sum()
    }
}

impl NeighbourList {
    /// Fills `out` with `f(i, j)` for every entry `j` of the list of every query particle `i`,
    /// reusing its storage.
    ///
    /// ```
    /// use mps::model::neighbours::{NeighbourList, PairValues};
    /// use nalgebra::Vector2;
    /// let p = vec![Vector2::new(0.0, 0.0), Vector2::new(0.5, 0.0), Vector2::new(0.9, 0.0)];
    /// let list = NeighbourList::build(&p, 3, 1.0).unwrap();
    /// let mut d = PairValues::default();
    /// list.fill_pairs(&mut d, |i, j| (p[j as usize] - p[i]).norm());
    /// let (js, ds) = list.pairs(&d, 0);
    /// assert_eq!(js, &[1, 2]);
    /// assert_eq!(ds, &[0.5, 0.9]);
    /// ```
    pub fn fill_pairs<T: Send>(&self, out: &mut PairValues<T>, f: impl Fn(usize, u32) -> T + Sync) {
        out.chunks.resize_with(self.chunks.len(), Vec::new);
        out.chunks
            .par_iter_mut()
            .zip(&self.chunks)
            .enumerate()
            .for_each(|(c, (vals, chunk))| {
                vals.clear();
                vals.reserve_exact(chunk.indices.len());
                for k in 0..chunk.offsets.len() - 1 {
                    let i = c * CHUNK + k;
                    let range = chunk.offsets[k] as usize..chunk.offsets[k + 1] as usize;
                    vals.extend(chunk.indices[range].iter().map(|&j| f(i, j)));
                }
            });
    }

    /// The neighbours of query particle `i` and their values in `values` (filled from this
    /// list by [`NeighbourList::fill_pairs`]).
    #[inline]
    pub fn pairs<'a, T>(&'a self, values: &'a PairValues<T>, i: usize) -> (&'a [u32], &'a [T]) {
        let c = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        let range = c.offsets[k] as usize..c.offsets[k + 1] as usize;
        (&c.indices[range.clone()], &values.chunks[i / CHUNK][range])
    }
}

/// Steps the leading `D − 1` coordinates of `s` to the next row of cells of the box `lo..=hi`,
/// in lexicographic order like an odometer; false once every row has been visited.
#[inline]
fn next_row<const D: usize>(s: &mut [usize; D], lo: &[usize; D], hi: &[usize; D]) -> bool {
    for d in (0..D - 1).rev() {
        if s[d] < hi[d] {
            s[d] += 1;
            return true;
        }
        s[d] = lo[d];
    }
    false
}

/// Makes `v` at least `len` long, a sixteenth longer at a time: each growth is one memset,
/// and what is zero-filled beyond the entries (room for a run's candidates) stays small, for
/// storage reserved but never written takes no memory (in 3D the lists are most of it).
#[inline]
fn room(v: &mut Vec<u32>, len: usize) {
    if v.len() < len {
        v.resize(len.max(v.len() + v.len() / 16 + 256), 0);
    }
}

/// The cell grid of a search: the particles counting-sorted into cells, from which
/// [`NeighbourList::fill`] makes the lists.
pub struct Grid<const D: usize> {
    cells: CellGrid<D>,
    radius: f64,
}

impl<const D: usize> Grid<D> {
    /// The cell grid of `positions` for a search up to `radius`: cells half the radius wide,
    /// scanned two deep (in 2D 25 cells of a quarter of the area hold fewer candidates than 9
    /// cells as wide as the radius, about 0.6 times as many).
    pub fn new(positions: &[VecD<D>], radius: f64) -> Result<Self, NeighbourError> {
        assert!(radius > 0.0);
        if let Some(index) = positions
            .par_iter()
            .position_first(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(NeighbourError::NonFinite { index });
        }
        Ok(Grid {
            cells: CellGrid::new(positions, 0.5 * radius)?,
            radius,
        })
    }
}

/// Particles counting-sorted into cubic cells.
struct CellGrid<const D: usize> {
    origin: VecD<D>,
    width: f64,
    dims: [usize; D],
    /// `cell_start[c]..cell_start[c+1]` indexes `sorted` for cell `c`.
    cell_start: Vec<u32>,
    /// Particle indices in cell order (within a cell, by index).
    sorted: Vec<u32>,
    /// Their positions, in the same order.
    position: Vec<VecD<D>>,
}

impl<const D: usize> CellGrid<D> {
    fn new(positions: &[VecD<D>], width: f64) -> Result<Self, NeighbourError> {
        let (lo, hi) = if positions.is_empty() {
            (VecD::<D>::zeros(), VecD::<D>::zeros())
        } else {
            positions
                .par_iter()
                .fold(
                    || {
                        (
                            VecD::<D>::repeat(f64::INFINITY),
                            VecD::<D>::repeat(f64::NEG_INFINITY),
                        )
                    },
                    |(lo, hi), p| (lo.inf(p), hi.sup(p)),
                )
                .reduce(
                    || {
                        (
                            VecD::<D>::repeat(f64::INFINITY),
                            VecD::<D>::repeat(f64::NEG_INFINITY),
                        )
                    },
                    |a, b| (a.0.inf(&b.0), a.1.sup(&b.1)),
                )
        };
        let mut dims = [1usize; D];
        let mut cells = 1.0f64;
        for d in 0..D {
            let n = ((hi[d] - lo[d]) / width).floor() + 1.0;
            cells *= n;
            dims[d] = n as usize;
        }
        if cells > max_grid_cells(positions.len()) {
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
            position: Vec::new(),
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
        grid.position = grid
            .sorted
            .par_iter()
            .map(|&i| positions[i as usize])
            .collect();
        Ok(grid)
    }

    #[inline]
    fn cell_coords(&self, p: &VecD<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for d in 0..D {
            // A cast truncates, which is the floor for the non-negative values kept: without
            // SSE4.1 (the baseline x86-64 target) `floor` is a call into libm.
            let k = (p[d] - self.origin[d]) / self.width;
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

    /// Calls `f` with each run of `sorted` that may hold a particle closer than `r` to `p`, in
    /// the scan's order (rows of cells in lexicographic order, each along the last axis).
    #[inline]
    fn for_each_run(&self, p: &VecD<D>, r: f64, mut f: impl FnMut(std::ops::Range<usize>)) {
        // The cells within reach (3 a side for a wall particle's short radius, up to 5 for the
        // long one), scanned as runs along the last axis. In 3D each run is cut to the
        // sphere's chord through it; in 2D the runs are short and the cut costs more than it
        // saves.
        let (lo, hi) = self.reach(p, r);
        let mut s = lo;
        loop {
            f(if D >= 3 {
                self.run_within(&s, (lo[D - 1], hi[D - 1]), p, r * r)
            } else {
                self.run(&s, hi[D - 1])
            });
            if !next_row(&mut s, &lo, &hi) {
                return;
            }
        }
    }

    /// The cells, per axis from `lo` to `hi` (inclusive), that may hold a particle closer to
    /// `p` than `r` (≤ two cell widths): never more than the two cells either side of `p`'s
    /// own. A margin of a millionth of a cell keeps a neighbour on a cell boundary in; a cell
    /// too many only costs its distance tests, and skipped cells hold no neighbour, so the lists
    /// and their order are those of the full `5^D` scan.
    #[inline]
    fn reach(&self, p: &VecD<D>, r: f64) -> ([usize; D], [usize; D]) {
        let c = self.cell_coords(p);
        let (mut lo, mut hi) = ([0usize; D], [0usize; D]);
        let span = r / self.width;
        for d in 0..D {
            let x = (p[d] - self.origin[d]) / self.width;
            // Truncation of the non-negative values: the floor (see `cell_coords`).
            let a = (x - span - 1e-6).max(0.0) as usize;
            let b = (x + span + 1e-6).max(0.0) as usize;
            lo[d] = a.max(c[d].saturating_sub(2));
            hi[d] = b.min(c[d] + 2).min(self.dims[d] - 1);
            lo[d] = lo[d].min(hi[d]);
        }
        (lo, hi)
    }

    /// The range of `sorted` holding the cells from `s` to `s` with its last coordinate
    /// replaced by `last`: consecutive cells, so one run.
    #[inline]
    fn run(&self, s: &[usize; D], last: usize) -> std::ops::Range<usize> {
        let first = self.linear(s);
        let end = first + (last + 1 - s[D - 1]);
        self.cell_start[first] as usize..self.cell_start[end] as usize
    }

    /// The run of cells at the leading coordinates of `s`, from `span.0` to `span.1` along the
    /// last axis, cut to the cells that may hold a particle closer to `p` than `√r2`: the
    /// run's distance from `p` across the other axes leaves only a chord of the sphere along
    /// it (a run beyond the radius is empty). The cells cut hold no neighbour, and the order
    /// of the rest is kept, so the lists are those of the whole run, from fewer candidates.
    /// A millionth of a cell of margin, as in
    /// [`CellGrid::reach`], keeps a neighbour on a boundary in.
    #[inline]
    fn run_within(
        &self,
        s: &[usize; D],
        span: (usize, usize),
        p: &VecD<D>,
        r2: f64,
    ) -> std::ops::Range<usize> {
        let margin = 1e-6 * self.width;
        let mut across = 0.0;
        for d in 0..D - 1 {
            let lo = self.origin[d] + s[d] as f64 * self.width;
            let gap = (lo - p[d]).max(p[d] - (lo + self.width)).max(0.0) - margin;
            across += gap.max(0.0) * gap.max(0.0);
        }
        if across >= r2 {
            return 0..0;
        }
        let half = (r2 - across).sqrt() + margin;
        let x = p[D - 1] - self.origin[D - 1];
        let first = ((x - half) / self.width).max(0.0) as usize;
        let last = ((x + half) / self.width).max(0.0) as usize;
        let (first, last) = (first.max(span.0), last.min(span.1));
        if first > last {
            return 0..0;
        }
        let mut start = *s;
        start[D - 1] = first;
        self.run(&start, last)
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

    /// The list stored at `r_short` and the lists visited at `radius` of the first `n` of
    /// `pts`, from one fill.
    fn short_and_long<const D: usize>(
        short: &mut NeighbourList,
        pts: &[VecD<D>],
        n: usize,
        radius: f64,
        r_short: f64,
    ) -> Vec<Vec<u32>> {
        let grid = Grid::new(pts, radius).unwrap();
        let mut long = vec![Vec::new(); n];
        short.fill(
            &grid,
            pts,
            n,
            |_| r_short,
            |_| radius,
            |_, near| near.to_vec(),
            &mut long,
        );
        long
    }

    /// The lists a rebuild or a fill reuses give what fresh ones give, whatever they held
    /// before (more particles, fewer, a failed search); a failed search leaves the list empty.
    #[test]
    fn a_rebuild_equals_a_fresh_build() {
        let mut seed = 7;
        let pts: Vec<Vector2<f64>> = (0..3000)
            .map(|_| Vector2::new(lcg(&mut seed) * 3.0, lcg(&mut seed)))
            .collect();
        let fresh = |n: usize| {
            let mut s = NeighbourList::default();
            let l = short_and_long(&mut s, &pts[..n], n, 0.1, 0.05);
            (l, s)
        };
        let same = |a: &NeighbourList, b: &NeighbourList| {
            a.len() == b.len() && (0..a.len()).all(|i| a.of(i) == b.of(i))
        };
        let mut short = NeighbourList::default();
        for n in [3000, 700, 3000, 2999] {
            let long = short_and_long(&mut short, &pts[..n], n, 0.1, 0.05);
            let (l, s) = fresh(n);
            assert!(long == l && same(&short, &s), "{n} particles");
            assert!(short.total() > 0 && long.iter().map(Vec::len).sum::<usize>() > short.total());
        }
        let mut bad = pts.clone();
        bad[5].x = f64::NAN;
        assert!(short.rebuild(&bad, 3000, 0.1, |_| 0.05).is_err());
        assert_eq!((short.len(), short.total()), (0, 0));
        short.rebuild(&pts, 3000, 0.1, |_| 0.05).unwrap();
        assert!(same(&short, &fresh(3000).1));
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Every list is in cell-scan order, (cell of j, j) ascending, the order the sums over
    /// neighbours depend on, whether stored or visited, and a list stored beside a visited
    /// one is the visited one cut at its radius.
    fn lists_are_in_cell_order<const D: usize>() {
        let mut seed = 3;
        let n = 2000;
        let pts: Vec<VecD<D>> = (0..n)
            .map(|_| VecD::<D>::from_fn(|_, _| lcg(&mut seed)))
            .collect();
        // About 90 (2D) or 60 (3D) neighbours in the long list, 18 or 6 in the short one.
        let radius = if D == 2 { 0.12 } else { 0.2 };
        let r_short = 0.45 * radius;
        let r_of = |i: usize| if i % 3 == 0 { 0.5 * radius } else { radius };
        let (mut long, mut short) = (NeighbourList::default(), NeighbourList::default());
        let grid = CellGrid::new(&pts, 0.5 * radius).unwrap();
        let key = |j: u32| (grid.linear(&grid.cell_coords(&pts[j as usize])), j);
        // Two rounds: the second reuses the first's storage and must give the same lists.
        for _ in 0..2 {
            long.rebuild(&pts, n - 7, radius, r_of).unwrap();
            let search = Grid::new(&pts, radius).unwrap();
            let mut visited = vec![Vec::new(); n - 7];
            short.fill(
                &search,
                &pts,
                n - 7,
                |_| r_short,
                r_of,
                |_, near| near.to_vec(),
                &mut visited,
            );
            assert_eq!(long.len(), n - 7);
            for i in 0..n - 7 {
                let mut want: Vec<u32> = (0..n as u32)
                    .filter(|&j| j as usize != i && (pts[j as usize] - pts[i]).norm() < r_of(i))
                    .collect();
                want.sort_by_key(|&j| key(j));
                assert_eq!(long.of(i), &want[..], "particle {i}");
                assert_eq!(visited[i], want, "particle {i}, visited");
                let cut: Vec<u32> = want
                    .iter()
                    .copied()
                    .filter(|&j| (pts[j as usize] - pts[i]).norm() < r_short)
                    .collect();
                assert_eq!(short.of(i), &cut[..], "particle {i}, short");
            }
            assert!(long.total() > 10 * n && short.total() > n);
        }
    }

    #[test]
    fn lists_are_in_cell_order_in_2d() {
        lists_are_in_cell_order::<2>();
    }

    #[test]
    fn lists_are_in_cell_order_in_3d() {
        lists_are_in_cell_order::<3>();
    }
}
