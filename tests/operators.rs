//! The MPS operators on a regular lattice, where they must be exact, and the neighbour search
//! against brute force.

use mps::model::neighbours::NeighbourList;
use mps::model::neighbours::PairValues;
use mps::model::operators::{
    divergence, gradient, laplacian, number_density, pair_weights, Kernel,
};
use mps::model::particles::VecD;
use mps::model::weight::Weight;

/// A cubic lattice of (2m+1)^D points of spacing l0 around the origin; the centre is index `c`.
fn lattice<const D: usize>(m: i64, l0: f64) -> (Vec<VecD<D>>, usize) {
    let side = 2 * m + 1;
    let n = side.pow(D as u32);
    let mut pts = Vec::with_capacity(n as usize);
    let mut centre = 0;
    for k in 0..n {
        let mut rest = k;
        let mut p = VecD::<D>::zeros();
        for d in 0..D {
            p[d] = ((rest % side) - m) as f64 * l0;
            rest /= side;
        }
        if p.norm_squared() == 0.0 {
            centre = k as usize;
        }
        pts.push(p);
    }
    (pts, centre)
}

fn check_exact<const D: usize>() {
    let l0 = 0.012;
    for weight in Weight::ALL {
        for re_over_l0 in [2.0, 2.1, 3.1, 4.0] {
            let k = Kernel::from_lattice::<D>(weight, re_over_l0 * l0, l0);
            let (mut pts, c) = lattice::<D>(5, l0);
            // Shift the whole lattice: the operators must not care where the origin is.
            let shift = VecD::<D>::from_fn(|d, _| 0.37 + 0.1 * d as f64);
            for p in &mut pts {
                *p += shift;
            }
            let nb = NeighbourList::build(&pts, pts.len(), k.re).unwrap();
            let all = |_| true;
            let ctx = format!("{weight} re = {re_over_l0} l0, D = {D}");

            // n0 is the centre's number density.
            let n = number_density(c, &pts, nb.of(c), &k);
            assert!(
                (n - k.n0).abs() <= 1e-12 * k.n0,
                "{ctx}: n {n} vs n0 {}",
                k.n0
            );

            // Gradient of a linear field a·r + b is a.
            let a = VecD::<D>::from_fn(|d, _| 1.5 - 0.7 * d as f64);
            let phi: Vec<f64> = pts.iter().map(|p| a.dot(p) + 3.0).collect();
            let mut w = PairValues::default();
            pair_weights(&k, &pts, &nb, &mut w);
            let (js, ws) = nb.pairs(&w, c);
            let g = gradient(c, phi[c], &pts, &phi, js, ws, &k, all);
            assert!(
                (g - a).norm() <= 1e-10 * a.norm(),
                "{ctx}: gradient {g:?} vs {a:?}"
            );

            // Laplacian of |r − r_c|² is 2d.
            let psi: Vec<f64> = pts.iter().map(|p| (p - pts[c]).norm_squared()).collect();
            let lap = laplacian(c, &pts, &psi, nb.of(c), &k, all);
            assert!(
                (lap - 2.0 * D as f64).abs() <= 1e-10,
                "{ctx}: Laplacian {lap} vs {}",
                2 * D
            );

            // Divergence of the linear field u = r is d.
            let u: Vec<VecD<D>> = pts.clone();
            let div = divergence(c, &pts, &u, nb.of(c), &k, all);
            assert!((div - D as f64).abs() <= 1e-10, "{ctx}: divergence {div}");
        }
    }
}

#[test]
fn operators_are_exact_on_a_lattice_in_2d() {
    check_exact::<2>();
}

#[test]
fn operators_are_exact_on_a_lattice_in_3d() {
    check_exact::<3>();
}

/// A small deterministic generator, so that the test is the same on every run.
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

fn brute_force<const D: usize>() {
    let mut seed = 7 + D as u64;
    let n = 3000;
    let pts: Vec<VecD<D>> = (0..n)
        .map(|_| VecD::<D>::from_fn(|_, _| lcg(&mut seed)))
        .collect();
    let radius = 0.07;
    let list = NeighbourList::build(&pts, n, radius).unwrap();
    let mut total = 0;
    for i in 0..n {
        let mut got: Vec<u32> = list.of(i).to_vec();
        got.sort_unstable();
        let want: Vec<u32> = (0..n)
            .filter(|&j| j != i && (pts[j] - pts[i]).norm() < radius)
            .map(|j| j as u32)
            .collect();
        assert_eq!(got, want, "particle {i}");
        total += want.len();
    }
    // The test must see neighbours to mean anything.
    assert!(total > n, "{total} pairs");
    // The short list cut from the long one is the search at the shorter radius.
    let short = list.within(&pts, 0.03);
    let direct = NeighbourList::build(&pts, n, 0.03).unwrap();
    for i in 0..n {
        let (mut a, mut b) = (short.of(i).to_vec(), direct.of(i).to_vec());
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "particle {i}");
    }
}

