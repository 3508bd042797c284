//! The run loop: steps a simulation to its end time and records what it leaves behind.
//!
//! In its output folder a run writes `steps.csv` (one row per step: Δt, KSP iterations,
//! converged reason and residual, u_max, fluid count), `probes.csv` (the probe pressures, one row
//! per step), `front.csv` (the dam-break leading edge, one row per step), `gauges.csv` (the
//! water heights of the `[[gauges]]`, one row per step, if the case has any), the particle files
//! `particles_NNNNN.vtu` listed in `particles.pvd` at every output interval, and checkpoints.
//! Histories are appended a whole line at a time; every other file is written atomically.

pub mod gauges;
pub mod snapshot;
pub mod threads;

use crate::case::{Case, ProbeKind};
use crate::model::geometry;
use crate::model::particles::{Kind, Particles, VecD};
use crate::output::{
    self, piece_name, pvtu_name, vtu_name, Checkpoint, CsvHistory, CsvValue, OutputError, Pvd,
    PVD_FILE,
};
use crate::step::solver::PressureSolver;
use crate::step::timer::{Phase, Timers};
use crate::step::{Simulation, StepError, StepReport};
use crate::surface::{self, FrameSurface};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An output file could not be written or read.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] output::CheckpointError),
    /// A step failed; the simulation holds the last good state.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The free surface of a frame could not be made or written.
    #[error(transparent)]
    Surface(#[from] crate::surface::SurfaceError),
    /// Another rank failed, with this error.
    #[error("rank {rank}: {message}")]
    OnRank {
        /// The rank that failed.
        rank: usize,
        /// Its error.
        message: String,
    },
    /// A probe names a kind of particle the case does not have.
    #[error("probe `{name}`: the case has no {kind} particle")]
    Probe {
        /// The probe.
        name: String,
        /// The kind asked for.
        kind: ProbeKind,
    },
    /// An area probe's box holds no wall particle.
    #[error("probe `{name}`: its box from {lo:?} to {hi:?} m holds no wall particle (an area probe sits on a wall: give a position on a wall's face and a size that reaches into it)")]
    ProbeArea {
        /// The probe.
        name: String,
        /// The box's lowest corner, m.
        lo: Vec<f64>,
        /// Its highest corner, m.
        hi: Vec<f64>,
    },
}

/// The particles the probes follow.
#[derive(Debug, Clone)]
pub struct Probes {
    /// Column names.
    pub names: Vec<String>,
    /// Particle index of each probe.
    pub index: Vec<usize>,
    /// Id of each probe's particle (indices shift when spilled fluid particles leave).
    pub id: Vec<u32>,
    /// The box (lowest and highest corner, m) of each area probe, `None` for a one-particle
    /// probe.
    pub area: Vec<Option<Area>>,
}

/// The box of an area probe: its lowest and highest corner, m.
pub type Area = (Vec<f64>, Vec<f64>);

/// Whether `x` lies in the box `a`.
fn in_area(a: &Area, x: &[f64]) -> bool {
    x.iter()
        .zip(&a.0)
        .zip(&a.1)
        .all(|((&x, &lo), &hi)| lo <= x && x <= hi)
}

impl Probes {
    /// Resolves a case's probes on the initial particles (all of them, as
    /// [`geometry::build`] makes them): each follows the particle of its kind nearest its
    /// point, by its id.
    pub fn resolve<const D: usize>(
        case: &Case,
        particles: &Particles<D>,
    ) -> Result<Probes, RunError> {
        let mut names = Vec::new();
        let mut index = Vec::new();
        let mut id = Vec::new();
        let mut area = Vec::new();
        for p in &case.probes {
            names.push(p.name.clone());
            if let Some(size) = &p.size {
                let lo: Vec<f64> = p
                    .position
                    .iter()
                    .zip(size)
                    .map(|(c, s)| c - 0.5 * s)
                    .collect();
                let hi: Vec<f64> = p
                    .position
                    .iter()
                    .zip(size)
                    .map(|(c, s)| c + 0.5 * s)
                    .collect();
                let a = (lo, hi);
                let holds_wall = (0..particles.len()).any(|i| {
                    particles.kind[i] == Kind::Wall && in_area(&a, particles.position[i].as_slice())
                });
                if !holds_wall {
                    return Err(RunError::ProbeArea {
                        name: p.name.clone(),
                        lo: a.0,
                        hi: a.1,
                    });
                }
                index.push(usize::MAX);
                id.push(u32::MAX);
                area.push(Some(a));
                continue;
            }
            let kind = match p.kind {
                ProbeKind::Fluid => Kind::Fluid,
                ProbeKind::Wall => Kind::Wall,
            };
            let point = VecD::<D>::from_column_slice(&p.position);
            let i = geometry::nearest(particles, &point, kind).ok_or_else(|| RunError::Probe {
                name: p.name.clone(),
                kind: p.kind,
            })?;
            index.push(i);
            id.push(particles.id[i]);
            area.push(None);
        }
        Ok(Probes {
            names,
            index,
            id,
            area,
        })
    }

