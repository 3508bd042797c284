//! `mps run CASE` and `mps run --resume DIR`: runs a case, writing its results in a folder.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mps::case::Case;
use mps::domain::Decomposition;
use mps::model::geometry;
use mps::model::Model;
use mps::output::{self, RunRecord, RunStatus, RUN_JSON};
use mps::petsc::pressure_solver::{check_parallel, set_default_options, PetscPressureSolver};
use mps::petsc::Petsc;
use mps::run::{run_to, OutputPlan, Probes, Recorder, RunError};
use mps::step::exchange::{Exchange, Serial};
use mps::step::Simulation;

use super::case_args::{CaseArgs, LimitArgs, BAD_CASE};

/// The case kept in the output folder, to resume from.
const CASE_COPY: &str = "case.toml";

/// Arguments of `mps run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The case file (TOML; see cases/README.md). Not with --resume.
    #[arg(required_unless_present = "resume", conflicts_with = "resume")]
    case: Option<PathBuf>,
    /// Continue the run in DIR from its last intact checkpoint.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Output folder (default: out/<case name>).
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Write into a folder that holds another run's output, replacing it.
    #[arg(long)]
    overwrite: bool,
    /// Override the weight function.
    #[arg(long, value_enum, conflicts_with = "resume")]
    weight: Option<mps::model::weight::Weight>,
    /// Turn the paper's influence-radius reduction off (pressure operators at 4.0 l0).
    #[arg(long, conflicts_with = "resume")]
    no_reduction: bool,
    /// The method's defaults: `paper` (the paper's text) or `stabilised` (the recommended
    /// configuration); the same as --set numerics.method=NAME.
    #[arg(long, value_enum, conflicts_with = "resume")]
    method: Option<mps::case::Method>,
    /// Set a key of the case file, e.g. --set numerics.ppe.source=relaxed (repeatable); the
    /// value is checked as if the file held it.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::case_args::key_value, conflicts_with = "resume")]
    set: Vec<(String, String)>,
    /// Override the end time, s (with --resume: run on to this later time).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    end_time: Option<f64>,
    /// Put wall and dummy particles in the particle files too.
    #[arg(long)]
    boundary: bool,
    /// Simulated time between checkpoints, s (finite, > 0).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.1,
        value_parser = positive_seconds,
        allow_negative_numbers = true
    )]
    checkpoint_interval: f64,
    /// Stop after N steps (from the start, or from the checkpoint resumed from), with a
    /// checkpoint to continue from: for profiling and solver comparisons.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    max_steps: Option<u64>,
    /// Wall-clock seconds between checkpoints (finite, > 0).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 300.0,
        value_parser = positive_seconds,
        allow_negative_numbers = true
    )]
    checkpoint_wall_interval: f64,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
    /// One log line per step.
    #[arg(short, long)]
    verbose: bool,
    /// Under MPI, the axis the slabs of particles are cut along: `auto` takes the one across
    /// gravity that a cost model of the step finds quickest (across the width of the 3D dam
    /// break, along the length of a 2D one).
    #[arg(long, value_enum, default_value_t = SlabAxis::Auto)]
    slab_axis: SlabAxis,
    #[command(flatten)]
    limits: LimitArgs,
}

/// The axis of the slabs under MPI.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SlabAxis {
    /// Chosen by the cost model (`mps::domain::axis`).
    Auto,
    X,
    Y,
    Z,
}

pub fn run(petsc: &Petsc, args: &RunArgs, petsc_args: &[String]) -> anyhow::Result<ExitCode> {
    let (case, dir, resume) = match resolve(args) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(BAD_CASE));
        }
    };
    match case.dimension {
        2 => run_case::<2>(petsc, args, petsc_args, &case, &dir, resume),
        _ => run_case::<3>(petsc, args, petsc_args, &case, &dir, resume),
    }
}

