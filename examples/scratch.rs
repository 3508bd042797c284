use mps::{case::Case, pressure::ReferenceCg, step::Simulation, particles::Kind};
fn main() {
    let case = Case::from_file(std::path::Path::new(&std::env::var("CASE").unwrap_or("cases/hydrostatic_2d.toml".into()))).unwrap();
    let mut parts = mps::geometry::build::<2>(&case);
    let amp: f64 = std::env::var("AMP").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let mut seed = 12345u64;
    let mut rnd = || { seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((seed >> 11) as f64 / (1u64<<53) as f64) - 0.5 };
    for i in 0..parts.len() { if parts.kind[i] == Kind::Fluid { parts.position[i] += nalgebra::Vector2::new(rnd(), rnd()) * amp * case.numerics.l0; } }
    let mut sim = Simulation::<2>::from_particles(&case, parts, 0.0, 0);
    let mut solver = ReferenceCg { rtol: 1e-9, max_iterations: 10000 };
    let probe = mps::geometry::nearest(&sim.particles, &nalgebra::Vector2::new(0.12, 0.006), Kind::Fluid).unwrap();
    let end: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.3);
    let every: u64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(50);
    while let Some(dt) = sim.dt_towards(end) {
        let rep = sim.step(&mut solver, dt).unwrap();
        if sim.step % every == 0 {
            let p = &sim.particles;
            let nsurf_fluid = (0..p.len()).filter(|&i| p.kind[i]==Kind::Fluid && sim.free_surface[i]).count();
            let nsurf_wall = (0..p.len()).filter(|&i| p.kind[i]==Kind::Wall && sim.free_surface[i]).count();
            let (mut im, mut vm) = (0, 0.0);
            for i in 0..p.len() { if p.velocity[i].norm() > vm { vm = p.velocity[i].norm(); im = i; } }
            let (mut ip, mut pm) = (0, 0.0);
            for i in 0..p.len() { if p.pressure[i] > pm { pm = p.pressure[i]; ip = i; } }
            println!("  fastest {:?} at {:?} v={:?} n={:.3}; pmax {:.0} at {:?} {:?}", p.kind[im], p.position[im].as_slice(), p.velocity[im].as_slice(), sim.number_density[im], pm, p.kind[ip], p.position[ip].as_slice());
            println!("t={:.4} dt={:.2e} it={} umax={:.3e} p_probe={:.1} (exact {:.1}) y={:.5} surf_f={} surf_w={} coll={}", sim.time, rep.dt, rep.solve.iterations, rep.u_max, p.pressure[probe], 1000.0*9.81*(0.24-0.006), p.position[probe][1], nsurf_fluid, nsurf_wall, rep.collisions);
        }
    }
}
