//! The particle interaction models of MPS: number density, gradient, divergence and Laplacian.
//!
//! Each model is a weighted sum over the neighbours `j` of particle `i` within an influence
//! radius `re`, normalised by constants taken from the initial lattice ([`Kernel::from_lattice`]).
//! They are pure functions of positions and values, so each is tested against what it must give
//! exactly on a regular lattice.

use crate::model::neighbours::{NeighbourList, PairValues};
use crate::model::particles::VecD;
use crate::model::weight::Weight;

/// A weight function at one influence radius, with the lattice constants that normalise it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    /// The weight function.
    pub weight: Weight,
    /// The influence radius re, m.
    pub re: f64,
    /// The number density of a particle inside the initial lattice, n0 = Σ_j w(|r_j − r_i|).
    pub n0: f64,
    /// The Laplacian model's coefficient λ = Σ_j |r_j − r_i|² w / Σ_j w on the initial lattice.
    pub lambda: f64,
    /// 1/re², so that q = r²/re² is a product (the operators and the lattice sums use the same
    /// expression, so n0 and λ are the sums the operators make on the lattice).
    inv_re2: f64,
}

impl Kernel {
    /// n0 and λ of an interior particle of the square (cubic) lattice of spacing `l0` in `D`
    /// dimensions, the arrangement the particles start from.
    ///
    /// ```
    /// use mps::model::{operators::Kernel, weight::Weight};
    /// // re = 2.1 l0 in 2D reaches the 4 nearest, 4 diagonal and 4 second-nearest neighbours.
    /// let k = Kernel::from_lattice::<2>(Weight::Standard, 2.1, 1.0);
    /// let n0 = 4.0 * (2.1 - 1.0) + 4.0 * (2.1 / 2f64.sqrt() - 1.0) + 4.0 * (2.1 / 2.0 - 1.0);
    /// assert!((k.n0 - n0).abs() < 1e-12);
    /// ```
    pub fn from_lattice<const D: usize>(weight: Weight, re: f64, l0: f64) -> Kernel {
        let inv_re2 = 1.0 / (re * re);
        let mut sum_w = 0.0;
        let mut sum_r2w = 0.0;
        lattice_neighbours::<D>(re, l0, |_, r2| {
            let w = weight.of_ratio_squared(r2 * inv_re2);
            sum_w += w;
            sum_r2w += r2 * w;
        });
        Kernel {
            weight,
            re,
            n0: sum_w,
            lambda: sum_r2w / sum_w,
            inv_re2,
        }
    }

    /// N0, the number of neighbours within the radius of an interior particle of the lattice
    /// of spacing `l0` (the neighbour-count free-surface rule's reference).
    ///
    /// ```
    /// use mps::model::{operators::Kernel, weight::Weight};
    /// // re = 2.0 l0 in 2D: the 4 nearest and the 4 diagonal neighbours (2 l0 is outside).
    /// assert_eq!(Kernel::from_lattice::<2>(Weight::Log, 2.0, 1.0).lattice_count::<2>(1.0), 8.0);
    /// assert_eq!(Kernel::from_lattice::<3>(Weight::Log, 2.1, 1.0).lattice_count::<3>(1.0), 32.0);
    /// ```
    pub fn lattice_count<const D: usize>(&self, l0: f64) -> f64 {
        let mut n = 0.0;
        lattice_neighbours::<D>(self.re, l0, |_, _| n += 1.0);
        n
    }

    /// |F0|, the asymmetry |F| of [`asymmetry`] at a particle of a flat free surface of the
    /// lattice (its neighbours all below it or level with it), the asymmetry rule's reference.
    pub fn flat_surface_asymmetry<const D: usize>(&self, l0: f64) -> f64 {
        let mut f = 0.0;
        lattice_neighbours::<D>(self.re, l0, |k, r2| {
            if k[1] <= 0 {
                // The y component of (r_i − r_j) w/|r_ij|; the others cancel.
                let r = r2.sqrt();
                f += -(k[1] as f64 * l0) / r * self.weight.of_ratio_squared(r2 * self.inv_re2);
            }
        });
        f * D as f64 / self.n0
    }

