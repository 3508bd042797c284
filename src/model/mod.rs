//! The numerical model of a case, resolved once before the first step: one [`Kernel`] per
//! operator (with n0 and λ from the initial lattice), and the physical constants as vectors.

pub mod footprint;
pub mod geometry;
pub mod neighbours;
pub mod operators;
pub mod particles;
pub mod shape;
pub mod weight;

use crate::case::{Case, Numerics, SurfaceRule};
use crate::model::operators::Kernel;
use crate::model::particles::VecD;
use serde::Serialize;

/// Everything the step needs from the case, in the form it needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<const D: usize> {
    /// Initial spacing l0, m.
    pub l0: f64,
    /// ρ, kg/m³.
    pub density: f64,
    /// ν, m²/s.
    pub viscosity: f64,
    /// g, m/s².
    pub gravity: VecD<D>,
    /// The viscous Laplacian's kernel (re = 4.0 l0 in the paper).
    pub viscous: Kernel,
    /// The number density's kernel, for the PPE source and the free-surface test.
    pub number_density: Kernel,
    /// The neighbour-count rule's radius: the number density's plus 0.1 l0, so that it lies
    /// between two shells of the lattice (re = 2.0 l0 and 4.0 l0 are shells: neighbours
    /// drifting across them would change the count by four at once).
    pub count_radius: f64,
    /// N0, the neighbours within `count_radius` on the lattice ([`Kernel::lattice_count`]).
    pub count0: f64,
    /// |F0| of the number density's kernel ([`Kernel::flat_surface_asymmetry`]).
    pub asymmetry0: f64,
    /// The PPE Laplacian's kernel.
    pub laplacian: Kernel,
    /// The pressure gradient's kernel.
    pub gradient: Kernel,
    /// The case's numerical settings (free-surface threshold, Courant number, Δt cap,
    /// collision model, PPE options, ...), as the case gives them.
    pub numerics: Numerics,
    /// Radius of the one neighbour search per step: the largest kernel radius plus a skin, m.
    pub search_radius: f64,
    /// Radius of the short list cut from it for the pressure operators and collisions, m.
    pub pressure_search_radius: f64,
}

/// n0 and λ of one operator, as `mps check` prints them.
#[derive(Debug, Clone, Serialize)]
pub struct KernelSummary {
    /// The operator.
    pub operator: &'static str,
    /// re / l0.
    pub re_over_l0: f64,
    /// n0.
    pub n0: f64,
    /// λ, m².
    pub lambda: f64,
}

/// h of the scan rule ([`SurfaceRule::Scan`]), in l0: on the lattice the region of a
/// particle of the second row then holds the particle above it, and that of a flat surface's
/// particle none of its neighbours. Its reach is 2h.
pub const SCAN_RADIUS: f64 = 1.0;

impl<const D: usize> Model<D> {
    /// Resolves a validated case.
    pub fn new(case: &Case) -> Model<D> {
        assert_eq!(case.dimension, D);
        let n = &case.numerics;
        let l0 = n.l0;
        let k = |re: f64| Kernel::from_lattice::<D>(n.weight, re * l0, l0);
        let number_density = k(n.radius.number_density);
        // The reach of the pressure operators, the collisions and the count rule, in l0.
        let pressure_reach = (n.radius.number_density)
            .max(n.radius.laplacian)
            .max(n.radius.gradient)
            .max(n.collision.distance)
            .max(n.collision.wall_distance)
            .max(if n.surface.counts_neighbours() {
                n.radius.number_density + 0.1
            } else {
                0.0
            })
            .max(if n.surface == SurfaceRule::Scan {
                2.0 * SCAN_RADIUS
            } else {
                0.0
            });
        Model {
            l0,
            count_radius: number_density.re + 0.1 * l0,
            count0: Kernel::from_lattice::<D>(n.weight, number_density.re + 0.1 * l0, l0)
                .lattice_count::<D>(l0),
            asymmetry0: number_density.flat_surface_asymmetry::<D>(l0),
            density: case.physics.density,
            viscosity: case.physics.viscosity,
            gravity: VecD::<D>::from_column_slice(&case.physics.gravity),
            viscous: k(n.radius.viscosity),
            number_density,
            laplacian: k(n.radius.laplacian),
            gradient: k(n.radius.gradient),
            search_radius: (n.radius.max().max(pressure_reach) + n.neighbour_skin) * l0,
            pressure_search_radius: (pressure_reach + n.neighbour_skin) * l0,
            numerics: n.clone(),
        }
    }

    /// n0 and λ of every operator.
    pub fn kernels(&self) -> Vec<KernelSummary> {
        [
            ("viscosity", &self.viscous),
            ("number_density", &self.number_density),
            ("laplacian", &self.laplacian),
            ("gradient", &self.gradient),
        ]
        .into_iter()
        .map(|(operator, k)| KernelSummary {
            operator,
            re_over_l0: k.re / self.l0,
            n0: k.n0,
            lambda: k.lambda,
        })
        .collect()
    }
}
