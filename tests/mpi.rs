//! `mpirun -n N mps run` (issue 14): the decomposed run against the serial one, step by step;
//! rank counts that stress the decomposition; checkpoints resumed on other rank counts;
//! failures and signals under mpirun.
//!
//! Every run here writes a particle file every step (the case's output interval is cut below
//! the time step), so each step's state is read back, as the set of fluid particles by id, and
//! compared with the serial run's: positions and pressures to 1e-7 relative (to the largest
//! coordinate and the largest pressure of the step), and the same fluid count and KSP converged
//! reason in every step. Every rank count uses the same parallel solver, CG with BoomerAMG at
//! `-ksp_rtol 1e-12`: the partitions differ, so BoomerAMG's coarsening and the order of the sums
//! over neighbours differ, and the runs agree to the solver's tolerance, not to the bit.
//!
//! Needs `mpirun` (Open MPI, with petsc-dev); without it each test says so and passes, except
//! in CI.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{csv, fresh_dir, text, with, MPS};

/// The parallel solver every rank count uses here.
const SOLVER: [&str; 6] = ["-ksp_type", "cg", "-pc_type", "hypre", "-ksp_rtol", "1e-12"];

/// One MPI job at a time: ranks that wait in a collective spin, so two jobs at once on a small
/// machine slow each other far more than twice.
static ONE_JOB: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_job() -> std::sync::MutexGuard<'static, ()> {
    ONE_JOB.lock().unwrap_or_else(|e| e.into_inner())
}

fn mpirun_available() -> bool {
    common::tool_found(
        "mpirun",
        "mpirun not found (Debian package `openmpi-bin`, with petsc-dev)",
    )
}

/// `mpirun -n ranks mps args` (plain `mps` for one rank), as root if need be and with more
/// ranks than cores.
fn command(ranks: usize, args: &[&str]) -> Command {
    let mut c = if ranks == 1 {
        Command::new(MPS)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["--oversubscribe", "-n", &ranks.to_string(), MPS]);
        c
    };
    c.args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("RAYON_NUM_THREADS", "1")
        .env_remove("PETSC_OPTIONS");
    c
}

fn mpirun(ranks: usize, args: &[&str]) -> Output {
    command(ranks, args).output().expect("run mpirun")
}

/// `text` (a case file) with a particle file every step.
fn every_step(case: &str) -> String {
    let interval = case
        .lines()
        .find(|l| l.trim_start().starts_with("output_interval"))
        .expect("an output interval")
        .to_string();
    with(case, &interval, "output_interval = 1e-7")
}

/// A case written into `dir`.
fn case_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A step's fluid particles by id: position and pressure.
type State = HashMap<i64, ([f64; 3], f64)>;

/// Every particle file of a run, in order.
fn states(dir: &Path) -> Vec<State> {
    let pvd = mps::output::Pvd::read(&dir.join("particles.pvd")).unwrap();
    pvd.entries()
        .iter()
        .map(|e| {
            let f = mps::output::read_frame(&dir.join(&e.file))
                .unwrap_or_else(|err| panic!("{}: {err}", e.file));
            (0..f.len())
                .filter(|&k| f.particle_type[k] == mps::output::FLUID)
                .map(|k| (f.id[k], (f.positions[k], f.pressure[k])))
                .collect()
        })
        .collect()
}

/// (step, n_fluid, ksp_reason) of a row of `steps.csv`.
type Row = (String, String, String);

/// Every row of `steps.csv`.
fn steps(dir: &Path) -> Vec<Row> {
    let (h, rows) = csv(&dir.join("steps.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (s, f, r) = (col("step"), col("n_fluid"), col("ksp_reason"));
    rows.into_iter()
        .map(|row| (row[s].clone(), row[f].clone(), row[r].clone()))
        .collect()
}

/// The largest relative differences of positions and pressures over the steps of `b`
/// against `a` (the serial run), after checking that every step holds the same particles.
fn differences(a: &[State], b: &[State], what: &str) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "{what}: frames");
    let (mut dx, mut dp) = (0.0f64, 0.0f64);
    for (k, (sa, sb)) in a.iter().zip(b).enumerate() {
        assert_eq!(sa.len(), sb.len(), "{what}: fluid particles in frame {k}");
        let x_scale = sa
            .values()
            .flat_map(|(x, _)| x.iter().map(|c| c.abs()))
            .fold(0.0, f64::max);
        let p_scale = sa.values().map(|(_, p)| p.abs()).fold(0.0, f64::max);
        for (id, (xa, pa)) in sa {
            let (xb, pb) = sb
                .get(id)
                .unwrap_or_else(|| panic!("{what}: frame {k} lacks particle {id}"));
            for d in 0..3 {
                dx = dx.max((xa[d] - xb[d]).abs() / x_scale);
            }
            if p_scale > 0.0 {
                dp = dp.max((pa - pb).abs() / p_scale);
            }
        }
    }
    (dx, dp)
}

