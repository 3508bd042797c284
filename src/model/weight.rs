//! Weight functions w(r) of the particle interaction models.
//!
//! Every MPS operator is a weighted sum over neighbours, and the weight decides how strongly a
//! close neighbour pulls. All three functions vanish at `r = re`, so a neighbour drifting across
//! the influence radius enters or leaves the sums smoothly.

use serde::{Deserialize, Serialize};

/// The weight function of the particle interaction models.
///
/// Its names in case files and on the command line (`standard`, `log`, `kondo-koshizuka`) are
/// the variants' in kebab case, spelt by serde and clap alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Weight {
    /// Koshizuka & Oka's standard weight, the paper's Eq. (4): `w = re/r − 1`.
    Standard,
    /// The paper's logarithmic weight, Eq. (7): `w = ln(re/r)`.
    Log,
    /// Kondo & Koshizuka (2011): `w = re/r + r/re − 2`.
    KondoKoshizuka,
}

impl Weight {
    /// Every weight, in the paper's order (Figs. 6–9 (a), (b), (c)).
    pub const ALL: [Weight; 3] = [Weight::Standard, Weight::Log, Weight::KondoKoshizuka];

    /// w(r) for `r < re`, else 0.
    ///
    /// Distances below `1e-6 re` are taken as `1e-6 re`: two particles on top of each other
    /// would otherwise give an infinite weight (all three functions diverge at r → 0).
    ///
    /// ```
    /// use mps::model::weight::Weight;
    /// let re = 2.0;
    /// assert!((Weight::Standard.eval(1.0, re) - 1.0).abs() < 1e-15);      // 2/1 − 1
    /// assert!((Weight::Log.eval(1.0, re) - 2f64.ln()).abs() < 1e-15);     // ln 2
    /// assert!((Weight::KondoKoshizuka.eval(1.0, re) - 0.5).abs() < 1e-15); // 2 + 0.5 − 2
    /// for w in Weight::ALL {
    ///     assert_eq!(w.eval(re, re), 0.0);
    ///     assert_eq!(w.eval(3.0, re), 0.0);
    /// }
    /// ```
    #[inline]
    pub fn eval(self, r: f64, re: f64) -> f64 {
        if r >= re {
            return 0.0;
        }
        self.of_ratio_squared((r * r) / (re * re))
    }

    /// w as a function of q = r²/re² < 1, the form the operators evaluate: from the squared
    /// distance they already have, the logarithmic weight needs neither a square root nor a
    /// division, w = ln(re/r) = −½ ln q, and the other two one square root, re/r = 1/√q.
    /// (The weights are most of the arithmetic of a step.) Values of q below 1e-12 (r below 1e-6 re) are taken as 1e-12, as
    /// in [`Weight::eval`]; values at or above 1 (a round-off at the radius) give 0.
    ///
    /// ```
    /// use mps::model::weight::Weight;
    /// for w in Weight::ALL {
    ///     for r in [0.1, 0.5, 0.9, 0.999] {
    ///         let (direct, from_q) = (w.eval(r, 1.0), w.of_ratio_squared(r * r));
    ///         assert!((direct - from_q).abs() <= 4.0 * f64::EPSILON * direct.max(1.0), "{w}, {r}");
    ///     }
    ///     assert_eq!(w.of_ratio_squared(1.0), 0.0);
    /// }
    /// assert_eq!(Weight::Log.of_ratio_squared(0.25), 2f64.ln());
    /// ```
    #[inline]
    pub fn of_ratio_squared(self, q: f64) -> f64 {
        let q = q.clamp(1e-12, 1.0);
        match self {
            Weight::Standard => 1.0 / q.sqrt() - 1.0,
            Weight::Log => -0.5 * q.ln(),
            Weight::KondoKoshizuka => {
                let s = q.sqrt();
                1.0 / s + s - 2.0
            }
        }
    }

    /// The derivative dw/dr at `r < re` (0 beyond), for the rate of the number density
    /// (Khayyer & Gotoh's higher-order source): −re/r² (standard), −1/r (log),
    /// −re/r² + 1/re (Kondo–Koshizuka). Distances below 1e-6 re are taken as 1e-6 re.
    ///
    /// ```
    /// use mps::model::weight::Weight;
    /// let (r, re, h) = (0.7, 2.0, 1e-6);
    /// for w in Weight::ALL {
    ///     let fd = (w.eval(r + h, re) - w.eval(r - h, re)) / (2.0 * h);
    ///     assert!((w.derivative(r, re) - fd).abs() < 1e-6, "{w}");
    ///     assert_eq!(w.derivative(re, re), 0.0);
    /// }
    /// ```
    #[inline]
    pub fn derivative(self, r: f64, re: f64) -> f64 {
        if r >= re {
            return 0.0;
        }
        let r = r.max(1e-6 * re);
        match self {
            Weight::Standard => -re / (r * r),
            Weight::Log => -1.0 / r,
            Weight::KondoKoshizuka => -re / (r * r) + 1.0 / re,
        }
    }

    /// w'(re⁻), the slope with which the weight reaches zero at the radius: −1/re for the
    /// standard and logarithmic weights, 0 for Kondo & Koshizuka's. Where it is not zero, the
    /// number density's rate jumps by w'(re⁻) u_r whenever a pair crosses the radius.
    ///
    /// ```
    /// use mps::model::weight::Weight;
    /// assert_eq!(Weight::Log.slope_at_radius(2.0), -0.5);
    /// assert_eq!(Weight::Standard.slope_at_radius(2.0), -0.5);
    /// assert_eq!(Weight::KondoKoshizuka.slope_at_radius(2.0), 0.0);
    /// ```
    pub fn slope_at_radius(self, re: f64) -> f64 {
        match self {
            Weight::Standard | Weight::Log => -1.0 / re,
            Weight::KondoKoshizuka => 0.0,
        }
    }

    /// The name used in case files and on the command line.
    ///
    /// ```
    /// use mps::model::weight::Weight;
    /// assert_eq!(Weight::KondoKoshizuka.name(), "kondo-koshizuka");
    /// assert_eq!(Weight::Log.to_string(), "log");
    /// ```
    pub fn name(self) -> String {
        crate::case::choice_name(&self)
    }
}

crate::case::display_as_choice_name!(Weight);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_positive_and_decreasing_inside_the_radius() {
        for w in Weight::ALL {
            let mut prev = f64::INFINITY;
            for k in 1..100 {
                let r = k as f64 * 0.01;
                let v = w.eval(r, 1.0);
                assert!(v > 0.0 && v < prev, "{w} at r = {r}: {v}");
                prev = v;
            }
        }
    }

    #[test]
    fn names_round_trip() {
        use clap::ValueEnum;
        assert_eq!(Weight::value_variants(), Weight::ALL);
        for w in Weight::ALL {
            assert_eq!(Weight::from_str(&w.name(), false), Ok(w));
        }
        assert!(Weight::from_str("gaussian", false).is_err());
        crate::case::assert_serde_names_agree(Weight::ALL);
    }
}
