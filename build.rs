//! Build script of the `mps` package: what the binary needs at link and run time.
//!
//! * an rpath to PETSc's library directory unless it is a system directory (Debian's
//!   `/usr/lib/petscdir/.../lib`, or a PETSc of one's own through PETSC_DIR/PETSC_ARCH), so
//!   `mps` and the tests run without LD_LIBRARY_PATH and pick the PETSc they were built with;
//! * `MPS_VERSION_STAMP`: the package version plus `git describe` when built from a checkout.

use std::path::Path;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=DEP_PETSC_LIB_DIR");

    // petsc-sys (links = "petsc") exports its library directory as DEP_PETSC_LIB_DIR.
    if let Ok(dir) = std::env::var("DEP_PETSC_LIB_DIR") {
        if !on_loader_path(Path::new(&dir)) {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }

    let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let stamp = match git(&["describe", "--always", "--dirty", "--tags"]) {
        Some(d) => format!("{version} ({d})"),
        None => version,
    };
    println!("cargo:rustc-env=MPS_VERSION_STAMP={stamp}");
    // Rebuild the stamp when HEAD moves (in a worktree too: ask git where HEAD lives).
    for what in ["HEAD", "index"] {
        if let Some(p) = git(&["rev-parse", "--git-path", what]) {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

/// The directories the dynamic loader searches anyway (no rpath needed there).
fn on_loader_path(dir: &Path) -> bool {
    const SYSTEM: &[&str] = &[
        "/lib",
        "/usr/lib",
        "/lib64",
        "/usr/lib64",
        "/lib/x86_64-linux-gnu",
        "/usr/lib/x86_64-linux-gnu",
        "/lib/aarch64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
    ];
    SYSTEM.iter().any(|s| Path::new(s) == dir)
}
