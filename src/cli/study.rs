//! `mps study paper` and `mps study solvers`: their arguments, handed to `mps::study`, which
//! makes the runs (one `mps run` process each) and writes the results.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use mps::output::RunStatus;
use mps::petsc::Petsc;
use mps::study::jobs::{Finish, Runner};
use mps::study::paper::{PaperOptions, PaperStudy};
use mps::study::solvers::{SolverOptions, SolverPlan};
use mps::study::{Settings, StudyError};

use super::case_args::{CaseArgs, BAD_CASE};

/// Arguments of `mps study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    kind: StudyKind,
}

#[derive(Debug, Subcommand)]
enum StudyKind {
    /// The paper's six variants (three weights, with and without the radius reduction): runs
    /// them, then writes the analogues of Figs. 6 to 11, CSV files and report.md.
    Paper(PaperArgs),
    /// One case run over the same steps with each PETSc solver and resolution: a table of
    /// iterations and times, and log–log plots against the number of unknowns.
    Solvers(SolverArgs),
}

/// Options both studies share.
#[derive(Debug, Args)]
struct Common {
    /// The study's folder (default: out/study-paper or out/study-solvers, `-quick` appended).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace a study already in the folder.
    #[arg(long)]
    overwrite: bool,
    /// The reduced study: coarser particles and a shorter run, a minute or two in all.
    #[arg(long)]
    quick: bool,
    /// Width of every figure, pixels.
    #[arg(long, default_value_t = 800)]
    width: u32,
    /// Height of every figure, pixels.
    #[arg(long, default_value_t = 600)]
    height: u32,
}

/// Arguments of `mps study paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// The case the six variants are made from.
    #[arg(long, default_value = "cases/dam_break_paper.toml")]
    case: PathBuf,
    #[command(flatten)]
    common: Common,
    /// Runs at a time (default: the number of cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=6))]
    jobs: Option<u32>,
    /// Override the end time, s.
    #[arg(long, value_name = "T")]
    end_time: Option<f64>,
    /// Make no runs: analyse those already in the folder (after changing figure options, or
    /// when a run was redone by hand).
    #[arg(long)]
    no_run: bool,
    /// Times of the POV-Ray renders of the free surface, s (those the runs reach).
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,0.75")]
    render_times: Vec<f64>,
    /// The methods to run the six variants with, e.g. `paper,stabilised` (default: the case's
    /// own). With more than one, each gets its study in a subfolder named after it, and
    /// `report.md` sets their tables and verdicts side by side.
    #[arg(long, value_enum, value_delimiter = ',')]
    method: Vec<mps::case::Method>,
}

/// Arguments of `mps study solvers`.
#[derive(Debug, Args)]
pub struct SolverArgs {
    #[command(flatten)]
    case: CaseArgs,
    #[command(flatten)]
    common: Common,
    /// A solver as PETSc options, e.g. "-ksp_type cg -pc_type hypre" (repeat for each; default:
    /// CG with ICC, BoomerAMG set up every step and kept for up to 10 steps, GAMG and Jacobi,
    /// and GMRES with ILU).
    #[arg(long = "solver", value_name = "OPTIONS", allow_hyphen_values = true)]
    solvers: Vec<String>,
    /// Particle spacings: l0, l0/k, k*l0 or metres, comma-separated [default: l0,l0/2,l0/4;
    /// with --quick 1.5*l0,l0].
    #[arg(long, value_name = "LIST")]
    resolutions: Option<String>,
    /// Steps measured per solver and resolution [default: 100; with --quick 10].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Simulated time the measured steps start from (reached by a warm-up run with the default
    /// solver), s [default: 0.1; with --quick 0.02].
    #[arg(long, value_name = "T")]
    start_time: Option<f64>,
}

pub fn run(petsc: &Petsc, args: &StudyArgs, petsc_args: &[String]) -> anyhow::Result<ExitCode> {
    if petsc.size() > 1 {
        bail!("mps study starts its own runs: run it as one process, not under mpirun");
    }
    match &args.kind {
        StudyKind::Paper(a) => paper(petsc, a, petsc_args),
        StudyKind::Solvers(a) => solvers(petsc, a, petsc_args),
    }
}

impl Common {
    /// The settings of a study whose folder is by default `out/<default>` (`-quick` appended
    /// with `--quick`).
    fn settings(&self, default: &str, petsc_options: &[String]) -> Settings {
        let dir = self.out.clone().unwrap_or_else(|| {
            Path::new("out").join(if self.quick {
                format!("{default}-quick")
            } else {
                default.to_string()
            })
        });
        Settings {
            dir,
            overwrite: self.overwrite,
            quick: self.quick,
            width: self.width,
            height: self.height,
            petsc_options: petsc_options.to_vec(),
        }
    }
}

