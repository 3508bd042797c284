//! Speed of the time step: particle-steps per second, ms per step, KSP iterations, preconditioner
//! set-ups per 100 steps, the share of each phase and the peak memory per particle, for the
//! paper's case (500 steps after a warm-up, and `paper-run`: its whole run to t = 1 s, the
//! average that issue 15's aim is set in), a 2D dam break of over 100,000 particles and a 3D
//! one of over 300,000.
//!
//! `cargo bench --bench step` runs every case with CG and ICC, with CG and BoomerAMG, and with
//! BoomerAMG kept for up to 10 steps (`-mps_pc_reuse_steps 10`), each solver in its own process
//! (PETSc is initialised once per process); then the size sweep (the paper's 2D geometry at
//! about 2.5e3, 1e4, 1e5 and 1e6 particles, printed as a table of the cost per particle-step);
//! then the scaling benchmark: the 2D and 3D cases under `mpirun -n 1` and `-n 2`, with CG and
//! BoomerAMG and with block Jacobi over ICC, one thread per rank (`RAYON_NUM_THREADS=1`, and
//! `OMP_NUM_THREADS=1` for any threaded library), printing each stage's time on each rank,
//! communication included.
//!
//! `MPS_BENCH_CASES=spheric` runs SPHERIC test 2 (the MARIN dam break on a box, a case built
//! from parts) at its own spacing; it is not among the defaults.
//!
//! Environment: `MPS_BENCH_CASES=paper,paper-run,2d,3d,sweep` picks cases, `MPS_BENCH_STEPS`
//! the steps per case, `MPS_BENCH_SCALING=no|only` skips the scaling runs or runs only them,
//! `MPS_BENCH_RANKS=1,2` their rank counts, `MPS_BENCH_REPEAT` how often each scaling pair is
//! run in turn, `MPS_BENCH_SOLVERS` their solvers (options separated by `;`), `MPS_BENCH_AXIS`
//! (0, 1 or 2) the axis of their slabs instead of the cost model's, `MPS_BENCH_PETSC` runs one
//! solver only, `MPS_BENCH_FROM` the flow time (s, default 0.02) that the large 2D case's
//! warm-up reaches before it is timed, so that it is timed in the collapse, not at rest.

use mps::case::Case;
use mps::domain::Decomposition;
use mps::model::geometry;
use mps::model::particles::Kind;
use mps::model::Model;
use mps::petsc::pressure_solver::{set_default_options, PetscPressureSolver};
use mps::petsc::Petsc;
use mps::step::exchange::{Exchange, Serial};
use mps::step::timer::Timers;
use mps::step::Simulation;
use std::path::Path;
use std::time::Instant;

/// The paper's case at spacing `l0` (2D) or its 3D version across `width` metres.
fn dam_break(l0: f64, dim: usize) -> Case {
    let path = if dim == 2 {
        "cases/dam_break_paper.toml"
    } else {
        "cases/dam_break_3d.toml"
    };
    let text = std::fs::read_to_string(path).expect("run from the repository root");
    let text = text.replace("l0 = 0.012", &format!("l0 = {l0}"));
    Case::from_toml(&text, Path::new(path)).expect("a valid case")
}

/// SPHERIC test 2, the MARIN dam break on a box (cases/spheric_test2_3d.toml), at its own
/// spacing: a case built from parts. docs/spheric_test2.md compares its water heights and P1
/// with the experiment's.
fn spheric() -> Case {
    Case::from_file(Path::new("cases/spheric_test2_3d.toml")).expect("run from the repository root")
}

fn rss_bytes() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|k| k.parse::<f64>().ok())
        .map_or(0.0, |k| k * 1024.0)
}

/// What a benchmark times: a number of steps after a warm-up, or a whole run from t = 0.
#[derive(Clone, Copy)]
enum Stretch {
    /// This many steps, after a warm-up of at least a fifth of them that reaches the flow time
    /// (s).
    Steps(usize, f64),
    /// Every step from t = 0 to the case's end time (no output, so no step is cut to meet
    /// an output time as in `mps run`).
    Run,
}

