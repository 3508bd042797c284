//! Krylov solvers (KSP) configured from PETSc's options database.

use std::marker::PhantomData;

use petsc_sys as ffi;

use super::error::{check, discard, PetscError};
use super::init::{comm_world, cstring, Petsc};
use super::mat::{type_string, Matrix};
use super::vector::Vector;

/// Why a KSP solve stopped, as PETSc reports it (`KSPConvergedReason`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConvergedReason {
    /// PETSc's code: positive for convergence, negative for divergence, 0 while iterating.
    pub code: i32,
    /// PETSc's name without the `KSP_` prefix, e.g. `CONVERGED_RTOL`, `DIVERGED_ITS`.
    pub name: String,
}

impl ConvergedReason {
    /// Whether the solve converged (PETSc's positive codes).
    ///
    /// ```
    /// use mps::petsc::ConvergedReason;
    /// let r = ConvergedReason { code: 2, name: "CONVERGED_RTOL".into() };
    /// assert!(r.converged());
    /// let d = ConvergedReason { code: -3, name: "DIVERGED_ITS".into() };
    /// assert!(!d.converged());
    /// ```
    pub fn converged(&self) -> bool {
        self.code > 0
    }
}

impl std::fmt::Display for ConvergedReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name)
    }
}

/// The outcome of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveInfo {
    /// Iterations taken.
    pub iterations: usize,
    /// Why it stopped.
    pub reason: ConvergedReason,
    /// The last residual norm KSP computed (preconditioned or not, per `-ksp_norm_type`).
    pub residual_norm: f64,
}

/// A linear solver whose type, preconditioner and tolerances come from the options database
/// (`-ksp_type`, `-pc_type`, `-ksp_rtol`, `-ksp_monitor`, `-ksp_view`, ...).
pub struct Ksp<'p> {
    raw: ffi::KSP,
    /// The arrays of the operator, when PETSc works on them in place
    /// ([`Matrix::from_csr_owned`]): kept until the operator is replaced, reset or destroyed.
    /// Dropped after `raw` (fields drop after `Drop::drop`).
    storage: Option<std::rc::Rc<super::mat::InPlaceArrays>>,
    /// The arrays of the operator the preconditioner was built from, when it may still read
    /// that matrix once reused (GAMG's finest level, block Jacobi's block); `None` for the
    /// preconditioners that keep their own copy ([`Ksp::pc_reads_operator`]).
    pc_storage: Option<std::rc::Rc<super::mat::InPlaceArrays>>,
    /// The operator's rows (local, global), once set.
    operator_rows: Option<(usize, usize)>,
    /// Whether the next set-up keeps the preconditioner ([`Ksp::set_reuse_preconditioner`]).
    reuse: bool,
    _petsc: PhantomData<&'p Petsc>,
    _not_send: PhantomData<*const ()>,
}