    /// (id, index) of each probe's particle, as the recorder follows them.
    fn tracked(&self) -> Vec<(u32, Option<usize>)> {
        self.id
            .iter()
            .copied()
            .zip(self.index.iter().map(|&i| Some(i)))
            .collect()
    }
}

/// The dam-break leading edge: the largest x of a fluid particle (of every rank), measured
/// from the upstream wall's inner face (x = 0), m. Collective.
pub fn front<const D: usize>(sim: &mut Simulation<D>) -> f64 {
    let p = &sim.particles;
    let x = (0..p.n_owned)
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.position[i][0])
        .fold(f64::NEG_INFINITY, f64::max);
    sim.exchange().max(x)
}

/// `r` as every rank sees it: when a rank failed, every rank fails, with the error of the
/// lowest failing rank (its own on that rank). Collective; the identity on one process.
pub fn agreed<T, const D: usize>(
    sim: &mut Simulation<D>,
    r: Result<T, RunError>,
) -> Result<T, RunError> {
    let failure = r.as_ref().err().map(ToString::to_string);
    match (sim.exchange().agree(failure), r) {
        (Ok(()), r) | (Err(_), r @ Err(_)) => r,
        (Err((rank, message)), Ok(_)) => Err(RunError::OnRank { rank, message }),
    }
}

/// The dam break's scales: the column width a (the fluid block's x size, m, or without a block
/// the first fluid part's) and the factor √(2g/a) that makes simulated time t Martin & Moyce's
/// T (1/s).
pub fn front_scales(case: &Case) -> (f64, f64) {
    let g = &case.geometry;
    let a = match g.fluid.first() {
        Some(&a) => a,
        None => g
            .parts
            .iter()
            .find(|p| p.kind == crate::case::PartKind::Fluid)
            .map_or(1.0, |p| {
                let (lo, hi) = p.shape.bounds(case.dimension);
                hi[0] - lo[0]
            }),
    };
    (a, (2.0 * case.physics.g() / a).sqrt())
}

/// A hair of simulated time, s: an output or checkpoint time reached to round-off counts as
/// reached, so that it is not put off a step.
const TIME_TOLERANCE: f64 = 1e-12;

/// The first time of the grid `origin + k · interval` (k = 1, 2, …) after `t` (by more than
/// `TIME_TOLERANCE`), computed at once rather than by adding `interval` until it is passed,
/// which never ends for an interval that is 0, negative, NaN or below the resolution of `t`.
/// For those the result is not after `t`, so the output falls due at every step.
///
/// ```
/// use mps::run::next_on_grid;
/// assert_eq!(next_on_grid(0.0, 0.01, 0.0), 0.01);
/// assert_eq!(next_on_grid(0.0, 0.01, 0.0304), 0.04);
/// assert_eq!(next_on_grid(0.1, 0.25, 0.35), 0.6); // 0.35 is on the grid: the next one
/// assert_eq!(next_on_grid(0.0, f64::INFINITY, 5.0), f64::INFINITY);
/// for interval in [0.0, -1.0, 1e-300, 1e-320, f64::NAN] {
///     assert!(!(next_on_grid(0.0, interval, 0.5) > 0.5 + 1e-12), "{interval}");
/// }
/// ```
pub fn next_on_grid(origin: f64, interval: f64, t: f64) -> f64 {
    let k = ((t + TIME_TOLERANCE - origin) / interval).floor() + 1.0;
    let next = origin + k * interval;
    // An interval so small that k overflows: as one too small to count, due at every step.
    if next.is_finite() || interval.is_infinite() {
        next
    } else {
        t
    }
}