/// The case, the folder, and whether this resumes.
fn resolve(args: &RunArgs) -> Result<(Case, PathBuf, bool), mps::case::CaseError> {
    if let Some(dir) = &args.resume {
        let mut case = Case::from_file(&dir.join(CASE_COPY))?;
        if let Some(t) = args.end_time {
            case.set_end_time(t)?;
        }
        args.limits.check(&case)?;
        return Ok((case, dir.clone(), true));
    }
    let case_args = CaseArgs {
        case: args.case.clone().expect("clap requires it"),
        weight: args.weight,
        no_reduction: args.no_reduction,
        end_time: args.end_time,
        method: args.method,
        set: args.set.clone(),
    };
    let case = case_args.load()?;
    // From the counts, before anything is built or written.
    args.limits.check(&case)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&case.name));
    Ok((case, dir, false))
}

/// The step's view of the other ranks: a slab decomposition along `axis` under MPI, none on
/// one process. An axis the case has not (z in 2D) is refused.
fn exchange<const D: usize>(
    petsc: &Petsc,
    case: &Case,
    axis: SlabAxis,
) -> anyhow::Result<Box<dyn Exchange<D>>> {
    let axis = match axis {
        SlabAxis::Auto => None,
        SlabAxis::X => Some(0),
        SlabAxis::Y => Some(1),
        SlabAxis::Z if D == 3 => Some(2),
        SlabAxis::Z => anyhow::bail!("--slab-axis z: the case is 2D; give x, y or auto"),
    };
    if petsc.size() == 1 {
        return Ok(Box::new(Serial));
    }
    Ok(Box::new(Decomposition::new(axis, &Model::<D>::new(case))))
}

/// `r` on every rank: an error of one (rank 0's, preparing the folder, say) stops all.
fn agreed<T, const D: usize>(x: &mut dyn Exchange<D>, r: anyhow::Result<T>) -> anyhow::Result<T> {
    let failure = r.as_ref().err().map(|e| format!("{e:#}"));
    match (x.agree(failure), r) {
        (Ok(()), r) | (Err(_), r @ Err(_)) => r,
        (Err((rank, message)), Ok(_)) => Err(anyhow::anyhow!("rank {rank}: {message}")),
    }
}

