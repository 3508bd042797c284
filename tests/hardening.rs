//! Issue 13's hardening, against the real binary: arguments that are not UTF-8, a fluid probe
//! whose particle spills, forged checkpoints, intervals that could never be passed, PETSc
//! tolerances and options without a value, `mps surface` times, a frame that cannot be written
//! at the stop time, the output folder's lock, the progress bar's rate, and the test profile.
//!
//! The runs are small dam breaks (10 × 20 fluid particles at l0 = 0.02 m) single-threaded,
//! and short (a few steps) unless a test says otherwise.

mod common;

use common::{send_signal, step_rows, wait_for};

use std::collections::BTreeMap;
use std::ffi::{OsStr, OsString};
use std::fs;
use std::os::unix::ffi::{OsStrExt, OsStringExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use mps::output::{checkpoint_files, Checkpoint, Field, Pvd, LOCK_FILE};

/// The small dam break, with a wall and a fluid probe.
const CASE: &str = common::SMALL_DAM_BREAK;

/// The wall probe's point.
const PROBE: [f64; 2] = [-0.01, 0.01];

// ------------------------------------------------------------------------------- helpers

fn scratch(name: &str) -> PathBuf {
    let d = common::fresh_dir("hardening", name);
    fs::create_dir_all(&d).unwrap();
    d
}

fn case_file(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("case.toml");
    fs::write(&path, text).unwrap();
    path
}

/// `mps ARGS`, single-threaded, no stdin, without the caller's PETSC_OPTIONS.
fn command<S: AsRef<OsStr>>(args: &[S]) -> Command {
    let mut c = Command::new(common::MPS);
    c.args(args)
        .env("RAYON_NUM_THREADS", "1")
        .env_remove("PETSC_OPTIONS")
        .stdin(Stdio::null());
    c
}

fn mps<S: AsRef<OsStr>>(args: &[S]) -> Output {
    command(args).output().expect("run mps")
}

#[track_caller]
fn ok<S: AsRef<OsStr>>(args: &[S]) -> Output {
    let o = mps(args);
    assert!(o.status.success(), "mps failed: {}", common::text(&o));
    o
}

/// A clear failure: an exit status that is neither 0 nor a panic's 101, an `error:` line, no
/// panic message. Returns stderr.
#[track_caller]
fn fails<S: AsRef<OsStr>>(args: &[S]) -> String {
    let o = mps(args);
    let code = o.status.code();
    assert!(
        matches!(code, Some(c) if c != 0 && c != 101),
        "should fail cleanly: {:?} {}",
        o.status,
        common::text(&o)
    );
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("error"), "no error line: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    err
}

fn p(path: &Path) -> &OsStr {
    path.as_os_str()
}

/// `mps run CASE --out OUT` and `extra`.
fn run_args<'a>(case: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a OsStr> {
    let mut a = vec![OsStr::new("run"), p(case), OsStr::new("--out"), p(out)];
    a.extend(extra.iter().map(|s| OsStr::new(*s)));
    a
}

/// `mps run --resume DIR` and `extra`.
fn resume_args<'a>(dir: &'a Path, extra: &[&'a str]) -> Vec<&'a OsStr> {
    let mut a = vec![OsStr::new("run"), OsStr::new("--resume"), p(dir)];
    a.extend(extra.iter().map(|s| OsStr::new(*s)));
    a
}

/// Every file of a folder with its bytes, the lock file left out (whoever takes the lock
/// writes its pid there).
fn snapshot(dir: &Path) -> BTreeMap<OsString, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_name() != LOCK_FILE)
        .map(|e| (e.file_name(), fs::read(e.path()).unwrap_or_default()))
        .collect()
}

fn rows(dir: &Path, name: &str) -> Vec<Vec<String>> {
    common::csv(&dir.join(name)).1
}

