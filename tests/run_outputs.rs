//! Acceptance tests of `mps run`'s outputs (issue 4), against the real binary: the particle
//! files as pyvista and VTK read them, restart bit for bit, SIGKILL, SIGINT and SIGTERM, and bad
//! input (damaged checkpoints, another case's checkpoint, unwritable and occupied folders).
//!
//! Every run is a small dam break (10 x 20 fluid particles at l0 = 0.02 m, about 700 steps to
//! t = 0.2 s, one or two seconds) with `RAYON_NUM_THREADS=1` unless a test says otherwise. The
//! runs that must end in the reference state are compared with it byte for byte: the final
//! checkpoint holds every particle's position, velocity and pressure as raw f64 bits.
//!
//! The pyvista/VTK part needs `MPS_PYTHON` (a Python with pyvista and vtk, e.g. the virtual
//! environment `make test` creates); without it that part prints `skipped: MPS_PYTHON not set`.

mod common;

use common::{csv, send_signal, step_rows, wait_for};
use std::collections::BTreeMap;
use std::ffi::OsStr;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::thread::sleep;
use std::time::Duration;

use mps::output::{
    checkpoint_files, read_vtu, verify_output_dir, vtu_name, Checkpoint, Frame, Pvd, RunRecord,
    RunStatus, DUMMY, FLUID, WALL,
};

/// The small dam break: a 0.2 m x 0.4 m column in a 0.8 m x 0.6 m tank.
const CASE: &str = common::SMALL_DAM_BREAK;
const OUTPUT_INTERVAL: f64 = 0.02;
const N_FLUID: usize = 10 * 20;
/// The probe's point: the upstream wall's lowest inner wall particle, under the column.
const PROBE: [f64; 2] = [-0.01, 0.01];

// ------------------------------------------------------------------------------- helpers

/// Scratch space on the target folder's file system (not tmpfs: `chattr` needs a real one).
fn scratch() -> tempfile::TempDir {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR"));
    fs::create_dir_all(base).unwrap();
    tempfile::Builder::new()
        .prefix("run_outputs-")
        .tempdir_in(base)
        .unwrap()
}

/// Writes the case into `dir` and returns its path.
fn case_file(dir: &Path) -> PathBuf {
    let path = dir.join("small.toml");
    fs::write(&path, CASE).unwrap();
    path
}

/// `mps run ARGS`, single-threaded unless `threads` says otherwise, no stdin.
fn mps_with_threads(args: &[&OsStr], threads: usize) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mps"));
    c.arg("run")
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(Stdio::null());
    c
}

fn os<S: AsRef<OsStr> + ?Sized>(s: &S) -> &OsStr {
    s.as_ref()
}

fn mps(args: &[&OsStr]) -> Output {
    mps_with_threads(args, 1).output().expect("start mps")
}

fn describe(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[track_caller]
fn mps_ok(args: &[&OsStr]) -> Output {
    let o = mps(args);
    assert!(o.status.success(), "mps {args:?} failed: {}", describe(&o));
    o
}

/// `mps run CASE --out OUT --end-time END -q`, which must succeed.
#[track_caller]
fn run_until(case: &Path, out: &Path, end: &str) -> Output {
    mps_ok(&[
        os(case),
        os("--out"),
        os(out),
        os("--end-time"),
        os(end),
        os("-q"),
    ])
}

/// `mps run --resume OUT --end-time END -q`, which must succeed.
#[track_caller]
fn resume_until(out: &Path, end: &str) -> Output {
    mps_ok(&[os("--resume"), os(out), os("--end-time"), os(end), os("-q")])
}

/// Runs `mps` expecting a clear failure: a non-zero exit status (not a signal, not a panic's
/// 101) and an `error:` line on stderr. Returns stderr.
#[track_caller]
fn mps_fails(args: &[&OsStr]) -> String {
    let o = mps(args);
    let code = o.status.code();
    assert!(
        matches!(code, Some(c) if c != 0 && c != 101),
        "mps {args:?} should fail cleanly: {}",
        describe(&o)
    );
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("error:"), "no error line: {}", describe(&o));
    assert!(!err.contains("panicked"), "mps panicked: {}", describe(&o));
    err
}

/// Every file of a folder with its bytes (to show that nothing was written). The lock file is
/// left out: whoever takes the lock writes its pid there, also a run refused after taking it.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().into_string().unwrap(),
                fs::read(e.path()).unwrap(),
            )
        })
        .filter(|(name, _)| name != mps::output::LOCK_FILE)
        .collect()
}

