//! Tests of `mps::output`: VTK frames and PVD collections, checkpoints, atomic writes, CSV
//! histories, run records and the output-folder policy; and, when `MPS_PYTHON` names a Python
//! with pyvista and vtk, the files as pyvista and VTK's own reader see them.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use mps::output::*;

mod common;

/// Deterministic awkward values (xorshift), so round trips are tested on full mantissas.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f64(&mut self) -> f64 {
        // Uniform in [-1, 1) with all 52 mantissa bits in play.
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn frame(n: usize, time: f64, seed: u64) -> Frame {
    let mut r = Rng(seed | 1);
    let mut f = Frame {
        time,
        ..Frame::default()
    };
    for i in 0..n {
        f.positions.push([r.f64(), r.f64() * 0.6, 0.0]);
        f.pressure.push(r.f64() * 1e4);
        f.velocity.push([r.f64(), r.f64(), 0.0]);
        f.number_density.push(6.0 + r.f64());
        f.particle_type.push((i % 3) as i32);
        f.free_surface.push((r.next() % 2) as i32);
        f.id.push(i as i64 * 1_000_000_007);
    }
    if n >= 4 {
        // Values whose bits a lossy path would change.
        f.pressure[0] = -0.0;
        f.pressure[1] = f64::MIN_POSITIVE / 8.0; // subnormal
        f.pressure[2] = 1.0 / 3.0;
        f.pressure[3] = -1.7976931348623157e308;
    }
    f
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}
fn bits3(v: &[[f64; 3]]) -> Vec<u64> {
    v.iter().flatten().map(|x| x.to_bits()).collect()
}

fn assert_bit_equal(a: &Frame, b: &Frame) {
    assert_eq!(a.time.to_bits(), b.time.to_bits(), "time");
    assert_eq!(bits3(&a.positions), bits3(&b.positions), "positions");
    assert_eq!(bits(&a.pressure), bits(&b.pressure), "pressure");
    assert_eq!(bits3(&a.velocity), bits3(&b.velocity), "velocity");
    assert_eq!(
        bits(&a.number_density),
        bits(&b.number_density),
        "number_density"
    );
    assert_eq!(a.particle_type, b.particle_type, "particle_type");
    assert_eq!(a.free_surface, b.free_surface, "free_surface");
    assert_eq!(a.id, b.id, "id");
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

fn no_temporaries(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!is_temporary_name(&name), "temporary `{name}` left behind");
    }
}

// ---------------------------------------------------------------- VTK

#[test]
fn vtu_round_trip_is_bit_exact() {
    let dir = tmp();
    // 4096 f64 = 32768 bytes: exactly one compression block (vtkio's block-boundary case);
    // 5000 spans two blocks.
    for (k, n) in [1usize, 7, 4096, 5000].into_iter().enumerate() {
        let f = frame(n, 0.1 * k as f64 + 1e-9, 42 + k as u64);
        let path = dir.path().join(vtu_name(k as u64));
        write_vtu(&path, &f).unwrap();
        let back = read_vtu(&path).unwrap();
        assert_eq!(back.len(), n);
        assert_bit_equal(&f, &back);
    }
    no_temporaries(dir.path());
}

#[test]
fn vtu_keeps_non_finite_values() {
    let dir = tmp();
    let mut f = frame(5, 2.5, 9);
    f.pressure[0] = f64::NAN;
    f.pressure[1] = f64::INFINITY;
    f.number_density[2] = f64::NEG_INFINITY;
    let path = dir.path().join("nan.vtu");
    write_vtu(&path, &f).unwrap();
    let back = read_vtu(&path).unwrap();
    assert!(back.pressure[0].is_nan());
    assert_eq!(back.pressure[1], f64::INFINITY);
    assert_eq!(back.number_density[2], f64::NEG_INFINITY);
    assert_eq!(bits(&back.pressure[2..]), bits(&f.pressure[2..]));
}

