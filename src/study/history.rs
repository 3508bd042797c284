//! Time histories as the runs leave them (`steps.csv`, `probes.csv`, `front.csv`): read back by
//! column, resampled onto a common time grid, and measured (noise about a moving average).

use std::path::{Path, PathBuf};

use super::StudyError;

/// A CSV file with a header row, read whole.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file it came from.
    pub path: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// The rows, as text.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads `path`. A row with a different number of fields from the header is an error naming
    /// its line.
    pub fn read(path: &Path) -> Result<Table, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError::Read {
            path: path.into(),
            source: e,
        })?;
        Table::parse(&text, path)
    }

    /// Parses CSV text (no quoting: the runs write none).
    pub fn parse(text: &str, path: &Path) -> Result<Table, StudyError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let header: Vec<String> = match lines.next() {
            Some((_, l)) => l.split(',').map(|s| s.trim().to_owned()).collect(),
            None => {
                return Err(StudyError::Format {
                    path: path.into(),
                    what: "the file is empty (no header row)".into(),
                })
            }
        };
        let mut rows = Vec::new();
        for (n, l) in lines {
            let row: Vec<String> = l.split(',').map(|s| s.trim().to_owned()).collect();
            if row.len() != header.len() {
                return Err(StudyError::Format {
                    path: path.into(),
                    what: format!(
                        "line {}: {} fields, the header has {}",
                        n + 1,
                        row.len(),
                        header.len()
                    ),
                });
            }
            rows.push(row);
        }
        Ok(Table {
            path: path.into(),
            header,
            rows,
        })
    }

    /// The index of column `name`.
    pub fn index(&self, name: &str) -> Result<usize, StudyError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| StudyError::Format {
                path: self.path.clone(),
                what: format!("no column `{name}` (columns: {})", self.header.join(", ")),
            })
    }

    /// Column `name` as numbers.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, StudyError> {
        let k = self.index(name)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                r[k].parse::<f64>().map_err(|_| StudyError::Format {
                    path: self.path.clone(),
                    what: format!("row {}: `{name}` = `{}` is not a number", i + 1, r[k]),
                })
            })
            .collect()
    }

    /// Column `name` as text.
    pub fn text_column(&self, name: &str) -> Result<Vec<&str>, StudyError> {
        let k = self.index(name)?;
        Ok(self.rows.iter().map(|r| r[k].as_str()).collect())
    }
}

/// A signal sampled at increasing times (the steps of a run).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signal {
    /// Sample times, s, increasing.
    pub t: Vec<f64>,
    /// Values.
    pub v: Vec<f64>,
}

impl Signal {
    /// Linear interpolation at `t`; `None` outside the samples.
    ///
    /// ```
    /// use mps::study::history::Signal;
    /// let s = Signal { t: vec![0.0, 1.0, 3.0], v: vec![0.0, 2.0, 6.0] };
    /// assert_eq!(s.at(2.0), Some(4.0));
    /// assert_eq!(s.at(0.0), Some(0.0));
    /// assert_eq!(s.at(3.5), None);
    /// ```
    pub fn at(&self, t: f64) -> Option<f64> {
        let k = self.t.partition_point(|&x| x < t);
        if k == self.t.len() {
            return None;
        }
        if self.t[k] == t {
            return Some(self.v[k]);
        }
        if k == 0 {
            return None;
        }
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        Some(self.v[k - 1] + (self.v[k] - self.v[k - 1]) * (t - t0) / (t1 - t0))
    }

