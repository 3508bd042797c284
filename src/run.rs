//! The run loop: steps a simulation to its end time and records its time histories.
//!
//! Every run writes, in its output folder, `steps.csv` (one row per step), `probes.csv` (the
//! probe pressures, one row per step) and `front.csv` (the dam-break leading edge, one row per
//! step). Rows are written whole and flushed, so a run that is killed leaves complete rows.

use crate::case::Case;
use crate::geometry;
use crate::particles::{Kind, VecD};
use crate::pressure::PressureSolver;
use crate::step::{Simulation, StepError, StepReport};
use crate::timer::Timers;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A step failed; the simulation holds the last good state.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A probe names a kind of particle the case does not have.
    #[error("probe `{name}`: the case has no {kind} particle")]
    Probe {
        /// The probe.
        name: String,
        /// The kind asked for.
        kind: String,
    },
}

/// The particles the probes follow.
#[derive(Debug, Clone)]
pub struct Probes {
    /// Column names.
    pub names: Vec<String>,
    /// Particle index of each probe.
    pub index: Vec<usize>,
}

impl Probes {
    /// Resolves a case's probes on the initial particles: each follows the particle of its kind
    /// nearest its point (particles keep their indices for the whole run).
    pub fn resolve<const D: usize>(case: &Case, sim: &Simulation<D>) -> Result<Probes, RunError> {
        let mut names = Vec::new();
        let mut index = Vec::new();
        for p in &case.probes {
            let kind = if p.kind == "fluid" {
                Kind::Fluid
            } else {
                Kind::Wall
            };
            let point = VecD::<D>::from_column_slice(&p.position);
            let i = geometry::nearest(&sim.particles, &point, kind).ok_or_else(|| {
                RunError::Probe {
                    name: p.name.clone(),
                    kind: p.kind.clone(),
                }
            })?;
            names.push(p.name.clone());
            index.push(i);
        }
        Ok(Probes { names, index })
    }
}

/// The dam-break leading edge: the largest x of a fluid particle, measured from the upstream
/// wall's inner face (x = 0), m.
pub fn front<const D: usize>(sim: &Simulation<D>) -> f64 {
    let p = &sim.particles;
    (0..p.n_owned)
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.position[i][0])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// What a finished run reports.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Steps taken in this run.
    pub steps: u64,
    /// Simulated time reached, s.
    pub time: f64,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// Wall time per phase.
    pub timers: Timers,
    /// Mean KSP iterations per step.
    pub mean_iterations: f64,
    /// Largest KSP iteration count of a step.
    pub max_iterations: usize,
}

struct Csv {
    path: PathBuf,
    w: BufWriter<File>,
}

impl Csv {
    fn create(path: PathBuf, header: &str) -> Result<Csv, RunError> {
        let f = File::create(&path).map_err(|source| RunError::Io {
            path: path.clone(),
            source,
        })?;
        let mut c = Csv {
            path,
            w: BufWriter::new(f),
        };
        c.row(header)?;
        Ok(c)
    }

    /// Writes one whole line and flushes it, so a killed run leaves only complete rows.
    fn row(&mut self, line: &str) -> Result<(), RunError> {
        writeln!(self.w, "{line}")
            .and_then(|_| self.w.flush())
            .map_err(|source| RunError::Io {
                path: self.path.clone(),
                source,
            })
    }
}

/// The CSV histories of a run.
pub struct Histories {
    steps: Csv,
    probes: Csv,
    front: Csv,
    probe_index: Vec<usize>,
    a: f64,
    t_scale: f64,
}

impl Histories {
    /// Creates `steps.csv`, `probes.csv` and `front.csv` in `dir`, with their header rows.
    pub fn create(dir: &Path, case: &Case, probes: &Probes) -> Result<Histories, RunError> {
        let g: f64 = case.physics.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
        let a = case.geometry.fluid[0];
        let mut probe_header = String::from("time");
        for n in &probes.names {
            probe_header.push(',');
            probe_header.push_str(n);
        }
        Ok(Histories {
            steps: Csv::create(
                dir.join("steps.csv"),
                "step,time,dt,ksp_iterations,ksp_reason,ksp_residual,u_max,n_fluid,unknowns,collisions",
            )?,
            probes: Csv::create(dir.join("probes.csv"), &probe_header)?,
            front: Csv::create(dir.join("front.csv"), "time,x_front,T,Z")?,
            probe_index: probes.index.clone(),
            a,
            t_scale: (2.0 * g / a).sqrt(),
        })
    }

    /// Records the state after a step.
    pub fn record<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        r: &StepReport,
    ) -> Result<(), RunError> {
        self.steps.row(&format!(
            "{},{:.9},{:.6e},{},{},{:.6e},{:.6e},{},{},{}",
            sim.step,
            sim.time,
            r.dt,
            r.solve.iterations,
            r.solve.reason,
            r.solve.residual,
            r.u_max,
            r.n_fluid,
            r.unknowns,
            r.collisions
        ))?;
        let mut line = format!("{:.9}", sim.time);
        for &i in &self.probe_index {
            line.push_str(&format!(",{:.6e}", sim.particles.pressure[i]));
        }
        self.probes.row(&line)?;
        let x = front(sim);
        self.front.row(&format!(
            "{:.9},{:.6e},{:.6e},{:.6e}",
            sim.time,
            x,
            sim.time * self.t_scale,
            x / self.a
        ))
    }
}

/// Steps `sim` to `end_time`, recording each step in `histories` and calling `on_step` after
/// it. On a failed step the simulation keeps the last good state and the error says which step
/// and time failed.
pub fn run_to<const D: usize>(
    sim: &mut Simulation<D>,
    solver: &mut dyn PressureSolver,
    end_time: f64,
    histories: &mut Histories,
    mut on_step: impl FnMut(&Simulation<D>, &StepReport),
) -> Result<RunSummary, RunError> {
    let start = std::time::Instant::now();
    let timers_before = sim.timers.clone();
    let mut summary = RunSummary::default();
    let mut iterations = 0usize;
    while let Some(dt) = sim.dt_towards(end_time) {
        let report = sim.step(solver, dt)?;
        histories.record(sim, &report)?;
        summary.steps += 1;
        iterations += report.solve.iterations;
        summary.max_iterations = summary.max_iterations.max(report.solve.iterations);
        on_step(sim, &report);
    }
    summary.time = sim.time;
    summary.wall_seconds = start.elapsed().as_secs_f64();
    summary.mean_iterations = iterations as f64 / summary.steps.max(1) as f64;
    // Only this run's share of the time (a resumed simulation carries the earlier share).
    let mut t = sim.timers.clone();
    t.subtract(&timers_before);
    summary.timers = t;
    Ok(summary)
}
