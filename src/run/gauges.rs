//! Water-height gauges (`[[gauges]]`, written to `gauges.csv`): the height of the water column
//! on a vertical line, as a wave gauge in a tank measures it.

use crate::case::Case;
use crate::model::particles::Kind;
use crate::step::Simulation;

/// The gauges of a case: where their lines stand, and how near a particle must be.
#[derive(Debug, Clone)]
pub struct Gauges {
    /// Each line's horizontal coordinates (x, and z in 3D), m.
    lines: Vec<Vec<f64>>,
    /// l0, m.
    l0: f64,
}

impl Gauges {
    /// The gauges of `case`.
    pub fn of_case(case: &Case) -> Self {
        Gauges {
            lines: case.gauges.iter().map(|g| g.position.clone()).collect(),
            l0: case.numerics.l0,
        }
    }

    /// Whether the case has none.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The water height at each gauge, m: the top of the column of fluid particles whose
    /// centres are within l0 of the line horizontally, from the lowest of them up to the first
    /// gap of more than 2 l0 (its top particle's centre plus half a spacing, the face of its
    /// cell); 0 where there are none, and where the lowest stands more than 2 l0 above every
    /// wall particle on the line: water falling through the air (a jet over an obstacle) is not
    /// yet a column. A splash flying above the column does not count either, as neither does
    /// for a wave gauge. Collective (a maximum over the ranks: under MPI each rank measures the
    /// column among its own particles, on the walls it owns or sees in its halo).
    pub fn heights<const D: usize>(&self, sim: &mut Simulation<D>) -> Vec<f64> {
        let p = &sim.particles;
        let l0 = self.l0;
        // The horizontal axes: x, and z in 3D (y is up).
        let on = |line: &[f64], i: usize| {
            let r = &p.position[i];
            let dx = r[0] - line[0];
            let dz = if D == 3 { r[2] - line[1] } else { 0.0 };
            dx * dx + dz * dz <= l0 * l0
        };
        let local: Vec<f64> = self
            .lines
            .iter()
            .map(|line| {
                let mut ys: Vec<f64> = (0..p.n_owned)
                    .filter(|&i| p.kind[i] == Kind::Fluid && on(line, i))
                    .map(|i| p.position[i][1])
                    .collect();
                ys.sort_by(f64::total_cmp);
                let Some(&lowest) = ys.first() else {
                    return f64::NEG_INFINITY;
                };
                let stands = (0..p.len())
                    .filter(|&i| p.kind[i] == Kind::Wall && on(line, i))
                    .map(|i| lowest - p.position[i][1])
                    .any(|gap| gap > 0.0 && gap <= 2.0 * l0);
                if !stands {
                    return f64::NEG_INFINITY;
                }
                let mut top = lowest;
                for &y in &ys[1..] {
                    if y - top > 2.0 * l0 {
                        break;
                    }
                    top = y;
                }
                top + 0.5 * l0
            })
            .collect();
        local
            .into_iter()
            .map(|h| {
                let h = sim.exchange().max(h);
                if h.is_finite() {
                    h
                } else {
                    0.0
                }
            })
            .collect()
    }
}