/// Waits for the child to exit within `limit`; kills it and panics otherwise.
fn exits_within(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {} s (killed)", limit.as_secs());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

// ------------------------------------------------------------------------ 1. not UTF-8

#[test]
fn arguments_that_are_not_utf8_are_used_or_refused_but_never_panic() {
    let dir = scratch("utf8");
    // A case file and an output folder whose names are not UTF-8: a run like any other.
    let case = dir.join(OsStr::from_bytes(b"caf\xe9.toml"));
    fs::write(&case, CASE).unwrap();
    let out = dir.join(OsStr::from_bytes(b"out-\xff\xfe"));
    ok(&run_args(&case, &out, &["--max-steps", "2", "-q"]));
    assert!(out.join("run.json").is_file());
    ok(&[OsStr::new("check"), p(&case)]);

    // A missing file whose name is not UTF-8: named (lossily) in the error.
    let missing = dir.join(OsStr::from_bytes(b"no-\xff.toml"));
    let err = fails(&[OsStr::new("check"), p(&missing)]);
    assert!(err.contains("no-\u{fffd}.toml"), "{err}");

    // A PETSc value that is not UTF-8 reaches PETSc as its bytes, which refuses it.
    let bad = OsString::from_vec(b"cg\xff".to_vec());
    let out2 = dir.join("out2");
    let mut args = run_args(&case, &out2, &["-ksp_type"]);
    args.push(&bad);
    let err = fails(&args);
    assert!(err.contains("KSP type"), "{err}");
    assert!(!out2.exists(), "nothing written");
    let err = fails(&[
        OsStr::new("poisson"),
        OsStr::new("--n"),
        OsStr::new("10"),
        OsStr::new("--"),
        OsStr::new("-pc_type"),
        &bad,
    ]);
    assert!(err.contains("PC type"), "{err}");
    // A study writes its options into its report: there they must be text.
    let err = fails(&[
        OsStr::new("study"),
        OsStr::new("solvers"),
        p(&case),
        OsStr::new("-ksp_type"),
        &bad,
    ]);
    assert!(err.contains("not UTF-8"), "{err}");
    // A word of the program's own that is not UTF-8: clap's usage error.
    fails(&[OsStr::new("run"), OsStr::from_bytes(b"--\xff")]);
}

// -------------------------------------------------------------------- 2. a spilled probe

/// A column as high as the walls in a short tank (the small dam break at l0 = 0.01 m): its
/// upper downstream corner spills over the downstream wall at t ≈ 0.44 s; the probe `spiller`
/// follows the particle that leaves (the second row under the top, next to the wall).
fn spill_case() -> String {
    let mut c = CASE[..CASE.find("[[probes]]").unwrap()].to_string();
    for (from, to) in [
        ("tank = [0.8, 0.6]", "tank = [0.3, 0.1]"),
        ("fluid = [0.2, 0.4]", "fluid = [0.2, 0.1]"),
        ("l0 = 0.02", "l0 = 0.01"),
        ("end_time = 0.2", "end_time = 0.45"),
        ("output_interval = 0.02", "output_interval = 0.05"),
    ] {
        c = common::with(&c, from, to);
    }
    c + r#"[[probes]]
name = "floor"
position = [0.095, 0.005]
kind = "fluid"

[[probes]]
name = "spiller"
position = [0.195, 0.055]
kind = "fluid"
"#
}

#[test]
fn a_fluid_probe_whose_particle_spills_records_nan_also_after_a_resume() {
    let dir = scratch("spill");
    let case = case_file(&dir, &spill_case());
    let straight = dir.join("straight");
    ok(&run_args(&case, &straight, &["-q"]));
    let record = fs::read_to_string(straight.join("run.json")).unwrap();
    assert!(record.contains("\"finished\""), "{record}");
    // The particle spilled: fewer fluid particles at the end, and the probe's column NaN from
    // the step it left on, finite before.
    let steps = rows(&straight, "steps.csv");
    assert!(
        steps.last().unwrap()[7].parse::<usize>().unwrap() < 200,
        "nothing spilled"
    );
    let probes = rows(&straight, "probes.csv");
    let first_nan = probes
        .iter()
        .position(|r| r[2] == "NaN")
        .expect("the probe's particle spills");
    assert!(first_nan > 100, "spilled at row {first_nan}");
    assert!(probes[..first_nan]
        .iter()
        .all(|r| r[2].parse::<f64>().unwrap().is_finite()));
    assert!(probes[first_nan..].iter().all(|r| r[2] == "NaN"));
    assert!(
        probes.iter().all(|r| r[1] != "NaN"),
        "the other probe stays"
    );
    let spilled_at: f64 = probes[first_nan][0].parse().unwrap();

    // Stopped before the spill and after it, then resumed: the same histories.
    for (name, stop) in [("before", spilled_at - 0.1), ("after", spilled_at + 0.005)] {
        let out = dir.join(name);
        let t = format!("{stop}");
        ok(&run_args(&case, &out, &["--end-time", &t, "-q"]));
        ok(&resume_args(&out, &["--end-time", "0.45", "-q"]));
        for h in ["steps.csv", "probes.csv", "front.csv", "particles.pvd"] {
            assert!(
                fs::read(out.join(h)).unwrap() == fs::read(straight.join(h)).unwrap(),
                "stopped {name} the spill at t = {t}, resumed: {h} differs"
            );
        }
    }
}

// ---------------------------------------------------------------- 3. forged checkpoints

/// A forgery: what it changes in the checkpoint, and a phrase of the error it must get.
type Forgery = (&'static str, fn(&mut Checkpoint), &'static str);

fn field_mut<'a>(c: &'a mut Checkpoint, name: &str) -> &'a mut Field {
    c.fields.get_mut(name).unwrap()
}