/// What a finished (or stopped) run reports.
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
    /// Preconditioners built (one per step unless the solver keeps them).
    pub pc_setups: usize,
    /// Whether the run stopped on a request (Ctrl-C, SIGTERM) before its end time.
    pub interrupted: bool,
}

const STEPS_HEADER: [&str; 10] = [
    "step",
    "time",
    "dt",
    "ksp_iterations",
    "ksp_reason",
    "ksp_residual",
    "u_max",
    "n_fluid",
    "unknowns",
    "collisions",
];
const FRONT_HEADER: [&str; 4] = ["time", "x_front", "T", "Z"];
const GAUGES_FILE: &str = "gauges.csv";

/// What the run writes, and when.
#[derive(Debug, Clone)]
pub struct OutputPlan {
    /// The output folder.
    pub dir: PathBuf,
    /// Simulated time between particle files, s.
    pub output_interval: f64,
    /// Simulated time between checkpoints, s (one is always written at the end).
    pub checkpoint_interval: f64,
    /// Wall seconds between checkpoints.
    pub checkpoint_wall_interval: f64,
    /// Whether wall and dummy particles go into the particle files.
    pub boundary: bool,
}

/// The histories rank 0 writes.
struct Histories {
    steps: CsvHistory,
    probes: CsvHistory,
    front: CsvHistory,
    gauges: Option<CsvHistory>,
}

/// Everything a run writes, with its counters: created fresh, or reopened to resume. Under
/// MPI every rank has one: rank 0 writes the histories, the collection and the checkpoints,
/// and every rank its piece of each particle file.
pub struct Recorder {
    plan: OutputPlan,
    /// Rank 0's histories (none on the other ranks).
    histories: Option<Histories>,
    /// The particle files; written to disk by rank 0 alone.
    pvd: Pvd,
    /// This rank, and the number of ranks.
    rank: usize,
    ranks: usize,
    /// (id, last known index) of each probe's particle; no index once it has spilled out of
    /// the tank (the probe then records NaN).
    probe: Vec<(u32, Option<usize>)>,
    /// The box of each area probe.
    area: Vec<Option<Area>>,
    gauges: gauges::Gauges,
    a: f64,
    t_scale: f64,
    /// Particle files written (the next file's index).
    pub output_counter: u64,
    /// Simulated time of the next particle file.
    pub next_output_time: f64,
    /// Simulated time of the next checkpoint, on the grid `checkpoint_origin + k ·
    /// checkpoint_interval`.
    next_checkpoint_time: f64,
    /// The time this segment of the run started from.
    checkpoint_origin: f64,
    last_checkpoint_wall: Instant,
    /// The case, when it asks for a surface mesh with every frame.
    surface_case: Option<Case>,
}

impl Recorder {
    fn gauge_header(case: &Case) -> Vec<&str> {
        std::iter::once("time")
            .chain(case.gauges.iter().map(|g| g.name.as_str()))
            .collect()
    }

    fn probe_header(probes: &Probes) -> Vec<&str> {
        std::iter::once("time")
            .chain(probes.names.iter().map(String::as_str))
            .collect()
    }

    /// Creates the histories in a prepared, empty output folder and writes the first frame.
    /// Collective.
    pub fn create<const D: usize>(
        plan: OutputPlan,
        case: &Case,
        sim: &mut Simulation<D>,
        probes: &Probes,
    ) -> Result<Recorder, RunError> {
        let d = &plan.dir;
        let (a, t_scale) = front_scales(case);
        let (rank, ranks) = (sim.exchange().rank(), sim.exchange().ranks());
        let histories = (rank == 0)
            .then(|| -> Result<Histories, RunError> {
                Ok(Histories {
                    steps: CsvHistory::create(&d.join("steps.csv"), &STEPS_HEADER)?,
                    probes: CsvHistory::create(&d.join("probes.csv"), &Self::probe_header(probes))?,
                    front: CsvHistory::create(&d.join("front.csv"), &FRONT_HEADER)?,
                    gauges: match case.gauges.is_empty() {
                        true => None,
                        false => Some(CsvHistory::create(
                            &d.join(GAUGES_FILE),
                            &Self::gauge_header(case),
                        )?),
                    },
                })
            })
            .transpose();
        let histories = agreed(sim, histories)?;
        let mut r = Recorder {
            histories,
            pvd: Pvd::new(&d.join(PVD_FILE)),
            rank,
            ranks,
            probe: probes.tracked(),
            area: probes.area.clone(),
            gauges: gauges::Gauges::of_case(case),
            a,
            t_scale,
            output_counter: 0,
            next_output_time: sim.time,
            next_checkpoint_time: sim.time + plan.checkpoint_interval,
            checkpoint_origin: sim.time,
            last_checkpoint_wall: Instant::now(),
            surface_case: case.run.surface.then(|| case.clone()),
            plan,
        };
        r.frame_if_due(sim)?;
        Ok(r)
    }

