//! The pressure equation solved by PETSc: the [`PressureSolver`] the time step uses.
//!
//! Each step builds a new PETSc matrix from the step's CSR (its sparsity changes every step; on
//! one rank PETSc works on the CSR arrays in place, see [`Matrix::from_csr_owned`]) and hands it
//! to a KSP made from the options database, so the Krylov method, the preconditioner and their
//! tolerances are whatever the user's PETSc options say.
//!
//! The KSP lives from step to step while the matrix keeps its size (the PPE has a row for every
//! fluid and wall particle, so it does until particles spill or, under MPI, migrate), and so
//! does its preconditioner: rebuilding an AMG hierarchy or an incomplete factor every step costs
//! more than the few iterations a slightly older one adds, since particles move a fraction of
//! a spacing per step. The preconditioner is rebuilt
//!
//! * after [`PcReuse::max_age`] solves (`-mps_pc_reuse_steps`, 0: every step),
//! * when a solve took more than [`PcReuse::growth`] times the iterations of the first solve
//!   with it, plus 2 (`-mps_pc_reuse_growth`),
//! * and at once, retrying the solve, when a solve with an older one does not converge.
//!
//! The solution meets the same tolerance whichever preconditioner was used, but its last digits
//! depend on it. So the default is a new preconditioner every step (`-mps_pc_reuse_steps 1`),
//! which keeps every run reproducible bit for bit, also across a stop and a resume; large runs
//! gain from `-mps_pc_reuse_steps 10` (see docs/performance.md). With reuse, every checkpoint
//! is of a state after which the preconditioner is rebuilt anyway
//! ([`PressureSolver::fresh_next`]), so it changes nothing and resumes exactly: periodic ones
//! wait for such a state, and the final one (its end, an interruption) is of the last one,
//! which the run keeps a copy of ([`crate::run::run_to`]).

use crate::petsc::{Ksp, Matrix, Petsc, PetscError, Vector};
use crate::step::solver::{PressureError, PressureSolver, SolveStats};
use crate::step::sparse::CsrMatrix;
use std::time::Instant;

/// PETSc's KSP as the pressure solver.
pub struct PetscPressureSolver<'p> {
    petsc: &'p Petsc,
    /// The KSP of the last solve (made in `new`, so that [`Self::types`] can be asked first).
    ksp: Ksp<'p>,
    reuse: PcReuse,
    /// Solves since the preconditioner was built (none yet: `None`).
    age: Option<usize>,
    /// Iterations of the first solve with the current preconditioner.
    fresh_iterations: usize,
    /// Iterations of the last solve.
    last_iterations: usize,
}

/// When a preconditioner is rebuilt (see the module's doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcReuse {
    /// Solves a preconditioner serves at most (`-mps_pc_reuse_steps`); 0 or 1: a new one each.
    pub max_age: usize,
    /// Iteration growth that asks for a new one (`-mps_pc_reuse_growth`).
    pub growth: f64,
}

impl Default for PcReuse {
    fn default() -> Self {
        PcReuse {
            max_age: 1,
            growth: 1.5,
        }
    }
}

impl PcReuse {
    /// The policy of the options database: `-mps_pc_reuse_steps N` (≥ 0) and
    /// `-mps_pc_reuse_growth G` (≥ 1), each defaulting to [`PcReuse::default`]'s.
    pub fn from_options(petsc: &Petsc) -> Result<Self, PetscError> {
        let mut r = PcReuse::default();
        if let Some(v) = petsc.get_string("-mps_pc_reuse_steps")? {
            r.max_age = v.trim().parse().map_err(|_| PetscError::BadOption {
                option: "mps_pc_reuse_steps",
                value: v,
                allowed: "the solves a preconditioner serves: an integer, at least 0",
            })?;
        }
        if let Some(v) = petsc.get_string("-mps_pc_reuse_growth")? {
            match v.trim().parse::<f64>() {
                Ok(g) if g >= 1.0 && g.is_finite() => r.growth = g,
                _ => {
                    return Err(PetscError::BadOption {
                        option: "mps_pc_reuse_growth",
                        value: v,
                        allowed: "the iteration growth that rebuilds the preconditioner: a \
                                  finite number, at least 1",
                    })
                }
            }
        }
        Ok(r)
    }

    /// Whether a preconditioner `age` solves old, whose first solve took `fresh` iterations
    /// and the last `last`, is to be rebuilt.
    ///
    /// ```
    /// use mps::petsc::PcReuse;
    /// let r = PcReuse { max_age: 10, growth: 1.5 };
    /// assert!(!r.rebuild(3, 6, 11)); // 11 ≤ 1.5 · 6 + 2
    /// assert!(r.rebuild(3, 6, 12));
    /// assert!(r.rebuild(10, 6, 6)); // served its 10 solves
    /// assert!(PcReuse { max_age: 1, growth: 1.5 }.rebuild(1, 6, 6));
    /// ```
    pub fn rebuild(&self, age: usize, fresh: usize, last: usize) -> bool {
        age >= self.max_age.max(1) || last as f64 > self.growth * fresh as f64 + 2.0
    }
}

