//! One time step of the MPS method, read top down in [`Simulation::step`]: the paper's
//! algorithm, one call per stage, each stage named for its equation and timing itself.
//!
//! Every stage is a function of the particles it is given (the owned ones followed by a halo)
//! and of the [`StepState`] the stages before it left, and writes only the owned particles'
//! values, so that the same step runs on a part of an MPI run once halos are exchanged between
//! the stages.

pub mod bounds;
pub mod collision;
pub mod correction;
pub mod density;
pub mod exchange;
pub mod explicit;
pub mod pressure;
pub mod solver;
pub mod sparse;
pub mod timer;
pub mod timestep;

use crate::case::{Case, GradientForm, Source};
use crate::model::geometry;
use crate::model::neighbours::{Grid, NeighbourError, NeighbourList, PairValues};
use crate::model::operators::{pair_weights, Kernel};
use crate::model::particles::{Kind, Particles, VecD};
use crate::model::Model;
use crate::step::bounds::{Bounds, Whereabouts};
use crate::step::density::{free_surface, number_densities};
use crate::step::exchange::{Exchange, Serial};
use crate::step::solver::{PressureError, PressureSolver, SolveStats};
use crate::step::timer::{Phase, Timers};

/// Why a step failed, at which step and time. The state is left as it was before the step (the
/// last good state).
#[derive(Debug, thiserror::Error)]
#[error("step {step}, t = {time:.6} s: {kind}")]
pub struct StepError {
    /// Step number.
    pub step: u64,
    /// Time at the step's start, s.
    pub time: f64,
    /// What went wrong.
    pub kind: StepErrorKind,
}

/// What went wrong in a step.
#[derive(Debug, thiserror::Error)]
pub enum StepErrorKind {
    /// The neighbour search failed.
    #[error("neighbour search: {0}")]
    Neighbours(NeighbourError),
    /// The linear solver reported an error.
    #[error("{0}")]
    Solver(PressureError),
    /// The Krylov solver did not converge.
    #[error("the pressure solve diverged: {reason} after {iterations} iterations (residual {residual:.3e})")]
    Diverged {
        /// The solver's reason, e.g. DIVERGED_ITS.
        reason: String,
        /// Iterations done.
        iterations: usize,
        /// Final residual norm.
        residual: f64,
    },
    /// A velocity, position or pressure became NaN or infinite.
    #[error("the {what} of particle {id} is not finite")]
    NonFinite {
        /// `velocity`, `position` or `pressure`.
        what: &'static str,
        /// The particle's id.
        id: u32,
    },
    /// Another rank's step failed, with this error.
    #[error("rank {rank}: {message}")]
    OnRank {
        /// The rank that failed.
        rank: usize,
        /// Its error.
        message: String,
    },
    /// The flow blew up: the Courant condition drove the time step down by six orders of
    /// magnitude (a particle far faster than any in the flow).
    #[error("the flow blew up: a fluid particle moves at {u_max:.3e} m/s, so the Courant condition asks for dt = {dt:.3e} s")]
    Unstable {
        /// The largest fluid speed, m/s.
        u_max: f64,
        /// The time step it asks for, s.
        dt: f64,
    },
    /// A fluid particle went through a wall or flew off.
    #[error("fluid particle {id} escaped the tank, at {position:?} m")]
    Escaped {
        /// The particle's id.
        id: u32,
        /// Where it is.
        position: Vec<f64>,
    },
}

/// What one step did.
#[derive(Debug, Clone, Default)]
pub struct StepReport {
    /// The time step taken, s.
    pub dt: f64,
    /// The pressure solve.
    pub solve: SolveStats,
    /// Largest fluid speed after the step, m/s.
    pub u_max: f64,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Unknowns of the PPE.
    pub unknowns: usize,
    /// Colliding pairs.
    pub collisions: usize,
    /// Particles the cluster guard set to p = 0.
    pub guarded: usize,
    /// Ids of the fluid particles that spilled over a wall of the open tank this step (they
    /// leave the simulation).
    pub spilled: Vec<u32>,
}

/// The values of the halo that a stage refreshes from their owners.
#[derive(Debug, Clone, Copy)]
enum Field {
    /// u* and r*.
    Motion,
    /// p^{n+1}.
    Pressure,
}