fn f64s<'a>(c: &'a mut Checkpoint, name: &str) -> &'a mut Vec<f64> {
    match field_mut(c, name) {
        Field::F64(v) => v,
        _ => unreachable!(),
    }
}

fn ids(c: &mut Checkpoint) -> &mut Vec<i64> {
    match field_mut(c, "id") {
        Field::I64(v) => v,
        _ => unreachable!(),
    }
}

fn kinds(c: &mut Checkpoint) -> &mut Vec<i32> {
    match field_mut(c, "kind") {
        Field::I32(v) => v,
        _ => unreachable!(),
    }
}

/// Removes particle `k` from every array.
fn remove_particle(c: &mut Checkpoint, k: usize) {
    for name in ["position", "velocity"] {
        f64s(c, name).drain(2 * k..2 * k + 2);
    }
    f64s(c, "pressure").remove(k);
    ids(c).remove(k);
    kinds(c).remove(k);
}

/// The index of the wall particle nearest the wall probe's point: the probe's particle.
fn probe_particle(c: &mut Checkpoint) -> usize {
    let kind = kinds(c).clone();
    let pos = f64s(c, "position").clone();
    let d2 = |k: usize| (pos[2 * k] - PROBE[0]).powi(2) + (pos[2 * k + 1] - PROBE[1]).powi(2);
    (0..kind.len())
        .filter(|&k| kind[k] == 1)
        .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
        .unwrap()
}

fn first_of_kind(c: &mut Checkpoint, kind: i32) -> usize {
    kinds(c).iter().position(|&k| k == kind).unwrap()
}

