//! The step's one hook into a decomposed run: [`Exchange`], through which a rank refreshes its
//! halo between stages, reduces what is global (Δt, counts, maxima), numbers its unknowns
//! after those of the ranks before it, agrees with the others on failure, and hands particles
//! that crossed into another rank's part to their new owner.
//!
//! The stages themselves never communicate: each is a function of the particles given (owned,
//! then halo) and writes only the owned ones. [`Simulation::step`](super::Simulation::step)
//! calls the hook between them. On one process it is [`Serial`], where every call is the
//! identity, so that a serial run does exactly the arithmetic it did before there was a hook.
//! The MPI implementation is `crate::domain::Decomposition`.

use crate::model::particles::{Particles, VecD};
use crate::step::sparse::Index;

/// A rank's view of the other ranks, as the step needs it. Every method is collective: every
/// rank calls it, in the same order, or the run hangs.
pub trait Exchange<const D: usize> {
    /// This rank, 0-based.
    fn rank(&self) -> usize;

    /// Number of ranks.
    fn ranks(&self) -> usize;

    /// Overwrites the halo entries `n_owned..` of a per-particle array with the owners' values.
    fn refresh_f64(&mut self, values: &mut [f64]);

    /// [`Exchange::refresh_f64`] for vectors.
    fn refresh_vectors(&mut self, values: &mut [VecD<D>]);

    /// [`Exchange::refresh_f64`] for flags.
    fn refresh_flags(&mut self, values: &mut [bool]);

    /// [`Exchange::refresh_f64`] for indices (the unknowns' global numbers, −1 for none).
    fn refresh_indices(&mut self, values: &mut [Index]);

    /// The largest `x` of every rank.
    fn max(&mut self, x: f64) -> f64;

    /// The sum of `x` over the ranks.
    fn sum(&mut self, x: u64) -> u64;

    /// Element by element, the sum of `values` over the ranks (every rank gets it).
    fn sum_f64s(&mut self, values: &mut [f64]);

    /// Whether `x` holds on any rank.
    fn any(&mut self, x: bool) -> bool {
        self.sum(u64::from(x)) > 0
    }

    /// `(first, total)`: this rank's first global index when every rank numbers `count` items
    /// after those of the ranks before it (an exclusive prefix sum), and the count of all.
    fn offset(&mut self, count: usize) -> (usize, usize);

    /// `Ok` when no rank failed; else the lowest failing rank and its error's message (its own
    /// on that rank, so that it keeps its error).
    fn agree(&mut self, failure: Option<String>) -> Result<(), (usize, String)>;

    /// The concatenation, in rank order, of every rank's `values` on rank 0 (empty elsewhere).
    fn gather_f64(&mut self, values: &[f64]) -> Vec<f64>;

    /// [`Exchange::gather_f64`] for integers.
    fn gather_i64(&mut self, values: &[i64]) -> Vec<i64>;

    /// At the start: every rank is given every particle (the same ones, without a halo), and
    /// keeps those of its own part, with its halo. The identity on one process.
    fn adopt(
        &mut self,
        particles: &mut Particles<D>,
        number_density: &mut Vec<f64>,
        free_surface: &mut Vec<bool>,
    ) {
        self.redistribute(particles, number_density, free_surface, true);
    }

    /// After a step: with `migrate`, every owned particle that is now in another rank's part
    /// moves there (with its `number_density` and `free_surface`, which are per owned
    /// particle) and the parts are rebalanced when their work has drifted apart; in any case
    /// the halo is rebuilt for the next step. Without `migrate` every rank keeps its particles
    /// and so its pressure unknowns, whose count a kept preconditioner needs unchanged.
    /// On entry `particles` holds no halo (`n_owned == len()`).
    fn redistribute(
        &mut self,
        particles: &mut Particles<D>,
        number_density: &mut Vec<f64>,
        free_surface: &mut Vec<bool>,
        migrate: bool,
    );

    /// The layout of the parts (the cuts of the slabs; none on one process), for a checkpoint
    /// to keep: resumed on as many ranks, the run takes up the same parts and so continues
    /// bit for bit.
    fn layout(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Asks the next [`Exchange::adopt`] to use `layout` (from a checkpoint), if it fits this
    /// number of ranks, instead of cutting anew.
    fn reuse_layout(&mut self, _layout: &[f64]) {}

    /// Seconds spent communicating since the last call (then reset).
    fn take_seconds(&mut self) -> f64 {
        0.0
    }
}

/// One process: no halo, nothing to reduce, every call the identity.
#[derive(Debug, Clone, Copy, Default)]
pub struct Serial;

impl<const D: usize> Exchange<D> for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn ranks(&self) -> usize {
        1
    }
    fn refresh_f64(&mut self, _: &mut [f64]) {}
    fn refresh_vectors(&mut self, _: &mut [VecD<D>]) {}
    fn refresh_flags(&mut self, _: &mut [bool]) {}
    fn refresh_indices(&mut self, _: &mut [Index]) {}
    fn max(&mut self, x: f64) -> f64 {
        x
    }
    fn sum(&mut self, x: u64) -> u64 {
        x
    }
    fn sum_f64s(&mut self, _: &mut [f64]) {}
    fn offset(&mut self, count: usize) -> (usize, usize) {
        (0, count)
    }
    fn agree(&mut self, failure: Option<String>) -> Result<(), (usize, String)> {
        failure.map_or(Ok(()), |m| Err((0, m)))
    }
    fn gather_f64(&mut self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }
    fn gather_i64(&mut self, values: &[i64]) -> Vec<i64> {
        values.to_vec()
    }
    fn redistribute(&mut self, _: &mut Particles<D>, _: &mut Vec<f64>, _: &mut Vec<bool>, _: bool) {
    }
}