    /// The centred moving average over a window of `width` seconds at every sample, weighted by
    /// the time each sample stands for (the steps are of unequal length).
    pub fn moving_average(&self, width: f64) -> Vec<f64> {
        let n = self.t.len();
        let w = self.sample_weights();
        let (mut lo, mut hi) = (0usize, 0usize);
        let (mut sum, mut weight) = (0.0, 0.0);
        let mut out = Vec::with_capacity(n);
        // A hair of tolerance at the edges, so that samples at the window's ends are taken on
        // both sides alike (evenly spaced times are not exact in binary).
        let eps = 1e-9 * width;
        for i in 0..n {
            let (a, b) = (self.t[i] - 0.5 * width - eps, self.t[i] + 0.5 * width + eps);
            while hi < n && self.t[hi] <= b {
                sum += w[hi] * self.v[hi];
                weight += w[hi];
                hi += 1;
            }
            while self.t[lo] < a {
                sum -= w[lo] * self.v[lo];
                weight -= w[lo];
                lo += 1;
            }
            out.push(if weight > 0.0 {
                sum / weight
            } else {
                self.v[i]
            });
        }
        out
    }

    /// The pressure-noise measure of the studies: the RMS of the signal minus its centred moving
    /// average over `width` seconds, weighted by time,
    /// `√( Σᵢ (vᵢ − v̄ᵢ)² wᵢ / Σᵢ wᵢ )`, with wᵢ half the span between sample i's neighbours.
    /// It sees oscillations faster than the window and is blind to the slow signal (a
    /// hydrostatic rise, an impact spread over more than the window).
    ///
    /// ```
    /// use mps::study::history::Signal;
    /// // A slow ramp has no noise; an alternating ±1 on top of it has noise 1.
    /// let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-4).collect();
    /// let ramp = Signal { t: t.clone(), v: t.iter().map(|x| 1e3 * x).collect() };
    /// assert!(ramp.noise(0.005) < 1e-3);
    /// let noisy = Signal {
    ///     t: t.clone(),
    ///     v: t.iter().enumerate().map(|(i, x)| 1e3 * x + if i % 2 == 0 { 1.0 } else { -1.0 }).collect(),
    /// };
    /// assert!((noisy.noise(0.005) - 1.0).abs() < 0.02);
    /// ```
    pub fn noise(&self, width: f64) -> f64 {
        if self.t.len() < 3 {
            return f64::NAN;
        }
        let m = self.moving_average(width);
        let w = self.sample_weights();
        // Half a window at each end has a one-sided average: leave it out.
        let (a, b) = (
            self.t[0] + 0.5 * width,
            self.t[self.t.len() - 1] - 0.5 * width,
        );
        let (mut sum, mut weight) = (0.0, 0.0);
        for i in 0..self.t.len() {
            if self.t[i] >= a && self.t[i] <= b {
                sum += w[i] * (self.v[i] - m[i]).powi(2);
                weight += w[i];
            }
        }
        if weight > 0.0 {
            (sum / weight).sqrt()
        } else {
            f64::NAN
        }
    }

    /// The largest value of the moving average over `width` seconds.
    pub fn smoothed_peak(&self, width: f64) -> f64 {
        self.moving_average(width)
            .into_iter()
            .fold(f64::NAN, f64::max)
    }

    fn sample_weights(&self) -> Vec<f64> {
        let n = self.t.len();
        (0..n)
            .map(|i| {
                let a = self.t[i.saturating_sub(1)];
                let b = self.t[(i + 1).min(n - 1)];
                0.5 * (b - a)
            })
            .collect()
    }

    /// The samples as (t, v) points.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.t.iter().copied().zip(self.v.iter().copied()).collect()
    }
}

/// Times `0, dt, 2dt, …` up to `end` (inclusive, to round-off).
pub fn grid(end: f64, dt: f64) -> Vec<f64> {
    let n = (end / dt + 1e-9).floor() as usize;
    (0..=n).map(|i| i as f64 * dt).collect()
}

/// The `q`-quantile (0 to 1) of the finite values, by the nearest rank; NaN when there are none.
///
/// ```
/// use mps::study::history::quantile;
/// let v: Vec<f64> = (0..=10).map(f64::from).collect();
/// assert_eq!(quantile(&v, 0.5), 5.0);
/// assert_eq!(quantile(&v, 1.0), 10.0);
/// assert!(quantile(&[], 0.5).is_nan());
/// ```
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize]
}
