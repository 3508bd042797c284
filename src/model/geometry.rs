//! The initial particles: a fluid block on the floor of a rectangular tank with an open top,
//! and the parts of `[[geometry.parts]]`.
//!
//! Every particle sits at the centre of a cell of the lattice of spacing l0 whose origin is the
//! tank's inner corner (the case's origin), so the tank's inner faces lie half a spacing from
//! the nearest particles on either side. The walls are `wall_layers` layers of wall particles
//! wrapped in `dummy_layers` layers of dummy particles, on the floor and on every side; the top
//! is open.
//!
//! With parts, each cell is first *open* (where fluid may be), *solid* (inside a wall part
//! whose fluid is outside, outside one whose fluid is inside, or in the tank's walls) or *void*
//! (beside the tank above its walls' tops). A solid cell's depth is its lattice distance to
//! the nearest open cell in the max norm, the layer count of the rectangular tank: depths 1 to
//! `wall_layers` are wall particles, the next `dummy_layers` dummies, deeper cells nothing. An
//! open cell inside a fluid part (or the tank's block) is a fluid particle: so fluid is removed
//! where a wall is, and where fluid parts overlap the first in the file gives the velocity.

use rayon::prelude::*;

use crate::case::{Case, PartKind, Side};
use crate::model::particles::{Kind, Particles, VecD};

/// How far, relative to the count, a length divided by l0 may be from a whole number and still
/// count as one. Parsing two decimals and dividing them is off by a few 1e-16 relative; a length
/// meant to be another number of spacings differs by far more than 1e-9 of itself.
pub const ROUND_OFF: f64 = 1e-9;

/// The cells of the lattice along a length, if it is a whole number of spacings l0 (within
/// [`ROUND_OFF`]): else the walls or the fluid would not sit where the case says.
///
/// ```
/// use mps::model::geometry::whole_cells;
/// assert_eq!(whole_cells(0.324, 0.012), Some(27));  // 27.000000000000004 after the division
/// assert_eq!(whole_cells(0.0, 0.012), Some(0));
/// assert_eq!(whole_cells(0.33, 0.012), None);       // 27.5
/// assert_eq!(whole_cells(1e308, 1e-9), None);       // not a finite count
/// ```
pub fn whole_cells(length: f64, l0: f64) -> Option<u64> {
    let n = length / l0;
    let k = n.round();
    (n.is_finite() && (n - k).abs() <= ROUND_OFF * k.max(1.0)).then_some(k as u64)
}

/// Cells of the lattice along one direction of a length (a whole number of spacings: see
/// [`whole_cells`], which the case's validation applied).
fn cells(length: f64, l0: f64) -> usize {
    (length / l0).round() as usize
}

/// The particles [`build`] makes of each kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: u128,
    /// Wall particles.
    pub wall: u128,
    /// Dummy particles.
    pub dummy: u128,
}

impl Counts {
    /// All particles ([`count`] made sure the sum fits).
    pub fn total(&self) -> u128 {
        self.fluid + self.wall + self.dummy
    }

    /// The rows of the pressure equation: a row for every fluid and wall particle.
    pub fn pressure_rows(&self) -> u128 {
        self.fluid + self.wall
    }
}

