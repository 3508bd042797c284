//! The six variants: the three weight functions, each with and without the influence-radius
//! reduction; and how they are run, one `mps run` each, as many at a time as asked.

use std::path::{Path, PathBuf};

use super::{Outcome, PaperOptions};
use crate::case::Case;
use crate::model::weight::Weight;
use crate::output::{Pvd, PVD_FILE};
use crate::study::jobs::{path_arg, write_case, Ended, Job, Runner};
use crate::study::pressure::hydrostatic_error;
use crate::study::read_frame;
use crate::study::StudyError;

/// One of the paper's six variants: what its run changes in the base case ([`Variant::apply`])
/// and in the arguments of its `mps run` ([`Variant::job`]), and its names in files
/// ([`Variant::slug`]) and in tables ([`Variant::label`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant {
    /// The weight function.
    pub weight: Weight,
    /// The influence-radius reduction (pressure operators at 2.0 l0 instead of 4.0 l0).
    pub reduction: bool,
}

impl Variant {
    /// The six, in the paper's order: without the reduction (Figs. 6, 7) the standard,
    /// logarithmic and Kondo–Koshizuka weights, then the same with it (Figs. 8, 9).
    pub fn all() -> Vec<Variant> {
        [false, true]
            .into_iter()
            .flat_map(|reduction| {
                [Weight::Standard, Weight::Log, Weight::KondoKoshizuka]
                    .map(|weight| Variant { weight, reduction })
            })
            .collect()
    }

    /// A name for files and folders, e.g. `log-reduction`, `standard-no-reduction`.
    pub fn slug(&self) -> String {
        format!(
            "{}-{}",
            self.weight.name(),
            if self.reduction {
                "reduction"
            } else {
                "no-reduction"
            }
        )
    }

    /// A name for legends and tables, e.g. `log, reduction`.
    pub fn label(&self) -> String {
        format!(
            "{}, {}",
            match self.weight {
                Weight::Standard => "standard",
                Weight::Log => "log",
                Weight::KondoKoshizuka => "Kondo–Koshizuka",
            },
            if self.reduction {
                "reduction"
            } else {
                "no reduction"
            }
        )
    }

    /// The case of this variant.
    pub fn apply(&self, case: &mut Case) {
        case.set_weight(self.weight);
        case.set_radius_reduction(self.reduction);
    }

    /// Its run's folder in the study folder `dir`.
    pub fn run_dir(&self, dir: &Path) -> PathBuf {
        run_folder(dir, &self.slug())
    }

    /// Its run's log in the study folder `dir`.
    fn log(&self, dir: &Path) -> PathBuf {
        log_file(dir, &self.slug())
    }

    /// Its run in still water ([`Case::still_water`]) in the study folder `dir`.
    pub fn still_water_dir(&self, dir: &Path) -> PathBuf {
        run_folder(dir, &self.still_water_name())
    }

    /// The name of its still-water run's case, folder and log.
    fn still_water_name(&self) -> String {
        format!("{}-still-water", self.slug())
    }

    /// Its run: the base `case` with this variant applied, written to the study folder `dir`,
    /// run into [`Variant::run_dir`] with `threads` threads and the further arguments `extra`
    /// (PETSc options).
    pub fn job(
        &self,
        case: &Case,
        dir: &Path,
        extra: &[String],
        threads: usize,
    ) -> Result<Job, StudyError> {
        self.job_named(self.slug(), case, dir, extra, threads)
    }

    /// Its run in `still` (the base case's [`Case::still_water`]), as [`Variant::job`], into
    /// [`Variant::still_water_dir`].
    pub fn still_water_job(
        &self,
        still: &Case,
        dir: &Path,
        extra: &[String],
        threads: usize,
    ) -> Result<Job, StudyError> {
        self.job_named(self.still_water_name(), still, dir, extra, threads)
    }

    /// The run of `case` with this variant applied, its case file, folder and log named `name`.
    fn job_named(
        &self,
        name: String,
        case: &Case,
        dir: &Path,
        extra: &[String],
        threads: usize,
    ) -> Result<Job, StudyError> {
        let mut c = case.clone();
        self.apply(&mut c);
        let file = write_case(dir, &name, &c)?;
        let mut args: Vec<String> = vec![
            "run".into(),
            path_arg(&file),
            "--out".into(),
            path_arg(&run_folder(dir, &name)),
            "--overwrite".into(),
            "--boundary".into(),
            "--quiet".into(),
        ];
        args.extend(extra.iter().cloned());
        Ok(Job {
            log: log_file(dir, &name),
            name,
            args,
            threads: Some(threads),
        })
    }