/// The newest checkpoint of a run folder.
fn newest_checkpoint(dir: &Path) -> (u64, PathBuf) {
    checkpoint_files(dir)
        .unwrap()
        .into_iter()
        .next()
        .unwrap_or_else(|| panic!("no checkpoint in {}", dir.display()))
}

/// Asserts that the final state of run `dir` is that of the reference run, bit for bit: the
/// final checkpoints hold the same time, step, particle arrays and counters, and have the same
/// bytes. On a difference, says where.
#[track_caller]
fn assert_same_final_state(dir: &Path, reference: &Path, what: &str) {
    let (step_r, path_r) = newest_checkpoint(reference);
    let (step, path) = newest_checkpoint(dir);
    let a = Checkpoint::read(&path_r).unwrap();
    let b = Checkpoint::read(&path).unwrap();
    assert_eq!(
        (step, b.time.to_bits()),
        (step_r, a.time.to_bits()),
        "{what}: ends at step {step}, t = {}; the reference at step {step_r}, t = {}",
        b.time,
        a.time
    );
    for name in ["position", "velocity", "pressure"] {
        let (x, y) = (a.f64s(name).unwrap(), b.f64s(name).unwrap());
        assert_eq!(x.len(), y.len());
        let differ = x
            .iter()
            .zip(y)
            .filter(|(p, q)| p.to_bits() != q.to_bits())
            .count();
        let max = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert_eq!(
            differ,
            0,
            "{what}: {differ} of {} `{name}` values differ from the reference (max |diff| {max:e})",
            x.len()
        );
    }
    assert!(a.fields == b.fields, "{what}: the checkpoint fields differ");
    assert_eq!(a.case_fingerprint, b.case_fingerprint);
    assert_eq!(a.dt.to_bits(), b.dt.to_bits());
    assert_eq!(a.next_output_time.to_bits(), b.next_output_time.to_bits());
    assert_eq!(a.output_counter, b.output_counter, "{what}");
    assert!(
        fs::read(&path).unwrap() == fs::read(&path_r).unwrap(),
        "{what}: the final checkpoint's bytes differ from the reference's"
    );
}

#[track_caller]
fn assert_same_file(dir: &Path, reference: &Path, name: &str, what: &str) {
    let (a, b) = (
        fs::read(reference.join(name)).unwrap(),
        fs::read(dir.join(name)).unwrap(),
    );
    if a != b {
        let (sa, sb) = (String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
        let first = sa
            .lines()
            .zip(sb.lines())
            .position(|(x, y)| x != y)
            .unwrap_or(sa.lines().count().min(sb.lines().count()));
        panic!(
            "{what}: {name} differs from the reference's ({} vs {} lines; first difference at \
             line {}: {:?} vs {:?})",
            sb.lines().count(),
            sa.lines().count(),
            first + 1,
            sb.lines().nth(first),
            sa.lines().nth(first)
        );
    }
}

/// Steps numbered 1, 2, … without a gap or a repeat, at increasing times.
#[track_caller]
fn assert_steps_continuous(dir: &Path) -> usize {
    let (header, rows) = csv(&dir.join("steps.csv"));
    assert_eq!(header[0], "step");
    let mut last_t = 0.0;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], (k + 1).to_string(), "steps.csv row {}: {r:?}", k + 2);
        let t: f64 = r[1].parse().unwrap();
        assert!(
            t > last_t,
            "steps.csv row {}: time {t} after {last_t}",
            k + 2
        );
        last_t = t;
    }
    rows.len()
}

/// The reference run: the case to t = 0.2 s in one go, single-threaded (made once per test
/// process, shared by the tests that compare with it).
fn reference() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("run_outputs_reference");
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let case = case_file(&base);
        let out = base.join("run");
        mps_ok(&[os(&case), os("--out"), os(&out), os("-q")]);
        out
    })
}

// --------------------------------------------------------------------- 1. pyvista and VTK

