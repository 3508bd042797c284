//! The decomposition of a run over MPI ranks: each rank owns the particles of a slab of space
//! along one axis (chosen by a cost model of the step, [`axis`]), keeps copies of its
//! neighbours' particles near its slab (the halo), refreshes them between the stages of the
//! step, hands particles that cross into another slab to their new owner after every step, and
//! moves the cuts when the work has drifted apart. [`Decomposition`] is the step's [`Exchange`] under MPI.
//!
//! # Communication
//!
//! Through the `mpi` crate (rsmpi 0.8) over the Open MPI that PETSc is built on and has
//! initialised: `SimpleCommunicator::world()` is MPI_COMM_WORLD, which is PETSc's
//! communicator too (PETSc is initialised without a communicator of its own), so there is one
//! MPI in the process, and rsmpi never initialises or finalises it (PETSc does). rsmpi rather
//! than PETSc's PetscSF or VecScatter: the halo moves whole particles (positions, velocities,
//! kinds, ids) of a layout that changes every step, which rsmpi's safe collectives on Rust
//! slices carry as they are, where a PetscSF would need a graph and a unit built per step
//! through `unsafe` code, and the crate root keeps `unsafe` to `src/petsc/`.
//!
//! Every exchange is one `MPI_Alltoallv` on the world communicator (counts first, by an
//! `MPI_Alltoall`): with slabs, a rank sends to its one or two neighbours and zero counts to
//! the others. At a few hundred ranks and more, point-to-point messages to the neighbours alone
//! would scale better (see docs/scaling.md).
//!
//! # The halo
//!
//! With slab r = [c_{r−1}, c_r) along axis a and the search radius R (the largest operator
//! radius plus the neighbour skin), rank r's halo is every particle of another rank whose
//! coordinate lies in [c_{r−1} − R, c_r + R): every particle within R of an owned one, so every
//! neighbour list of an owned particle is whole. The halo is chosen once per step, at the
//! positions the neighbour search uses, and refreshed, particle for particle in the same
//! order, whenever a stage needs its neighbours' newer values (u* and r* after the explicit
//! part and the collisions, the unknowns' numbers in the PPE, p after the solve).
//!
//! # Work and balance
//!
//! A particle's work ([`Work`]) follows what the step does with it. A fluid particle is
//! searched out to the viscous radius r_f and runs the explicit part; a wall particle is
//! searched only out to the pressure radius r_p; both have a PPE row, which costs alike for
//! both; a dummy particle only takes its place in the cell grid. Pair work grows with the
//! searched volume, so a wall particle counts (r_p/r_f)^D of a fluid one. Fixed weights that
//! ignore the radii overweight the walls in 3D, where the lists are long: a rank with much
//! wall then gets too little fluid, its neighbours too much, and it waits for them in every
//! stage and in every iteration of the solve (docs/performance.md has the figures). The slabs
//! are cut to equal work ([`slabs::balanced_cuts`]) at the start, and again whenever the
//! largest rank's work exceeds the mean by more than [`REBALANCE`].
//!
//! Equal work in all is not equal work in each stage: the pressure rows weigh a wall particle
//! as much as a fluid one. Slabs along a dam break's length give one rank the column and the
//! other the walls, and each waits for the other in turn, stage by stage. So the axis is the
//! one across gravity whose slabs a cost model of the stages finds quickest ([`axis`]): across
//! the width of a 3D tank, where every rank gets a like share of fluid and walls.

pub mod axis;
pub mod slabs;

use std::time::Instant;

use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;

use crate::model::particles::{Kind, Particles, VecD};
use crate::model::Model;
use crate::step::exchange::Exchange;
use crate::step::sparse::Index;

/// The work of a dummy particle, relative to a fluid particle's: its place in the cell grid.
pub const DUMMY_WORK: f64 = 0.02;
/// The imbalance (largest work over the mean, less 1) beyond which the slabs are cut anew.
pub const REBALANCE: f64 = 0.1;

/// The work of a particle of each kind, relative to a fluid particle's (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// A wall particle's.
    pub wall: f64,
    /// A dummy particle's.
    pub dummy: f64,
}