/// The particles [`build`] would make, counted from the lengths alone, so that a case too large
/// to build can be refused before anything is allocated: cheap whatever the size (no lattice
/// walk). `None` if the count does not fit a `u128` (no machine holds that many).
///
/// The lattice of [`build`] is the tank's box of cells grown by `layers` on every side but the
/// top; the wall particles fill the box grown by `wall_layers` less the tank, the dummies the
/// rest, and the fluid its block (inside the tank).
///
/// ```
/// use mps::{case::Case, model::geometry};
/// let case = Case::from_toml(r#"
///     [case]
///     dimension = 2
///     [geometry]
///     tank = [0.4, 0.3]
///     fluid = [0.1, 0.2]
///     [numerics]
///     l0 = 0.01
///     [run]
///     end_time = 0.1
/// "#, "doc.toml".as_ref()).unwrap();
/// let n = geometry::count(&case).unwrap();
/// // 40 × 30 cells in the tank, grown by 2 wall layers and 2 more of dummies (none on top).
/// assert_eq!((n.fluid, n.wall, n.dummy), (10 * 20, 44 * 32 - 40 * 30, 48 * 34 - 44 * 32));
/// ```
pub fn count(case: &Case) -> Option<Counts> {
    if !case.geometry.parts.is_empty() {
        return Some(survey(case).counts);
    }
    let g = &case.geometry;
    let l0 = case.numerics.l0;
    let n: Vec<u128> = g.tank.iter().map(|&t| cells_of(t, l0)).collect();
    // The cells of the tank's box grown by `layers` on every side but the top (d = 1).
    let grown = |layers: u128| -> Option<u128> {
        n.iter().enumerate().try_fold(1u128, |cells, (d, &n)| {
            cells.checked_mul(n.checked_add(if d == 1 { layers } else { 2 * layers })?)
        })
    };
    let (wall, dummy) = (g.wall_layers as u128, g.dummy_layers as u128);
    let fluid =
        g.fluid_origin
            .iter()
            .zip(&g.fluid)
            .zip(&n)
            .try_fold(1u128, |cells, ((&o, &f), &n)| {
                let lo = cells_of(o, l0);
                let hi = lo.checked_add(cells_of(f, l0))?;
                cells.checked_mul(hi.min(n) - lo.min(n))
            })?;
    let (tank, walled, all) = (grown(0)?, grown(wall)?, grown(wall + dummy)?);
    let counts = Counts {
        fluid,
        wall: walled - tank,
        dummy: all - walled,
    };
    counts.fluid.checked_add(all - tank).map(|_| counts)
}

/// The span of the particles' centres [`build`] makes in each direction, m: the tank's cells
/// and the wall and dummy layers around them (none above), less half a cell at either end.
pub fn span(case: &Case) -> Vec<f64> {
    if !case.geometry.parts.is_empty() {
        let s = survey(case);
        return s.lo.iter().zip(&s.hi).map(|(lo, hi)| hi - lo).collect();
    }
    let g = &case.geometry;
    let l0 = case.numerics.l0;
    let layers = (g.wall_layers + g.dummy_layers) as f64;
    g.tank
        .iter()
        .enumerate()
        .map(|(d, &t)| {
            let sides = if d == 1 { layers } else { 2.0 * layers };
            (cells(t, l0) as f64 + sides - 1.0) * l0
        })
        .collect()
}

/// The cells of a neighbour-search grid of cells `width` wide over [`span`] (as the search
/// lays it over the particles at the start).
pub fn grid_cells(case: &Case, width: f64) -> f64 {
    span(case)
        .iter()
        .map(|s| (s / width).floor() + 1.0)
        .product()
}

fn cells_of(length: f64, l0: f64) -> u128 {
    cells(length, l0) as u128
}

/// Builds the initial particles of a case.
///
/// ```
/// use mps::{case::Case, model::{geometry, particles::Kind}};
/// let case = Case::from_toml(r#"
///     [case]
///     dimension = 2
///     [geometry]
///     tank = [0.4, 0.3]
///     fluid = [0.1, 0.2]
///     [numerics]
///     l0 = 0.01
///     [run]
///     end_time = 0.1
/// "#, "doc.toml".as_ref()).unwrap();
/// let p = geometry::build::<2>(&case);
/// assert_eq!(p.count(Kind::Fluid), 10 * 20);
/// ```
pub fn build<const D: usize>(case: &Case) -> Particles<D> {
    assert_eq!(case.dimension, D, "the case's dimension picks D");
    if !case.geometry.parts.is_empty() {
        return build_parts::<D>(case);
    }
    let g = &case.geometry;
    let l0 = case.numerics.l0;
    let layers = (g.wall_layers + g.dummy_layers) as i64;
    let n: Vec<i64> = g.tank.iter().map(|&t| cells(t, l0) as i64).collect();
    let f_lo: Vec<i64> = g
        .fluid_origin
        .iter()
        .map(|&o| cells(o, l0) as i64)
        .collect();
    let f_hi: Vec<i64> = g
        .fluid
        .iter()
        .zip(&f_lo)
        .map(|(&f, &lo)| lo + cells(f, l0) as i64)
        .collect();

    // Lattice bounds: walls on every side but the top (the +y side, d = 1).
    let lo = [-layers; D];
    let mut hi = [0i64; D];
    for d in 0..D {
        hi[d] = n[d] + if d == 1 { 0 } else { layers };
    }

    let mut p = Particles::<D>::new();
    let mut k = lo;
    'lattice: loop {
        // How many layers outside the tank this cell is (0 inside).
        let depth = (0..D)
            .map(|d| {
                if k[d] < 0 {
                    -k[d]
                } else if k[d] >= n[d] {
                    k[d] - n[d] + 1
                } else {
                    0
                }
            })
            .max()
            .unwrap_or(0);
        let x = VecD::<D>::from_fn(|d, _| (k[d] as f64 + 0.5) * l0);
        if depth == 0 {
            if (0..D).all(|d| k[d] >= f_lo[d] && k[d] < f_hi[d]) {
                p.push(x, Kind::Fluid);
            }
        } else if depth <= g.wall_layers as i64 {
            p.push(x, Kind::Wall);
        } else {
            p.push(x, Kind::Dummy);
        }
        for d in (0..D).rev() {
            k[d] += 1;
            if k[d] < hi[d] {
                continue 'lattice;
            }
            k[d] = lo[d];
        }
        break;
    }
    p
}

