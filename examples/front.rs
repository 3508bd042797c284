fn main() {
    let f = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(f).unwrap();
    let front: Vec<(f64, f64)> = text.lines().skip(1).map(|l| { let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect(); (v[2], v[3]) }).collect();
    for s in [0.0, 0.175] { println!("shift {s}: rms {:?}", mps::validation::front_rms_error(&front, s, 3.89)); }
    for &(t, z) in mps::validation::MARTIN_MOYCE.iter() { println!("T={t} Z_exp={z} Z_sim={:?}", mps::validation::interpolate(&front, t)); }
}