#[test]
fn forged_checkpoints_are_refused_naming_the_file_and_what_is_wrong() {
    let dir = scratch("forged");
    let case = case_file(&dir, CASE);
    let run = dir.join("run");
    ok(&run_args(&case, &run, &["--max-steps", "3", "-q"]));
    let (_, path) = checkpoint_files(&run).unwrap().remove(0);
    assert_eq!(checkpoint_files(&run).unwrap().len(), 1);
    let name = path.file_name().unwrap().to_str().unwrap().to_owned();
    let forgeries: &[Forgery] = &[
        (
            "the wall probe's particle removed",
            |c| {
                let k = probe_particle(c);
                remove_particle(c, k)
            },
            "Wall particle",
        ),
        (
            "no particles",
            |c| {
                for f in c.fields.values_mut() {
                    match f {
                        Field::F64(v) => v.clear(),
                        Field::I32(v) => v.clear(),
                        Field::I64(v) => v.clear(),
                    }
                }
            },
            "no particles",
        ),
        (
            "a duplicated id",
            |c| {
                let v = ids(c);
                v[1] = v[0];
            },
            "appears twice",
        ),
        ("a negative id", |c| ids(c)[0] = -1, "id -1"),
        (
            "an id beyond the case's",
            |c| ids(c)[0] = 1 << 40,
            "not one of the case's",
        ),
        ("a negative time", |c| c.time = -1.0, "time -1 s"),
        ("a NaN time", |c| c.time = f64::NAN, "time NaN s"),
        ("an infinite time", |c| c.time = f64::INFINITY, "time inf s"),
        (
            "step u64::MAX",
            |c| c.step = u64::MAX,
            "step 18446744073709551615",
        ),
        ("a zero time step", |c| c.dt = 0.0, "time step 0 s"),
        (
            "output counter u64::MAX",
            |c| c.output_counter = u64::MAX,
            "particle files",
        ),
        (
            "a NaN next output time",
            |c| c.next_output_time = f64::NAN,
            "next output time",
        ),
        (
            "more particle files than particles.pvd lists",
            |c| c.output_counter = 8,
            "particles.pvd` lists 2",
        ),
        ("kind 7", |c| kinds(c)[0] = 7, "kind 7"),
        (
            "a fluid particle turned wall",
            |c| {
                let k = first_of_kind(c, 0);
                kinds(c)[k] = 1;
            },
            "in the checkpoint",
        ),
        (
            "an infinite position",
            |c| f64s(c, "position")[3] = f64::INFINITY,
            "not finite",
        ),
        (
            "a NaN velocity",
            |c| f64s(c, "velocity")[0] = f64::NAN,
            "not finite",
        ),
        (
            "a NaN pressure",
            |c| f64s(c, "pressure")[0] = f64::NAN,
            "not finite",
        ),
        (
            "a fluid particle far above the tank",
            |c| {
                let k = first_of_kind(c, 0);
                f64s(c, "position")[2 * k + 1] = 1e6;
            },
            "outside the tank",
        ),
        (
            "a wall particle moved",
            |c| {
                let k = first_of_kind(c, 1);
                f64s(c, "position")[2 * k] += 1e-3;
            },
            "not where the case puts it",
        ),
        (
            "a velocity array too short",
            |c| {
                f64s(c, "velocity").pop();
            },
            "`velocity` holds",
        ),
        (
            "an id array too long",
            |c| ids(c).push(0),
            "differ in length",
        ),
    ];
    let original = Checkpoint::read(&path).unwrap();
    for (what, forge, says) in forgeries {
        let mut c = original.clone();
        forge(&mut c);
        // Written as mps writes it: the checksum is valid.
        c.write(&path).unwrap();
        let before = snapshot(&run);
        let err = fails(&resume_args(&run, &["--end-time", "0.1", "-q"]));
        assert!(
            err.contains(&name) && err.contains(says),
            "{what}: the error names {name} and says `{says}`: {err}"
        );
        assert!(
            snapshot(&run) == before,
            "{what}: a refused resume wrote nothing"
        );
    }
    // The genuine one resumes.
    original.write(&path).unwrap();
    ok(&resume_args(&run, &["--end-time", "0.01", "-q"]));
}

// ------------------------------------------------------- 4. intervals that never pass

#[test]
fn intervals_that_could_never_be_passed_neither_hang_nor_get_through() {
    let dir = scratch("intervals");
    let case = case_file(&dir, CASE);
    // Refused on the command line, before anything is written.
    for option in ["--checkpoint-interval", "--checkpoint-wall-interval"] {
        for value in ["0", "-1", "nan", "inf", "-inf", "1e-400", "x"] {
            let out = dir.join("refused");
            let err = fails(&run_args(&case, &out, &[option, value]));
            assert!(err.contains(option), "{option} {value}: {err}");
            assert!(!out.exists(), "{option} {value}: nothing written");
        }
    }
    // A tiny checkpoint interval is every step; a tiny output interval (which the case file
    // may allow) every step's frame: neither may hang.
    let out = dir.join("tiny");
    let mut child = command(&run_args(
        &case,
        &out,
        &["--checkpoint-interval", "1e-300", "--max-steps", "3", "-q"],
    ))
    .spawn()
    .unwrap();
    assert!(exits_within(&mut child, Duration::from_secs(30), "1e-300 s").success());
    let steps: Vec<u64> = checkpoint_files(&out)
        .unwrap()
        .iter()
        .map(|c| c.0)
        .collect();
    assert_eq!(
        steps,
        [3, 2],
        "a checkpoint at every step, the newest two kept"
    );

    let tiny_output = case_file(
        &dir,
        &common::with(CASE, "output_interval = 0.02", "output_interval = 1e-20"),
    );
    let out = dir.join("tiny_output");
    let mut child = command(&run_args(&tiny_output, &out, &["--max-steps", "3", "-q"]))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = exits_within(&mut child, Duration::from_secs(30), "output_interval 1e-20");
    assert_ne!(status.code(), Some(101), "{status}");
    if status.success() {
        let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
        assert_eq!(
            pvd.entries().len(),
            4,
            "a frame at t = 0 and after each step"
        );
    } else {
        assert!(!out.exists(), "refused, so nothing written");
    }

    // SIGTERM is honoured when every step writes a checkpoint: exit 143 at once.
    let out = dir.join("sigterm");
    let mut child = command(&run_args(
        &case,
        &out,
        &["--checkpoint-interval", "1e-300", "-q"],
    ))
    .stdout(Stdio::null())
    .spawn()
    .unwrap();
    wait_for(&mut child, "20 steps", || step_rows(&out) >= 20);
    send_signal(&child, "TERM");
    let status = exits_within(&mut child, Duration::from_secs(20), "SIGTERM");
    assert_eq!(status.code(), Some(143), "{status}");
}