impl Work {
    /// The work of each kind for `model`'s radii: a wall particle's is s = (r_p/r_f)^D, the
    /// share of a fluid particle's neighbour list that its own list is.
    ///
    /// ```
    /// use mps::case::Case;
    /// use mps::domain::Work;
    /// use mps::model::Model;
    /// let case = Case::from_file("cases/dam_break_3d.toml".as_ref()).unwrap();
    /// let model = Model::<3>::new(&case);
    /// let w = Work::of(&model);
    /// // r_f = 4 l0 (viscosity); r_p = 2.35 l0: the surface rule's 2.1 l0 and the skin.
    /// assert!((model.pressure_search_radius / model.l0 - 2.35).abs() < 1e-12);
    /// assert!((w.wall - (2.35f64 / 4.0).powi(3)).abs() < 1e-12);
    /// assert!(w.dummy < w.wall && w.wall < 1.0);
    /// ```
    pub fn of<const D: usize>(model: &Model<D>) -> Work {
        let fluid_radius = model.viscous.re.max(model.pressure_search_radius);
        Work {
            wall: (model.pressure_search_radius / fluid_radius).powi(D as i32),
            dummy: DUMMY_WORK,
        }
    }

    /// The work of a particle of `kind`.
    pub fn of_kind(&self, kind: Kind) -> f64 {
        match kind {
            Kind::Fluid => 1.0,
            Kind::Wall => self.wall,
            Kind::Dummy => self.dummy,
        }
    }
}

/// This rank's part of a run over MPI ranks: see the module documentation.
pub struct Decomposition {
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
    /// The axis of the slabs.
    axis: usize,
    /// The axes [`Exchange::adopt`] may choose among (one: the axis asked for).
    candidates: Vec<usize>,
    /// The search radius R, m: the halo's width.
    halo_width: f64,
    /// The work of each kind of particle.
    work: Work,
    /// `size − 1` cuts along the axis (see [`slabs`]).
    cuts: Vec<f64>,
    /// The owned particles each rank gets as its halo, by index.
    send: Vec<Vec<u32>>,
    /// Halo particles from each rank.
    recv: Vec<usize>,
    n_owned: usize,
    /// Times the slabs were cut anew.
    rebalances: u64,
    /// Cuts for the next [`Exchange::adopt`] to take (a checkpoint's), instead of cutting.
    reuse: Option<Vec<f64>>,
    seconds: f64,
}

impl std::fmt::Debug for Decomposition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decomposition")
            .field("rank", &self.rank)
            .field("size", &self.size)
            .field("axis", &self.axis)
            .field("cuts", &self.cuts)
            .finish()
    }
}

/// Counts and displacements of an all-to-all, as MPI takes them.
fn displacements(counts: &[i32]) -> Vec<i32> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let d = *at;
            *at += c;
            Some(d)
        })
        .collect()
}

impl Decomposition {
    /// The decomposition of a run of `model` over the ranks of MPI_COMM_WORLD (MPI must be
    /// initialised, by PETSc), in slabs along `axis`, or, with `None`, along the axis across
    /// gravity that [`axis::best_axis`] finds quickest for the particles first adopted; with a
    /// halo as wide as the model's search radius.
    pub fn new<const D: usize>(axis: Option<usize>, model: &Model<D>) -> Decomposition {
        let world = SimpleCommunicator::world();
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        let candidates = match axis {
            Some(a) => vec![a.min(D - 1)],
            None => axis::across_gravity(&model.gravity),
        };
        Decomposition {
            world,
            rank,
            size,
            axis: candidates[0],
            candidates,
            halo_width: model.search_radius,
            work: Work::of(model),
            cuts: vec![f64::INFINITY; size.saturating_sub(1)],
            send: vec![Vec::new(); size],
            recv: vec![0; size],
            n_owned: 0,
            rebalances: 0,
            reuse: None,
            seconds: 0.0,
        }
    }

    /// The cuts along the axis.
    pub fn cuts(&self) -> &[f64] {
        &self.cuts
    }

