//! The solver study: the same case, run over the same steps once per PETSc solver (a raw option
//! string such as `-ksp_type cg -pc_type hypre`) and per resolution, compared by iterations and
//! time per step against the number of unknowns.
//!
//! The runs are made by `mps study solvers`: per resolution one warm-up run to the start time
//! with the default solver, then, per solver, a copy of it resumed for the same number of steps
//! (`mps run --resume --max-steps`), so every solver starts from the same particles. This
//! module reads them back ([`SolverOutcome::load`]) and writes `results.csv`, `results.md` and
//! the log–log figures.

mod results;
mod run;

pub use run::{SolverOptions, SolverPlan};

use std::path::{Path, PathBuf};

use super::history::Table;
use super::{read_record, StudyError};
use crate::case::Case;
use crate::output::{RunRecord, RunStatus};

/// One solver: PETSc options, with a label for tables and a name for folders.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SolverSpec {
    /// The options, e.g. `["-ksp_type", "cg", "-pc_type", "icc"]`.
    pub options: Vec<String>,
    /// e.g. `cg + icc`, followed by any further options.
    pub label: String,
    /// e.g. `cg-icc` (unique within a study).
    pub slug: String,
}

/// The default solver list: CG with ICC, BoomerAMG (set up every step, and kept for up to 10
/// steps as `mps run` keeps it on large cases), GAMG and Jacobi, and GMRES with ILU.
pub const DEFAULT_SOLVERS: [&str; 6] = [
    "-ksp_type cg -pc_type icc",
    "-ksp_type cg -pc_type hypre",
    "-ksp_type cg -pc_type hypre -mps_pc_reuse_steps 10",
    "-ksp_type cg -pc_type gamg",
    "-ksp_type cg -pc_type jacobi",
    "-ksp_type gmres -pc_type ilu",
];

impl SolverSpec {
    /// Parses a PETSc option string: options start with `-` and may be followed by a value.
    ///
    /// ```
    /// use mps::study::solvers::SolverSpec;
    /// let s = SolverSpec::parse("-ksp_type cg -pc_type hypre -pc_hypre_boomeramg_strong_threshold 0.5").unwrap();
    /// assert_eq!(s.label, "cg + hypre (-pc_hypre_boomeramg_strong_threshold 0.5)");
    /// assert_eq!(s.slug, "cg-hypre-pc_hypre_boomeramg_strong_threshold-0.5");
    /// assert!(SolverSpec::parse("cg icc").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<SolverSpec, StudyError> {
        let options: Vec<String> = text.split_whitespace().map(str::to_owned).collect();
        let bad = |allowed: &str| StudyError::Option {
            option: "--solver".into(),
            value: text.into(),
            allowed: allowed.into(),
        };
        if options.is_empty() {
            return Err(bad("PETSc options, e.g. \"-ksp_type cg -pc_type icc\""));
        }
        if !options[0].starts_with('-') || options[0].len() < 2 {
            return Err(bad(
                "PETSc options, each starting with `-` (e.g. \"-ksp_type cg -pc_type icc\")",
            ));
        }
        let value_of = |key: &str| {
            options
                .iter()
                .position(|o| o == key)
                .and_then(|i| options.get(i + 1))
                .filter(|v| !v.starts_with('-'))
                .cloned()
        };
        let ksp = value_of("-ksp_type").unwrap_or_else(|| "cg".into());
        let pc = value_of("-pc_type").unwrap_or_else(|| "icc".into());
        let mut rest = Vec::new();
        let mut i = 0;
        while i < options.len() {
            let o = &options[i];
            let has_value = options.get(i + 1).is_some_and(|v| !v.starts_with('-'));
            if o != "-ksp_type" && o != "-pc_type" {
                rest.push(o.clone());
                if has_value {
                    rest.push(options[i + 1].clone());
                }
            }
            i += if has_value { 2 } else { 1 };
        }
        let label = if rest.is_empty() {
            format!("{ksp} + {pc}")
        } else {
            format!("{ksp} + {pc} ({})", rest.join(" "))
        };
        let slug: String = std::iter::once(format!("{ksp}-{pc}"))
            .chain(rest.iter().map(|r| r.trim_start_matches('-').to_owned()))
            .collect::<Vec<_>>()
            .join("-")
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        Ok(SolverSpec {
            options,
            label,
            slug,
        })
    }

    /// The default list ([`DEFAULT_SOLVERS`]).
    pub fn defaults() -> Vec<SolverSpec> {
        DEFAULT_SOLVERS
            .iter()
            .map(|s| SolverSpec::parse(s).expect("the defaults parse"))
            .collect()
    }
}