impl From<PetscError> for PressureError {
    fn from(e: PetscError) -> Self {
        PressureError::Solver(e.to_string())
    }
}

/// BoomerAMG's smoother for the PPE in 2D and 3D, set where the user gives no
/// `-pc_hypre_boomeramg_relax_type_*`: one forward hybrid Gauss–Seidel sweep on the way down and
/// one backward sweep on the way up, each through the rows in their order (not the coarse
/// points first). The V-cycle stays symmetric, as CG needs, since each smoother is the other's
/// adjoint; PETSc's default, symmetric-SOR/Jacobi, sweeps forward and back at every level in
/// both directions, twice the work, for about the same iterations, and the C/F order jumps
/// through the matrix twice a sweep (docs/performance.md).
pub const BOOMERAMG_SMOOTHER: [(&str, &str); 3] = [
    ("-pc_hypre_boomeramg_relax_type_down", "SOR/Jacobi"),
    ("-pc_hypre_boomeramg_relax_type_up", "backward-SOR/Jacobi"),
    ("-pc_hypre_boomeramg_no_CF", "true"),
];

/// BoomerAMG's options for the PPE of a 3D case, each set where the user gives none: HMIS
/// coarsening, extended+i interpolation with at most 4 entries a row, aggressive coarsening
/// on the first level, and a relative tolerance of 1e-9. Hypre's default (Falgout coarsening)
/// builds a hierarchy of much higher complexity on the 3D pressure matrix; these options take
/// more iterations but less time, and at the tighter tolerance their pressure is as close to
/// the converged one as Falgout's at 1e-8 (docs/performance.md). In 2D hypre's coarsening is the
/// faster, and is kept.
pub const BOOMERAMG_3D: [(&str, &str); 5] = [
    ("-pc_hypre_boomeramg_coarsen_type", "HMIS"),
    ("-pc_hypre_boomeramg_interp_type", "ext+i"),
    ("-pc_hypre_boomeramg_P_max", "4"),
    ("-pc_hypre_boomeramg_agg_nl", "1"),
    ("-ksp_rtol", "1e-9"),
];

/// PPE rows (fluid and wall particles) from which a run on one process defaults to BoomerAMG
/// rather than ICC. ICC's iterations grow with the size while BoomerAMG's barely do, and a
/// hierarchy kept for [`AMG_REUSE_STEPS`] solves costs little to set up: ICC is the faster only
/// on small cases (the README's size sweep, "The solver by default").
pub const AMG_ROWS: u128 = 10_000;

/// The solves a BoomerAMG hierarchy serves when the run chose BoomerAMG itself (a large case,
/// or MPI) and the user gives no `-mps_pc_reuse_steps`.
pub const AMG_REUSE_STEPS: &str = "10";