/// What a step carries from stage to stage: the temporary velocities and positions u* and r*
/// (corrected in place into u^{n+1} and r^{n+1}) and what each stage leaves for the next.
/// Every array holds one value per particle given (owned, then halo).
#[derive(Debug, Clone, Default)]
pub struct StepState<const D: usize> {
    /// Δt, s.
    pub dt: f64,
    /// u*, then u^{n+1}, m/s.
    pub velocity: Vec<VecD<D>>,
    /// r*, then r^{n+1}, m.
    pub position: Vec<VecD<D>>,
    /// u* of the explicit part, before the collisions changed it (owned, then halo), when the
    /// PPE source tells the step's acceleration from the collisions' impulses
    /// ([`Source::Relaxed`]); empty otherwise.
    pub predicted: Vec<VecD<D>>,
    /// n^k, the number density at the step's start positions, when the PPE source reads it.
    pub n_k: Option<Vec<f64>>,
    /// n*, the number density at r* (owned particles).
    pub n_star: Vec<f64>,
    /// Free-surface flags at r*.
    pub surface: Vec<bool>,
    /// p^{n+1}, Pa.
    pub pressure: Vec<f64>,
    /// Colliding pairs.
    pub collisions: usize,
    /// The pressure solve.
    pub solve: SolveStats,
    /// Whether the solver starts afresh next step ([`PressureSolver::fresh_next`]): then, under
    /// MPI, particles migrate to their new owners (a kept preconditioner needs every rank's
    /// unknowns unchanged until it is rebuilt).
    pub fresh_next: bool,
    /// Unknowns of the PPE.
    pub unknowns: usize,
    /// Particles the cluster guard set to p = 0.
    pub guarded: usize,
}

/// A running simulation: the particles, the time, and what the last step left. Under MPI,
/// this rank's part of them: its owned particles, then its halo.
pub struct Simulation<const D: usize> {
    /// The resolved model.
    pub model: Model<D>,
    /// The particles.
    pub particles: Particles<D>,
    /// Simulated time, s.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// The number density n* of the last step (the initial one before the first).
    pub number_density: Vec<f64>,
    /// The free-surface flags of the last step.
    pub free_surface: Vec<bool>,
    /// Wall time per phase, summed over the steps.
    pub timers: Timers,
    bounds: Bounds<D>,
    lists: Lists<D>,
    /// The other ranks ([`Serial`] on one process).
    exchange: Box<dyn Exchange<D>>,
}

impl<const D: usize> std::fmt::Debug for Simulation<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("time", &self.time)
            .field("step", &self.step)
            .field("particles", &self.particles.len())
            .field("owned", &self.particles.n_owned)
            .field("rank", &self.exchange.rank())
            .field("ranks", &self.exchange.ranks())
            .finish()
    }
}

/// The neighbour lists and pair weights, kept from step to step so that their storage is
/// reused, and the search's cell grid until the explicit part has walked it.
struct Lists<const D: usize> {
    /// The search's grid, until the explicit part's walk over it has filled the lists.
    grid: Option<Grid<D>>,
    /// At the pressure operators' radius (fluid and wall particles).
    short: NeighbourList,
    /// The pair weights of the short list at r*.
    weights: PairWeights,
}

impl<const D: usize> Default for Lists<D> {
    fn default() -> Self {
        Lists {
            grid: None,
            short: NeighbourList::default(),
            weights: PairWeights::default(),
        }
    }
}

impl<const D: usize> std::fmt::Debug for Lists<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lists {{ short: {} entries }}", self.short.total())
    }
}

/// The pair weights of the short list at r*, one set per distinct kernel of the pressure
/// operators, computed on first use in a step: the number density, the PPE Laplacian and the
/// pressure gradient share one set when they share a kernel (as in the paper).
#[derive(Clone, Default)]
struct PairWeights {
    sets: Vec<(Kernel, PairValues<f64>)>,
    /// Sets computed this step (the first ones of `sets`).
    fresh: usize,
}

impl PairWeights {
    /// Forgets this step's weights, keeping their storage.
    fn clear(&mut self) {
        self.fresh = 0;
    }

