//! Stage (3): the number density n*_i, Eq. (3), at the temporary positions, and the free
//! surface: a fluid or wall particle on it gets p = 0 (Dirichlet). The rule is the case's
//! ([`SurfaceRule`]): n*_i < β n0 (Koshizuka & Oka), N_i < β_N N0 (Tanaka & Masunaga),
//! either of these with a one-sided neighbourhood, |F_i| ≥ α_F |F0|, or a void beside the
//! particle along its normal (Marrone et al. 2010).

use crate::case::SurfaceRule;
use crate::model::neighbours::{NeighbourList, PairValues};
use crate::model::operators::{asymmetry, number_density, Kernel, OUTSIDE};
use crate::model::particles::{Kind, Particles, VecD};
use crate::model::{Model, SCAN_RADIUS};
use crate::step::StepState;
use rayon::prelude::*;

/// n* and the free surface of `s` from the number density's `weights` for the pairs of
/// `neighbours` at r*, and n^k at the step's start positions when the PPE source reads it.
pub fn number_density_and_surface<const D: usize>(
    p: &Particles<D>,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    m: &Model<D>,
    s: &mut StepState<D>,
) {
    let k = &m.number_density;
    s.n_k = m
        .numerics
        .ppe
        .source
        .reads_n_k()
        .then(|| number_densities(&p.position, p.n_owned, neighbours, k));
    s.n_star = number_densities_weighted(p.n_owned, neighbours, weights);
    let (beta, n0) = (m.numerics.beta, k.n0);
    s.surface = match m.numerics.surface {
        SurfaceRule::NumberDensity => free_surface(&p.kind, &s.n_star, beta, n0),
        SurfaceRule::NeighbourCount | SurfaceRule::CountAsymmetry => {
            let limit = m.numerics.count_beta * m.count0;
            let r2 = m.count_radius * m.count_radius;
            let one_sided = m.numerics.asymmetry * m.asymmetry0;
            let veto = m.numerics.surface == SurfaceRule::CountAsymmetry;
            let x = &s.position;
            (0..p.n_owned)
                .into_par_iter()
                .map(|i| {
                    if !p.kind[i].has_pressure() {
                        return false;
                    }
                    let count = (neighbours.of(i).iter())
                        .filter(|&&j| (x[j as usize] - x[i]).norm_squared() < r2)
                        .count();
                    if count as f64 >= limit {
                        return false;
                    }
                    if !veto || (count as f64) < 0.5 * m.count0 {
                        return true;
                    }
                    let (js, w) = neighbours.pairs(weights, i);
                    asymmetry(i, x, js, w, k) >= one_sided
                })
                .collect()
        }
        SurfaceRule::Scan => {
            let (x, h) = (&s.position, SCAN_RADIUS * m.l0);
            let (r2, half) = (m.count_radius * m.count_radius, 0.5 * m.count0);
            (0..p.n_owned)
                .into_par_iter()
                .map(|i| {
                    p.kind[i].has_pressure() && scan_finds_void(i, x, neighbours.of(i), r2, half, h)
                })
                .collect()
        }
        SurfaceRule::Asymmetry => {
            let limit = m.numerics.asymmetry * m.asymmetry0;
            (0..p.n_owned)
                .into_par_iter()
                .map(|i| {
                    if !p.kind[i].has_pressure() || s.n_star[i] >= beta * n0 {
                        return false;
                    }
                    let (js, w) = neighbours.pairs(weights, i);
                    asymmetry(i, &s.position, js, w, k) >= limit
                })
                .collect()
        }
    };
}