/// Makes the specs' slugs unique (a number appended to repeats).
pub fn unique_slugs(specs: &mut [SolverSpec]) {
    for i in 1..specs.len() {
        let mut n = 2;
        let base = specs[i].slug.clone();
        while specs[..i].iter().any(|s| s.slug == specs[i].slug) {
            specs[i].slug = format!("{base}-{n}");
            n += 1;
        }
    }
}

/// Parses a comma-separated list of particle spacings: `l0`, `l0/2`, `2*l0`, `1.5l0` (in units
/// of the case's `l0`) or a length in metres.
///
/// ```
/// use mps::study::solvers::parse_resolutions;
/// assert_eq!(parse_resolutions("l0,l0/2,l0/4", 0.012).unwrap(), vec![0.012, 0.006, 0.003]);
/// assert_eq!(parse_resolutions("1.5*l0, 0.01", 0.012).unwrap(), vec![0.018, 0.01]);
/// assert!(parse_resolutions("l0/0", 0.012).is_err());
/// assert!(parse_resolutions("fine", 0.012).is_err());
/// ```
pub fn parse_resolutions(text: &str, l0: f64) -> Result<Vec<f64>, StudyError> {
    let bad = |item: &str| StudyError::Option {
        option: "--resolutions".into(),
        value: item.into(),
        allowed: "spacings separated by commas: l0, l0/k, k*l0 or a length in metres, each > 0"
            .into(),
    };
    text.split(',')
        .map(|item| {
            let s = item.trim().replace(' ', "");
            let number = |t: &str| t.parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0);
            let v = if s == "l0" {
                Some(l0)
            } else if let Some(k) = s.strip_prefix("l0/") {
                number(k).map(|k| l0 / k)
            } else if let Some(k) = s.strip_suffix("*l0").or_else(|| s.strip_suffix("l0")) {
                number(k).map(|k| k * l0)
            } else {
                number(&s)
            };
            // Round-off of l0/k would show in file names and tables.
            v.map(|x| (x * 1e12).round() / 1e12)
                .ok_or_else(|| bad(item))
        })
        .collect()
}

/// The measured segment of one solver at one resolution.
#[derive(Debug, Clone)]
pub struct SolverOutcome {
    /// The solver.
    pub solver: SolverSpec,
    /// Particle spacing, m.
    pub l0: f64,
    /// Its run folder.
    pub dir: PathBuf,
    /// Steps measured.
    pub steps: u64,
    /// Mean number of unknowns of the pressure equation.
    pub unknowns: f64,
    /// Mean KSP iterations per step.
    pub ksp_mean: f64,
    /// Most KSP iterations of a step.
    pub ksp_max: f64,
    /// Seconds per step handing the matrix to PETSc and setting up the preconditioner.
    pub setup_per_step: f64,
    /// Seconds per step in the Krylov iterations.
    pub solve_per_step: f64,
    /// Seconds per step assembling the matrix and source in Rust.
    pub assembly_per_step: f64,
    /// Wall seconds per step, every phase but writing files.
    pub wall_per_step: f64,
    /// Wall seconds of the segment.
    pub wall_seconds: f64,
    /// `None` when every step converged; else why the run stopped (PETSc's reason).
    pub failure: Option<String>,
}