    /// w(|r|) for a neighbour at offset `r`, or `None` beyond the radius.
    #[inline]
    pub fn weight_at<const D: usize>(&self, r: &VecD<D>) -> Option<(f64, f64)> {
        let r2 = r.norm_squared();
        if r2 >= self.re * self.re {
            return None;
        }
        Some((self.weight.of_ratio_squared(r2 * self.inv_re2), r2))
    }
}

/// Calls `f(offset, r²)` for every lattice offset of spacing `l0` (in cells) within `re` of
/// the origin, the origin excluded, in a fixed order.
fn lattice_neighbours<const D: usize>(re: f64, l0: f64, mut f: impl FnMut(&[i64; D], f64)) {
    let reach = (re / l0).ceil() as i64;
    let mut k = [-reach; D];
    loop {
        let r2: f64 = k.iter().map(|&c| (c as f64 * l0).powi(2)).sum();
        if r2 > 0.0 && r2 < re * re {
            f(&k, r2);
        }
        // Next lattice offset in [-reach, reach]^D, like an odometer.
        let mut d = 0;
        while d < D {
            k[d] += 1;
            if k[d] <= reach {
                break;
            }
            k[d] = -reach;
            d += 1;
        }
        if d == D {
            break;
        }
    }
}

/// What [`pair_weights`] stores for a neighbour beyond the radius: no weight can be −∞, so an
/// entry inside the radius whose weight rounds to 0 is still told apart (and still takes its
/// place in a sum or a matrix, as when the weight is computed on the spot).
pub const OUTSIDE: f64 = f64::NEG_INFINITY;

/// The weight w(|r_j − r_i|) of every pair of `list` at `position`, or [`OUTSIDE`] beyond the
/// kernel's radius: computed once and read by every operator of the same kernel at the same
/// positions (number density, PPE Laplacian and pressure gradient at r*), which then gives
/// bit for bit what [`Kernel::weight_at`] on the spot gives.
///
/// ```
/// use mps::model::{neighbours::{NeighbourList, PairValues}, operators::{pair_weights, Kernel, OUTSIDE}};
/// use mps::model::weight::Weight;
/// use nalgebra::Vector2;
/// let p = vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(2.5, 0.0)];
/// let list = NeighbourList::build(&p, 3, 3.0).unwrap();
/// let k = Kernel::from_lattice::<2>(Weight::Log, 2.0, 1.0);
/// let mut w = PairValues::default();
/// pair_weights(&k, &p, &list, &mut w);
/// let (js, ws) = list.pairs(&w, 0);
/// assert_eq!(js, &[1, 2]);
/// assert_eq!(ws, &[2f64.ln(), OUTSIDE]);
/// ```
pub fn pair_weights<const D: usize>(
    kernel: &Kernel,
    position: &[VecD<D>],
    list: &NeighbourList,
    out: &mut PairValues<f64>,
) {
    list.fill_pairs(out, |i, j| {
        kernel
            .weight_at(&(position[j as usize] - position[i]))
            .map_or(OUTSIDE, |(w, _)| w)
    });
}

/// Number density, Eq. (3): n_i = Σ_{j≠i} w(|r_j − r_i|), over neighbours of every kind
/// (dummy particles count too: they complete the wall particles' number density).
#[inline]
pub fn number_density<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
) -> f64 {
    let pi = position[i];
    neighbours
        .iter()
        .filter_map(|&j| kernel.weight_at(&(position[j as usize] - pi)))
        .map(|(w, _)| w)
        .sum()
}

/// Gradient model, Eq. (5), with `phi_i` in place of φ_i:
/// ⟨∇φ⟩_i = (d/n0) Σ_j (φ_j − φ_i) (r_j − r_i) w / |r_j − r_i|².
///
/// The pressure gradient passes p̂_i = min_j p_j for `phi_i`, which keeps every pair term
/// repulsive and so stabilises the particle arrangement (Koshizuka & Oka 1996).
///
/// The weights are those of the pairs given (from [`pair_weights`] at `position`, [`OUTSIDE`]
/// beyond the radius), computed once per step for every operator of the kernel.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn gradient<const D: usize>(
    i: usize,
    phi_i: f64,
    position: &[VecD<D>],
    phi: &[f64],
    neighbours: &[u32],
    weights: &[f64],
    kernel: &Kernel,
    include: impl Fn(usize) -> bool,
) -> VecD<D> {
    let pi = position[i];
    let mut g = VecD::<D>::zeros();
    for (&j, &w) in neighbours.iter().zip(weights) {
        let j = j as usize;
        if w == OUTSIDE || !include(j) {
            continue;
        }
        let r = position[j] - pi;
        g += r * ((phi[j] - phi_i) * w / r.norm_squared());
    }
    g * (D as f64 / kernel.n0)
}