/// Runs `case` for `max_steps` steps on each rank count, a particle file every step, and
/// checks every run against the first count's, step by step; returns the figures.
fn agree(name: &str, case: &str, max_steps: &str, counts: &[usize]) -> Vec<(usize, f64, f64)> {
    agree_with(name, case, max_steps, counts, &[])
}

/// [`agree`] with more options for every run.
fn agree_with(
    name: &str,
    case: &str,
    max_steps: &str,
    counts: &[usize],
    extra: &[&str],
) -> Vec<(usize, f64, f64)> {
    let root = fresh_dir("mpi", name);
    let case = case_file(&root, "case.toml", &every_step(case));
    let mut reference: Option<(Vec<State>, Vec<Row>)> = None;
    let mut figures = Vec::new();
    for &n in counts {
        let out = root.join(format!("n{n}"));
        let o = mpirun(
            n,
            &[
                &[
                    "run",
                    case.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ],
                &["--max-steps", max_steps, "-q"][..],
                &SOLVER[..],
                extra,
            ]
            .concat(),
        );
        assert!(o.status.success(), "-n {n}: {}", text(&o));
        let (s, rows) = (states(&out), steps(&out));
        assert_eq!(rows.len().to_string(), max_steps, "-n {n}: steps");
        match &reference {
            None => reference = Some((s, rows)),
            Some((s0, rows0)) => {
                assert_eq!(
                    &rows, rows0,
                    "-n {n}: step, fluid count or KSP reason differ"
                );
                let (dx, dp) = differences(s0, &s, &format!("{name} -n {n}"));
                println!("{name}: -n {n}: max relative difference: positions {dx:.2e}, pressures {dp:.2e}");
                assert!(dx < 1e-7 && dp < 1e-7, "{name} -n {n}: {dx:e} {dp:e}");
                figures.push((n, dx, dp));
            }
        }
    }
    figures
}

fn committed(case: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(case);
    std::fs::read_to_string(path).unwrap()
}

/// The paper's case, 200 steps, at -n 1, 2 and 3.
#[test]
fn the_paper_case_on_two_and_three_ranks_agrees_with_one_in_every_step() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    agree(
        "paper",
        &committed("dam_break_paper.toml"),
        "200",
        &[1, 2, 3],
    );
}

/// The 3D dam break, 20 steps, on two ranks.
#[test]
fn the_3d_case_on_two_ranks_agrees_with_one_in_every_step() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    agree("3d", &committed("dam_break_3d.toml"), "20", &[1, 2]);
    // Cut along its length instead of across its width (the cost model's choice, below).
    agree_with(
        "3d-x",
        &committed("dam_break_3d.toml"),
        "20",
        &[1, 2],
        &["--slab-axis", "x"],
    );
}

/// The run says which axis it cut along: the cost model takes z across the 3D dam break's
/// width, where both ranks get a like share of fluid and walls, and x along the 2D one (y is
/// along gravity). An axis that the case has not is refused before anything is written.
#[test]
fn the_slabs_are_cut_along_the_axis_of_the_cost_model_or_the_one_asked_for() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "axis");
    let runs = [
        ("dam_break_3d.toml", &[][..], "slabs along z"),
        ("dam_break_paper.toml", &[][..], "slabs along x"),
        (
            "dam_break_3d.toml",
            &["--slab-axis", "y"][..],
            "slabs along y",
        ),
    ];
    for (k, (case, extra, says)) in runs.into_iter().enumerate() {
        let out = root.join(format!("run{k}"));
        let case = case_file(&root, case, &committed(case));
        let args = [
            &[
                "run",
                case.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ][..],
            &["--max-steps", "1"],
            extra,
            &SOLVER[..],
        ]
        .concat();
        let o = mpirun(2, &args);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains(says), "{says}: {}", text(&o));
    }
    let out = root.join("refused");
    let case = case_file(&root, "paper.toml", &committed("dam_break_paper.toml"));
    let o = mpirun(
        2,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--slab-axis",
            "z",
        ],
    );
    assert!(!o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("--slab-axis z: the case is 2D"),
        "{}",
        text(&o)
    );
    assert!(!out.exists(), "nothing is written");
}

