//! Stage (1), the explicit part: viscosity and gravity give the temporary velocity and position
//!
//! u*_i = u_i + Δt (ν ⟨∇²u⟩_i + g),  r*_i = r_i + Δt u*_i,
//!
//! with the Laplacian model, Eq. (6), at the velocity radius (re = 4.0 l0). Wall and dummy
//! particles are at rest and count in the Laplacian, which makes the walls no-slip.

use crate::model::neighbours::Grid;
use crate::model::operators::laplacian_vector;
use crate::model::particles::{Kind, Particles};
use crate::model::Model;
use crate::step::StepState;
use rayon::prelude::*;

/// u* and r* of `s` for every particle given (owned and halo; only fluid particles move),
/// each owned fluid particle's neighbours found in the search's `grid`, at the positions it
/// was built from.
pub fn predict<const D: usize>(
    p: &Particles<D>,
    grid: &Grid<D>,
    m: &Model<D>,
    s: &mut StepState<D>,
) {
    let dt = s.dt;
    // The fluid particles' radius: the viscous one, or the pressure lists' if larger (the
    // weight drops what lies beyond the viscous one).
    let radius = m.viscous.re.max(m.pressure_search_radius);
    // One pass: each particle's u* and r* together, its neighbours in a buffer of the task's.
    (s.velocity, s.position) = (0..p.len())
        .into_par_iter()
        .map_init(Vec::new, |buf, i| {
            if i >= p.n_owned || p.kind[i] != Kind::Fluid {
                return (p.velocity[i], p.position[i]);
            }
            let near = grid.neighbours(i, &p.position[i], radius, buf);
            let lap = laplacian_vector(i, &p.position, &p.velocity, near, &m.viscous);
            let u = p.velocity[i] + (lap * m.viscosity + m.gravity) * dt;
            (u, p.position[i] + u * dt)
        })
        .unzip();
}