#[test]
fn frames_hold_the_solver_state_and_open_in_pyvista_and_vtk() {
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    // Checkpoints at 0.04, 0.08 and 0.1 s (the two newest are kept): output times, so they
    // hold exactly the state of those frames. Explicit PETSc options, to find in run.json.
    mps_ok(&[
        os(&case),
        os("--out"),
        os(&out),
        os("--end-time"),
        os("0.1"),
        os("--boundary"),
        os("--checkpoint-interval"),
        os("0.04"),
        os("-q"),
        os("-ksp_type"),
        os("cg"),
        os("-pc_type"),
        os("icc"),
    ]);

    // The collection lists a file at every output time k·0.02 s: the first step that ends at
    // or after it (steps.csv), and the end time. The pvd gives it to 6 decimals, each file's
    // own TimeValue to the bit.
    let (_, steps) = csv(&out.join("steps.csv"));
    let step_times: Vec<f64> = steps.iter().map(|r| r[1].parse().unwrap()).collect();
    let mut times: Vec<f64> = vec![0.0];
    for k in 1..5 {
        let grid = k as f64 * OUTPUT_INTERVAL;
        times.push(*step_times.iter().find(|&&t| t >= grid - 1e-12).unwrap());
    }
    times.push(0.1);
    assert_eq!(
        *step_times.last().unwrap(),
        0.1,
        "the run ends at its end time"
    );
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), times.len(), "{:?}", pvd.entries());
    let mut frames = Vec::new();
    for (k, (e, &t)) in pvd.entries().iter().zip(&times).enumerate() {
        assert_eq!(e.file, vtu_name(k as u64));
        assert!((e.time - t).abs() <= 5e-7, "pvd time {} for {t}", e.time);
        let f = read_vtu(&out.join(&e.file)).unwrap();
        assert_eq!(
            f.time.to_bits(),
            t.to_bits(),
            "{}: TimeValue {}",
            e.file,
            f.time
        );
        frames.push(f);
    }

    // Every particle is in the files with --boundary: the fluid column and the walls and
    // dummies around it, with the type codes 0, 1, 2; z = 0 in 2D.
    let n = frames[0].len();
    for f in &frames {
        assert_eq!(f.len(), n);
        let count = |code| f.particle_type.iter().filter(|&&c| c == code).count();
        assert_eq!(count(FLUID), N_FLUID);
        assert!(count(WALL) > 0 && count(DUMMY) > 0);
        assert_eq!(count(FLUID) + count(WALL) + count(DUMMY), n);
        assert!(f.positions.iter().all(|p| p[2] == 0.0));
        assert!(f.velocity.iter().all(|v| v[2] == 0.0));
        assert!(f.free_surface.iter().all(|&s| s == 0 || s == 1));
    }
    assert!(
        frames[0].pressure.iter().all(|&p| p == 0.0),
        "p = 0 at t = 0"
    );
    assert!(
        frames[5].pressure.iter().any(|&p| p > 1000.0),
        "a 0.4 m column has kPa pressures at its foot"
    );
    let n_fluid_col = 7;
    assert_eq!(steps.last().unwrap()[n_fluid_col], N_FLUID.to_string());

    // The pressures are those the solver computed. (a) The checkpoints hold the simulation's
    // own arrays (raw bits): the one of the step after 0.08 s equals that frame, particle by
    // particle. (The other is of the state before the two steps shortened to meet 0.1 s.)
    let ckpts = checkpoint_files(&out).unwrap();
    assert_eq!(ckpts.len(), 2, "{ckpts:?}");
    let mut matched = 0;
    for (_, path) in &ckpts {
        let c = Checkpoint::read(path).unwrap();
        let Some(k) = times.iter().position(|&t| t.to_bits() == c.time.to_bits()) else {
            assert!(
                c.time < 0.1 && c.time > 0.1 - 2.0 * 5e-4,
                "checkpoint at {}",
                c.time
            );
            continue;
        };
        assert_eq!(k, 4, "checkpoint at t = {}", c.time);
        matched += 1;
        let f = &frames[k];
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert_eq!(c.f64s("pressure").unwrap().len(), n);
        assert!(
            same(c.f64s("pressure").unwrap(), &f.pressure),
            "pressure at {}",
            c.time
        );
        let xy = |v: &[[f64; 3]]| v.iter().flat_map(|p| [p[0], p[1]]).collect::<Vec<_>>();
        assert!(same(c.f64s("position").unwrap(), &xy(&f.positions)));
        assert!(same(c.f64s("velocity").unwrap(), &xy(&f.velocity)));
        assert_eq!(c.i64s("id").unwrap(), &f.id[..]);
        assert_eq!(c.i32s("kind").unwrap(), &f.particle_type[..]);
    }
    assert_eq!(matched, 1);
    // (b) probes.csv holds the probe particle's pressure after every step, as the solver left
    // it: at every output time it equals that particle's pressure in the frame.
    let probe_id = {
        let f = &frames[0];
        let d2 = |i: usize| {
            (f.positions[i][0] - PROBE[0]).powi(2) + (f.positions[i][1] - PROBE[1]).powi(2)
        };
        let i = (0..n)
            .filter(|&i| f.particle_type[i] == WALL)
            .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
            .unwrap();
        f.id[i]
    };
    let (header, probes) = csv(&out.join("probes.csv"));
    assert_eq!(header, ["time", "probe1", "fluid1"]);
    let mut nonzero = 0;
    for (f, &t) in frames.iter().zip(&times).skip(1) {
        let row = probes
            .iter()
            .find(|r| r[0].parse::<f64>().unwrap().to_bits() == t.to_bits())
            .unwrap_or_else(|| panic!("probes.csv has no row at t = {t}"));
        let p: f64 = row[1].parse().unwrap();
        let i = f.id.iter().position(|&id| id == probe_id).unwrap();
        assert_eq!(p.to_bits(), f.pressure[i].to_bits(), "probe at t = {t}");
        nonzero += usize::from(p > 0.0);
    }
    assert!(nonzero >= 4, "the probe under the column sees pressure");

    // The run record: the case with its defaults, the PETSc options, versions, counts.
    let record: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["status"], "finished");
    assert_eq!(record["steps"], steps.len() as u64);
    assert_eq!(record["simulated_time"], 0.1);
    assert_eq!(
        record["petsc_options"],
        serde_json::json!(["-ksp_type", "cg", "-pc_type", "icc"])
    );
    assert_eq!(record["mps_version"], env!("CARGO_PKG_VERSION"));
    assert!(record["petsc_version"].as_str().unwrap().contains("3."));
    assert!(record["host_cores"].as_u64().unwrap() >= 1);
    assert!(record["end_time"].is_string());
    assert!(record["phase_seconds"]["solve"].as_f64().unwrap() > 0.0);
    assert_eq!(
        record["case"]["numerics"]["beta"], 0.97,
        "defaults filled in"
    );
    assert_eq!(record["case"]["run"]["end_time"], 0.1);
    verify_output_dir(&out).unwrap();

    // The same files through pyvista (the .pvd) and VTK's own XML reader: times, arrays and
    // components, point counts, and pressures equal to the ones above to the bit.
    let Some(python) = python() else { return };
    let expected = serde_json::json!({
        "times": times,
        "files": pvd.entries().iter().map(|e| e.file.clone()).collect::<Vec<_>>(),
        "n_points": frames.iter().map(Frame::len).collect::<Vec<_>>(),
        "pressure": frames.iter().map(|f| f.pressure.clone()).collect::<Vec<_>>(),
    });
    let sidecar = tmp.path().join("expected.json");
    fs::write(&sidecar, serde_json::to_string(&expected).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/check_frames.py");
    let o = Command::new(&python)
        .arg(script)
        .arg(&out)
        .arg("--expected")
        .arg(&sidecar)
        .output()
        .expect("run the Python check");
    let text = describe(&o);
    assert!(o.status.success(), "check_frames.py: {text}");
    assert!(text.contains("check_frames: OK: 6 frames"), "{text}");
    println!("{}", String::from_utf8_lossy(&o.stdout).trim());
}

