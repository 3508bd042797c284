//! The particles: structure-of-arrays storage that the time step reads and writes.
//!
//! Rust owns these arrays. Every stage of the step is a function of the particles it is given:
//! on one process that is all of them; under MPI it will be the rank's own particles followed by
//! its halo (copies of the neighbours' particles within the largest radius), with stages writing
//! only the owned ones. `n_owned` marks that split.

use nalgebra::SVector;

/// A point or vector in `D` dimensions.
pub type VecD<const D: usize> = SVector<f64, D>;

/// What a particle is, and so which equations it takes part in.
///
/// The integer codes are those written to VTK's `particle_type` array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Moves with the flow; its pressure is solved. Code 0.
    Fluid = 0,
    /// Fixed; its pressure is solved so that fluid is pushed back from the wall. Code 1.
    Wall = 1,
    /// Fixed; completes the number density of the wall particles but carries no pressure. Code 2.
    Dummy = 2,
}

impl Kind {
    /// The code written to VTK files and checkpoints.
    pub fn code(self) -> i32 {
        self as i32
    }

    /// The kind of a code, if it is one.
    pub fn from_code(c: i32) -> Option<Kind> {
        match c {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Wall),
            2 => Some(Kind::Dummy),
            _ => None,
        }
    }

    /// Whether the particle carries a pressure (fluid and wall).
    #[inline]
    pub fn has_pressure(self) -> bool {
        self != Kind::Dummy
    }
}

/// The particle arrays. All have the same length; entries `0..n_owned` are owned, the rest halo.
#[derive(Debug, Clone, PartialEq)]
pub struct Particles<const D: usize> {
    /// Positions r, m.
    pub position: Vec<VecD<D>>,
    /// Velocities u, m/s.
    pub velocity: Vec<VecD<D>>,
    /// Pressures p, Pa.
    pub pressure: Vec<f64>,
    /// What each particle is.
    pub kind: Vec<Kind>,
    /// A number that stays with a particle for its life (its index in the initial lattice).
    pub id: Vec<u32>,
    /// The first `n_owned` particles are owned; the others are a halo (none on one process).
    pub n_owned: usize,
}

impl<const D: usize> Particles<D> {
    /// No particles.
    pub fn new() -> Self {
        Particles {
            position: Vec::new(),
            velocity: Vec::new(),
            pressure: Vec::new(),
            kind: Vec::new(),
            id: Vec::new(),
            n_owned: 0,
        }
    }

    /// Adds an owned particle at rest with zero pressure.
    pub fn push(&mut self, position: VecD<D>, kind: Kind) {
        debug_assert_eq!(
            self.n_owned,
            self.len(),
            "owned particles come before the halo"
        );
        self.id.push(self.position.len() as u32);
        self.position.push(position);
        self.velocity.push(VecD::<D>::zeros());
        self.pressure.push(0.0);
        self.kind.push(kind);
        self.n_owned += 1;
    }

    /// Number of particles, halo included.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Keeps the owned particles for which `keep(index)` holds, in order (a halo is dropped: it
    /// is rebuilt from the owners).
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let idx: Vec<usize> = (0..self.n_owned).filter(|&i| keep(i)).collect();
        self.position = idx.iter().map(|&i| self.position[i]).collect();
        self.velocity = idx.iter().map(|&i| self.velocity[i]).collect();
        self.pressure = idx.iter().map(|&i| self.pressure[i]).collect();
        self.kind = idx.iter().map(|&i| self.kind[i]).collect();
        self.id = idx.iter().map(|&i| self.id[i]).collect();
        self.n_owned = idx.len();
    }

    /// Drops the halo, keeping the owned particles.
    pub fn drop_halo(&mut self) {
        let n = self.n_owned;
        self.position.truncate(n);
        self.velocity.truncate(n);
        self.pressure.truncate(n);
        self.kind.truncate(n);
        self.id.truncate(n);
    }

    /// Number of particles of a kind (owned only).
    pub fn count(&self, kind: Kind) -> usize {
        self.kind[..self.n_owned]
            .iter()
            .filter(|&&k| k == kind)
            .count()
    }
}

impl<const D: usize> Default for Particles<D> {
    fn default() -> Self {
        Self::new()
    }
}
