//! Slabs along one axis, balanced by work: where to cut, and who owns a coordinate.
//!
//! Rank r owns the coordinates x with `cuts[r − 1] ≤ x < cuts[r]` (the first and last slabs
//! are open-ended), so `cuts` holds `ranks − 1` non-decreasing values; equal cuts make a slab
//! empty, which every stage allows.
//!
//! The cuts are weighted quantiles found from histograms that every rank fills with its own
//! particles and the ranks add up (two rounds: a coarse histogram over the whole extent, then a
//! fine one inside each bin that holds a cut), so that no rank ever needs the others' particles:
//! the cost is two reductions of [`BINS`] · (ranks − 1) numbers, whatever the particle count,
//! and a cut lands within 1/[`BINS`]² of the extent of its quantile.

/// Bins of each histogram round.
pub const BINS: usize = 512;

/// The rank owning coordinate `x` (see the module documentation).
///
/// ```
/// use mps::domain::slabs::owner;
/// let cuts = [1.0, 2.0, 2.0, 3.0];
/// assert_eq!(owner(&cuts, 0.5), 0);
/// assert_eq!(owner(&cuts, 1.0), 1);
/// assert_eq!(owner(&cuts, 2.0), 3); // rank 2's slab is empty
/// assert_eq!(owner(&cuts, 9.0), 4);
/// ```
pub fn owner(cuts: &[f64], x: f64) -> usize {
    cuts.partition_point(|&c| c <= x)
}

/// The ranks whose slab, widened by `width` on both sides, holds `x`: a range, since slabs
/// are in rank order.
///
/// ```
/// use mps::domain::slabs::reaching;
/// let cuts = [1.0, 2.0];
/// assert_eq!(reaching(&cuts, 1.05, 0.1), 0..2);
/// assert_eq!(reaching(&cuts, 1.5, 0.1), 1..2);
/// assert_eq!(reaching(&cuts, 0.5, 2.0), 0..3);
/// ```
pub fn reaching(cuts: &[f64], x: f64, width: f64) -> std::ops::Range<usize> {
    // Slab q reaches x when cuts[q − 1] − width ≤ x < cuts[q] + width (x − width < cuts[q]).
    let first = cuts.partition_point(|&c| c + width <= x);
    let last = cuts.partition_point(|&c| c - width <= x);
    first..last + 1
}

/// One round of the cut search: `bins` bins over `lo..hi`.
#[derive(Debug, Clone, Copy)]
struct Range {
    lo: f64,
    hi: f64,
}

impl Range {
    fn bin(&self, x: f64) -> usize {
        let w = (self.hi - self.lo) / BINS as f64;
        if w <= 0.0 {
            return 0;
        }
        (((x - self.lo) / w).max(0.0) as usize).min(BINS - 1)
    }

    fn edge(&self, k: usize) -> f64 {
        self.lo + (self.hi - self.lo) * k as f64 / BINS as f64
    }
}