fn run_case<const D: usize>(
    petsc: &Petsc,
    args: &RunArgs,
    petsc_args: &[String],
    case: &Case,
    dir: &Path,
    resume: bool,
) -> anyhow::Result<ExitCode> {
    let root = petsc.rank() == 0;
    if petsc.size() > 1 {
        // Whatever rank panics takes the job down, rather than leave the others waiting.
        mps::domain::abort_on_panic();
    }
    let plan = OutputPlan {
        dir: dir.to_path_buf(),
        output_interval: case.run.output_interval,
        checkpoint_interval: args.checkpoint_interval,
        checkpoint_wall_interval: args.checkpoint_wall_interval,
        // A resumed run keeps writing what its particle files hold, --boundary or not.
        boundary: args.boundary || (resume && wrote_boundary(dir)),
    };
    // The case's rows, not the checkpoint's: a resume chooses the solver its run chose.
    let rows = mps::model::geometry::count(case).map_or(0, |n| n.pressure_rows());
    let note = set_default_options(petsc, D, rows)?;
    let mut solver = PetscPressureSolver::new(petsc).context("configuring the pressure solver")?;
    let (_, pc_type) = solver.types()?;
    check_parallel(petsc, &pc_type).map_err(anyhow::Error::msg)?;
    if let (Some(note), true) = (note, root && !args.quiet) {
        let why = match petsc.size() {
            1 => format!(
                "{rows} pressure rows (ICC below {})",
                mps::petsc::pressure_solver::AMG_ROWS
            ),
            n => format!("{n} MPI ranks (PETSc's ICC is sequential)"),
        };
        eprintln!(
            "note: {why}: the pressure solver is CG with {note}; give -pc_type to choose another"
        );
    }
    let mut x = exchange::<D>(petsc, case, args.slab_axis)?;

    // Everything that can be refused is checked before anything is written. The folder's lock
    // is taken before anything in it is touched, and held to the end: one run per folder.
    // Under MPI rank 0 alone takes the lock and prepares the folder; the others wait for it.
    let (mut sim, mut rec, mut record, _lock) = if resume {
        let lock = root
            .then(|| -> anyhow::Result<output::OutputLock> {
                let lock = output::OutputLock::acquire(dir)?;
                // The folder must still be writable: the histories are cut back before the
                // first step.
                output::check_writable(dir)?;
                Ok(lock)
            })
            .transpose();
        let lock = agreed(&mut *x, lock)?;
        let found = output::latest_valid(dir)
            .map_err(anyhow::Error::from)
            .and_then(|c| {
                c.ok_or_else(|| anyhow::anyhow!("{}: no checkpoint to resume from", dir.display()))
            });
        let (path, c) = agreed(&mut *x, found)?;
        warn_skipped_checkpoints(dir, &path, root);
        let restored = mps::run::snapshot::restore_on::<D>(&c, case, &path, x);
        let mut sim = restored?;
        let mut record = RunRecord::read(&dir.join(RUN_JSON))?;
        // A finished run's last checkpoint is from before its shortened last steps (see
        // `run_to`): whether it reached the end time is in the record.
        let reached = if record.status == RunStatus::Finished {
            record.simulated_time.max(sim.time)
        } else {
            sim.time
        };
        if case.run.end_time - reached <= 1e-9 * sim.stable_dt() {
            anyhow::bail!(
                "{}: the run already reached t = {:.6} s; give a later --end-time to go on",
                dir.display(),
                reached
            );
        }
        // Probes follow the particles nearest their points at t = 0, not at the checkpoint: the
        // recorder finds them by id.
        let probes = Probes::resolve(case, &geometry::build::<D>(case))?;
        let rec = Recorder::resume(plan, case, &probes, &c, &path, &mut sim)?;
        record.resumed_from.push(record.start_time.clone());
        record.status = RunStatus::Running;
        (sim, rec, record, lock)
    } else {
        let particles = geometry::build::<D>(case);
        let probes = Probes::resolve(case, &particles)?;
        let lock = root
            .then(|| -> anyhow::Result<output::OutputLock> {
                let lock = output::prepare_output_dir(dir, args.overwrite)?;
                output::write_atomic_bytes(&dir.join(CASE_COPY), case.to_toml().as_bytes())?;
                Ok(lock)
            })
            .transpose();
        let lock = agreed(&mut *x, lock)?;
        let mut sim = Simulation::from_particles_on(case, particles, 0.0, 0, x);
        let case_json = serde_json::to_value(case)?;
        let record = RunRecord::start(case_json, petsc_args.to_vec(), &petsc.version());
        let rec = Recorder::create(plan, case, &mut sim, &probes)?;
        (sim, rec, record, lock)
    };
    if petsc.size() > 1 && root && !args.quiet {
        let axis = sim.exchange().layout().first().map_or(0, |&a| a as usize);
        eprintln!(
            "note: {} MPI ranks, in slabs along {} (--slab-axis)",
            petsc.size(),
            ["x", "y", "z"][axis.min(2)]
        );
    }
    record.case = serde_json::to_value(case)?;
    record.petsc_options = petsc_args.to_vec();
    if root {
        record.write(&dir.join(RUN_JSON))?;
    }

    // Ctrl-C and SIGTERM finish the step, write, and stop. A second one stops at once (exit
    // 128 + signal): every file is written atomically, so what is there stays whole.
    let signal = Arc::new(AtomicUsize::new(0));
    let signalled = Arc::new(AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(s, 128 + s, Arc::clone(&signalled))?;
        signal_hook::flag::register_usize(s, Arc::clone(&signal), s as usize)?;
        signal_hook::flag::register(s, Arc::clone(&signalled))?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let bar = progress(args.quiet || !root, case.run.end_time, sim.time);
    let verbose = args.verbose && root;
    let end = case.run.end_time;
    let stop_flag = Arc::clone(&stop);
    let signal_seen = Arc::clone(&signal);
    let last_step = args.max_steps.map(|n| sim.step.saturating_add(n));
    let panic_at = panic_at(petsc.rank());
    let result = run_to(case, &mut sim, &mut solver, end, &mut rec, &stop, |s, r| {
        if panic_at == Some(s.step) {
            panic!("{PANIC_AT}: a panic on request after step {}", s.step);
        }
        if signal_seen.load(Ordering::SeqCst) != 0 || last_step.is_some_and(|n| s.step >= n) {
            stop_flag.store(true, Ordering::SeqCst);
        }
        bar.set_position((s.time * BAR_UNIT) as u64);
        bar.set_message(format!(
            "t = {:.4} s, KSP {} it",
            s.time, r.solve.iterations
        ));
        if verbose {
            bar.suspend(|| {
                eprintln!(
                    "step {} t={:.6} dt={:.3e} ksp={} {} res={:.2e} u_max={:.3} unknowns={}",
                    s.step,
                    s.time,
                    r.dt,
                    r.solve.iterations,
                    r.solve.reason,
                    r.solve.residual,
                    r.u_max,
                    r.unknowns
                )
            });
        }
    });
    bar.finish_and_clear();

    record.simulated_time = sim.time;
    record.steps = sim.step;
    record.wall_seconds += sim.timers.total();
    if let Ok(s) = &result {
        record.pc_setups += s.pc_setups as u64;
    }
    // Summed over the segments of a resumed run, like the wall time.
    for (k, v) in sim.timers.entries() {
        *record.phase_seconds.entry(k.to_string()).or_insert(0.0) += v;
    }
    // The signal any rank was stopped by (mpirun passes it on to every rank).
    let sig = sim.exchange().max(signal.load(Ordering::SeqCst) as f64) as u8;
    let owned = sim.particles.n_owned as u64;
    let n_particles = sim.exchange().sum(owned);
    let (status, code) = match &result {
        Ok(s) if s.interrupted && sig != 0 => (RunStatus::Interrupted, ExitCode::from(128 + sig)),
        Ok(s) if s.interrupted => (RunStatus::StepLimit, ExitCode::SUCCESS),
        Ok(_) => (RunStatus::Finished, ExitCode::SUCCESS),
        Err(e) => {
            record.error = Some(e.to_string());
            (RunStatus::Failed, ExitCode::FAILURE)
        }
    };
    if status != RunStatus::Failed {
        record.error = None;
    }
    record.finish(status);
    if root {
        record.write(&dir.join(RUN_JSON))?;
    }

    match result {
        Ok(s) => {
            if root && !args.quiet {
                let mut out = format!(
                    "{}: {} steps to t = {:.4} s in {:.1} s ({:.3e} particle-steps/s); KSP iterations mean {:.1}, max {}; preconditioners built {}\n",
                    dir.display(),
                    s.steps,
                    s.time,
                    s.wall_seconds,
                    (n_particles as f64 * s.steps as f64) / s.wall_seconds.max(1e-9),
                    s.mean_iterations,
                    s.max_iterations,
                    s.pc_setups
                );
                for (name, secs) in s.timers.entries() {
                    out += &format!("  {name:<18} {secs:9.3} s\n");
                }
                if status == RunStatus::StepLimit {
                    out += "stopped after --max-steps: a checkpoint was written; continue with --resume\n";
                } else if s.interrupted {
                    out += "interrupted: a checkpoint was written; continue with --resume\n";
                }
                super::print(petsc, &out)?;
            }
            Ok(code)
        }
        Err(e @ RunError::Step(_)) => Err(anyhow::Error::new(e).context(format!(
            "the run stopped; the last good state is in {} (particles and a checkpoint)",
            dir.display()
        ))),
        Err(e) => Err(e.into()),
    }
}

/// For the tests of failure under MPI: `MPS_TEST_PANIC_AT=RANK:STEP` makes that rank panic
/// after that step, as a bug would, so that a test sees the job end instead of hang.
const PANIC_AT: &str = "MPS_TEST_PANIC_AT";

/// The step after which this rank is to panic, from [`PANIC_AT`].
fn panic_at(rank: usize) -> Option<u64> {
    let v = std::env::var(PANIC_AT).ok()?;
    let (r, s) = v.split_once(':')?;
    (r.trim().parse::<usize>().ok()? == rank)
        .then(|| s.trim().parse().ok())
        .flatten()
}

/// A number of seconds between checkpoints: finite and > 0 (0, a negative or NaN interval
/// could never be passed, and an infinite one means none: leave the option out for the
/// default).
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("{x} is not a finite number of seconds > 0")),
        Err(e) => Err(format!("not a number of seconds: {e}")),
    }
}

