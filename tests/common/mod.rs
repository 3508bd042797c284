//! What the command-line tests share: running `mps`, and a fresh folder per test.

// Each test binary compiles this module and uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

/// The binary under test.
pub const MPS: &str = env!("CARGO_BIN_EXE_mps");

/// A small dam break: a 0.2 m x 0.4 m column (10 x 20 particles at l0 = 0.02 m) in a 0.8 m x
/// 0.6 m tank, to 0.2 s (about 700 steps, a second or two), with a wall probe under the column
/// and a fluid one in it.
pub const SMALL_DAM_BREAK: &str = r#"
[case]
name = "small_dam_break"
dimension = 2

[geometry]
tank = [0.8, 0.6]
fluid = [0.2, 0.4]

[numerics]
l0 = 0.02
weight = "log"

[numerics.ppe]
source = "tanaka-masunaga"

[run]
end_time = 0.2
output_interval = 0.02

[[probes]]
name = "probe1"
position = [-0.01, 0.01]
kind = "wall"

[[probes]]
name = "fluid1"
position = [0.1, 0.01]
kind = "fluid"
"#;

/// `text` with `from` replaced by `to`, which must be there.
#[track_caller]
pub fn with(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no `{from}` in the text");
    text.replacen(from, to, 1)
}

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

/// The fields of a CSV line (RFC 4180 quoting: `"a, b"`, `""` for a quote).
pub fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// Rows of a CSV file: the header's names, then every row with as many fields.
pub fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = t.lines();
    let header = fields(lines.next().unwrap());
    let rows: Vec<Vec<String>> = lines.map(fields).collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{} row {}", path.display(), i + 1);
    }
    (header, rows)
}

/// Whether the tests run strictly, as in CI: `make test` sets `MPS_REQUIRE_TOOLS=1` (so CI,
/// which runs `make test`, is strict whatever its own environment says), and a set `CI` (not
/// empty, `0` or `false`) counts too.
pub fn in_ci() -> bool {
    let set =
        |name: &str| std::env::var(name).is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
    set("MPS_REQUIRE_TOOLS") || set("CI")
}

/// Called where a test finds a tool it needs missing (`MPS_PYTHON`, `povray`, `mpirun`):
/// outside CI the part of the test that needs it is skipped, with a line saying so; in CI
/// (see [`in_ci`]), where `make test` installs every tool, the test fails instead, so that a
/// green CI never hides a check that did not run.
#[track_caller]
pub fn missing_tool(what: &str) {
    assert!(
        !in_ci(),
        "{what}: missing, and CI is set (make test installs it; CI must run every check)"
    );
    println!("skipped: {what}");
}

/// Whether `program --version` runs and succeeds; if not, [`missing_tool`] with `what` (so in
/// CI the test fails there).
#[track_caller]
pub fn tool_found(program: &str, what: &str) -> bool {
    let found = Command::new(program)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        missing_tool(what);
    }
    found
}

/// Data rows of `dir/steps.csv` so far (0 before it exists).
pub fn step_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("steps.csv"))
        .map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Waits until `cond` holds (polling every 2 ms), or panics after 60 s or when the child exits
/// first.
pub fn wait_for(child: &mut Child, what: &str, cond: impl Fn() -> bool) {
    let start = Instant::now();
    while !cond() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("mps exited ({status}) before {what}");
        }
        assert!(start.elapsed() < Duration::from_secs(60), "timeout: {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Sends the signal named `signal` (`INT`, `TERM`, ...) to the child.
pub fn send_signal(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success(), "kill -s {signal} failed");
}

/// How far where MPS puts the free surface moves [`hydrostatic_ratio`] over the lower half of
/// still water h deep: p = 0 at the surface particles' centres, half a spacing below the
/// water's top, takes ρ g l0/2 off every particle's ρ g (h − y), and over y in [0, h/2] that is
/// (l0/2)(h/2) / (3h²/8) = (2/3) l0/h of the sum.
pub fn surface_offset_share(l0: f64, h: f64) -> f64 {
    2.0 * l0 / (3.0 * h)
}

/// Still water's pressure against ρ g (h − y) (water, g = 9.81 m/s²), `h` its depth: over the
/// particle files of the last `window` seconds of the run in `out`, for the fluid in the lower
/// half, the ratio of the sums, so that the deepest particles (largest pressure, least relative
/// noise) weigh most. Also the number of files.
pub fn hydrostatic_ratio(out: &Path, h: f64, window: f64) -> (f64, usize) {
    use mps::output::{read_vtu, Pvd, FLUID};
    let (rho, g) = (1000.0, 9.81);
    let pvd = Pvd::read(&out.join("particles.pvd")).unwrap();
    let end = pvd.entries().last().unwrap().time;
    let (mut num, mut den, mut frames) = (0.0, 0.0, 0);
    for e in pvd
        .entries()
        .iter()
        .filter(|e| e.time >= end - window + 1e-9)
    {
        let f = read_vtu(&out.join(&e.file)).unwrap();
        for ((p, &t), &pr) in f.positions.iter().zip(&f.particle_type).zip(&f.pressure) {
            if t == FLUID && p[1] < h / 2.0 {
                num += pr;
                den += rho * g * (h - p[1]);
            }
        }
        frames += 1;
    }
    (num / den, frames)
}
