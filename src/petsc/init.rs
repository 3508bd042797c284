//! The `Petsc` guard: `PetscInitialize` on creation, `PetscFinalize` on drop.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString, OsString};
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use petsc_sys as ffi;

use super::error::{check, record_error, PetscError};
use super::options::split_rows;

/// Set by the first `Petsc::init`: MPI (hence PETSc) can be initialised once per process.
static INITIALISED: AtomicBool = AtomicBool::new(false);

/// Options that PETSc reads only inside `PetscFinalize` (after [`Petsc::unused_options`] has
/// looked), so they must not be reported as unused.
const READ_AT_FINALIZE: &[&str] = &[
    "citations",
    "malloc_dump",
    "malloc_view",
    "malloc_view_threshold",
    "memory_view",
    "objects_dump",
    "options_left",
    "options_view",
];

/// PETSc, initialised for this process. Every PETSc object borrows it, so none outlives
/// `PetscFinalize`.
///
/// Options reach PETSc's database, in increasing precedence, from `~/.petscrc`,
/// `PETSC_OPTIONS`, `-options_file FILE` and the `args` given to [`Petsc::init`].
///
/// Not `Send`/`Sync`: PETSc is used from the thread that initialised it.
pub struct Petsc {
    rank: usize,
    size: usize,
    /// Options the program set with `set_default` (names without the dash): not the user's,
    /// so not reported as unused.
    defaults: RefCell<Vec<String>>,
    // PETSc keeps pointers into argv (PetscGetArgs): these must live until PetscFinalize.
    _args: Vec<CString>,
    _argv: Vec<*mut c_char>,
    _not_send: PhantomData<*const ()>,
}

/// An argument as PETSc gets it: the bytes the operating system gave (on Unix any bytes but
/// NUL), UTF-8 or not.
fn arg_cstring(what: &'static str, s: &OsString) -> Result<CString, PetscError> {
    use std::os::unix::ffi::OsStrExt;
    CString::new(s.as_bytes()).map_err(|_| PetscError::Nul {
        what,
        value: s.to_string_lossy().into_owned(),
    })
}

pub(crate) fn cstring(what: &'static str, s: &str) -> Result<CString, PetscError> {
    CString::new(s).map_err(|_| PetscError::Nul {
        what,
        value: s.to_string(),
    })
}

/// `name` with exactly one leading dash, as PETSc's options functions want it.
fn option_name(name: &str) -> Result<CString, PetscError> {
    cstring("option name", &format!("-{}", name.trim_start_matches('-')))
}

/// `PETSC_COMM_WORLD`, valid between PetscInitialize and PetscFinalize.
pub(crate) fn comm_world() -> ffi::MPI_Comm {
    // SAFETY: a plain read of PETSc's global communicator handle (set by PetscInitialize).
    unsafe { ffi::PETSC_COMM_WORLD }
}