/// Whether the run in `dir` put wall and dummy particles in its particle files (its last listed
/// file has some).
fn wrote_boundary(dir: &Path) -> bool {
    let Ok(pvd) = output::Pvd::read(&dir.join(output::PVD_FILE)) else {
        return false;
    };
    pvd.entries()
        .last()
        .and_then(|e| output::read_frame(&dir.join(&e.file)).ok())
        .is_some_and(|f| f.particle_type.iter().any(|&t| t != output::FLUID))
}

/// Tells which newer checkpoints were skipped as damaged, and why, so that a fall-back to an
/// older one is never silent.
fn warn_skipped_checkpoints(dir: &Path, used: &Path, root: bool) {
    let Ok(files) = output::checkpoint_files(dir) else {
        return;
    };
    for (_, path) in files.iter().take_while(|(_, p)| p != used) {
        if let (Err(e), true) = (output::Checkpoint::read(path), root) {
            eprintln!("warning: {e}; resuming from `{}`", used.display());
        }
    }
}

/// The bar's position unit: a microsecond of simulated time.
const BAR_UNIT: f64 = 1e6;

/// A progress bar over simulated time, drawn only on a terminal; its rate is simulated time
/// per second of wall time.
fn progress(hidden: bool, end: f64, now: f64) -> ProgressBar {
    let bar = ProgressBar::new((end * BAR_UNIT) as u64);
    if hidden || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {percent:>3}% {msg} [{elapsed_precise} < {eta_precise}, {rate}]",
        )
        .expect("a valid template")
        .with_key(
            "rate",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = w.write_str(&simulated_rate(s.per_sec() / BAR_UNIT));
            },
        ),
    );
    bar.set_position((now * BAR_UNIT) as u64);
    bar
}

/// Simulated seconds per wall second, with a unit: `59.7 ms simulated/s`.
fn simulated_rate(rate: f64) -> String {
    let (value, unit) = if rate >= 1.0 {
        (rate, "s")
    } else if rate >= 1e-3 {
        (rate * 1e3, "ms")
    } else {
        (rate * 1e6, "µs")
    };
    format!("{value:.1} {unit} simulated/s")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_simulated_time_per_second_with_a_unit() {
        assert_eq!(simulated_rate(0.0596848613), "59.7 ms simulated/s");
        assert_eq!(simulated_rate(2.5), "2.5 s simulated/s");
        assert_eq!(simulated_rate(4e-5), "40.0 µs simulated/s");
        assert_eq!(simulated_rate(0.0), "0.0 µs simulated/s");
    }

    #[test]
    fn checkpoint_intervals_are_finite_and_positive() {
        assert_eq!(positive_seconds("0.5"), Ok(0.5));
        assert_eq!(positive_seconds("1e-300"), Ok(1e-300));
        for bad in ["0", "-1", "nan", "inf", "-inf", "1e-400", "x", ""] {
            assert!(positive_seconds(bad).is_err(), "{bad}");
        }
    }
}