/// Divergence model: ⟨∇·u⟩_i = (d/n0) Σ_j (u_j − u_i)·(r_j − r_i) w / |r_j − r_i|².
#[inline]
pub fn divergence<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
    include: impl Fn(usize) -> bool,
) -> f64 {
    let pi = position[i];
    let mut s = 0.0;
    for &j in neighbours {
        let j = j as usize;
        if !include(j) {
            continue;
        }
        let r = position[j] - pi;
        if let Some((w, r2)) = kernel.weight_at(&r) {
            s += (u[j] - u[i]).dot(&r) * w / r2;
        }
    }
    s * D as f64 / kernel.n0
}

/// The rate of the number density (Khayyer & Gotoh 2009):
/// (Dn/Dt)_i = Σ_j w'(|r_ij|) (r_ij·u_ij)/|r_ij|, r_ij = r_j − r_i, u_ij = u_j − u_i, over the
/// neighbours within the radius (every kind; walls and dummies at rest).
///
/// ```
/// use mps::model::{operators::{density_rate, Kernel}, weight::Weight};
/// use nalgebra::Vector2;
/// // Two particles 1 apart closing at speed 1: n grows at −w'(1) = re/1² for the standard
/// // weight, re = 2.
/// let k = Kernel::from_lattice::<2>(Weight::Standard, 2.0, 1.0);
/// let x = vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0)];
/// let u = vec![Vector2::new(0.5, 0.0), Vector2::new(-0.5, 0.0)];
/// assert!((density_rate(0, &x, &u, &[1], &k) - 2.0).abs() < 1e-12);
/// ```
#[inline]
pub fn density_rate<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
) -> f64 {
    rate_less_slope(i, position, u, neighbours, kernel, 0.0)
}

/// The rate of a number density whose weight meets zero at re with zero slope:
/// Σ_j [w'(|r_ij|) − w'(re⁻)] (r_ij·u_ij)/|r_ij|. As [`density_rate`], but a pair crossing the
/// radius does not make it jump ([`Weight::slope_at_radius`](crate::model::weight::Weight)).
/// For Kondo & Koshizuka's weight, whose slope is 0 there, the two are the same.
///
/// ```
/// use mps::model::{operators::{density_rate_smooth, Kernel}, weight::Weight};
/// use nalgebra::Vector2;
/// // Log weight, re = 2: a pair 1 apart closing at speed 1 gives −(w'(1) − w'(2)) = 1 − 1/2.
/// let k = Kernel::from_lattice::<2>(Weight::Log, 2.0, 1.0);
/// let u = vec![Vector2::new(0.5, 0.0), Vector2::new(-0.5, 0.0)];
/// let x = vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0)];
/// assert!((density_rate_smooth(0, &x, &u, &[1], &k) - 0.5).abs() < 1e-12);
/// // At the radius the pair's share goes to zero.
/// let x = vec![Vector2::new(0.0, 0.0), Vector2::new(1.999, 0.0)];
/// assert!(density_rate_smooth(0, &x, &u, &[1], &k).abs() < 1e-3);
/// ```
#[inline]
pub fn density_rate_smooth<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
) -> f64 {
    let slope = kernel.weight.slope_at_radius(kernel.re);
    rate_less_slope(i, position, u, neighbours, kernel, slope)
}

