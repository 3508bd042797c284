//! # mps
//!
//! The Moving Particle Semi-implicit method (Koshizuka & Oka 1996) for incompressible
//! free-surface flow, with the standard, logarithmic (Kakuda et al.) and Kondo–Koshizuka weight
//! functions, and its pressure Poisson equation solved by PETSc.

pub mod sparse;
pub mod surface;