    /// Its colour in the overlays: one per weight, darker with the reduction.
    pub(super) fn colour(&self) -> usize {
        let w = match self.weight {
            Weight::Standard => 0,
            Weight::Log => 1,
            Weight::KondoKoshizuka => 2,
        };
        if self.reduction {
            w
        } else {
            w + 3
        }
    }
}

/// The folder of the run `name` in the study folder `dir`.
fn run_folder(dir: &Path, name: &str) -> PathBuf {
    dir.join("runs").join(name)
}

/// The log of the run `name` in the study folder `dir`.
fn log_file(dir: &Path, name: &str) -> PathBuf {
    dir.join("logs").join(format!("{name}.log"))
}

/// Runs every variant of `case` into the study folder (`jobs` at a time; none with `--no-run`)
/// and reads their outcomes, in [`Variant::all`]'s order; `None` when the study was
/// interrupted.
pub(super) fn run_variants(
    case: &Case,
    options: &PaperOptions,
    jobs: usize,
    runner: &Runner,
) -> Result<Option<Vec<Outcome>>, StudyError> {
    let dir = &options.settings.dir;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1);
    let variants = Variant::all();
    // A case without a fluid block has no still water: its columns stay empty.
    let still = case
        .still_water(STILL_WATER_END)
        .inspect_err(|e| (runner.progress)(&format!("no still-water runs: {e}")))
        .ok();
    let mut work = Vec::new();
    for v in &variants {
        work.push(v.job(case, dir, &options.settings.petsc_options, threads)?);
    }
    if let Some(still) = &still {
        for v in &variants {
            work.push(v.still_water_job(still, dir, &options.settings.petsc_options, threads)?);
        }
    }
    let ended = if options.no_run {
        vec![Ended::NOT_RUN; work.len()]
    } else {
        (runner.progress)(&format!(
            "running the six variants and each in still water, {jobs} at a time, into {}",
            dir.join("runs").display()
        ));
        runner.run(&work, jobs)?
    };
    if runner.interrupted() {
        return Ok(None);
    }
    let outcomes = variants
        .iter()
        .zip(&ended)
        .map(|(v, e)| {
            let run = v.run_dir(dir);
            let mut o = Outcome::load(*v, &run, case.numerics.l0)
                .unwrap_or_else(|err| Outcome::failed(*v, &run, e.failure(&v.log(dir), &err)));
            o.still_water = (still.as_ref())
                .and_then(|still| still_water_errors(&v.still_water_dir(dir), still));
            o
        })
        .collect();
    Ok(Some(outcomes))
}

/// The still-water runs' end time, s: the start-up wave has settled by half of it.
pub const STILL_WATER_END: f64 = 1.5;
/// The still-water errors are taken over the particle files after this time, s.
pub const STILL_WATER_FROM: f64 = 0.5;

/// The hydrostatic error ([`hydrostatic_error`] with the depth of `still`'s fluid) of each
/// particle file of the still-water run in `run` after [`STILL_WATER_FROM`]: its median and
/// its largest; `None` when the run did not finish or left no file to measure.
fn still_water_errors(run: &Path, still: &Case) -> Option<[f64; 2]> {
    let record = crate::study::read_record(run).ok()?;
    if record.status != crate::output::RunStatus::Finished {
        return None;
    }
    let pvd = Pvd::read(&run.join(PVD_FILE)).ok()?;
    let (rho, g, h) = (
        still.physics.density,
        still.physics.g(),
        still.geometry.fluid[1],
    );
    let mut e: Vec<f64> = Vec::new();
    for entry in pvd.entries().iter().filter(|e| e.time > STILL_WATER_FROM) {
        e.extend(hydrostatic_error(
            &read_frame(run, &entry.file).ok()?,
            rho,
            g,
            h,
        ));
    }
    if e.is_empty() {
        return None;
    }
    e.sort_by(f64::total_cmp);
    Some([e[e.len() / 2], e[e.len() - 1]])
}