/// Times `stretch` of `case` and prints the figures; returns the particles and the wall
/// seconds per step (on rank 0; `None` on the others).
fn bench<const D: usize>(
    petsc: &Petsc,
    name: &str,
    case: &Case,
    stretch: Stretch,
) -> Option<(usize, f64)> {
    // As `mps run` chooses: by the case's pressure rows.
    let rows = geometry::count(case).map_or(0, |n| n.pressure_rows());
    set_default_options(petsc, D, rows).unwrap();
    let exchange: Box<dyn Exchange<D>> = if petsc.size() > 1 {
        // The slabs along the axis of the cost model, as `mps run` cuts them, or along
        // `MPS_BENCH_AXIS` (0, 1 or 2).
        let axis = std::env::var("MPS_BENCH_AXIS")
            .ok()
            .and_then(|a| a.parse().ok());
        Box::new(Decomposition::new(axis, &Model::<D>::new(case)))
    } else {
        Box::new(Serial)
    };
    let mut sim =
        Simulation::<D>::from_particles_on(case, geometry::build::<D>(case), 0.0, 0, exchange);
    let mut solver = PetscPressureSolver::new(petsc).unwrap();
    // A first stretch to leave the start-up (particles at rest, dt at its cap) behind.
    let (warm, from, timed) = match stretch {
        Stretch::Steps(steps, from) => ((steps / 5).max(2), from, Some(steps)),
        Stretch::Run => (0, 0.0, None),
    };
    let mut done = 0;
    while done < warm || sim.time < from {
        let dt = sim.stable_dt();
        sim.step(&mut solver, dt).expect("a stable run");
        done += 1;
    }
    sim.timers = Timers::default();
    let start = sim.time;
    let t = Instant::now();
    let (mut its, mut setups, mut steps) = (0, 0, 0);
    let end = case.run.end_time;
    while let Some(dt) = match timed {
        Some(n) => (steps < n).then(|| sim.stable_dt()),
        None => sim.dt_towards(end),
    } {
        let solve = sim.step(&mut solver, dt).expect("a stable run").solve;
        its += solve.iterations;
        setups += solve.setups;
        steps += 1;
    }
    let wall = t.elapsed().as_secs_f64();
    let owned = sim.particles.n_owned as u64;
    let fluid = sim.particles.count(Kind::Fluid) as u64;
    let x = sim.exchange();
    let (ranks, rank) = (x.ranks(), x.rank());
    let n = x.sum(owned) as usize;
    let fluid = x.sum(fluid);
    let rate = n as f64 * steps as f64 / wall;
    let (ksp, pc) = solver.types().unwrap();
    // Every rank's phases and particles, printed by rank 0.
    let mine: Vec<f64> = sim
        .timers
        .entries()
        .map(|(_, s)| s)
        .chain([owned as f64, rss_bytes()])
        .chain([Kind::Fluid, Kind::Wall, Kind::Dummy].map(|k| sim.particles.count(k) as f64))
        .collect();
    let all = sim.exchange().gather_f64(&mine);
    if rank != 0 {
        return None;
    }
    println!(
        "{name}: {D}D, {n} particles ({fluid} fluid), {ranks} rank(s), {steps} steps from t = {:.4} s, {ksp}+{pc}: {:.3e} particle-steps/s, {:.2} ms/step, mean KSP iterations {:.1}, PC set-ups per 100 steps {:.0}, peak RSS {:.0} bytes/particle (rank 0)",
        start,
        rate,
        1e3 * wall / steps as f64,
        its as f64 / steps as f64,
        100.0 * setups as f64 / steps as f64,
        rss_bytes() / owned.max(1) as f64
    );
    let names: Vec<&str> = sim.timers.entries().map(|(k, _)| k).collect();
    for (r, row) in all.chunks(names.len() + 5).enumerate() {
        let total: f64 = row[..names.len()].iter().sum();
        let shares: Vec<String> = names
            .iter()
            .zip(row)
            .filter(|(_, s)| **s > 0.0)
            .map(|(k, s)| {
                format!(
                    "{k} {:.2} ms ({:.0}%)",
                    1e3 * s / steps as f64,
                    100.0 * s / total
                )
            })
            .collect();
        println!(
            "  rank {r} ({:.0} particles: {:.0} fluid, {:.0} wall, {:.0} dummy): per step {}",
            row[names.len()],
            row[names.len() + 2],
            row[names.len() + 3],
            row[names.len() + 4],
            shares.join(", ")
        );
    }
    Some((n, wall / steps as f64))
}

