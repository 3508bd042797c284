//! PETSc AIJ matrices built from CSR blocks.

use std::ffi::{c_char, CStr};
use std::marker::PhantomData;
use std::ops::Range;
use std::rc::Rc;

use petsc_sys as ffi;

use super::error::{check, discard, PetscError};
use super::init::{comm_world, cstring, Petsc};
use super::vector::Vector;
use crate::step::sparse::{CsrMatrix, Index};

/// Factorisations a direct or incomplete solver may provide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactorKind {
    /// LU (`-pc_type lu`).
    Lu,
    /// Cholesky (`-pc_type cholesky`).
    Cholesky,
    /// Incomplete LU (`-pc_type ilu`).
    Ilu,
    /// Incomplete Cholesky (`-pc_type icc`).
    Icc,
}

impl FactorKind {
    fn raw(self) -> ffi::MatFactorType {
        match self {
            FactorKind::Lu => ffi::MatFactorType::MAT_FACTOR_LU,
            FactorKind::Cholesky => ffi::MatFactorType::MAT_FACTOR_CHOLESKY,
            FactorKind::Ilu => ffi::MatFactorType::MAT_FACTOR_ILU,
            FactorKind::Icc => ffi::MatFactorType::MAT_FACTOR_ICC,
        }
    }
}

/// A square PETSc matrix of type `MATAIJ` (`seqaij` on one rank, `mpiaij` on several).
pub struct Matrix<'p> {
    pub(crate) raw: ffi::Mat,
    rows: Range<usize>,
    global_rows: usize,
    /// The arrays PETSc works in place on, for a matrix made by [`Matrix::from_csr_owned`]:
    /// shared with every [`super::Ksp`] that holds the matrix as its operator, so that they
    /// live as long as PETSc may read them.
    pub(crate) storage: Option<Rc<InPlaceArrays>>,
    _petsc: PhantomData<&'p Petsc>,
    _not_send: PhantomData<*const ()>,
}

/// The CSR arrays of a matrix that PETSc works on in place (`MatCreateSeqAIJWithArrays`, or
/// `MatCreateMPIAIJWithSplitArrays` with a diagonal and an off-diagonal block), and may write
/// to. They are only owned here: no method, field access or trait gives them out, so no Rust
/// code can read or write them while PETSc holds pointers into them, and they are freed only
/// when the last matrix or KSP holding them is gone.
pub(crate) struct InPlaceArrays {
    _blocks: Vec<CsrArrays>,
}

/// One block's row offsets, columns and values.
struct CsrArrays {
    row_ptr: Vec<Index>,
    col: Vec<Index>,
    val: Vec<f64>,
}

impl CsrArrays {
    /// This rank's rows split into the block of its own columns `own` (numbered from
    /// `own.start`) and the block of the others (global numbers), each row in the order given.
    fn split(csr: &CsrMatrix, own: Range<usize>) -> (CsrArrays, CsrArrays) {
        let n = csr.n_rows();
        let inside = csr
            .col
            .iter()
            .filter(|&&c| own.contains(&(c as usize)))
            .count();
        let mut d = CsrArrays::with_capacity(n, inside);
        let mut o = CsrArrays::with_capacity(n, csr.col.len() - inside);
        let first = own.start as Index;
        for r in 0..n {
            for k in csr.row_ptr[r] as usize..csr.row_ptr[r + 1] as usize {
                let (c, v) = (csr.col[k], csr.val[k]);
                if own.contains(&(c as usize)) {
                    d.col.push(c - first);
                    d.val.push(v);
                } else {
                    o.col.push(c);
                    o.val.push(v);
                }
            }
            d.row_ptr.push(d.col.len() as Index);
            o.row_ptr.push(o.col.len() as Index);
        }
        (d, o)
    }

    fn with_capacity(rows: usize, entries: usize) -> CsrArrays {
        let mut row_ptr = Vec::with_capacity(rows + 1);
        row_ptr.push(0);
        CsrArrays {
            row_ptr,
            col: Vec::with_capacity(entries),
            val: Vec::with_capacity(entries),
        }
    }
}

fn to_int(what: &'static str, value: usize) -> Result<ffi::PetscInt, PetscError> {
    ffi::PetscInt::try_from(value).map_err(|_| PetscError::TooLarge { what, value })
}