impl SolverOutcome {
    /// Reads the segment after step `start_step` of the run in `dir`; `before` is the run record
    /// as it was at that step (the warm-up's), whose times are taken off.
    pub fn load(
        solver: SolverSpec,
        l0: f64,
        dir: &Path,
        start_step: u64,
        before: Option<&RunRecord>,
    ) -> Result<SolverOutcome, StudyError> {
        let record = read_record(dir)?;
        let table = Table::read(&dir.join("steps.csv"))?;
        let step = table.column("step")?;
        let keep: Vec<bool> = step.iter().map(|&s| s > start_step as f64).collect();
        let pick = |name: &str| -> Result<Vec<f64>, StudyError> {
            Ok(table
                .column(name)?
                .into_iter()
                .zip(&keep)
                .filter_map(|(v, &k)| k.then_some(v))
                .collect())
        };
        let its = pick("ksp_iterations")?;
        let unknowns = pick("unknowns")?;
        let n = its.len();
        let phase = |name: &str| {
            record.phase_seconds.get(name).copied().unwrap_or(0.0)
                - before
                    .and_then(|b| b.phase_seconds.get(name).copied())
                    .unwrap_or(0.0)
        };
        let wall = record.wall_seconds - before.map_or(0.0, |b| b.wall_seconds);
        // The files a run writes at its end (a frame and a checkpoint) are not the solver's.
        let computing = wall - phase("output");
        let per = |x: f64| if n > 0 { x / n as f64 } else { f64::NAN };
        let failure = match record.status {
            RunStatus::Finished | RunStatus::StepLimit => None,
            RunStatus::Failed => Some(
                record
                    .error
                    .clone()
                    .unwrap_or_else(|| "failed (no message recorded)".into()),
            ),
            s => Some(format!("stopped early ({s:?})")),
        };
        Ok(SolverOutcome {
            solver,
            l0,
            dir: dir.into(),
            steps: n as u64,
            unknowns: per(unknowns.iter().sum::<f64>()),
            ksp_mean: per(its.iter().sum::<f64>()),
            ksp_max: its.iter().copied().fold(f64::NAN, f64::max),
            setup_per_step: per(phase("solver_setup")),
            solve_per_step: per(phase("solve")),
            assembly_per_step: per(phase("assembly")),
            wall_per_step: per(computing),
            wall_seconds: wall,
            failure,
        })
    }

    /// A solver whose run left nothing readable: `why` says what happened.
    pub fn failed(solver: SolverSpec, l0: f64, dir: &Path, why: String) -> SolverOutcome {
        SolverOutcome {
            solver,
            l0,
            dir: dir.into(),
            steps: 0,
            unknowns: f64::NAN,
            ksp_mean: f64::NAN,
            ksp_max: f64::NAN,
            setup_per_step: f64::NAN,
            solve_per_step: f64::NAN,
            assembly_per_step: f64::NAN,
            wall_per_step: f64::NAN,
            wall_seconds: f64::NAN,
            failure: Some(why),
        }
    }
}

/// Every solver at every resolution, and how the study was run.
#[derive(Debug, Clone)]
pub struct SolverStudy {
    /// The case (at its own l0).
    pub case: Case,
    /// Per resolution, per solver.
    pub outcomes: Vec<SolverOutcome>,
    /// Steps asked for per run.
    pub steps: u64,
    /// Simulated time the measured steps start from, s.
    pub start_time: f64,
    /// Whether this is the reduced study.
    pub quick: bool,
    /// Wall time of the whole study, s.
    pub wall_seconds: f64,
    /// PETSc options added to every solver's.
    pub common_options: Vec<String>,
    /// Size of every figure, pixels.
    pub width: u32,
    /// Size of every figure, pixels.
    pub height: u32,
}