// ---------------------------------------------------------------- 5. PETSc options

#[test]
fn solver_tolerances_that_cannot_work_are_refused_and_a_missing_value_named() {
    for (option, value) in [
        ("-ksp_rtol", "-1"),
        ("-ksp_rtol", "nan"),
        ("-ksp_rtol", "1"),
        ("-ksp_atol", "-1"),
        ("-ksp_atol", "inf"),
        ("-ksp_divtol", "0.5"),
        ("-ksp_max_it", "-3"),
    ] {
        let err = fails(&["poisson", "--n", "10", option, value]);
        assert!(err.contains(option), "{option} {value}: {err}");
    }
    // Refused before a run writes anything.
    let dir = scratch("petsc");
    let case = case_file(&dir, CASE);
    let out = dir.join("out");
    let err = fails(&run_args(&case, &out, &["-ksp_rtol", "-1"]));
    assert!(err.contains("-ksp_rtol -1"), "{err}");
    assert!(!out.exists());
    // An option that needs a value, last on the line without one: a warning names it.
    let o = ok(&["poisson", "--n", "10", "-ksp_max_it"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("-ksp_max_it"),
        "{err}"
    );
    let o = ok(&[
        "poisson",
        "--n",
        "10",
        "-ksp_max_it",
        "50",
        "-ksp_converged_reason",
    ]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("without a value"));
}

// ---------------------------------------------------------------------- 6. mps surface

#[test]
fn surface_refuses_times_and_frames_it_cannot_pick() {
    let dir = scratch("surface");
    let case = case_file(&dir, CASE);
    let out = dir.join("run");
    ok(&run_args(&case, &out, &["--end-time", "0.04", "-q"]));
    for (args, says) in [
        (["--times", "nan"], "not a time"),
        (["--times", "inf"], "not a time"),
        (["--times", "-1"], "frames from t = 0 s to 0.04 s"),
        (["--times", "5"], "frames from t = 0 s to 0.04 s"),
        (["--frames", "3"], "frames 0 to 2"),
    ] {
        let err = fails(&[
            OsStr::new("surface"),
            p(&out),
            OsStr::new(args[0]),
            OsStr::new(args[1]),
        ]);
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(
        !out.join("surface").exists(),
        "nothing made for a refused choice"
    );
    ok(&[
        OsStr::new("surface"),
        p(&out),
        OsStr::new("--times"),
        OsStr::new("0.041"),
    ]);
}

// ------------------------------------------------- 7. the frame at the stop time fails

#[test]
fn a_frame_that_cannot_be_written_costs_no_checkpoint() {
    let dir = scratch("frame");
    let case = case_file(&dir, CASE);
    let out = dir.join("run");
    // The stop time's particle file cannot be put in place: a folder holds its name.
    fs::create_dir_all(out.join("particles_00001.vtu")).unwrap();
    let err = fails(&run_args(&case, &out, &["--max-steps", "3", "-q"]));
    assert!(err.contains("particles_00001.vtu"), "{err}");
    let c: Vec<u64> = checkpoint_files(&out)
        .unwrap()
        .iter()
        .map(|c| c.0)
        .collect();
    assert_eq!(c, [3], "the checkpoint of the stop time was written first");
    let record = fs::read_to_string(out.join("run.json")).unwrap();
    assert!(record.contains("\"failed\"") && record.contains("particles_00001.vtu"));
    // Once the way is clear, the run goes on from it.
    fs::remove_dir(out.join("particles_00001.vtu")).unwrap();
    ok(&resume_args(&out, &["--max-steps", "3", "-q"]));
    assert_eq!(step_rows(&out), 6);
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), 2, "{:?}", pvd.entries());
}