/// Whether the scan region of radius `h` of particle `i` ([`SurfaceRule::Scan`]) holds none
/// of the neighbours `js`. The normal sums the unit vectors from the neighbours closer than
/// √`r2`. With fewer than `half_count` of them the particle is on the surface whatever the
/// region holds: it is in a sheet, a jet or a drop, whose normal the sum cannot give.
///
/// ```
/// use mps::model::particles::VecD;
/// use mps::step::density::scan_finds_void;
/// // Three rows of five particles, l0 = 1: the top row's middle (12) is on the surface, the
/// // middle row's (7) is not.
/// let x: Vec<_> = (0..15).map(|k| VecD::<2>::new((k % 5) as f64, (k / 5) as f64)).collect();
/// let others = |i: u32| (0..15).filter(|&j| j != i).collect::<Vec<u32>>();
/// assert!(scan_finds_void(12, &x, &others(12), 2.1 * 2.1, 6.0, 1.0));
/// assert!(!scan_finds_void(7, &x, &others(7), 2.1 * 2.1, 6.0, 1.0));
/// ```
pub fn scan_finds_void<const D: usize>(
    i: usize,
    x: &[VecD<D>],
    js: &[u32],
    r2: f64,
    half_count: f64,
    h: f64,
) -> bool {
    let mut count = 0usize;
    let mut f = VecD::<D>::zeros();
    for &j in js {
        let r = x[i] - x[j as usize];
        let d2 = r.norm_squared();
        if d2 < r2 && d2 > 0.0 {
            count += 1;
            f += r / d2.sqrt();
        }
    }
    if (count as f64) < half_count {
        return true;
    }
    let norm = f.norm();
    if norm < 1e-6 * count as f64 {
        return false;
    }
    let n = f / norm;
    let t = x[i] + n * h;
    let near2 = 2.0 * h * h;
    !js.iter().any(|&j| {
        let xj = x[j as usize];
        let to_t = xj - t;
        if (xj - x[i]).norm_squared() >= near2 {
            to_t.norm_squared() < h * h
        } else {
            let a = to_t.dot(&n);
            a.abs() + (to_t - n * a).norm() < h
        }
    })
}

/// n_i, Eq. (3), for the first `n_owned` positions (every kind of neighbour counts).
pub fn number_densities<const D: usize>(
    position: &[VecD<D>],
    n_owned: usize,
    neighbours: &NeighbourList,
    kernel: &Kernel,
) -> Vec<f64> {
    (0..n_owned)
        .into_par_iter()
        .map(|i| number_density(i, position, neighbours.of(i), kernel))
        .collect()
}

/// [`number_densities`] from the pair weights of `neighbours` (from
/// [`crate::model::operators::pair_weights`]), computed once for the operators that share them.
pub fn number_densities_weighted(
    n_owned: usize,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
) -> Vec<f64> {
    (0..n_owned)
        .into_par_iter()
        .map(|i| {
            let (_, w) = neighbours.pairs(weights, i);
            w.iter().copied().filter(|&w| w != OUTSIDE).sum()
        })
        .collect()
}

