//! Measures of a pressure field in one particle file, as a user judges it: the hydrostatic
//! error, the share of interior fluid at p ≤ 0, the mean nearest-neighbour distance, and the
//! peak of a probe's history averaged over a window.

use crate::output::{Frame, FLUID};

/// The interior fluid particles: fluid, not on the free surface.
fn interior(f: &Frame) -> impl Iterator<Item = usize> + '_ {
    (0..f.len()).filter(|&i| f.particle_type[i] == FLUID && f.free_surface[i] == 0)
}

/// RMS over the interior fluid particles of the lower half (y < h/2) of
/// (p − ρ g (h − y))/(ρ g h), for still water of depth `h` (m) on a floor at y = 0; `None`
/// when there are none.
///
/// ```
/// use mps::output::Frame;
/// use mps::study::pressure::hydrostatic_error;
/// let (rho, g, h) = (1000.0, 9.81, 1.0);
/// let mut f = Frame::default();
/// for (k, y) in [0.1, 0.2, 0.3].into_iter().enumerate() {
///     f.positions.push([0.0, y, 0.0]);
///     // 1% of ρ g h too high everywhere.
///     f.pressure.push(rho * g * (h - y) + 0.01 * rho * g * h);
///     f.particle_type.push(0);
///     f.free_surface.push(0);
///     f.id.push(k as i64);
/// }
/// assert!((hydrostatic_error(&f, rho, g, h).unwrap() - 0.01).abs() < 1e-12);
/// ```
pub fn hydrostatic_error(f: &Frame, rho: f64, g: f64, h: f64) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for i in lower_half(f, h) {
        let y = f.positions[i][1];
        sum += ((f.pressure[i] - rho * g * (h - y)) / (rho * g * h)).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// The interior fluid particles of the lower half (y < h/2) of still water of depth `h`.
fn lower_half(f: &Frame, h: f64) -> impl Iterator<Item = usize> + '_ {
    interior(f).filter(move |&i| f.positions[i][1] < 0.5 * h)
}

/// The slope of the pressure with depth over the particles of [`hydrostatic_error`], in units
/// of ρ g: −(dp/dy)/(ρ g) of the least-squares line of p against y, 1 in a hydrostatic field.
/// A level error of the whole field leaves it at 1; particles that rest on an arrangement
/// which holds another slope (the sum form's gradient carries 2 p_i ⟨∇C⟩_i besides ∇p, see
/// cases/README.md) move it. `None` with fewer than two heights.
///
/// ```
/// use mps::output::Frame;
/// use mps::study::pressure::hydrostatic_slope;
/// let (rho, g, h) = (1000.0, 9.81, 1.0);
/// let mut f = Frame::default();
/// for (k, y) in [0.1, 0.2, 0.3].into_iter().enumerate() {
///     f.positions.push([0.0, y, 0.0]);
///     // 5% steeper than hydrostatic, and 100 Pa high.
///     f.pressure.push(1.05 * rho * g * (h - y) + 100.0);
///     f.particle_type.push(0);
///     f.free_surface.push(0);
///     f.id.push(k as i64);
/// }
/// assert!((hydrostatic_slope(&f, rho, g, h).unwrap() - 1.05).abs() < 1e-12);
/// ```
pub fn hydrostatic_slope(f: &Frame, rho: f64, g: f64, h: f64) -> Option<f64> {
    let (mut n, mut sy, mut sp, mut syy, mut syp) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in lower_half(f, h) {
        let (y, p) = (f.positions[i][1], f.pressure[i]);
        (n, sy, sp) = (n + 1.0, sy + y, sp + p);
        (syy, syp) = (syy + y * y, syp + y * p);
    }
    let var = syy - sy * sy / n;
    (n >= 2.0 && var > 0.0).then(|| -(syp - sy * sp / n) / var / (rho * g))
}