/// A small dam break on 7 ranks: the slabs over the column are thinner than the halo (which
/// then spans several ranks), and the ranks downstream hold walls and no fluid at all.
#[test]
fn more_ranks_than_slabs_and_ranks_without_fluid_run_on_correctly() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    agree("thin", common::SMALL_DAM_BREAK, "60", &[1, 7]);
}

/// A checkpoint written by two ranks resumes on one and on three, each ending where a run
/// that was never stopped ends (to the tolerance of the solver), with the histories whole.
#[test]
fn a_checkpoint_of_two_ranks_resumes_on_one_and_on_three() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "resume");
    let case = case_file(&root, "case.toml", &every_step(common::SMALL_DAM_BREAK));
    let case = case.to_str().unwrap();
    let whole = root.join("whole");
    let o = mpirun(
        1,
        &[
            &[
                "run",
                case,
                "--out",
                whole.to_str().unwrap(),
                "--max-steps",
                "80",
                "-q",
            ][..],
            &SOLVER[..],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let first = root.join("first");
    let o = mpirun(
        2,
        &[
            &[
                "run",
                case,
                "--out",
                first.to_str().unwrap(),
                "--max-steps",
                "40",
                "-q",
            ][..],
            &SOLVER[..],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let reference = states(&whole);
    for n in [1, 3] {
        let dir = root.join(format!("resumed{n}"));
        let o = Command::new("cp")
            .args(["-r", first.to_str().unwrap(), dir.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success());
        let o = mpirun(
            n,
            &[
                &[
                    "run",
                    "--resume",
                    dir.to_str().unwrap(),
                    "--max-steps",
                    "40",
                    "-q",
                ][..],
                &SOLVER[..],
            ]
            .concat(),
        );
        assert!(o.status.success(), "resume on {n}: {}", text(&o));
        let rows = steps(&dir);
        let numbers: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
        let want: Vec<String> = (1..=80).map(|s| s.to_string()).collect();
        assert_eq!(numbers, want, "resumed on {n}: the steps");
        let (dx, dp) = differences(&reference, &states(&dir), &format!("resumed on {n}"));
        println!("resumed on {n}: positions {dx:.2e}, pressures {dp:.2e}");
        assert!(dx < 1e-7 && dp < 1e-7, "resumed on {n}: {dx:e} {dp:e}");
    }
}

/// The frames of a run on three ranks (a `.pvtu` per step joining three pieces) open in
/// pyvista and VTK's reader (tests/python/check_frames.py), one with a rank without fluid.
#[test]
fn parallel_frames_open_in_pyvista_and_vtk() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let Some(python) = std::env::var_os("MPS_PYTHON") else {
        common::missing_tool("MPS_PYTHON (a Python with pyvista and VTK) not set");
        return;
    };
    let root = fresh_dir("mpi", "frames");
    let case = case_file(&root, "case.toml", common::SMALL_DAM_BREAK);
    let out = root.join("out");
    let o = mpirun(
        3,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--end-time",
            "0.06",
            "--boundary",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("particles_00001.pvtu").is_file());
    assert!(out.join("particles_00001_2.vtu").is_file());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/check_frames.py");
    let o = Command::new(python).arg(script).arg(&out).output().unwrap();
    assert!(o.status.success(), "check_frames.py: {}", text(&o));
    assert!(
        text(&o).contains("check_frames: OK: 4 frames"),
        "{}",
        text(&o)
    );
}

/// A diverged solve stops every rank with the serial run's status and message, keeping the
/// last good state; the default solver under MPI is said, and sequential ones refused.
#[test]
fn failures_under_mpirun_end_as_a_serial_run_does() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "fail");
    let case = case_file(&root, "case.toml", common::SMALL_DAM_BREAK);
    let case = case.to_str().unwrap();
    let mut status = Vec::new();
    for n in [1, 2] {
        let out = root.join(format!("n{n}"));
        let o = mpirun(
            n,
            &[
                "run",
                case,
                "--out",
                out.to_str().unwrap(),
                "-q",
                "-ksp_type",
                "cg",
                "-pc_type",
                "jacobi",
                "-ksp_max_it",
                "2",
            ],
        );
        let t = text(&o);
        assert!(
            t.contains("the pressure solve diverged: DIVERGED_ITS"),
            "{t}"
        );
        let record = std::fs::read_to_string(out.join("run.json")).unwrap();
        assert!(record.contains("\"status\": \"failed\""), "{record}");
        assert!(std::fs::read_dir(&out)
            .unwrap()
            .any(|e| mps::output::is_checkpoint_name(&e.unwrap().file_name().to_string_lossy())));
        status.push(o.status.code());
    }
    assert_eq!(status[0], status[1], "exit status on 1 and 2 ranks");

    let out = root.join("icc");
    let o = mpirun(
        2,
        &[
            "run",
            case,
            "--out",
            out.to_str().unwrap(),
            "-pc_type",
            "icc",
        ],
    );
    let t = text(&o);
    assert!(!o.status.success());
    assert!(
        t.contains("-pc_type icc is sequential") && t.contains("hypre"),
        "{t}"
    );
    assert!(!out.join("steps.csv").exists(), "nothing written");

    let out = root.join("default");
    let o = mpirun(
        2,
        &[
            "run",
            case,
            "--out",
            out.to_str().unwrap(),
            "--max-steps",
            "3",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("CG with BoomerAMG"), "{}", text(&o));
}

/// SIGTERM or SIGINT to mpirun: Open MPI sends SIGTERM to every rank, which finish the step,
/// write a checkpoint and record `interrupted`, and the run resumes; mpirun itself then exits
/// with status 1 (it aborted the job). A signal sent to the ranks themselves gives the serial
/// run's 130 or 143 through mpirun.
#[test]
fn signals_under_mpirun_checkpoint_and_resume() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "signal");
    let case = case_file(
        &root,
        "case.toml",
        &with(common::SMALL_DAM_BREAK, "end_time = 0.2", "end_time = 20.0"),
    );
    for (to_ranks, signal, code) in [(false, "TERM", 1), (false, "INT", 1), (true, "INT", 130)] {
        let out = root.join(format!("{signal}{to_ranks}"));
        let mut child = command(
            2,
            &[
                "run",
                case.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ],
        )
        .spawn()
        .unwrap();
        common::wait_for(&mut child, "50 steps", || common::step_rows(&out) > 50);
        if to_ranks {
            // The ranks are mpirun's children.
            let pids = Command::new("pgrep")
                .args(["-P", &child.id().to_string()])
                .output()
                .unwrap();
            for pid in String::from_utf8_lossy(&pids.stdout).split_whitespace() {
                Command::new("kill")
                    .args(["-s", signal, pid])
                    .status()
                    .unwrap();
            }
        } else {
            common::send_signal(&child, signal);
        }
        let status = child.wait().unwrap();
        assert_eq!(
            status.code(),
            Some(code),
            "{signal} (to the ranks: {to_ranks})"
        );
        let record = std::fs::read_to_string(out.join("run.json")).unwrap();
        assert!(record.contains("\"status\": \"interrupted\""), "{record}");
        let o = mpirun(
            2,
            &[
                "run",
                "--resume",
                out.to_str().unwrap(),
                "--max-steps",
                "5",
                "-q",
            ],
        );
        assert!(o.status.success(), "resume: {}", text(&o));
    }
}

