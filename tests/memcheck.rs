//! The PETSc layer under valgrind's memcheck. PETSc works in place on arrays that Rust owns and
//! frees, the solver lets go of each step's matrix after the solve, and a preconditioner kept
//! across steps may still read the matrix it was built from (GAMG, block Jacobi) or not (hypre,
//! ICC). A wrong guess frees arrays that PETSc then reads, which valgrind reports as an invalid
//! read; this optimised PETSc checks no index, so nothing else would.

mod common;

use std::process::Command;

#[test]
fn the_paper_case_makes_no_invalid_access_with_kept_or_fresh_preconditioners() {
    if !common::tool_found("valgrind", "valgrind (Debian package valgrind)") {
        return;
    }
    // Four steps: with -mps_pc_reuse_steps 2 a preconditioner is built, kept for a step, and
    // built again, so every path of the solver runs.
    let solvers: [&[&str]; 5] = [
        &["-pc_type", "icc"],
        &["-pc_type", "hypre"],
        &["-pc_type", "hypre", "-mps_pc_reuse_steps", "2"],
        &["-pc_type", "gamg", "-mps_pc_reuse_steps", "2"],
        &["-pc_type", "bjacobi", "-mps_pc_reuse_steps", "2"],
    ];
    for (k, solver) in solvers.iter().enumerate() {
        let out = common::fresh_dir("memcheck", &k.to_string());
        let o = Command::new("valgrind")
            .args(["--error-limit=no", "-q"])
            .arg(common::MPS)
            .args(["run", "cases/dam_break_paper.toml", "--out"])
            .arg(&out)
            .args(["--max-steps", "4", "-q", "-ksp_type", "cg"])
            .args(*solver)
            .env_remove("PETSC_OPTIONS")
            .output()
            .expect("run valgrind");
        // Accesses out of bounds or to freed memory, the errors this layer could make. Not
        // every kind of report: the libraries' own (OpenBLAS's kernels differ from one CPU to
        // the next) would make the test depend on the machine.
        let text = common::text(&o);
        let bad = [
            "Invalid read",
            "Invalid write",
            "Invalid free",
            "Mismatched free",
        ];
        assert!(
            o.status.success() && !bad.iter().any(|b| text.contains(b)),
            "{solver:?}: status {}\n{text}",
            o.status
        );
        assert_eq!(common::step_rows(&out), 4, "{solver:?}");
    }
}
