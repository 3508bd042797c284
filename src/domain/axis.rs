//! Which axis the slabs are cut along: the one whose slabs make the step quickest, by a cost
//! model of the step's stages.
//!
//! Each stage of the step ends in an exchange, so a stage takes as long as its slowest rank,
//! and ranks that are balanced in total but not stage by stage wait in turn. The stages fall
//! in two groups that weigh the particle kinds differently:
//!
//! - the neighbour work (search, explicit part, collisions, correction) follows [`Work`]: a
//!   fluid particle 1, a wall particle (r_p/r_f)^D, a dummy [`super::DUMMY_WORK`];
//! - the pressure rows (number density, PPE assembly, preconditioner, solve) follow the rows:
//!   a fluid or a wall particle 1 each, a dummy 0.
//!
//! Slabs cut to equal work along the tank's length give the rank with the fluid column the
//! fluid and the other the walls: equal work, but unequal rows. So the estimate of a step is
//!
//! T(a) = max_r (W_r + h H_r) + ρ max_r R_r,
//!
//! with W_r, R_r and H_r rank r's work, rows and halo particles for slabs along axis a, and
//! the axis taken is the one of the least T. ρ = [`ROW_COST`] is a row's cost in units of a
//! fluid particle's neighbour work, h = [`HALO_COST`] a halo particle's (it is sent in every
//! refresh of the step and sits in the cell grid).

use super::slabs::{balanced_cuts, owner};
use super::{extent, Work};
use crate::model::particles::{Kind, Particles, VecD};

/// A pressure row's cost in units of a fluid particle's neighbour work. Measured on the 3D dam
/// break of 326,016 particles on one rank with CG and ICC: 5.1 µs a row in the row stages and
/// 6.4 µs a unit of work in the others (docs/performance.md).
pub const ROW_COST: f64 = 0.8;

/// A halo particle's cost in units of a fluid particle's neighbour work: its share of the
/// refreshes and of the cell grid, about a tenth (docs/performance.md).
pub const HALO_COST: f64 = 0.1;

/// The estimated cost T(a) of a step (module documentation) with `ranks` slabs along `axis`,
/// cut to equal work, of the particles `p` (all of them, as every rank holds them at the
/// start), with a halo `halo_width` wide.
pub fn slab_cost<const D: usize>(
    p: &Particles<D>,
    axis: usize,
    ranks: usize,
    work: &Work,
    halo_width: f64,
) -> f64 {
    let n = p.n_owned;
    let points: Vec<(f64, f64)> = (0..n)
        .map(|i| (p.position[i][axis], work.of_kind(p.kind[i])))
        .collect();
    let cuts = balanced_cuts(
        &points,
        ranks,
        extent(points.iter().map(|x| x.0)),
        &mut |_| (),
    );
    let mut w = vec![0.0; ranks];
    let mut rows = vec![0.0; ranks];
    let mut extent = vec![(f64::INFINITY, f64::NEG_INFINITY); ranks];
    for (i, &(x, wi)) in points.iter().enumerate() {
        let r = owner(&cuts, x);
        w[r] += wi;
        if p.kind[i] != Kind::Dummy {
            rows[r] += 1.0;
        }
        extent[r] = (extent[r].0.min(x), extent[r].1.max(x));
    }
    // A rank's halo: every other rank's particle within the halo's width of its extent (the
    // slabs are intervals, so every particle inside the extent is its own).
    let mut xs: Vec<f64> = points.iter().map(|x| x.0).collect();
    xs.sort_by(f64::total_cmp);
    let within = |a: f64, b: f64| xs.partition_point(|&x| x <= b) - xs.partition_point(|&x| x < a);
    let slowest_work = (0..ranks)
        .map(|r| {
            let (a, b) = extent[r];
            let halo = if a <= b {
                within(a - halo_width, b + halo_width) - within(a, b)
            } else {
                0
            };
            w[r] + HALO_COST * halo as f64
        })
        .fold(0.0, f64::max);
    let slowest_rows = rows.iter().copied().fold(0.0, f64::max);
    slowest_work + ROW_COST * slowest_rows
}

/// The axes the slabs may be cut along: those across gravity (all of them without gravity).
/// The fluid falls along gravity, so slabs stacked along it would see their work move from
/// the upper ones to the lower ones all through the run, which the particles at the start do
/// not tell.
pub fn across_gravity<const D: usize>(gravity: &VecD<D>) -> Vec<usize> {
    let g = gravity.norm();
    let across: Vec<usize> = (0..D).filter(|&a| gravity[a].abs() <= 1e-9 * g).collect();
    if g == 0.0 || across.is_empty() {
        (0..D).collect()
    } else {
        across
    }
}

/// The axis of `candidates` of the least [`slab_cost`] (the first of equal ones).
///
/// The 3D dam break is cut across its width, where every rank gets a like share of fluid and
/// walls, not along its length, where one rank would get the column and the other the walls:
///
/// ```
/// use mps::case::Case;
/// use mps::domain::axis::{across_gravity, best_axis, slab_cost};
/// use mps::domain::Work;
/// use mps::model::{geometry, Model};
/// let case = Case::from_file("cases/dam_break_3d.toml".as_ref()).unwrap();
/// let model = Model::<3>::new(&case);
/// let p = geometry::build::<3>(&case);
/// let (work, halo) = (Work::of(&model), model.search_radius);
/// assert_eq!(across_gravity(&model.gravity), vec![0, 2]);
/// assert_eq!(best_axis(&p, 2, &[0, 2], &work, halo), 2);
/// // Along the length, the rank of the walls has the most rows.
/// assert!(slab_cost(&p, 0, 2, &work, halo) > 1.1 * slab_cost(&p, 2, 2, &work, halo));
/// ```
pub fn best_axis<const D: usize>(
    p: &Particles<D>,
    ranks: usize,
    candidates: &[usize],
    work: &Work,
    halo_width: f64,
) -> usize {
    let cost = |a: usize| slab_cost(p, a, ranks, work, halo_width);
    candidates
        .iter()
        .map(|&a| (a, cost(a)))
        .fold(None, |best: Option<(usize, f64)>, (a, c)| match best {
            Some((_, b)) if b <= c => best,
            _ => Some((a, c)),
        })
        .map_or(0, |(a, _)| a)
}