    /// Times the slabs were cut anew after the first cut.
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// The whole world's `f64` all-to-all: `send` holds the items for rank 0, then rank 1...,
    /// `counts[q]` of them for rank q; returns what every rank sent here, in rank order, and
    /// how many from each.
    fn all_to_all<T: Equivalence + Copy + Default>(
        &self,
        send: &[T],
        counts: &[i32],
    ) -> (Vec<T>, Vec<i32>) {
        let mut recv_counts = vec![0i32; self.size];
        self.world.all_to_all_into(counts, &mut recv_counts[..]);
        let total: i32 = recv_counts.iter().sum();
        let mut recv = vec![T::default(); total as usize];
        let sd = displacements(counts);
        let rd = displacements(&recv_counts);
        {
            let out = Partition::new(send, counts, &sd[..]);
            let mut into = PartitionMut::new(&mut recv[..], &recv_counts[..], &rd[..]);
            self.world.all_to_all_varcount_into(&out, &mut into);
        }
        (recv, recv_counts)
    }

    /// The halo's values of a per-particle array of `width` items a particle, packed by `get`
    /// at the owners and stored by `set` here.
    fn refresh<T: Equivalence + Copy + Default>(
        &mut self,
        width: usize,
        get: impl Fn(usize, &mut Vec<T>),
        mut set: impl FnMut(usize, &[T]),
    ) {
        let t = Instant::now();
        let mut buf = Vec::new();
        let mut counts = vec![0i32; self.size];
        for (q, idx) in self.send.iter().enumerate() {
            for &i in idx {
                get(i as usize, &mut buf);
            }
            counts[q] = (idx.len() * width) as i32;
        }
        let (got, _) = self.all_to_all(&buf, &counts);
        for (k, chunk) in got.chunks_exact(width.max(1)).enumerate() {
            set(self.n_owned + k, chunk);
        }
        self.seconds += t.elapsed().as_secs_f64();
    }

    /// The work of every rank.
    fn works<const D: usize>(&self, p: &Particles<D>) -> Vec<f64> {
        let mine: f64 = p.kind[..p.n_owned]
            .iter()
            .map(|&k| self.work.of_kind(k))
            .sum();
        let mut all = vec![0.0; self.size];
        self.world.all_gather_into(&mine, &mut all[..]);
        all
    }

    /// The owned particles as (coordinate along the axis, work), and the coordinates'
    /// extent (lo, hi) (infinite and empty with no particle).
    fn points<const D: usize>(&self, p: &Particles<D>) -> (Vec<(f64, f64)>, (f64, f64)) {
        let a = self.axis;
        let points: Vec<(f64, f64)> = (0..p.n_owned)
            .map(|i| (p.position[i][a], self.work.of_kind(p.kind[i])))
            .collect();
        let extent = extent(points.iter().map(|x| x.0));
        (points, extent)
    }

    /// New cuts for the owned particles of every rank.
    fn cut<const D: usize>(&mut self, p: &Particles<D>) {
        let (points, (lo, hi)) = self.points(p);
        let (mut glo, mut ghi) = (0.0, 0.0);
        self.world
            .all_reduce_into(&lo, &mut glo, mpi::collective::SystemOperation::min());
        self.world
            .all_reduce_into(&hi, &mut ghi, mpi::collective::SystemOperation::max());
        let world = &self.world;
        self.cuts = slabs::balanced_cuts(&points, self.size, (glo, ghi), &mut |h| {
            let mine = h.to_vec();
            world.all_reduce_into(&mine[..], h, mpi::collective::SystemOperation::sum());
        });
    }