fn python() -> Option<PathBuf> {
    match std::env::var_os("MPS_PYTHON") {
        Some(p) if !p.is_empty() => Some(PathBuf::from(p)),
        _ => {
            common::missing_tool("MPS_PYTHON (a Python with pyvista and VTK) not set");
            None
        }
    }
}

// ------------------------------------------------------------------------------ 2. restart

#[test]
fn a_run_stopped_and_resumed_ends_bit_for_bit_where_an_unstopped_one_does() {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    run_until(&case, &out, "0.1");
    // Its last checkpoint is of the state before the steps shortened to meet 0.1 s.
    let t = Checkpoint::read(&newest_checkpoint(&out).1).unwrap().time;
    assert!(t <= 0.1 && t > 0.1 - 2.0 * 5e-4, "t = {t}");
    resume_until(&out, "0.2");

    assert_same_final_state(&out, reference, "stopped at 0.1 s, resumed to 0.2 s");
    // Same steps, so the same histories and particle files: nothing missing, nothing twice.
    let n = assert_steps_continuous(&out);
    assert_eq!(n, assert_steps_continuous(reference));
    for name in ["steps.csv", "front.csv", "probes.csv", "particles.pvd"] {
        assert_same_file(&out, reference, name, "resumed run");
    }
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), 11);
    for e in pvd.entries() {
        assert_same_file(&out, reference, &e.file, "resumed run");
    }
    // Without --boundary the files hold the fluid only.
    let last = read_vtu(&out.join(&pvd.entries()[10].file)).unwrap();
    assert_eq!(last.len(), N_FLUID);
    assert!(last.particle_type.iter().all(|&c| c == FLUID));

    let record: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["status"], "finished");
    assert_eq!(record["steps"], n as u64);
    assert_eq!(record["resumed_from"].as_array().unwrap().len(), 1);
    assert_eq!(record["case"]["run"]["end_time"], 0.2);

    // At its end time the run is done: going on needs a later --end-time.
    let err = mps_fails(&[os("--resume"), os(&out), os("-q")]);
    assert!(
        err.contains("already reached") && err.contains("--end-time"),
        "{err}"
    );
}

