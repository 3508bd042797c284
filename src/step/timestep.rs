//! The time step: the Courant condition u_max Δt / l0 ≤ C, capped by Δt_max and by the viscous
//! stability limit Δt ≤ k l0²/ν of the explicit viscous term.

use crate::model::particles::{Kind, Particles};
use crate::model::Model;
use rayon::prelude::*;

/// The largest speed of a fluid particle, m/s.
pub fn max_fluid_speed<const D: usize>(p: &Particles<D>) -> f64 {
    (0..p.n_owned)
        .into_par_iter()
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.velocity[i].norm())
        .reduce(|| 0.0, f64::max)
}

/// Δt = min(C l0 / u_max, Δt_max, k l0²/ν).
///
/// ```
/// use mps::step::timestep::stable_dt;
/// // C = 0.025, l0 = 0.012 m, u_max = 3 m/s: Δt = 1e-4 s, under the caps.
/// let dt = stable_dt(3.0, 0.012, 0.025, 5e-4, 0.2, 1e-6);
/// assert!((dt - 1e-4).abs() < 1e-15);
/// // At rest, the cap applies.
/// assert_eq!(stable_dt(0.0, 0.012, 0.025, 5e-4, 0.2, 1e-6), 5e-4);
/// ```
pub fn stable_dt(
    u_max: f64,
    l0: f64,
    courant: f64,
    dt_max: f64,
    viscous_number: f64,
    nu: f64,
) -> f64 {
    let mut dt = dt_max;
    if u_max > 0.0 {
        dt = dt.min(courant * l0 / u_max);
    }
    if nu > 0.0 {
        dt = dt.min(viscous_number * l0 * l0 / nu);
    }
    dt
}

/// The time step for the particles as they are (on one process).
pub fn courant_dt<const D: usize>(p: &Particles<D>, m: &Model<D>) -> f64 {
    courant_dt_at(max_fluid_speed(p), m)
}

/// The time step of a model when the largest fluid speed is `u_max`.
pub fn courant_dt_at<const D: usize>(u_max: f64, m: &Model<D>) -> f64 {
    stable_dt(
        u_max,
        m.l0,
        m.numerics.courant,
        m.numerics.dt_max,
        m.numerics.viscous_number,
        m.viscosity,
    )
}