    /// Moves every owned particle to the owner of its coordinate; the owned particles end in
    /// the order of their ids.
    fn migrate<const D: usize>(
        &mut self,
        p: &mut Particles<D>,
        number_density: &mut Vec<f64>,
        free_surface: &mut Vec<bool>,
    ) {
        const EXTRA: usize = 5; // pressure, id, kind, number density, free surface
        let width = 2 * D + EXTRA;
        let n = p.n_owned;
        number_density.resize(n, 0.0);
        free_surface.resize(n, false);
        let dest: Vec<usize> = (0..n)
            .map(|i| slabs::owner(&self.cuts, p.position[i][self.axis]))
            .collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| dest[i]);
        let mut counts = vec![0i32; self.size];
        let mut buf = Vec::with_capacity(n * width);
        for &i in &order {
            counts[dest[i]] += width as i32;
            buf.extend_from_slice(p.position[i].as_slice());
            buf.extend_from_slice(p.velocity[i].as_slice());
            buf.extend_from_slice(&[
                p.pressure[i],
                f64::from(p.id[i]),
                f64::from(p.kind[i].code()),
                number_density[i],
                f64::from(u8::from(free_surface[i])),
            ]);
        }
        let (got, _) = self.all_to_all(&buf, &counts);
        let mut records: Vec<&[f64]> = got.chunks_exact(width).collect();
        records.sort_by(|a, b| a[2 * D + 1].total_cmp(&b[2 * D + 1]));
        let m = records.len();
        let mut q = Particles::<D>::new();
        q.position.reserve(m);
        number_density.clear();
        free_surface.clear();
        for r in records {
            q.position.push(VecD::<D>::from_column_slice(&r[..D]));
            q.velocity.push(VecD::<D>::from_column_slice(&r[D..2 * D]));
            q.pressure.push(r[2 * D]);
            q.id.push(r[2 * D + 1] as u32);
            q.kind
                .push(Kind::from_code(r[2 * D + 2] as i32).unwrap_or(Kind::Dummy));
            number_density.push(r[2 * D + 3]);
            free_surface.push(r[2 * D + 4] != 0.0);
        }
        q.n_owned = m;
        *p = q;
    }

    /// Chooses the halo of every rank and appends this rank's to `p`.
    ///
    /// Rank q's halo is every particle of another rank within R of q's owned extent
    /// [lo_q, hi_q] along the axis (not of its slab: between migrations a particle may have
    /// crossed its slab's cut and still be owned by q), so every neighbour list of an owned
    /// particle is whole whichever rank owns it.
    fn build_halo<const D: usize>(&mut self, p: &mut Particles<D>) {
        let (a, w) = (self.axis, self.halo_width);
        for s in &mut self.send {
            s.clear();
        }
        let x = |i: usize| p.position[i][a];
        let (lo, hi) = extent((0..p.n_owned).map(x));
        let mut extents = vec![0.0; 2 * self.size];
        self.world.all_gather_into(&[lo, hi][..], &mut extents[..]);
        // How far any rank's particles have strayed beyond its slab: candidates are the ranks
        // whose slabs lie within R plus that of a particle, then tested on their extents.
        let slab = |q: usize| {
            let below = if q == 0 {
                f64::NEG_INFINITY
            } else {
                self.cuts[q - 1]
            };
            let above = self.cuts.get(q).copied().unwrap_or(f64::INFINITY);
            (below, above)
        };
        let stray = (0..self.size)
            .filter(|&q| extents[2 * q] <= extents[2 * q + 1])
            .map(|q| {
                let (below, above) = slab(q);
                (below - extents[2 * q])
                    .max(extents[2 * q + 1] - above)
                    .max(0.0)
            })
            .fold(0.0, f64::max);
        for i in 0..p.n_owned {
            let xi = x(i);
            for q in slabs::reaching(&self.cuts, xi, w + stray) {
                let (lo_q, hi_q) = (extents[2 * q], extents[2 * q + 1]);
                if q != self.rank && lo_q - w <= xi && xi <= hi_q + w {
                    self.send[q].push(i as u32);
                }
            }
        }
        const EXTRA: usize = 3; // pressure, id, kind
        let width = 2 * D + EXTRA;
        let mut buf = Vec::new();
        let mut counts = vec![0i32; self.size];
        for (q, idx) in self.send.iter().enumerate() {
            for &i in idx {
                let i = i as usize;
                buf.extend_from_slice(p.position[i].as_slice());
                buf.extend_from_slice(p.velocity[i].as_slice());
                buf.extend_from_slice(&[
                    p.pressure[i],
                    f64::from(p.id[i]),
                    f64::from(p.kind[i].code()),
                ]);
            }
            counts[q] = (idx.len() * width) as i32;
        }
        let (got, recv_counts) = self.all_to_all(&buf, &counts);
        self.recv = recv_counts.iter().map(|&c| c as usize / width).collect();
        self.n_owned = p.n_owned;
        for r in got.chunks_exact(width) {
            p.position.push(VecD::<D>::from_column_slice(&r[..D]));
            p.velocity.push(VecD::<D>::from_column_slice(&r[D..2 * D]));
            p.pressure.push(r[2 * D]);
            p.id.push(r[2 * D + 1] as u32);
            p.kind
                .push(Kind::from_code(r[2 * D + 2] as i32).unwrap_or(Kind::Dummy));
        }
    }

    /// The halo's length.
    fn halo_len(&self) -> usize {
        self.recv.iter().sum()
    }
}

