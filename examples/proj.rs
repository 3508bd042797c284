use mps::{case::Case, pressure::*, particles::*, neighbours::NeighbourList, density::*, correction::correct, model::Model};
fn main() {
    let case = Case::from_file(std::path::Path::new(&std::env::var("CASE").unwrap())).unwrap();
    let mut p = mps::geometry::build::<2>(&case);
    let m = Model::<2>::new(&case);
    // no gravity; random perturbation
    let mut seed = 12345u64;
    let mut rnd = || { seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((seed >> 11) as f64 / (1u64<<53) as f64) - 0.5 };
    let amp: f64 = std::env::var("AMP").map(|s| s.parse().unwrap()).unwrap_or(1e-3);
    for i in 0..p.len() { if p.kind[i] == Kind::Fluid { p.position[i] += VecD::<2>::new(rnd(), rnd()) * amp * m.l0; } }
    let dt = 1e-3;
    let nb = NeighbourList::build(&p.position, p.n_owned, m.search_radius).unwrap();
    for it in 0..5 {
        let n = number_densities(&p.position, p.n_owned, &nb, &m.number_density);
        let s = free_surface(&p.kind, &n, m.beta, m.number_density.n0);
        let interior = |i: usize| p.kind[i]==Kind::Fluid && !s[i] && p.position[i][1] < 0.15 && p.position[i][1] > 0.05 && p.position[i][0] > 0.05 && p.position[i][0] < 0.19;
        let rms = ((0..p.n_owned).filter(|&i| interior(i)).map(|i| ((n[i]-m.number_density.n0)/m.number_density.n0).powi(2)).sum::<f64>() / (0..p.n_owned).filter(|&i| interior(i)).count() as f64).sqrt();
        println!("iter {it}: rms dn/n0 interior = {rms:.3e}");
        let inp = PpeInput { position: &p.position, kind: &p.kind, surface: &s, n_star: &n, n_start: None, n_owned: p.n_owned };
        let ppe = assemble(&inp, &nb, &m, dt);
        let mut x = vec![0.0; ppe.rhs.len()];
        ReferenceCg { rtol: 1e-12, max_iterations: 100000 }.solve(&ppe.matrix, &ppe.rhs, &mut x).unwrap();
        let pr = scatter(&ppe, &x, p.len(), false);
        let mut u = vec![VecD::<2>::zeros(); p.len()];
        let mut r = p.position.clone();
        correct(&p.kind, p.n_owned, &pr, &nb, &m, dt, &mut u, &mut r);
        p.position = r;
    }
}