#[test]
fn empty_frame_round_trips() {
    let dir = tmp();
    let f = frame(0, 0.25, 1);
    let path = dir.path().join("empty.vtu");
    write_vtu(&path, &f).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.contains(r#"NumberOfPoints="0""#), "{text}");
    let back = read_vtu(&path).unwrap();
    assert!(back.is_empty());
    assert_eq!(back.time, 0.25);
}

#[test]
fn vtu_is_binary_and_compressed() {
    let dir = tmp();
    let n = 20_000;
    let f = frame(n, 1.0, 3);
    let path = dir.path().join("c.vtu");
    write_vtu(&path, &f).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<?xml"));
    assert!(text.contains(r#"type="UnstructuredGrid""#));
    assert!(text.contains(r#"compressor="vtkZLibDataCompressor""#));
    assert!(text.contains(r#"byte_order="LittleEndian""#));
    // Every data array is binary except the one-number TimeValue.
    assert_eq!(
        text.matches(r#"format="binary""#).count(),
        10,
        "6 point arrays + points + 3 cell arrays"
    );
    assert_eq!(text.matches(r#"format="ascii""#).count(), 1);
    // Raw payload: 8 f64 + 2 i32 + 1 i64 per point, plus u64 connectivity, offsets and u8 types.
    let raw = n * (8 * 8 + 2 * 4 + 8 + 8 + 8 + 1);
    // base64 inflates by 4/3: without compression the file would exceed raw * 4/3. Ids, types,
    // flags and cell arrays compress by far more than the 1/4 needed to stay below `raw`.
    let size = fs::metadata(&path).unwrap().len() as usize;
    assert!(size < raw, "file {size} bytes, raw payload {raw}");
}

#[test]
fn read_vtu_reports_missing_corrupt_and_truncated_files() {
    let dir = tmp();
    let missing = dir.path().join("nope.vtu");
    let e = read_vtu(&missing).unwrap_err();
    assert!(matches!(e, OutputError::Io { .. }), "{e}");
    assert!(e.to_string().contains("nope.vtu"), "{e}");

    let garbage = dir.path().join("garbage.vtu");
    fs::write(&garbage, b"this is not xml at all").unwrap();
    let e = read_vtu(&garbage).unwrap_err();
    assert!(e.to_string().contains("garbage.vtu"), "{e}");

    let good = dir.path().join("good.vtu");
    write_vtu(&good, &frame(300, 0.5, 5)).unwrap();
    let bytes = fs::read(&good).unwrap();
    // Every cut (in steps, to keep the test short) must give an error, never a frame or a panic.
    let mut cuts = 0;
    for cut in (0..bytes.len() - 1).step_by(37) {
        let r = decode_vtu(Path::new("cut.vtu"), &bytes[..cut]);
        let e = r.expect_err(&format!(
            "a file cut at byte {cut} of {} was accepted",
            bytes.len()
        ));
        assert!(e.to_string().contains("cut.vtu"), "{e}");
        cuts += 1;
    }
    assert!(cuts > 100);

    // Damaged base64 inside the pressure array.
    let text = String::from_utf8(bytes.clone()).unwrap();
    let at = text.find(r#"Name="pressure""#).unwrap();
    let data = at + text[at..].find('>').unwrap() + 60;
    let mut damaged = bytes.clone();
    damaged[data..data + 8].copy_from_slice(b"!!!!!!!!");
    assert!(decode_vtu(Path::new("d.vtu"), &damaged).is_err());
}

#[test]
fn read_vtu_names_a_missing_or_mistyped_array() {
    let dir = tmp();
    let path = dir.path().join("a.vtu");
    write_vtu(&path, &frame(10, 0.0, 7)).unwrap();
    let text = fs::read_to_string(&path).unwrap();

    let renamed = dir.path().join("renamed.vtu");
    fs::write(
        &renamed,
        text.replace(r#"Name="free_surface""#, r#"Name="other""#),
    )
    .unwrap();
    match read_vtu(&renamed).unwrap_err() {
        OutputError::MissingArray { name, path, .. } => {
            assert_eq!(name, "free_surface");
            assert_eq!(path, renamed);
        }
        e => panic!("unexpected {e}"),
    }

    // Swap the names of an Int32 and an Int64 array: the types no longer fit.
    let swapped = dir.path().join("swapped.vtu");
    let t = text
        .replace(r#"Name="id""#, r#"Name="TMP""#)
        .replace(r#"Name="particle_type""#, r#"Name="id""#)
        .replace(r#"Name="TMP""#, r#"Name="particle_type""#);
    fs::write(&swapped, t).unwrap();
    let e = read_vtu(&swapped).unwrap_err();
    assert!(matches!(e, OutputError::ArrayShape { .. }), "{e}");
    assert!(e.to_string().contains("Int32"), "{e}");
}

#[test]
fn write_vtu_rejects_inconsistent_frames() {
    let dir = tmp();
    let mut f = frame(4, 0.0, 1);
    f.velocity.pop();
    let path = dir.path().join("bad.vtu");
    let e = write_vtu(&path, &f).unwrap_err();
    match &e {
        OutputError::FrameLength {
            array,
            expected,
            actual,
            ..
        } => assert_eq!((*array, *expected, *actual), ("velocity", 4, 3)),
        e => panic!("unexpected {e}"),
    }
    assert!(!path.exists());
}

#[test]
fn pvd_lists_times_in_fixed_precision() {
    let dir = tmp();
    let path = dir.path().join(PVD_FILE);
    let mut pvd = Pvd::new(&path);
    let times = [0.0, 0.01, 0.02, 0.1 + 0.2, 1.5];
    for (k, t) in times.iter().enumerate() {
        pvd.push(*t, &vtu_name(k as u64)).unwrap();
        // Written at every push.
        assert_eq!(Pvd::read(&path).unwrap().entries().len(), k + 1);
    }
    let text = fs::read_to_string(&path).unwrap();
    for s in ["0.000000", "0.010000", "0.020000", "0.300000", "1.500000"] {
        assert!(
            text.contains(&format!("timestep=\"{s}\"")),
            "{s} missing in\n{text}"
        );
    }
    let back = Pvd::read(&path).unwrap();
    let got: Vec<f64> = back.entries().iter().map(|e| e.time).collect();
    for (g, t) in got.iter().zip(times) {
        assert!((g - t).abs() <= 0.5e-6, "{g} vs {t}");
    }
    assert_eq!(back.entries()[4].file, "particles_00004.vtu");

    // Times must increase at the written precision.
    let e = pvd.push(1.5000001, "x.vtu").unwrap_err();
    assert!(matches!(e, OutputError::PvdTimeOrder { .. }), "{e}");
    assert!(pvd.push(1.4, "x.vtu").is_err());
    assert_eq!(Pvd::read(&path).unwrap().entries().len(), 5);

    // Resume from a checkpoint taken after 3 outputs.
    let mut resumed = Pvd::read(&path).unwrap();
    resumed.truncate(3).unwrap();
    resumed.push(0.03, "particles_00003.vtu").unwrap();
    let again = Pvd::read(&path).unwrap();
    assert_eq!(again.entries().len(), 4);
    assert_eq!(again.entries()[3].file, "particles_00003.vtu");
    no_temporaries(dir.path());
}

#[test]
fn pvd_escapes_file_names_and_rejects_broken_files() {
    let dir = tmp();
    let path = dir.path().join("p.pvd");
    let mut pvd = Pvd::new(&path).with_decimals(3);
    pvd.push(0.5, "a&b \"c\".vtu").unwrap();
    let back = Pvd::read(&path).unwrap();
    assert_eq!(back.entries()[0].file, "a&b \"c\".vtu");
    assert!(fs::read_to_string(&path)
        .unwrap()
        .contains("timestep=\"0.500\""));

    let text = fs::read_to_string(&path).unwrap();
    let cut = dir.path().join("cut.pvd");
    fs::write(&cut, &text[..text.len() - 20]).unwrap();
    let e = Pvd::read(&cut).unwrap_err();
    assert!(
        e.to_string().contains("cut.pvd") && e.to_string().contains("truncated"),
        "{e}"
    );
}

// ---------------------------------------------------------------- checkpoints

fn checkpoint(step: u64) -> Checkpoint {
    let f = frame(50, 0.0, step + 11);
    let mut c = Checkpoint {
        case_fingerprint: fingerprint(b"dam-break case"),
        time: 0.1 + 0.2,
        step,
        dt: 1e-4 / 3.0,
        output_counter: 7,
        next_output_time: 0.35,
        ..Checkpoint::default()
    };
    c.set("pressure", Field::F64(f.pressure.clone()));
    c.set(
        "position",
        Field::F64(f.positions.iter().flatten().copied().collect()),
    );
    c.set("particle_type", Field::I32(f.particle_type.clone()));
    c.set("id", Field::I64(f.id.clone()));
    c.set("empty", Field::F64(vec![]));
    c
}

#[test]
fn checkpoint_round_trip_is_exact() {
    let dir = tmp();
    let c = checkpoint(120);
    let path = dir.path().join(checkpoint_name(c.step));
    c.write(&path).unwrap();
    let back = Checkpoint::read(&path).unwrap();
    assert_eq!(back, c);
    assert_eq!(back.time.to_bits(), c.time.to_bits());
    assert_eq!(back.dt.to_bits(), c.dt.to_bits());
    assert_eq!(
        bits(back.f64s("pressure").unwrap()),
        bits(c.f64s("pressure").unwrap())
    );
    assert_eq!(back.i32s("particle_type").unwrap().len(), 50);
    assert!(back.i64s("empty").is_err());
    let e = back.f64s("velocity").unwrap_err();
    assert!(
        e.to_string().contains("velocity") && e.to_string().contains("pressure"),
        "{e}"
    );
    back.check_case(fingerprint(b"dam-break case"), &path)
        .unwrap();
    let e = back
        .check_case(fingerprint(b"another case"), &path)
        .unwrap_err();
    assert!(matches!(e, CheckpointError::CaseMismatch { .. }), "{e}");
    assert!(e.to_string().contains("different case"), "{e}");
    no_temporaries(dir.path());
}

#[test]
fn checkpoint_detects_truncation_corruption_magic_and_version() {
    let c = checkpoint(3);
    let bytes = c.to_bytes();
    let p = Path::new("ck.bin");
    // Every truncation is reported as such.
    for len in 0..bytes.len() {
        match Checkpoint::from_bytes(p, &bytes[..len]) {
            Err(CheckpointError::Truncated {
                expected, actual, ..
            }) => {
                assert_eq!(actual, len as u64);
                assert!(expected > actual);
            }
            other => panic!("cut at {len}: {other:?}"),
        }
    }
    // Every single flipped byte is caught (after the magic and version, by the checksum or the
    // length check).
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x10;
        let e = Checkpoint::from_bytes(p, &b).expect_err(&format!("flip at {i} accepted"));
        match i {
            0..=7 => assert!(matches!(e, CheckpointError::BadMagic { .. }), "{i}: {e}"),
            8..=11 => assert!(matches!(e, CheckpointError::Version { .. }), "{i}: {e}"),
            _ => assert!(
                matches!(
                    e,
                    CheckpointError::Checksum { .. }
                        | CheckpointError::Truncated { .. }
                        | CheckpointError::Malformed { .. }
                ),
                "{i}: {e}"
            ),
        }
        assert!(e.to_string().contains("ck.bin"), "{e}");
    }
    // A later format version.
    let mut b = bytes.clone();
    b[8..12].copy_from_slice(&2u32.to_le_bytes());
    let e = Checkpoint::from_bytes(p, &b).unwrap_err();
    assert!(
        e.to_string().contains("format version 2") && e.to_string().contains("version 1"),
        "{e}"
    );
    // Not a checkpoint at all.
    let e = Checkpoint::from_bytes(p, b"<?xml version=\"1.0\"?>").unwrap_err();
    assert!(matches!(e, CheckpointError::BadMagic { .. }), "{e}");
    // Trailing bytes.
    let mut b = bytes.clone();
    b.push(0);
    assert!(Checkpoint::from_bytes(p, &b).is_err());
}

#[test]
fn latest_valid_skips_damaged_checkpoints() {
    let dir = tmp();
    assert!(latest_valid(dir.path()).unwrap().is_none());
    for step in [10, 20, 30] {
        write_checkpoint(dir.path(), &checkpoint(step), 2).unwrap();
    }
    let files = checkpoint_files(dir.path()).unwrap();
    assert_eq!(
        files.iter().map(|f| f.0).collect::<Vec<_>>(),
        vec![30, 20],
        "keep the newest two"
    );
    let (path, c) = latest_valid(dir.path()).unwrap().unwrap();
    assert_eq!(c.step, 30);
    assert_eq!(path, dir.path().join(checkpoint_name(30)));

    // Cut the newest short (as a power loss could): the older one is used.
    let newest = dir.path().join(checkpoint_name(30));
    let len = fs::metadata(&newest).unwrap().len();
    fs::OpenOptions::new()
        .write(true)
        .open(&newest)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let (_, c) = latest_valid(dir.path()).unwrap().unwrap();
    assert_eq!(c.step, 20);

    // Damage the other too: a clear error listing both.
    let older = dir.path().join(checkpoint_name(20));
    let mut b = fs::read(&older).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 1;
    fs::write(&older, b).unwrap();
    let e = latest_valid(dir.path()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("truncated") && msg.contains("checksum"),
        "{msg}"
    );
    assert!(
        msg.contains(&checkpoint_name(30)) && msg.contains(&checkpoint_name(20)),
        "{msg}"
    );
}

#[test]
fn write_checkpoint_drops_checkpoints_of_a_replaced_stretch() {
    let dir = tmp();
    for step in [10, 20, 30] {
        write_checkpoint(dir.path(), &checkpoint(step), 3).unwrap();
    }
    // Resumed from step 10 (say 20 and 30 were damaged): the first new checkpoint replaces them.
    write_checkpoint(dir.path(), &checkpoint(15), 2).unwrap();
    let steps: Vec<u64> = checkpoint_files(dir.path())
        .unwrap()
        .iter()
        .map(|f| f.0)
        .collect();
    assert_eq!(steps, vec![15, 10]);
    assert_eq!(latest_valid(dir.path()).unwrap().unwrap().1.step, 15);
}

// ---------------------------------------------------------------- atomic writes, CSV

#[test]
fn atomic_write_replaces_whole_files_and_leaves_no_temporary() {
    let dir = tmp();
    let path = dir.path().join("f.txt");
    write_atomic_bytes(&path, b"first").unwrap();
    write_atomic(&path, |w| w.write_all(b"second")).unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"second");
    no_temporaries(dir.path());

    // A writer that fails half-way leaves the old file and no temporary.
    let e = write_atomic(&path, |w| {
        w.write_all(b"half")?;
        Err(std::io::Error::other("disk on fire"))
    })
    .unwrap_err();
    assert!(e.to_string().contains("disk on fire"), "{e}");
    assert_eq!(fs::read(&path).unwrap(), b"second");
    no_temporaries(dir.path());

    // A folder that does not exist: an error naming the path.
    let e = write_atomic_bytes(&dir.path().join("no/such/f.txt"), b"x").unwrap_err();
    assert!(e.to_string().contains("no/such"), "{e}");
}

use std::io::Write as _;

#[test]
fn csv_history_appends_whole_lines_and_resumes() {
    let dir = tmp();
    let path = dir.path().join(STEPS_CSV);
    let header = ["step", "time", "dt", "ksp_iterations", "solver"];
    let mut h = CsvHistory::create(&path, &header).unwrap();
    let mut t = 0.0;
    for step in 1..=10i64 {
        t += 0.1; // accumulates rounding: exact comparison must still work
        h.row(&[
            step.into(),
            t.into(),
            1e-7.into(),
            (step * 3).into(),
            "cg".into(),
        ])
        .unwrap();
    }
    h.sync().unwrap();
    drop(h);
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 11);
    assert!(
        text.starts_with("step,time,dt,ksp_iterations,solver\n1,0.1,1e-7,3,cg\n"),
        "{text}"
    );
    let t5: f64 = text
        .lines()
        .nth(5)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();

    // A run killed while the disk was full left half a line.
    fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .unwrap()
        .write_all(b"11,1.1")
        .unwrap();
    let e = CsvHistory::open_append(&path, &["step", "t"]).unwrap_err();
    assert!(
        matches!(e, OutputError::CsvHeader { .. }) && e.to_string().contains("steps.csv"),
        "{e}"
    );
    let mut h = CsvHistory::open_append(&path, &header).unwrap();
    // Resume from the checkpoint at step 5: later rows go.
    assert_eq!(h.truncate_after(t5).unwrap(), 5);
    h.row(&[
        6i64.into(),
        0.6.into(),
        1e-7.into(),
        18i64.into(),
        "cg".into(),
    ])
    .unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7, "{text}");
    assert!(lines[5].starts_with("5,"), "{text}");
    assert_eq!(lines[6], "6,0.6,1e-7,18,cg");
    assert!(text.ends_with('\n'));

    // Rows must fit the header; text may not break the format.
    assert!(h.row_f64(&[1.0]).is_err());
    assert!(h
        .row(&[
            1i64.into(),
            0.7.into(),
            1.0.into(),
            1i64.into(),
            "a,b".into()
        ])
        .is_err());
    no_temporaries(dir.path());
}

// ---------------------------------------------------------------- run record

#[test]
fn run_record_round_trips_through_json() {
    let dir = tmp();
    let path = dir.path().join(RUN_JSON);
    let case = serde_json::json!({"name": "dam break", "particle_spacing": 0.01, "end_time": 0.2});
    let mut r = RunRecord::start(
        case.clone(),
        vec!["-ksp_type".into(), "cg".into()],
        "3.18.5",
    );
    r.write(&path).unwrap();
    assert_eq!(RunRecord::read(&path).unwrap().status, RunStatus::Running);
    r.steps = 1234;
    r.simulated_time = 0.2;
    r.wall_seconds = 12.5;
    r.phase_seconds.insert("pressure_solve".into(), 8.25);
    r.finish(RunStatus::Finished);
    r.write(&path).unwrap();

    let back = RunRecord::read(&path).unwrap();
    assert_eq!(back, r);
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["case"], case);
    assert_eq!(v["status"], "finished");
    assert_eq!(v["mps_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["petsc_version"], "3.18.5");
    assert_eq!(v["petsc_options"][1], "cg");
    assert!(v["host_cores"].as_u64().unwrap() >= 1);
    assert_eq!(v["phase_seconds"]["pressure_solve"], 8.25);
    for key in ["start_time", "end_time"] {
        let s = v[key].as_str().unwrap();
        // e.g. 2026-12-13T20:45:00.123Z
        assert_eq!(s.len(), 24, "{s}");
        assert!(
            s.starts_with("20") && s.ends_with('Z') && &s[10..11] == "T",
            "{s}"
        );
    }
    assert!(back.end_time.unwrap() >= back.start_time);

    fs::write(&path, "{ not json").unwrap();
    let e = RunRecord::read(&path).unwrap_err();
    assert!(e.to_string().contains("run.json"), "{e}");
}

// ---------------------------------------------------------------- output folder

#[test]
fn output_dir_is_created_and_guarded() {
    let root = tmp();
    let dir = root.path().join("a/b/out");
    prepare_output_dir(&dir, false).unwrap();
    assert!(dir.is_dir());
    // An empty (or unrelated) folder is fine to reuse.
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    prepare_output_dir(&dir, false).unwrap();

    // A run's output is there: refuse, naming the folder and the marker.
    write_vtu(&dir.join(vtu_name(0)), &frame(3, 0.0, 1)).unwrap();
    Pvd::new(&dir.join(PVD_FILE))
        .push(0.0, &vtu_name(0))
        .unwrap();
    write_checkpoint(&dir, &checkpoint(5), 2).unwrap();
    fs::write(dir.join(".particles.pvd.tmp-99-0"), "left by a killed run").unwrap();
    fs::create_dir(dir.join("particles_00001.vtu")).unwrap(); // not a file: not ours
    let e = prepare_output_dir(&dir, false).unwrap_err();
    assert!(matches!(e, OutputError::DirInUse { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("a/b/out") && msg.contains("particles.pvd") && msg.contains("--overwrite"),
        "{msg}"
    );

    // Overwrite: our files go, the user's stay; so does the folder's lock file.
    prepare_output_dir(&dir, true).unwrap();
    let mut left: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, vec![LOCK_FILE, "notes.txt", "particles_00001.vtu"]);
    prepare_output_dir(&dir, false).unwrap();

    // A checkpoint alone also marks a run.
    write_checkpoint(&dir, &checkpoint(5), 2).unwrap();
    assert!(prepare_output_dir(&dir, false).is_err());
}

/// A child spawned by another thread holds a copy of every open descriptor until its `exec`,
/// and with it the folder's lock: without a wait for such windows, about one lock in ten
/// taken right after another was refused here (CI failed on it once).
#[test]
fn lock_is_not_refused_while_another_thread_spawns_children() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::Arc;
    let root = tmp();
    let dir = root.path().join("out");
    fs::create_dir(&dir).unwrap();
    let (stop, spawned) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicUsize::new(0)),
    );
    let spawner = {
        let (stop, spawned) = (stop.clone(), spawned.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                Command::new("true").status().unwrap();
                spawned.fetch_add(1, Ordering::Relaxed);
            }
        })
    };
    // Locks are taken until 200 children have run beside them (however slow the machine
    // spawns), at least 2,000 of them, and for at most a minute.
    let start = std::time::Instant::now();
    let (mut taken, mut refused) = (0, 0);
    while (taken < 2000 || spawned.load(Ordering::Relaxed) < 200)
        && start.elapsed() < std::time::Duration::from_secs(60)
    {
        taken += 1;
        if OutputLock::acquire(&dir).is_err() {
            refused += 1;
        }
    }
    stop.store(true, Ordering::Relaxed);
    spawner.join().unwrap();
    let spawned = spawned.load(Ordering::Relaxed);
    assert!(
        spawned >= 200,
        "only {spawned} children ran beside the locks"
    );
    assert_eq!(refused, 0, "{refused} of {taken} locks refused");
}

#[test]
fn output_dir_that_cannot_be_created_or_written_is_reported() {
    let root = tmp();
    let file = root.path().join("regular_file");
    fs::write(&file, "x").unwrap();

    let e = prepare_output_dir(&file, false).unwrap_err();
    assert!(matches!(e, OutputError::NotADirectory { .. }), "{e}");
    assert!(e.to_string().contains("regular_file"), "{e}");

    // A folder below a regular file can never be created, even by root.
    let under = file.join("out");
    let e = prepare_output_dir(&under, false).unwrap_err();
    assert!(matches!(e, OutputError::CannotCreateDir { .. }), "{e}");
    assert!(e.to_string().contains("regular_file/out"), "{e}");

    // A read-only folder. Root bypasses permission bits, so check first whether they bind; if
    // not, make the folder immutable (`chattr +i`, which binds root too), and where that is not
    // supported use /proc, a folder in which nobody can create files.
    use std::os::unix::fs::PermissionsExt;
    let ro = root.path().join("read_only");
    fs::create_dir(&ro).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
    let probe = ro.join("probe");
    if fs::write(&probe, "x").is_err() {
        expect_not_writable(&ro, "read_only");
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
        return;
    }
    fs::remove_file(&probe).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    // Root: an immutable folder on the target folder's file system (tmpfs has no attributes).
    let imm =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("immutable-{}", std::process::id()));
    fs::create_dir_all(&imm).unwrap();
    let guard = Immutable::set(&imm);
    if guard.is_some() {
        expect_not_writable(&imm, "immutable");
        let e = check_writable(&imm).unwrap_err();
        assert!(e.to_string().contains("immutable"), "{e}");
        drop(guard);
    } else {
        println!("chattr +i unavailable: checking /proc as the unwritable folder");
        expect_not_writable(Path::new("/proc"), "/proc");
    }
    fs::remove_dir(&imm).unwrap();
}

fn expect_not_writable(dir: &Path, name: &str) {
    let e = prepare_output_dir(dir, false).unwrap_err();
    assert!(matches!(e, OutputError::NotWritable { .. }), "{e}");
    assert!(
        e.to_string().contains(name) && e.to_string().contains("not writable"),
        "{e}"
    );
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

// ---------------------------------------------------------------- pyvista and VTK

/// Writes a small run's worth of frames, the `.pvd` and the sidecar the Python check compares
/// with; returns the folder.
fn write_run(dir: &Path, counts: &[usize], times: &[f64]) -> PathBuf {
    prepare_output_dir(dir, false).unwrap();
    let mut pvd = Pvd::new(&dir.join(PVD_FILE));
    let mut files = Vec::new();
    let mut pressures = Vec::new();
    for (k, (&n, &t)) in counts.iter().zip(times).enumerate() {
        let f = frame(n, t, 100 + k as u64);
        let name = vtu_name(k as u64);
        write_vtu(&dir.join(&name), &f).unwrap();
        pvd.push(t, &name).unwrap();
        files.push(name);
        pressures.push(f.pressure.clone());
    }
    let expected = serde_json::json!({
        "times": times, "files": files, "n_points": counts, "pressure": pressures,
    });
    let sidecar = dir.join("expected.json");
    fs::write(&sidecar, serde_json::to_string(&expected).unwrap()).unwrap();
    sidecar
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

fn check_frames(python: &Path, dir: &Path, sidecar: &Path) -> std::process::Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/check_frames.py");
    Command::new(python)
        .arg(script)
        .arg(dir)
        .arg("--expected")
        .arg(sidecar)
        .output()
        .expect("run the Python check")
}

#[test]
fn pyvista_and_vtk_read_the_frames() {
    let Some(py) = python() else { return };
    let root = tmp();
    let dir = root.path().join("run");
    // 4096 points hit vtkio's exact-block case; the last frame has lost particles.
    let sidecar = write_run(&dir, &[5, 4096, 300, 298], &[0.0, 0.05, 0.1, 0.15]);
    let out = check_frames(&py, &dir, &sidecar);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "check_frames failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("check_frames: OK: 4 frames"), "{stdout}");
    println!("{stdout}");
}

#[test]
fn python_check_fails_on_wrong_pressures() {
    let Some(py) = python() else { return };
    let root = tmp();
    let dir = root.path().join("run");
    let sidecar = write_run(&dir, &[20, 20], &[0.0, 0.1]);
    // Claim one pressure differs in its last bit: the check must notice.
    let mut v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&sidecar).unwrap()).unwrap();
    let p = v["pressure"][1][7].as_f64().unwrap();
    v["pressure"][1][7] = serde_json::json!(f64::from_bits(p.to_bits() + 1));
    fs::write(&sidecar, v.to_string()).unwrap();
    let out = check_frames(&py, &dir, &sidecar);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("pressures differ"), "{stderr}");
}

// ---------------------------------------------------------------- killed runs

/// The writer that `sigkill_leaves_only_complete_files` kills: it writes a run's files in a loop
/// (at most 30 s) into `MPS_OUTPUT_CHILD_DIR`. Not a test of its own.
#[test]
#[ignore = "helper process of sigkill_leaves_only_complete_files"]
fn child_writer_for_sigkill() {
    let Some(dir) = std::env::var_os("MPS_OUTPUT_CHILD_DIR") else {
        return;
    };
    let dir = PathBuf::from(dir);
    prepare_output_dir(&dir, true).unwrap();
    let mut record = RunRecord::start(serde_json::json!({"case": "kill"}), vec![], "3.18.5");
    record.write(&dir.join(RUN_JSON)).unwrap();
    let mut pvd = Pvd::new(&dir.join(PVD_FILE));
    let mut steps = CsvHistory::create(&dir.join(STEPS_CSV), &["step", "time"]).unwrap();
    let start = std::time::Instant::now();
    let mut step = 0u64;
    while start.elapsed().as_secs() < 30 {
        step += 1;
        let t = step as f64 * 1e-3;
        steps
            .row(&[step.try_into().map(CsvValue::Int).unwrap(), t.into()])
            .unwrap();
        if step % 5 == 0 {
            let k = step / 5 - 1;
            let name = vtu_name(k);
            write_vtu(&dir.join(&name), &frame(20_000, t, step)).unwrap();
            pvd.push(t, &name).unwrap();
            let mut c = checkpoint(step);
            c.time = t;
            write_checkpoint(&dir, &c, 2).unwrap();
            record.steps = step;
            record.write(&dir.join(RUN_JSON)).unwrap();
        }
    }
}

#[test]
fn sigkill_leaves_only_complete_files() {
    let root = tmp();
    let exe = std::env::current_exe().unwrap();
    for (k, delay_ms) in [150u64, 400, 900].into_iter().enumerate() {
        let dir = root.path().join(format!("run{k}"));
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "child_writer_for_sigkill",
                "--ignored",
                "--test-threads=1",
            ])
            .env("MPS_OUTPUT_CHILD_DIR", &dir)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Kill only once the writer is under way (the test harness takes a moment to start).
        let started = std::time::Instant::now();
        while !dir.join(PVD_FILE).exists() && started.elapsed().as_secs() < 20 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let s = verify_output_dir(&dir)
            .unwrap_or_else(|e| panic!("after a kill at {delay_ms} ms: {e}"));
        assert!(s.run_record, "{s:?}");
        // Every listed frame parsed; a frame may exist that the pvd does not list yet.
        assert!(
            s.vtu_files >= s.pvd_entries && s.vtu_files <= s.pvd_entries + 1,
            "{s:?}"
        );
        if let Some((_, c)) = latest_valid(&dir).unwrap() {
            assert_eq!(Some(&c.step), s.checkpoint_steps.first());
            assert!(s.step_rows as u64 >= c.step, "{s:?}");
        }
        println!("killed after {delay_ms} ms: {s:?}");
    }
}

#[test]
fn verify_output_dir_finds_damaged_files() {
    let root = tmp();
    let dir = root.path().join("run");
    write_run(&dir, &[10, 10], &[0.0, 0.1]);
    let mut h = CsvHistory::create(&dir.join(STEPS_CSV), &["step", "time"]).unwrap();
    h.row_f64(&[1.0, 0.1]).unwrap();
    write_checkpoint(&dir, &checkpoint(1), 2).unwrap();
    fs::write(dir.join(".particles_00002.vtu.tmp-1-0"), "half a file").unwrap();
    let s = verify_output_dir(&dir).unwrap();
    assert_eq!((s.pvd_entries, s.vtu_files, s.step_rows), (2, 2, 1));
    assert_eq!(s.checkpoint_steps, vec![1]);

    // A cut particle file under its real name (which atomic writes never leave) is found.
    let f = dir.join(vtu_name(1));
    let bytes = fs::read(&f).unwrap();
    fs::write(&f, &bytes[..bytes.len() / 2]).unwrap();
    let e = verify_output_dir(&dir).unwrap_err();
    assert!(e.to_string().contains("particles_00001.vtu"), "{e}");
    fs::write(&f, &bytes).unwrap();

    // A half-written history line.
    fs::OpenOptions::new()
        .append(true)
        .open(dir.join(STEPS_CSV))
        .unwrap()
        .write_all(b"2,")
        .unwrap();
    let e = verify_output_dir(&dir).unwrap_err();
    assert!(e.to_string().contains("steps.csv` line 3"), "{e}");
}
