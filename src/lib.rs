//! # mps
//!
//! The Moving Particle Semi-implicit method (Koshizuka & Oka 1996) for incompressible
//! free-surface flow, with the standard, logarithmic (Kakuda et al.) and Kondo–Koshizuka weight
//! functions, and its pressure Poisson equation solved by PETSc.
//!
//! The time step is [`step::Simulation::step`]: read it top down for the paper's algorithm.
//! The folders are the layers, in the order the data flows; each uses only those above it here:
//!
//! * [`case`]: a case file (TOML) read and validated.
//! * [`model`]: the particles, the weight functions, the operators, the neighbour search, the
//!   initial lattice, and the model resolved from a case.
//! * [`step`]: one time step, a stage per equation, the pressure solver trait, and the hook
//!   through which a decomposed run exchanges its halo between the stages.
//! * [`domain`]: the decomposition over MPI ranks: slabs, halos, migration, rebalancing.
//! * [`petsc`]: the only `unsafe`: PETSc's objects, and the PETSc pressure solver.
//! * [`run`]: the run loop, its recorder (histories, probes, front), snapshots.
//! * [`output`]: the files a run writes (VTK, CSV, run record, checkpoints).
//! * [`surface`]: the free surface (colour field, marching cubes, POV-Ray).
//! * [`study`]: the paper's study and the solver study, their plots and validation data.

#![deny(unsafe_code)]

pub mod case;
pub mod domain;
pub mod model;
pub mod output;
#[allow(unsafe_code)]
pub mod petsc;
pub mod run;
pub mod step;
pub mod study;
pub mod surface;
