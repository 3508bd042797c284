//! Stage (2), the collision model (Koshizuka et al.): two particles closer than α l0 (α = 0.5 by
//! default; for a fluid and a wall or dummy particle the case's wall distance, which closes the
//! wall's lattice: [`crate::case::Collision::wall_default`]) that approach each other exchange
//! momentum along the line joining them, keeping a fraction e (the restitution, 0.2) of their
//! approach velocity.
//!
//! For a fluid pair of equal mass the change of particle i is
//! Δu_i = (1 + e)/2 (v_ij · n_ij) n_ij, with v_ij = u_j − u_i and n_ij the unit vector from i
//! to j, taken only when v_ij · n_ij < 0; a wall or dummy particle, fixed, counts as infinitely
//! heavy: Δu_i = (1 + e)(v_ij · n_ij) n_ij. All pairs are taken from the velocities before any
//! collision (a Jacobi sweep), so the result does not depend on the order of the pairs, and the
//! positions move by Δt Δu_i.

use crate::model::neighbours::NeighbourList;
use crate::model::particles::{Kind, Particles, VecD};
use crate::model::Model;
use crate::step::StepState;
use rayon::prelude::*;

/// Applies the collision model to u* and r* of `s` in place, counting in `s.collisions` the
/// colliding pairs seen from the fluid side (a pair of fluid particles counts twice).
pub fn collide<const D: usize>(
    p: &Particles<D>,
    neighbours: &NeighbourList,
    m: &Model<D>,
    s: &mut StepState<D>,
) {
    let (velocity, position, dt) = (&mut s.velocity, &mut s.position, s.dt);
    let col = &m.numerics.collision;
    let (fluid_d2, wall_d2) = (
        (col.distance * m.l0).powi(2),
        (col.wall_distance * m.l0).powi(2),
    );
    let e = col.restitution;
    let changes: Vec<(VecD<D>, usize)> = (0..p.n_owned)
        .into_par_iter()
        .map(|i| {
            let mut du = VecD::<D>::zeros();
            let mut hits = 0;
            if p.kind[i] != Kind::Fluid {
                return (du, 0);
            }
            for &j in neighbours.of(i) {
                let j = j as usize;
                let r = position[j] - position[i];
                let r2 = r.norm_squared();
                let fluid = p.kind[j] == Kind::Fluid;
                if r2 >= if fluid { fluid_d2 } else { wall_d2 } || r2 == 0.0 {
                    continue;
                }
                let n = r / r2.sqrt();
                let vn = (velocity[j] - velocity[i]).dot(&n);
                if vn < 0.0 {
                    let share = if fluid { 0.5 * (1.0 + e) } else { 1.0 + e };
                    du += n * (share * vn);
                    hits += 1;
                }
            }
            (du, hits)
        })
        .collect();
    let mut hits = 0;
    for (i, (du, h)) in changes.into_iter().enumerate() {
        velocity[i] += du;
        position[i] += du * dt;
        hits += h;
    }
    s.collisions = hits;
}
