//! The particles' memory order (`mps::model::order`): a run puts drifted particles back in
//! the space-filling curve's order, and the order does not change the flow. One test, since
//! PETSc can be initialised once per process.

mod common;

use mps::case::Case;
use mps::model::{geometry, order};
use mps::petsc::pressure_solver::{set_default_options, PetscPressureSolver};
use mps::petsc::Petsc;
use mps::step::Simulation;
use std::collections::HashMap;
use std::ffi::OsString;
use std::path::Path;

/// Each owned particle's position, velocity, pressure, number density and free-surface flag
/// by id.
fn by_id(s: &Simulation<2>) -> HashMap<u32, [f64; 7]> {
    let p = &s.particles;
    (0..p.n_owned)
        .map(|i| {
            let (x, u) = (p.position[i], p.velocity[i]);
            let n = s.number_density[i];
            let surface = f64::from(u8::from(s.free_surface[i]));
            (p.id[i], [x[0], x[1], u[0], u[1], p.pressure[i], n, surface])
        })
        .collect()
}

/// The largest differences, by id, of positions (in l0), pressures (of the largest) and
/// number densities (relative) between two runs; and that their free-surface flags agree.
fn differences(a: &Simulation<2>, b: &Simulation<2>, l0: f64) -> (f64, f64, f64) {
    let (ma, mb) = (by_id(a), by_id(b));
    assert_eq!(ma.len(), mb.len());
    let p_max = ma.values().map(|v| v[4].abs()).fold(0.0, f64::max);
    let (mut dx, mut dp, mut dn) = (0.0f64, 0.0f64, 0.0f64);
    for (id, va) in &ma {
        let vb = &mb[id];
        dx = dx.max((va[0] - vb[0]).abs().max((va[1] - vb[1]).abs()) / l0);
        dp = dp.max((va[4] - vb[4]).abs() / p_max);
        dn = dn.max((va[5] - vb[5]).abs() / va[5].abs().max(1.0));
        // What the particle files show: the flags are the same particles'.
        assert_eq!(va[6], vb[6], "particle {id}'s free-surface flag");
    }
    (dx, dp, dn)
}

#[test]
fn shuffled_particles_are_put_in_curve_order_and_flow_as_the_lattice_does() {
    // A tight tolerance, so that the runs differ by the order of their sums alone.
    let args: Vec<OsString> = ["-ksp_rtol", "1e-12"].iter().map(OsString::from).collect();
    let petsc = Petsc::init(&args).unwrap();
    set_default_options(&petsc, 2).unwrap();
    let case = Case::from_toml(common::SMALL_DAM_BREAK, Path::new("small.toml")).unwrap();
    let lattice = geometry::build::<2>(&case);
    let cell = mps::model::Model::<2>::new(&case).search_radius;
    // The lattice is in order (a descent a column); a shuffle of it is not.
    assert!(!order::drifted(&lattice.position, cell));
    let mut shuffled = lattice.clone();
    let mut perm: Vec<usize> = (0..shuffled.n_owned).collect();
    let mut s = 7u64;
    for k in (1..perm.len()).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        perm.swap(k, (s >> 33) as usize % (k + 1));
    }
    shuffled.select(&perm);
    assert!(order::drifted(&shuffled.position, cell));

    let mut a = Simulation::<2>::from_particles(&case, lattice, 0.0, 0);
    let mut b = Simulation::<2>::from_particles(&case, shuffled, 0.0, 0);
    let mut solver_a = PetscPressureSolver::new(&petsc).unwrap();
    let mut solver_b = PetscPressureSolver::new(&petsc).unwrap();
    let l0 = case.numerics.l0;
    for step in 1..=200 {
        // The same cap for both (each step takes its own Courant step under it: those differ
        // by round-off).
        let dt = a.stable_dt();
        a.step(&mut solver_a, dt).unwrap();
        b.step(&mut solver_b, dt).unwrap();
        // The first step (the solver starts afresh at each) restored the shuffled run's order,
        // and left the lattice's as it was.
        let pb = &b.particles;
        let keys: Vec<u64> = pb.position[..pb.n_owned]
            .iter()
            .map(|x| order::curve_key(x, cell))
            .collect();
        if step == 1 {
            assert!(keys.windows(2).all(|w| w[0] <= w[1]), "not in curve order");
            // What a particle file written now would hold is each particle's own.
            let (dx, dp, dn) = differences(&a, &b, l0);
            assert!(dx < 1e-12 && dp < 1e-9 && dn < 1e-12, "{dx} {dp} {dn}");
            let ids = &a.particles.id;
            assert!(
                ids.windows(2).all(|w| w[0] < w[1]),
                "the lattice was reordered"
            );
        }
        assert!(!order::drifted(&pb.position[..pb.n_owned], cell));
    }
    // The same flow by id. The solves meet 1e-12 of ‖b‖; the sums' orders differ, and 200
    // steps of a dam break amplify that round-off. Measured: positions 4e-14 l0 apart at
    // most, pressures 5e-12 of the largest, so the bounds leave a margin of some 200.
    assert!(a.time > 0.05, "{} s", a.time);
    assert!(
        (a.time - b.time).abs() < 1e-12 * a.time,
        "{} s, {} s",
        a.time,
        b.time
    );
    let (dx, dp, dn) = differences(&a, &b, l0);
    assert!(dx < 1e-11, "positions {dx} l0 apart");
    assert!(dp < 1e-9, "pressures {dp} of the largest apart");
    assert!(dn < 1e-11, "number densities {dn} apart");
    assert!(dx < 1e-11, "positions {dx} l0 apart");
    assert!(dp < 1e-9, "pressures {dp} of the largest apart");
}
