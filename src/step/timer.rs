//! Wall time per phase of the step, counted in one place so that the end-of-run summary, the run
//! record and the benchmarks report the same numbers.

use serde::Serialize;
use std::time::Instant;

/// The phases of a time step, in the order the step runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The neighbour search's cell grid.
    NeighbourSearch,
    /// Viscosity and gravity, u* and r*, in the walk over the grid that also fills the
    /// pressure operators' neighbour lists.
    Explicit,
    /// The collision model.
    Collision,
    /// Number density and free surface.
    NumberDensity,
    /// Building the pressure matrix and source in Rust.
    Assembly,
    /// PETSc: matrix creation and preconditioner set-up.
    SolverSetup,
    /// PETSc: the Krylov iterations.
    Solve,
    /// Pressure gradient, velocity and position correction.
    Correction,
    /// MPI: halo refreshes, reductions, migration and rebalancing (0 on one process).
    Communication,
    /// Writing results.
    Output,
}

impl Phase {
    /// Every phase.
    pub const ALL: [Phase; 10] = [
        Phase::NeighbourSearch,
        Phase::Explicit,
        Phase::Collision,
        Phase::NumberDensity,
        Phase::Assembly,
        Phase::SolverSetup,
        Phase::Solve,
        Phase::Correction,
        Phase::Communication,
        Phase::Output,
    ];

    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::NeighbourSearch => "neighbour_search",
            Phase::Explicit => "explicit",
            Phase::Collision => "collision",
            Phase::NumberDensity => "number_density",
            Phase::Assembly => "assembly",
            Phase::SolverSetup => "solver_setup",
            Phase::Solve => "solve",
            Phase::Correction => "correction",
            Phase::Communication => "communication",
            Phase::Output => "output",
        }
    }
}

/// Seconds spent in each phase.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timers {
    seconds: [f64; 10],
}

impl Timers {
    /// Runs `f`, adding its wall time to `phase`.
    #[inline]
    pub fn time<T>(&mut self, phase: Phase, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        self.add(phase, t.elapsed().as_secs_f64());
        out
    }

    /// Adds seconds to a phase.
    pub fn add(&mut self, phase: Phase, seconds: f64) {
        self.seconds[phase as usize] += seconds;
    }

    /// Seconds in a phase.
    pub fn get(&self, phase: Phase) -> f64 {
        self.seconds[phase as usize]
    }

    /// Seconds in all phases.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// Adds another set of timers to this one.
    pub fn merge(&mut self, other: &Timers) {
        for (a, b) in self.seconds.iter_mut().zip(other.seconds) {
            *a += b;
        }
    }

    /// Removes another set of timers from this one (what was spent before a given moment).
    pub fn subtract(&mut self, other: &Timers) {
        for (a, b) in self.seconds.iter_mut().zip(other.seconds) {
            *a -= b;
        }
    }

    /// (name, seconds) for every phase.
    pub fn entries(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        Phase::ALL.iter().map(|&p| (p.name(), self.get(p)))
    }
}
