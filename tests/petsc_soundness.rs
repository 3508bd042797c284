//! The safe PETSc layer may not let safe code make PETSc read or write out of bounds (issue
//! 13). One test, since PETSc can be initialised once per process.

use mps::petsc::{Ksp, Matrix, Petsc, PetscError, Vector};
use mps::step::sparse::CsrMatrix;

#[test]
fn csr_blocks_that_are_not_the_whole_matrix_are_never_used_in_place() {
    let petsc = Petsc::init(&[]).unwrap();
    assert_eq!((petsc.rank(), petsc.size()), (0, 1));

    // Two rows of a 3 x 3 matrix on the only rank: every column is valid for the 3 x 3
    // matrix, but the in-place path would make a 2 x 2 one, and column 2 would read past x.
    // Refused before PETSc sees it (the blocks do not add up to the rows), never read: PETSc
    // itself would read a row offset past the block's end before refusing it.
    let part = CsrMatrix {
        first_row: 0,
        global_rows: 3,
        row_ptr: vec![0, 2, 4],
        col: vec![0, 2, 1, 2],
        val: vec![2.0, -1.0, 2.0, -1.0],
    };
    assert!(part.validate().is_ok());
    let e = Matrix::from_csr_owned(&petsc, part.clone())
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(e, PetscError::InvalidMatrix(_)), "{e}");
    let e = Matrix::from_csr(&petsc, &part).map(|_| ()).unwrap_err();
    assert!(matches!(e, PetscError::InvalidMatrix(_)), "{e}");

    // A block that starts past row 0 is refused too.
    let shifted = CsrMatrix {
        first_row: 1,
        ..part.clone()
    };
    assert!(Matrix::from_csr_owned(&petsc, shifted).is_err());

    // The whole matrix is taken in place, and computes what the CSR says, also through a KSP
    // that outlives the matrix (it keeps the arrays alive).
    let whole = CsrMatrix {
        first_row: 0,
        global_rows: 3,
        row_ptr: vec![0, 2, 5, 7],
        col: vec![0, 1, 0, 1, 2, 1, 2],
        val: vec![2.0, -1.0, -1.0, 2.0, -1.0, -1.0, 2.0],
    };
    let mut expected = [0.0; 3];
    whole.mul_vec(&[1.0, 2.0, 3.0], &mut expected);
    let mut ksp = Ksp::new(&petsc).unwrap();
    {
        let m = Matrix::from_csr_owned(&petsc, whole).unwrap();
        let x = Vector::from_slice(&petsc, &[1.0, 2.0, 3.0], 3).unwrap();
        let mut y = Vector::zeros(&petsc, 3, 3).unwrap();
        m.mult(&x, &mut y).unwrap();
        let mut out = [0.0; 3];
        y.copy_to(&mut out).unwrap();
        assert_eq!(out, expected);
        ksp.set_operators(&m).unwrap();
    }
    let b = Vector::from_slice(&petsc, &[1.0, 0.0, 1.0], 3).unwrap();
    let mut x = Vector::zeros(&petsc, 3, 3).unwrap();
    let info = ksp.solve(&b, &mut x, false).unwrap();
    assert!(info.reason.converged(), "{}", info.reason);
    let mut out = [0.0; 3];
    x.copy_to(&mut out).unwrap();
    assert!(out.iter().all(|v| (v - 1.0).abs() < 1e-6), "{out:?}");
}
