//! Bad case files: every error names the file, the key, the value and what is allowed, exits
//! with status 2, and writes nothing.

use std::path::PathBuf;
use std::process::Command;

const MPS: &str = env!("CARGO_BIN_EXE_mps");

const GOOD: &str = r#"
[case]
dimension = 2
[geometry]
tank = [0.4, 0.3]
fluid = [0.1, 0.2]
[numerics]
l0 = 0.01
courant = 0.1
[numerics.radius]
laplacian = 2.0
[run]
end_time = 0.01
"#;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-case-errors-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `mps run` on `text` (written to `bad.toml`) and returns stderr, checking exit status 2
/// and that no output folder appeared.
fn refused(name: &str, text: &str) -> String {
    refused_with(name, text, &[])
}

/// [`refused`] with more arguments, which `mps run` and `mps check` share; `mps check` must
/// refuse the case too, and nothing may be written beside the case file.
fn refused_with(name: &str, text: &str, args: &[&str]) -> String {
    let dir = temp_dir(name);
    let case = dir.join("bad.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(MPS)
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .args(args)
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
    assert!(!out.exists(), "{name}: an output folder was written");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "{name}: something was written beside the case"
    );
    assert!(
        stderr.contains("bad.toml"),
        "{name}: no file named: {stderr}"
    );
    let check = Command::new(MPS)
        .arg("check")
        .arg(&case)
        .args(args)
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(2), "{name}: mps check took it");
    stderr
}

fn with(replace: &str, by: &str) -> String {
    assert!(GOOD.contains(replace), "{replace}");
    GOOD.replacen(replace, by, 1)
}

