//! The pressure solver keeping its preconditioner across steps (`-mps_pc_reuse_steps`): fewer
//! set-ups, the same solution to the solver's tolerance, and periodic checkpoints that still
//! resume bit for bit.

mod common;

use common::{csv, fresh_dir, mps, text, SMALL_DAM_BREAK};
use std::path::Path;

const REUSE: &str = "-mps_pc_reuse_steps";

/// `mps run CASE --out OUT` with `args`, which must succeed.
fn run(case: &Path, out: &Path, args: &[&str]) {
    let mut a = vec![
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    a.extend_from_slice(args);
    let o = mps(&a);
    assert!(o.status.success(), "{a:?}: {}", text(&o));
}

/// `run.json`'s `pc_setups` and `steps`.
fn setups_and_steps(out: &Path) -> (u64, u64) {
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    (
        record["pc_setups"].as_u64().unwrap(),
        record["steps"].as_u64().unwrap(),
    )
}

fn case(dir: &Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, SMALL_DAM_BREAK).unwrap();
    path
}

#[test]
fn a_kept_preconditioner_gives_the_same_flow_with_a_tenth_of_the_setups() {
    let dir = fresh_dir("reuse", "same-flow");
    let case = case(&dir);
    let (fresh, kept) = (dir.join("fresh"), dir.join("kept"));
    // A tight tolerance, so that what differs is the preconditioner's path to the solution.
    let tight = ["--end-time", "0.1", "-ksp_rtol", "1e-12"];
    run(&case, &fresh, &tight);
    run(&case, &kept, &[&tight[..], &[REUSE, "10"]].concat());
    let (s_fresh, n_fresh) = setups_and_steps(&fresh);
    let (s_kept, n_kept) = setups_and_steps(&kept);
    assert_eq!(s_fresh, n_fresh, "one set-up per step by default");
    assert_eq!(n_kept, n_fresh);
    // At most one per 10 steps, plus those the iteration growth asks for.
    assert!(s_kept >= n_kept / 10, "{s_kept} set-ups in {n_kept} steps");
    assert!(s_kept <= n_kept / 5, "{s_kept} set-ups in {n_kept} steps");
    // Both solves meet ‖r‖ ≤ 1e-12 ‖b‖: the probes' pressures, the front and the step sizes
    // agree to far better than 1e-6 (measured: 7e-11 for the probes, 2e-15 for the front).
    for name in ["probes.csv", "front.csv"] {
        let (ha, a) = csv(&fresh.join(name));
        let (hb, b) = csv(&kept.join(name));
        assert_eq!(ha, hb);
        assert_eq!(a.len(), b.len(), "{name}");
        for (ra, rb) in a.iter().zip(&b) {
            for ((x, y), h) in ra.iter().zip(rb).zip(&ha) {
                let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
                let scale = x.abs().max(y.abs()).max(1.0);
                assert!(
                    (x - y).abs() <= 1e-6 * scale,
                    "{name} {h}: {x} with a new preconditioner each step, {y} with kept ones"
                );
            }
        }
    }
}

#[test]
fn with_kept_preconditioners_a_periodic_checkpoint_resumes_bit_for_bit() {
    let dir = fresh_dir("reuse", "resume");
    let case = case(&dir);
    let (whole, part) = (dir.join("whole"), dir.join("part"));
    let opts = ["--checkpoint-interval", "0.03", REUSE, "10"];
    run(
        &case,
        &whole,
        &[&["--end-time", "0.12"][..], &opts].concat(),
    );
    run(&case, &part, &[&["--end-time", "0.1"][..], &opts].concat());
    // Resume from the last periodic checkpoint, not the final one: remove the final one (the
    // one with the highest step).
    let mut checkpoints: Vec<_> = std::fs::read_dir(&part)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| mps::output::is_checkpoint_name(n))
        .collect();
    checkpoints.sort();
    assert!(checkpoints.len() >= 2, "{checkpoints:?}");
    std::fs::remove_file(part.join(checkpoints.last().unwrap())).unwrap();
    let part_s = part.to_str().unwrap();
    let o = mps(&[
        &["run", "--resume", part_s, "--end-time", "0.12", "-q"][..],
        &opts[2..],
    ]
    .concat());
    assert!(o.status.success(), "{}", text(&o));
    same_histories(&whole, &part);
}

/// The histories of `a` and `b` are the same bytes.
fn same_histories(a: &Path, b: &Path) {
    for name in ["steps.csv", "probes.csv", "front.csv"] {
        let x = std::fs::read(a.join(name)).unwrap();
        let y = std::fs::read(b.join(name)).unwrap();
        assert!(
            x == y,
            "{name}: the resumed run differs from the unbroken one"
        );
    }
}

