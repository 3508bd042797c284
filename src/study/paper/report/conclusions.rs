//! The paper's conclusions (1) to (5), each weighed against the outcomes of a set of variants:
//! counts of the comparisons that bear it out, and the verdict they give. The words are the
//! template's.

use serde::Serialize;

use crate::model::weight::Weight;
use crate::output::RunStatus;
use crate::study::paper::Outcome;

/// The front error (RMS in Z) the paper's "agrees satisfactorily" is taken to mean: under 8% of
/// the Z reached.
const FRONT_LIMIT: f64 = 0.30;

/// A variant by its weight and whether it has the reduction.
type Key = (Weight, bool);

/// A measure of the pressure's irregularity; lower is better.
type Measure = fn(&Outcome) -> Option<f64>;

/// Conclusions (1) and (2) are about the pressure: weighed by both measures, the probes' noise
/// in time and the field's roughness in space.
const PRESSURE_MEASURES: [(&str, Measure); 2] = [
    ("mean probe noise", Outcome::mean_noise),
    ("field roughness", |o| o.roughness),
];

/// How far a set of comparisons bears a conclusion out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// No comparison could be made (runs missing).
    NotAssessed,
    /// All of them.
    Supported,
    /// More than half.
    MostlySupported,
    /// Some, half or fewer.
    MostlyNotSupported,
    /// None.
    NotSupported,
}

impl Verdict {
    /// The verdict when `agree` of `of` comparisons bear a conclusion out.
    pub fn of(agree: usize, of: usize) -> Verdict {
        if of == 0 {
            Verdict::NotAssessed
        } else if agree == of {
            Verdict::Supported
        } else if 2 * agree > of {
            Verdict::MostlySupported
        } else if agree > 0 {
            Verdict::MostlyNotSupported
        } else {
            Verdict::NotSupported
        }
    }
}

/// The conclusions weighed.
#[derive(Debug, Clone, Serialize)]
pub struct Conclusions {
    /// (1) The log weight against the standard one, with and without the reduction.
    pub weights: Comparison,
    /// (2) With the reduction against without, per weight.
    pub reduction: Comparison,
    /// (3) The fronts against Martin & Moyce.
    pub front: FrontAgreement,
    /// (4) The runs that finished.
    pub stability: Stability,
    /// (5) The renders of the free surface (none: not assessed).
    pub renders: usize,
}

/// Candidates against references by the pressure measures: how many are lower.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub verdict: Verdict,
    /// Comparisons where the candidate is lower.
    pub lower: usize,
    /// Comparisons made (both variants measured).
    pub of: usize,
    /// Per measure with any comparison, the comparisons.
    pub measures: Vec<MeasureComparison>,
    /// The variants of the pairs left out because their run did not finish (their labels):
    /// a run cut short is measured over another stretch of the flow, and its last frames
    /// are those of its failure.
    pub left_out: Vec<String>,
}

/// The comparisons by one measure.
#[derive(Debug, Clone, Serialize)]
pub struct MeasureComparison {
    pub measure: &'static str,
    pub pairs: Vec<Pair>,
}

/// One candidate against its reference.
#[derive(Debug, Clone, Serialize)]
pub struct Pair {
    /// The candidate's weight (its name).
    pub weight: String,
    /// Whether the candidate has the reduction.
    pub reduction: bool,
    /// The candidate's measure.
    pub new: f64,
    /// The reference's.
    pub old: f64,
    /// The change, %.
    pub change: f64,
}

/// Conclusion (3).
#[derive(Debug, Clone, Serialize)]
pub struct FrontAgreement {
    pub verdict: Verdict,
    /// The RMS error taken as agreement.
    pub limit: f64,
    /// Variants within it.
    pub good: usize,
    /// Variants whose front reaches far enough to be measured.
    pub measured: usize,
    /// Variants whose error the shift of T lowers.
    pub lowered: usize,
    /// Every variant's error.
    pub fronts: Vec<Front>,
    /// The smallest and largest error (none: none measured).
    pub lowest: Option<f64>,
    pub highest: Option<f64>,
}

/// A variant's front error, as run and with T shifted.
#[derive(Debug, Clone, Serialize)]
pub struct Front {
    pub label: String,
    pub rms: Option<f64>,
    pub shifted: Option<f64>,
}

/// Conclusion (4).
#[derive(Debug, Clone, Serialize)]
pub struct Stability {
    pub verdict: Verdict,
    /// Runs that reached the end time.
    pub finished: usize,
    /// Runs.
    pub runs: usize,
    /// The end time, s.
    pub end_time: f64,
}

impl Conclusions {
    /// Weighs the conclusions against `outcomes` (one of each variant, runs to `end_time`) and
    /// `renders` images of the free surface.
    pub fn weigh(outcomes: &[&Outcome], end_time: f64, renders: usize) -> Conclusions {
        let weights: Vec<(Key, Key)> = [false, true]
            .into_iter()
            .map(|r| ((Weight::Log, r), (Weight::Standard, r)))
            .collect();
        let reduction: Vec<(Key, Key)> = [Weight::Standard, Weight::Log, Weight::KondoKoshizuka]
            .into_iter()
            .map(|w| ((w, true), (w, false)))
            .collect();
        Conclusions {
            weights: Comparison::of(outcomes, &weights),
            reduction: Comparison::of(outcomes, &reduction),
            front: FrontAgreement::of(outcomes),
            stability: Stability::of(outcomes, end_time),
            renders,
        }
    }
}