/// What a particle of a case with parts was made by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The rectangular tank's walls.
    Tank,
    /// The tank's fluid block.
    Block,
    /// The part of this index in `geometry.parts`.
    Part(usize),
}

impl Source {
    fn code(self) -> u32 {
        match self {
            Source::Tank => 0,
            Source::Block => 1,
            Source::Part(i) => 2 + i as u32,
        }
    }

    fn of_code(c: u32) -> Source {
        match c {
            0 => Source::Tank,
            1 => Source::Block,
            i => Source::Part(i as usize - 2),
        }
    }
}

/// A lattice of more cells than this is refused (`geometry.parts`): its cells are classified
/// one by one, a byte and a word each.
pub const MAX_LATTICE_CELLS: f64 = 4e8;

/// The box of lattice cells a case with parts is built on: the first cell and the number
/// along each direction. It holds the tank grown by its layers (none above), the fluid parts,
/// and the wall parts grown by the layers and one cell more.
fn lattice_box(case: &Case) -> (Vec<i64>, Vec<f64>) {
    let g = &case.geometry;
    let d = case.dimension;
    let l0 = case.numerics.l0;
    let layers = (g.wall_layers + g.dummy_layers) as i64;
    let (mut lo, mut hi) = (vec![f64::INFINITY; d], vec![f64::NEG_INFINITY; d]);
    if g.has_tank() {
        for k in 0..d {
            let n = cells(g.tank[k], l0) as f64;
            lo[k] = lo[k].min(-layers as f64);
            hi[k] = hi[k].max(n - 1.0 + if k == 1 { 0.0 } else { layers as f64 });
        }
    }
    for p in &g.parts {
        let (blo, bhi) = p.shape.bounds(d);
        let grow = match p.kind {
            PartKind::Wall => layers as f64 + 1.0,
            PartKind::Fluid => 0.0,
        };
        for k in 0..d {
            // The first and last cell centres within the box.
            lo[k] = lo[k].min((blo[k] / l0 - 0.5).ceil() - grow);
            hi[k] = hi[k].max((bhi[k] / l0 - 0.5).floor() + grow);
        }
    }
    let n = (0..d).map(|k| (hi[k] - lo[k] + 1.0).max(0.0)).collect();
    (lo.iter().map(|&x| x as i64).collect(), n)
}

/// The cells of the lattice a case with parts is classified on (none without parts).
pub fn lattice_cells(case: &Case) -> f64 {
    if case.geometry.parts.is_empty() {
        return 0.0;
    }
    lattice_box(case).1.iter().product()
}

const OPEN: u8 = 0;
const SOLID: u8 = 1;
const VOID: u8 = 2;
const NOBODY: u32 = u32::MAX;

