//! The pressure solver: what the step asks of a linear solver for its PPE. PETSc's
//! implementation is [`crate::petsc::pressure_solver`]; the trait keeps the step free of PETSc
//! handles.

use crate::step::sparse::CsrMatrix;

/// What a linear solve reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolveStats {
    /// Krylov iterations.
    pub iterations: usize,
    /// Whether the solver converged.
    pub converged: bool,
    /// The converged or diverged reason, as the solver names it (e.g. `CONVERGED_RTOL`).
    pub reason: String,
    /// The final residual norm the solver reports.
    pub residual: f64,
    /// Seconds to build the solver's matrix and set up its preconditioner.
    pub setup_seconds: f64,
    /// Seconds in the iterations.
    pub solve_seconds: f64,
    /// Preconditioners built for this solve (0: an earlier one was reused).
    pub setups: usize,
}

/// A solver of the assembled PPE.
pub trait PressureSolver {
    /// Solves `a x = b`, starting from the `x` given (the previous step's pressure).
    fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveStats, PressureError>;

    /// As [`PressureSolver::solve`], handing over the matrix: a solver that can work on its
    /// arrays in place (PETSc on one rank) saves a copy.
    fn solve_owned(
        &mut self,
        a: CsrMatrix,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveStats, PressureError> {
        self.solve(&a, b, x)
    }

    /// Whether the next solve starts afresh whatever its matrix, keeping nothing from earlier
    /// solves (a preconditioner, say) that could change its result. A state saved now then
    /// resumes bit for bit, and saving it changes nothing: the run writes its periodic
    /// checkpoints only then.
    fn fresh_next(&self) -> bool {
        true
    }

    /// Whether any solve may keep something from an earlier one ([`PressureSolver::fresh_next`]
    /// false): then the run keeps a copy of the last state after which the solver starts
    /// afresh, for its final checkpoint.
    fn may_keep(&self) -> bool {
        false
    }
}

/// Failures of the pressure stage.
#[derive(Debug, thiserror::Error)]
pub enum PressureError {
    /// The linear solver failed (PETSc's message).
    #[error("the pressure solver failed: {0}")]
    Solver(String),
}