#[test]
fn a_run_that_ended_on_a_step_resumes_to_the_frames_of_an_unstopped_one() {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    // T1: a step's end time of the unstopped run, to the bit (steps.csv gives it so), between
    // two output times: the first segment ends exactly on a step, with a frame of its own.
    let (_, steps) = csv(&reference.join("steps.csv"));
    let t1 = steps[300..]
        .iter()
        .map(|r| r[1].clone())
        .find(|t| {
            let phase = (t.parse::<f64>().unwrap() / OUTPUT_INTERVAL).fract();
            (0.3..0.7).contains(&phase)
        })
        .unwrap();
    let out = tmp.path().join("run");
    run_until(&case, &out, &t1);
    let (_, first) = csv(&out.join("steps.csv"));
    assert_eq!(
        first.last().unwrap()[1],
        t1,
        "the first segment ends on the step"
    );
    let end_frame = Pvd::read(&out.join("particles.pvd")).unwrap();
    let last = end_frame.entries().last().unwrap().time;
    assert!(
        (last - t1.parse::<f64>().unwrap()).abs() < 1e-6,
        "a frame of T1"
    );

    resume_until(&out, "0.2");
    // The frames, their files and times, and the histories are the unstopped run's: the frame
    // of T1 is dropped, and the numbering does not shift.
    let what = format!("ended on the step at t = {t1}, resumed to 0.2 s");
    for name in ["particles.pvd", "steps.csv", "front.csv", "probes.csv"] {
        assert_same_file(&out, reference, name, &what);
    }
    for e in Pvd::read(&reference.join("particles.pvd"))
        .unwrap()
        .entries()
    {
        assert_same_file(&out, reference, &e.file, &what);
    }
    assert_same_final_state(&out, reference, &what);
}

#[test]
fn the_thread_count_does_not_change_the_last_bit() {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    for threads in [2, 3] {
        let out = tmp.path().join(format!("threads{threads}"));
        let o = mps_with_threads(&[os(&case), os("--out"), os(&out), os("-q")], threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", describe(&o));
        assert_same_final_state(&out, reference, &format!("{threads} threads vs 1"));
        assert_same_file(&out, reference, "steps.csv", &format!("{threads} threads"));
    }
}

// ------------------------------------------------------------------------------- 3. SIGKILL

#[test]
fn a_run_killed_anytime_leaves_whole_files_and_resumes_to_the_same_end() {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    // A checkpoint every 0.002 s of simulated time (every ~7 steps) and a particle file every
    // 0.02 s: most of the wall time is spent writing, so the kills land in writes.
    for (k, delay_ms) in [0u64, 30, 120, 400, 900].into_iter().enumerate() {
        let out = tmp.path().join(format!("kill{k}"));
        let mut child = mps_with_threads(
            &[
                os(&case),
                os("--out"),
                os(&out),
                os("--checkpoint-interval"),
                os("0.002"),
                os("-q"),
            ],
            1,
        )
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
        wait_for(&mut child, "the first checkpoint", || {
            checkpoint_files(&out).is_ok_and(|c| !c.is_empty())
        });
        sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        let what = format!("killed {delay_ms} ms after the first checkpoint");
        // The run may have finished (run.json says so) in the moment before the kill landed.
        let finished = status.success()
            || RunRecord::read(&out.join("run.json"))
                .is_ok_and(|r| r.status == RunStatus::Finished);
        if finished {
            // The run finished first: nothing was interrupted; the check below still holds.
            println!("{what}: the run had finished");
        }
        let summary = verify_output_dir(&out).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(!summary.checkpoint_steps.is_empty(), "{what}: {summary:?}");
        println!(
            "{what}: {} step rows, {} frames, checkpoints {:?}",
            summary.step_rows, summary.pvd_entries, summary.checkpoint_steps
        );
        let o = mps(&[os("--resume"), os(&out), os("-q")]);
        if finished {
            assert!(!o.status.success(), "{what}: a finished run resumed");
        } else {
            assert!(
                o.status.success(),
                "{what}: resume failed: {}",
                describe(&o)
            );
        }
        verify_output_dir(&out).unwrap();
        assert_same_final_state(&out, reference, &what);
        assert_steps_continuous(&out);
        for name in ["steps.csv", "front.csv", "probes.csv", "particles.pvd"] {
            assert_same_file(&out, reference, name, &what);
        }
    }
}

// ------------------------------------------------------------------------- 4. SIGINT, SIGTERM

/// Stops a run with `signal` after a hundred steps, checks the exit status and what it left,
/// resumes it and compares the end with the reference run.
fn interrupt_and_resume(signal: &str, code: i32) {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    let mut child = mps_with_threads(&[os(&case), os("--out"), os(&out)], 1)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&mut child, "100 steps", || step_rows(&out) >= 100);
    send_signal(&child, signal);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(code), "SIG{signal}: {}", describe(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("interrupted"), "{}", describe(&o));

    // The step under way finished; its state is in a checkpoint and a particle file.
    verify_output_dir(&out).unwrap();
    let (step, path) = newest_checkpoint(&out);
    let c = Checkpoint::read(&path).unwrap();
    let rows = step_rows(&out);
    assert_eq!(
        step as usize, rows,
        "the checkpoint is of the last step recorded"
    );
    assert!(c.time < 0.2, "stopped at t = {}", c.time);
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    let last = pvd.entries().last().unwrap();
    let frame = read_vtu(&out.join(&last.file)).unwrap();
    assert_eq!(
        frame.time.to_bits(),
        c.time.to_bits(),
        "a frame of the stopping time"
    );
    let record: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["status"], "interrupted");
    assert_eq!(record["steps"], step);

    // The checkpoint is usable: the resumed run ends exactly where the unstopped one does.
    mps_ok(&[os("--resume"), os(&out), os("-q")]);
    let what = format!("SIG{signal} at step {step} (t = {}), resumed", c.time);
    println!("{what}");
    let times = |dir: &Path| {
        Pvd::read(&dir.join("particles.pvd"))
            .unwrap()
            .entries()
            .iter()
            .map(|e| read_vtu(&dir.join(&e.file)).unwrap().time)
            .collect::<Vec<_>>()
    };
    assert_same_final_state(&out, reference, &what);
    for name in ["steps.csv", "front.csv", "probes.csv", "particles.pvd"] {
        assert_same_file(&out, reference, name, &what);
    }
    // The particle files are the reference's: the one of the stopping time, which the
    // checkpoint does not count, was dropped by the resume.
    assert_eq!(times(&out), times(reference));
    for e in Pvd::read(&out.join("particles.pvd")).unwrap().entries() {
        assert_same_file(&out, reference, &e.file, &what);
    }
}