    /// The weights of `kernel` for the pairs of `list` at `position`.
    fn of<const D: usize>(
        &mut self,
        kernel: &Kernel,
        position: &[VecD<D>],
        list: &NeighbourList,
    ) -> &PairValues<f64> {
        let k = match self.sets[..self.fresh]
            .iter()
            .position(|(k, _)| k == kernel)
        {
            Some(k) => k,
            None => {
                if self.fresh == self.sets.len() {
                    self.sets.push((*kernel, PairValues::default()));
                }
                let (k, w) = &mut self.sets[self.fresh];
                *k = *kernel;
                pair_weights(kernel, position, list, w);
                self.fresh += 1;
                self.fresh - 1
            }
        };
        &self.sets[k].1
    }
}

impl<const D: usize> Simulation<D> {
    /// The initial state of a case: particles on the lattice, at rest, p = 0.
    pub fn new(case: &Case) -> Self {
        let particles = geometry::build::<D>(case);
        Self::from_particles(case, particles, 0.0, 0)
    }

    /// A state from given particles (a restart, or a test's own arrangement).
    pub fn from_particles(case: &Case, particles: Particles<D>, time: f64, step: u64) -> Self {
        Self::from_particles_on(case, particles, time, step, Box::new(Serial))
    }

    /// As [`Simulation::from_particles`], on the ranks of `exchange`: every rank is given
    /// every particle (the same ones), and keeps those of its part, with its halo.
    pub fn from_particles_on(
        case: &Case,
        mut particles: Particles<D>,
        time: f64,
        step: u64,
        mut exchange: Box<dyn Exchange<D>>,
    ) -> Self {
        let (mut n, mut surface) = (Vec::new(), Vec::new());
        exchange.adopt(&mut particles, &mut n, &mut surface);
        let mut sim = Simulation {
            model: Model::<D>::new(case),
            particles,
            time,
            step,
            number_density: Vec::new(),
            free_surface: Vec::new(),
            timers: Timers::default(),
            bounds: Bounds::of_case(case),
            lists: Lists::default(),
            exchange,
        };
        sim.refresh_density();
        sim.exchange.take_seconds();
        sim
    }

    /// The other ranks, for what the run reduces over them (probes, front, frames,
    /// checkpoints).
    pub fn exchange(&mut self) -> &mut dyn Exchange<D> {
        &mut *self.exchange
    }

    /// The owned particles (all on one process).
    pub fn owned(&self) -> std::ops::Range<usize> {
        0..self.particles.n_owned
    }

    /// Recomputes the number density and free surface at the current positions (for output).
    pub fn refresh_density(&mut self) {
        let p = &self.particles;
        if let Ok(nb) = NeighbourList::build(&p.position, p.n_owned, self.model.number_density.re) {
            self.number_density =
                number_densities(&p.position, p.n_owned, &nb, &self.model.number_density);
            self.free_surface = free_surface(
                &p.kind[..p.n_owned],
                &self.number_density,
                self.model.numerics.beta,
                self.model.number_density.n0,
            );
        }
    }

    /// The largest fluid speed, of every rank, m/s.
    pub fn u_max(&mut self) -> f64 {
        let u = timestep::max_fluid_speed(&self.particles);
        self.exchange.max(u)
    }

    /// The time step the Courant condition allows now (on every rank).
    pub fn stable_dt(&mut self) -> f64 {
        let u_max = self.u_max();
        timestep::courant_dt_at(u_max, &self.model)
    }

    /// The step to take towards `end_time`, or `None` when it is reached: the stable step,
    /// but for the last one or two.
    ///
    /// A short step must not happen: the correction velocity is a displacement over Δt and the
    /// PPE source scales with 1/Δt², so a step of a small fraction of the stable one gives
    /// spurious velocities and pressures (two half steps at every output time, from a remainder
    /// a round-off over a whole step, once gave pressures 40% low). So a remainder within
    /// round-off of one step is taken whole, and one of between one and two steps is split in
    /// two: no step is shorter than half a stable one, and only the last two can be short.
    pub fn dt_towards(&mut self, end_time: f64) -> Option<f64> {
        let dt = self.stable_dt();
        let remaining = end_time - self.time;
        if remaining <= 1e-9 * dt {
            None
        } else if remaining <= dt * (1.0 + 1e-9) {
            Some(remaining)
        } else if remaining < 2.0 * dt {
            Some(0.5 * remaining)
        } else {
            Some(dt)
        }
    }