/// A fluid particle that escapes (to the sky, under an upward gravity: the walls hold against
/// any sideways one) stops every rank with that rank's error, as it stops the serial run: the
/// same status, `failed` in run.json, the last good state kept.
#[test]
fn an_escaped_particle_on_one_rank_stops_every_rank() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "escape");
    let case = case_file(
        &root,
        "case.toml",
        &with(
            common::SMALL_DAM_BREAK,
            "[run]",
            "[physics]\ngravity = [0.0, 2000.0]\n\n[run]",
        ),
    );
    let mut status = Vec::new();
    for n in [1, 3] {
        let out = root.join(format!("n{n}"));
        let o = mpirun(
            n,
            &[
                "run",
                case.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ],
        );
        let t = text(&o);
        assert!(t.contains("escaped the tank"), "-n {n}: {t}");
        let record = std::fs::read_to_string(out.join("run.json")).unwrap();
        assert!(record.contains("\"status\": \"failed\""), "{record}");
        assert!(record.contains("escaped the tank"), "{record}");
        assert!(std::fs::read_dir(&out)
            .unwrap()
            .any(|e| mps::output::is_checkpoint_name(&e.unwrap().file_name().to_string_lossy())));
        status.push(o.status.code());
    }
    assert_eq!(status[0], status[1], "exit status on 1 and 3 ranks");
}