#[test]
fn sigint_exits_130_with_a_checkpoint_to_resume_from() {
    interrupt_and_resume("INT", 130);
}

#[test]
fn sigterm_exits_143_with_a_checkpoint_to_resume_from() {
    interrupt_and_resume("TERM", 143);
}

// ----------------------------------------------------------------------------- 5. bad input

/// A run to 0.1 s with checkpoints at 0.08 and 0.1 s; returns its folder.
fn run_to_0_1(tmp: &Path, name: &str) -> PathBuf {
    let case = case_file(tmp);
    let out = tmp.join(name);
    mps_ok(&[
        os(&case),
        os("--out"),
        os(&out),
        os("--end-time"),
        os("0.1"),
        os("--checkpoint-interval"),
        os("0.04"),
        os("-q"),
    ]);
    assert_eq!(checkpoint_files(&out).unwrap().len(), 2);
    out
}

#[test]
fn a_damaged_newest_checkpoint_falls_back_to_the_older_one() {
    let reference = reference();
    let tmp = scratch();
    type Damage = fn(&Path);
    let corrupt: Damage = |p| {
        let mut b = fs::read(p).unwrap();
        let mid = b.len() / 2;
        b[mid] ^= 0x10;
        fs::write(p, b).unwrap();
    };
    let truncate: Damage = |p| {
        let b = fs::read(p).unwrap();
        fs::write(p, &b[..b.len() / 3]).unwrap();
    };
    for (how, damage, says) in [
        ("corrupt", corrupt, "corrupt"),
        ("truncated", truncate, "truncated"),
    ] {
        let out = run_to_0_1(tmp.path(), how);
        let (_, newest) = newest_checkpoint(&out);
        damage(&newest);
        let o = resume_until(&out, "0.2");
        // The user is told which file was skipped and why.
        let err = String::from_utf8_lossy(&o.stderr);
        let name = newest.file_name().unwrap().to_str().unwrap();
        assert!(
            err.contains(name) && err.contains(says),
            "{how}: {}",
            describe(&o)
        );
        assert_same_final_state(&out, reference, &format!("{how} newest checkpoint"));
        for name in ["steps.csv", "front.csv", "probes.csv", "particles.pvd"] {
            assert_same_file(&out, reference, name, how);
        }
        verify_output_dir(&out).unwrap();
    }
}