    /// Reopens the output of a run to continue it from a checkpoint at `time` (read from
    /// `checkpoint_path`, which errors name): rows and particle files after that time (written
    /// after the checkpoint, before the run stopped) are dropped, so the resumed run continues
    /// the histories without a seam. Collective: rank 0 cuts the files back.
    pub fn resume<const D: usize>(
        plan: OutputPlan,
        case: &Case,
        probes: &Probes,
        checkpoint: &output::Checkpoint,
        checkpoint_path: &Path,
        sim: &mut Simulation<D>,
    ) -> Result<Recorder, RunError> {
        let (rank, ranks) = (sim.exchange().rank(), sim.exchange().ranks());
        let r = Self::reopen(plan, case, probes, checkpoint, checkpoint_path, rank, ranks);
        agreed(sim, r)
    }

    fn reopen(
        plan: OutputPlan,
        case: &Case,
        probes: &Probes,
        checkpoint: &output::Checkpoint,
        checkpoint_path: &Path,
        rank: usize,
        ranks: usize,
    ) -> Result<Recorder, RunError> {
        let d = &plan.dir;
        let (a, t_scale) = front_scales(case);
        let reopen = |name: &str, header: &[&str]| -> Result<CsvHistory, RunError> {
            let mut h = CsvHistory::open_append(&d.join(name), header)?;
            h.truncate_after(checkpoint.time)?;
            Ok(h)
        };
        let mut pvd = Pvd::read(&d.join(PVD_FILE))?;
        let written = usize::try_from(checkpoint.output_counter).unwrap_or(usize::MAX);
        if pvd.entries().len() < written {
            // The collection is written before the checkpoint that counts its entries.
            return Err(output::CheckpointError::Malformed {
                path: checkpoint_path.to_owned(),
                message: format!(
                    "it counts {written} particle files, but `{}` lists {}",
                    pvd.path().display(),
                    pvd.entries().len()
                ),
            }
            .into());
        }
        let histories = if rank == 0 {
            pvd.truncate(written)?;
            Some(Histories {
                steps: reopen("steps.csv", &STEPS_HEADER)?,
                probes: reopen("probes.csv", &Self::probe_header(probes))?,
                front: reopen("front.csv", &FRONT_HEADER)?,
                gauges: match case.gauges.is_empty() {
                    true => None,
                    false => Some(reopen(GAUGES_FILE, &Self::gauge_header(case))?),
                },
            })
        } else {
            pvd.truncate_unwritten(written);
            None
        };
        Ok(Recorder {
            histories,
            pvd,
            rank,
            ranks,
            probe: probes.tracked(),
            area: probes.area.clone(),
            gauges: gauges::Gauges::of_case(case),
            a,
            t_scale,
            output_counter: checkpoint.output_counter,
            next_output_time: checkpoint.next_output_time,
            next_checkpoint_time: checkpoint.time + plan.checkpoint_interval,
            checkpoint_origin: checkpoint.time,
            last_checkpoint_wall: Instant::now(),
            surface_case: case.run.surface.then(|| case.clone()),
            plan,
        })
    }

    /// Records the state after a step in the histories (the particle file that may be due is
    /// [`Recorder::frame_if_due`]'s). Collective: the probes and the front are reduced over
    /// the ranks.
    pub fn record<const D: usize>(
        &mut self,
        sim: &mut Simulation<D>,
        r: &StepReport,
    ) -> Result<(), RunError> {
        let probes = self.probe_pressures(sim);
        let x = front(sim);
        let heights = if self.gauges.is_empty() {
            Vec::new()
        } else {
            self.gauges.heights(sim)
        };
        let Some(h) = &mut self.histories else {
            return Ok(());
        };
        h.steps.row(&[
            CsvValue::from(sim.step as i64),
            sim.time.into(),
            r.dt.into(),
            r.solve.iterations.into(),
            r.solve.reason.as_str().into(),
            r.solve.residual.into(),
            r.u_max.into(),
            r.n_fluid.into(),
            r.unknowns.into(),
            r.collisions.into(),
        ])?;
        let mut row = vec![sim.time];
        row.extend(probes);
        h.probes.row_f64(&row)?;
        h.front
            .row_f64(&[sim.time, x, sim.time * self.t_scale, x / self.a])?;
        if let Some(g) = &mut h.gauges {
            let mut row = vec![sim.time];
            row.extend(heights);
            g.row_f64(&row)?;
        }
        Ok(())
    }

