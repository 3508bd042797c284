//! Per-frame measures of a run's pressure field (see `mps::study::pressure`):
//!
//!     cargo run --release --example measure -- OUT_DIR L0 [H]
//!
//! prints, per particle file: the time, the hydrostatic error and the pressure's slope in
//! units of ρ g (with the still water's depth H, m), the interior share at p ≤ 0, the median
//! interior pressure and the mean nearest-neighbour distance / l0.

use mps::output::{read_frame, Pvd};
use mps::study::pressure::*;
use std::io::Write;
use std::path::Path;

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    // Piped into `head`, the reader goes away: that ends the listing, it is not an error.
    match run() {
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            Ok(())
        }
        r => r,
    }
}

fn run() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: measure OUT_DIR L0 [H]".into());
    }
    let dir = Path::new(&args[1]);
    let l0: f64 = args[2].parse()?;
    let h: Option<f64> = args.get(3).map(|s| s.parse()).transpose()?;
    let pvd = Pvd::read(&dir.join("particles.pvd"))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "time\thydrostatic\tslope\tp<=0\tmedian_p\tnn/l0")?;
    let show = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4}"));
    for e in pvd.entries() {
        let f = read_frame(&dir.join(&e.file))?;
        let hy = h.and_then(|h| hydrostatic_error(&f, 1000.0, 9.81, h));
        let slope = h.and_then(|h| hydrostatic_slope(&f, 1000.0, 9.81, h));
        writeln!(
            out,
            "{:.3}\t{}\t{}\t{}\t{}\t{}",
            e.time,
            show(hy),
            show(slope),
            show(nonpositive_share(&f)),
            show(median_interior_pressure(&f)),
            show(mean_nearest_neighbour(&f, l0))
        )?;
    }
    let front = dir.join("front.csv");
    if let Ok(text) = std::fs::read_to_string(&front) {
        let tz: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .filter_map(|l| {
                let c: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
                (c.len() == 4).then(|| (c[2], c[3]))
            })
            .collect();
        let rms = |shift| mps::study::validation::front_rms_error(&tz, shift, 3.89);
        writeln!(
            out,
            "front RMS {:?}, shifted by 0.175: {:?}",
            rms(0.0),
            rms(0.175)
        )?;
    }
    Ok(())
}
