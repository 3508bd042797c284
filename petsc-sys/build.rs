//! Finds PETSc (and the MPI it was built with), checks that its configuration is the one the Rust
//! side assumes (real double scalars, 32-bit indices), links it, and generates the raw bindings
//! with bindgen.
//!
//! Lookup order: `PETSC_DIR` (+ optional `PETSC_ARCH`) when set, else `pkg-config PETSc >= 3.18`.
//! MPI's include directories come from `mpicc -showme:incdirs` (Open MPI) or `mpicc -show`
//! (MPICH), because Debian's `PETSc.pc` does not list them.
//!
//! Every failure names the Debian package that provides what is missing.

use std::collections::BTreeMap;
use std::env;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const MIN_MAJOR: u32 = 3;
const MIN_MINOR: u32 = 18;

/// Where PETSc lives and how to link it.
struct Petsc {
    include_dirs: Vec<PathBuf>,
    lib_dirs: Vec<PathBuf>,
    /// PETSC_DIR as PETSc itself knows it (from petscconf.h, else the lookup).
    source: String,
}

/// MPI's compile and link flags, as the compiler wrapper reports them.
#[derive(Default)]
struct Mpi {
    include_dirs: Vec<PathBuf>,
    lib_dirs: Vec<PathBuf>,
    libs: Vec<String>,
}

fn main() {
    if let Err(message) = run() {
        // A panic from a build script prints its message; make it stand out from cargo's noise.
        eprintln!("\n==== petsc-sys: {message}\n");
        panic!("petsc-sys: {message}");
    }
}