    /// The pressure at each probe's particle, from the rank that owns it; NaN once it has
    /// spilled out of the tank (on no rank). Collective.
    fn probe_pressures<const D: usize>(&mut self, sim: &mut Simulation<D>) -> Vec<f64> {
        let n = self.probe.len();
        // Per probe the pressure, where owned (else 0), then whether owned here.
        let mut found = vec![0.0; 2 * n];
        let p = &sim.particles;
        let owned = &p.id[..p.n_owned];
        for (k, (id, index)) in self.probe.iter_mut().enumerate() {
            if let Some(a) = &self.area[k] {
                // An area: the sum and the count of the wall and fluid particles in it.
                for i in 0..p.n_owned {
                    if matches!(p.kind[i], Kind::Wall | Kind::Fluid)
                        && in_area(a, p.position[i].as_slice())
                    {
                        (found[k], found[n + k]) = (found[k] + p.pressure[i], found[n + k] + 1.0);
                    }
                }
                continue;
            }
            let Some(i) = *index else { continue };
            // Spilled particles left, and under MPI particles move between ranks: find the
            // probe's particle again by its id.
            let here = if owned.get(i) == Some(id) {
                Some(i)
            } else {
                owned.iter().position(|x| x == id)
            };
            if let Some(i) = here {
                *index = Some(i);
                (found[k], found[n + k]) = (p.pressure[i], 1.0);
            }
        }
        sim.exchange().sum_f64s(&mut found);
        (0..n)
            .map(|k| {
                if self.area[k].is_some() {
                    // The mean over the area, NaN while it holds no particle.
                    found[k] / found[n + k]
                } else if found[n + k] > 0.0 {
                    found[k]
                } else {
                    // A fluid particle that spilled: NaN from then on.
                    self.probe[k].1 = None;
                    f64::NAN
                }
            })
            .collect()
    }

    /// Writes a particle file when the simulation has reached the next output time: at the
    /// first step that ends at or after it. (The steps are not shortened to meet output times:
    /// MPS pressures depend on Δt, and frames taken after odd short steps would be biased.)
    pub fn frame_if_due<const D: usize>(
        &mut self,
        sim: &mut Simulation<D>,
    ) -> Result<(), RunError> {
        if sim.time + TIME_TOLERANCE < self.next_output_time {
            return Ok(());
        }
        // The output times are k · output_interval from t = 0, where every run starts.
        self.next_output_time = next_on_grid(0.0, self.plan.output_interval, sim.time);
        self.write_frame(sim)
    }

    /// Writes the current particles as the next particle file and lists it in the `.pvd`.
    ///
    /// Under MPI each rank writes its owned particles as a piece (`particles_NNNNN_R.vtu`),
    /// and rank 0, once every piece is there, the `.pvtu` that joins them, and lists that.
    /// Collective.
    pub fn write_frame<const D: usize>(&mut self, sim: &mut Simulation<D>) -> Result<(), RunError> {
        if self
            .pvd
            .entries()
            .last()
            .is_some_and(|e| (e.time - sim.time).abs() < 1e-9)
        {
            return Ok(());
        }
        let frame = snapshot::frame(sim, self.plan.boundary);
        let dir = &self.plan.dir;
        let counter = self.output_counter;
        let name = if self.ranks == 1 {
            let name = vtu_name(counter);
            output::write_vtu(&dir.join(&name), &frame)?;
            name
        } else {
            let piece = output::write_vtu(&dir.join(piece_name(counter, self.rank)), &frame);
            agreed(sim, piece.map_err(RunError::from))?;
            let name = pvtu_name(counter);
            if self.rank == 0 {
                let pieces: Vec<String> = (0..self.ranks).map(|r| piece_name(counter, r)).collect();
                let written = output::write_pvtu(&dir.join(&name), &pieces);
                agreed(sim, written.map_err(RunError::from))?;
            } else {
                agreed(sim, Ok(()))?;
            }
            name
        };
        if let Some(case) = &self.surface_case {
            // The case asks for the free surface with every frame, as `mps surface` makes it
            // (under MPI by rank 0, from the whole frame).
            let made = if self.rank == 0 {
                let dir = dir.join("surface");
                let whole = if self.ranks == 1 {
                    Ok(frame)
                } else {
                    output::read_frame(&self.plan.dir.join(&name))
                };
                std::fs::create_dir_all(&dir)
                    .map_err(|e| OutputError::io("create", &dir, e))
                    .and(whole)
                    .map_err(RunError::from)
                    .and_then(|whole| {
                        let index = counter as usize;
                        surface::write_frame_surface(
                            case,
                            &whole,
                            &FrameSurface::default(),
                            &dir,
                            index,
                        )
                        .map(drop)
                        .map_err(RunError::from)
                    })
            } else {
                Ok(())
            };
            agreed(sim, made)?;
        }
        let listed = if self.rank == 0 {
            self.pvd.push(sim.time, &name)
        } else {
            self.pvd.push_unwritten(sim.time, &name)
        };
        agreed(sim, listed.map_err(RunError::from))?;
        self.output_counter += 1;
        Ok(())
    }