// ------------------------------------------------------------------------- 8. the lock

#[test]
fn a_folder_a_run_is_writing_is_refused_to_every_other_run() {
    let dir = scratch("lock");
    let case = case_file(&dir, CASE);
    let out = dir.join("run");
    let mut a = command(&run_args(&case, &out, &["--end-time", "5"]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&mut a, "10 steps", || step_rows(&out) >= 10);
    let pid = a.id().to_string();
    for extra in [&[][..], &["--overwrite"][..]] {
        let err = fails(&run_args(&case, &out, &[&["-q"], extra].concat()));
        assert!(
            err.contains("in use") && err.contains(&pid),
            "{extra:?}: {err}"
        );
    }
    let err = fails(&resume_args(&out, &["-q"]));
    assert!(
        err.contains("in use") && err.contains(&pid),
        "--resume: {err}"
    );
    // The kernel releases the lock of a killed run: the folder can be resumed.
    a.kill().unwrap();
    a.wait().unwrap();
    ok(&resume_args(&out, &["--max-steps", "5", "-q"]));
    let steps = rows(&out, "steps.csv");
    for (k, r) in steps.iter().enumerate() {
        assert_eq!(r[0], (k + 1).to_string(), "every step once");
    }
}

#[test]
fn of_two_runs_started_together_into_one_folder_one_runs() {
    let dir = scratch("race");
    let case = case_file(&dir, CASE);
    for k in 0..6 {
        let out = dir.join(format!("run{k}"));
        let args = run_args(&case, &out, &["--end-time", "0.01", "-q"]);
        let spawn = || {
            command(&args)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let won = [&a, &b].iter().filter(|o| o.status.success()).count();
        assert_eq!(
            won,
            1,
            "try {k}: {}\n{}",
            common::text(&a),
            common::text(&b)
        );
        let lost = if a.status.success() { &b } else { &a };
        let err = String::from_utf8_lossy(&lost.stderr);
        assert!(
            err.contains("in use") || err.contains("already holds a run"),
            "try {k}: {err}"
        );
        let steps = rows(&out, "steps.csv");
        for (i, r) in steps.iter().enumerate() {
            assert_eq!(r[0], (i + 1).to_string(), "try {k}: every step once");
        }
    }
}

// ------------------------------------------------------------------- 9. progress bar

#[test]
fn the_progress_bar_gives_its_rate_with_a_unit() {
    if Command::new("script").arg("--version").output().is_err() {
        common::missing_tool("script (Debian package util-linux), for a terminal");
        return;
    }
    let dir = scratch("progress");
    let case = case_file(&dir, CASE);
    let out = dir.join("run");
    // `script` gives the run a terminal, where the bar is drawn.
    let line = format!(
        "RAYON_NUM_THREADS=1 '{}' run '{}' --out '{}' --end-time 0.1",
        common::MPS,
        case.display(),
        out.display()
    );
    let o = Command::new("script")
        .args(["-qec", &line, "/dev/null"])
        .env_remove("PETSC_OPTIONS")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let screen = common::text(&o);
    assert!(screen.contains(" simulated/s]"), "{screen}");
}

// ------------------------------------------------------------------- 10. the test profile

#[test]
fn in_ci_the_tests_run_with_debug_assertions_and_overflow_checks() {
    let x: u8 = std::hint::black_box(255);
    let overflow_checked = std::panic::catch_unwind(|| x + 1).is_err();
    let on = cfg!(debug_assertions) && overflow_checked;
    // The binary under test is built with the same profile (target/ci/ for `make test`).
    if common::in_ci() {
        assert!(
            on,
            "CI runs the tests without debug assertions or overflow checks"
        );
        assert!(
            common::MPS.contains("/ci/"),
            "{} is not the ci profile's",
            common::MPS
        );
    } else if !on {
        println!("note: the tests run without debug assertions or overflow checks (use make test)");
    }
}
