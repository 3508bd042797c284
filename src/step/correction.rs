//! Stage (5): the pressure gradient, Eq. (5), and the velocity and position correction
//!
//! ⟨∇p⟩_i = (d/n0) Σ_j (p_j − p̂_i)(r_j − r_i) w_ij / |r_j − r_i|²,  p̂_i = min(p_i, min_j p_j),
//! u'_i = −(Δt/ρ)⟨∇p⟩_i,  u^{n+1}_i = u*_i + u'_i,  r^{n+1}_i = r*_i + Δt u'_i,
//!
//! or another [`GradientForm`] of the case (CMPS, the sum or the difference form), and then, when
//! the case asks for it, particle shifting ([`shift`]).
//!
//! With p̂_i, the minimum over the neighbours within the gradient radius, every pair term pushes
//! the particles apart, which keeps the arrangement from clumping (Koshizuka & Oka 1996). Only
//! particles with a pressure (fluid and wall) take part.

use crate::case::GradientForm;
use crate::model::neighbours::{NeighbourList, PairValues};
use crate::model::operators::{gradient, OUTSIDE};
use crate::model::particles::{Kind, Particles, VecD};
use crate::model::Model;
use crate::step::StepState;
use rayon::prelude::*;

/// p̂_i = min(p_i, min_j p_j) over the neighbours with a pressure within the gradient's radius,
/// for the owned particles (`weights` as in [`correct`]).
pub fn min_pressure<const D: usize>(
    p: &Particles<D>,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    pressure: &[f64],
) -> Vec<f64> {
    (0..p.n_owned)
        .into_par_iter()
        .map(|i| {
            let (js, ws) = neighbours.pairs(weights, i);
            let mut p_hat = pressure[i];
            for (&j, &w) in js.iter().zip(ws) {
                let j = j as usize;
                // Inside the radius exactly when the weight is not OUTSIDE.
                if p.kind[j].has_pressure() && pressure[j] < p_hat && w != OUTSIDE {
                    p_hat = pressure[j];
                }
            }
            p_hat
        })
        .collect()
}

/// Corrects u* and r* of the owned fluid particles of `s` in place, from the pressure of `s`.
/// `weights` are those of the gradient's kernel for the pairs of `neighbours` at r*
/// ([`crate::model::operators::pair_weights`]); `p_hat` is [`min_pressure`] of every particle
/// given (owned, then halo), which the min and CMPS forms read (the others take it empty).
pub fn correct<const D: usize>(
    p: &Particles<D>,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    m: &Model<D>,
    p_hat: &[f64],
    s: &mut StepState<D>,
) {
    let (kind, pressure, dt, k) = (&p.kind, &s.pressure, s.dt, &m.gradient);
    let r_star = &s.position;
    let has_pressure = |j: usize| kind[j].has_pressure();
    let du: Vec<VecD<D>> = (0..p.n_owned)
        .into_par_iter()
        .map(|i| {
            if kind[i] != Kind::Fluid {
                return VecD::<D>::zeros();
            }
            let (js, ws) = neighbours.pairs(weights, i);
            let g = match m.numerics.gradient {
                GradientForm::Min => {
                    gradient(i, p_hat[i], r_star, pressure, js, ws, k, has_pressure)
                }
                GradientForm::Difference => {
                    gradient(i, pressure[i], r_star, pressure, js, ws, k, has_pressure)
                }
                GradientForm::Cmps | GradientForm::Sum => {
                    let cmps = m.numerics.gradient == GradientForm::Cmps;
                    let ri = r_star[i];
                    let mut g = VecD::<D>::zeros();
                    for (&j, &w) in js.iter().zip(ws) {
                        let j = j as usize;
                        if w == OUTSIDE || !has_pressure(j) {
                            continue;
                        }
                        let r = r_star[j] - ri;
                        let mut pair = pressure[i] + pressure[j];
                        if cmps {
                            pair -= p_hat[i] + p_hat[j];
                        }
                        g += r * (pair * w / r.norm_squared());
                    }
                    g * (D as f64 / k.n0)
                }
            };
            g * (-dt / m.density)
        })
        .collect();
    for (i, d) in du.into_iter().enumerate() {
        s.velocity[i] += d;
        s.position[i] += d * dt;
    }
}

/// The shifting coefficient of a step of `dt`: `a`, or with a time scale `tau`,
/// min(`a`, Δt/τ).
///
/// Per step, a coefficient shifts as much whatever the step, so that the rearrangement per
/// second grows as the step shrinks: five times as much at Δt = 1e-4 s as at 5e-4 s. With τ it is
/// 1/τ per second at every step, up to the most one step may take.
///
/// ```
/// use mps::step::correction::coefficient;
/// assert_eq!(coefficient(0.05, None, 1e-3), 0.05);
/// // τ = 2 ms: Δt/τ below the cap, then the cap.
/// assert!((coefficient(0.3, Some(2e-3), 1e-4) - 0.05).abs() < 1e-15);
/// assert_eq!(coefficient(0.3, Some(2e-3), 1e-3), 0.3);
/// ```
pub fn coefficient(a: f64, tau: Option<f64>, dt: f64) -> f64 {
    match tau {
        Some(tau) => a.min(dt / tau),
        None => a,
    }
}

/// Particle shifting by Fick's law (Lind et al. 2012, J. Comput. Phys. 231:1499):
/// δr_i = −A l0² ⟨∇C⟩_i, A of the step ([`coefficient`]),
/// ⟨∇C⟩_i = (d/n0) Σ_j (r_j − r_i) w_ij/|r_j − r_i|² at r*, over every kind of neighbour,
/// for the fluid particles off the free surface with no free-surface neighbour (a surface
/// particle would be pushed out of the fluid), each at most 0.1 l0. The velocity is left as
/// it is: the shift is a rearrangement, not a flow. Moves the owned particles of `s`, from
/// the positions of every particle given (corrected, the halo's refreshed) and their
/// free-surface flags `surface`; `weights` as in [`correct`].
pub fn shift<const D: usize>(
    p: &Particles<D>,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    m: &Model<D>,
    surface: &[bool],
    s: &mut StepState<D>,
) {
    let (l0, k) = (m.l0, &m.gradient);
    let a = coefficient(m.numerics.shifting, m.numerics.shifting_time, s.dt);
    let r_star = &s.position;
    let dr: Vec<VecD<D>> = (0..p.n_owned)
        .into_par_iter()
        .map(|i| {
            let (js, ws) = neighbours.pairs(weights, i);
            let near_surface = js
                .iter()
                .zip(ws)
                .any(|(&j, &w)| w != OUTSIDE && surface[j as usize]);
            if p.kind[i] != Kind::Fluid || surface[i] || near_surface {
                return VecD::<D>::zeros();
            }
            let mut g = VecD::<D>::zeros();
            for (&j, &w) in js.iter().zip(ws) {
                if w == OUTSIDE {
                    continue;
                }
                let r = r_star[j as usize] - r_star[i];
                g += r * (w / r.norm_squared());
            }
            let d = g * (-a * l0 * l0 * D as f64 / k.n0);
            let cap = 0.1 * l0;
            if d.norm() > cap {
                d * (cap / d.norm())
            } else {
                d
            }
        })
        .collect();
    for (i, d) in dr.into_iter().enumerate() {
        s.position[i] += d;
    }
}
