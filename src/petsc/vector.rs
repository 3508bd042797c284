//! PETSc vectors (`VECSTANDARD`: `seq` on one rank, `mpi` on several).

use std::marker::PhantomData;

use petsc_sys as ffi;

use super::error::{check, PetscError};
use super::init::{comm_world, Petsc};

/// A distributed vector; this rank holds `local_len()` consecutive entries.
pub struct Vector<'p> {
    pub(crate) raw: ffi::Vec,
    local_len: usize,
    global_len: usize,
    _petsc: PhantomData<&'p Petsc>,
    _not_send: PhantomData<*const ()>,
}

fn to_int(what: &'static str, value: usize) -> Result<ffi::PetscInt, PetscError> {
    ffi::PetscInt::try_from(value).map_err(|_| PetscError::TooLarge { what, value })
}

impl<'p> Vector<'p> {
    /// A zero vector with `local_len` entries on this rank and `global_len` in all. Collective;
    /// the local lengths must add up to `global_len` (PETSc checks).
    pub fn zeros(
        _petsc: &'p Petsc,
        local_len: usize,
        global_len: usize,
    ) -> Result<Vector<'p>, PetscError> {
        let (n, big_n) = (
            to_int("local length", local_len)?,
            to_int("global length", global_len)?,
        );
        let mut raw: ffi::Vec = std::ptr::null_mut();
        // SAFETY: out-pointer valid; on error after VecCreate the Vector's Drop destroys it.
        check(unsafe { ffi::VecCreate(comm_world(), &mut raw) })?;
        let v = Vector {
            raw,
            local_len,
            global_len,
            _petsc: PhantomData,
            _not_send: PhantomData,
        };
        // SAFETY: valid vector; VECSTANDARD is a NUL-terminated type name.
        unsafe {
            check(ffi::VecSetSizes(v.raw, n, big_n))?;
            check(ffi::VecSetType(v.raw, ffi::VECSTANDARD.as_ptr().cast()))?;
            check(ffi::VecZeroEntries(v.raw))?;
        }
        Ok(v)
    }

    /// A vector holding `local` on this rank (a copy), `global_len` entries in all. Collective.
    pub fn from_slice(
        petsc: &'p Petsc,
        local: &[f64],
        global_len: usize,
    ) -> Result<Vector<'p>, PetscError> {
        let mut v = Vector::zeros(petsc, local.len(), global_len)?;
        v.copy_from(local)?;
        Ok(v)
    }

    /// Entries on this rank.
    pub fn local_len(&self) -> usize {
        self.local_len
    }

    /// Entries on all ranks.
    pub fn global_len(&self) -> usize {
        self.global_len
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), PetscError> {
        if got == self.local_len {
            Ok(())
        } else {
            Err(PetscError::Length {
                what,
                expected: self.local_len,
                got,
            })
        }
    }

    /// Copies this rank's entries into `out` (`out.len()` must be `local_len()`).
    pub fn copy_to(&self, out: &mut [f64]) -> Result<(), PetscError> {
        self.check_len("Vector::copy_to output", out.len())?;
        let mut p: *const f64 = std::ptr::null();
        // SAFETY: VecGetArrayRead gives `local_len` readable entries until the restore.
        unsafe {
            check(ffi::VecGetArrayRead(self.raw, &mut p))?;
            if self.local_len > 0 {
                out.copy_from_slice(std::slice::from_raw_parts(p, self.local_len));
            }
            check(ffi::VecRestoreArrayRead(self.raw, &mut p))
        }
    }

    /// Overwrites this rank's entries with `src` (`src.len()` must be `local_len()`).
    pub fn copy_from(&mut self, src: &[f64]) -> Result<(), PetscError> {
        self.check_len("Vector::copy_from input", src.len())?;
        let mut p: *mut f64 = std::ptr::null_mut();
        // SAFETY: VecGetArray gives `local_len` writable entries until the restore.
        unsafe {
            check(ffi::VecGetArray(self.raw, &mut p))?;
            if self.local_len > 0 {
                std::slice::from_raw_parts_mut(p, self.local_len).copy_from_slice(src);
            }
            check(ffi::VecRestoreArray(self.raw, &mut p))
        }
    }

    /// This rank's entries as a new `Vec`.
    pub fn to_vec(&self) -> Result<Vec<f64>, PetscError> {
        let mut out = vec![0.0; self.local_len];
        self.copy_to(&mut out)?;
        Ok(out)
    }

    /// self += alpha x. Collective only in the sense that every rank updates its part.
    pub fn axpy(&mut self, alpha: f64, x: &Vector<'_>) -> Result<(), PetscError> {
        // SAFETY: valid vectors; PETSc checks the layouts agree.
        check(unsafe { ffi::VecAXPY(self.raw, alpha, x.raw) })
    }

    fn norm(&self, kind: ffi::NormType) -> Result<f64, PetscError> {
        let mut r = 0.0;
        // SAFETY: valid vector and out-pointer.
        check(unsafe { ffi::VecNorm(self.raw, kind, &mut r) })?;
        Ok(r)
    }

    /// max |v_i| over all ranks. Collective.
    pub fn norm_max(&self) -> Result<f64, PetscError> {
        self.norm(ffi::NormType::NORM_INFINITY)
    }

    /// sqrt(sum v_i^2) over all ranks. Collective.
    pub fn norm_2(&self) -> Result<f64, PetscError> {
        self.norm(ffi::NormType::NORM_2)
    }
}

impl Drop for Vector<'_> {
    fn drop(&mut self) {
        // SAFETY: created by VecCreate; VecDestroy accepts NULL.
        let rc = unsafe { ffi::VecDestroy(&mut self.raw) };
        if let Err(e) = check(rc) {
            eprintln!("warning: VecDestroy failed: {e}");
        }
    }
}