/// The cost per particle-step of the paper's 2D case from about 2.5e3 to 1e6 particles (finer
/// spacings of the same geometry), with the solver of `MPS_BENCH_PETSC`, as a table.
fn sweep(petsc: &Petsc) {
    // (l0, steps), l0 = 0.012/k so that the tank is whole spacings; fewer steps where a step
    // is long.
    let sizes = [(0.012, 400), (0.004, 150), (0.0015, 30), (0.00048, 5)];
    let mut rows = Vec::new();
    for (l0, steps) in sizes {
        let name = format!("sweep l0 = {l0}");
        if let Some(r) = bench::<2>(petsc, &name, &dam_break(l0, 2), Stretch::Steps(steps, 0.0)) {
            rows.push(r);
        }
    }
    let Some(best) = rows.iter().map(|&(n, s)| s / n as f64).reduce(f64::min) else {
        return;
    };
    println!(
        "size sweep (2D, {}):",
        std::env::var("MPS_BENCH_PETSC").unwrap_or_default()
    );
    println!("| particles | ms/step | particle-steps/s | µs per particle-step | vs best |");
    println!("| ---: | ---: | ---: | ---: | ---: |");
    for (n, s) in rows {
        let per = s / n as f64;
        println!(
            "| {n} | {:.2} | {:.3e} | {:.3} | {:.2} |",
            1e3 * s,
            1.0 / per,
            1e6 * per,
            per / best
        );
    }
}