/// The options a run of a `dimension`-D case with `rows` PPE rows (its fluid and wall
/// particles) uses where the user gives none: CG, a relative tolerance of 1e-8 and an
/// iteration cap, and the preconditioner
///
/// * on one process, incomplete Cholesky below [`AMG_ROWS`] rows and BoomerAMG kept for up to
///   [`AMG_REUSE_STEPS`] solves from there (ICC where this PETSc has no hypre);
/// * under MPI (PETSc's ICC is sequential), that BoomerAMG at any size, or block Jacobi with ICC
///   blocks where this PETSc has no hypre.
///
/// When the run chose BoomerAMG or block Jacobi, the choice is returned, for the run to say so.
/// BoomerAMG, chosen or by default, gets [`BOOMERAMG_SMOOTHER`], and in 3D [`BOOMERAMG_3D`].
/// The rows are the case's at its start, so that a resumed run chooses as the run did.
///
/// The options database is the process's: a process that runs cases of both dimensions keeps
/// the 3D options once it has set them.
pub fn set_default_options(
    petsc: &Petsc,
    dimension: usize,
    rows: u128,
) -> Result<Option<String>, PetscError> {
    petsc.set_default("-ksp_type", "cg")?;
    let mut note = None;
    let serial = petsc.size() == 1;
    let amg = !(serial && rows < AMG_ROWS) && crate::petsc::pc_type_available(petsc, "hypre")?;
    if amg {
        if petsc.set_default("-pc_type", "hypre")? {
            petsc.set_default("-mps_pc_reuse_steps", AMG_REUSE_STEPS)?;
            note = Some(format!(
                "BoomerAMG, each hierarchy kept for up to {AMG_REUSE_STEPS} steps (-pc_type hypre \
                 -mps_pc_reuse_steps {AMG_REUSE_STEPS})"
            ));
        }
    } else if serial {
        petsc.set_default("-pc_type", "icc")?;
    } else if petsc.set_default("-pc_type", "bjacobi")? {
        petsc.set_default("-sub_pc_type", "icc")?;
        note = Some("block Jacobi with ICC blocks (-pc_type bjacobi -sub_pc_type icc)".into());
    }
    if petsc.get_string("-pc_type")?.as_deref() == Some("hypre") {
        // A relaxation the user names for any direction is theirs for all: `_all` would be
        // overridden by our `_down` and `_up`.
        let mut user_relaxes = false;
        for dir in ["all", "down", "up"] {
            user_relaxes |= petsc.has_option(&format!("-pc_hypre_boomeramg_relax_type_{dir}"))?;
        }
        if !user_relaxes {
            for (name, value) in BOOMERAMG_SMOOTHER {
                petsc.set_default(name, value)?;
            }
        }
        if dimension == 3 {
            for (name, value) in BOOMERAMG_3D {
                petsc.set_default(name, value)?;
            }
        }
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
    ///
    /// `-ksp_type preonly` applies the preconditioner once, with no iteration to make up for
    /// an older one: with it, `-mps_pc_reuse_steps` above 1 is refused.
    pub fn new(petsc: &'p Petsc) -> Result<Self, PetscError> {
        let ksp = Ksp::new(petsc)?;
        let reuse = PcReuse::from_options(petsc)?;
        if reuse.max_age > 1 && ksp.type_name()? == "preonly" {
            return Err(PetscError::BadOption {
                option: "mps_pc_reuse_steps",
                value: reuse.max_age.to_string(),
                allowed: "0 or 1 with -ksp_type preonly, which solves with the factor as it is \
                          (an older one would give a wrong pressure); use an iterative \
                          -ksp_type such as cg to keep a preconditioner",
            });
        }
        Ok(PetscPressureSolver {
            petsc,
            ksp,
            reuse,
            age: None,
            fresh_iterations: 0,
            last_iterations: 0,
        })
    }

    /// Sets the reuse policy (instead of the options database's).
    pub fn set_reuse(&mut self, reuse: PcReuse) {
        self.reuse = reuse;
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

    fn fresh_next(&self) -> bool {
        self.age.map_or(true, |age| {
            self.reuse
                .rebuild(age, self.fresh_iterations, self.last_iterations)
        })
    }

    fn may_keep(&self) -> bool {
        self.reuse.max_age > 1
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
        let (mut setup_seconds, mut solve_seconds) = (0.0, 0.0);
        let t = Instant::now();
        let rows = a.global_rows;
        let local_rows = a.n_rows();
        let mut m = Matrix::from_csr_owned(self.petsc, a)?;
        // The PPE matrix is symmetric by construction: telling PETSc lets ICC and CG rely on it.
        m.set_symmetric(true)?;
        let bv = Vector::from_slice(self.petsc, b, rows)?;
        let mut xv = Vector::from_slice(self.petsc, x, rows)?;
        setup_seconds += t.elapsed().as_secs_f64();
        // A KSP keeps its sizes once set up, and preconditioners with inner solvers keep more
        // (GAMG's coarse solvers fail on a new size even after KSPReset: "Cannot change local
        // size of Amat after use"). So a matrix of another size gets a KSP made afresh.
        // Whether every rank can keep its preconditioner is agreed, since PETSc's set-up is
        // collective.
        let same_size = self.ksp.operator_rows() == Some((local_rows, rows));
        let keep = self.age.is_some_and(|age| {
            !self
                .reuse
                .rebuild(age, self.fresh_iterations, self.last_iterations)
        });
        let keep = self.petsc.all(same_size && keep)?;
        // A KSP that has no operator yet (made after the last solve) takes any size.
        let fits = self.ksp.operator_rows().is_none() || same_size;
        if !self.petsc.all(fits)? {
            self.ksp = Ksp::new(self.petsc)?;
        }
        if !keep && self.ksp.pc_type_name()? == "hypre" {
            // Built anew this step: in hypre's format it is one copy, not two.
            m = m.into_hypre()?;
        }
        let mut setups = 0;
        let info = loop {
            let t = Instant::now();
            let reused = keep && setups == 0;
            self.ksp.set_reuse_preconditioner(reused)?;
            self.ksp.set_operators(&m)?;
            self.ksp.setup()?;
            setup_seconds += t.elapsed().as_secs_f64();
            if !reused {
                setups += 1;
            }
            let t = Instant::now();
            let info = self.ksp.solve(&bv, &mut xv, true)?;
            solve_seconds += t.elapsed().as_secs_f64();
            if reused && !info.reason.converged() {
                // An older preconditioner may be what failed: retry once with a new one, from
                // the same start.
                xv = Vector::from_slice(self.petsc, x, rows)?;
                continue;
            }
            break info;
        };
        if setups > 0 {
            self.age = Some(0);
            self.fresh_iterations = info.iterations;
        }
        self.age = self.age.map(|a| a + 1);
        self.last_iterations = info.iterations;
        xv.copy_to(x)?;
        // The matrix is not needed until the next step brings its own; nor is the
        // preconditioner, if the next step builds its own.
        let t = Instant::now();
        if self.fresh_next() {
            self.ksp = Ksp::new(self.petsc)?;
        } else {
            self.ksp.release_operators()?;
        }
        setup_seconds += t.elapsed().as_secs_f64();
        Ok(SolveStats {
            iterations: info.iterations,
            converged: info.reason.converged(),
            reason: info.reason.name,
            residual: info.residual_norm,
            setup_seconds,
            solve_seconds,
            setups,
        })
    }
}
