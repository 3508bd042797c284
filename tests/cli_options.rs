//! How PETSc options reach PETSc through `mps`: anywhere after the subcommand, after `--`, in
//! PETSC_OPTIONS, in an -options_file; bad values and unused options; `mps info`.

use std::collections::HashMap;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

const MPS: &str = env!("CARGO_BIN_EXE_mps");

struct Run {
    output: Output,
    stdout: String,
    stderr: String,
}

fn mps_env(args: &[&str], petsc_options: Option<&str>) -> Run {
    let mut cmd = Command::new(MPS);
    cmd.args(args).env_remove("PETSC_OPTIONS");
    if let Some(o) = petsc_options {
        cmd.env("PETSC_OPTIONS", o);
    }
    let output = cmd.output().expect("run mps");
    Run {
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        output,
    }
}

fn mps(args: &[&str]) -> Run {
    mps_env(args, None)
}

fn fields(stdout: &str) -> HashMap<String, String> {
    stdout
        .split_whitespace()
        .filter_map(|w| w.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn ok(run: &Run) -> HashMap<String, String> {
    assert!(
        run.output.status.success(),
        "mps failed:\n{}\n{}",
        run.stdout,
        run.stderr
    );
    fields(&run.stdout)
}

/// Killed by a signal (core dump) or aborted through MPI: what a bad option must never cause.
fn assert_clean_failure(run: &Run, must_name: &str) {
    let code = run.output.status.code();
    assert!(
        matches!(code, Some(c) if c != 0),
        "expected a non-zero exit code, got {:?}\n{}",
        run.output.status,
        run.stderr
    );
    assert!(
        run.stderr.contains(must_name),
        "stderr does not name {must_name:?}:\n{}",
        run.stderr
    );
    for banned in ["MPI_ABORT", "Caught signal", "core dumped", "panicked"] {
        assert!(
            !run.stderr.contains(banned),
            "{banned} in stderr:\n{}",
            run.stderr
        );
    }
}

#[test]
fn petsc_options_anywhere_after_the_subcommand() {
    let f = ok(&mps(&[
        "poisson",
        "-ksp_type",
        "gmres",
        "--n",
        "12",
        "-pc_type",
        "jacobi",
    ]));
    assert_eq!(f["ksp_type"], "gmres");
    assert_eq!(f["pc_type"], "jacobi");
    assert_eq!(f["n"], "12");
}

#[test]
fn petsc_options_after_double_dash() {
    let f = ok(&mps(&[
        "poisson",
        "--n",
        "12",
        "--",
        "-ksp_type",
        "bcgs",
        "-pc_type",
        "sor",
    ]));
    assert_eq!(f["ksp_type"], "bcgs");
    assert_eq!(f["pc_type"], "sor");
}

#[test]
fn petsc_options_from_environment() {
    let f = ok(&mps_env(
        &["poisson", "--n", "12"],
        Some("-ksp_type minres -pc_type jacobi"),
    ));
    assert_eq!(f["ksp_type"], "minres");
    assert_eq!(f["pc_type"], "jacobi");
}

/// PETSC_OPTIONS is read before the command line, so the command line wins.
#[test]
fn command_line_overrides_environment() {
    let f = ok(&mps_env(
        &["poisson", "--n", "12", "-ksp_type", "cgs"],
        Some("-ksp_type minres -pc_type jacobi"),
    ));
    assert_eq!(f["ksp_type"], "cgs");
    assert_eq!(f["pc_type"], "jacobi");
}

#[test]
fn petsc_options_from_file() {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("mps-options.txt");
    std::fs::write(
        &path,
        "# solver for the test\n-ksp_type gmres\n-pc_type asm\n",
    )
    .unwrap();
    let f = ok(&mps(&[
        "poisson",
        "--n",
        "12",
        "-options_file",
        path.to_str().unwrap(),
    ]));
    assert_eq!(f["ksp_type"], "gmres");
    assert_eq!(f["pc_type"], "asm");
}

#[test]
fn missing_options_file_is_a_clean_error() {
    let run = mps(&["poisson", "-options_file", "/nonexistent/mps-opts"]);
    assert_clean_failure(&run, "/nonexistent/mps-opts");
}

#[test]
fn bad_pc_type_names_the_value() {
    let run = mps(&["poisson", "--n", "10", "-pc_type", "nonsense"]);
    assert_clean_failure(&run, "nonsense");
    assert!(run.stderr.contains("PC type"), "{}", run.stderr);
}

#[test]
fn bad_ksp_type_names_the_value() {
    let run = mps(&["poisson", "--n", "10", "-ksp_type", "nonsense"]);
    assert_clean_failure(&run, "nonsense");
    assert!(run.stderr.contains("KSP type"), "{}", run.stderr);
}

#[test]
fn bad_number_names_the_value() {
    let run = mps(&["poisson", "--n", "10", "-ksp_rtol", "tiny"]);
    assert_clean_failure(&run, "tiny");
}

#[test]
fn unused_option_is_warned_about() {
    let run = mps(&["poisson", "--n", "10", "-ksp_typo", "cg"]);
    ok(&run);
    assert!(
        run.stderr.contains("warning") && run.stderr.contains("-ksp_typo cg"),
        "{}",
        run.stderr
    );
}

/// The command's own defaults (here -ksp_rtol, which preonly never reads) are not the user's
/// typos; and an explicit -options_left 0 silences the report.
#[test]
fn no_warning_for_defaults_or_when_silenced() {
    let run = mps(&[
        "poisson",
        "--n",
        "10",
        "-ksp_type",
        "preonly",
        "-pc_type",
        "lu",
    ]);
    ok(&run);
    assert!(!run.stderr.contains("warning"), "{}", run.stderr);
    let run = mps(&[
        "poisson",
        "--n",
        "10",
        "-ksp_typo",
        "cg",
        "-options_left",
        "0",
    ]);
    ok(&run);
    assert!(!run.stderr.contains("ksp_typo"), "{}", run.stderr);
}

#[test]
fn ksp_monitor_and_view() {
    let run = mps(&["poisson", "-ksp_monitor", "--n", "10", "-ksp_view"]);
    let f = ok(&run);
    assert_eq!(f["n"], "10", "-ksp_monitor must not take --n as its value");
    assert!(run.stdout.contains("KSP Residual norm"), "{}", run.stdout);
    assert!(run.stdout.contains("KSP Object"), "{}", run.stdout);
    // -ksp_view shows the matrix: the CSR hand-over preallocated exactly.
    assert!(
        run.stdout
            .contains("total number of mallocs used during MatSetValues calls=0"),
        "{}",
        run.stdout
    );
    // PETSc's output is flushed before the program's own lines.
    let view = run.stdout.find("KSP Object").unwrap();
    assert!(
        view < run.stdout.find("error_max=").unwrap(),
        "{}",
        run.stdout
    );
    assert!(!run.stderr.contains("warning"), "{}", run.stderr);
}

#[test]
fn log_view() {
    let run = mps(&["poisson", "--n", "10", "-log_view"]);
    ok(&run);
    assert!(run.stdout.contains("Performance Summary"), "{}", run.stdout);
    assert!(run.stdout.contains("KSPSolve"), "{}", run.stdout);
}

#[test]
fn info_lists_hypre() {
    let run = mps(&["info"]);
    ok(&run);
    let line = |name: &str| {
        run.stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} line in:\n{}", run.stdout))
            .to_string()
    };
    assert!(line("hypre").ends_with(" available"), "{}", line("hypre"));
    assert!(line("icc").ends_with(" available"));
    assert!(
        run.stdout.contains("Petsc Release Version 3."),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("32 bits"));
    assert!(run.stdout.contains("real, precision double"));
}

#[test]
fn help_needs_no_petsc_and_mentions_its_options() {
    let run = mps(&["poisson", "--help"]);
    ok(&run);
    assert!(run.stdout.contains("--n"));
    assert!(run.stdout.contains("PETSC_OPTIONS"));
}

/// Every preconditioner of the solver study solves a dam break step after step: each step's
/// matrix has its own sparsity and size, and a preconditioner that keeps state between solves
/// (GAMG's coarse grids) must not trip over it.
#[test]
fn every_preconditioner_survives_the_changing_matrix_of_a_run() {
    let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-every-pc");
    for opts in [
        "-ksp_type cg -pc_type icc",
        "-ksp_type cg -pc_type hypre",
        "-ksp_type cg -pc_type gamg",
        "-ksp_type cg -pc_type ml",
        "-ksp_type cg -pc_type jacobi",
        "-ksp_type gmres -pc_type ilu",
        // A direct solve: PETSc refuses preonly with a nonzero initial guess.
        "-ksp_type preonly -pc_type lu",
        "-ksp_type preonly -pc_type cholesky -pc_factor_mat_solver_type cholmod",
    ] {
        let out = base.join(opts.replace([' ', '-'], "_"));
        let _ = std::fs::remove_dir_all(&out);
        let mut args = vec![
            "run",
            "cases/dam_break_paper.toml",
            "--out",
            out.to_str().unwrap(),
            "--max-steps",
            "60",
            "-q",
        ];
        args.extend(opts.split(' '));
        let r = mps(&args);
        assert!(r.output.status.success(), "{opts}: {}", r.stderr);
        let steps = std::fs::read_to_string(out.join("steps.csv")).unwrap();
        let rows: Vec<&str> = steps.lines().skip(1).collect();
        assert_eq!(rows.len(), 60, "{opts}");
        // The neighbours change every step, and by step 47 the unknowns too (a particle
        // crosses the free-surface threshold): both are what the test is about.
        let unknowns: std::collections::HashSet<&str> =
            rows.iter().map(|r| r.split(',').nth(8).unwrap()).collect();
        assert!(unknowns.len() > 1, "{opts}: the size never changed");
        assert!(rows.iter().all(|r| r.contains("CONVERGED")), "{opts}");
    }
}

/// `-ksp_view` of one step of `case` with BoomerAMG and `extra` options: the KSP's tolerance
/// and the hierarchy's coarsening, as PETSc prints them (words joined by single spaces).
fn boomeramg_view(case: &str, extra: &[&str]) -> String {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-boomeramg")
        // A folder per call: the tests that call this run at once, some with the same case.
        .join(format!(
            "{}-{}",
            CALLS.fetch_add(1, Ordering::Relaxed),
            case.replace('/', "_")
        ));
    let _ = std::fs::remove_dir_all(&out);
    let mut args = vec![
        "run",
        case,
        "--out",
        out.to_str().unwrap(),
        "--max-steps",
        "1",
        "-q",
        "-pc_type",
        "hypre",
        "-ksp_view",
    ];
    args.extend_from_slice(extra);
    let r = mps(&args);
    assert!(r.output.status.success(), "{case} {extra:?}: {}", r.stderr);
    // PETSc aligns its values with runs of spaces.
    r.stdout.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn boomeramg_gets_hmis_and_a_tighter_tolerance_in_3d_unless_told_otherwise() {
    let v = boomeramg_view("cases/dam_break_3d.toml", &[]);
    assert!(v.contains("Coarsen type HMIS"), "{v}");
    assert!(v.contains("Interpolation type ext+i"), "{v}");
    assert!(v.contains("relative=1e-09"), "{v}");
    // What the user gives wins, option by option.
    let v = boomeramg_view(
        "cases/dam_break_3d.toml",
        &[
            "-pc_hypre_boomeramg_coarsen_type",
            "Falgout",
            "-ksp_rtol",
            "1e-7",
        ],
    );
    assert!(v.contains("Coarsen type Falgout"), "{v}");
    assert!(v.contains("Interpolation type ext+i"), "{v}");
    assert!(v.contains("relative=1e-07"), "{v}");
    // 2D keeps hypre's defaults and the usual tolerance.
    let v = boomeramg_view("cases/dam_break_paper.toml", &[]);
    assert!(v.contains("Coarsen type Falgout"), "{v}");
    assert!(v.contains("relative=1e-08"), "{v}");
}

#[test]
fn boomeramg_smooths_forward_down_and_backward_up_unless_told_otherwise() {
    for case in ["cases/dam_break_paper.toml", "cases/dam_break_3d.toml"] {
        let v = boomeramg_view(case, &[]);
        assert!(v.contains("Relax down SOR/Jacobi"), "{case}: {v}");
        assert!(v.contains("Relax up backward-SOR/Jacobi"), "{case}: {v}");
        assert!(v.contains("Not using CF-relaxation"), "{case}: {v}");
    }
    // A relaxation the user names is theirs: what they leave out is hypre's, not ours.
    let told: [(&str, [&str; 3]); 2] = [
        (
            "-pc_hypre_boomeramg_relax_type_all",
            [
                "Relax down Chebyshev",
                "Relax up Chebyshev",
                "Using CF-relaxation",
            ],
        ),
        (
            "-pc_hypre_boomeramg_relax_type_up",
            [
                "Relax down symmetric-SOR/Jacobi",
                "Relax up Chebyshev",
                "Using CF-relaxation",
            ],
        ),
    ];
    for (option, want) in told {
        let v = boomeramg_view("cases/dam_break_paper.toml", &[option, "Chebyshev"]);
        for w in want {
            assert!(v.contains(w), "{option} Chebyshev: {w}: {v}");
        }
    }
}