/// [`density_rate`] of `u` and [`density_rate_smooth`] of `v` in one pass over the pairs, as
/// the relaxed source with the smooth divergence takes them: each pair's distance and w' are
/// found once, and each sum is the one its own function makes, to the bit.
///
/// ```
/// use mps::model::{operators::*, weight::Weight};
/// use nalgebra::Vector2;
/// let k = Kernel::from_lattice::<2>(Weight::Log, 2.0, 1.0);
/// let x = vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.3), Vector2::new(-0.7, 1.1)];
/// let u = vec![Vector2::new(0.5, 0.0), Vector2::new(-0.5, 0.2), Vector2::new(0.1, -0.3)];
/// let v = vec![Vector2::new(0.0, 1.0), Vector2::new(0.3, -0.2), Vector2::new(-0.4, 0.0)];
/// let (a, b) = density_rates(0, &x, &u, &v, &[1, 2], &k);
/// assert_eq!(a, density_rate(0, &x, &u, &[1, 2], &k));
/// assert_eq!(b, density_rate_smooth(0, &x, &v, &[1, 2], &k));
/// ```
#[inline]
pub fn density_rates<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    v: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
) -> (f64, f64) {
    let slope = kernel.weight.slope_at_radius(kernel.re);
    let [a, b] = rates_less_slopes(i, position, [u, v], [0.0, slope], neighbours, kernel);
    (a, b)
}

/// Σ_j [w'(|r_ij|) − slope] (r_ij·u_ij)/|r_ij| over the neighbours within the radius.
#[inline]
fn rate_less_slope<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
    slope: f64,
) -> f64 {
    rates_less_slopes(i, position, [u], [slope], neighbours, kernel)[0]
}

/// [`rate_less_slope`] of N fields, each with its slope, in one pass over the pairs: each
/// pair's distance and w' are found once.
#[inline]
fn rates_less_slopes<const D: usize, const N: usize>(
    i: usize,
    position: &[VecD<D>],
    u: [&[VecD<D>]; N],
    slope: [f64; N],
    neighbours: &[u32],
    kernel: &Kernel,
) -> [f64; N] {
    let pi = position[i];
    let re2 = kernel.re * kernel.re;
    let mut s = [0.0; N];
    for &j in neighbours {
        let j = j as usize;
        let r = position[j] - pi;
        let r2 = r.norm_squared();
        if r2 < re2 && r2 > 0.0 {
            let d = r2.sqrt();
            let w = kernel.weight.derivative(d, kernel.re);
            for k in 0..N {
                s[k] += (w - slope[k]) * (u[k][j] - u[k][i]).dot(&r) / d;
            }
        }
    }
    s
}

/// The asymmetry of a neighbourhood, Khayyer, Gotoh & Shao (2009)'s auxiliary function:
/// F_i = (d/n0) Σ_j (r_i − r_j) w_ij/|r_ij|, over the pairs given with their weights
/// ([`OUTSIDE`] beyond the radius). Nearly 0 inside the fluid, large at a free surface.
pub fn asymmetry<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    neighbours: &[u32],
    weights: &[f64],
    kernel: &Kernel,
) -> f64 {
    let pi = position[i];
    let mut f = VecD::<D>::zeros();
    for (&j, &w) in neighbours.iter().zip(weights) {
        if w == OUTSIDE {
            continue;
        }
        let r = pi - position[j as usize];
        let d = r.norm();
        if d > 0.0 {
            f += r * (w / d);
        }
    }
    f.norm() * D as f64 / kernel.n0
}

/// Laplacian model, Eq. (6), of a scalar: ⟨∇²φ⟩_i = (2d/(n0 λ)) Σ_j (φ_j − φ_i) w.
#[inline]
pub fn laplacian<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    phi: &[f64],
    neighbours: &[u32],
    kernel: &Kernel,
    include: impl Fn(usize) -> bool,
) -> f64 {
    let pi = position[i];
    let mut s = 0.0;
    for &j in neighbours {
        let j = j as usize;
        if include(j) {
            if let Some((w, _)) = kernel.weight_at(&(position[j] - pi)) {
                s += (phi[j] - phi[i]) * w;
            }
        }
    }
    s * 2.0 * D as f64 / (kernel.n0 * kernel.lambda)
}

/// Laplacian model, Eq. (6), of a vector field (the viscous term): component by component.
#[inline]
pub fn laplacian_vector<const D: usize>(
    i: usize,
    position: &[VecD<D>],
    u: &[VecD<D>],
    neighbours: &[u32],
    kernel: &Kernel,
) -> VecD<D> {
    let pi = position[i];
    let mut s = VecD::<D>::zeros();
    for &j in neighbours {
        let j = j as usize;
        if let Some((w, _)) = kernel.weight_at(&(position[j] - pi)) {
            s += (u[j] - u[i]) * w;
        }
    }
    s * (2.0 * D as f64 / (kernel.n0 * kernel.lambda))
}