/// Free-surface flags: n_i < β n0 for fluid and wall particles; dummy particles carry no
/// pressure and are never flagged.
///
/// ```
/// use mps::step::density::free_surface;
/// use mps::model::particles::Kind;
/// let s = free_surface(&[Kind::Fluid, Kind::Fluid, Kind::Dummy], &[9.0, 10.0, 1.0], 0.97, 10.0);
/// assert_eq!(s, vec![true, false, false]);
/// ```
pub fn free_surface(kind: &[Kind], n: &[f64], beta: f64, n0: f64) -> Vec<bool> {
    n.iter()
        .zip(kind)
        .map(|(&ni, &k)| k.has_pressure() && ni < beta * n0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::model::operators::pair_weights;
    use std::path::Path;

    /// The free-surface flags of `points` (in units of l0, all fluid) under `rule`, with the
    /// paper's pressure radius (2.0 l0, log weight).
    fn flags(points: &[[f64; 2]], rule: &str) -> Vec<bool> {
        let text = std::fs::read_to_string("cases/hydrostatic_2d.toml").unwrap();
        let text = text.replace(
            "method = \"stabilised\"",
            &format!("method = \"stabilised\"\nsurface = \"{rule}\""),
        );
        let case = Case::from_toml(&text, Path::new("cases/hydrostatic_2d.toml")).unwrap();
        let m = Model::<2>::new(&case);
        let mut p = Particles::<2>::new();
        for x in points {
            p.push(VecD::<2>::new(x[0], x[1]) * m.l0, Kind::Fluid);
        }
        p.n_owned = p.len();
        let mut short = NeighbourList::default();
        let r = m.pressure_search_radius;
        short.rebuild(&p.position, p.len(), r, |_| r).unwrap();
        let mut w = PairValues::default();
        pair_weights(&m.number_density, &p.position, &short, &mut w);
        let mut s = StepState::<2> {
            position: p.position.clone(),
            ..Default::default()
        };
        number_density_and_surface(&p, &short, &w, &m, &mut s);
        s.surface
    }

    /// A block of `nx` × `ny` particles, spaced `sx` × 1 l0.
    fn block(nx: usize, ny: usize, sx: f64) -> Vec<[f64; 2]> {
        let mut v = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                v.push([i as f64 * sx, j as f64]);
            }
        }
        v
    }

    #[test]
    fn the_count_flags_a_stretched_interior_and_the_asymmetry_test_clears_it() {
        // Stretched by 7% along x, as the collapsing column is: the second neighbours along
        // x, at 2.14 l0, leave the count's radius of 2.1 l0, so every particle counts 10 of 12.
        let (nx, ny, sx) = (15, 15, 1.07);
        let pts = block(nx, ny, sx);
        let interior = |k: usize| {
            let (i, j) = (k / ny, k % ny);
            (3..nx - 3).contains(&i) && (3..ny - 3).contains(&j)
        };
        let count = flags(&pts, "neighbour-count");
        assert!((0..pts.len()).filter(|&k| interior(k)).all(|k| count[k]));
        let veto = flags(&pts, "count-asymmetry");
        assert!((0..pts.len()).filter(|&k| interior(k)).all(|k| !veto[k]));
        // The block's edges stay on the free surface under both rules.
        let edge = |k: usize| {
            let (i, j) = (k / ny, k % ny);
            i == 0 || j == 0 || i == nx - 1 || j == ny - 1
        };
        assert!((0..pts.len())
            .filter(|&k| edge(k))
            .all(|k| veto[k] && count[k]));
    }

    #[test]
    fn a_drop_and_a_sheet_stay_on_the_free_surface() {
        // |F| vanishes by symmetry for a lone particle and inside a one-particle sheet; their
        // counts, under N0/2, keep them on the surface.
        let mut pts = vec![[-20.0, 0.0]];
        pts.extend((0..12).map(|i| [i as f64, 30.0]));
        let veto = flags(&pts, "count-asymmetry");
        assert!(veto.iter().all(|&f| f), "{veto:?}");
        let scan = flags(&pts, "scan");
        assert!(scan.iter().all(|&f| f), "{scan:?}");
    }

    #[test]
    fn the_scan_clears_a_stretched_interior_and_keeps_its_edges() {
        // The block of the count's test above, stretched by 7% along x.
        let (nx, ny) = (15, 15);
        let scan = flags(&block(nx, ny, 1.07), "scan");
        for (k, &flag) in scan.iter().enumerate() {
            let (i, j) = (k / ny, k % ny);
            let edge = i == 0 || j == 0 || i == nx - 1 || j == ny - 1;
            assert_eq!(flag, edge, "particle ({i}, {j})");
        }
    }

    #[test]
    fn the_scan_keeps_a_crowded_surface_row_on_the_surface() {
        // A 15 × 8 block whose top row holds a pair at every site, 0.6 l0 apart, as the surface
        // of still water crowds under p = 0 (cases/README.md). Away from the ends each of them
        // counts 12 neighbours, so the count takes the row off the surface; the scan keeps it
        // there, and the row under it inside (the ends, where the block's corners are, aside).
        let (nx, ny) = (15, 8);
        let mut pts = block(nx, ny, 1.0);
        let top = pts.len();
        for k in 0..nx {
            pts.extend([[k as f64 - 0.3, ny as f64], [k as f64 + 0.3, ny as f64]]);
        }
        let middle = |k: usize| (2..nx - 2).contains(&((k - top) / 2));
        let count = flags(&pts, "neighbour-count");
        assert!((top..pts.len()).filter(|&k| middle(k)).all(|k| !count[k]));
        let scan = flags(&pts, "scan");
        assert!((top..pts.len()).filter(|&k| middle(k)).all(|k| scan[k]));
        let under = |k: usize| k % ny == ny - 1 && (1..nx - 1).contains(&(k / ny));
        assert!((0..top).filter(|&k| under(k)).all(|k| !scan[k]));
    }
}
