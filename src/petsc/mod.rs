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
//! ```no_run
//! use mps::petsc::{Ksp, Matrix, Petsc, Vector};
//! use mps::sparse::CsrMatrix;
//! # fn main() -> Result<(), mps::petsc::PetscError> {
//! let petsc = Petsc::init(&["-ksp_type".into(), "cg".into()])?;
//! // [2 -1; -1 2] x = [1, 1]  =>  x = [1, 1]
//! let a = CsrMatrix { first_row: 0, global_rows: 2, row_ptr: vec![0, 2, 4],
//!                     col: vec![0, 1, 0, 1], val: vec![2.0, -1.0, -1.0, 2.0] };
//! let a = Matrix::from_csr(&petsc, &a)?;
//! let b = Vector::from_slice(&petsc, &[1.0, 1.0], 2)?;
//! let mut x = Vector::zeros(&petsc, 2, 2)?;
//! let mut ksp = Ksp::new(&petsc)?;
//! ksp.set_operators(&a)?;
//! let info = ksp.solve(&b, &mut x, false)?;
//! assert!(info.reason.converged());
//! # Ok(()) }
//! ```
//!
//! [`CsrMatrix`]: crate::sparse::CsrMatrix

mod error;
mod init;
mod ksp;
mod mat;
pub mod options;
mod vector;

pub use error::PetscError;
pub use init::Petsc;
pub use ksp::{pc_type_available, ConvergedReason, Ksp, SolveInfo};
pub use mat::{FactorKind, Matrix};
pub use vector::Vector;