/// Runs `mps check` on `text` written to `file` and returns its output, checking it succeeded.
fn accepted(name: &str, file: &str, text: &str) -> String {
    let case = temp_dir(name).join(file);
    std::fs::write(&case, text).unwrap();
    let o = Command::new(MPS).arg("check").arg(&case).output().unwrap();
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_good_case_is_accepted() {
    let s = accepted("good", "good.toml", GOOD);
    assert!(s.contains("200 fluid"), "{s}");
    assert!(
        s.contains("memory: about 40.4 MB at the peak (estimated; "),
        "{s}"
    );
}

#[test]
fn an_unknown_key_names_the_nearest_valid_one() {
    let e = refused("unknown", &with("courant = 0.1", "courrant = 0.1"));
    assert!(e.contains("numerics.courrant"), "{e}");
    assert!(e.contains("did you mean `numerics.courant`"), "{e}");
    let e = refused("unknown-table", &with("[run]", "[runn]"));
    assert!(e.contains("runn"), "{e}");
}

#[test]
fn unknown_keys_deep_in_tables_and_in_arrays_of_tables_are_named_with_their_table() {
    let e = refused(
        "unknown-ppe",
        &with("[run]", "[numerics.ppe]\ngama = 0.01\n[run]"),
    );
    assert!(e.contains("unknown key `numerics.ppe.gama`"), "{e}");
    assert!(e.contains("did you mean `numerics.ppe.gamma`?"), "{e}");
    assert!(
        e.contains(
            "`numerics.ppe` holds: source, relaxation, compressibility, gamma, \
             divergence_time, relaxation_time, smooth_divergence, clamp_negative, \
             cluster_guard, surface_mirror"
        ),
        "{e}"
    );
    let probes = "[[probes]]\nposition = [0.0, 0.1]\n[[probes]]\nposition = [0.0, 0.1]\n";
    let e = refused(
        "unknown-probe",
        &format!("{GOOD}{probes}kindd = \"wall\"\n"),
    );
    assert!(e.contains("unknown key `probes[1].kindd`"), "{e}");
    assert!(e.contains("did you mean `probes[1].kind`?"), "{e}");
    assert!(e.contains("`probes[1]` holds: name, position, kind"), "{e}");
    let e = refused("unknown-top", &with("[run]", "[runn]"));
    assert!(
        e.contains("did you mean `run`?")
            && e.contains("the top level holds: case, geometry, physics, numerics, run, probes"),
        "{e}"
    );
    // Nothing near: no suggestion, but the keys of the table.
    let e = refused("unknown-far", &with("courant = 0.1", "wall_layers = 3"));
    assert!(e.contains("unknown key `numerics.wall_layers`;"), "{e}");
    assert!(!e.contains("did you mean"), "{e}");
}

#[test]
fn a_missing_table_is_named() {
    for (name, table, what) in [
        (
            "no-case",
            "[case]\ndimension = 2\n",
            "`case`: a table with `dimension`",
        ),
        (
            "no-geometry",
            "[geometry]\ntank = [0.4, 0.3]\nfluid = [0.1, 0.2]\n",
            "`geometry`: a table with `tank` and `fluid`",
        ),
        (
            "no-run",
            "[run]\nend_time = 0.01\n",
            "`run`: a table with `end_time`",
        ),
    ] {
        let e = refused(name, &with(table, ""));
        assert!(e.contains(&format!("missing key {what}")), "{name}: {e}");
    }
}

#[test]
fn a_missing_key_is_named() {
    let e = refused("missing", &with("l0 = 0.01\n", ""));
    assert!(e.contains("missing key `numerics.l0`"), "{e}");
    let e = refused("missing-end", &with("end_time = 0.01\n", ""));
    assert!(e.contains("run.end_time"), "{e}");
}

#[test]
fn a_wrong_type_is_named_with_its_value() {
    let e = refused("type", &with("l0 = 0.01", "l0 = \"small\""));
    assert!(
        e.contains("numerics.l0") && e.contains("\"small\"") && e.contains("a number"),
        "{e}"
    );
    let e = refused("type-dim", &with("dimension = 2", "dimension = 2.5"));
    assert!(e.contains("case.dimension") && e.contains("2.5"), "{e}");
    let probe = "[[probes]]\nposition = [0.0, 0.1]\nkind = 3\n";
    for (name, text, said) in [
        (
            "type-bool",
            with("courant = 0.1", "courant = 0.1\nradius_reduction = 1"),
            "key `numerics.radius_reduction` = 1: true or false",
        ),
        (
            "type-element",
            with("tank = [0.4, 0.3]", "tank = [0.4, \"high\"]"),
            "key `geometry.tank[1]` = \"high\": a number",
        ),
        (
            "type-array",
            with("tank = [0.4, 0.3]", "tank = 0.4"),
            "key `geometry.tank` = 0.4: an array",
        ),
        (
            "type-table",
            with("courant = 0.1", "courant = 0.1\ncollision = 2"),
            "key `numerics.collision` = 2: a table",
        ),
        (
            "type-choice",
            format!("{GOOD}{probe}"),
            "key `probes[0].kind` = 3: one of \"wall\", \"fluid\"",
        ),
        (
            "unknown-choice",
            with("courant = 0.1", "weight = \"gaussian\""),
            "key `numerics.weight` = \"gaussian\": one of \"standard\", \"log\", \"kondo-koshizuka\"",
        ),
    ] {
        let e = refused(name, &text);
        assert!(e.contains(said), "{name}: {e}");
    }
}

#[test]
fn values_out_of_range_are_refused_with_what_is_allowed() {
    let cases = [
        ("l0", "l0 = 0.01", "l0 = -0.01", "numerics.l0", "> 0"),
        ("l0-zero", "l0 = 0.01", "l0 = 0", "numerics.l0", "> 0"),
        (
            "radius",
            "laplacian = 2.0",
            "laplacian = 0.5",
            "numerics.radius.laplacian",
            "at least 1.0",
        ),
        (
            "beta",
            "courant = 0.1",
            "courant = 0.1\nbeta = 1.2",
            "numerics.beta",
            "between 0 and 1",
        ),
        (
            "beta-zero",
            "courant = 0.1",
            "courant = 0.1\nbeta = 0",
            "numerics.beta",
            "between 0 and 1",
        ),
        (
            "courant",
            "courant = 0.1",
            "courant = 0",
            "numerics.courant",
            "> 0",
        ),
        (
            "gamma",
            "[run]",
            "[numerics.ppe]\ngamma = 3\n[run]",
            "numerics.ppe.gamma` = 3:",
            "from 0 to 1",
        ),
        (
            "renamed-source",
            "[run]",
            "[numerics.ppe]\nsource = \"kondo-koshizuka\"\n[run]",
            "numerics.ppe.source` = \"kondo-koshizuka\":",
            "`tanaka-masunaga`",
        ),
        (
            "relaxation-time",
            "[run]",
            "[numerics.ppe]\nrelaxation_time = 0\n[run]",
            "numerics.ppe.relaxation_time` = 0:",
            "> 0 and at most 1e3",
        ),
        (
            "shifting",
            "courant = 0.1",
            "courant = 0.1\nshifting = -1",
            "numerics.shifting` = -1:",
            "≥ 0 and at most 1",
        ),
        (
            "shifting-time",
            "courant = 0.1",
            "courant = 0.1\nshifting_time = -1",
            "numerics.shifting_time` = -1:",
            "> 0 and at most 1e3, or 0 (off",
        ),
        (
            "method",
            "courant = 0.1",
            "courant = 0.1\nmethod = \"stable\"",
            "numerics.method",
            "stabilised",
        ),
        (
            "outside",
            "fluid = [0.1, 0.2]",
            "fluid = [0.5, 0.2]",
            "geometry.fluid",
            "inside the tank",
        ),
        (
            "overlap",
            "fluid = [0.1, 0.2]",
            "fluid = [0.1, 0.2]\nfluid_origin = [0.35, 0.0]",
            "geometry.fluid",
            "overlap the walls",
        ),
    ];
    for (name, from, to, key, allowed) in cases {
        let e = refused(name, &with(from, to));
        assert!(e.contains(key), "{name}: key not named: {e}");
        assert!(e.contains(allowed), "{name}: allowed values not said: {e}");
        let value = to
            .rsplit('=')
            .next()
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .trim();
        assert!(e.contains(value), "{name}: value {value} not shown: {e}");
    }
}

#[test]
fn a_missing_file_and_bad_toml_are_reported() {
    let o = Command::new(MPS)
        .args(["check", "/nonexistent/case.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/case.toml"));
    let e = refused("syntax", "[case\ndimension = 2");
    assert!(e.contains("not valid TOML"), "{e}");
}

#[test]
fn the_resolved_case_reads_back_to_itself() {
    for file in ["dam_break_paper", "hydrostatic_2d", "dam_break_3d"] {
        let path = PathBuf::from(format!("cases/{file}.toml"));
        let mut case = mps::case::Case::from_file(&path).unwrap();
        let again = mps::case::Case::from_toml(&case.to_toml(), &path).unwrap();
        assert_eq!(case, again, "{file}");
        // The variants' changes are written too.
        case.set_radius_reduction(false);
        let again = mps::case::Case::from_toml(&case.to_toml(), &path).unwrap();
        assert_eq!(case, again, "{file} without the reduction");
    }
}

/// GOOD at l0 = 0.012 m, its tank made a whole number of spacings.
fn at_l0_012(fluid: &str) -> String {
    with("l0 = 0.01", "l0 = 0.012")
        .replacen("tank = [0.4, 0.3]", "tank = [0.96, 0.72]", 1)
        .replacen("fluid = [0.1, 0.2]", fluid, 1)
}

#[test]
fn lengths_off_the_lattice_are_refused_with_the_nearest_valid_ones() {
    let e = refused("off-fluid", &at_l0_012("fluid = [0.33, 0.65]"));
    assert!(e.contains("key `geometry.fluid` = [0.33, 0.65]"), "{e}");
    assert!(e.contains("whole multiples of l0 = 0.012 m"), "{e}");
    assert!(
        e.contains("0.324 or 0.336 for 0.33; 0.648 or 0.66 for 0.65"),
        "{e}"
    );
    let e = refused("off-tank", &with("l0 = 0.01", "l0 = 0.012"));
    assert!(
        e.contains("geometry.tank") && e.contains("0.396 or 0.408 for 0.4"),
        "{e}"
    );
    let e = refused(
        "off-origin",
        &with(
            "fluid = [0.1, 0.2]",
            "fluid = [0.1, 0.2]\nfluid_origin = [0.005, 0]",
        ),
    );
    assert!(
        e.contains("geometry.fluid_origin") && e.contains("0 or 0.01 for 0.005"),
        "{e}"
    );
    // Within round-off (0.1 + 0.2 is 0.30000000000000004) a length is a whole multiple.
    accepted(
        "round-off",
        "round.toml",
        &with("tank = [0.4, 0.3]", "tank = [0.4, 0.30000000000000004]"),
    );
}

#[test]
fn a_case_without_fluid_is_refused() {
    for (name, from, to, said) in [
        (
            "huge-tank",
            "tank = [0.4, 0.3]",
            "tank = [1e308, 0.3]",
            "key `geometry.tank` = [1e308, 0.3]: an array of 2 numbers, each > 0 and at most 1e6",
        ),
        (
            "tiny-l0",
            "l0 = 0.01",
            "l0 = 1e-308",
            "key `numerics.l0` = 1e-308: a spacing in metres, > 0: at least 1e-9",
        ),
        (
            "thin-fluid",
            "fluid = [0.1, 0.2]",
            "fluid = [1e-12, 0.2]",
            "at least one spacing l0 = 0.01 m in every direction",
        ),
    ] {
        let e = refused(name, &with(from, to));
        assert!(e.contains(said), "{name}: {e}");
    }
}

#[test]
fn probe_names_are_safe_csv_columns_and_unique() {
    let probe = |name: &str| format!("[[probes]]\nname = {name}\nposition = [0.0, 0.1]\n");
    for (k, name) in [
        r#""a,b""#,
        r#""say \"p\"""#,
        r#""two\nlines""#,
        r#""""#,
        r#""time""#,
    ]
    .into_iter()
    .enumerate()
    {
        let e = refused(
            &format!("probe-name-{k}"),
            &format!("{GOOD}{}", probe(name)),
        );
        assert!(e.contains("key `probes[0].name`"), "{name}: {e}");
    }
    let e = refused(
        "probe-twice",
        &format!("{GOOD}{}{}", probe("\"p\""), probe("\"p\"")),
    );
    assert!(
        e.contains("key `probes[1].name` = \"p\"") && e.contains("no other probe"),
        "{e}"
    );
    // The second probe's default name, probe2, is the first one's.
    let unnamed = "[[probes]]\nposition = [0.0, 0.1]\n";
    let e = refused(
        "probe-default",
        &format!("{GOOD}{}{unnamed}", probe("\"probe2\"")),
    );
    assert!(e.contains("key `probes[1].name` = \"probe2\""), "{e}");
}

#[test]
fn extreme_physics_is_refused_before_the_first_step() {
    for (name, from, to, said) in [
        (
            "viscosity",
            "[run]",
            "[physics]\nviscosity = 1e308\n[run]",
            "key `physics.viscosity` = 1e308: a kinematic viscosity in m²/s, from 0 to 100",
        ),
        (
            "density",
            "[run]",
            "[physics]\ndensity = 1e308\n[run]",
            "key `physics.density` = 1e308: a density in kg/m³, from 1 to 1e5",
        ),
        (
            "gravity",
            "[run]",
            "[physics]\ngravity = [0, -1e300]\n[run]",
            "key `physics.gravity` = [0, -1e300]: an array of 2 numbers, in m/s², each at most 1e4",
        ),
        (
            "dt_max",
            "courant = 0.1",
            "dt_max = 1e-308",
            "key `numerics.dt_max` = 1e-308: a value for which the run to t = 0.01 s \
             (run.end_time) takes at most 1e9 steps: the cap numerics.dt_max gives Δt = 1e-308 s",
        ),
        (
            "courant",
            "courant = 0.1",
            "courant = 1e-308",
            "key `numerics.courant` = 1e-308: a value for which the run",
        ),
        // Within its range, a viscosity whose limit Δt ≤ k l0²/ν = 2e-7 s is too small for
        // the end time.
        (
            "viscous-limit",
            "end_time = 0.01",
            "end_time = 1000\n[physics]\nviscosity = 100",
            "key `physics.viscosity` = 100: a value for which the run to t = 1000 s \
             (run.end_time) takes at most 1e9 steps: the viscous limit",
        ),
    ] {
        let e = refused(name, &with(from, to));
        assert!(e.contains(said), "{name}: {e}");
    }
}

#[test]
fn a_case_name_is_a_safe_file_name() {
    for (k, name) in [r#""../../x""#, r#""/tmp/x""#, r#"".hidden""#, r#""a b""#]
        .into_iter()
        .enumerate()
    {
        // Without --out, the name would be the folder under out/.
        let dir = temp_dir(&format!("name-{k}"));
        let case = dir.join("bad.toml");
        std::fs::write(&case, with("[case]", &format!("[case]\nname = {name}"))).unwrap();
        let o = Command::new(MPS)
            .args(["run", "bad.toml", "-q"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains("key `case.name`"), "{name}: {e}");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "{name}");
    }
    // The default, the file's stem, is made safe.
    let s = accepted("name-stem", "my case (2).toml", GOOD);
    assert!(s.contains("case: my_case__2_ (2D)"), "{s}");
}

#[test]
fn a_case_too_large_for_the_machine_is_refused_from_its_counts() {
    let started = std::time::Instant::now();
    // 1e12 cells of the grid around 1.2e7 particles: refused without walking the lattice.
    let e = refused("wide-tank", &with("tank = [0.4, 0.3]", "tank = [1e4, 1e4]"));
    assert!(
        e.contains("geometry.tank") && e.contains("1.000e12 cells for 12000232 particles"),
        "{e}"
    );
    // 2e10 particles: more than --max-particles, with the estimate.
    let e = refused("fine-l0", &with("l0 = 0.01", "l0 = 1e-6"));
    assert!(
        e.contains("the case makes 2.000e10 particles (2.000e10 fluid,")
            && e.contains("TB of memory at the peak (estimated)")
            && e.contains("more than --max-particles 20000000"),
        "{e}"
    );
    // Allowed that many, more memory than the machine has.
    let e = refused_with(
        "fine-l0-allowed",
        &with("l0 = 0.01", "l0 = 1e-6"),
        &["--max-particles", "1e12"],
    );
    assert!(
        e.contains("of memory this machine has available (MemAvailable)"),
        "{e}"
    );
    assert!(
        started.elapsed().as_secs() < 60,
        "the checks walked the lattice"
    );
    // The limit is a whole number.
    let o = Command::new(MPS)
        .args([
            "check",
            "cases/hydrostatic_2d.toml",
            "--max-particles",
            "2.5",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // A limit below the case's count refuses it.
    let e = refused_with("limit", GOOD, &["--max-particles", "600"]);
    assert!(
        e.contains("632 particles (200 fluid, 208 wall, 224 dummy)"),
        "{e}"
    );
}

#[test]
fn an_end_time_the_run_reaches_in_no_step_is_refused() {
    let e = refused("end-file", &with("end_time = 0.01", "end_time = 1e-300"));
    assert!(
        e.contains("key `run.end_time` = 1e-300") && e.contains("the run would take no step"),
        "{e}"
    );
    let dir = temp_dir("end-option");
    let case = dir.join("good.toml");
    std::fs::write(&case, GOOD).unwrap();
    for args in [&["--end-time", "1e-300"][..], &["--end-time=-1"]] {
        let o = Command::new(MPS)
            .arg("run")
            .arg(&case)
            .args(["--out", dir.join("out").to_str().unwrap(), "-q"])
            .args(args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains("command line: key `--end-time`"), "{e}");
        assert!(!dir.join("out").exists());
    }
}