    /// Whether a checkpoint is due, by simulated or by wall time.
    fn checkpoint_due(&self, time: f64) -> bool {
        time + TIME_TOLERANCE >= self.next_checkpoint_time
            || self.last_checkpoint_wall.elapsed().as_secs_f64()
                >= self.plan.checkpoint_wall_interval
    }

    /// Writes a checkpoint of the current state (keeping the newest two). Collective.
    pub fn write_checkpoint<const D: usize>(
        &mut self,
        sim: &mut Simulation<D>,
        case: &Case,
    ) -> Result<(), RunError> {
        let c = self.checkpoint(sim, case);
        let time = sim.time;
        self.store_checkpoint(&c, time, sim)
    }

    /// The current state as a checkpoint, with this recorder's counters (on rank 0; empty on
    /// the others). Collective.
    pub fn checkpoint<const D: usize>(&self, sim: &mut Simulation<D>, case: &Case) -> Checkpoint {
        snapshot::checkpoint(sim, case, self.output_counter, self.next_output_time)
    }

    /// Writes `c` (of the state at `c.time`; rank 0 writes), keeping the newest two, and resets
    /// the intervals. Collective.
    fn store_checkpoint<const D: usize>(
        &mut self,
        c: &Checkpoint,
        time: f64,
        sim: &mut Simulation<D>,
    ) -> Result<(), RunError> {
        let written = if self.rank == 0 {
            output::write_checkpoint(&self.plan.dir, c, 2).map(drop)
        } else {
            Ok(())
        };
        agreed(sim, written.map_err(RunError::from))?;
        self.next_checkpoint_time =
            next_on_grid(self.checkpoint_origin, self.plan.checkpoint_interval, time);
        self.last_checkpoint_wall = Instant::now();
        Ok(())
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.plan.dir
    }
}

