//! The pressure equation solved by PETSc: the [`PressureSolver`] the time step uses.
//!
//! Each step builds a new PETSc matrix from the step's CSR (its sparsity changes every step; on
//! one rank PETSc works on the CSR arrays in place, see [`Matrix::from_csr_owned`]) and hands it
//! to a KSP made from the options database (afresh each step: see `solve_owned`), so the Krylov
//! method, the preconditioner and their tolerances are whatever the user's PETSc options say.

use crate::petsc::{Ksp, Matrix, Petsc, PetscError, Vector};
use crate::step::solver::{PressureError, PressureSolver, SolveStats};
use crate::step::sparse::CsrMatrix;
use std::time::Instant;

/// PETSc's KSP as the pressure solver.
pub struct PetscPressureSolver<'p> {
    petsc: &'p Petsc,
    /// The KSP of the last solve (made in `new`, so that [`Self::types`] can be asked first).
    ksp: Ksp<'p>,
}

impl From<PetscError> for PressureError {
    fn from(e: PetscError) -> Self {
        PressureError::Solver(e.to_string())
    }
}

/// The options a run uses where the user gives none: CG with incomplete Cholesky, a relative
/// tolerance of 1e-8 and an iteration cap. PETSc's ICC is sequential: under MPI the
/// preconditioner defaults to BoomerAMG (block Jacobi with ICC blocks where this PETSc has no
/// hypre), and the choice made is returned, for the run to say so.
pub fn set_default_options(petsc: &Petsc) -> Result<Option<&'static str>, PetscError> {
    petsc.set_default("-ksp_type", "cg")?;
    let mut note = None;
    if petsc.size() == 1 {
        petsc.set_default("-pc_type", "icc")?;
    } else if crate::petsc::pc_type_available(petsc, "hypre")? {
        if petsc.set_default("-pc_type", "hypre")? {
            note = Some("BoomerAMG (-pc_type hypre)");
        }
    } else if petsc.set_default("-pc_type", "bjacobi")? {
        petsc.set_default("-sub_pc_type", "icc")?;
        note = Some("block Jacobi with ICC blocks (-pc_type bjacobi -sub_pc_type icc)");
    }
    petsc.set_default("-ksp_rtol", "1e-8")?;
    petsc.set_default("-ksp_max_it", "10000")?;
    Ok(note)
}

/// Under MPI, refuses a preconditioner that only runs on one process: PETSc's own ICC and
/// ILU, and LU or Cholesky without a parallel factorisation package
/// (`-pc_factor_mat_solver_type`), naming the parallel ones.
pub fn check_parallel(petsc: &Petsc, pc_type: &str) -> Result<(), String> {
    let serial = match pc_type {
        "icc" | "ilu" => true,
        "lu" | "cholesky" => !petsc
            .has_option("-pc_factor_mat_solver_type")
            .unwrap_or(false),
        _ => false,
    };
    if petsc.size() > 1 && serial {
        return Err(format!(
            "-pc_type {pc_type} is sequential in PETSc and cannot precondition the pressure \
             matrix over {} MPI ranks: use -pc_type hypre (BoomerAMG, the default under MPI), \
             gamg, ml, bjacobi or asm (with -sub_pc_type {pc_type} for its blocks), or a \
             parallel direct solver (-ksp_type preonly -pc_type cholesky \
             -pc_factor_mat_solver_type mumps)",
            petsc.size()
        ));
    }
    Ok(())
}

impl<'p> PetscPressureSolver<'p> {
    /// A KSP configured from the options database (call [`set_default_options`] first to fill
    /// in the defaults).
    pub fn new(petsc: &'p Petsc) -> Result<Self, PetscError> {
        Ok(PetscPressureSolver {
            petsc,
            ksp: Ksp::new(petsc)?,
        })
    }

    /// The KSP and PC types in use, e.g. (`cg`, `icc`).
    pub fn types(&self) -> Result<(String, String), PetscError> {
        Ok((self.ksp.type_name()?, self.ksp.pc_type_name()?))
    }
}

impl PressureSolver for PetscPressureSolver<'_> {
    fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveStats, PressureError> {
        self.solve_owned(a.clone(), b, x)
    }

    fn solve_owned(
        &mut self,
        a: CsrMatrix,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveStats, PressureError> {
        if a.global_rows == 0 {
            // Every particle is on the free surface (a splash, say): nothing to solve.
            return Ok(SolveStats {
                converged: true,
                reason: "EMPTY".into(),
                ..SolveStats::default()
            });
        }
        let t = Instant::now();
        let rows = a.global_rows;
        let mut m = Matrix::from_csr_owned(self.petsc, a)?;
        // The PPE matrix is symmetric by construction: telling PETSc lets ICC and CG rely on it.
        m.set_symmetric(true)?;
        // Each step's matrix is new, with its own sparsity (and often size). A KSP keeps its
        // sizes until reset, and preconditioners with inner solvers keep more: GAMG's coarse
        // solvers keep their sizes even through KSPReset and fail on the next step ("Cannot
        // change local size of Amat after use"). So the KSP is made afresh from the options
        // each step; its preconditioner would be rebuilt from nothing anyway.
        self.ksp = Ksp::new(self.petsc)?;
        self.ksp.set_operators(&m)?;
        let bv = Vector::from_slice(self.petsc, b, rows)?;
        let mut xv = Vector::from_slice(self.petsc, x, rows)?;
        self.ksp.setup()?;
        let setup_seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let info = self.ksp.solve(&bv, &mut xv, true)?;
        xv.copy_to(x)?;
        Ok(SolveStats {
            iterations: info.iterations,
            converged: info.reason.converged(),
            reason: info.reason.name,
            residual: info.residual_norm,
            setup_seconds,
            solve_seconds: t.elapsed().as_secs_f64(),
        })
    }
}