#[test]
fn neighbour_search_agrees_with_brute_force_in_2d() {
    brute_force::<2>();
}

#[test]
fn neighbour_search_agrees_with_brute_force_in_3d() {
    brute_force::<3>();
}

#[test]
fn neighbour_lists_do_not_depend_on_the_thread_count() {
    let mut seed = 99;
    let pts: Vec<VecD<2>> = (0..20000)
        .map(|_| VecD::<2>::from_fn(|_, _| lcg(&mut seed)))
        .collect();
    let many = NeighbourList::build(&pts, pts.len(), 0.02).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let one = pool.install(|| NeighbourList::build(&pts, pts.len(), 0.02).unwrap());
    for i in 0..pts.len() {
        assert_eq!(many.of(i), one.of(i));
    }
}

// --------------------------------------------------------------------- the collision model

/// A fluid particle falling through the centre of the widest gap of a wall of particles, 0.1 l0
/// above the wall's line (2D) or plane (3D), in one collision sweep of the dam break's model:
/// in 2D the midpoint of two wall particles, l0 √0.26 ≈ 0.51 l0 from each; in 3D the centre of
/// a square of four, l0 √0.51 ≈ 0.71 l0 from each. With the default wall distance it collides
/// with all of them, each taking (1 + e) of its approach velocity along the line to it. With
/// Koshizuka's 0.5 l0 for the fluid–wall pairs it passes unhindered, in 2D too, since it never
/// comes nearer than l0/2: the paper's dam break lost particles through its downstream wall so,
/// and the SPHERIC case through its floor.
#[test]
fn a_wall_of_particles_is_closed_to_the_collision_model() {
    use mps::case::{Case, Collision};
    use mps::model::particles::{Kind, Particles};
    use mps::model::Model;
    use mps::step::StepState;
    use nalgebra::SVector;

    fn fall<const D: usize>(case: &Case, wall_distance: f64) -> (f64, usize) {
        let mut case = case.clone();
        case.numerics.collision.wall_distance = wall_distance;
        let m = Model::<D>::new(&case);
        let l0 = m.l0;
        let mut p = Particles::<D>::new();
        let at = |x: f64, z: f64| {
            let mut r = SVector::<f64, D>::zeros();
            r[0] = x * l0;
            if D == 3 {
                r[2] = z * l0;
            }
            r
        };
        let mut fluid = at(0.0, 0.0);
        fluid[1] = 0.1 * l0;
        p.push(fluid, Kind::Fluid);
        let corners: &[(f64, f64)] = if D == 3 {
            &[(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)]
        } else {
            &[(-0.5, 0.0), (0.5, 0.0)]
        };
        for &(x, z) in corners {
            p.push(at(x, z), Kind::Wall);
        }
        let neighbours = NeighbourList::build(&p.position, p.len(), 1.5 * l0).unwrap();
        let mut down = SVector::<f64, D>::zeros();
        down[1] = -1.0;
        let mut s = StepState::<D> {
            dt: 1e-4,
            velocity: std::iter::once(down)
                .chain(std::iter::repeat(SVector::zeros()).take(corners.len()))
                .collect(),
            position: p.position.clone(),
            ..StepState::default()
        };
        mps::step::collision::collide(&p, &neighbours, &m, &mut s);
        (s.velocity[0][1], s.collisions)
    }

    for (dimension, file) in [
        (2, "cases/dam_break_paper.toml"),
        (3, "cases/dam_break_3d.toml"),
    ] {
        let path = std::path::Path::new(file);
        let case = Case::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap();
        assert_eq!(
            case.numerics.collision.wall_distance,
            Collision::wall_default(dimension)
        );
        let through = |d| {
            if dimension == 3 {
                fall::<3>(&case, d)
            } else {
                fall::<2>(&case, d)
            }
        };
        let (v, hits) = through(Collision::wall_default(dimension));
        let e = case.numerics.collision.restitution;
        let walls = 2 * (dimension - 1);
        // the square of the line's vertical component: 0.01 over the squared distance
        let ny2 = 0.01 / (0.01 + 0.25 * (dimension - 1) as f64);
        let expected = -1.0 + walls as f64 * (1.0 + e) * ny2;
        assert!(
            hits == walls && (v - expected).abs() < 1e-12,
            "{dimension}D: {v} m/s after {hits} collisions"
        );
        let (v, hits) = through(0.5);
        assert!(v == -1.0 && hits == 0, "{dimension}D: {v} {hits}");
    }
}