impl<'p> Ksp<'p> {
    /// Creates a KSP on `PETSC_COMM_WORLD` and applies the options (`KSPSetFromOptions`): a bad
    /// `-ksp_type` or `-pc_type` is reported here, with PETSc's message. Collective.
    pub fn new(_petsc: &'p Petsc) -> Result<Ksp<'p>, PetscError> {
        let mut raw: ffi::KSP = std::ptr::null_mut();
        // SAFETY: out-pointer valid; once created, Drop destroys it even if configuring fails.
        check(unsafe { ffi::KSPCreate(comm_world(), &mut raw) })?;
        let ksp = Ksp {
            raw,
            storage: None,
            pc_storage: None,
            operator_rows: None,
            reuse: false,
            _petsc: PhantomData,
            _not_send: PhantomData,
        };
        // SAFETY: valid KSP.
        check(unsafe { ffi::KSPSetFromOptions(ksp.raw) })?;
        ksp.check_tolerances()?;
        Ok(ksp)
    }

    /// The tolerances in force (`-ksp_rtol`, `-ksp_atol`, `-ksp_divtol`, `-ksp_max_it`) must be
    /// ones a solve can stop on. `KSPSetFromOptions` stores them as given, unchecked: with
    /// `-ksp_rtol -1` every solve runs until the absolute tolerance (1e-50) or the iteration
    /// limit, and a NaN tolerance never stops it.
    fn check_tolerances(&self) -> Result<(), PetscError> {
        let (mut rtol, mut atol, mut dtol, mut max_it) = (0.0, 0.0, 0.0, 0 as ffi::PetscInt);
        // SAFETY: valid KSP and out-pointers.
        check(unsafe {
            ffi::KSPGetTolerances(self.raw, &mut rtol, &mut atol, &mut dtol, &mut max_it)
        })?;
        let bad = |option, value: String, allowed| {
            Err(PetscError::BadOption {
                option,
                value,
                allowed,
            })
        };
        if !(0.0..1.0).contains(&rtol) {
            return bad(
                "ksp_rtol",
                rtol.to_string(),
                "the relative tolerance must be at least 0 and less than 1",
            );
        }
        if !atol.is_finite() || atol < 0.0 {
            return bad(
                "ksp_atol",
                atol.to_string(),
                "the absolute tolerance must be a finite number, at least 0",
            );
        }
        if dtol.is_nan() || dtol < 1.0 {
            return bad(
                "ksp_divtol",
                dtol.to_string(),
                "the divergence tolerance must be at least 1 (inf: no divergence test)",
            );
        }
        if max_it < 0 {
            return bad(
                "ksp_max_it",
                max_it.to_string(),
                "the iteration limit must be at least 0",
            );
        }
        Ok(())
    }

    /// Uses `a` as the operator and to build the preconditioner. PETSc keeps its own
    /// reference, so `a` may be dropped afterwards; a new matrix (e.g. next time step) makes
    /// the next `setup`/`solve` rebuild the preconditioner.
    pub fn set_operators(&mut self, a: &Matrix<'_>) -> Result<(), PetscError> {
        // SAFETY: valid objects; KSP takes a reference on the matrix (and releases the one it
        // held, whose arrays `storage` may then free).
        check(unsafe { ffi::KSPSetOperators(self.raw, a.raw, a.raw) })?;
        self.storage = a.storage.clone();
        self.operator_rows = Some((a.local_rows(), a.global_rows()));
        Ok(())
    }

    /// Lets go of the operator (`KSPSetOperators` with NULL, which PETSc documents as removing
    /// it), so that its arrays are freed now rather than when the next step's matrix replaces
    /// it: otherwise two steps' matrices live side by side while the next one is assembled.
    /// The preconditioner stays, for a reused one to serve the next operator, which must have
    /// the same rows ([`Ksp::operator_rows`] keeps them).
    pub fn release_operators(&mut self) -> Result<(), PetscError> {
        // SAFETY: valid KSP; NULL operators are accepted and drop PETSc's references.
        check(unsafe {
            ffi::KSPSetOperators(self.raw, std::ptr::null_mut(), std::ptr::null_mut())
        })?;
        self.storage = None;
        Ok(())
    }

    /// Whether the preconditioner, once built, may read the matrix it was built from. Not for
    /// those that keep what they need apart: hypre's (a copy in hypre's format), a factor
    /// made out of place (ICC, ILU, Cholesky, LU, whatever the package), Jacobi's diagonal.
    /// Every other type (GAMG, block Jacobi, ASM, SOR, ...) is assumed to.
    fn pc_reads_operator(&self) -> Result<bool, PetscError> {
        let mut pc: ffi::PC = std::ptr::null_mut();
        // SAFETY: valid KSP; the PC belongs to it.
        check(unsafe { ffi::KSPGetPC(self.raw, &mut pc) })?;
        Ok(match self.pc_type_name()?.as_str() {
            "hypre" | "jacobi" | "none" => false,
            "icc" | "ilu" | "cholesky" | "lu" => {
                let mut in_place = ffi::PetscBool::PETSC_FALSE;
                // SAFETY: valid PC of a factor type, and out-pointer.
                check(unsafe { ffi::PCFactorGetUseInPlace(pc, &mut in_place) })?;
                in_place == ffi::PetscBool::PETSC_TRUE
            }
            _ => true,
        })
    }

    /// How many sets of in-place CSR arrays ([`Matrix::from_csr_owned`]) this KSP keeps alive:
    /// the operator's, and those the preconditioner was built from when it may read them. 0
    /// after [`Ksp::release_operators`] with a preconditioner that keeps its own copy.
    pub fn held_operator_arrays(&self) -> usize {
        match (&self.storage, &self.pc_storage) {
            (Some(a), Some(b)) if std::rc::Rc::ptr_eq(a, b) => 1,
            (a, b) => usize::from(a.is_some()) + usize::from(b.is_some()),
        }
    }

    /// The rows (local, global) of the operator last set, if any: a new operator must have
    /// the same to be set on this KSP once it has been set up.
    pub fn operator_rows(&self) -> Option<(usize, usize)> {
        self.operator_rows
    }

    /// With `reuse`, the next set-ups and solves keep the preconditioner built before, even
    /// though the operator has changed (`KSPSetReusePreconditioner`); without it, the next
    /// set-up rebuilds it from the operator.
    pub fn set_reuse_preconditioner(&mut self, reuse: bool) -> Result<(), PetscError> {
        let flag = if reuse {
            ffi::PetscBool::PETSC_TRUE
        } else {
            ffi::PetscBool::PETSC_FALSE
        };
        // SAFETY: valid KSP.
        check(unsafe { ffi::KSPSetReusePreconditioner(self.raw, flag) })?;
        self.reuse = reuse;
        Ok(())
    }

    /// Builds the preconditioner now (otherwise the first `solve` does), so its cost can be
    /// timed apart from the iterations. Collective.
    pub fn setup(&mut self) -> Result<(), PetscError> {
        if !self.reuse {
            self.keep_pc_storage()?;
        }
        // SAFETY: valid KSP.
        check(unsafe { ffi::KSPSetUp(self.raw) })
    }

    /// Before a set-up: keeps the operator's arrays for the preconditioner if it may read them.
    fn keep_pc_storage(&mut self) -> Result<(), PetscError> {
        self.pc_storage = if self.pc_reads_operator()? {
            self.storage.clone()
        } else {
            None
        };
        Ok(())
    }

    /// Solves A x = b. With `initial_guess_nonzero`, iterates from the current `x` (a warm
    /// start, e.g. last step's pressure), except with `-ksp_type preonly`; otherwise from
    /// zero. A solve that diverges is *not*
    /// an error: check `reason.converged()`. Collective.
    pub fn solve(
        &mut self,
        b: &Vector<'_>,
        x: &mut Vector<'_>,
        initial_guess_nonzero: bool,
    ) -> Result<SolveInfo, PetscError> {
        // `preonly` (one application of the preconditioner: a direct solve) takes no guess.
        let flag = if initial_guess_nonzero && self.type_name()? != "preonly" {
            ffi::PetscBool::PETSC_TRUE
        } else {
            ffi::PetscBool::PETSC_FALSE
        };
        let mut its: ffi::PetscInt = 0;
        let mut reason = ffi::KSPConvergedReason(0);
        let mut name: *const std::ffi::c_char = std::ptr::null();
        let mut rnorm = 0.0;
        if !self.reuse {
            // The solve builds the preconditioner if `setup` did not.
            self.keep_pc_storage()?;
        }
        // SAFETY: valid objects and out-pointers; the reason string is static.
        unsafe {
            check(ffi::KSPSetInitialGuessNonzero(self.raw, flag))?;
            check(ffi::KSPSolve(self.raw, b.raw, x.raw))?;
            check(ffi::KSPGetIterationNumber(self.raw, &mut its))?;
            check(ffi::KSPGetConvergedReason(self.raw, &mut reason))?;
            check(ffi::KSPGetConvergedReasonString(self.raw, &mut name))?;
            check(ffi::KSPGetResidualNorm(self.raw, &mut rnorm))?;
        }
        Ok(SolveInfo {
            iterations: its.max(0) as usize,
            reason: ConvergedReason {
                code: reason.0,
                name: type_string(name),
            },
            residual_norm: rnorm,
        })
    }

    /// The KSP type in use, e.g. `cg`.
    pub fn type_name(&self) -> Result<String, PetscError> {
        let mut t: ffi::KSPType = std::ptr::null();
        // SAFETY: valid KSP and out-pointer.
        check(unsafe { ffi::KSPGetType(self.raw, &mut t) })?;
        Ok(type_string(t))
    }

    /// The preconditioner type in use, e.g. `hypre`.
    pub fn pc_type_name(&self) -> Result<String, PetscError> {
        let mut pc: ffi::PC = std::ptr::null_mut();
        let mut t: ffi::PCType = std::ptr::null();
        // SAFETY: valid KSP; the PC belongs to it.
        unsafe {
            check(ffi::KSPGetPC(self.raw, &mut pc))?;
            check(ffi::PCGetType(pc, &mut t))?;
        }
        Ok(type_string(t))
    }
}

impl Drop for Ksp<'_> {
    fn drop(&mut self) {
        // SAFETY: created by KSPCreate.
        let rc = unsafe { ffi::KSPDestroy(&mut self.raw) };
        if let Err(e) = check(rc) {
            eprintln!("warning: KSPDestroy failed: {e}");
        }
    }
}

/// Whether this PETSc has preconditioner `pc_type` (`hypre`, `gamg`, `ml`, ...) registered:
/// creates a PC and tries `PCSetType`. Collective.
pub fn pc_type_available(_petsc: &Petsc, pc_type: &str) -> Result<bool, PetscError> {
    let name = cstring("PC type", pc_type)?;
    let mut pc: ffi::PC = std::ptr::null_mut();
    // SAFETY: out-pointer valid; the PC is destroyed before returning.
    unsafe {
        check(ffi::PCCreate(comm_world(), &mut pc))?;
        let rc = ffi::PCSetType(pc, name.as_ptr());
        let ok = rc == 0;
        if !ok {
            discard(rc);
        }
        check(ffi::PCDestroy(&mut pc))?;
        Ok(ok)
    }
}