    /// Advances one step of at most `dt_limit` seconds: the paper's algorithm, a stage per
    /// call. On failure the state is unchanged.
    pub fn step(
        &mut self,
        solver: &mut dyn PressureSolver,
        dt_limit: f64,
    ) -> Result<StepReport, StepError> {
        let (step, time) = (self.step, self.time);
        let mut s = StepState::default();
        let stages = || -> Result<StepReport, StepErrorKind> {
            self.time_step(&mut s, dt_limit)?; // Δt: the Courant condition
            self.neighbour_search(&mut s)?; // one search serves every operator
            self.explicit_part(&mut s)?; // (1) viscosity (Eq. 6) and gravity: u*, r*, and the lists
            self.refresh_halo(&mut s, Field::Motion); // the halo's u*, r*
            self.collisions(&mut s)?; // (2) close, approaching pairs bounce
            self.number_density(&mut s)?; // (3) n* (Eq. 3) at r*, and the free surface
            self.pressure(&mut s, solver)?; // (4) the PPE (Eq. 6), solved by the solver
            self.refresh_halo(&mut s, Field::Pressure); // the halo's p^{n+1}
            self.correction(&mut s)?; // (5) the pressure gradient (Eq. 5): u^{n+1}, r^{n+1}
            self.commit(s) // every value checked, the new state replaces the old
        };
        let result = stages().map_err(|kind| StepError { step, time, kind });
        let seconds = self.exchange.take_seconds();
        self.timers.add(Phase::Communication, seconds);
        result
    }

    /// Overwrites the halo's values of `field` with their owners' (nothing on one process).
    fn refresh_halo(&mut self, s: &mut StepState<D>, field: Field) {
        let x = &mut *self.exchange;
        match field {
            Field::Motion => {
                x.refresh_vectors(&mut s.velocity);
                x.refresh_vectors(&mut s.position);
            }
            Field::Pressure => x.refresh_f64(&mut s.pressure),
        }
    }

    /// A stage's result as every rank sees it: when a rank failed, every rank fails, with the
    /// error of the lowest failing rank (its own on that rank).
    fn agreed<T>(&mut self, r: Result<T, StepErrorKind>) -> Result<T, StepErrorKind> {
        let failure = r.as_ref().err().map(ToString::to_string);
        match (self.exchange.agree(failure), r) {
            (Ok(()), r) | (Err(_), r @ Err(_)) => r,
            (Err((rank, message)), Ok(_)) => Err(StepErrorKind::OnRank { rank, message }),
        }
    }

    /// What a stage reads (the model, the particles at the step's start) and what it may
    /// change (the neighbour lists, the timers), borrowed apart.
    fn parts(&mut self) -> (&Model<D>, &Particles<D>, &mut Lists<D>, &mut Timers) {
        (
            &self.model,
            &self.particles,
            &mut self.lists,
            &mut self.timers,
        )
    }

    /// Δt from the Courant condition on the velocities at the step's start, capped by
    /// `dt_limit` ([`timestep::stable_dt`]).
    fn time_step(&mut self, s: &mut StepState<D>, dt_limit: f64) -> Result<(), StepErrorKind> {
        let u_max = self.u_max();
        let stable = timestep::courant_dt_at(u_max, &self.model);
        if stable < 1e-6 * self.model.numerics.dt_max {
            return Err(StepErrorKind::Unstable { u_max, dt: stable });
        }
        s.dt = stable.min(dt_limit);
        Ok(())
    }

