use mps::{case::Case, pressure::ReferenceCg, step::Simulation, particles::Kind};
fn main() {
    let case = Case::from_file(std::path::Path::new(&std::env::var("CASE").unwrap())).unwrap();
    let mut sim = Simulation::<2>::new(&case);
    let mut solver = ReferenceCg { rtol: 1e-10, max_iterations: 10000 };
    let end: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    while let Some(dt) = sim.dt_towards(end) { sim.step(&mut solver, dt).unwrap(); }
    let p = &sim.particles;
    let l0 = 0.012;
    // columns: fluid last column (id-based: initial x), wall inner column x=0.246, outer 0.258
    for i in 0..p.len() {
        let x = p.position[i][0]; let y = p.position[i][1];
        if y > 0.15 && y < 0.27 && x > 0.2 && x < 0.26 && p.kind[i] != Kind::Dummy {
            println!("{:?} x={:.4} y={:.4} p={:8.1} hydro={:8.1} n/n0={:.4} surf={} v=({:.3},{:.3})", p.kind[i], x, y, p.pressure[i], 1000.0*9.81*(0.24-y).max(0.0), sim.number_density[i]/sim.model.number_density.n0, sim.free_surface[i], p.velocity[i][0], p.velocity[i][1]);
        }
    }
    let _ = l0;
}