impl<const D: usize> Exchange<D> for Decomposition {
    fn rank(&self) -> usize {
        self.rank
    }

    fn ranks(&self) -> usize {
        self.size
    }

    fn refresh_f64(&mut self, values: &mut [f64]) {
        debug_assert_eq!(values.len(), self.n_owned + self.halo_len());
        let src: Vec<f64> = values[..self.n_owned].to_vec();
        self.refresh(1, |i, b| b.push(src[i]), |k, x| values[k] = x[0]);
    }

    fn refresh_vectors(&mut self, values: &mut [VecD<D>]) {
        debug_assert_eq!(values.len(), self.n_owned + self.halo_len());
        let src: Vec<VecD<D>> = values[..self.n_owned].to_vec();
        self.refresh(
            D,
            |i, b| b.extend_from_slice(src[i].as_slice()),
            |k, x| values[k] = VecD::<D>::from_column_slice(x),
        );
    }

    fn refresh_flags(&mut self, values: &mut [bool]) {
        debug_assert_eq!(values.len(), self.n_owned + self.halo_len());
        let src: Vec<bool> = values[..self.n_owned].to_vec();
        self.refresh(
            1,
            |i, b| b.push(u8::from(src[i])),
            |k, x| values[k] = x[0] != 0,
        );
    }

    fn refresh_indices(&mut self, values: &mut [Index]) {
        debug_assert_eq!(values.len(), self.n_owned + self.halo_len());
        let src: Vec<Index> = values[..self.n_owned].to_vec();
        self.refresh(1, |i, b| b.push(src[i]), |k, x| values[k] = x[0]);
    }

    fn max(&mut self, x: f64) -> f64 {
        let t = Instant::now();
        let mut y = 0.0;
        self.world
            .all_reduce_into(&x, &mut y, mpi::collective::SystemOperation::max());
        self.seconds += t.elapsed().as_secs_f64();
        y
    }

    fn sum(&mut self, x: u64) -> u64 {
        let t = Instant::now();
        let mut y = 0u64;
        self.world
            .all_reduce_into(&x, &mut y, mpi::collective::SystemOperation::sum());
        self.seconds += t.elapsed().as_secs_f64();
        y
    }

    fn sum_f64s(&mut self, values: &mut [f64]) {
        let t = Instant::now();
        let mine = values.to_vec();
        self.world
            .all_reduce_into(&mine[..], values, mpi::collective::SystemOperation::sum());
        self.seconds += t.elapsed().as_secs_f64();
    }

    fn offset(&mut self, count: usize) -> (usize, usize) {
        let t = Instant::now();
        let mut all = vec![0u64; self.size];
        self.world.all_gather_into(&(count as u64), &mut all[..]);
        self.seconds += t.elapsed().as_secs_f64();
        let first: u64 = all[..self.rank].iter().sum();
        (first as usize, all.iter().sum::<u64>() as usize)
    }

    fn agree(&mut self, failure: Option<String>) -> Result<(), (usize, String)> {
        let t = Instant::now();
        let mut failed = vec![0u8; self.size];
        self.world
            .all_gather_into(&u8::from(failure.is_some()), &mut failed[..]);
        let result = match failed.iter().position(|&f| f != 0) {
            None => Ok(()),
            Some(r) => {
                // The lowest failing rank's message, to every rank.
                let text = failure.unwrap_or_default().into_bytes();
                let mut len = text.len() as u64;
                let root = self.world.process_at_rank(r as i32);
                root.broadcast_into(&mut len);
                let mut bytes = if r == self.rank {
                    text
                } else {
                    vec![0u8; len as usize]
                };
                root.broadcast_into(&mut bytes[..]);
                Err((r, String::from_utf8_lossy(&bytes).into_owned()))
            }
        };
        self.seconds += t.elapsed().as_secs_f64();
        result
    }

    fn gather_f64(&mut self, values: &[f64]) -> Vec<f64> {
        gather(&self.world, self.rank, values)
    }

    fn gather_i64(&mut self, values: &[i64]) -> Vec<i64> {
        gather(&self.world, self.rank, values)
    }

