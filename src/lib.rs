//! # mps
//!
//! The Moving Particle Semi-implicit method (Koshizuka & Oka 1996) for incompressible
//! free-surface flow, with the standard, logarithmic (Kakuda et al.) and Kondo–Koshizuka weight
//! functions, and its pressure Poisson equation solved by PETSc.
//!
//! The time step is [`step::Simulation::step`]: read it top down for the paper's algorithm.
//! Modules, in the order data flows: [`case`] → [`geometry`] → [`particles`] → the step's stages
//! ([`neighbours`], [`explicit`], [`collision`], [`density`], [`pressure`], [`correction`],
//! [`timestep`]) built on [`weight`] and [`operators`].

pub mod case;
pub mod collision;
pub mod correction;
pub mod density;
pub mod explicit;
pub mod geometry;
pub mod model;
pub mod neighbours;
pub mod operators;
pub mod output;
pub mod particles;
pub mod petsc;
pub mod petsc_solver;
pub mod plot;
pub mod poisson;
pub mod pressure;
pub mod run;
pub mod snapshot;
pub mod sparse;
pub mod step;
pub mod study;
pub mod surface;
pub mod threads;
pub mod timer;
pub mod timestep;
pub mod validation;
pub mod weight;