/// The `ranks − 1` cuts that split the weight of `points` ((coordinate, weight) of this rank's
/// particles) evenly, with `sum` adding a histogram up over the ranks (the identity on one
/// process) and `lo..hi` the extent of every rank's coordinates.
///
/// ```
/// use mps::domain::slabs::{balanced_cuts, owner};
/// // 100 unit weights at 0..100 and 100 at 1000: two ranks cut between them.
/// let mut points: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 1.0)).collect();
/// points.extend((0..100).map(|_| (1000.0, 1.0)));
/// let cuts = balanced_cuts(&points, 2, (0.0, 1000.0), &mut |_| ());
/// assert_eq!(cuts.len(), 1);
/// let left = points.iter().filter(|p| owner(&cuts, p.0) == 0).count();
/// assert_eq!(left, 100);
/// ```
pub fn balanced_cuts(
    points: &[(f64, f64)],
    ranks: usize,
    (lo, hi): (f64, f64),
    sum: &mut dyn FnMut(&mut [f64]),
) -> Vec<f64> {
    if ranks <= 1 {
        return Vec::new();
    }
    // A hair beyond the extent, so that the largest coordinate falls inside the last bin.
    let hi = hi + 1e-9 * (hi - lo).abs().max(1.0);
    let coarse = Range { lo, hi };
    let mut h = vec![0.0; BINS];
    for &(x, w) in points {
        h[coarse.bin(x)] += w;
    }
    sum(&mut h);
    let total: f64 = h.iter().sum();
    let targets: Vec<f64> = (1..ranks)
        .map(|r| total * r as f64 / ranks as f64)
        .collect();
    // The coarse bin of each cut, and the weight before it.
    let locate = |h: &[f64], t: f64| -> (usize, f64) {
        let mut before = 0.0;
        for (k, &w) in h.iter().enumerate() {
            if before + w >= t {
                return (k, before);
            }
            before += w;
        }
        (h.len() - 1, before - h[h.len() - 1])
    };
    let found: Vec<(usize, f64)> = targets.iter().map(|&t| locate(&h, t)).collect();
    // The fine histograms, one per cut, inside its coarse bin.
    let fine: Vec<Range> = found
        .iter()
        .map(|&(k, _)| Range {
            lo: coarse.edge(k),
            hi: coarse.edge(k + 1),
        })
        .collect();
    let mut f = vec![0.0; BINS * fine.len()];
    for &(x, w) in points {
        let k = coarse.bin(x);
        for (c, &(kc, _)) in found.iter().enumerate() {
            if kc == k {
                f[c * BINS + fine[c].bin(x)] += w;
            }
        }
    }
    sum(&mut f);
    let mut cuts: Vec<f64> = found
        .iter()
        .enumerate()
        .map(|(c, &(_, before))| {
            let bins = &f[c * BINS..(c + 1) * BINS];
            let t = targets[c] - before;
            let (k, below) = locate(bins, t);
            // The bin's weight goes to the side that leaves the cut nearer its target: on a
            // lattice a whole plane of particles falls in one bin.
            if t - below < below + bins[k] - t {
                fine[c].edge(k)
            } else {
                fine[c].edge(k + 1)
            }
        })
        .collect();
    // Round-off must not make them decrease.
    for c in 1..cuts.len() {
        cuts[c] = cuts[c].max(cuts[c - 1]);
    }
    cuts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_balance_uneven_weights_to_a_bin() {
        // A dense block of heavy points at the left, light ones spread to the right.
        let mut pts: Vec<(f64, f64)> = (0..3000).map(|i| (i as f64 * 1e-4, 1.0)).collect();
        pts.extend((0..5000).map(|i| (0.3 + i as f64 * 2e-4, 0.2)));
        for ranks in [2, 3, 5, 16] {
            let cuts = balanced_cuts(&pts, ranks, (0.0, 1.3), &mut |_| ());
            assert_eq!(cuts.len(), ranks - 1);
            let mut work = vec![0.0; ranks];
            for &(x, w) in &pts {
                work[owner(&cuts, x)] += w;
            }
            let mean = work.iter().sum::<f64>() / ranks as f64;
            let max = work.iter().cloned().fold(0.0, f64::max);
            assert!(max / mean < 1.01, "{ranks} ranks: {work:?}");
        }
    }

    #[test]
    fn a_lattice_splits_between_its_planes_nearest_the_target() {
        // Two planes of a lattice, the second a hair heavier (round-off does as much to
        // sums of work): the half-way target falls just inside the second plane's bin, and
        // taking the bin whole would leave the second rank empty.
        let mut pts: Vec<(f64, f64)> = (0..200).map(|i| ((i / 100) as f64, 1.0)).collect();
        pts.push((1.0, 1e-6));
        let cuts = balanced_cuts(&pts, 2, (0.0, 1.0), &mut |_| ());
        let first = pts.iter().filter(|p| owner(&cuts, p.0) == 0).count();
        assert_eq!(first, 100, "cut at {cuts:?}");
        // 16 planes over 2, 3 and 4 ranks: none gets a plane more than the nearest split.
        let pts: Vec<(f64, f64)> = (0..16)
            .flat_map(|k| (0..100).map(move |_| (0.5 + k as f64, 0.1)))
            .collect();
        for ranks in [2, 3, 4] {
            let cuts = balanced_cuts(&pts, ranks, (0.5, 15.5), &mut |_| ());
            let mut planes = vec![0; ranks];
            for k in 0..16 {
                planes[owner(&cuts, 0.5 + k as f64)] += 1;
            }
            let ideal = 16.0 / ranks as f64;
            assert!(
                planes.iter().all(|&n| (n as f64 - ideal).abs() < 1.0),
                "{ranks} ranks: {planes:?}"
            );
        }
    }

    #[test]
    fn more_ranks_than_points_leaves_some_slabs_empty() {
        let pts = [(0.0, 1.0), (1.0, 1.0)];
        let cuts = balanced_cuts(&pts, 5, (0.0, 1.0), &mut |_| ());
        assert_eq!(cuts.len(), 4);
        assert!(cuts.windows(2).all(|w| w[0] <= w[1]));
        let owners: Vec<usize> = pts.iter().map(|p| owner(&cuts, p.0)).collect();
        assert_ne!(owners[0], owners[1]);
    }
}