impl Petsc {
    /// Initialises MPI and PETSc with `args` (PETSc-style options, e.g. `["-ksp_type", "cg"]`;
    /// no program name), installs an error handler that turns every error into a
    /// [`PetscError`] carrying PETSc's message, and defaults to `-no_signal_handler` (so a
    /// crash is not turned into an `MPI_Abort`; give `-no_signal_handler false` to get PETSc's
    /// handler back).
    ///
    /// The arguments are handed over as the bytes they are, UTF-8 or not.
    ///
    /// Fails with [`PetscError::AlreadyInitialized`] on a second call in the same process, and
    /// with [`PetscError::Mpi`] when MPI cannot tell this process's rank or the number of
    /// processes.
    pub fn init(args: &[OsString]) -> Result<Petsc, PetscError> {
        if INITIALISED.swap(true, Ordering::SeqCst) {
            return Err(PetscError::AlreadyInitialized);
        }
        let mut owned = vec![cstring("program name", "mps")?];
        for a in args {
            owned.push(arg_cstring("PETSc option", a)?);
        }
        let mut argv: Vec<*mut c_char> = owned.iter().map(|s| s.as_ptr() as *mut c_char).collect();
        argv.push(std::ptr::null_mut());
        let mut argc = (argv.len() - 1) as c_int;
        let mut argv_ptr = argv.as_mut_ptr();
        let no_handler = option_name("no_signal_handler")?;
        // SAFETY: options may be set before PetscInitialize (it creates the default database on
        // demand); argv is NULL-terminated, its strings outlive PETSc (kept in `Petsc`), and
        // PETSc only reads them.
        unsafe {
            // Set before the files/env/argv are read, so every user source overrides it.
            check(ffi::PetscOptionsSetValue(
                std::ptr::null_mut(),
                no_handler.as_ptr(),
                std::ptr::null(),
            ))?;
            // Before PetscInitialize, so that errors in the options themselves (a missing
            // -options_file, say) come back with their message too, not as a printed traceback.
            check(ffi::PetscPushErrorHandler(
                Some(record_error),
                std::ptr::null_mut(),
            ))?;
            let rc =
                ffi::PetscInitialize(&mut argc, &mut argv_ptr, std::ptr::null(), std::ptr::null());
            // On failure MPI may be up without PETSc. It is left so: MPI_Finalize could block
            // on ranks still inside PetscInitialize (rank 0 alone reads -options_file), while
            // exiting lets mpirun end the others.
            check(rc)?;
        }
        let (mut rank, mut size) = (-1 as c_int, 0 as c_int);
        // SAFETY: MPI is initialised; out-pointers are valid.
        let (rc_rank, rc_size) = unsafe {
            (
                ffi::MPI_Comm_rank(comm_world(), &mut rank),
                ffi::MPI_Comm_size(comm_world(), &mut size),
            )
        };
        // Never guess: a process that took itself for rank 0 of 1 would write every file as
        // the only process, over the other ranks' (the default MPI error handler aborts first;
        // this is for one that returns).
        let failed = if rc_rank != 0 {
            Some(format!("MPI_Comm_rank returned error {rc_rank}"))
        } else if rc_size != 0 {
            Some(format!("MPI_Comm_size returned error {rc_size}"))
        } else if size < 1 || rank < 0 || rank >= size {
            Some(format!("MPI gave rank {rank} of {size} processes"))
        } else {
            None
        };
        if let Some(message) = failed {
            // PETSc is left initialised, as after a failed PetscInitialize above: finalising
            // is collective and could wait for ranks that never come.
            return Err(PetscError::Mpi(message));
        }
        Ok(Petsc {
            rank: rank as usize,
            size: size as usize,
            defaults: RefCell::new(Vec::new()),
            _args: owned,
            _argv: argv,
            _not_send: PhantomData,
        })
    }

    /// This process's rank in `PETSC_COMM_WORLD`.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Number of processes in `PETSC_COMM_WORLD`.
    pub fn size(&self) -> usize {
        self.size
    }

    /// The rows this rank owns when `global` rows are split the way PETSc splits them with
    /// `PETSC_DECIDE` (see [`split_rows`]).
    pub fn owned_rows(&self, global: usize) -> Range<usize> {
        split_rows(global, self.size, self.rank)
    }

