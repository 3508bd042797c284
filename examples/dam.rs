use mps::{case::Case, pressure::ReferenceCg, step::Simulation, run::*};
fn main() {
    let case = Case::from_file(std::path::Path::new(&std::env::var("CASE").unwrap_or("cases/dam_break_paper.toml".into()))).unwrap();
    let mut sim = Simulation::<2>::new(&case);
    let mut solver = ReferenceCg { rtol: 1e-9, max_iterations: 20000 };
    let end: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    std::fs::create_dir_all(&std::env::var("OUT").unwrap_or("/tmp/dam".into())).unwrap();
    let probes = Probes::resolve(&case, &sim).unwrap();
    let mut h = Histories::create(std::path::Path::new(&std::env::var("OUT").unwrap_or("/tmp/dam".into())), &case, &probes).unwrap();
    let t0 = std::time::Instant::now();
    let r = run_to(&mut sim, &mut solver, end, &mut h, |s, rep| if s.step % 1000 == 0 { eprintln!("t={:.3} dt={:.2e} it={} umax={:.2}", s.time, rep.dt, rep.solve.iterations, rep.u_max) });
    println!("{:?} wall {:?}", r.map(|s| (s.steps, s.mean_iterations)), t0.elapsed());
}