/// The share of the interior fluid particles with p ≤ 0 (0 to 1), `None` when there are none.
pub fn nonpositive_share(f: &Frame) -> Option<f64> {
    let (mut low, mut n) = (0usize, 0usize);
    for i in interior(f) {
        low += usize::from(f.pressure[i] <= 0.0);
        n += 1;
    }
    (n > 0).then(|| low as f64 / n as f64)
}

/// The median pressure of the interior fluid particles, Pa.
pub fn median_interior_pressure(f: &Frame) -> Option<f64> {
    let mut p: Vec<f64> = interior(f).map(|i| f.pressure[i]).collect();
    p.sort_by(f64::total_cmp);
    (!p.is_empty()).then(|| p[p.len() / 2])
}

/// The mean over the fluid particles of the distance to the nearest other particle of any kind,
/// in units of `l0` (1 on the initial lattice; particles that pair up lower it).
///
/// ```
/// use mps::output::Frame;
/// use mps::study::pressure::mean_nearest_neighbour;
/// let mut f = Frame::default();
/// for x in [0.0, 1.0, 3.0] {
///     f.positions.push([x, 0.0, 0.0]);
///     f.particle_type.push(0);
/// }
/// // Nearest: 1, 1, 2.
/// assert!((mean_nearest_neighbour(&f, 1.0).unwrap() - 4.0 / 3.0).abs() < 1e-12);
/// ```
pub fn mean_nearest_neighbour(f: &Frame, l0: f64) -> Option<f64> {
    let cell = |p: &[f64; 3]| {
        [
            (p[0] / (2.0 * l0)).floor() as i64,
            (p[1] / (2.0 * l0)).floor() as i64,
            (p[2] / (2.0 * l0)).floor() as i64,
        ]
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    for (k, p) in f.positions.iter().enumerate() {
        grid.entry(cell(p)).or_default().push(k);
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for i in (0..f.len()).filter(|&i| f.particle_type[i] == FLUID) {
        let p = &f.positions[i];
        let c = cell(p);
        let mut best = f64::INFINITY;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [c[0] + dx, c[1] + dy, c[2] + dz];
                    for &j in grid.get(&key).map_or(&[][..], Vec::as_slice) {
                        if j != i {
                            let q = &f.positions[j];
                            let d2 = (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>();
                            best = best.min(d2);
                        }
                    }
                }
            }
        }
        // A particle alone within 2 l0 counts as 2 l0 apart.
        sum += best.sqrt().min(2.0 * l0);
        n += 1;
    }
    (n > 0).then(|| sum / n as f64 / l0)
}

/// The largest mean of `values` over a window of `window` seconds (a sensor's response time),
/// with the time of the window's centre; NaN values are skipped, and windows with no value
/// count as none.
///
/// ```
/// use mps::study::pressure::peak_mean;
/// let t: Vec<f64> = (0..10).map(|k| k as f64 * 1e-3).collect();
/// let p = [0.0, 0.0, 10.0, 30.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
/// // The best 3 ms window holds 10, 30, 10.
/// let (at, mean) = peak_mean(&t, &p, 2.5e-3).unwrap();
/// assert!((mean - 50.0 / 3.0).abs() < 1e-9 && (at - 3e-3).abs() < 1e-9);
/// ```
pub fn peak_mean(time: &[f64], values: &[f64], window: f64) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    let mut start = 0;
    let (mut sum, mut n) = (0.0, 0usize);
    for end in 0..time.len() {
        if values[end].is_finite() {
            (sum, n) = (sum + values[end], n + 1);
        }
        while time[end] - time[start] > window + 1e-12 {
            if values[start].is_finite() {
                (sum, n) = (sum - values[start], n - 1);
            }
            start += 1;
        }
        if n > 0 {
            let mean = sum / n as f64;
            if best.map_or(true, |(_, b)| mean > b) {
                best = Some((0.5 * (time[start] + time[end]), mean));
            }
        }
    }
    best
}
