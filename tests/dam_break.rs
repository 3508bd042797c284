//! The solver's physics, end to end through `mps run` with PETSc: the hydrostatic tank, the
//! paper's dam break in all six variants against Martin & Moyce (1952), and the 3D dam break
//! against the 2D one.
//!
//! Each run is a subprocess (PETSc is initialised once per process; tests are threads), so the
//! test harness runs two of them at a time on a two-core machine.

mod common;

use common::csv;
use mps::output::{read_vtu, Pvd, FLUID};
use mps::study::pressure::{mean_nearest_neighbour, nonpositive_share, peak_mean};
use mps::study::validation::front_rms_error;
use std::path::{Path, PathBuf};
use std::process::Command;

const MPS: &str = env!("CARGO_BIN_EXE_mps");

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("dam-break-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `mps run` and returns its output folder; panics with stderr on failure.
fn run(name: &str, args: &[&str]) -> PathBuf {
    let dir = out_dir(name);
    let o = Command::new(MPS)
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&dir)
        .arg("-q")
        .env_remove("PETSC_OPTIONS")
        .output()
        .expect("run mps");
    assert!(
        o.status.success(),
        "{name}: mps run failed ({}): {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    dir
}

/// (T, Z) of `front.csv`.
fn front(dir: &Path) -> Vec<(f64, f64)> {
    let (h, rows) = csv(&dir.join("front.csv"));
    assert_eq!(h, ["time", "x_front", "T", "Z"]);
    rows.iter()
        .map(|r| (r[2].parse().unwrap(), r[3].parse().unwrap()))
        .collect()
}

/// x_front at simulated time `t` (the first row at or after it).
fn front_at(dir: &Path, t: f64) -> f64 {
    let (_, rows) = csv(&dir.join("front.csv"));
    rows.iter()
        .find(|r| r[0].parse::<f64>().unwrap() >= t - 1e-9)
        .map(|r| r[1].parse().unwrap())
        .expect("the run reached t")
}

/// Every step's KSP converged.
fn assert_all_converged(dir: &Path) {
    let (h, rows) = csv(&dir.join("steps.csv"));
    let k = h.iter().position(|c| c == "ksp_reason").unwrap();
    assert!(!rows.is_empty());
    for r in &rows {
        assert!(
            r[k].starts_with("CONVERGED") || r[k] == "EMPTY",
            "step {}: {}",
            r[0],
            r[k]
        );
    }
}

/// No fluid particle went through a wall or the floor. In every particle file, below the walls'
/// tops, a fluid particle is within the wall particles' layers (`wall` m thick: at the impact on
/// the downstream wall a particle can be pressed for a moment as deep as the first wall
/// particle's centre, half a spacing into the wall; beyond the layers it would be through);
/// above the tops the tank is open, and a particle that flies over a wall spills out and leaves
/// the run, which is not a loss through a wall. In the last file every fluid particle is back
/// inside the inner faces, to half a spacing (a particle's centre sits l0/2 from a face when it
/// touches it). Returns the deepest penetration past an inner face, m.
fn assert_none_lost(dir: &Path, tank: &[f64], l0: f64, wall: f64) -> f64 {
    assert_none_lost_to(dir, tank, wall, 0.5 * l0)
}

/// [`assert_none_lost`] with the last file's margin `last` instead of half a spacing.
fn assert_none_lost_to(dir: &Path, tank: &[f64], wall: f64, last: f64) -> f64 {
    let pvd = Pvd::read(&dir.join("particles.pvd")).unwrap();
    assert!(pvd.entries().len() > 10);
    let mut deepest: f64 = 0.0;
    let final_file = pvd.entries().len() - 1;
    for (k, e) in pvd.entries().iter().enumerate() {
        let f = read_vtu(&dir.join(&e.file)).unwrap();
        let margin = if k == final_file { last } else { wall };
        for (p, &t) in f.positions.iter().zip(&f.particle_type) {
            if t != FLUID {
                continue;
            }
            assert!(p.iter().all(|c| c.is_finite()));
            let mut past: f64 = -p[1];
            for d in [0, 2].into_iter().filter(|&d| d < tank.len()) {
                past = past.max(-p[d]).max(p[d] - tank[d]);
            }
            // Within the wall's thickness of its top, a particle may be passing over its corner
            // (the run-up of the stabilised runs reaches the top by t = 1 s): spilling, not lost.
            let over_the_top = p[1] > tank[1] - wall;
            if !over_the_top {
                deepest = deepest.max(past);
            }
            assert!(
                p[1] > -margin && (over_the_top || past < margin),
                "{}: t = {}: fluid particle at {p:?}, {past} m past an inner face",
                dir.display(),
                e.time
            );
        }
        assert!(f.pressure.iter().all(|p| p.is_finite()));
    }
    deepest
}

const PAPER: &str = "cases/dam_break_paper.toml";
const PAPER_TANK: [f64; 2] = [1.296, 0.972];
const L0: f64 = 0.012;

/// How deep a particle may end up in a wall at t = 1 s: half a spacing with the case's method.
const WALL_DEPTH: f64 = 0.5 * L0;
/// The paper's method leaves particles pressed about a spacing into a wall at t = 1 s (its
/// pressure is mostly holes); within the wall's two layers, so not lost.
const PAPER_METHOD_WALL_DEPTH: f64 = 2.0 * L0;

/// One of the paper's six variants to t = 1.0 s with the case's method (`extra` adds options),
/// no particle deeper than `wall_depth` into a wall at the end; returns the RMS front error (as
/// is, shifted) and the run's folder.
fn variant_with(
    weight: &str,
    reduction: bool,
    extra: &[&str],
    wall_depth: f64,
) -> (f64, f64, PathBuf) {
    let name = format!(
        "{weight}{}{}",
        if reduction { "" } else { "-noreduction" },
        extra.join("").replace(['-', '=', '.'], "")
    );
    let mut args = vec![PAPER, "--weight", weight];
    if !reduction {
        args.push("--no-reduction");
    }
    args.extend_from_slice(extra);
    let dir = run(&name, &args);
    assert_all_converged(&dir);
    let deepest = assert_none_lost_to(&dir, &PAPER_TANK, 2.0 * L0, wall_depth);
    println!("{name}: deepest into a wall {deepest:.4} m");
    let f = front(&dir);
    assert!((f.last().unwrap().0 - 1.0 * (2.0f64 * 9.81 / 0.324).sqrt()).abs() < 1e-6);
    // Martin & Moyce up to Z = 3.89 (T = 3.11, t = 0.40 s), before the front meets the wall.
    let rms = front_rms_error(&f, 0.0, 3.89).unwrap();
    let shifted = front_rms_error(&f, 0.175, 3.89).unwrap();
    let steps = common::step_rows(&dir);
    println!("{name}: front RMS error against Martin & Moyce {rms:.3} (T shifted by +0.175: {shifted:.3}); {steps} steps to t = 1 s");
    (rms, shifted, dir)
}

fn variant(weight: &str, reduction: bool) -> (f64, f64) {
    let (rms, shifted, _) = variant_with(weight, reduction, &[], WALL_DEPTH);
    (rms, shifted)
}

/// The mean of probe `name` over `from`..`to` s.
fn probe_mean(dir: &Path, name: &str, from: f64, to: f64) -> f64 {
    let (h, rows) = csv(&dir.join("probes.csv"));
    let k = h.iter().position(|c| c == name).unwrap();
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| (from..=to).contains(&r[0].parse::<f64>().unwrap()))
        .map(|r| r[k].parse::<f64>().unwrap())
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn paper_log_with_reduction_follows_martin_and_moyce() {
    let (rms, shifted, dir) = variant_with("log", true, &[], WALL_DEPTH);
    // The bound for the paper's own variant with the recommended configuration.
    assert!(rms <= 0.22, "RMS {rms}");
    assert!(shifted <= 0.30, "shifted RMS {shifted}");
    // A pressure field users can trust, in single frames: at 0.25 s and 0.5 s at most 5% of
    // the interior fluid at p ≤ 0, and no pairing (mean nearest neighbour ≥ 0.9 l0) in any.
    let pvd = Pvd::read(&dir.join("particles.pvd")).unwrap();
    for e in pvd.entries() {
        let f = read_vtu(&dir.join(&e.file)).unwrap();
        let nn = mean_nearest_neighbour(&f, L0).unwrap();
        assert!(nn >= 0.9, "t = {}: mean nearest neighbour {nn} l0", e.time);
        if [0.25, 0.5].iter().any(|t| (e.time - t).abs() < 0.005) {
            let low = nonpositive_share(&f).unwrap();
            println!(
                "t = {:.2} s: interior fluid at p ≤ 0: {:.1}%",
                e.time,
                100.0 * low
            );
            assert!(low <= 0.05, "t = {}: {low}", e.time);
        }
    }
    // The sensor over the downstream wall's lowest 2 l0: its impact, the 1 ms mean peak.
    let (h, rows) = csv(&dir.join("probes.csv"));
    let k = h.iter().position(|c| c == "sensor1").unwrap();
    let t: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    let p: Vec<f64> = rows.iter().map(|r| r[k].parse().unwrap()).collect();
    let (at, peak) = peak_mean(&t, &p, 1e-3).unwrap();
    println!("sensor1: 1 ms mean peak {peak:.0} Pa at t = {at:.4} s");
    // The front meets the wall at about 0.4 s; the peak is after it and above the hydrostatic
    // head of the water that piles up there (a positive, finite reading).
    assert!(at > 0.35 && peak > 0.0 && peak.is_finite(), "{at} {peak}");

    // Independence of Δt: at C = 0.1 the upstream probe's mean over 0.1–0.3 s, while the
    // column drains, within 5% of that at C = 0.025.
    let (_, _, c01) = variant_with("log", true, &["--set", "numerics.courant=0.1"], WALL_DEPTH);
    let (m025, m01) = (
        probe_mean(&dir, "probe2", 0.1, 0.3),
        probe_mean(&c01, "probe2", 0.1, 0.3),
    );
    println!("probe2 mean over 0.1-0.3 s: {m025:.0} Pa at C = 0.025, {m01:.0} Pa at C = 0.1");
    assert!((m01 / m025 - 1.0).abs() <= 0.05, "{m025} against {m01}");
}

// The other five variants must run stably to 1 s; their fronts are reported, and bounded by
// the 0.30.
#[test]
fn paper_standard_with_reduction() {
    assert!(variant("standard", true).0 <= 0.30);
}

#[test]
fn paper_kondo_koshizuka_with_reduction() {
    assert!(variant("kondo-koshizuka", true).0 <= 0.30);
}

#[test]
fn paper_log_without_reduction() {
    assert!(variant("log", false).0 <= 0.30);
}

#[test]
fn paper_standard_without_reduction() {
    assert!(variant("standard", false).0 <= 0.30);
}

#[test]
fn paper_kondo_koshizuka_without_reduction() {
    assert!(variant("kondo-koshizuka", false).0 <= 0.30);
}

// The paper's method as its text states it (`--method paper`): five of the six variants run to
// 1 s with every solve converged and no particle lost; the Kondo–Koshizuka weight with the
// reduction blows up at t = 0.23 s (a particle at 2e6 m/s; the run stops with the step, the
// time and the last good state), so it has no test here. The fronts miss the 0.30
// (measured 0.37 to 0.66, see the closing note of issue 12); bounded here at 0.8, a fifth of
// the Z compared, as a guard against worse.
const PAPER_METHOD_FRONT: f64 = 0.8;

fn paper_method(weight: &str, reduction: bool) {
    let (rms, _, _) = variant_with(
        weight,
        reduction,
        &["--method", "paper"],
        PAPER_METHOD_WALL_DEPTH,
    );
    assert!(rms <= PAPER_METHOD_FRONT, "{weight} {reduction}: {rms}");
}

#[test]
fn paper_method_log_with_reduction() {
    paper_method("log", true);
}

#[test]
fn paper_method_standard_with_reduction() {
    paper_method("standard", true);
}

#[test]
fn paper_method_log_without_reduction() {
    paper_method("log", false);
}

#[test]
fn paper_method_standard_without_reduction() {
    paper_method("standard", false);
}

#[test]
fn paper_method_kondo_koshizuka_without_reduction() {
    paper_method("kondo-koshizuka", false);
}

#[test]
fn hydrostatic_pressure_is_reached() {
    let dir = run("hydrostatic", &["cases/hydrostatic_2d.toml"]);
    assert_all_converged(&dir);
    // Time average over the last 0.5 s of the frames, lower half.
    let (ratio, frames) = common::hydrostatic_ratio(&dir, 0.24, 0.5);
    assert!(frames >= 40, "{frames} frames");
    println!("hydrostatic: mean pressure / ρg(h − y) over the last 0.5 s, lower half: {ratio:.4}");
    assert!((ratio - 1.0).abs() < 0.05, "ratio {ratio}");
}

#[test]
fn dam_break_3d_front_tracks_the_2d_one() {
    let d3 = run("3d", &["cases/dam_break_3d.toml"]);
    assert_all_converged(&d3);
    assert_none_lost(&d3, &[1.296, 0.66, 0.096], L0, 2.0 * L0);
    let fluid = read_vtu(&d3.join("particles_00000.vtu")).unwrap().len();
    assert!(fluid >= 10_000, "{fluid} fluid particles");
    let d2 = run("2d-for-3d", &[PAPER, "--end-time", "0.3"]);
    let (x3, x2) = (front_at(&d3, 0.3), front_at(&d2, 0.3));
    println!("front at t = 0.3 s: 3D {x3:.4} m, 2D {x2:.4} m");
    assert!((x3 - x2).abs() <= 0.10 * x2, "3D {x3} vs 2D {x2}");
}