/// Steps `sim` to `end_time`, recording each step and calling `on_step` after it.
///
/// The run steps at the stable Δt; only the last one or two steps are shortened to meet the end
/// time ([`Simulation::dt_towards`]). A run resumed to a later end time must not inherit those
/// shortened steps, or it would not end where a run that was never stopped does: so the final
/// checkpoint is of the state before them (the last one the unstopped run also passes through),
/// and a resume re-runs them at the stable Δt. Periodic checkpoints are not written during them
/// either. The final particle file is of the end time itself.
///
/// Nor may a resume inherit a fresh preconditioner where the unstopped run kept one
/// (`-mps_pc_reuse_steps`): with a solver that may keep one, the final checkpoint is of the last
/// state after which it started afresh ([`PressureSolver::fresh_next`]; at most the reuse's
/// steps back), of which the run keeps a copy, and a resume re-runs the steps since. So a run
/// stopped at its end time, by a signal or by `--max-steps`, resumes bit for bit whatever the
/// solver keeps.
///
/// When `stop` is raised (by a signal handler), the step under way finishes, a checkpoint and
/// the current particles are written, and the run returns with `interrupted` set. A failed
/// step leaves the simulation at the last good state; that state is written (a checkpoint and
/// particles) before the error is returned, so nothing computed is lost.
///
/// The final checkpoint is written before the final particle file, and whatever becomes of
/// that file (an error is returned after): so a frame that cannot be written never costs the
/// state. The checkpoint counts the particle files before the final one, so a resume drops that
/// file (the end time's, or the stopping time's) and writes exactly the files a run that was
/// never stopped writes. When a row of the histories cannot be written, no checkpoint of the
/// state after it is, since the histories of a resume from it would miss the row.
pub fn run_to<const D: usize>(
    case: &Case,
    sim: &mut Simulation<D>,
    solver: &mut dyn PressureSolver,
    end_time: f64,
    rec: &mut Recorder,
    stop: &AtomicBool,
    mut on_step: impl FnMut(&Simulation<D>, &StepReport),
) -> Result<RunSummary, RunError> {
    let start = Instant::now();
    let timers_before = sim.timers.clone();
    let mut summary = RunSummary::default();
    let mut iterations = 0usize;
    // The state of the final checkpoint, when it is not the current one: the last state
    // before the first step shortened to meet the end time after which the solver started
    // afresh. Copied at every such state when the solver may keep a preconditioner (else at
    // the first shortened step, where it starts afresh anyway).
    let mut resumable: Option<(Checkpoint, f64)> = None;
    let keeps = solver.may_keep();
    if keeps && solver.fresh_next() {
        resumable = Some((rec.checkpoint(sim, case), sim.time));
    }
    let mut shortened = false;
    // Whether every step taken is in the histories.
    let mut recorded = true;
    let result = loop {
        // A signal reaches each rank on its own: they stop together.
        let stopping = stop.load(Ordering::SeqCst);
        if sim.exchange().any(stopping) {
            summary.interrupted = true;
            break Ok(());
        }
        let Some(dt) = sim.dt_towards(end_time) else {
            break Ok(());
        };
        if !shortened && dt < sim.stable_dt() {
            shortened = true;
            if solver.fresh_next() {
                resumable = Some((rec.checkpoint(sim, case), sim.time));
            }
        }
        let report = match sim.step(solver, dt) {
            Ok(r) => r,
            Err(e) => break Err(RunError::from(e)),
        };
        let t = Instant::now();
        let recorded_here = rec.record(sim, &report);
        if let Err(e) = agreed(sim, recorded_here) {
            recorded = false;
            break Err(e);
        }
        let fresh = solver.fresh_next();
        let written = rec.frame_if_due(sim).and_then(|()| {
            // A stop request is met at once by the final checkpoint below. The wall clocks of
            // the ranks differ: they write when any of them finds a checkpoint due.
            let due = !stop.load(Ordering::SeqCst) && rec.checkpoint_due(sim.time) && fresh;
            let due = !shortened && sim.exchange().any(due);
            if (keeps && fresh && !shortened) || due {
                let c = rec.checkpoint(sim, case);
                let stored = match due {
                    true => rec.store_checkpoint(&c, sim.time, sim),
                    false => Ok(()),
                };
                if keeps {
                    resumable = Some((c, sim.time));
                }
                stored
            } else {
                Ok(())
            }
        });
        sim.timers.add(Phase::Output, t.elapsed().as_secs_f64());
        summary.steps += 1;
        iterations += report.solve.iterations;
        summary.max_iterations = summary.max_iterations.max(report.solve.iterations);
        summary.pc_setups += report.solve.setups;
        if let Err(e) = written {
            break Err(e);
        }
        on_step(sim, &report);
    };
    // The end, an interruption or a failure: the state reached is written in every case, the
    // checkpoint first. After a failure the checkpoint too is of the last good state, unless
    // that is a shortened step's.
    let t = Instant::now();
    let current = !shortened && (result.is_err() || solver.fresh_next());
    let checkpoint = match (&resumable, recorded) {
        (_, false) => Ok(()),
        (Some((c, time)), true) if !current => rec.store_checkpoint(c, *time, sim),
        _ => rec.write_checkpoint(sim, case),
    };
    let frame = rec.write_frame(sim);
    sim.timers.add(Phase::Output, t.elapsed().as_secs_f64());
    result?;
    checkpoint?;
    frame?;
    summary.time = sim.time;
    summary.wall_seconds = start.elapsed().as_secs_f64();
    summary.mean_iterations = iterations as f64 / summary.steps.max(1) as f64;
    // Only this run's share of the time (a resumed simulation carries the earlier share).
    let mut t = sim.timers.clone();
    t.subtract(&timers_before);
    summary.timers = t;
    Ok(summary)
}