fn run() -> Result<(), String> {
    for var in [
        "PETSC_DIR",
        "PETSC_ARCH",
        "PKG_CONFIG_PATH",
        "MPICC",
        "LIBCLANG_PATH",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    println!("cargo:rerun-if-changed=build.rs");

    let petsc = find_petsc()?;
    let conf_path = find_header(&petsc.include_dirs, "petscconf.h").ok_or_else(|| {
        format!(
            "petscconf.h not found in {:?}; install the Debian package petsc-dev",
            petsc.include_dirs
        )
    })?;
    let defines = parse_defines(&conf_path)?;
    check_configuration(&defines, &conf_path)?;
    let version = read_version(&petsc.include_dirs)?;
    if (version.0, version.1) < (MIN_MAJOR, MIN_MINOR) {
        return Err(format!(
            "PETSc {}.{}.{} found in {}, but {MIN_MAJOR}.{MIN_MINOR} or newer is needed; \
             install the Debian package petsc-dev (Debian 12 ships 3.18)",
            version.0, version.1, version.2, petsc.source
        ));
    }

    let mpi = find_mpi(&petsc.include_dirs)?;
    for dir in &mpi.lib_dirs {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    for lib in &mpi.libs {
        println!("cargo:rustc-link-lib={lib}");
    }

    // Metadata for dependents' build scripts (DEP_PETSC_*), e.g. the rpath of the top-level crate.
    if let Some(dir) = petsc.lib_dirs.first() {
        println!("cargo:lib_dir={}", dir.display());
    }
    println!("cargo:version={}.{}.{}", version.0, version.1, version.2);

    let out_dir = PathBuf::from(env::var("OUT_DIR").map_err(|e| e.to_string())?);
    write_config(&out_dir, &petsc, &defines, &version)?;

    let mut include_dirs = petsc.include_dirs.clone();
    include_dirs.extend(mpi.include_dirs.iter().cloned());
    generate_bindings(&include_dirs, &out_dir)
}

fn find_petsc() -> Result<Petsc, String> {
    if let Some(dir) = env::var_os("PETSC_DIR").filter(|d| !d.is_empty()) {
        return petsc_from_dir(Path::new(&dir));
    }
    let probe = |name: &str| {
        pkg_config::Config::new()
            .atleast_version(&format!("{MIN_MAJOR}.{MIN_MINOR}"))
            .probe(name)
    };
    // Debian's file is PETSc.pc; some installs name it petsc.pc.
    let lib = probe("PETSc")
        .or_else(|e| probe("petsc").map_err(|_| e))
        .map_err(|e| {
            format!(
            "PETSc >= {MIN_MAJOR}.{MIN_MINOR} not found. Install the Debian packages petsc-dev \
             and pkg-config (apt-get install petsc-dev pkg-config), or set PETSC_DIR (and \
             PETSC_ARCH) to a PETSc build.\npkg-config said: {e}"
        )
        })?;
    Ok(Petsc {
        include_dirs: lib.include_paths.clone(),
        lib_dirs: lib.link_paths.clone(),
        source: "pkg-config PETSc".into(),
    })
}

/// A PETSc tree given by PETSC_DIR/PETSC_ARCH: either a build tree (`$PETSC_DIR/$PETSC_ARCH/...`)
/// or an installed prefix (`$PETSC_DIR/include`, `$PETSC_DIR/lib`).
fn petsc_from_dir(dir: &Path) -> Result<Petsc, String> {
    let arch = env::var("PETSC_ARCH").unwrap_or_default();
    let arch_dir = dir.join(&arch);
    let include_dirs: Vec<PathBuf> = [arch_dir.join("include"), dir.join("include")]
        .into_iter()
        .filter(|p| p.is_dir())
        .fold(Vec::new(), |mut v, p| {
            if !v.contains(&p) {
                v.push(p);
            }
            v
        });
    let lib_dir = arch_dir.join("lib");
    if include_dirs.is_empty() || !lib_dir.is_dir() {
        return Err(format!(
            "PETSC_DIR={} PETSC_ARCH={arch:?} has no include/ and lib/ directories; \
             fix the variables, or unset them to use the Debian package petsc-dev through pkg-config",
            dir.display()
        ));
    }
    // Debian names the library libpetsc_real.so / libpetsc_complex.so; a source build, libpetsc.so.
    let lib_name = ["petsc", "petsc_real"]
        .into_iter()
        .find(|name| {
            lib_dir.join(format!("lib{name}.so")).exists()
                || lib_dir.join(format!("lib{name}.a")).exists()
                || lib_dir.join(format!("lib{name}.dylib")).exists()
        })
        .ok_or_else(|| {
            format!(
                "no libpetsc.so or libpetsc_real.so in {}",
                lib_dir.display()
            )
        })?;
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib={lib_name}");
    Ok(Petsc {
        include_dirs,
        lib_dirs: vec![lib_dir],
        source: format!("PETSC_DIR={} PETSC_ARCH={arch}", dir.display()),
    })
}

fn find_header(dirs: &[PathBuf], name: &str) -> Option<PathBuf> {
    dirs.iter().map(|d| d.join(name)).find(|p| p.is_file())
}

/// `#define NAME VALUE` lines of a header, in order.
fn parse_defines(path: &Path) -> Result<BTreeMap<String, String>, String> {
    println!("cargo:rerun-if-changed={}", path.display());
    let text =
        fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(text
        .lines()
        .filter_map(|line| {
            let rest = line.trim_start().strip_prefix("#define")?;
            let mut parts = rest.trim().splitn(2, char::is_whitespace);
            let name = parts.next()?.to_string();
            if name.contains('(') {
                return None;
            }
            Some((name, parts.next().unwrap_or("").trim().to_string()))
        })
        .collect())
}

/// The Rust side hands `&[f64]` and `&[i32]` straight to PETSc: anything else must not build.
fn check_configuration(defines: &BTreeMap<String, String>, conf: &Path) -> Result<(), String> {
    let fix = "install the Debian package petsc-dev (real double, 32-bit indices: \
               /usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real), select it with \
               `update-alternatives --config petsc`, or point PETSC_DIR/PETSC_ARCH at such a build";
    if defines.contains_key("PETSC_USE_COMPLEX") {
        return Err(format!(
            "{} is a complex-scalar PETSc; mps needs real scalars: {fix}",
            conf.display()
        ));
    }
    if !defines.contains_key("PETSC_USE_REAL_DOUBLE") {
        return Err(format!(
            "{} is not a double-precision PETSc (PETSC_USE_REAL_DOUBLE undefined): {fix}",
            conf.display()
        ));
    }
    if defines.contains_key("PETSC_USE_64BIT_INDICES") {
        return Err(format!(
            "{} uses 64-bit indices (PETSC_USE_64BIT_INDICES); mps needs 32-bit PetscInt: {fix}",
            conf.display()
        ));
    }
    Ok(())
}

fn read_version(include_dirs: &[PathBuf]) -> Result<(u32, u32, u32), String> {
    let path = find_header(include_dirs, "petscversion.h").ok_or_else(|| {
        "petscversion.h not found; install the Debian package petsc-dev".to_string()
    })?;
    let defines = parse_defines(&path)?;
    let get = |name: &str| -> Result<u32, String> {
        defines
            .get(name)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{name} missing from {}", path.display()))
    };
    Ok((
        get("PETSC_VERSION_MAJOR")?,
        get("PETSC_VERSION_MINOR")?,
        get("PETSC_VERSION_SUBMINOR")?,
    ))
}

fn run_mpicc(mpicc: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(mpicc).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn find_mpi(petsc_includes: &[PathBuf]) -> Result<Mpi, String> {
    let mpicc = env::var("MPICC").unwrap_or_else(|_| "mpicc".into());
    // Open MPI.
    if let Some(inc) = run_mpicc(&mpicc, &["-showme:incdirs"]) {
        let dirs = |s: String| s.split_whitespace().map(PathBuf::from).collect::<Vec<_>>();
        return Ok(Mpi {
            include_dirs: dirs(inc),
            lib_dirs: run_mpicc(&mpicc, &["-showme:libdirs"])
                .map(dirs)
                .unwrap_or_default(),
            libs: run_mpicc(&mpicc, &["-showme:libs"])
                .map(|s| s.split_whitespace().map(String::from).collect())
                .unwrap_or_else(|| vec!["mpi".into()]),
        });
    }
    // MPICH and derivatives: parse the full command line.
    if let Some(line) = run_mpicc(&mpicc, &["-show"]) {
        let mut mpi = Mpi::default();
        for word in line.split_whitespace() {
            if let Some(d) = word.strip_prefix("-I") {
                mpi.include_dirs.push(d.into());
            } else if let Some(d) = word.strip_prefix("-L") {
                mpi.lib_dirs.push(d.into());
            } else if let Some(l) = word.strip_prefix("-l") {
                mpi.libs.push(l.into());
            }
        }
        return Ok(mpi);
    }
    // A PETSc that ships its own mpi.h (e.g. --download-mpich into the PETSc prefix).
    if find_header(petsc_includes, "mpi.h").is_some() {
        return Ok(Mpi {
            libs: vec!["mpi".into()],
            ..Mpi::default()
        });
    }
    Err(format!(
        "`{mpicc} -showme:incdirs` failed: MPI's compiler wrapper is missing. Install the Debian \
         package libopenmpi-dev (or mpi-default-dev), which petsc-dev normally pulls in, \
         or set MPICC to your MPI's C compiler wrapper"
    ))
}

/// `petsc_sys::config`: PETSc's build configuration, for `mps info`.
fn write_config(
    out_dir: &Path,
    petsc: &Petsc,
    defines: &BTreeMap<String, String>,
    version: &(u32, u32, u32),
) -> Result<(), String> {
    let configure_options = find_header(&petsc.include_dirs, "petscconfiginfo.h")
        .and_then(|p| fs::read_to_string(p).ok())
        .and_then(|text| {
            let start = text.find('"')? + 1;
            let end = text.rfind('"')?;
            (end > start).then(|| text[start..end].replace("\\\"", "\"").replace("\\\\", "\\"))
        })
        .unwrap_or_default();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// PETSc version the bindings were generated from.\n\
         pub const VERSION: (u32, u32, u32) = ({}, {}, {});",
        version.0, version.1, version.2
    );
    let _ = writeln!(
        s,
        "/// How the build found PETSc.\npub const FOUND_BY: &str = {:?};",
        petsc.source
    );
    let _ = writeln!(
        s,
        "/// PETSc's include directories.\npub const INCLUDE_DIRS: &[&str] = &{:?};",
        petsc
            .include_dirs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
    );
    let _ = writeln!(
        s,
        "/// PETSc's library directories.\npub const LIB_DIRS: &[&str] = &{:?};",
        petsc
            .lib_dirs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
    );
    let _ = writeln!(
        s,
        "/// The `./configure` command line PETSc was built with (petscconfiginfo.h).\n\
         pub const CONFIGURE_OPTIONS: &str = {configure_options:?};"
    );
    let _ = writeln!(
        s,
        "/// Every `#define` of petscconf.h as (name, value), sorted by name.\n\
         pub const DEFINES: &[(&str, &str)] = &["
    );
    for (k, v) in defines {
        let _ = writeln!(s, "    ({k:?}, {v:?}),");
    }
    s.push_str("];\n");
    fs::write(out_dir.join("config.rs"), s).map_err(|e| format!("cannot write config.rs: {e}"))
}

fn generate_bindings(include_dirs: &[PathBuf], out_dir: &Path) -> Result<(), String> {
    let builder = bindgen::Builder::default()
        .header_contents("mps_petsc_wrapper.h", "#include <petscksp.h>\n")
        .clang_args(include_dirs.iter().map(|d| format!("-I{}", d.display())))
        .allowlist_function(
            "Petsc(Initialize|Initialized|Finalize|Finalized|InitializeNoArguments|\
             Options[A-Za-z]*|Error[A-Za-z]*|PushErrorHandler|PopErrorHandler|\
             [A-Za-z]*ErrorHandler|PushSignalHandler|PopSignalHandler|GetVersion[A-Za-z]*|\
             GetArchType|Object[A-Za-z]*|Time|LogView|ViewerASCIIGetStdout|ViewerDestroy|\
             MemoryGetCurrentUsage|MallocGetCurrentUsage)",
        )
        .allowlist_function("(Mat|Vec|KSP|PC)[A-Z][A-Za-z0-9_]*")
        .allowlist_function(
            "MPI_(Get_library_version|Initialized|Finalized|Finalize|Comm_rank|Comm_size)",
        )
        .allowlist_var("PETSC_COMM_WORLD|PETSC_STDOUT")
        .allowlist_function("fflush")
        .allowlist_var("KSPConvergedReasons|PCTypes|KSPNormTypes|NormTypes|MatFactorTypes")
        .allowlist_var("(KSP|PC|MAT|VEC|MATSOLVER)[A-Z0-9_]+")
        .allowlist_var(
            "PETSC_(VERSION_[A-Z]+|DECIDE|DETERMINE|DEFAULT|CURRENT|ERR_[A-Z_]+|\
             MAX_PATH_LEN)",
        )
        .allowlist_var("MPI_MAX_LIBRARY_VERSION_STRING|MPI_SUCCESS")
        .allowlist_type("Petsc(Int|Scalar|Real|Bool|ErrorCode|ErrorType|Options)")
        .allowlist_type("KSPConvergedReason|NormType|InsertMode|MatOption|MatFactorType")
        // PETSc enums become newtypes with associated constants: a C enum value Rust does not
        // know must never be undefined behaviour.
        .default_enum_style(bindgen::EnumVariation::NewType {
            is_bitfield: false,
            is_global: false,
        })
        // PETSc's doc comments contain code blocks that rustdoc would try to run as doctests.
        .generate_comments(false)
        .layout_tests(false)
        .merge_extern_blocks(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));

    // bindgen loads libclang at run time and panics when it is absent: turn that into a message
    // naming the package.
    let generated =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()))
            .map_err(|panic| {
                let detail = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                format!(
                    "bindgen could not run libclang ({detail}); install the Debian package \
             libclang-dev (or set LIBCLANG_PATH)"
                )
            })?;
    let bindings = generated.map_err(|e| {
        format!(
            "bindgen failed on petscksp.h with include dirs {include_dirs:?}: {e}; \
             check that petsc-dev and libopenmpi-dev (mpi.h) are installed"
        )
    })?;
    bindings
        .write_to_file(out_dir.join("bindings.rs"))
        .map_err(|e| format!("cannot write bindings.rs: {e}"))
}
