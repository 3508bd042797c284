//! Stage (1), the explicit part: viscosity and gravity give the temporary velocity and position
//!
//! u*_i = u_i + Δt (ν ⟨∇²u⟩_i + g),  r*_i = r_i + Δt u*_i,
//!
//! with the Laplacian model, Eq. (6), at the velocity radius (re = 4.0 l0). Wall and dummy
//! particles are at rest and count in the Laplacian, which makes the walls no-slip.
//!
//! The step's one neighbour search is made here: the walk over the cells that finds each fluid
//! particle's neighbours at the viscous radius, for its sum, also fills the short lists of the
//! pressure operators, so that no second walk at the shorter radius is made.

use crate::model::neighbours::{Grid, NeighbourList};
use crate::model::operators::laplacian_vector;
use crate::model::particles::{Kind, Particles, VecD};
use crate::model::Model;
use crate::step::StepState;
use rayon::prelude::*;

/// u* and r* of `s` for every particle given (owned and halo; only fluid particles move), in
/// the walk over `grid` (of the positions at the step's start) that fills `short`, the
/// pressure operators' lists: each owned fluid particle's neighbours at the viscous radius are
/// summed as they are found, never stored.
pub fn predict<const D: usize>(
    p: &Particles<D>,
    grid: &Grid<D>,
    short: &mut NeighbourList,
    m: &Model<D>,
    s: &mut StepState<D>,
) {
    let dt = s.dt;
    // The fluid particles' radius: the viscous one, or the pressure lists' if larger (the
    // weight drops what lies beyond the viscous one).
    let radius = m.viscous.re.max(m.pressure_search_radius);
    let mut next: Vec<(VecD<D>, VecD<D>)> = (p.velocity.par_iter().copied())
        .zip(p.position.par_iter().copied())
        .collect();
    short.fill(
        grid,
        &p.position,
        p.n_owned,
        |i| match p.kind[i] {
            Kind::Fluid | Kind::Wall => m.pressure_search_radius,
            Kind::Dummy => 0.0,
        },
        |i| {
            if p.kind[i] == Kind::Fluid {
                radius
            } else {
                0.0
            }
        },
        |i, near| {
            let lap = laplacian_vector(i, &p.position, &p.velocity, near, &m.viscous);
            let u = p.velocity[i] + (lap * m.viscosity + m.gravity) * dt;
            (u, p.position[i] + u * dt)
        },
        &mut next[..p.n_owned],
    );
    (s.velocity, s.position) = next.into_par_iter().unzip();
}