/// Calls `emit` with each particle of a case with parts, in lattice order (the last
/// coordinate fastest, as [`build`] orders the tank's): its cell, kind and source.
fn fill<const D: usize>(case: &Case, mut emit: impl FnMut(&[i64; D], Kind, Source)) {
    let g = &case.geometry;
    let l0 = case.numerics.l0;
    let (w, layers) = (g.wall_layers, g.wall_layers + g.dummy_layers);
    let (lo, n) = lattice_box(case);
    let n: Vec<usize> = n.iter().map(|&x| x as usize).collect();
    let total: usize = n.iter().product();
    let tank: Vec<i64> = g.tank.iter().map(|&t| cells(t, l0) as i64).collect();
    let block: Vec<(i64, i64)> = g
        .fluid_origin
        .iter()
        .zip(&g.fluid)
        .map(|(&o, &f)| {
            let a = cells(o, l0) as i64;
            (a, a + cells(f, l0) as i64)
        })
        .collect();
    let bounds: Vec<(Vec<f64>, Vec<f64>)> = g.parts.iter().map(|p| p.shape.bounds(D)).collect();
    let coords = |i: usize| {
        let mut k = [0i64; D];
        let mut r = i;
        for d in (0..D).rev() {
            k[d] = lo[d] + (r % n[d]) as i64;
            r /= n[d];
        }
        k
    };
    let classify = |k: [i64; D]| -> (u8, u32) {
        let x: [f64; D] = std::array::from_fn(|d| (k[d] as f64 + 0.5) * l0);
        if !tank.is_empty() {
            let beside = (0..D).any(|d| d != 1 && (k[d] < 0 || k[d] >= tank[d]));
            if k[1] < 0 || (beside && k[1] < tank[1]) {
                return (SOLID, Source::Tank.code());
            }
            if beside {
                return (VOID, NOBODY);
            }
        }
        let inside = |i: usize| {
            let (blo, bhi) = &bounds[i];
            (0..D).all(|d| x[d] >= blo[d] && x[d] <= bhi[d]) && g.parts[i].shape.contains(&x)
        };
        for (i, p) in g.parts.iter().enumerate() {
            if p.kind == PartKind::Wall && inside(i) == (p.side == Side::Outside) {
                return (SOLID, Source::Part(i).code());
            }
        }
        if !block.is_empty() && (0..D).all(|d| k[d] >= block[d].0 && k[d] < block[d].1) {
            return (OPEN, Source::Block.code());
        }
        for (i, p) in g.parts.iter().enumerate() {
            if p.kind == PartKind::Fluid && inside(i) {
                return (OPEN, Source::Part(i).code());
            }
        }
        (OPEN, NOBODY)
    };
    let cell: Vec<(u8, u32)> = (0..total)
        .into_par_iter()
        .map(|i| classify(coords(i)))
        .collect();

    // The depth of each solid cell, by a breadth-first search from the open cells with the
    // king's moves (the max-norm distance), as deep as the layers go.
    let mut depth: Vec<u8> = cell
        .iter()
        .map(|&(s, _)| if s == OPEN { 0 } else { u8::MAX })
        .collect();
    let mut queue: std::collections::VecDeque<usize> =
        (0..total).filter(|&i| depth[i] == 0).collect();
    let mut stride = [1usize; D];
    for d in (0..D.saturating_sub(1)).rev() {
        stride[d] = stride[d + 1] * n[d + 1];
    }
    let moves: Vec<[i64; D]> = (0..3usize.pow(D as u32))
        .map(|m| std::array::from_fn(|d| ((m / 3usize.pow(d as u32)) % 3) as i64 - 1))
        .filter(|o: &[i64; D]| o.iter().any(|&x| x != 0))
        .collect();
    while let Some(i) = queue.pop_front() {
        let next = depth[i] + 1;
        if usize::from(next) > layers {
            continue;
        }
        let k = coords(i);
        for o in &moves {
            let inside = (0..D).all(|d| {
                let j = k[d] + o[d] - lo[d];
                j >= 0 && (j as usize) < n[d]
            });
            if !inside {
                continue;
            }
            let j = (0..D).fold(0usize, |j, d| {
                j + (k[d] + o[d] - lo[d]) as usize * stride[d]
            });
            if depth[j] == u8::MAX {
                depth[j] = next;
                queue.push_back(j);
            }
        }
    }
    for (i, &(state, owner)) in cell.iter().enumerate() {
        let kind = match state {
            OPEN if owner != NOBODY => Kind::Fluid,
            SOLID if usize::from(depth[i]) <= w => Kind::Wall,
            SOLID if usize::from(depth[i]) <= layers => Kind::Dummy,
            _ => continue,
        };
        emit(&coords(i), kind, Source::of_code(owner));
    }
}