    /// PETSc's version string, e.g. "Petsc Release Version 3.18.5, Feb 27, 2023".
    pub fn version(&self) -> String {
        let mut buf = [0 as c_char; 256];
        // SAFETY: PetscGetVersion writes a NUL-terminated string of at most `len` bytes.
        let rc = unsafe { ffi::PetscGetVersion(buf.as_mut_ptr(), buf.len()) };
        if check(rc).is_err() {
            return "unknown PETSc version".into();
        }
        // SAFETY: NUL-terminated by PetscGetVersion (buffer zeroed besides).
        unsafe { CStr::from_ptr(buf.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_string()
    }

    /// The MPI library's own version string (`MPI_Get_library_version`), first line.
    pub fn mpi_version(&self) -> String {
        let mut buf = vec![0 as c_char; ffi::MPI_MAX_LIBRARY_VERSION_STRING as usize + 1];
        let mut len: c_int = 0;
        // SAFETY: the buffer holds MPI_MAX_LIBRARY_VERSION_STRING characters plus NUL.
        let rc = unsafe { ffi::MPI_Get_library_version(buf.as_mut_ptr(), &mut len) };
        if rc != 0 {
            return "unknown MPI".into();
        }
        // SAFETY: MPI NUL-terminates the string.
        let s = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
        s.lines()
            .next()
            .unwrap_or("")
            .trim()
            .trim_end_matches(',')
            .to_string()
    }

    /// Flushes PETSc's (C) stdout, where `-ksp_monitor`, `-ksp_view` etc. write, so that what
    /// Rust prints next comes after it even when stdout is a pipe or file (C buffers it fully
    /// then).
    pub fn flush_stdout(&self) {
        // SAFETY: PETSC_STDOUT is PETSc's FILE* for stdout, valid while PETSc is initialised.
        unsafe {
            let out = ffi::PETSC_STDOUT;
            if !out.is_null() {
                ffi::fflush(out);
            }
        }
    }

    /// Whether option `name` (with or without its leading `-`) is in PETSc's database, from
    /// any source. Marks it as used.
    pub fn has_option(&self, name: &str) -> Result<bool, PetscError> {
        let name = option_name(name)?;
        let mut set = ffi::PetscBool::PETSC_FALSE;
        // SAFETY: NULL selects the default database and no prefix.
        check(unsafe {
            ffi::PetscOptionsHasName(
                std::ptr::null_mut(),
                std::ptr::null(),
                name.as_ptr(),
                &mut set,
            )
        })?;
        Ok(set == ffi::PetscBool::PETSC_TRUE)
    }

    /// For a block of `rows` rows on each rank, stacked in rank order: (the first row of this
    /// rank's block, the rows of all blocks). Collective.
    pub fn stacked_rows(&self, rows: usize) -> (usize, usize) {
        if self.size() == 1 {
            return (0, rows);
        }
        use mpi::traits::CommunicatorCollectives;
        let world = mpi::topology::SimpleCommunicator::world();
        let (x, mut upto, mut total) = (rows as u64, 0u64, 0u64);
        let sum = mpi::collective::SystemOperation::sum();
        world.scan_into(&x, &mut upto, sum);
        world.all_reduce_into(&x, &mut total, sum);
        ((upto - x) as usize, total as usize)
    }

    /// Whether `b` holds on every rank (a logical and over `PETSC_COMM_WORLD`). Collective.
    pub fn all(&self, b: bool) -> Result<bool, PetscError> {
        if self.size() == 1 {
            return Ok(b);
        }
        use mpi::traits::CommunicatorCollectives;
        // PETSc has initialised MPI: the world communicator is PETSc's (see `crate::domain`).
        let world = mpi::topology::SimpleCommunicator::world();
        let (x, mut y) = (u8::from(b), 0u8);
        world.all_reduce_into(&x, &mut y, mpi::collective::SystemOperation::min());
        Ok(y == 1)
    }

    /// The value of option `name` as given (`Some("")` for a flag without value), if given.
    /// Marks it as used.
    pub fn get_string(&self, name: &str) -> Result<Option<String>, PetscError> {
        let name = option_name(name)?;
        let mut buf = vec![0 as c_char; 4096];
        let mut set = ffi::PetscBool::PETSC_FALSE;
        // SAFETY: NULL selects the default database and no prefix; PETSc writes at most
        // `buf.len()` bytes, NUL-terminated, into `buf`.
        check(unsafe {
            ffi::PetscOptionsGetString(
                std::ptr::null_mut(),
                std::ptr::null(),
                name.as_ptr(),
                buf.as_mut_ptr(),
                buf.len(),
                &mut set,
            )
        })?;
        if set != ffi::PetscBool::PETSC_TRUE {
            return Ok(None);
        }
        let bytes: Vec<u8> = buf
            .iter()
            .take_while(|&&c| c != 0)
            .map(|&c| c as u8)
            .collect();
        Ok(Some(String::from_utf8_lossy(&bytes).into_owned()))
    }

    /// Sets option `name` to `value` unless the user gave it (on the command line, in
    /// `PETSC_OPTIONS` or an options file). Returns whether the default was applied.
    ///
    /// Must be called before the objects that read the option are configured (e.g. before
    /// [`Ksp::new`](super::Ksp::new) for `-ksp_type`).
    pub fn set_default(&self, name: &str, value: &str) -> Result<bool, PetscError> {
        if self.has_option(name)? {
            return Ok(false);
        }
        let (c_name, c_value) = (option_name(name)?, cstring("option value", value)?);
        // SAFETY: valid C strings; PETSc copies them.
        check(unsafe {
            ffi::PetscOptionsSetValue(std::ptr::null_mut(), c_name.as_ptr(), c_value.as_ptr())
        })?;
        self.defaults
            .borrow_mut()
            .push(name.trim_start_matches('-').to_string());
        Ok(true)
    }

    /// Sets option `name` to `value` (`None`: a flag without value), overriding whatever the
    /// user gave. Objects created afterwards see it: e.g. a solver study sets `-ksp_type` and
    /// `-pc_type` before each [`Ksp::new`](super::Ksp::new).
    pub fn set_option(&self, name: &str, value: Option<&str>) -> Result<(), PetscError> {
        let c_name = option_name(name)?;
        let c_value = value.map(|v| cstring("option value", v)).transpose()?;
        // SAFETY: valid C strings (or NULL for no value); PETSc copies them.
        check(unsafe {
            ffi::PetscOptionsSetValue(
                std::ptr::null_mut(),
                c_name.as_ptr(),
                c_value.as_ref().map_or(std::ptr::null(), |v| v.as_ptr()),
            )
        })
    }

    /// Options in PETSc's database that nothing has used so far, as `-name value` (what
    /// `-options_left` reports at exit). Call it after the work is done, just before dropping
    /// the guard. Options PETSc reads only while finalising (`-malloc_dump`, `-memory_view`,
    /// ...) and the program's own [`set_default`](Self::set_default)s are left out. Empty if
    /// PETSc cannot list them.
    pub fn unused_options(&self) -> Vec<String> {
        let mut n: ffi::PetscInt = 0;
        let mut names: *mut *mut c_char = std::ptr::null_mut();
        let mut values: *mut *mut c_char = std::ptr::null_mut();
        // SAFETY: PETSc allocates two arrays of `n` pointers into its database, which stay valid
        // until PetscOptionsLeftRestore frees the arrays.
        unsafe {
            if check(ffi::PetscOptionsLeftGet(
                std::ptr::null_mut(),
                &mut n,
                &mut names,
                &mut values,
            ))
            .is_err()
            {
                return Vec::new();
            }
            let mut out = Vec::new();
            for i in 0..n.max(0) as usize {
                let name = names.add(i).read();
                if name.is_null() {
                    continue;
                }
                let name = CStr::from_ptr(name).to_string_lossy();
                let name = name.trim_start_matches('-');
                if READ_AT_FINALIZE.contains(&name)
                    || self.defaults.borrow().iter().any(|d| d == name)
                {
                    continue;
                }
                let value = values.add(i).read();
                out.push(if value.is_null() {
                    format!("-{name}")
                } else {
                    format!("-{name} {}", CStr::from_ptr(value).to_string_lossy())
                });
            }
            let _ = check(ffi::PetscOptionsLeftRestore(
                std::ptr::null_mut(),
                &mut n,
                &mut names,
                &mut values,
            ));
            out
        }
    }
}

impl Drop for Petsc {
    fn drop(&mut self) {
        // SAFETY: every PETSc object borrows the guard, so all are destroyed by now.
        let rc = unsafe { ffi::PetscFinalize() };
        if let Err(e) = check(rc) {
            eprintln!("warning: PetscFinalize failed: {e}");
        }
    }
}