    fn adopt(
        &mut self,
        particles: &mut Particles<D>,
        number_density: &mut Vec<f64>,
        free_surface: &mut Vec<bool>,
    ) {
        let t = Instant::now();
        particles.drop_halo();
        // Every rank holds every particle: each chooses and cuts alike (no histogram needs
        // adding up) and keeps its own slab.
        let reused = self.reuse.take();
        self.axis = match &reused {
            Some(layout) => layout[0] as usize,
            None if self.candidates.len() > 1 => axis::best_axis(
                particles,
                self.size,
                &self.candidates,
                &self.work,
                self.halo_width,
            ),
            None => self.candidates[0],
        };
        let (points, (lo, hi)) = self.points(particles);
        self.cuts = match reused {
            Some(layout) => layout[1..].to_vec(),
            None => slabs::balanced_cuts(&points, self.size, (lo, hi), &mut |_| ()),
        };
        let mine: Vec<bool> = points
            .iter()
            .map(|p| slabs::owner(&self.cuts, p.0) == self.rank)
            .collect();
        number_density.resize(particles.n_owned, 0.0);
        free_surface.resize(particles.n_owned, false);
        *number_density = keep(number_density, &mine);
        *free_surface = keep(free_surface, &mine);
        particles.retain(|i| mine[i]);
        self.build_halo(particles);
        self.seconds += t.elapsed().as_secs_f64();
    }

    fn redistribute(
        &mut self,
        particles: &mut Particles<D>,
        number_density: &mut Vec<f64>,
        free_surface: &mut Vec<bool>,
        migrate: bool,
    ) {
        let t = Instant::now();
        particles.drop_halo();
        if migrate {
            let works = self.works(particles);
            let mean = works.iter().sum::<f64>() / self.size as f64;
            let max = works.iter().cloned().fold(0.0, f64::max);
            if max > (1.0 + REBALANCE) * mean {
                self.cut(particles);
                self.rebalances += 1;
            }
            self.migrate(particles, number_density, free_surface);
        }
        self.build_halo(particles);
        self.seconds += t.elapsed().as_secs_f64();
    }

    /// The axis, then the cuts.
    fn layout(&self) -> Vec<f64> {
        std::iter::once(self.axis as f64)
            .chain(self.cuts.iter().copied())
            .collect()
    }

    /// Taken when it has this rank count's cuts, along an axis this run may cut along.
    fn reuse_layout(&mut self, layout: &[f64]) {
        let fits = layout.len() == self.size
            && self.candidates.iter().any(|&a| a as f64 == layout[0])
            && layout[1..].windows(2).all(|w| w[0] <= w[1])
            && layout.iter().all(|c| !c.is_nan());
        self.reuse = fits.then(|| layout.to_vec());
    }

    fn take_seconds(&mut self) -> f64 {
        std::mem::take(&mut self.seconds)
    }
}

/// The least and the greatest of `xs` (infinite and empty when there are none).
fn extent(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    })
}

/// The entries of `v` where `mine` holds.
fn keep<T: Copy>(v: &[T], mine: &[bool]) -> Vec<T> {
    v.iter()
        .zip(mine)
        .filter(|(_, &m)| m)
        .map(|(&x, _)| x)
        .collect()
}

/// Every rank's `values`, concatenated in rank order, on rank 0 (empty elsewhere).
fn gather<T: Equivalence + Copy + Default>(
    world: &SimpleCommunicator,
    rank: usize,
    values: &[T],
) -> Vec<T> {
    let root = world.process_at_rank(0);
    let n = values.len() as i32;
    if rank == 0 {
        let mut counts = vec![0i32; world.size() as usize];
        root.gather_into_root(&n, &mut counts[..]);
        let displs = displacements(&counts);
        let mut out = vec![T::default(); counts.iter().sum::<i32>() as usize];
        {
            let mut into = PartitionMut::new(&mut out[..], &counts[..], &displs[..]);
            root.gather_varcount_into_root(values, &mut into);
        }
        out
    } else {
        root.gather_into(&n);
        root.gather_varcount_into(values);
        Vec::new()
    }
}

/// Makes a panic on any rank end the whole job (`MPI_Abort`), rather than leave the other
/// ranks waiting in a collective for a rank that is gone. The panic's message is printed
/// first, as usual.
pub fn abort_on_panic() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        default(info);
        let world = SimpleCommunicator::world();
        eprintln!("rank {}: panicked; aborting every rank", world.rank());
        world.abort(101);
    }));
}