#[test]
fn with_kept_preconditioners_the_final_checkpoint_resumes_bit_for_bit() {
    // Stopped at its end time, or after a number of steps, a run that keeps preconditioners
    // mostly stops between two set-ups: a resume from that state would build a new one where
    // the unbroken run kept the old. The final checkpoint is of the last state before the
    // kept one's set-up, and the resume re-runs the steps since.
    let dir = fresh_dir("reuse", "final");
    let case = case(&dir);
    let whole = dir.join("whole");
    let reuse = [REUSE, "10"];
    run(
        &case,
        &whole,
        &[&["--end-time", "0.12"][..], &reuse].concat(),
    );
    for (name, stop) in [
        ("end", ["--end-time", "0.1"]),
        ("steps", ["--max-steps", "57"]),
    ] {
        let part = dir.join(name);
        run(&case, &part, &[&stop[..], &reuse].concat());
        let part_s = part.to_str().unwrap();
        let resume = ["run", "--resume", part_s, "--end-time", "0.12", "-q"];
        let o = mps(&[&resume[..], &reuse].concat());
        assert!(o.status.success(), "{name}: {}", text(&o));
        same_histories(&whole, &part);
    }
}

#[test]
fn on_one_process_the_default_preconditioner_follows_the_cases_size() {
    // Below mps::petsc::pressure_solver::AMG_ROWS pressure rows, ICC built every step; from
    // there BoomerAMG, each hierarchy kept for up to 10 steps, and the run says so. What the
    // user gives wins, with PETSc's usual new preconditioner each step.
    let dir = fresh_dir("reuse", "by-size");
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break_paper.toml");
    // l0 = 0.004 m: 16,394 particles, 13,122 of them fluid (the paper's case has 2,006 rows).
    let fine = ["--set", "numerics.l0=0.004"];
    let steps = ["--max-steps", "12"];
    // (name, options, whether the preconditioner is kept)
    let cases: [(&str, &[&str], bool); 4] = [
        ("small", &[], false),
        ("large", &fine, true),
        (
            "large-hypre",
            &[fine[0], fine[1], "-pc_type", "hypre"],
            false,
        ),
        ("large-icc", &[fine[0], fine[1], "-pc_type", "icc"], false),
    ];
    for (name, args, kept) in cases {
        let out = dir.join(name);
        let a = [
            &["run", paper.to_str().unwrap(), "--out"][..],
            &[out.to_str().unwrap()],
            &steps,
            args,
        ]
        .concat();
        let o = mps(&a);
        assert!(o.status.success(), "{name}: {}", text(&o));
        let note =
            String::from_utf8_lossy(&o.stderr).contains("CG with BoomerAMG, each hierarchy kept");
        assert_eq!(note, name == "large", "{name}: {}", text(&o));
        let (s, n) = setups_and_steps(&out);
        assert_eq!(n, 12, "{name}");
        // Kept: one set-up, or two if the iterations grow past the limit.
        match kept {
            true => assert!((1..=2).contains(&s), "{name}: {s} set-ups in 12 steps"),
            false => assert_eq!(s, 12, "{name}: a set-up a step"),
        }
    }
}

#[test]
fn bad_reuse_options_are_refused_with_their_name() {
    let dir = fresh_dir("reuse", "bad");
    let case = case(&dir);
    // A direct solve (preonly) with a kept factor would give a wrong pressure: refused too.
    let preonly = ["-ksp_type", "preonly", "-pc_type", "lu", REUSE, "10"];
    for (args, words) in [
        (&[REUSE, "-1"][..], &["mps_pc_reuse_steps"][..]),
        (&[REUSE, "ten"], &["mps_pc_reuse_steps"]),
        (&["-mps_pc_reuse_growth", "0.5"], &["mps_pc_reuse_growth"]),
        (&["-mps_pc_reuse_growth", "nan"], &["mps_pc_reuse_growth"]),
        (&preonly, &["mps_pc_reuse_steps", "10", "preonly", "cg"]),
    ] {
        let out = dir.join("out");
        let mut a = vec![
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--max-steps",
            "2",
            "-q",
        ];
        a.extend_from_slice(args);
        let o = mps(&a);
        let t = text(&o);
        assert!(!o.status.success(), "{args:?}: {t}");
        for word in words {
            assert!(t.contains(word), "{args:?}: {word} missing from {t}");
        }
        assert!(!t.contains("panicked"), "{t}");
        assert!(!out.join("steps.csv").exists(), "{args:?}: {t}");
    }
}