/// A panic on one rank ends the whole job (MPI_Abort) at once: the other ranks, waiting for
/// it in the next exchange, do not hang.
#[test]
fn a_panic_on_one_rank_aborts_the_job() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "panic");
    let case = case_file(&root, "case.toml", common::SMALL_DAM_BREAK);
    let out = root.join("out");
    let start = std::time::Instant::now();
    let o = command(
        2,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ],
    )
    .env("MPS_TEST_PANIC_AT", "1:5")
    .output()
    .unwrap();
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("a panic on request after step 5"), "{t}");
    assert!(t.contains("aborting every rank"), "{t}");
    assert!(start.elapsed().as_secs() < 60, "took {:?}", start.elapsed());
}

/// A checkpoint of two ranks resumed on two holds the parts they had, so the resumed run ends
/// bit for bit where a run that was never stopped ends.
#[test]
fn a_resume_on_as_many_ranks_is_bit_for_bit() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "bits");
    let case = case_file(&root, "case.toml", common::SMALL_DAM_BREAK);
    let case = case.to_str().unwrap();
    let (whole, part) = (root.join("whole"), root.join("part"));
    // A preconditioner a step, so that the final checkpoints are of the states stopped at (the
    // default BoomerAMG under MPI is kept: the test below).
    let fresh = ["-mps_pc_reuse_steps", "1"];
    for (dir, steps) in [(&whole, "60"), (&part, "30")] {
        let args = [
            "run",
            case,
            "--out",
            dir.to_str().unwrap(),
            "--max-steps",
            steps,
            "-q",
        ];
        let o = mpirun(3, &[&args[..], &fresh].concat());
        assert!(o.status.success(), "{}", text(&o));
    }
    let args = [
        "run",
        "--resume",
        part.to_str().unwrap(),
        "--max-steps",
        "30",
        "-q",
    ];
    let o = mpirun(3, &[&args[..], &fresh].concat());
    assert!(o.status.success(), "{}", text(&o));
    let names = [
        "checkpoint_0000000060.bin",
        "steps.csv",
        "probes.csv",
        "front.csv",
    ];
    same_files(&whole, &part, &names);
}

/// Each file of `names` holds the same bytes in `a` and in `b`.
fn same_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        let x = std::fs::read(a.join(name)).unwrap();
        let y = std::fs::read(b.join(name)).unwrap();
        assert!(x == y, "{name} differs");
    }
}

/// With kept preconditioners the final checkpoint is of the last state after which the
/// preconditioner was rebuilt (every rank copies its part): a run stopped at its end time
/// resumes on as many ranks bit for bit where the unbroken run goes.
#[test]
fn with_kept_preconditioners_a_final_checkpoint_resumes_bit_for_bit_under_mpi() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let root = fresh_dir("mpi", "kept-final");
    let case = case_file(&root, "case.toml", common::SMALL_DAM_BREAK);
    let case = case.to_str().unwrap();
    let (whole, part) = (root.join("whole"), root.join("part"));
    let reuse = ["-mps_pc_reuse_steps", "10", "-q"];
    for (dir, end) in [(&whole, "0.12"), (&part, "0.1")] {
        let dir = dir.to_str().unwrap();
        let args = ["run", case, "--out", dir, "--end-time", end];
        let o = mpirun(2, &[&args[..], &reuse].concat());
        assert!(o.status.success(), "{}", text(&o));
    }
    let args = [
        "run",
        "--resume",
        part.to_str().unwrap(),
        "--end-time",
        "0.12",
    ];
    let o = mpirun(2, &[&args[..], &reuse].concat());
    assert!(o.status.success(), "{}", text(&o));
    same_files(&whole, &part, &["steps.csv", "probes.csv", "front.csv"]);
}

/// With kept preconditioners (`-mps_pc_reuse_steps 10`) the particles stay with their ranks
/// between rebuilds, so every rank keeps its unknowns and the preconditioner serves 10 steps
/// under MPI as on one process; the runs still agree with the serial one in every step.
#[test]
fn kept_preconditioners_under_mpi_agree_with_one_rank_in_every_step() {
    let _job = one_job();
    if !mpirun_available() {
        return;
    }
    let reuse = ["-mps_pc_reuse_steps", "10"];
    agree_with("reuse", common::SMALL_DAM_BREAK, "150", &[1, 2, 3], &reuse);
    for n in [1, 2, 3] {
        // The folder `agree_with` ran in (fresh_dir would empty it).
        let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("mpi-reuse")
            .join(format!("n{n}"));
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        let setups = record["pc_setups"].as_u64().unwrap();
        // One per 10 steps, plus those iteration growth or a spill asks for.
        assert!(
            (15..=30).contains(&setups),
            "-n {n}: {setups} set-ups in 150 steps"
        );
    }
}