/// What `fill` makes of a case with parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// The particles of each kind.
    pub counts: Counts,
    /// Those of the tank, the block and each part, in that order.
    pub by_source: Vec<Counts>,
    /// The lowest particle centre in each direction, m.
    pub lo: Vec<f64>,
    /// The highest, m.
    pub hi: Vec<f64>,
    /// The lowest wall particle centre in each direction, m (infinite without walls).
    pub wall_lo: Vec<f64>,
    /// The highest, m.
    pub wall_hi: Vec<f64>,
}

/// The particles of a case with parts, counted (a lattice walk, no particles stored).
pub fn survey(case: &Case) -> Survey {
    match case.dimension {
        2 => survey_d::<2>(case),
        _ => survey_d::<3>(case),
    }
}

fn survey_d<const D: usize>(case: &Case) -> Survey {
    let l0 = case.numerics.l0;
    let zero = Counts {
        fluid: 0,
        wall: 0,
        dummy: 0,
    };
    let mut s = Survey {
        counts: zero,
        by_source: vec![zero; 2 + case.geometry.parts.len()],
        lo: vec![f64::INFINITY; D],
        hi: vec![f64::NEG_INFINITY; D],
        wall_lo: vec![f64::INFINITY; D],
        wall_hi: vec![f64::NEG_INFINITY; D],
    };
    fill::<D>(case, |k, kind, source| {
        let by = &mut s.by_source[source.code() as usize];
        for c in [&mut s.counts, by] {
            match kind {
                Kind::Fluid => c.fluid += 1,
                Kind::Wall => c.wall += 1,
                Kind::Dummy => c.dummy += 1,
            }
        }
        for (d, &kd) in k.iter().enumerate() {
            let x = (kd as f64 + 0.5) * l0;
            s.lo[d] = s.lo[d].min(x);
            s.hi[d] = s.hi[d].max(x);
            if kind == Kind::Wall {
                s.wall_lo[d] = s.wall_lo[d].min(x);
                s.wall_hi[d] = s.wall_hi[d].max(x);
            }
        }
    });
    if s.counts.total() == 0 {
        s.lo = vec![0.0; D];
        s.hi = vec![0.0; D];
    }
    s
}

fn build_parts<const D: usize>(case: &Case) -> Particles<D> {
    let l0 = case.numerics.l0;
    let mut p = Particles::<D>::new();
    fill::<D>(case, |k, kind, source| {
        p.push(VecD::<D>::from_fn(|d, _| (k[d] as f64 + 0.5) * l0), kind);
        if let (Kind::Fluid, Source::Part(i)) = (kind, source) {
            let v = &case.geometry.parts[i].velocity;
            *p.velocity.last_mut().expect("just pushed") = VecD::<D>::from_fn(|d, _| v[d]);
        }
    });
    p
}

/// The extent of the case's geometry, m: the tank's inner size, or, without a tank, the span
/// of its particles.
pub fn extent(case: &Case) -> Vec<f64> {
    if case.geometry.has_tank() {
        case.geometry.tank.clone()
    } else {
        span(case)
    }
}

/// The box the case's particles fill, m (the tank's inner box if it has one): the lower and
/// upper corners.
pub fn frame(case: &Case) -> (Vec<f64>, Vec<f64>) {
    if case.geometry.has_tank() {
        (vec![0.0; case.dimension], case.geometry.tank.clone())
    } else {
        let s = survey(case);
        let half = 0.5 * case.numerics.l0;
        (
            s.lo.iter().map(|x| x - half).collect(),
            s.hi.iter().map(|x| x + half).collect(),
        )
    }
}