    /// The cell grid of the step's one neighbour search, for the largest radius plus a skin.
    /// The lists are made in the next stage's walk over it ([`explicit::predict`]): fluid and
    /// wall particles get a short list (the pressure operators and the collisions), dummy
    /// particles none, since no operator is evaluated at them; the viscous term reads the fluid
    /// particles' long lists as they are found, never stored (they would be the largest
    /// structure of a 3D step).
    fn neighbour_search(&mut self, _: &mut StepState<D>) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = self.parts();
        lists.weights.clear();
        lists.grid = None;
        let found = timers
            .time(Phase::NeighbourSearch, || {
                Grid::new(&p.position, m.search_radius)
            })
            .map(|grid| lists.grid = Some(grid))
            .map_err(StepErrorKind::Neighbours);
        self.agreed(found)
    }

    /// (1) The explicit part: viscosity (Eq. 6 at the velocity radius) and gravity, summed in
    /// the walk over the search's grid that fills the short lists. The grid is dropped after
    /// it, before the PPE's matrix and preconditioner are made.
    fn explicit_part(&mut self, s: &mut StepState<D>) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = self.parts();
        let grid = lists.grid.take().expect("the search's grid");
        let short = &mut lists.short;
        timers.time(Phase::Explicit, || explicit::predict(p, &grid, short, m, s));
        Ok(())
    }

    /// (2) The collision model, when the case has it on (then the halo's u* and r* are
    /// refreshed again).
    fn collisions(&mut self, s: &mut StepState<D>) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = self.parts();
        if m.numerics.collision.enabled {
            timers.time(Phase::Collision, || {
                if m.numerics.ppe.source == Source::Relaxed {
                    s.predicted.clone_from(&s.velocity);
                }
                collision::collide(p, &lists.short, m, s)
            });
            self.refresh_halo(s, Field::Motion);
        }
        Ok(())
    }

    /// (3) The number density n* (Eq. 3) at r*, and the free surface n* < β n0.
    fn number_density(&mut self, s: &mut StepState<D>) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = self.parts();
        timers.time(Phase::NumberDensity, || {
            let w = lists
                .weights
                .of(&m.number_density, &s.position, &lists.short);
            density::number_density_and_surface(p, &lists.short, w, m, s);
        });
        Ok(())
    }

    /// (4) The PPE with the Laplacian model (Eq. 6), assembled in Rust and solved by the
    /// pressure solver, warm started from the previous pressure.
    fn pressure(
        &mut self,
        s: &mut StepState<D>,
        solver: &mut dyn PressureSolver,
    ) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = (
            &self.model,
            &self.particles,
            &mut self.lists,
            &mut self.timers,
        );
        let x = &mut *self.exchange;
        let ppe = timers.time(Phase::Assembly, || {
            let w = lists.weights.of(&m.laplacian, &s.position, &lists.short);
            pressure::assemble(p, s, &lists.short, w, m, x)
        });
        (s.unknowns, s.guarded) = (ppe.unknowns, ppe.guarded);
        s.predicted = Vec::new(); // only the source reads it: not kept through the solve
        let solved = pressure::solve(ppe, &p.pressure, solver, m.numerics.ppe.clamp_negative);
        let (pressure, solve) = self.agreed(solved)?;
        let timers = &mut self.timers;
        timers.add(Phase::SolverSetup, solve.setup_seconds);
        timers.add(Phase::Solve, solve.solve_seconds);
        (s.pressure, s.solve) = (pressure, solve);
        s.fresh_next = solver.fresh_next();
        Ok(())
    }

    /// (5) The pressure gradient (Eq. 5 with p̂_i = min_j p_j, or the case's form) corrects u*
    /// and r*; then particle shifting, when the case asks for it.
    fn correction(&mut self, s: &mut StepState<D>) -> Result<(), StepErrorKind> {
        let (m, p, lists, timers) = (
            &self.model,
            &self.particles,
            &mut self.lists,
            &mut self.timers,
        );
        let x = &mut *self.exchange;
        timers.time(Phase::Correction, || {
            let w = lists.weights.of(&m.gradient, &s.position, &lists.short);
            // p̂ only where the form reads it: the difference and sum forms do not.
            let mut p_hat = match m.numerics.gradient {
                GradientForm::Min | GradientForm::Cmps => {
                    correction::min_pressure(p, &lists.short, w, &s.pressure)
                }
                GradientForm::Difference | GradientForm::Sum => Vec::new(),
            };
            if m.numerics.gradient == GradientForm::Cmps {
                // CMPS reads the neighbours' p̂ too: the halo's from their owners.
                p_hat.resize(p.len(), 0.0);
                x.refresh_f64(&mut p_hat);
            }
            correction::correct(p, &lists.short, w, m, &p_hat, s);
        });
        if self.model.numerics.shifting > 0.0 {
            // Shifting reads the neighbours' corrected positions and free-surface flags: the
            // halo's from their owners, so that every rank shifts as one process would.
            self.refresh_halo(s, Field::Motion);
            let mut surface = s.surface.clone();
            surface.resize(self.particles.len(), false);
            self.exchange.refresh_flags(&mut surface);
            let (m, p, lists, timers) = self.parts();
            timers.time(Phase::Correction, || {
                let w = lists.weights.of(&m.gradient, &s.position, &lists.short);
                correction::shift(p, &lists.short, w, m, &surface, s);
            });
        }
        Ok(())
    }

    /// The new state replaces the old, once every value is finite and no fluid particle
    /// escaped; then the particles that spilled out of the open tank leave.
    ///
    /// Then, under MPI, the particles that crossed into another rank's part move there and
    /// the halo is rebuilt for the next step (a no-op on one process).
    fn commit(&mut self, s: StepState<D>) -> Result<StepReport, StepErrorKind> {
        let checked = self.check(&s);
        self.agreed(checked)?;
        self.particles.velocity = s.velocity;
        self.particles.position = s.position;
        self.particles.pressure = s.pressure;
        self.number_density = s.n_star;
        self.free_surface = s.surface;
        self.time += s.dt;
        self.step += 1;
        self.particles.drop_halo();
        let spilled = self.remove_spilled();
        let x = &mut *self.exchange;
        // A spill changes the unknowns anyway: the particles may as well move then too.
        let migrate = s.fresh_next || x.any(!spilled.is_empty());
        x.redistribute(
            &mut self.particles,
            &mut self.number_density,
            &mut self.free_surface,
            migrate,
        );
        let n_fluid = x.sum(self.particles.count(Kind::Fluid) as u64) as usize;
        let collisions = x.sum(s.collisions as u64) as usize;
        Ok(StepReport {
            dt: s.dt,
            solve: s.solve,
            u_max: self.u_max(),
            n_fluid,
            unknowns: s.unknowns,
            collisions,
            guarded: s.guarded,
            spilled,
        })
    }

    /// Removes the owned fluid particles that have passed over a wall, returning their ids.
    fn remove_spilled(&mut self) -> Vec<u32> {
        let p = &self.particles;
        let gone: Vec<bool> = (0..p.n_owned)
            .map(|i| {
                p.kind[i] == Kind::Fluid
                    && self.bounds.locate(&p.position[i]) == Whereabouts::Spilled
            })
            .collect();
        let ids: Vec<u32> = (0..p.n_owned)
            .filter(|&i| gone[i])
            .map(|i| p.id[i])
            .collect();
        if !ids.is_empty() {
            self.particles.retain(|i| !gone[i]);
            fn keep<T: Copy>(v: &mut Vec<T>, gone: &[bool]) {
                *v = v
                    .iter()
                    .zip(gone)
                    .filter(|(_, &g)| !g)
                    .map(|(&x, _)| x)
                    .collect();
            }
            keep(&mut self.number_density, &gone);
            keep(&mut self.free_surface, &gone);
        }
        ids
    }

    /// Every owned pressure finite, every fluid velocity and position finite and in bounds.
    fn check(&self, s: &StepState<D>) -> Result<(), StepErrorKind> {
        let p = &self.particles;
        let bad = |what, i: usize| StepErrorKind::NonFinite { what, id: p.id[i] };
        for i in 0..p.n_owned {
            if !s.pressure[i].is_finite() {
                return Err(bad("pressure", i));
            }
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            if s.velocity[i].iter().any(|c| !c.is_finite()) {
                return Err(bad("velocity", i));
            }
            if s.position[i].iter().any(|c| !c.is_finite()) {
                return Err(bad("position", i));
            }
            if self.bounds.locate(&s.position[i]) == Whereabouts::Escaped {
                return Err(StepErrorKind::Escaped {
                    id: p.id[i],
                    position: s.position[i].iter().copied().collect(),
                });
            }
        }
        Ok(())
    }
}