pub(crate) fn type_string(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: PETSc type names are static NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Whether the ranks' CSR blocks, stacked in rank order, tile the rows as each block says.
/// Checked before PETSc sees them, not left to it: its optimised build reads the row offsets
/// for the rows its layout gives a rank, past the end of a block of fewer, before it refuses
/// sizes that do not add up. Collective.
fn check_stacked(petsc: &Petsc, csr: &CsrMatrix) -> Result<(), PetscError> {
    let (first, total) = petsc.stacked_rows(csr.n_rows());
    if (first, total) == (csr.first_row, csr.global_rows) {
        return Ok(());
    }
    Err(PetscError::InvalidMatrix(format!(
        "this rank's CSR block holds rows {}..{} of {}, but the ranks' blocks stacked in rank \
         order put it at rows {first}..{} of {total}",
        csr.first_row,
        csr.first_row + csr.n_rows(),
        csr.global_rows,
        first + csr.n_rows()
    )))
}

impl<'p> Matrix<'p> {
    /// Builds the matrix from this rank's rows in one pass: exact preallocation and values
    /// (`MatSeqAIJSetPreallocationCSR` / `MatMPIAIJSetPreallocationCSR`), then assembled.
    ///
    /// `csr` holds global rows `csr.first_row .. csr.first_row + csr.n_rows()` of a
    /// `csr.global_rows`-square matrix, with global column indices; the ranks' blocks must tile
    /// the rows in rank order (as [`Petsc::owned_rows`] gives them). The cost is one copy of
    /// the entries, so building a new matrix every time step is fine.
    ///
    /// Collective: every rank calls it.
    pub fn from_csr(petsc: &'p Petsc, csr: &CsrMatrix) -> Result<Matrix<'p>, PetscError> {
        csr.validate().map_err(PetscError::InvalidMatrix)?;
        check_stacked(petsc, csr)?;
        let n_local = to_int("local rows", csr.n_rows())?;
        let n_global = to_int("global rows", csr.global_rows)?;
        // An empty block still needs the one offset 0.
        let zero = [0 as ffi::PetscInt];
        let row_ptr = if csr.row_ptr.is_empty() {
            &zero[..]
        } else {
            &csr.row_ptr[..]
        };
        let mut raw: ffi::Mat = std::ptr::null_mut();
        // SAFETY: the CSR arrays are valid for the lengths `validate` checked; PETSc copies
        // them. On error the partly built matrix is destroyed below.
        let built = unsafe {
            check(ffi::MatCreate(comm_world(), &mut raw))?;
            (|| {
                check(ffi::MatSetSizes(raw, n_local, n_local, n_global, n_global))?;
                check(ffi::MatSetType(raw, ffi::MATAIJ.as_ptr().cast()))?;
                // Only the one matching the actual type (seq or mpi) acts; the other is a no-op.
                check(ffi::MatSeqAIJSetPreallocationCSR(
                    raw,
                    row_ptr.as_ptr(),
                    csr.col.as_ptr(),
                    csr.val.as_ptr(),
                ))?;
                check(ffi::MatMPIAIJSetPreallocationCSR(
                    raw,
                    row_ptr.as_ptr(),
                    csr.col.as_ptr(),
                    csr.val.as_ptr(),
                ))
            })()
        };
        let mut m = Matrix {
            raw,
            rows: 0..0,
            global_rows: csr.global_rows,
            storage: None,
            _petsc: PhantomData,
            _not_send: PhantomData,
        };
        built?;
        // The rows `check_stacked` found: PETSc's layout stacks the local sizes the same way.
        m.rows = m.ownership_range()?;
        Ok(m)
    }

    /// As [`Matrix::from_csr`], but taking the CSR arrays, which PETSc then uses in place when
    /// the columns of every row are in increasing order: on one rank, for a block of every row
    /// (`first_row` 0 and `global_rows` the block's rows), as they are
    /// (`MatCreateSeqAIJWithArrays`); under MPI, split into this rank's diagonal and
    /// off-diagonal blocks (`MatCreateMPIAIJWithSplitArrays`, when every rank's rows are in
    /// order). That saves the row-by-row insertion of `Mat*AIJSetPreallocationCSR`, most of the
    /// cost of a new matrix each time step. Otherwise the entries are copied as by `from_csr`.
    ///
    /// ```
    /// use mps::petsc::{Matrix, Petsc, Vector};
    /// use mps::step::sparse::CsrMatrix;
    /// let petsc = Petsc::init(&[]).unwrap();
    /// let a = CsrMatrix { first_row: 0, global_rows: 2, row_ptr: vec![0, 2, 4],
    ///                     col: vec![0, 1, 0, 1], val: vec![2.0, -1.0, -1.0, 2.0] };
    /// let m = Matrix::from_csr_owned(&petsc, a).unwrap();
    /// let x = Vector::from_slice(&petsc, &[1.0, 2.0], 2).unwrap();
    /// let mut y = Vector::from_slice(&petsc, &[0.0, 0.0], 2).unwrap();
    /// m.mult(&x, &mut y).unwrap();
    /// let mut out = [0.0; 2];
    /// y.copy_to(&mut out).unwrap();
    /// assert_eq!(out, [0.0, 3.0]);
    ///
    /// // Two rows of a 3 x 3 matrix cannot be the whole matrix of a single rank: refused, as
    /// // by `from_csr` (a column 2 is valid for the 3 x 3 matrix, but lies beyond these rows).
    /// let part = CsrMatrix { first_row: 0, global_rows: 3, row_ptr: vec![0, 1, 2],
    ///                        col: vec![2, 1], val: vec![1.0, 1.0] };
    /// assert!(Matrix::from_csr_owned(&petsc, part).is_err());
    /// ```
    ///
    /// Collective: every rank calls it.
    pub fn from_csr_owned(petsc: &'p Petsc, csr: CsrMatrix) -> Result<Matrix<'p>, PetscError> {
        csr.validate().map_err(PetscError::InvalidMatrix)?;
        let sorted = (0..csr.n_rows()).all(|r| {
            let row = &csr.col[csr.row_ptr[r] as usize..csr.row_ptr[r + 1] as usize];
            row.windows(2).all(|w| w[0] < w[1])
        });
        // In place only for the whole matrix: `validate` checks the columns against
        // `global_rows`, and the matrix made here is n x n with n the rows held, so a block of
        // fewer rows than `global_rows` would let PETSc read past the end of x.
        let whole = csr.first_row == 0 && csr.n_rows() == csr.global_rows;
        if petsc.size() != 1 {
            // Every rank takes the same path: both are collective.
            if petsc.all(sorted)? {
                return Self::from_split_csr(petsc, csr);
            }
            return Self::from_csr(petsc, &csr);
        }
        if !whole || csr.n_rows() == 0 || !sorted {
            return Self::from_csr(petsc, &csr);
        }
        let n = to_int("rows", csr.n_rows())?;
        let global_rows = csr.global_rows;
        let CsrMatrix {
            mut row_ptr,
            mut col,
            mut val,
            ..
        } = csr;
        // Pointers taken while the arrays are owned here; moving the vectors into the Rc
        // below does not move their heap buffers.
        let (i, j, a) = (row_ptr.as_mut_ptr(), col.as_mut_ptr(), val.as_mut_ptr());
        let storage = Rc::new(InPlaceArrays {
            _blocks: vec![CsrArrays { row_ptr, col, val }],
        });
        let mut raw: ffi::Mat = std::ptr::null_mut();
        // SAFETY: one rank, so the communicator is a single process; the matrix is n x n with
        // n = the rows held = `global_rows`, so every column `validate` checked lies in 0..n;
        // the arrays are valid for the lengths `validate` checked, their columns sorted as
        // PETSc requires, and they live, unreachable from Rust, in `storage` as long as the
        // matrix and every KSP that holds it (see `storage`).
        check(unsafe { ffi::MatCreateSeqAIJWithArrays(comm_world(), n, n, i, j, a, &mut raw) })?;
        Ok(Matrix {
            raw,
            rows: 0..global_rows,
            global_rows,
            storage: Some(storage),
            _petsc: PhantomData,
            _not_send: PhantomData,
        })
    }

    /// [`Matrix::from_csr_owned`] under MPI: this rank's rows, validated, with the columns of
    /// every row in increasing order, split into the diagonal block (the columns of its own
    /// rows) and the off-diagonal one, which PETSc takes in place
    /// (`MatCreateMPIAIJWithSplitArrays`) instead of inserting the entries row by row.
    ///
    /// Collective: every rank calls it.
    fn from_split_csr(petsc: &Petsc, csr: CsrMatrix) -> Result<Matrix<'p>, PetscError> {
        check_stacked(petsc, &csr)?;
        let n = to_int("local rows", csr.n_rows())?;
        let global = to_int("global rows", csr.global_rows)?;
        let own = csr.first_row..csr.first_row + csr.n_rows();
        let (mut d, mut o) = CsrArrays::split(&csr, own);
        drop(csr);
        let mut raw: ffi::Mat = std::ptr::null_mut();
        // SAFETY: `validate` checked the CSR (row offsets within the entries, every column in
        // 0..global_rows), and the split keeps that: the diagonal block's columns lie in
        // 0..n, the off-diagonal block's in 0..global; both have n + 1 offsets from 0 and, as
        // the rows they come from, increasing columns in each row. The arrays live, unreachable
        // from Rust, in `storage` as long as the matrix and every KSP that holds it; PETSc
        // renumbers the off-diagonal columns in place, which no Rust code reads again. This
        // rank's rows are the ones PETSc's layout gives it (`check_stacked`, above).
        let rc = unsafe {
            ffi::MatCreateMPIAIJWithSplitArrays(
                comm_world(),
                n,
                n,
                global,
                global,
                d.row_ptr.as_mut_ptr(),
                d.col.as_mut_ptr(),
                d.val.as_mut_ptr(),
                o.row_ptr.as_mut_ptr(),
                o.col.as_mut_ptr(),
                o.val.as_mut_ptr(),
                &mut raw,
            )
        };
        // Owned by the matrix before the error is looked at: a partly built one is destroyed
        // before its arrays are freed.
        let mut m = Matrix {
            raw,
            rows: 0..0,
            global_rows: global as usize,
            storage: Some(Rc::new(InPlaceArrays {
                _blocks: vec![d, o],
            })),
            _petsc: PhantomData,
            _not_send: PhantomData,
        };
        check(rc)?;
        m.rows = m.ownership_range()?;
        Ok(m)
    }

    fn ownership_range(&self) -> Result<Range<usize>, PetscError> {
        let (mut a, mut b) = (0 as ffi::PetscInt, 0 as ffi::PetscInt);
        // SAFETY: `raw` is a set-up matrix.
        check(unsafe { ffi::MatGetOwnershipRange(self.raw, &mut a, &mut b) })?;
        Ok(a as usize..b as usize)
    }

    /// Global rows owned by this rank.
    pub fn rows(&self) -> Range<usize> {
        self.rows.clone()
    }

    /// Number of rows owned by this rank.
    pub fn local_rows(&self) -> usize {
        self.rows.len()
    }

    /// Number of rows of the whole matrix.
    pub fn global_rows(&self) -> usize {
        self.global_rows
    }

    /// PETSc's type name: `seqaij` or `mpiaij`.
    pub fn type_name(&self) -> Result<String, PetscError> {
        let mut t: ffi::MatType = std::ptr::null();
        // SAFETY: valid matrix and out-pointer.
        check(unsafe { ffi::MatGetType(self.raw, &mut t) })?;
        Ok(type_string(t))
    }

    /// Tells PETSc the matrix is symmetric (lets Cholesky-type solvers such as MUMPS use it).
    pub fn set_symmetric(&mut self, symmetric: bool) -> Result<(), PetscError> {
        let flag = if symmetric {
            ffi::PetscBool::PETSC_TRUE
        } else {
            ffi::PetscBool::PETSC_FALSE
        };
        // SAFETY: valid matrix.
        check(unsafe { ffi::MatSetOption(self.raw, ffi::MatOption::MAT_SYMMETRIC, flag) })
    }

    /// The same matrix in hypre's format (`MatConvert` to `MATHYPRE`), this one freed: hypre's
    /// preconditioners take it as it is, where from AIJ they would make that copy themselves
    /// and keep this matrix beside it. Collective.
    pub fn into_hypre(self) -> Result<Matrix<'p>, PetscError> {
        let mut raw: ffi::Mat = std::ptr::null_mut();
        // SAFETY: valid, assembled matrix and out-pointer; the new matrix owns its entries.
        check(unsafe {
            ffi::MatConvert(
                self.raw,
                ffi::MATHYPRE.as_ptr().cast(),
                ffi::MatReuse::MAT_INITIAL_MATRIX,
                &mut raw,
            )
        })?;
        let mut m = Matrix {
            raw,
            rows: self.rows.clone(),
            global_rows: self.global_rows,
            storage: None,
            _petsc: PhantomData,
            _not_send: PhantomData,
        };
        m.set_symmetric(true)?;
        Ok(m)
    }

    /// y = A x. Collective.
    pub fn mult(&self, x: &Vector<'_>, y: &mut Vector<'_>) -> Result<(), PetscError> {
        // SAFETY: valid objects; PETSc checks the layouts agree.
        check(unsafe { ffi::MatMult(self.raw, x.raw, y.raw) })
    }

    /// Whether `solver` (a PETSc `MatSolverType` such as `petsc`, `mumps`, `superlu_dist`,
    /// `cholmod`) can factor this matrix's type with `kind`.
    pub fn factor_available(&self, solver: &str, kind: FactorKind) -> Result<bool, PetscError> {
        let solver = cstring("solver type", solver)?;
        let mut flag = ffi::PetscBool::PETSC_FALSE;
        // SAFETY: valid matrix, C string and out-pointer.
        let rc =
            unsafe { ffi::MatGetFactorAvailable(self.raw, solver.as_ptr(), kind.raw(), &mut flag) };
        if rc != 0 {
            discard(rc);
            return Ok(false);
        }
        Ok(flag == ffi::PetscBool::PETSC_TRUE)
    }
}

impl Drop for Matrix<'_> {
    fn drop(&mut self) {
        // SAFETY: `raw` was created by MatCreate (or is NULL, which MatDestroy accepts).
        let rc = unsafe { ffi::MatDestroy(&mut self.raw) };
        if let Err(e) = check(rc) {
            eprintln!("warning: MatDestroy failed: {e}");
        }
    }
}