/// The particle of a kind nearest a point, if there is one of that kind.
pub fn nearest<const D: usize>(p: &Particles<D>, point: &VecD<D>, kind: Kind) -> Option<usize> {
    (0..p.n_owned)
        .filter(|&i| p.kind[i] == kind)
        .min_by(|&a, &b| {
            (p.position[a] - point)
                .norm_squared()
                .total_cmp(&(p.position[b] - point).norm_squared())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(dimension: usize, geometry: &str) -> Case {
        let text = format!(
            "[case]\ndimension = {dimension}\n[geometry]\n{geometry}\n[numerics]\nl0 = 0.01\n\
             [run]\nend_time = 0.1\n"
        );
        Case::from_toml(&text, "count.toml".as_ref()).unwrap()
    }

    fn built<const D: usize>(case: &Case) -> Counts {
        let p = build::<D>(case);
        let n = |k| p.count(k) as u128;
        Counts {
            fluid: n(Kind::Fluid),
            wall: n(Kind::Wall),
            dummy: n(Kind::Dummy),
        }
    }

    #[test]
    fn the_count_is_what_build_makes() {
        for g in [
            "tank = [0.4, 0.3]\nfluid = [0.1, 0.2]",
            "tank = [0.4, 0.3]\nfluid = [0.4, 0.3]\nwall_layers = 1\ndummy_layers = 0",
            "tank = [0.4, 0.3]\nfluid = [0.1, 0.05]\nfluid_origin = [0.3, 0.25]\nwall_layers = 3",
            "tank = [0.05, 0.02]\nfluid = [0.01, 0.01]\ndummy_layers = 16",
        ] {
            let c = case(2, g);
            assert_eq!(count(&c), Some(built::<2>(&c)), "{g}");
        }
        for g in [
            "tank = [0.2, 0.1, 0.05]\nfluid = [0.05, 0.1, 0.05]",
            "tank = [0.2, 0.1, 0.05]\nfluid = [0.02, 0.03, 0.01]\nfluid_origin = [0.1, 0.0, 0.04]\n\
             wall_layers = 1\ndummy_layers = 5",
        ] {
            let c = case(3, g);
            assert_eq!(count(&c), Some(built::<3>(&c)), "{g}");
        }
    }

    #[test]
    fn the_span_is_that_of_the_particles() {
        let c = case(
            3,
            "tank = [0.2, 0.1, 0.05]\nfluid = [0.02, 0.03, 0.01]\nwall_layers = 1",
        );
        let p = build::<3>(&c);
        for (d, s) in span(&c).into_iter().enumerate() {
            let (lo, hi) = p.position.iter().fold((f64::MAX, f64::MIN), |(lo, hi), x| {
                (lo.min(x[d]), hi.max(x[d]))
            });
            assert!((hi - lo - s).abs() < 1e-12, "{d}: {s} vs {}", hi - lo);
        }
    }

    #[test]
    fn the_tank_of_parts_is_the_tank_of_the_shorthand() {
        // The block as a fluid part: the lattice of parts is the same box, in the same order,
        // so the particles are the same, id for id.
        for (d, g, part) in [
            (
                2,
                "tank = [0.4, 0.3]",
                "origin = [0.1, 0.0]\nsize = [0.1, 0.2]",
            ),
            (
                3,
                "tank = [0.2, 0.1, 0.05]\nwall_layers = 1",
                "origin = [0.0, 0.02, 0.01]\nsize = [0.05, 0.04, 0.03]",
            ),
        ] {
            let parts = case(
                d,
                &format!("{g}\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\n{part}"),
            );
            let origin = part
                .lines()
                .next()
                .unwrap()
                .replace("origin", "fluid_origin");
            let size = part.lines().nth(1).unwrap().replace("size", "fluid");
            let block = case(d, &format!("{g}\n{origin}\n{size}"));
            let same = |a: &Case, b: &Case| match d {
                2 => build::<2>(a) == build::<2>(b),
                _ => build::<3>(a) == build::<3>(b),
            };
            assert!(same(&parts, &block), "{g} {part}");
            assert_eq!(count(&parts), count(&block));
            for (a, b) in span(&parts).iter().zip(span(&block)) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn a_count_too_large_is_none() {
        let mut c = case(3, "tank = [0.2, 0.1, 0.05]\nfluid = [0.05, 0.1, 0.05]");
        c.geometry.tank = vec![1e300, 1e300, 1e300];
        assert_eq!(count(&c), None);
        // 1.8e19 cells (usize::MAX) along one direction still fit.
        c.geometry.tank = vec![1e300, 0.1, 0.05];
        assert!(count(&c).is_some_and(|n| n.total() > 1e20 as u128));
    }
}
