//! The thin safe layer over PETSc: the only code outside `petsc-sys` that uses `unsafe`.
//!
//! * [`Petsc`]: the process-wide guard (`PetscInitialize` .. `PetscFinalize`); every object
//!   below borrows it, so none can outlive PETSc.
//! * [`Matrix`]: a `MATAIJ` matrix built from this rank's rows of a [`CsrMatrix`] in one go.
//! * [`Vector`]: a distributed vector.
//! * [`Ksp`]: a linear solver configured from the options database; [`SolveInfo`] reports
//!   iterations, [`ConvergedReason`] and residual.
//! * [`options`]: splitting argv between clap and PETSc (safe, pure).
//!
//! Every PETSc error comes back as a [`PetscError`] carrying PETSc's own message. Nothing here
//! is `Send` or `Sync`.
//!
//! ```
//! use mps::petsc::{Ksp, Matrix, Petsc, PetscError, Vector};
//! use mps::step::sparse::CsrMatrix;
//! # fn main() -> Result<(), PetscError> {
//! let args = ["-ksp_type", "cg", "-pc_type", "jacobi", "-ksp_rtol", "1e-12"];
//! let petsc = Petsc::init(&args.map(std::ffi::OsString::from))?;
//! assert!(matches!(Petsc::init(&[]), Err(PetscError::AlreadyInitialized)));
//! assert!(!petsc.set_default("-ksp_type", "gmres")?); // the user's choice stands
//! assert!(petsc.set_default("-ksp_max_it", "50")?);
//!
//! // [2 -1 0; -1 2 -1; 0 -1 2] x = [1, 0, 1]  =>  x = [1, 1, 1]
//! let a = CsrMatrix { first_row: 0, global_rows: 3, row_ptr: vec![0, 2, 5, 7],
//!                     col: vec![0, 1, 0, 1, 2, 1, 2],
//!                     val: vec![2.0, -1.0, -1.0, 2.0, -1.0, -1.0, 2.0] };
//! let a = Matrix::from_csr(&petsc, &a)?;
//! assert_eq!(a.type_name()?, "seqaij");
//! let b = Vector::from_slice(&petsc, &[1.0, 0.0, 1.0], 3)?;
//! let mut x = Vector::zeros(&petsc, 3, 3)?;
//! let mut ksp = Ksp::new(&petsc)?;
//! ksp.set_operators(&a)?;
//! ksp.setup()?;
//! let info = ksp.solve(&b, &mut x, false)?;
//! assert!(info.reason.converged(), "{}", info.reason);
//! assert!(info.iterations >= 1 && info.iterations <= 3); // CG: at most n steps
//! let mut out = [0.0; 3];
//! x.copy_to(&mut out)?;
//! assert!(out.iter().all(|v| (v - 1.0).abs() < 1e-10), "{out:?}");
//!
//! // Warm start from the solution: nothing left to do.
//! let again = ksp.solve(&b, &mut x, true)?;
//! assert_eq!(again.iterations, 0);
//! assert!(again.reason.converged(), "{}", again.reason);
//!
//! // Errors carry what went wrong, never a crash.
//! assert!(matches!(x.copy_to(&mut [0.0; 2]), Err(PetscError::Length { .. })));
//! let bad = CsrMatrix { first_row: 0, global_rows: 1, row_ptr: vec![0, 1],
//!                       col: vec![5], val: vec![1.0] };
//! assert!(matches!(Matrix::from_csr(&petsc, &bad), Err(PetscError::InvalidMatrix(_))));
//! assert!(mps::petsc::pc_type_available(&petsc, "jacobi")?);
//! assert!(!mps::petsc::pc_type_available(&petsc, "nonsense")?);
//! assert!(petsc.unused_options().is_empty(), "{:?}", petsc.unused_options());
//!
//! // Options set by the program apply to objects created afterwards.
//! petsc.set_option("-ksp_type", Some("gmres"))?;
//! petsc.set_option("-ksp_typo", None)?;
//! let ksp2 = Ksp::new(&petsc)?;
//! assert_eq!(ksp2.type_name()?, "gmres");
//! assert_eq!(petsc.unused_options(), ["-ksp_typo"]);
//! # Ok(()) }
//! ```
//!
//! None of the types crosses threads (PETSc is used from the thread that initialised it):
//!
//! ```compile_fail
//! fn send<T: Send>() {}
//! send::<mps::petsc::Petsc>();
//! ```
//! ```compile_fail
//! fn sync<T: Sync>() {}
//! sync::<mps::petsc::Matrix<'static>>();
//! ```
//! ```compile_fail
//! fn send<T: Send>() {}
//! send::<mps::petsc::Vector<'static>>();
//! ```
//! ```compile_fail
//! fn send<T: Send>() {}
//! send::<mps::petsc::Ksp<'static>>();
//! ```
//!
//! and none outlives the guard:
//!
//! ```compile_fail
//! use mps::petsc::{Petsc, Vector};
//! let v = {
//!     let petsc = Petsc::init(&[]).unwrap();
//!     Vector::zeros(&petsc, 1, 1).unwrap()
//! };
//! ```
//!
//! [`CsrMatrix`]: crate::step::sparse::CsrMatrix

// Every unsafe block says why it is sound.
#![deny(clippy::undocumented_unsafe_blocks)]

mod error;
mod init;
mod ksp;
mod mat;
pub mod options;
pub mod poisson;
pub mod pressure_solver;
mod vector;

pub use error::PetscError;
pub use init::Petsc;
pub use ksp::{pc_type_available, ConvergedReason, Ksp, SolveInfo};
pub use mat::{FactorKind, Matrix};
pub use pressure_solver::PcReuse;
pub use vector::Vector;

/// PETSc's build configuration (petscconf.h defines, configure line, where it was found).
pub use petsc_sys::config;

/// Bits of PETSc's index type `PetscInt` (32: petsc-sys refuses to build otherwise).
pub const INDEX_BITS: usize = 8 * std::mem::size_of::<petsc_sys::PetscInt>();