/// An error in the input, found before anything ran.
fn bad_input(e: impl std::fmt::Display) -> anyhow::Result<ExitCode> {
    eprintln!("error: {e}");
    Ok(ExitCode::from(BAD_CASE))
}

/// Runs `study` with this executable for the runs, progress on stderr, and Ctrl-C and SIGTERM
/// caught (the runs, in the same process group, get them too; the study then stops).
fn with_runner<S>(
    study: impl FnOnce(&Runner) -> Result<Finish<S>, StudyError>,
) -> anyhow::Result<Finish<S>> {
    let interrupted = Arc::new(AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, Arc::clone(&interrupted))?;
    }
    let runner = Runner {
        exe: std::env::current_exe().context("finding the mps executable")?,
        interrupted: &interrupted,
        progress: &|line| eprintln!("{line}"),
    };
    Ok(study(&runner)?)
}

fn paper(petsc: &Petsc, args: &PaperArgs, petsc_args: &[String]) -> anyhow::Result<ExitCode> {
    let settings = args.common.settings("study-paper", petsc_args);
    let top = settings.dir.clone();
    let several = args.method.len() > 1;
    let mut studies = Vec::new();
    let mut failed = 0;
    let methods: Vec<Option<mps::case::Method>> = if args.method.is_empty() {
        vec![None]
    } else {
        args.method.iter().copied().map(Some).collect()
    };
    for method in methods {
        let mut settings = settings.clone();
        if let (true, Some(m)) = (several, method) {
            settings.dir = top.join(m.to_string());
        }
        let options = PaperOptions {
            settings,
            case: args.case.clone(),
            jobs: args.jobs.map(|j| j as usize),
            end_time: args.end_time,
            no_run: args.no_run,
            render_times: args.render_times.clone(),
        };
        let mut case = match options.base_case() {
            Ok(c) => c,
            Err(e) => return bad_input(e),
        };
        if let Some(m) = method {
            case.set_method(m);
        }
        let Finish::Written { study, files } =
            with_runner(|runner| PaperStudy::run(&options, case, runner))?
        else {
            eprintln!("interrupted: the runs wrote checkpoints; no report written");
            return Ok(ExitCode::from(130));
        };
        super::print(
            petsc,
            &format!(
                "{} files written; report: {}\nthe study took {:.0} s\n",
                files.len(),
                options.settings.dir.join("report.md").display(),
                study.wall_seconds
            ),
        )?;
        failed += study
            .outcomes
            .iter()
            .filter(|o| o.status != RunStatus::Finished)
            .count();
        studies.push((study, options.settings.dir.clone()));
    }
    if several {
        let index = mps::study::paper::write_comparison(&top, &studies)?;
        super::print(
            petsc,
            &format!("the methods side by side: {}\n", index.display()),
        )?;
    }
    if failed > 0 {
        eprintln!("error: {failed} runs did not finish (see the reports and logs/)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn solvers(petsc: &Petsc, args: &SolverArgs, petsc_args: &[String]) -> anyhow::Result<ExitCode> {
    let case = match args.case.load() {
        Ok(c) => c,
        Err(e) => return bad_input(e),
    };
    let options = SolverOptions {
        settings: args.common.settings("study-solvers", petsc_args),
        solvers: args.solvers.clone(),
        resolutions: args.resolutions.clone(),
        steps: args.steps,
        start_time: args.start_time,
    };
    let plan = match SolverPlan::new(case, options) {
        Ok(p) => p,
        Err(e) => return bad_input(e),
    };
    let dir = plan.options.settings.dir.clone();
    let Finish::Written { study, files } = with_runner(|runner| plan.run(runner))? else {
        eprintln!("interrupted: no report written");
        return Ok(ExitCode::from(130));
    };
    let failed = study
        .outcomes
        .iter()
        .filter(|o| o.failure.is_some())
        .count();
    super::print(
        petsc,
        &format!(
            "{} files written; table: {}\nthe study took {:.0} s; {failed} of {} runs failed\n",
            files.len(),
            dir.join("results.md").display(),
            study.wall_seconds,
            study.outcomes.len()
        ),
    )?;
    // A solver that fails is a result of the study, not an error of it.
    Ok(ExitCode::SUCCESS)
}