impl Comparison {
    /// `pairs` of (candidate, reference) compared by [`PRESSURE_MEASURES`]; pairs with a variant
    /// missing, unmeasured or unfinished are left out.
    fn of(outcomes: &[&Outcome], pairs: &[(Key, Key)]) -> Comparison {
        let any = |&(weight, reduction): &Key| {
            outcomes
                .iter()
                .find(|o| o.variant.weight == weight && o.variant.reduction == reduction)
        };
        let find = |key: &Key| any(key).filter(|o| o.status == RunStatus::Finished);
        let mut left_out: Vec<String> = Vec::new();
        for o in pairs
            .iter()
            .flat_map(|(new, old)| [new, old])
            .filter_map(any)
        {
            if o.status != RunStatus::Finished && !left_out.contains(&o.variant.label()) {
                left_out.push(o.variant.label());
            }
        }
        let measures: Vec<MeasureComparison> = PRESSURE_MEASURES
            .iter()
            .map(|&(measure, f)| MeasureComparison {
                measure,
                pairs: pairs
                    .iter()
                    .filter_map(|(new, old)| {
                        let (a, b) = (find(new).and_then(|o| f(o))?, find(old).and_then(|o| f(o))?);
                        Some(Pair {
                            weight: new.0.name(),
                            reduction: new.1,
                            new: a,
                            old: b,
                            change: 100.0 * (a / b - 1.0),
                        })
                    })
                    .collect(),
            })
            .filter(|m| !m.pairs.is_empty())
            .collect();
        let all = || measures.iter().flat_map(|m| &m.pairs);
        let lower = all().filter(|p| p.new < p.old).count();
        let of = all().count();
        Comparison {
            verdict: Verdict::of(lower, of),
            lower,
            of,
            measures,
            left_out,
        }
    }
}

impl FrontAgreement {
    fn of(outcomes: &[&Outcome]) -> FrontAgreement {
        let count = |keep: fn(&Outcome) -> bool| outcomes.iter().filter(|o| keep(o)).count();
        let good = count(|o| o.front_rms.is_some_and(|e| e <= FRONT_LIMIT));
        let measured = count(|o| o.front_rms.is_some());
        let lowered =
            count(|o| matches!((o.front_rms, o.front_rms_shifted), (Some(a), Some(b)) if b < a));
        let errors = || outcomes.iter().filter_map(|o| o.front_rms);
        let lowest = errors().fold(f64::INFINITY, f64::min);
        let highest = errors().fold(f64::NEG_INFINITY, f64::max);
        FrontAgreement {
            verdict: Verdict::of(good, measured),
            limit: FRONT_LIMIT,
            good,
            measured,
            lowered,
            fronts: outcomes
                .iter()
                .map(|o| Front {
                    label: o.variant.label(),
                    rms: o.front_rms,
                    shifted: o.front_rms_shifted,
                })
                .collect(),
            lowest: lowest.is_finite().then_some(lowest),
            highest: highest.is_finite().then_some(highest),
        }
    }
}

impl Stability {
    fn of(outcomes: &[&Outcome], end_time: f64) -> Stability {
        let finished = outcomes
            .iter()
            .filter(|o| o.status == RunStatus::Finished)
            .count();
        Stability {
            verdict: Verdict::of(finished, outcomes.len()),
            finished,
            runs: outcomes.len(),
            end_time,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_follows_the_share_of_comparisons_borne_out() {
        assert_eq!(Verdict::of(0, 0), Verdict::NotAssessed);
        assert_eq!(Verdict::of(4, 4), Verdict::Supported);
        assert_eq!(Verdict::of(3, 4), Verdict::MostlySupported);
        assert_eq!(Verdict::of(2, 4), Verdict::MostlyNotSupported);
        assert_eq!(Verdict::of(1, 6), Verdict::MostlyNotSupported);
        assert_eq!(Verdict::of(0, 6), Verdict::NotSupported);
    }

    #[test]
    fn a_run_that_did_not_finish_is_left_out_of_the_comparisons() {
        use crate::study::paper::Variant;
        use std::path::Path;
        // Every variant measured alike; the Kondo–Koshizuka weight with the reduction failed,
        // and its last frames (those of the blow-up) are far rougher than any other's.
        let outcomes: Vec<Outcome> = Variant::all()
            .into_iter()
            .map(|variant| {
                let mut o = Outcome::failed(variant, Path::new("x"), "blew up".into());
                let failed = variant.weight == Weight::KondoKoshizuka && variant.reduction;
                if !failed {
                    o.status = RunStatus::Finished;
                }
                let base = if variant.reduction { 100.0 } else { 200.0 };
                o.noise = vec![base];
                o.roughness = Some(if failed { 3e13 } else { base });
                o
            })
            .collect();
        let refs: Vec<&Outcome> = outcomes.iter().collect();
        let c = Conclusions::weigh(&refs, 1.0, 0);
        // Standard and log, by both measures: the reduction lowers all four.
        assert_eq!((c.reduction.lower, c.reduction.of), (4, 4));
        assert_eq!(c.reduction.verdict, Verdict::Supported);
        assert_eq!(c.reduction.left_out, ["Kondo–Koshizuka, reduction"]);
        assert!(c
            .reduction
            .measures
            .iter()
            .all(|m| m.pairs.iter().all(|p| p.weight != "kondo-koshizuka")));
        // Conclusion (1) compares no run that failed.
        assert!(c.weights.left_out.is_empty());
        assert_eq!(c.weights.of, 4);
    }
}