#[test]
fn no_intact_checkpoint_is_a_clear_error_and_changes_nothing() {
    let tmp = scratch();
    let out = run_to_0_1(tmp.path(), "run");
    let files = checkpoint_files(&out).unwrap();
    let (_, a) = &files[0];
    let (_, b) = &files[1];
    let bytes = fs::read(a).unwrap();
    fs::write(a, &bytes[..bytes.len() - 8]).unwrap();
    let mut c = fs::read(b).unwrap();
    c[40] ^= 1;
    fs::write(b, c).unwrap();
    let before = snapshot(&out);
    let err = mps_fails(&[
        os("--resume"),
        os(&out),
        os("--end-time"),
        os("0.2"),
        os("-q"),
    ]);
    for (_, p) in &files {
        let name = p.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(name), "the error names {name}: {err}");
    }
    assert!(err.contains("no intact checkpoint"), "{err}");
    assert!(
        err.contains("truncated") && err.contains("corrupt"),
        "{err}"
    );
    assert_eq!(snapshot(&out), before, "a refused resume wrote nothing");

    // No checkpoint at all.
    for (_, p) in &files {
        fs::remove_file(p).unwrap();
    }
    let err = mps_fails(&[
        os("--resume"),
        os(&out),
        os("--end-time"),
        os("0.2"),
        os("-q"),
    ]);
    assert!(
        err.contains("no checkpoint") && err.contains("run"),
        "{err}"
    );
}

#[test]
fn a_checkpoint_of_another_case_is_refused() {
    let tmp = scratch();
    let out = run_to_0_1(tmp.path(), "run");
    let case_path = out.join("case.toml");
    let text = fs::read_to_string(&case_path).unwrap();
    assert!(text.contains("weight = \"log\""), "{text}");
    fs::write(
        &case_path,
        text.replace("weight = \"log\"", "weight = \"standard\""),
    )
    .unwrap();
    let before = snapshot(&out);
    let err = mps_fails(&[
        os("--resume"),
        os(&out),
        os("--end-time"),
        os("0.2"),
        os("-q"),
    ]);
    let (_, newest) = newest_checkpoint(&out);
    let name = newest.file_name().unwrap().to_str().unwrap();
    assert!(
        err.contains(name) && err.contains("different case"),
        "the error names the checkpoint and says why: {err}"
    );
    assert_eq!(snapshot(&out), before, "a refused resume wrote nothing");
}

#[test]
fn an_unwritable_output_folder_is_reported_before_the_run() {
    let tmp = scratch();
    let case = case_file(tmp.path());
    // Root ignores permission bits; an immutable folder (chattr +i) binds root too. Where the
    // file system has no such attribute, /proc serves: nobody can create files in it.
    let imm = tmp.path().join("immutable");
    fs::create_dir(&imm).unwrap();
    let guard = Immutable::set(&imm);
    let target = if guard.is_some() {
        imm.clone()
    } else {
        println!("chattr +i unavailable: /proc is the unwritable folder");
        PathBuf::from("/proc")
    };
    let before = snapshot(&target);
    let err = mps_fails(&[os(&case), os("--out"), os(&target), os("-q")]);
    assert!(
        err.contains(target.to_str().unwrap()) && err.contains("not writable"),
        "{err}"
    );
    assert_eq!(snapshot(&target), before, "nothing was written");
    // A folder that cannot be created.
    let below = target.join("sub");
    let err = mps_fails(&[os(&case), os("--out"), os(&below), os("-q")]);
    assert!(err.contains(below.to_str().unwrap()), "{err}");
    assert!(!below.exists());
    drop(guard);

    // Resuming in a folder that has become read-only: refused before any file is touched.
    let out = tmp.path().join("run");
    run_until(&case, &out, "0.02");
    let Some(guard) = Immutable::set(&out) else {
        println!("chattr +i unavailable: resume into a read-only folder not checked");
        return;
    };
    let before = snapshot(&out);
    let err = mps_fails(&[
        os("--resume"),
        os(&out),
        os("--end-time"),
        os("0.04"),
        os("-q"),
    ]);
    assert!(
        err.contains(out.to_str().unwrap()) && err.contains("not writable"),
        "{err}"
    );
    assert_eq!(snapshot(&out), before, "a refused resume wrote nothing");
    drop(guard);
}

