//! What the command-line tests share: running `mps`, and a fresh folder per test.

// Each test binary compiles this module and uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub const MPS: &str = env!("CARGO_BIN_EXE_mps");

/// Runs `mps` with `args`, without the caller's PETSC_OPTIONS.
pub fn mps(args: &[&str]) -> Output {
    Command::new(MPS)
        .args(args)
        .env_remove("PETSC_OPTIONS")
        .output()
        .expect("run mps")
}

/// `<test tmp dir>/<prefix>-<name>`, emptied.
pub fn fresh_dir(prefix: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{prefix}-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// stdout then stderr, for failure messages.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
