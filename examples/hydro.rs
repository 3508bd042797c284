use mps::{case::Case, pressure::ReferenceCg, step::Simulation, particles::Kind};
fn main() {
    let case = Case::from_file(std::path::Path::new(&std::env::var("CASE").unwrap())).unwrap();
    let mut sim = Simulation::<2>::new(&case);
    let mut solver = ReferenceCg { rtol: 1e-9, max_iterations: 10000 };
    let end = case.run.end_time;
    let h = case.geometry.fluid[1];
    let rho_g = case.physics.density * 9.81;
    let (mut num, mut den, mut umax_sum, mut k) = (0.0, 0.0, 0.0, 0);
    while let Some(dt) = sim.dt_towards(end) {
        let rep = sim.step(&mut solver, dt).unwrap();
        if sim.time > end - 0.5 {
            let p = &sim.particles;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid && p.position[i][1] < h / 2.0 {
                    num += p.pressure[i] * dt; den += rho_g * (h - p.position[i][1]) * dt;
                }
            }
            umax_sum += rep.u_max; k += 1;
        }
    }
    println!("ratio mean p / hydrostatic (lower half, last 0.5 s) = {:.4}; mean umax {:.3}", num / den, umax_sum / k as f64);
}