/// Sets the immutable attribute on a folder for as long as it lives (removed on drop, also when
/// the test fails).
struct Immutable(PathBuf);
impl Immutable {
    fn set(dir: &Path) -> Option<Immutable> {
        let ok = Command::new("chattr")
            .arg("+i")
            .arg(dir)
            .output()
            .is_ok_and(|o| o.status.success());
        ok.then(|| Immutable(dir.to_owned()))
    }
}
impl Drop for Immutable {
    fn drop(&mut self) {
        let _ = Command::new("chattr").arg("-i").arg(&self.0).status();
    }
}

fn refs(v: &[std::ffi::OsString]) -> Vec<&OsStr> {
    v.iter().map(|s| s.as_os_str()).collect()
}

#[test]
fn another_runs_output_is_kept_unless_overwrite_is_given() {
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    let args = |end: &'static str| {
        vec![
            os(&case).to_owned(),
            os("--out").to_owned(),
            os(&out).to_owned(),
            os("--end-time").to_owned(),
            os(end).to_owned(),
            os("-q").to_owned(),
        ]
    };
    mps_ok(&refs(&args("0.02")));
    let before = snapshot(&out);
    let err = mps_fails(&refs(&args("0.04")));
    assert!(
        err.contains(out.to_str().unwrap()) && err.contains("--overwrite"),
        "{err}"
    );
    assert_eq!(snapshot(&out), before, "the old run's files are untouched");

    let mut again = args("0.04");
    again.push("--overwrite".into());
    mps_ok(&refs(&again));
    assert_eq!(
        Pvd::read(&out.join("particles.pvd"))
            .unwrap()
            .entries()
            .len(),
        3
    );
    assert_eq!(verify_output_dir(&out).unwrap().pvd_entries, 3);
}

#[test]
fn a_resumed_run_keeps_the_boundary_particles_and_sums_its_phase_times() {
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    mps_ok(&[
        os(&case),
        os("--out"),
        os(&out),
        os("--end-time"),
        os("0.02"),
        os("--boundary"),
        os("-q"),
    ]);
    let record = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
    };
    let first = record(&out);
    // Resumed without --boundary: the files go on holding every particle.
    resume_until(&out, "0.04");
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), 3);
    for e in pvd.entries() {
        let f = read_vtu(&out.join(&e.file)).unwrap();
        assert!(
            f.len() > N_FLUID && f.particle_type.contains(&WALL),
            "{}",
            e.file
        );
    }
    // The record covers both segments.
    let second = record(&out);
    for phase in ["solve", "neighbour_search", "output"] {
        let (a, b) = (
            first["phase_seconds"][phase].as_f64().unwrap(),
            second["phase_seconds"][phase].as_f64().unwrap(),
        );
        assert!(b > a, "{phase}: {b} s after the resume, {a} s before");
    }
    assert!(second["wall_seconds"].as_f64() > first["wall_seconds"].as_f64());
    // The wall time is the phases' sum, summed over segments: so are the phase times.
    for r in [&first, &second] {
        let sum: f64 = r["phase_seconds"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_f64().unwrap())
            .sum();
        let wall = r["wall_seconds"].as_f64().unwrap();
        assert!(
            (sum - wall).abs() <= 1e-9 * wall,
            "phases {sum} s, wall {wall} s"
        );
    }
    assert_eq!(second["steps"], step_rows(&out) as u64);
}

#[test]
/// A second Ctrl-C exits at once (status 130) instead of waiting for the step and the writes.
/// Whether it lands before the first one's writes are done is up to timing, so what is checked
/// is what holds either way: status 130, whole files, a resume to the reference's end.
fn two_sigints_leave_whole_files_and_a_resumable_run() {
    let reference = reference();
    let tmp = scratch();
    let case = case_file(tmp.path());
    let out = tmp.path().join("run");
    // Checkpoints every 0.01 s, so there is one to resume from wherever the second signal lands.
    let mut child = mps_with_threads(
        &[
            os(&case),
            os("--out"),
            os(&out),
            os("--checkpoint-interval"),
            os("0.01"),
            os("-q"),
        ],
        1,
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    wait_for(&mut child, "100 steps", || step_rows(&out) >= 100);
    send_signal(&child, "INT");
    send_signal(&child, "INT");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status}");
    verify_output_dir(&out).unwrap();
    mps_ok(&[os("--resume"), os(&out), os("-q")]);
    // Whether or not the first signal's frame got written, the end is the reference's (the
    // resume drops a frame that no checkpoint counts).
    assert_same_final_state(&out, reference, "two SIGINTs, resumed");
    for name in ["steps.csv", "front.csv", "probes.csv", "particles.pvd"] {
        assert_same_file(&out, reference, name, "two SIGINTs, resumed");
    }
}
