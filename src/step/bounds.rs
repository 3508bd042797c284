//! Where a fluid particle may be: inside the open tank, spilled over its walls (it leaves the
//! simulation), or escaped through a wall or to the sky (a failure). A case of parts has the
//! box of its walls for the tank, or the domain it gives.

use crate::case::Case;
use crate::model::particles::VecD;

/// Below the tops of the walls a fluid particle must stay within the wall particles (through
/// them is a failure); above them it may fly, and once it has passed over a wall (outside the
/// tank's footprint, above the walls) it has spilled out of the open tank and leaves the
/// simulation.
#[derive(Debug, Clone)]
pub struct Bounds<const D: usize> {
    lo: VecD<D>,
    hi: VecD<D>,
    /// Height of the walls' tops, m: for a tank, the centres of its walls' top row. A particle
    /// beside the tank above them has passed over every wall particle (once it had dropped onto
    /// a wall's top at its outer edge, 1 mm under the tank's height, and slid off).
    top: f64,
    /// Height above which a particle is taken to have flown off (a runaway), m.
    ceiling: f64,
}

/// What the bounds say of a fluid particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Whereabouts {
    /// In the tank, or flying above it.
    Inside,
    /// Over a wall and out of the open tank.
    Spilled,
    /// Through a wall or the floor, or off to the sky.
    Escaped,
}

impl<const D: usize> Bounds<D> {
    /// The tank of a case: its inner box widened by the wall layers.
    pub fn of_tank(case: &Case) -> Self {
        let margin = case.geometry.wall_layers as f64 * case.numerics.l0;
        let tank = VecD::<D>::from_column_slice(&case.geometry.tank);
        Bounds {
            lo: VecD::<D>::repeat(-margin),
            hi: tank.add_scalar(margin),
            top: tank[1] - 0.5 * case.numerics.l0,
            ceiling: 10.0 * tank[1],
        }
    }

    /// The bounds of a case: its `geometry.domain` if it gives one (a fluid particle outside
    /// it has escaped); else the tank's ([`Bounds::of_tank`]); else, for a geometry of parts,
    /// the box of its wall particles, widened by half a spacing (the faces of their cells),
    /// whose top is the walls' top.
    pub fn of_case(case: &Case) -> Self {
        let g = &case.geometry;
        if let Some(d) = &g.domain {
            let hi = VecD::<D>::from_column_slice(&d.max);
            return Bounds {
                lo: VecD::<D>::from_column_slice(&d.min),
                hi,
                top: hi[1],
                ceiling: hi[1],
            };
        }
        if g.has_tank() {
            return Self::of_tank(case);
        }
        let s = crate::model::geometry::survey(case);
        let half = 0.5 * case.numerics.l0;
        let (lo, hi) = if s.counts.wall == 0 {
            (&s.lo, &s.hi)
        } else {
            (&s.wall_lo, &s.wall_hi)
        };
        let lo = VecD::<D>::from_column_slice(lo).add_scalar(-half);
        let hi = VecD::<D>::from_column_slice(hi).add_scalar(half);
        Bounds {
            lo,
            hi,
            top: hi[1],
            ceiling: lo[1] + 10.0 * (hi[1] - lo[1]),
        }
    }

    /// Where `r` is.
    pub fn locate(&self, r: &VecD<D>) -> Whereabouts {
        let beside = (0..D).any(|d| d != 1 && (r[d] < self.lo[d] || r[d] > self.hi[d]));
        if r[1] < self.lo[1] || r[1] > self.ceiling || (beside && r[1] <= self.top) {
            Whereabouts::Escaped
        } else if beside {
            Whereabouts::Spilled
        } else {
            Whereabouts::Inside
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn over_the_top_is_a_spill_and_through_a_wall_is_an_escape() {
        let b = Bounds::<2> {
            lo: Vector2::new(-0.02, -0.02),
            hi: Vector2::new(1.02, 0.52),
            top: 0.5,
            ceiling: 5.0,
        };
        assert_eq!(b.locate(&Vector2::new(0.5, 0.1)), Whereabouts::Inside);
        // Flying above the walls, still over the tank: inside.
        assert_eq!(b.locate(&Vector2::new(0.5, 0.9)), Whereabouts::Inside);
        // Past the downstream wall above its top: spilled.
        assert_eq!(b.locate(&Vector2::new(1.1, 0.6)), Whereabouts::Spilled);
        // Past it below its top: through the wall.
        assert_eq!(b.locate(&Vector2::new(1.1, 0.3)), Whereabouts::Escaped);
        assert_eq!(b.locate(&Vector2::new(-0.1, 0.3)), Whereabouts::Escaped);
        // Through the floor, or off to the sky.
        assert_eq!(b.locate(&Vector2::new(0.5, -0.1)), Whereabouts::Escaped);
        assert_eq!(b.locate(&Vector2::new(0.5, 6.0)), Whereabouts::Escaped);
    }
}