/// The 2D and 3D cases under `mpirun -n N` for each rank count, one thread per rank, with the
/// same solvers at every count: CG with BoomerAMG, its preconditioner rebuilt every step and
/// kept for up to 10, and CG with block Jacobi over ICC.
/// Each (case, solver) runs its rank counts in turn, `MPS_BENCH_REPEAT` times (default 1, at
/// least 1), and a table of the ms per step and the speedups over one rank ends the output: a
/// shared machine's speed drifts from minute to minute, so alternating the counts and taking
/// the median says more than one pair.
fn scaling() {
    let ranks = std::env::var("MPS_BENCH_RANKS").unwrap_or_else(|_| "1,2".into());
    let ranks: Vec<&str> = ranks.split(',').collect();
    let repeat: usize = std::env::var("MPS_BENCH_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    let cases = std::env::var("MPS_BENCH_CASES").unwrap_or_else(|_| "2d,3d".into());
    let cases: Vec<&str> = cases
        .split(',')
        .filter(|c| *c != "paper" && *c != "sweep")
        .collect();
    // BoomerAMG set up every step, and kept for up to 10 (its set-up scales worst), each with
    // the defaults of the case's dimension (HMIS coarsening in 3D); and ICC on each rank's
    // block (on one rank, ICC itself), the fastest on one rank in 3D. `MPS_BENCH_SOLVERS`
    // (options separated by `;`) picks others.
    let solvers = std::env::var("MPS_BENCH_SOLVERS").unwrap_or_else(|_| {
        [
            "-ksp_type cg -pc_type hypre",
            "-ksp_type cg -pc_type hypre -mps_pc_reuse_steps 10",
            "-ksp_type cg -pc_type bjacobi -sub_pc_type icc",
        ]
        .join(";")
    });
    let solvers: Vec<&str> = solvers.split(';').map(str::trim).collect();
    let mut table = Vec::new();
    for case in &cases {
        for &solver in &solvers {
            // ms per step, by repetition and rank count.
            let mut ms = vec![vec![f64::NAN; ranks.len()]; repeat];
            for row in ms.iter_mut() {
                for (slot, n) in row.iter_mut().zip(&ranks) {
                    *slot = scaling_run(case, solver, n);
                }
            }
            table.push((*case, solver, ms));
        }
    }
    println!(
        "\nscaling: ms per step at -n {}, each repetition in turn",
        ranks.join(", -n ")
    );
    println!(
        "| case | solver | ms per step | speedup over -n {} (median) |",
        ranks[0]
    );
    println!("| --- | --- | --- | --- |");
    for (case, solver, ms) in table {
        let runs: Vec<String> = ms
            .iter()
            .map(|r| {
                let t: Vec<String> = r.iter().map(|t| format!("{t:.0}")).collect();
                t.join(" → ")
            })
            .collect();
        let speedups: Vec<String> = (1..ranks.len())
            .map(|k| {
                let mut s: Vec<f64> = ms.iter().map(|r| r[0] / r[k]).collect();
                s.sort_by(f64::total_cmp);
                let each: Vec<String> = s.iter().map(|x| format!("{x:.2}")).collect();
                let median = 0.5 * (s[(s.len() - 1) / 2] + s[s.len() / 2]);
                format!("-n {}: {} ({median:.2})", ranks[k], each.join(", "))
            })
            .collect();
        println!(
            "| {case} | {solver} | {} | {} |",
            runs.join("; "),
            speedups.join("; ")
        );
    }
}

/// One scaling run: `case` under `mpirun -n n` with `solver`; its output is passed on, and its
/// ms per step returned.
fn scaling_run(case: &str, solver: &str, n: &str) -> f64 {
    let out = std::process::Command::new("mpirun")
        .args(["--oversubscribe", "-n", n])
        .arg(std::env::current_exe().unwrap())
        .env("MPS_BENCH_PETSC", solver)
        .env("MPS_BENCH_CASES", case)
        .env("RAYON_NUM_THREADS", "1")
        // Neither hypre nor PETSc calls OpenMP here (SuperLU_DIST does): one thread per rank
        // for whatever a solver option brings in.
        .env("OMP_NUM_THREADS", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stderr(std::process::Stdio::inherit())
        .output()
        .expect("mpirun (Open MPI) for the scaling runs");
    let text = String::from_utf8_lossy(&out.stdout);
    print!("{text}");
    assert!(out.status.success());
    // "…, 1234.56 ms/step, …" on the case's summary line.
    text.lines()
        .flat_map(|l| l.split(", "))
        .find_map(|f| f.strip_suffix(" ms/step"))
        .and_then(|t| t.rsplit(' ').next())
        .and_then(|t| t.parse().ok())
        .expect("a summary line with the ms per step")
}

fn main() {
    // `cargo bench` passes `--bench`; each solver runs in a child process of this program.
    let options = std::env::var("MPS_BENCH_PETSC").ok();
    let Some(options) = options else {
        let mode = std::env::var("MPS_BENCH_SCALING").unwrap_or_default();
        let wanted = std::env::var("MPS_BENCH_CASES")
            .unwrap_or_else(|_| "paper,paper-run,2d,3d,sweep".into());
        // Each case in a process of its own: the options database is the process's, and the
        // defaults a 2D case sets (`-ksp_rtol 1e-8`) would otherwise stand in a 3D case for
        // its own (1e-9 with BoomerAMG), as they never do in `mps run`.
        let cases: Vec<&str> = wanted.split(',').filter(|c| *c != "sweep").collect();
        if mode != "only" {
            let mut runs = Vec::new();
            for solver in [
                "-ksp_type cg -pc_type icc",
                "-ksp_type cg -pc_type hypre",
                // The large-case configuration: a preconditioner serves up to 10 steps.
                "-ksp_type cg -pc_type hypre -mps_pc_reuse_steps 10",
            ] {
                runs.extend(cases.iter().map(|&case| (solver, case)));
            }
            if wanted.split(',').any(|c| c == "sweep") {
                runs.push((
                    "-ksp_type cg -pc_type hypre -mps_pc_reuse_steps 10",
                    "sweep",
                ));
            }
            for (opts, cases) in runs {
                let status = std::process::Command::new(std::env::current_exe().unwrap())
                    .env("MPS_BENCH_PETSC", opts)
                    .env("MPS_BENCH_CASES", cases)
                    .status()
                    .unwrap();
                assert!(status.success());
            }
        }
        if mode != "no" {
            scaling();
        }
        return;
    };
    mps::run::threads::use_calling_thread();
    let args: Vec<std::ffi::OsString> = options.split_whitespace().map(Into::into).collect();
    let petsc = Petsc::init(&args).unwrap();
    let cases = std::env::var("MPS_BENCH_CASES").unwrap_or_else(|_| "paper,2d,3d".into());
    let steps: usize = std::env::var("MPS_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    // The large 2D case is timed in the flow, once the column has begun to collapse (at
    // 0.02 s its front has moved 1.7% of L and the fastest particle is at 0.7 m/s), not at rest.
    let from: f64 = std::env::var("MPS_BENCH_FROM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.02);
    for c in cases.split(',') {
        match c {
            "paper" => drop(bench::<2>(
                &petsc,
                "paper",
                &dam_break(0.012, 2),
                Stretch::Steps(steps * 5, 0.0),
            )),
            // The goal's measure: the average over a whole run to t = 1 s, whose steps after
            // the impact take more iterations than the stretch above.
            "paper-run" => drop(bench::<2>(
                &petsc,
                "paper-run",
                &dam_break(0.012, 2),
                Stretch::Run,
            )),
            "2d" => drop(bench::<2>(
                &petsc,
                "2d-large",
                &dam_break(0.0015, 2),
                Stretch::Steps(steps, from),
            )),
            "3d" => drop(bench::<3>(
                &petsc,
                "3d-large",
                &dam_break(0.006, 3),
                Stretch::Steps(steps / 4, 0.0),
            )),
            "spheric" => drop(bench::<3>(
                &petsc,
                "spheric-test2",
                &spheric(),
                Stretch::Steps(steps / 4, 0.0),
            )),
            "sweep" => sweep(&petsc),
            other => panic!("unknown case {other}: paper, paper-run, 2d, 3d, spheric or sweep"),
        }
    }
}
